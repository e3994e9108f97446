"""The bench's process pool: a worker that hangs past its job's hard wall limit is killed, its job
reported as died, and the other jobs go on; closing never waits forever for a worker."""

from __future__ import annotations

import os
import time

from pomsat.runners.process.pool import Pool, WorkerDied


def _sleepy(seconds: float) -> int:
    time.sleep(seconds)  # a real hang: the worker does nothing the parent can see
    return os.getpid()


def _limit(seconds: float) -> float | None:
    return 1.0 if seconds > 5 else None


def test_a_worker_past_its_hard_wall_limit_is_killed_and_the_others_go_on() -> None:
    with Pool(2, _sleepy, hard_wall=_limit) as pool:
        results = dict(pool.results([3600.0, 0.0, 0.0, 0.0]))
    died = results[3600.0]
    assert isinstance(died, WorkerDied) and died.overran_s == 1.0, died
    assert "hard wall limit of 1 s" in died.describe()
    assert isinstance(results[0.0], int)  # the other jobs answered


def test_closing_terminates_a_worker_that_will_not_exit() -> None:
    pool: Pool[float] = Pool(1, _sleepy)
    pool.workers[0].conn.send(3600.0)  # busy: it never reads the stop message
    pool.close(timeout=0.5)
    assert not pool.workers[0].process.is_alive()


def _leave_a_folder_and_die(how: str) -> str:
    import signal
    import tempfile
    folder = tempfile.mkdtemp(prefix="job-")
    (open(os.path.join(folder, "half-written"), "w")).close()
    if how == "killed":
        os.kill(os.getpid(), signal.SIGKILL)
    return folder


def test_a_workers_temporary_files_are_removed_whatever_ended_it(tmp_path, monkeypatch) -> None:
    import tempfile
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    monkeypatch.setattr(tempfile, "tempdir", None)
    with Pool(2, _leave_a_folder_and_die) as pool:
        results = dict(pool.results(["killed", "returned"]))
    assert isinstance(results["killed"], WorkerDied)
    assert results["returned"].startswith(str(tmp_path))  # the job's folder was in the worker's own
    assert list(tmp_path.iterdir()) == []
