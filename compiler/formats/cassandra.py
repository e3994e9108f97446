"""Reader of Cassandra's ``.pomdp`` format (the pomdp-solve grammar), with observation splitting.

It exists because the classic POMDP benchmarks (hallway, hallway2, mini-hall2, ...) come in this
format. Supported: ``discount:``, ``values:``, ``states/actions/observations: N | names``,
``start:`` (a vector, ``uniform``, one state, ``start include:`` / ``start exclude:``),
``T:`` and ``O:`` in all three forms (cell, row, matrix) with ``*`` wildcards and the ``uniform``,
``identity`` (T matrices) and ``reset`` (T rows: the start distribution) keywords. ``R:`` entries
are parsed only to be skipped. As in pomdp-solve, a later entry overrides an earlier one for the
same cell, so the reader keeps per-cell tables and feeds the builder only at the end.

**Observation splitting.** pomsat's POMDPs observe deterministically (docs/semantics.md), Cassandra's
observe ``z`` with probability ``O(a, s', z)`` on entering ``s'`` by action ``a``. Each state
``s'`` becomes copies named ``s'|z``, one per observation ``z`` with ``O(a, s', z) > 0`` for some
``a``; copy ``s'|z`` is observed as ``z``. From any copy of ``s``, action ``a`` leads to ``s'|z``
with probability ``T(a, s, s') * O(a, s', z)``. Almost-sure reachability is preserved: the copies
of ``s`` behave like ``s`` and the agent sees exactly what pomdp-solve's agent sees.

**The start.** The agent of pomdp-solve starts with no observation (only the belief). So each
state ``s`` of the start support gets one more copy ``s|start`` observed as ``start`` (named
after the format's ``start:`` line; ``(start)``, which no Cassandra name can spell, if the file
has an observation called ``start``), with the same outgoing transitions as every other copy of
``s``; the initial distribution is the start vector over these copies. A strategy's entry for
``start`` is what the agent plays before its first observation.

**Bounds.** A tiny file can declare ``states: 1000000000000`` or ``T: * uniform`` over a million
states. Declared sizes are checked before anything is allocated (at most :data:`MAX_DECLARED`
states, actions or observations), tables are sparse (a cell exists only once the file writes it),
and the cells the file writes add up to at most :data:`MAX_ENTRIES` probabilities — checked before
a ``uniform`` matrix or a wildcard row is spread out — as do the transitions of the split model.

**Targets.** The format has none: ``--target states:NAME`` selects every copy of the original
state NAME (a number or a mnemonic), ``--target obs:NAME`` the copies observed as NAME;
``states:`` also accepts a copy's own name (``3|5``).
"""

from __future__ import annotations

import os
from fractions import Fraction
from typing import Any, Callable, Iterable, Sequence

from pomsat.compiler.errors import ModelError
from pomsat.compiler.model import Pomdp, PomdpBuilder, Prob, parse_probability, sums_to_one, why_not
from pomsat.compiler.targets import apply_specs

#: the observation of the start copies, and its spelling when the file itself has an observation "start"
START_OBS = "start"
START_OBS_CLASH = "(start)"
KEYWORDS = ("discount", "values", "states", "actions", "observations", "start", "T", "O", "R")

Row = dict[int, Prob]

#: the most states, actions or observations a file may declare
MAX_DECLARED = 100_000  # far beyond the classic benchmarks; larger models read faster as native or DRN files
#: the most probabilities the file's T and O statements may write, and transitions the split model may have
MAX_ENTRIES = 10_000_000


def read(path: str, targets: Sequence[str] = (), avoid: Sequence[str] = ()) -> Pomdp:
    """Read a Cassandra ``.pomdp`` file (targets from ``--target``)."""
    try:
        with open(path, encoding="utf-8", errors="strict") as fh:
            text = fh.read()
    except UnicodeDecodeError as exc:
        raise ModelError(f"not a UTF-8 text file ({exc.reason})", path) from None
    except OSError as exc:
        raise ModelError(f"cannot read the model file: {exc.strerror}", path) from exc
    return parse_cassandra(text, path, targets, avoid)


def parse_cassandra(text: str, path: str | None, targets: Sequence[str] = (), avoid: Sequence[str] = ()) -> Pomdp:
    tables = _Parser(text, path).parse()
    return _split(tables, path, targets, avoid)


class _Tables:
    """What the file says, cell by cell (later entries already applied over earlier ones)."""

    def __init__(self) -> None:
        self.states: list[str] = []
        self.actions: list[str] = []
        self.obs: list[str] = []
        self.start: Row = {}
        self.start_line: int | None = None
        self.T: list[dict[int, Row]] = []  # T[a][s] -> {s': p}, zeros dropped; sparse: cells the file wrote
        self.O: list[dict[int, Row]] = []  # O[a][s'] -> {z: p}
        self.T_line: dict[tuple[int, int], int] = {}
        self.O_line: dict[tuple[int, int], int] = {}
        #: ``atom N: obs ...`` (pomdps-reveal's extension): proposition pN holds at those observations
        self.atoms: dict[int, set[int]] = {}
        #: ``R:`` entries in file order (later ones win), kept for ``--target reward:positive``:
        #: (actions, start states, end states or None for all, observations or None, value: one
        #: number, or a row over observations, or a matrix over end states x observations, flat)
        self.rewards: list[tuple[frozenset[int], frozenset[int], frozenset[int] | None, frozenset[int] | None,
                                 float | tuple[float, ...]]] = []
        self.costs = False  # ``values: cost``: a positive entry is a cost


class _Parser:
    def __init__(self, text: str, path: str | None) -> None:
        self.path = path
        toks: list[str] = []
        lines: list[int] = []
        for lineno, raw in enumerate(text.splitlines(), 1):
            body = raw.split("#", 1)[0]
            if not body or body.isspace():
                continue
            for tok in body.replace(":", " : ").split():
                toks.append(tok)
                lines.append(lineno)
        self.toks = toks
        self.lines = lines
        self.pos = 0
        self.t = _Tables()
        self.index: dict[str, dict[str, int]] = {"state": {}, "action": {}, "observation": {}}
        self.probs: dict[str, Prob] = {}
        self.entries = 0  # probabilities written into T and O so far (bounded by MAX_ENTRIES)

    def spend(self, entries: int, pos: int) -> None:
        """Count ``entries`` more table probabilities; refuse the file before it exceeds the bound."""
        self.entries += entries
        if self.entries > MAX_ENTRIES:
            raise self.err(f"the T: and O: statements spread out to more than {MAX_ENTRIES} probabilities "
                           f"({len(self.t.states)} states; a `uniform` or wildcard over that many?); "
                           "pomsat reads models up to that size", pos)

    # -- token helpers ------------------------------------------------------------------------
    def err(self, message: str, pos: int | None = None) -> ModelError:
        p = self.pos if pos is None else pos
        if p >= len(self.toks):
            line = self.lines[-1] if self.lines else None
        else:
            line = self.lines[p]
        return ModelError(message, self.path, line)

    def peek(self, k: int = 0) -> str | None:
        i = self.pos + k
        return self.toks[i] if i < len(self.toks) else None

    def next(self, what: str) -> str:
        tok = self.peek()
        if tok is None:
            raise self.err(f"the file ends where {what} was expected")
        self.pos += 1
        return tok

    def expect_colon(self, after: str) -> None:
        tok = self.peek()
        if tok != ":":
            raise self.err(f"expected ':' after {after}, got {tok!r}" if tok else f"the file ends where ':' after {after} was expected")
        self.pos += 1

    def at_statement(self, k: int = 0) -> bool:
        tok = self.peek(k)
        if tok is None:
            return True
        if tok in KEYWORDS and self.peek(k + 1) == ":":
            return True
        if tok == "atom" and (self.peek(k + 1) or "").isdigit() and self.peek(k + 2) == ":":
            return True  # atom N: observations (pomdps-reveal)
        return tok == "start" and self.peek(k + 1) in ("include", "exclude") and self.peek(k + 2) == ":"

    def prob(self, what: str) -> Prob:
        if self.at_statement():
            raise self.err(f"expected a probability ({what}), got {self.peek() or 'the end of the file'!r}")
        tok = self.next(what)
        value = self.probs.get(tok)
        if value is None:
            try:
                value = parse_probability(tok)
            except (ValueError, ZeroDivisionError) as exc:
                raise self.err(f"expected a probability in [0, 1] ({what}), got {tok[:60]!r}{why_not(exc)}",
                               self.pos - 1) from None
            self.probs[tok] = value
        return value

    def probs_n(self, n: int, what: str) -> list[Prob]:
        out = []
        for i in range(n):
            if self.at_statement():
                got = self.peek() or "the end of the file"
                raise self.err(f"expected {n} probabilities ({what}), got {i} before {got!r}")
            out.append(self.prob(what))
        return out

    def number(self, what: str) -> float:
        tok = self.next(what)
        if tok in ("+", "-") and self.peek() is not None:
            tok += self.next(what)
        try:
            return float(tok)
        except ValueError:
            raise self.err(f"expected a number ({what}), got {tok!r}", self.pos - 1) from None

    def declared(self, kind: str) -> list[str]:
        table = {"state": self.t.states, "action": self.t.actions, "observation": self.t.obs}[kind]
        if not table:
            raise self.err(f"{kind}s used before `{kind}s:` declares them")
        return table

    def refs(self, kind: str) -> list[int]:
        """A state/action/observation reference: a name, a number or ``*`` → list of indices."""
        names = self.declared(kind)
        tok = self.next(f"a {kind}")
        if tok == "*":
            return list(range(len(names)))
        if tok.isdigit():
            i = int(tok)
            if i >= len(names):
                raise self.err(f"{kind} number {i} is out of range (expected 0..{len(names) - 1})", self.pos - 1)
            return [i]
        i = self.index[kind].get(tok)
        if i is None:
            shown = ", ".join(names[:8]) + (", ..." if len(names) > 8 else "")
            raise self.err(f"unknown {kind} {tok!r} (expected a {kind} name ({shown}), a number or *)", self.pos - 1)
        return [i]

    # -- statements ---------------------------------------------------------------------------
    def parse(self) -> _Tables:
        while self.pos < len(self.toks):
            tok = self.peek()
            if not self.at_statement():
                raise self.err(f"expected a statement ({', '.join(k + ':' for k in KEYWORDS)}), got {tok!r}")
            start_pos = self.pos
            self.pos += 1
            if tok == "start":
                self.start()
            elif tok == "atom" and self.peek() != ":":
                self.atom()
            else:
                self.pos += 1  # the ':'
                getattr(self, "stmt_" + tok)(start_pos)
        t = self.t
        for kind, table in (("states", t.states), ("actions", t.actions), ("observations", t.obs)):
            if not table:
                raise ModelError(f"missing `{kind}:` (expected a number or a list of names)", self.path, None)
        if not t.start:
            t.start = _uniform(len(t.states))  # pomdp-solve's default
        return t

    def stmt_discount(self, _: int) -> None:
        self.number("the discount factor")

    def stmt_values(self, _: int) -> None:
        tok = self.next("reward or cost")
        if tok not in ("reward", "cost"):
            raise self.err(f"expected `reward` or `cost` after values:, got {tok!r}", self.pos - 1)
        self.t.costs = tok == "cost"

    def names_or_count(self, kind: str, table: list[str]) -> None:
        if table:
            raise self.err(f"`{kind}s:` is given twice", self.pos - 2)
        if self.at_statement():
            raise self.err(f"expected a number or a list of {kind} names after `{kind}s:`")
        tok = self.peek()
        if tok.isdigit() and self.at_statement(1):
            self.pos += 1
            n = int(tok) if len(tok) <= 18 else MAX_DECLARED + 1
            if n < 1:
                raise self.err(f"expected at least one {kind}", self.pos - 1)
            if n > MAX_DECLARED:
                raise self.err(f"declares {tok} {kind}s; pomsat reads at most {MAX_DECLARED} from a .pomdp file "
                               "(write larger models as native YAML/JSON or DRN)", self.pos - 1)
            table.extend(str(i) for i in range(n))
            return
        while not self.at_statement():
            name = self.next(f"a {kind} name")
            if name in self.index[kind]:
                raise self.err(f"{kind} {name!r} is declared twice", self.pos - 1)
            if name[0].isdigit() or name in (":", "*"):
                raise self.err(f"expected a {kind} name (names cannot begin with a digit), got {name!r}", self.pos - 1)
            if len(table) >= MAX_DECLARED:
                raise self.err(f"declares more than {MAX_DECLARED} {kind}s; pomsat reads at most that many", self.pos - 1)
            self.index[kind][name] = len(table)
            table.append(name)

    def stmt_states(self, _: int) -> None:
        self.names_or_count("state", self.t.states)
        self.t.T = [{} for _ in self.t.actions]
        self.t.O = [{} for _ in self.t.actions]

    def stmt_actions(self, _: int) -> None:
        self.names_or_count("action", self.t.actions)
        self.t.T = [{} for _ in self.t.actions]
        self.t.O = [{} for _ in self.t.actions]

    def stmt_observations(self, _: int) -> None:
        self.names_or_count("observation", self.t.obs)

    def atom(self) -> None:
        """``atom N: obs ...``: the atomic proposition pN holds at those observations (--objective
        names it pN; pomdps-reveal's extension of the format)."""
        n = int(self.next("an atom number"))
        self.expect_colon(f"atom {n}")
        if n in self.t.atoms:
            raise self.err(f"atom {n} is given twice", self.pos - 2)
        if self.at_statement():
            raise self.err(f"expected observations after `atom {n}:`")
        chosen: set[int] = set()
        while not self.at_statement():
            chosen.update(self.refs("observation"))
        self.t.atoms[n] = chosen

    def start(self) -> None:
        t = self.t
        line_pos = self.pos - 1
        n = len(self.declared("state"))
        mode = self.next("':', include or exclude")
        if mode in ("include", "exclude"):
            self.expect_colon(f"start {mode}")
            chosen: set[int] = set()
            if self.at_statement():
                raise self.err(f"expected a list of states after `start {mode}:`")
            while not self.at_statement():
                chosen.update(self.refs("state"))
            support = sorted(chosen) if mode == "include" else [s for s in range(n) if s not in chosen]
            if not support:
                raise self.err("`start exclude:` excludes every state", line_pos)
            t.start = {s: Fraction(1, len(support)) for s in support}
        else:
            if mode != ":":
                raise self.err(f"expected ':' after start, got {mode!r}", self.pos - 1)
            tok = self.peek()
            if tok is None or self.at_statement():
                raise self.err("expected a start distribution, `uniform` or a state after `start:`")
            if tok == "uniform":
                self.pos += 1
                t.start = _uniform(n)
            elif not _numeric(tok) or (n > 1 and self.at_statement(1)):
                (s,) = self.refs("state") if tok != "*" else (None,)
                if s is None:
                    raise self.err("expected one state after `start:`, got *", self.pos - 1)
                t.start = {s: Fraction(1)}
            else:
                vec = self.probs_n(n, f"the start distribution over {n} states")
                t.start = {s: p for s, p in enumerate(vec) if p}
                if not t.start:
                    raise self.err("the start distribution is all zero", line_pos)
        t.start_line = self.lines[line_pos]

    def stmt_T(self, start_pos: int) -> None:
        t = self.t
        n = len(self.declared("state"))
        line = self.lines[start_pos]
        acts = self.refs("action")
        if self.peek() == ":":
            self.pos += 1
            srcs = self.refs("state")
            if self.peek() == ":":
                self.pos += 1
                dsts = self.refs("state")
                p = self.prob("T: action : state : state PROBABILITY")
                self.spend(len(acts) * len(srcs) * len(dsts), start_pos)
                _set_entries(t.T, t.T_line, acts, srcs, dsts, p, line)
                return
            tok = self.peek()
            if tok == "uniform":
                self.pos += 1
                self.spend(len(acts) * len(srcs) * n, start_pos)
                new = _uniform(n)
            elif tok == "reset":
                self.pos += 1
                self.spend(len(acts) * len(srcs) * (len(t.start) or n), start_pos)
                new = dict(t.start) if t.start else _uniform(n)
            else:
                vec = self.probs_n(n, f"a row of T over {n} successor states")
                new = {d: p for d, p in enumerate(vec) if p}
                self.spend(len(acts) * len(srcs) * len(new), start_pos)
            _set_rows(t.T, t.T_line, acts, srcs, lambda _s: new, line)
            return
        tok = self.peek()
        if tok == "uniform":
            self.pos += 1
            self.spend(len(acts) * n * n, start_pos)
            row = _uniform(n)
            rows = [row] * n
        elif tok == "identity":
            self.pos += 1
            self.spend(len(acts) * n, start_pos)
            rows = [{s: Fraction(1)} for s in range(n)]
        else:
            vec = self.probs_n(n * n, f"a {n}x{n} transition matrix")
            rows = [{d: p for d, p in enumerate(vec[s * n : (s + 1) * n]) if p} for s in range(n)]
            self.spend(len(acts) * sum(map(len, rows)), start_pos)
        _set_rows(t.T, t.T_line, acts, range(n), rows.__getitem__, line)

    def stmt_O(self, start_pos: int) -> None:
        t = self.t
        n = len(self.declared("state"))
        k = len(self.declared("observation"))
        line = self.lines[start_pos]
        acts = self.refs("action")
        if self.peek() == ":":
            self.pos += 1
            dsts = self.refs("state")
            if self.peek() == ":":
                self.pos += 1
                zs = self.refs("observation")
                p = self.prob("O: action : state : observation PROBABILITY")
                self.spend(len(acts) * len(dsts) * len(zs), start_pos)
                _set_entries(t.O, t.O_line, acts, dsts, zs, p, line)
                return
            if self.peek() == "uniform":
                self.pos += 1
                self.spend(len(acts) * len(dsts) * k, start_pos)
                new = _uniform(k)
            else:
                vec = self.probs_n(k, f"a row of O over {k} observations")
                new = {z: p for z, p in enumerate(vec) if p}
                self.spend(len(acts) * len(dsts) * len(new), start_pos)
            _set_rows(t.O, t.O_line, acts, dsts, lambda _d: new, line)
            return
        if self.peek() == "uniform":
            self.pos += 1
            self.spend(len(acts) * n * k, start_pos)
            row = _uniform(k)
            rows = [row] * n
        else:
            vec = self.probs_n(n * k, f"a {n}x{k} observation matrix")
            rows = [{z: p for z, p in enumerate(vec[d * k : (d + 1) * k]) if p} for d in range(n)]
            self.spend(len(acts) * sum(map(len, rows)), start_pos)
        _set_rows(t.O, t.O_line, acts, range(n), rows.__getitem__, line)

    def stmt_R(self, _: int) -> None:
        n = len(self.declared("state"))
        k = len(self.declared("observation"))
        rules = self.t.rewards
        acts = frozenset(self.refs("action"))
        self.expect_colon("the action of R:")
        starts = frozenset(self.refs("state"))
        if self.peek() != ":":
            matrix = tuple(self.reward("an R: matrix over end states and observations") for _i in range(n * k))
            rules.append((acts, starts, None, None, matrix))
            return
        self.pos += 1
        ends = self.refs("state")
        if self.peek() != ":":
            row = tuple(self.reward("an R: row over observations") for _z in range(k))
            rules.append((acts, starts, frozenset(ends), None, row))
            return
        self.pos += 1
        obs = self.refs("observation")
        value = self.reward("the reward of R: action : state : state : observation")
        rules.append((acts, starts, None if len(ends) == n else frozenset(ends),
                      None if len(obs) == k else frozenset(obs), value))

    def reward(self, what: str) -> float:
        if self.at_statement():
            raise self.err(f"expected a number ({what}), got {self.peek() or 'the end of the file'!r}")
        return self.number(what)


_REWARD_TESTS = {">=": float.__ge__, "<=": float.__le__, ">": float.__gt__, "<": float.__lt__}


def _reward_specs(t: _Tables, targets: Sequence[str], avoid: Sequence[str], path: str | None
                  ) -> tuple[list[str], list[str], dict[str, tuple[str, float, str]]]:
    """Take the ``reward:…`` specs (``positive``, ``negative``, ``>=X``, ``>X``, ``<=X``, ``<X``) out of
    ``targets`` and ``avoid``: the other specs, and the fresh states to make, each
    {name: (comparison, bound, "target" or "avoid")} (``positive`` is ``>0``, ``negative`` ``<0``)."""
    earn: dict[str, tuple[str, float, str]] = {}
    rest: dict[str, list[str]] = {"target": [], "avoid": []}
    for role, specs in (("target", targets), ("avoid", avoid)):
        for spec in specs:
            if not str(spec).startswith("reward:"):
                rest[role].append(spec)
                continue
            cond = str(spec)[len("reward:"):].strip()
            cond = {"positive": ">0", "negative": "<0"}.get(cond, cond)
            op = next((o for o in (">=", "<=", ">", "<") if cond.startswith(o)), None)
            try:
                bound = float(cond[len(op):]) if op else None
            except ValueError:
                bound = None
            if op is None or bound is None or bound != bound:
                raise ModelError(f"--{role} {spec}: expected reward:positive, reward:negative or reward:>=X "
                                 "(>, <=, < too)", path)
            if not t.rewards:
                raise ModelError(f"--{role} {spec}: the file has no R: entries", path)
            name = f"(reward{op}{bound:g})"
            if name in earn and earn[name][2] != role:
                raise ModelError(f"{spec} is given both as a target and as an avoid set", path)
            earn[name] = (op, bound, role)
    if any(str(x).startswith("objective:") for x in rest["target"]) and earn:
        raise ModelError("reward: specs are for reachability (--target/--avoid), not with --objective", path)
    return rest["target"], rest["avoid"], earn


def _rewarded(t: _Tables, earn: dict[str, tuple[str, float, str]], a: int, s: int, d: int, z: int) -> str | None:
    """The fresh state the step (s, a, d, z) enters instead of d|z: the first of ``earn`` (targets
    before avoid sets) whose test its reward passes (the last R: entry matching the step, 0
    without one; negated for ``values: cost``)."""
    value = 0.0
    k = len(t.obs)
    for acts, starts, ends, obs, v in reversed(t.rewards):
        if a in acts and s in starts and (ends is None or d in ends) and (obs is None or z in obs):
            if isinstance(v, tuple):  # a row over observations, or a matrix over (end state, observation)
                v = v[z] if len(v) == k and ends is not None else v[d * k + z]
            value = float(v)
            break
    if t.costs:
        value = -value
    for name, (op, bound, _role) in sorted(earn.items(), key=lambda kv: kv[1][2] != "target"):
        if _REWARD_TESTS[op](value, bound):
            return name
    return None


def _set_entries(table: Any, lines: dict[tuple[int, int], int], acts: Sequence[int], rows: Sequence[int],
                 cols: Sequence[int], p: Prob, line: int) -> None:
    """``T: a : s : s' p`` / ``O: a : s' : z p``: one probability into cells; later entries win."""
    for a in acts:
        for r in rows:
            row = table[a].get(r)
            if row is None:
                row = table[a][r] = {}
            for c in cols:
                if p:
                    row[c] = p
                else:
                    row.pop(c, None)
            lines[(a, r)] = line


def _set_rows(table: Any, lines: dict[tuple[int, int], int], acts: Sequence[int], rows: Iterable[int],
              row_for: Callable[[int], dict[int, Prob]], line: int) -> None:
    """Whole rows (a vector, ``uniform``, ``identity``, a matrix) replace what was there."""
    for a in acts:
        for r in rows:
            table[a][r] = dict(row_for(r))
            lines[(a, r)] = line


def _uniform(n: int) -> Row:
    """{0: 1/n, ..., n-1: 1/n} with one shared Fraction (a million of them would take a second)."""
    return dict.fromkeys(range(n), Fraction(1, n))


def _numeric(tok: str) -> bool:
    c = tok[0]
    return c.isdigit() or (c == "." and len(tok) > 1)


# -- splitting --------------------------------------------------------------------------------
def _normalizer(row: Row) -> Fraction:
    """1 for rows that sum to exactly 1; 1/sum for decimal rows that do not (already checked to be
    within the tolerance), exactly, so that products T*O of rounded decimals sum to exactly 1.
    (A float here made ``1e-400`` zero: a wrong answer.)"""
    if all(type(v) is Fraction for v in row.values()):
        return Fraction(1)  # exact: checked to sum to exactly 1
    total = sum(row.values(), Fraction(0))
    return Fraction(1) if total == 1 else 1 / total


def _scaled(p: Prob, tnorm: Fraction, q: Prob, onorm: Fraction) -> Prob:
    """``p * tnorm * q * onorm`` exactly, keeping ``p`` itself (a decimal stays one) when the
    other factors are 1, as they are for deterministic observations and rows that sum to 1."""
    if q == 1 and tnorm == 1 and onorm == 1:
        return p
    if p == 1 and tnorm == 1 and onorm == 1:
        return q
    return p * tnorm * q * onorm


def _split(t: _Tables, path: str | None, targets: Sequence[str], avoid: Sequence[str]) -> Pomdp:
    n, na = len(t.states), len(t.actions)
    stem = os.path.splitext(os.path.basename(path))[0] if path else "model"
    start_obs = START_OBS_CLASH if START_OBS in t.obs else START_OBS

    obs_sets: list[set[int]] = [set() for _ in range(n)]
    for a in range(na):
        for d in range(n):
            row = t.O[a].get(d)
            if row:
                obs_sets[d].update(row)
    copies: list[list[tuple[str, str]]] = [[] for _ in range(n)]  # state -> [(copy name, obs name)]
    for s in range(n):
        for z in sorted(obs_sets[s]):
            copies[s].append((f"{t.states[s]}|{t.obs[z]}", t.obs[z]))
    start_copy = {s: f"{t.states[s]}|{start_obs}" for s in sorted(t.start)}
    for s, name in start_copy.items():
        copies[s].append((name, start_obs))

    b = PomdpBuilder(path, stem)
    obs_of: dict[str, str] = {}
    for s in range(n):
        for name, z in copies[s]:
            b.declare_states([name])
            b.set_observation(name, z)
            obs_of[name] = z
    b.declare_actions(t.actions)
    b.set_initial({start_copy[s]: p for s, p in t.start.items()}, t.start_line)

    aliases: dict[str, list[str]] = {}
    for s in range(n):
        members = [c for c, _ in copies[s]]
        aliases[t.states[s]] = members  # the file's names (its numbers when states are counted)
    if not targets:
        raise ModelError(
            "the target set is empty: Cassandra files carry no targets; use --target states:NAME or --target obs:NAME",
            path,
        )
    targets, avoid, earn = _reward_specs(t, targets, avoid, path)
    for name, (_op, _bound, role) in earn.items():  # a fresh absorbing state entered instead
        b.declare_states([name])
        b.set_observation(name, name)
        obs_of[name] = name
        (b.add_target if role == "target" else b.add_avoid)(name)
    labels = None  # atom N holds at the copies observed as its observations (not at the start copies)
    if t.atoms:
        at = {f"p{n}": {t.obs[z] for z in zs} for n, zs in sorted(t.atoms.items())}
        labels = {p: {c for row in copies for c, z in row if z in names} for p, names in at.items()}
    chosen_t, chosen_a = apply_specs(b, targets, avoid, labels, obs_of, path, aliases=aliases)
    absorbing = chosen_t | chosen_a | set(earn)

    # before any transition is built: every live state has a row per action, and the split model
    # stays within MAX_ENTRIES transitions (a big file fails in a moment, not after minutes)
    size = 0
    for s in range(n):
        live = sum(1 for c, _ in copies[s] if c not in absorbing)
        if not live:
            continue
        for a in range(na):
            row = t.T[a].get(s)
            if not row:
                raise ModelError(
                    f"T: no transition probabilities for action {t.actions[a]!r} in state {t.states[s]!r} "
                    f"(every action needs a distribution in a state that is not a target or avoid state)",
                    path,
                    t.T_line.get((a, s)),
                )
            size += live * sum(len(t.O[a].get(d) or ()) for d in row)
    if size > MAX_ENTRIES:
        raise ModelError(f"split into one state per observation, the model has {size} transitions; "
                         f"pomsat reads models up to {MAX_ENTRIES}", path)
    checked_O: set[tuple[int, int]] = set()
    # exact arithmetic is slow: rows repeat the same probability objects (the parser keeps one per
    # written number), so each normaliser and product is computed once per combination of objects
    # (keyed by the objects' ids; they all live as long as these dicts)
    norms: dict[tuple[int, ...], Fraction] = {}
    products: dict[tuple[int, int, int, int], Prob] = {}

    def normalizer(row: Row) -> Fraction:
        key = tuple(map(id, row.values()))
        norm = norms.get(key)
        if norm is None:
            norm = norms[key] = _normalizer(row)
        return norm

    def scaled(p: Prob, tnorm: Fraction, q: Prob, onorm: Fraction) -> Prob:
        key = (id(p), id(tnorm), id(q), id(onorm))
        value = products.get(key)
        if value is None:
            value = products[key] = _scaled(p, tnorm, q, onorm)
        return value

    for s in range(n):
        live = [c for c, _ in copies[s] if c not in absorbing]
        if not live:
            continue
        rows: list[tuple[str, list[tuple[str, Prob]]]] = []
        for a in range(na):
            row = t.T[a][s]  # present: checked above
            aname = t.actions[a]
            if not sums_to_one(row.values()):
                total = sum(float(v) for v in row.values())
                raise ModelError(
                    f"T: probabilities of action {aname!r} in state {t.states[s]!r} sum to {total:g}, expected 1",
                    path,
                    t.T_line.get((a, s)),
                )
            out: list[tuple[str, Prob]] = []
            tnorm = normalizer(row)
            for d, p in row.items():
                orow = t.O[a].get(d)
                if (a, d) not in checked_O:
                    checked_O.add((a, d))
                    if not orow:
                        raise ModelError(
                            f"O: no observation probabilities for action {aname!r} and end state {t.states[d]!r} "
                            f"(reached from state {t.states[s]!r})",
                            path,
                            t.O_line.get((a, d)),
                        )
                    if not sums_to_one(orow.values()):
                        total = sum(float(v) for v in orow.values())
                        raise ModelError(
                            f"O: probabilities of action {aname!r}, end state {t.states[d]!r} sum to {total:g}, expected 1",
                            path,
                            t.O_line.get((a, d)),
                        )
                onorm = normalizer(orow)
                for z, q in orow.items():
                    succ = f"{t.states[d]}|{t.obs[z]}"
                    if earn:
                        succ = _rewarded(t, earn, a, s, d, z) or succ
                    out.append((succ, scaled(p, tnorm, q, onorm)))
            rows.append((aname, out))
        for c in live:
            for aname, out in rows:
                dist = dict(out)
                if len(dist) == len(out) and b.try_add_row(c, aname, dist):
                    continue  # one row, into the builder's arrays
                for succ, p in out:
                    b.add_transition(c, aname, succ, p)
    return b.build()
