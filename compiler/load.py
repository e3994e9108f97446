"""One entry point from a file name or family spec to a validated :class:`Pomdp`.

Readers are chosen by extension; ``FAMILY:PRESET`` strings go to the generators in
:mod:`pomsat.compiler.families`. ``targets``/``avoid`` are state specs (see :mod:`pomsat.compiler.targets`).
"""

from __future__ import annotations

import contextlib
import gc
import os
from typing import Callable, Iterator, Sequence

from pomsat.compiler.errors import ModelError, UsageError
from pomsat.compiler.model import Pomdp

Reader = Callable[[str, Sequence[str], Sequence[str]], Pomdp]


def _readers() -> dict[str, Reader]:
    from pomsat.compiler.formats import cassandra, drn, jani, native, prism  # noqa: PLC0415  (loaded on first use: keeps the import light and the module graph acyclic)

    return {
        ".yaml": native.read,
        ".yml": native.read,
        ".json": native.read,
        ".drn": drn.read,
        ".pomdp": cassandra.read,
        ".prism": prism.read,
        ".nm": prism.read,
        ".jani": jani.read,
    }


@contextlib.contextmanager
def paused_gc() -> Iterator[None]:
    """No cyclic garbage collection inside: building a model makes millions of small tuples and
    dicts and no cycles, and each collection walks all of them (half of a big model's load time).

    >>> with paused_gc():
    ...     gc.isenabled()
    False
    """
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def load_model(source: str, targets: Sequence[str] = (), avoid: Sequence[str] = (), *,
               constants: str | None = None, prop: str | None = None, objective: str | None = None) -> Pomdp:
    """Read a model file or generate a family instance, applying target/avoid specs.

    ``constants`` (``"N=6,RADIUS=2"``) and ``prop`` (``'Pmax=? [F "goal"]'``) are PRISM's: the
    undefined constants of the file and the property whose sets are the target and avoid states.
    ``objective`` (``"GF goal & G !bad"``, compiler/objective.py) replaces the targets; a
    generalized Büchi objective comes back as its product with a counter.

    >>> load_model("corridor:5").num_states > 0
    True
    >>> load_model("corridor:5", objective="GF goal").acceptance.kind
    'buchi'
    """
    if prop is not None and objective is None and os.path.splitext(str(source))[1].lower() in (".prism", ".nm"):
        from pomsat.compiler.objective import parse  # noqa: PLC0415  (loaded on first use: keeps the import light and the module graph acyclic)

        try:  # Pmax=? [GF "goal"]: an infinite-play property is an objective; F and U stay Storm's
            if parse(prop, "--prop").kind != "reach":
                objective, prop = prop, None
        except UsageError:
            pass  # not in the fragment: Storm reads it (an expression, a formula of the file)
    if objective is not None:
        from pomsat.compiler.objective import degeneralize, parse, spec  # noqa: PLC0415  (loaded on first use: keeps the import light and the module graph acyclic)

        try:
            parse(objective)  # syntax errors name the option, before any file is read
        except UsageError:
            pass  # perhaps only without the model's names (GF Goal): the parse with them decides
        if targets:
            raise UsageError("--objective and --target cannot be given together (write the target in the objective: F a)")
        if prop is not None:
            raise UsageError("--objective and --prop cannot be given together (give the property to --objective)")
        with paused_gc():
            return degeneralize(_load_model(str(source), [spec(objective)], avoid, constants, None))
    with paused_gc():  # a target spec objective:FORMULA (a suite's) may be generalized Büchi too
        from pomsat.compiler.objective import degeneralize  # noqa: PLC0415  (loaded on first use: keeps the import light and the module graph acyclic)

        return degeneralize(_load_model(str(source), targets, avoid, constants, prop))


def _load_model(source: str, targets: Sequence[str], avoid: Sequence[str], constants: str | None,
                prop: str | None) -> Pomdp:
    ext = os.path.splitext(source)[1].lower()
    if (constants or prop is not None) and ext not in (".prism", ".nm"):
        raise UsageError(f"{source}: --const and --prop apply to PRISM models (.prism, .nm) only")
    if os.path.exists(source):
        reader = _readers().get(ext)
        if reader is None:
            raise ModelError(
                f"unknown model format {ext or '(no extension)'!r}; expected one of "
                + ", ".join(sorted(_readers())),
                source,
            )
        if ext in (".prism", ".nm"):
            from pomsat.compiler.formats import prism  # noqa: PLC0415  (loaded on first use: keeps the import light and the module graph acyclic)

            return prism.read(source, targets, avoid, constants=constants, prop=prop)
        return reader(source, targets, avoid)
    family, sep, preset = source.partition(":")
    if sep:
        from pomsat.compiler.families import generate_spec  # noqa: PLC0415  (loaded on first use: keeps the import light and the module graph acyclic)

        return generate_spec(family, preset, targets=targets, avoid=avoid)
    raise UsageError(f"{source}: no such file, and not a family spec FAMILY:PRESET")
