"""A task's time limit bounds the loading of its model too (the budget is the budget).

Loading runs in pomsat's own process, so no supervisor can stop it; a real-time timer in the
main thread (:func:`pomsat.runners.process.inprocess.wall_deadline`) interrupts it at the
task's time limit and the record is a TIMEOUT naming the loading.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from pomsat.runners.process.inprocess import DeadlinePassed, wall_deadline

from fakes import big_drn

PY = sys.executable
REPO = Path(__file__).resolve().parent.parent




def test_a_model_that_loads_longer_than_the_time_limit_is_a_timeout(tmp_path: Path) -> None:
    model = big_drn(tmp_path / "big.drn", 300_000, half="1/2")  # several seconds to load under a 1 s limit
    suite = {"name": "slowload", "limits": {"time_s": 1, "mem_mb": 4096}, "repetitions": 1,
             "instances": [{"model": str(model), "target": "label:goal"}],
             "configurations": [{"name": "k", "solver": "kissat", "encoding": "layered"}]}
    path = tmp_path / "slowload.json"
    path.write_text(json.dumps(suite))
    start = time.monotonic()
    out = subprocess.run([PY, "-m", "pomsat", "bench", str(path), "--jobs", "1", "--results", str(tmp_path / "r"), "-q"],
                         capture_output=True, text=True, timeout=300, env={**os.environ, "PYTHONPATH": str(REPO)})
    assert out.returncode == 0, out.stderr
    (record_file,) = (tmp_path / "r" / "slowload" / "records").glob("*.json")
    record = json.loads(record_file.read_text())
    assert record["status"] == "TIMEOUT", record["reason"]
    assert record["reason"] == "loading the model took more than the time limit of 1 s"
    assert time.monotonic() - start < 120  # hang guard only


def test_wall_deadline_restores_the_previous_handler_and_leaves_an_armed_timer_alone() -> None:
    before = signal.getsignal(signal.SIGALRM)
    with wall_deadline(5):
        pass
    assert signal.getsignal(signal.SIGALRM) is before
    assert signal.getitimer(signal.ITIMER_REAL)[0] == 0
    previous = signal.signal(signal.SIGALRM, lambda signum, frame: None)
    try:
        signal.setitimer(signal.ITIMER_REAL, 30)
        with wall_deadline(0.01):  # another timer is armed: no deadline, that timer untouched
            time.sleep(0.05)
        assert signal.getitimer(signal.ITIMER_REAL)[0] > 20
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def test_wall_deadline_is_a_no_op_outside_the_main_thread() -> None:
    caught: list[BaseException] = []

    def body() -> None:
        try:
            with wall_deadline(0.01):
                time.sleep(0.05)
        except BaseException as exc:  # noqa: BLE001 - recorded for the assertion
            caught.append(exc)

    thread = threading.Thread(target=body)
    thread.start()
    thread.join(10)
    assert caught == []


def test_deadline_passed_is_not_an_ordinary_exception() -> None:
    assert not issubclass(DeadlinePassed, Exception)
    assert not issubclass(DeadlinePassed, KeyboardInterrupt)


def _solve(tmp_path: Path, *args: str) -> tuple[float, subprocess.CompletedProcess[str]]:
    start = time.monotonic()
    out = subprocess.run([PY, "-m", "pomsat", "solve", *args], capture_output=True, text=True, timeout=300,
                         env={**os.environ, "PYTHONPATH": str(REPO)})
    return time.monotonic() - start, out


def test_pomsat_solve_stops_at_its_time_limit_while_loading(tmp_path: Path) -> None:
    """The whole command's budget: a model that takes seconds to load under --time-limit 1 is an
    unknown answer naming the loading (JSON too), not a command that runs on."""
    model = big_drn(tmp_path / "big.drn", 300_000, half="1/2")
    elapsed, out = _solve(tmp_path, str(model), "--target", "label:goal", "--time-limit", "1", "--json")
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert result["answer"] == "unknown" and result["status"] == "TIMEOUT"
    assert result["reason"] == "--time-limit 1 s reached while loading the model"
    assert elapsed < 120  # hang guard only


def test_pomsat_solve_stopped_past_its_budget_names_the_last_step(tmp_path: Path) -> None:
    """HW9 with 4 memory states: loading and compiling take longer than --time-limit 2 (the
    search itself would have stopped at its limit; the command as a whole does now)."""
    elapsed, out = _solve(tmp_path, "hallway:HW9", "--strategy", "fsc", "--memory", "4", "--time-limit", "2",
                          "--no-race")
    assert out.returncode == 0, out.stderr
    assert "answer: unknown" in out.stdout
    assert "--time-limit 2 s reached" in out.stdout, out.stdout
    assert elapsed < 120  # hang guard only
