"""``pomsat report RESULTS_DIR``: tables, CSV and plots from run records alone (pomsat.runners.report.summary)."""

from __future__ import annotations

import argparse
import sys

from pomsat.compiler.errors import UsageError
from pomsat.runners.report.summary import LAYOUTS, suite_order
from pomsat.runners.report.render import render_report
from pomsat.runners.cli.outputs import output_folder
from pomsat.runners.cli.commands import COMMANDS


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help=COMMANDS["report"],
                       description="Read the JSON run records under RESULTS_DIR (results/<suite>, whose "
                       "records/ holds them; the older flat layout is read too) and write report.md, "
                       "report.tex, results.csv, cactus.png and scatter.png beside them (and paper.md "
                       "with --layout paper). Nothing is run.")
    p.add_argument("results", metavar="RESULTS_DIR", help="a suite's results folder (results/<suite>)")
    p.add_argument("--out", default=None, metavar="DIR", help="output folder (default: RESULTS_DIR)")
    p.add_argument("--pair", nargs=2, default=None, metavar=("A", "B"),
                   help="the scatter plot's configurations: A on the x axis, B on the y axis "
                   "(default: the suite's first two)")
    p.add_argument("--baseline", default=None, metavar="CONFIG", help="same as the A of --pair")
    p.add_argument("--best", default=None, metavar="CONFIG", help="same as the B of --pair")
    p.add_argument("--suite", default=None, metavar="FILE",
                   help="order the configurations as in this suite file (records written by this "
                   "version carry their position; older ones are ordered by name without it)")
    p.add_argument("--layout", choices=LAYOUTS, default="plain",
                   help="paper: also write paper.md, the paper's three tables beside the measurements; "
                   "speed: also write speed.md, one role's median times and ratios against every other "
                   "role (a configuration's role: its name up to the first '-'), per family, with the "
                   "solver's share of each task")
    p.add_argument("--fast", default=None, metavar="ROLE",
                   help="with --layout speed: the role compared with the others (default: the role of "
                   "the suite's first configuration)")
    p.add_argument("--also", action="append", default=[], metavar="RESULTS_DIR",
                   help="with --layout paper: another suite's results whose paper configurations get "
                   "their own columns (e.g. results/paper-nopre); with --layout speed: more records to "
                   "compare (e.g. a suite of the same questions with other repetitions); repeatable")
    p.add_argument("--paper-tables", default=None, metavar="CSV",
                   help="with --layout paper: the paper's figures (default runners/data/paper-tables.csv)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    baseline, best = args.baseline, args.best
    if args.pair is not None:
        if baseline is not None or best is not None:
            raise UsageError("give --pair A B or --baseline/--best, not both")
        baseline, best = args.pair
    if args.also and args.layout not in ("paper", "speed"):
        raise UsageError("--also needs --layout paper or --layout speed")
    if args.paper_tables and args.layout != "paper":
        raise UsageError("--paper-tables needs --layout paper")
    if args.fast is not None and args.layout != "speed":
        raise UsageError("--fast needs --layout speed")
    order = suite_order(args.suite) if args.suite else None
    if args.out is not None:
        output_folder("--out", args.out)
    files = render_report(args.results, args.out, baseline=baseline, best=best, order=order,
                          layout=args.layout, also=args.also, paper_tables=args.paper_tables, fast=args.fast)
    for path in files.paths():
        print(path)
    for note in files.notes:
        print(f"pomsat: note: {note}", file=sys.stderr)
    return 0
