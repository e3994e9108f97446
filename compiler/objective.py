"""``--objective``: the LTL fragment pomsat decides, parsed into one canonical form.

pomsat's first question was almost-sure reachability (targets, avoid states). Users who model
robots and protocols also ask for infinite-play objectives, written in LTL. This module parses
the fragment pomsat decides exactly, with no automaton library:

=================  =============================================================
``F a``            reach a (today's targets)
``a U b``          reach b, staying in a until then (avoid: neither a nor b)
``G !a`` / ``G a`` safety: never a (a is avoided) / always a
``GF a``           Büchi: a infinitely often
``FG a``           co-Büchi: eventually always a
``φ & G !b``       any of the above with safety conjuncts (b avoided)
``GF a & GF b``    generalized Büchi: a product with a counter over the sets
=================  =============================================================

Atoms are literals: ``a``, ``!a``, ``"a"`` (PRISM labels are quoted), ``label:a``, ``obs:a``,
``states:s1,s2``; a bare name is a label, else an observation, else a state (Cassandra's ``atom N``
lines are the labels ``pN``). ``GFp0 & G!p1`` (no spaces, as pomdps-reveal writes it) parses;
PRISM's wrapper ``Pmax=? [ ... ]``, ``P>=1 [ ... ]`` is stripped.

The canonical form (:class:`Objective`) is what the rest of pomsat sees: a reach literal and a
stay literal (reachability), safety literals (their failures become avoid states), Büchi literals,
co-Büchi literals. The parser is pure: it knows no model; :func:`apply` resolves the atoms
against a model being read and hands the builder its targets, avoid states or acceptance sets.
Errors are :class:`UsageError` naming the option and the position (exit 2).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Callable, Collection, Iterable, Mapping, Sequence

from pomsat.compiler.errors import ModelError, UsageError

#: target spec that carries an objective into the readers (compiler/targets.py hands it here)
SPEC_PREFIX = "objective:"

_OPS = ("GF", "FG", "F", "G", "U")
_PRISM = re.compile(r"^\s*P\s*(max|min)?\s*(=\s*\?|>=\s*1|=\s*1)\s*\[(?P<body>.*)\]\s*$", re.S)
_WORD = re.compile(r"[A-Za-z0-9_.:,=\-|@]+")


@dataclass(frozen=True)
class Lit:
    """An atom or its negation; ``pos`` is its column in the text (0-based) for messages."""

    name: str
    negated: bool = False
    pos: int = field(default=0, compare=False)

    def __str__(self) -> str:
        return ("!" if self.negated else "") + self.name


@dataclass(frozen=True)
class Objective:
    """The canonical form: what must be reached, kept, visited infinitely often.

    >>> o = parse("GFp0 & G!p1")
    >>> o.kind, [str(x) for x in o.buchi], [str(x) for x in o.safe]
    ('buchi', ['p0'], ['!p1'])
    >>> parse("F goal & G !bad").kind, parse("FG safe").kind, parse("G !crash").kind
    ('reach', 'cobuchi', 'safety')
    """

    text: str
    reach: Lit | None = None
    stay: Lit | None = None
    safe: tuple[Lit, ...] = ()
    buchi: tuple[Lit, ...] = ()
    cobuchi: tuple[Lit, ...] = ()
    option: str = field(default="--objective", compare=False)

    def __eq__(self, other: object) -> bool:  # the same objective, however written
        return isinstance(other, Objective) and self.canonical() == other.canonical()

    def __hash__(self) -> int:
        return hash(self.canonical())

    @property
    def kind(self) -> str:
        if self.reach is not None:
            return "reach"
        if self.buchi:
            return "buchi"
        if self.cobuchi:
            return "cobuchi"
        return "safety"

    def literals(self) -> list[Lit]:
        out = [x for x in (self.reach, self.stay) if x is not None]
        return out + list(self.safe) + list(self.buchi) + list(self.cobuchi)

    def canonical(self) -> str:
        """One text per objective: the conjuncts in a fixed order.

        >>> parse("G!b & a U c").canonical()
        'a U c & G !b'
        """
        parts: list[str] = []
        if self.reach is not None:
            parts.append(f"{self.stay} U {self.reach}" if self.stay is not None else f"F {self.reach}")
        parts += [f"GF {x}" for x in self.buchi] + [f"FG {x}" for x in self.cobuchi]
        parts += [f"G {x}" for x in self.safe]
        return " & ".join(parts)


def _error(option: str, text: str, pos: int, what: str) -> UsageError:
    return UsageError(f"{option} {text!r}: at position {pos + 1}: {what}")


def _tokens(body: str, offset: int, option: str, text: str,
            known: Collection[str] | None) -> list[tuple[str, str, int]]:
    """(kind, value, position): kinds op, not, and, lparen, rparen, atom."""
    out: list[tuple[str, str, int]] = []
    i = 0
    while i < len(body):
        c = body[i]
        if c.isspace():
            i += 1
        elif c in "!¬":
            out.append(("not", c, offset + i))
            i += 1
        elif c in "&∧":
            out.append(("and", c, offset + i))
            i += 2 if body[i:i + 2] == "&&" else 1
        elif c == "(":
            out.append(("lparen", c, offset + i))
            i += 1
        elif c == ")":
            out.append(("rparen", c, offset + i))
            i += 1
        elif c == '"':
            end = body.find('"', i + 1)
            if end < 0:
                raise _error(option, text, offset + i, "unterminated quoted name")
            if end == i + 1:
                raise _error(option, text, offset + i, "empty quoted name")
            out.append(("atom", body[i + 1:end], offset + i))
            i = end + 1
        else:
            m = _WORD.match(body, i)
            if not m:
                raise _error(option, text, offset + i, f"unexpected character {c!r} (the fragment has F, G, GF, FG, "
                                                        "U, !, & and parentheses)")
            word, pos = m.group(), offset + i
            i = m.end()
            peeled = False
            while True:
                if known is not None and word in known:
                    out.append(("atom", word, pos))
                    break
                if word in _OPS and not (peeled and len(word) > 1):
                    out.append(("op", word, pos))
                    break
                if word[0] in "FG" and len(word) > 1 and ":" not in word:
                    out.append(("op", word[0], pos))  # GFp0: G F p0, as spot reads it
                    pos += 1
                    word = word[1:]
                    peeled = True
                    continue
                out.append(("atom", word, pos))
                break
    return out


class _Parser:
    def __init__(self, tokens: list[tuple[str, str, int]], option: str, text: str, end: int) -> None:
        self.toks, self.i, self.option, self.text, self.end = tokens, 0, option, text, end

    def peek(self) -> tuple[str, str, int] | None:
        return self.toks[self.i] if self.i < len(self.toks) else None

    def fail(self, what: str, at: tuple[str, str, int] | None = None) -> UsageError:
        tok = at if at is not None else self.peek()
        return _error(self.option, self.text, tok[2] if tok else self.end, what)

    def take(self, kind: str, what: str) -> tuple[str, str, int]:
        tok = self.peek()
        if tok is None or tok[0] != kind:
            found = f"{tok[1]!r}" if tok else "the end"
            raise self.fail(f"expected {what}, found {found}")
        self.i += 1
        return tok

    def atom_like(self, k: int = 0) -> bool:
        """An F, G or U word where a literal may stand, with nothing after it that it could apply
        to (the end, ``&``, ``)``, ``U``): the name of an atom (a state called G)."""
        tok = self.toks[self.i + k] if self.i + k < len(self.toks) else None
        if tok is None or tok[0] != "op":
            return False
        after = self.toks[self.i + k + 1] if self.i + k + 1 < len(self.toks) else None
        return after is None or after[0] in ("and", "rparen") or (after[0] == "op" and after[1] == "U")

    def literal(self) -> Lit:
        tok = self.peek()
        if self.atom_like():
            self.i += 1
            return Lit(tok[1], False, tok[2])  # type: ignore[index]
        if tok is not None and tok[0] == "lparen":
            self.i += 1
            lit = self.literal()
            self.take("rparen", "')'")
            return lit
        negated = False
        while tok is not None and tok[0] == "not":
            negated = not negated
            self.i += 1
            tok = self.peek()
            if self.atom_like():
                self.i += 1
                return Lit(tok[1], negated, tok[2])  # type: ignore[index]
            if tok is not None and tok[0] == "lparen":
                self.i += 1
                inner = self.literal()
                self.take("rparen", "')'")
                return Lit(inner.name, inner.negated != negated, inner.pos)
        atom = self.take("atom", "an atomic proposition (a label, observation or state name)")
        return Lit(atom[1], negated, atom[2])

    def conjunct(self) -> list[tuple[str, tuple[Lit, ...], int]]:
        """One conjunct as (temporal form, literals, position); parentheses group conjunctions."""
        tok = self.peek()
        if tok is None:
            raise self.fail("expected a formula (F a, a U b, G !a, GF a, FG a)")
        if tok[0] == "lparen":
            save = self.i
            self.i += 1
            try:
                inner = self.conjunction()
                self.take("rparen", "')'")
                return inner
            except UsageError:
                self.i = save  # (a) U b: a parenthesised literal
        if tok[0] == "op":
            op = tok[1]
            self.i += 1
            nxt = self.peek()
            if (op in ("F", "G") and nxt is not None and nxt[0] == "op" and nxt[1] in ("F", "G") and nxt[1] != op
                    and not self.atom_like()):
                op += nxt[1]
                self.i += 1
            if op == "U":
                raise self.fail("U needs a literal on its left (a U b)", tok)
            nxt = self.peek()
            if nxt is not None and nxt[0] == "op" and not self.atom_like():
                raise self.fail(f"{op} {nxt[1]} is not in the fragment (F, G, GF, FG of a literal)", nxt)
            return [(op, (self.literal(),), tok[2])]
        left = self.literal()
        nxt = self.peek()
        if nxt is not None and nxt[0] == "op" and nxt[1] == "U":
            self.i += 1
            return [("U", (left, self.literal()), nxt[2])]
        if left.name in ("X", "R", "W", "M") and not left.negated and nxt is not None:
            raise self.fail(f"the operator {left.name} is not in the fragment (F, G, GF, FG, U)",
                            (None, None, left.pos))  # type: ignore[arg-type]
        raise self.fail(f"a bare literal {left} is not an objective (write F {left}, G {left}, GF {left} or FG {left})",
                        (None, None, left.pos))  # type: ignore[arg-type]

    def conjunction(self) -> list[tuple[str, tuple[Lit, ...], int]]:
        out = self.conjunct()
        while self.peek() is not None and self.peek()[0] == "and":  # type: ignore[index]
            self.i += 1
            out += self.conjunct()
        return out


def parse(text: str, option: str = "--objective", known: Collection[str] | None = None) -> Objective:
    """Parse an objective (see the module docstring) into its canonical form.

    ``known`` names the model's atoms, so a name such as ``Goal`` stays one atom (without it,
    leading F and G letters glued to a name are operators: ``GFp0`` is ``G F p0``).

    >>> parse('Pmax=? [GF "goal"]').canonical(), parse("!bad U goal").canonical()
    ('GF goal', '!bad U goal')
    >>> parse("GF a & FG b")
    Traceback (most recent call last):
    ...
    pomsat.compiler.errors.UsageError: --objective 'GF a & FG b': at position 8: GF and FG together (a Rabin or Streett objective) are not in the fragment
    """
    raw = str(text)
    body, offset = raw, 0
    m = _PRISM.match(raw)
    if m:
        body, offset = m.group("body"), m.start("body")
    tokens = _tokens(body, offset, option, raw, known)
    parser = _Parser(tokens, option, raw, len(raw))
    conj = parser.conjunction()
    if parser.peek() is not None:
        raise parser.fail(f"unexpected {parser.peek()[1]!r} (conjuncts are joined by &)")  # type: ignore[index]
    reach: Lit | None = None
    stay: Lit | None = None
    safe: list[Lit] = []
    buchi: list[Lit] = []
    cobuchi: list[Lit] = []
    first: dict[str, int] = {}
    for op, lits, pos in conj:
        if op in ("F", "U"):
            if reach is not None:
                raise _error(option, raw, pos, "two reachability conjuncts (F a & F b) are not in the fragment")
            reach = lits[-1]
            stay = lits[0] if op == "U" else None
            first.setdefault("reach", pos)
        elif op == "G":
            safe.append(lits[0])
        elif op == "GF":
            buchi.append(lits[0])
            first.setdefault("GF", pos)
        else:
            cobuchi.append(lits[0])
            first.setdefault("FG", pos)
    if buchi and cobuchi:
        raise _error(option, raw, max(first["GF"], first["FG"]),
                     "GF and FG together (a Rabin or Streett objective) are not in the fragment")
    if reach is not None and (buchi or cobuchi):
        raise _error(option, raw, max(first["reach"], first.get("GF", first.get("FG", 0))),
                     "reachability with GF or FG is not in the fragment (F a & GF b: write GF b if a is on the way)")
    return Objective(raw, reach, stay, tuple(safe), tuple(buchi), tuple(cobuchi), option)


# -- resolution against a model ------------------------------------------------------------------

def _known(names: Iterable[str]) -> str:
    listed = sorted(set(names))
    shown = ", ".join(listed[:12])
    return (shown + (f", ... ({len(listed)} in all)" if len(listed) > 12 else "")) or "none"


def atom_states(
    lit: Lit,
    objective: Objective,
    state_names: Sequence[str],
    labels: Mapping[str, set[str]] | None,
    obs_of: Mapping[str, str] | None,
    path: str | None,
    aliases: Mapping[str, Iterable[str]] | None = None,
    spec_states: Callable[[str], set[str]] | None = None,
) -> set[str]:
    """The state names where ``lit`` holds (its atom resolved as a label, observation, state;
    ``spec_states`` resolves an atom written as a state spec, ``label:a``, ``obs:a``, ``states:a,b``)."""
    name = lit.name
    where = f"{objective.option} {objective.text!r}"
    if name.startswith(("label:", "obs:", "states:")) and spec_states is not None:
        chosen = spec_states(name)
    elif labels and name in labels:
        chosen = set(labels[name])
    elif obs_of is not None and name in set(obs_of.values()):
        chosen = {s for s, z in obs_of.items() if z == name}
    elif aliases is not None and name in aliases:
        chosen = set(aliases[name])
    elif name in set(state_names):
        chosen = {name}
    else:
        raise ModelError(
            f"{where}: unknown atomic proposition {name!r} at position {lit.pos + 1} (labels: "
            f"{_known(labels or ())}; observations: {_known((obs_of or {}).values())})", path)
    if lit.negated:
        chosen = set(state_names) - chosen
    return chosen


def known_atoms(labels: Mapping[str, set[str]] | None, obs_of: Mapping[str, str] | None,
                state_names: Sequence[str], aliases: Mapping[str, Iterable[str]] | None) -> set[str]:
    out = set(labels or ()) | set((obs_of or {}).values()) | set(state_names)
    return out | set(aliases or ())


def apply(
    builder,  # PomdpBuilder (not imported: model must not depend on this module's users)
    text: str,
    avoid_names: set[str],
    labels: Mapping[str, set[str]] | None,
    obs_of: Mapping[str, str] | None,
    path: str | None,
    aliases: Mapping[str, Iterable[str]] | None = None,
    spec_states: Callable[[str], set[str]] | None = None,
) -> tuple[set[str], set[str]]:
    """Resolve the objective ``text`` on the model being read and give ``builder`` its targets
    and avoid states (reachability) or avoid states and acceptance sets (safety, Büchi,
    co-Büchi). ``avoid_names`` are the ``--avoid`` states, added to the avoid set; ``spec_states``
    resolves atoms written as state specs (compiler/targets.py passes its own). Returns the
    (target, avoid) names, as :func:`pomsat.compiler.targets.apply_specs` does."""
    names = builder.state_names()
    obj = parse(text, known=known_atoms(labels, obs_of, names, aliases))

    def holds(lit: Lit) -> set[str]:
        return atom_states(lit, obj, names, labels, obs_of, path, aliases, spec_states)

    avoid = set(avoid_names)
    for lit in obj.safe:
        avoid |= set(names) - holds(lit)
    targets: set[str] = set()
    if obj.kind == "reach":
        assert obj.reach is not None
        targets = holds(obj.reach)
        if obj.stay is not None:
            avoid |= set(names) - holds(obj.stay) - targets
        if not targets - avoid:
            raise ModelError(f"{obj.option} {obj.text!r}: {obj.reach} holds in no state that is not avoided", path)
        avoid -= targets  # reaching a target ends the play: a U b wins on b, whatever a says
        for s in sorted(targets):
            builder.add_target(s)
    elif obj.kind == "cobuchi":
        inside = set(names)
        for lit in obj.cobuchi:  # FG a & FG b is FG (a & b)
            inside &= holds(lit)
        builder.set_acceptance("cobuchi", [sorted(inside)])
    elif obj.kind == "buchi":
        builder.set_acceptance("buchi", [sorted(holds(lit)) for lit in obj.buchi])
    else:  # safety: Büchi with every state accepting, the failures avoided
        builder.set_acceptance("buchi", [names])
    for s in sorted(avoid):
        builder.add_avoid(s)
    return targets, avoid


def spec(text: str) -> str:
    """The target spec that carries ``text`` into a reader (compiler/targets.py).

    >>> spec("GF goal")
    'objective:GF goal'
    """
    return SPEC_PREFIX + text


# -- generalized Büchi: a product with a counter -------------------------------------------------

def degeneralize(pomdp):  # Pomdp -> Pomdp
    """``GF F0 & ... & GF F(k-1)`` as one Büchi set on a product with a counter i ∈ 0..k-1.

    The pair (s, i) moves to (t, i') with i' = i + 1 mod k when s ∈ F_i, else i; it is accepting
    when i = 0 and s ∈ F_0 (the counter then completes a round, so accepting pairs recur iff every
    F_i does). The counter is a function of the play's states, never observed: (s, i) keeps the
    observation and the actions of s, so the product has the same observation-based strategies as
    the model, and a strategy wins on one iff it wins on the other. Only pairs reachable from the
    initial support with counter 0 are built; a model with one set is returned unchanged.

    >>> from pomsat.compiler.formats.native import from_dict
    >>> m = from_dict({"states": ["a", "b", "c"], "actions": ["go"], "initial": "a", "targets": ["c"],
    ...                "transitions": {"a": {"go": {"b": 1}}, "b": {"go": {"a": 1}}}})
    >>> from dataclasses import replace
    >>> from pomsat.compiler.model import Acceptance
    >>> g = degeneralize(replace(m, targets=frozenset(), acceptance=Acceptance("buchi", (frozenset({0}), frozenset({1})))))
    >>> g.state_names, sorted(g.acceptance.sets[0])
    (('a', 'b@1'), [0])
    """
    from collections import deque  # noqa: PLC0415  (standard library, needed only here)
    from dataclasses import replace  # noqa: PLC0415  (standard library, needed only here)

    from pomsat.compiler.model import Acceptance  # noqa: PLC0415  (loaded on first use: keeps the import light and the module graph acyclic)
    from pomsat.compiler.transitions import Transitions  # noqa: PLC0415  (loaded on first use: keeps the import light and the module graph acyclic)

    acc = pomdp.acceptance
    if acc is None or acc.kind != "buchi" or len(acc.sets) == 1:
        return pomdp
    k, sets, trans = len(acc.sets), acc.sets, pomdp.trans
    index: dict[tuple[int, int], int] = {}
    order: list[tuple[int, int]] = []
    queue: deque[tuple[int, int]] = deque()

    def node(s: int, i: int) -> int:
        key = (s, i)
        v = index.get(key)
        if v is None:
            v = index[key] = len(order)
            order.append(key)
            queue.append(key)
        return v

    for s in pomdp.initial_support():
        node(s, 0)
    rows: list[dict[int, list[tuple[int, object]]]] = []
    while queue:
        s, i = queue.popleft()
        nxt = (i + 1) % k if s in sets[i] else i
        row: dict[int, list[tuple[int, object]]] = {}
        if s not in pomdp.avoid:
            for a, pairs in trans[s].items():
                row[a] = [(node(t, nxt), p) for t, p in pairs]
        rows.append(row)
    rows_sorted = [{a: sorted(pairs) for a, pairs in row.items()} for row in rows]
    names = tuple(pomdp.state_names[s] + ("" if i == 0 else f"@{i}") for s, i in order)
    return replace(
        pomdp,
        state_names=names,
        obs=tuple(pomdp.obs[s] for s, _ in order),
        trans=Transitions.from_rows(rows_sorted),
        initial=tuple(sorted((index[(s, 0)], p) for s, p in pomdp.initial)),
        targets=frozenset(),
        avoid=frozenset(v for v, (s, _) in enumerate(order) if s in pomdp.avoid),
        acceptance=Acceptance("buchi", (frozenset(v for v, (s, i) in enumerate(order) if i == 0 and s in sets[0]),)),
    )
