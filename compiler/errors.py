"""Errors the pure compiler raises; the CLI turns them into messages and exit codes.

Library code never calls ``sys.exit``: it raises one of these and lets the caller decide.
"""

from __future__ import annotations


class PomsatError(Exception):
    """Base class of every error pomsat reports to a user without a traceback."""


class ModelError(PomsatError):
    """A model file (or a model built in code) is malformed.

    ``path`` and ``line`` say where; ``line`` is 1-based and may be unknown (None).
    """

    def __init__(self, message: str, path: str | None = None, line: int | None = None) -> None:
        self.message = message
        self.path = path
        self.line = line
        super().__init__(str(self))

    def __str__(self) -> str:
        where = self.path or "<model>"
        if self.line is not None:
            where = f"{where}:{self.line}"
        return f"{where}: {self.message}"


class UsageError(PomsatError):
    """A command-line or API argument is not of the expected form (exit 2)."""


class StorageError(PomsatError):
    """Writing a result failed (a full disk, a read-only folder): one line naming the path and
    the errno; the command line exits 1, not 2 (the input was fine)."""


class Stopped(Exception):
    """A long pure step (compiling, the belief-support algorithm) gave up because the caller's
    ``stop`` callback said so (a deadline passed, or the attempt was cancelled).

    The compiler reads no clock itself: the caller passes the callable and decides what it means.
    Not a :class:`PomsatError`: nothing was wrong with the input.
    """
