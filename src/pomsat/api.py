"""The keyword API behind ``pomsat.solve``: the command line's options as arguments, a typed result.

:func:`solve` is ``pomsat solve`` without the command line: it loads the model (a path, a family
spec or a :class:`~pomsat.compiler.model.Pomdp` already built), parses the class options with
:meth:`StrategyClass.from_options <pomsat.compiler.strategy.classes.StrategyClass.from_options>` and runs
:func:`pomsat.runners.solve.facade.answer` (the one door the command line uses too); the
:class:`~pomsat.runners.solve.request.SolveResult` it returns is what ``pomsat solve --json`` prints
(:meth:`~pomsat.runners.solve.request.SolveResult.to_json`).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable, Sequence

from pomsat.compiler.errors import UsageError
from pomsat.compiler.load import load_model
from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.runners.solve.facade import SolveRequest, SolveResult, answer


def solve(model: Pomdp | str | os.PathLike[str], strategy: str | None = None, memory: int | str | None = None, *,
          controller: str = "obs", deterministic: bool = False, max_memory: int | None = None, k: int | str = "auto",
          encoding: str | None = None, solver: str = "kissat", time_limit: float | None = None,
          mem_limit_mb: int | None = None, preprocess: bool = True, symmetry: bool = True, shrink: bool = True,
          targets: Sequence[str] = (), avoid: Sequence[str] = (), workdir: str | os.PathLike[str] | None = None,
          solvers_file: str | None = None, progress: Callable[[str], None] | None = None,
          certify: bool = False, minimize: bool | float = False, prepass: bool = True,
          objective: str | None = None) -> SolveResult:
    """Search for a verified winning strategy of the asked class, or prove that none exists.

    ``model``: a :class:`Pomdp`, a model file or a family spec (``escape:5``; ``targets`` and
    ``avoid`` specs apply to files and specs). ``strategy``/``memory``/``controller``/
    ``deterministic``/``max_memory``: the class, as ``--strategy``, ``--memory N|auto`` etc.
    (``memory`` alone means ``fsc``; ``max_memory`` defaults to 4, and to 32 for
    ``strategy="auto"``, the command line's default schedule of :mod:`pomsat.runners.solve.auto`).
    ``minimize`` (``strategy="auto"`` only): ``--minimize`` (True) or ``--minimize-time S`` (S);
    by default the auto schedule narrows the memory for at most twice what its first answer took.
    ``prepass=False``: ``--no-prepass`` (no memoryless search before a μ-memory one, runners/solve/prepass.py).
    ``objective``: ``--objective`` (``"GF goal & G !bad"``, docs/semantics.md "Objectives"; for a
    model file or spec); ``encoding`` defaults to layered, and to rank for GF/FG/G objectives.
    The other arguments are ``pomsat solve``'s options.
    Bad arguments raise :class:`~pomsat.compiler.errors.UsageError`.

    >>> import pomsat
    >>> pomsat.solve("examples/paper-m2.yaml").answer      # the paper's M2: no strategy of any class
    'no-strategy'
    >>> fork = pomsat.from_dict({                           # remember the side seen, then turn that way
    ...     "states": ["s0", "L", "R", "ML", "MR", "G", "X"], "actions": ["a", "b"], "initial": "s0",
    ...     "targets": ["G"], "avoid": ["X"],
    ...     "observations": {"s0": "start", "L": "left", "R": "right", "ML": "mid", "MR": "mid",
    ...                      "G": "goal", "X": "crash"},
    ...     "transitions": {"s0": {"a": {"L": "1/2", "R": "1/2"}}, "L": {"a": {"ML": 1}}, "R": {"a": {"MR": 1}},
    ...                     "ML": {"a": {"G": 1}, "b": {"X": 1}}, "MR": {"a": {"X": 1}, "b": {"G": 1}}}})
    >>> r = pomsat.solve(fork)                              # memoryless: none, and UNSAT is a proof
    >>> r.answer, r.complete, r.status
    ('no-strategy', True, 'UNSAT')
    >>> r = pomsat.solve(fork, memory="auto")               # fsc with 1, 2, ... memory states
    >>> r.answer, r.verified, r.strategy_class.memory, r.memory_minimal
    ('winning', True, 2, True)
    >>> pomsat.verify(fork, r.strategy).ok
    True
    >>> sorted(r.times), r.k, r.cnf["variables"] > 0, r.to_json().splitlines()[1]
    (['compile_s', 'solve_s', 'verify_s'], 3, True, '  "answer": "winning",')
    >>> pomsat.solve(fork, certify=True).as_dict()["certified"]   # UNSAT with a checked DRAT proof
    True
    >>> r = pomsat.solve(fork, "auto")                      # the command line's default schedule
    >>> r.answer, r.strategy_class.memory, r.schedule["first_answer_by"]   # the belief-support witness
    ('winning', 2, 'explicit')
    >>> r = pomsat.solve(fork, "auto", minimize=True)       # and memoryless proven insufficient
    >>> r.answer, r.strategy_class.memory, r.memory_minimal
    ('winning', 2, True)
    >>> tiger = "tests/data/revealing_ltl-tiger.pomdp"     # Büchi: the done state forever, never dead
    >>> pomsat.solve(tiger, "auto", objective="GFp0 & G!p1").answer
    'winning'
    """
    pomdp = model if isinstance(model, Pomdp) else load_model(os.fspath(model), targets=targets, avoid=avoid,
                                                              objective=objective)
    if encoding is None:
        encoding = "rank" if pomdp.acceptance is not None else "layered"
    auto = strategy == "auto"
    if auto and (memory is not None or controller != "obs" or deterministic):
        raise UsageError("strategy auto takes no memory, controller or deterministic")
    if minimize is not False and not auto:
        raise UsageError("minimize is for strategy auto (memory='auto' already reports the smallest memory size)")
    classes = (StrategyClass(),) if auto else StrategyClass.from_options(
        strategy, memory, controller, deterministic, max_memory=4 if max_memory is None else max_memory)
    request = SolveRequest(classes=classes, k=k, encoding=encoding, solver=solver, time_limit=time_limit,
                           mem_limit_mb=mem_limit_mb, preprocess=preprocess and not certify, symmetry=symmetry,
                           workdir=Path(workdir) if workdir is not None else None, shrink=shrink,
                           solvers_file=solvers_file, command_line=["pomsat.solve"], certify=certify,
                           prepass=prepass)
    if auto:
        return answer(pomdp, request, auto=True, max_memory=max_memory, minimize=minimize, progress=progress)
    return answer(pomdp, request, progress=progress)
