"""``pomsat report RESULTS_DIR``: tables, CSV and plots from run records alone (runners.report)."""

from __future__ import annotations

import argparse
import sys

from pomsat.runners.report import render_report


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="render tables (Markdown, LaTeX), a CSV and plots from run records",
                       description="Read the JSON run records under RESULTS_DIR (e.g. results/<suite>) and "
                       "write report.md, report.tex, results.csv, cactus.png and scatter.png.")
    p.add_argument("results", metavar="RESULTS_DIR", help="folder of run records (results/<suite>)")
    p.add_argument("--out", default=None, metavar="DIR", help="output folder (default: RESULTS_DIR)")
    p.add_argument("--baseline", default=None, metavar="CONFIG", help="configuration on the scatter plot's x axis")
    p.add_argument("--best", default=None, metavar="CONFIG", help="configuration on the scatter plot's y axis")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    files = render_report(args.results, args.out, baseline=args.baseline, best=args.best)
    for path in files.paths():
        print(path)
    for note in files.notes:
        print(f"pomsat: note: {note}", file=sys.stderr)
    return 0
