"""Proof-check time beside solve time for ``pomsat solve --certify`` (a benchmark, not a test).

For each UNSAT instance (a deterministic memoryless strategy where only randomisation wins, or
none at all), runs ``pomsat solve SPEC --deterministic --memory 1 --certify --json --solver S``
REPS times in a fresh process and reports medians of: the solver's wall time (``times.solve_s``),
the proof's size, dratify's check time inside its child (``times.check_s``, parse + check) and
the whole command's wall time. No baseline: without ``--certify`` the solve time is the same run's
``solve_s`` (the solver writing a text proof is included in it).

The machine is shared by several jobs: wall times are noisy; read the ratio, not the digits.

    python benchmarks/proof_check.py [--reps 3] [--solver kissat] [--time-limit 600] \\
        [--instances corridor:5,corridor:50,corridor:500] [--out results/proof-check]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path


def one(spec: str, solver: str, time_limit: float) -> dict:
    cmd = [sys.executable, "-m", "pomsat", "solve", spec, "--deterministic", "--memory", "1", "--certify",
           "--json", "-q", "--solver", solver, "--time-limit", str(time_limit)]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    out = json.loads(proc.stdout)
    proofs = out["certificate"]["proofs"]
    return {"answer": out["answer"], "certified": out["certified"], "clauses": out["cnf"]["clauses"],
            "solve_s": out["times"]["solve_s"], "check_s": out["times"].get("check_s"),
            "proof_bytes": sum(p["proof_bytes"] for p in proofs), "wall_s": wall, "command": " ".join(cmd[2:])}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--solver", default="kissat")
    ap.add_argument("--time-limit", type=float, default=600)
    ap.add_argument("--instances", default="corridor:5,corridor:50,corridor:500")
    ap.add_argument("--out", default="results/proof-check")
    args = ap.parse_args()
    rows = []
    for spec in args.instances.split(","):
        runs = [one(spec, args.solver, args.time_limit) for _ in range(args.reps)]
        med = {k: statistics.median(r[k] for r in runs if r[k] is not None)
               for k in ("solve_s", "check_s", "proof_bytes", "wall_s")}
        rows.append({"instance": spec, "answer": runs[0]["answer"], "certified": all(r["certified"] for r in runs),
                     "clauses": runs[0]["clauses"], **med, "runs": runs, "command": runs[0]["command"]})
        print(f"{spec}: {rows[-1]['answer']} certified={rows[-1]['certified']} solve {med['solve_s']:.3f}s "
              f"check {med['check_s']:.3f}s proof {med['proof_bytes']:.0f} B", flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    meta = {"machine": f"{platform.machine()}, {os.cpu_count()} CPUs (shared), Python {platform.python_version()}",
            "date": time.strftime("%Y-%m-%d"), "reps": args.reps, "solver": args.solver}
    (out / "proof_check.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=2) + "\n")
    lines = [f"# Proof-check time beside solve time ({args.solver}, dratify; medians of {args.reps} runs)", "",
             f"{meta['machine']}, {meta['date']}; the machine was shared with other jobs (noisy wall times).",
             f"Made by `python benchmarks/proof_check.py --reps {args.reps} --solver {args.solver} "
             f"--instances {args.instances}`.", "",
             "| instance | answer | certified | clauses | solve s | proof bytes | check s | check/solve | command |",
             "|---|---|---|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        ratio = r["check_s"] / r["solve_s"] if r["solve_s"] else float("nan")
        lines.append(f"| {r['instance']} | {r['answer']} | {r['certified']} | {r['clauses']} | {r['solve_s']:.3f} | "
                     f"{r['proof_bytes']:.0f} | {r['check_s']:.3f} | {ratio:.1f} | `{r['command']}` |")
    (out / "proof_check.md").write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
