"""``pomsat instances SUITE -o DIR``: a competition-style instance family (xz DIMACS + CSV + doc)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pomsat.runners.instances import write_instances
from pomsat.runners.suite import load_suite


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("instances", help="write a suite's instances as xz DIMACS with a CSV and a description")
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
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    suite = load_suite(args.suite)
    say = None if args.quiet else (lambda m: print(f"pomsat: {m}", file=sys.stderr))
    rows = write_instances(suite, Path(args.output), solve=args.solve, progress=say, certify=args.certify)
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["expected"]] = counts.get(r["expected"], 0) + 1
    dups = sum(1 for r in rows if r["duplicate_of"])
    kept = len(rows) - dups
    same = (f" in {kept} file{'' if kept == 1 else 's'} ({dups} the same CNF as another, see duplicate_of)"
            if dups else "")
    print(f"wrote {len(rows)} instances to {args.output}{same} ("
          + ", ".join(f"{n} {k}" for k, n in sorted(counts.items())) + "); instances.csv, README.md, instances.tex")
    return 0
