"""The paper's three tables beside pomsat's measurements: results/paper/README.md.

Reads the run records of `pomsat bench suites/paper.yaml` (results/paper/*.json) and the paper's
figures (results/paper/paper-tables.csv, a copy of the paper's tables), and writes per family a
table in the paper's layout: for each question (UNSAT at the smaller memory, SAT at the paper's
memory) the paper's time, the paper's configuration measured here and pomsat's best measured
here, with answers, "verified" / "complete" marks and the ratio. Also renders the generic
report (cactus plot, CSV) with `pomsat report`.

    python benchmarks/paper_report.py [--results results/paper]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import statistics
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent

from pomsat.runners.records import load_records
from pomsat.runners.report import render_report

#: family -> [(question, paper time column, paper memory column, paper config, best config)]
QUESTIONS = {
    "hallway": [("UNSAT", "unsat_minisat_s", "unsat_memory", "paper-mu1", "best-mu1"),
                ("SAT", "sat_minisat_s", "sat_memory", "paper-mu2", "best-mu2")],
    "escape": [("UNSAT", "unsat_minisat_s", "unsat_memory", "paper-mu4", "best-mu4"),
               ("SAT", "sat_minisat_s", "sat_memory", "paper-mu5", "best-mu5")],
    "rocksample": [("SAT", "sat_minisat_s", "sat_memory", "paper-mu2-rs", "best-mu2-rs")],
}
SHORT = {"winning": "SAT", "no-strategy": "UNSAT", "unknown": "?", "losing": "losing"}


def total(rec: dict[str, Any]) -> float:
    t = rec.get("times") or {}
    return float(t.get("compile_s", 0)) + float(t.get("solve_s", 0)) + float(t.get("verify_s", 0))


def cell(rec: dict[str, Any] | None, limit: float) -> tuple[str, float | None]:
    """The table cell of one record and the time to compare (None when nothing was decided).

    UNSAT at the paper's k (below the completeness bound) is what the paper itself reported for its
    UNSAT column; it gets a time so that the speed of answering the paper's question can be
    compared, but it is marked as no proof."""
    if rec is None:
        return "not run", None
    ans = rec.get("answer")
    status = rec.get("status")
    if ans in ("winning", "no-strategy"):
        mark = " ✓" if ans == "winning" and rec.get("verified") else (" (complete)" if rec.get("complete") else "")
        return f"{total(rec):.2f} {SHORT[ans]}{mark}", total(rec)
    if ans == "unknown" and status == "UNSAT":
        return f"{total(rec):.2f} UNSAT@k (no proof)", total(rec)
    if ans == "unknown":
        return f"– ({'TO' if status == 'TIMEOUT' else status})", None
    return f"{status}", None


def comparable(q: str, prec: dict[str, Any], brec: dict[str, Any]) -> bool:
    """Both decided the same answer, or (UNSAT question) best proved "no strategy" where the
    paper's run said UNSAT at its k, as the paper reported it."""
    a, b = prec.get("answer"), brec.get("answer")
    if a == b and a in ("winning", "no-strategy"):
        return True
    return q == "UNSAT" and b == "no-strategy" and prec.get("status") == "UNSAT"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", default=str(ROOT / "results" / "paper"))
    args = ap.parse_args()
    results = Path(args.results)
    records = {r["task"].split("__r")[0]: r for r in load_records(results)}
    nopre_dir = results.parent / "paper-nopre"
    nopre = {r["task"].split("__r")[0]: r for r in load_records(nopre_dir)} if nopre_dir.is_dir() else {}
    paper = list(csv.DictReader(open(results / "paper-tables.csv")))
    limit = max((float(r["limits"]["time_s"]) for r in records.values() if r.get("limits", {}).get("time_s")), default=0)
    lines = ["# The paper's tables reproduced (Chatterjee, Chmelik, Davies, AAAI 2016, Section 5)", "",
             "Made by `python -m pomsat bench suites/paper.yaml --jobs 2` then "
             "`python benchmarks/paper_report.py`.  ",
             f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; two tasks "
             f"at a time. Time limit {limit:.0f} s per task (the paper: 30 minutes), memory limit "
             f"{next(iter(records.values()))['limits'].get('mem_mb') if records else '?'} MB.", "",
             "Each cell: seconds (compile + solve + verify, the whole task; the paper reported solver time only) "
             "and the answer: SAT ✓ = winning strategy found and verified by the independent checker; "
             "UNSAT (complete) = proven no strategy of that class; – (UNSAT@k) = UNSAT only at the paper's k, "
             "below the completeness bound, so no proof; – (TO) = time limit.  ",
             "*paper config* = minisat, `--encoding paper`, `--controller paper`, the paper's μ and k. "
             "*best* = kissat with `--encoding rank` (complete, no k) for the UNSAT question and "
             "`--encoding layered --k auto` for the SAT question, same controller and μ. "
             "Ratio = paper config ÷ best, where both decided.", ""]
    ratios_total: list[float] = []
    ratios_solve: list[float] = []
    ratios_nopre: list[float] = []
    for family, questions in QUESTIONS.items():
        rows = [r for r in paper if r["family"] == family]
        lines += [f"## {family.capitalize()}", ""]
        head = ["Name", "States paper / ours", "Explicit paper s", "Explicit here"]
        for q, *_ in questions:
            head += [f"{q} μ paper", f"{q} paper s", f"{q} paper config here", f"{q} best here", f"{q} ratio"]
            if family == "hallway" and nopre:
                head += [f"{q} paper config, minisat -no-pre", f"{q} ratio (-no-pre)"]
        head.append("memoryless (obs) here")
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for row in rows:
            name = f"{family}-{row['name']}"
            anyrec = next((r for k, r in records.items() if k.startswith(name + "__")), None)
            ours = anyrec["instance"].get("states") if anyrec else "?"
            ex_cell, _ = cell(records.get(f"{name}__explicit"), limit)
            ex = records.get(f"{name}__explicit")
            if ex is not None and ex.get("answer") == "winning":
                ex_cell = f"{total(ex):.2f} winning"
            cells = [row["name"], f"{row['states']} / {ours}", row["explicit_s"] or "– (30 min)", ex_cell]
            for q, tcol, mcol, pconf, bconf in questions:
                prec, brec = records.get(f"{name}__{pconf}"), records.get(f"{name}__{bconf}")
                pc, pt = cell(prec, limit)
                bc, bt = cell(brec, limit)
                ratio = ""
                if prec is not None and brec is not None and pt and bt and comparable(q, prec, brec):
                    ratio = f"{pt / bt:.1f}×"
                    ratios_total.append(pt / bt)
                    ps, bs = float(prec["times"]["solve_s"]), float(brec["times"]["solve_s"])
                    if ps > 0 and bs > 0:
                        ratios_solve.append(ps / bs)
                cells += [row[mcol] or "–", row[tcol] or ("– (30 min)" if row[mcol] else "–"), pc, bc, ratio]
                if family == "hallway" and nopre:
                    nrec = nopre.get(f"{name}__{pconf}")
                    nc, nt = cell(nrec, limit)
                    nratio = ""
                    if nrec is not None and brec is not None and nt and bt and comparable(q, nrec, brec):
                        nratio = f"{nt / bt:.1f}×"
                        ratios_nopre.append(nt / bt)
                    cells += [nc, nratio]
            cells.append(cell(records.get(f"{name}__best-memoryless"), limit)[0])
            lines.append("| " + " | ".join(str(c) for c in cells) + " |")
        lines.append("")
    if ratios_total:
        lines += ["## Speed", "",
                  f"Median ratio paper configuration ÷ pomsat's best over the {len(ratios_total)} questions both "
                  f"decided: **{statistics.median(ratios_total):.1f}×** on whole-task time, "
                  f"{statistics.median(ratios_solve):.1f}× on solver time alone "
                  f"(min {min(ratios_total):.1f}×, max {max(ratios_total):.1f}×).", ""]
    if ratios_nopre:
        lines += [f"Against minisat *without* its preprocessing (`suites/paper-nopre.yaml`, Hallway only, "
                  f"{len(ratios_nopre)} questions): median ratio **{statistics.median(ratios_nopre):.1f}×**.", ""]
    out = results / "README.md"
    notes = results / "NOTES.md"
    if notes.exists():
        lines += [notes.read_text()]
    out.write_text("\n".join(lines) + "\n")
    files = render_report(results, results, baseline=None, best=None)
    print(f"wrote {out}, {files.markdown}, {files.csv}, {files.cactus}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
