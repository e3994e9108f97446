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

Nothing is printed here; the result is a :class:`SolveResult`, whose :meth:`SolveResult.to_json`
is what ``pomsat solve --json`` prints (the result object of the record schema, plus ``attempts``).
"""

from __future__ import annotations

import json
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from pomsat.compiler.model import Pomdp
from pomsat.compiler.errors import Stopped, UsageError
from pomsat.compiler.preprocess import Preprocessed, preprocess
from pomsat.compiler.result import ANSWER_UNKNOWN, ERROR, NO_STRATEGY, PREPROCESS, TIMEOUT, TRIVIAL, UNSAT, WINNING
from pomsat.compiler.strategy.classes import Strategy, StrategyClass
from pomsat.compiler.strategy.verify import verify
from pomsat.runners.process import forked
from pomsat.runners.process.executor import Cancel, Cancelled, Limits
from pomsat.runners.solve.prepass import applies, memoryless_first
from pomsat.runners.solvers.proof_check import REJECTED, certificate, check_limits, require_proofs
from pomsat.runners.solvers.registry import Registry, SolverEntry, load_registry

if TYPE_CHECKING:  # the encoders (numpy) load when a search compiles, not when pomsat starts
    from pomsat.runners.solve.attempt import Attempt


@dataclass
class SolveRequest:
    """What to search for and how: the classes (smallest memory first), encoding, k, solver, limits."""

    classes: tuple[StrategyClass, ...] = (StrategyClass(),)
    k: int | str = "auto"
    encoding: str = "layered"
    solver: str = "kissat"
    time_limit: float | None = None
    mem_limit_mb: float | None = None
    preprocess: bool = True
    symmetry: bool = True
    workdir: Path | None = None
    shrink: bool = True
    solvers_file: str | None = None
    command_line: list[str] = field(default_factory=list)
    #: ask the solver for a DRAT proof of each complete UNSAT and check it independently
    certify: bool = False
    #: solver runs at once for ``k: auto``: 2 races the schedule's bounds in pairs (runners/solve/race.py)
    jobs: int = 1
    #: an incremental solver (registry key ``incremental``) to run beside ``solver`` when racing:
    #: it takes the whole schedule, ``solver`` the schedule from its second bound (runners/solve/portfolio.py)
    partner: str | None = None
    #: before the μ-memory attempts of one FSC size μ >= 2, a memoryless search whose strategy is
    #: embedded into the class and verified (runners/solve/prepass.py); the command line's ``solve`` sets it
    prepass: bool = False

    def __post_init__(self) -> None:
        if not self.classes:
            raise ValueError("a solve request needs at least one strategy class")


@dataclass
class SolveResult:
    """The outcome of :func:`solve`: the answer, how it was earned, the strategy, the figures.

    ``answer``: winning, no-strategy or unknown (:mod:`pomsat.compiler.result`); ``complete``: the
    answer is a proof (a verified strategy, or UNSAT at the completeness bound); ``status``: the last
    solver run's status, or PREPROCESS / TRIVIAL when no solver was needed; ``strategy``: the
    verified (shrunk) strategy of a winning answer; ``attempts``: one entry per solver call;
    ``memory_minimal``: for a winning search that started at one memory state, whether every
    smaller memory size was proven to have no strategy.
    """

    pomdp: Pomdp = field(repr=False, compare=False)
    strategy_class: StrategyClass
    encoding: str
    solver: dict[str, Any]
    answer: str = ANSWER_UNKNOWN
    complete: bool = False
    k: int | None = None
    verified: bool = False
    cnf: dict[str, Any] = field(default_factory=lambda: {"variables": 0, "clauses": 0})
    times: dict[str, float] = field(default_factory=lambda: {"compile_s": 0.0, "solve_s": 0.0, "verify_s": 0.0})
    strategy: Strategy | None = None
    status: str | None = None
    reason: str = ""
    attempts: list[dict[str, Any]] = field(default_factory=list)
    memory_minimal: bool | None = None
    #: the answer carries its certificate (``certified``, ``certificate`` in :meth:`as_dict`)
    certify: bool = False
    #: one entry per raced pair of bounds: bounds, winner's k, the killed runs (``race`` in JSON)
    race: list[dict[str, Any]] = field(default_factory=list)
    #: ``--strategy auto``: seconds from the start to the first verified answer (``first_answer_s``)
    first_answer_s: float | None = None
    #: ``--strategy auto``: how the schedule spent its budget (``schedule`` in JSON, runners/solve/auto.py)
    schedule: dict[str, Any] = field(default_factory=dict)
    #: the memoryless pass before SAT, when it was considered (``prepass`` in JSON, runners/solve/prepass.py)
    prepass: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """The result object as JSON holds it (strategy with the model's names).

        ``memory_minimal`` is there for every winning answer (a trivial one is minimal at μ = 1).
        """
        out: dict[str, Any] = {
            "answer": self.answer, "complete": self.complete, "class": self.strategy_class.as_dict(),
            "k": self.k, "encoding": self.encoding, "solver": dict(self.solver), "verified": self.verified,
            "cnf": dict(self.cnf), "times": dict(self.times),
            "strategy": self.strategy.to_named(self.pomdp) if self.strategy is not None else None,
            "status": self.status, "reason": self.reason,
            "model": {"name": self.pomdp.name, "states": self.pomdp.num_states,
                      "fingerprint": self.pomdp.fingerprint()},
            "attempts": [dict(a) for a in self.attempts],
        }
        if self.race:
            out["race"] = [dict(r) for r in self.race]
        if self.first_answer_s is not None:
            out["first_answer_s"] = round(self.first_answer_s, 4)
        if self.schedule:
            out["schedule"] = dict(self.schedule)
        if self.prepass:
            out["prepass"] = dict(self.prepass)
        if self.answer == WINNING:
            out["memory_minimal"] = self.memory_minimal
        if self.certify:
            out["certificate"] = certificate(self.answer, self.status, out["attempts"], out["model"]["fingerprint"])
            out["certified"] = out["certificate"]["certified"]
        return out

    def to_json(self, indent: int | None = 2) -> str:
        """Exactly what ``pomsat solve --json`` prints."""
        return json.dumps(self.as_dict(), indent=indent)


def k_schedule(k: int | str, encoding: str, k0: int, k_complete: int) -> list[int | None]:
    """The path bounds to try, in order.

    >>> k_schedule("auto", "layered", 3, 20), k_schedule(5, "layered", 3, 20), k_schedule("auto", "rank", 3, 20)
    ([3, 6, 12, 20], [5], [None])
    >>> k_schedule(10**20, "paper", 3, 20)
    [20]
    """
    from pomsat.compiler.encodings import NEEDS_K  # noqa: PLC0415 - numpy, only once something is compiled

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
    # the encoders (numpy) are imported when a search runs, not when pomsat starts: the default
    # path's first answer (the belief-support algorithm) needs none of them
    from pomsat.compiler.compile import preprocess_for  # noqa: PLC0415
    from pomsat.runners.solve.incremental import solve_schedule  # noqa: PLC0415
    from pomsat.runners.solve.portfolio import portfolio, sequential_lane  # noqa: PLC0415
    from pomsat.runners.solve.race import batches, race  # noqa: PLC0415

    registry = registry or load_registry(req.solvers_file)
    entry = registry.get(req.solver)
    partner = registry.get(req.partner) if req.partner and not entry.incremental else None
    if partner is not None and not partner.incremental:
        raise UsageError(f"partner solver {partner.name!r} is not incremental (no 'incremental' key in {partner.source})")
    if req.certify:
        require_proofs(entry, registry)
    # the solver of the k race's larger (SAT-seeking) bound, looked up once, only when racing
    second = _sat_partner(registry, entry) if req.jobs >= 2 else None
    say = progress or (lambda _msg: None)
    clock = _Clock(req.time_limit)

    def halted() -> bool:
        """The caller cancelled, or the time limit passed (asked while compiling, too)."""
        left = clock.remaining()
        return (cancel is not None and cancel.cancelled) or (left is not None and left <= 0)
    result = SolveResult(pomdp=pomdp, strategy_class=req.classes[0], encoding=req.encoding,
                         solver={"name": entry.name, "version": None}, certify=req.certify)
    times = result.times
    t0 = time.perf_counter()
    pre = preprocess_for(pomdp, req.encoding, req.preprocess)
    schedule_pre = pre if pre.enabled else preprocess(pomdp, enabled=True)
    times["compile_s"] += time.perf_counter() - t0
    if pre.enabled and pre.initial_losing:
        names = ", ".join(pomdp.state_names[s] for s in pre.initial_losing)
        result.answer, result.complete, result.status = NO_STRATEGY, True, PREPROCESS
        result.reason = (f"initial state(s) {names} cannot win even with full observation "
                         "(outside the MDP almost-sure winning region): no strategy of any class")
        return result
    init_dist = [schedule_pre.dist[s] for s in pomdp.initial_support() if s not in pomdp.targets]
    if not init_dist:
        strat = _trivial_strategy(pomdp, req.classes[0])
        verdict = verify(pomdp, strat)
        result.answer = WINNING if verdict.ok else ANSWER_UNKNOWN
        result.complete = result.verified = verdict.ok
        result.status, result.reason, result.strategy = TRIVIAL, "every initial state is a target", strat
        if verdict.ok:  # one memory state already wins: minimal when the search started there
            result.memory_minimal = True if req.classes[0].memory == 1 else None
        return result
    # first k of the --k auto schedule: the initial states' distance (outside W: no shorter k helps)
    k0 = min(max(init_dist), max(1, sum(schedule_pre.kept)))
    if applies(req) and memoryless_first(pomdp, req, result, lambda sub: solve(pomdp, sub, registry, say, cancel),
                                         clock.remaining(), say):
        return result  # a memoryless strategy, embedded into the class and verified

    with tempfile.TemporaryDirectory(prefix="pomsat-") as tmp:
        workdir = Path(req.workdir) if req.workdir else Path(tmp)
        workdir.mkdir(parents=True, exist_ok=True)
        proven_below = True  # every smaller memory size was proven to have no strategy
        unknown_reason = ""
        for cls in req.classes:
            result.strategy_class = cls
            outcome = ANSWER_UNKNOWN
            ks = k_schedule(req.k, req.encoding, k0, pre.complete_k(cls.memory))
            jobs = req.jobs if req.k == "auto" and not req.certify and len(ks) > 1 else 1
            stop = False
            # an incremental solver takes the whole schedule of one memory size in one child
            lanes = partner is not None and jobs >= 2
            plan = [list(ks)] if entry.incremental or lanes else batches(ks, jobs)

            def seek_sat(step: Attempt) -> bool:
                """Every bound after the schedule's first is expected to be SAT (Hallway: k0 UNSAT)."""
                return step.k is not None and step.k != ks[0]

            for batch in plan:
                raced = len(batch) > 1 and not entry.incremental and not lanes
                left = clock.remaining()
                if halted():  # before this bound's compile started: on the record as stopped there
                    unknown_reason = _halt_reason(cancel)
                    cancelled = cancel is not None and cancel.cancelled
                    result.attempts.append(_halted_record(cls, req.encoding, batch[0], "compile", cancelled, 0.0))
                    result.status = None if cancelled else TIMEOUT
                    break
                current: dict[str, Any] = {}

                def compile_k(k: int | None) -> Attempt:
                    say(f"compiling {cls.label()} {req.encoding} k={k}")
                    current.update(k=k, started=time.perf_counter())
                    return _compile_one(pomdp, cls, req, pre, k, workdir, halted)

                limits = Limits(time_s=left, mem_mb=req.mem_limit_mb)
                proofs: dict[int | None, Path] = {}
                try:
                    if entry.incremental:
                        say(f"solving k={', '.join(map(str, batch))} incrementally with {entry.name}")
                        inc = solve_schedule(pomdp, cls, req.encoding, batch, pre=pre, entry=entry, limits=limits,
                                             workdir=workdir, stem=lambda k: _stem(pomdp, cls, req.encoding, k),
                                             symmetry=req.symmetry, command_line=req.command_line)
                        steps = inc.attempts
                        for step in steps:
                            step.check(pomdp, shrink_strategy=req.shrink)
                        if not steps:
                            unknown_reason, result.status = inc.note, inc.status
                            break
                    elif lanes:
                        assert partner is not None
                        say(f"{partner.name} over k={', '.join(map(str, batch))} against {entry.name} from k={batch[1]}")
                        steps, lane_record = portfolio([
                            (partner.name, _incremental_lane(pomdp, cls, req, batch, pre, partner, limits,
                                                             workdir / "incremental")),
                            (entry.name, sequential_lane(compile_k, batch[1:], lambda st, token: _solve_one(
                                st, pomdp, req, entry, limits, workdir, token))),
                        ])
                        result.race.append(lane_record.as_dict())
                        if not steps:
                            unknown_reason = "no lane finished an attempt"
                            break
                    elif raced:
                        say(f"racing k={batch[0]} with {entry.name} against k={batch[1]} with {(second or entry).name}")
                        larger = _compile_aside(pomdp, cls, req, pre, batch[1], workdir, halted)
                        try:
                            first = compile_k(batch[0])
                        except BaseException:
                            if larger is not None:
                                larger.kill()
                                larger.wait()
                            raise
                        steps, record = race([first], lambda: _compiled_aside(larger, compile_k, batch[1]), entry, limits,
                                             [workdir / (_stem(pomdp, cls, req.encoding, k) + ".run") for k in batch],
                                             lambda st: st.check(pomdp, shrink_strategy=req.shrink), cancel=cancel,
                                             seek_sat=seek_sat, refill=_join_refill(entry, second, workdir, say),
                                             second=second)
                        result.race.append(record.as_dict())
                        if cancel is not None and cancel.cancelled:
                            result.attempts += [_halted_record(cls, req.encoding, kill["k"], "solve", True,
                                                               kill.get("wall_s")) for kill in record.killed]
                    else:
                        step = compile_k(batch[0])
                        comp = step.compiled
                        say(f"solving {comp.num_vars} variables, {comp.num_clauses} clauses with {entry.name}")
                        if req.certify:
                            proofs[step.k] = workdir / (_stem(pomdp, cls, req.encoding, step.k) + ".drat")
                        current["started"] = time.perf_counter()
                        step.solve(entry, limits, workdir, proof=proofs.get(step.k), cancel=cancel,
                                   seek_sat=seek_sat(step))
                        step.check(pomdp, shrink_strategy=req.shrink)
                        steps = [step]
                except (Stopped, Cancelled) as exc:  # the deadline passed, or the caller cancelled
                    cancelled = cancel is not None and cancel.cancelled
                    where = "compile" if isinstance(exc, Stopped) else "solve"
                    result.attempts.append(_halted_record(cls, req.encoding, current.get("k"), where, cancelled,
                                                          time.perf_counter() - current.get("started", 0.0)))
                    result.status = None if cancelled else TIMEOUT
                    unknown_reason = _halt_reason(cancel) + f" (while {where[:-1]}ing k={current.get('k')})"
                    break
                for step in steps:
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
                    proof = proofs.get(k)
                    if proof is not None and run.status == UNSAT and step.complete:
                        say(f"checking the solver's proof ({proof.stat().st_size if proof.exists() else 0} bytes)")
                        check = step.certify(proof, check_limits(clock.remaining(), req.mem_limit_mb), workdir)
                        times["check_s"] = times.get("check_s", 0.0) + check.check_s
                    elif proof is not None and proof.exists():
                        proof.unlink()  # a proof of nothing the answer rests on (SAT, or UNSAT below the bound)
                    entry_dict = step.as_dict()
                    if lanes:
                        entry_dict["solver"] = run.solver
                    if raced:
                        entry_dict["race"] = "won" if step is steps[-1] and k == record.winner else "finished"
                        entry_dict["solver"] = run.solver  # a race may run two solvers
                    result.attempts.append(entry_dict)
                    stop = True
                    if check is not None and not check.ok:
                        outcome = result.status = ERROR if check.status in (REJECTED, ERROR) else check.status
                        unknown_reason = f"proof check {check.status}: {check.reason}"
                        break
                    if step.verified:
                        outcome = WINNING
                        result.strategy, result.verified = step.strategy, True
                        result.reason = step.verdict.reason if step.verdict else ""
                        break
                    if step.unverifiable:
                        outcome = ERROR
                        reason = step.verdict.reason if step.verdict else ""
                        unknown_reason = f"internal error: decoded strategy failed verification: {reason}"
                        result.status = ERROR
                        break
                    if run.status == UNSAT:
                        if step.complete:
                            outcome = NO_STRATEGY
                            break
                        stop = False
                        continue
                    unknown_reason = f"solver status {run.status}" + (f": {run.message}" if run.message else "")
                    break
                if not stop and entry.incremental and inc.status is not None:  # its child stopped between bounds
                    unknown_reason, result.status = inc.note, inc.status
                    break
                if stop:
                    break
            if outcome == WINNING:
                result.answer, result.complete = WINNING, True
                # "smallest" only means something when the search started at one memory state
                result.memory_minimal = proven_below if req.classes[0].memory == 1 else None
                return result
            if outcome != NO_STRATEGY:
                proven_below = False
                if outcome not in (ANSWER_UNKNOWN, NO_STRATEGY):  # an error, or a proof check stopped
                    break
                if halted():
                    unknown_reason = unknown_reason or _halt_reason(cancel)
                    break
        if proven_below:
            memories = ", ".join(str(c.memory) for c in req.classes)
            result.answer, result.complete = NO_STRATEGY, True
            result.reason = f"UNSAT at the completeness bound for memory {memories}"
        else:
            last_k = result.attempts[-1]["k"] if result.attempts else None
            result.answer, result.complete = ANSWER_UNKNOWN, False
            result.reason = unknown_reason or f"UNSAT only up to k={last_k}, below the completeness bound"
        return result


def _halt_reason(cancel: Cancel | None) -> str:
    return "cancelled by the caller" if cancel is not None and cancel.cancelled else "time limit reached"


def _halted_record(cls: StrategyClass, encoding: str, k: int | None, where: str, cancelled: bool,
                   elapsed: float | None) -> dict[str, Any]:
    """The attempts entry of a step stopped by the deadline or a cancel (no status of its own).

    >>> _halted_record(StrategyClass(), "layered", 3, "compile", False, 1.25)["status"]
    'TIMEOUT'
    """
    return {"memory": cls.memory, "k": k, "encoding": encoding, "status": None if cancelled else TIMEOUT,
            "complete": None, "stopped": where, "cancelled": cancelled,
            f"{where}_s": round(elapsed, 4) if elapsed is not None else None}


def _incremental_lane(pomdp: Pomdp, cls: StrategyClass, req: SolveRequest, ks: list[int | None],
                      pre: Preprocessed, partner: SolverEntry, limits: Limits,
                      workdir: Path) -> Callable[[Cancel], list[Attempt]]:
    """The portfolio's lane of the incremental solver: the whole schedule, decoded and verified."""
    from pomsat.runners.solve.incremental import solve_schedule  # noqa: PLC0415 - numpy, only when used

    def work(token: Cancel) -> list[Attempt]:
        run = solve_schedule(pomdp, cls, req.encoding, ks, pre=pre, entry=partner, limits=limits, workdir=workdir,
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
    partner = registry.get(entry.sat_partner)
    if partner.incremental or partner.resolve() is None:
        return None
    return partner


def _join_refill(entry: SolverEntry, second: SolverEntry | None, workdir: Path,
                 say: Callable[[str], None]) -> Callable[[Attempt, SolverEntry], tuple[Attempt, SolverEntry, Path] | None]:
    """The race's ``refill``: once the smaller bound is refuted, the other of the two solvers
    (``entry`` and its ``sat_partner`` ``second``) joins the solver still on the larger bound,
    on a copy of that attempt (nothing without a partner)."""
    from pomsat.runners.solve.attempt import Attempt  # noqa: PLC0415 - numpy loads with the encoders

    def refill(running: Attempt, solver: SolverEntry) -> tuple[Attempt, SolverEntry, Path] | None:
        if second is None:
            return None
        joining = entry if solver.name == second.name else second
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


def _stem(pomdp: Pomdp, cls: StrategyClass, encoding: str, k: int | None) -> str:
    return _safe(f"{pomdp.name}-{cls.label()}-{encoding}" + (f"-k{k}" if k is not None else ""))


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


def _trivial_strategy(pomdp: Pomdp, cls: StrategyClass) -> Strategy:
    every = frozenset(range(pomdp.num_actions))
    # the paper controller plays one set everywhere: every action, or one action if deterministic
    paper_set = frozenset((0,)) if cls.deterministic else every
    acts = {(m, z): (paper_set if cls.paper_controller else frozenset(a[:1]))
            for m in range(cls.memory) for z, a in enumerate(pomdp.obs_enabled()) if a}
    upd = {(m, z, a): frozenset({0}) for m in range(cls.memory) for z in range(pomdp.num_obs)
           for a in range(pomdp.num_actions)} if cls.memory > 1 else {}
    return Strategy(cls, acts, upd)
