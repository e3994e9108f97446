"""Every encoding agrees with the brute-force oracle on random small POMDPs, for every class.

The oracle (tests/oracle.py) enumerates strategies exhaustively and checks them with the
independent verifier; the encodings are compiled to real DIMACS files, strictly checked, solved,
decoded and verified. Preprocessing and symmetry breaking are exercised on and off.
"""

from __future__ import annotations

import random
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy.classes import StrategyClass
from oracle import exists_winning, pomdps, random_pomdp
from satcheck import winning_by_sat

CLASSES = [
    StrategyClass("memoryless"),
    StrategyClass("fsc", 1, "obs"),
    StrategyClass("fsc", 2, "obs"),
    StrategyClass("fsc", 1, "paper"),
    StrategyClass("fsc", 2, "paper"),
    StrategyClass("memoryless", deterministic=True),
    StrategyClass("fsc", 2, "obs", deterministic=True),
]
MODELS = 200


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.label())
def test_encodings_agree_with_brute_force(cls: StrategyClass, tmp_path: Path) -> None:
    rng = random.Random(f"pomsat-{cls.label()}")
    seen = {True: 0, False: 0}
    for i in range(MODELS):
        pomdp = random_pomdp(rng)
        truth = exists_winning(pomdp, cls) is not None
        seen[truth] += 1
        variant = i % 4  # rotate preprocessing / symmetry settings over the models
        preprocess, symmetry = variant in (0, 1), variant in (0, 2)
        for encoding in ("layered", "rank", "paper"):
            got = winning_by_sat(pomdp, cls, encoding, tmp_path, preprocess=preprocess, symmetry=symmetry)
            assert got == truth, (f"model {i}: {encoding} says {got}, brute force says {truth} "
                                  f"(preprocess={preprocess}, symmetry={symmetry})\n{pomdp}")
    # the random models must exercise both answers, or the test proves little
    assert seen[True] >= 20 and seen[False] >= 20, seen


def test_memory_three_with_symmetry_breaking(tmp_path: Path) -> None:
    """μ = 3 is where symmetry breaking between m1 and m2 applies."""
    rng = random.Random("pomsat-mu3")
    cls = StrategyClass("fsc", 3, "obs")
    for i in range(60):
        pomdp = random_pomdp(rng, max_states=4)
        truth = exists_winning(pomdp, cls) is not None
        for symmetry in (True, False):
            assert winning_by_sat(pomdp, cls, "layered", tmp_path, symmetry=symmetry) == truth, i
        assert winning_by_sat(pomdp, cls, "rank", tmp_path) == truth, i


HYPOTHESIS_CLASSES = [StrategyClass("memoryless"), StrategyClass("fsc", 1, "obs"), StrategyClass("fsc", 2, "obs"),
                      StrategyClass("fsc", 1, "paper"), StrategyClass("fsc", 2, "paper")]
#: deterministic controllers with memory: every encoding, both controllers, both solver phases
DETERMINISTIC_CLASSES = [StrategyClass("fsc", mu, controller, deterministic=True)
                         for mu in (2, 3) for controller in ("obs", "paper")]


@pytest.mark.parametrize("cls", HYPOTHESIS_CLASSES, ids=lambda c: c.label())
def test_property_sat_answer_equals_brute_force(cls: StrategyClass, tmp_path_factory: pytest.TempPathFactory) -> None:
    """Hypothesis-generated models (200 per class, derandomised for CI): the layered and rank
    encodings answer exactly what exhaustive enumeration answers, and SAT decodes to a verified
    strategy."""
    tmp = tmp_path_factory.mktemp(cls.label())

    @settings(max_examples=200, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
    @given(pomdps())
    def check(pomdp: Pomdp) -> None:
        truth = exists_winning(pomdp, cls) is not None
        for encoding in ("layered", "rank"):
            assert winning_by_sat(pomdp, cls, encoding, tmp) == truth, encoding

    check()


@pytest.mark.parametrize("cls", DETERMINISTIC_CLASSES, ids=lambda c: c.label())
def test_property_deterministic_memory(cls: StrategyClass, tmp_path_factory: pytest.TempPathFactory) -> None:
    """Deterministic controllers with μ = 2, 3 (200 models per class): every encoding agrees with
    exhaustive enumeration and its model decodes to a verified strategy, whichever value the
    solver gives the variables no clause constrains (``phase``: all true first, as kissat does)."""
    tmp = tmp_path_factory.mktemp(cls.label())
    answers = {True: 0, False: 0}

    @settings(max_examples=200, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
    @given(pomdps(max_states=4), st.booleans())
    def check(pomdp: Pomdp, phase: bool) -> None:
        truth = exists_winning(pomdp, cls) is not None
        answers[truth] += 1
        for encoding in ("layered", "rank", "paper"):
            assert winning_by_sat(pomdp, cls, encoding, tmp, phase=phase) == truth, encoding

    check()
    assert answers[True] >= 20 and answers[False] >= 20, answers


def test_deterministic_memory_two_one_action_to_the_goal(tmp_path: Path) -> None:
    """The smallest case: one state, one action to the goal. The update keys no transition can
    use are unconstrained; kissat-like phases set them true, and a decoder reading them gave the
    deterministic strategy two memory successors."""
    from oracle import PomdpBuilder

    b = PomdpBuilder(name="one")
    b.declare_states(["s", "g"])
    b.declare_actions(["a"])
    b.set_observation("s", "o")
    b.set_observation("g", "goal")
    b.add_transition("s", "a", "g", 1)
    b.set_initial({"s": 1})
    b.add_target("g")
    pomdp = b.build()
    for cls in DETERMINISTIC_CLASSES:
        for encoding in ("layered", "rank", "paper"):
            assert winning_by_sat(pomdp, cls, encoding, tmp_path, phase=True), (cls.label(), encoding)
