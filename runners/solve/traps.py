"""The ``traps`` engine: counterexample-guided search over strategies with an incremental SAT solver.

``--encoding traps`` (docs/encodings.md, "traps") asks an incremental python-sat solver only for the
strategy's variables; each model is decoded, the product chain it induces is checked
(:mod:`pomsat.compiler.traps`, pure Python and numpy) and either the strategy wins — it is then decoded into a
:class:`~pomsat.compiler.strategy.classes.Strategy`, its model checked against every clause given
to the solver and the strategy run through the independent verifier — or the chain's traps are
learned as clauses and the solver asked again. UNSAT is complete: no strategy of the class wins.
There is no k.

API (for the default schedule and the search):

* :func:`traps_search` ``(pomdp, cls, *, deadline=None, stop=None, solver="cadical153",
  symmetry=True, max_traps=16, export=None, phase="guided-first", prepass=False)`` ->
  :class:`TrapsOutcome` runs the loop **in this process**. ``deadline``: a ``time.monotonic()``
  instant; ``stop``: a callable asked between iterations (and, through the solver's interrupt, every
  50 ms during a SAT call). Either ends the loop with status ``TIMEOUT``, answer ``unknown``.
  ``prepass``: the memoryless pass first (for an FSC class with μ ≥ 2), its strategy embedded and
  verified. Figures (quiet VM): refuel:6-8 memoryless refuted in 0.1–0.9 s; HW9 μ = 2 (paper
  controller) winning in about 10 s; Hallway/RockSample μ = 1 refuted in 5–6 iterations.
* :func:`traps_in_child` ``(pomdp, cls, limits, workdir, *, cancel=None, ...)`` -> :class:`TrapsOutcome`
  runs the same loop in a child process under the executor's limits
  (:func:`~pomsat.runners.process.child.call_in_child`): a time or memory limit, or a ``cancel``,
  kills it like any solver; the strategy the child reports is verified again here.

:class:`TrapsOutcome` carries ``answer`` (:mod:`pomsat.compiler.result`: ``winning``,
``no-strategy``, ``unknown``), ``status`` (SAT, UNSAT, TIMEOUT, MEMOUT, ERROR), ``strategy`` (verified),
``complete``, ``iterations``, ``clauses`` (learned), the figures, and :meth:`TrapsOutcome.as_dict`
(the ``attempts`` entry of ``pomsat solve --json``).

>>> from pomsat.compiler.formats.native import from_dict
>>> m = from_dict({"states": ["s", "G", "X"], "actions": ["go", "stop"], "initial": "s", "targets": ["G"],
...                "avoid": ["X"], "transitions": {"s": {"go": {"s": "1/2", "G": "1/2"}, "stop": {"X": 1}}}})
>>> out = traps_search(m, StrategyClass())
>>> out.answer, sorted(m.action_names[a] for a in out.strategy.act(0, m.obs[0]))
('winning', ['go'])
"""

from __future__ import annotations

import pickle
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from pomsat.compiler.errors import UsageError
from pomsat.compiler.model import Pomdp
from pomsat.compiler.result import (ANSWER_UNKNOWN, CRASH, ERROR, NO_STRATEGY, SAT, TIMEOUT, UNKNOWN, UNSAT,
                                    WINNING, status_for_limit)
from pomsat.compiler.strategy.classes import Strategy, StrategyClass
from pomsat.compiler.strategy.verify import verify
from pomsat.runners.process.child import call_in_child
from pomsat.runners.process.executor import Cancel, Limits

#: the python-sat solver of the loop (measured against glucose4 and minisat22: results/traps/README.md)
DEFAULT_SOLVER = "cadical153"
#: traps learned per refuted strategy at most (nearest to the initial pairs first)
DEFAULT_MAX_TRAPS = 16
ENGINE = "traps"
#: the solver's first guess for each strategy variable (see :func:`traps_search`)
DEFAULT_PHASE = "guided-first"

if TYPE_CHECKING:
    from pomsat.runners.solve.request import SolveRequest, SolveResult
    from pomsat.runners.solvers.registry import Registry


@dataclass
class TrapsOutcome:
    """What one traps search gave (see the module's text)."""

    cls: StrategyClass
    answer: str = ANSWER_UNKNOWN
    status: str = UNKNOWN
    strategy: Strategy | None = None
    complete: bool = False
    iterations: int = 0
    clauses: int = 0  # learned
    base_clauses: int = 0
    variables: int = 0
    reason: str = ""
    wall_s: float = 0.0
    cpu_s: float = 0.0
    sat_s: float = 0.0  # inside the SAT solver
    chain_s: float = 0.0  # building chains and traps
    setup_s: float = 0.0
    solver: str = DEFAULT_SOLVER
    trap_kinds: dict[str, int] = field(default_factory=dict)
    #: the final CNF (base and learned clauses) written for a DRAT check, if asked
    cnf: str | None = None
    peak_rss_mb: float | None = None
    containment: str | None = None
    #: the memoryless pass inside the search, when asked (``prepass``)
    prepass: dict[str, Any] = field(default_factory=dict)

    @property
    def verified(self) -> bool:
        return self.answer == WINNING

    def as_dict(self) -> dict[str, Any]:
        """The ``attempts`` entry (engine, iterations, learned clauses, times)."""
        return {
            "memory": self.cls.memory, "k": None, "encoding": ENGINE, "engine": ENGINE, "status": self.status,
            "complete": self.complete, "variables": self.variables, "clauses": self.base_clauses + self.clauses,
            "base_clauses": self.base_clauses, "learned_clauses": self.clauses, "iterations": self.iterations,
            "trap_kinds": dict(self.trap_kinds), "solver": self.solver, "gbd_hash": None,
            "compile_s": round(self.setup_s, 4), "solve_s": round(self.wall_s, 4), "cpu_s": round(self.cpu_s, 4),
            "sat_s": round(self.sat_s, 4), "chain_s": round(self.chain_s, 4), "peak_rss_mb": self.peak_rss_mb,
            "containment": self.containment, **({"verified": self.verified} if self.status == SAT else {}),
            **({"cnf": self.cnf} if self.cnf else {}), **({"prepass": dict(self.prepass)} if self.prepass else {}),
        }

    def to_json(self, pomdp: Pomdp) -> dict[str, Any]:
        """Plain JSON data, the strategy by the model's names (what a child sends back)."""
        out = {k: v for k, v in self.__dict__.items() if k not in ("cls", "strategy")}
        out["cls"] = self.cls.as_dict()
        out["strategy"] = self.strategy.to_named(pomdp) if self.strategy is not None else None
        return out

    @staticmethod
    def from_json(data: dict[str, Any], pomdp: Pomdp) -> "TrapsOutcome":
        d = dict(data)
        cls = StrategyClass.from_dict(d.pop("cls"))
        named = d.pop("strategy")
        out = TrapsOutcome(cls, **d)
        out.strategy = Strategy.from_named(named, pomdp) if named is not None else None
        return out


def _new_solver(name: str) -> Any:
    try:
        from pysat.solvers import NoSuchSolverError, Solver  # noqa: PLC0415 - optional, when used
    except ImportError:
        raise UsageError("the traps engine needs python-sat (pip install python-sat)") from None
    try:
        return Solver(name=name)
    except NoSuchSolverError:
        raise UsageError(f"python-sat has no solver {name!r}") from None


def traps_search(pomdp: Pomdp, cls: StrategyClass, *, deadline: float | None = None,
                 stop: Callable[[], bool] | None = None, solver: str = DEFAULT_SOLVER, symmetry: bool = True,
                 max_traps: int = DEFAULT_MAX_TRAPS, export: str | Path | None = None,
                 phase: str = DEFAULT_PHASE, prepass: bool = False) -> TrapsOutcome:
    """Decide "is there a winning strategy of class ``cls``" on ``pomdp`` (in this process).

    ``prepass``: for an FSC class with μ ≥ 2, first search the memoryless class of the
    memoryless pass (docs/semantics.md, "A memoryless strategy first": deterministic for the paper
    controller, skipped when μ is below the actions used) for the pass's budget, and answer with
    its strategy embedded into ``cls`` and verified if one wins; otherwise the search goes on as
    without it (a memoryless "no" proves nothing about μ).

    ``phase``: the solver's first guess (search order only): ``guided``
    (:meth:`~pomsat.compiler.traps.TrapProblem.guided_phases`: per observation the safe action
    closest to the targets), ``few`` (every strategy variable false: few actions and memory moves),
    ``solver`` (its own default).

    ``export``: write the final CNF there (base and learned clauses, DIMACS) when the answer is
    ``no-strategy``, so that a DRAT proof of its unsatisfiability can be made and checked.
    """
    from pomsat.compiler.traps import TrapProblem, clauses_satisfied, dimacs_text  # noqa: PLC0415 - numpy, scipy

    w0, c0 = time.perf_counter(), time.process_time()
    out = TrapsOutcome(cls, solver=solver)

    def halted() -> bool:
        return (deadline is not None and time.monotonic() >= deadline) or (stop is not None and stop())

    def finish(answer: str, status: str, reason: str) -> TrapsOutcome:
        out.answer, out.status, out.reason = answer, status, reason
        out.complete = answer in (WINNING, NO_STRATEGY)
        out.wall_s, out.cpu_s = time.perf_counter() - w0, time.process_time() - c0
        if answer == NO_STRATEGY and export is not None:
            Path(export).write_text(dimacs_text(problem.num_vars, clauses, [
                f"pomsat traps: {pomdp.name} {cls.label()}; {len(problem.base_clauses)} base clauses, "
                f"{out.clauses} learned"]))
            out.cnf = str(export)
        return out

    if prepass and cls.kind == "fsc" and cls.memory >= 2:
        found = _memoryless_first(pomdp, cls, out, deadline, stop, solver, symmetry, max_traps, phase)
        if found is not None:
            out.strategy = found
            out.answer, out.status, out.complete = WINNING, SAT, True
            out.reason = f"a memoryless strategy embedded into {cls.label()} and verified"
            out.wall_s, out.cpu_s = time.perf_counter() - w0, time.process_time() - c0
            return out
    problem = TrapProblem(pomdp, cls, symmetry)
    clauses: list[list[int]] = [list(c) for c in problem.base_clauses]
    out.base_clauses, out.variables = len(clauses), problem.num_vars
    out.setup_s = time.perf_counter() - w0
    if any(not c for c in clauses):
        return finish(NO_STRATEGY, UNSAT, "an initial state lies outside the almost-sure winning region of the "
                                          "perfect-information MDP: no strategy of any class")
    sat = _new_solver(solver)
    watcher = _Watcher(sat, halted)
    try:
        for c in clauses:
            sat.add_clause(c)
        if phase == "few":
            sat.set_phases([-v for v in range(1, problem.num_strategy_vars + 1)])
        guess: list[int] = []
        if phase in ("guided", "guided-first"):
            guess = problem.guided_phases()  # none for the paper controller's keys
            if guess:
                sat.set_phases(guess)
        while True:
            if halted():
                return finish(ANSWER_UNKNOWN, TIMEOUT, f"stopped after {out.iterations} iterations")
            t = time.perf_counter()
            found = watcher.solve()
            out.sat_s += time.perf_counter() - t
            if found is None:
                return finish(ANSWER_UNKNOWN, TIMEOUT, f"stopped in the SAT call of iteration {out.iterations + 1}")
            out.iterations += 1
            if not found:
                return finish(NO_STRATEGY, UNSAT, f"no strategy of class {cls.label()}: UNSAT after "
                                                  f"{out.iterations} iterations, {out.clauses} learned trap clauses")
            model = sat.get_model() or []
            value = problem.assignment(model)
            if phase == "guided-first" and guess:  # from here on, the last model's choices first (as phase saving)
                sat.set_phases(model[:problem.num_strategy_vars])
            t = time.perf_counter()
            chain = problem.chain(value)
            if chain.wins:
                out.chain_s += time.perf_counter() - t
                bad = clauses_satisfied(clauses, value)
                if bad is not None:
                    return finish(ANSWER_UNKNOWN, ERROR, f"internal error: the solver's model falsifies clause {bad}")
                strategy = problem.strategy(value)
                verdict = verify(pomdp, strategy)
                if not verdict.ok:
                    return finish(ANSWER_UNKNOWN, ERROR,
                                  f"internal error: a strategy the chain accepted failed verification: {verdict.reason}")
                out.strategy = strategy
                return finish(WINNING, SAT, verdict.reason)
            traps = chain.traps(max_traps)
            out.chain_s += time.perf_counter() - t
            if not traps:
                return finish(ANSWER_UNKNOWN, ERROR, "internal error: a losing chain without a trap")
            for trap in traps:
                out.trap_kinds[trap.kind] = out.trap_kinds.get(trap.kind, 0) + 1
                clauses.append(trap.clause)
                out.clauses += 1
                sat.add_clause(trap.clause)
                if not trap.clause:
                    out.iterations += 0
                    return finish(NO_STRATEGY, UNSAT, f"no strategy of class {cls.label()}: a trap reachable "
                                                      f"under every strategy (after {out.iterations} iterations)")
    finally:
        watcher.close()
        sat.delete()


def _memoryless_first(pomdp: Pomdp, cls: StrategyClass, out: TrapsOutcome, deadline: float | None,
                      stop: Callable[[], bool] | None, solver: str, symmetry: bool, max_traps: int,
                      phase: str) -> Strategy | None:
    """The memoryless pass inside the traps search: its strategy embedded into ``cls`` and
    verified, or None (recorded on ``out.prepass``)."""
    from pomsat.compiler.strategy.embed import embed_memoryless  # noqa: PLC0415
    from pomsat.runners.solve.prepass import memoryless_class, prepass_budget, used_actions  # noqa: PLC0415

    small = memoryless_class(cls)
    if cls.paper_controller and cls.memory < used_actions(pomdp):
        out.prepass = {"class": small.label(), "outcome": "skipped"}
        return None
    left = None if deadline is None else deadline - time.monotonic()
    budget = prepass_budget(None, left, pomdp.trans.num_transitions)
    until = time.monotonic() + budget if deadline is None else min(deadline, time.monotonic() + budget)
    first = traps_search(pomdp, small, deadline=until, stop=stop, solver=solver, symmetry=symmetry,
                         max_traps=max_traps, phase=phase)
    out.prepass = {"class": small.label(), "outcome": first.answer, "iterations": first.iterations,
                   "learned_clauses": first.clauses, "wall_s": round(first.wall_s, 4), "budget_s": round(budget, 4)}
    if first.strategy is None:
        return None
    embedded = embed_memoryless(pomdp, first.strategy, cls)
    if embedded is None or not verify(pomdp, embedded).ok:
        out.prepass["outcome"] = "did not fit" if embedded is None else "rejected"
        return None
    out.prepass["outcome"] = "embedded"
    return embedded


class _Watcher:
    """Interrupts the SAT calls of one search once ``halted()``, asked every 50 ms while a call runs.

    One thread for the whole search, not one per call: starting and joining a thread costs about
    0.15 ms per call on a quiet machine and more under load, as much as a small chain's check.
    The lock makes an interrupt fall inside a call (the flag is cleared after any interrupted call)."""

    def __init__(self, sat: Any, halted: Callable[[], bool]) -> None:
        self.sat, self.halted = sat, halted
        self.lock = threading.Lock()
        self.solving = self.interrupted = False
        self.closed = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while not self.closed.wait(0.05):
            with self.lock:
                if self.solving and not self.interrupted and self.halted():
                    self.sat.interrupt()
                    self.interrupted = True

    def solve(self) -> bool | None:
        """One SAT call; None when a stop or the deadline interrupted it."""
        with self.lock:
            self.solving, self.interrupted = True, False
        try:
            answer = self.sat.solve_limited(expect_interrupt=True)
        finally:
            with self.lock:
                self.solving = False
                interrupted = self.interrupted
        if interrupted:
            self.sat.clear_interrupt()
        return answer

    def close(self) -> None:
        self.closed.set()
        self.thread.join()


# -- in a child, under the executor's limits ------------------------------------------------------
def run_traps_job(job: str) -> dict[str, Any]:
    """The child's side: the pickled ``(pomdp, cls, options)`` of ``job``, searched; plain JSON back."""
    with open(job, "rb") as fh:
        pomdp, cls, options = pickle.load(fh)
    return traps_search(pomdp, cls, **options).to_json(pomdp)


def traps_in_child(pomdp: Pomdp, cls: StrategyClass, limits: Limits, workdir: Path, *,
                   cancel: Cancel | None = None, solver: str = DEFAULT_SOLVER, symmetry: bool = True,
                   max_traps: int = DEFAULT_MAX_TRAPS, export: str | Path | None = None,
                   name: str | None = None, prepass: bool = False) -> TrapsOutcome:
    """:func:`traps_search` in a child process under ``limits`` (killed at a limit or a ``cancel``).

    The child stops itself 0.2 s before the wall limit (so its figures come back); a child killed
    by a limit or a signal gives status TIMEOUT, MEMOUT or CRASH, answer ``unknown``. A strategy
    it reports is verified again here before the answer counts.
    """
    workdir.mkdir(parents=True, exist_ok=True)
    tag = name or f"traps-{cls.label()}"
    job_file = workdir / f"{tag}.pkl"
    options: dict[str, Any] = {"solver": solver, "symmetry": symmetry, "max_traps": max_traps,
                               "export": str(export) if export is not None else None, "prepass": prepass}
    if limits.wall_s is not None:
        options["deadline"] = time.monotonic() + max(0.0, limits.wall_s - 0.2)
    with open(job_file, "wb") as fh:
        pickle.dump((pomdp, cls, options), fh)
    call = call_in_child(run_traps_job, {"job": str(job_file)}, limits, workdir, name=tag, cancel=cancel)
    job_file.unlink(missing_ok=True)
    o = call.outcome
    if call.returned and isinstance(call.value, dict):
        out = TrapsOutcome.from_json(call.value, pomdp)
        out.wall_s, out.cpu_s = o.wall_s, o.cpu_s
        if out.strategy is not None:
            verdict = verify(pomdp, out.strategy)
            if not verdict.ok:
                out.answer, out.status, out.complete = ANSWER_UNKNOWN, ERROR, False
                out.reason = f"internal error: the child's strategy failed verification: {verdict.reason}"
    else:
        out = TrapsOutcome(cls, solver=solver, wall_s=o.wall_s, cpu_s=o.cpu_s)
        if o.limit is not None:
            out.status, out.reason = status_for_limit(o.limit), f"the traps child hit its {o.limit} limit"
        elif o.signal is not None:
            out.status, out.reason = CRASH, f"the traps child was killed by signal {o.signal}"
        else:
            out.status, out.reason = ERROR, call.error or f"the traps child exited with code {o.returncode}"
    out.peak_rss_mb, out.containment = o.peak_rss_mb, o.containment
    return out


# -- pomsat solve --encoding traps ---------------------------------------------------------------
def solve_traps(pomdp: Pomdp, req: "SolveRequest", registry: "Registry | None" = None,
                progress: Callable[[str], None] | None = None, cancel: Cancel | None = None) -> "SolveResult":
    """:func:`pomsat.runners.solve.search.solve` for ``--encoding traps``: the request's classes in
    order, each searched by :func:`traps_in_child` under the time left, with the search's result
    vocabulary and JSON (one ``attempts`` entry per class: engine, iterations, learned clauses).

    The python-sat solver is the ``--solver`` entry's ``incremental`` one, else
    :data:`DEFAULT_SOLVER`. ``--certify``: each complete UNSAT's final CNF (base and learned
    clauses) is solved again by the ``--solver`` binary with a DRAT proof, and the proof checked.
    """
    import tempfile  # noqa: PLC0415

    from pomsat.compiler.strategy.shrink import shrink, shrink_budget  # noqa: PLC0415
    from pomsat.runners.solve.entries import halted_record as _halted_record, run_stem as _stem  # noqa: PLC0415
    from pomsat.runners.solve.request import SolveResult  # noqa: PLC0415
    from pomsat.runners.solvers.proof_check import check_limits, check_proof_file, require_proofs  # noqa: PLC0415
    from pomsat.runners.solvers.registry import load_registry  # noqa: PLC0415
    from pomsat.runners.solvers.run import run_solver  # noqa: PLC0415
    from pomsat.runners.process.executor import Cancelled  # noqa: PLC0415

    if getattr(pomdp, "acceptance", None) is not None:
        raise UsageError("--encoding traps decides reachability objectives only (use rank for this objective)")
    registry = registry or load_registry(req.solvers_file)
    entry = registry.get(req.solver)
    pysat_name = entry.incremental or DEFAULT_SOLVER
    if req.certify:
        require_proofs(entry, registry)
    say = progress or (lambda _msg: None)
    start = time.monotonic()

    def left() -> float | None:
        return None if req.time_limit is None else req.time_limit - (time.monotonic() - start)

    result = SolveResult(pomdp=pomdp, strategy_class=req.classes[0], encoding=req.encoding,
                         solver={"name": pysat_name, "version": _pysat_version()}, certify=req.certify)
    proven_below, reason = True, ""
    with tempfile.TemporaryDirectory(prefix="pomsat-") as tmp:
        workdir = Path(req.workdir) if req.workdir else Path(tmp)
        for cls in req.classes:
            result.strategy_class = cls
            remaining = left()
            cancelled = cancel is not None and cancel.cancelled
            if cancelled or (remaining is not None and remaining <= 0):
                result.attempts.append(_halted_record(cls, req.encoding, None, "solve", cancelled, 0.0))
                result.status, proven_below = None if cancelled else TIMEOUT, False
                reason = "cancelled by the caller" if cancelled else "time limit reached"
                break
            stem = _stem(pomdp, cls, req.encoding, None)
            export = workdir / f"{stem}.cnf" if req.certify else None
            say(f"searching {cls.label()} by traps with python-sat {pysat_name}")
            try:
                out = traps_in_child(pomdp, cls, Limits(time_s=remaining, mem_mb=req.mem_limit_mb), workdir,
                                     cancel=cancel, solver=pysat_name, symmetry=req.symmetry, export=export,
                                     name=stem, prepass=req.prepass and not req.certify)
            except Cancelled:
                result.attempts.append(_halted_record(cls, req.encoding, None, "solve", True, None))
                result.status, proven_below, reason = None, False, "cancelled by the caller"
                break
            record = out.as_dict()
            result.attempts.append(record)
            result.times["compile_s"] += out.setup_s
            result.times["solve_s"] += out.wall_s
            result.cnf = {"variables": out.variables, "clauses": out.base_clauses + out.clauses, "gbd_hash": None}
            result.status, result.k = out.status, None
            if out.answer == WINNING:
                assert out.strategy is not None  # verified by traps_in_child
                t0 = time.perf_counter()
                strategy, verdict = out.strategy, verify(pomdp, out.strategy)
                if req.shrink:
                    strategy = shrink(pomdp, strategy, budget_s=shrink_budget(out.cpu_s))
                    verdict = verify(pomdp, strategy)
                result.times["verify_s"] += time.perf_counter() - t0
                if not verdict.ok:
                    record["verified"] = False
                    result.status, proven_below = ERROR, False
                    reason = f"internal error: the strategy failed verification: {verdict.reason}"
                    break
                result.strategy, result.verified, result.reason = strategy, True, verdict.reason
                result.answer, result.complete = WINNING, True
                result.memory_minimal = proven_below if req.classes[0].memory == 1 else None
                return result
            if out.answer == NO_STRATEGY:
                if req.certify and out.cnf is not None:
                    say(f"solving the final CNF of {cls.label()} with {entry.name} for a DRAT proof")
                    proof = workdir / f"{stem}.drat"
                    limits = Limits(time_s=left(), mem_mb=req.mem_limit_mb)
                    run = run_solver(entry, out.cnf, limits, workdir, proof=proof, cancel=cancel)
                    record["proof_solver"] = {"name": run.solver, "status": run.status, "wall_s": round(run.wall_s, 4)}
                    if run.status != UNSAT:
                        result.status, proven_below = run.status if run.status != SAT else ERROR, False
                        reason = f"the final CNF's proof run ended {run.status}"
                        break
                    check = check_proof_file(out.cnf, proof, check_limits(left(), req.mem_limit_mb), workdir)
                    record["proof_check"] = check.as_dict()
                    result.times["check_s"] = result.times.get("check_s", 0.0) + check.check_s
                    if not check.ok:
                        result.status, proven_below = ERROR if check.status in ("REJECTED", ERROR) else check.status, False
                        reason = f"proof check {check.status}: {check.reason}"
                        break
                continue
            proven_below, reason = False, out.reason or f"traps search ended {out.status}"
            break
    if proven_below:
        result.answer, result.complete = NO_STRATEGY, True
        result.reason = (f"no strategy for memory {', '.join(str(c.memory) for c in req.classes)}: "
                         "the traps search is complete")
    else:
        result.answer, result.complete, result.reason = ANSWER_UNKNOWN, False, reason
    return result


def _pysat_version() -> str | None:
    try:
        import pysat  # noqa: PLC0415
    except ImportError:
        return None
    return f"python-sat {pysat.__version__}"
