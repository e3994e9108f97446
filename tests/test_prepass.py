"""A memoryless strategy embedded into the asked FSC class (compiler/strategy/embed.py), and the pass before SAT.

The embedding is checked against the independent verifier on hand-made and random models; the
pass (runners/solve/search.py) is checked end to end through ``pomsat solve`` on real models and solvers.
"""

from __future__ import annotations

import json
import random
import subprocess
import sys
from itertools import product
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings

import pomsat
from pomsat.compiler.strategy.embed import embed_memoryless
from pomsat.compiler.model import Pomdp
from pomsat.compiler.formats.native import from_dict
from pomsat.compiler.result import NO_STRATEGY, WINNING
from pomsat.compiler.strategy.classes import Strategy, StrategyClass
from pomsat.compiler.strategy.verify import verify
from pomsat.runners.solve import prepass as prepass_module
from pomsat.runners.solve.prepass import DID_NOT_FIT, EMBEDDED, KIND, NO_MEMORYLESS, REJECTED, SKIPPED
from pomsat.runners.experiments.suite import expand, load_suite
from pomsat.runners.experiments.tasks import run_task
from oracle import exists_winning, memory_needed, pomdps, random_pomdp

EMBED_CLASSES = [StrategyClass("fsc", mu, ctl, det) for ctl in ("obs", "paper") for mu in (1, 2, 3)
                 for det in (False, True)]


def corridor() -> Pomdp:
    """l -left-> r -right-> G (wrong moves fall into X): memoryless wins with two supports."""
    return from_dict({"states": ["l", "r", "G", "X"], "actions": ["left", "right"], "initial": "l",
                      "targets": ["G"], "avoid": ["X"],
                      "observations": {"l": "zl", "r": "zr", "G": "zg", "X": "zx"},
                      "transitions": {"l": {"left": {"r": 1}, "right": {"X": 1}},
                                      "r": {"left": {"X": 1}, "right": {"G": 1}}}})


def memoryless(pomdp: Pomdp, by_name: dict[str, list[str]]) -> Strategy:
    an, zn = pomdp.action_names, pomdp.obs_names
    return Strategy(StrategyClass(), {(0, zn.index(z)): frozenset(an.index(a) for a in acts)
                                      for z, acts in by_name.items()})


def test_corridor_embeds_into_every_class_with_room() -> None:
    m = corridor()
    sigma = memoryless(m, {"zl": ["left"], "zr": ["right"]})
    assert verify(m, sigma).ok
    for cls in EMBED_CLASSES:
        emb = embed_memoryless(m, sigma, cls)
        fits = not (cls.paper_controller and cls.memory < 2)
        assert (emb is not None) == fits, cls.label()
        if emb is not None:
            assert emb.cls == cls
            assert verify(m, emb).ok, cls.label()


def test_paper_controller_needs_one_memory_state_per_support() -> None:
    m = corridor()
    sigma = memoryless(m, {"zl": ["left"], "zr": ["right"]})
    assert embed_memoryless(m, sigma, StrategyClass("fsc", 1, "paper")) is None
    emb = embed_memoryless(m, sigma, StrategyClass("fsc", 3, "paper"))
    assert emb is not None
    named = emb.to_named(m)
    assert named["actions"]["m0"] == ["left"] and named["actions"]["m1"] == ["right"]
    assert named["initial_memory"] == "m0"


def test_paper_controller_one_support_fits_in_one_memory_state() -> None:
    m = from_dict({"states": ["a", "b", "G"], "actions": ["go", "stay"], "initial": "a", "targets": ["G"],
                   "observations": {"a": "za", "b": "zb", "G": "zg"},
                   "transitions": {"a": {"go": {"b": 1}, "stay": {"a": 1}}, "b": {"go": {"G": 1}, "stay": {"b": 1}}}})
    sigma = memoryless(m, {"za": ["go"], "zb": ["go"]})
    emb = embed_memoryless(m, sigma, StrategyClass("fsc", 1, "paper"))
    assert emb is not None and verify(m, emb).ok


def test_initial_observations_with_different_supports_do_not_fit_the_paper_controller() -> None:
    # two initial states, observed apart, needing different first actions: m0 cannot be both
    m = from_dict({"states": ["p", "q", "G", "X"], "actions": ["x", "y"], "initial": {"p": "1/2", "q": "1/2"},
                   "targets": ["G"], "avoid": ["X"], "observations": {"p": "zp", "q": "zq", "G": "zg", "X": "zx"},
                   "transitions": {"p": {"x": {"G": 1}, "y": {"X": 1}}, "q": {"x": {"X": 1}, "y": {"G": 1}}}})
    sigma = memoryless(m, {"zp": ["x"], "zq": ["y"]})
    assert verify(m, sigma).ok
    assert embed_memoryless(m, sigma, StrategyClass("fsc", 4, "paper")) is None
    emb = embed_memoryless(m, sigma, StrategyClass("fsc", 2, "obs"))  # the obs controller has no such limit
    assert emb is not None and verify(m, emb).ok


def test_deterministic_class_needs_singleton_supports_where_reachable() -> None:
    m = from_dict({"states": ["s", "G", "u"], "actions": ["a", "b", "c"], "initial": "s", "targets": ["G"],
                   "observations": {"s": "zs", "G": "zg", "u": "zu"},
                   "transitions": {"s": {"a": {"G": 1}, "b": {"s": "1/2", "G": "1/2"}, "c": {"u": 1}},
                                   "u": {"a": {"G": 1}, "b": {"G": 1}, "c": {"G": 1}}}})
    two = memoryless(m, {"zs": ["a", "b"], "zu": ["a"]})
    assert verify(m, two).ok
    for ctl in ("obs", "paper"):
        assert embed_memoryless(m, two, StrategyClass("fsc", 2, ctl, True)) is None
        assert embed_memoryless(m, two, StrategyClass("fsc", 2, ctl)) is not None
    # a non-singleton support where the strategy never goes (u) is no obstacle
    unreached = memoryless(m, {"zs": ["a"], "zu": ["a", "b"]})
    for ctl in ("obs", "paper"):
        emb = embed_memoryless(m, unreached, StrategyClass("fsc", 2, ctl, True))
        assert emb is not None and verify(m, emb).ok, ctl


def test_a_strategy_with_memory_is_refused() -> None:
    m = corridor()
    with pytest.raises(ValueError, match="memoryless"):
        embed_memoryless(m, Strategy(StrategyClass("fsc", 2, "obs"), {}), StrategyClass("fsc", 3, "obs"))


def all_memoryless(pomdp: Pomdp) -> list[Strategy]:
    """Every memoryless strategy (a nonempty action set per observation with enabled actions)."""
    keys = [(z, acts) for z, acts in enumerate(pomdp.obs_enabled()) if acts]
    choices = [[frozenset(a for i, a in enumerate(acts) if bits >> i & 1) for bits in range(1, 2 ** len(acts))]
               for _, acts in keys]
    return [Strategy(StrategyClass(), {(0, z): pick for (z, _), pick in zip(keys, picks)})
            for picks in product(*choices)]


def test_embedding_wins_exactly_when_the_memoryless_strategy_wins() -> None:
    """Every memoryless strategy of 150 random models, embedded wherever it fits."""
    rng = random.Random("pomsat-embed")
    fitted = {True: 0, False: 0}
    for _ in range(150):
        pomdp = random_pomdp(rng, max_actions=3, max_obs=3)
        for sigma in all_memoryless(pomdp):
            wins = verify(pomdp, sigma).ok
            for cls in EMBED_CLASSES:
                emb = embed_memoryless(pomdp, sigma, cls)
                if emb is None:
                    continue
                assert emb.cls == cls
                assert verify(pomdp, emb).ok == wins, (pomdp, sigma, cls.label())
                fitted[wins] += 1
    assert fitted[True] > 100 and fitted[False] > 100, fitted


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pomdps(max_actions=3))
def test_oracle_memoryless_winner_embeds_into_a_winner(pomdp: Pomdp) -> None:
    sigma = exists_winning(pomdp, StrategyClass("memoryless"))
    if sigma is None:
        return
    for cls in EMBED_CLASSES:
        emb = embed_memoryless(pomdp, sigma, cls)
        if emb is not None:
            assert verify(pomdp, emb).ok, cls.label()
    # the obs controller always has room
    assert embed_memoryless(pomdp, sigma, StrategyClass("fsc", 2, "obs")) is not None


# -- the pass before SAT: pomsat solve --strategy fsc --memory N ------------------------------------



def solve_cli(*args: str, cwd: Path) -> dict:
    done = subprocess.run([sys.executable, "-m", "pomsat", "solve", *args, "--json"], capture_output=True, text=True,
                          cwd=cwd, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def marked(record: dict) -> list[dict]:
    return [a for a in record["attempts"] if a.get("prepass") == KIND]


@pytest.mark.parametrize("mu", [4, 5])
def test_escape_paper_controller_answers_with_an_embedded_memoryless_strategy(mu: int, tmp_path: Path) -> None:
    out = tmp_path / "strategy.yaml"
    rec = solve_cli("escape:Escape3", "--strategy", "fsc", "--memory", str(mu), "--controller", "paper",
                    "--strategy-out", str(out), cwd=tmp_path)
    assert rec["answer"] == WINNING and rec["verified"] and rec["complete"]
    assert rec["prepass"]["outcome"] == EMBEDDED and rec["prepass"]["class"] == "memoryless-det"
    assert rec["class"] == {"kind": "fsc", "memory": mu, "controller": "paper", "deterministic": False}
    assert rec["strategy"]["class"]["memory"] == mu
    # only the memoryless search ran: no attempt of the mu-memory instance
    assert rec["attempts"] and rec["attempts"] == marked(rec) and {a["memory"] for a in rec["attempts"]} == {1}
    done = subprocess.run([sys.executable, "-m", "pomsat", "verify", "escape:Escape3", str(out)],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert done.returncode == 0 and "verified" in done.stdout, done.stdout + done.stderr


def test_without_a_time_limit_a_big_model_gets_a_budget_in_proportion_to_its_size(tmp_path: Path) -> None:
    from pomsat.compiler.load import load_model
    from pomsat.runners.solve.prepass import PREPASS_NO_LIMIT_S, PREPASS_PER_TRANSITION_S, prepass_budget
    small = solve_cli("escape:Escape3", "--strategy", "fsc", "--memory", "5", "--controller", "paper", cwd=tmp_path)
    assert small["prepass"]["budget_s"] == PREPASS_NO_LIMIT_S  # a small model: the floor
    limited = solve_cli("escape:Escape3", "--strategy", "fsc", "--memory", "5", "--controller", "paper",
                        "--time-limit", "50", cwd=tmp_path)
    assert limited["prepass"]["budget_s"] == 5.0  # a limit: its share, whatever the size
    transitions = load_model("escape:Escape12").trans.num_transitions
    budget = prepass_budget(None, None, transitions)  # Escape12 (its search would take too long here)
    assert budget == pytest.approx(PREPASS_PER_TRANSITION_S * transitions) and budget > 3 * PREPASS_NO_LIMIT_S


def test_no_prepass_still_wins_by_sat(tmp_path: Path) -> None:
    rec = solve_cli("escape:Escape3", "--strategy", "fsc", "--memory", "4", "--controller", "paper", "--no-prepass",
                    cwd=tmp_path)
    assert rec["answer"] == WINNING and rec["verified"]
    assert "prepass" not in rec and not marked(rec)
    assert {a["memory"] for a in rec["attempts"]} == {4}


def test_hallway_paper_controller_mu2_is_unchanged(tmp_path: Path) -> None:
    """Three actions, two memory states: skipped without a solver call, winning by SAT as before."""
    rec = solve_cli("hallway:HW1", "--strategy", "fsc", "--memory", "2", "--controller", "paper", cwd=tmp_path)
    assert rec["prepass"]["outcome"] == SKIPPED and "3 actions" in rec["prepass"]["reason"]
    assert not marked(rec)
    assert rec["answer"] == WINNING and rec["status"] == "SAT" and {a["memory"] for a in rec["attempts"]} == {2}


def test_obs_controller_mu2_embeds_where_memoryless_wins() -> None:
    r = pomsat.solve("escape:Escape3", memory=2)
    assert r.answer == WINNING and r.prepass["outcome"] == EMBEDDED and r.prepass["class"] == "memoryless"
    assert r.strategy is not None and r.strategy.cls == StrategyClass("fsc", 2, "obs")
    assert pomsat.verify(r.pomdp, r.strategy).ok
    det = pomsat.solve("escape:Escape3", memory=2, deterministic=True)
    assert det.answer == WINNING and det.prepass["outcome"] == EMBEDDED and det.prepass["class"] == "memoryless-det"
    assert det.strategy is not None and det.strategy.cls.deterministic and pomsat.verify(det.pomdp, det.strategy).ok


@pytest.mark.parametrize("controller", ["obs", "paper"])
def test_memoryless_no_strategy_is_no_answer(controller: str) -> None:
    """The memoryless proof of no strategy says nothing about two memory states: the search goes on."""
    with_pass = pomsat.solve(memory_needed(), memory=2, controller=controller)
    without = pomsat.solve(memory_needed(), memory=2, controller=controller, prepass=False)
    assert with_pass.prepass["outcome"] == NO_MEMORYLESS
    assert [a["status"] for a in marked(with_pass.as_dict())] and all(a["memory"] == 1 for a in marked(with_pass.as_dict()))
    assert with_pass.answer == without.answer and with_pass.complete == without.complete
    assert with_pass.strategy_class == without.strategy_class == StrategyClass("fsc", 2, controller)
    if controller == "obs":
        assert with_pass.answer == WINNING and with_pass.strategy is not None and with_pass.strategy.memory == 2
    assert with_pass.answer in (WINNING, NO_STRATEGY)


def test_paper_initial_observations_disagreeing_do_not_fit() -> None:
    m = from_dict({"states": ["p", "q", "G", "X"], "actions": ["x", "y"], "initial": {"p": "1/2", "q": "1/2"},
                   "targets": ["G"], "avoid": ["X"], "observations": {"p": "zp", "q": "zq", "G": "zg", "X": "zx"},
                   "transitions": {"p": {"x": {"G": 1}, "y": {"X": 1}}, "q": {"x": {"X": 1}, "y": {"G": 1}}}})
    r = pomsat.solve(m, memory=2, controller="paper")
    assert r.prepass["outcome"] == DID_NOT_FIT
    assert r.answer == pomsat.solve(m, memory=2, controller="paper", prepass=False).answer


def test_an_embedding_the_verifier_rejects_is_not_an_answer(monkeypatch: pytest.MonkeyPatch) -> None:
    """A broken embedding (impossible to cause without a bug, hence the patch) leaves the search to SAT."""
    def broken(pomdp: Pomdp, strategy: Strategy, cls: StrategyClass) -> Strategy:
        return Strategy(cls, {}, {})

    monkeypatch.setattr(prepass_module, "embed_memoryless", broken)
    r = pomsat.solve("escape:Escape3", memory=2)
    assert r.prepass["outcome"] == REJECTED
    assert r.answer == WINNING and r.strategy is not None and r.strategy.actions
    assert r.as_dict()["attempts"][-1]["memory"] == 2 and "prepass" not in r.as_dict()["attempts"][-1]


def test_memory_auto_and_the_auto_schedule_have_no_pass() -> None:
    assert "prepass" not in pomsat.solve("escape:Escape3", memory="auto", max_memory=2).as_dict()
    r = pomsat.solve(memory_needed(), "auto")
    assert "prepass" not in r.as_dict() and not marked(r.as_dict())


def test_suite_configurations_run_the_pass_only_when_asked(tmp_path: Path) -> None:
    suite = tmp_path / "s.yaml"
    suite.write_text("name: pre\nlimits: {time_s: 120}\ninstances: [escape:Escape3]\nconfigurations:\n"
                     "  - {name: plain, strategy: fsc, memory: 4, controller: paper}\n"
                     "  - {name: pre, strategy: fsc, memory: 4, controller: paper, prepass: true}\n")
    tasks = {t.config["name"]: t for t in expand(load_suite(suite))}
    assert "prepass" not in tasks["plain"].config and tasks["pre"].config["prepass"] is True
    plain, pre = run_task(tasks["plain"]), run_task(tasks["pre"])
    assert plain["answer"] == pre["answer"] == WINNING
    assert "prepass" not in plain and pre["prepass"]["outcome"] == EMBEDDED
    assert pre["attempts"] == marked(pre)


def test_certify_keeps_the_pass_and_its_answer_is_certified_by_the_strategy(tmp_path: Path) -> None:
    rec = solve_cli("escape:Escape3", "--strategy", "fsc", "--memory", "4", "--controller", "paper", "--certify",
                    cwd=tmp_path)
    assert rec["answer"] == WINNING and rec["prepass"]["outcome"] == EMBEDDED
    assert rec["certified"] is True and rec["certificate"]["kind"] == "strategy"
    assert not any(a.get("proof_check") for a in rec["attempts"])  # the memoryless search asked for no proof
