"""Writers of a :class:`Pomdp` to pomsat's native YAML/JSON format, Storm's explicit DRN and
Cassandra's ``.pomdp`` (see :func:`write_cassandra`).

They exist so that generated instances (``pomsat generate``) and converted models can be handed to
other tools and read back by :mod:`pomsat.compiler.formats`. Both write line by line to a stream, so a
model of 50k states costs memory for one state's row at a time.

Every probability is written exactly, or the writer refuses: read back, the file gives
the same values (``1e-400`` stays 1/10^400, 1 - 10^-300 stays itself).

Native (docs/interfaces.md): exact probabilities are written as integers or ``"p/q"`` strings, decimals
as numbers, all their digits (``0.25``, ``1e-400``); every state's observation is written; states with no row are absorbing (targets and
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
* Probabilities: exact ones as ``p/q``, decimals with all their digits; with ``exact=False``
  every probability that has a finite decimal expansion as that decimal, the others (``1/3``)
  still as ``p/q`` — a decimal would round them. Storm reads both (``stormpy.build_model_from_drn``
  takes ``1/3``; checked in tests/test_exact_io.py when stormpy is installed).
"""

from __future__ import annotations

import json
import math
import os
from contextlib import contextmanager
from fractions import Fraction
from typing import IO, Any, Iterable, Iterator, Mapping

from pomsat.compiler.errors import UsageError
from pomsat.compiler.model import ExactDecimal, Pomdp, Prob, decimal_text, finite_decimal
from pomsat.compiler.text import one_line, token

NATIVE_EXTENSIONS = (".yaml", ".yml", ".json")

Labels = Mapping[str, Iterable[int]]


# -- probabilities ------------------------------------------------------------------------------
def native_probability(p: Prob) -> int | float | str:
    """1 → 1, 1/3 → "1/3", a decimal → its exact text ("0.25", "1e-400"); a float (a model built
    in code) → itself.

    >>> native_probability(Fraction(1, 3)), native_probability(ExactDecimal("1e-400"))
    ('1/3', '1e-400')
    """
    if isinstance(p, ExactDecimal):
        return str(p)
    if isinstance(p, Fraction):
        return p.numerator if p.denominator == 1 else f"{p.numerator}/{p.denominator}"
    return float(p)


def number_literal(p: Prob) -> str:
    """A probability as it stands in a file, exactly: ``1``, ``1/3``, ``0.25``, ``1e-400``.

    A decimal with all its digits (Python's float style: the shortest text of the exact value); a
    float (a model built in code without the builder) by its ``repr``, which reads back as the
    same decimal.

    >>> number_literal(Fraction(1)), number_literal(Fraction(2, 6)), number_literal(ExactDecimal("2.5E-3"))
    ('1', '1/3', '0.0025')
    """
    if isinstance(p, ExactDecimal):
        return str(p)
    if isinstance(p, Fraction):
        return str(p.numerator) if p.denominator == 1 else f"{p.numerator}/{p.denominator}"
    f = float(p)
    return str(int(f)) if f.is_integer() else repr(f)


def decimal_literal(p: Prob) -> str | None:
    """``p`` as a decimal with every digit (``1/4`` → ``0.25``, 1/10^400 → ``1e-400``), or None
    when it has no finite decimal expansion (``1/3``).

    >>> decimal_literal(Fraction(1, 4)), decimal_literal(Fraction(1, 3)), decimal_literal(Fraction(1))
    ('0.25', None, '1')
    """
    if isinstance(p, Fraction) and not isinstance(p, ExactDecimal):
        if p.denominator == 1:
            return str(p.numerator)
        return decimal_text(p.numerator, p.denominator) if finite_decimal(p) else None
    return number_literal(p)


def _drn_probability(p: Prob, exact: bool) -> str:
    if exact:
        return number_literal(p)
    return decimal_literal(p) or number_literal(p)  # no finite decimal: p/q, which Storm reads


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
    """A JSON rendering (also YAML flow style) of a list of names."""
    return json.dumps(value, ensure_ascii=False, separators=(", ", ": "))


def _flow_number(p: Prob) -> str:
    """A probability in a JSON/YAML flow row: an integer or a decimal as a number (every digit:
    the readers take a decimal from its text, exactly), ``"p/q"`` quoted."""
    text = number_literal(p)
    return _q(text) if "/" in text else text


def _flow_dist(pairs: Iterable[tuple[int, Prob]], names: tuple[str, ...]) -> str:
    return "{" + ", ".join(f"{_q(names[t])}: {_flow_number(p)}" for t, p in pairs) + "}"


def _flow_initial(pomdp: Pomdp) -> str:
    if len(pomdp.initial) == 1:
        return _q(pomdp.state_names[pomdp.initial[0][0]])
    return _flow_dist(pomdp.initial, pomdp.state_names)


def _flow_row(pomdp: Pomdp, s: int) -> str:
    an, sn = pomdp.action_names, pomdp.state_names
    return "{" + ", ".join(f"{_q(an[a])}: {_flow_dist(succ, sn)}" for a, succ in sorted(pomdp.trans[s].items())) + "}"


def _stream_yaml(pomdp: Pomdp, out: IO[str], labels: Labels | None) -> None:
    sn, zn = pomdp.state_names, pomdp.obs_names
    out.write(f"name: {_q(pomdp.name)}\n")
    out.write("states:\n")
    for name in sn:
        out.write(f"- {_q(name)}\n")
    out.write(f"actions: {_flow(list(pomdp.action_names))}\n")
    out.write(f"initial: {_flow_initial(pomdp)}\n")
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
            out.write(f"  {_q(sn[s])}: {_flow_row(pomdp, s)}\n")


def _stream_json(pomdp: Pomdp, out: IO[str], labels: Labels | None) -> None:
    sn, zn = pomdp.state_names, pomdp.obs_names
    out.write("{\n")
    out.write(f'"name": {_q(pomdp.name)},\n')
    out.write('"states": [\n' + ",\n".join(_q(n) for n in sn) + "\n],\n")
    out.write(f'"actions": {_flow(list(pomdp.action_names))},\n')
    out.write(f'"initial": {_flow_initial(pomdp)},\n')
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
            out.write(("" if first else ",\n") + f"{_q(sn[s])}: {_flow_row(pomdp, s)}")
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


def cassandra_row(values: list[Prob]) -> list[str]:
    """A distribution as Cassandra decimals that pomsat's reader turns back into exactly ``values``.

    Finite decimals are written with all their digits. A row with a value that has none (``1/3``)
    is written as ``c * n_i`` for ``values = n_i / D`` and ``c = floor(10^k / D) / 10^k``: finite
    decimals that sum to within ``10^-20`` of 1, and the reader, which divides a decimal row by its
    sum (it is within the tolerance), gets ``n_i / D`` back — exactly.

    >>> cassandra_row([Fraction(1, 4), Fraction(3, 4)])
    ['0.25', '0.75']
    >>> from pomsat.compiler.formats.cassandra import _normalizer
    >>> row = cassandra_row([Fraction(1, 3), Fraction(2, 3)])
    >>> read = [ExactDecimal(x) for x in row]
    >>> [x * _normalizer(dict(enumerate(read))) for x in read] == [Fraction(1, 3), Fraction(2, 3)]
    True
    """
    exact = [decimal_literal(p) for p in values]
    if all(x is not None for x in exact):
        return exact  # type: ignore[return-value]
    fracs = [Fraction(p) for p in values]
    den = 1
    for f in fracs:
        den = den * f.denominator // math.gcd(den, f.denominator)
    k = len(str(den)) + 20
    unit = 10 ** k // den
    return [decimal_text(f.numerator * (den // f.denominator) * unit, 10 ** k) if f else "0" for f in fracs]


def _fresh_name(taken: Iterable[str], stem: str) -> str:
    names = set(taken)
    name, i = stem, 1
    while name in names or name in _CASSANDRA_RESERVED:
        name, i = f"{stem}{i}", i + 1
    return name


def write_cassandra(pomdp: Pomdp, path_or_stream: str | os.PathLike[str] | IO[str]) -> None:
    """Write ``pomdp`` in Cassandra's ``.pomdp`` format (pomdp-solve's grammar), streaming.

    pomsat's observations are deterministic, so every ``O`` entry is 1 on the state's observation.
    The format enables every action in every state and has no targets: targets, avoid states and
    actions a state does not enable get self-loops (which change no almost-sure answer: a
    strategy never needs them), and the target and avoid states are listed in comments; read the
    file back with ``--target states:...`` as the header says. Names that the grammar does not take
    (``x=1&y=2``, ``(s, m)``) are replaced by numbers, with the original names in comments.

    **The start.** pomdp-solve's agent starts before any observation (pomsat's Cassandra reader
    gives the start states the observation ``start``), pomsat's sees its initial state's
    observation. So unless the model starts in one state whose observation no other state has, the
    file gets a **fresh initial state** (``init``, or the next number) from which every action leads
    to the initial distribution: the agent's first move is forced to mean nothing, then it observes
    as pomsat's agent does, and every almost-sure answer stays (see docs/interfaces.md).

    **Probabilities** are decimals (the format has no fractions), exact: every digit of a
    finite decimal; a row with a value like ``1/3`` is scaled (:func:`cassandra_row`) so that the
    reader gets the exact value back. A row that sums to 1 only within the decimal tolerance is
    refused (the reader would divide it by its sum: other values).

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
    first = pomdp.initial[0][0]
    fresh = len(pomdp.initial) > 1 or sum(1 for z in pomdp.obs if z == pomdp.obs[first]) > 1
    fresh_ref = (_fresh_name(sn, "init") if states else str(n)) if fresh else None

    def check_sum(pairs: Iterable[tuple[int, Prob]], where: tuple[int, int] | None) -> None:
        values = [p for _, p in pairs]
        if all(type(p) is Fraction for p in values):
            return  # exact: the builder checked that they sum to exactly 1
        total = sum(map(Fraction, values), Fraction(0))
        if total != 1:
            what = ("the initial distribution" if where is None else
                    f"the distribution of state {one_line(sn[where[0]])!r}, action {one_line(an[where[1]])!r}")
            off = total - 1
            raise UsageError(f"{what} sums to 1 {'+' if off > 0 else '-'} {float(abs(off)):.3g}, not exactly 1 "
                             "(decimals within the tolerance); "
                             "pomsat's Cassandra reader would divide it by its sum (other probabilities): "
                             "write the model as .yaml, .json or .drn instead")

    if not all(type(p) is Fraction for p in pomdp.trans.prob_values):  # else every row is exact
        for s in range(n):  # before the file is opened
            for a, succ in pomdp.trans[s].items():
                check_sum(succ, (s, a))
    if fresh:
        check_sum(pomdp.initial, None)

    texts: dict[tuple[int, ...], list[str]] = {}  # rows repeat the model's probability objects: one text each

    def row_text(pairs: Iterable[tuple[int, Prob]]) -> list[tuple[int, str]]:
        pairs = list(pairs)
        values = [p for _, p in pairs]
        key = tuple(map(id, values))  # the objects live in the model's table while it is written
        text = texts.get(key)
        if text is None:
            text = texts[key] = cassandra_row(values)
        return list(zip((t for t, _ in pairs), text))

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
        if fresh_ref is not None:
            out.write(f"# fresh initial state: {fresh_ref} (every action leads to the initial distribution, "
                      "so the first observation is the initial state's, as in the model)\n")
        out.write("discount: 1.0\nvalues: reward\n")
        all_states = s_ref + ([fresh_ref] if fresh_ref is not None else [])
        out.write(f"states: {' '.join(all_states) if states else len(all_states)}\n")
        out.write(f"actions: {' '.join(actions) if actions else len(an)}\n")
        out.write(f"observations: {' '.join(observations) if observations else len(zn)}\n")
        out.write(f"start: {fresh_ref if fresh_ref is not None else s_ref[first]}\n")
        for s in range(n):
            row = pomdp.trans[s]
            for a in range(len(an)):
                if a in row:
                    for t, text in row_text(row[a]):
                        out.write(f"T: {a_ref[a]} : {s_ref[s]} : {s_ref[t]} {text}\n")
                else:
                    out.write(f"T: {a_ref[a]} : {s_ref[s]} : {s_ref[s]} 1\n")
        if fresh_ref is not None:
            for t, text in row_text(pomdp.initial):
                out.write(f"T: * : {fresh_ref} : {s_ref[t]} {text}\n")
        for s in range(n):
            out.write(f"O: * : {s_ref[s]} : {z_ref[pomdp.obs[s]]} 1\n")
        if fresh_ref is not None:  # never entered; pomdp-solve wants every state's O row
            out.write(f"O: * : {fresh_ref} : {z_ref[pomdp.obs[first]]} 1\n")
