"""``pomsat instances SUITE -o DIR``: a competition-style instance family (xz DIMACS + CSV + doc);
with ``--calibrate --window LO:HI``, one whose instances take a reference solver LO to HI seconds
(:mod:`pomsat.runners.experiments.calibrate`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any, Callable

from pomsat.compiler.errors import UsageError
from pomsat.runners.experiments.calibrate import INSIDE, Window, calibrate
from pomsat.runners.experiments.instances import write_instances
from pomsat.runners.cli.options import positive_int, positive_number
from pomsat.runners.experiments.suite import Suite, load_suite
from pomsat.runners.cli.outputs import output_folder
from pomsat.runners.cli.commands import COMMANDS


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("instances", help=COMMANDS["instances"])
    p.add_argument("suite", metavar="SUITE", help="suite file (instances x configurations)")
    p.add_argument("-o", "--output", required=True, metavar="DIR",
                   help="folder for the *.cnf.xz files, their symbol maps, instances.csv and "
                        "README.md (created if missing)")
    p.add_argument("--no-solve", dest="solve", action="store_false",
                   help="do not solve the instances (expected status stays unknown)")
    p.add_argument("--certify", action="store_true",
                   help="store each UNSAT instance's DRAT proof (KEY.drat.xz), checked by dratify "
                        "(KEY.drat.check.json), and each winning strategy (KEY.strategy.yaml); the "
                        "expected status says 'unsat (drat-checked)', 'sat (strategy verified)' or 'unknown'")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines on stderr")
    c = p.add_argument_group("calibration (hardness in a window; docs/instances.md)")
    c.add_argument("--calibrate", action="store_true",
                   help="walk each family instance's size (per configuration) until its reference solver "
                        "takes --window seconds; keep those inside, balanced between SAT and UNSAT")
    c.add_argument("--window", default=None, metavar="LO:HI",
                   help="the reference time window in seconds (e.g. 10:300); needed by --calibrate")
    c.add_argument("--solver", action="append", dest="solvers", default=None, metavar="NAME",
                   help="a reference solver (repeatable; default: each configuration's own); the "
                        "instances are written with the first")
    c.add_argument("--jobs", "-j", type=positive_int, default=None, metavar="N",
                   help="candidates solved at once (default: the usable cores)")
    c.add_argument("--results", default=None, metavar="DIR",
                   help="results root of the calibration's records (default: OUTPUT/calibration)")
    c.add_argument("--measure", choices=("wall", "cpu"), default="wall",
                   help="a reference time is the solver's wall-clock time (default) or the CPU time of "
                        "its process tree (steadier on a shared machine)")
    c.add_argument("--growth", type=positive_number, default=2.0, metavar="F",
                   help="factor the size grows by until a candidate is above the window (default 2)")
    c.add_argument("--per-track", type=positive_int, default=2, metavar="N",
                   help="candidates inside the window a walk looks for (default 2)")
    c.add_argument("--per-family", type=positive_int, default=4, metavar="N",
                   help="instances kept per family, half SAT and half UNSAT where it has both (default 4)")
    c.add_argument("--max-points", type=positive_int, default=10, metavar="N",
                   help="candidates a walk solves at most (default 10)")
    c.add_argument("--slurm", action="store_true",
                   help="write the next round's suite file and stop: run it with `pomsat array`, merge "
                        "with `pomsat collect RUN_DIR --results DIR`, then run this command again")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    suite = load_suite(args.suite)
    output_folder("-o", args.output)  # a file or a read-only folder: one line, before any instance
    say = None if args.quiet else (lambda m: print(f"pomsat: {m}", file=sys.stderr))
    if args.calibrate:
        return _calibrate(args, suite, say)
    for option in ("window", "solvers", "jobs", "results"):
        if getattr(args, option) is not None:
            raise UsageError(f"--{option.rstrip('s') if option == 'solvers' else option} needs --calibrate")
    if args.slurm:
        raise UsageError("--slurm needs --calibrate")
    rows = write_instances(suite, Path(args.output), solve=args.solve, progress=say, certify=args.certify)
    _say_rows(rows, args.output)
    return 0


def _calibrate(args: argparse.Namespace, suite: Suite, say: Callable[[str], None] | None) -> int:
    if args.window is None:
        raise UsageError("--calibrate needs --window LO:HI (seconds)")
    if not args.solve:
        raise UsageError("--calibrate solves every candidate; it cannot be given with --no-solve")
    out = Path(args.output)
    window = Window.parse(args.window)
    cal = calibrate(suite, out, window, args.solvers or (), results=Path(args.results) if args.results else None,
                    jobs=args.jobs, growth=args.growth, per_track=args.per_track, per_family=args.per_family,
                    max_points=args.max_points, slurm=args.slurm, certify=args.certify, measure=args.measure, progress=say,
                    bar=not args.quiet)
    if cal.interrupted:
        print(f"interrupted; the records so far are in {cal.results / cal.suite_name}: run the command again "
              "to go on", file=sys.stderr)
        return 130
    print(f"calibration: {cal.ran} candidates solved by this run ({cal.skipped} had a record), "
          f"records in {cal.results / cal.suite_name}/records/")
    if cal.pending is not None:
        results = cal.results
        print(f"next round: {cal.pending}\n  pomsat array {cal.pending} --out RUN_DIR\n"
              f"  pomsat collect RUN_DIR --results {results}   (when the array is done)\n"
              f"  then this command again")
        return 0
    inside = sum(p.where == INSIDE for points in cal.points.values() for p in points.values())
    print(f"{inside} candidates inside the window {window} s, {len(cal.kept)} kept")
    if cal.rows:
        _say_rows(cal.rows, args.output)
    return 0


def _say_rows(rows: list[dict[str, Any]], output: str) -> None:
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["expected"]] = counts.get(r["expected"], 0) + 1
    dups = sum(1 for r in rows if r["duplicate_of"])
    kept = len(rows) - dups
    same = (f" in {kept} file{'' if kept == 1 else 's'} ({dups} the same CNF as another, see duplicate_of)"
            if dups else "")
    print(f"wrote {len(rows)} instances to {output}{same} ("
          + ", ".join(f"{n} {k}" for k, n in sorted(counts.items())) + "); instances.csv, README.md, instances.tex")
