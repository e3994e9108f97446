"""Racing the --k auto schedule's bounds in pairs: the same answers as one after the other, the
record names the winner, and the losing run is killed with its whole process tree."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pomsat.compiler.load import load_model
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.compiler.strategy.verify import verify
from pomsat.runners.solve.search import SolveRequest, SolveResult, solve
from fakes import fake_entry, new_marker, survivors, write_registry

REPO = Path(__file__).resolve().parents[1]
PAPER2 = StrategyClass(kind="fsc", memory=2, controller="paper")


def _both(model: str, solver: str, cls: StrategyClass, **extra: object) -> tuple:
    # the strategies as decoded: shrinking is budgeted in CPU time, so where it stops may differ
    extra.setdefault("shrink", False)
    pomdp = load_model(model)
    one = solve(pomdp, SolveRequest(classes=(cls,), solver=solver, jobs=1, **extra))
    two = solve(pomdp, SolveRequest(classes=(cls,), solver=solver, jobs=2, **extra))
    return pomdp, one, two


@pytest.mark.parametrize("model", [str(REPO / "examples" / f"paper-m{m}.yaml") for m in (1, 2, 3)]
                         + ["hallway:HW1"])
@pytest.mark.parametrize("solver", ["minisat", "kissat"])
def test_race_gives_the_answer_and_strategy_of_the_sequential_search(model: str, solver: str) -> None:
    pomdp, one, two = _both(model, solver, PAPER2)
    assert two.answer == one.answer and two.complete == one.complete
    if one.strategy is not None:
        assert two.strategy is not None and verify(pomdp, two.strategy).ok
        same_solver = all(r.get("winner_solver", solver) == solver for r in two.race)
        if two.k == one.k and same_solver:  # the same bound and solver: the same strategy
            assert two.strategy.to_named(pomdp) == one.strategy.to_named(pomdp)
    assert "race" not in one.as_dict()
    if two.race:  # the record names the bound that won and says which attempt it was
        record = two.as_dict()
        assert all(r["winner"] is None or r["winner"] in r["bounds"] for r in record["race"])
        won = [a for a in record["attempts"] if a.get("race") == "won"]
        assert [a["k"] for a in won] == [r["winner"] for r in record["race"] if r["winner"] is not None]


def test_hallway_races_k0_against_twice_k0_and_the_sat_bound_wins() -> None:
    _, one, two = _both("hallway:HW1", "kissat", PAPER2)
    assert one.answer == two.answer == "winning" and one.k == two.k == 22
    assert two.race and two.race[0]["bounds"] == [11, 22] and two.race[0]["winner"] == 22
    assert two.strategy is not None and one.strategy is not None
    if two.race[0].get("winner_solver", "kissat") == "kissat":  # not kissat's sat_partner (CaDiCaL)
        assert two.strategy.to_named(two.pomdp) == one.strategy.to_named(one.pomdp)


def test_the_losing_run_is_killed_with_its_children(tmp_path: Path) -> None:
    marker = new_marker()
    registry = write_registry(tmp_path / "solvers.yaml", {
        "split": fake_entry("race_split.py", marker, "--hang=-k11", "--children", "2", "--real", "/usr/bin/cadical")})
    pomdp = load_model("hallway:HW1")
    result = solve(pomdp, SolveRequest(classes=(PAPER2,), solver="split", jobs=2, solvers_file=str(registry),
                                       time_limit=60, workdir=tmp_path / "work"))
    assert result.answer == "winning" and result.verified and result.k == 22
    assert result.race[0]["winner"] == 22
    assert [k["k"] for k in result.race[0]["killed"]] == [11]
    assert [a["k"] for a in result.attempts] == [22] and result.attempts[0]["race"] == "won"
    assert survivors(marker) == []


def _race_with_partner(tmp_path: Path, marker: str, entry_args: tuple[str, ...],
                       partner_args: tuple[str, ...]) -> SolveResult:
    """HW1 at mu = 2 raced by the fake entry "split" whose sat_partner is the fake "partner",
    each running the real CaDiCaL unless its arguments say otherwise."""
    split = fake_entry("race_split.py", marker, *entry_args, "--real", "/usr/bin/cadical")
    partner = fake_entry("race_split.py", marker, *partner_args, "--real", "/usr/bin/cadical")
    registry = write_registry(tmp_path / "solvers.yaml", {"split": {**split, "sat_partner": "partner"},
                                                         "partner": partner})
    return solve(load_model("hallway:HW1"), SolveRequest(classes=(PAPER2,), solver="split", jobs=2,
                                                         solvers_file=str(registry), time_limit=60,
                                                         workdir=tmp_path / "work"))


def test_the_sat_partner_takes_the_larger_bound_from_the_start(tmp_path: Path) -> None:
    """HW1 at mu = 2: the entry hangs on k = 11; its sat_partner runs k = 22 from the start (not
    after k = 11) and answers; the hanging run is killed with its children."""
    marker = new_marker()
    result = _race_with_partner(tmp_path, marker, ("--hang=-k11", "--children", "2"), ())
    assert result.answer == "winning" and result.verified and result.k == 22
    record = result.as_dict()["race"][0]
    assert record["bounds"] == [11, 22] and record["winner"] == 22
    assert [(k["k"], k["solver"]) for k in record["killed"]] == [(11, "split")]
    assert [(a["k"], a["status"], a["race"], a["solver"]) for a in result.attempts] == [(22, "SAT", "won", "partner")]
    assert survivors(marker) == []


def test_a_free_core_starts_the_entry_on_the_bound_its_partner_still_runs(tmp_path: Path) -> None:
    """HW1 at mu = 2: k = 11 is refuted by the entry while its sat_partner hangs on k = 22. Once
    k = 11 is done the entry joins k = 22 and answers; the hanging partner is killed with its
    children, and the record says who joined, when, and who won."""
    marker = new_marker()
    result = _race_with_partner(tmp_path, marker, (), ("--hang=-k22", "--children", "2"))
    assert result.answer == "winning" and result.verified and result.k == 22
    record = result.as_dict()["race"][0]
    assert record["bounds"] == [11, 22] and record["winner"] == 22 and record["winner_solver"] == "split"
    assert record["joined"]["solver"] == "split" and record["joined"]["k"] == 22
    assert [(k["k"], k["solver"]) for k in record["killed"]] == [(22, "partner")]
    assert [(a["k"], a["status"], a["race"]) for a in result.attempts] == [(11, "UNSAT", "finished"), (22, "SAT", "won")]
    assert result.attempts[-1]["solver"] == "split"
    assert survivors(marker) == []


def test_a_refuted_bound_kills_the_run_on_a_smaller_one(tmp_path: Path) -> None:
    """HW1 at mu = 2: the run on k = 11 hangs and k = 22 is refuted at once. UNSAT at 22 implies
    UNSAT at 11, so the hanging run is killed (with its children) instead of waited for, and the
    search goes on to k = 44, where the real CaDiCaL finds the strategy."""
    marker = new_marker()
    registry = write_registry(tmp_path / "solvers.yaml", {"split": fake_entry(
        "race_split.py", marker, "--hang=-k11", "--unsat=-k22", "--children", "2", "--real", "/usr/bin/cadical")})
    pomdp = load_model("hallway:HW1")
    result = solve(pomdp, SolveRequest(classes=(PAPER2,), solver="split", jobs=2, solvers_file=str(registry),
                                       time_limit=60, workdir=tmp_path / "work"))
    assert result.answer == "winning" and result.verified and result.k == 44
    first = result.race[0]
    assert first["winner"] is None and [k["k"] for k in first["killed"]] == [11]
    assert [(a["k"], a["status"]) for a in result.attempts][:2] == [(22, "UNSAT"), (44, "SAT")]
    assert survivors(marker) == []


@pytest.mark.parametrize("value", ["split", "", 3])
def test_a_sat_partner_must_name_another_solver(tmp_path: Path, value: object) -> None:
    from pomsat.compiler.errors import UsageError
    from pomsat.runners.solvers.registry import load_registry
    split = fake_entry("race_split.py", "m", "--real", "/usr/bin/cadical")
    path = write_registry(tmp_path / "solvers.yaml", {"split": {**split, "sat_partner": value}})
    with pytest.raises(UsageError, match="sat_partner.*must name another solver"):
        load_registry(str(path))


def test_a_run_the_winner_overrides_stays_on_the_record(tmp_path: Path) -> None:
    """k = 11 crashes at once (not definitive, so the race waits for k = 22, which wins): the
    crashed run is not among the attempts judged, but the race record keeps it and its cost."""
    marker = new_marker()
    registry = write_registry(tmp_path / "solvers.yaml", {
        "split": fake_entry("race_split.py", marker, "--crash=-k11", "--real", "/usr/bin/cadical")})
    pomdp = load_model("hallway:HW1")
    result = solve(pomdp, SolveRequest(classes=(PAPER2,), solver="split", jobs=2, solvers_file=str(registry),
                                       time_limit=60, workdir=tmp_path / "work"))
    assert result.answer == "winning" and result.verified and result.k == 22
    record = result.as_dict()["race"][0]
    assert record["winner"] == 22 and record["killed"] == []
    (crashed,) = record["overridden"]
    assert crashed["k"] == 11 and crashed["status"] not in ("SAT", "UNSAT") and crashed["cpu_s"] is not None
    assert survivors(marker) == []


def test_cli_records_the_race_and_no_race_turns_it_off(tmp_path: Path) -> None:
    base = [sys.executable, "-m", "pomsat", "solve", "hallway:HW1", "--strategy", "fsc", "--memory", "2",
            "--controller", "paper", "--json", "--no-shrink"]
    raced = json.loads(subprocess.run(base + ["--jobs", "2"], capture_output=True, text=True, check=True).stdout)
    plain = json.loads(subprocess.run(base + ["--no-race"], capture_output=True, text=True, check=True).stdout)
    assert raced["race"][0]["bounds"] == [11, 22] and "race" not in plain
    assert raced["answer"] == plain["answer"] == "winning" and raced["verified"] and plain["verified"]
    if raced["race"][0]["winner_solver"] == "kissat":  # not its sat_partner: the same model, the same strategy
        assert raced["strategy"] == plain["strategy"]


def test_the_larger_bound_is_compiled_beside_the_smaller_into_the_same_cnf(monkeypatch: pytest.MonkeyPatch) -> None:
    from pomsat.runners.process import forked
    started = []
    real_start = forked.start
    monkeypatch.setattr(forked, "start", lambda f, args: started.append(args[4]) or real_start(f, args))
    _, one, two = _both("hallway:HW1", "kissat", PAPER2)
    assert started == [22]  # only the race forks: k = 22 beside k = 11
    assert one.k == two.k == 22 and two.cnf["gbd_hash"] == one.cnf["gbd_hash"]


def test_with_another_thread_running_the_bounds_are_compiled_in_turn(monkeypatch: pytest.MonkeyPatch) -> None:
    import threading

    from pomsat.runners.process import forked
    started = []
    monkeypatch.setattr(forked, "start", lambda f, args: started.append(args[4]))
    release = threading.Event()
    other = threading.Thread(target=release.wait)
    other.start()
    try:
        _, one, two = _both("hallway:HW1", "kissat", PAPER2)
    finally:
        release.set()
        other.join()
    assert started == [] and two.answer == one.answer == "winning"
    assert two.cnf["gbd_hash"] == one.cnf["gbd_hash"]


def test_a_child_that_fails_leaves_the_compile_to_the_parent(monkeypatch: pytest.MonkeyPatch) -> None:
    from pomsat.runners.process import forked
    real_start = forked.start

    def broken(f: object, args: tuple) -> object:
        return real_start(lambda: 1 / 0, ())
    monkeypatch.setattr(forked, "start", broken)
    _, one, two = _both("hallway:HW1", "kissat", PAPER2)
    assert two.answer == "winning" and two.verified and two.cnf["gbd_hash"] == one.cnf["gbd_hash"]


def test_a_stop_in_the_first_compile_kills_the_child_compiling_the_second(monkeypatch: pytest.MonkeyPatch) -> None:
    import os

    import psutil

    from pomsat.compiler.errors import Stopped
    from pomsat.runners.process import forked
    from pomsat.runners.solve import search
    children = []
    real_start, real_compile, parent = forked.start, search._compile_one, os.getpid()
    monkeypatch.setattr(forked, "start", lambda f, args: children.append(real_start(f, args)) or children[-1])

    def stopped_here(*args: object) -> object:  # the deadline passes in the parent's compile only
        if os.getpid() == parent:
            raise Stopped("compile stopped")
        return real_compile(*args)
    monkeypatch.setattr(search, "_compile_one", stopped_here)
    result = solve(load_model("hallway:HW7"), SolveRequest(classes=(PAPER2,), solver="kissat", jobs=2))
    assert result.answer == "unknown" and result.status == "TIMEOUT"
    assert result.attempts[-1]["stopped"] == "compile"
    assert len(children) == 1 and children[0].killed
    # the run supervisor, kept for the next run, is this process's child; no compiling child is
    assert [p for p in psutil.Process().children(recursive=True)
            if not any(a.endswith("supervisor.py") for a in p.cmdline())] == []
