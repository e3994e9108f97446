"""The POMDP every reader produces and every encoder, verifier and generator consumes.

Readers only parse syntax; they hand entries to :class:`PomdpBuilder` together with the line
each came from, and the builder checks the semantics (docs/semantics.md) so that every format gets the
same checks and the same messages (file, line, what was expected).

States, actions and observations are dense integer ids with name tables; probabilities are kept
exactly as written (``Fraction``; :class:`ExactDecimal` for decimals, never a float) because writers
need them, but the
algorithms use only supports. The transitions are flat arrays (:mod:`pomsat.compiler.transitions`): whole
rows given at once (:meth:`PomdpBuilder.try_add_row`) go straight into arrays, so a big model holds no
Python object per transition.
"""

from __future__ import annotations

import hashlib
import math
import operator
import re
from array import array
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Iterable, Mapping, Sequence

from pomsat.compiler.errors import ModelError
from pomsat.compiler.transitions import ProbabilityTable, Transitions, TransitionsWriter

#: ``Fraction`` (exact forms; :class:`ExactDecimal` for decimals); ``float`` only in models built
#: in code without the builder
Prob = Fraction | float

#: Decimal probabilities must sum to 1 within this absolute tolerance (Cassandra's files round to
#: six digits: hallway.POMDP's start vector sums to 1.000008 before float error). Exact ones
#: (integers, ``p/q``) must sum to exactly 1.
DECIMAL_TOLERANCE = 1e-4


#: the most digits a probability's numerator or denominator may have: a decimal like ``1e-400`` is
#: read exactly (4000 digits is far beyond any model), but ``1e-999999999`` would take the
#: machine's memory to hold exactly, and Python turns integers of more than 4300 digits into text
#: only on request (the fingerprint needs them as text)
MAX_DIGITS = 4000

class TooLongToHold(ValueError):
    """A number whose exact value needs more than :data:`MAX_DIGITS` digits (readers say so)."""


def why_not(exc: Exception) -> str:
    """What a reader adds to "expected a probability ..., got X" for ``exc``: the reason when it is
    more than a syntax error (too long to hold exactly), else nothing."""
    return f" ({exc})" if isinstance(exc, TooLongToHold) else ""


_DECIMAL = re.compile(r"\s*([+-]?)(\d*)(?:\.(\d*))?(?:[eE]([+-]?\d+))?\s*")


class ExactDecimal(Fraction):
    """A probability written as a decimal (``0.25``, ``1e-400``, ``2.5E-3``), held exactly.

    It is a :class:`~fractions.Fraction` (the value is exact: ``1e-400`` is 1/10^400, never the
    float 0), marked as written in decimal notation: decimal rows must sum to 1 only within
    :data:`DECIMAL_TOLERANCE` (see :func:`sums_to_one`), and its text is the shortest decimal of
    its value in Python's float style (``0.25``, ``1e-05``, ``1e-400``), so the fingerprint of a
    model with everyday decimals is what it was when they were floats.

    >>> ExactDecimal("1e-400") > 0, str(ExactDecimal("2.5E-3")), str(ExactDecimal("0.100"))
    (True, '0.0025', '0.1')
    >>> ExactDecimal("0.1") == Fraction(1, 10)
    True
    """

    __slots__ = ()

    def __new__(cls, numerator: "str | int | Fraction" = 0, denominator: int | None = None) -> "ExactDecimal":
        if isinstance(numerator, str) and denominator is None:
            num, den = _decimal_ratio(numerator)
            return super().__new__(cls, num, den)
        return super().__new__(cls, numerator, denominator)

    def __str__(self) -> str:
        return decimal_text(self.numerator, self.denominator)

    def __repr__(self) -> str:
        return f"ExactDecimal({str(self)!r})"


def _decimal_ratio(text: str) -> tuple[int, int]:
    """(numerator, denominator) of a decimal text, exactly; ValueError if it is none or too long."""
    m = _DECIMAL.fullmatch(text)
    if m is None or not (m.group(2) or m.group(3)):
        raise ValueError(f"not a decimal number: {text!r}")
    sign, whole, frac, exp = m.group(1), m.group(2), m.group(3) or "", m.group(4)
    digits = (whole + frac).lstrip("0") or "0"
    shift = int(exp) if exp else 0
    if len(exp or "") > 9 or len(digits) > MAX_DIGITS or abs(shift - len(frac)) > MAX_DIGITS:
        raise TooLongToHold(f"{text.strip()[:40]} needs more than {MAX_DIGITS} digits to be held exactly; "
                            "pomsat never rounds a probability")
    num, scale = int(digits), shift - len(frac)
    num, den = (num * 10 ** scale, 1) if scale >= 0 else (num, 10 ** -scale)
    return (-num if sign == "-" else num), den


def decimal_text(num: int, den: int) -> str:
    """The value num/den (a finite decimal) with every digit, in Python's float style (so that
    a decimal a float holds exactly reads as before): ``0.25``, ``1e-05``, ``1.0``, ``1e-400``.

    >>> decimal_text(1, 4), decimal_text(1, 10**400), decimal_text(10**300 - 1, 10**300)[:6]
    ('0.25', '1e-400', '0.9999')
    """
    if num == 0:
        return "0.0"
    sign = "-" if num < 0 else ""
    num = abs(num)
    twos = (den & -den).bit_length() - 1
    rest, fives = den >> twos, 0
    while rest % 5 == 0:
        rest //= 5
        fives += 1
    if rest != 1:
        return f"{sign}{num}/{den}"  # not a finite decimal (only made by hand): the plain fraction
    k = max(twos, fives)
    digits = str(num * (10 ** k // den))
    stripped = digits.rstrip("0")
    k -= len(digits) - len(stripped)  # value = int(stripped) * 10**-k
    digits = stripped
    point = len(digits) - k  # the value is 0.DIGITS * 10**point
    if point <= -4 or point > 16:
        mantissa = digits[0] + ("." + digits[1:] if len(digits) > 1 else "")
        e = point - 1
        return f"{sign}{mantissa}e{'-' if e < 0 else '+'}{abs(e):02d}"
    if point <= 0:
        return f"{sign}0.{'0' * -point}{digits}"
    if point >= len(digits):
        return f"{sign}{digits}{'0' * (point - len(digits))}.0"
    return f"{sign}{digits[:point]}.{digits[point:]}"


def finite_decimal(p: Fraction) -> bool:
    """Whether ``p`` has a finite decimal expansion (its denominator is 2^a 5^b).

    >>> finite_decimal(Fraction(1, 40)), finite_decimal(Fraction(1, 3))
    (True, False)
    """
    den = p.denominator
    den >>= (den & -den).bit_length() - 1
    while den % 5 == 0:
        den //= 5
    return den == 1


def add_probabilities(p: Prob, q: Prob) -> Prob:
    """``p + q`` for one successor given twice: a decimal if either is written as one and the sum
    is a finite decimal (so a decimal row keeps the decimal tolerance), else the exact Fraction.

    >>> add_probabilities(ExactDecimal("0.25"), ExactDecimal("0.5"))
    ExactDecimal('0.75')
    >>> add_probabilities(Fraction(1, 3), Fraction(1, 3))
    Fraction(2, 3)
    """
    total = p + q
    if isinstance(total, Fraction) and (isinstance(p, ExactDecimal) or isinstance(q, ExactDecimal)) \
            and finite_decimal(total):
        return ExactDecimal(total.numerator, total.denominator)
    return total


#: parsed probabilities by (type, written value): models repeat a handful of values (``1/3``,
#: ``0.25``), and a Fraction is expensive to make, compare and add. Bounded so that a model with
#: millions of distinct decimals does not grow it without limit.
_PARSED: dict[tuple[type, object], Prob] = {}
_PARSED_MAX = 1 << 16


def parse_probability(text: str | int | float | Fraction) -> Prob:
    """``1``, ``1/3``, ``0.25``, ``1e-400`` → Fraction (exact forms) or ExactDecimal (decimals),
    always the exact value written; ValueError if there is none (or it is not in [0, 1]).

    A Python float (a model built in code) stands for its shortest decimal: ``0.1`` is 1/10.

    >>> parse_probability("1/3"), parse_probability("0.25"), parse_probability(1)
    (Fraction(1, 3), ExactDecimal('0.25'), Fraction(1, 1))
    >>> parse_probability("1e-400") == Fraction(1, 10**400)
    True
    """
    if type(text) is Fraction or type(text) is ExactDecimal:  # already exact: no cache (hashing one costs)
        if not 0 <= text <= 1:
            raise ValueError(f"probability {text!r} is not in [0, 1]")
        return text
    key = (type(text), text)
    try:
        value = _PARSED.get(key)
    except TypeError:  # unhashable: not a probability, the parser says why
        return _parse_probability(text)
    if value is None:
        value = _parse_probability(text)
        if len(_PARSED) < _PARSED_MAX:
            _PARSED[key] = value
    return value


def _parse_probability(text: str | int | float | Fraction) -> Prob:
    if isinstance(text, bool):
        raise ValueError(f"not a probability: {text!r}")
    if isinstance(text, (int, Fraction)):
        value: Prob = text if isinstance(text, ExactDecimal) else Fraction(text)
    elif isinstance(text, float):
        if not math.isfinite(text):
            raise ValueError(f"not a probability: {text!r}")
        value = ExactDecimal(repr(text))
    else:
        s = str(text).strip()
        if "/" in s:
            num, _, den = s.partition("/")
            value = Fraction(int(num.strip()), int(den.strip()))
        elif any(c in s for c in ".eE"):
            value = ExactDecimal(s)
        else:
            value = Fraction(int(s))
    if not 0 <= value <= 1:
        raise ValueError(f"probability {text!r} is not in [0, 1]")
    return value


#: a float sum of exact probabilities further than this from 1 cannot be exactly 1 (the rounding
#: error of summing n floats is about n * 1e-16), so only sums closer than this are added exactly
_EXACT_CLOSE = 1e-6


def sums_to_one(values: Iterable[Prob]) -> bool:
    """Exact probabilities (Fractions) must sum to exactly 1, decimals to 1 within the tolerance.

    A float sum decides first; Fractions are added only when that sum is close to 1.

    >>> sums_to_one([Fraction(1, 3), Fraction(2, 3)]), sums_to_one([Fraction(1, 3), 0.666667])
    (True, True)
    >>> sums_to_one([Fraction(1, 3), Fraction(1, 3)]), sums_to_one([Fraction(1, 3), Fraction(666667, 1000000)])
    (False, False)
    """
    vals = values if isinstance(values, (list, tuple)) else list(values)
    total = math.fsum(map(float, vals))
    if not all(type(v) is Fraction for v in vals):
        return abs(total - 1.0) <= DECIMAL_TOLERANCE
    if abs(total - 1.0) > _EXACT_CLOSE:
        return False
    return sum(vals, Fraction(0)) == 1


@dataclass(frozen=True)
class Acceptance:
    """An infinite-play objective instead of reachability (docs/semantics.md, "Objectives").

    ``buchi``: every set of ``sets`` is visited infinitely often (one set: GF a; safety G !b is
    Büchi with every state accepting and b avoided). ``cobuchi``: the play eventually stays inside
    ``sets[0]`` (FG a). With an acceptance the model has no targets: no state is absorbing but the
    avoid states (absorbing and losing, as for reachability).

    >>> Acceptance("buchi", (frozenset({1}),)).label()
    'GF'
    """

    kind: str
    sets: tuple[frozenset[int], ...]

    def __post_init__(self) -> None:
        if self.kind not in ("buchi", "cobuchi") or not self.sets or (self.kind == "cobuchi" and len(self.sets) != 1):
            raise ValueError(f"bad acceptance {self.kind!r} with {len(self.sets)} sets")

    def label(self) -> str:
        return "GF" if self.kind == "buchi" else "FG"


@dataclass(frozen=True)
class Pomdp:
    """A validated POMDP with dense ids. Build one with :class:`PomdpBuilder`."""

    name: str
    state_names: tuple[str, ...]
    action_names: tuple[str, ...]
    obs_names: tuple[str, ...]
    obs: tuple[int, ...]  # state -> observation id
    #: state -> action -> ((successor, probability), ...), successors sorted, probabilities > 0;
    #: flat arrays read through row views (a tuple of such mappings is converted on construction)
    trans: Transitions
    initial: tuple[tuple[int, Prob], ...]  # initial distribution, support only positive entries
    targets: frozenset[int]
    avoid: frozenset[int] = field(default_factory=frozenset)
    #: None: almost-sure reachability of ``targets``; else the infinite-play objective (no targets)
    acceptance: Acceptance | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.trans, Transitions):
            object.__setattr__(self, "trans", Transitions.from_rows(self.trans))

    @property
    def num_states(self) -> int:
        return len(self.state_names)

    @property
    def num_actions(self) -> int:
        return len(self.action_names)

    @property
    def num_obs(self) -> int:
        return len(self.obs_names)

    def enabled(self, s: int) -> tuple[int, ...]:
        """Enabled actions of state ``s`` (sorted ids); empty for absorbing targets/avoid."""
        t = self.trans
        return tuple(t.choice_action[t.state_ptr[s]:t.state_ptr[s + 1]])

    def succ(self, s: int, a: int) -> tuple[int, ...]:
        """Support of δ(s, a), sorted."""
        return tuple(t for t, _ in self.trans[s][a])

    def initial_support(self) -> tuple[int, ...]:
        return tuple(sorted(s for s, _ in self.initial))

    def obs_enabled(self) -> list[tuple[int, ...]]:
        """Observation -> the actions enabled in its non-absorbing states (validated equal)."""
        out: list[tuple[int, ...]] = [()] * self.num_obs
        ptr = self.trans.state_ptr
        for s in range(self.num_states):
            if ptr[s + 1] > ptr[s]:
                out[self.obs[s]] = self.enabled(s)
        return out

    def fingerprint(self) -> str:
        """A stable hash of the model's content (names included), for provenance headers.

        Computed once per model (a model is immutable) and kept.
        """
        cached = self.__dict__.get("_fingerprint")
        if cached is None:
            cached = self._compute_fingerprint()
            object.__setattr__(self, "_fingerprint", cached)
        return cached

    def _compute_fingerprint(self) -> str:
        h = hashlib.sha256()
        for part in (self.state_names, self.action_names, self.obs_names, self.obs):
            h.update(repr(part).encode())
        # the text hashed is that of f"{s},{a}:{[(t, str(p)) for t, p in trans[s][a]]};" for
        # every state and action (ascending), made from the arrays directly
        t = self.trans
        sp, ca, cp, succ, pid = t.state_ptr, t.choice_action, t.choice_ptr, t.succ, t.prob_id
        written = [repr(str(p)) for p in t.prob_values]
        parts: list[str] = []
        for s in range(len(t)):
            for c in range(sp[s], sp[s + 1]):
                pairs = ", ".join([f"({succ[k]}, {written[pid[k]]})" for k in range(cp[c], cp[c + 1])])
                parts.append(f"{s},{ca[c]}:[{pairs}];")
            if len(parts) > 4096:
                h.update("".join(parts).encode())
                parts.clear()
        h.update("".join(parts).encode())
        h.update(repr(sorted((s, str(p)) for s, p in self.initial)).encode())
        h.update(repr((sorted(self.targets), sorted(self.avoid))).encode())
        if self.acceptance is not None:  # reachability models keep their fingerprints
            h.update(repr((self.acceptance.kind, [sorted(x) for x in self.acceptance.sets])).encode())
        return h.hexdigest()[:16]


class PomdpBuilder:
    """Collects a model entry by entry, remembering source lines, then validates in :meth:`build`.

    Names are registered on first use unless the reader declared them with ``declare_*``; a reader
    that has a fixed state list passes ``strict_states=True`` so unknown names are errors.
    """

    def __init__(self, path: str | None = None, name: str | None = None) -> None:
        self.path = path
        self.name = name or "model"
        self._states: dict[str, int] = {}
        self._actions: dict[str, int] = {}
        self._obs: dict[str, int] = {}
        #: state -> observation id (-1: not given yet), and the lines they were given on
        self._obs_arr = array("i")
        self._obs_line: dict[int, int] = {}
        #: rows given entry by entry: state -> action -> successor -> probability
        self._trans: dict[int, dict[int, dict[int, Prob]]] = {}
        #: whole rows from :meth:`try_add_row`, in arrival order: (state, action) and the row's
        #: successors (sorted) with their probabilities' ids in ``_table``
        self._fast_state = array("i")
        self._fast_action = array("i")
        self._fast_ptr = array("q", [0])
        self._fast_succ = array("i")
        self._fast_pid = array("i")
        self._table = ProbabilityTable()
        self._row_memo: dict[tuple[tuple[type, ...], tuple[object, ...]], object] = {}
        # the same memo by the probability objects' identities (a generator passes the same
        # Fraction objects row after row, and hashing a Fraction costs a modular power): each
        # entry keeps its objects, so their ids cannot be reused while it is there
        self._row_memo_by_id: dict[tuple[int, ...], tuple[tuple[object, ...], object]] = {}
        self._trans_line: dict[tuple[int, int], int] = {}
        self._state_line: dict[int, int] = {}  # only the states whose line is known
        self._initial: dict[int, Prob] = {}
        self._initial_line: int | None = None
        self._targets: set[int] = set()
        self._avoid: set[int] = set()
        #: an infinite-play objective (:meth:`set_acceptance`): the model then needs no targets
        self._acceptance: tuple[str, tuple[set[int], ...]] | None = None
        self.strict_states = False
        self.strict_actions = False

    # -- errors -------------------------------------------------------------------------------
    def error(self, message: str, line: int | None = None) -> ModelError:
        return ModelError(message, self.path, line)

    # -- names --------------------------------------------------------------------------------
    def declare_states(self, names: Sequence[str], line: int | None = None) -> None:
        for n in names:
            if n in self._states:
                raise self.error(f"state {n!r} is declared twice", line)
            self._states[n] = len(self._states)
            if line is not None:
                self._state_line[self._states[n]] = line
        self.strict_states = True

    def declare_actions(self, names: Sequence[str], line: int | None = None) -> None:
        for n in names:
            if n in self._actions:
                raise self.error(f"action {n!r} is declared twice", line)
            self._actions[n] = len(self._actions)
        self.strict_actions = True

    def state(self, name: str, line: int | None = None) -> int:
        name = str(name)
        if name not in self._states:
            if self.strict_states:
                known = ", ".join(list(self._states)[:8])
                raise self.error(f"unknown state {name!r} (expected one of: {known}...)", line)
            self._states[name] = len(self._states)
            if line is not None:
                self._state_line[self._states[name]] = line
        return self._states[name]

    def action(self, name: str, line: int | None = None) -> int:
        name = str(name)
        if name not in self._actions:
            if self.strict_actions:
                raise self.error(
                    f"unknown action {name!r} (expected one of: {', '.join(self._actions)})", line
                )
            self._actions[name] = len(self._actions)
        return self._actions[name]

    def observation(self, name: str) -> int:
        name = str(name)
        if name not in self._obs:
            self._obs[name] = len(self._obs)
        return self._obs[name]

    # -- entries ------------------------------------------------------------------------------
    def set_observation(self, state: str, obs: str, line: int | None = None) -> None:
        s = self.state(state, line)
        arr = self._obs_arr
        if s < len(arr) and arr[s] >= 0:
            raise self.error(f"state {state!r} has two observations", line)
        if s >= len(arr):
            arr.extend([-1] * (max(s + 1, len(self._states)) - len(arr)))
        arr[s] = self.observation(obs)
        if line is not None:
            self._obs_line[s] = line

    def add_transition(
        self, state: str, action: str, succ: str, prob: Prob | str, line: int | None = None
    ) -> None:
        s = self.state(state, line)
        a = self.action(action, line)
        t = self.state(succ, line)
        p = self._prob(prob, line)
        row = self._trans.setdefault(s, {}).setdefault(a, {})  # a row also given whole is merged in build
        if line is not None:
            self._trans_line.setdefault((s, a), line)
        prev = row.get(t)
        row[t] = p if prev is None else add_probabilities(prev, p)

    def try_add_row(self, state: str, action: str, dist: Mapping[str, object]) -> bool:
        """Add ``dist`` (successor -> probability) as the whole row of (state, action) and return
        True, or add nothing and return False when it needs the entry-by-entry checks.

        The fast path for readers that have a whole distribution at once (a big model's time goes
        here): names are looked up in bulk, and rows with the same written probabilities share one
        parse and one sum check. Anything unusual (a row given twice, names not declared or
        repeated, a bad probability, a wrong sum) returns False, so that the reader's own
        ``enable_action``/``add_transition`` calls report it with the usual message.
        """
        ids = self._states
        s = ids.get(state)
        a = self._actions.get(action)
        if s is None or a is None or not dist:
            return False
        slow = self._trans.get(s)
        if slow is not None and a in slow:
            return False
        try:
            # declared names are distinct strings, so their ids are distinct
            succ = list(map(ids.__getitem__, dist))
        except (KeyError, TypeError):
            return False  # a name not declared
        raw = tuple(dist.values())
        by_id = tuple(map(id, raw))
        seen = self._row_memo_by_id.get(by_id)
        if seen is not None and all(map(operator.is_, seen[0], raw)):
            info = seen[1]
        else:
            try:
                key = (tuple(map(type, raw)), raw)  # 1 and 1.0 are different probabilities here
                info = self._row_memo.get(key)
            except TypeError:
                return False  # a value that is not a number or a string
            if info is None:
                info = self._parse_row(raw)
                if len(self._row_memo) < _PARSED_MAX:
                    self._row_memo[key] = info
            if len(self._row_memo_by_id) < _PARSED_MAX:
                self._row_memo_by_id[by_id] = (raw, info)
        if info is False:
            return False
        pids, keep = info  # type: ignore[misc]
        if keep is not None:
            succ = [t for t, k in zip(succ, keep) if k]
            pids = [q for q, k in zip(pids, keep) if k]
        if len(succ) == 2:
            if succ[0] > succ[1]:
                succ = [succ[1], succ[0]]
                pids = [pids[1], pids[0]]
        elif len(succ) > 2:
            order = sorted(range(len(succ)), key=succ.__getitem__)
            succ = [succ[i] for i in order]
            pids = [pids[i] for i in order]
        self._fast_state.append(s)
        self._fast_action.append(a)
        self._fast_succ.extend(succ)
        self._fast_pid.extend(pids)
        self._fast_ptr.append(len(self._fast_succ))
        return True

    def _parse_row(self, raw: tuple[object, ...]) -> tuple[tuple[int, ...], tuple[bool, ...] | None] | bool:
        """Probability ids and which are positive (None: all), or False if not a distribution."""
        try:
            probs = tuple(parse_probability(p) for p in raw)  # type: ignore[arg-type]
        except (ValueError, ZeroDivisionError, TypeError):
            return False
        if not sums_to_one(probs):
            return False
        keep = tuple(p > 0 for p in probs)
        return tuple(map(self._table.index, probs)), None if all(keep) else keep

    def enable_action(self, state: str, action: str, line: int | None = None) -> None:
        """Declare (s, a) enabled even before any transition is added (readers of DRN need it)."""
        s = self.state(state, line)
        a = self.action(action, line)
        self._trans.setdefault(s, {}).setdefault(a, {})
        if line is not None:
            self._trans_line.setdefault((s, a), line)

    def set_initial(self, dist: Mapping[str, Prob | str], line: int | None = None) -> None:
        self._initial = {}
        self._initial_line = line
        for name, p in dist.items():
            s = self.state(name, line)
            p = self._prob(p, line)
            prev = self._initial.get(s)
            self._initial[s] = p if prev is None else add_probabilities(prev, p)

    def add_target(self, state: str, line: int | None = None) -> None:
        self._targets.add(self.state(state, line))

    def add_avoid(self, state: str, line: int | None = None) -> None:
        self._avoid.add(self.state(state, line))

    @property
    def has_acceptance(self) -> bool:
        """An infinite-play objective was set (:meth:`set_acceptance`): no targets needed, and a
        state without actions gets self-loops instead of being an error."""
        return self._acceptance is not None

    def set_acceptance(self, kind: str, sets: Sequence[Iterable[str]]) -> None:
        """Büchi (``buchi``: each set visited infinitely often) or co-Büchi (``cobuchi``) sets of
        state names instead of targets (compiler/objective.py gives them)."""
        self._acceptance = (kind, tuple({self.state(n) for n in names} for names in sets))

    def _prob(self, prob: Prob | str, line: int | None) -> Prob:
        try:
            return parse_probability(prob)
        except (ValueError, ZeroDivisionError) as exc:
            raise self.error(f"expected a probability (number or p/q in [0, 1]), got {prob!r}: {exc}", line) from None

    # -- validation ---------------------------------------------------------------------------
    def state_names(self) -> list[str]:
        return list(self._states)

    def build(self) -> Pomdp:
        names = list(self._states)
        n = len(names)
        if n == 0:
            raise self.error("the model has no states")
        if not self._initial:
            raise self.error("the model has no initial state", self._initial_line)
        if not sums_to_one(self._initial.values()):
            total = sum(float(v) for v in self._initial.values())
            raise self.error(f"initial probabilities sum to {total:g}, expected 1", self._initial_line)
        if not self._targets and self._acceptance is None:
            raise self.error("the target set is empty (give targets in the model or with --target)")
        absorbing = self._targets | self._avoid
        if self._acceptance is not None:
            self._loop_dead_ends(n, absorbing)

        trans = self._build_transitions(n, names, absorbing)
        sp, ca = trans.state_ptr, trans.choice_action

        obs_arr = self._obs_arr
        if any(z >= 0 for z in obs_arr):
            if len(obs_arr) < n:
                obs_arr.extend([-1] * (n - len(obs_arr)))
            missing = next((s for s in range(n) if obs_arr[s] < 0), None)
            if missing is not None:
                raise self.error(f"state {names[missing]!r} has no observation")
            obs = tuple(obs_arr)
            obs_names = tuple(self._obs)
        else:  # fully observable: every state is its own observation
            obs = tuple(range(n))
            obs_names = tuple(names)

        first_of_obs: dict[int, int] = {}
        for s in range(n):
            lo, hi = sp[s], sp[s + 1]
            if lo == hi:
                continue
            z = obs[s]
            r = first_of_obs.get(z)
            if r is None:
                first_of_obs[z] = s
                continue
            if ca[sp[r]:sp[r + 1]] != ca[lo:hi]:
                line = self._obs_line.get(s)
                raise self.error(
                    f"states {names[r]!r} and {names[s]!r} share observation {obs_names[z]!r} but have "
                    f"different enabled actions ({self._action_list(trans[r])} vs {self._action_list(trans[s])})",
                    line if line is not None else self._state_line.get(s),
                )
        return Pomdp(
            name=self.name,
            state_names=tuple(names),
            action_names=tuple(self._actions),
            obs_names=obs_names,
            obs=obs,
            trans=trans,
            initial=tuple(sorted((s, p) for s, p in self._initial.items() if p > 0)),
            targets=frozenset(self._targets),
            avoid=frozenset(self._avoid - self._targets),
            acceptance=None if self._acceptance is None else Acceptance(
                self._acceptance[0], tuple(frozenset(x) for x in self._acceptance[1])),
        )

    def _loop_dead_ends(self, n: int, absorbing: set[int]) -> None:
        """With an infinite-play objective a state without actions stays where it is, whatever is
        played (as PRISM and Storm fix deadlocks): a self-loop for each action of its observation
        (those of another state observed alike), or for every action when it is alone in it."""
        has_rows = set(self._fast_state) | {s for s, row in self._trans.items() if row}
        dead = [s for s in range(n) if s not in has_rows and s not in absorbing]
        if not dead:
            return
        obs = self._obs_arr
        acts_of_obs: dict[int, set[int]] = {}
        for s, a in zip(self._fast_state, self._fast_action):
            if s < len(obs):
                acts_of_obs.setdefault(obs[s], set()).add(a)
        for s, row in self._trans.items():
            if row and s < len(obs):
                acts_of_obs.setdefault(obs[s], set()).update(row)
        for s in dead:
            z = obs[s] if s < len(obs) else -1
            for a in sorted(acts_of_obs.get(z) or range(len(self._actions))):
                self._trans.setdefault(s, {})[a] = {s: Fraction(1)}

    def _fast_order(self, num_actions: int) -> tuple[list[int] | range, bool]:
        """The whole rows in (state, action) order (usually the order they came in), and whether
        that is their arrival order with no (state, action) given twice."""
        fs, fa = self._fast_state, self._fast_action
        prev = -1
        for s, a in zip(fs, fa):  # no list of keys unless needed (a big model has many rows)
            key = s * num_actions + a
            if key <= prev:
                break
            prev = key
        else:
            return range(len(fs)), True
        keys = [s * num_actions + a for s, a in zip(fs, fa)]
        return sorted(range(len(keys)), key=keys.__getitem__), False

    def _build_transitions(self, n: int, names: list[str], absorbing: set[int]) -> Transitions:
        """Merge the whole rows and the entry-by-entry rows into arrays, checking each row."""
        num_actions = len(self._actions) + 1
        order, in_order = self._fast_order(num_actions)
        if in_order and not self._trans:
            return self._compact_fast_rows(n, names, absorbing)
        w = TransitionsWriter(self._table)
        fs, fa, fp = self._fast_state, self._fast_action, self._fast_ptr
        f_succ, f_pid, values = self._fast_succ, self._fast_pid, self._table.values
        slow_rows, j, total = self._trans, 0, len(order)
        for s in range(n):
            fast: dict[int, list[int]] = {}  # action -> whole rows of (s, action)
            while j < total and fs[order[j]] == s:
                fast.setdefault(fa[order[j]], []).append(order[j])
                j += 1
            slow = slow_rows.get(s)
            if s not in absorbing:
                actions = sorted(set(fast) | set(slow)) if slow else fast
                for a in actions:
                    rows = fast.get(a, ())
                    entries = slow.get(a) if slow else None
                    if len(rows) == 1 and not entries:  # checked by try_add_row
                        i = rows[0]
                        w.add_choice_ids(a, f_succ[fp[i]:fp[i + 1]], f_pid[fp[i]:fp[i + 1]])
                        continue
                    dist: dict[int, Prob] = dict(entries) if entries else {}
                    for i in rows:
                        for k in range(fp[i], fp[i + 1]):
                            t = f_succ[k]
                            prev, p = dist.get(t), values[f_pid[k]]
                            dist[t] = p if prev is None else add_probabilities(prev, p)
                    w.add_choice(a, self._checked_row(s, a, dist, names))
                if not actions:
                    raise self.error(
                        f"state {names[s]!r} is neither a target nor an avoid state but has no action",
                        self._state_line.get(s),
                    )
            w.end_state()
        return w.finish()

    def _compact_fast_rows(self, n: int, names: list[str], absorbing: set[int]) -> Transitions:
        """The usual case of a big model: every row came whole, in order. The rows of absorbing
        states are dropped in place and the arrays become the model's (no second copy); the
        builder cannot build again."""
        fs, fa, fp = self._fast_state, self._fast_action, self._fast_ptr
        succ, pid = self._fast_succ, self._fast_pid
        state_ptr = array("q", [0])
        rows, j, c, w, old_end = len(fs), 0, 0, 0, 0
        for s in range(n):
            keep = s not in absorbing
            first = c
            while j < rows and fs[j] == s:
                lo, hi = old_end, fp[j + 1]
                old_end = hi
                if keep:
                    if w != lo:
                        succ[w:w + hi - lo] = succ[lo:hi]
                        pid[w:w + hi - lo] = pid[lo:hi]
                    w += hi - lo
                    fa[c] = fa[j]
                    c += 1
                    fp[c] = w
                j += 1
            if keep and c == first:
                raise self.error(
                    f"state {names[s]!r} is neither a target nor an avoid state but has no action",
                    self._state_line.get(s),
                )
            state_ptr.append(c)
        del succ[w:], pid[w:], fa[c:], fp[c + 1:]
        self._fast_state = self._fast_action = self._fast_ptr = self._fast_succ = self._fast_pid = None  # type: ignore[assignment]
        return Transitions(state_ptr, fa, fp, succ, pid, self._table.values)

    def _checked_row(self, s: int, a: int, row: dict[int, Prob], names: list[str]) -> list[tuple[int, Prob]]:
        line = self._trans_line.get((s, a))
        if not row:
            raise self.error(f"action {self._action_name(a)!r} of state {names[s]!r} has no successors", line)
        if not sums_to_one(row.values()):
            total = sum(float(v) for v in row.values())
            raise self.error(
                f"probabilities of state {names[s]!r}, action {self._action_name(a)!r} sum to {total:g}, expected 1",
                line,
            )
        return sorted((t, p) for t, p in row.items() if p > 0)

    def _action_name(self, a: int) -> str:
        return list(self._actions)[a]

    def _action_list(self, row: Mapping[int, object]) -> str:
        return "[" + ", ".join(self._action_name(a) for a in sorted(row)) + "]"
