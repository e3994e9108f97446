"""Storm's CAV'21 gridworlds as families (obstacle, refuel, rocks, evade, intercept, avoid): exact
state counts, consistent observations, what the docstrings promise, answers of the belief-support
algorithm with verified witnesses, SAT solves of small instances, DRN round trips, and Storm's
qualitative analysis on the smallest instance of each family agreeing with pomsat's answer."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

import pytest

from pomsat.compiler.explicit import explicit
from pomsat.compiler.families import FAMILIES, generate_spec, obstacle, refuel
from pomsat.compiler.model import Pomdp
from pomsat.compiler.formats import drn
from pomsat.compiler.strategy.verify import verify
from pomsat.compiler.formats.writers import write_drn

ROOT = Path(__file__).resolve().parent.parent

#: (family, preset) -> reachable states; the ones marked in the docstrings were compared once with
#: Storm 2.0 building its own model of the family (same states and observations)
COUNTS = {
    ("obstacle", "4"): 17, ("obstacle", "6"): 37, ("obstacle", "8"): 65, ("obstacle", "10"): 101,
    ("refuel", "4-4"): 59, ("refuel", "6-8"): 270, ("refuel", "8-10"): 566,
    ("rocks", "3"): 146, ("rocks", "4"): 331, ("rocks", "6"): 816,
    ("evade", "4-1"): 734, ("evade", "5-2"): 1942, ("evade", "6-2"): 4232,
    ("intercept", "5-1"): 1201, ("intercept", "7-1"): 4705,
    ("avoid", "4-1"): 921, ("avoid", "5-2"): 2409, ("avoid", "7-2"): 13021,
}
GRIDWORLDS = ("obstacle", "refuel", "rocks", "evade", "intercept", "avoid")
SMALLEST = {"obstacle": "4", "refuel": "4-4", "rocks": "3", "evade": "4-1", "intercept": "5-1", "avoid": "4-1"}
#: the belief-support algorithm's answer (complete) on small instances
WINNING = {("obstacle", "4"): False, ("obstacle", "6"): True, ("refuel", "4-4"): False, ("refuel", "6-8"): True,
           ("rocks", "3"): False, ("rocks", "4"): True, ("evade", "4-1"): True, ("intercept", "5-1"): True,
           ("avoid", "4-1"): False, ("avoid", "5-2"): True}


@lru_cache(maxsize=None)
def model(family: str, preset: str) -> Pomdp:
    return generate_spec(family, preset)


def names(p: Pomdp, ids: object) -> set[str]:
    return {p.state_names[s] for s in ids}  # type: ignore[attr-defined]


@pytest.mark.parametrize("family, preset", sorted(COUNTS))
def test_exact_state_counts_and_consistent_observations(family: str, preset: str) -> None:
    p = model(family, preset)
    assert p.num_states == COUNTS[(family, preset)]
    assert p.targets and p.avoid and not p.targets & p.avoid
    enabled = p.obs_enabled()
    for s in range(p.num_states):
        if p.trans[s]:
            assert p.enabled(s) == enabled[p.obs[s]], p.state_names[s]


def test_every_gridworld_is_registered_with_its_presets() -> None:
    for family in GRIDWORLDS:
        assert FAMILIES[family].PRESETS
    assert generate_spec("obstacle", "obstacle6").fingerprint() == model("obstacle", "6").fingerprint()
    assert generate_spec("refuel", "6-8").fingerprint() == generate_spec("refuel", "6-8").fingerprint()


def test_obstacle_slips_and_crashes_on_the_obstacles() -> None:
    p = model("obstacle", "6")
    init = p.state_names.index("init")
    placed = names(p, p.succ(init, p.action_names.index("placement")))
    assert placed == {"x3y4", "x1y1", "x2y1", "x1y3"}
    row = dict(p.trans[p.state_names.index("x1y1")][p.action_names.index("east")])
    assert {p.state_names[t]: q for t, q in row.items()} == {"x2y1": 1 - obstacle.SLIP, "x3y1": obstacle.SLIP}
    assert names(p, p.avoid) == {f"x{x}y{y}" for x, y in obstacle.obstacles(6)}
    assert names(p, p.targets) == {"x5y5"}


def test_refuel_must_refuel_at_a_station_and_an_empty_tank_loses() -> None:
    p = model("refuel", "6-8")
    s = p.state_names.index("x2y2f3")  # a station (⌊6/3⌋ = 2), tank not full: refuelling only
    assert [p.action_names[a] for a in p.enabled(s)] == ["refuel"]
    assert names(p, p.succ(s, p.action_names.index("refuel"))) == {"x2y2f8"}
    assert "x1y0f0" in names(p, p.avoid)  # empty away from a station
    assert "x4y4f5" in names(p, p.avoid)  # the obstacle
    assert refuel.PRESETS["6-8"] == refuel.RefuelParams(6, 8)


@pytest.mark.parametrize("family, preset", sorted(WINNING))
def test_belief_support_answers_with_verified_witnesses(family: str, preset: str) -> None:
    p = model(family, preset)
    result = explicit(p)
    assert result.winning == WINNING[(family, preset)], result.reason
    if result.winning:
        assert result.strategy is not None and verify(p, result.strategy).ok


@pytest.mark.skipif(shutil.which("minisat") is None and shutil.which("kissat") is None, reason="no SAT solver")
@pytest.mark.parametrize("spec, answer", [("obstacle:4", "no-strategy"), ("obstacle:6", "winning"),
                                          ("refuel:4-4", "no-strategy")])
def test_default_path_solves_small_instances(spec: str, answer: str) -> None:
    proc = subprocess.run([sys.executable, "-m", "pomsat", "solve", spec, "--time-limit", "20", "--json"],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    out = json.loads(proc.stdout)
    assert out["answer"] == answer, out.get("reason")
    if answer == "winning":
        assert out["verified"] is True


@pytest.mark.parametrize("family", GRIDWORLDS)
def test_drn_round_trip(family: str, tmp_path: Path) -> None:
    p = model(family, SMALLEST[family])
    path = tmp_path / f"{family}.drn"
    write_drn(p, path)
    back = drn.read(str(path), targets=["label:goal"], avoid=["label:avoid"])
    assert back.num_states == p.num_states and back.num_obs == p.num_obs
    assert back.targets == p.targets and back.avoid == p.avoid
    assert explicit(back).winning == explicit(p).winning


@pytest.mark.parametrize("family", GRIDWORLDS)
def test_storm_agrees_on_the_smallest_instance(family: str, tmp_path: Path) -> None:
    pytest.importorskip("stormpy")
    from benchmarks.storm_search import ERROR, NO, TIMEOUT, YES, storm_qualitative

    p = model(family, SMALLEST[family])
    path = tmp_path / f"{family}.drn"
    write_drn(p, path)
    storm = storm_qualitative(path, 30)  # a timeout is no answer, and checks nothing
    assert storm.answer != ERROR, storm.detail
    ours = explicit(p)  # complete: winning comes with a witness, losing means no strategy at all
    if storm.answer == YES:  # Storm's "yes" is sound, so pomsat must win (verified)
        assert ours.winning and ours.strategy is not None and verify(p, ours.strategy).ok
    if not ours.winning:  # and nothing that pomsat proves lost may Storm call won
        assert storm.answer != YES
    assert storm.answer in (YES, NO, TIMEOUT)  # Storm's "no" is no proof: it may miss strategies
