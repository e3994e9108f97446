"""Where each task of a run folder stands: done, running, pending, failed or missing.

``pomsat collect`` reports these states and ``pomsat array RUN_DIR --resubmit`` submits the failed
and missing ones, so both use this one classification, in this order of precedence:

* ``done``: the task's record exists (whatever the solver said);
* ``running`` / ``pending``: squeue lists the element of the task's latest submission;
* ``failed``: the latest submission's log shows an error (a traceback, ``pomsat: error``,
  SLURM's time-limit or out-of-memory notice) and there is no record;
* ``missing``: anything else: never started, cancelled by the user, or the node vanished.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

from pomsat.runners.experiments.rundir import RunDir
from pomsat.runners.experiments.suite import Task

STATES = ("done", "running", "pending", "failed", "missing")
#: squeue's compact states that mean "not started yet" (anything else listed counts as running)
PENDING_CODES = frozenset({"PD", "RQ", "RH", "RF", "RS", "RD", "RV"})

_ERROR = re.compile(r"Traceback \(most recent call last\)|pomsat: error|error:|oom-kill|"
                    r"Out Of Memory|Killed|DUE TO|Segmentation fault", re.IGNORECASE)
#: ``scancel``'s notice in the element's log: the user stopped it, pomsat did not fail
_CANCELLED = re.compile(r"\*\*\* (JOB|STEP) \S+ ON \S+ CANCELLED AT \S+( by \S+)? \*\*\*\s*$")


@dataclass(frozen=True)
class TaskState:
    index: int
    task: Task
    state: str
    #: ``<job id>_<array index>`` of the latest submission, if any
    element: str | None = None
    log: Path | None = None
    reason: str = ""

    def as_dict(self) -> dict[str, object]:
        return {"index": self.index, "id": self.task.id, "state": self.state,
                "element": self.element, "log": str(self.log) if self.log else None,
                "reason": self.reason}


def log_error(text: str) -> str | None:
    """The first line of an element's log that reports a failure; a plain cancellation is none."""
    for line in text.splitlines():
        if _CANCELLED.search(line):
            continue
        if _ERROR.search(line):
            return line.strip()
    return None


def _read(path: Path) -> str | None:
    try:
        return path.read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        return None


def classify(run_dir: RunDir, tasks: Sequence[Task],
             queue: Mapping[tuple[str, int], str] | None) -> list[TaskState]:
    """The state of every manifest task; ``queue`` from :func:`pomsat.runners.experiments.slurm.io.queue_states`."""
    attempts = run_dir.attempts()
    states: list[TaskState] = []
    for index, task in enumerate(tasks):
        element = attempts.get(index)
        name = f"{element[0]}_{element[1]}" if element else None
        if run_dir.record(task).exists():
            states.append(TaskState(index, task, "done", name, None))
            continue
        code = queue.get(element) if (queue is not None and element) else None
        if code is not None:
            state = "pending" if code in PENDING_CODES else "running"
            states.append(TaskState(index, task, state, name, None, f"squeue: {code}"))
            continue
        if element is None:
            states.append(TaskState(index, task, "missing", None, None, "never submitted"))
            continue
        err = run_dir.logs / f"{name}.err"
        text = _read(err)
        if text is None:
            states.append(TaskState(index, task, "missing", name, None, "no log: never started"))
            continue
        error = log_error(text)
        if error is not None:
            states.append(TaskState(index, task, "failed", name, err, error))
            continue
        reason = "cancelled" if any(_CANCELLED.search(l) for l in text.splitlines()) \
            else "no record"
        states.append(TaskState(index, task, "missing", name, err, reason))
    return states


def counts(states: Sequence[TaskState]) -> dict[str, int]:
    out = {state: 0 for state in STATES}
    for entry in states:
        out[entry.state] += 1
    return out
