"""The traps engine against the layered and rank encodings and the paper's configuration (a benchmark).

Each question (model, class) is asked with ``pomsat solve ... --json`` in a fresh process, once per
configuration and repetition, interleaved (every configuration of a question in turn, then the
next repetition), so that all see the same machine load; the paper's configuration
(``--encoding paper --solver minisat-nopre --k K``, the paper's k) is the baseline, in the same run.
Reported: median whole-process wall time (and CPU time, the process and its children) per
configuration, the answers (¹: one run), baseline / traps (wall), and the
traps search's iterations and learned clauses. A configuration whose first run reaches the time
limit is not repeated (its median would be the limit).

    python benchmarks/traps.py [--reps 3] [--time-limit 30] [--only hallway,escape,rocksample,grid] \\
        [--out results/traps] [--code REV]

``--code REV``: measure git revision REV, checked out into a temporary worktree and put first on
the children's ``PYTHONPATH`` (so that editing the working tree during a long run changes nothing).

Writes OUT/records.jsonl (one line per run, appended as it goes) and OUT/table.md.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: (group, spec, strategy flags, paper k or None) -- the paper's families at their SAT and UNSAT mu
#: (runners/data/paper-tables.csv, suites/paper.yaml) and the gridworlds
QUESTIONS: list[tuple[str, str, list[str], int | None]] = (
    [("grid", "refuel:6-8", ["--strategy", "memoryless"], None)]
    + [("grid", spec, flags, None) for spec in ("evade:6-2", "obstacle:6", "avoid:5-2", "intercept:5-1")
       for flags in (["--strategy", "memoryless"], ["--strategy", "fsc", "--memory", "2"])]
    + [("hallway", f"hallway:HW{i}", ["--strategy", "fsc", "--memory", str(mu), "--controller", "paper"], k)
       for i, k in ((1, 14), (2, 16), (3, 18), (4, 22), (5, 30)) for mu in (1, 2)]
    + [("rocksample", f"rocksample:RS{i}", ["--strategy", "fsc", "--memory", str(mu), "--controller", "paper"], 8)
       for i in range(4, 8) for mu in (1, 2)]
    + [("escape", f"escape:Escape{i}", ["--strategy", "fsc", "--memory", str(mu), "--controller", "paper"], k)
       for i in range(3, 9) for mu, k in ((4, 8), (5, 2))]
)

CONFIGS: dict[str, list[str]] = {
    "traps": ["--encoding", "traps"],
    "layered": ["--encoding", "layered"],
    "rank": ["--encoding", "rank"],
    "paper-nopre": ["--encoding", "paper", "--solver", "minisat-nopre"],
}


ROOT = Path(__file__).resolve().parent.parent
ENV: dict[str, str] = dict(os.environ)


def frozen_code(rev: str, dest: Path) -> None:
    """Make the children import revision ``rev``: a worktree, and ``pomsat/`` laid out as installed."""
    tree = dest / "tree"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), rev], check=True,
                   capture_output=True)
    pkg = dest / "path" / "pomsat"
    pkg.mkdir(parents=True)
    for part in ("compiler", "runners"):
        (pkg / part).symlink_to(tree / part)
    for item in (tree / "src" / "pomsat").iterdir():
        (pkg / item.name).symlink_to(item)
    ENV["PYTHONPATH"] = str(dest / "path")


def one_run(spec: str, flags: list[str], config: list[str], time_limit: float) -> dict:
    argv = [sys.executable, "-m", "pomsat", "solve", spec, *flags, *config, "--json", "--time-limit", str(time_limit)]
    start = time.perf_counter()
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        proc = subprocess.Popen(argv, stdout=out, stderr=err, env=ENV, cwd=tempfile.gettempdir())
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - start
        out.seek(0)
        err.seek(0)
        text = out.read()
        code = os.waitstatus_to_exitcode(status)
        if not text.strip():
            return {"answer": "error", "status": f"exit {code}", "wall_s": wall, "error": err.read().decode()[-500:]}
    rec = json.loads(text)
    last = (rec.get("attempts") or [{}])[-1]
    return {"answer": rec["answer"], "status": rec.get("status"), "wall_s": wall,
            "cpu_s": usage.ru_utime + usage.ru_stime, "verified": rec.get("verified"),
            "iterations": last.get("iterations"), "learned": last.get("learned_clauses"),
            "reason": rec.get("reason", "")[:200]}


def render(rows: list[tuple[str, dict[str, list[dict]]]], configs: list[str]) -> list[str]:
    """The markdown table: per question the median wall time and answers of each configuration."""
    lines = ["| question | " + " | ".join(configs) + " | baseline / traps | traps iterations (learned) |",
             "|---|" + "---:|" * (len(configs) + 2)]
    for question, runs in rows:
        cells, med = [], {}
        for name in configs:
            rs = runs.get(name)
            if not rs:
                cells.append("–")
                continue
            m = statistics.median(r["wall_s"] for r in rs)
            cpu = statistics.median(r.get("cpu_s") or 0.0 for r in rs)
            med[name] = m
            answers = {r["answer"] for r in rs}
            mark = "/".join(sorted(a.replace("no-strategy", "no").replace("winning", "win") for a in answers))
            cells.append(f"{m:.2f} ({cpu:.2f}) {mark}" + ("" if len(rs) > 1 else " ¹"))
        ratio = f"{med['paper-nopre'] / med['traps']:.1f}×" if "paper-nopre" in med and "traps" in med else "–"
        tr = runs.get("traps") or [{}]
        it = f"{tr[0].get('iterations')} ({tr[0].get('learned')})"
        lines.append(f"| `{question}` | " + " | ".join(cells) + f" | {ratio} | {it} |")
    return lines


def from_records(paths: list[str]) -> list[tuple[str, dict[str, list[dict]]]]:
    """The rows of earlier runs' records.jsonl files, in first-seen order of their questions."""
    rows: dict[str, dict[str, list[dict]]] = {}
    for path in paths:
        for line in Path(path).read_text(encoding="utf-8").splitlines():
            r = json.loads(line)
            rows.setdefault(r["question"], {}).setdefault(r["config"], []).append(r)
    return list(rows.items())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--reps-others", type=int, default=None,
                    help="repetitions of the configurations other than traps and paper-nopre (default --reps)")
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("--only", default="hallway,escape,rocksample,grid")
    ap.add_argument("--configs", default=",".join(CONFIGS))
    ap.add_argument("--skip", default="", help="comma-separated specs to leave out")
    ap.add_argument("--out", default="results/traps")
    ap.add_argument("--code", default=None, help="git revision to measure (default: the installed code)")
    ap.add_argument("--table-from", nargs="*", default=None, metavar="RECORDS",
                    help="only render the table of earlier records.jsonl files (to stdout)")
    args = ap.parse_args()
    if args.table_from:
        print("\n".join(render(from_records(args.table_from), args.configs.split(","))))
        return 0
    if args.code:
        frozen = Path(tempfile.mkdtemp(prefix="traps-bench-"))
        frozen_code(args.code, frozen)
        print(f"measuring {args.code} from {frozen}", flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    records = out / "records.jsonl"
    groups, configs = args.only.split(","), args.configs.split(",")
    skip = set(filter(None, args.skip.split(",")))
    rows = []
    for group, spec, flags, k in QUESTIONS:
        if group not in groups or spec in skip:
            continue
        question = f"{spec} {' '.join(flags)}"
        runs: dict[str, list[dict]] = {}
        timed_out: set[str] = set()
        for rep in range(args.reps):
            for name in configs:
                if name == "paper-nopre" and k is None or name in timed_out:
                    continue
                if name not in ("traps", "paper-nopre") and args.reps_others is not None and rep >= args.reps_others:
                    continue
                config = CONFIGS[name] + (["--k", str(k)] if name == "paper-nopre" else [])
                r = one_run(spec, flags, config, args.time_limit)
                r.update(question=question, config=name, rep=rep + 1, host=platform.node(),
                         at=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
                with open(records, "a", encoding="utf-8") as fh:
                    fh.write(json.dumps(r) + "\n")
                print(json.dumps(r), flush=True)
                runs.setdefault(name, []).append(r)
                if r["wall_s"] >= args.time_limit or r["status"] == "TIMEOUT":
                    timed_out.add(name)
        rows.append((question, runs))
    lines = render(rows, configs)
    (out / "table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
