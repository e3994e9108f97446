"""The cheap pass before a μ-memory SAT search: a memoryless strategy, embedded into the asked class.

A μ-memory instance grows with μ² (Escape at μ = 5: 2.9M clauses), a memoryless one does not. A
winning memoryless strategy is also a winning strategy of an FSC class that can express it
(:mod:`pomsat.compiler.strategy.embed`), so before the μ-memory attempts of ``pomsat solve --strategy fsc
--memory MU`` (μ ≥ 2, one memory size) :func:`memoryless_first` runs the same search
(:func:`pomsat.runners.solve.search.solve`, recursively) for the memoryless class under a small budget
(:func:`prepass_budget`: a share of the time limit, or without one a budget in proportion to
the model's size), embeds the shrunk, verified strategy it finds and verifies the
embedding again. Only a verified embedding answers (``winning``); a memoryless ``no-strategy``,
``unknown``, a time-out or a strategy that does not fit leaves the search to go on unchanged, so
the pass never answers ``no-strategy`` and never changes an answer the search gives, except that
``winning`` may come sooner (the pass's time comes out of the same time limit).

For the paper controller the memoryless search asks for a *deterministic* strategy: its supports
are single actions, at most one per action, so the embedding fits whenever μ is at least the
number of actions (and all initial observations start with the same action); with fewer memory
states the pass is skipped without a solver call (Hallway and RockSample at μ = 2). The record of
the pass is the result's ``prepass`` object; its solver calls are on ``attempts``, each marked
``"prepass": "memoryless-embedding"``.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any, Callable

from pomsat.compiler.strategy.embed import embed_memoryless
from pomsat.compiler.model import Pomdp
from pomsat.compiler.result import NO_STRATEGY, WINNING
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.compiler.strategy.verify import verify

#: runners/solve/search.py imports this module, so its types are not named here: a request is a
#: ``SolveRequest``, a result a ``SolveResult``, and the search is handed in as ``search``
Request = Any
Result = Any

KIND = "memoryless-embedding"
#: the pass may spend this share of the time limit (at least PREPASS_FLOOR_S), and
#: PREPASS_NO_LIMIT_S without one: a winning memoryless search of Escape8 takes about 1 s at load
#: 2.6 on 2 cores, and a losing one (comb:1, rocks:4) spends the whole budget (results/speed/README.md)
PREPASS_SHARE = 0.1
PREPASS_FLOOR_S = 1.0
PREPASS_NO_LIMIT_S = 2.0
#: without a time limit the pass may also take this many seconds per transition of the model:
#: a fixed 2 s was too little for a big model on a slower machine (Escape12's memoryless search
#: took 7.2 s, 15 µs per transition, on 2026-12-18, so the μ = 5 search ran instead: 146 s),
#: and a size-bound budget keeps the time a losing pass wastes in proportion to the model, as
#: compiling the μ-memory instance is
PREPASS_PER_TRANSITION_S = 40e-6

EMBEDDED = "embedded"
DID_NOT_FIT = "did not fit"
SKIPPED = "skipped"
NO_MEMORYLESS = "no memoryless strategy"
UNDECIDED = "no memoryless answer"
REJECTED = "embedding rejected by the verifier"


def applies(req: Request) -> bool:
    """The pass runs for one fixed memory size μ ≥ 2 of an FSC class, when the request asks for it.

    >>> from types import SimpleNamespace as Asked
    >>> applies(Asked(classes=(StrategyClass("fsc", 2),), prepass=True))
    True
    >>> applies(Asked(classes=StrategyClass.from_options("fsc", "auto"), prepass=True))  # mu=1 is memoryless
    False
    """
    return req.prepass and len(req.classes) == 1 and req.classes[0].kind == "fsc" and req.classes[0].memory >= 2


def prepass_budget(time_limit: float | None, remaining: float | None, transitions: int = 0) -> float:
    """Seconds the pass may take: a share of the time limit, never more than what is left;
    without a limit 2 s or 40 µs per transition of the model, whichever is more.

    >>> prepass_budget(120.0, 120.0), prepass_budget(5.0, 5.0), prepass_budget(60.0, 0.5), prepass_budget(None, None)
    (12.0, 1.0, 0.5, 2.0)
    >>> round(prepass_budget(None, None, transitions=464_820), 1)  # Escape12
    18.6
    """
    if time_limit is None:
        budget = max(PREPASS_NO_LIMIT_S, PREPASS_PER_TRANSITION_S * transitions)
    else:
        budget = max(PREPASS_FLOOR_S, PREPASS_SHARE * time_limit)
    return budget if remaining is None else max(0.0, min(budget, remaining))


def memoryless_class(cls: StrategyClass) -> StrategyClass:
    """The memoryless class searched before ``cls``: deterministic for a deterministic class or the paper controller.

    >>> memoryless_class(StrategyClass("fsc", 4, "paper")).label(), memoryless_class(StrategyClass("fsc", 2)).label()
    ('memoryless-det', 'memoryless')
    """
    return StrategyClass.from_options("memoryless", deterministic=cls.deterministic or cls.paper_controller)[0]


def used_actions(pomdp: Pomdp) -> int:
    """How many actions some non-absorbing state enables (the most supports a deterministic strategy has)."""
    return len({a for acts in pomdp.obs_enabled() for a in acts})


def memoryless_first(pomdp: Pomdp, req: Request, result: Result,
                     search: Callable[[Request], Result], remaining: float | None,
                     progress: Callable[[str], None]) -> bool:
    """Run the pass for ``req`` (see the module's text) and put it on ``result``; True if it answered ``winning``.

    ``search``: the search of runners/solve/search.py for a request (its registry, progress and cancel
    token bound); ``remaining``: seconds left of the time limit (None: no limit).

    ``result`` gets ``prepass`` (kind, outcome, reason, budget_s, wall_s), the memoryless search's
    attempts (marked) and times; when the embedding wins also the answer, the strategy of the asked
    class and the deciding attempt's k, instance size, solver and status.
    """
    started = time.perf_counter()
    cls = req.classes[0]
    record: dict[str, Any] = {"kind": KIND, "class": memoryless_class(cls).label()}
    result.prepass = record
    if cls.paper_controller and cls.memory < used_actions(pomdp):
        record.update(outcome=SKIPPED, wall_s=0.0,
                      reason=f"{cls.memory} memory states, {used_actions(pomdp)} actions: a memoryless strategy "
                             "may need one memory state per action")
        return False
    budget = prepass_budget(req.time_limit, remaining, pomdp.trans.num_transitions)
    record["budget_s"] = round(budget, 4)
    sub = dataclasses.replace(req, classes=(memoryless_class(cls),), time_limit=budget, prepass=False, certify=False)
    progress(f"prepass: {sub.classes[0].label()} for at most {budget:.1f}s")
    found = search(sub)
    result.attempts += [dict(a, prepass=KIND) for a in found.attempts]
    result.race += [dict(r, prepass=KIND) for r in found.race]
    for key, value in found.times.items():
        result.times[key] = result.times.get(key, 0.0) + value
    outcome, embedded = _embed(pomdp, found, cls, result)
    record.update(outcome=outcome, reason=embedded, wall_s=round(time.perf_counter() - started, 4))
    if outcome != EMBEDDED:
        return False
    result.answer, result.complete = WINNING, True
    result.k, result.cnf, result.status = found.k, dict(found.cnf), found.status
    result.solver = dict(found.solver)
    return True


def _embed(pomdp: Pomdp, found: Result, cls: StrategyClass, result: Result) -> tuple[str, str]:
    """The pass's outcome and reason; a verified embedding goes onto ``result``."""
    if found.answer != WINNING or found.strategy is None:
        outcome = NO_MEMORYLESS if found.answer == NO_STRATEGY else UNDECIDED
        return outcome, f"memoryless: {found.answer}" + (f" ({found.reason})" if found.reason else "")
    t0 = time.perf_counter()
    emb = embed_memoryless(pomdp, found.strategy, cls)
    if emb is None:
        return DID_NOT_FIT, f"the memoryless strategy cannot be written as {cls.label()}"
    verdict = verify(pomdp, emb)
    result.times["verify_s"] = result.times.get("verify_s", 0.0) + time.perf_counter() - t0
    if not verdict.ok:  # never trusted: the search goes on as if there had been no pass
        return REJECTED, verdict.reason
    result.strategy, result.verified = emb, True
    result.reason = f"a memoryless strategy (k={found.k}) embedded into {cls.label()}: {verdict.reason}"
    return EMBEDDED, result.reason
