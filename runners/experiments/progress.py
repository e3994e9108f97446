"""Progress of a long run on stderr: a tqdm bar on a terminal, plain lines anywhere else.

A tqdm bar redraws itself with carriage returns many times a second; in a log file, a CI log or
a pipe those frames pile up as one unreadable line. So the bar is used only when the stream is a
terminal; otherwise :class:`LineProgress` writes a whole line now and then (at most about
:data:`LINES` of them per run, plus the last), each readable on its own::

    pomsat: smoke: 6/12 tasks (50%), SAT 5, UNSAT 1
"""

from __future__ import annotations

import math
import sys
from typing import Any, TextIO

#: about this many plain lines per run (one every ceil(total / LINES) tasks, and the last)
LINES = 20


class NoProgress:
    """Progress that shows nothing (``-q``)."""

    def update(self, n: int = 1) -> None:
        pass

    def set_postfix_str(self, text: str, refresh: bool = True) -> None:
        pass

    def close(self) -> None:
        pass


class LineProgress(NoProgress):
    """tqdm's interface as whole lines: ``pomsat: NAME: done/total tasks (pct), postfix``.

    >>> import io
    >>> out = io.StringIO()
    >>> p = LineProgress(3, "demo", out, every=2)
    >>> for _ in range(3):
    ...     p.update(1)
    >>> p.close()
    >>> print(out.getvalue(), end="")
    pomsat: demo: 2/3 tasks (67%)
    pomsat: demo: 3/3 tasks (100%)
    """

    def __init__(self, total: int, name: str, stream: TextIO, every: int | None = None) -> None:
        self.total, self.name, self.stream = total, name, stream
        self.every = every or max(1, math.ceil(total / LINES))
        self.done = 0
        self.postfix = ""
        self.last_written = 0

    def update(self, n: int = 1) -> None:
        self.done += n
        if self.done - self.last_written >= self.every or self.done == self.total:
            self._write()

    def set_postfix_str(self, text: str, refresh: bool = True) -> None:
        self.postfix = text

    def close(self) -> None:
        if self.done != self.last_written:
            self._write()

    def _write(self) -> None:
        share = f" ({100 * self.done / self.total:.0f}%)" if self.total else ""
        extra = f", {self.postfix}" if self.postfix else ""
        self.stream.write(f"pomsat: {self.name}: {self.done}/{self.total} tasks{share}{extra}\n")
        self.stream.flush()
        self.last_written = self.done


def progress_bar(total: int, name: str, enabled: bool, stream: TextIO | None = None) -> Any:
    """A tqdm bar if ``stream`` (default stderr) is a terminal, plain lines if not, or nothing."""
    out = stream if stream is not None else sys.stderr
    if not enabled:
        return NoProgress()
    if not _is_terminal(out):
        return LineProgress(total, name, out)
    from tqdm import tqdm  # noqa: PLC0415  (loaded only for a bar on a terminal)

    return tqdm(total=total, desc=name, unit="task", file=out, dynamic_ncols=True,
                smoothing=0.1, mininterval=0.2)


def _is_terminal(stream: TextIO) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):  # a closed or unusual stream is no terminal
        return False
