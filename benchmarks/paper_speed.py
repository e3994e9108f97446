"""The class-flag answer path against the paper's method, plain and in its strongest form.

For each of the paper's SAT questions (Hallway μ = 2, Escape μ = 4 and 5, RockSample μ = 2, at the
paper's k) three whole ``pomsat solve`` processes are timed:

* ``class flags``: ``pomsat solve SPEC --strategy fsc --memory MU --controller paper --json``,
  nothing else (what a user gets: kissat, the layered encoding, ``--k auto``, the k race on two
  cores, the cheap passes);
* ``paper, minisat``: the same plus ``--solver minisat --encoding paper --k K --no-prepass`` (the
  paper's configuration with the Debian minisat, which runs SatELite first; no memoryless pass);
* ``paper, minisat -no-pre``: ``--solver minisat-nopre --encoding paper --k K --no-prepass`` (the
  paper's method in its strongest form: it reproduces the paper's Hallway times).

Repetitions are interleaved (question by question, configuration by configuration), every run
under ``--time-limit``; wall time (monotonic clock around the process) and CPU time (user +
system of the process and all its children, ``wait4``). A question counts for a ratio only when
both configurations answered ``winning`` in their median run; a family's figure is the median of
its questions' ratios (median wall of the baseline ÷ median wall of the class flags).

    python benchmarks/paper_speed.py --reps 3 --plain-reps 1 --out results/speed/paper-speed
    python benchmarks/paper_speed.py --set extra --reps 3 --nopre-reps 1 --plain-reps 1 --append --out results/speed/paper-speed
    python benchmarks/paper_speed.py --report results/speed/paper-speed   # tables from the JSON only

``--only class,nopre`` runs some configurations only and ``--append`` adds to an existing JSON
(the tables read every run in it), so an expensive baseline need not be repeated in a later run;
each run records its start time, load average and the revision of the measured code.

The children run with Python's bytecode cache on (``PYTHONDONTWRITEBYTECODE`` removed from their
environment, as on a user's machine): where a session sets it, every process compiles pomsat's
sources again, about 0.1 s of each run here, which is not what a user waits for.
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

from incremental import solver_cpu  # benchmarks/incremental.py: the solver runs' CPU of a record
from race import measure  # benchmarks/race.py: one whole process, wall + CPU (wait4)

#: (family, instance, μ, the paper's k)
QUESTIONS = [
    *[("hallway", f"HW{i}", 2, k) for i, k in ((1, 14), (2, 16), (3, 18), (4, 22), (5, 30), (6, 35))],
    *[("escape", f"Escape{i}", 5, 2) for i in range(3, 10)],
    *[("escape", f"Escape{i}", 4, 8) for i in range(3, 8)],
    *[("rocksample", f"RS{i}", 2, 8) for i in range(4, 8)],
]
#: short key (for --only) → the configuration's name in the tables
#: the paper's larger questions (``--set extra``): the paper configurations run out of time or
#: memory on most of them, so their baselines are run once (``--nopre-reps 1``)
EXTRA = [
    *[("hallway", f"HW{i}", 2, k) for i, k in ((7, 40), (8, 45), (9, 50))],
    *[("escape", f"Escape{i}", 5, 2) for i in range(10, 13)],
    *[("escape", f"Escape{i}", 4, 8) for i in range(8, 10)],
    *[("rocksample", f"RS{i}", 2, 8) for i in range(8, 10)],
]
CONFIG_KEYS = {"class": "class flags", "minisat": "paper, minisat", "nopre": "paper, minisat -no-pre"}
CONFIGS = tuple(CONFIG_KEYS.values())
BASELINES = CONFIGS[1:]
#: the tables also give the median ratio over the questions whose baseline takes at least this long
LONG_S = 10.0


def argv_for(config: str, family: str, name: str, mu: int, k: int, time_limit: float) -> list[str]:
    base = [sys.executable, "-m", "pomsat", "solve", f"{family}:{name}", "--strategy", "fsc",
            "--memory", str(mu), "--controller", "paper", "--json", "--time-limit", str(time_limit)]
    # the paper's method alone: no memoryless pass before the μ-memory instance
    if config == "paper, minisat":
        return base + ["--solver", "minisat", "--encoding", "paper", "--k", str(k), "--no-prepass"]
    if config == "paper, minisat -no-pre":
        return base + ["--solver", "minisat-nopre", "--encoding", "paper", "--k", str(k), "--no-prepass"]
    return base


def revision() -> str:
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty"], capture_output=True, text=True,
                             cwd=Path(__file__).resolve().parent, check=True)
        return out.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def run_all(args: argparse.Namespace, out: Path) -> list[dict]:
    runs: list[dict] = json.loads(out.read_text()) if args.append and out.exists() else []
    configs = [name for key, name in CONFIG_KEYS.items() if not args.only or key in args.only]
    pool = {"base": QUESTIONS, "extra": EXTRA, "all": QUESTIONS + EXTRA}[args.set]
    questions = [q for q in QUESTIONS + EXTRA if f"{q[1]}:{q[2]}" in args.questions] if args.questions else pool
    rev = revision()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    subprocess.run([sys.executable, "-m", "pomsat", "solve", "rocksample:RS4", "--strategy", "fsc", "--memory", "2",
                    "--controller", "paper", "--json"], env=env, capture_output=True, check=False)  # warm the cache
    for rep in range(args.reps):
        for family, name, mu, k in questions:
            for config in configs:
                if config == "paper, minisat" and rep >= args.plain_reps:
                    continue
                if config == "paper, minisat -no-pre" and rep >= (args.reps if args.nopre_reps is None else args.nopre_reps):
                    continue
                argv = argv_for(config, family, name, mu, k, args.time_limit)
                run = {"family": family, "instance": name, "mu": mu, "paper_k": k, "config": config, "rep": rep,
                       "command": " ".join(["pomsat", *argv[3:]]), "revision": rev,
                       "started": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
                       "load": round(os.getloadavg()[0], 2), "bytecode_cache": True, **measure(argv, env)}
                runs.append(run)
                print(json.dumps({key: run[key] for key in ("instance", "mu", "config", "wall_s", "cpu_s", "answer")}),
                      flush=True)
                out.write_text(json.dumps(runs, indent=1))
    return runs


def _median_run(sel: list[dict]) -> dict:
    """The run of median wall time (the lower middle for an even count)."""
    ordered = sorted(sel, key=lambda r: r["wall_s"])
    return ordered[(len(ordered) - 1) // 2]


def tables(runs: list[dict]) -> str:
    keys = list(dict.fromkeys((r["family"], r["instance"], r["mu"]) for r in runs))
    cell: dict[tuple, dict] = {}
    lines = ["| family | instance | μ | configuration | n | answers | wall s (median) | CPU s (median) | solver share |",
             "|---|---|---:|---|---:|---|---:|---:|---:|"]
    for key in keys:
        for config in CONFIGS:
            sel = [r for r in runs if (r["family"], r["instance"], r["mu"]) == key and r["config"] == config]
            if not sel:
                continue
            med = _median_run(sel)
            wall = statistics.median(r["wall_s"] for r in sel)
            cpu = statistics.median(r["cpu_s"] for r in sel)
            shares = [solver_cpu(r) / r["cpu_s"] for r in sel if r["cpu_s"]]
            cell[(*key, config)] = {"wall": wall, "cpu": cpu, "answer": med["answer"]}
            answers = ", ".join(sorted({str(r["answer"]) for r in sel}))
            share = f"{statistics.median(shares):.0%}" if shares else ""
            lines.append(f"| {key[0]} | {key[1]} | {key[2]} | {config} | {len(sel)} | {answers} | {wall:.2f} | "
                         f"{cpu:.2f} | {share} |")
    lines += ["", "Ratios (baseline median ÷ class-flag median, wall / CPU) over the questions both answer "
              "`winning` (median run):", "",
              "| family | baseline | questions both decide | median wall ratio | median CPU ratio | min–max wall ratio |"
              f" median wall ratio where the baseline takes ≥ {LONG_S:.0f} s | not decided by the baseline |",
              "|---|---|---:|---:|---:|---|---|---|"]
    for family in dict.fromkeys(k[0] for k in keys):
        for base in BASELINES:
            wall_r, cpu_r, missing, long_r = [], [], [], []
            for key in (k for k in keys if k[0] == family):
                ours, theirs = cell.get((*key, "class flags")), cell.get((*key, base))
                if not ours or not theirs:
                    continue
                if ours["answer"] == "winning" and theirs["answer"] == "winning":
                    wall_r.append(theirs["wall"] / max(ours["wall"], 0.01))
                    cpu_r.append(theirs["cpu"] / max(ours["cpu"], 0.01))
                    if theirs["wall"] >= LONG_S:
                        long_r.append(wall_r[-1])
                elif ours["answer"] == "winning":
                    missing.append(f"{key[1]} μ={key[2]} ({theirs['answer']}, {theirs['wall']:.0f} s)")
            if not wall_r and not missing:
                continue
            span = f"{min(wall_r):.1f}×–{max(wall_r):.1f}×" if wall_r else ""
            med_w = f"**{statistics.median(wall_r):.1f}×**" if wall_r else "–"
            med_c = f"{statistics.median(cpu_r):.1f}×" if cpu_r else "–"
            med_l = f"{statistics.median(long_r):.1f}× ({len(long_r)})" if long_r else "–"
            lines.append(f"| {family} | {base} | {len(wall_r)} | {med_w} | {med_c} | {span} | {med_l} | "
                         f"{'; '.join(missing)} |")
    return "\n".join(lines) + "\n"


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--reps", type=int, default=3, help="repetitions of the class flags and of minisat -no-pre")
    p.add_argument("--plain-reps", type=int, default=1,
                   help="repetitions of plain minisat (it mostly runs to the time limit on Hallway)")
    p.add_argument("--nopre-reps", type=int, default=None, help="repetitions of minisat -no-pre (default: --reps)")
    p.add_argument("--set", choices=("base", "extra", "all"), default="base",
                   help="base: the questions the paper configuration decides in seconds; extra: the larger ones")
    p.add_argument("--time-limit", type=float, default=100.0, help="pomsat solve --time-limit of every run")
    p.add_argument("--only", type=lambda s: s.split(","), default=None, help="configurations to run: class, minisat, nopre (default: all three)")
    p.add_argument("--questions", type=lambda s: s.split(","), default=None, help="e.g. HW1:2,Escape6:5")
    p.add_argument("--append", action="store_true", help="add to the JSON of --out instead of replacing it")
    p.add_argument("--report", metavar="OUT", default=None, help="only write the tables of OUT.json")
    p.add_argument("--out", default="results/speed/paper-speed")
    args = p.parse_args()
    out = Path((args.report or args.out) + ".json")
    runs = json.loads(out.read_text()) if args.report else run_all(args, out)
    text = tables(runs)
    Path(out.with_suffix(".md")).write_text(
        "# The class-flag answer path against the paper's configuration\n\n"
        f"Command: `python benchmarks/paper_speed.py {' '.join(sys.argv[1:])}`; raw runs in "
        f"[{out.name}]({out.name}) (each with its command, revision, start time and load average).\n\n" + text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
