"""The search behind ``pomsat solve``: memory sizes, path bounds, solver calls, verification.

For each memory size μ (one, or 1..max for ``--memory auto``) and each k of the schedule
(one fixed k; or for ``--k auto`` doubling from the initial states' distance up to the
completeness bound; the rank encoding needs no k) the instance is compiled, solved by the named
solver under the remaining time, and

* SAT: the model is checked against the CNF (by the solver runner), decoded, verified by the
  independent verifier, shrunk, verified again → ``winning``;
* UNSAT: a proof of "no strategy with μ memory states" only when the instance is complete;
  otherwise the next k;
* anything else: ``unknown`` for this μ, with the solver's status as the reason.

Nothing is printed here; the result is the JSON object of docs/interfaces.md (plus ``attempts``).
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from pomsat.compiler.compile import compile_to_file, preprocess_for
from pomsat.compiler.decode import decode
from pomsat.compiler.encodings import NEEDS_K
from pomsat.compiler.model import Pomdp
from pomsat.compiler.preprocess import preprocess
from pomsat.compiler.result import (ANSWER_UNKNOWN, ERROR, NO_STRATEGY, PREPROCESS, SAT, TRIVIAL, UNSAT,
                                    WINNING)
from pomsat.compiler.shrink import shrink
from pomsat.compiler.strategy import StrategyClass
from pomsat.compiler.verify import verify
from pomsat.runners.executor import Limits
from pomsat.runners.registry import Registry, load_registry
from pomsat.runners.solver_run import run_solver


@dataclass
class SolveRequest:
    kind: str = "memoryless"
    memories: list[int] = field(default_factory=lambda: [1])
    controller: str = "obs"
    deterministic: bool = False
    k: int | str = "auto"
    encoding: str = "layered"
    solver: str = "kissat"
    time_limit: float | None = None
    mem_limit_mb: int | None = None
    preprocess: bool = True
    symmetry: bool = True
    workdir: Path | None = None
    shrink: bool = True
    solvers_file: str | None = None
    command_line: list[str] = field(default_factory=list)

    def cls_for(self, memory: int) -> StrategyClass:
        if self.kind == "memoryless":
            return StrategyClass("memoryless", 1, "obs", self.deterministic)
        return StrategyClass("fsc", memory, self.controller, self.deterministic)  # type: ignore[arg-type]


def k_schedule(k: int | str, encoding: str, k0: int, k_complete: int) -> list[int | None]:
    """The path bounds to try, in order."""
    if encoding not in NEEDS_K:
        return [None]
    if k != "auto":
        return [int(k)]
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
          progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    registry = registry or load_registry(req.solvers_file)
    entry = registry.get(req.solver)
    say = progress or (lambda _msg: None)
    clock = _Clock(req.time_limit)
    times = {"compile_s": 0.0, "solve_s": 0.0, "verify_s": 0.0}
    attempts: list[dict[str, Any]] = []
    result: dict[str, Any] = {
        "answer": ANSWER_UNKNOWN, "complete": False, "class": req.cls_for(req.memories[0]).as_dict(),
        "k": None, "encoding": req.encoding,
        "solver": {"name": entry.name, "version": None}, "verified": False,
        "cnf": {"variables": 0, "clauses": 0}, "times": times, "strategy": None,
        "status": None, "reason": "", "model": {"name": pomdp.name, "states": pomdp.num_states,
                                                "fingerprint": pomdp.fingerprint()},
        "attempts": attempts,
    }
    t0 = time.perf_counter()
    pre = preprocess_for(pomdp, req.encoding, req.preprocess)
    schedule_pre = pre if pre.enabled else preprocess(pomdp, enabled=True)
    times["compile_s"] += time.perf_counter() - t0
    if pre.enabled and pre.initial_losing:
        names = ", ".join(pomdp.state_names[s] for s in pre.initial_losing)
        result.update(answer=NO_STRATEGY, complete=True, status=PREPROCESS,
                      reason=f"initial state(s) {names} cannot win even with full observation "
                             "(outside the MDP almost-sure winning region): no strategy of any class")
        return result
    init_dist = [schedule_pre.dist[s] for s in pomdp.initial_support() if s not in pomdp.targets]
    if not init_dist:
        cls0 = req.cls_for(req.memories[0])
        strat = _trivial_strategy(pomdp, cls0)
        verdict = verify(pomdp, strat)
        result.update(answer=WINNING if verdict.ok else ANSWER_UNKNOWN, complete=verdict.ok, verified=verdict.ok,
                      status=TRIVIAL, reason="every initial state is a target", strategy=strat.to_named(pomdp))
        return result
    # first k of the --k auto schedule: the initial states' distance (outside W: no shorter k helps)
    k0 = min(max(init_dist), max(1, sum(schedule_pre.kept)))

    with tempfile.TemporaryDirectory(prefix="pomsat-") as tmp:
        workdir = Path(req.workdir) if req.workdir else Path(tmp)
        workdir.mkdir(parents=True, exist_ok=True)
        proven_below = True  # every smaller memory size was proven to have no strategy
        unknown_reason = ""
        for mu in req.memories:
            cls = req.cls_for(mu)
            result["class"] = cls.as_dict()
            outcome = ANSWER_UNKNOWN
            for k in k_schedule(req.k, req.encoding, k0, pre.complete_k(mu)):
                left = clock.remaining()
                if left is not None and left <= 0:
                    unknown_reason = "time limit reached"
                    break
                stem = f"{pomdp.name}-{cls.label()}-{req.encoding}" + (f"-k{k}" if k is not None else "")
                cnf = workdir / (_safe(stem) + ".cnf")
                say(f"compiling {cls.label()} {req.encoding} k={k}")
                comp = compile_to_file(pomdp, cls, req.encoding, k, cnf, pre=pre, symmetry=req.symmetry,
                                       command_line=req.command_line)
                times["compile_s"] += comp.compile_s
                result["cnf"] = {"variables": comp.num_vars, "clauses": comp.num_clauses, "gbd_hash": comp.gbd_hash}
                result["k"] = k
                say(f"solving {comp.num_vars} variables, {comp.num_clauses} clauses with {entry.name}")
                limits = Limits(time_s=left, mem_mb=req.mem_limit_mb)
                run = run_solver(entry, cnf, limits, workdir)
                times["solve_s"] += run.wall_s
                result["solver"]["version"] = run.version
                result["status"] = run.status
                attempt = {"memory": mu, "k": k, "encoding": req.encoding, "status": run.status,
                           "complete": comp.info.complete, "variables": comp.num_vars,
                           "clauses": comp.num_clauses, "gbd_hash": comp.gbd_hash,
                           "compile_s": round(comp.compile_s, 4), "solve_s": round(run.wall_s, 4),
                           "cpu_s": run.cpu_s, "peak_rss_mb": run.peak_rss_mb}
                attempts.append(attempt)
                if run.status == SAT:
                    t1 = time.perf_counter()
                    strat = decode(comp.symmap, pomdp, run.assignment or ())
                    verdict = verify(pomdp, strat)
                    if verdict.ok and req.shrink:
                        strat = shrink(pomdp, strat)
                        verdict = verify(pomdp, strat)
                    times["verify_s"] += time.perf_counter() - t1
                    attempt["verified"] = verdict.ok
                    if verdict.ok:
                        outcome = WINNING
                        result["strategy"] = strat.to_named(pomdp)
                        result["verified"] = True
                        result["reason"] = verdict.reason
                    else:
                        outcome = "error"
                        unknown_reason = f"internal error: decoded strategy failed verification: {verdict.reason}"
                        result["status"] = ERROR
                    break
                if run.status == UNSAT:
                    if comp.info.complete:
                        outcome = NO_STRATEGY
                        break
                    continue
                unknown_reason = f"solver status {run.status}" + (f": {run.message}" if run.message else "")
                break
            if outcome == WINNING:
                result.update(answer=WINNING, complete=True)
                # "smallest" only means something when the search started at one memory state
                result["memory_minimal"] = proven_below if req.memories[0] == 1 else None
                return result
            if outcome != NO_STRATEGY:
                proven_below = False
                if outcome == "error":
                    break
                if clock.remaining() is not None and clock.remaining() <= 0:
                    break
        if proven_below:
            result.update(answer=NO_STRATEGY, complete=True,
                          reason=f"UNSAT at the completeness bound for memory {', '.join(map(str, req.memories))}")
        else:
            last_k = attempts[-1]["k"] if attempts else None
            result.update(answer=ANSWER_UNKNOWN, complete=False,
                          reason=unknown_reason or f"UNSAT only up to k={last_k}, below the completeness bound")
        return result


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


def _trivial_strategy(pomdp: Pomdp, cls: StrategyClass):
    from pomsat.compiler.strategy import Strategy

    every = frozenset(range(pomdp.num_actions))
    acts = {(m, z): (every if cls.paper_controller else frozenset(a[:1]))
            for m in range(cls.memory) for z, a in enumerate(pomdp.obs_enabled()) if a}
    upd = {(m, z, a): frozenset({0}) for m in range(cls.memory) for z in range(pomdp.num_obs)
           for a in range(pomdp.num_actions)} if cls.memory > 1 else {}
    return Strategy(cls, acts, upd)
