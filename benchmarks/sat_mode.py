"""kissat's ``--sat`` for the k race's larger bound (registry key ``sat_args``) against the race
without it (a user registry that empties kissat's ``sat_args``): whole ``pomsat solve`` processes
of the class-flag path, wall and CPU (``wait4``), interleaved repetitions, medians.

    python benchmarks/sat_mode.py --reps 3 --instances HW1,HW2,HW5 --out results/speed/sat-mode
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
from pathlib import Path

from race import CLASS, measure  # benchmarks/race.py: the same whole-process measurement


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--reps", type=int, default=3)
    p.add_argument("--instances", default="HW1,HW2,HW5")
    p.add_argument("--out", default="results/speed/sat-mode")
    args = p.parse_args()
    plain = Path(tempfile.mkdtemp(prefix="pomsat-bench-")) / "no-sat-args.yaml"
    plain.write_text("solvers:\n  kissat:\n    sat_args: []\n")
    runs: list[dict[str, object]] = []
    for name in args.instances.split(","):
        base = [sys.executable, "-m", "pomsat", "solve", f"hallway:{name}", *CLASS, "--json"]
        configs = {"race, --sat on the larger bound (default)": base,
                   "race, no --sat (before)": base + ["--solvers", str(plain)]}
        for rep in range(args.reps):
            for label, argv in configs.items():
                run = {"instance": name, "config": label, "rep": rep, "command": " ".join(["python", *argv[1:]]),
                       "load": os.getloadavg()[0], **measure(argv)}
                runs.append(run)
                print(json.dumps({k: v for k, v in run.items() if k != "attempts"}), flush=True)
                Path(args.out + ".json").write_text(json.dumps(runs, indent=1))
    print("| instance | configuration | n | wall s | CPU s | k=2k0 solver CPU s | answers |")
    print("|---|---|---:|---:|---:|---:|---|")
    for name in args.instances.split(","):
        for label in dict.fromkeys(r["config"] for r in runs):
            sel = [r for r in runs if r["instance"] == name and r["config"] == label]
            big = [max((a for a in r["attempts"] or []), key=lambda a: a["k"] or 0)["cpu_s"] for r in sel]
            print(f"| {name} | {label} | {len(sel)} | {statistics.median(r['wall_s'] for r in sel):.2f} | "
                  f"{statistics.median(r['cpu_s'] for r in sel):.2f} | {statistics.median(big):.2f} | "
                  f"{sorted({str(r['answer']) for r in sel})} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
