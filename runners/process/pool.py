"""A small process pool that notices a worker's death and goes on without it.

``multiprocessing.Pool`` waits forever for the result of a task whose worker was SIGKILLed (what
the OOM killer does), and ``concurrent.futures.ProcessPoolExecutor`` gives up on *every* pending
task once one worker dies. ``pomsat bench`` needs neither: the dead worker's task must get an
ERROR record, a new worker must take its place and the other tasks must go on. So each worker
here holds one job at a time on its own pipe, and the parent waits on the pipes and the workers'
process sentinels together: a sentinel that fires before a result arrives is a dead worker, and
:meth:`Pool.results` yields :class:`WorkerDied` for its job.

Workers are forked (they start at once and inherit the imported modules) and ask for
``PR_SET_PDEATHSIG`` (SIGTERM), so they also stop when the parent dies, whatever killed it.

Each worker gets a temporary folder of its own, made by the parent, as its ``TMPDIR`` (and
:mod:`tempfile`'s folder). A job's ``TemporaryDirectory`` is removed as the job unwinds, but not
when the worker is killed, nor when a stop signal lands inside the removal itself; the parent
removes the worker's folder, whatever is left in it, once the worker has exited.
"""

from __future__ import annotations

import multiprocessing
import os
import shutil
import signal
import tempfile
import time
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any, Callable, Generic, Iterable, Iterator, TypeVar

from pomsat.runners.process.supervisor import PR_SET_PDEATHSIG, prctl

J = TypeVar("J")


@dataclass(frozen=True)
class WorkerDied:
    """The worker running a job died before it answered (``exitcode`` as multiprocessing gives
    it: ``-N`` for signal N)."""

    exitcode: int | None
    #: the job's hard wall limit, when the pool killed the worker for running past it
    overran_s: float | None = None

    def describe(self) -> str:
        if self.overran_s is not None:
            return f"killed by the pool: the task ran past its hard wall limit of {self.overran_s:g} s"
        code = self.exitcode
        if code is not None and code < 0:
            try:
                return f"killed by {signal.Signals(-code).name}"
            except ValueError:
                return f"killed by signal {-code}"
        return f"exited with status {code}"


@dataclass(frozen=True)
class JobFailed:
    """The job raised an exception in its worker (``error``, re-created in the parent)."""

    error: BaseException


def _worker_main(conn: Connection, work: Callable[[Any], Any], init: Callable[[], None] | None,
                 on_stop: Callable[[], None] | None, parent: int, tmp: str) -> None:
    prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    if os.getppid() != parent:  # the parent died before the death signal was asked for
        os._exit(1)
    os.environ["TMPDIR"] = tempfile.tempdir = tmp  # the parent removes it after this worker
    if init is not None:
        init()
    try:
        _serve(conn, work)
    except KeyboardInterrupt:  # a stop signal turned into an exception: the job has unwound
        if on_stop is not None:
            on_stop()
        os._exit(130)


def _serve(conn: Connection, work: Callable[[Any], Any]) -> None:
    while True:
        try:
            job = conn.recv()
        except EOFError:
            return
        if job is None:
            return
        try:
            answer: tuple[str, Any] = ("ok", work(job))
        except Exception as exc:  # noqa: BLE001 - sent to the parent, which decides
            answer = ("error", exc)
        try:
            conn.send(answer)
        except Exception as exc:  # noqa: BLE001 - an unpicklable answer
            conn.send(("error", RuntimeError(f"cannot send the result back: {exc!r}")))


class _Worker:
    def __init__(self, ctx: Any, work: Callable[[Any], Any], init: Callable[[], None] | None,
                 on_stop: Callable[[], None] | None) -> None:
        self.conn, child = ctx.Pipe()
        self.tmp = tempfile.mkdtemp(prefix="pomsat-worker-")
        self.process = ctx.Process(target=_worker_main, args=(child, work, init, on_stop, os.getpid(), self.tmp),
                                   daemon=True)
        self.process.start()
        child.close()
        self.job: Any = None
        self.busy = False
        self.deadline: float | None = None  # time.monotonic() past which the job is killed
        self.limit_s: float | None = None

    def remove_tmp(self) -> None:
        """Remove the worker's temporary folder (call after the worker has exited)."""
        shutil.rmtree(self.tmp, ignore_errors=True)  # a temporary folder: nothing in it matters now


class Pool(Generic[J]):
    """``jobs`` forked workers running ``work(job)``; see the module docstring.

    ``init`` runs first in each worker. A stop signal that the worker turns into
    ``KeyboardInterrupt`` (e.g. in ``init``'s handlers) unwinds the job; ``on_stop`` then runs
    and the worker exits.

    >>> with Pool(2, abs) as pool:
    ...     sorted(result for _, result in pool.results([-1, -2, 3]))
    [1, 2, 3]
    """

    def __init__(self, jobs: int, work: Callable[[J], Any], init: Callable[[], None] | None = None,
                 on_stop: Callable[[], None] | None = None,
                 hard_wall: Callable[[J], float | None] | None = None) -> None:
        self.ctx = multiprocessing.get_context("fork")
        self.work = work
        self.init = init
        self.on_stop = on_stop
        #: a job's hard wall limit in seconds (None: none); a worker past it is SIGKILLed
        self.hard_wall = hard_wall
        self.workers = [_Worker(self.ctx, work, init, on_stop) for _ in range(max(1, jobs))]
        self.pids: set[int] = {w.process.pid for w in self.workers}

    def __enter__(self) -> "Pool[J]":
        return self

    def __exit__(self, *exc: object) -> None:
        self.terminate()

    def results(self, jobs: Iterable[J]) -> Iterator[tuple[J, Any]]:
        """``(job, result)`` as they finish; ``result`` is :class:`WorkerDied` or
        :class:`JobFailed` when the job did not return."""
        pending = iter(jobs)
        exhausted = False
        while True:
            for worker in self.workers:
                if not worker.busy and not exhausted:
                    job = next(pending, None)
                    if job is None:
                        exhausted = True
                        break
                    worker.job, worker.busy = job, True
                    worker.limit_s = self.hard_wall(job) if self.hard_wall else None
                    worker.deadline = None if worker.limit_s is None else time.monotonic() + worker.limit_s
                    worker.conn.send(job)
            busy = [w for w in self.workers if w.busy]
            if not busy:
                return
            deadlines = [w.deadline for w in busy if w.deadline is not None]
            timeout = max(0.0, min(deadlines) - time.monotonic()) if deadlines else None
            ready = set(wait([w.conn for w in busy] + [w.process.sentinel for w in busy], timeout))
            for worker in busy:
                if (worker.deadline is not None and time.monotonic() >= worker.deadline
                        and worker.conn not in ready and not worker.conn.poll()):
                    worker.process.kill()  # hung or run away: its run's supervisor dies with it
                    worker.process.join()
                    died = WorkerDied(worker.process.exitcode, overran_s=worker.limit_s)
                    job = worker.job
                    self._replace(worker)
                    yield job, died
                    continue
                if worker.conn in ready or (worker.process.sentinel in ready and worker.conn.poll()):
                    try:
                        kind, value = worker.conn.recv()
                    except (EOFError, OSError):
                        kind, value = "died", None
                    if kind != "died":
                        worker.busy = False
                        yield worker.job, (value if kind == "ok" else JobFailed(value))
                        continue
                if worker.process.sentinel in ready:
                    worker.process.join()
                    died = WorkerDied(worker.process.exitcode)
                    job = worker.job
                    self._replace(worker)
                    yield job, died

    def _replace(self, worker: _Worker) -> None:
        worker.conn.close()
        worker.remove_tmp()
        fresh = _Worker(self.ctx, self.work, self.init, self.on_stop)
        self.workers[self.workers.index(worker)] = fresh
        self.pids.add(fresh.process.pid)

    def terminate(self, timeout: float = 20.0) -> None:
        """SIGTERM every live worker and wait for them (SIGKILL after ``timeout`` seconds)."""
        for worker in self.workers:
            if worker.process.is_alive():
                worker.process.terminate()
        for worker in self.workers:
            worker.process.join(timeout)
            if worker.process.is_alive():
                worker.process.kill()
                worker.process.join()
            worker.conn.close()
            worker.remove_tmp()

    def close(self, timeout: float = 30.0) -> None:
        """Tell idle workers to exit and wait for them (a worker that has not exited after
        ``timeout`` seconds is terminated)."""
        for worker in self.workers:
            try:
                worker.conn.send(None)
            except (BrokenPipeError, OSError):
                pass
        end = time.monotonic() + timeout
        for worker in self.workers:
            worker.process.join(max(0.0, end - time.monotonic()))
        self.terminate()
