"""Loading and compiling a big native model (a benchmark, not a test).

It exists because loading a 10 MB JSON model used to take longer than compiling its CNF. The
script writes a seeded random POMDP in the native format (60,000 states, 3 actions, 2 successors
each: 360,000 transitions; probabilities mix ``p/q`` strings, integers and decimals), then measures,
each in a fresh process, REPS times:

* ``load``: ``compiler.load.load_model`` alone (CPU and wall time, peak RSS: the process's VmHWM);
* ``compile``: ``pomsat compile MODEL -o X.cnf --json`` end to end (wall, clauses/s, peak RSS).

With ``--baseline REF`` the same measurements are taken with the code of git revision REF (checked
out into a temporary worktree and put first on ``PYTHONPATH``) in the same run, so before and
after share the machine's load.

    python benchmarks/big_model.py [--reps 3] [--baseline main] [--out results/big-model]
    python benchmarks/big_model.py --write-only big.json   # just the model file
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import random
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import checkouts  # benchmarks/checkouts.py, beside this script

ROOT = checkouts.ROOT


def write_model(path: Path, states: int = 60_000, actions: int = 3, seed: int = 1, fmt: str = "json") -> None:
    """A random POMDP: successors are the next state in a ring and one random state."""
    rng = random.Random(seed)
    names = [f"s{i}" for i in range(states)]
    acts = [f"a{j}" for j in range(actions)]
    targets = names[:: states // 60]
    num_obs = max(1, states // 100)
    probs = [("1/3", "2/3"), ("1/2", "1/2"), (0.25, 0.75), ("0.1", "0.9"), (1, 0)]
    trans: dict[str, dict[str, dict[str, object]]] = {}
    for i, s in enumerate(names):
        row: dict[str, dict[str, object]] = {}
        for j, a in enumerate(acts):
            t1 = names[(i + 1 + j) % states]
            t2 = names[rng.randrange(states)]
            while t2 == t1:
                t2 = names[rng.randrange(states)]
            p1, p2 = probs[rng.randrange(len(probs))]
            row[a] = {t1: p1, t2: p2}
        trans[s] = row
    data = {
        "name": f"random{states}",
        "states": names,
        "actions": acts,
        "initial": names[states // 2],
        "targets": targets,
        "observations": {s: f"o{rng.randrange(num_obs)}" for s in names},
        "transitions": trans,
    }
    if fmt == "json":  # one line per state's transitions, as a person or an exporter writes them
        head = {k: v for k, v in data.items() if k != "transitions"}
        with path.open("w") as fh:
            fh.write(json.dumps(head)[:-1] + ',\n "transitions": {\n')
            fh.write(",\n".join(f"  {json.dumps(s)}: {json.dumps(row)}" for s, row in trans.items()))
            fh.write("\n }\n}\n")
    else:
        import yaml

        path.write_text(yaml.safe_dump(data, default_flow_style=None, width=200))


_LOAD = (
    "import sys, time, json; from pomsat.compiler.load import load_model; "
    "t = time.perf_counter(); c = time.process_time(); m = load_model(sys.argv[1]); c = time.process_time() - c; "
    "import pomsat.compiler.formats.native as nat; "
    "print(json.dumps({'load_s': time.perf_counter() - t, 'load_call_cpu_s': c, 'states': m.num_states, "
    "'code': nat.__file__, "
    "'transitions': sum(len(r) for row in m.trans for r in row.values()), "
    "'hwm_mb': int(open('/proc/self/status').read().split('VmHWM:')[1].split()[0]) / 1024}))"
)


def _run_rusage(argv: list[str], env: dict[str, str]) -> tuple[dict, float, float]:
    """Run to completion, reading peak RSS of that child alone from wait4."""
    start = time.perf_counter()
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        proc = subprocess.Popen(argv, stdout=out, stderr=err, env=env, cwd=checkouts.NEUTRAL_CWD)
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
        wall = time.perf_counter() - start
        out.seek(0)
        err.seek(0)
        if proc.returncode != 0:
            raise RuntimeError(f"{' '.join(argv)} failed: {err.read().decode()[-2000:]}")
        summary = json.loads(out.read())
        summary["cpu_s"] = usage.ru_utime + usage.ru_stime
        return summary, wall, usage.ru_maxrss / 1024


def measure(model: Path, code: Path, reps: int, tmp: Path, label: str, compile_args: list[str],
            compile_reps: int) -> dict:
    env = checkouts.env_for(code)
    loads, compiles = [], []
    for _ in range(reps):
        summary, wall, rss = _run_rusage([sys.executable, "-c", _LOAD, str(model)], env)
        loads.append({"wall_s": wall, "load_s": summary["load_s"], "cpu_s": summary["cpu_s"], "maxrss_mb": rss,
                      "peak_rss_mb": summary["hwm_mb"],
                      "load_call_cpu_s": summary["load_call_cpu_s"],
                      "code": summary["code"]})
        if len(compiles) >= compile_reps:
            print(label, loads[-1], flush=True)
            continue
        cnf = tmp / f"{label}.cnf"
        argv = [sys.executable, "-m", "pomsat", "compile", str(model), "-o", str(cnf), "--json", *compile_args]
        summary, wall, rss = _run_rusage(argv, env)
        cnf.unlink()
        compiles.append({"wall_s": wall, "cpu_s": summary["cpu_s"], "clauses": summary["clauses"], "peak_rss_mb": rss,
                         "load_s": summary.get("load_s"), "compile_s": summary.get("compile_s")})
        print(label, loads[-1], compiles[-1], flush=True)
    med = lambda rows, key: statistics.median(r[key] for r in rows)  # noqa: E731
    out = {
        "code": label,
        "load_s": med(loads, "load_s"),
        "load_wall_s": med(loads, "wall_s"),
        "load_cpu_s": med(loads, "cpu_s"),
        "load_call_cpu_s": med(loads, "load_call_cpu_s"),
        "load_peak_rss_mb": med(loads, "peak_rss_mb"),
        "load_maxrss_mb": med(loads, "maxrss_mb"),
        "runs": {"load": loads, "compile": compiles},
    }
    if compiles:  # --compile-reps 0: loads only
        clauses = compiles[0]["clauses"]
        out.update({
            "compile_cpu_s": med(compiles, "cpu_s"),
            "clauses_per_cpu_s_end_to_end": clauses / med(compiles, "cpu_s"),
            "compile_wall_s": med(compiles, "wall_s"),
            "compile_peak_rss_mb": med(compiles, "peak_rss_mb"),
            "clauses": clauses,
            "clauses_per_s_end_to_end": clauses / med(compiles, "wall_s"),
        })
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--states", type=int, default=60_000)
    ap.add_argument("--baseline", default=None, help="git revision measured in the same run as the baseline")
    ap.add_argument("--out", default="results/speed/big-model")
    ap.add_argument("--write-only", default=None, metavar="FILE", help="write the model file and stop")
    ap.add_argument("--compile-args", default="", help="extra arguments of pomsat compile")
    ap.add_argument("--compile-reps", type=int, default=None, help="compile runs (default: --reps)")
    args = ap.parse_args()
    if args.write_only:
        path = Path(args.write_only)
        write_model(path, args.states, fmt="yaml" if path.suffix in (".yaml", ".yml") else "json")
        return 0
    compile_args = args.compile_args.split()
    if args.compile_reps is None:
        args.compile_reps = args.reps
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        model = tmp / "big.json"
        # written by a child: the model's dicts would stay in this process's heap, and a child's
        # wait4 peak counts the copy of this process it was before exec
        subprocess.run([sys.executable, __file__, "--write-only", str(model), "--states", str(args.states)],
                       check=True)
        size_mb = model.stat().st_size / 2**20
        rows = []
        tree = None
        try:
            if args.baseline:
                tree = checkouts.checkout(args.baseline, tmp / "baseline")
                rows.append(measure(model, checkouts.import_path(tree, tmp / "baseline-path"), args.reps, tmp,
                                    f"baseline {checkouts.short_sha(args.baseline)}", compile_args,
                                    args.compile_reps))
            rows.append(measure(model, checkouts.import_path(ROOT, tmp / "this-path"), args.reps, tmp,
                                "this checkout", compile_args, args.compile_reps))
        finally:
            if tree is not None:
                checkouts.remove(tree)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = {"command": "python benchmarks/big_model.py " + " ".join(sys.argv[1:]),
            "machine": f"{platform.node()} {platform.machine()} {os.cpu_count()} cores, Python {platform.python_version()}",
            "date": time.strftime("%Y-%m-%d %H:%M:%S"), "model_mb": size_mb, "states": args.states}
    Path(str(out) + ".json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))
    lines = [
        "# Loading and compiling a big native JSON model\n",
        f"Command: `{meta['command']}`  ",
        f"Machine: {meta['machine']}, {meta['date']} (shared with other jobs: noisy)  ",
        f"Model: {args.states:,} states, {args.states * 6:,} transitions, {size_mb:.1f} MB JSON. "
        f"Medians of {args.reps} loads and {args.compile_reps} compiles, each in a fresh process; CPU time (user + system) "
        "of that process from wait4 (the machine is shared: wall times are noisy, CPU times less so); "
        "load_model CPU: the call alone (process_time), without starting Python and importing pomsat; load peak RSS: "
        "the loading process's VmHWM after it loaded (wait4's ru_maxrss beside it also counts the copy of the benchmark "
        "the child was before exec); compile peak RSS: wait4's ru_maxrss.\n",
        "| code | load_model CPU s | load process CPU s | load wall s | load peak RSS MB | RSS / file | wait4 maxrss MB "
        "| compile end-to-end CPU s | wall s | clauses | clauses per CPU s end to end | compile peak RSS MB |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        comp = (f"{r['compile_cpu_s']:.2f} | {r['compile_wall_s']:.2f} | {r['clauses']:,} | "
                f"{r['clauses_per_cpu_s_end_to_end']:,.0f} | {r['compile_peak_rss_mb']:.0f} |") if "clauses" in r else \
            "- | - | - | - | - |"
        lines.append(
            f"| {r['code']} | {r['load_call_cpu_s']:.2f} | {r['load_cpu_s']:.2f} | {r['load_wall_s']:.2f} | "
            f"{r['load_peak_rss_mb']:.0f} | {r['load_peak_rss_mb'] / size_mb:.1f} | {r['load_maxrss_mb']:.0f} | " + comp
        )
    Path(str(out) + ".md").write_text("\n".join(lines) + "\n")
    print(f"wrote {out}.md and {out}.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
