"""Two lanes across the cores for ``--k auto``: the incremental solver over the whole schedule
against the main solver from the schedule's second bound on; the first definitive answer wins.

On Hallway the schedule's first bound k0 is UNSAT (thrown away) and 2·k0 is SAT; elsewhere k0 is
already SAT. The **incremental lane** (:func:`~pomsat.runners.solve.incremental.solve_schedule`: one
python-sat solver in a child, k0, 2·k0, … with what it learnt kept) answers quickly where k0
decides; the **binary lane** (the main solver, kissat by default) skips k0 and solves 2·k0, 4·k0,
… one after the other. Each lane's runs are under the executor's limits and containment as
ever; when one lane has a definitive attempt (a verified strategy, an UNSAT of a complete
instance, or a strategy the verifier rejects — a bug to report), the other lane is cancelled
(its process tree killed and reaped) and waited for. Nothing is answered here: :func:`portfolio`
returns the finished attempts for the caller to judge in order, and a record of which lane won.
"""

from __future__ import annotations

import queue
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

from pomsat.compiler.result import UNSAT
from pomsat.runners.solve.attempt import Attempt
from pomsat.runners.process.executor import Cancel, Cancelled, _sigterm_raises
from pomsat.runners.solve.race import definitive, stop_all

#: a lane: given its cancel token and a callback for each finished attempt, returns its attempts
LaneWork = Callable[[Cancel], list[Attempt]]


@dataclass
class PortfolioRecord:
    """The lanes, which one won, which were killed (with what they had used)."""

    lanes: list[str]
    winner: str | None = None
    killed: list[dict[str, Any]] = field(default_factory=list)
    wall_s: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        return {"lanes": list(self.lanes), "winner": self.winner, "killed": [dict(k) for k in self.killed],
                "wall_s": round(self.wall_s, 4)}


def portfolio(lanes: Sequence[tuple[str, LaneWork]]) -> tuple[list[Attempt], PortfolioRecord]:
    """Run the lanes at once; return the attempts to judge (in order) and the record.

    With a winner: the other lanes' incomplete UNSATs (kept on the record), then the winning
    lane's attempts, its definitive one last. Without: every lane's attempts, those that did not
    fail first (incomplete UNSATs), by k.
    """
    t0 = time.monotonic()
    done: queue.Queue[tuple[int, list[Attempt] | None, BaseException | None]] = queue.Queue()
    tokens = [Cancel() for _ in lanes]
    threads: list[threading.Thread] = []

    def start(index: int, work: LaneWork) -> None:
        def body() -> None:
            try:
                steps = work(tokens[index])
            except BaseException as exc:  # noqa: BLE001 - handed to the waiting thread
                done.put((index, None, exc))
                return
            done.put((index, steps, None))

        thread = threading.Thread(target=body, name=f"lane-{lanes[index][0]}", daemon=True)
        threads.append(thread)
        thread.start()

    results: dict[int, list[Attempt]] = {}
    errors: dict[int, BaseException] = {}
    winner: int | None = None
    try:
        with _sigterm_raises():
            for index, (_, work) in enumerate(lanes):
                start(index, work)
            while len(results) + len(errors) < len(lanes):
                index, steps, exc = done.get()
                if exc is not None:
                    errors[index] = exc
                    if not isinstance(exc, Cancelled):
                        raise exc
                    continue
                results[index] = steps or []
                if winner is None and steps and definitive(steps[-1]):
                    winner = index
                    for other, token in enumerate(tokens):
                        if other != index:
                            token.cancel()
    finally:
        stop_all(tokens, threads)
    record = PortfolioRecord(lanes=[name for name, _ in lanes], wall_s=time.monotonic() - t0)
    for index, exc in sorted(errors.items()):
        if isinstance(exc, Cancelled):
            record.killed.append({"lane": lanes[index][0], "cpu_s": exc.figures.get("cpu_s"),
                                  "wall_s": exc.figures.get("wall_s")})
    if winner is not None:
        record.winner = lanes[winner][0]
        others = [s for i, steps in sorted(results.items()) if i != winner for s in steps
                  if s.status == UNSAT and not s.complete]
        return others + results[winner], record
    every = [s for _, steps in sorted(results.items()) for s in steps]
    settled = sorted((s for s in every if s.status == UNSAT and not s.complete), key=lambda s: s.k or 0)
    return settled + [s for s in every if not (s.status == UNSAT and not s.complete)], record


def sequential_lane(compile_k: Callable[[int | None], Attempt], ks: Sequence[int | None],
                    solve: Callable[[Attempt, Cancel], None]) -> LaneWork:
    """A lane that compiles and solves ``ks`` one after the other until one is not an incomplete
    UNSAT (``solve`` runs, decodes and verifies one attempt; a cancel stops it).

    >>> sequential_lane(lambda k: None, [], lambda s, c: None)(Cancel())
    []
    """
    def work(token: Cancel) -> list[Attempt]:
        steps: list[Attempt] = []
        for k in ks:
            if token.cancelled:
                raise Cancelled("cancelled between bounds")
            step = compile_k(k)
            solve(step, token)
            steps.append(step)
            if not (step.status == UNSAT and not step.complete):
                break
        return steps

    return work
