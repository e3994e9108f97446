"""Writers of a :class:`Pomdp` to pomsat's native YAML/JSON format and to Storm's explicit DRN.

They exist so that generated instances (``pomsat generate``) and converted models can be handed to
other tools and read back by :mod:`compiler.readers`. Both write line by line to a stream, so a
model of 50k states costs memory for one state's row at a time.

Native (docs/interfaces.md): exact probabilities are written as integers or ``"p/q"`` strings, decimals
as numbers; every state's observation is written; states with no row are absorbing (targets and
avoid states). Observation ids are assigned by the reader in order of first appearance over the
states, so a model whose observation ids already follow that order (every generator's does) reads
back with the same fingerprint.

DRN (Storm's explicit format, as ``tests/data/maze.drn``)::

    @type: POMDP / @parameters / @reward_models / @nr_states / @nr_choices / @model
    state 3 {1} goal              # id, {observation id}, labels
    \\taction north
    \\t\\t4 : 9/10

* Labels: ``init`` on the initial states, ``goal`` on the targets, ``avoid`` on avoid states, plus
  any given in ``labels``. Read back with ``--target label:goal --avoid label:avoid``.
* Storm wants every state to have a choice: absorbing states (targets, avoid) get self-loops, one
  per action enabled at their observation elsewhere (Storm needs the same choices per observation),
  or the model's first action if none.
* DRN has no initial distribution, only initial states. A single initial state is labelled
  ``init``; an initial distribution over several states gets an **extra state** (the last id,
  its own observation id ``num_obs``) labelled ``init``, with one action (``init_action``,
  default ``start``) leading to the distribution. Read back, that model has one more state,
  observation and (unless ``init_action`` names an existing action) action, and every path one
  more step.
* Probabilities: exact ones as ``p/q`` (pomsat reads them, and so does Storm's parser as far as we
  know — not checked here, stormpy is not installed), or with ``exact=False`` as decimals (17
  significant digits).
"""

from __future__ import annotations

import json
import os
from contextlib import contextmanager
from fractions import Fraction
from typing import IO, Any, Iterable, Iterator, Mapping

from pomsat.compiler.errors import UsageError
from pomsat.compiler.model import Pomdp, Prob
from pomsat.compiler.text import one_line, token

NATIVE_EXTENSIONS = (".yaml", ".yml", ".json")

Labels = Mapping[str, Iterable[int]]


# -- probabilities ------------------------------------------------------------------------------
def native_probability(p: Prob) -> int | float | str:
    """1 → 1, 1/3 → "1/3", 0.25 (a float) → 0.25."""
    if isinstance(p, Fraction):
        return p.numerator if p.denominator == 1 else f"{p.numerator}/{p.denominator}"
    return float(p)


def _drn_probability(p: Prob, exact: bool) -> str:
    if isinstance(p, Fraction) and exact:
        return str(p.numerator) if p.denominator == 1 else f"{p.numerator}/{p.denominator}"
    return repr(float(p)) if not float(p).is_integer() else str(int(p))


# -- native -------------------------------------------------------------------------------------
def to_native(pomdp: Pomdp, labels: Labels | None = None) -> dict[str, Any]:
    """The native format's dictionary (docs/interfaces.md) of ``pomdp``."""
    sn, an, zn = pomdp.state_names, pomdp.action_names, pomdp.obs_names
    out: dict[str, Any] = {"name": pomdp.name, "states": list(sn), "actions": list(an)}
    out["initial"] = _native_initial(pomdp)
    out["targets"] = [sn[s] for s in sorted(pomdp.targets)]
    out["avoid"] = [sn[s] for s in sorted(pomdp.avoid)]
    out["observations"] = {sn[s]: zn[pomdp.obs[s]] for s in range(pomdp.num_states)}
    if labels:
        out["labels"] = {name: [sn[s] for s in sorted(set(ids))] for name, ids in labels.items()}
    out["transitions"] = {sn[s]: _native_row(pomdp, s) for s in range(pomdp.num_states) if pomdp.trans[s]}
    return out


def _native_initial(pomdp: Pomdp) -> str | dict[str, int | float | str]:
    sn = pomdp.state_names
    if len(pomdp.initial) == 1:
        return sn[pomdp.initial[0][0]]
    return {sn[s]: native_probability(p) for s, p in pomdp.initial}


def _native_row(pomdp: Pomdp, s: int) -> dict[str, dict[str, int | float | str]]:
    sn, an = pomdp.state_names, pomdp.action_names
    return {an[a]: {sn[t]: native_probability(p) for t, p in succ} for a, succ in sorted(pomdp.trans[s].items())}


def write_native(pomdp: Pomdp, path: str | os.PathLike[str], labels: Labels | None = None) -> None:
    """Write ``pomdp`` as native YAML (``.yaml``/``.yml``) or JSON (``.json``), streaming."""
    ext = os.path.splitext(str(path))[1].lower()
    if ext not in NATIVE_EXTENSIONS:
        raise UsageError(f"{path}: a native model file ends in {', '.join(NATIVE_EXTENSIONS)}")
    with open(path, "w", encoding="utf-8") as out:
        if ext == ".json":
            _stream_json(pomdp, out, labels)
        else:
            _stream_yaml(pomdp, out, labels)


def _q(text: str) -> str:
    # a JSON string is a valid YAML double-quoted scalar, so one quoting serves both formats
    return json.dumps(text, ensure_ascii=False)


def _flow(value: Any) -> str:
    """A JSON rendering (also YAML flow style) of a row: names and "p/q" strings quoted."""
    return json.dumps(value, ensure_ascii=False, separators=(", ", ": "))


def _stream_yaml(pomdp: Pomdp, out: IO[str], labels: Labels | None) -> None:
    sn, zn = pomdp.state_names, pomdp.obs_names
    out.write(f"name: {_q(pomdp.name)}\n")
    out.write("states:\n")
    for name in sn:
        out.write(f"- {_q(name)}\n")
    out.write(f"actions: {_flow(list(pomdp.action_names))}\n")
    out.write(f"initial: {_flow(_native_initial(pomdp))}\n")
    out.write(f"targets: {_flow([sn[s] for s in sorted(pomdp.targets)])}\n")
    out.write(f"avoid: {_flow([sn[s] for s in sorted(pomdp.avoid)])}\n")
    out.write("observations:\n")
    for s in range(pomdp.num_states):
        out.write(f"  {_q(sn[s])}: {_q(zn[pomdp.obs[s]])}\n")
    if labels:
        out.write("labels:\n")
        for name, ids in labels.items():
            out.write(f"  {_q(name)}: {_flow([sn[s] for s in sorted(set(ids))])}\n")
    out.write("transitions:\n")
    for s in range(pomdp.num_states):
        if pomdp.trans[s]:
            out.write(f"  {_q(sn[s])}: {_flow(_native_row(pomdp, s))}\n")


def _stream_json(pomdp: Pomdp, out: IO[str], labels: Labels | None) -> None:
    sn, zn = pomdp.state_names, pomdp.obs_names
    out.write("{\n")
    out.write(f'"name": {_q(pomdp.name)},\n')
    out.write('"states": [\n' + ",\n".join(_q(n) for n in sn) + "\n],\n")
    out.write(f'"actions": {_flow(list(pomdp.action_names))},\n')
    out.write(f'"initial": {_flow(_native_initial(pomdp))},\n')
    out.write(f'"targets": {_flow([sn[s] for s in sorted(pomdp.targets)])},\n')
    out.write(f'"avoid": {_flow([sn[s] for s in sorted(pomdp.avoid)])},\n')
    out.write('"observations": {\n')
    out.write(",\n".join(f"{_q(sn[s])}: {_q(zn[pomdp.obs[s]])}" for s in range(pomdp.num_states)))
    out.write("\n},\n")
    if labels:
        rows = [f"{_q(name)}: {_flow([sn[s] for s in sorted(set(ids))])}" for name, ids in labels.items()]
        out.write('"labels": {\n' + ",\n".join(rows) + "\n},\n")
    out.write('"transitions": {\n')
    first = True
    for s in range(pomdp.num_states):
        if pomdp.trans[s]:
            out.write(("" if first else ",\n") + f"{_q(sn[s])}: {_flow(_native_row(pomdp, s))}")
            first = False
    out.write("\n}\n}\n")


# -- DRN ----------------------------------------------------------------------------------------
def _drn_label(name: str) -> str:
    return name if name and all(c.isalnum() or c == "_" for c in name) else _q(name)


def _drn_action(name: str) -> str:
    """An action name as DRN's ``action NAME`` line takes it: one word, or refused (no quoting)."""
    if not name or name[0] == "[" or any(c.isspace() or not c.isprintable() for c in name):
        raise UsageError(f"action {one_line(token(name))} cannot be written to DRN "
                         "(an action name there is one word of printable characters)")
    return name


@contextmanager
def _opened(target: str | os.PathLike[str] | IO[str]) -> Iterator[IO[str]]:
    if hasattr(target, "write"):
        yield target  # type: ignore[misc]
    else:
        with open(target, "w", encoding="utf-8") as out:  # type: ignore[arg-type]
            yield out


def write_drn(
    pomdp: Pomdp,
    path_or_stream: str | os.PathLike[str] | IO[str],
    labels: Labels | None = None,
    *,
    exact: bool = True,
    init_action: str = "start",
) -> None:
    """Write ``pomdp`` in Storm's explicit DRN format (see the module docstring), streaming."""
    n = pomdp.num_states
    extra_init = len(pomdp.initial) > 1
    state_labels: dict[int, list[str]] = {}

    def tag(ids: Iterable[int], label: str) -> None:
        for s in sorted(set(ids)):
            state_labels.setdefault(s, [])
            if label not in state_labels[s]:
                state_labels[s].append(label)

    tag([n] if extra_init else pomdp.initial_support(), "init")
    tag(pomdp.targets, "goal")
    tag(pomdp.avoid, "avoid")
    for name, ids in (labels or {}).items():
        tag(ids, name)

    obs_enabled = pomdp.obs_enabled()
    loops = {z: acts or (0,) for z, acts in enumerate(obs_enabled)}
    choices = sum(len(pomdp.trans[s]) or len(loops[pomdp.obs[s]]) for s in range(n)) + (1 if extra_init else 0)
    an = [_drn_action(name) for name in pomdp.action_names]  # refused before the file is opened
    _drn_action(init_action)
    with _opened(path_or_stream) as out:
        out.write("// Exported by pomsat\n")
        out.write(f"// Model: {one_line(pomdp.name)}\n")
        out.write("@type: POMDP\n@parameters\n\n@reward_models\n\n")
        out.write(f"@nr_states\n{n + (1 if extra_init else 0)}\n@nr_choices\n{choices}\n@model\n")
        for s in range(n):
            names = " ".join(_drn_label(l) for l in state_labels.get(s, ()))
            out.write(f"state {s} {{{pomdp.obs[s]}}} {names}".rstrip() + "\n")
            row = pomdp.trans[s]
            if row:
                for a, succ in sorted(row.items()):
                    out.write(f"\taction {an[a]}\n")
                    for t, p in succ:
                        out.write(f"\t\t{t} : {_drn_probability(p, exact)}\n")
            else:
                for a in loops[pomdp.obs[s]]:
                    out.write(f"\taction {an[a]}\n\t\t{s} : 1\n")
        if extra_init:
            out.write(f"state {n} {{{pomdp.num_obs}}} init\n\taction {init_action}\n")
            for t, p in pomdp.initial:
                out.write(f"\t\t{t} : {_drn_probability(p, exact)}\n")
