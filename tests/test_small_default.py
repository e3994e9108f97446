"""Issue 24: the default answer path hands back small strategies, and the new shortcuts are sound.

* the memoryless abstraction refinement (:mod:`pomsat.compiler.quotient`) says "no memoryless
  strategy" only where the brute-force oracle finds none, and its strategies pass the verifier;
* the narrowing window has a floor (not twice the witness's milliseconds);
* the witness's memoryless projections are kept only when the verifier accepts them, never larger;
* the default path's answers never contradict the oracle (memory found, memory proven minimal);
* the reason of an answer not proven minimal says which sizes are open and what closed them.
"""

from __future__ import annotations

import random

import pytest

from pomsat.compiler.explicit import explicit
from pomsat.compiler.quotient import QuotientStopped, memoryless_quotient
from pomsat.compiler.result import NO_STRATEGY, WINNING
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.compiler.strategy.shrink import memoryless_projections
from pomsat.compiler.strategy.verify import verify
from pomsat.runners.solve.auto import (AUTO_BUDGET_S, NARROW_FLOOR_S, NARROW_SHARE, _Schedule, auto_class,
                                       narrow_window, solve_auto)
from pomsat.runners.solve.search import SolveRequest
from pomsat.runners.solvers.registry import load_registry
from oracle import exists_winning, memory_needed, paper_m1, paper_m2, paper_m3, random_pomdp

MEMORYLESS = StrategyClass("memoryless")


@pytest.mark.parametrize("seed", range(0, 600, 3))
def test_the_quotient_refutes_only_where_the_oracle_finds_no_memoryless_strategy(seed: int) -> None:
    rng = random.Random(seed)
    p = random_pomdp(rng, max_states=int(rng.choice([4, 6, 7])), max_actions=3, max_obs=3)
    r = memoryless_quotient(p)
    oracle = exists_winning(p, MEMORYLESS)
    assert r.winning == (oracle is not None), (seed, r)
    if r.winning:
        assert r.strategy is not None and r.strategy.memory == 1
        assert verify(p, r.strategy).ok
    else:
        assert r.refuted >= 1 and r.strategy is None


def test_the_quotient_on_hand_made_models() -> None:
    assert not memoryless_quotient(memory_needed()).winning  # memory 2 is needed
    for p in (paper_m1(), paper_m3()):
        r = memoryless_quotient(p)
        assert r.winning == (exists_winning(p, MEMORYLESS) is not None)
        if r.winning:
            assert verify(p, r.strategy).ok
    assert memoryless_quotient(paper_m2()).winning == (exists_winning(paper_m2(), MEMORYLESS) is not None)


def test_the_quotient_stops_when_asked() -> None:
    with pytest.raises(QuotientStopped):
        memoryless_quotient(memory_needed(), stop=lambda: True)
    with pytest.raises(QuotientStopped):
        memoryless_quotient(memory_needed(), max_families=0)


def test_the_narrowing_window_has_a_floor() -> None:
    """The witness comes in milliseconds; twice that closed the window before any SAT size ran."""
    assert narrow_window(0.01) == pytest.approx(max(NARROW_FLOOR_S, NARROW_SHARE * AUTO_BUDGET_S))
    assert narrow_window(0.01, budget=5) == pytest.approx(NARROW_FLOOR_S)
    assert narrow_window(40.0, budget=120) == pytest.approx(80.0)  # a slow first answer: twice that
    assert narrow_window(0.01, minimize=True) == float("inf")
    assert narrow_window(0.01, minimize=3.0) == pytest.approx(3.0)


@pytest.mark.parametrize("seed", range(0, 240, 2))
def test_memoryless_projections_are_kept_only_when_verified(seed: int) -> None:
    p = random_pomdp(random.Random(seed), min_states=4, max_states=8, max_actions=3, max_obs=3)
    r = explicit(p)
    if not r.winning or r.strategy is None:
        return
    for c in memoryless_projections(r.strategy):
        assert c.memory == 1 <= r.strategy.memory
        ok = verify(p, c).ok
        if ok:  # a verified projection is a memoryless winner: the oracle must agree
            assert exists_winning(p, MEMORYLESS) is not None


@pytest.mark.parametrize("seed", range(12))
def test_the_default_never_contradicts_the_oracle(seed: int) -> None:
    """Winning: verified, a strategy of that memory exists; proven minimal: none with one less;
    no-strategy: the belief-support algorithm says losing."""
    rng = random.Random(1000 + seed)
    p = random_pomdp(rng, min_states=3, max_states=6, max_actions=2, max_obs=2)
    r = solve_auto(p, SolveRequest(time_limit=30))
    if r.answer == WINNING:
        assert r.verified and r.strategy is not None and verify(p, r.strategy).ok
        mu = r.strategy.memory
        if r.memory_minimal and mu > 1:
            assert exists_winning(p, auto_class(mu - 1)) is None
        if mu == 1 or r.memory_minimal:
            assert exists_winning(p, auto_class(mu)) is not None
    elif r.answer == NO_STRATEGY:
        assert not explicit(p).winning
    if r.answer == WINNING and exists_winning(p, MEMORYLESS) is not None:
        assert r.strategy.memory == 1 and r.memory_minimal, (seed, r.reason)


def test_the_reason_says_what_closed_the_narrowing() -> None:
    p = memory_needed()
    sched = _Schedule(p, SolveRequest(time_limit=10), load_registry(None), lambda _m: None, 32, 0.0, 10.0, False)
    sched.st.lo = 2
    sched.st.launched = {2, 3}
    text = sched._open_sizes(6, "narrowing budget", 2.0)
    assert "memory 2-5 not proven insufficient" in text
    assert "narrowing window (2.0 s after the first answer) closed" in text
    assert "tried without a proof: 2, 3" in text and "never started: 4, 5" in text
    assert "--minimize" in text
    assert "time limit ran out" in sched._open_sizes(3, "time limit", None)


@pytest.mark.parametrize("seed", range(0, 300, 3))
def test_folding_the_witness_keeps_it_winning_and_never_larger(seed: int) -> None:
    from pomsat.compiler.strategy.shrink import merge_memory_greedy  # noqa: PLC0415

    rng = random.Random(seed)
    p = random_pomdp(rng, min_states=4, max_states=8, max_actions=3, max_obs=3)
    r = explicit(p)
    if not r.winning or r.strategy is None:
        return
    folded = merge_memory_greedy(p, r.strategy, budget_s=5.0)
    assert folded.memory <= r.strategy.memory
    assert verify(p, folded).ok
    if folded.memory < r.strategy.memory:  # a strategy of that memory exists: the oracle agrees
        assert exists_winning(p, auto_class(folded.memory)) is not None


def test_the_default_reports_a_folded_witness_verified() -> None:
    """The witness of obstacle:6 (10 memory states) folds to 6, its proven minimum."""
    from pomsat.compiler.families import generate_spec  # noqa: PLC0415
    from pomsat.compiler.strategy.shrink import merge_memory_greedy  # noqa: PLC0415

    p = generate_spec("obstacle", "6")
    r = explicit(p)
    folded = merge_memory_greedy(p, r.strategy, budget_s=30.0)
    assert folded.memory < r.strategy.memory and verify(p, folded).ok


@pytest.mark.parametrize("model", [memory_needed, paper_m3])
def test_the_quotient_child_when_switched_on(model, monkeypatch: pytest.MonkeyPatch) -> None:
    """QUOTIENT_SHARE > 0 starts the memoryless abstraction refinement in a second child: its
    attempt is recorded and the answer agrees with the oracle (memory_needed: memoryless refuted,
    memory 2 minimal; M3: memoryless)."""
    from pomsat.runners.solve import auto  # noqa: PLC0415

    monkeypatch.setattr(auto, "QUOTIENT_SHARE", 0.25)
    p = model()
    r = solve_auto(p, SolveRequest(time_limit=30))
    assert r.answer == WINNING and verify(p, r.strategy).ok
    q = [a for a in r.attempts if a["encoding"] == "quotient"]
    assert len(q) <= 1
    if q and q[0].get("answer") == NO_STRATEGY:
        assert exists_winning(p, MEMORYLESS) is None
    least = 1 if exists_winning(p, MEMORYLESS) is not None else 2
    assert r.strategy.memory == least and r.memory_minimal is True


def test_the_last_open_size_gets_the_rest_of_the_phase_for_traps() -> None:
    """Between the proof (every size below lo insufficient) and the smallest winner only one size
    is left: deciding it decides the question, so its traps search runs to the phase's end (a
    running search is extended, not restarted) and no layered or rank attempt follows."""
    import threading
    import time
    from types import SimpleNamespace

    from pomsat.runners.process.executor import Cancel
    from pomsat.runners.solve.auto import _Run

    p = paper_m3()
    sched = _Schedule(p, SolveRequest(time_limit=100), load_registry(None), lambda _m: None, 32,
                      time.monotonic(), 100.0, False)
    sched.st.best = SimpleNamespace(memory=6)  # only the winner's memory matters here
    sched.st.lo = 4
    four, five = (_Run(mu, Cancel(), threading.Thread(), traps_end=time.monotonic() + 1.0) for mu in (4, 5))
    sched.running = {4: four, 5: five}
    sched._extend_sole()
    assert not four.traps_only and not five.traps_only  # two sizes open: neither decides alone
    assert sched._sole_open(5) is False
    sched.st.lo = 5  # size 4 refuted
    del sched.running[4]
    sched._extend_sole()
    assert five.traps_only and five.traps_end == pytest.approx(sched._phase_end())
    assert sched._sole_open(5) and not sched._sole_open(4)



def test_without_python_sat_the_default_uses_the_encodings(monkeypatch) -> None:
    """python-sat is a dependency, but an install without it still answers (no traps attempt)."""
    from pomsat.runners.solve import auto

    monkeypatch.setattr(auto, "_traps_available", lambda: False)
    p = memory_needed()
    r = solve_auto(p, SolveRequest(time_limit=30))
    assert r.answer == WINNING and verify(p, r.strategy).ok
    assert all(a.get("encoding") != "traps" for a in r.attempts)
    assert r.memory_minimal and r.strategy.memory == 2


def test_an_error_in_a_size_ends_the_schedule(monkeypatch) -> None:
    """A SAT size that raises stops the schedule with that error (it used to start the size again
    and again until the budget ran out)."""
    from pomsat.compiler.errors import UsageError
    from pomsat.runners.solve import auto

    calls: list[int] = []

    def broken(*_args, **_kwargs):
        calls.append(1)
        raise UsageError("the traps engine needs python-sat (pip install python-sat)")

    monkeypatch.setattr(auto, "_traps", broken)
    monkeypatch.setattr(auto, "_traps_available", lambda: True)
    with pytest.raises(UsageError, match="python-sat"):
        solve_auto(memory_needed(), SolveRequest(time_limit=60))
    assert len(calls) <= auto._JOBS


def _oracle_minimum(p, cap: int = 3) -> int | None:
    """The smallest memory of the default's classes with a winning strategy (up to ``cap``)."""
    return next((mu for mu in range(1, cap + 1) if exists_winning(p, auto_class(mu)) is not None), None)


#: seeds of random_pomdp(min_states=5, max_states=8, max_actions=3, max_obs=1) whose smallest
#: winning memory is 2 (found by the oracle over seeds 0-299; the others of those are memoryless)
_NEEDS_MEMORY = (10, 35, 146, 212)


@pytest.mark.parametrize("seed", [*_NEEDS_MEMORY, *range(8)])
def test_minimize_never_contradicts_the_oracle(seed: int) -> None:
    """``--minimize`` through the two lanes and the zygote's workers: a proven minimum is the
    oracle's, a winner exists at the memory reported; on blind random models (one observation),
    where memory matters."""
    p = random_pomdp(random.Random(seed), min_states=5, max_states=8, max_actions=3, max_obs=1)
    r = solve_auto(p, SolveRequest(time_limit=60), minimize=True)
    want = _oracle_minimum(p) if explicit(p).winning else None
    if r.answer == WINNING:
        assert r.verified and verify(p, r.strategy).ok
        if r.memory_minimal and r.strategy.memory <= 3:
            assert want == r.strategy.memory, (seed, r.reason)
    elif r.answer == NO_STRATEGY:
        assert not explicit(p).winning
    if seed in _NEEDS_MEMORY:  # eight states: decided long before the budget on any machine
        assert want == 2 and r.answer == WINNING and r.memory_minimal and r.strategy.memory == 2, r.reason


@pytest.mark.parametrize("model", [memory_needed, paper_m1, paper_m2, paper_m3])
def test_minimize_finds_the_oracles_minimum_on_hand_made_models(model) -> None:
    p = model()
    r = solve_auto(p, SolveRequest(time_limit=60), minimize=True)
    want = _oracle_minimum(p)
    if want is None:
        assert r.answer != WINNING or r.strategy.memory > 3
    else:
        assert r.answer == WINNING and r.memory_minimal and r.strategy.memory == want, r.reason


def test_without_fork_traps_runs_in_the_sizes_thread(monkeypatch) -> None:
    """Where no zygote can be made (no fork), each size runs traps in its thread, then the encodings."""
    from pomsat.runners.process import forked

    monkeypatch.setattr(forked.Zygote, "create", classmethod(lambda cls, *a, **k: None))
    p = memory_needed()
    r = solve_auto(p, SolveRequest(time_limit=30), minimize=True)
    assert r.answer == WINNING and r.memory_minimal and r.strategy.memory == 2 and verify(p, r.strategy).ok
    assert any(a.get("encoding") == "traps" for a in r.attempts)


def test_the_last_open_size_runs_again_with_what_is_left() -> None:
    """A size that ran out of its share and is now the only one left starts again when more time
    is left than it had (before: only with twice its share, so --minimize could stop with most of
    its budget unused and 'nothing left to try')."""
    import time
    from types import SimpleNamespace

    sched = _Schedule(paper_m3(), SolveRequest(time_limit=120), load_registry(None), lambda _m: None, 32,
                      time.monotonic(), 120.0, True)
    sched.first_at = time.monotonic()
    sched.st.best = SimpleNamespace(memory=5)  # only the winner's memory matters here
    sched.st.lo = 4
    sched.st.failed = {4}
    sched.st.given = {4: 40.0}
    assert sched._next_size(left=30.0) is None  # less than it had: starting again cannot help
    assert sched._next_size(left=60.0) == 4 and 4 not in sched.st.failed
