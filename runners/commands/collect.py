"""``pomsat collect RUN_DIR``: where a SLURM run stands, and its records merged into results/.

Each manifest task is done, running, pending, failed or missing (:mod:`runners.runstate`, with
squeue's view where squeue answers). The records of the done tasks are copied into
``RESULTS/<suite>/<task id>.json``, the layout of ``pomsat bench``, so ``pomsat report`` reads
both alike. A record already there is left alone: identical ones count as merged before, different
ones are reported as conflicts (run ``pomsat bench --force`` or delete them to choose).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

from pomsat.runners import runstate, slurm_io
from pomsat.runners.records import (RecordExists, read_record, record_path, regenerate_jsonl,
                             write_record)
from pomsat.runners.rundir import RunDir
from pomsat.runners.suite import Task

#: at most this many unfinished tasks are listed one per line in the text summary
LISTED = 20


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "collect", help="report a SLURM run's progress and merge its records into results/",
        description="For each task of RUN_DIR: done, running, pending, failed or missing; copy the "
                    "records of the done ones to RESULTS/<suite>/ (the layout of pomsat bench).")
    p.add_argument("run_dir", metavar="RUN_DIR", help="a run folder made by `pomsat array`")
    p.add_argument("--results", default="results", metavar="DIR",
                   help="results root; records go to DIR/<suite>/ (default: ./results)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.set_defaults(func=run)


@dataclass
class Merge:
    folder: Path
    added: list[str] = field(default_factory=list)
    present: list[str] = field(default_factory=list)
    conflicts: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {"folder": str(self.folder), "added": len(self.added),
                "already_present": len(self.present), "conflicts": self.conflicts}


def _same(a: dict[str, Any], b: dict[str, Any]) -> bool:
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def merge(run_dir: RunDir, states: Sequence[runstate.TaskState], results: Path) -> Merge:
    """Copy the done tasks' records to ``results/<suite>/``, never replacing a different one."""
    suites = {entry.task.suite for entry in states}
    folder = results / (suites.pop() if len(suites) == 1 else "")
    outcome = Merge(folder=folder)
    for entry in states:
        if entry.state != "done":
            continue
        record = read_record(run_dir.record(entry.task))
        target = record_path(results, entry.task)
        try:
            write_record(target, record)
            outcome.added.append(entry.task.id)
        except RecordExists:
            bucket = outcome.present if _same(read_record(target), record) else outcome.conflicts
            bucket.append(entry.task.id)
    if outcome.added:
        for suite in {entry.task.suite for entry in states}:
            regenerate_jsonl(results / suite)
    return outcome


def run(args: argparse.Namespace) -> int:
    run_dir = RunDir.at(args.run_dir)
    tasks: list[Task] = run_dir.read_manifest()
    queue = slurm_io.queue_states()
    states = runstate.classify(run_dir, tasks, queue)
    merged = merge(run_dir, states, Path(args.results))
    tally = runstate.counts(states)
    if args.json:
        print(json.dumps({
            "run_dir": str(run_dir.path), "suite": tasks[0].suite if tasks else None,
            "total": len(tasks), "counts": tally, "squeue": queue is not None,
            "merged": merged.as_dict(), "tasks": [entry.as_dict() for entry in states],
        }, indent=1))
        return 0
    _print_summary(run_dir, states, tally, merged, queue is not None)
    return 0


def _print_summary(run_dir: RunDir, states: Sequence[runstate.TaskState], tally: dict[str, int],
                   merged: Merge, squeue: bool) -> None:
    parts = ", ".join(f"{tally[state]} {state}" for state in runstate.STATES)
    print(f"{run_dir.path}: {len(states)} tasks: {parts}")
    if not squeue:
        print("  (squeue unavailable: queued and running tasks are counted as missing)")
    unfinished = [entry for entry in states if entry.state != "done"]
    for entry in unfinished[:LISTED]:
        where = f" [{entry.element}]" if entry.element else ""
        print(f"  {entry.state:8} {entry.index:5} {entry.task.id}{where} {entry.reason}".rstrip())
    if len(unfinished) > LISTED:
        print(f"  ... and {len(unfinished) - LISTED} more (--json lists all)")
    print(f"merged into {merged.folder}: {len(merged.added)} new, "
          f"{len(merged.present)} already there, {len(merged.conflicts)} conflicts")
    for task_id in merged.conflicts[:LISTED]:
        print(f"  conflict: {task_id}: a different record exists already, left as it was",
              file=sys.stderr)
    if tally["failed"] or tally["missing"]:
        print(f"resubmit the failed and missing ones with: pomsat array {run_dir.path} --resubmit")
