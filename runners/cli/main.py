"""The ``pomsat`` command line: one subcommand per module in :mod:`pomsat.runners.cli.commands`.

Each command module exposes ``register(subparsers)``, which adds its parser and sets ``func``;
only the command that runs is imported (``pomsat --help`` and ``--version`` list the commands
from :data:`pomsat.runners.cli.commands.COMMANDS` and import none).
Errors a user can fix (:class:`pomsat.compiler.errors.PomsatError`) and usage mistakes print one line and
exit 2 (a result that cannot be written, :class:`~pomsat.compiler.errors.StorageError`, exits 1); Ctrl-C
exits 130 after the command's own clean-up; anything else is an internal error (exit 1). Every
code is in :mod:`pomsat.runners.cli.exit_codes`.
"""

from __future__ import annotations

import argparse
import gc
import importlib
import sys
from typing import NoReturn, Sequence

from pomsat.compiler import __version__
from pomsat.compiler.errors import PomsatError, StorageError
from pomsat.compiler.text import one_line
from pomsat.runners.cli.commands import COMMANDS
from pomsat.runners.cli.exit_codes import DONE, INTERRUPTED, USAGE, WRITE_FAILED


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage mistake is one line on stderr (exit 2), pointing at ``--help``."""

    def error(self, message: str) -> NoReturn:
        self.exit(USAGE, f"{self.prog}: error: {one_line(message)} (see '{self.prog} --help')\n")


def build_parser(only: str | None = None, *, listing: bool = False) -> argparse.ArgumentParser:
    """The whole parser; ``only``: register just that command (what ``pomsat COMMAND …`` needs,
    so a run imports one command's modules, not every command's); ``listing``: every command by
    name and summary only, importing none (``pomsat``, ``--help``, ``--version``, a mistyped
    command: what the top level prints is the same)."""
    parser = _Parser(
        prog="pomsat",
        description="Almost-sure reachability in POMDPs with small strategies, via SAT.",
    )
    parser.add_argument("--version", action="version", version=f"pomsat {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    if only is not None and only in COMMANDS:
        names, stand_ins = (only,), False
    else:
        names, stand_ins = tuple(COMMANDS), listing
    for name in names:
        if stand_ins:
            sub.add_parser(name, help=COMMANDS[name])
        else:
            importlib.import_module(f"pomsat.runners.cli.commands.{name.replace('-', '_')}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one ``pomsat`` command; ``argv`` None: the process's own (the ``pomsat`` script and
    ``python -m pomsat``, which exit when it returns)."""
    words = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(words[0] if words else None, listing=True)
    args = parser.parse_args(words)
    if args.command is not None and not getattr(args, "func", None):  # the listing's stand-in ran
        parser = build_parser(args.command)
        args = parser.parse_args(words)
    if not getattr(args, "func", None):
        parser.print_help()
        return USAGE
    try:
        return _run(args)
    finally:
        if argv is None:
            # The process exits next: at exit the interpreter's last collections walk every object
            # left (numpy's and scipy's modules alone, 60-80 ms on a small model's solve); frozen,
            # they are freed by their reference counts as the modules are torn down.
            gc.freeze()


def _run(args: argparse.Namespace) -> int:
    try:
        code = args.func(args)
    except StorageError as exc:  # a result could not be written (a full disk): not bad input
        print(f"pomsat: error: {one_line(exc)}", file=sys.stderr)
        return WRITE_FAILED
    except PomsatError as exc:
        print(f"pomsat: error: {one_line(exc)}", file=sys.stderr)
        return USAGE
    except KeyboardInterrupt:
        print("pomsat: interrupted", file=sys.stderr)
        return INTERRUPTED
    except BrokenPipeError:
        return DONE
    return int(code or DONE)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
