"""Test helper: compile an instance to a real DIMACS file and solve it in-process with PySAT.

In-process solving keeps the property tests fast (thousands of tiny instances); the file that
is solved is the one pomsat writes, read back through the strict checker, so the DIMACS path is
tested too. The subprocess path (real solver binaries) has its own tests.
"""

from __future__ import annotations

from pathlib import Path

from pysat.solvers import Minisat22

from pomsat.compiler.cnfcheck import check_model, iter_clauses, strict_check
from pomsat.compiler.compile import compile_to_file, preprocess_for
from pomsat.compiler.decode import decode
from pomsat.compiler.encodings import NEEDS_K
from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy.classes import Strategy, StrategyClass
from pomsat.compiler.strategy.verify import verify


def sat_answer(pomdp: Pomdp, cls: StrategyClass, encoding: str, tmp: Path, *, k: int | None = None,
               preprocess: bool = True, symmetry: bool = True,
               phase: bool = False) -> tuple[bool, bool, Strategy | None]:
    """(satisfiable, complete, decoded strategy) at ``k`` (default: the completeness bound).

    ``phase=True`` makes the solver try every variable true first, as kissat does by default: a
    variable no clause constrains then comes out true (minisat's default makes it false), which is
    how a decoder that reads unconstrained variables gets caught."""
    pre = preprocess_for(pomdp, encoding, preprocess)
    if pre.initial_losing:
        return False, True, None
    if encoding in NEEDS_K and k is None:
        k = pre.complete_k(cls.memory)
    cnf = tmp / f"{encoding}-{cls.label()}.cnf"
    comp = compile_to_file(pomdp, cls, encoding, k if encoding in NEEDS_K else None, cnf, pre=pre, symmetry=symmetry)
    nvars, nclauses = strict_check(cnf)
    assert (nvars, nclauses) == (comp.num_vars, comp.num_clauses)
    with Minisat22(bootstrap_with=[list(c) for c in iter_clauses(cnf)]) as solver:
        if phase:
            solver.set_phases(list(range(1, nvars + 1)))
        if not solver.solve():
            return False, comp.info.complete, None
        model = solver.get_model()
    assert check_model(cnf, model) is None
    return True, comp.info.complete, decode(comp.symmap, pomdp, model)


def winning_by_sat(pomdp: Pomdp, cls: StrategyClass, encoding: str, tmp: Path, **kw) -> bool:
    """True iff SAT, in which case the decoded strategy must verify; UNSAT must be complete."""
    sat, complete, strat = sat_answer(pomdp, cls, encoding, tmp, **kw)
    if sat:
        assert strat is not None
        verdict = verify(pomdp, strat)
        assert verdict.ok, f"{encoding} {cls.label()}: decoded strategy does not win: {verdict.reason}"
        return True
    assert complete
    return False
