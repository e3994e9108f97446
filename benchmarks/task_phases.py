"""Where a ``pomsat solve`` task's CPU time goes, phase by phase, before and after (a benchmark).

It exists because the solver's own time was well under half of a short task: the rest is
pomsat's Python (starting, importing, loading, compiling, reading the solver's model, decoding,
verifying, shrinking) and the run supervisors. Each run is a fresh process that runs
``pomsat solve SPEC --strategy fsc --memory M --controller paper --json`` through
:func:`pomsat.runners.cli.main.main`, with the phases' functions wrapped to add up the CPU time of
the thread that runs them (``time.thread_time``; the k race runs attempts in threads). A phase
called inside another counts for itself (the outer one is charged the rest), except that
everything inside shrinking (its verifier calls) counts as shrinking. Per run:

* ``main``: the pomsat process's CPU time; ``start``: before the command ran (the interpreter,
  imports, argument parsing); each phase; ``other``: the rest of the process;
* ``solver``: the CPU time of the solver runs that answered (the record's attempts, measured by
  the supervisors); ``race partner``: that of the runs the k race killed (the record's ``race``);
  ``supervisors``: the children's CPU time minus both;
* ``share``: solver / (main + children); ``share with partner``: (solver + race partner) / the same.

With ``--baseline REF`` git revision REF runs in the same loop (interleaved).

    python benchmarks/task_phases.py [--reps 3] [--baseline REF] [--out results/speed/task-phases] \\
        [--instances hallway:HW2:2,rocksample:RS7:2,escape:Escape6:5]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import checkouts  # benchmarks/checkouts.py, beside this script
from _common import provenance, write_outputs

DEFAULT = "hallway:HW2:2,rocksample:RS7:2,escape:Escape6:5"

#: (module, function, phase) wrapped in the measured process; missing ones are skipped
PHASES = (  # leaves first: a module importing ``from X import f`` must see f already wrapped
    ("pomsat.runners.solvers.conventions", "parse", "read the solver's output"),
    ("pomsat.compiler.cnfcheck", "check_model_detail", "check the model against the CNF"),
    ("pomsat.compiler.decode", "decode", "decode"),
    ("pomsat.compiler.strategy.verify", "verify", "verify"),
    ("pomsat.compiler.strategy.shrink", "shrink", "shrink"),
    ("pomsat.compiler.preprocess", "preprocess", "preprocess"),
    ("pomsat.compiler.load", "load_model", "load"),
    ("pomsat.compiler.compile", "compile_to_file", "compile"),
    ("pomsat.runners.solvers.run", "run_solver", "solver run (pomsat side)"),
)
ABSORBING = ("shrink",)

_CHILD = r'''
import importlib, json, os, resource, sys, threading, time
phases = json.loads(sys.argv[1]); absorbing = set(json.loads(sys.argv[2])); out_path = sys.argv[3]
totals = {}
local = threading.local()
lock = threading.Lock()
def wrap(fn, name):
    def wrapped(*a, **kw):
        stack = getattr(local, "stack", None)
        if stack is None:
            stack = local.stack = []
        if stack and stack[-1][0] in absorbing:
            return fn(*a, **kw)
        frame = [name, 0.0]
        stack.append(frame)
        t0 = time.thread_time()
        try:
            return fn(*a, **kw)
        finally:
            spent = time.thread_time() - t0
            stack.pop()
            if stack:
                stack[-1][1] += spent
            with lock:
                totals[name] = totals.get(name, 0.0) + spent - frame[1]
    wrapped.__wrapped__ = fn
    return wrapped
for mod, fn, name in phases:
    try:
        m = importlib.import_module(mod)
    except ImportError:
        continue
    if hasattr(m, fn):
        setattr(m, fn, wrap(getattr(m, fn), name))
from pomsat.runners.cli import main as cli
start = time.process_time()
code = 0
try:
    code = cli.main(sys.argv[4:])
finally:
    main_cpu = time.process_time()
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    with open(out_path, "w") as f:
        json.dump({"start": start, "main": main_cpu, "children": ch.ru_utime + ch.ru_stime, "phases": totals,
                   "code": code}, f)
sys.exit(code)
'''


def one_run(spec: str, memory: int, env: dict[str, str], tmp: Path) -> dict:
    stats = tmp / "phases.json"
    argv = [sys.executable, "-c", _CHILD, json.dumps([list(p) for p in PHASES]), json.dumps(ABSORBING), str(stats),
            "solve", spec, "--strategy", "fsc", "--memory", str(memory), "--controller", "paper", "--json"]
    start = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, env=env, cwd=checkouts.NEUTRAL_CWD)
    wall = time.perf_counter() - start
    if proc.returncode not in (0, 10, 20):
        raise RuntimeError(f"{spec} failed ({proc.returncode}): {proc.stderr.decode()[-2000:]}")
    rec = json.loads(proc.stdout)
    got = json.loads(stats.read_text())
    solver = sum(a.get("cpu_s") or 0.0 for a in rec.get("attempts", []))
    killed = sum(k.get("cpu_s") or 0.0 for r in rec.get("race") or [] for k in r.get("killed") or [])
    phases = {name: got["phases"].get(name, 0.0) for _, _, name in PHASES}
    measured = got["start"] + sum(phases.values())
    row = {"answer": rec["answer"], "wall_s": wall, "main_s": got["main"], "start_s": got["start"], **phases,
           "other_s": got["main"] - measured, "solver_s": solver, "partner_s": killed,
           "supervisors_s": got["children"] - solver - killed,
           "attempts": [(a.get("k"), a.get("status")) for a in rec.get("attempts", [])]}
    row["task_s"] = got["main"] + got["children"]
    row["share"] = solver / row["task_s"] if row["task_s"] else None
    row["share_all"] = (solver + killed) / row["task_s"] if row["task_s"] else None
    return row


COLUMNS = ["task_s", "solver_s", "share", "partner_s", "share_all", "start_s", *[name for _, _, name in PHASES],
           "other_s", "supervisors_s"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--baseline", default=None, help="git revision measured in the same run")
    ap.add_argument("--instances", default=DEFAULT, help="comma-separated SPEC:MEMORY")
    ap.add_argument("--out", default="results/speed/task-phases")
    args = ap.parse_args()
    instances = [(item.rpartition(":")[0], int(item.rpartition(":")[2])) for item in args.instances.split(",")]
    rows = []
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        with checkouts.versions(tmp, args.baseline) as codes:
            baseline_sha = checkouts.short_sha(args.baseline) if args.baseline else None
            for spec, mem in instances:
                runs = checkouts.interleaved(codes, args.reps, lambda env, spec=spec, mem=mem: one_run(spec, mem, env, tmp),
                                             f"{spec} {mem}")
                for label, _ in codes:
                    rs = runs[label]
                    med = {c: statistics.median(r[c] for r in rs) for c in COLUMNS}
                    rows.append({"instance": spec, "memory": mem, "code": label,
                                 "answers": sorted({r["answer"] for r in rs}), "attempts": rs[0]["attempts"],
                                 "wall_s": statistics.median(r["wall_s"] for r in rs), **med, "runs": rs})
    meta = provenance("task_phases.py", baseline=baseline_sha)
    head = ["instance", "μ", "code", "answer", "task CPU s", "solver s", "solver share", "race partner s",
            "share with partner", "start+imports",
            *[name for _, _, name in PHASES], "other (main)", "supervisors", "wall s"]
    lines = ["# Where a solve task's CPU time goes, phase by phase\n", f"Command: `{meta['command']}`  ",
             f"Machine: {meta['machine']}, {meta['date']}, load average {meta['load_average'][0]:.1f} "
             "(shared with other jobs: wall times are noisy, CPU times less so)  ",
             f"Medians of {args.reps} runs per version (each column its own median), interleaved, each a fresh "
             "`pomsat solve SPEC --strategy fsc --memory M --controller paper --json`; CPU seconds.\n",
             "| " + " | ".join(head) + " |", "|" + "---|" * 4 + "---:|" * (len(head) - 4)]
    for r in rows:
        cells = [r["instance"], str(r["memory"]), r["code"], ", ".join(r["answers"]), f"{r['task_s']:.2f}",
                 f"{r['solver_s']:.2f}", f"{r['share']:.0%}", f"{r['partner_s']:.2f}", f"{r['share_all']:.0%}",
                 f"{r['start_s']:.2f}",
                 *[f"{r[name]:.2f}" for _, _, name in PHASES], f"{r['other_s']:.2f}", f"{r['supervisors_s']:.2f}",
                 f"{r['wall_s']:.1f}"]
        lines.append("| " + " | ".join(cells) + " |")
    write_outputs(args.out, {"meta": meta, "rows": rows}, lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
