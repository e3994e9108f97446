"""Throughput and peak memory of `pomsat compile` (a benchmark, not a test).

For each instance the three encodings are compiled REPS times, each in a fresh process (so peak
RSS is that compile's own, read from wait4), and the median wall time, clauses per second and
peak RSS are reported, with the paper encoding as the baseline measured in the same run.

    python benchmarks/compile_throughput.py [--reps 3] [--out results/compile-throughput/compile-throughput]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import provenance, write_outputs  # benchmarks/_common.py, beside this script

#: (model spec, class options, k for the k-dependent encodings): the largest instance of each
#: family at the paper's parameters
INSTANCES = [
    # the paper's mu = 1 run of HW9 (its mu = 2 paper encoding at k = 50 is about 300M clauses)
    ("hallway:HW9", ["--strategy", "fsc", "--memory", "1", "--controller", "paper"], 50, ("paper", "layered", "rank")),
    # rank at mu = 5 would write about 400M clauses (8 GB): measured at RS9 and HW9 instead
    ("escape:12", ["--strategy", "fsc", "--memory", "5", "--controller", "paper"], 2, ("paper", "layered")),
    ("rocksample:9", ["--strategy", "fsc", "--memory", "2", "--controller", "paper"], 8, ("paper", "layered", "rank")),
]


def one_run(spec: str, opts: list[str], encoding: str, k: int, tmp: Path) -> dict:
    out = tmp / "bench.cnf"
    argv = [sys.executable, "-m", "pomsat", "compile", spec, "-o", str(out), "--encoding", encoding, "--json", *opts]
    if encoding != "rank":
        argv += ["--k", str(k)]
    start = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    stdout, stderr = proc.stdout.read(), proc.stderr.read()  # type: ignore[union-attr]
    if status != 0:
        raise RuntimeError(f"{' '.join(argv)} failed: {stderr.decode()[-2000:]}")
    summary = json.loads(stdout)
    size = out.stat().st_size
    out.unlink()
    return {"wall_s": wall, "compile_s": summary["compile_s"], "load_s": summary["load_s"],
            "clauses": summary["clauses"], "variables": summary["variables"],
            "peak_rss_mb": usage.ru_maxrss / 1024, "bytes": size}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--out", default="results/compile-throughput/compile-throughput")
    ap.add_argument("--only", default=None, help="substring of the model spec")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for spec, opts, k, encodings in INSTANCES:
            if args.only and args.only not in spec:
                continue
            for enc in encodings:
                runs = [one_run(spec, opts, enc, k, Path(tmp)) for _ in range(args.reps)]
                med = lambda key, runs=runs: statistics.median(r[key] for r in runs)  # noqa: E731
                row = {"instance": spec, "class": " ".join(opts), "encoding": enc, "k": None if enc == "rank" else k,
                       "variables": runs[0]["variables"], "clauses": runs[0]["clauses"],
                       "compile_s": med("compile_s"), "wall_s": med("wall_s"), "load_s": med("load_s"),
                       "clauses_per_s": runs[0]["clauses"] / med("compile_s"), "peak_rss_mb": med("peak_rss_mb"),
                       "cnf_mb": runs[0]["bytes"] / 2**20, "reps": args.reps}
                rows.append(row)
                print(json.dumps(row), flush=True)
    for row in rows:
        base = next(r for r in rows if r["instance"] == row["instance"] and r["encoding"] == "paper")
        row["clauses_vs_paper"] = row["clauses"] / base["clauses"]
    meta = provenance("compile_throughput.py")
    lines = ["# Compile throughput\n", f"Command: `{meta['command']}`  ", f"Machine: {meta['machine']}, {meta['date']}  ",
             f"Medians of {args.reps} runs, each compile in a fresh process; peak RSS from wait4.\n",
             "| instance | encoding | k | variables | clauses | clauses / paper | compile s | clauses/s | peak RSS MB | CNF MB |",
             "|---|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['instance']} | {r['encoding']} | {r['k'] if r['k'] is not None else '-'} | {r['variables']:,} | "
                     f"{r['clauses']:,} | {r['clauses_vs_paper']:.2f} | {r['compile_s']:.2f} | {r['clauses_per_s']:,.0f} | "
                     f"{r['peak_rss_mb']:.0f} | {r['cnf_mb']:.0f} |")
    write_outputs(args.out, {"meta": meta, "rows": rows}, lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
