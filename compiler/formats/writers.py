"""Writers of a :class:`Pomdp` to pomsat's native YAML/JSON format, Storm's explicit DRN and
Cassandra's ``.pomdp`` (see :func:`write_cassandra`).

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


# -- Cassandra ----------------------------------------------------------------------------------
_CASSANDRA_RESERVED = frozenset(("discount", "values", "states", "actions", "observations", "start", "include",
                                 "exclude", "uniform", "identity", "reset", "reward", "cost", "T", "O", "R"))


def _cassandra_names(names: tuple[str, ...]) -> list[str] | None:
    """The names themselves when pomdp-solve's grammar takes them all (a letter, then letters,
    digits, ``_`` or ``-``; no keyword), else None: the file then numbers them."""
    ok = all(n and n[0].isascii() and n[0].isalpha() and all(c.isascii() and (c.isalnum() or c in "_-") for c in n)
             and n not in _CASSANDRA_RESERVED for n in names)
    return list(names) if ok and len(set(names)) == len(names) else None


def write_cassandra(pomdp: Pomdp, path_or_stream: str | os.PathLike[str] | IO[str]) -> None:
    """Write ``pomdp`` in Cassandra's ``.pomdp`` format (pomdp-solve's grammar), streaming.

    pomsat's observations are deterministic, so every ``O`` entry is 1 on the state's observation.
    The format enables every action in every state and has no targets: targets, avoid states and
    actions a state does not enable get self-loops (which change no almost-sure answer: a
    strategy never needs them), and the target and avoid states are listed in comments; read the
    file back with ``--target states:...`` as the header says. Names that the grammar does not take
    (``x=1&y=2``, ``(s, m)``) are replaced by numbers, with the original names in comments.
    Probabilities are decimals (the format has no fractions), 17 significant digits.

    >>> import io
    >>> from pomsat.compiler.load import load_model
    >>> out = io.StringIO()
    >>> write_cassandra(load_model("corridor:5"), out)
    >>> "observations:" in out.getvalue() and "O: * :" in out.getvalue()
    True
    """
    n, sn, an, zn = pomdp.num_states, pomdp.state_names, pomdp.action_names, pomdp.obs_names
    states, actions, observations = _cassandra_names(sn), _cassandra_names(an), _cassandra_names(zn)
    s_ref = states or [str(i) for i in range(n)]
    a_ref = actions or [str(i) for i in range(len(an))]
    z_ref = observations or [str(i) for i in range(len(zn))]

    def decimal(p: Prob) -> str:
        return str(int(p)) if float(p).is_integer() else repr(float(p))

    with _opened(path_or_stream) as out:
        out.write("# Exported by pomsat (Cassandra .pomdp, observations deterministic)\n")
        out.write(f"# Model: {one_line(pomdp.name)}\n")
        for what, refs in (("targets", sorted(pomdp.targets)), ("avoid", sorted(pomdp.avoid))):
            if refs:
                out.write(f"# {what} (absorbing): --{'target' if what == 'targets' else 'avoid'} states:"
                          + ",".join(s_ref[s] for s in refs) + "\n")
        for kind, table, ok in (("state", sn, states), ("action", an, actions), ("observation", zn, observations)):
            if ok is None:
                for i, name in enumerate(table):
                    out.write(f"# {kind} {i} = {one_line(name)}\n")
        out.write("discount: 1.0\nvalues: reward\n")
        out.write(f"states: {' '.join(states) if states else n}\n")
        out.write(f"actions: {' '.join(actions) if actions else len(an)}\n")
        out.write(f"observations: {' '.join(observations) if observations else len(zn)}\n")
        if len(pomdp.initial) == 1:
            out.write(f"start: {s_ref[pomdp.initial[0][0]]}\n")
        else:
            dist = dict(pomdp.initial)
            out.write("start: " + " ".join(decimal(dist.get(s, 0)) for s in range(n)) + "\n")
        for s in range(n):
            row = pomdp.trans[s]
            for a in range(len(an)):
                if a in row:
                    for t, p in row[a]:
                        out.write(f"T: {a_ref[a]} : {s_ref[s]} : {s_ref[t]} {decimal(p)}\n")
                else:
                    out.write(f"T: {a_ref[a]} : {s_ref[s]} : {s_ref[s]} 1\n")
        for s in range(n):
            out.write(f"O: * : {s_ref[s]} : {z_ref[pomdp.obs[s]]} 1\n")
