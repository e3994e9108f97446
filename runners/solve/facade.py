"""The one door to solving: :func:`answer` takes a request and returns the result, built whole.

Callers — the command line's ``pomsat solve``, the keyword API :func:`pomsat.solve`, a suite's
task — build a :class:`~pomsat.runners.solve.request.SolveRequest` and call :func:`answer`. It
picks the search (:func:`pomsat.runners.solve.search.solve`: the request's classes in order) or,
for ``--strategy auto``, the schedule (:func:`pomsat.runners.solve.auto.solve_auto`: explicit
algorithm and SAT searches across the cores), and returns what they built; nothing is patched
afterwards (the certificate, ``memory_minimal``, the race and schedule records are the
builders' own).

Checking the options in the caller's words (``--minimize`` against ``minimize=``) stays with
the caller; here is only the dispatch and the defaults the two paths share.

>>> from pomsat.compiler.load import load_model
>>> r = answer(load_model("examples/paper-m2.yaml"), SolveRequest())
>>> r.answer, r.complete
('no-strategy', True)
"""

from __future__ import annotations

from typing import Callable

from pomsat.compiler.model import Pomdp
from pomsat.runners.process.executor import Cancel
from pomsat.runners.solve.auto import AUTO_MAX_MEMORY, solve_auto
from pomsat.runners.solve.request import SolveRequest, SolveResult
from pomsat.runners.solve.search import solve
from pomsat.runners.solvers.registry import Registry

__all__ = ["answer", "SolveRequest", "SolveResult"]


def answer(pomdp: Pomdp, req: SolveRequest, *, auto: bool = False, max_memory: int | None = None,
           minimize: bool | float = False, started: float | None = None, registry: Registry | None = None,
           progress: Callable[[str], None] | None = None, cancel: Cancel | None = None) -> SolveResult:
    """Solve ``pomdp`` as ``req`` asks; with ``auto``, by the ``--strategy auto`` schedule.

    ``auto``: the schedule picks the classes, encodings and bounds itself (``req``'s are ignored);
    ``max_memory`` is then its largest memory size (default
    :data:`~pomsat.runners.solve.auto.AUTO_MAX_MEMORY`), ``minimize`` how long it narrows after
    the first answer, ``started`` the ``time.monotonic()`` its budget counts from. Without
    ``auto`` those three must be left as they are and ``req.classes`` are searched in order;
    ``cancel`` (another thread's token) stops that search.
    """
    if auto and pomdp.acceptance is not None:  # Büchi, co-Büchi, safety: their own fixed schedule
        from pomsat.runners.solve.objective import solve_objective  # noqa: PLC0415 - only for an objective

        return solve_objective(pomdp, req, max_memory=AUTO_MAX_MEMORY if max_memory is None else max_memory,
                               started=started, progress=progress)
    if auto:
        return solve_auto(pomdp, req, max_memory=AUTO_MAX_MEMORY if max_memory is None else max_memory,
                          registry=registry, progress=progress, minimize=minimize, started=started)
    if minimize is not False or max_memory is not None or started is not None:
        raise ValueError("max_memory, minimize and started are for the auto schedule")
    return solve(pomdp, req, registry, progress, cancel)
