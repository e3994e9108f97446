"""The solver side of incremental solving, in process: python-sat's solver CPU on one Hallway
question (μ = 2, paper controller, layered) at the schedule's two bounds k0 and 2·k0, each
configuration REPS times, interleaved, medians (``time.process_time`` of this process around
the adding of the clauses and around ``solve``).

* ``fresh k``: a new solver gets the CNF of bound k alone;
* ``incremental``: one solver gets k0 and solves it, then only 2·k0's new clauses (the k0
  final clauses switched off) — the feed of ``runners/solve/incremental.py``;
* ``encoder ids``: the same, the variables as the encoder numbers them (no dense renumbering).

    python benchmarks/incremental_levers.py --spec hallway:HW5 --ks 25,50 --reps 3 --out results/speed/incremental-levers
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from pomsat.compiler.encodings import make_encoding
from pomsat.compiler.load import load_model
from pomsat.compiler.preprocess import preprocess
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.runners.solve.incremental import Renumbering, SolverFeed


class EncoderIds(Renumbering):
    """No renumbering: the solver sees the encoder's ids (activation literals above them)."""

    def __init__(self, top: int) -> None:
        super().__init__()
        self.top = top

    def apply(self, lits: np.ndarray) -> np.ndarray:
        return lits


def feed(solver: Any, fd: SolverFeed, enc: Any) -> float:
    c0 = time.process_time()
    fd.start()
    enc.emit_permanent(fd)
    fd.begin_final()
    enc.emit_final(fd)
    return time.process_time() - c0


def solve(solver: Any, fd: SolverFeed) -> tuple[float, bool | None]:
    c0 = time.process_time()
    answer = solver.solve(assumptions=[fd.act])
    return time.process_time() - c0, answer


def run(config: str, spec: Any, ks: list[int], solver_name: str) -> dict[str, Any]:
    from pysat.solvers import Solver

    pomdp, pre, cls = spec
    out: dict[str, Any] = {"config": config, "solver": solver_name}
    encs = {k: make_encoding("layered", pomdp, cls, pre, k) for k in ks}
    if config.startswith("fresh"):
        k = int(config.split()[1])
        with Solver(name=solver_name) as s:
            fd = SolverFeed(s, Renumbering())
            out["add_s"] = feed(s, fd, encs[k])
            out["solve_s"], out["answer"] = solve(s, fd)
        return out
    numbering = Renumbering() if config == "incremental" else EncoderIds(encs[max(ks)].pool.top + 1)
    with Solver(name=solver_name) as s:
        fd = SolverFeed(s, numbering)
        add = solve_s = 0.0
        answers = []
        for k in ks:
            if fd.act is not None:
                s.add_clause([-fd.act])
            add += feed(s, fd, encs[k])
            t, answer = solve(s, fd)
            solve_s += t
            answers.append(answer)
        out.update(add_s=add, solve_s=solve_s, answer=answers, variables=numbering.top)
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--spec", default="hallway:HW5")
    p.add_argument("--ks", default="25,50")
    p.add_argument("--reps", type=int, default=3)
    p.add_argument("--solvers", default="cadical195,glucose4")
    p.add_argument("--out", default="results/speed/incremental-levers")
    args = p.parse_args()
    ks = [int(x) for x in args.ks.split(",")]
    pomdp = load_model(args.spec)
    spec = (pomdp, preprocess(pomdp), StrategyClass("fsc", 2, "paper"))
    configs = [f"fresh {k}" for k in ks] + ["incremental", "incremental, encoder ids"]
    runs: list[dict[str, Any]] = []
    for rep in range(args.reps):
        for solver_name in args.solvers.split(","):
            for config in configs:
                r = {"spec": args.spec, "rep": rep, **run(config, spec, ks, solver_name)}
                r["total_s"] = r["add_s"] + r["solve_s"]
                runs.append(r)
                print(json.dumps(r), flush=True)
                Path(args.out + ".json").write_text(json.dumps(runs, indent=1))
    print("| solver | configuration | n | add CPU s | solve CPU s | total CPU s | answers |")
    print("|---|---|---:|---:|---:|---:|---|")
    for solver_name in args.solvers.split(","):
        for config in configs:
            sel = [r for r in runs if r["solver"] == solver_name and r["config"] == config]
            med = {key: statistics.median(r[key] for r in sel) for key in ("add_s", "solve_s", "total_s")}
            print(f"| {solver_name} | {config} | {len(sel)} | {med['add_s']:.2f} | {med['solve_s']:.2f} | "
                  f"{med['total_s']:.2f} | {sel[0]['answer']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
