"""The paper's benchmark families as generators: ``escape:5``, ``rocksample:RS4``, ``hallway:HW3``.

Each family is one module with a parameter dataclass, ``PRESETS`` (the paper's instance names),
``SIZE`` (the parameter that grows an instance) and ``generate(params, targets=(), avoid=())``.
:func:`generate_spec` is what ``FAMILY:PRESET`` model sources resolve to
(:func:`pomsat.compiler.load.load_model`); ``targets``/``avoid`` are state specs
(:mod:`pomsat.compiler.targets`) that replace the family's own goal / losing states, selecting by
the labels ``goal``, ``avoid``, ``init`` (and family ones such as ``caught``, ``trap``), by
observation name, or by state name.
"""

from __future__ import annotations

import dataclasses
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


def size_field(name: str) -> str:
    """The size parameter of family ``name`` that grows its instances (what calibration walks).

    >>> size_field("hallway"), size_field("rocksample")
    ('free_cells', 'rocks')
    """
    return str(family(name).SIZE)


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


def _value(text: str, like: Any, where: str) -> Any:
    if isinstance(like, bool) or not isinstance(like, int):
        return text
    try:
        return int(text)
    except ValueError:
        raise UsageError(f"{where}: expected a whole number, got {text!r}") from None


def parse_params(name: str, text: str, seed: int | None = None) -> Any:
    """The parameter object of ``PARAMS`` in ``FAMILY:PARAMS``: a preset (``HW3``), a preset with
    fields changed (``HW3,stairs=1``) or every field (``size=7``); ``seed`` sets the ``seed`` field
    of a family with randomness (a family without one accepts only 0).

    >>> parse_params("escape", "size=7")
    EscapeParams(size=7)
    >>> parse_params("hallway", "HW1,stairs=1", 5).seed
    5
    >>> parse_params("escape", "Escape4,size=6")
    EscapeParams(size=6)
    """
    spec = f"{name}:{text}"
    parts = [p.strip() for p in text.split(",") if p.strip()]
    if not parts:
        raise UsageError(f"{spec}: expected FAMILY:PARAMS (e.g. hallway:HW3 or escape:size=7)")
    module = family(name)
    base = None if "=" in parts[0] else params_for(name, parts.pop(0))
    example = base if base is not None else next(iter(module.PRESETS.values()))
    params_cls = type(example)
    fields = {f.name for f in dataclasses.fields(params_cls)}
    changes: dict[str, Any] = {}
    for part in parts:
        key, eq, value = part.partition("=")
        if not eq or key not in fields:
            raise UsageError(f"{spec}: {part!r} is not FIELD=VALUE with a field of {name} ({', '.join(fields)})")
        changes[key] = _value(value, getattr(example, key), f"{spec}: {key}")
    if seed is not None:
        if "seed" in fields:
            changes["seed"] = seed
        elif seed != 0:
            raise UsageError(f"{spec}: family {name} has no randomness; only --seed 0 is accepted")
    try:
        return dataclasses.replace(base, **changes) if base is not None else params_cls(**changes)
    except (TypeError, ValueError) as exc:
        raise UsageError(f"{spec}: {exc}") from None


def generate_spec(
    family_name: str, preset: str, targets: Sequence[str] = (), avoid: Sequence[str] = ()
) -> Pomdp:
    """Generate ``FAMILY:PARAMS`` (:func:`parse_params`); target/avoid specs, if given, replace the
    family's own. Parameters the family's layout cannot realise are a UsageError.

    >>> generate_spec("escape", "size=3").num_states
    84
    """
    module = family(family_name)
    params = parse_params(family_name, preset)
    try:
        return module.generate(params, tuple(targets or ()), tuple(avoid or ()))
    except ValueError as exc:
        raise UsageError(f"{family_name}:{preset}: {exc}") from None
