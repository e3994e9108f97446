"""One SAT solver run, start to record: executor + output convention + model check.

:func:`run_solver` is what every command and suite uses to call a solver binary. The status it
records is decided here, in this order: a limit pomsat enforced (TIMEOUT, MEMOUT; an answer printed
anyway is kept as ``late_answer`` and does not count), a signal pomsat did not send (CRASH), output
that cannot be trusted (ERROR: garbage, contradictions with the exit code, a model that falsifies a
clause), else the answer (SAT, UNSAT, UNKNOWN). Status is kept apart from the verdict against an
expected answer (:meth:`SolverResult.verdict`), as BenchExec does.
"""

from __future__ import annotations

import copy
import os
import shutil
import signal as signals
import time
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from pomsat.compiler.cnfcheck import check_model_detail, open_cnf, read_header
from pomsat.compiler.errors import Stopped, UsageError
from pomsat.compiler.result import (CRASH, ERROR, SAT, SOLVER_ANSWERS, TIMEOUT, UNKNOWN, UNSAT, solver_verdict,
                                    status_for_limit)
from pomsat.runners.solvers.conventions import Parsed, file_lines, parse
from pomsat.runners.process.executor import Cancel, Limits, ProcessOutcome, execute
from pomsat.runners.solvers.registry import SolverEntry


#: the clock of the run's wall limit after the solver ended (reading and checking its model)
_clock = time.monotonic


@dataclass
class SolverResult:
    """The record of one solver run. ``assignment`` (the model) is left out of :meth:`as_dict`."""

    status: str
    solver: str
    version: str | None
    argv: list[str]
    wall_s: float
    cpu_s: float
    peak_rss_mb: float
    returncode: int
    signal: int | None
    limit: str | None = None
    late_answer: str | None = None
    message: str = ""
    model_checked: bool = False
    limits: dict[str, float | None] = field(default_factory=dict)
    containment: str = ""
    #: where ``peak_rss_mb`` comes from (the executor's ``memory_source``: "pss" or "rss")
    memory_source: str = ""
    #: the model's literals (a numpy int64 array), SAT only
    assignment: Any = field(default=None, repr=False)

    @property
    def answer(self) -> str | None:
        """SAT or UNSAT if the run counts as deciding the formula, else None."""
        return self.status if self.status in SOLVER_ANSWERS else None

    def verdict(self, expected: str | None = None) -> str:
        """The answer judged by :func:`pomsat.compiler.result.solver_verdict` (``unknown``: no answer)."""
        return solver_verdict(self.answer, expected, self.model_checked)

    def as_dict(self) -> dict[str, Any]:
        data = {f.name: copy.deepcopy(getattr(self, f.name)) for f in fields(self) if f.name != "assignment"}
        data["answer"] = self.answer
        return data


def _tail(path: Path, limit: int = 200) -> str:
    """The last non-empty line of a (possibly large) output file, shortened."""
    with open(path, "rb") as f:
        f.seek(0, os.SEEK_END)
        size = f.tell()
        f.seek(max(0, size - 4096))
        lines = [line.strip() for line in f.read().decode(errors="replace").splitlines() if line.strip()]
    text = lines[-1] if lines else ""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _signal_name(number: int) -> str:
    try:
        return signals.Signals(number).name
    except ValueError:
        return f"signal {number}"


def limit_message(outcome: ProcessOutcome, limits: Limits) -> str:
    """Which limit stopped the run, and what it used ("wall-clock limit 10 s (ran 10.02 s)")."""
    if outcome.limit == "output" and limits.max_proof_mb is not None and outcome.proof_bytes > limits.max_proof_mb * 2**20:
        return f"proof limit {limits.max_proof_mb:g} MB (wrote {outcome.proof_bytes / 2**20:.1f} MB or more)"
    if outcome.limit == "output":
        return (f"output limit {limits.max_output_mb:g} MB (printed {outcome.output_bytes / 2**20:.1f} MB "
                "or more)")
    if outcome.limit == "memory":
        return f"memory limit {limits.mem_mb:g} MB (peak {outcome.peak_rss_mb:.1f} MB)"
    if outcome.limit == "cpu":
        return f"CPU-time limit {limits.cpu_s:g} s (used {outcome.cpu_s:.2f} s)"
    return f"wall-clock limit {limits.wall_s:g} s (ran {outcome.wall_s:.2f} s)"


def _input_for(entry: SolverEntry, cnf: Path, workdir: Path) -> Path:
    """The CNF as the solver can read it: unpacked into ``workdir`` if it cannot read the compression."""
    if entry.reads(cnf):
        return cnf
    plain = workdir / "input.cnf"
    with open_cnf(cnf) as src, open(plain, "wb") as dst:
        shutil.copyfileobj(src, dst, 1 << 20)
    return plain


def _header_vars(cnf: Path) -> int | None:
    """The CNF header's variable count (None if the header is unreadable: the model check says why)."""
    try:
        return read_header(cnf)[0]
    except ValueError:
        return None


def model_bytes(nvars: int) -> int:
    """The most a model of ``nvars`` variables can take as value lines (a literal, sign and space
    per variable, a "v " and a line end per 8 of them, 64 KB besides).

    >>> model_bytes(9_000_000) > 64 * 2**20
    True
    """
    return (len(str(nvars)) + 2) * (nvars + 1) + 4 * (nvars // 8 + 1) + (1 << 16)


def with_model_room(limits: Limits, nvars: int | None) -> Limits:
    """``limits`` with the output limit raised by the room the model's values need: the limit is
    for what a solver says besides its model (a 9M-variable model alone is over 64 MB).

    >>> with_model_room(Limits(max_output_mb=1), 1_000_000).max_output_mb > 9
    True
    """
    if limits.max_output_mb is None or not nvars:
        return limits
    return replace(limits, max_output_mb=limits.max_output_mb + model_bytes(nvars) / (1 << 20))


def _model_text(model_file: Path, nvars: int | None) -> str | None:
    """The result file's text, unless it is larger than any model of the CNF can be (then a
    ValueError, before reading it)."""
    if not model_file.exists():
        return None
    if nvars is not None:
        bound = model_bytes(nvars)
        size = model_file.stat().st_size
        if size > bound:
            raise ValueError(f"result file: {size} bytes, more than any model of the CNF's {nvars} variables")
    return model_file.read_text(errors="replace")


def _parse_output(entry: SolverEntry, cnf: Path, outcome: ProcessOutcome, model_file: Path, check: bool) -> Parsed:
    """The run's output, read as it streams from the files and bounded by the formula's size
    (nothing at all when the run hit the output limit)."""
    if outcome.limit == "output":
        return Parsed(None)
    nvars = _header_vars(cnf)
    try:
        model_text = _model_text(model_file, nvars)
    except ValueError as exc:
        return Parsed(None, error=str(exc))
    return parse(entry.convention, file_lines(outcome.stdout_path), model_text, outcome.returncode,
                 max_var=nvars if check else None)


def run_solver(entry: SolverEntry, cnf_path: str | os.PathLike[str], limits: Limits,
               workdir: str | os.PathLike[str], seed: int = 0, check: bool = True, *,
               proof: str | os.PathLike[str] | None = None,
               solver_time_limit: float | None = None, cancel: Cancel | None = None,
               seek_sat: bool = False) -> SolverResult:
    """Run ``entry`` on ``cnf_path`` under ``limits``, files in ``workdir``; classify and check.

    ``check``: verify a SAT model against the CNF (an unverifiable model is ERROR).
    ``proof``: ask the solver for a proof at this path (its registry entry must support proofs).
    ``solver_time_limit``: also pass the solver its own time-limit flag (the executor's limits
    hold regardless); by default solvers get no limit flag, so pomsat alone decides timeouts.
    ``seek_sat``: the run is expected to be SAT (the entry's ``sat_args``, e.g. kissat's ``--sat``).
    """
    cnf = Path(cnf_path)
    if not cnf.is_file():
        raise UsageError(f"{cnf}: no such CNF file")
    work = Path(workdir)
    work.mkdir(parents=True, exist_ok=True)
    model_file = work / "model.txt"
    if model_file.exists():
        model_file.unlink()
    if proof is not None and os.path.lexists(proof):  # an old proof is not this run's (nor its size)
        os.unlink(proof)
    argv = entry.argv(_input_for(entry, cnf, work), model_file, proof=proof,
                      time_limit=solver_time_limit, seed=seed, seek_sat=seek_sat)
    version = entry.version()
    # the output limit's message names the asked limit; the model's room comes on top of it
    started = _clock()
    outcome = execute(argv, with_model_room(limits, _header_vars(cnf)), work, soft_signal=entry.soft_signal,
                      name="solver", cancel=cancel, proof_files=[proof] if proof is not None else [])
    if outcome.supervisor_error is not None:  # the run's tree was killed; its output is not read
        return SolverResult(status=ERROR, solver=entry.name, version=version, argv=argv, wall_s=outcome.wall_s,
                            cpu_s=outcome.cpu_s, peak_rss_mb=outcome.peak_rss_mb, returncode=outcome.returncode,
                            signal=outcome.signal, limits=limits.as_dict(), containment=outcome.containment,
                            memory_source=outcome.memory_source,
                            message=f"supervisor died: {outcome.supervisor_error}; pomsat killed the run's "
                                    "processes (the run is not retried, its figures are unknown)")
    parsed = _parse_output(entry, cnf, outcome, model_file, check)
    # checking the model counts against the run's wall limit too (a run already stopped at a limit
    # is reported as such, its answer as late)
    deadline = None if limits.wall_s is None or outcome.limit is not None else started + limits.wall_s

    result = SolverResult(status=ERROR, solver=entry.name, version=version, argv=argv,
                          wall_s=outcome.wall_s, cpu_s=outcome.cpu_s, peak_rss_mb=outcome.peak_rss_mb,
                          returncode=outcome.returncode, signal=outcome.signal, limit=outcome.limit,
                          limits=limits.as_dict(), containment=outcome.containment,
                          memory_source=outcome.memory_source)
    check_text = ""
    model_ok = False
    if parsed.answer == SAT and parsed.error is None and parsed.assignment is not None and check:
        try:
            detail = check_model_detail(cnf, parsed.assignment,
                                        stop=None if deadline is None else (lambda: _clock() > deadline))
        except ValueError as exc:
            check_text = f"could not check the model: {exc}"
        except Stopped:
            result.status = TIMEOUT
            result.limit = "time"
            result.message = (f"the solver answered SAT in {outcome.wall_s:.1f} s, but checking its model against "
                              f"the CNF passed the wall-clock limit of {limits.wall_s:g} s (not counted)")
            result.late_answer = SAT
            return result
        else:
            model_ok = detail.ok
            check_text = "" if detail.ok else detail.describe()

    if outcome.limit is not None:
        result.status = status_for_limit(outcome.limit)
        result.message = limit_message(outcome, limits)
        if parsed.answer in SOLVER_ANSWERS and parsed.error is None:
            result.late_answer = parsed.answer
            result.message += f"; answered {parsed.answer} too late (not counted)"
            if check_text:
                result.message += f"; late {check_text}"
        return result
    if outcome.signal is not None:
        result.status = CRASH
        result.message = f"killed by {_signal_name(outcome.signal)}"
        if parsed.answer in SOLVER_ANSWERS:
            result.message += f" after printing {parsed.answer}"
        stderr = _tail(outcome.stderr_path)
        if stderr:
            result.message += f"; stderr: {stderr}"
        return result
    if parsed.error is not None:
        result.message = parsed.error
        stderr = _tail(outcome.stderr_path)
        if stderr and outcome.returncode not in (0, 10, 20):
            result.message += f"; stderr: {stderr}"
        return result
    if parsed.answer == SAT:
        result.assignment = parsed.assignment
        if not check:
            result.status = SAT
            result.message = "model not checked (check disabled)"
        elif parsed.assignment is None:
            result.status = SAT
            result.message = "no model printed: answer unverified"
        elif model_ok:
            result.status = SAT
            result.model_checked = True
        else:
            result.message = check_text
        return result
    result.status = parsed.answer if parsed.answer in (UNSAT, UNKNOWN) else ERROR
    if result.status == ERROR:
        result.message = "no answer"
    return result
