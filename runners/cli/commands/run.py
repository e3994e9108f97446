"""``pomsat run CNF --solver NAME``: one solver run under pomsat's limits, one record.

Without ``--json`` the output is in SAT competition form (``s`` and ``v`` lines, facts as ``c``
comments), so ``pomsat run`` can stand in for a solver; with ``--json`` it is the run record.
The exit code is a competition solver's: 10 SAT (model checked), 20 UNSAT, 0 anything else;
2 if pomsat itself cannot do the run.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path
from typing import Any

from pomsat.compiler.result import SAT, UNSAT
from pomsat.compiler.text import one_line
from pomsat.runners.process.executor import Limits
from pomsat.runners.cli.exit_codes import for_status
from pomsat.runners.cli.options import nonnegative_int, positive_number, printable_name
from pomsat.runners.solvers.registry import load_registry
from pomsat.runners.solvers.run import SolverResult, run_solver
from pomsat.runners.cli.outputs import output_folder
from pomsat.compiler.cnfcheck import read_header
from pomsat.compiler.errors import UsageError
from pomsat.runners.cli.commands import COMMANDS

_S_LINE = {SAT: "SATISFIABLE", UNSAT: "UNSATISFIABLE"}


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "run",
        help=COMMANDS["run"],
        description="Run a solver from the registry on a DIMACS CNF (.cnf, .cnf.gz, .cnf.xz) with "
        "pomsat's time and memory limits, check a SAT model against the CNF, and print the result.",
    )
    p.add_argument("cnf", metavar="CNF", help="DIMACS CNF file")
    p.add_argument("--solver", default="kissat", type=printable_name, metavar="NAME", help="registry entry (default kissat)")
    p.add_argument("--solvers", default=None, metavar="FILE", help="extra solver registry file")
    p.add_argument("--time-limit", type=positive_number, default=None, metavar="S",
                   help="wall-clock and CPU-time limit in seconds")
    p.add_argument("--mem-limit", type=positive_number, default=None, metavar="MB",
                   help="memory limit of the solver's whole process tree, in MB")
    p.add_argument("--seed", type=nonnegative_int, default=0, help="solver seed (0: the solver's default)")
    p.add_argument("--no-check", dest="check", action="store_false", help="do not check a SAT model")
    p.add_argument("--workdir", default=None, metavar="DIR",
                   help="keep the solver's output files here (default: a temporary folder)")
    p.add_argument("--json", action="store_true", help="print the run record as one JSON object")
    p.set_defaults(func=run)


def print_competition(result: SolverResult) -> None:
    """The result as a solver would print it, with pomsat's figures as comments."""
    # every c line stays one line: a solver's message or version must not add an s or v line
    print(f"c pomsat run: solver {one_line(result.solver)} {one_line(result.version or '')}".rstrip())
    print(f"c status {result.status}  wall {result.wall_s:.3f} s  cpu {result.cpu_s:.3f} s  "
          f"peak {result.peak_rss_mb:.1f} MB")
    if result.message:
        print(f"c {one_line(result.message)}")
    if result.status == SAT:
        print(f"c model checked: {'yes' if result.model_checked else 'no'}")
    print(f"s {_S_LINE.get(result.status, 'UNKNOWN')}")
    if result.status == SAT and result.assignment is not None:
        line = ["v"]
        width = 1
        for lit in result.assignment:
            text = str(lit)
            if width + 1 + len(text) > 78:
                print(" ".join(line))
                line, width = ["v"], 1
            line.append(text)
            width += 1 + len(text)
        line.append("0")
        print(" ".join(line))


def check_cnf_header(path: str) -> None:
    """A file without a ``p cnf`` header is bad input (one line naming the file and line, exit 2),
    not a solver ERROR with ``s UNKNOWN`` and exit 0 (``pomsat run README.md`` is bad input)."""
    if not Path(path).is_file():
        raise UsageError(f"{path}: no such CNF file")
    try:
        read_header(path)
    except ValueError as exc:  # names the file and line
        raise UsageError(f"{one_line(exc)} (not a DIMACS CNF)") from None
    except (OSError, EOFError) as exc:  # unreadable, or a broken .gz/.xz
        raise UsageError(f"{path}: cannot read the CNF: {getattr(exc, 'strerror', None) or exc}") from None


def run(args: argparse.Namespace) -> int:
    entry = load_registry(args.solvers).get(args.solver)
    limits = Limits.of(args.time_limit, args.mem_limit)
    check_cnf_header(args.cnf)
    if args.workdir:
        output_folder("--workdir", args.workdir)
    with tempfile.TemporaryDirectory(prefix="pomsat-run-") as tmp:
        workdir = Path(args.workdir) if args.workdir else Path(tmp)
        result = run_solver(entry, args.cnf, limits, workdir, seed=args.seed, check=args.check)
    if args.json:
        record = result.as_dict()
        record["cnf"] = args.cnf
        print(json.dumps(record, indent=2))
    else:
        print_competition(result)
    return for_status(result.status)  # 10 / 20 / 0, as a competition solver exits
