"""search.judge: the one function that turns finished attempts into a memory size's outcome,
whichever way of solving made them (one run, a raced pair, the incremental solver, the portfolio)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from pomsat.compiler.formats.native import from_dict
from pomsat.compiler.result import ANSWER_UNKNOWN, ERROR, NO_STRATEGY, SAT, TIMEOUT, UNSAT, WINNING
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.runners.solve.search import Ran, SolveResult, judge

M = from_dict({"states": ["s", "G"], "actions": ["go"], "initial": "s", "targets": ["G"],
               "transitions": {"s": {"go": {"G": 1}}}})


def step(k: int, status: str, *, complete: bool = False, verified: bool = False, unverifiable: bool = False) -> Any:
    """A finished attempt as the ways hand it over: compiled, run, checked."""
    compiled = SimpleNamespace(compile_s=0.5, num_vars=10 * k, num_clauses=20 * k, gbd_hash=f"h{k}")
    run = SimpleNamespace(status=status, wall_s=1.0, solver="kissat", version="4", message="")
    verdict = SimpleNamespace(reason="rejected at (s, 0)" if unverifiable else "wins")
    return SimpleNamespace(k=k, compiled=compiled, run=run, verify_s=0.25, complete=complete, verified=verified,
                           unverifiable=unverifiable, verdict=verdict, strategy="the strategy" if verified else None,
                           as_dict=lambda: {"k": k, "status": status})


def result() -> SolveResult:
    return SolveResult(pomdp=M, strategy_class=StrategyClass(), encoding="layered", solver={"name": "kissat"})


def no_proofs(_step: Any, _proof: Path) -> Any:
    raise AssertionError("no proof was asked for")


def test_an_incomplete_unsat_goes_on_and_a_verified_sat_wins() -> None:
    r = result()
    verdict = judge(r, Ran([step(3, UNSAT), step(6, SAT, verified=True)]), no_proofs)
    assert verdict.outcome == WINNING and r.verified and r.strategy == "the strategy" and r.k == 6
    assert [a["k"] for a in r.attempts] == [3, 6] and r.times["compile_s"] == 1.0 and r.times["solve_s"] == 2.0
    assert r.cnf == {"variables": 60, "clauses": 120, "gbd_hash": "h6"}


def test_only_incomplete_unsats_decide_nothing() -> None:
    r = result()
    assert judge(r, Ran([step(3, UNSAT), step(6, UNSAT)]), no_proofs).outcome is None
    assert r.status == UNSAT and len(r.attempts) == 2


@pytest.mark.parametrize("attempt, outcome, reason", [
    (step(20, UNSAT, complete=True), NO_STRATEGY, None),
    (step(3, TIMEOUT), ANSWER_UNKNOWN, "solver status TIMEOUT"),
    (step(3, SAT, unverifiable=True), ERROR, "internal error: decoded strategy failed verification: rejected at (s, 0)"),
])
def test_what_decides(attempt: Any, outcome: str, reason: str | None) -> None:
    assert judge(result(), Ran([attempt]), no_proofs) == (outcome, reason)


def test_a_decision_ends_the_reading_and_tags_are_added() -> None:
    r = result()
    ran = Ran([step(3, TIMEOUT), step(6, SAT, verified=True)],
              tag=lambda st, last: {"race": "won" if last else "finished"})
    assert judge(r, ran, no_proofs).outcome == ANSWER_UNKNOWN
    assert r.attempts == [{"k": 3, "status": TIMEOUT, "race": "finished"}] and not r.verified


def test_a_failed_proof_check_is_the_outcome(tmp_path: Path) -> None:
    proof = tmp_path / "p.drat"
    proof.write_text("0\n")
    failed = SimpleNamespace(ok=False, status="REJECTED", reason="lemma 3 not implied", check_s=0.5)
    r = result()
    verdict = judge(r, Ran([step(20, UNSAT, complete=True)], proofs={20: proof}), lambda _s, _p: failed)
    assert verdict == (ERROR, "proof check REJECTED: lemma 3 not implied") and r.status == ERROR
    assert r.times["check_s"] == 0.5


def test_a_proof_of_nothing_the_answer_rests_on_is_removed(tmp_path: Path) -> None:
    proof = tmp_path / "p.drat"
    proof.write_text("0\n")
    judge(result(), Ran([step(3, UNSAT)], proofs={3: proof}), no_proofs)
    assert not proof.exists()
