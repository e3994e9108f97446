"""Each soundness correction of docs/encodings.md matters: without it the paper's clause set answers
wrongly on a model built here (and with it, the answer agrees with the explicit algorithm)."""

from __future__ import annotations

from pathlib import Path

from pysat.solvers import Minisat22

from pomsat.compiler.cnfcheck import iter_clauses
from pomsat.compiler.dimacs import ClauseCounter, DimacsWriter
from pomsat.compiler.encodings.paper import PaperEncoding
from pomsat.compiler.explicit import explicit
from pomsat.compiler.model import Pomdp
from pomsat.compiler.formats.native import from_dict
from pomsat.compiler.preprocess import preprocess
from pomsat.compiler.strategy.classes import StrategyClass
from oracle import leaky_target

CLASS = StrategyClass("memoryless")


def satisfiable(pomdp: Pomdp, tmp: Path, ablate: frozenset[int] = frozenset()) -> bool:
    pre = preprocess(pomdp, enabled=False)
    enc = PaperEncoding(pomdp, CLASS, pre, k=pre.complete_k(1), ablate=ablate)
    counter = ClauseCounter()
    enc.emit(counter)
    path = tmp / f"ablate{''.join(map(str, sorted(ablate)))}.cnf"
    writer = DimacsWriter(path, enc.pool.top, counter.clauses)
    enc.emit(writer)
    writer.close()
    with Minisat22(bootstrap_with=[list(c) for c in iter_clauses(path)]) as s:
        return s.solve()


def m2() -> Pomdp:
    return from_dict({"states": ["s0", "L", "G"], "actions": ["go"], "initial": "s0", "targets": ["G"],
                      "transitions": {"s0": {"go": {"s0": "1/3", "L": "1/3", "G": "1/3"}}, "L": {"go": {"L": 1}}}})


def test_correction_1_p0_false_for_non_targets(tmp_path: Path) -> None:
    pomdp = m2()
    assert not explicit(pomdp).winning
    assert not satisfiable(pomdp, tmp_path)
    assert satisfiable(pomdp, tmp_path, frozenset({1})), "without correction 1, M2 is wrongly 'winning'"


def test_correction_2_nothing_propagates_out_of_targets(tmp_path: Path) -> None:
    pomdp = leaky_target()  # G has a move into a trap in the source model
    assert explicit(pomdp).winning  # reaching G ends the play
    assert satisfiable(pomdp, tmp_path)
    assert not satisfiable(pomdp, tmp_path, frozenset({2})), "without correction 2, a won play is lost after G"


def test_correction_3_every_initial_state_is_reachable(tmp_path: Path) -> None:
    pomdp = from_dict({"states": ["s0", "s1", "L", "G"], "actions": ["go"], "initial": {"s0": "1/2", "s1": "1/2"},
                       "targets": ["G"], "transitions": {"s0": {"go": {"G": 1}}, "s1": {"go": {"L": 1}},
                                                         "L": {"go": {"L": 1}}}})
    assert not explicit(pomdp).winning
    assert not satisfiable(pomdp, tmp_path)
    assert satisfiable(pomdp, tmp_path, frozenset({3})), "without correction 3, the second initial state is ignored"
