"""The belief-support algorithm before and after its rewrite, on the same instances in the same run.

*Before* is the first implementation (every reachable support, the whole (state, support) pair
graph, plain sets), kept as the tests' reference in ``tests/explicit_reference.py``; *after* is
``pomsat explicit SPEC --json`` (bitset supports, MDP-region pruning, lazy widening, witness
controller checked by the verifier). Each run is its own process under a wall limit; the figures
are medians over the runs, both of the algorithm's own time and of the whole command (model
generation, import, verification and printing included). The machine is shared: medians of
few runs on loaded cores, so read ratios, not milliseconds.

    python benchmarks/explicit_speed.py escape:8 hallway:HW1 --runs 3 --limit 300 \\
        --out results/explicit-speed/explicit_speed
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

from _common import command_line, median_or_none, write_outputs  # benchmarks/_common.py, beside this script

ROOT = Path(__file__).resolve().parent.parent

_BEFORE = """
import json, sys, time
sys.path.insert(0, {tests!r})
from explicit_reference import _fixpoint
from pomsat.compiler.load import load_model
p = load_model({spec!r})
t = time.perf_counter()
fp = _fixpoint(p)
won = all(fp.in_w[b] for b in fp.initial_ids)
print(json.dumps({{"answer": "winning" if won else "losing", "supports": len(fp.members),
                  "time_s": time.perf_counter() - t}}))
"""


def one_run(argv: list[str], limit: float) -> dict:
    """Run ``argv``; its JSON line plus the wall time, or ``timeout``."""
    start = time.monotonic()
    try:
        proc = subprocess.run(argv, capture_output=True, text=True, timeout=limit, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {"answer": "timeout", "wall_s": limit, "time_s": None}
    wall = time.monotonic() - start
    if proc.returncode != 0:
        return {"answer": "error", "wall_s": wall, "time_s": None, "stderr": proc.stderr[-300:]}
    data = json.loads(proc.stdout)
    return {"answer": data["answer"], "wall_s": wall, "time_s": data.get("time_s"),
            "supports": data.get("supports"), "memory": (data.get("class") or {}).get("memory"),
            "verified": data.get("verified")}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("specs", nargs="+", help="model specs or files")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--limit", type=float, default=300.0, help="wall limit per run, seconds")
    ap.add_argument("--before-runs", type=int, default=None, help="runs of the old algorithm (default --runs)")
    ap.add_argument("--out", default="results/explicit-speed/explicit_speed", help="writes OUT.json and OUT.md")
    args = ap.parse_args(argv)
    rows = []
    for spec in args.specs:
        before_argv = [sys.executable, "-c", _BEFORE.format(tests=str(ROOT / "tests"), spec=spec)]
        after_argv = [sys.executable, "-m", "pomsat", "explicit", spec, "--json"]
        row: dict = {"spec": spec}
        for name, cmd, runs in (("after", after_argv, args.runs),
                                ("before", before_argv, args.before_runs or args.runs)):
            results = [one_run(cmd, args.limit) for _ in range(runs)]
            row[name] = {"runs": results, "answers": sorted({r["answer"] for r in results}),
                         "median_time_s": median_or_none(r["time_s"] for r in results),
                         "median_wall_s": statistics.median(r["wall_s"] for r in results),
                         "timeouts": sum(r["answer"] == "timeout" for r in results)}
            print(spec, name, row[name]["answers"], row[name]["median_time_s"], row[name]["median_wall_s"],
                  file=sys.stderr, flush=True)
        rows.append(row)
    command = command_line("explicit_speed.py", argv)
    lines = [f"`{command}` (wall limit {args.limit:g} s per run; shared, loaded 2-core machine)", "",
             "| instance | before: answer | before: algorithm s | before: command s | after: answer | "
             "after: algorithm s | after: command s | witness memory | speed-up (algorithm) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        b, a = row["before"], row["after"]

        def fmt(part: dict, key: str) -> str:
            if part["timeouts"]:
                return f"> {args.limit:g} ({part['timeouts']}/{len(part['runs'])} timeouts)"
            v = part[key]
            return "-" if v is None else f"{v:.3f}"

        mem = sorted({r.get("memory") for r in a["runs"] if r.get("memory") is not None})
        if b["median_time_s"] and a["median_time_s"]:
            ratio = f"{b['median_time_s'] / a['median_time_s']:.0f}x"
        elif b["timeouts"] and a["median_time_s"]:
            ratio = f"> {args.limit / a['median_time_s']:.0f}x"
        else:
            ratio = "-"
        lines.append(f"| {row['spec']} | {'/'.join(b['answers'])} | {fmt(b, 'median_time_s')} | "
                     f"{fmt(b, 'median_wall_s')} | {'/'.join(a['answers'])} | {fmt(a, 'median_time_s')} | "
                     f"{fmt(a, 'median_wall_s')} | {', '.join(map(str, mem)) or '-'} | {ratio} |")
    write_outputs(args.out, {"command": command, "limit_s": args.limit, "rows": rows}, lines, quiet=True)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
