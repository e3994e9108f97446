"""What every way of solving writes the same way: the attempts entry of a step stopped midway, why
it stopped, and the file stem of one bound's CNF and solver output.

Shared by :mod:`pomsat.runners.solve.search` (the four ways of the SAT search) and
:mod:`pomsat.runners.solve.traps` (the traps engine), so that neither imports the other.

>>> halted_record(StrategyClass(), "layered", 3, "compile", False, 1.25)["status"]
'TIMEOUT'
>>> halt_reason(None)
'time limit reached'
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from pomsat.compiler.model import Pomdp
from pomsat.compiler.result import TIMEOUT
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.compiler.text import file_stem

if TYPE_CHECKING:
    from pomsat.runners.process.executor import Cancel


def halt_reason(cancel: Cancel | None) -> str:
    """Why a search stopped before an answer: the caller's cancel, or the time limit."""
    return "cancelled by the caller" if cancel is not None and cancel.cancelled else "time limit reached"


def halted_record(cls: StrategyClass, encoding: str, k: int | None, where: str, cancelled: bool,
                  elapsed: float | None) -> dict[str, Any]:
    """The attempts entry of a step stopped by the deadline or a cancel (no status of its own)."""
    return {"memory": cls.memory, "k": k, "encoding": encoding, "status": None if cancelled else TIMEOUT,
            "complete": None, "stopped": where, "cancelled": cancelled,
            f"{where}_s": round(elapsed, 4) if elapsed is not None else None}


def run_stem(pomdp: Pomdp, cls: StrategyClass, encoding: str, k: int | None) -> str:
    """The file stem of one bound's files (``STEM.cnf``, ``STEM.run``, ``STEM.drat``)."""
    return safe_name(f"{pomdp.name}-{cls.label()}-{encoding}" + (f"-k{k}" if k is not None else ""))


def safe_name(name: str) -> str:
    """A file name part: a long model name gives a short stem and a hash (:func:`pomsat.compiler.text.file_stem`)."""
    return file_stem(name)
