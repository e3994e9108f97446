"""``pomsat bench``: run a suite's tasks in a local process pool, resumably.

Each pool worker runs one task at a time (:func:`runners.tasks.run_task`, the same code path as a
SLURM array element) and writes its record itself, atomically, as soon as the task ends, so a
record exists exactly for each finished task. A task is one solver process at a time, so ``jobs``
workers never use more than ``jobs`` cores; ``jobs`` is capped at the cores this process may use
and at what the memory limit allows.

Interruption. Workers ignore SIGINT (a terminal's Ctrl-C reaches the whole foreground group): the
parent alone decides. On Ctrl-C or SIGTERM the parent terminates the pool (SIGTERM to each
worker); a worker then SIGKILLs the process groups of all its descendants (its solver or explicit
child, which lead their own sessions, and whatever they started) and exits at once. Records
already written stay; a worker killed while writing leaves only a hidden temporary file, which is
removed. The next run skips every task that has a record.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

import psutil

from pomsat.compiler.result import WRONG
from pomsat.runners.progress import progress_bar
from pomsat.runners.records import (JSONL_NAME, RECORDS_DIR, RecordExists, append_jsonl, existing_record, read_record,
                             record_path, regenerate_jsonl, remove_tmp_of, write_record)
from pomsat.runners.suite import Suite, Task, expand
from pomsat.runners.tasks import run_task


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
    interrupted: bool = False
    wall_s: float = 0.0
    notes: list[str] = field(default_factory=list)


def usable_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def choose_jobs(requested: int | None, mem_mb: int | None, notes: list[str]) -> int:
    """Workers to start: the request (default: every usable core), never more than the cores or
    than the machine's memory divided by the per-run memory limit."""
    cores = usable_cores()
    jobs = requested or cores
    if jobs > cores:
        notes.append(f"--jobs {jobs} lowered to {cores}: more would oversubscribe the cores")
        jobs = cores
    if mem_mb:
        fit = max(1, int(psutil.virtual_memory().total // (mem_mb * 1024 * 1024)))
        if jobs > fit:
            notes.append(f"jobs lowered to {fit}: {jobs} runs of {mem_mb} MB do not fit in memory")
            jobs = fit
    return max(1, jobs)


def pending_tasks(tasks: Sequence[Task], results: Path, force: bool) -> tuple[list[Task], int]:
    """The tasks to run (those without a record, or all with ``force``) and how many are skipped."""
    if force:
        return list(tasks), 0
    todo = [t for t in tasks if existing_record(results, t) is None]
    return todo, len(tasks) - len(todo)


# -- the worker side ------------------------------------------------------------------------------
def _init_worker() -> None:
    # A no-op handler rather than SIG_IGN: an ignored SIGINT would be inherited by the solvers
    # (and minisat needs SIGINT as its soft limit signal); a handled one is reset by exec.
    signal.signal(signal.SIGINT, lambda signum, frame: None)
    signal.signal(signal.SIGTERM, _die_with_descendants)


def _die_with_descendants(signum: int, frame: object) -> None:
    """SIGTERM in a worker (the pool is terminated): SIGKILL every process it started, then exit.

    This does not rely on the executor's own clean-up, which cannot see a child whose
    ``subprocess.Popen`` call the signal interrupted (the child exists, Popen has not returned).
    A solver leads its own session, but it stays this worker's child, so the worker's descendants
    are exactly the trees to kill: their process groups first (a group kill also catches a process
    being forked), then each descendant (those that left their group).
    """
    kill_descendants()
    os._exit(128 + signum)


def kill_descendants() -> None:
    """SIGKILL this process's descendants and their process groups (never its own group)."""
    me = psutil.Process()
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


def _work(job: tuple[Task, str, bool]) -> tuple[dict[str, Any], bool, int]:
    """Run one task in a worker and write its record; returns (record, written, worker pid)."""
    task, results, force = job
    record = run_task(task)
    path = record_path(results, task)
    try:
        write_record(path, record, force=force)
    except RecordExists:  # another run wrote it meanwhile: that record stands
        return read_record(path), False, os.getpid()
    return record, True, os.getpid()


# -- the parent side ------------------------------------------------------------------------------
def bench(suite: Suite, results_root: str | os.PathLike[str] = "results", jobs: int | None = None,
          force: bool = False, filter_text: str | None = None, progress: bool = True,
          on_record: Callable[[dict[str, Any]], None] | None = None) -> BenchSummary:
    """Run the suite's tasks that have no record yet; see the module docstring.

    Raises nothing on Ctrl-C: the summary says ``interrupted`` (the command exits 130).
    """
    results = Path(results_root)
    suite_dir = results / suite.name
    tasks = expand(suite)
    if filter_text:
        tasks = [t for t in tasks if filter_text in t.id]
    summary = BenchSummary(suite=suite.name, results=suite_dir, total=len(tasks))
    todo, summary.skipped = pending_tasks(tasks, results, force)
    summary.jobs = choose_jobs(jobs, suite.limits.mem_mb, summary.notes) if todo else 0
    start = time.monotonic()
    suite_dir.mkdir(parents=True, exist_ok=True)
    if todo:
        regenerate_jsonl(suite_dir)  # start the append-only view from what is on disk
        _run_pool(todo, results, force, summary, progress, on_record)
    regenerate_jsonl(suite_dir)
    summary.wall_s = time.monotonic() - start
    return summary


def _raise_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def _run_pool(todo: list[Task], results: Path, force: bool, summary: BenchSummary, progress: bool,
              on_record: Callable[[dict[str, Any]], None] | None) -> None:
    suite_dir = results / summary.suite
    # fork: workers start at once and inherit the imported modules. It happens here, before any
    # thread exists in this process (the pool starts its own threads after its workers, and the
    # progress bar's monitor thread is started below).
    pool = multiprocessing.get_context("fork").Pool(summary.jobs, initializer=_init_worker)
    worker_pids = {p.pid for p in multiprocessing.active_children()}
    old_term = signal.signal(signal.SIGTERM, _raise_interrupt)
    bar = progress_bar(len(todo), summary.suite, progress)
    finished = False
    try:
        jobs = ((t, str(results), force) for t in todo)
        for record, written, pid in pool.imap_unordered(_work, jobs, chunksize=1):
            worker_pids.add(pid)
            summary.ran += 1
            summary.statuses[str(record.get("status"))] += 1
            summary.verdicts[str(record.get("verdict"))] += 1
            if record.get("verdict") == WRONG:
                summary.wrong.append(str(record["task"]))
            if written:
                append_jsonl(suite_dir, [record])
            if on_record:
                on_record(record)
            bar.set_postfix_str(_counts(summary), refresh=False)
            bar.update(1)
        pool.close()
        pool.join()
        finished = True
    except KeyboardInterrupt:
        summary.interrupted = True
    finally:
        if not finished:
            # a second Ctrl-C must not cut the clean-up short
            old_int = signal.signal(signal.SIGINT, signal.SIG_IGN)
            try:
                worker_pids |= {p.pid for p in multiprocessing.active_children()}
                pool.terminate()  # SIGTERM: the executor in each worker kills its solver's tree
                pool.join()
            finally:
                signal.signal(signal.SIGINT, old_int)
        signal.signal(signal.SIGTERM, old_term)
        bar.close()
        remove_tmp_of(suite_dir, worker_pids)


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
    for task in summary.wrong:
        yield f"WRONG answer: {task}"
    for note in summary.notes:
        yield f"note: {note}"
    yield f"records: {summary.results / RECORDS_DIR}/ (merged view {summary.results / JSONL_NAME})"
