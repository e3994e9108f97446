"""``pomsat bench``: run a suite's tasks in a local process pool, resumably.

Each pool worker runs one task at a time (:func:`pomsat.runners.experiments.tasks.run_task`, the same code path as a
SLURM array element) and writes its record itself, atomically, as soon as the task ends, so a
record exists exactly for each finished task. A task is one solver process at a time, so ``jobs``
workers never use more than ``jobs`` cores; ``jobs`` is capped at the cores this process may use
and at what the memory limit allows.

Claims. A worker runs a task only under its claim (:func:`pomsat.runners.experiments.records.claim`), and only if it
still has no record then, so two benches on one results folder share the work: each task runs
once, the second bench runs what the first has not claimed and counts the rest as done elsewhere.

A dead worker. The pool (:mod:`pomsat.runners.process.pool`) notices a worker that dies (SIGKILL, the OOM
killer): its task gets an ERROR record saying so, its run is killed by the run's supervisor
(which dies with its worker), a new worker takes its place and the other tasks go on.

A file at a task's record path that is not that task's record is a warning naming the file, and
the task runs again (its record replaces the file). A symbolic link there is an error.

Interruption. Workers ignore SIGINT (a terminal's Ctrl-C reaches the whole foreground group): the
parent alone decides. On Ctrl-C, SIGTERM or SIGHUP the parent terminates the pool (SIGTERM to
each worker); a worker then unwinds its task (the executor stops the run's supervisor, which
kills the whole run; temporary folders are removed) and exits. Workers also die with the parent, however it died (``PR_SET_PDEATHSIG``). Records already
written stay; a worker killed while writing leaves only a hidden temporary file, which is
removed. The next run skips every task that has a record.
"""

from __future__ import annotations

import faulthandler
import os
import signal
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

import psutil

from pomsat.compiler.result import WRONG
from pomsat.runners.process.executor import STOP_SIGNALS, Terminated, usable_cores
from pomsat.runners.process.pool import JobFailed, Pool, WorkerDied
from pomsat.runners.experiments.progress import progress_bar
from pomsat.runners.experiments.records import (JSONL_NAME, RECORDS_DIR, RecordExists, claim, has_record, read_record,
                                    record_path, regenerate_jsonl, remove_tmp_of, task_done, warn_stderr,
                                    write_record)
from pomsat.runners.experiments.suite import Suite, Task, expand, task_cores
from pomsat.runners.experiments.tasks import error_record, run_task

#: seconds between two regenerations of ``records.jsonl`` while the bench runs
JSONL_EVERY_S = 1.0


@dataclass
class BenchSummary:
    suite: str
    results: Path
    total: int = 0
    skipped: int = 0
    ran: int = 0
    jobs: int = 1
    statuses: Counter[str] = field(default_factory=Counter)
    verdicts: Counter[str] = field(default_factory=Counter)
    wrong: list[str] = field(default_factory=list)
    elsewhere: int = 0  # tasks another bench on the same folder claimed or finished meanwhile
    interrupted: bool = False
    wall_s: float = 0.0
    notes: list[str] = field(default_factory=list)


def choose_jobs(requested: int | None, mem_mb: int | None, notes: list[str], per_task: int = 1) -> int:
    """Workers to start: the request (default: every usable core), never more than the cores or
    than the machine's memory divided by the per-run memory limit. ``per_task``: the solver runs
    one task may have at once (a configuration's ``jobs``), so that workers × runs stay within
    the cores and the memory."""
    cores = max(1, usable_cores() // per_task)
    jobs = requested or cores
    if jobs > cores:
        runs = f" of {per_task} solver runs each" if per_task > 1 else ""
        notes.append(f"--jobs {jobs} lowered to {cores}: more tasks{runs} would oversubscribe the cores")
        jobs = cores
    if mem_mb:
        fit = max(1, int(psutil.virtual_memory().total // (mem_mb * per_task * 1024 * 1024)))
        if jobs > fit:
            notes.append(f"jobs lowered to {fit}: {jobs * per_task} runs of {mem_mb} MB do not fit in memory")
            jobs = fit
    return max(1, jobs)


def pending_tasks(tasks: Sequence[Task], results: Path, force: bool,
                  warn: Callable[[str], None] | None = None) -> tuple[list[Task], int]:
    """The tasks to run (those without a record, or all with ``force``) and how many are skipped.

    A file at a record path that is not the task's record is reported to ``warn``; the task runs.
    """
    if force:
        return list(tasks), 0
    todo = [t for t in tasks if not task_done(results, t, warn)]
    return todo, len(tasks) - len(todo)


# -- the worker side ------------------------------------------------------------------------------
def _init_worker() -> None:
    # A no-op handler rather than SIG_IGN: an ignored SIGINT would be inherited by the solvers
    # (and minisat needs SIGINT as its soft limit signal); a handled one is reset by exec.
    signal.signal(signal.SIGINT, lambda signum, frame: None)
    for sig in STOP_SIGNALS:
        signal.signal(sig, _stop_worker)


#: seconds a stopped worker has for its clean-up before SIGALRM's default action ends it
STOP_GRACE_S = 10

#: a task's hard wall limit: this many times its time limit, plus HARD_WALL_EXTRA_S
HARD_WALL_FACTOR = 2.0
HARD_WALL_EXTRA_S = 60.0


def hard_wall_s(job: tuple[Task, str, bool]) -> float | None:
    """The wall time after which the pool kills the worker of a task (None: no time limit).

    The time limit is the solver calls' budget; loading, compiling and verifying come on top, so
    the hard limit is generous. It exists so that a worker stuck for any reason (a deadlock, a
    runaway in-process step) becomes an ERROR record instead of a bench that never ends.

    >>> from pomsat.runners.experiments.suite import RunLimits
    >>> class T: limits = RunLimits(time_s=10)
    >>> hard_wall_s((T(), "results", False))
    80.0
    """
    time_s = job[0].limits.time_s
    return None if time_s is None else HARD_WALL_FACTOR * float(time_s) + HARD_WALL_EXTRA_S


def _stop_worker(signum: int, frame: object) -> None:
    """SIGTERM in a worker (the pool is terminated, or the parent died): unwind the task.

    :class:`~pomsat.runners.process.executor.Terminated` propagates through the task, so the executor stops its
    run's supervisor (which kills the whole run) and the task's temporary folders are removed;
    the pool then ends the worker, after :func:`kill_descendants` as a safety net. Further stop
    signals are ignored, and an alarm ends the worker if the clean-up hangs.
    """
    for sig in STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    signal.alarm(STOP_GRACE_S)
    raise Terminated(f"bench worker received signal {signum}")


def kill_descendants(timeout: float = 5.0) -> None:
    """Stop this process's descendants: SIGTERM to its children (run supervisors kill their runs
    then), then SIGKILL to every descendant and process group still there (never our own group)."""
    me = psutil.Process()
    try:
        children = me.children()
    except psutil.Error:
        children = []
    for proc in children:
        try:
            proc.terminate()
        except psutil.Error:
            pass
    psutil.wait_procs(children, timeout=timeout)
    own_group = os.getpgid(0)
    try:
        descendants = me.children(recursive=True)
    except psutil.Error:
        descendants = []
    groups = set()
    for proc in descendants:
        try:
            groups.add(os.getpgid(proc.pid))
        except ProcessLookupError:
            continue
    for group in groups - {own_group}:  # never our own group: it holds the bench parent
        try:
            os.killpg(group, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
    for proc in descendants:
        try:
            proc.kill()
        except psutil.Error:
            pass


def _work(job: tuple[Task, str, bool]) -> tuple[dict[str, Any] | None, bool, int]:
    """Run one task in a worker and write its record; returns (record, written, worker pid).

    The record is None when another bench holds the task's claim or finished it meanwhile.
    """
    task, results, force = job
    path = record_path(results, task)
    with claim(path) as mine:
        if not mine or (not force and task_done(results, task, warn=lambda message: None)):
            return None, False, os.getpid()
        replace = force or os.path.lexists(path)  # not a record of this task: it is replaced
        limit = hard_wall_s(job)
        if limit is not None:  # the pool kills the worker 5 s later; its stack goes to stderr first
            faulthandler.dump_traceback_later(limit, exit=False)
        try:
            record = run_task(task)
        finally:
            faulthandler.cancel_dump_traceback_later()
        try:
            write_record(path, record, force=replace)
        except RecordExists:  # another run wrote it meanwhile: that record stands
            return read_record(path), False, os.getpid()
    return record, True, os.getpid()


# -- the parent side ------------------------------------------------------------------------------
def bench(suite: Suite, results_root: str | os.PathLike[str] = "results", jobs: int | None = None,
          force: bool = False, filter_text: str | None = None, progress: bool = True,
          on_record: Callable[[dict[str, Any]], None] | None = None,
          warn: Callable[[str], None] | None = None) -> BenchSummary:
    """Run the suite's tasks that have no record yet; see the module docstring.

    Raises nothing on Ctrl-C: the summary says ``interrupted`` (the command exits 130). Raises
    :class:`~pomsat.compiler.errors.StorageError` if a record cannot be written (after stopping the pool).
    """
    results = Path(results_root)
    suite_dir = results / suite.name
    tasks = expand(suite)
    if filter_text:
        tasks = [t for t in tasks if filter_text in t.id]
    summary = BenchSummary(suite=suite.name, results=suite_dir, total=len(tasks))
    warned: list[str] = []  # what pending_tasks said (about the files at the tasks' record paths)

    def noting(message: str) -> None:
        warned.append(message)
        (warn or warn_stderr)(message)

    todo, summary.skipped = pending_tasks(tasks, results, force, noting)
    per_task = max((task_cores(t.config) for t in todo), default=1)
    summary.jobs = choose_jobs(jobs, suite.limits.mem_mb, summary.notes, per_task) if todo else 0
    start = time.monotonic()
    suite_dir.mkdir(parents=True, exist_ok=True)
    def quiet(message: str) -> None:  # the warnings were given once, by pending_tasks
        pass

    def once(message: str) -> None:  # a file no task's record path names: said here, once
        if not any(message.split(": ", 1)[0] == said.split(": ", 1)[0] for said in warned):
            noting(message)

    if todo:
        regenerate_jsonl(suite_dir, once)
        _run_pool(todo, results, force, summary, progress, on_record)
    regenerate_jsonl(suite_dir, quiet)
    summary.wall_s = time.monotonic() - start
    return summary


def _pool_hard_wall(job: tuple[Task, str, bool]) -> float | None:
    limit = hard_wall_s(job)
    return None if limit is None else limit + 5.0


def _raise_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def _died_record(task: Task, results: Path, died: WorkerDied) -> dict[str, Any] | None:
    """The ERROR record of a task whose worker died; None if a record exists meanwhile."""
    record = error_record(task, f"the bench worker running the task was {died.describe()} "
                                "(out of memory?); its run was killed")
    path = record_path(results, task)
    try:
        write_record(path, record, force=os.path.lexists(path) and not has_record(path, task.id, lambda m: None))
    except RecordExists:
        return None
    return record


def _run_pool(todo: list[Task], results: Path, force: bool, summary: BenchSummary, progress: bool,
              on_record: Callable[[dict[str, Any]], None] | None) -> None:
    suite_dir = results / summary.suite
    # fork: workers start at once and inherit the imported modules. It happens here, before any
    # thread exists in this process (the progress bar's monitor thread is started below).
    pool: Pool[tuple[Task, str, bool]] = Pool(summary.jobs, _work, init=_init_worker, on_stop=kill_descendants,
                                                 hard_wall=_pool_hard_wall)
    old_handlers = {sig: signal.signal(sig, _raise_interrupt) for sig in STOP_SIGNALS}
    bar = progress_bar(len(todo), summary.suite, progress)
    finished = False
    last_jsonl = time.monotonic()
    try:
        jobs = ((t, str(results), force) for t in todo)
        for (task, _, _), answer in pool.results(jobs):
            if isinstance(answer, JobFailed):
                raise answer.error
            if isinstance(answer, WorkerDied):
                record, written = _died_record(task, results, answer), True
                if record is None:
                    summary.elsewhere += 1
                    continue
            else:
                record, written, pid = answer
            if record is None:
                summary.elsewhere += 1
                bar.update(1)
                continue
            summary.ran += 1
            summary.statuses[str(record.get("status"))] += 1
            summary.verdicts[str(record.get("verdict"))] += 1
            if record.get("verdict") == WRONG:
                summary.wrong.append(str(record["task"]))
            if written and time.monotonic() - last_jsonl >= JSONL_EVERY_S:
                regenerate_jsonl(suite_dir, lambda message: None)
                last_jsonl = time.monotonic()
            if on_record:
                on_record(record)
            bar.set_postfix_str(_counts(summary), refresh=False)
            bar.update(1)
        pool.close()
        finished = True
    except KeyboardInterrupt:
        summary.interrupted = True
    finally:
        if not finished:
            # a second Ctrl-C must not cut the clean-up short
            old_int = signal.signal(signal.SIGINT, signal.SIG_IGN)
            try:
                pool.terminate()  # SIGTERM: each worker stops its runs' supervisors
            finally:
                signal.signal(signal.SIGINT, old_int)
        for sig, handler in old_handlers.items():
            signal.signal(sig, handler)
        bar.close()
        remove_tmp_of(suite_dir, pool.pids)


def _counts(summary: BenchSummary) -> str:
    parts = [f"{k} {v}" for k, v in sorted(summary.statuses.items())]
    if summary.verdicts.get(WRONG):
        parts.append(f"WRONG {summary.verdicts['wrong']}")
    return ", ".join(parts)


def summary_lines(summary: BenchSummary) -> Iterator[str]:
    yield (f"{summary.suite}: {summary.total} tasks, {summary.skipped} skipped (record exists), "
           f"{summary.ran} run with {summary.jobs} jobs in {summary.wall_s:.1f} s"
           + (" (interrupted)" if summary.interrupted else ""))
    if summary.statuses:
        yield "status: " + ", ".join(f"{k} {v}" for k, v in sorted(summary.statuses.items()))
        yield "verdict: " + ", ".join(f"{k} {v}" for k, v in sorted(summary.verdicts.items()))
    if summary.elsewhere:
        yield (f"{summary.elsewhere} tasks were claimed or finished by another bench on the same "
               "results folder")
    for task in summary.wrong:
        yield f"WRONG answer: {task}"
    for note in summary.notes:
        yield f"note: {note}"
    yield f"records: {summary.results / RECORDS_DIR}/ (merged view {summary.results / JSONL_NAME})"
