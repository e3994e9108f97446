"""Child-process entry of a suite's explicit configuration: ``python -m pomsat.runners.explicit_child``.

:mod:`runners.tasks` runs the belief-support algorithm in a child process so that the task's
time and memory limits hold for it (it is exponential). ``pomsat explicit`` would do, but the full
CLI imports every command (numpy, jinja2, ...), which on tiny models costs several times the work
itself; this entry registers the explicit command alone, so options, output and exit codes are
exactly those of ``pomsat explicit MODEL [--target S] [--avoid S] --json``.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from pomsat.compiler.errors import PomsatError
from pomsat.runners.commands import explicit


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="pomsat")
    explicit.register(parser.add_subparsers())
    args = parser.parse_args(["explicit", *(sys.argv[1:] if argv is None else argv)])
    try:
        return int(args.func(args) or 0)
    except PomsatError as exc:
        print(f"pomsat: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
