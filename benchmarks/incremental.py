"""Incremental python-sat solving of the k schedule against the current default (the k race with
kissat) and the paper configuration under ``minisat -no-pre``: whole ``pomsat solve`` processes,
wall and CPU (user + system of the process and its children, from ``wait4``), and the solver's
share (its CPU as the attempts record it, over the process's CPU), interleaved repetitions,
medians.

    python benchmarks/incremental.py --reps 3 --instances HW1:14,HW2:16,HW5:30 --out results/speed/incremental

``--ref REV`` measures the code of git revision REV (checked out into a temporary worktree and put
first on the children's ``PYTHONPATH``), so the code under test cannot change during the run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import checkouts  # benchmarks/checkouts.py: a revision's code for the measured children
from race import CLASS, measure  # benchmarks/race.py: the same whole-process measurement


def configurations(model: str, paper_k: int, paper: bool, solvers: list[str],
                   partners: list[str]) -> dict[str, list[str]]:
    base = [sys.executable, "-m", "pomsat", "solve", model, *CLASS, "--json"]
    out = {"class flags (default: race, kissat)": base}
    for solver in solvers:
        out[f"class flags, --solver {solver}"] = base + ["--solver", solver]
    for partner in partners:
        out[f"class flags, --partner {partner}"] = base + ["--partner", partner]
    if paper:
        out["paper config, minisat-nopre"] = base + ["--solver", "minisat-nopre", "--encoding", "paper",
                                                     "--k", str(paper_k)]
    return out


def solver_cpu(run: dict[str, object]) -> float:
    """The CPU the solver runs took as the attempts record it (killed race runs included)."""
    attempts = run.get("attempts") or []
    cpu = sum(float(a.get("cpu_s") or 0.0) for a in attempts)  # type: ignore[union-attr]
    for race in run.get("race") or []:  # type: ignore[union-attr]
        cpu += sum(float(k.get("cpu_s") or 0.0) for k in race.get("killed", []))
    return cpu


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--reps", type=int, default=3)
    p.add_argument("--instances", default="HW1:14,HW2:16,HW5:30", help="NAME:PAPER_K,...")
    p.add_argument("--solvers", default="pysat-cadical-inc,pysat-glucose-inc")
    p.add_argument("--partners", default="pysat-glucose-inc",
                   help="portfolio solvers to measure (pomsat solve --portfolio; passed by its older name "
                        "--partner, which every --ref revision takes)")
    p.add_argument("--ref", default=None, help="measure this git revision's code (default: the installed one)")
    p.add_argument("--out", default="results/speed/incremental")
    p.add_argument("--skip-paper", action="store_true", help="without the minisat-nopre paper configuration")
    args = p.parse_args()
    runs: list[dict[str, object]] = []
    out = Path(args.out + ".json").resolve()
    tmp = Path(tempfile.mkdtemp(prefix="pomsat-bench-"))
    if args.ref:
        tree = checkouts.checkout(args.ref, tmp / "tree")
        os.environ["PYTHONPATH"] = str(checkouts.import_path(tree, tmp / "path"))
        os.chdir(checkouts.NEUTRAL_CWD)
        revision = subprocess.run(["git", "-C", str(tree), "rev-parse", "--short", "HEAD"], capture_output=True,
                                  text=True).stdout.strip()
    else:
        revision = "installed"
    if out.exists():
        runs = json.loads(out.read_text())
    for item in args.instances.split(","):
        name, k = item.split(":")
        configs = configurations(f"hallway:{name}", int(k), not args.skip_paper,
                                 [x for x in args.solvers.split(",") if x], [x for x in args.partners.split(",") if x])
        for rep in range(args.reps):
            for label, argv in configs.items():
                run: dict[str, object] = {"instance": name, "config": label, "rep": rep, "revision": revision,
                                          "command": " ".join(["python", *argv[1:]]), "load": os.getloadavg()[0],
                                          **measure(argv)}
                run["solver_cpu_s"] = solver_cpu(run)
                runs.append(run)
                print(json.dumps({k_: v for k_, v in run.items() if k_ != "attempts"}), flush=True)
                out.write_text(json.dumps(runs, indent=1))
    print("| instance | configuration | n | wall s | CPU s | solver CPU s (share) | answers, k |")
    print("|---|---|---:|---:|---:|---:|---|")
    for name in dict.fromkeys(r["instance"] for r in runs):
        for label in dict.fromkeys(r["config"] for r in runs):
            sel = [r for r in runs if r["instance"] == name and r["config"] == label]
            if not sel:
                continue
            med = {key: statistics.median(float(r[key]) for r in sel) for key in ("wall_s", "cpu_s", "solver_cpu_s")}
            answers = sorted({f"{r['answer']} k={r['k']}" for r in sel})
            print(f"| {name} | {label} | {len(sel)} | {med['wall_s']:.2f} | {med['cpu_s']:.2f} | "
                  f"{med['solver_cpu_s']:.2f} ({100 * med['solver_cpu_s'] / med['cpu_s']:.0f} %) | {answers} |")
    if args.ref:
        checkouts.remove(tmp / "tree")
    return 0


if __name__ == "__main__":
    sys.exit(main())
