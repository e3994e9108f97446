"""The one code path from a :class:`~pomsat.runners.experiments.suite.Task` to its run record (docs/records.md).

``pomsat bench`` (in pool workers) and ``pomsat task`` (in SLURM array elements) both call
:func:`run_task` and then :func:`write_record`, so a record means the same wherever it was made.

A record keeps the process status apart from the verdict, as BenchExec does: ``status`` is what
happened to the last solver process (SAT, UNSAT, UNKNOWN, TIMEOUT, MEMOUT, CRASH, ERROR), or
PREPROCESS / TRIVIAL when no solver was needed, or EXPLICIT when the belief-support algorithm
finished; ``verdict`` compares the answer with the suite's ``expected``: right, wrong,
unverified (nothing expected) or unknown (no answer). A task that cannot even load its model gets
status ERROR and the message; the suite goes on. Loading runs under the task's memory limit
(:func:`pomsat.runners.process.inprocess.memory_ceiling`): a model that needs more is a MEMOUT record;
and under its time limit (:func:`pomsat.runners.process.inprocess.wall_deadline`): one that takes
longer is a TIMEOUT record.
"""

from __future__ import annotations

import os
import platform
import socket
import tempfile
import time
import traceback
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from pomsat.compiler import __version__
from pomsat.compiler.errors import PomsatError
from pomsat.compiler.load import load_model
from pomsat.compiler.model import Pomdp
from pomsat.compiler.result import (ANSWER_UNKNOWN, CRASH, DECIDED, ERROR, EXPLICIT, MEMOUT, UNKNOWN, VERDICT_UNKNOWN,
                                    TIMEOUT, status_for_limit, verdict)
from pomsat.runners.process.inprocess import DeadlinePassed, memory_ceiling, wall_deadline
from pomsat.runners.experiments.records import (RECORD_SCHEMA, RecordExists, load_records, read_record, record_path,
                             write_record)
from pomsat.runners.process.child import call_in_child
from pomsat.runners.process.executor import Limits
from pomsat.runners.solve.explicit import explicit_task
from pomsat.runners.solve.facade import SolveRequest, answer
from pomsat.runners.solvers.run import limit_message
from pomsat.runners.experiments.suite import Task, config_classes, task_cores

__all__ = ["run_task", "verdict", "record_path", "write_record", "load_records", "read_record",
           "RecordExists", "DECIDED"]

def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


def _base_record(task: Task) -> dict[str, Any]:
    return {
        "schema": RECORD_SCHEMA,
        "task": task.id, "suite": task.suite, "repetition": task.repetition,
        "instance": {"source": task.instance, "name": task.instance_name, "targets": list(task.targets),
                     "avoid": list(task.avoid), "model": None, "states": None, "fingerprint": None},
        "config": dict(task.config),
        "class": None, "k": None, "encoding": None if task.config.get("explicit") else task.config.get("encoding"),
        "solver": ({"name": "explicit", "version": __version__} if task.config.get("explicit")
                   else {"name": task.config.get("solver"), "version": None}),
        "limits": task.limits.as_dict(),
        "status": None, "answer": ANSWER_UNKNOWN, "complete": False, "verified": False,
        "expected": task.expected, "verdict": VERDICT_UNKNOWN, "reason": "",
        "times": {"load_s": 0.0, "compile_s": 0.0, "solve_s": 0.0, "verify_s": 0.0, "total_s": 0.0},
        "cpu_s": 0.0, "peak_rss_mb": 0.0, "containment": None, "memory_source": None, "cnf": {"variables": 0, "clauses": 0},
        "attempts": [], "memory_minimal": None, "strategy": None,
        "host": socket.gethostname(), "pomsat_version": __version__,
        "python": platform.python_version(), "pid": os.getpid(),
        "started": _now(), "finished": None,
    }


def error_record(task: Task, reason: str) -> dict[str, Any]:
    """The ERROR record of a task that could not run to its end (e.g. its worker was killed)."""
    return _finish(_base_record(task), time.perf_counter(), status="ERROR", reason=reason)


def run_task(task: Task, workdir: Path | None = None) -> dict[str, Any]:
    """Run one task to completion and return its record (never raises for a failed run).

    ``workdir``: keep the CNF files and solver outputs there (default: a temporary folder).
    KeyboardInterrupt (and the executor's Terminated) propagate after the solver tree is killed.
    """
    record = _base_record(task)
    t0 = time.perf_counter()
    cpu0 = time.process_time()  # this process's own CPU in the task (pomsat_cpu_s)
    try:
        # loading runs in pomsat: the task's memory and time limits hold for it too
        with memory_ceiling(task.limits.mem_mb), wall_deadline(_load_deadline(task.limits.time_s)):
            pomdp = load_model(task.instance, targets=task.targets, avoid=task.avoid)
    except DeadlinePassed:
        return _finish(record, t0, cpu0, status=TIMEOUT,
                       reason=f"loading the model took more than the time limit of "
                              f"{_load_deadline(task.limits.time_s):g} s")
    except (PomsatError, OSError) as exc:
        return _finish(record, t0, cpu0, status=ERROR, reason=f"cannot load the model: {exc}")
    except MemoryError:
        return _finish(record, t0, cpu0, status=MEMOUT,
                       reason=f"loading the model took more than the memory limit of {task.limits.mem_mb} MB")
    except Exception as exc:  # noqa: BLE001  (a reader bug must not stop the suite; the record says what happened)
        return _finish(record, t0, cpu0, status=ERROR, reason=f"internal error loading the model: {exc!r}",
                       traceback=traceback.format_exc())
    record["times"]["load_s"] = time.perf_counter() - t0
    record["instance"].update(model=pomdp.name, states=pomdp.num_states, fingerprint=pomdp.fingerprint())
    try:
        if task.config.get("explicit"):
            _run_explicit(task, record, workdir)
        else:
            _run_sat(task, pomdp, record, workdir)
    except (PomsatError, OSError) as exc:
        return _finish(record, t0, cpu0, status=ERROR, reason=str(exc))
    except Exception as exc:  # noqa: BLE001  (an internal error is the task's ERROR record, with its traceback)
        return _finish(record, t0, cpu0, status=ERROR, reason=f"internal error: {exc!r}",
                       traceback=traceback.format_exc())
    return _finish(record, t0, cpu0)


#: the least time loading a task's model gets before it is a TIMEOUT: under a tiny time limit
#: (a test's 0.01 s) the record should say what the solver or explicit phase did, not the loading
LOAD_FLOOR_S = 1.0


def _load_deadline(time_s: float | None) -> float | None:
    """How long loading may take: the task's whole time limit, at least :data:`LOAD_FLOOR_S`.

    >>> _load_deadline(None), _load_deadline(0.01), _load_deadline(60)
    (None, 1.0, 60.0)
    """
    return None if time_s is None else max(float(time_s), LOAD_FLOOR_S)


def _finish(record: dict[str, Any], t0: float, cpu0: float | None = None, **updates: Any) -> dict[str, Any]:
    record.update(updates)
    if record["status"] == ERROR and record["answer"] in DECIDED:
        record["answer"] = ANSWER_UNKNOWN
    record["verdict"] = verdict(record["answer"], record["expected"])
    record["times"]["total_s"] = time.perf_counter() - t0
    if cpu0 is not None:
        record["pomsat_cpu_s"] = round(time.process_time() - cpu0, 6)
    record["times"] = {k: round(v, 6) for k, v in record["times"].items()}
    record["finished"] = _now()
    return record


def _run_sat(task: Task, pomdp: Pomdp, record: dict[str, Any], workdir: Path | None) -> None:
    c = task.config
    req = SolveRequest(
        classes=config_classes(c), k=c["k"], encoding=c["encoding"], solver=c["solver"],
        time_limit=task.limits.time_s, mem_limit_mb=task.limits.mem_mb, preprocess=bool(c["preprocess"]),
        symmetry=bool(c["symmetry"]), workdir=workdir, shrink=True, solvers_file=c.get("solvers_file"),
        command_line=["pomsat", "task", task.suite, task.id], certify=bool(c.get("certify")),
        prepass=bool(c.get("prepass")), jobs=task_cores(c),
    )
    result = answer(pomdp, req).as_dict()
    if req.certify:
        record.update(certified=result["certified"], certificate=result["certificate"])
    for key in ("prepass", "race"):  # what the memoryless pass and the k race did, when they ran
        if key in result:
            record[key] = result[key]
    attempts = result.get("attempts") or []
    record.update(
        {key: result.get(key) for key in ("class", "k", "encoding", "solver", "status", "answer", "complete",
                                          "verified", "reason", "cnf", "attempts", "memory_minimal", "strategy")}
    )
    record["status"] = record["status"] or UNKNOWN  # no solver call was made
    record["times"].update({k: float(v) for k, v in result["times"].items()})
    record["cpu_s"] = round(sum(float(a.get("cpu_s") or 0.0) for a in attempts), 6)
    record["peak_rss_mb"] = round(max([float(a.get("peak_rss_mb") or 0.0) for a in attempts], default=0.0), 3)
    record["containment"] = attempts[-1].get("containment") if attempts else None
    record["memory_source"] = attempts[-1].get("memory_source") if attempts else None


def _run_explicit(task: Task, record: dict[str, Any], workdir: Path | None) -> None:
    """The belief-support algorithm in a child process, so that the task's limits hold for it too."""
    limits = Limits.of(task.limits.time_s, task.limits.mem_mb)
    with tempfile.TemporaryDirectory(prefix="pomsat-explicit-") as tmp:
        call = call_in_child(explicit_task, {"source": task.instance, "targets": list(task.targets),
                                             "avoid": list(task.avoid)},
                             limits, Path(workdir) if workdir else Path(tmp), name="explicit")
    out = call.outcome
    record.update(cpu_s=round(out.cpu_s, 6), peak_rss_mb=round(out.peak_rss_mb, 3), containment=out.containment,
                  memory_source=out.memory_source)
    record["times"]["solve_s"] = out.wall_s
    record["times"]["process_s"] = out.wall_s
    if out.limit is not None:
        record.update(status=status_for_limit(out.limit),
                      reason=f"explicit algorithm stopped at the {limit_message(out, limits)}")
        return
    if out.signal is not None:
        record.update(status=CRASH, reason=f"explicit process killed by signal {out.signal}")
        return
    if not call.returned:
        record.update(status=ERROR, reason=f"explicit exited {out.returncode}: {call.error}")
        return
    data = call.value
    record.update(status=EXPLICIT, answer=data["answer"], complete=True, reason=data.get("reason", ""),
                  explicit={"supports": data.get("supports"), "pairs": data.get("pairs")})
    record["times"]["solve_s"] = float(data.get("time_s", out.wall_s))
