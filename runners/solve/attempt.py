"""One attempt: compile → solve → decode → verify, for one strategy class and one path bound k.

``pomsat solve`` (:mod:`pomsat.runners.solve.search`, once per memory size and k), ``pomsat instances``
(once per instance, the solver run possibly shared by instances with the same CNF) and
``pomsat compile`` (the compile step alone) all go through :func:`attempt` and the steps of
:class:`Attempt`, so "a SAT answer counts only after the model satisfies the CNF and the decoded
strategy passes the independent verifier" and "UNSAT is a proof only for a complete encoding" are
written once.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

from pomsat.compiler.compile import Compiled, compile_to_file
from pomsat.compiler.decode import decode
from pomsat.compiler.encodings import NEEDS_K
from pomsat.compiler.model import Pomdp
from pomsat.compiler.preprocess import Preprocessed
from pomsat.compiler.result import ANSWER_UNKNOWN, NO_STRATEGY, SAT, UNSAT, WINNING
from pomsat.compiler.strategy.shrink import shrink, shrink_budget
from pomsat.compiler.strategy.classes import Strategy, StrategyClass
from pomsat.compiler.strategy.verify import Verdict, verify
from pomsat.runners.process.executor import Cancel, Limits
from pomsat.runners.solvers.proof_check import ProofCheck, check_proof_file
from pomsat.runners.solvers.registry import SolverEntry
from pomsat.runners.solvers.run import SolverResult, run_solver


def fixed_k(k: int | str | None, encoding: str, pre: Preprocessed, memory: int) -> int | None:
    """The one k of a single instance: None for an encoding without k, the completeness bound for auto."""
    if encoding not in NEEDS_K:
        return None
    return pre.complete_k(memory) if k in (None, "auto") else int(k)


@dataclass
class Attempt:
    """What one (class, encoding, k) gave: the compiled instance, the solver run, the strategy."""

    cls: StrategyClass
    encoding: str
    k: int | None
    compiled: Compiled
    run: SolverResult | None = None
    #: the decoded strategy (shrunk if asked) and the verifier's verdict on it, after a SAT run
    strategy: Strategy | None = None
    verdict: Verdict | None = None
    verify_s: float = 0.0
    #: the independent checker's verdict on the solver's UNSAT proof (``--certify``)
    proof_check: ProofCheck | None = None

    @property
    def complete(self) -> bool:
        """UNSAT of this instance proves that no strategy of the class exists."""
        return self.compiled.info.complete

    @property
    def status(self) -> str | None:
        return self.run.status if self.run is not None else None

    @property
    def verified(self) -> bool:
        return self.verdict is not None and self.verdict.ok

    @property
    def answer(self) -> str:
        """``winning`` for a verified strategy, ``no-strategy`` for UNSAT of a complete instance."""
        if self.verified:
            return WINNING
        if self.status == UNSAT and self.complete:
            return NO_STRATEGY
        return ANSWER_UNKNOWN

    @property
    def unverifiable(self) -> bool:
        """The solver's model checked against the CNF but its strategy failed the verifier (a bug)."""
        return self.status == SAT and self.verdict is not None and not self.verdict.ok

    def solve(self, entry: SolverEntry, limits: Limits, workdir: Path, proof: Path | None = None,
              cancel: Cancel | None = None, seek_sat: bool = False) -> SolverResult:
        """Run ``entry`` on the compiled CNF (the model is checked against it by the solver runner).

        ``proof``: ask the solver for a proof there (checked by :meth:`certify`). ``cancel``: a
        token another thread may use to kill the run (:class:`~pomsat.runners.process.executor.Cancelled`).
        ``seek_sat``: the run is expected to be SAT (the entry's ``sat_args``).
        """
        self.run = run_solver(entry, self.compiled.cnf_path, limits, workdir, proof=proof, cancel=cancel,
                              seek_sat=seek_sat)
        return self.run

    def certify(self, proof: Path, limits: Limits | None, workdir: Path) -> ProofCheck | None:
        """Check an UNSAT run's ``proof`` with the independent checker (nothing to check otherwise)."""
        if self.status == UNSAT:
            self.proof_check = check_proof_file(self.compiled.cnf_path, proof, limits, workdir)
        return self.proof_check

    def check(self, pomdp: Pomdp, run: SolverResult | None = None, *, shrink_strategy: bool = False) -> None:
        """Decode a SAT run's model into a strategy and verify it (shrunk and verified again if asked).

        ``run``: a run on the same CNF made elsewhere (its model is decoded with this instance's map).
        """
        if run is not None:
            self.run = run
        if self.run is None or self.run.status != SAT:
            return
        t0 = time.perf_counter()
        strategy = decode(self.compiled.symmap, pomdp, () if self.run.assignment is None else self.run.assignment)
        verdict = verify(pomdp, strategy)
        if verdict.ok and shrink_strategy:
            strategy = shrink(pomdp, strategy, budget_s=shrink_budget(self.run.cpu_s))
            verdict = verify(pomdp, strategy)
        self.strategy, self.verdict = strategy, verdict
        self.verify_s += time.perf_counter() - t0

    def as_dict(self) -> dict[str, Any]:
        """The attempt as a run record lists it (``attempts``)."""
        comp, run = self.compiled, self.run
        out: dict[str, Any] = {
            "memory": self.cls.memory, "k": self.k, "encoding": self.encoding, "status": self.status,
            "complete": self.complete, "variables": comp.num_vars, "clauses": comp.num_clauses,
            "gbd_hash": comp.gbd_hash, "compile_s": round(comp.compile_s, 4),
            "solve_s": round(run.wall_s, 4) if run else None,
            "cpu_s": run.cpu_s if run else None, "peak_rss_mb": run.peak_rss_mb if run else None,
            "containment": run.containment if run else None,
            "memory_source": run.memory_source if run else None,
        }
        if self.verdict is not None:
            out["verified"] = self.verdict.ok
        if self.proof_check is not None:
            out["proof_check"] = self.proof_check.as_dict()
        return out


def attempt(pomdp: Pomdp, cls: StrategyClass, encoding: str, k: int | None, cnf: Path, *,
            pre: Preprocessed, symmetry: bool = True, command_line: Sequence[str] = (),
            entry: SolverEntry | None = None, limits: Limits | None = None, workdir: Path | None = None,
            shrink_strategy: bool = False, stop: Callable[[], bool] | None = None) -> Attempt:
    """Compile ``pomdp`` for ``cls`` into ``cnf``; with a solver ``entry``, solve, decode and verify.

    Without ``entry`` only the compile step runs (``pomsat compile``, ``pomsat instances --no-solve``).
    ``stop``: asked while the clauses stream (a deadline, a cancelled attempt); the compile then
    raises :class:`~pomsat.compiler.errors.Stopped`.
    """
    comp = compile_to_file(pomdp, cls, encoding, k, cnf, pre=pre, symmetry=symmetry, command_line=command_line,
                           stop=stop)
    step = Attempt(cls, encoding, k, comp)
    if entry is not None:
        step.solve(entry, limits or Limits(), workdir or cnf.parent)
        step.check(pomdp, shrink_strategy=shrink_strategy)
    return step
