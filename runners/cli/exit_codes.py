"""The exit codes of every ``pomsat`` command, in one place, so that scripts can rely on them.

======  ==========================================================================================
code    meaning
======  ==========================================================================================
0       done (any answer, ``unknown`` included)
1       a check failed (``verify`` / ``decode`` of a losing strategy), a result could not be
        written (a full disk: one line naming the path and errno) or an internal error
2       bad input or usage (one line on stderr naming the file, line or option)
10      ``run``: SAT (a checked model); ``solve`` / ``explicit --exit-status``: winning
20      ``run``: UNSAT; ``solve`` / ``explicit --exit-status``: no strategy / losing
130     interrupted (Ctrl-C), after the command's own clean-up
======  ==========================================================================================

``pomsat run`` exits 10 / 20 / 0 like a competition solver, so it can stand in for one; ``solve``
and ``explicit`` do so only with ``--exit-status`` (by default they exit 0 whatever the answer).
"""

from __future__ import annotations

import argparse
from typing import Final

from pomsat.compiler.result import LOSING, NO_STRATEGY, SAT, UNSAT, WINNING

DONE: Final = 0
CHECK_FAILED: Final = 1
INTERNAL_ERROR: Final = 1
WRITE_FAILED: Final = 1
USAGE: Final = 2
SATISFIABLE: Final = 10
UNSATISFIABLE: Final = 20
INTERRUPTED: Final = 130

_FOR_ANSWER: Final = {WINNING: SATISFIABLE, NO_STRATEGY: UNSATISFIABLE, LOSING: UNSATISFIABLE}
_FOR_STATUS: Final = {SAT: SATISFIABLE, UNSAT: UNSATISFIABLE}


def for_answer(answer: str | None) -> int:
    """The ``--exit-status`` code of an answer: 10 winning, 20 no-strategy / losing, else 0.

    >>> for_answer("winning"), for_answer("losing"), for_answer("no-strategy"), for_answer("unknown")
    (10, 20, 20, 0)
    """
    return _FOR_ANSWER.get(answer or "", DONE)


def for_status(status: str | None) -> int:
    """``pomsat run``'s code for a run status, as a competition solver's: 10 SAT, 20 UNSAT, else 0.

    >>> for_status("SAT"), for_status("UNSAT"), for_status("TIMEOUT")
    (10, 20, 0)
    """
    return _FOR_STATUS.get(status or "", DONE)


def add_exit_status_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--exit-status", action="store_true",
                   help="exit 10 if winning, 20 if no strategy / losing, 0 if unknown (default: 0 for any answer)")
