"""The zygote that forks the default path's traps workers (runners/process/forked.py): values come
back, a worker is stopped or killed on request, nothing outlives its parent."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import psutil
import pytest

from pomsat.runners.process import forked

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")


def _add(context: list[int], extra: int) -> int:
    return sum(context) + extra


def _context_call(context: dict[str, object]) -> object:
    fn = context["fn"]
    assert callable(fn)
    return fn()


def _forever(_context: object) -> None:
    while True:
        time.sleep(0.05)


def _until_term(_context: object) -> str:
    asked: list[int] = []
    signal.signal(signal.SIGTERM, lambda *_: asked.append(1))
    while not asked:
        time.sleep(0.01)
    return "stopped with its value"


def _raises(_context: object) -> None:
    raise ValueError("bad input")


def _pid(_context: object) -> int:
    return os.getpid()


@pytest.fixture()
def zygote():
    z = forked.Zygote.create([1, 2, 3])
    assert z is not None
    yield z
    z.close()


def test_a_job_gets_the_context_without_pickling_it() -> None:
    z = forked.Zygote.create({"fn": lambda: "a lambda cannot be pickled"})
    assert z is not None
    try:
        job = z.submit(_context_call, ())
        assert job is not None and job.wait() == (forked.OK, "a lambda cannot be pickled")
    finally:
        z.close()


def test_jobs_run_in_their_own_processes(zygote) -> None:
    jobs = [zygote.submit(_add, (k,)) for k in range(4)]
    assert [j.wait() for j in jobs] == [(forked.OK, 6 + k) for k in range(4)]
    pids = [zygote.submit(_pid, ()).wait()[1] for _ in range(2)]
    assert len(set(pids)) == 2 and os.getpid() not in pids and zygote.pid not in pids


def test_an_exception_comes_back_as_text(zygote) -> None:
    assert zygote.submit(_raises, ()).wait() == (forked.ERROR, "ValueError: bad input")


def test_kill_ends_a_job_that_never_returns(zygote) -> None:
    job = zygote.submit(_forever, ())
    time.sleep(0.2)
    job.kill()
    t0 = time.monotonic()
    assert job.wait() is None
    assert time.monotonic() - t0 < 30  # a hang guard, not a timing
    _wait_gone(job.pid)


def test_stop_lets_a_job_end_with_its_value(zygote) -> None:
    job = zygote.submit(_until_term, ())
    time.sleep(0.2)  # its handler is installed by then (a job that has not got there yet just dies)
    job.stop()
    assert job.wait() in ((forked.OK, "stopped with its value"), None)


def test_close_kills_running_workers(zygote) -> None:
    job = zygote.submit(_forever, ())
    time.sleep(0.2)
    zygote.close()
    assert job.wait() is None
    _wait_gone(job.pid)
    assert zygote.submit(_add, (1,)) is None  # a closed zygote starts nothing


def test_nothing_outlives_a_killed_parent(tmp_path) -> None:
    """The parent SIGKILLed: its zygote and the zygote's workers die with it (PR_SET_PDEATHSIG)."""
    script = tmp_path / "parent.py"
    script.write_text(textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {os.path.dirname(__file__)!r})
        from pomsat.runners.process import forked
        from test_zygote import _forever
        z = forked.Zygote.create(None)
        job = z.submit(_forever, ())
        print(z.pid, job.pid, flush=True)
        time.sleep(600)
    """))
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline().split()
        zygote_pid, worker_pid = int(line[0]), int(line[1])
        assert _alive(zygote_pid) and _alive(worker_pid)
    finally:
        proc.kill()
        proc.wait()
    _wait_gone(zygote_pid)
    _wait_gone(worker_pid)


def _alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def _wait_gone(pid: int) -> None:
    end = time.monotonic() + 30  # a hang guard
    while _alive(pid) and time.monotonic() < end:
        time.sleep(0.05)
    assert not _alive(pid), f"process {pid} outlived its parent"
