"""Incremental solving of the k schedule (runners/solve/incremental.py): python-sat solvers kept in a
child across k, answers against the binary solvers and brute force, the limits of the child, the
layer order of the encoding, the model check."""

from __future__ import annotations

import json
import random
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pomsat.compiler.encodings import ENCODINGS, make_encoding
from pomsat.compiler.load import load_model
from pomsat.compiler.preprocess import preprocess
from pomsat.compiler.result import ERROR, MEMOUT, NO_STRATEGY, SAT, TIMEOUT, UNSAT, WINNING
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.compiler.strategy.verify import verify
from pomsat.runners.process.executor import Limits
from pomsat.runners.solvers.registry import load_registry
from pomsat.runners.solve.search import SolveRequest, solve
from pomsat.runners.solvers.run import SolverResult, run_solver
from oracle import exists_winning, pomdps, random_pomdp
from fakes import bench_records

pytest.importorskip("pysat")

ROOT = Path(__file__).resolve().parent.parent
CLASSES = [StrategyClass(), StrategyClass("fsc", 2), StrategyClass("fsc", 2, "paper"),
           StrategyClass(deterministic=True)]


class Blocks:
    """A sink that keeps the clauses in order (tuples)."""

    def __init__(self) -> None:
        self.label = ""
        self.clauses: list[tuple[int, ...]] = []

    def block(self, lits: np.ndarray) -> None:
        self.clauses += [tuple(row) for row in lits.tolist()]

    def clause(self, lits: list[int]) -> None:
        self.clauses.append(tuple(lits))


def emitted(enc, *parts: str) -> list[tuple[int, ...]]:
    sink = Blocks()
    for part in parts:
        getattr(enc, part)(sink)
    return sink.clauses


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pomdps(max_states=6), st.sampled_from(CLASSES), st.integers(1, 6), st.integers(1, 6))
def test_layered_layer_order_has_the_same_clauses_and_grows_with_k(pomdp, cls, k, more) -> None:
    """emit_permanent + emit_final is emit in another order; the lasting part at k begins the
    lasting part at any larger k (same ids), which is what the incremental solver relies on."""
    pre = preprocess(pomdp)
    small = make_encoding("layered", pomdp, cls, pre, k)
    assert ENCODINGS["layered"].grows_with_k
    assert Counter(emitted(small, "emit")) == Counter(emitted(small, "emit_permanent", "emit_final"))
    large = make_encoding("layered", pomdp, cls, pre, k + more)
    lasting = emitted(small, "emit_permanent")
    assert emitted(large, "emit_permanent")[: len(lasting)] == lasting


def request(cls: StrategyClass, solver: str, **kw) -> SolveRequest:
    return SolveRequest(classes=(cls,), solver=solver, time_limit=120, **kw)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pomdps(max_states=5), st.sampled_from(CLASSES), st.sampled_from(["pysat-cadical-inc", "pysat-glucose-inc"]))
def test_random_models_agree_with_kissat_and_brute_force(pomdp, cls, solver) -> None:
    truth = exists_winning(pomdp, cls) is not None
    inc = solve(pomdp, request(cls, solver))
    binary = solve(pomdp, request(cls, "kissat"))
    assert inc.answer == binary.answer == (WINNING if truth else NO_STRATEGY), (inc.reason, binary.reason)
    assert inc.complete
    if inc.answer == WINNING:
        assert inc.verified and verify(pomdp, inc.strategy).ok
    for a in inc.attempts:  # every k was solved by the incremental solver itself
        assert a["status"] in (SAT, UNSAT)


def test_hallway_solves_two_bounds_in_one_child_and_wins() -> None:
    """HW1 with two memory states (paper controller): k0 = 11 is UNSAT, k = 22 SAT; both bounds
    are solved by one python-sat solver, the model checked against the k = 22 CNF."""
    pomdp = load_model("hallway:HW1")
    cls = StrategyClass("fsc", 2, "paper")
    r = solve(pomdp, request(cls, "pysat-cadical-inc"))
    assert r.answer == WINNING and r.verified and verify(pomdp, r.strategy).ok
    assert [(a["k"], a["status"]) for a in r.attempts] == [(11, UNSAT), (22, SAT)]
    assert r.attempts[-1]["verified"] and r.solver["version"].startswith("python-sat")
    assert r.k == 22 and r.cnf["clauses"] == r.attempts[-1]["clauses"]


def test_rank_encoding_and_a_fixed_k_go_the_same_way() -> None:
    pomdp = load_model("hallway:HW1")
    lost = solve(pomdp, request(StrategyClass("fsc", 1, "paper"), "pysat-cadical-inc", encoding="rank"))
    assert lost.answer == NO_STRATEGY and lost.complete
    won = solve(pomdp, request(StrategyClass("fsc", 2, "paper"), "pysat-glucose-inc", k=22))
    assert won.answer == WINNING and [a["k"] for a in won.attempts] == [22]


def test_memory_limit_is_a_memout_record(tmp_path: Path) -> None:
    pomdp = load_model("hallway:HW5")
    r = solve(pomdp, request(StrategyClass("fsc", 2, "paper"), "pysat-cadical-inc", mem_limit_mb=120,
                             workdir=tmp_path))
    assert r.answer not in (WINNING, NO_STRATEGY)
    assert r.status == MEMOUT, (r.status, r.reason, r.attempts)
    assert "memory limit 120 MB" in (r.reason + " ".join(json.dumps(a) for a in r.attempts))


def test_time_limit_is_a_timeout_record(tmp_path: Path) -> None:
    pomdp = load_model("hallway:HW9")  # k0 = 41 takes CaDiCaL far longer than 8 s
    r = solve(pomdp, SolveRequest(classes=(StrategyClass("fsc", 2, "paper"),), solver="pysat-cadical-inc",
                                  time_limit=8, workdir=tmp_path))
    assert r.answer not in (WINNING, NO_STRATEGY)
    assert r.status == TIMEOUT, (r.status, r.reason, r.attempts)


def test_a_model_that_falsifies_a_clause_is_an_error(tmp_path: Path) -> None:
    """The parent checks the child's model against the CNF file (a wrong model cannot be caused
    with a real solver, so the saved model is written by hand)."""
    from pomsat.runners.solve.incremental import _checked

    cnf = tmp_path / "f.cnf"
    cnf.write_text("p cnf 2 2\n1 2 0\n-1 0\n")
    model = tmp_path / "m.npy"
    run = SolverResult(SAT, "x", None, [], 0.0, 0.0, 0.0, 0, None)
    np.save(model, np.array([0, 1, 0], dtype=np.int8))
    assert _checked(run, cnf, str(model), 2).status == ERROR and "clause" in run.message
    run = SolverResult(SAT, "x", None, [], 0.0, 0.0, 0.0, 0, None)
    np.save(model, np.array([0, 0, 1], dtype=np.int8))
    ok = _checked(run, cnf, str(model), 2)
    assert ok.status == SAT and ok.model_checked and ok.assignment.tolist() == [-1, 2]


def test_instance_files_still_go_to_the_binary(tmp_path: Path) -> None:
    entry = load_registry().get("pysat-cadical-inc")
    assert entry.incremental == "cadical195"
    cnf = tmp_path / "f.cnf"
    cnf.write_text("p cnf 2 2\n1 2 0\n-1 0\n")
    run = run_solver(entry, cnf, Limits(time_s=60), tmp_path)
    assert run.status == SAT and run.model_checked and run.assignment.tolist() == [-1, 2]


def test_registry_refuses_a_bad_incremental_key(tmp_path: Path) -> None:
    bad = tmp_path / "s.yaml"
    bad.write_text("solvers:\n  mine:\n    binary: [pomsat-pysat]\n    args: ['{cnf}']\n"
                   "    convention: competition\n    incremental: [1]\n")
    proc = subprocess.run([sys.executable, "-m", "pomsat", "solve", "hallway:HW1", "--solvers", str(bad),
                           "--solver", "mine"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and str(bad) in proc.stderr and "incremental" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_unknown_pysat_solver_is_a_clear_error(tmp_path: Path) -> None:
    user = tmp_path / "s.yaml"
    user.write_text("solvers:\n  mine:\n    binary: [pomsat-pysat]\n    args: ['{cnf}']\n"
                    "    convention: competition\n    incremental: nosuchsolver\n")
    r = solve(load_model("hallway:HW1"), request(StrategyClass("fsc", 2, "paper"), "mine",
                                                    solvers_file=str(user)))
    assert r.answer not in (WINNING, NO_STRATEGY)
    assert "nosuchsolver" in r.reason + json.dumps(r.attempts)


def test_cli_solve_with_the_incremental_solver() -> None:
    proc = subprocess.run([sys.executable, "-m", "pomsat", "solve", "hallway:HW1", "--strategy", "fsc", "--memory",
                           "2", "--controller", "paper", "--solver", "pysat-cadical-inc", "--json"],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["answer"] == "winning" and out["verified"] and out["solver"]["name"] == "pysat-cadical-inc"
    assert [a["status"] for a in out["attempts"]] == ["UNSAT", "SAT"]


def test_random_models_with_seeded_rng_small_memory_auto() -> None:
    """--memory auto: one child per memory size, answers as brute force says."""
    rng = random.Random(7)
    for _ in range(3):
        pomdp = random_pomdp(rng, max_states=4)
        classes = StrategyClass.from_options("fsc", "auto", max_memory=2)
        truth = any(exists_winning(pomdp, c) is not None for c in classes)
        r = solve(pomdp, SolveRequest(classes=classes, solver="pysat-cadical-inc", time_limit=120))
        assert (r.answer == WINNING) == truth, r.reason


# -- the portfolio: the incremental solver over the schedule against kissat from 2*k0 ------------


def test_portfolio_wins_on_hallway_and_says_which_lane() -> None:
    pomdp = load_model("hallway:HW1")
    cls = StrategyClass("fsc", 2, "paper")
    r = solve(pomdp, request(cls, "kissat", jobs=2, portfolio_solver="pysat-glucose-inc"))
    assert r.answer == WINNING and r.verified and verify(pomdp, r.strategy).ok
    (record,) = r.race
    assert record["lanes"] == ["pysat-glucose-inc", "kissat"] and record["winner"] in record["lanes"]
    assert r.solver["name"] == record["winner"] == r.attempts[-1]["solver"]
    assert r.attempts[-1]["verified"] and r.attempts[-1]["k"] == 22


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pomdps(max_states=5), st.sampled_from(CLASSES))
def test_portfolio_agrees_with_brute_force(pomdp, cls) -> None:
    truth = exists_winning(pomdp, cls) is not None
    r = solve(pomdp, request(cls, "kissat", jobs=2, portfolio_solver="pysat-cadical-inc"))
    assert r.answer == (WINNING if truth else NO_STRATEGY), r.reason
    assert r.complete


def test_a_portfolio_solver_must_be_incremental() -> None:
    from pomsat.compiler.errors import UsageError

    with pytest.raises(UsageError, match="not incremental"):
        solve(load_model("hallway:HW1"), request(StrategyClass("fsc", 2, "paper"), "kissat", jobs=2,
                                                 portfolio_solver="minisat"))


def test_a_suite_runs_the_incremental_solver(tmp_path: Path) -> None:
    """Suites name the incremental solver like any other."""
    suite = tmp_path / "suite.yaml"
    suite.write_text(f"""
name: inc
limits: {{time_s: 120}}
instances:
  - {{model: {ROOT}/examples/paper-m3.yaml, expected: winning}}
  - {{model: corridor:5, expected: no-strategy}}
  - {{model: 'hallway:HW1', expected: winning}}
configurations:
  - {{name: inc-fsc2, solver: pysat-cadical-inc, strategy: fsc, memory: 2, controller: paper}}
""")
    records = bench_records(suite, tmp_path / "results", jobs=1, timeout=600, cwd=tmp_path)
    assert len(records) == 3
    for rec in records:
        assert rec["solver"]["name"] == "pysat-cadical-inc"
        assert rec["verdict"] == "right", rec


def test_sat_args_only_for_a_run_expected_to_be_sat(tmp_path: Path) -> None:
    kissat = load_registry().get("kissat")
    assert "--sat" in kissat.argv(tmp_path / "f.cnf", tmp_path / "m", seek_sat=True)
    assert "--sat" not in kissat.argv(tmp_path / "f.cnf", tmp_path / "m")
    # the race gives it to the larger bound, which is still decoded and verified
    pomdp = load_model("hallway:HW1")
    r = solve(pomdp, request(StrategyClass("fsc", 2, "paper"), "kissat", jobs=2))
    assert r.answer == WINNING and r.verified and r.k == 22 and r.race[0]["bounds"] == [11, 22]
