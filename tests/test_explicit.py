"""The explicit belief-support algorithm (compiler/explicit.py), the brute-force oracle, and the
class inclusions, on the paper's examples, hand-built models and hypothesis-generated ones.

Cross-checks: a "winning" answer of explicit must come with a witness controller that the
independent verifier accepts; a "losing" answer must agree with every brute-force class; the
oracle's cuts must never change its answers.
"""

from __future__ import annotations

import dataclasses
import json
import random
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings

from pomsat.compiler.explicit import explicit, explicit_witness
from pomsat.compiler.model import Pomdp, PomdpBuilder
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.compiler.strategy.verify import verify
from explicit_reference import reference_winning
from oracle import (
    leaky_target,
    ORACLE_CLASSES,
    SearchLimit,
    exists_winning,
    memory_needed,
    paper_m1,
    paper_m2,
    paper_m3,
    pomdps,
    random_pomdp,
    randomisation_needed,
    search_nodes,
)

ROOT = Path(__file__).resolve().parent.parent


def C(kind: str = "fsc", memory: int = 1, controller: str = "obs", det: bool = False) -> StrategyClass:
    if kind == "memoryless":
        return StrategyClass("memoryless", 1, "obs", det)
    return StrategyClass("fsc", memory, controller, det)  # type: ignore[arg-type]


MEMORYLESS = C("memoryless")


def by_initial_observation(p: Pomdp) -> list[Pomdp]:
    """The model once per initial observation, its initial distribution restricted to it."""
    zs = sorted({p.obs[s] for s in p.initial_support()})
    return [dataclasses.replace(p, initial=tuple((s, q) for s, q in p.initial if p.obs[s] == z)) for z in zs]


def check_explicit_answer(p: Pomdp) -> bool:
    """explicit(p), with its winning answer certified by verified witnesses, and the same answer
    without the MDP-region pruning and from the plain reference implementation."""
    result = explicit(p)
    assert result.winning == explicit(p, prune=False).winning == reference_winning(p), p
    if result.winning:
        if result.strategy is not None:
            verdict = verify(p, result.strategy)
            assert verdict.ok, verdict.reason
        else:  # only a fixed initial memory over several initial observations can prevent it
            assert len({p.obs[s] for s in p.initial_support()}) > 1 and result.witness_note
    else:
        assert result.strategy is None
    parts = by_initial_observation(p)
    answers = [explicit(q).winning for q in parts]
    assert result.winning == all(answers)
    for q, won in zip(parts, answers):
        witness = explicit_witness(q)
        if won:
            verdict = verify(q, witness)
            assert verdict.ok, verdict.reason
        else:
            assert witness is None
    return result.winning


def plain_support_mdp_winning(p: Pomdp) -> bool:
    """The WRONG algorithm of docs/semantics.md: an MDP over supports alone (here only to show that
    the trap model really is a trap)."""
    absorbing = p.targets | p.avoid
    def split(states: set[int]) -> list[frozenset[int]]:
        by: dict[int, set[int]] = {}
        for s in states:
            by.setdefault(p.obs[s], set()).add(s)
        return [frozenset(b) for b in by.values()]
    start = split(set(p.initial_support()))
    succ: dict[frozenset[int], dict[int, list[frozenset[int]]]] = {}
    todo = list(start)
    while todo:
        b = todo.pop()
        if b in succ:
            continue
        live = [s for s in b if s not in absorbing]
        succ[b] = {}
        for a in (p.enabled(live[0]) if live else ()):
            post = {t for s in live for t in p.succ(s, a)}
            succ[b][a] = split(post)
            todo.extend(succ[b][a])
    w = set(succ)
    while True:
        good = {b for b in w if b & p.targets}
        changed = True
        while changed:
            changed = False
            for b in w - good:
                if any(all(c in w for c in cs) and any(c in good for c in cs) for cs in succ[b].values()):
                    good.add(b)
                    changed = True
        if good == w:
            return all(b in w for b in start)
        w = good


# -- the paper's examples --------------------------------------------------------------------------


def test_m1_is_winning() -> None:
    r = explicit(paper_m1())
    assert r.winning and r.supports == 2


def test_m2_is_losing_fully_observed_and_with_the_sink_aliased() -> None:
    for shared in (False, True):
        r = explicit(paper_m2(shared))
        assert not r.winning, shared
        assert r.reason == "initial support {s0} is not almost-sure winning"
        # the MDP winning region already excludes s0; without it, the nested fixpoint needs a
        # second round (one round would keep s0: it can reach G)
        unpruned = explicit(paper_m2(shared), prune=False)
        assert not unpruned.winning and unpruned.iterations >= 2
        for cls in ORACLE_CLASSES:
            assert exists_winning(paper_m2(shared), cls) is None, cls.label()


def test_a_plain_mdp_over_supports_calls_aliased_m2_winning() -> None:
    trap = paper_m2(shared_obs=True)
    assert plain_support_mdp_winning(trap)  # the wrong algorithm falls in
    assert not explicit(trap).winning
    assert plain_support_mdp_winning(paper_m1()) and explicit(paper_m1()).winning


def test_m3_is_winning_and_only_by_playing_a_at_s0() -> None:
    p = paper_m3()
    assert check_explicit_answer(p)
    found = exists_winning(p, MEMORYLESS)
    assert found is not None
    assert found.act(0, p.obs_names.index("o0")) == frozenset({p.action_names.index("a")})
    # forbid a at s0 (b only) by making V an avoid state: then nothing wins
    b_only = dataclasses.replace(p, avoid=frozenset({p.state_names.index("V")}),
                                 trans=tuple({} if p.state_names[s] == "V" else r for s, r in enumerate(p.trans)))
    assert not explicit(b_only).winning


# -- hand-built models -------------------------------------------------------------------------------


def test_memory_needed_general_and_two_memory_states_win_memoryless_does_not() -> None:
    p = memory_needed()
    assert check_explicit_answer(p)
    assert exists_winning(p, MEMORYLESS) is None
    assert exists_winning(p, C("memoryless", det=True)) is None
    assert exists_winning(p, C(memory=1)) is None
    s = exists_winning(p, C(memory=2))
    assert s is not None and verify(p, s).ok
    assert exists_winning(p, C(memory=2, det=True)) is not None
    # the blind controller needs a third memory state here (r enables a only)
    assert exists_winning(p, C(memory=2, controller="paper")) is None
    assert exists_winning(p, C(memory=3, controller="paper")) is not None


def test_randomisation_needed() -> None:
    p = randomisation_needed()
    assert check_explicit_answer(p)
    assert exists_winning(p, MEMORYLESS) is not None
    assert exists_winning(p, C("memoryless", det=True)) is None
    assert exists_winning(p, C(memory=2, det=True)) is not None  # memory can stand in for the coin


def two_starts(same_obs: bool) -> Pomdp:
    """Start in x or y; x needs a, y needs b (the other action falls into X)."""
    b = PomdpBuilder(name="two-starts")
    obs = {"x": "o" if same_obs else "ox", "y": "o" if same_obs else "oy", "G": "g", "X": "bad"}
    for s, z in obs.items():
        b.set_observation(s, z)
    b.add_transition("x", "a", "G", 1)
    b.add_transition("x", "b", "X", 1)
    b.add_transition("y", "a", "X", 1)
    b.add_transition("y", "b", "G", 1)
    b.set_initial({"x": Fraction(1, 2), "y": Fraction(1, 2)})
    b.add_target("G")
    b.add_avoid("X")
    return b.build()


def test_initial_support_is_split_by_observation() -> None:
    seen = two_starts(same_obs=False)
    r = explicit(seen)
    assert r.winning and check_explicit_answer(seen)
    assert exists_winning(seen, MEMORYLESS) is not None
    # the blind controller cannot tell x from y at the start, so it loses at every memory size
    for mu in (1, 2, 3):
        assert exists_winning(seen, C(memory=mu, controller="paper")) is None
    hidden = two_starts(same_obs=True)
    assert not explicit(hidden).winning
    assert "{x, y}" in explicit(hidden).reason


def test_every_initial_support_must_win() -> None:
    b = PomdpBuilder(name="one-bad-start")
    for s, z in (("s0", "o0"), ("L", "o1"), ("G", "g")):
        b.set_observation(s, z)
    b.add_transition("s0", "go", "G", 1)
    b.add_transition("L", "go", "L", 1)
    b.set_initial({"s0": "1/2", "L": "1/2"})
    b.add_target("G")
    r = explicit(b.build())
    assert not r.winning and r.reason == "initial support {L} is not almost-sure winning"


def test_target_start_and_targets_sharing_an_observation() -> None:
    b = PomdpBuilder(name="shared-goal-obs")
    for s in ("s0", "G"):
        b.set_observation(s, "o")
    b.add_transition("s0", "go", "s0", "1/2")
    b.add_transition("s0", "go", "G", "1/2")
    b.set_initial({"G": 1})
    b.add_target("G")
    p = b.build()
    assert explicit(p).winning
    q = dataclasses.replace(p, initial=((p.state_names.index("s0"), 1),))
    assert check_explicit_answer(q)


def test_nothing_propagates_out_of_a_target() -> None:
    r = explicit(leaky_target())
    assert r.winning and r.supports == 2  # {L} is never explored


def test_a_support_with_no_common_safe_action_loses_its_predecessors_too() -> None:
    """s0 -a-> G or {y1, y2} (one observation): y1 wins only by b, y2 only by c, so the support
    {y1, y2} has no safe action and loses, and so does s0, whose only action may lead there.
    (The fixpoint once pruned predecessors only of supports it removed itself, not of supports
    born dead: it called s0 winning, and building the witness failed.)"""
    b = PomdpBuilder(name="no-common-action")
    b.add_transition("s0", "a", "G", "1/2")
    b.add_transition("s0", "a", "y1", "1/4")
    b.add_transition("s0", "a", "y2", "1/4")
    for y, good, bad in (("y1", "b", "c"), ("y2", "c", "b")):
        b.add_transition(y, good, "G", 1)
        b.add_transition(y, bad, "X", 1)
    for state, obs in (("s0", "start"), ("y1", "fork"), ("y2", "fork"), ("G", "goal"), ("X", "crash")):
        b.set_observation(state, obs)
    b.set_initial({"s0": 1})
    b.add_target("G")
    b.add_avoid("X")
    p = b.build()
    assert not check_explicit_answer(p)  # losing, and the reference implementation agrees
    from pomsat.compiler.families import generate_spec

    refuel = generate_spec("refuel", "5-6")  # the gridworld where it showed
    r = explicit(refuel)
    assert r.winning and r.strategy is not None and verify(refuel, r.strategy).ok


def test_avoid_states_lose() -> None:
    b = PomdpBuilder(name="avoid")
    b.add_transition("s0", "a", "G", "1/2")
    b.add_transition("s0", "a", "X", "1/2")
    b.add_transition("s0", "b", "s0", "1/2")
    b.add_transition("s0", "b", "G", "1/2")
    b.set_initial({"s0": 1})
    b.add_target("G")
    b.add_avoid("X")
    p = b.build()
    assert check_explicit_answer(p)  # b is safe
    only_a = dataclasses.replace(p, trans=tuple({0: r[0]} if 0 in r else r for r in p.trans))
    assert not explicit(only_a).winning


def test_long_chain_scales() -> None:
    """Fully observed, the supports are the 5,000 singletons; with three observations cycling,
    supports grow along the chain (a quadratic number of pairs), still fast for n = 400."""
    for n, obs_count in ((5000, 0), (400, 3)):
        b = PomdpBuilder(name="chain")
        for i in range(n - 1):
            if obs_count:
                b.set_observation(f"s{i}", f"o{i % obs_count}")
            b.add_transition(f"s{i}", "go", f"s{i + 1}", "1/2")
            b.add_transition(f"s{i}", "go", "s0", "1/2")
        if obs_count:
            b.set_observation(f"s{n - 1}", "goal")
        b.set_initial({"s0": 1})
        b.add_target(f"s{n - 1}")
        r = explicit(b.build())
        assert r.winning and r.supports == n, r
        assert r.pairs == n if not obs_count else r.pairs > 50 * n, r


# -- the CLI -----------------------------------------------------------------------------------------


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pomsat", "explicit", *args],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)


@pytest.mark.parametrize("name, answer", [("paper-m1", "winning"), ("paper-m2", "losing"), ("paper-m3", "winning")])
def test_cli_json_on_the_examples(name: str, answer: str) -> None:
    proc = run_cli(f"examples/{name}.yaml", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["answer"] == answer
    assert out["supports"] >= 1 and out["states"] >= 2 and out["time_s"] >= 0
    if answer == "winning":  # with its witness, checked by the verifier
        assert out["verified"] is True and out["strategy"]["class"]["kind"] in ("memoryless", "fsc")
    else:
        assert out["strategy"] is None and out["verified"] is False


def test_cli_text_and_target_options() -> None:
    proc = run_cli("examples/paper-m3.yaml")
    assert proc.returncode == 0 and proc.stdout.startswith("winning (4 supports, 4 states, ")
    proc = run_cli("examples/paper-m3.yaml", "--avoid", "states:U", "--json")
    assert proc.returncode == 0 and json.loads(proc.stdout)["answer"] == "losing"
    proc = run_cli("examples/paper-m3.yaml", "--target", "states:U,G", "--json")
    assert proc.returncode == 0 and json.loads(proc.stdout)["answer"] == "winning"


def test_cli_bad_model_is_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("states: [s0]\nactions: [a]\ninitial: s0\ntargets: []\ntransitions: {s0: {a: {s0: 1}}}\n")
    proc = run_cli(str(bad))
    assert proc.returncode == 2 and proc.stderr.startswith("pomsat: error: ") and "Traceback" not in proc.stderr


# -- random models: explicit, brute force and the class inclusions ------------------------------------------


def label(cls: StrategyClass) -> str:
    return cls.label()


def implications(win: dict[str, bool]) -> list[tuple[str, str]]:
    """Pairs (A, B): a winning strategy of class A is one of class B (or can be turned into one)."""
    pairs = [
        ("fsc-paper-mu1", "memoryless"),  # a blind strategy is memoryless
        ("memoryless", "fsc-obs-mu2"),
        ("fsc-paper-mu1", "fsc-paper-mu2"),
        ("fsc-paper-mu2", "fsc-paper-mu3"),
        ("fsc-obs-mu2", "fsc-obs-mu3"),
        ("memoryless", "fsc-obs-mu1"),
        ("fsc-obs-mu1", "memoryless"),
    ]
    for mu in (1, 2, 3):
        pairs.append((f"fsc-paper-mu{mu}", f"fsc-obs-mu{mu}"))
    for base in [c.label() for c in ORACLE_CLASSES if not c.deterministic]:
        pairs.append((base + "-det", base))
    pairs.append(("memoryless-det", "fsc-obs-mu1-det"))
    pairs.append(("fsc-obs-mu1-det", "memoryless-det"))
    for name in win:
        pairs.append((name, "explicit"))
    return pairs


def check_model(p: Pomdp) -> dict[str, bool]:
    win = {}
    for cls in ORACLE_CLASSES:
        found = exists_winning(p, cls)
        if found is not None:
            verdict = verify(p, found)
            assert verdict.ok, (cls.label(), verdict.reason)
            assert found.cls == cls
        win[cls.label()] = found is not None
    win["explicit"] = check_explicit_answer(p)
    for a, b in implications(win):
        assert not win[a] or win[b], f"{a} wins but {b} does not\n{p}"
    return win


@settings(max_examples=200, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(pomdps())
def test_inclusions_and_explicit_against_brute_force(p: Pomdp) -> None:
    check_model(p)


def test_random_models_exercise_both_answers_and_the_class_differences() -> None:
    """The same checks on 300 seeded models, counting what they exercise (so the property test
    above is not vacuous: both answers occur, and classes do differ)."""
    rng = random.Random("pomsat-explicit")
    outcomes = {True: 0, False: 0}
    differ = 0
    for _ in range(300):
        win = check_model(random_pomdp(rng))
        outcomes[win["explicit"]] += 1
        differ += len(set(win.values())) > 1
    assert outcomes[True] >= 50 and outcomes[False] >= 50, outcomes
    assert differ >= 3, differ


def test_oracle_cuts_never_change_an_answer() -> None:
    """The optimistic and the symmetry cut against the plain exhaustive search, where the plain
    search finishes within a node budget."""
    rng = random.Random("pomsat-cuts")
    compared = 0
    for i in range(120):
        p = random_pomdp(rng, max_states=4)
        for cls in (MEMORYLESS, C(memory=2), C(memory=2, controller="paper"), C(memory=3, det=True),
                    C(memory=2, det=True)):
            fast = exists_winning(p, cls) is not None
            try:
                plain = exists_winning(p, cls, prune=False, symmetry=False, node_limit=3000) is not None
            except SearchLimit:
                continue
            compared += 1
            assert fast == plain, (i, cls.label(), p)
    assert compared >= 400, compared


def test_oracle_search_is_small_on_random_models() -> None:
    rng = random.Random("pomsat-nodes")
    worst = 0
    for _ in range(100):
        p = random_pomdp(rng)
        for cls in ORACLE_CLASSES:
            _found, nodes = search_nodes(p, cls)
            worst = max(worst, nodes)
    assert worst < 5000, worst


def test_lazy_widening_agrees_with_the_reference_on_larger_models() -> None:
    """Larger seeded models (up to 9 states, 4 actions, 2 observations) where supports must widen
    beyond their first action: both answers after several rounds occur, with and without the MDP
    pruning, and every answer is the reference implementation's; winning ones verify."""
    rng = random.Random("pomsat-explicit-wide")
    widened = {True: 0, False: 0}
    for _ in range(400):
        p = random_pomdp(rng, min_states=5, max_states=9, max_actions=4, max_obs=2)
        expected = reference_winning(p)
        for prune in (True, False):
            r = explicit(p, prune=prune)
            assert r.winning == expected, (prune, p)
            if r.strategy is not None:
                assert r.winning and verify(p, r.strategy).ok
            if r.rounds > 1:
                widened[r.winning] += 1
    assert widened[True] >= 5 and widened[False] >= 3, widened
