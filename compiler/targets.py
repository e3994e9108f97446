"""State specs for ``--target SPEC`` and ``--avoid SPEC`` (docs/interfaces.md), for every reader.

Formats without targets (DRN, Cassandra, PRISM) need a way to name the goal; formats with targets
(native) may have them overridden. The accepted forms:

``label:NAME``
    the states carrying label NAME (DRN labels, native ``labels:``);
``!label:NAME``
    the states *not* carrying label NAME;
``obs:NAME``
    the states whose observation is NAME;
``states:a,b``
    the named states (a reader may let one name stand for several states: Cassandra's reader
    maps an original state to all its observation copies).

Several specs of one kind (``--target`` repeated) select the union of their states.
When any ``--target`` spec is given it **replaces** the model's own targets, and ``--avoid`` specs
likewise replace the model's own avoid set: readers add their own sets only when no spec of that
kind is given (see :func:`replaces`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Literal, Mapping, Sequence

from pomsat.compiler.errors import ModelError, UsageError
from pomsat.compiler.model import PomdpBuilder

SpecKind = Literal["label", "not-label", "obs", "states"]

FORMS = "label:NAME, !label:NAME, obs:NAME or states:a,b"

_PREFIXES: tuple[tuple[str, SpecKind], ...] = (
    ("!label:", "not-label"),
    ("label:", "label"),
    ("obs:", "obs"),
    ("states:", "states"),
)

#: How many known names an error message lists before eliding the rest.
_SHOWN = 12


@dataclass(frozen=True)
class StateSpec:
    """One parsed spec: its kind, the names it mentions, and the text the user wrote."""

    kind: SpecKind
    names: tuple[str, ...]
    text: str


def parse_spec(text: str) -> StateSpec:
    """``label:goal`` → StateSpec("label", ("goal",)); UsageError on any other form."""
    raw = str(text).strip()
    for prefix, kind in _PREFIXES:
        if raw.startswith(prefix):
            rest = raw[len(prefix):].strip()
            if kind == "states":
                names = tuple(n.strip() for n in rest.split(","))
                if not rest or any(not n for n in names):
                    break
            else:
                if not rest:
                    break
                names = (rest,)
            return StateSpec(kind, names, raw)
    raise UsageError(f"bad state spec {str(text)!r}: expected {FORMS}")


def replaces(specs: Sequence[str] | None) -> bool:
    """True when specs are given, so that the model's own set of that kind must be ignored."""
    return bool(specs)


def _known(names: Iterable[str]) -> str:
    listed = sorted(names)
    if not listed:
        return "none"
    shown = ", ".join(listed[:_SHOWN])
    return shown + (f", ... ({len(listed)} in all)" if len(listed) > _SHOWN else "")


def select(
    spec: StateSpec,
    option: str,
    state_names: Sequence[str],
    labels: Mapping[str, set[str]] | None,
    obs_of: Mapping[str, str] | None,
    path: str | None,
    aliases: Mapping[str, Iterable[str]] | None = None,
) -> set[str]:
    """The state names ``spec`` selects (non-empty, or a ModelError naming the spec)."""
    where = f"{option} {spec.text}"
    if spec.kind in ("label", "not-label"):
        name = spec.names[0]
        if not labels or name not in labels:
            raise ModelError(f"{where}: unknown label {name!r} (labels in the model: {_known(labels or ())})", path)
        chosen = set(labels[name])
        if spec.kind == "not-label":
            chosen = set(state_names) - chosen
    elif spec.kind == "obs":
        name = spec.names[0]
        if obs_of is None:
            raise ModelError(f"{where}: this model has no observations to select by", path)
        chosen = {s for s, z in obs_of.items() if z == name}
        if not chosen:
            raise ModelError(
                f"{where}: unknown observation {name!r} (observations in the model: {_known(set(obs_of.values()))})",
                path,
            )
    else:
        known = set(state_names)
        chosen = set()
        for name in spec.names:
            if aliases is not None and name in aliases:
                chosen.update(aliases[name])
            elif name in known:
                chosen.add(name)
            else:
                pool = set(aliases) if aliases is not None else known
                raise ModelError(f"{where}: unknown state {name!r} (states in the model: {_known(pool)})", path)
    if not chosen:
        raise ModelError(f"{where} selects no state", path)
    return chosen


def apply_specs(
    builder: PomdpBuilder,
    targets: Sequence[str] | None,
    avoid: Sequence[str] | None,
    labels: Mapping[str, set[str]] | None,
    obs_of: Mapping[str, str] | None,
    path: str | None,
    *,
    aliases: Mapping[str, Iterable[str]] | None = None,
) -> tuple[set[str], set[str]]:
    """Add the states selected by ``targets`` and ``avoid`` specs to ``builder``.

    ``labels`` maps a label to the state names carrying it, ``obs_of`` a state name to its
    observation name (None: the format has none of that kind); ``aliases`` lets ``states:NAME``
    name several builder states. The builder must already know every state. Returns the selected
    (target, avoid) state names so a reader can check its own entries against them.
    Call before ``builder.build()``; the caller skips the model's own targets/avoid when
    :func:`replaces` says so. A target spec ``objective:FORMULA`` (what ``--objective`` becomes,
    compiler/objective.py) replaces the targets by the objective's sets.
    """
    from pomsat.compiler import objective  # noqa: PLC0415  (loaded on first use: keeps the import light and the module graph acyclic)

    goals = [t for t in targets or () if str(t).startswith(objective.SPEC_PREFIX)]
    if goals:
        if len(goals) != len(targets or ()):
            raise UsageError("--objective and --target cannot be given together (write the target in the objective: F a)")
        avoid_names: set[str] = set()
        for spec in (parse_spec(a) for a in avoid or ()):
            avoid_names |= select(spec, "--avoid", builder.state_names(), labels, obs_of, path, aliases)
        names = builder.state_names()

        def spec_states(text: str) -> set[str]:
            return select(parse_spec(text), "--objective", names, labels, obs_of, path, aliases)

        return objective.apply(builder, goals[0][len(objective.SPEC_PREFIX):], avoid_names, labels, obs_of, path,
                               aliases, spec_states)
    parsed_t = [parse_spec(t) for t in targets or ()]
    parsed_a = [parse_spec(a) for a in avoid or ()]
    names = builder.state_names()
    chosen_t: set[str] = set()
    chosen_a: set[str] = set()
    for spec in parsed_t:
        chosen_t |= select(spec, "--target", names, labels, obs_of, path, aliases)
    for spec in parsed_a:
        chosen_a |= select(spec, "--avoid", names, labels, obs_of, path, aliases)
    for s in sorted(chosen_t):
        builder.add_target(s)
    for s in sorted(chosen_a):
        builder.add_avoid(s)
    return chosen_t, chosen_a
