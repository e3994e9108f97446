"""`pomsat solve --strategy auto` (runners/solve/auto.py), the default answer path, with real solvers:
the paper's examples, a model with no strategy of any kind, a model that needs memory, the
explicit witness as the fallback answer, and random small models against brute force."""

from __future__ import annotations

import json
import random
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from pomsat.compiler.explicit import explicit
from pomsat.compiler.families import generate_spec
from pomsat.compiler.load import load_model
from pomsat.compiler.model import Pomdp
from pomsat.compiler.result import EXPLICIT, NO_STRATEGY, WINNING
from pomsat.compiler.strategy.classes import Strategy
from pomsat.compiler.strategy.verify import verify
from pomsat.runners.solve.auto import NARROW_FLOOR_S, auto_class, narrow_window, solve_auto
from pomsat.runners.solve.search import SolveRequest, SolveResult
from oracle import exists_winning, memory_needed, random_pomdp

ROOT = Path(__file__).resolve().parent.parent
EX = ROOT / "examples"


def auto(p: Pomdp, time_limit: float = 60, **kw: Any) -> SolveResult:
    return solve_auto(p, SolveRequest(time_limit=time_limit), **kw)


def check_winning(p: Pomdp, r: SolveResult) -> Strategy:
    assert r.answer == WINNING and r.verified and r.complete, r.reason
    assert r.strategy is not None and r.strategy.cls == r.strategy_class
    verdict = verify(p, r.strategy)
    assert verdict.ok, verdict.reason
    return r.strategy


def pomsat(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pomsat", *args], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)


@pytest.mark.parametrize("name", ["paper-m1", "paper-m3"])
def test_paper_examples_win_memoryless_proven_minimal(name: str) -> None:
    p = load_model(str(EX / f"{name}.yaml"))
    r = auto(p)
    s = check_winning(p, r)
    assert s.memory == 1 and r.memory_minimal is True


def test_the_cli_default_is_auto_and_prints_the_strategy() -> None:
    """No class option: auto. The JSON has solve's shape, with the verified strategy."""
    proc = pomsat("solve", str(EX / "paper-m3.yaml"), "--json", "--time-limit", "60")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["answer"] == "winning" and out["verified"] and out["memory_minimal"] is True
    assert out["strategy"]["actions"]["m0"]["o0"] == ["a"]
    assert {"class", "k", "encoding", "solver", "cnf", "times", "status", "reason", "model", "attempts"} <= set(out)
    explicit_proc = pomsat("solve", str(EX / "paper-m3.yaml"), "--strategy", "auto", "--json", "--time-limit", "60")
    assert json.loads(explicit_proc.stdout)["answer"] == "winning"


def test_paper_m2_has_no_strategy_of_any_kind() -> None:
    p = load_model(str(EX / "paper-m2.yaml"))
    r = auto(p)
    assert r.answer == NO_STRATEGY and r.complete and r.strategy is None
    assert not explicit(p).winning


def test_twin_corridors_no_strategy_of_any_kind_from_the_explicit_algorithm() -> None:
    """The MDP wins everywhere (no preprocessing answer), memoryless is UNSAT, and the
    belief-support algorithm proves that no strategy of any kind exists."""
    p = generate_spec("corridor", "5")
    r = auto(p)
    assert r.answer == NO_STRATEGY and r.complete and r.status == EXPLICIT, r.reason
    assert "no strategy of any kind" in r.reason
    assert any(a["encoding"] == "explicit" and a.get("answer") == "losing" for a in r.attempts)
    text = pomsat("solve", "corridor:5", "-q")
    assert text.returncode == 0 and "answer: no-strategy (complete)" in text.stdout
    assert "class: any (general strategies" in text.stdout


def test_memory_needed_wins_with_two_memory_states_proven_minimal() -> None:
    """--minimize: the witness answers first, then memoryless is proven insufficient."""
    p = memory_needed()
    r = auto(p, minimize=True)
    s = check_winning(p, r)
    assert s.memory == 2 and r.memory_minimal is True, (s.memory, r.attempts)
    assert r.schedule["stopped"] == "minimal" and r.schedule["minimize"] is True
    assert exists_winning(p, auto_class(1)) is None


def test_the_default_answers_with_the_first_verified_strategy_and_narrows_within_its_floor() -> None:
    """Without --minimize the belief-support witness is the first answer; the narrowing window has
    a floor (NARROW_FLOOR_S, a share of the budget) instead of twice that answer's milliseconds, so
    the SAT route, running from the start, proves memoryless insufficient and the answer minimal."""
    p = memory_needed()
    r = auto(p)
    s = check_winning(p, r)
    assert s.memory == 2 and r.memory_minimal is True, (s.memory, r.attempts)
    sched = r.as_dict()["schedule"]
    assert sched["first_answer_by"] in ("explicit", "sat") and sched["minimize"] is False
    assert r.first_answer_s is not None and r.as_dict()["first_answer_s"] == sched["first_answer_s"]
    assert sched["narrow_budget_s"] == pytest.approx(narrow_window(r.first_answer_s, False, 60), abs=1e-3)
    assert sched["narrow_budget_s"] >= NARROW_FLOOR_S
    assert sched["stopped"] == "minimal"
    assert "not proven insufficient" not in r.reason
    assert exists_winning(p, auto_class(1)) is None


def test_without_sat_sizes_the_explicit_witness_is_the_answer() -> None:
    """--max-memory 1: SAT may only try memoryless (UNSAT here); the belief-support witness,
    verified, is the answer."""
    p = memory_needed()
    r = auto(p, max_memory=1, minimize=True)
    s = check_winning(p, r)
    assert r.encoding == "explicit" and r.status == EXPLICIT and s.memory >= 2
    assert r.memory_minimal is (s.memory == 2)


def test_strategy_auto_refuses_class_options() -> None:
    proc = pomsat("solve", str(EX / "paper-m3.yaml"), "--strategy", "auto", "--memory", "2")
    assert proc.returncode == 2 and proc.stderr.startswith("pomsat: error: ") and "--memory" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_explicit_classes_keep_their_meaning() -> None:
    proc = pomsat("solve", str(EX / "paper-m3.yaml"), "--strategy", "memoryless", "--json")
    out = json.loads(proc.stdout)
    assert out["class"]["kind"] == "memoryless" and out["encoding"] == "layered"
    assert all(a["encoding"] == "layered" for a in out["attempts"])


def test_agrees_with_brute_force_on_random_models() -> None:
    """Winning iff a general strategy wins; the strategy verifies; a proven-minimal memory size
    has no smaller winner by brute force; no-strategy only when nothing of any kind wins."""
    rng = random.Random("pomsat-auto")
    seen = {WINNING: 0, NO_STRATEGY: 0, "unknown": 0, "memory>1": 0}
    for _ in range(40):
        p = random_pomdp(rng, max_states=5, max_actions=2, max_obs=2)
        r = auto(p, time_limit=30)
        general = explicit(p)
        seen[r.answer] += 1
        if r.answer == WINNING:
            assert general.winning, p
            s = check_winning(p, r)
            if r.memory_minimal:
                for mu in range(1, s.memory):
                    assert exists_winning(p, auto_class(mu)) is None, (mu, p)
            seen["memory>1"] += s.memory > 1
        elif r.answer == NO_STRATEGY:
            assert r.complete and not general.winning, (r.reason, p)
        else:  # general strategies win, but no controller with a fixed initial memory was found
            assert general.winning and general.strategy is None, (r.reason, p)
    assert seen[WINNING] >= 10 and seen[NO_STRATEGY] >= 5, seen


def test_memory_reductions_keep_strategies_winning() -> None:
    """drop_unused_memory and merge_equivalent_memory on brute-force winners with 2 and 3 memory
    states (both controllers, randomised and deterministic): never more memory, still verified,
    and on some models strictly less."""
    from pomsat.compiler.strategy.shrink import drop_unused_memory, merge_equivalent_memory
    from pomsat.compiler.strategy.classes import StrategyClass

    rng = random.Random("pomsat-reduce")
    smaller = checked = 0
    for _ in range(150):
        p = random_pomdp(rng)
        for cls in (StrategyClass("fsc", 2), StrategyClass("fsc", 3, "obs", True), StrategyClass("fsc", 3, "paper")):
            s = exists_winning(p, cls)
            if s is None:
                continue
            reduced = merge_equivalent_memory(drop_unused_memory(p, s))
            assert reduced.memory <= s.memory and reduced.cls.deterministic == s.cls.deterministic
            assert verify(p, reduced).ok, (cls.label(), p)
            checked += 1
            smaller += reduced.memory < s.memory
    assert checked >= 50 and smaller >= 10, (checked, smaller)
