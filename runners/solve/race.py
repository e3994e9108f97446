"""Racing two path bounds of the ``--k auto`` schedule on two cores; the first definitive answer wins.

With the layered encoding the schedule's first bound k0 (the initial states' distance) is often
UNSAT and thrown away (Hallway), while the next one (2·k0) is SAT; run one after the other the
thrown-away layer costs its whole time. :func:`race` compiles two consecutive bounds and solves
them at once, each solver run under its own supervisor (the executor's limits and containment,
unchanged), and waits:

* a **definitive** answer — a SAT model checked against the CNF whose decoded strategy passes
  the independent verifier, or UNSAT of a *complete* instance — wins at once; the other run is
  cancelled (its whole process tree killed and reaped) and waited for;
* an UNSAT of an incomplete instance (or any other status) is not definitive: the other run is
  waited for, and the caller judges the finished attempts in k order, exactly as it judges
  attempts made one after the other; but a run on a bound no larger than a refuted one is
  killed, since UNSAT at k implies UNSAT at every smaller k (a strategy whose paths are at most
  k' < k long also has paths at most k long).

The two bounds may be given to two solvers (``sat_partner`` solves the larger: the caller gives
it the registry entry's ``sat_partner``, CaDiCaL beside kissat). When a run ends with an incomplete UNSAT
while the other still runs (Hallway: k0 refuted, 2·k0 still searching), a core is free:
``refill`` may then start the other solver on the bound that still runs (recorded as
``joined``), and whichever of the two answers first wins. Solvers differ by an order of magnitude on single instances (HW6 μ = 2,
k = 56: kissat 78.6 s, CaDiCaL 3.5 s; HW9 k = 82: kissat 39.8 s, CaDiCaL 24.8 s), so the race's
time becomes the faster one's. At most two runs go at any time, and a solver started later gets
only what is left of the race's time limit.

A decoded strategy that fails the verifier stops the race too (the caller reports it as an
internal error). Nothing is answered here; :func:`race` only returns finished attempts and a
record of who won (:class:`RaceRecord`), which :func:`~pomsat.runners.solve.search.solve` adds to the
result. Both runs get the time still left of the one budget; each gets the per-run memory limit.
"""

from __future__ import annotations

import dataclasses
import queue
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Sequence

from pomsat.compiler.result import UNSAT
from pomsat.runners.process.executor import Cancel, Cancelled, Limits, _sigterm_raises, usable_cores
from pomsat.runners.solvers.registry import SolverEntry

if TYPE_CHECKING:  # the encoders (numpy) load when something is compiled, not with pomsat solve
    from pomsat.runners.solve.attempt import Attempt

#: how long a cancelled run may take to be killed before it is asked again
_RECANCEL_S = 2.0


def default_jobs() -> int:
    """Concurrent solver runs of ``pomsat solve --k auto`` when not asked: 2 on two or more cores.

    >>> default_jobs() in (1, 2)
    True
    """
    return 2 if usable_cores() >= 2 else 1


def batches(ks: Sequence[int | None], jobs: int) -> list[list[int | None]]:
    """The schedule in the groups that run at once: pairs when racing, else one bound at a time.

    >>> batches([3, 6, 12, 20], 2), batches([3, 6, 12], 2), batches([3, 6], 1)
    ([[3, 6], [12, 20]], [[3, 6], [12]], [[3], [6]])
    """
    size = 2 if jobs >= 2 else 1
    return [list(ks[i:i + size]) for i in range(0, len(ks), size)]


def stop_all(tokens: Sequence[Cancel], threads: Sequence[threading.Thread]) -> None:
    """Cancel every thread's run that is still going and wait for all of them; a cancel sent
    before a run had started is sent again every ``_RECANCEL_S`` seconds until its thread ends."""
    for token, thread in zip(tokens, threads):
        if thread.is_alive():
            token.cancel()
    for token, thread in zip(tokens, threads):
        while thread.is_alive():
            thread.join(_RECANCEL_S)
            token.cancel()


def definitive(step: Attempt) -> bool:
    """The attempt settles the question (or shows a bug): verified, complete UNSAT, or unverifiable."""
    return step.verified or step.unverifiable or (step.status == UNSAT and step.complete)


@dataclass
class RaceRecord:
    """Who ran, who won, who was killed, for one raced pair of bounds."""

    bounds: list[int | None]
    winner: int | None = None
    killed: list[dict[str, Any]] = field(default_factory=list)
    wall_s: float = 0.0
    #: runs that ended on their own (an error, a crash, an answer after the winner's) whose result
    #: the winner overrides: not among the attempts returned, but what they used is the task's too
    overridden: list[dict[str, Any]] = field(default_factory=list)
    #: the other solver started on the running bound once a core was free (``refill``): it
    #: *joined* the run there (``joined`` in JSON: its solver, k and start time)
    joined: dict[str, Any] = field(default_factory=dict)
    winner_solver: str | None = None

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"bounds": list(self.bounds), "winner": self.winner, "killed": [dict(k) for k in self.killed],
               "wall_s": round(self.wall_s, 4)}
        if self.overridden:
            out["overridden"] = [dict(o) for o in self.overridden]
        if self.joined:
            out["joined"] = dict(self.joined)
        if self.winner_solver is not None:
            out["winner_solver"] = self.winner_solver
        return out


#: what ``refill`` starts, given the attempt still running and its solver: the attempt (usually a
#: copy of the running one), its solver, its run folder
Refill = Callable[["Attempt", SolverEntry], "tuple[Attempt, SolverEntry, Path] | None"]


def race(steps: Sequence[Attempt], compile_next: Callable[[], Attempt] | None, entry: SolverEntry,
         limits: Limits, workdirs: Sequence[Path], check: Callable[[Attempt], None],
         cancel: Cancel | None = None,
         seek_sat: Callable[[Attempt], bool] = lambda step: False,
         refill: Refill | None = None, sat_partner: SolverEntry | None = None) -> tuple[list[Attempt], RaceRecord]:
    """Solve the attempts at once; return the finished ones to judge (in order) and the record.

    ``steps``: compiled attempts (the first is started before ``compile_next`` compiles the
    second, so its solver already runs while the second compiles); ``check``: decodes and
    verifies a SAT run (called in the run's thread). A definitive attempt comes last in the
    list and every other run is killed; otherwise every attempt is returned in k order.
    ``cancel``: the caller's token; cancelling it kills every run of the race (they are then
    only on the record's ``killed`` list). ``refill``: called once, with the attempt still
    running and its solver, when the other ends with an incomplete UNSAT; what it returns is
    started at once. ``sat_partner``: the solver of the attempt ``compile_next`` makes (default
    ``entry``).
    """
    t0 = time.monotonic()
    done: queue.Queue[tuple[int, BaseException | None]] = queue.Queue()
    tokens: list[Cancel] = []
    threads: list[threading.Thread] = []
    all_steps: list[Attempt] = []
    solvers: list[SolverEntry] = []
    joined: dict[str, Any] = {}

    def time_left() -> Limits:
        """``limits`` less the time the race has run: a run started later ends with the others."""
        if limits.wall_s is None:
            return limits
        left = max(0.5, limits.wall_s - (time.monotonic() - t0))
        return dataclasses.replace(limits, wall_s=left, cpu_s=left if limits.cpu_s is not None else None)

    def start(step: Attempt, workdir: Path, solver: SolverEntry = entry, run_limits: Limits = limits) -> None:
        index, token = len(all_steps), Cancel(cancel)
        all_steps.append(step)
        solvers.append(solver)
        tokens.append(token)

        def work() -> None:
            try:
                step.solve(solver, run_limits, workdir, cancel=token, seek_sat=seek_sat(step))
                check(step)
            except BaseException as exc:  # noqa: BLE001 - handed to the waiting thread
                done.put((index, exc))
                return
            done.put((index, None))

        thread = threading.Thread(target=work, name=f"race-k{step.k}", daemon=True)
        threads.append(thread)
        thread.start()

    finished: dict[int, BaseException | None] = {}
    winner: int | None = None
    try:
        with _sigterm_raises():
            for step, workdir in zip(steps, workdirs):
                start(step, workdir)
            if compile_next is not None:
                start(compile_next(), workdirs[len(all_steps)], sat_partner or entry)
            while len(finished) < len(all_steps):
                index, exc = done.get()
                finished[index] = exc
                if exc is not None and not isinstance(exc, Cancelled):
                    raise exc
                if exc is None and winner is None and definitive(all_steps[index]):
                    winner = index
                    for other, token in enumerate(tokens):
                        if other not in finished:
                            token.cancel()
                elif exc is None and winner is None and all_steps[index].status == UNSAT:
                    # UNSAT at a bound is UNSAT at every smaller one: those runs can only repeat it
                    refuted = all_steps[index].k
                    running = [i for i in range(len(all_steps)) if i not in finished]
                    implied = [i for i in running if refuted is not None and all_steps[i].k is not None
                               and all_steps[i].k <= refuted]
                    for i in implied:
                        tokens[i].cancel()
                    rest = [i for i in running if i not in implied]
                    extra = (refill(all_steps[rest[0]], solvers[rest[0]])
                             if refill is not None and not joined and len(rest) == 1 else None)
                    if extra is not None:
                        joined.update(solver=extra[1].name, k=extra[0].k,
                                       started_s=round(time.monotonic() - t0, 4))
                        start(extra[0], extra[2], extra[1], time_left())
    finally:
        stop_all(tokens, threads)
        while not done.empty():
            index, exc = done.get()
            finished.setdefault(index, exc)
    record = RaceRecord(bounds=[s.k for s in all_steps], wall_s=time.monotonic() - t0, joined=joined)
    for index, exc in sorted(finished.items()):
        if isinstance(exc, Cancelled):
            record.killed.append({"k": all_steps[index].k, "encoding": all_steps[index].encoding,
                                  "solver": solvers[index].name,
                                  "cpu_s": exc.figures.get("cpu_s"), "wall_s": exc.figures.get("wall_s")})
    if joined:
        record.bounds = list(dict.fromkeys(record.bounds))
    if winner is None:
        return [all_steps[i] for i in sorted(finished) if finished[i] is None], record
    record.winner = all_steps[winner].k
    record.winner_solver = solvers[winner].name
    # an incomplete UNSAT that finished first stays on the record; anything else the winner overrides
    losers = [all_steps[i] for i in sorted(finished) if finished[i] is None and i != winner]
    kept = [s for s in losers if s.status == UNSAT and not s.complete]
    for step in losers:
        if not any(step is k for k in kept):
            run = step.run
            record.overridden.append({"k": step.k, "encoding": step.encoding, "status": step.status,
                                      "solver": run.solver if run else None,
                                      "cpu_s": run.cpu_s if run else None,
                                      "wall_s": round(run.wall_s, 4) if run else None})
    return kept + [all_steps[winner]], record
