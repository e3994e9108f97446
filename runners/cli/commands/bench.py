"""``pomsat bench SUITE``: run a suite locally, one record per task, resumable (pomsat.runners.experiments.bench)."""

from __future__ import annotations

import argparse
import sys

from pomsat.compiler.errors import UsageError
from pomsat.runners.experiments.bench import bench, summary_lines
from pomsat.runners.cli.options import positive_int
from pomsat.runners.experiments.suite import load_suite
from pomsat.runners.cli.outputs import output_folder
from pomsat.runners.cli.commands import COMMANDS


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help=COMMANDS["bench"],
                       description="Expand a suite file into tasks and run those without a record, "
                       "writing one JSON record per task under RESULTS/<suite>/records/.")
    p.add_argument("suite", metavar="SUITE", help="suite file (YAML, see suites/)")
    p.add_argument("--jobs", "-j", type=positive_int, default=None, metavar="N",
                   help="parallel tasks (default: the usable cores; never more)")
    p.add_argument("--force", action="store_true", help="run every task again, replacing its record")
    p.add_argument("--results", default="results", metavar="DIR",
                   help="results root; records go to DIR/<suite>/records/ (default: ./results)")
    p.add_argument("--filter", default=None, metavar="SUBSTR", help="only tasks whose id contains SUBSTR")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress (a bar on a terminal, plain lines otherwise)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.jobs is not None and args.jobs < 1:
        raise UsageError("--jobs must be at least 1")
    suite = load_suite(args.suite)
    output_folder("--results", args.results)  # a file or a read-only folder: one line, before any task
    summary = bench(suite, args.results, jobs=args.jobs, force=args.force, filter_text=args.filter,
                    progress=not args.quiet)
    if summary.total == 0:
        raise UsageError(f"no task of suite {suite.name!r} matches --filter {args.filter!r}")
    for line in summary_lines(summary):
        print(line, file=sys.stderr if summary.interrupted else sys.stdout)
    return 130 if summary.interrupted else 0
