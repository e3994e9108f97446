"""The belief-support algorithm as plain data, for ``pomsat explicit`` and for a suite's child process.

:func:`explicit_summary` runs :func:`pomsat.compiler.explicit.explicit`, checks its witness with
the independent verifier and returns what ``pomsat explicit --json`` prints. :mod:`pomsat.runners.experiments.tasks`
calls :func:`explicit_task` in a child process through :func:`~pomsat.runners.process.child.call_in_child`,
so that a task's time and memory limits hold for the algorithm (it is exponential): plain data in
(the model's source, target and avoid specs), plain data out.
"""

from __future__ import annotations

import time
from typing import Any, Sequence

from pomsat.compiler.explicit import explicit
from pomsat.compiler.load import load_model
from pomsat.compiler.model import Pomdp
from pomsat.compiler.result import explicit_answer
from pomsat.compiler.strategy.verify import verify


def explicit_summary(pomdp: Pomdp) -> tuple[dict[str, Any], bool]:
    """The algorithm's answer, figures and verified witness; and False if the witness failed the verifier.

    >>> from pomsat.compiler.formats.native import from_dict
    >>> p = from_dict({"states": ["s", "G"], "actions": ["go"], "initial": "s", "targets": ["G"],
    ...                "transitions": {"s": {"go": {"G": 1}}}})
    >>> data, ok = explicit_summary(p)
    >>> data["answer"], data["verified"], data["strategy"]["actions"], ok
    ('winning', True, {'m0': {'s': ['go']}}, True)
    """
    start = time.perf_counter()
    result = explicit(pomdp)
    elapsed = time.perf_counter() - start
    verified, verify_s, reason = False, 0.0, result.reason
    if result.strategy is not None:
        t1 = time.perf_counter()
        verdict = verify(pomdp, result.strategy)
        verify_s = time.perf_counter() - t1
        verified = verdict.ok
        if not verdict.ok:
            reason += f"; internal error: its witness failed verification: {verdict.reason}"
    elif result.winning:
        reason += f" (no witness controller: {result.witness_note})"
    strategy = result.strategy.to_named(pomdp) if result.strategy is not None and verified else None
    data = {
        "answer": explicit_answer(result.winning),
        "supports": result.supports,
        "pairs": result.pairs,
        "states": pomdp.num_states,
        "time_s": round(elapsed, 6),
        "verify_s": round(verify_s, 6),
        "reason": reason,
        "class": result.strategy.cls.as_dict() if strategy and result.strategy is not None else None,
        "verified": verified,
        "witness_supports": result.witness_supports,
        "strategy": strategy,
    }
    return data, result.strategy is None or verified


def explicit_task(source: str, targets: Sequence[str] = (), avoid: Sequence[str] = ()) -> dict[str, Any]:
    """Load the model and summarise the belief-support algorithm on it (the child's function)."""
    return explicit_summary(load_model(source, targets=targets, avoid=avoid))[0]
