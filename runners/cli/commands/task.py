"""``pomsat task RUN_DIR INDEX``: what one SLURM array element runs.

It runs manifest line INDEX (or, in a packed array element, each line of a list such as
``3,7-9`` in turn, every one under its own limits) through :func:`pomsat.runners.experiments.tasks.run_task`, the
code path of a local ``pomsat bench`` task, and writes each record atomically to
``RUN_DIR/records/<task id>.json``.
The exit status speaks only about pomsat itself: 0 whatever the solver answered (a solver's exit
10/20, a timeout or an ERROR record must not mark the element FAILED in SLURM), 0 when the record
exists already (a resubmitted or duplicated element writes nothing), 2 for a bad run folder or
index.
"""

from __future__ import annotations

import argparse
import os
import sys

from pomsat.compiler.errors import UsageError
from pomsat.runners.experiments.records import claim, has_record
from pomsat.runners.experiments.rundir import RunDir
from pomsat.runners.experiments.slurm.render import parse_index_list
from pomsat.runners.experiments.suite import Task
from pomsat.runners.experiments.tasks import RecordExists, run_task, write_record
from pomsat.runners.cli.commands import COMMANDS


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "task", help=COMMANDS["task"],
        description="Run manifest line INDEX of RUN_DIR (or the lines of a list such as 3,7-9, "
                    "one after another) and write each record to RUN_DIR/records/.")
    p.add_argument("run_dir", metavar="RUN_DIR", help="a run folder made by `pomsat array`")
    p.add_argument("index", metavar="INDEX",
                   help="manifest line, from 0 (SLURM_ARRAY_TASK_ID + offset), or a list of "
                        "them (3,7-9) for a packed array element")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    run_dir = RunDir.at(args.run_dir)
    tasks = run_dir.read_manifest()
    indices = parse_index_list(args.index.strip())
    for index in indices:
        if not 0 <= index < len(tasks):
            raise UsageError(f"{run_dir.path}: no task {index} (the manifest has {len(tasks)}, "
                             f"0-{len(tasks) - 1})")
    for index in indices:
        _run_one(run_dir, index, tasks[index])
    return 0


def _run_one(run_dir: RunDir, index: int, task: Task) -> None:
    path = run_dir.record(task)
    # the same per-task claim as bench: two elements given the same task run its solver once
    with claim(path) as mine:
        if not mine:
            print(f"pomsat task {index} ({task.id}): another process holds the task's claim (it is "
                  "running it), nothing to do", flush=True)
            return
        if has_record(path, task.id):
            print(f"pomsat task {index} ({task.id}): record exists already, nothing to do", flush=True)
            return
        replace = os.path.lexists(path)  # a file there that is not this task's record (warned about)
        record = run_task(task)
        try:
            write_record(path, record, force=replace)
        except RecordExists:
            print(f"pomsat task {index} ({task.id}): another element wrote the record first; "
                  "keeping that one", flush=True)
            return
    print(f"pomsat task {index} ({task.id}): {record.get('status')} {record.get('answer')} "
          f"verdict={record.get('verdict')} in {record.get('times', {}).get('total_s', 0):.2f} s")
    if record.get("reason"):
        print(f"  reason: {record['reason']}")
    sys.stdout.flush()
