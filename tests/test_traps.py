"""The traps engine (CEGIS over strategies) agrees with the brute-force oracle, and its clauses are sound.

* random small models, every class of the oracle, symmetry breaking on and off: the engine's
  answer is the oracle's, and every strategy it reports passes the verifier;
* every learned clause is sound on small models: over *every* strategy of the class (enumerated),
  the traps of each losing one give clauses that it falsifies and that no winning strategy
  falsifies — and the same check catches a deliberately unsound clause (escape literals dropped);
* avoid states, the paper's examples M1–M3, the child wrapper, the deadline, the exported CNF.
"""

from __future__ import annotations

import itertools
import json
import random
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("pysat")

from oracle import (ORACLE_CLASSES, exists_winning, memory_needed, paper_m1, paper_m2, paper_m3,  # noqa: E402
                    pomdps, random_pomdp, randomisation_needed)

from pomsat.compiler.formats.native import from_dict  # noqa: E402
from pomsat.compiler.load import load_model  # noqa: E402
from pomsat.compiler.result import ANSWER_UNKNOWN, NO_STRATEGY, SAT, TIMEOUT, UNSAT, WINNING  # noqa: E402
from pomsat.compiler.strategy.classes import StrategyClass  # noqa: E402
from pomsat.compiler.strategy.verify import verify  # noqa: E402
from pomsat.compiler.traps import Chain, TrapProblem, clauses_satisfied  # noqa: E402
from pomsat.runners.process.executor import Limits  # noqa: E402
from pomsat.runners.solve.traps import traps_in_child, traps_search  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def _check(model, cls, symmetry: bool = True) -> None:
    expected = exists_winning(model, cls)
    out = traps_search(model, cls, symmetry=symmetry)
    assert out.answer == (WINNING if expected is not None else NO_STRATEGY), (cls.label(), out.reason)
    assert out.complete
    if out.answer == WINNING:
        assert out.status == SAT and out.strategy is not None
        assert verify(model, out.strategy).ok
        assert out.strategy.cls == cls
    else:
        assert out.status == UNSAT and out.strategy is None


@pytest.mark.parametrize("cls", ORACLE_CLASSES, ids=lambda c: c.label())
@settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(model=pomdps(), symmetry=st.booleans())
def test_agrees_with_the_oracle(cls, model, symmetry):
    _check(model, cls, symmetry)


@pytest.mark.parametrize("cls", [c for c in ORACLE_CLASSES if c.memory <= 2], ids=lambda c: c.label())
def test_agrees_with_the_oracle_on_larger_models(cls):
    rng = random.Random(22)
    for _ in range(25):
        _check(random_pomdp(rng, max_states=7, max_actions=3, max_obs=3), cls)


def test_both_answers_occur_in_the_random_models():
    """The property tests are not vacuous: the oracle says winning and no-strategy for each class."""
    rng = random.Random(5)
    models = [random_pomdp(rng) for _ in range(60)]
    for cls in (StrategyClass(), StrategyClass("fsc", 2, "paper", True)):
        answers = {traps_search(m, cls).answer for m in models}
        assert answers == {WINNING, NO_STRATEGY}


@pytest.mark.parametrize("make,cls,wins", [
    (paper_m1, StrategyClass(), True),
    (paper_m2, StrategyClass(), False),
    (paper_m3, StrategyClass(), True),
    (paper_m3, StrategyClass(deterministic=True), True),
    (memory_needed, StrategyClass(), False),
    (memory_needed, StrategyClass("fsc", 2), True),
    (randomisation_needed, StrategyClass(), True),
    (randomisation_needed, StrategyClass(deterministic=True), False),
])
def test_hand_made_models(make, cls, wins):
    model = make()
    assert (exists_winning(model, cls) is not None) == wins
    out = traps_search(model, cls)
    assert out.answer == (WINNING if wins else NO_STRATEGY)


@pytest.mark.parametrize("name", ["paper-m1", "paper-m2", "paper-m3"])
@pytest.mark.parametrize("cls", [StrategyClass(), StrategyClass("fsc", 2), StrategyClass("fsc", 2, "paper"),
                                 StrategyClass("fsc", 1, "paper", True)], ids=lambda c: c.label())
def test_the_papers_examples(name, cls):
    model = load_model(str(ROOT / "examples" / f"{name}.yaml"))
    _check(model, cls)


def test_avoid_states_are_losing_pairs():
    """Playing 'risky' may reach the avoid state X: the strategy must play only 'safe'."""
    m = from_dict({"states": ["s", "t", "G", "X"], "actions": ["safe", "risky"], "initial": "s",
                   "targets": ["G"], "avoid": ["X"], "observations": {"s": "o", "t": "o", "G": "g", "X": "x"},
                   "transitions": {"s": {"safe": {"t": 1}, "risky": {"G": "1/2", "X": "1/2"}},
                                   "t": {"safe": {"G": "1/2", "s": "1/2"}, "risky": {"X": 1}}}})
    out = traps_search(m, StrategyClass())
    assert out.answer == WINNING
    assert out.strategy.act(0, m.obs[0]) == {m.action_names.index("safe")}
    assert out.trap_kinds.get("losing-state", 0) >= 1 or out.iterations == 1
    # a model where the avoid state cannot be dodged: no strategy, complete
    m2 = from_dict({"states": ["s", "G", "X"], "actions": ["go"], "initial": "s", "targets": ["G"],
                    "avoid": ["X"], "transitions": {"s": {"go": {"G": "1/2", "X": "1/2"}}}})
    out2 = traps_search(m2, StrategyClass("fsc", 2))
    assert (out2.answer, out2.status, out2.complete) == (NO_STRATEGY, UNSAT, True)


# -- soundness of the clauses, over every strategy ----------------------------------------------
def _assignments(problem: TrapProblem):
    """Every truth assignment of the strategy variables that satisfies the base clauses."""
    n = problem.num_strategy_vars
    base = [c for c in problem.base_clauses if all(abs(v) <= n for v in c)]
    for bits in itertools.product((False, True), repeat=n):
        value = problem.assignment([i + 1 if b else -(i + 1) for i, b in enumerate(bits)])
        if clauses_satisfied(base, value) is None:
            yield value


def _sound_on(model, cls) -> bool:
    """Every trap clause of every losing strategy is falsified by it and by no winning strategy."""
    problem = TrapProblem(model, cls, symmetry=False)
    if problem.num_strategy_vars > 12:
        return True  # too many strategies to enumerate here
    values = list(_assignments(problem))
    winning = [v for v in values if problem.chain(v).wins]
    for v in winning:
        assert verify(model, problem.strategy(v)).ok
    for v in values:
        chain = problem.chain(v)
        assert chain.wins == verify(model, problem.strategy(v)).ok
        for trap in chain.traps(max_traps=64):
            assert clauses_satisfied([trap.clause], v) == 0, "the refuted strategy satisfies its own clause"
            for w in winning:
                if clauses_satisfied([trap.clause], w) is not None:
                    return False
    return True


@pytest.mark.parametrize("cls", [c for c in ORACLE_CLASSES if c.memory <= 2], ids=lambda c: c.label())
def test_learned_clauses_never_exclude_a_winning_strategy(cls):
    rng = random.Random(7)
    for _ in range(40):
        model = random_pomdp(rng, max_states=5)
        assert _sound_on(model, cls), model.name


def test_an_unsound_clause_is_caught(monkeypatch):
    """Without the escape literals a trap clause forbids strategies that leave the set: the
    enumeration above must notice on some small model."""
    monkeypatch.setattr(Chain, "escape_literals", lambda self, nodes: [])
    rng = random.Random(7)
    cls = StrategyClass()
    assert any(not _sound_on(random_pomdp(rng, max_states=5), cls) for _ in range(200))


# -- the runner: child, deadline, export ----------------------------------------------------------
def test_in_a_child_under_limits(tmp_path):
    model = memory_needed()
    out = traps_in_child(model, StrategyClass("fsc", 2), Limits(time_s=60), tmp_path)
    assert out.answer == WINNING and verify(model, out.strategy).ok
    assert out.iterations >= 1 and out.as_dict()["engine"] == "traps"
    out1 = traps_in_child(model, StrategyClass(), Limits(time_s=60), tmp_path)
    assert (out1.answer, out1.status) == (NO_STRATEGY, UNSAT)


def test_a_past_deadline_stops_before_deciding():
    out = traps_search(load_model("refuel:6-8"), StrategyClass(), deadline=time.monotonic() - 1)
    assert (out.answer, out.status, out.complete) == (ANSWER_UNKNOWN, TIMEOUT, False)
    calls = []
    out = traps_search(memory_needed(), StrategyClass(), stop=lambda: calls.append(1) or True)
    assert out.status == TIMEOUT and calls


def test_the_exported_cnf_is_unsat(tmp_path):
    from pysat.formula import CNF
    from pysat.solvers import Solver

    cnf = tmp_path / "final.cnf"
    out = traps_search(load_model("refuel:6-8"), StrategyClass(), export=cnf)
    assert out.answer == NO_STRATEGY and out.cnf == str(cnf)
    formula = CNF(from_file=str(cnf))
    assert len(formula.clauses) == out.base_clauses + out.clauses
    with Solver(name="minisat22", bootstrap_with=formula.clauses) as s:
        assert s.solve() is False


def test_solve_command_line(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "pomsat", "solve", str(ROOT / "examples" / "paper-m3.yaml"),
                           "--strategy", "fsc", "--memory", "2", "--encoding", "traps", "--json"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["answer"] == WINNING and data["verified"] and data["encoding"] == "traps"
    last = data["attempts"][-1]
    assert last["engine"] == "traps"
    # the memoryless pass inside the search answers here (paper-m3 wins memoryless)
    assert last["prepass"]["outcome"] == "embedded" and last["prepass"]["iterations"] >= 1


def test_certify_checks_a_drat_proof_of_the_final_cnf():
    pytest.importorskip("dratify")
    from pomsat.runners.solvers.registry import load_registry

    entry = load_registry().get("kissat")
    if entry.resolve() is None:
        pytest.skip("kissat is not installed")
    proc = subprocess.run([sys.executable, "-m", "pomsat", "solve", "refuel:6-8", "--strategy", "memoryless",
                           "--encoding", "traps", "--certify", "--json"], capture_output=True, text=True, timeout=300)
    data = json.loads(proc.stdout)
    assert data["answer"] == NO_STRATEGY and data["certified"], data.get("certificate")
    assert data["attempts"][-1]["proof_check"]["status"] == "VERIFIED"


def test_compile_refuses_traps():
    proc = subprocess.run([sys.executable, "-m", "pomsat", "compile", str(ROOT / "examples" / "paper-m1.yaml"),
                           "--encoding", "traps", "-o", "/dev/null"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "search over strategies" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize("cls", [c for c in ORACLE_CLASSES if c.kind == "fsc" and c.memory >= 2],
                         ids=lambda c: c.label())
def test_the_memoryless_pass_inside_agrees_with_the_oracle(cls):
    rng = random.Random(11)
    for _ in range(30):
        model = random_pomdp(rng)
        out = traps_search(model, cls, prepass=True)
        assert out.answer == (WINNING if exists_winning(model, cls) is not None else NO_STRATEGY)
        if out.strategy is not None:
            assert out.strategy.cls == cls and verify(model, out.strategy).ok


def test_a_stop_interrupts_a_running_sat_call():
    """The search's one watcher thread interrupts a SAT call once halted (and clears the flag)."""
    import threading

    from pomsat.runners.solve.traps import _Watcher

    class Blocking:
        def __init__(self):
            self.interrupted, self.cleared = threading.Event(), 0

        def solve_limited(self, expect_interrupt):
            assert expect_interrupt
            return None if self.interrupted.wait(60) else True  # 60 s: a hang guard only

        def interrupt(self):
            self.interrupted.set()

        def clear_interrupt(self):
            self.cleared += 1

    sat, halt = Blocking(), threading.Event()
    watcher = _Watcher(sat, halt.is_set)
    try:
        threading.Timer(0.1, halt.set).start()
        assert watcher.solve() is None and sat.cleared == 1
    finally:
        watcher.close()
    assert not watcher.thread.is_alive()


# -- the chain's two backends ----------------------------------------------------------------------
def _chain_answers(problem, value):
    chain = problem.chain(value)
    return chain.wins, chain.reachable_pairs, [(t.clause, t.kind, t.size, t.path, t.pairs) for t in chain.traps(16)]


@pytest.mark.parametrize("make", [lambda rng: random_pomdp(rng, max_states=7, max_actions=3, max_obs=3),
                                  lambda rng: load_model(rng.choice(["obstacle:6", "refuel:6-8"]))],
                         ids=["random", "families"])
def test_the_python_and_numpy_chains_give_the_same_traps(make, monkeypatch):
    """The Python backend (small products), numpy and scipy (big ones), and numpy's chain with
    Python's traps give the same reached pairs, trees and traps, deep searches (past the
    level-by-level search's levels) included."""
    import pomsat.compiler.traps as traps_module

    rng = random.Random(24)
    backends = [(10**9, 10**9), (-1, 10**9), (-1, -1)]  # (PYTHON_CHAIN_PAIRS, PYTHON_TRAP_PAIRS)
    for _ in range(6):
        model = make(rng)
        for cls in [StrategyClass(), StrategyClass("fsc", 2), StrategyClass("fsc", 3), StrategyClass("fsc", 2, "paper")]:
            problem = TrapProblem(model, cls)
            assert problem.python_chain
            for _ in range(8):
                density = rng.random()
                value = problem.assignment([v if rng.random() < density else -v for v in range(1, problem.num_vars + 1)])
                answers = []
                for chain_pairs, trap_pairs in backends:
                    monkeypatch.setattr(traps_module, "PYTHON_CHAIN_PAIRS", chain_pairs)
                    monkeypatch.setattr(traps_module, "PYTHON_TRAP_PAIRS", trap_pairs)
                    answers.append(_chain_answers(problem, value))
                assert answers[0] == answers[1] == answers[2], (model.name, cls.label())
