"""The public API's two types: what is asked (:class:`SolveRequest`) and what is answered (:class:`SolveResult`).

They are the words every way of solving shares: the command line (``pomsat solve``), the keyword
API (:func:`pomsat.solve`) and a suite's task build a :class:`SolveRequest` and hand it to
:func:`pomsat.runners.solve.facade.answer`; what comes back is a :class:`SolveResult`, whose
:meth:`SolveResult.to_json` is what ``pomsat solve --json`` prints (the result object of the
record schema, docs/records.md). Kept apart from the search itself so that reading or building
them loads no encoder.

>>> SolveRequest().classes[0].label(), SolveRequest(k=5).k
('memoryless', 5)
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pomsat.compiler.model import Pomdp
from pomsat.compiler.result import ANSWER_UNKNOWN, WINNING
from pomsat.compiler.strategy.classes import Strategy, StrategyClass
from pomsat.runners.solvers.proof_check import certificate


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
    #: solver runs at once for ``k: auto``: 2 races the schedule's bounds in pairs
    #: (:mod:`pomsat.runners.solve.race`; the larger bound goes to ``solver``'s ``sat_partner``)
    jobs: int = 1
    #: the *portfolio solver* (``--portfolio``): an incremental solver (registry key ``incremental``)
    #: run beside ``solver`` when racing; it takes the whole schedule in one lane, ``solver`` the
    #: schedule from its second bound in the other (:mod:`pomsat.runners.solve.portfolio`)
    portfolio_solver: str | None = None
    #: before the μ-memory attempts of one FSC size μ >= 2, a memoryless search whose strategy is
    #: embedded into the class and verified (:mod:`pomsat.runners.solve.prepass`); the command line's ``solve`` sets it
    prepass: bool = False

    def __post_init__(self) -> None:
        if not self.classes:
            raise ValueError("a solve request needs at least one strategy class")


@dataclass
class SolveResult:
    """The outcome of :func:`pomsat.runners.solve.facade.answer`: the answer, how it was earned, the strategy, the figures.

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
    #: ``--strategy auto``: how the schedule spent its budget (``schedule`` in JSON, :mod:`pomsat.runners.solve.auto`)
    schedule: dict[str, Any] = field(default_factory=dict)
    #: the memoryless pass before SAT, when it was considered (``prepass`` in JSON, :mod:`pomsat.runners.solve.prepass`)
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
