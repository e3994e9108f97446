"""Executor overhead per run: pomsat's wall time minus the solver's own time, on a trivial CNF.

Prints medians over 30 runs (after 3 warm-up runs) of:
  * execute() wall time, the child's CPU time (wait4), and their difference (the overhead);
  * the same with a memory limit (RLIMIT_AS in the child) and a time limit;
  * a bare ``subprocess.run`` of the same command, for reference;
  * run_solver() (executor + output parsing + model check) minus the child's CPU time.
The target is an overhead under 50 ms. A benchmark, not a test:
``python benchmarks/executor_overhead.py [--solver NAME] [--runs N]``.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from pomsat.runners.process.executor import Limits, execute
from pomsat.runners.solvers.registry import load_registry
from pomsat.runners.solvers.run import run_solver


def median_ms(values: list[float]) -> float:
    return statistics.median(values) * 1000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--solver", default="kissat")
    parser.add_argument("--runs", type=int, default=30)
    args = parser.parse_args()
    entry = load_registry().get(args.solver)
    with tempfile.TemporaryDirectory(prefix="pomsat-overhead-") as tmp:
        work = Path(tmp)
        cnf = work / "trivial.cnf"
        cnf.write_text("p cnf 3 3\n1 2 0\n-1 3 0\n-2 -3 0\n")
        argv = entry.argv(cnf, work / "model.txt")
        print(f"solver {entry.name} {entry.version() or ''}: {' '.join(argv)}")
        for label, limits in (("no limits", Limits()), ("time+memory limits", Limits.of(60, 4000))):
            walls, cpus, overheads = [], [], []
            for i in range(args.runs + 3):
                start = time.perf_counter()
                out = execute(argv, limits, work, soft_signal=entry.soft_signal)
                wall = time.perf_counter() - start
                if i >= 3:
                    walls.append(wall)
                    cpus.append(out.cpu_s)
                    overheads.append(wall - out.cpu_s)
            print(f"execute, {label:18}: wall {median_ms(walls):6.2f} ms  child cpu {median_ms(cpus):6.2f} ms  "
                  f"overhead {median_ms(overheads):6.2f} ms (median of {args.runs})")
        bare = []
        for i in range(args.runs + 3):
            start = time.perf_counter()
            subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
            if i >= 3:
                bare.append(time.perf_counter() - start)
        print(f"bare subprocess.run       : wall {median_ms(bare):6.2f} ms")
        runs = []
        for i in range(args.runs + 3):
            start = time.perf_counter()
            result = run_solver(entry, cnf, Limits.of(60, 4000), work / "rs")
            if i >= 3:
                runs.append(time.perf_counter() - start - result.cpu_s)
        print(f"run_solver (parse+check)  : overhead {median_ms(runs):6.2f} ms  status {result.status}")


if __name__ == "__main__":
    main()
