"""``pomsat solve`` without class options, before and after ``--strategy auto`` became its default.

*Before* is the old default, ``--strategy memoryless`` (layered encoding, deepening k): its
``no-strategy`` speaks of memoryless strategies only. *After* is the default now (the schedule of
``runners/solve/auto.py``): ``no-strategy`` means no strategy of any kind, ``winning`` comes with the
smallest strategy found and whether that size is proven minimal. Each run is its own process;
medians of the wall time over the runs. The machine is shared and loaded: read the answers and
the ratios, not the milliseconds.

    python benchmarks/auto_path.py examples/paper-m3.yaml corridor:500 hallway:HW1 --runs 3 \\
        --time-limit 60 --out results/auto-path/auto_path
"""

from __future__ import annotations

import argparse
import json
import shlex
import statistics
import subprocess
import sys
import time
from pathlib import Path

from _common import command_line, write_outputs  # benchmarks/_common.py, beside this script

ROOT = Path(__file__).resolve().parent.parent


def one_run(argv: list[str], limit: float) -> dict:
    start = time.monotonic()
    try:
        proc = subprocess.run(argv, capture_output=True, text=True, timeout=limit, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {"answer": "timeout", "wall_s": limit}
    wall = time.monotonic() - start
    if proc.returncode != 0:
        return {"answer": "error", "wall_s": wall, "stderr": proc.stderr[-300:]}
    d = json.loads(proc.stdout)
    cls = d["class"]
    label = "memoryless" if cls["kind"] == "memoryless" else f"fsc mu={cls['memory']}"
    return {"answer": d["answer"], "wall_s": wall, "class": label if d["answer"] == "winning" else "-",
            "minimal": d.get("memory_minimal"), "status": d.get("status"), "encoding": d.get("encoding")}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("models", nargs="+", help="model specs; 'FILE --target SPEC' as one quoted argument")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--time-limit", type=float, default=60.0, help="--time-limit of both configurations")
    ap.add_argument("--out", default="results/auto-path/auto_path")
    args = ap.parse_args(argv)
    configs = {"before (--strategy memoryless)": ["--strategy", "memoryless"], "after (default: auto)": []}
    rows = []
    for model in args.models:
        row: dict = {"model": model}
        for name, extra in configs.items():
            cmd = [sys.executable, "-m", "pomsat", "solve", *shlex.split(model), *extra, "--json",
                   "--time-limit", f"{args.time_limit:g}"]
            runs = [one_run(cmd, 3 * args.time_limit + 60) for _ in range(args.runs)]
            row[name] = {"runs": runs, "median_wall_s": statistics.median(r["wall_s"] for r in runs),
                         "answers": sorted({r["answer"] for r in runs}),
                         "classes": sorted({r.get("class", "-") for r in runs}),
                         "minimal": sorted({str(r.get("minimal")) for r in runs})}
            print(model, name, row[name]["answers"], row[name]["classes"], f"{row[name]['median_wall_s']:.2f}",
                  file=sys.stderr, flush=True)
        rows.append(row)
    command = command_line("auto_path.py", argv)
    lines = [f"`{command}` (medians of {args.runs} runs, wall time of the whole command; shared, loaded 2-core machine)",
             "", "| model | before: answer | before: class | before: s | after: answer | after: class | "
             "after: minimal | after: s |", "|---|---|---|---|---|---|---|---|"]
    for row in rows:
        b, a = row["before (--strategy memoryless)"], row["after (default: auto)"]
        lines.append(f"| {row['model']} | {'/'.join(b['answers'])} | {'/'.join(b['classes'])} | "
                     f"{b['median_wall_s']:.2f} | {'/'.join(a['answers'])} | {'/'.join(a['classes'])} | "
                     f"{'/'.join(a['minimal'])} | {a['median_wall_s']:.2f} |")
    write_outputs(args.out, {"command": command, "rows": rows}, lines, quiet=True)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
