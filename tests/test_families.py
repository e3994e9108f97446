"""The paper's benchmark families: exact state counts, determinism, the semantics each generator's
docstring promises, winnability (explicit, hand-written strategies through the verifier), and
round trips through the writers and readers."""

from __future__ import annotations

import csv
import json
import io
import time
from fractions import Fraction
from functools import lru_cache
from pathlib import Path

import pytest

from pomsat.compiler.errors import UsageError
from pomsat.compiler.explicit import explicit
from pomsat.compiler.families import FAMILIES, comb, escape, generate_spec, hallway, params_for, rocksample
from pomsat.compiler.load import load_model
from pomsat.compiler.model import Pomdp
from pomsat.compiler.formats import drn, native
from pomsat.compiler.strategy.classes import Strategy, StrategyClass
from pomsat.compiler.strategy.verify import verify
from pomsat.compiler.formats.writers import to_native, write_drn, write_native
from pomsat.runners.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
#: the paper's tables (runners/data/README.md)
TABLES = ROOT / "runners" / "data" / "paper-tables.csv"

#: The paper's state counts for the Hallway instances (its Table 1); cross-checked with
#: runners/data/paper-tables.csv below.
PAPER_K = {"HW1": 14, "HW2": 16, "HW3": 18, "HW4": 22, "HW5": 30, "HW6": 35, "HW7": 40, "HW8": 45, "HW9": 50}
PAPER_HALLWAY = {"HW1": 3573, "HW2": 4189, "HW3": 4981, "HW4": 9341, "HW5": 15245,
                 "HW6": 22721, "HW7": 31733, "HW8": 39273, "HW9": 47581}


#: CPU seconds each cached model took to generate (the suite shares two cores with solver runs,
#: so wall time would make the speed check flaky)
GENERATION_CPU: dict[tuple[str, str], float] = {}


@lru_cache(maxsize=None)
def model(family: str, preset: str) -> Pomdp:
    start = time.process_time()
    p = generate_spec(family, preset)
    GENERATION_CPU[(family, preset)] = time.process_time() - start
    return p


def sid(p: Pomdp, name: str) -> int:
    return p.state_names.index(name)


def succ_names(p: Pomdp, state: str, action: str) -> dict[str, object]:
    row = p.trans[sid(p, state)][p.action_names.index(action)]
    return {p.state_names[t]: q for t, q in row}


def assert_obs_consistent(p: Pomdp) -> None:
    enabled = p.obs_enabled()
    for s in range(p.num_states):
        if p.trans[s]:
            assert p.enabled(s) == enabled[p.obs[s]], p.state_names[s]


# -- counts -----------------------------------------------------------------------------------
@pytest.mark.parametrize("preset", list(escape.PRESETS))
def test_escape_has_exactly_n4_plus_3_states(preset: str) -> None:
    n = escape.PRESETS[preset].size
    p = model("escape", preset)
    assert p.num_states == n ** 4 + 3
    assert p.targets == {sid(p, "goal")}
    assert sid(p, "caught") in p.avoid and len(p.avoid) == 1 + n * n
    assert_obs_consistent(p)


@pytest.mark.parametrize("preset", list(rocksample.PRESETS))
def test_rocksample_has_the_paper_count_plus_goal_and_destroyed(preset: str) -> None:
    n = rocksample.PRESETS[preset].rocks
    p = model("rocksample", preset)
    formula = 9 * ((n + 2) * 2 ** (n - 1) - (2 * n + 1))
    product = [s for s in p.state_names if s.startswith("at")]
    assert len(product) == formula == rocksample.paper_count(n)
    assert p.num_states == formula + 2
    assert {p.state_names[s] for s in p.targets} == {"goal"}
    assert {p.state_names[s] for s in p.avoid} == {"destroyed"}
    assert_obs_consistent(p)


@pytest.mark.parametrize("preset", list(hallway.PRESETS))
def test_hallway_has_the_papers_state_count(preset: str) -> None:
    p = model("hallway", preset)
    assert p.num_states == PAPER_HALLWAY[preset]
    assert p.num_states == 4 * hallway.PRESETS[preset].free_cells + 1
    assert len(p.targets) == 4 and {p.state_names[s] for s in p.avoid} == {"destroyed"}
    assert_obs_consistent(p)


@pytest.mark.parametrize("preset", list(comb.PRESETS))
def test_comb_has_the_papers_state_count(preset: str) -> None:
    assert 4 * len(comb.layout(comb.PRESETS[preset]).free) + 1 == PAPER_HALLWAY[preset]
    if preset in ("HW1", "HW9"):  # the models other tests build anyway
        p = model("comb", preset)
        assert p.num_states == PAPER_HALLWAY[preset]
        assert len(p.targets) == 4 and {p.state_names[s] for s in p.avoid} == {"destroyed"}
        assert_obs_consistent(p)


def test_paper_counts_are_those_of_tables_csv() -> None:
    with TABLES.open() as f:
        rows = {row["name"]: int(row["states"]) for row in csv.DictReader(f)}
    ks = {row["name"]: row["sat_k"] for row in csv.DictReader(TABLES.open())}
    for name, count in PAPER_HALLWAY.items():
        assert rows[name] == count and int(ks[name]) == PAPER_K[name]
    for name, params in escape.PRESETS.items():
        assert rows[name] == params.size ** 4 + 3
    for name, params in rocksample.PRESETS.items():
        assert rows[name] == rocksample.paper_count(params.rocks)


def test_the_largest_presets_generate_in_a_few_seconds() -> None:
    for family, preset in (("escape", "Escape12"), ("rocksample", "RS9"), ("hallway", "HW9"), ("comb", "HW9")):
        model(family, preset)  # cached: generated (and timed) once for the count tests
        assert GENERATION_CPU[(family, preset)] < 15, (family, preset, GENERATION_CPU[(family, preset)])


# -- presets and specs --------------------------------------------------------------------------
def test_preset_aliases_name_the_same_instance() -> None:
    assert params_for("escape", "5") == params_for("escape", "Escape5") == params_for("Escape", "escape5")
    assert params_for("rocksample", "4") == params_for("rocksample", "RS4") == params_for("rocksample", "RS[4]")
    assert params_for("hallway", "1") == params_for("hallway", "HW1")
    assert params_for("comb", "1") == params_for("comb", "HW1")
    assert load_model("escape:3").fingerprint() == model("escape", "Escape3").fingerprint()


@pytest.mark.parametrize("family, preset, fragment", [
    ("nosuch", "1", "known families: .*comb, .*escape, .*hallway, .*rocksample"),
    ("escape", "13", "Escape3"),
    ("rocksample", "RS3", "RS4"),
    ("hallway", "HW10", "HW9"),
    ("comb", "HW0", "HW9"),
])
def test_unknown_family_or_preset_lists_the_known_ones(family: str, preset: str, fragment: str) -> None:
    with pytest.raises(UsageError, match=fragment):
        generate_spec(family, preset)


def test_target_and_avoid_specs_replace_the_familys_own() -> None:
    p = generate_spec("escape", "3", targets=["label:caught"], avoid=["label:goal"])
    caught = {sid(p, "caught")} | {sid(p, f"R{r}.{c}_A{r}.{c}") for r in range(3) for c in range(3)}
    assert p.targets == caught
    assert p.avoid == {sid(p, "goal")}
    q = generate_spec("rocksample", "4", targets=["obs:at22_good"])
    assert q.targets and all(q.obs_names[q.obs[s]] == "at22_good" for s in q.targets)
    assert q.avoid == {sid(q, "destroyed")}  # no --avoid: the family's own stays


def test_every_family_is_registered() -> None:
    assert {"escape", "rocksample", "hallway", "comb"} <= set(FAMILIES)
    for module in FAMILIES.values():
        assert module.PRESETS and callable(module.generate)


# -- determinism ----------------------------------------------------------------------------------
@pytest.mark.parametrize("family, preset", [("escape", "4"), ("rocksample", "5"), ("hallway", "HW1"), ("comb", "HW1")])
def test_same_preset_same_model(family: str, preset: str) -> None:
    assert generate_spec(family, preset).fingerprint() == model(family, preset).fingerprint()


def test_comb_layouts_are_seeded_and_differ_between_seeds() -> None:
    for name in ("HW1", "HW5", "HW9"):
        params = comb.PRESETS[name]
        assert comb.layout(params) == comb.layout(params)
    base = comb.PRESETS["HW1"]
    other = comb.HallwayParams(base.width, base.levels, base.depth, base.free_cells, base.seed + 100)
    assert comb.layout(other).render() != comb.layout(base).render()
    assert len(comb.layout(other).free) == base.free_cells


# -- Escape semantics -------------------------------------------------------------------------
def test_escape_goal_is_one_step_from_every_pair_and_capture_is_possible() -> None:
    p = model("escape", "Escape4")
    goal, caught = sid(p, "goal"), sid(p, "caught")
    for s in range(p.num_states):
        if p.trans[s] and p.state_names[s] != "init":
            hits_agent = [a for a in p.enabled(s) if p.succ(s, a) == (caught,)]
            others = [a for a in p.enabled(s) if a not in hits_agent]
            assert others, p.state_names[s]  # some move never walks into the agent
            assert all(goal in p.succ(s, a) for a in others)
    # robot at (1,1), agent at (1,2): east walks into the agent; north gets away (distance 2)
    assert succ_names(p, "R1.1_A1.2", "east") == {"caught": 1}
    north = succ_names(p, "R1.1_A1.2", "north")
    assert north["goal"] == Fraction(1, 10) and "caught" not in north and "R0.1_A1.2" in north
    assert sum(north.values()) == 1
    # agent at (1,3) on the east edge (3 neighbours + staying): east brings the robot next to it,
    # and the agent may step onto it
    east = succ_names(p, "R1.1_A1.3", "east")
    assert east["caught"] == Fraction(9, 10) / 4 and east["goal"] == Fraction(1, 10)
    # bumping into the border keeps the robot in place
    assert "R0.0_A2.2" in succ_names(p, "R0.0_A2.2", "north")
    deploy = succ_names(p, "init", "west")
    assert len(deploy) == 15 and all(s.startswith("R0.0_") for s in deploy)


def test_escape_observations_see_walls_and_an_adjacent_agent() -> None:
    assert escape.observation(4, (0, 0), (1, 0)) == "walls-NW_agent-S"
    assert escape.observation(4, (1, 1), (3, 3)) == "walls-none_agent-none"
    assert escape.observation(4, (3, 3), (3, 2)) == "walls-SE_agent-W"


def border_strategy(p: Pomdp) -> Strategy:
    """Memoryless: bump into a wall while the agent is unseen, flee along the border when seen."""
    opposite = {"N": "S", "S": "N", "E": "W", "W": "E"}
    name = {"N": "north", "S": "south", "E": "east", "W": "west"}
    actions: dict[tuple[int, int], frozenset[int]] = {}
    enabled = p.obs_enabled()
    for z, zname in enumerate(p.obs_names):
        if not enabled[z]:
            continue
        if not zname.startswith("walls-"):
            choice = "north"  # init: every action deploys
        else:
            walls_part, agent_part = zname[len("walls-"):].split("_agent-")
            walls = set() if walls_part == "none" else set(walls_part)
            agent = None if agent_part == "none" else agent_part
            if agent is None:
                choice = name[sorted(walls)[0]] if walls else "north"
            else:
                along = [d for d in "NSEW" if d not in walls and d != agent
                         and (len(walls) != 1 or d not in {opposite[w] for w in walls})]
                choice = name[along[0]] if along else "north"
        actions[(0, z)] = frozenset({p.action_names.index(choice)})
    return Strategy(StrategyClass("memoryless", 1, "obs", True), actions)


@pytest.mark.parametrize("preset", ["Escape3", "Escape4", "Escape6"])
def test_escape_is_won_by_a_memoryless_border_strategy(preset: str) -> None:
    p = model("escape", preset)
    verdict = verify(p, border_strategy(p))
    assert verdict.ok, verdict.reason


def test_escape_with_a_wrong_strategy_loses() -> None:
    p = model("escape", "Escape3")
    always_east = Strategy(StrategyClass(), {(0, z): frozenset({p.action_names.index("east")})
                                             for z, acts in enumerate(p.obs_enabled()) if acts})
    assert not verify(p, always_east).ok


# -- RockSample semantics -----------------------------------------------------------------------
def test_rocksample_sampling_rules() -> None:
    p = model("rocksample", "RS4")  # rocks 0..3 at (0,2), (2,0), (2,2), (1,1)
    assert succ_names(p, "at02_GGBB_held-", "sample") == {"at02_GGBB_held0": 1}
    assert succ_names(p, "at20_GGBB_held0", "sample") == {"goal": 1}
    assert succ_names(p, "at02_GGBB_held0", "sample") == {"at02_GGBB_held0": Fraction(1, 2),
                                                          "at02_GGBB_held-": Fraction(1, 2)}
    assert succ_names(p, "at22_GGBB_held0", "sample") == {"destroyed": 1}
    assert succ_names(p, "at00_GGBB_held0", "sample") == {"at00_GGBB_held0": 1}  # no rock here
    assert succ_names(p, "at00_GGBB_held0", "west") == {"at00_GGBB_held0": 1}
    assert succ_names(p, "at00_GGBB_held0", "east") == {"at01_GGBB_held0": 1}
    names = {p.state_names[s] for s, _ in p.initial}
    assert len(names) == 11 and all(s.startswith("at00_") and s.endswith("_held-") for s in names)
    z = {p.obs_names[p.obs[sid(p, s)]] for s in ("at02_GGBB_held-", "at02_BGGB_held-", "at00_GGBB_held-")}
    assert z == {"at02_good", "at02_bad", "at00"}


# -- Hallway semantics and memory -------------------------------------------------------------
def test_hallway_layouts_are_seeded_and_differ_between_seeds() -> None:
    for name in ("HW1", "HW5", "HW9"):
        params = hallway.PRESETS[name]
        assert hallway.layout(params) == hallway.layout(params)
    base = hallway.PRESETS["HW4"]
    other = hallway.HallwayParams(base.free_cells, base.k, base.start_cells, base.stairs, base.seed + 100)
    assert hallway.layout(other).render() != hallway.layout(base).render()
    assert len(hallway.layout(other).free) == base.free_cells


def test_hallway_actions_may_fail_and_traps_look_like_floor() -> None:
    p = model("hallway", "HW1")
    lay = hallway.layout(hallway.PRESETS["HW1"])
    corner = lay.start[-1]  # the start hallway's east end, a trap niche north of it
    trap = (corner[0] - 1, corner[1])
    assert trap in lay.traps
    east_end = hallway.state_name(corner, "N")
    assert succ_names(p, east_end, "forward") == {"destroyed": Fraction(9, 10), east_end: Fraction(1, 10)}
    assert hallway.observation(lay, corner, "N") == "walls-..R."  # the trap is open ahead
    south = hallway.state_name(corner, "S")
    assert succ_names(p, south, "turn-left") == {hallway.state_name(corner, "E"): Fraction(9, 10),
                                                  south: Fraction(1, 10)}
    bump = hallway.state_name(lay.start[0], "S")
    assert succ_names(p, bump, "forward") == {bump: 1}
    assert {p.state_names[s] for s, _ in p.initial} == {hallway.state_name(c, "S") for c in lay.start}
    assert all(c[0] < lay.goal[0] for c in lay.start)  # the goal is to the south


def test_hallway_hall_is_connected_to_the_start() -> None:
    lay = hallway.layout(hallway.PRESETS["HW2"])
    seen, todo = {lay.start[0]}, [lay.start[0]]
    while todo:
        r, c = todo.pop()
        for nxt in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
            if nxt in lay.free and nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    assert seen == lay.free


@pytest.mark.parametrize("preset", list(hallway.PRESETS))
def test_hallway_wall_follower_wins_within_the_papers_k(preset: str) -> None:
    p = model("hallway", preset)
    params = hallway.PRESETS[preset]
    assert hallway.follower_steps(hallway.layout(params)) == params.k == PAPER_K[preset]
    verdict = verify(p, hallway.follower(p))
    assert verdict.ok, verdict.reason


def test_hallway_blind_strategies_lose() -> None:
    p = model("hallway", "HW1")
    names = p.action_names
    for support in ({"forward"}, {"turn-left"}, {"forward", "turn-left"}, {"forward", "turn-left", "turn-right"}):
        acts = frozenset(names.index(a) for a in support)
        blind = Strategy(StrategyClass("fsc", 1, "paper"), {(0, z): acts for z in range(p.num_obs)})
        assert not verify(p, blind).ok, support


def test_hallway_follower_without_its_memory_loses() -> None:
    p = model("hallway", "HW1")
    s = hallway.follower(p)
    stuck = Strategy(s.cls, s.actions, {k: frozenset({0}) for k in s.update})  # never turns
    assert not verify(p, stuck).ok


# -- Comb semantics and memory (the first Hallway reading) -------------------------------------------------------------
def test_comb_actions_may_fail_and_traps_destroy() -> None:
    p = model("comb", "HW1")
    lay = comb.layout(comb.PRESETS["HW1"])
    trap = min(lay.traps)
    above = (trap[0] - 1, trap[1])
    fwd = succ_names(p, comb.state_name(above, "S"), "forward")
    assert fwd == {"destroyed": Fraction(9, 10), comb.state_name(above, "S"): Fraction(1, 10)}
    turn = succ_names(p, comb.state_name(above, "S"), "turn-left")
    assert turn == {comb.state_name(above, "E"): Fraction(9, 10), comb.state_name(above, "S"): Fraction(1, 10)}
    assert {p.state_names[s] for s, _ in p.initial} == {comb.state_name(c, "S") for c in lay.start}
    assert all(c[0] < lay.goal[0] for c in lay.start)  # the goal is to the south


def test_comb_aliases_a_trap_shaft_with_the_goal_shaft() -> None:
    """Why no memoryless strategy wins: a start state at a trap shaft's top sees what the goal
    shaft's top sees, and both shafts look the same inside."""
    lay = comb.layout(comb.PRESETS["HW1"])
    goal_top = (lay.signs[0][0] + 1, lay.goal_shafts[0])
    trap_tops = [c for c in lay.start if (c[0] + 1, c[1]) in lay.free]
    assert trap_tops
    z = comb.observation(lay, goal_top, "S")
    assert z == "walls-...B"
    assert any(comb.observation(lay, c, "S") == z for c in trap_tops)
    inside = {comb.observation(lay, (goal_top[0] + 1, goal_top[1]), "S")}
    for top in trap_tops:
        cell = (top[0] + 1, top[1])
        while cell in lay.free:
            inside.add(comb.observation(lay, cell, "S"))
            cell = (cell[0] + 1, cell[1])
        assert cell in lay.traps
    assert inside == {"walls-.LR."}


def sign_strategy(p: Pomdp) -> Strategy:
    """Two memory states: remember the sign (niche on the right), turn into the next shaft."""
    a = {name: i for i, name in enumerate(p.action_names)}
    enabled = p.obs_enabled()
    actions: dict[tuple[int, int], frozenset[int]] = {}
    update: dict[tuple[int, int, int], frozenset[int]] = {}
    for z, zname in enumerate(p.obs_names):
        for m in (0, 1):
            if zname == "walls-..R.":
                act = "turn-left" if m else "forward"
            elif zname == "walls-...B":
                act = "forward" if m else "turn-right"
            elif zname.startswith("walls-F") or zname == "walls-.L.B":
                act = "turn-right"
            else:
                act = "forward"
            if enabled[z]:
                actions[(m, z)] = frozenset({a[act]})
            nxt = 1 if zname == "walls-.L.." else m if zname in ("walls-..R.", "walls-...B") else 0
            for b in range(p.num_actions):
                update[(m, z, b)] = frozenset({nxt})
    return Strategy(StrategyClass("fsc", 2, "obs", True), actions, update)


@pytest.mark.parametrize("preset", ["HW1", "HW2", "HW4"])
def test_comb_is_won_with_two_memory_states(preset: str) -> None:
    p = model("comb", preset)
    verdict = verify(p, sign_strategy(p))
    assert verdict.ok, verdict.reason


def test_comb_strategy_without_memory_walks_into_a_trap() -> None:
    p = model("comb", "HW1")
    s = sign_strategy(p)
    forgetful = Strategy(s.cls, s.actions, {k: frozenset({0}) for k in s.update})
    assert not verify(p, forgetful).ok


# -- general strategies (explicit) --------------------------------------------------------------
@pytest.mark.parametrize("family, preset", [("escape", "Escape3"), ("escape", "Escape4"),
                                            ("rocksample", "RS4"), ("comb", "HW1")])
def test_small_instances_are_winning_for_general_strategies(family: str, preset: str) -> None:
    result = explicit(model(family, preset))
    assert result.winning, result.reason


def test_explicit_finds_escape_lost_when_capture_is_the_only_way_out() -> None:
    p = generate_spec("escape", "3", targets=["states:R2.2_A0.0"])  # a pair state, not the goal
    assert not explicit(p).winning


# -- writers and readers ----------------------------------------------------------------------
def canonical(p: Pomdp, drop: int | None = None) -> tuple:
    """Model content up to renaming of states (by id) and observations (by partition)."""
    keep = [s for s in range(p.num_states) if s != drop]
    classes = (sorted(s for s in keep if p.obs[s] == z) for z in range(p.num_obs))
    obs_classes = sorted(c for c in classes if c)
    trans = tuple(
        tuple(sorted((p.action_names[a], tuple((t, float(q)) for t, q in row)) for a, row in p.trans[s].items()))
        for s in keep
    )
    return (len(keep), tuple(map(tuple, obs_classes)), trans, tuple(sorted(p.targets)), tuple(sorted(p.avoid)))


@pytest.mark.parametrize("family, preset", [("escape", "3"), ("rocksample", "RS4"), ("hallway", "HW1")])
@pytest.mark.parametrize("ext", [".yaml", ".json"])
def test_native_round_trip_is_identical(tmp_path: Path, family: str, preset: str, ext: str) -> None:
    p = model(family, preset)
    path = tmp_path / f"m{ext}"
    write_native(p, path)
    back = native.read(str(path))
    assert back.fingerprint() == p.fingerprint()
    assert back.initial == p.initial and back.obs_names == p.obs_names


def test_to_native_writes_fractions_as_strings() -> None:
    data = to_native(model("rocksample", "RS4"))
    assert data["transitions"]["at02_GGBB_held0"]["sample"] == {"at02_GGBB_held-": "1/2", "at02_GGBB_held0": "1/2"}
    assert data["transitions"]["at00_GGBB_held0"]["east"] == {"at01_GGBB_held0": 1}
    assert data["initial"]["at00_GGBB_held-"] == "1/11"
    assert "goal" not in data["transitions"] and data["targets"] == ["goal"]


@pytest.mark.parametrize("family, preset", [("escape", "3"), ("rocksample", "RS4"), ("hallway", "HW1")])
def test_drn_round_trip_keeps_the_model(tmp_path: Path, family: str, preset: str) -> None:
    p = model(family, preset)
    path = tmp_path / "m.drn"
    write_drn(p, path)
    back = drn.read(str(path), ["label:goal"], ["label:avoid"])
    if len(p.initial) == 1:
        assert canonical(back) == canonical(p)
        assert back.initial_support() == p.initial_support()
    else:  # the extra init state is the last one; it leads to the initial distribution
        extra = back.num_states - 1
        assert back.num_states == p.num_states + 1
        assert back.initial_support() == (extra,)
        (row,) = back.trans[extra].values()
        assert [(t, float(q)) for t, q in row] == [(t, float(q)) for t, q in p.initial]
        assert canonical(back, drop=extra) == canonical(p)


def test_drn_header_labels_and_stream(tmp_path: Path) -> None:
    p = model("escape", "3")
    out = io.StringIO()
    write_drn(p, out, labels={"caught": [sid(p, "caught")]})
    text = out.getvalue()
    lines = text.splitlines()
    assert "@type: POMDP" in lines and "@model" in lines
    assert lines[lines.index("@nr_states") + 1] == "84"
    # absorbing states get one self-loop each (no live state shares their observations)
    assert lines[lines.index("@nr_choices") + 1] == str(sum(len(r) for r in p.trans) + len(p.targets | p.avoid))
    assert f"state {sid(p, 'init')} {{{p.obs[sid(p, 'init')]}}} init" in lines
    assert f"state {sid(p, 'caught')} {{{p.obs[sid(p, 'caught')]}}} avoid caught" in lines
    assert "\t\t" + str(sid(p, "goal")) + " : 1/10" in lines
    decimal = io.StringIO()
    write_drn(p, decimal, exact=False)
    assert "\t\t" + str(sid(p, "goal")) + " : 0.1" in decimal.getvalue().splitlines()


# -- the command ------------------------------------------------------------------------------
def test_pomsat_generate_writes_each_format(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for name in ("e.yaml", "e.json", "e.drn"):
        assert main(["generate", "escape:Escape3", "-o", str(tmp_path / name)]) == 0
        printed = capsys.readouterr().out
        assert "84 states, 4 actions, 36 observations" in printed
    assert load_model(str(tmp_path / "e.yaml")).fingerprint() == model("escape", "Escape3").fingerprint()
    assert load_model(str(tmp_path / "e.drn"), targets=["label:goal"]).num_states == 84


def test_pomsat_generate_rejects_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["generate", "escape:99", "-o", str(tmp_path / "x.yaml")]) == 2
    assert "unknown preset" in capsys.readouterr().err
    assert main(["generate", "escape:3", "-o", str(tmp_path / "x.txt")]) == 2
    assert "unknown output format" in capsys.readouterr().err
    assert not (tmp_path / "x.yaml").exists()


# -- memory needs through the SAT path (small instances; needs kissat) --------------------------
def solve_json(args: list[str], capsys: pytest.CaptureFixture[str]) -> dict:
    from pomsat.runners.solvers.registry import load_registry

    if load_registry().get("kissat").resolve() is None:
        pytest.skip("kissat is not installed")
    assert main(["solve", *args, "--solver", "kissat", "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_small_comb_needs_memory(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    params = comb.HallwayParams(width=22, levels=1, depth=5, free_cells=45, seed=3)
    path = tmp_path / "hw.yaml"
    write_native(comb.generate(params), path)
    memoryless = solve_json([str(path), "--encoding", "rank"], capsys)
    assert (memoryless["answer"], memoryless["complete"]) == ("no-strategy", True)
    two = solve_json([str(path), "--memory", "2"], capsys)
    assert (two["answer"], two["verified"]) == ("winning", True)


@pytest.mark.parametrize("preset", ["HW1", "HW2", "HW3"])
def test_hallway_blind_strategies_lose_complete(preset: str, capsys: pytest.CaptureFixture[str]) -> None:
    result = solve_json([f"hallway:{preset}", "--strategy", "fsc", "--memory", "1", "--controller", "paper",
                         "--encoding", "rank"], capsys)
    assert (result["answer"], result["complete"]) == ("no-strategy", True)


def test_hallway_paper_controller_wins_with_two_memory_states_at_the_papers_k(capsys: pytest.CaptureFixture[str]) -> None:
    result = solve_json(["hallway:HW1", "--strategy", "fsc", "--memory", "2", "--controller", "paper",
                         "--encoding", "paper", "--k", str(PAPER_K["HW1"])], capsys)
    assert (result["answer"], result["verified"], result["k"]) == ("winning", True, 14)


def test_rocksample_paper_controller_wins_with_two_memory_states_and_k_8(capsys: pytest.CaptureFixture[str]) -> None:
    result = solve_json(["rocksample:RS4", "--strategy", "fsc", "--memory", "2", "--controller", "paper",
                         "--k", "8"], capsys)
    assert (result["answer"], result["verified"], result["k"]) == ("winning", True, 8)


def test_escape_is_won_memoryless_with_k_2(capsys: pytest.CaptureFixture[str]) -> None:
    result = solve_json(["escape:3", "--k", "2"], capsys)
    assert (result["answer"], result["verified"], result["k"]) == ("winning", True, 2)
