"""``pomsat collect RUN_DIR``: where a SLURM run stands, and its records merged into results/.

Each manifest task is done, running, pending, failed or missing (:mod:`pomsat.runners.experiments.runstate`, with
squeue's view where squeue answers). The records of the done tasks are copied into
``RESULTS/<suite>/records/<task id>.json``, the layout of ``pomsat bench``, so ``pomsat report`` reads
both alike. A record already there is left alone: identical ones count as merged before, different
ones are reported as conflicts (run ``pomsat bench --force`` or delete them to choose).

The text summary stays a few lines long whatever the run's size: per state a count and the
manifest index ranges (``3,7-9``), and the commonest reasons with one example each; ``--json``
lists every task.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

from pomsat.runners.experiments import runstate
from pomsat.runners.experiments.slurm import io as slurm_io
from pomsat.runners.experiments.records import (RecordExists, existing_record, read_record, record_path, regenerate_jsonl,
                             write_record)
from pomsat.runners.experiments.rundir import RunDir
from pomsat.runners.experiments.slurm.render import compress_indices
from pomsat.runners.experiments.suite import Task
from pomsat.runners.cli.outputs import output_folder
from pomsat.runners.cli.commands import COMMANDS

#: at most this many conflicts are listed one per line in the text summary
LISTED = 20
#: index ranges shown per state, and distinct reasons shown per state, in the text summary
RANGES = 12
REASONS = 3
REASON_WIDTH = 100


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "collect", help=COMMANDS["collect"],
        description="For each task of RUN_DIR: done, running, pending, failed or missing; copy the "
                    "records of the done ones to RESULTS/<suite>/records/ (the layout of pomsat bench).")
    p.add_argument("run_dir", metavar="RUN_DIR", help="a run folder made by `pomsat array`")
    p.add_argument("--results", default="results", metavar="DIR",
                   help="results root; records go to DIR/<suite>/records/ (default: ./results)")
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
    """Copy the done tasks' records to ``results/<suite>/records/``, never replacing a different one."""
    suites = {entry.task.suite for entry in states}
    folder = results / (suites.pop() if len(suites) == 1 else "")
    outcome = Merge(folder=folder)
    for entry in states:
        if entry.state != "done":
            continue
        record = read_record(run_dir.record(entry.task))
        there = existing_record(results, entry.task)  # either layout: never a second record
        if there is None:
            target = record_path(results, entry.task)
            try:
                write_record(target, record)
                outcome.added.append(entry.task.id)
                continue
            except RecordExists:  # written meanwhile
                there = target
        bucket = outcome.present if _same(read_record(there), record) else outcome.conflicts
        bucket.append(entry.task.id)
    if outcome.added:
        for suite in {entry.task.suite for entry in states}:
            regenerate_jsonl(results / suite)
    return outcome


def run(args: argparse.Namespace) -> int:
    run_dir = RunDir.at(args.run_dir)
    tasks: list[Task] = run_dir.read_manifest()
    output_folder("--results", args.results)  # a file or a read-only folder: one line, before any merge
    queue = slurm_io.queue_states()
    states = runstate.classify(run_dir, tasks, queue)
    merged = merge(run_dir, states, Path(args.results))
    tally = runstate.counts(states)
    if args.json:
        print(json.dumps({
            "run_dir": str(run_dir.path), "suite": tasks[0].suite if tasks else None,
            "total": len(tasks), "counts": tally, "squeue": queue is not None,
            "merged": merged.as_dict(),
            "ranges": {state: compress_indices(indices) for state, indices in
                       _indices_by_state(states).items()},
            "tasks": [entry.as_dict() for entry in states],
        }, indent=1))
        return 0
    _print_summary(run_dir, states, tally, merged, queue is not None)
    return 0


def _indices_by_state(states: Sequence[runstate.TaskState]) -> dict[str, list[int]]:
    out: dict[str, list[int]] = {}
    for entry in states:
        out.setdefault(entry.state, []).append(entry.index)
    return out


def short_ranges(indices: Sequence[int], pieces: int = RANGES) -> str:
    """Indices as ``3,7-9,12``, cut after ``pieces`` ranges (the rest counted, not listed).

    >>> short_ranges([1, 2, 3, 7, 9, 10, 20], pieces=2)
    '1-3,7 (+2 more ranges)'
    """
    runs = compress_indices(indices).split(",")
    text = ",".join(runs[:pieces])
    return text + (f" (+{len(runs) - pieces} more ranges)" if len(runs) > pieces else "")


def unfinished_lines(states: Sequence[runstate.TaskState]) -> list[str]:
    """One line per unfinished state (count and manifest index ranges), a few reasons each.

    Bounded whatever the size of the run: a 10,000-task suite gets the same few lines.
    """
    lines: list[str] = []
    for state in runstate.STATES[1:]:
        entries = [entry for entry in states if entry.state == state]
        if not entries:
            continue
        lines.append(f"  {state:8} {len(entries):6}: {short_ranges([e.index for e in entries])}")
        reasons: dict[str, list[runstate.TaskState]] = {}
        for entry in entries:
            reasons.setdefault(_reason_kind(entry.reason), []).append(entry)
        for kind, group in sorted(reasons.items(), key=lambda item: -len(item[1]))[:REASONS]:
            example = group[0]
            where = f" [{example.element}]" if example.element else ""
            lines.append(f"    {len(group):6} {kind[:REASON_WIDTH]}  (e.g. {example.index} "
                         f"{example.task.id}{where})")
        if len(reasons) > REASONS:
            lines.append(f"    ... {len(reasons) - REASONS} other reasons (--json lists all)")
    return lines


def _reason_kind(reason: str) -> str:
    """A reason with job ids, times and other numbers blanked, so alike failures group."""
    return re.sub(r"\d+", "#", reason).strip() or "no reason given"


def _print_summary(run_dir: RunDir, states: Sequence[runstate.TaskState], tally: dict[str, int],
                   merged: Merge, squeue: bool) -> None:
    parts = ", ".join(f"{tally[state]} {state}" for state in runstate.STATES)
    print(f"{run_dir.path}: {len(states)} tasks: {parts}")
    if not squeue:
        print("  (squeue unavailable: queued and running tasks are counted as missing)")
    for line in unfinished_lines(states):
        print(line)
    print(f"merged into {merged.folder}: {len(merged.added)} new, "
          f"{len(merged.present)} already there, {len(merged.conflicts)} conflicts")
    for task_id in merged.conflicts[:LISTED]:
        print(f"  conflict: {task_id}: a different record exists already, left as it was",
              file=sys.stderr)
    if len(merged.conflicts) > LISTED:
        print(f"  ... and {len(merged.conflicts) - LISTED} more conflicts (--json lists all)",
              file=sys.stderr)
    if tally["failed"] or tally["missing"]:
        print(f"resubmit the failed and missing ones with: pomsat array {run_dir.path} --resubmit")
