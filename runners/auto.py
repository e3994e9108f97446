"""``pomsat solve --strategy auto`` (the default without class options): any winning strategy,
fast, then as small as the time budget allows; "no-strategy" only when no strategy of any kind
exists.

Climbing the memory size one by one is the wrong schedule: a μ just below the smallest winning
one is often the hardest instance of all (UNSAT, but only after a long search), while a larger μ
is SAT quickly. So, under one wall-clock budget (``--time-limit``, default
:data:`AUTO_BUDGET_S`):

1. memoryless (μ = 1), a short slice: SAT ends the search (minimal);
2. the belief-support algorithm (:mod:`pomsat.compiler.explicit`), a bounded slice: "losing" is
   the answer ``no-strategy`` (no strategy of any kind, complete); "winning" gives a verified
   fallback controller and an upper bound on the memory worth searching;
3. doubling μ = 2, 4, 8, … (two sizes at a time, one per core), then the sizes in between,
   until one is SAT;
4. narrowing between the largest μ proven insufficient and the smallest found, with what is left
   (again two sizes at a time; an UNSAT at μ proves every smaller size insufficient too);
5. if no SAT attempt won, the explicit witness (rerun with the remaining time if its slice was
   too short), else ``unknown``.

A found strategy is reduced to the memory states its play reaches, memory states that behave
alike are merged, and it is verified again, so the
memory reported is what the strategy uses. Each size is tried with the layered encoding and a
deepening k first (a SAT answer often comes at a small k) and then with the complete ``rank``
encoding (its UNSAT is a proof). ``memory_minimal`` says whether every smaller size was
proven insufficient. Every attempt is listed in ``attempts`` (the explicit ones with encoding
``explicit``). The search calls :func:`pomsat.runners.search.solve` once per memory size; nothing
is printed here.
"""

from __future__ import annotations

import dataclasses
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Callable

from pomsat.compiler import __version__
from pomsat.compiler.explicit import ExplicitResult, ExplicitStopped, explicit
from pomsat.compiler.model import Pomdp
from pomsat.compiler.result import (ANSWER_UNKNOWN, EXPLICIT, NO_STRATEGY, PREPROCESS, TIMEOUT, TRIVIAL, WINNING,
                                    explicit_answer)
from pomsat.compiler.shrink import drop_unused_memory, merge_equivalent_memory
from pomsat.compiler.strategy import Strategy, StrategyClass
from pomsat.compiler.verify import verify
from pomsat.runners.registry import Registry, load_registry
from pomsat.runners.search import SolveRequest, SolveResult, solve

#: the budget of the whole schedule when no --time-limit is given, seconds
AUTO_BUDGET_S = 120.0
#: the largest memory size the doubling tries (unless --max-memory says otherwise)
AUTO_MAX_MEMORY = 32
#: shares of the remaining budget: memoryless, explicit, one doubling pair, one narrowing pair
_SLICE = {"memoryless": 0.25, "explicit": 0.25, "double": 0.35, "narrow": 0.5}
#: no attempt is started with less than this many seconds left
_MIN_SLICE_S = 0.5


def auto_class(memory: int) -> StrategyClass:
    """The class searched at ``memory`` states: memoryless at 1, else the obs controller.

    >>> auto_class(1).label(), auto_class(4).label()
    ('memoryless', 'fsc-obs-mu4')
    """
    return StrategyClass("memoryless") if memory == 1 else StrategyClass("fsc", memory, "obs", False)


def doubling(lo: int, cap: int) -> list[int]:
    """The sizes of the doubling stage: powers of two from 2 up to ``cap``, none below ``lo``.

    >>> doubling(2, 32), doubling(3, 10), doubling(2, 1)
    ([2, 4, 8, 16, 32], [4, 8], [])
    """
    out, mu = [], 2
    while mu <= cap:
        if mu >= lo:
            out.append(mu)
        mu *= 2
    return out


def narrowing(lo: int, hi: int, failed: set[int]) -> list[int]:
    """Up to two sizes to try next in [lo, hi - 1], skipping those that already ran out of time:
    the one just below the smallest winner and the middle of the interval.

    >>> narrowing(3, 8, set()), narrowing(3, 8, {7}), narrowing(3, 4, set()), narrowing(5, 5, set())
    ([7, 5], [6, 4], [3], [])
    """
    open_ = [mu for mu in range(lo, hi) if mu not in failed]
    if not open_:
        return []
    picks = [open_[-1]]
    mid = open_[(len(open_) - 1) // 2]
    if mid != picks[0]:
        picks.append(mid)
    return picks


@dataclasses.dataclass
class _State:
    """What the schedule knows so far."""

    lo: int = 1  # every size below lo is proven to have no strategy
    best: Strategy | None = None  # smallest verified winning strategy found by SAT
    best_result: SolveResult | None = None
    failed: set[int] = dataclasses.field(default_factory=set)  # sizes whose attempt gave no answer
    attempts: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    times: dict[str, float] = dataclasses.field(
        default_factory=lambda: {"compile_s": 0.0, "solve_s": 0.0, "verify_s": 0.0, "explicit_s": 0.0})
    explicit: ExplicitResult | None = None
    explicit_timed_out: bool = False

    @property
    def hi(self) -> int | None:
        return self.best.memory if self.best is not None else None


def solve_auto(pomdp: Pomdp, req: SolveRequest, *, max_memory: int = AUTO_MAX_MEMORY,
               registry: Registry | None = None, progress: Callable[[str], None] | None = None) -> SolveResult:
    """Run the schedule of the module's text; ``req`` gives solver, limits and options (its classes,
    encoding and k are ignored: the schedule picks them)."""
    registry = registry or load_registry(req.solvers_file)
    entry = registry.get(req.solver)
    say = progress or (lambda _msg: None)
    budget = req.time_limit if req.time_limit is not None else AUTO_BUDGET_S
    deadline = time.monotonic() + budget
    st = _State()

    def left() -> float:
        return deadline - time.monotonic()

    def sat(mu: int, share: float) -> list[SolveResult]:
        """Size ``mu`` within ``share`` of what is left: the layered encoding with deepening k first
        (SAT is often found at a small k), then the complete rank encoding for the rest."""
        end = time.monotonic() + max(_MIN_SLICE_S, min(left(), share * left()))
        out: list[SolveResult] = []
        for encoding, part in (("layered", 0.5), ("rank", 1.0)):
            slice_s = max(_MIN_SLICE_S, part * (end - time.monotonic()))
            workdir = req.workdir / f"mu{mu}-{encoding}" if req.workdir else None
            sub = dataclasses.replace(req, classes=(auto_class(mu),), encoding=encoding, k="auto",
                                      time_limit=slice_s, workdir=workdir)
            say(f"auto: memory {mu}, {encoding} encoding, {slice_s:.1f} s")
            r = solve(pomdp, sub, registry)
            out.append(r)
            if r.answer != ANSWER_UNKNOWN or r.status in (PREPROCESS, TRIVIAL) or end - time.monotonic() < _MIN_SLICE_S:
                break
        return out

    def take(mu: int, results: list[SolveResult]) -> None:
        for r in results:
            take_one(mu, r)
        if not any(r.answer != ANSWER_UNKNOWN for r in results):
            st.failed.add(mu)

    def take_one(mu: int, r: SolveResult) -> None:
        for key in ("compile_s", "solve_s", "verify_s"):
            st.times[key] += r.times.get(key, 0.0)
        st.attempts.extend(r.attempts)
        if r.answer == WINNING and r.strategy is not None:
            strategy = merge_equivalent_memory(drop_unused_memory(pomdp, r.strategy))
            if strategy is not r.strategy and not verify(pomdp, strategy).ok:
                strategy = r.strategy  # cannot happen (same play); keep the verified one
            if st.best is None or strategy.memory < st.best.memory:
                st.best, st.best_result = strategy, r
        elif r.answer == NO_STRATEGY and r.complete:
            st.lo = max(st.lo, mu + 1)

    def pair(mus: list[int], share: float) -> None:
        if len(mus) == 1 or left() < 2 * _MIN_SLICE_S:
            for mu in mus:
                if left() > _MIN_SLICE_S:
                    take(mu, sat(mu, share))
            return
        with ThreadPoolExecutor(max_workers=2) as pool:
            futures = [(mu, pool.submit(sat, mu, share)) for mu in mus]
            for mu, fut in futures:
                take(mu, fut.result())

    # 1. memoryless
    first = sat(1, _SLICE["memoryless"])
    if first[0].status in (PREPROCESS, TRIVIAL):  # decided without a solver, for every class
        return first[0]
    take(1, first)
    if st.best is not None:
        return _finish(pomdp, st, entry.name)

    # 2. the belief-support algorithm, bounded
    _run_explicit(pomdp, st, time.monotonic() + max(_MIN_SLICE_S, _SLICE["explicit"] * left()), say)
    if st.explicit is not None and not st.explicit.winning:
        return _finish(pomdp, st, entry.name)
    cap = max_memory
    if st.explicit is not None and st.explicit.strategy is not None:
        cap = min(cap, st.explicit.strategy.memory - 1)  # larger SAT strategies are no smaller

    # 3. doubling, two sizes at a time; then the sizes in between, smallest first
    sizes = doubling(st.lo, cap)
    sizes += [mu for mu in range(2, cap + 1) if mu not in sizes]
    while st.best is None and left() > _MIN_SLICE_S:
        batch = [mu for mu in sizes if mu >= st.lo and mu not in st.failed][:2]
        if not batch:
            break
        sizes = [mu for mu in sizes if mu not in batch]
        pair(batch, _SLICE["double"])

    # 4. narrowing
    while st.best is not None and left() > _MIN_SLICE_S:
        picks = narrowing(st.lo, st.hi or 1, st.failed)
        if not picks:
            break
        pair(picks, _SLICE["narrow"])

    # 5. the explicit witness, or the explicit algorithm with what is left
    if st.best is None and st.explicit is None and left() > _MIN_SLICE_S:
        _run_explicit(pomdp, st, deadline, say)
    return _finish(pomdp, st, entry.name)


def _run_explicit(pomdp: Pomdp, st: _State, until: float, say: Callable[[str], None]) -> None:
    say(f"auto: belief-support algorithm, {max(0.0, until - time.monotonic()):.1f} s")
    t0 = time.perf_counter()
    record: dict[str, Any] = {"memory": None, "k": None, "encoding": "explicit", "complete": True}
    try:
        st.explicit = explicit(pomdp, stop=lambda: time.monotonic() > until)
    except ExplicitStopped:
        st.explicit_timed_out = True
        record.update(status=TIMEOUT, complete=False)
    elapsed = time.perf_counter() - t0
    st.times["explicit_s"] += elapsed
    record["solve_s"] = round(elapsed, 4)
    if st.explicit is not None:
        record.update(status=EXPLICIT, answer=explicit_answer(st.explicit.winning),
                      supports=st.explicit.supports, pairs=st.explicit.pairs)
        if st.explicit.strategy is not None:
            t1 = time.perf_counter()
            ok = verify(pomdp, st.explicit.strategy).ok
            st.times["verify_s"] += time.perf_counter() - t1
            record.update(memory=st.explicit.strategy.memory, verified=ok)
            if not ok:  # an internal error: never report an unverified strategy
                st.explicit = dataclasses.replace(st.explicit, strategy=None,
                                                  witness_note="internal error: the witness failed verification")
    st.attempts.append(record)


def _finish(pomdp: Pomdp, st: _State, solver_name: str) -> SolveResult:
    """The answer from what the schedule found."""
    ex = st.explicit
    if st.best is not None and st.best_result is not None:
        r = st.best_result
        out = SolveResult(pomdp=pomdp, strategy_class=st.best.cls, encoding="rank", solver=dict(r.solver),
                          answer=WINNING, complete=True, verified=True, cnf=dict(r.cnf), strategy=st.best,
                          status=r.status, reason=r.reason)
        out.memory_minimal = st.lo >= st.best.memory
    elif ex is not None and not ex.winning:
        out = SolveResult(pomdp=pomdp, strategy_class=auto_class(st.lo), encoding="explicit",
                          solver={"name": "explicit", "version": __version__}, answer=NO_STRATEGY,
                          complete=True, status=EXPLICIT,
                          reason=f"no strategy of any kind (belief-support algorithm): {ex.reason}")
    elif ex is not None and ex.strategy is not None:
        out = SolveResult(pomdp=pomdp, strategy_class=ex.strategy.cls, encoding="explicit",
                          solver={"name": "explicit", "version": __version__}, answer=WINNING, complete=True,
                          verified=True, strategy=ex.strategy, status=EXPLICIT,
                          reason=f"the belief-support algorithm's witness ({ex.witness_supports} supports); "
                                 "no smaller strategy found by SAT")
        out.memory_minimal = st.lo >= ex.strategy.memory
    else:
        why = ("general strategies win, but " + ex.witness_note if ex is not None
               else "time limit reached before any attempt decided")
        out = SolveResult(pomdp=pomdp, strategy_class=auto_class(st.lo), encoding="rank",
                          solver={"name": solver_name, "version": None}, answer=ANSWER_UNKNOWN,
                          complete=False, status=TIMEOUT if st.explicit_timed_out or st.failed else None,
                          reason=f"{why}; every memory size below {st.lo} proven insufficient")
    out.times = dict(st.times)
    out.attempts = st.attempts
    return out
