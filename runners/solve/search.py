"""The search behind ``pomsat solve``: memory sizes, path bounds, solver calls, verification.

For each memory size μ (one, or 1..max for ``--memory auto``) and each k of the schedule
(one fixed k; or for ``--k auto`` doubling from the initial states' distance up to the
completeness bound; the rank encoding needs no k) one :func:`~pomsat.runners.solve.attempt.attempt`
compiles the instance, solves it with the named solver under the remaining time, and

* SAT: the model is checked against the CNF (by the solver runner), decoded, verified by the
  independent verifier, shrunk, verified again → ``winning``;
* UNSAT: a proof of "no strategy with μ memory states" only when the instance is complete;
  otherwise the next k;
* anything else: ``unknown`` for this μ, with the solver's status as the reason.

How the bounds of one memory size are solved is one of four *ways*, each an object with one
``run(batch, limits)`` that returns the finished attempts (:class:`Ran`), and nothing else:

* :class:`OneRun`: one bound, one solver run (the default with ``--jobs 1``, and ``--certify``);
* :class:`RacedPair`: two consecutive bounds at once (``--jobs 2``; the larger goes to the
  solver's ``sat_partner``, :mod:`pomsat.runners.solve.race`);
* :class:`IncrementalRun`: the whole schedule in one incremental solver (``--solver pysat-*-inc``,
  :mod:`pomsat.runners.solve.incremental`);
* :class:`PortfolioLanes`: the portfolio solver over the whole schedule against the main solver
  from its second bound (``--portfolio``, :mod:`pomsat.runners.solve.portfolio`).

:func:`judge` then reads the attempts in k order, whichever way made them, and decides the
memory size: winning, no strategy, the next bound, or unknown with a reason.

Nothing is printed here; the result is a :class:`~pomsat.runners.solve.request.SolveResult`.
Callers go through :func:`pomsat.runners.solve.facade.answer`, which also runs ``--strategy auto``.
"""

from __future__ import annotations

import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, NamedTuple

from pomsat.compiler.encodings import NEEDS_K
from pomsat.compiler.errors import Stopped, UsageError
from pomsat.compiler.model import Pomdp
from pomsat.compiler.preprocess import Preprocessed, preprocess
from pomsat.compiler.result import ANSWER_UNKNOWN, ERROR, NO_STRATEGY, PREPROCESS, TIMEOUT, TRIVIAL, UNSAT, WINNING
from pomsat.compiler.strategy.classes import Strategy, StrategyClass
from pomsat.compiler.strategy.verify import verify
from pomsat.runners.process import forked
from pomsat.runners.process.executor import Cancel, Cancelled, Limits
from pomsat.runners.solve.entries import halt_reason as _halt_reason
from pomsat.runners.solve.entries import halted_record as _halted_record
from pomsat.runners.solve.entries import run_stem as _stem
from pomsat.runners.solve.entries import safe_name as _safe
from pomsat.runners.solve.prepass import applies, memoryless_first
from pomsat.runners.solve.request import SolveRequest, SolveResult
from pomsat.runners.solvers.proof_check import REJECTED, ProofCheck, check_limits, require_proofs
from pomsat.runners.solvers.registry import Registry, SolverEntry, load_registry

if TYPE_CHECKING:  # the encoders (numpy) load when a search compiles, not when pomsat starts
    from pomsat.runners.solve.attempt import Attempt

__all__ = ["SolveRequest", "SolveResult", "k_schedule", "solve", "judge"]  # the two types re-exported


def k_schedule(k: int | str, encoding: str, k0: int, k_complete: int) -> list[int | None]:
    """The path bounds to try, in order.

    >>> k_schedule("auto", "layered", 3, 20), k_schedule(5, "layered", 3, 20), k_schedule("auto", "rank", 3, 20)
    ([3, 6, 12, 20], [5], [None])
    >>> k_schedule(10**20, "paper", 3, 20)
    [20]
    """
    if encoding not in NEEDS_K:
        return [None]
    if k != "auto":  # beyond the completeness bound a longer k adds variables, never answers
        return [min(int(k), k_complete)]
    ks: list[int | None] = []
    cur = max(1, k0)
    while cur < k_complete:
        ks.append(cur)
        cur *= 2
    ks.append(k_complete)
    return ks


class _Clock:
    def __init__(self, budget: float | None) -> None:
        self.start = time.monotonic()
        self.budget = budget

    def remaining(self) -> float | None:
        if self.budget is None:
            return None
        return self.budget - (time.monotonic() - self.start)


def solve(pomdp: Pomdp, req: SolveRequest, registry: Registry | None = None,
          progress: Callable[[str], None] | None = None, cancel: Cancel | None = None) -> SolveResult:
    """Search ``req``'s classes in order for a verified winning strategy (see the module's text).

    ``req.time_limit`` bounds the compile steps as well as the solver runs (a compile past it
    stops, the attempt is recorded with ``"stopped": "compile"`` and the answer is unknown,
    status TIMEOUT); ``cancel``: another thread's token that stops the search the same way (the
    running solver's tree killed), recorded ``"cancelled": true``. (The incremental and portfolio
    lanes heed the time limit through their solvers' limits only.)
    """
    if req.encoding == "traps":  # a search over strategies, no CNF to compile (runners/solve/traps.py)
        from pomsat.runners.solve.traps import solve_traps  # noqa: PLC0415 - numpy, scipy, python-sat

        return solve_traps(pomdp, req, registry, progress, cancel)
    return Search(pomdp, req, registry, progress, cancel).run()


# -- what a way of solving hands back, and how it is judged ------------------------------------

@dataclass
class Stop:
    """Why a way ended without an attempt to judge (or its child stopped between bounds)."""

    reason: str
    status: str | None = None
    #: False: the result's status stays what it was (the portfolio: no lane finished)
    sets_status: bool = True


@dataclass
class Ran:
    """The finished attempts of one batch of bounds, in k order, and how to tag their entries."""

    steps: list[Attempt]
    #: DRAT proof files asked for, by bound (``--certify``)
    proofs: dict[int | None, Path] = field(default_factory=dict)
    #: extra keys of an attempt's entry in ``attempts`` (given the attempt and whether it is the last)
    tag: Callable[[Attempt, bool], dict[str, Any]] = lambda _step, _last: {}
    #: applies when :func:`judge` decided nothing (no attempt, or every one an incomplete UNSAT)
    stop: Stop | None = None


class Verdict(NamedTuple):
    """What :func:`judge` decided: the memory size's outcome (None: go on with the next bound)
    and the reason to report if the answer ends unknown (None: unchanged)."""

    outcome: str | None
    reason: str | None = None


def judge(result: SolveResult, ran: Ran, check_proof: Callable[[Attempt, Path], ProofCheck]) -> Verdict:
    """Read ``ran``'s attempts in k order into ``result`` (figures, attempt entries) and decide.

    A proof check that fails, a verified strategy, a strategy the verifier rejects, a complete
    UNSAT or any other solver status decides; an UNSAT below the completeness bound does not.
    ``check_proof`` checks the DRAT proof of a complete UNSAT (``--certify``).
    """
    times = result.times
    for step in ran.steps:
        k, comp, run = step.k, step.compiled, step.run
        assert run is not None
        times["compile_s"] += comp.compile_s
        result.cnf = {"variables": comp.num_vars, "clauses": comp.num_clauses, "gbd_hash": comp.gbd_hash}
        result.k = k
        times["solve_s"] += run.wall_s
        times["verify_s"] += step.verify_s
        result.solver["name"], result.solver["version"] = run.solver, run.version
        result.status = run.status
        check = None
        proof = ran.proofs.get(k)
        if proof is not None and run.status == UNSAT and step.complete:
            check = check_proof(step, proof)
            times["check_s"] = times.get("check_s", 0.0) + check.check_s
        elif proof is not None and proof.exists():
            proof.unlink()  # a proof of nothing the answer rests on (SAT, or UNSAT below the bound)
        entry = step.as_dict()
        entry.update(ran.tag(step, step is ran.steps[-1]))
        result.attempts.append(entry)
        if check is not None and not check.ok:
            result.status = ERROR if check.status in (REJECTED, ERROR) else check.status
            return Verdict(result.status, f"proof check {check.status}: {check.reason}")
        if step.verified:
            result.strategy, result.verified = step.strategy, True
            result.reason = step.verdict.reason if step.verdict else ""
            return Verdict(WINNING)
        if step.unverifiable:
            reason = step.verdict.reason if step.verdict else ""
            result.status = ERROR
            return Verdict(ERROR, f"internal error: decoded strategy failed verification: {reason}")
        if run.status == UNSAT:
            if step.complete:
                return Verdict(NO_STRATEGY)
            continue
        return Verdict(ANSWER_UNKNOWN, f"solver status {run.status}" + (f": {run.message}" if run.message else ""))
    return Verdict(None)


# -- the search: memory sizes in order, each solved one of four ways ---------------------------

class Search:
    """One call of :func:`solve`: the solvers looked up once, the clock, the result being built."""

    def __init__(self, pomdp: Pomdp, req: SolveRequest, registry: Registry | None,
                 progress: Callable[[str], None] | None, cancel: Cancel | None) -> None:
        self.pomdp, self.req, self.cancel = pomdp, req, cancel
        self.registry = registry or load_registry(req.solvers_file)
        self.entry = self.registry.get(req.solver)
        self.portfolio_solver = _portfolio_solver(self.registry, self.entry, req.portfolio_solver)
        if req.certify:
            require_proofs(self.entry, self.registry)
        # the solver of the k race's larger (SAT-seeking) bound, looked up once, only when racing
        self.sat_partner = _sat_partner(self.registry, self.entry) if req.jobs >= 2 else None
        self.say = progress or (lambda _msg: None)
        self.clock = _Clock(req.time_limit)
        self.result = SolveResult(pomdp=pomdp, strategy_class=req.classes[0], encoding=req.encoding,
                                  solver={"name": self.entry.name, "version": None}, certify=req.certify)
        self.pre: Preprocessed | None = None
        self.workdir = Path(".")
        #: why the answer is unknown, if it ends so (the latest reason of any memory size)
        self.unknown_reason = ""
        #: the bound being compiled or solved and since when (the record of a step stopped midway)
        self.current: dict[str, Any] = {}

    def cancelled(self) -> bool:
        return self.cancel is not None and self.cancel.cancelled

    def halted(self) -> bool:
        """The caller cancelled, or the time limit passed (asked while compiling, too)."""
        left = self.clock.remaining()
        return self.cancelled() or (left is not None and left <= 0)

    def compile_k(self, cls: StrategyClass, k: int | None) -> Attempt:
        self.say(f"compiling {cls.label()} {self.req.encoding} k={k}")
        self.current.update(k=k, started=time.perf_counter())
        assert self.pre is not None
        return _compile_one(self.pomdp, cls, self.req, self.pre, k, self.workdir, self.halted)

    def check_proof(self, step: Attempt, proof: Path) -> ProofCheck:
        self.say(f"checking the solver's proof ({proof.stat().st_size if proof.exists() else 0} bytes)")
        check = step.certify(proof, check_limits(self.clock.remaining(), self.req.mem_limit_mb), self.workdir)
        assert check is not None
        return check

    def run(self) -> SolveResult:
        # the encoders (numpy) are imported when a search runs, not when pomsat starts: the default
        # path's first answer (the belief-support algorithm) needs none of them
        from pomsat.compiler.compile import preprocess_for  # noqa: PLC0415

        pomdp, req, result = self.pomdp, self.req, self.result
        t0 = time.perf_counter()
        # --certify: no preprocessing, so that each DRAT proof is of a CNF that states the whole
        # question (the MDP-region cut and distance pruning are sound, but no proof would cover them)
        pre = self.pre = preprocess_for(pomdp, req.encoding, req.preprocess and not req.certify)
        schedule_pre = pre if pre.enabled else preprocess(pomdp, enabled=True)
        result.times["compile_s"] += time.perf_counter() - t0
        if pre.enabled and pre.initial_losing:
            names = ", ".join(pomdp.state_names[s] for s in pre.initial_losing)
            result.answer, result.complete, result.status = NO_STRATEGY, True, PREPROCESS
            result.reason = (f"initial state(s) {names} cannot win even with full observation "
                             "(outside the MDP almost-sure winning region): no strategy of any class")
            return result
        init_dist = [schedule_pre.dist[s] for s in pomdp.initial_support() if s not in pomdp.targets]
        if not init_dist:
            return self._trivial()
        # first k of the --k auto schedule: the initial states' distance (outside W: no shorter k helps)
        k0 = min(max(init_dist), max(1, sum(schedule_pre.kept)))
        if applies(req) and memoryless_first(pomdp, req, result,
                                             lambda sub: solve(pomdp, sub, self.registry, self.say, self.cancel),
                                             self.clock.remaining(), self.say):
            return result  # a memoryless strategy, embedded into the class and verified

        with tempfile.TemporaryDirectory(prefix="pomsat-") as tmp:
            self.workdir = Path(req.workdir) if req.workdir else Path(tmp)
            self.workdir.mkdir(parents=True, exist_ok=True)
            proven_below = True  # every smaller memory size was proven to have no strategy
            for cls in req.classes:
                result.strategy_class = cls
                outcome = self.memory_size(cls, k_schedule(req.k, req.encoding, k0, pre.complete_k(cls.memory)))
                if outcome == WINNING:
                    result.answer, result.complete = WINNING, True
                    # "smallest" only means something when the search started at one memory state
                    result.memory_minimal = proven_below if req.classes[0].memory == 1 else None
                    return result
                if outcome != NO_STRATEGY:
                    proven_below = False
                    if outcome != ANSWER_UNKNOWN:  # an error, or a proof check stopped
                        break
                    if self.halted():
                        self.unknown_reason = self.unknown_reason or _halt_reason(self.cancel)
                        break
            if proven_below:
                memories = ", ".join(str(c.memory) for c in req.classes)
                result.answer, result.complete = NO_STRATEGY, True
                result.reason = f"UNSAT at the completeness bound for memory {memories}"
            else:
                last_k = result.attempts[-1]["k"] if result.attempts else None
                result.answer, result.complete = ANSWER_UNKNOWN, False
                result.reason = self.unknown_reason or f"UNSAT only up to k={last_k}, below the completeness bound"
            return result

    def _trivial(self) -> SolveResult:
        """Every initial state is a target: any strategy wins (verified all the same)."""
        result, first = self.result, self.req.classes[0]
        strat = _trivial_strategy(self.pomdp, first)
        verdict = verify(self.pomdp, strat)
        result.answer = WINNING if verdict.ok else ANSWER_UNKNOWN
        result.complete = result.verified = verdict.ok
        result.status, result.reason, result.strategy = TRIVIAL, "every initial state is a target", strat
        if verdict.ok:  # one memory state already wins: minimal when the search started there
            result.memory_minimal = True if first.memory == 1 else None
        return result

    def memory_size(self, cls: StrategyClass, ks: list[int | None]) -> str:
        """Solve the schedule ``ks`` of one memory size; its outcome (winning, no-strategy,
        unknown, or the status of an error or a proof check that stopped)."""
        from pomsat.runners.solve.race import batches  # noqa: PLC0415 - loaded with the ways that race

        req, entry, result = self.req, self.entry, self.result
        jobs = req.jobs if req.k == "auto" and not req.certify and len(ks) > 1 else 1
        lanes = self.portfolio_solver is not None and jobs >= 2
        # an incremental solver takes the whole schedule of one memory size in one child
        plan = [list(ks)] if entry.incremental or lanes else batches(ks, jobs)
        for batch in plan:
            left = self.clock.remaining()
            if self.halted():  # before this bound's compile started: on the record as stopped there
                self.unknown_reason = _halt_reason(self.cancel)
                cancelled = self.cancelled()
                result.attempts.append(_halted_record(cls, req.encoding, batch[0], "compile", cancelled, 0.0))
                result.status = None if cancelled else TIMEOUT
                return ANSWER_UNKNOWN
            self.current = {}
            way = self.way(cls, ks, batch, lanes)
            try:
                ran = way.run(batch, Limits(time_s=left, mem_mb=req.mem_limit_mb))
            except (Stopped, Cancelled) as exc:  # the deadline passed, or the caller cancelled
                cancelled = self.cancelled()
                where = "compile" if isinstance(exc, Stopped) else "solve"
                result.attempts.append(_halted_record(cls, req.encoding, self.current.get("k"), where, cancelled,
                                                      time.perf_counter() - self.current.get("started", 0.0)))
                result.status = None if cancelled else TIMEOUT
                self.unknown_reason = _halt_reason(self.cancel) + f" (while {where[:-1]}ing k={self.current.get('k')})"
                return ANSWER_UNKNOWN
            verdict = judge(result, ran, self.check_proof)
            if verdict.reason is not None:
                self.unknown_reason = verdict.reason
            if verdict.outcome is not None:
                return verdict.outcome
            if ran.stop is not None:
                self.unknown_reason = ran.stop.reason
                if ran.stop.sets_status:
                    result.status = ran.stop.status
                return ANSWER_UNKNOWN
        return ANSWER_UNKNOWN

    def way(self, cls: StrategyClass, ks: list[int | None], batch: list[int | None], lanes: bool) -> Way:
        """The way this batch of bounds is solved."""
        if self.entry.incremental:
            return IncrementalRun(self, cls, ks)
        if lanes:
            return PortfolioLanes(self, cls, ks)
        if len(batch) > 1:
            return RacedPair(self, cls, ks)
        return OneRun(self, cls, ks)


class Way:
    """One way of solving a batch of bounds of one memory size (``ks``: its whole schedule)."""

    def __init__(self, search: Search, cls: StrategyClass, ks: list[int | None]) -> None:
        self.search, self.cls, self.ks = search, cls, ks

    def seek_sat(self, step: Attempt) -> bool:
        """Every bound after the schedule's first is expected to be SAT (Hallway: k0 UNSAT)."""
        return step.k is not None and step.k != self.ks[0]

    def stem(self, k: int | None) -> str:
        return _stem(self.search.pomdp, self.cls, self.search.req.encoding, k)

    def run(self, batch: list[int | None], limits: Limits) -> Ran:
        raise NotImplementedError


class OneRun(Way):
    """One bound: compiled, solved by the main solver (with a DRAT proof for ``--certify``), checked."""

    def run(self, batch: list[int | None], limits: Limits) -> Ran:
        s = self.search
        step = s.compile_k(self.cls, batch[0])
        comp = step.compiled
        s.say(f"solving {comp.num_vars} variables, {comp.num_clauses} clauses with {s.entry.name}")
        proofs: dict[int | None, Path] = {}
        if s.req.certify:
            proofs[step.k] = s.workdir / (self.stem(step.k) + ".drat")
        s.current["started"] = time.perf_counter()
        step.solve(s.entry, limits, s.workdir, proof=proofs.get(step.k), cancel=s.cancel, seek_sat=self.seek_sat(step))
        step.check(s.pomdp, shrink_strategy=s.req.shrink)
        return Ran([step], proofs)


class RacedPair(Way):
    """Two consecutive bounds at once: the smaller by the main solver, the larger (compiled in a
    forked child beside it) by its ``sat_partner``; the first definitive answer wins."""

    def run(self, batch: list[int | None], limits: Limits) -> Ran:
        from pomsat.runners.solve.race import race  # noqa: PLC0415 - numpy loads with the encoders

        s, req = self.search, self.search.req
        sat_partner = s.sat_partner
        s.say(f"racing k={batch[0]} with {s.entry.name} against k={batch[1]} with {(sat_partner or s.entry).name}")
        assert s.pre is not None
        larger = _compile_aside(s.pomdp, self.cls, req, s.pre, batch[1], s.workdir, s.halted)
        try:
            first = s.compile_k(self.cls, batch[0])
        except BaseException:
            if larger is not None:
                larger.kill()
                larger.wait()
            raise
        steps, record = race([first], lambda: _compiled_aside(larger, lambda k: s.compile_k(self.cls, k), batch[1]),
                             s.entry, limits, [s.workdir / (self.stem(k) + ".run") for k in batch],
                             lambda st: st.check(s.pomdp, shrink_strategy=req.shrink), cancel=s.cancel,
                             seek_sat=self.seek_sat, refill=_join_refill(s.entry, sat_partner, s.workdir, s.say),
                             sat_partner=sat_partner)
        s.result.race.append(record.as_dict())
        if s.cancelled():
            s.result.attempts += [_halted_record(self.cls, req.encoding, kill["k"], "solve", True, kill.get("wall_s"))
                                  for kill in record.killed]

        def tag(step: Attempt, last: bool) -> dict[str, Any]:
            assert step.run is not None  # a race may run two solvers
            return {"race": "won" if last and step.k == record.winner else "finished", "solver": step.run.solver}
        return Ran(steps, tag=tag)


class IncrementalRun(Way):
    """The whole schedule in one incremental solver (one child; what it learnt kept between bounds)."""

    def run(self, batch: list[int | None], limits: Limits) -> Ran:
        from pomsat.runners.solve.incremental import solve_schedule  # noqa: PLC0415 - numpy, only when used

        s, req = self.search, self.search.req
        assert s.pre is not None
        s.say(f"solving k={', '.join(map(str, batch))} incrementally with {s.entry.name}")
        inc = solve_schedule(s.pomdp, self.cls, req.encoding, batch, pre=s.pre, entry=s.entry, limits=limits,
                             workdir=s.workdir, stem=self.stem, symmetry=req.symmetry, command_line=req.command_line)
        for step in inc.attempts:
            step.check(s.pomdp, shrink_strategy=req.shrink)
        # no attempt at all, or its child stopped between bounds
        stop = Stop(inc.note, inc.status) if not inc.attempts or inc.status is not None else None
        return Ran(inc.attempts, stop=stop)


class PortfolioLanes(Way):
    """Two lanes: the portfolio solver (incremental) over the whole schedule against the main
    solver from the schedule's second bound on; the first definitive answer wins."""

    def run(self, batch: list[int | None], limits: Limits) -> Ran:
        from pomsat.runners.solve.portfolio import portfolio, sequential_lane  # noqa: PLC0415 - numpy

        s, req = self.search, self.search.req
        lane_solver = s.portfolio_solver
        assert lane_solver is not None and s.pre is not None
        s.say(f"{lane_solver.name} over k={', '.join(map(str, batch))} against {s.entry.name} from k={batch[1]}")
        steps, lane_record = portfolio([
            (lane_solver.name, _incremental_lane(s.pomdp, self.cls, req, batch, s.pre, lane_solver, limits,
                                                 s.workdir / "incremental")),
            (s.entry.name, sequential_lane(lambda k: s.compile_k(self.cls, k), batch[1:],
                                           lambda st, token: _solve_one(st, s.pomdp, req, s.entry, limits,
                                                                        s.workdir, token))),
        ])
        s.result.race.append(lane_record.as_dict())

        def tag(step: Attempt, _last: bool) -> dict[str, Any]:
            assert step.run is not None
            return {"solver": step.run.solver}
        return Ran(steps, tag=tag, stop=None if steps else Stop("no lane finished an attempt", sets_status=False))


def _portfolio_solver(registry: Registry, entry: SolverEntry, name: str | None) -> SolverEntry | None:
    """The request's portfolio solver (``--portfolio``), which must be incremental; none when the
    main solver is incremental itself."""
    lane_solver = registry.get(name) if name and not entry.incremental else None
    if lane_solver is not None and not lane_solver.incremental:
        raise UsageError(f"portfolio solver {lane_solver.name!r} is not incremental "
                         f"(no 'incremental' key in {lane_solver.source})")
    return lane_solver


def _incremental_lane(pomdp: Pomdp, cls: StrategyClass, req: SolveRequest, ks: list[int | None],
                      pre: Preprocessed, lane_solver: SolverEntry, limits: Limits,
                      workdir: Path) -> Callable[[Cancel], list[Attempt]]:
    """The portfolio's lane of the incremental solver: the whole schedule, decoded and verified."""
    from pomsat.runners.solve.incremental import solve_schedule  # noqa: PLC0415 - numpy, only when used

    def work(token: Cancel) -> list[Attempt]:
        run = solve_schedule(pomdp, cls, req.encoding, ks, pre=pre, entry=lane_solver, limits=limits, workdir=workdir,
                             stem=lambda k: _stem(pomdp, cls, req.encoding, k), symmetry=req.symmetry,
                             command_line=req.command_line, cancel=token)
        for step in run.attempts:
            step.check(pomdp, shrink_strategy=req.shrink)
        return run.attempts

    return work


def _compile_one(pomdp: Pomdp, cls: StrategyClass, req: SolveRequest, pre: Preprocessed, k: int | None,
                 workdir: Path, stop: Callable[[], bool]) -> Attempt:
    """The compile step of one bound of the search (the same call in the parent or a forked child)."""
    from pomsat.runners.solve.attempt import attempt  # noqa: PLC0415 - numpy, only once something is compiled

    return attempt(pomdp, cls, req.encoding, k, workdir / (_stem(pomdp, cls, req.encoding, k) + ".cnf"), pre=pre,
                   symmetry=req.symmetry, command_line=req.command_line, stop=stop)


def _compile_aside(pomdp: Pomdp, cls: StrategyClass, req: SolveRequest, pre: Preprocessed, k: int | None,
                   workdir: Path, stop: Callable[[], bool]) -> forked.Forked | None:
    """Start compiling the race's larger bound in a forked child, on the other core.

    Compiled one after the other, the larger bound's solver (the SAT-seeking one, which answers
    on Hallway) starts only after both compiles (HW9 μ = 2: k = 41 then k = 82); compiled
    beside the smaller bound, it starts after its own. The child writes the same CNF file and
    sends the :class:`~pomsat.runners.solve.attempt.Attempt` back pickled. It is forked only while
    this process runs one thread (a fork copies the calling thread alone, and a lock another
    thread holds would stay held in the child); otherwise None, and the bound is compiled in
    turn as before. The child sees the deadline through ``stop``; a cancel reaches it as a kill.
    """
    if threading.active_count() != 1:
        return None
    return forked.start(_compile_one, (pomdp, cls, req, pre, k, workdir, stop))


def _compiled_aside(child: forked.Forked | None, compile_k: Callable[[int | None], Attempt],
                    k: int | None) -> Attempt:
    """The child's compiled attempt; compiled here instead when there is no child or it failed
    (a stop past the deadline or any error is then raised here, by the same compile)."""
    reply = child.wait() if child is not None else None
    if reply is not None and reply[0] == forked.OK:
        return reply[1]
    return compile_k(k)


def _sat_partner(registry: Registry, entry: SolverEntry) -> SolverEntry | None:
    """``entry``'s ``sat_partner`` if it names an installed binary solver, else None.

    It takes the race's larger, SAT-seeking bound from the start: on the paper's Hallway bounds
    CaDiCaL is the faster of the two on six of nine and 22 times faster on one (HW6 k = 56:
    kissat 78.6 s, CaDiCaL 3.5 s), and kissat, where faster, by at most 1.2 times
    (results/speed/larger-bound-solvers.md).
    """
    if entry.sat_partner is None or entry.sat_partner not in registry:
        return None
    sat_partner = registry.get(entry.sat_partner)
    if sat_partner.incremental or sat_partner.resolve() is None:
        return None
    return sat_partner


def _join_refill(entry: SolverEntry, sat_partner: SolverEntry | None, workdir: Path,
                 say: Callable[[str], None]) -> Callable[[Attempt, SolverEntry], tuple[Attempt, SolverEntry, Path] | None]:
    """The race's ``refill``: once the smaller bound is refuted, the other of the two solvers
    (``entry`` and its ``sat_partner``) joins the solver still on the larger bound, on a copy of
    that attempt (nothing without a sat_partner); the race records it as ``joined``."""
    from pomsat.runners.solve.attempt import Attempt  # noqa: PLC0415 - numpy loads with the encoders

    def refill(running: Attempt, solver: SolverEntry) -> tuple[Attempt, SolverEntry, Path] | None:
        if sat_partner is None:
            return None
        joining = entry if solver.name == sat_partner.name else sat_partner
        say(f"a core is free: {joining.name} joins {solver.name} on k={running.k}")
        copy = Attempt(running.cls, running.encoding, running.k, running.compiled)
        return copy, joining, workdir / f"{running.compiled.cnf_path.stem}.{_safe(joining.name)}.run"
    return refill


def _solve_one(step: Attempt, pomdp: Pomdp, req: SolveRequest, entry: SolverEntry, limits: Limits, workdir: Path,
               token: Cancel) -> None:
    """The portfolio's binary lane: one compiled attempt solved (cancellable), decoded, verified."""
    step.solve(entry, limits, workdir / (_stem(pomdp, step.cls, req.encoding, step.k) + ".run"), cancel=token,
               seek_sat=True)
    step.check(pomdp, shrink_strategy=req.shrink)


def _trivial_strategy(pomdp: Pomdp, cls: StrategyClass) -> Strategy:
    every = frozenset(range(pomdp.num_actions))
    # the paper controller plays one set everywhere: every action, or one action if deterministic
    paper_set = frozenset((0,)) if cls.deterministic else every
    acts = {(m, z): (paper_set if cls.paper_controller else frozenset(a[:1]))
            for m in range(cls.memory) for z, a in enumerate(pomdp.obs_enabled()) if a}
    upd = {(m, z, a): frozenset({0}) for m in range(cls.memory) for z in range(pomdp.num_obs)
           for a in range(pomdp.num_actions)} if cls.memory > 1 else {}
    return Strategy(cls, acts, upd)
