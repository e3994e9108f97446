"""Storm checks pomsat's strategies: the induced Markov chain (``--export-chain FILE.drn``) is read
by Storm, which computes ``P=? [F "goal"]`` itself, exactly. Every winning answer gets 1; a losing
strategy gets less; on random models and random strategies Storm and pomsat's verifier agree."""

from __future__ import annotations

import random
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest
import yaml

from pomsat.compiler.strategy.chain import induced_chain, write_chain_drn
from pomsat.compiler.strategy.classes import Strategy, StrategyClass
from pomsat.compiler.strategy.verify import verify

from oracle import exists_winning, memory_needed, random_pomdp

stormpy = pytest.importorskip("stormpy")

ROOT = Path(__file__).resolve().parent.parent


def storm_probability(drn: Path) -> Fraction:
    """Storm's exact probability of reaching "goal" from the initial state of a DRN chain."""
    model = stormpy.build_model_from_drn[stormpy.Rational](str(drn))
    assert model.model_type == stormpy.models.ModelType.DTMC
    result = stormpy.model_checking(model, stormpy.parse_properties('P=? [F "goal"]')[0])
    return Fraction(str(result.get_value(model.initial_states[0])))


def pomsat(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pomsat", *args], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)


WINNING = [
    ("examples/paper-m1.yaml", ()),
    ("examples/paper-m3.yaml", ()),
    ("examples/paper-m3.yaml", ("--controller", "paper")),
    ("escape:3", ()),
    ("rocksample:4", ()),
    ("hallway:HW1", ()),
]


@pytest.mark.parametrize("model,extra", WINNING)
def test_storm_gives_one_on_every_winning_answer(tmp_path: Path, model: str, extra: tuple[str, ...]) -> None:
    chain = tmp_path / "chain.drn"
    strategy = tmp_path / "strategy.yaml"
    proc = pomsat("solve", model, "--memory", "auto", "--max-memory", "3", "-q", *extra,
                  "--export-chain", str(chain), "--strategy-out", str(strategy))
    assert proc.returncode == 0 and proc.stdout.startswith("answer: winning"), proc.stdout + proc.stderr
    assert storm_probability(chain) == 1
    again = tmp_path / "again.drn"  # verify writes the same chain from the strategy file
    proc = pomsat("verify", model, str(strategy), "--export-chain", str(again))
    assert proc.returncode == 0 and proc.stdout.startswith("verified"), proc.stdout + proc.stderr
    assert again.read_text() == chain.read_text()


def test_losing_strategy_gets_less_than_one(tmp_path: Path) -> None:
    strategy = tmp_path / "win.yaml"
    # the randomised memoryless class (the default path's witness would be deterministic, and a
    # deterministic strategy playing two actions fails the verifier for its shape alone)
    assert pomsat("solve", "examples/paper-m3.yaml", "--strategy", "memoryless", "-q",
                  "--strategy-out", str(strategy)).returncode == 0
    data = yaml.safe_load(strategy.read_text())
    from pomsat.compiler.load import load_model

    pomdp = load_model(str(ROOT / "examples" / "paper-m3.yaml"))
    rng = random.Random(3)
    losing = None
    for _ in range(200):  # a random support strategy of the same class that pomsat's verifier rejects
        actions = {obs: sorted(rng.sample(pomdp.action_names, rng.randint(1, len(pomdp.action_names))))
                   for obs in data["actions"]["m0"]}
        candidate = dict(data, actions={"m0": actions})
        if not verify(pomdp, Strategy.from_named(candidate, pomdp)).ok:
            losing = candidate
            break
    assert losing is not None
    bad = tmp_path / "lose.yaml"
    bad.write_text(yaml.safe_dump(losing))
    chain = tmp_path / "lose.drn"
    proc = pomsat("verify", "examples/paper-m3.yaml", str(bad), "--export-chain", str(chain))
    assert proc.stdout.startswith("not verified"), proc.stdout + proc.stderr
    assert storm_probability(chain) < 1


def test_no_strategy_writes_no_chain(tmp_path: Path) -> None:
    chain = tmp_path / "none.drn"
    proc = pomsat("solve", "examples/paper-m2.yaml", "-q", "--export-chain", str(chain))
    assert proc.stdout.startswith("answer: no-strategy") and not chain.exists()
    assert "no chain written" in proc.stderr


def test_memory_and_random_models_agree_with_storm(tmp_path: Path) -> None:
    """Winning strategies of random models (found by brute force, two memory states where needed)
    get 1 from Storm; random strategies get 1 exactly when pomsat's verifier accepts them."""
    rng = random.Random(12)
    drn = tmp_path / "c.drn"
    found = 0
    outcomes: set[bool] = set()
    models = [memory_needed()] + [random_pomdp(rng) for _ in range(60)]
    for pomdp in models:
        for cls in (StrategyClass("memoryless"), StrategyClass("fsc", 2, "obs")):
            win = exists_winning(pomdp, cls)
            if win is not None:
                write_chain_drn(induced_chain(pomdp, win), drn, pomdp.name)
                assert storm_probability(drn) == 1, pomdp
                found += 1
            mu = cls.memory
            enabled = pomdp.obs_enabled()  # well-formed: only actions enabled at the observation
            actions = {(m, z): frozenset(rng.sample(list(enabled[z]), rng.randint(1, len(enabled[z]))))
                       for m in range(mu) for z in range(pomdp.num_obs) if enabled[z] and rng.random() < 0.9}
            update = {(m, z, a): frozenset(rng.sample(range(mu), rng.randint(1, mu)))
                      for m in range(mu) for z in range(pomdp.num_obs) for a in range(pomdp.num_actions)
                      if rng.random() < 0.95}
            strategy = Strategy(cls, actions, update)
            write_chain_drn(induced_chain(pomdp, strategy), drn, pomdp.name)
            ok = verify(pomdp, strategy).ok
            assert (storm_probability(drn) == 1) == ok, pomdp
            outcomes.add(ok)
    assert found >= 20 and outcomes == {True, False}
