"""Where a ``pomsat solve`` task's time goes, before and after (a benchmark, not a test).

Runs ``pomsat solve SPEC --strategy fsc --memory M --controller paper --json`` (the answer path a
user gets with only the class flags) in a fresh process, REPS times per instance, with this
checkout and, with ``--baseline REF``, with git revision REF in the same run (interleaved, so both
see the same machine load). Reported per instance (medians): the whole task's CPU time (the
pomsat process and its children, from wait4), the solver children's CPU time (the record's
``attempts``), the solver's share of the task, wall time, and the record's phase times.

CPU times are the measure: the machine is shared, and wall times there say more about the other
jobs than about pomsat.

    python benchmarks/answer_path.py [--reps 3] [--baseline REF] [--out results/answer-path] \\
        [--instances rocksample:RS7:2,escape:Escape6:5,hallway:HW2:2]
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

import checkouts  # benchmarks/checkouts.py, beside this script
from _common import provenance, write_outputs

DEFAULT = "rocksample:RS7:2,rocksample:RS9:2,escape:Escape6:5,hallway:HW2:2"


def one_run(spec: str, memory: int, env: dict[str, str], extra: list[str]) -> dict:
    argv = [sys.executable, "-m", "pomsat", "solve", spec, "--strategy", "fsc", "--memory", str(memory),
            "--controller", "paper", "--json", *extra]
    start = time.perf_counter()
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        proc = subprocess.Popen(argv, stdout=out, stderr=err, env=env, cwd=checkouts.NEUTRAL_CWD)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - start
        out.seek(0)
        err.seek(0)
        text = out.read()
        if os.waitstatus_to_exitcode(status) not in (0, 10, 20):
            raise RuntimeError(f"{' '.join(argv)} failed: {err.read().decode()[-2000:]}")
    rec = json.loads(text)
    solver_cpu = sum(a.get("cpu_s") or 0.0 for a in rec.get("attempts", []))
    task_cpu = usage.ru_utime + usage.ru_stime
    return {"answer": rec["answer"], "wall_s": wall, "task_cpu_s": task_cpu, "solver_cpu_s": solver_cpu,
            "solver_share": solver_cpu / task_cpu if task_cpu else None, "times": rec.get("times", {}),
            "attempts": [(a.get("k"), a.get("status")) for a in rec.get("attempts", [])]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--baseline", default=None, help="git revision measured in the same run")
    ap.add_argument("--instances", default=DEFAULT, help="comma-separated SPEC:MEMORY (e.g. rocksample:RS7:2)")
    ap.add_argument("--solve-args", default="", help="extra arguments of pomsat solve")
    ap.add_argument("--out", default="results/speed/answer-path")
    args = ap.parse_args()
    extra = args.solve_args.split()
    instances = []
    for item in args.instances.split(","):
        spec, _, mem = item.rpartition(":")
        instances.append((spec, int(mem)))
    rows = []
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        with checkouts.versions(tmp, args.baseline) as codes:
            for spec, mem in instances:
                runs = checkouts.interleaved(codes, args.reps, lambda env, spec=spec, mem=mem: one_run(spec, mem, env, extra),
                                             f"{spec} {mem}")
                for label, _ in codes:
                    rs = runs[label]
                    med = lambda key, rs=rs: statistics.median(r[key] for r in rs)  # noqa: E731
                    rows.append({"instance": spec, "memory": mem, "code": label,
                                 "answers": sorted({r["answer"] for r in rs}),
                                 "task_cpu_s": med("task_cpu_s"), "solver_cpu_s": med("solver_cpu_s"),
                                 "solver_share": med("solver_share"), "wall_s": med("wall_s"),
                                 "attempts": rs[0]["attempts"], "runs": rs})
    meta = provenance("answer_path.py")
    lines = ["# Where a solve task's time goes\n", f"Command: `{meta['command']}`  ",
             f"Machine: {meta['machine']}, {meta['date']}, load average {meta['load_average'][0]:.1f} "
             "(shared with other jobs: wall times are noisy, CPU times less so)  ",
             f"Medians of {args.reps} runs per version, interleaved, each a fresh `pomsat solve SPEC --strategy fsc "
             "--memory M --controller paper --json`; task CPU = the pomsat process and its children (wait4).\n",
             "| instance | μ | code | answer | attempts (k, status) | task CPU s | solver CPU s | solver share | wall s |",
             "|---|---:|---|---|---|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['instance']} | {r['memory']} | {r['code']} | {', '.join(r['answers'])} | {r['attempts']} | "
                     f"{r['task_cpu_s']:.2f} | {r['solver_cpu_s']:.2f} | {r['solver_share']:.0%} | {r['wall_s']:.1f} |")
    write_outputs(args.out, {"meta": meta, "rows": rows}, lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
