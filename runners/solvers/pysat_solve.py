"""The solvers of python-sat (CaDiCaL 1.9.5, Glucose 4, ...) as a program of the competition format.

It exists so that python-sat's solvers are entries of ``solvers.yaml`` like any binary
(``pysat-cadical``, ``pysat-glucose``): the executor runs this program as a child under the same
time and memory limits, suites name it, and its model is checked against the CNF and verified like
any solver's. It prints ``c`` lines with its own parse and solve times, ``s SATISFIABLE`` /
``s UNSATISFIABLE`` and ``v`` lines, and exits 10 / 20 (0 for unknown).

    pomsat-pysat [--solver cadical195] FILE.cnf
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from typing import Iterator, Sequence

import numpy as np


def read_dimacs(path: str) -> tuple[int, Iterator[list[int]]]:
    """The header's variable count and the clauses of a plain DIMACS file (numbers parsed in C).

    >>> import tempfile, os
    >>> with tempfile.NamedTemporaryFile("w", suffix=".cnf", delete=False) as fh:
    ...     _ = fh.write("c hi\\np cnf 3 2\\n1 -2 0\\n2 3\\n 0\\n")
    >>> n, clauses = read_dimacs(fh.name)
    >>> n, list(clauses)
    (3, [[1, -2], [2, 3]])
    >>> os.unlink(fh.name)
    """
    with open(path, "rb") as fh:
        data = fh.read()
    num_vars = num_clauses = 0
    start = 0
    while start < len(data):  # comment lines and the header come first
        end = data.find(b"\n", start)
        end = len(data) if end < 0 else end
        line = data[start:end].strip()
        if line.startswith(b"p"):
            num_vars, num_clauses = int(line.split()[2]), int(line.split()[3])
        elif line and not line.startswith(b"c"):
            break
        start = end + 1
    body = data[start:]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            lits = np.fromstring(body, dtype=np.int64, sep=" ")  # numbers in C; stops at anything else
    except ValueError:
        lits = np.zeros(0, np.int64)
    ends = np.flatnonzero(lits == 0)
    if len(ends) != num_clauses:  # comments further down: the slow way, line by line
        kept = b"\n".join(ln for ln in body.splitlines() if not ln.lstrip().startswith((b"c", b"%")))
        lits = np.array(kept.split(), dtype=np.int64)
        ends = np.flatnonzero(lits == 0)

    def clauses() -> Iterator[list[int]]:
        begin = 0
        flat = lits.tolist()
        for end in ends.tolist():
            yield flat[begin:end]
            begin = end + 1

    return num_vars, clauses()


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="pomsat-pysat", description=__doc__.split("\n\n")[0])
    ap.add_argument("--solver", default="cadical195", help="a python-sat solver name (default cadical195)")
    ap.add_argument("cnf")
    args = ap.parse_args(argv)
    from pysat.solvers import Solver  # noqa: PLC0415  (here: --help works without python-sat)

    t0 = time.process_time()
    num_vars, clauses = read_dimacs(args.cnf)
    with Solver(name=args.solver) as solver:
        for clause in clauses:
            solver.add_clause(clause)
        t1 = time.process_time()
        print(f"c pysat {args.solver}: parse and add {t1 - t0:.2f} s", flush=True)
        answer = solver.solve()
        print(f"c pysat {args.solver}: solve {time.process_time() - t1:.2f} s", flush=True)
        if answer is None:
            print("s UNKNOWN")
            return 0
        if not answer:
            print("s UNSATISFIABLE")
            return 20
        model = solver.get_model() or []
    values = set(model)
    out = sys.stdout
    out.write("s SATISFIABLE\n")
    lits = [v if v in values else -v for v in range(1, num_vars + 1)]
    for i in range(0, len(lits), 20):
        out.write("v " + " ".join(map(str, lits[i:i + 20])) + "\n")
    out.write("v 0\n")
    out.flush()
    return 10


if __name__ == "__main__":
    sys.exit(main())
