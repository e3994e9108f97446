"""``pomsat report --layout paper``: the paper's three tables beside the measurements.

The paper (Chatterjee, Chmelik, Davies, AAAI 2016, Section 5) has one table per family — Hallway,
Escape, RockSample — with, per instance, its state count, the explicit algorithm's time and for
each question (UNSAT at the smaller memory, SAT at the paper's memory) MiniSat's time. This layout
puts beside each paper figure the paper's configuration and pomsat's best as measured here (the
configuration names of ``suites/paper.yaml``, :data:`QUESTIONS`), with answers, "verified" /
"complete" marks and the ratio, and optionally the paper configuration of other suites (``also``,
e.g. ``results/paper-nopre``) as extra columns.

It is one more output of :func:`pomsat.runners.report.render.render_report` and uses its measure (the whole
task's wall time), its resolution for ratios and its contradiction check. The paper's figures come
from ``runners/data/paper-tables.csv`` (see the README beside it).
"""

from __future__ import annotations

import csv
import statistics
from pathlib import Path
from typing import Any, Mapping, Sequence

from pomsat.compiler.files import write_atomic
from pomsat.compiler.errors import UsageError
from pomsat.compiler.result import ANSWER_UNKNOWN, LOSING, NO_STRATEGY, SAT, TIMEOUT, UNSAT, WINNING
from pomsat.runners.report.summary import (RESOLUTION_S, TIME_LABEL, Comparison, Table, contradictions, md_escape,
                                   record_time, speedup)

#: the paper's figures in a source checkout
DEFAULT_TABLES = Path(__file__).resolve().parent.parent / "data" / "paper-tables.csv"

#: family -> [(question, paper time column, paper memory column, paper config, best config)]
QUESTIONS: dict[str, list[tuple[str, str, str, str, str]]] = {
    "hallway": [("UNSAT", "unsat_minisat_s", "unsat_memory", "paper-mu1", "best-mu1"),
                ("SAT", "sat_minisat_s", "sat_memory", "paper-mu2", "best-mu2")],
    "escape": [("UNSAT", "unsat_minisat_s", "unsat_memory", "paper-mu4", "best-mu4"),
               ("SAT", "sat_minisat_s", "sat_memory", "paper-mu5", "best-mu5")],
    "rocksample": [("SAT", "sat_minisat_s", "sat_memory", "paper-mu2-rs", "best-mu2-rs")],
}
SHORT = {WINNING: SAT, NO_STRATEGY: UNSAT, ANSWER_UNKNOWN: "?", LOSING: LOSING}
TABLE_COLUMNS = ("family", "name", "states", "explicit_s", "unsat_memory", "unsat_minisat_s",
                 "sat_memory", "sat_minisat_s")


def read_paper_tables(path: str | Path | None) -> list[dict[str, str]]:
    """The paper's figures, one row per instance (columns: runners/data/README.md)."""
    path = Path(path) if path is not None else DEFAULT_TABLES
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
    except FileNotFoundError:
        raise UsageError(f"{path}: the paper's tables are not there (give --paper-tables CSV)") from None
    missing = [c for c in TABLE_COLUMNS if rows and c not in rows[0]]
    if not rows or missing:
        raise UsageError(f"{path}: not the paper's tables (expected columns {', '.join(TABLE_COLUMNS)})")
    return rows


def by_question(records: Sequence[Mapping[str, Any]]) -> dict[str, Mapping[str, Any]]:
    """``<instance>__<configuration>`` -> record (the first repetition)."""
    out: dict[str, Mapping[str, Any]] = {}
    for r in sorted(records, key=lambda r: int(r.get("repetition") or 0)):
        out.setdefault(str(r["task"]).rsplit("__r", 1)[0], r)
    return out


def cell(rec: Mapping[str, Any] | None) -> tuple[str, float | None]:
    """The table cell of one record and the time to compare (None when nothing was decided).

    UNSAT at the paper's k (below the completeness bound) is what the paper itself reported in its
    UNSAT column: it gets a time, so that the speed of answering the paper's question can be
    compared, but it is marked as no proof.

    >>> cell({"answer": "winning", "verified": True, "times": {"total_s": 1.5}})
    ('1.50 SAT ✓', 1.5)
    >>> cell({"answer": "unknown", "status": "TIMEOUT", "times": {"total_s": 120}})
    ('– (TO)', None)
    """
    if rec is None:
        return "not run", None
    ans, status, t = rec.get("answer"), rec.get("status"), record_time(rec)
    if ans in (WINNING, NO_STRATEGY):
        mark = " ✓" if ans == WINNING and rec.get("verified") else (" (complete)" if rec.get("complete") else "")
        return f"{t:.2f} {SHORT[str(ans)]}{mark}", t
    if ans == ANSWER_UNKNOWN and status == UNSAT:
        return f"{t:.2f} UNSAT@k (no proof)", t
    if ans == ANSWER_UNKNOWN:
        return f"– ({'TO' if status == TIMEOUT else status})", None
    return f"{t:.2f} {ans}", t


def comparable(question: str, paper: Mapping[str, Any], best: Mapping[str, Any]) -> bool:
    """Both decided the same answer, or (UNSAT question) best proved "no strategy" where the paper
    configuration said UNSAT at its k, as the paper reported it."""
    a, b = paper.get("answer"), best.get("answer")
    if a == b and a in (WINNING, NO_STRATEGY):
        return True
    return question == UNSAT and b == NO_STRATEGY and paper.get("status") == UNSAT


def render(records: Sequence[Mapping[str, Any]], table: Table, path: Path,
           also: Sequence[Sequence[Mapping[str, Any]]] = (), paper_tables: str | Path | None = None,
           comparison: Comparison | None = None) -> Path:
    """Write ``paper.md`` from the records (and the ``also`` suites' records); returns its path.

    ``comparison``, if given, receives one point per question (paper configuration on x, best on
    y) and the median ratio, for the paper layout's scatter plot.
    """
    paper = read_paper_tables(paper_tables)
    ours = by_question(records)
    extra = [(str(next(iter(rs))["suite"]), by_question(rs)) for rs in also if rs]
    limits = sorted({(r.get("limits") or {}).get("time_s") for r in records} - {None})
    mems = sorted({(r.get("limits") or {}).get("mem_mb") for r in records} - {None})
    lines = ["# The paper's tables beside the measurements", "",
             "Generated by `pomsat report RESULTS_DIR --layout paper` from the run records alone "
             "(see the README beside this file for what was run, where, and why answers differ).", "",
             f"Every time is the {TIME_LABEL}, in seconds; the paper reported solver time only. "
             f"Time limit {', '.join(f'{x:g}' for x in limits) or '?'} s per task (the paper: 30 minutes), "
             f"memory limit {', '.join(str(x) for x in mems) or '?'} MB.", "",
             "Cells: SAT ✓ = winning strategy found and verified by the independent checker; "
             "UNSAT (complete) = proven: no strategy of that class; UNSAT@k (no proof) = UNSAT only at "
             "the paper's k, below the completeness bound; – (TO) = time limit. *paper config* = "
             "minisat, `--encoding paper`, `--controller paper`, the paper's μ and k; *best* = pomsat's "
             "best configuration, same controller and μ. Ratio = paper config ÷ best over questions "
             f"both decided, each time floored at {RESOLUTION_S:g} s.", ""]
    ratios: dict[str, list[float]] = {"": []}
    for suite, _ in extra:
        ratios[suite] = []
    for family, questions in QUESTIONS.items():
        rows = [r for r in paper if r["family"] == family]
        names = [f"{family}-{row['name']}" for row in rows]
        if not any(k.startswith(n + "__") for n in names for k in ours):
            continue
        shown = [(s, rs) for s, rs in extra if any(k.startswith(n + "__") for n in names for k in rs)]
        head = ["Name", "States paper / ours", "Explicit paper s", "Explicit here"]
        for q, *_ in questions:
            head += [f"{q} μ paper", f"{q} paper s", f"{q} paper config here", f"{q} best here", f"{q} ratio"]
            for suite, _ in shown:
                head += [f"{q} paper config, {suite}", f"{q} ratio ({suite})"]
        head.append("memoryless (obs) here")
        lines += [f"## {family.capitalize()}", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for row, name in zip(rows, names):
            anyrec = next((r for k, r in ours.items() if k.startswith(name + "__")), None)
            states = (anyrec.get("instance") or {}).get("states") if anyrec else "?"
            ex = ours.get(f"{name}__explicit")
            ex_cell = cell(ex)[0] if ex is not None and ex.get("answer") != WINNING else (
                f"{record_time(ex):.2f} winning" if ex is not None else "not run")
            cells = [row["name"], f"{row['states']} / {states}", row["explicit_s"] or "– (30 min)", ex_cell]
            for q, tcol, mcol, pconf, bconf in questions:
                prec, brec = ours.get(f"{name}__{pconf}"), ours.get(f"{name}__{bconf}")
                (pc, pt), (bc, bt) = cell(prec), cell(brec)
                ratio = ""
                both = prec is not None and brec is not None and pt is not None and bt is not None
                if both and comparable(q, prec, brec):
                    ratios[""].append(speedup(pt, bt))
                    ratio = f"{ratios[''][-1]:.1f}×"
                if comparison is not None and prec is not None and brec is not None:
                    flagged = any(c is not None and (c.contradicted or c.wrong)
                                  for c in (table.cell(name, pconf), table.cell(name, bconf)))
                    comparison.points.append((f"{name} {q}", pt, bt, flagged))
                    comparison.both += bool(both and comparable(q, prec, brec))
                    comparison.only_baseline += bool(pt is not None and bt is None)
                    comparison.only_best += bool(pt is None and bt is not None)
                cells += [row[mcol] or "–", row[tcol] or ("– (30 min)" if row[mcol] else "–"), pc, bc, ratio]
                for suite, rs in shown:
                    nrec = rs.get(f"{name}__{pconf}")
                    nc, nt = cell(nrec)
                    nratio = ""
                    if nrec is not None and brec is not None and nt is not None and bt is not None \
                            and comparable(q, nrec, brec):
                        ratios[suite].append(speedup(nt, bt))
                        nratio = f"{ratios[suite][-1]:.1f}×"
                    cells += [nc, nratio]
            cells.append(cell(ours.get(f"{name}__best-memoryless"))[0])
            lines.append("| " + " | ".join(md_escape(c) for c in cells) + " |")
        lines.append("")
    if ratios[""]:
        r = ratios[""]
        lines += ["## Speed", "",
                  f"Median ratio paper configuration ÷ pomsat's best over the {len(r)} questions both decided: "
                  f"**{statistics.median(r):.1f}×** (min {min(r):.1f}×, max {max(r):.1f}×; {TIME_LABEL}, "
                  f"floored at {RESOLUTION_S:g} s).", ""]
    for suite, _ in extra:
        if ratios[suite]:
            r = ratios[suite]
            lines += [f"Against the paper configuration of suite `{md_escape(suite)}` ({len(r)} questions): "
                      f"median ratio **{statistics.median(r):.1f}×**.", ""]
    if comparison is not None and ratios[""]:
        comparison.median_speedup = statistics.median(ratios[""])
    found = contradictions(table)
    lines += ["## Contradictions", ""]
    if found:
        lines += ["Pairs of configurations whose answers on one instance cannot both be right:", "",
                  "| Instance | Winning | Says no strategy | Why |", "|---|---|---|---|"]
        lines += [f"| **{md_escape(c.instance)}** | {md_escape(c.winning)} | {md_escape(c.losing)} | "
                  f"{md_escape(c.why)} |" for c in found]
    else:
        lines.append("None: no configuration found a strategy in a class that another configuration, or the "
                     "explicit algorithm, proved hopeless.")
    write_atomic(path, "\n".join(lines) + "\n", make_parents=False)
    return path
