"""The class-flag answer path with and without the k race, beside the paper configuration under
``minisat -no-pre``: whole ``pomsat solve`` processes, wall and CPU (user + system of the process
and its children, from ``wait4``), interleaved repetitions, medians.

    python benchmarks/race.py --reps 3 --instances HW1:14,HW2:16,HW5:30 --out results/speed/race
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

CLASS = ["--strategy", "fsc", "--memory", "2", "--controller", "paper"]


def configurations(model: str, paper_k: int, paper: bool = True) -> dict[str, list[str]]:
    base = [sys.executable, "-m", "pomsat", "solve", model, *CLASS, "--json"]
    out = {
        "class flags, no race (before)": base + ["--no-race"],
        "class flags, race (after)": base + ["--jobs", "2"],
    }
    if paper:
        out["paper config, minisat-nopre"] = base + ["--solver", "minisat-nopre", "--encoding", "paper", "--k", str(paper_k)]
    return out


def measure(argv: list[str], env: dict[str, str] | None = None) -> dict[str, object]:
    t0 = time.monotonic()
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env)
    out = proc.stdout.read() if proc.stdout else b""
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    wall = time.monotonic() - t0
    result = json.loads(out) if out else {}
    return {"wall_s": wall, "cpu_s": usage.ru_utime + usage.ru_stime, "answer": result.get("answer"),
            "k": result.get("k"), "race": result.get("race"), "returncode": proc.returncode,
            "times": result.get("times"), "attempts": result.get("attempts")}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--reps", type=int, default=3)
    p.add_argument("--instances", default="HW1:14,HW2:16,HW5:30", help="NAME:PAPER_K,...")
    p.add_argument("--out", default="results/speed/race")
    p.add_argument("--skip-paper", action="store_true", help="without the minisat-nopre paper configuration")
    args = p.parse_args()
    runs: list[dict[str, object]] = []
    out = Path(args.out + ".json")
    for item in args.instances.split(","):
        name, k = item.split(":")
        configs = configurations(f"hallway:{name}", int(k), paper=not args.skip_paper)
        for rep in range(args.reps):
            for label, argv in configs.items():
                run = {"instance": name, "config": label, "rep": rep, "command": " ".join(argv[1:]),
                       "load": os.getloadavg()[0], **measure(argv)}
                runs.append(run)
                print(json.dumps(run), flush=True)
                out.write_text(json.dumps(runs, indent=1))
    print("| instance | configuration | n | wall s (median) | CPU s (median) | answers |")
    print("|---|---|---:|---:|---:|---|")
    for name in dict.fromkeys(r["instance"] for r in runs):
        for label in dict.fromkeys(r["config"] for r in runs):
            sel = [r for r in runs if r["instance"] == name and r["config"] == label]
            print(f"| {name} | {label} | {len(sel)} | {statistics.median(r['wall_s'] for r in sel):.2f} | "
                  f"{statistics.median(r['cpu_s'] for r in sel):.2f} | {sorted({str(r['answer']) for r in sel})} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
