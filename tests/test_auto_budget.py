"""``--time-limit`` is the whole command's budget: compiles stop at the deadline, cancelled
attempts are killed (their whole process tree) and recorded, and ``--strategy auto`` stops
narrowing when its budget is spent. Behaviour only: what the record says, never how long it took."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from pomsat.compiler.compile import compile_to_file
from pomsat.compiler.errors import Stopped
from pomsat.compiler.families import generate_spec
from pomsat.compiler.result import ANSWER_UNKNOWN, EXPLICIT, TIMEOUT, WINNING
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.compiler.strategy.verify import verify
from pomsat.runners.solve.auto import solve_auto
from pomsat.runners.process.executor import Cancel
from pomsat.runners.solve.search import SolveRequest, SolveResult, solve
from oracle import memory_needed
from fakes import fake_entry, new_marker, survivors, wait_for, write_registry

ROOT = Path(__file__).resolve().parent.parent
MU2 = StrategyClass("fsc", 2, "obs", False)


def test_a_compile_stops_when_its_callback_says_so_and_leaves_no_cnf(tmp_path: Path) -> None:
    pomdp = generate_spec("intercept", "5-1")
    out = tmp_path / "x.cnf"
    asked = []

    def stop() -> bool:
        asked.append(1)
        return len(asked) > 2

    with pytest.raises(Stopped):
        compile_to_file(pomdp, MU2, "layered", 8, out, stop=stop)
    assert len(asked) == 3 and not out.exists()
    plain = compile_to_file(pomdp, MU2, "layered", 8, tmp_path / "a.cnf")
    polled = compile_to_file(pomdp, MU2, "layered", 8, tmp_path / "b.cnf", stop=lambda: False)
    assert polled.gbd_hash == plain.gbd_hash and polled.num_clauses == plain.num_clauses


def test_the_time_limit_stops_a_compile_that_would_overrun_it() -> None:
    """avoid:7-2 (13,021 states) at 16 memory states: the layered compile alone takes far longer
    than the budget; it stops at the deadline and the attempt says so."""
    pomdp = generate_spec("avoid", "7-2")
    r = solve(pomdp, SolveRequest(classes=(StrategyClass("fsc", 16),), time_limit=3))
    assert r.answer == ANSWER_UNKNOWN and r.status == TIMEOUT and not r.complete
    last = r.attempts[-1]
    assert last["stopped"] == "compile" and last["status"] == TIMEOUT and last["cancelled"] is False, r.attempts
    assert "time limit reached (while compiling" in r.reason


def test_a_cancelled_search_kills_its_hanging_solver_and_records_it(tmp_path: Path) -> None:
    marker = new_marker()
    registry = write_registry(tmp_path / "solvers.yaml", {"hang": fake_entry("hang.py", marker, "--children", "2")})
    token = Cancel()
    box: list[SolveResult] = []
    req = SolveRequest(classes=(MU2,), solver="hang", solvers_file=str(registry), time_limit=300, jobs=1)
    worker = threading.Thread(target=lambda: box.append(solve(memory_needed(), req, cancel=token)))
    worker.start()
    wait_for(lambda: len(survivors(marker)) >= 3, 60, "the fake solver and its children")
    token.cancel()
    worker.join(120)
    assert not worker.is_alive() and box
    r = box[0]
    assert r.answer == ANSWER_UNKNOWN and r.status is None and "cancelled by the caller" in r.reason
    assert r.attempts[-1]["cancelled"] is True and r.attempts[-1]["stopped"] == "solve"
    assert survivors(marker) == []


def test_auto_cancels_a_size_that_a_smaller_winner_made_useless(tmp_path: Path) -> None:
    """intercept:5-1: the belief-support witness has 4 memory states, memoryless wins; μ = 2's
    solver hangs. Now that the witness read as memoryless passes the verifier, so the answer
    is memoryless at once (proven minimal) and μ = 2 may never start; whatever size did start is
    cancelled on the record as useless, and no process of the hanging solver survives."""
    marker = new_marker()
    registry = write_registry(tmp_path / "solvers.yaml", {
        "split": fake_entry("race_split.py", marker, "--hang=-fsc-obs-mu2-", "--children", "2",
                            "--real", "/usr/bin/cadical")})
    pomdp = generate_spec("intercept", "5-1")
    r = solve_auto(pomdp, SolveRequest(solver="split", solvers_file=str(registry), time_limit=120), minimize=True)
    assert r.answer == WINNING and r.verified and r.strategy is not None and verify(pomdp, r.strategy).ok
    assert r.strategy.memory == 1 and r.memory_minimal is True
    sched = r.as_dict()["schedule"]
    assert sched["stopped"] == "minimal" and sched["first_answer_by"] == "explicit"
    assert all(c["why"] in ("a smaller strategy won", "minimal") for c in sched["cancelled"]), sched["cancelled"]
    started_mu2 = [a for a in r.attempts if a["memory"] == 2]
    assert all(a.get("cancelled") for a in started_mu2), r.attempts
    assert survivors(marker) == []


def test_the_budget_holds_where_auto_used_to_overrun_it() -> None:
    """avoid:7-2 under --minimize --time-limit 8 (this once ran 33 s under a 10 s budget): the
    witness answers, every SAT size still compiling or solving at the deadline is stopped and
    says so, and the answer says the memory is not proven minimal because the time ran out."""
    proc = subprocess.run([sys.executable, "-m", "pomsat", "solve", "avoid:7-2", "--minimize", "--time-limit", "8",
                           "--json"], capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["answer"] == WINNING and out["verified"] and out["encoding"] == "explicit" and out["status"] == EXPLICIT
    assert out["memory_minimal"] is False and "the time limit ran out" in out["reason"]
    sched = out["schedule"]
    assert sched["stopped"] == "time limit" and sched["minimize"] is True and sched["narrow_budget_s"] is None
    sat = [a for a in out["attempts"] if a["encoding"] != "explicit"]
    assert sat and all(a["status"] is not None or a.get("cancelled") for a in sat), sat
    # stopped at the deadline and saying so: a compile stopped, a run cancelled, or (the traps
    # engine, which has no compile and ends on its own slice's deadline) a TIMEOUT
    assert any(a.get("stopped") == "compile" or a.get("cancelled") or a["status"] == "TIMEOUT" for a in sat), sat
