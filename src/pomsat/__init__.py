"""pomsat: almost-sure reachability in POMDPs with small strategies, by compilation to SAT.

The public API, as one import name::

    from pomsat import load_model, solve, verify

* :func:`load_model` reads a model file or generates a family instance; :func:`from_dict` builds
  one in code from the native format's data;
* :func:`solve` searches for a winning strategy of a class (:class:`StrategyClass`) and returns a
  :class:`SolveResult` (``answer``, ``strategy``, ``complete``, ``times``, ``k``, ``cnf``, ...;
  ``to_json()`` is what ``pomsat solve --json`` prints);
* :func:`verify` checks a :class:`Strategy` independently; :func:`read_strategy` and
  :func:`write_strategy` are strategy files; :func:`explicit` is the belief-support algorithm;
* :mod:`pomsat.compiler.result` holds the words results are written in (answers, statuses, verdicts).

Below it, :mod:`pomsat.compiler` is the pure half (parse, encode, stream, decode, verify — it
never starts a process) and :mod:`pomsat.runners` the impure half (solvers, limits, files,
clusters, the command line). The names here are imported on first use, so that ``import pomsat``
(and every child process pomsat starts) stays cheap.

>>> import pomsat
>>> m = pomsat.from_dict({"states": ["s0", "G"], "actions": ["go"], "initial": "s0", "targets": ["G"],
...                       "transitions": {"s0": {"go": {"s0": "1/2", "G": "1/2"}}}})
>>> result = pomsat.solve(m)
>>> result.answer, result.verified, result.strategy.cls
('winning', True, StrategyClass(kind='memoryless', memory=1, controller='obs', deterministic=False))
"""

from __future__ import annotations

import importlib
from typing import Any

from pomsat.compiler import __version__

#: public name -> the module that defines it
_EXPORTS = {
    "load_model": "pomsat.compiler.load",
    "from_dict": "pomsat.compiler.formats.native",
    "Pomdp": "pomsat.compiler.model",
    "StrategyClass": "pomsat.compiler.strategy.classes",
    "Strategy": "pomsat.compiler.strategy.classes",
    "verify": "pomsat.compiler.strategy.verify",
    "Verdict": "pomsat.compiler.strategy.verify",
    "explicit": "pomsat.compiler.explicit",
    "read_strategy": "pomsat.compiler.strategy.files",
    "write_strategy": "pomsat.compiler.strategy.files",
    "PomsatError": "pomsat.compiler.errors",
    "ModelError": "pomsat.compiler.errors",
    "UsageError": "pomsat.compiler.errors",
    "solve": "pomsat.api",
    "SolveRequest": "pomsat.runners.solve.request",
    "SolveResult": "pomsat.runners.solve.request",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'pomsat' has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
