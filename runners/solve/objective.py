"""``pomsat solve MODEL --objective 'GF a'`` with no class options: a fixed schedule for the
infinite-play objectives (Büchi, co-Büchi, safety; docs/semantics.md "Objectives").

The default answer path (:mod:`pomsat.runners.solve.auto`) races engines that decide reachability
only (the traps engine, the memoryless quotient), so a model with an acceptance comes here
instead, under the same ``--time-limit`` (the whole command's wall clock):

1. Büchi (and safety): the belief-support algorithm, exact for general strategies, for at most
   half the budget. ``losing`` is the answer ``no-strategy`` (no strategy of any kind);
   ``winning`` comes with its witness controller, verified.
2. SAT with the complete rank encoding, memory 1, 2, 3, ... (memoryless, then the obs
   controller) up to ``--max-memory`` and below the witness's memory, in the rest of the budget:
   the first size that wins is the smallest (every smaller one was refuted by a complete UNSAT).
   Co-Büchi has no belief-support decision (almost-sure co-Büchi is undecidable for general
   strategies), so only this step runs, and its answer is "winning" or ``unknown`` — or
   ``no-strategy`` when an initial state lies outside the perfect-information MDP's almost-sure
   region (no strategy of any kind wins then, as for reachability).
"""

from __future__ import annotations

import dataclasses
import time
from typing import Callable

from pomsat.compiler.explicit import ExplicitStopped, explicit
from pomsat.compiler.model import Pomdp
from pomsat.compiler.result import (ANSWER_UNKNOWN, EXPLICIT, NO_STRATEGY, PREPROCESS, TIMEOUT, WINNING,
                                    explicit_answer)
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.compiler.strategy.verify import verify
from pomsat.runners.solve.search import SolveRequest, SolveResult, solve

#: the default whole-command budget, as the auto path's
DEFAULT_BUDGET_S = 120.0


def _cls(memory: int) -> StrategyClass:
    return StrategyClass("memoryless") if memory == 1 else StrategyClass("fsc", memory, "obs", False)


def solve_objective(pomdp: Pomdp, req: SolveRequest, *, max_memory: int, started: float | None = None,
                    progress: Callable[[str], None] | None = None) -> SolveResult:
    """The schedule of the module docstring; ``started`` is the command's ``time.monotonic()``."""
    acc = pomdp.acceptance
    assert acc is not None, "solve_objective is for Büchi and co-Büchi models"
    say = progress or (lambda _msg: None)
    t0 = time.monotonic() if started is None else started
    budget = req.time_limit if req.time_limit is not None else DEFAULT_BUDGET_S
    deadline = t0 + budget
    attempts: list[dict] = []
    witness = None
    explicit_result = None
    if acc.kind == "buchi":
        say(f"objective: belief-support algorithm, up to {budget / 2:.1f} s")
        e0 = time.monotonic()
        half = e0 + max(0.0, (deadline - e0) / 2)
        record = {"memory": None, "k": None, "encoding": "explicit", "complete": True}
        try:
            explicit_result = explicit(pomdp, stop=lambda: time.monotonic() > half)
        except ExplicitStopped:
            record.update(status=TIMEOUT, complete=False)
        record["solve_s"] = round(time.monotonic() - e0, 4)
        if explicit_result is not None:
            record.update(status=EXPLICIT, answer=explicit_answer(explicit_result.winning),
                          supports=explicit_result.supports, pairs=explicit_result.pairs)
        attempts.append(record)
        if explicit_result is not None and not explicit_result.winning:
            out = SolveResult(pomdp=pomdp, strategy_class=StrategyClass(), encoding="explicit",
                              solver={"name": "explicit", "version": None}, answer=NO_STRATEGY, complete=True,
                              status=EXPLICIT, attempts=attempts,
                              reason=f"no strategy of any kind (belief-support algorithm, {acc.label()}): "
                                     f"{explicit_result.reason}")
            return out
        if explicit_result is not None and explicit_result.strategy is not None:
            v0 = time.perf_counter()
            verdict = verify(pomdp, explicit_result.strategy)
            record.update(memory=explicit_result.strategy.memory, verified=verdict.ok,
                          verify_s=round(time.perf_counter() - v0, 4))
            if verdict.ok:  # never report an unverified strategy
                witness = explicit_result.strategy
    top = max_memory if witness is None else min(max_memory, witness.memory - 1)
    sat: SolveResult | None = None
    if top >= 1 and deadline - time.monotonic() > 0.05:
        classes = tuple(_cls(mu) for mu in range(1, top + 1))
        say(f"objective: SAT, rank encoding, memory 1..{top}, {deadline - time.monotonic():.1f} s")
        sub = dataclasses.replace(req, classes=classes, encoding="rank", k="auto",
                                  time_limit=max(0.05, deadline - time.monotonic()), jobs=1, prepass=False)
        sat = solve(pomdp, sub)
        attempts += sat.attempts
        if sat.answer == WINNING:
            sat.attempts = attempts
            sat.reason = (sat.reason + "; " if sat.reason else "") + (
                "smaller than the belief-support witness" if witness is not None else "found by SAT")
            return sat
    if witness is not None:
        refuted = sat is not None and sat.answer == NO_STRATEGY and sat.complete
        out = SolveResult(pomdp=pomdp, strategy_class=witness.cls, encoding="explicit",
                          solver={"name": "explicit", "version": None}, answer=WINNING, complete=True,
                          verified=True, strategy=witness, status=EXPLICIT, attempts=attempts,
                          memory_minimal=refuted or witness.memory == 1,
                          reason=f"the belief-support algorithm's witness ({explicit_result.supports} supports); "
                                 + ("every smaller memory size refuted by SAT" if refuted else
                                    "no smaller strategy found by SAT"))
        return out
    if sat is not None:
        sat.attempts = attempts
        if sat.answer == NO_STRATEGY and sat.status != PREPROCESS:
            # UNSAT of every size up to --max-memory: no strategy of those sizes, but a larger one may win
            sat.answer, sat.complete = ANSWER_UNKNOWN, False
            why = ("co-Büchi has no general decision procedure" if acc.kind == "cobuchi"
                   else "the belief-support algorithm did not finish")
            sat.reason = f"no strategy with at most {top} memory states (complete rank encoding); a larger one may win ({why})"
        return sat
    return SolveResult(pomdp=pomdp, strategy_class=_cls(1), encoding="rank", solver={"name": req.solver},
                       attempts=attempts, status=TIMEOUT, reason="the time limit was reached before any answer")
