"""The words pomsat's results are written in: answers, run statuses, verdicts, and limits.

Every command, record, report and test uses these constants rather than spelling the strings, so
a word means one thing everywhere. As in BenchExec's ``result`` module, three things are kept apart:

* the **status** of a run: what happened to the process that decided (a SAT solver's ``SAT``,
  ``UNSAT``, ``UNKNOWN``; a limit pomsat enforced, ``TIMEOUT`` or ``MEMOUT``; a signal pomsat did
  not send, ``CRASH``; untrustworthy output, ``ERROR``), or how the question was decided without a
  solver (``PREPROCESS``: an initial state outside the MDP winning region; ``TRIVIAL``: every
  initial state is a target; ``EXPLICIT``: the belief-support algorithm finished);
* the **answer** to the question "is there a winning strategy of this class?": ``winning``
  (a verified strategy), ``no-strategy`` (UNSAT of a complete encoding), ``losing`` (the explicit
  algorithm: no strategy of any class wins), or ``unknown``;
* the **verdict**, an answer judged against what was expected: ``right``, ``wrong``,
  ``unverified`` (nothing to compare with) or ``unknown`` (no answer to judge).

The values are plain strings, so JSON records, YAML files and CSV tables hold exactly these words.
This module is pure: no I/O, no processes.
"""

from __future__ import annotations

from typing import Final

# -- statuses -------------------------------------------------------------------------------------
SAT: Final = "SAT"
UNSAT: Final = "UNSAT"
UNKNOWN: Final = "UNKNOWN"
TIMEOUT: Final = "TIMEOUT"
MEMOUT: Final = "MEMOUT"
CRASH: Final = "CRASH"
ERROR: Final = "ERROR"
PREPROCESS: Final = "PREPROCESS"
TRIVIAL: Final = "TRIVIAL"
EXPLICIT: Final = "EXPLICIT"

#: what one solver run can end in (:mod:`pomsat.runners.solvers.run`)
SOLVER_STATUSES: Final = (SAT, UNSAT, UNKNOWN, TIMEOUT, MEMOUT, CRASH, ERROR)
#: every status a record may carry
STATUSES: Final = (*SOLVER_STATUSES, PREPROCESS, TRIVIAL, EXPLICIT)
#: the statuses a SAT solver decides the formula with
SOLVER_ANSWERS: Final = (SAT, UNSAT)

#: the executor's name of the limit that stopped a process -> the status it means
#: a run stopped at the output limit printed too much to be trusted or read: an ERROR
_LIMIT_STATUS: Final = {"time": TIMEOUT, "cpu": TIMEOUT, "memory": MEMOUT, "output": ERROR}
LIMITS: Final = tuple(_LIMIT_STATUS)


def status_for_limit(limit: str) -> str:
    """The status of a run stopped at ``limit`` (``time``, ``cpu``, ``memory`` or ``output``).

    >>> status_for_limit("cpu"), status_for_limit("memory"), status_for_limit("output")
    ('TIMEOUT', 'MEMOUT', 'ERROR')
    """
    try:
        return _LIMIT_STATUS[limit]
    except KeyError:
        raise ValueError(f"unknown limit {limit!r} (expected one of: {', '.join(LIMITS)})") from None


# -- answers --------------------------------------------------------------------------------------
WINNING: Final = "winning"
NO_STRATEGY: Final = "no-strategy"
LOSING: Final = "losing"
ANSWER_UNKNOWN: Final = "unknown"

#: every answer, in the order reports list them
ANSWERS: Final = (WINNING, NO_STRATEGY, LOSING, ANSWER_UNKNOWN)
#: answers that decide the question (``losing`` is the explicit algorithm's "no strategy at all")
DECIDED: Final = (WINNING, NO_STRATEGY, LOSING)
#: answers a suite's ``expected`` may name (the decided ones)
EXPECTABLE: Final = DECIDED

#: answers that say the same thing about a strategy class (no strategy of any class: none of this one)
_SAME: Final = {LOSING: NO_STRATEGY}


def is_decided(answer: str | None) -> bool:
    """True for an answer that decides the question.

    >>> is_decided("winning"), is_decided("losing"), is_decided("unknown"), is_decided(None)
    (True, True, False, False)
    """
    return answer in DECIDED


def same_answer(a: str | None, b: str | None) -> bool:
    """The two answers say the same thing about a class (``losing``: no strategy of any class, so none of it).

    >>> same_answer("losing", "no-strategy"), same_answer("winning", "winning"), same_answer("winning", "losing")
    (True, True, False)
    """
    return a == b or (a is not None and b is not None and _SAME.get(a, a) == _SAME.get(b, b))


def explicit_answer(winning: bool) -> str:
    """The answer of the belief-support algorithm, which always decides.

    >>> explicit_answer(True), explicit_answer(False)
    ('winning', 'losing')
    """
    return WINNING if winning else LOSING


# -- verdicts -------------------------------------------------------------------------------------
RIGHT: Final = "right"
WRONG: Final = "wrong"
UNVERIFIED: Final = "unverified"
VERDICT_UNKNOWN: Final = "unknown"

VERDICTS: Final = (RIGHT, WRONG, UNVERIFIED, VERDICT_UNKNOWN)


def verdict(answer: str | None, expected: str | None) -> str:
    """An answer judged against the expected one; ``losing`` and ``no-strategy`` agree.

    >>> verdict("winning", "winning"), verdict("losing", "no-strategy"), verdict("winning", "losing")
    ('right', 'right', 'wrong')
    >>> verdict("winning", None), verdict("unknown", "winning")
    ('unverified', 'unknown')
    """
    if not is_decided(answer):
        return VERDICT_UNKNOWN
    if expected is None:
        return UNVERIFIED
    return RIGHT if same_answer(answer, expected) else WRONG


def solver_verdict(answer: str | None, expected: str | None = None, model_checked: bool = False) -> str:
    """A SAT solver's answer (SAT, UNSAT or None) judged against ``expected`` (SAT or UNSAT).

    Without ``expected``, a SAT answer whose model was checked against the CNF is right (the model
    proves it) and any other answer unverified.

    >>> solver_verdict("SAT", "sat"), solver_verdict("UNSAT", "SAT"), solver_verdict(None, "SAT")
    ('right', 'wrong', 'unknown')
    >>> solver_verdict("SAT", model_checked=True), solver_verdict("UNSAT")
    ('right', 'unverified')
    """
    if answer is None:
        return VERDICT_UNKNOWN
    if expected is not None:
        want = expected.upper()
        if want not in SOLVER_ANSWERS:
            raise ValueError(f"expected answer must be SAT or UNSAT, not {expected!r}")
        return RIGHT if answer == want else WRONG
    return RIGHT if answer == SAT and model_checked else UNVERIFIED


# -- instance files -------------------------------------------------------------------------------
#: the expected status of a CNF instance nobody has decided (``instances.csv``; SAT and UNSAT otherwise)
INSTANCE_UNKNOWN: Final = "unknown"
