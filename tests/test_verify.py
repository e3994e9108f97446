"""The independent verifier (compiler/strategy/verify.py) and the `pomsat verify` command.

Hand-built strategies that must pass, and ones that must fail for each reason the verifier gives;
a timing check on a large product; and the CLI round trip through ``Strategy.to_named`` files.
"""

from __future__ import annotations

import dataclasses
import json
import random
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from pomsat.compiler.model import Pomdp, PomdpBuilder
from pomsat.compiler.formats.native import from_dict
from pomsat.compiler.strategy.classes import Strategy, StrategyClass
from pomsat.compiler.strategy.verify import Verdict, verify
from oracle import leaky_target, memory_needed, paper_m1, paper_m2, paper_m3, randomisation_needed

ROOT = Path(__file__).resolve().parent.parent
MEMORYLESS = StrategyClass("memoryless")


def ids(p: Pomdp, kind: str, *names: str) -> frozenset[int]:
    table = {"a": p.action_names, "z": p.obs_names}[kind]
    return frozenset(table.index(n) for n in names)


def z(p: Pomdp, name: str) -> int:
    return p.obs_names.index(name)


def a(p: Pomdp, name: str) -> int:
    return p.action_names.index(name)


def memoryless(p: Pomdp, plays: dict[str, tuple[str, ...]], det: bool = False) -> Strategy:
    cls = StrategyClass("memoryless", deterministic=det)
    return Strategy(cls, {(0, z(p, o)): ids(p, "a", *acts) for o, acts in plays.items()})


def m3_strategy(p: Pomdp, at_s0: tuple[str, ...]) -> Strategy:
    return memoryless(p, {"o0": at_s0, "o1": ("a", "b"), "o2": ("a",)})


def left_right(p: Pomdp, cls: StrategyClass | None = None) -> Strategy:
    """The two-memory strategy of memory_needed(): remember 'right' in m1."""
    cls = cls or StrategyClass("fsc", 2, "obs")
    A = {"a": a(p, "a"), "b": a(p, "b")}
    actions = {
        (0, z(p, "start")): frozenset({A["a"]}),
        (0, z(p, "ol")): frozenset({A["a"]}),
        (1, z(p, "or")): frozenset({A["a"]}),
        (0, z(p, "c")): frozenset({A["a"]}),
        (1, z(p, "c")): frozenset({A["b"]}),
    }
    update = {
        (0, z(p, "ol"), A["a"]): frozenset({0}),
        (0, z(p, "or"), A["a"]): frozenset({1}),
        (0, z(p, "c"), A["a"]): frozenset({0}),
        (1, z(p, "c"), A["a"]): frozenset({1}),
        (0, z(p, "goal"), A["a"]): frozenset({0}),
        (1, z(p, "goal"), A["b"]): frozenset({1}),
    }
    return Strategy(cls, actions, update)


# -- the paper's examples ----------------------------------------------------------------------------


def test_m1_wins() -> None:
    p = paper_m1()
    v = verify(p, memoryless(p, {"s0": ("go",)}))
    assert v.ok and v.losing_pair is None
    assert v.reachable_pairs == 2


def test_m2_loses_for_the_only_strategy() -> None:
    for shared in (False, True):
        p = paper_m2(shared)
        plays = {"o": ("go",)} if shared else {"s0": ("go",), "L": ("go",)}
        v = verify(p, memoryless(p, plays))
        assert not v.ok
        assert v.losing_pair == ("L", "m0")
        assert v.reason == "pair (L, m0) is reachable and cannot reach a target"


def test_m3_wins_with_a_and_loses_with_b() -> None:
    p = paper_m3()
    assert verify(p, m3_strategy(p, ("a",))).ok
    assert verify(p, m3_strategy(p, ("a", "b"))).ok  # b only delays: U returns to s0
    v = verify(p, m3_strategy(p, ("b",)))
    assert not v.ok and v.losing_pair == ("s0", "m0")
    assert "cannot reach a target" in v.reason


def test_m3_from_the_example_file_matches_the_builder() -> None:
    """The shipped example, read by the native reader, gives the same verdicts."""
    data = yaml.safe_load((ROOT / "examples" / "paper-m3.yaml").read_text())
    p = from_dict(data)
    assert verify(p, m3_strategy(p, ("a",))).ok
    assert not verify(p, m3_strategy(p, ("b",))).ok


# -- memory, randomisation, classes ---------------------------------------------------------------------


def test_memory_needed_two_memory_states_win_memoryless_loses() -> None:
    p = memory_needed()
    assert verify(p, left_right(p)).ok
    assert verify(p, left_right(p, StrategyClass("fsc", 2, "obs", deterministic=True))).ok
    for at_c in (("a",), ("b",), ("a", "b")):
        s = memoryless(p, {"start": ("a",), "ol": ("a",), "or": ("a",), "c": at_c})
        assert not verify(p, s).ok, at_c


def test_randomisation_needed() -> None:
    p = randomisation_needed()
    assert verify(p, memoryless(p, {"o": ("a", "b")})).ok
    for one in ("a", "b"):
        v = verify(p, memoryless(p, {"o": (one,)}, det=True))
        assert not v.ok and v.losing_pair in {("x", "m0"), ("y", "m0")}


def test_memoryless_equals_obs_controller_with_one_memory_state() -> None:
    p = paper_m3()
    for at_s0 in (("a",), ("b",), ("a", "b")):
        s = m3_strategy(p, at_s0)
        fsc1 = Strategy(StrategyClass("fsc", 1, "obs"), dict(s.actions))
        assert verify(p, s).ok == verify(p, fsc1).ok


def test_paper_controller_plays_its_set_intersected_with_the_enabled_actions() -> None:
    p = memory_needed()
    # blind strategy {a}: cr plays a into X
    blind_a = Strategy(StrategyClass("fsc", 1, "paper"), {(0, zz): ids(p, "a", "a") for zz in range(p.num_obs)})
    v = verify(p, blind_a)
    assert not v.ok and v.losing_pair == ("X", "m0") and v.reason.endswith("is an avoid state")
    # blind strategy {b}: s0 has only a, so nothing is played there
    blind_b = Strategy(StrategyClass("fsc", 1, "paper"), {(0, zz): ids(p, "a", "b") for zz in range(p.num_obs)})
    v = verify(p, blind_b)
    assert not v.ok and v.losing_pair == ("s0", "m0")
    assert "plays no enabled action" in v.reason


# -- each reason for failing -------------------------------------------------------------------------


def test_action_not_enabled_at_observation() -> None:
    p = memory_needed()
    s = memoryless(p, {"start": ("a",), "ol": ("a", "b"), "or": ("a",), "c": ("a",)})
    v = verify(p, s)
    assert not v.ok
    assert v.reason == "action 'b' is not enabled at observation 'ol'"
    assert v.reachable_pairs == 0 and v.losing_pair is None


def test_action_at_an_observation_of_targets_only_is_not_enabled() -> None:
    p = paper_m3()
    s = memoryless(p, {"o0": ("a",), "o1": ("a",), "o2": ("a",), "goal": ("a",)})
    assert verify(p, s).reason == "action 'a' is not enabled at observation 'goal'"


def test_deterministic_class_with_two_actions() -> None:
    p = paper_m3()
    s = memoryless(p, {"o0": ("a", "b"), "o1": ("a",), "o2": ("a",)}, det=True)
    v = verify(p, s)
    assert not v.ok and v.reason == "deterministic strategy plays 2 actions {a, b} at (m0, 'o0')"
    # the same strategy in the randomised class wins
    assert verify(p, dataclasses.replace(s, cls=MEMORYLESS)).ok


def test_deterministic_class_with_two_memory_successors() -> None:
    p = memory_needed()
    s = left_right(p, StrategyClass("fsc", 2, "obs", deterministic=True))
    s.update[(0, z(p, "ol"), a(p, "a"))] = frozenset({0, 1})
    v = verify(p, s)
    assert not v.ok
    assert v.reason == "deterministic strategy has 2 memory successors {m0, m1} at (m0, 'ol', 'a')"


def test_memory_out_of_range() -> None:
    p = memory_needed()
    good = left_right(p)
    cases = [
        (dataclasses.replace(good, initial_memory=2), "initial memory 2 is out of range"),
        (dataclasses.replace(good, actions={**good.actions, (2, z(p, "c")): ids(p, "a", "a")}),
         "action key uses memory 2, out of range"),
        (dataclasses.replace(good, update={**good.update, (0, z(p, "c"), a(p, "b")): frozenset({3})}),
         "update (m0, 'c', 'b') goes to memory 3, out of range"),
        (dataclasses.replace(good, update={**good.update, (5, z(p, "c"), a(p, "b")): frozenset({0})}),
         "update key uses memory 5, out of range"),
    ]
    for strategy, message in cases:
        v = verify(p, strategy)
        assert not v.ok and v.reason.startswith(message), v.reason


def test_paper_controller_with_different_sets_per_observation() -> None:
    p = paper_m3()
    acts = {(0, zz): ids(p, "a", "a") for zz in range(p.num_obs)}
    acts[(0, z(p, "o1"))] = ids(p, "a", "a", "b")
    v = verify(p, Strategy(StrategyClass("fsc", 1, "paper"), acts))
    assert not v.ok and v.reason.startswith("paper controller plays different action sets in memory m0")


def test_reachable_pair_with_no_action() -> None:
    p = paper_m3()
    s = memoryless(p, {"o0": ("a",), "o2": ("a",)})  # nothing at V's observation
    v = verify(p, s)
    assert not v.ok and v.losing_pair == ("V", "m0")
    assert v.reason == "pair (V, m0) is reachable and plays no enabled action (act(m0, 'o1') = {})"


def test_unreached_keys_do_not_matter() -> None:
    p = paper_m3()
    s = memoryless(p, {"o0": ("a",), "o1": ("a",), "o2": ("a",)})
    assert verify(p, s).ok
    # U is reached from V, so dropping o2 fails; with b only at s0, V is never reached
    assert not verify(p, memoryless(p, {"o0": ("a",), "o1": ("a",)})).ok
    s = memoryless(p, {"o0": ("b",), "o2": ("a",)})
    v = verify(p, s)
    assert not v.ok and "cannot reach a target" in v.reason  # losing, but not for lack of a key


def test_empty_memory_update_is_losing_not_a_dropped_branch() -> None:
    """Dropping a successor whose update is empty would hide the branch into X."""
    p = memory_needed()
    s = left_right(p)
    assert verify(p, s).ok
    s.update.pop((0, z(p, "or"), a(p, "a")))
    v = verify(p, s)
    assert not v.ok and v.losing_pair == ("s0", "m0")
    assert v.reason == ("pair (s0, m0) is reachable and plays 'a', which may lead to 'r', "
                        "but the memory update (m0, 'or', 'a') is empty")


def test_avoid_state_reached() -> None:
    b = PomdpBuilder(name="avoid")
    b.add_transition("s0", "go", "G", "1/2")
    b.add_transition("s0", "go", "X", "1/2")
    b.set_initial({"s0": 1})
    b.add_target("G")
    b.add_avoid("X")
    p = b.build()
    v = verify(p, memoryless(p, {"s0": ("go",)}))
    assert not v.ok and v.losing_pair == ("X", "m0")
    assert v.reason == "pair (X, m0) is reachable and is an avoid state"


def test_every_initial_state_counts() -> None:
    b = PomdpBuilder(name="two-starts")
    b.add_transition("s0", "go", "G", 1)
    b.add_transition("L", "go", "L", 1)
    b.set_initial({"s0": "1/2", "L": "1/2"})
    b.add_target("G")
    for s, o in (("s0", "o"), ("L", "o"), ("G", "g")):
        b.set_observation(s, o)
    p = b.build()
    v = verify(p, memoryless(p, {"o": ("go",)}))
    assert not v.ok and v.losing_pair == ("L", "m0")
    assert v.reachable_pairs == 3


def test_nothing_propagates_out_of_a_target() -> None:
    """The hand-changed move out of G into a losing loop L must not be followed."""
    q = leaky_target()
    v = verify(q, memoryless(q, {"s0": ("go",), "G": ("go",)}))
    assert v.ok, v.reason
    assert v.reachable_pairs == 2  # s0 and G; L only through G


# -- size -------------------------------------------------------------------------------------------


def test_large_product_is_fast() -> None:
    """20,000 states x 5 memory states: well under the 50,000 x 5 the verifier is meant for."""
    n, mu = 20_000, 5
    rng = random.Random(7)
    trans = []
    for s in range(n - 1):
        row = {}
        for act in (0, 1):
            succ = sorted({rng.randrange(n), s + 1})
            row[act] = tuple((t, 1.0 / len(succ)) for t in succ)
        trans.append(row)
    trans.append({})
    p = Pomdp(
        name="big", state_names=tuple(f"s{i}" for i in range(n)), action_names=("a", "b"),
        obs_names=tuple(f"o{i}" for i in range(50)), obs=tuple(i % 50 for i in range(n)),
        trans=tuple(trans), initial=((0, 1),), targets=frozenset({n - 1}),
    )
    acts = {(m, zz): frozenset({0, 1}) for m in range(mu) for zz in range(50)}
    upd = {(m, zz, act): frozenset({(m + 1) % mu, (m + zz) % mu}) for m in range(mu) for zz in range(50) for act in (0, 1)}
    v = verify(p, Strategy(StrategyClass("fsc", mu, "obs"), acts, upd))
    assert v.ok, v.reason
    assert v.reachable_pairs > n * 2


# -- the CLI ------------------------------------------------------------------------------------------


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pomsat", "verify", *args],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)


def test_cli_verifies_a_written_strategy(tmp_path: Path) -> None:
    p = from_dict(yaml.safe_load((ROOT / "examples" / "paper-m3.yaml").read_text()))
    good, bad = tmp_path / "good.yaml", tmp_path / "bad.json"
    good.write_text(yaml.safe_dump(m3_strategy(p, ("a",)).to_named(p)))
    bad.write_text(json.dumps(m3_strategy(p, ("b",)).to_named(p)))
    model = str(ROOT / "examples" / "paper-m3.yaml")

    proc = run_cli(model, str(good), "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["verified"] is True and out["losing_pair"] is None and out["reachable_pairs"] == 4

    proc = run_cli(model, str(bad), "--json")
    assert proc.returncode == 1, proc.stderr  # the check failed
    out = json.loads(proc.stdout)
    assert out["verified"] is False and out["losing_pair"] == ["s0", "m0"]
    assert "cannot reach a target" in out["reason"]

    proc = run_cli(model, str(good))
    assert proc.returncode == 0 and proc.stdout.startswith("verified (memoryless, 4 reachable pairs)")


def test_cli_fsc_round_trip(tmp_path: Path) -> None:
    p = memory_needed()
    path = tmp_path / "mem.yaml"
    model = tmp_path / "model.yaml"
    model.write_text(yaml.safe_dump(model_dict(p)))
    q = from_dict(yaml.safe_load(model.read_text()))
    path.write_text(yaml.safe_dump(left_right(q).to_named(q)))
    proc = run_cli(str(model), str(path), "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["verified"] is True


@pytest.mark.parametrize("content, message", [
    ("actions: [", "not valid YAML"),
    ("- 1\n- 2\n", "must hold a mapping"),
    ("class: {kind: memoryless}\nactions: {m0: {o0: [zz]}}\n", "unknown action 'zz' in strategy"),
    ("class: {kind: fsc, memory: two}\nactions: {}\n", "malformed strategy"),
    ("actions: {}\n", "malformed strategy"),
])
def test_cli_malformed_strategy_file_is_exit_2(tmp_path: Path, content: str, message: str) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(content)
    proc = run_cli(str(ROOT / "examples" / "paper-m3.yaml"), str(path))
    assert proc.returncode == 2
    assert proc.stderr.startswith("pomsat: error: ") and message in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr


def test_cli_missing_strategy_file_is_exit_2(tmp_path: Path) -> None:
    proc = run_cli(str(ROOT / "examples" / "paper-m3.yaml"), str(tmp_path / "nope.yaml"))
    assert proc.returncode == 2 and "cannot read strategy file" in proc.stderr


def model_dict(p: Pomdp) -> dict:
    """A Pomdp as the native format's dictionary (for CLI tests)."""
    names = p.state_names
    return {
        "states": list(names),
        "actions": list(p.action_names),
        "initial": {names[s]: str(q) for s, q in p.initial},
        "targets": [names[s] for s in sorted(p.targets)],
        "avoid": [names[s] for s in sorted(p.avoid)],
        "observations": {names[s]: p.obs_names[p.obs[s]] for s in range(p.num_states)},
        "transitions": {
            names[s]: {p.action_names[act]: {names[t]: str(q) for t, q in row} for act, row in p.trans[s].items()}
            for s in range(p.num_states) if p.trans[s]
        },
    }


def test_verdict_is_frozen() -> None:
    v = Verdict(True, "x")
    with pytest.raises(dataclasses.FrozenInstanceError):
        v.ok = False  # type: ignore[misc]


def test_shrinking_is_bounded_by_its_budget() -> None:
    """Shrinking stops when its CPU budget is spent (a share of the solver's time), still winning."""
    from pomsat.compiler.model import PomdpBuilder
    from pomsat.compiler.strategy.shrink import shrink, shrink_budget
    from pomsat.compiler.strategy.classes import Strategy, StrategyClass

    b = PomdpBuilder(name="two-ways")
    for a in ("left", "right"):
        b.add_transition("s", a, "s", "1/2")
        b.add_transition("s", a, "G", "1/2")
    b.set_initial({"s": 1})
    b.add_target("G")
    p = b.build()
    both = Strategy(StrategyClass("memoryless", 1), {(0, 0): frozenset({0, 1})}, {})
    assert verify(p, both).ok
    assert shrink(p, both).act(0, 0) == frozenset({1})  # no budget: one action dropped
    unshrunk = shrink(p, both, budget_s=0.0)
    assert unshrunk.act(0, 0) == frozenset({0, 1}) and verify(p, unshrunk).ok
    assert shrink_budget(1000.0) == 50.0
