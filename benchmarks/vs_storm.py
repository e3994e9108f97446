"""pomsat beside Storm's iterative policy search (Junges, Jansen and Seshia, CAV 2021) on Storm's
gridworlds, on the same DRN files.

For each instance ``FAMILY:PRESET`` the DRN is written by ``pomsat generate``; then, one run after
the other (never two at once on the shared machine), each under the same wall limit:

* **storm**: `benchmarks/storm_search.py` (its own child process, killed
  at the limit; parsing, ``make_canonic``, preparation and search);
* **pomsat**: ``pomsat solve FILE.drn --target label:goal --avoid label:avoid --time-limit T
  --json``, the default answer path (``--strategy auto``), the whole process; ``T`` is the
  command's wall budget; the schedule answers with its first verified strategy and narrows it for
  at most twice what that answer took (docs/semantics.md), killed at the wall limit like Storm;
* **explicit**: ``pomsat explicit FILE.drn … --json``, the belief-support algorithm with its
  verified witness, the whole process;
* **minimize**: ``pomsat solve FILE.drn … --minimize --time-limit M --json`` (``--minimize-budget``,
  default 120 s): the smallest memory it finds, and whether it proves it minimal. The table's
  columns "default's memory" and "proven minimum" compare the default's memory with it.

``--budget 0`` runs the default path without ``--time-limit`` (its own 120 s budget, as a user
types it). ``--storm-csv CSV`` takes the Storm column from an earlier ``table.csv`` of the same
instances instead of running Storm again (its runs are the slow part; the table says so).

Every child runs with Python's bytecode cache allowed (``PYTHONDONTWRITEBYTECODE`` is dropped
from the environment, and one warm-up call of each tool writes the caches first), as an installed
package runs: stormpy's files come compiled from its wheel, and pomsat's should not be compiled
afresh in every timed process either.

Medians of ``--reps`` runs; a configuration whose first run hits the wall limit is run
``--timeout-reps`` times in all (default 1; the table says how many runs each median has).
Every row is checked for contradictions (Storm "yes" against a pomsat no-strategy, pomsat's
default path against the explicit algorithm); they are listed under the table, and the command
exits 1 if there is one. ``--before CSV``: an earlier ``table.csv``, whose pomsat column is shown
beside the new one; ``--ref REV --tools pomsat`` measures git revision REV's pomsat (a temporary
worktree first on the children's ``PYTHONPATH``, :mod:`checkouts`), which is how the "before"
column is measured on the same machine, in the same conditions; ``--rewrite`` only rewrites
``table.md`` and ``cactus.png`` from ``table.csv`` (e.g. with another ``--before``). Writes ``table.md``, ``table.csv`` and ``cactus.png`` under ``--out``
(default ``results/vs-storm``). stormpy is optional (the ``prism`` extra); without it the Storm
column says ``no stormpy``.

    python benchmarks/vs_storm.py --limit 60 --reps 3 --all
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from storm_search import TIMEOUT, storm_qualitative  # noqa: E402  (benchmarks/storm_search.py)

import checkouts  # noqa: E402  (benchmarks/checkouts.py)

#: the children's environment and folder when ``--ref`` measures another revision's pomsat
_CHILD: dict[str, object] = {"env": None, "cwd": None}

#: the CAV'21 parameters as far as we know them, smaller instances first
INSTANCES = ["obstacle:6", "obstacle:8", "intercept:5-1", "evade:4-1", "refuel:6-8", "rocks:4",
             "intercept:7-1", "evade:6-2", "avoid:5-2", "avoid:7-2"]
#: the families of Storm's gridworlds (``--all``: every preset of each)
FAMILIES = ("obstacle", "refuel", "rocks", "evade", "intercept", "avoid")
TOOLS = ("storm", "pomsat", "explicit", "minimize")
#: answers that say "a strategy wins" / "none wins", per tool
_YES = {"yes", "winning"}
_NO = {"no-strategy", "losing"}


def all_presets() -> list[str]:
    """Every preset of the six families, in the families' order.

    >>> all_presets()[:2], len(all_presets()) >= len(INSTANCES)
    (['obstacle:4', 'obstacle:5'], True)
    """
    import importlib  # noqa: PLC0415

    return [f"{fam}:{name}" for fam in FAMILIES
            for name in importlib.import_module(f"pomsat.compiler.families.{fam}").PRESETS]


def contradictions(row: dict[str, object]) -> list[str]:
    """What one row's answers contradict: only decided answers count (Storm's "no" proves nothing).

    >>> contradictions({"storm_answer": "yes", "pomsat_answer": "winning", "explicit_answer": "winning"})
    []
    >>> contradictions({"storm_answer": "yes", "pomsat_answer": "no-strategy", "explicit_answer": "winning"})
    ['Storm says yes, pomsat says no-strategy', 'pomsat says no-strategy, explicit says winning']
    """
    storm, pomsat, expl = (str(row.get(f"{t}_answer", "")) for t in TOOLS[:3])
    out = []
    if storm == "yes" and pomsat in _NO:
        out.append(f"Storm says yes, pomsat says {pomsat}")
    if storm == "yes" and expl in _NO:
        out.append(f"Storm says yes, explicit says {expl}")
    if (pomsat in _YES and expl in _NO) or (pomsat in _NO and expl in _YES):
        out.append(f"pomsat says {pomsat}, explicit says {expl}")
    if "/" in pomsat or "/" in expl:  # runs of one configuration disagreeing among themselves
        out.append(f"runs disagree: pomsat {pomsat}, explicit {expl}")
    return out


def minimum_cell(row: dict[str, object]) -> str:
    """The "proven minimum" cell: --minimize's memory if proven minimal, else "<= m" (or "-").

    >>> minimum_cell({"minimize_answer": "winning", "minimize_detail": "memory 2, minimal"})
    '2'
    >>> minimum_cell({"minimize_answer": "winning", "minimize_detail": "memory 5, first 0.2 s"})
    '<= 5'
    """
    if str(row.get("minimize_answer", "")) != "winning":
        return "-"
    mem = memory_of(str(row.get("minimize_detail", "")))
    if mem is None:
        return "-"
    return str(mem) if "minimal" in str(row.get("minimize_detail", "")) else f"<= {mem}"


def run_pomsat(cmd: list[str], limit: float) -> tuple[str, float, str]:
    """(answer, wall seconds, detail) of one pomsat process killed at ``limit``."""
    start = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env=_CHILD["env"], cwd=_CHILD["cwd"])  # type: ignore[arg-type]
    try:
        out, err = proc.communicate(timeout=limit)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return TIMEOUT, time.monotonic() - start, ""
    wall = time.monotonic() - start
    try:
        data = json.loads(out)
    except ValueError:
        return "error", wall, (err.strip().splitlines() or ["no output"])[-1]
    answer = data.get("answer", "error")
    if answer == "winning" and data.get("verified") is False:
        answer = "winning-unverified"
    mem = (data.get("class") or {}).get("memory")
    detail = f"memory {mem}" if mem and answer.startswith("winning") else ""
    if detail and data.get("memory_minimal"):
        detail += ", minimal"
    if data.get("first_answer_s") is not None:
        detail += f", first {data['first_answer_s']:.2f} s"
    return answer, wall, detail.lstrip(", ")


def memory_of(detail: str) -> int | None:
    """The memory in a pomsat detail cell ("memory 4, minimal, first 0.1 s" -> 4).

    >>> memory_of("memory 4, minimal, first 0.10 s"), memory_of("")
    (4, None)
    """
    for part in str(detail).split(","):
        words = part.split()
        if len(words) == 2 and words[0] == "memory" and words[1].isdigit():
            return int(words[1])
    return None


def one_run(tool: str, drn: Path, limit: float, budget: float, minimize_budget: float = 120.0
            ) -> tuple[str, float, str]:
    if tool == "storm":
        try:
            import stormpy  # noqa: F401, PLC0415
        except ImportError:
            return "no stormpy", 0.0, ""
        r = storm_qualitative(drn, limit)
        return r.answer, r.wall_s, r.detail
    common = [str(drn), "--target", "label:goal", "--avoid", "label:avoid", "--json"]
    if tool == "pomsat":
        budget_flag = ["--time-limit", str(budget)] if budget > 0 else []
        return run_pomsat([sys.executable, "-m", "pomsat", "solve", *common, *budget_flag], limit)
    if tool == "minimize":
        return run_pomsat([sys.executable, "-m", "pomsat", "solve", *common, "--minimize", "--time-limit",
                           str(minimize_budget)], minimize_budget + 30)
    return run_pomsat([sys.executable, "-m", "pomsat", "explicit", *common], limit)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--limit", type=float, default=60.0, help="wall limit of every run, seconds")
    ap.add_argument("--budget", type=float, default=10.0, help="pomsat solve's --time-limit, seconds")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--minimize-budget", type=float, default=120.0, help="--time-limit of the minimize column")
    ap.add_argument("--minimize-reps", type=int, default=1, help="runs of the minimize column")
    ap.add_argument("--storm-csv", default=None, metavar="CSV", help="take the Storm column from this table.csv")
    ap.add_argument("--minimize-csv", default=None, metavar="CSV", help="take the minimize column from this table.csv")
    ap.add_argument("--timeout-reps", type=int, default=1, help="runs of a configuration whose first run hit the limit")
    ap.add_argument("--all", action="store_true", help="every preset of the six families")
    ap.add_argument("--before", default=None, metavar="CSV", help="an earlier table.csv to show beside")
    ap.add_argument("--tools", default=",".join(TOOLS), help="which of storm,pomsat,explicit to run")
    ap.add_argument("--ref", default=None, metavar="REV", help="run git revision REV's pomsat (the before column)")
    ap.add_argument("--rewrite", action="store_true", help="only rewrite table.md and cactus.png from table.csv")
    ap.add_argument("--out", default=str(ROOT / "results" / "vs-storm"))
    ap.add_argument("instances", nargs="*")
    args = ap.parse_args(argv)
    args.instances = args.instances or (all_presets() if args.all else INSTANCES)
    before: dict[str, dict[str, str]] = {}
    if args.before:
        with open(args.before, newline="") as fh:
            before = {r["instance"]: r for r in csv.DictReader(fh)}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.rewrite:
        with (out / "table.csv").open(newline="") as fh:
            old_rows: list[dict[str, object]] = list(csv.DictReader(fh))
        for r in old_rows:
            prev = before.get(str(r["instance"]))
            r["before_answer"] = prev["pomsat_answer"] if prev else ""
            r["before_s"] = prev["pomsat_s"] if prev else ""
            r["before_detail"] = prev["pomsat_detail"] if prev else ""
        write(out, old_rows, args)
        return 0
    tools = [t for t in args.tools.split(",") if t]
    storm_rows: dict[str, dict[str, str]] = {}
    if args.storm_csv:
        with open(args.storm_csv, newline="") as fh:
            storm_rows = {r["instance"]: r for r in csv.DictReader(fh)}
    minimize_rows: dict[str, dict[str, str]] = {}
    if args.minimize_csv:
        with open(args.minimize_csv, newline="") as fh:
            minimize_rows = {r["instance"]: r for r in csv.DictReader(fh)}
    tree = None
    if args.ref:
        tmp = Path(tempfile.mkdtemp(prefix="vs-storm-ref-"))
        tree = checkouts.checkout(args.ref, tmp / "tree")
        _CHILD.update(env=checkouts.env_for(checkouts.import_path(tree, tmp / "path")), cwd=checkouts.NEUTRAL_CWD)
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)  # the children cache bytecode, as installed packages do
    warm_drn = Path(tempfile.mkdtemp(prefix="vs-storm-warm-")) / "warm.drn"
    subprocess.run([sys.executable, "-m", "pomsat", "generate", "obstacle:4", "-o", str(warm_drn)], check=True,
                   capture_output=True)
    model = [str(warm_drn), "--target", "label:goal", "--avoid", "label:avoid"]
    for warm in (["solve", *model, "-q"], ["solve", *model, "-q", "--strategy", "memoryless"], ["explicit", *model]):
        subprocess.run([sys.executable, "-m", "pomsat", *warm], check=True, capture_output=True)
    subprocess.run([sys.executable, "-c", "import stormpy.pomdp"], capture_output=True)
    drn_dir = Path(tempfile.mkdtemp(prefix="vs-storm-"))  # regenerated by pomsat generate, not kept
    rows: list[dict[str, object]] = []
    for spec in args.instances:
        drn = drn_dir / (spec.replace(":", "-") + ".drn")
        subprocess.run([sys.executable, "-m", "pomsat", "generate", spec, "-o", str(drn)], check=True,
                       capture_output=True)
        states = sum(1 for line in drn.open() if line.startswith("state "))
        row: dict[str, object] = {"instance": spec, "states": states}
        for tool in TOOLS:
            if tool == "storm" and spec in storm_rows:
                row.update({f"storm_{k}": storm_rows[spec][f"storm_{k}"] for k in ("answer", "s", "runs", "detail")})
                continue
            if tool == "minimize" and spec in minimize_rows:
                row.update({f"minimize_{k}": minimize_rows[spec].get(f"minimize_{k}", "")
                            for k in ("answer", "s", "runs", "detail")})
                continue
            if tool == "minimize" and (tool not in tools or not str(row.get("pomsat_answer", "")).startswith("winning")):
                row.update({"minimize_answer": "not run", "minimize_s": "", "minimize_runs": 0, "minimize_detail": ""})
                continue
            if tool not in tools:
                row.update({f"{tool}_answer": "not run", f"{tool}_s": "", f"{tool}_runs": 0, f"{tool}_detail": ""})
                continue
            answers, times, details = [], [], []
            for rep in range(args.minimize_reps if tool == "minimize" else args.reps):
                a, t, d = one_run(tool, drn, args.limit, args.budget, args.minimize_budget)
                answers.append(a), times.append(t), details.append(d)
                print(f"{spec} {tool} run {rep + 1}: {a} {t:.2f}s {d}", flush=True)
                if a == "no stormpy" or (a == TIMEOUT and rep + 1 >= args.timeout_reps and answers[0] == TIMEOUT):
                    break
            row[f"{tool}_answer"] = "/".join(sorted(set(answers)))
            row[f"{tool}_s"] = round(statistics.median(times), 2)
            row[f"{tool}_runs"] = len(times)
            row[f"{tool}_detail"] = details[-1]
        old = before.get(spec)
        row["before_answer"] = old["pomsat_answer"] if old else ""
        row["before_s"] = old["pomsat_s"] if old else ""
        row["before_detail"] = old["pomsat_detail"] if old else ""
        row["contradictions"] = "; ".join(contradictions(row))
        if row["contradictions"]:
            print(f"{spec}: CONTRADICTION: {row['contradictions']}", flush=True)
        rows.append(row)
        write(out, rows, args)
    if tree is not None:
        checkouts.remove(tree)
    return 1 if any(r["contradictions"] for r in rows) else 0


def write(out: Path, rows: list[dict[str, object]], args: argparse.Namespace) -> None:
    with (out / "table.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    cmd = (f"python benchmarks/vs_storm.py --limit {args.limit:g} --budget {args.budget:g} --reps {args.reps}"
           + (f" --timeout-reps {args.timeout_reps}" if args.timeout_reps != 1 else "")
           + (" --all" if args.all else "") + (f" --before {args.before}" if args.before else "")
           + (f" --ref {args.ref}" if args.ref else "") + (f" --tools {args.tools}" if args.tools != ",".join(TOOLS) else "")
           + (f" --minimize-budget {args.minimize_budget:g}" if args.minimize_budget != 120 else "")
           + (f" --storm-csv {args.storm_csv}" if args.storm_csv else "")
           + (f" --minimize-csv {args.minimize_csv}" if args.minimize_csv else ""))
    lines = [f"Command: `{cmd}` (wall limit {args.limit:g} s per run; medians of up to {args.reps} runs, "
             f"runs in brackets; a configuration whose first run hit the limit is run {args.timeout_reps} "
             "time(s) in all). The machine is shared (2 cores, other jobs running): the figures are noisy.", ""]
    if args.storm_csv:
        lines[0] += f" The Storm column is taken from `{args.storm_csv}` (an earlier run on this machine), not run again."
    if args.minimize_csv:
        lines[0] += f" The --minimize column is taken from `{args.minimize_csv}` (an earlier run), not run again."
    head = ("| instance | states | Storm | s | pomsat solve (default) | s | pomsat explicit | s "
            "| default's memory | proven minimum | --minimize s |")
    rule = "|---|---:|---|---:|---|---:|---|---:|---:|---:|---:|"
    if args.before:
        head += " default before | s |"
        rule += "---|---:|"
    lines += [head, rule]
    for r in rows:
        cells = [str(r["instance"]), str(r["states"])]
        for tool in TOOLS[:3]:
            detail = f" ({str(r[f'{tool}_detail']).lstrip(', ')})" if r[f"{tool}_detail"] else ""
            cells += [f"{r[f'{tool}_answer']}{detail}", f"{r[f'{tool}_s']} [{r[f'{tool}_runs']}]"]
        cells += [str(memory_of(str(r["pomsat_detail"])) or "-"), minimum_cell(r), str(r.get("minimize_s") or "-")]
        if args.before:
            detail = f" ({str(r['before_detail']).lstrip(', ')})" if r["before_detail"] else ""
            cells += [f"{r['before_answer']}{detail}" if r["before_answer"] else "-", str(r["before_s"] or "-")]
        lines.append("| " + " | ".join(cells) + " |")
    yes = [r for r in rows if r["storm_answer"] == "yes"]
    fast = [r for r in yes if r["pomsat_answer"] == "winning" and float(r["pomsat_s"]) <= float(r["storm_s"])]  # type: ignore[arg-type]
    if args.before:
        with_before = [r for r in yes if r["before_answer"]]
        fast_before = [r for r in yes if r["before_answer"] == "winning"
                       and float(r["before_s"]) <= float(r["storm_s"])]  # type: ignore[arg-type]
    bad = [f"{r['instance']}: {r['contradictions']}" for r in rows if r["contradictions"]]
    won = [r for r in rows if r["pomsat_answer"] == "winning" and str(r.get("minimize_answer", "")) == "winning"]
    same = [r for r in won if memory_of(str(r["pomsat_detail"])) is not None
            and memory_of(str(r["pomsat_detail"])) <= (memory_of(str(r["minimize_detail"])) or 0)]
    proven = [r for r in won if "minimal" in str(r["pomsat_detail"])]
    lines += ["", f"Storm says yes on {len(yes)} of {len(rows)} instances; pomsat's default path is winning "
              f"(verified) on {sum(r['pomsat_answer'] == 'winning' for r in yes)} of them and at least as fast "
              f"(median wall time) on {len(fast)} ({100 * len(fast) / max(1, len(yes)):.0f} %)"
              + (f"; before: {len(fast_before)} of the {len(with_before)} with a before figure "
                 f"({100 * len(fast_before) / max(1, len(with_before)):.0f} %)." if args.before else "."),
              "Contradictions between Storm, pomsat's default path and the explicit algorithm: "
              + ("; ".join(bad) if bad else "none.")]
    if won:
        lines += [f"Winning instances with a --minimize answer: {len(won)}; the default's memory is at most "
                  f"--minimize's on {len(same)} ({100 * len(same) / len(won):.0f} %), proven minimal by the "
                  f"default on {len(proven)} ({100 * len(proven) / len(won):.0f} %)."]
    (out / "table.md").write_text("\n".join(lines) + "\n")
    try:
        import matplotlib  # noqa: PLC0415
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt  # noqa: PLC0415
    except ImportError:
        return
    fig, ax = plt.subplots(figsize=(6, 4))
    for tool in TOOLS:
        solved = sorted(float(r[f"{tool}_s"]) for r in rows  # type: ignore[arg-type]
                        if str(r[f"{tool}_answer"]) in ("yes", "winning", "no-strategy", "losing"))
        ax.step(range(1, len(solved) + 1), solved, where="post", marker="o", label=tool)
    if args.before:
        solved = sorted(float(r["before_s"]) for r in rows  # type: ignore[arg-type]
                        if str(r["before_answer"]) in ("winning", "no-strategy"))
        ax.step(range(1, len(solved) + 1), solved, where="post", marker="x", linestyle=":", label="pomsat before")
    ax.set_xlabel("instances answered (Storm: yes; pomsat: winning or no-strategy)")
    ax.set_ylabel("wall seconds (median)")
    ax.set_yscale("log")
    ax.set_title(f"Storm's gridworlds, wall limit {args.limit:g} s (shared, noisy machine)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "cactus.png", dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
