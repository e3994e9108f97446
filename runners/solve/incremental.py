"""Solving a k schedule incrementally: one python-sat solver per memory size, in a child process.

With the layered encoding the clauses of bound k are, but for a few, also clauses of every
larger k (the strategy, the witnesses, the layers 1..k); only "a reachable pair needs a path of
length ≤ k" changes with k. A solver entry that declares ``incremental: NAME`` (a python-sat
solver, e.g. ``cadical195``) is therefore run so by ``pomsat solve``: one child process
(:func:`~pomsat.runners.process.child.call_in_child`, under the executor's time and memory limits and
its containment) keeps one solver for the whole schedule of one memory size and, for each k,

* compiles the instance exactly as the binary path does (the CNF file and its symbol map are
  written; :func:`~pomsat.compiler.compile.compile_to_file` with a *feed*), and gives the solver
  the same clauses as they are written: those it does not have yet for good, the k-dependent
  ones under a fresh activation literal;
* solves under the assumption of that literal; after an incomplete UNSAT the literal is
  switched off for good (a unit clause) and the next k only adds its new layers, so what the
  solver learnt at a small k is kept;
* stops at the first SAT (the model is saved for the parent) or complete UNSAT.

The solver sees the variables renumbered densely in order of first use (ids a family reserves
but no clause uses cost a solver like CaDiCaL memory and time). Nothing is trusted on the
child's word: the parent turns each finished k into an ordinary
:class:`~pomsat.runners.solve.attempt.Attempt` whose model is checked against that k's CNF file (the
clauses the solver was given, by :func:`~pomsat.compiler.cnfcheck.check_model_detail`) and then
decoded and verified by the caller, like any solver's. A k the child was stopped in (a limit, a
crash) becomes the run record of that status. An encoding whose clauses do not grow with k
(``grows_with_k``: paper, rank) gets a fresh solver per k.
"""

from __future__ import annotations

import hashlib
import json
import pickle
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from pomsat.compiler.cnfcheck import check_model_detail
from pomsat.compiler.compile import Compiled, compile_to_file
from pomsat.compiler.encodings import ENCODINGS
from pomsat.compiler.errors import PomsatError, UsageError
from pomsat.compiler.model import Pomdp
from pomsat.compiler.preprocess import Preprocessed
from pomsat.compiler.result import CRASH, ERROR, SAT, UNKNOWN, UNSAT, status_for_limit
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.runners.solve.attempt import Attempt
from pomsat.runners.process.child import ChildCall, call_in_child
from pomsat.runners.process.executor import Cancel, Limits
from pomsat.runners.solvers.registry import SolverEntry
from pomsat.runners.solvers.run import SolverResult, limit_message


class Renumbering:
    """Encoder ids → dense solver ids, handed out in order of first use.

    >>> r = Renumbering()
    >>> r.apply(np.array([[5, -9], [9, 2]])).tolist()
    [[2, -3], [3, 1]]
    >>> r.fresh(), r.back(np.array([1, -2, 3, 4]), 9).tolist()
    (4, [0, 0, 1, 0, 0, 0, 0, 0, 0, 1])
    """

    def __init__(self) -> None:
        self.to_solver = np.zeros(1024, dtype=np.int64)
        self.top = 0

    def apply(self, lits: np.ndarray) -> np.ndarray:
        var = np.abs(lits)
        high = int(var.max()) if var.size else 0
        if high >= len(self.to_solver):
            grown = np.zeros(max(high + 1, 2 * len(self.to_solver)), dtype=np.int64)
            grown[: len(self.to_solver)] = self.to_solver
            self.to_solver = grown
        new = np.unique(var[self.to_solver[var] == 0])
        self.to_solver[new] = np.arange(self.top + 1, self.top + 1 + len(new))
        self.top += len(new)
        return np.sign(lits) * self.to_solver[var]

    def fresh(self) -> int:
        """A solver variable no encoder id maps to (an activation literal)."""
        self.top += 1
        return self.top

    def back(self, model: np.ndarray, num_vars: int) -> np.ndarray:
        """The truth values (0/1, index = encoder id, 0 unused) of encoder ids 1..num_vars under a
        solver model (a variable the solver never saw is false)."""
        true = np.zeros(self.top + 1, dtype=np.int8)
        true[model[model > 0]] = 1
        true[0] = 0
        ids = self.to_solver[: num_vars + 1] if num_vars < len(self.to_solver) else \
            np.concatenate([self.to_solver, np.zeros(num_vars + 1 - len(self.to_solver), np.int64)])
        return true[ids]


class SolverFeed:
    """The clauses of one k into a python-sat solver (the :class:`~pomsat.compiler.compile.LayerFeed`).

    The clauses the solver already has from a smaller k (the first ``kept`` ones, which must be
    the same as last time: their digest is compared) are skipped; the rest go in for good until
    :meth:`begin_final`, after which each clause carries ``¬act``.
    """

    def __init__(self, solver: Any, numbering: Renumbering) -> None:
        self.solver, self.numbering = solver, numbering
        self.label = "other"
        self.kept = 0  # clauses the solver has for good
        self.kept_digest = hashlib.md5().hexdigest()
        self.act: int | None = None
        self.add_s = 0.0  # wall and CPU time of giving clauses to the solver (its reading time)
        self.add_cpu_s = 0.0
        self._seen = 0
        self._skip_md5 = hashlib.md5()
        self._new_md5 = hashlib.md5()
        self._final = False

    def start(self) -> None:
        """A new k: skip what the solver has, digesting it to compare."""
        self._seen, self._final, self.act = 0, False, None
        self._skip_md5 = hashlib.md5()
        self._new_md5 = self._skip_md5.copy()

    def block(self, lits: np.ndarray) -> None:
        n = int(lits.shape[0])
        if n == 0:
            return
        t0, c0 = time.perf_counter(), time.process_time()
        lits = np.ascontiguousarray(lits, dtype=np.int64)
        if not self._final:
            skip = min(n, max(0, self.kept - self._seen))
            if skip:
                self._skip_md5.update(b"%d:" % lits.shape[1] + lits[:skip].tobytes())
            if skip < n:
                if self._seen + skip == self.kept:  # the first new clause: was the rest the same?
                    if self._skip_md5.hexdigest() != self.kept_digest:
                        raise PomsatError("internal error: the clauses of a larger k do not begin with those "
                                          "of the smaller one (incremental solving is not sound here)")
                    self._new_md5 = self._skip_md5.copy()
                self._new_md5.update(b"%d:" % lits.shape[1] + lits[skip:].tobytes())
            self._seen += n
            lits = lits[skip:]
        if len(lits):
            body = self.numbering.apply(lits)
            if self._final:
                assert self.act is not None
                body = np.concatenate([np.full((len(body), 1), -self.act, dtype=np.int64), body], axis=1)
            add = self.solver.add_clause
            for clause in body.tolist():
                add(clause)
        self.add_s += time.perf_counter() - t0
        self.add_cpu_s += time.process_time() - c0

    def clause(self, lits: Sequence[int]) -> None:
        self.block(np.array([list(lits)], dtype=np.int64))

    def begin_final(self) -> None:
        if self._seen < self.kept or (self._seen == self.kept and self._skip_md5.hexdigest() != self.kept_digest):
            raise PomsatError("internal error: a larger k has fewer lasting clauses than a smaller one")
        self.kept, self.kept_digest = self._seen, self._new_md5.hexdigest()
        self._final = True
        self.act = self.numbering.fresh()


@dataclass
class Job:
    """What the child needs: the model, the class, the schedule and where to put things."""

    pomdp: Pomdp
    pre: Preprocessed
    cls: StrategyClass
    encoding: str
    ks: list[int | None]
    cnfs: list[str]
    solver: str
    progress: str
    symmetry: bool = True
    command_line: list[str] = field(default_factory=list)


def _event(path: str, **data: Any) -> None:
    with open(path, "a", encoding="utf-8") as fh:
        fh.write(json.dumps(data) + "\n")
        fh.flush()


def run_job(job: str) -> dict[str, Any]:
    """The child's side: solve the schedule of ``job`` (a pickled :class:`Job`) incrementally.

    Progress goes to the job's progress file, one JSON line per event, so a parent whose child
    was stopped by a limit still knows each finished k.
    """
    with open(job, "rb") as fh:
        spec: Job = pickle.load(fh)
    try:
        import pysat  # noqa: PLC0415  (optional: python-sat)
        from pysat.solvers import NoSuchSolverError, Solver  # noqa: PLC0415  (optional: python-sat)
    except ImportError:
        raise UsageError("incremental solving needs python-sat (pip install python-sat)") from None
    version = f"python-sat {pysat.__version__} {spec.solver}"
    solver: Any = None
    numbering = Renumbering()
    feed: SolverFeed | None = None
    previous_act: int | None = None
    try:
        for k, cnf in zip(spec.ks, spec.cnfs):
            if solver is None or not ENCODINGS[spec.encoding].grows_with_k:
                if solver is not None:
                    solver.delete()
                try:
                    solver = Solver(name=spec.solver)
                except NoSuchSolverError:
                    raise UsageError(f"python-sat has no solver {spec.solver!r}") from None
                numbering, previous_act = Renumbering(), None
                feed = SolverFeed(solver, numbering)
            assert feed is not None
            if previous_act is not None:
                solver.add_clause([-previous_act])  # the smaller k's final clauses are gone for good
            feed.start()
            feed.add_s = feed.add_cpu_s = 0.0
            compiled = compile_to_file(spec.pomdp, spec.cls, spec.encoding, k, Path(cnf), pre=spec.pre,
                                       symmetry=spec.symmetry, command_line=spec.command_line, feed=feed)
            with open(cnf + ".compiled.pkl", "wb") as fh:
                pickle.dump(compiled, fh)
            _event(spec.progress, event="compiled", k=k, cnf=cnf, add_s=feed.add_s, add_cpu_s=feed.add_cpu_s,
                   version=version)
            w0, c0 = time.perf_counter(), time.process_time()
            answer = solver.solve(assumptions=[feed.act] if feed.act is not None else [])
            wall, cpu = time.perf_counter() - w0, time.process_time() - c0
            status = UNKNOWN if answer is None else SAT if answer else UNSAT
            model_file = None
            if status == SAT:
                model = np.array(solver.get_model() or [], dtype=np.int64)
                model_file = cnf + ".model.npy"
                np.save(model_file, numbering.back(model, compiled.num_vars))
            _event(spec.progress, event="solved", k=k, status=status, solve_wall_s=wall, solve_cpu_s=cpu,
                   model=model_file, variables=numbering.top)
            if status != UNSAT or compiled.info.complete:
                return {"k": k, "status": status}
            previous_act = feed.act
        return {"k": spec.ks[-1] if spec.ks else None, "status": UNSAT}
    finally:
        if solver is not None:
            solver.delete()


@dataclass
class IncrementalRun:
    """The schedule's attempts in k order (compiled, with their run records), and the child call.

    ``status``, ``note``: when the child stopped outside a solve (before its first instance was
    compiled, or while compiling the next one), the status that stopped it (e.g. MEMOUT) and why;
    else None and empty.
    """

    attempts: list[Attempt]
    call: ChildCall
    status: str | None = None
    note: str = ""


def _events(path: Path) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            break  # a line cut short when the child was killed
    return out


def _stopped(call: ChildCall, limits: Limits) -> tuple[str, str]:
    """The status and message of the k the child did not finish."""
    out = call.outcome
    if out.limit is not None:
        return status_for_limit(out.limit), limit_message(out, limits)
    if out.signal is not None:
        return CRASH, f"the incremental solver's child was killed by signal {out.signal}"
    return ERROR, call.error or f"the incremental solver's child exited with code {out.returncode}"


def _run_record(entry: SolverEntry, call: ChildCall, limits: Limits, argv: list[str], status: str,
                wall_s: float, cpu_s: float, version: str | None, message: str = "",
                stopped: bool = False) -> SolverResult:
    """One k's run record; ``stopped``: the k the child was stopped in (its limit, signal, code)."""
    out = call.outcome
    return SolverResult(status=status, solver=entry.name, version=version, argv=argv, wall_s=wall_s, cpu_s=cpu_s,
                        peak_rss_mb=out.peak_rss_mb, returncode=out.returncode if stopped else 0,
                        signal=out.signal if stopped else None, limit=out.limit if stopped else None,
                        message=message, limits=limits.as_dict(), containment=out.containment)


def _checked(run: SolverResult, cnf: Path, model_file: str | None, num_vars: int) -> SolverResult:
    """A SAT run's model read back and checked against the CNF the solver was given."""
    if model_file is None:
        run.status, run.message = ERROR, "SAT without a model"
        return run
    truth = np.load(model_file)
    ids = np.arange(1, num_vars + 1, dtype=np.int64)
    run.assignment = np.where(truth[1: num_vars + 1] == 1, ids, -ids)
    try:
        detail = check_model_detail(cnf, run.assignment)
    except ValueError as exc:
        run.status, run.message = ERROR, f"could not check the model: {exc}"
        return run
    if detail.ok:
        run.model_checked = True
    else:
        run.status, run.message = ERROR, detail.describe()
    return run


def solve_schedule(pomdp: Pomdp, cls: StrategyClass, encoding: str, ks: Sequence[int | None], *, pre: Preprocessed,
                   entry: SolverEntry, limits: Limits, workdir: Path, stem: Callable[[int | None], str],
                   symmetry: bool = True, command_line: Sequence[str] = (),
                   cancel: Cancel | None = None) -> IncrementalRun:
    """Solve ``ks`` in order with ``entry``'s python-sat solver in one child under ``limits``.

    Returns the attempts the child compiled, each with its run record (a SAT model checked
    against its CNF); the caller decodes and verifies them (:meth:`Attempt.check`) and judges
    them in k order, exactly as attempts made one by one.
    """
    if entry.incremental is None:
        raise UsageError(f"solver {entry.name!r} is not incremental (no 'incremental' key in {entry.source})")
    workdir.mkdir(parents=True, exist_ok=True)
    tag = stem(ks[0]) if ks else "schedule"
    progress = workdir / f"{tag}.incremental.jsonl"
    progress.unlink(missing_ok=True)
    job = Job(pomdp, pre, cls, encoding, list(ks), [str(workdir / (stem(k) + ".cnf")) for k in ks],
              entry.incremental, str(progress), symmetry, list(command_line))
    job_file = workdir / f"{tag}.incremental.pkl"
    with open(job_file, "wb") as fh:
        pickle.dump(job, fh)
    call = call_in_child(run_job, {"job": str(job_file)}, limits, workdir, name=f"{tag}.incremental",
                         cancel=cancel)
    argv = list(call.outcome.argv)
    attempts: list[Attempt] = []
    pending: Attempt | None = None
    version: str | None = None
    for event in _events(progress):
        cnf = Path(event.get("cnf") or job.cnfs[job.ks.index(event["k"])])
        if event["event"] == "compiled":
            with open(str(cnf) + ".compiled.pkl", "rb") as fh:
                compiled: Compiled = pickle.load(fh)
            version = event.get("version")
            pending_add, pending_add_cpu = float(event.get("add_s", 0.0)), float(event.get("add_cpu_s", 0.0))
            # giving the clauses to the solver is the solver's reading time, not compiling
            compiled.compile_s = max(0.0, compiled.compile_s - pending_add)
            pending = Attempt(cls, encoding, event["k"], compiled)
            attempts.append(pending)
        elif event["event"] == "solved" and pending is not None:
            status = event["status"]
            run = _run_record(entry, call, limits, argv, status, event["solve_wall_s"] + pending_add,
                              event["solve_cpu_s"] + pending_add_cpu, version)
            if status == SAT:
                run = _checked(run, cnf, event.get("model"), pending.compiled.num_vars)
            pending.run = run
            pending = None
    if pending is not None:  # stopped while solving this k
        status, message = _stopped(call, limits)
        pending.run = _run_record(entry, call, limits, argv, status, call.outcome.wall_s, call.outcome.cpu_s,
                                  version, message, stopped=True)
    elif attempts and not call.returned and len(attempts) < len(ks):  # stopped compiling the next k
        status, message = _stopped(call, limits)
        return IncrementalRun(attempts, call, status, f"incremental solver {entry.name}: {status} while "
                                                      f"compiling k={ks[len(attempts)]}: {message}")
    if attempts:
        return IncrementalRun(attempts, call)
    status, message = _stopped(call, limits) if not call.returned else (ERROR, "no instance was compiled")
    return IncrementalRun(attempts, call, status,
                          f"incremental solver {entry.name}: {status} before the first instance was compiled: {message}")
