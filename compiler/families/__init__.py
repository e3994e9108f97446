"""The paper's benchmark families as generators: ``escape:5``, ``rocksample:RS4``, ``hallway:HW3``.

Each family is one module with a parameter dataclass, ``PRESETS`` (the paper's instance names) and
``generate(params, targets=(), avoid=())``. :func:`generate_spec` is what ``FAMILY:PRESET`` model
sources resolve to (:func:`compiler.load.load_model`); ``targets``/``avoid`` are state specs
(:mod:`compiler.targets`) that replace the family's own goal / losing states, selecting by the
labels ``goal``, ``avoid``, ``init`` (and family ones such as ``caught``, ``trap``), by
observation name, or by state name.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any, Sequence

from pomsat.compiler.errors import UsageError
from pomsat.compiler.families import (avoid, comb, corridor, escape, evade, hallway, intercept, obstacle, refuel,
                                      rocks, rocksample)
from pomsat.compiler.model import Pomdp

#: family name -> module with PRESETS, ALIASES and generate(params, targets, avoid)
FAMILIES: dict[str, ModuleType] = {
    "avoid": avoid,
    "comb": comb,
    "corridor": corridor,
    "escape": escape,
    "evade": evade,
    "hallway": hallway,
    "intercept": intercept,
    "obstacle": obstacle,
    "refuel": refuel,
    "rocks": rocks,
    "rocksample": rocksample,
}


def family(name: str) -> ModuleType:
    """The module of family ``name`` (case-insensitive); UsageError listing the known ones."""
    module = FAMILIES.get(name.strip().lower())
    if module is None:
        raise UsageError(f"unknown model family {name!r} (known families: {', '.join(sorted(FAMILIES))})")
    return module


def preset_names(name: str) -> list[str]:
    """The paper's instance names of family ``name``, in order."""
    return list(family(name).PRESETS)


def params_for(name: str, preset: str) -> Any:
    """The parameters of ``preset`` (``Escape5`` or ``5``; case-insensitive)."""
    module = family(name)
    key = preset.strip()
    by_lower = {p.lower(): p for p in module.PRESETS}
    canonical = module.ALIASES.get(key) or by_lower.get(key.lower())
    if canonical is None:
        known = ", ".join(list(module.PRESETS) + list(module.ALIASES))
        raise UsageError(f"unknown preset {preset!r} of family {name!r} (known presets: {known})")
    return module.PRESETS[canonical]


def generate_spec(
    family_name: str, preset: str, targets: Sequence[str] = (), avoid: Sequence[str] = ()
) -> Pomdp:
    """Generate ``FAMILY:PRESET``; target/avoid specs, if given, replace the family's own."""
    module = family(family_name)
    params = params_for(family_name, preset)
    return module.generate(params, tuple(targets or ()), tuple(avoid or ()))
