"""A model's transition structure in flat arrays (compressed sparse rows), not Python objects.

It exists because a big model held as a tuple of dicts of tuples of ``(successor, probability)``
pairs took about nine times its file's size in memory: one Python object per transition. Here a
model with ``T`` transitions costs about ``8 T`` bytes:

* ``state_ptr[s]:state_ptr[s+1]`` are the choices (state-action pairs) of state ``s``, actions
  ascending (``choice_action``);
* ``choice_ptr[c]:choice_ptr[c+1]`` are the transitions of choice ``c``, successors ascending
  (``succ``), each with an index into ``prob_values``, the model's distinct probabilities (kept as
  written: ``Fraction`` for exact ones, ``float`` for decimals; models repeat a handful of values).

The old shape is kept as a read-only view, so every encoder, the verifier and the writers read
``pomdp.trans[s][a]`` as before (a tuple of ``(successor, probability)`` pairs, made on access);
vectorised code takes the arrays themselves (:meth:`Transitions.edges`).
"""

from __future__ import annotations

from array import array
from collections.abc import Mapping
from typing import Any, Iterable, Iterator, Sequence

Prob = Any  # Fraction | float; pomsat.compiler.model defines the alias (this module must not import it)

_INDEX = "q"  # pointers
_ID = "i"  # state, action and probability ids


class ProbabilityTable:
    """Distinct probabilities, numbered in first-seen order; ``1`` and ``1.0`` stay different.

    >>> from fractions import Fraction
    >>> t = ProbabilityTable()
    >>> t.index(Fraction(1, 2)), t.index(0.5), t.index(Fraction(1, 2)), t.values
    (0, 1, 0, [Fraction(1, 2), 0.5])
    """

    def __init__(self) -> None:
        self.values: list[Prob] = []
        self._ids: dict[tuple[type, Prob], int] = {}

    def index(self, p: Prob) -> int:
        key = (type(p), p)
        i = self._ids.get(key)
        if i is None:
            i = self._ids[key] = len(self.values)
            self.values.append(p)
        return i


class Row(Mapping):
    """The choices of one state as a read-only mapping action -> ((successor, probability), ...)."""

    __slots__ = ("_t", "_lo", "_acts")

    def __init__(self, t: "Transitions", s: int) -> None:
        self._t = t
        self._lo = t.state_ptr[s]
        self._acts = t.choice_action[self._lo:t.state_ptr[s + 1]]

    def __getitem__(self, a: int) -> tuple[tuple[int, Prob], ...]:
        try:
            c = self._lo + self._acts.index(a)
        except (ValueError, TypeError):
            raise KeyError(a) from None
        return self._t.choice(c)

    def __contains__(self, a: object) -> bool:
        try:
            return a in self._acts
        except TypeError:
            return False

    def __iter__(self) -> Iterator[int]:
        return iter(self._acts)

    def __len__(self) -> int:
        return len(self._acts)

    def __bool__(self) -> bool:
        return len(self._acts) > 0

    def items(self) -> list[tuple[int, tuple[tuple[int, Prob], ...]]]:  # type: ignore[override]
        choice, lo = self._t.choice, self._lo
        return [(a, choice(lo + i)) for i, a in enumerate(self._acts)]

    def values(self) -> list[tuple[tuple[int, Prob], ...]]:  # type: ignore[override]
        choice, lo = self._t.choice, self._lo
        return [choice(lo + i) for i in range(len(self._acts))]

    def keys(self) -> list[int]:  # type: ignore[override]
        return list(self._acts)

    def __repr__(self) -> str:
        return repr(dict(self.items()))


class Transitions(Sequence):
    """State -> :class:`Row`, backed by flat arrays (see the module docstring).

    >>> from fractions import Fraction
    >>> t = Transitions.from_rows([{1: ((0, Fraction(1, 2)), (1, Fraction(1, 2))), 0: ((1, 1.0),)}, {}])
    >>> len(t), sorted(t[0]), t[0][1], bool(t[1]), t.num_transitions
    (2, [0, 1], ((0, Fraction(1, 2)), (1, Fraction(1, 2))), False, 3)
    >>> t == ({0: ((1, 1.0),), 1: ((0, Fraction(1, 2)), (1, Fraction(1, 2)))}, {})
    True
    """

    __slots__ = ("state_ptr", "choice_action", "choice_ptr", "succ", "prob_id", "prob_values")

    def __init__(self, state_ptr: array, choice_action: array, choice_ptr: array, succ: array,
                 prob_id: array, prob_values: Sequence[Prob]) -> None:
        self.state_ptr = state_ptr
        self.choice_action = choice_action
        self.choice_ptr = choice_ptr
        self.succ = succ
        self.prob_id = prob_id
        self.prob_values = tuple(prob_values)

    @classmethod
    def from_rows(cls, rows: Iterable[Mapping[int, Iterable[tuple[int, Prob]]]]) -> "Transitions":
        """The arrays of rows in the old shape (state -> action -> pairs); actions are sorted,
        pairs kept in their order."""
        w = TransitionsWriter()
        for row in rows:
            for a in sorted(row):
                w.add_choice(a, row[a])
            w.end_state()
        return w.finish()

    # -- the sequence of rows -------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.state_ptr) - 1

    def __getitem__(self, s: Any) -> Any:
        if isinstance(s, slice):
            return tuple(Row(self, i) for i in range(len(self))[s])
        if s < 0:
            s += len(self)
        if not 0 <= s < len(self):
            raise IndexError(s)
        return Row(self, s)

    def __iter__(self) -> Iterator[Row]:
        for s in range(len(self)):
            yield Row(self, s)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Transitions):
            return (self.state_ptr == other.state_ptr and self.choice_action == other.choice_action
                    and self.choice_ptr == other.choice_ptr and self.succ == other.succ
                    and [self.prob_values[i] for i in self.prob_id]
                    == [other.prob_values[i] for i in other.prob_id])
        if isinstance(other, (tuple, list)):
            return len(other) == len(self) and all(dict(r.items()) == dict(o) for r, o in zip(self, other))
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"Transitions({len(self)} states, {len(self.choice_action)} choices, {self.num_transitions} transitions)"

    # -- direct access ----------------------------------------------------------------------------
    @property
    def num_choices(self) -> int:
        return len(self.choice_action)

    @property
    def num_transitions(self) -> int:
        return len(self.succ)

    def choice(self, c: int) -> tuple[tuple[int, Prob], ...]:
        """The (successor, probability) pairs of choice ``c``."""
        lo, hi = self.choice_ptr[c], self.choice_ptr[c + 1]
        return tuple(zip(self.succ[lo:hi], map(self.prob_values.__getitem__, self.prob_id[lo:hi])))

    def edges(self) -> tuple[Any, Any, Any]:
        """Numpy arrays (state, action, successor) of every transition, in row order.

        >>> t = Transitions.from_rows([{0: ((0, 1.0),), 1: ((0, 0.5), (1, 0.5))}, {}])
        >>> [a.tolist() for a in t.edges()]
        [[0, 0, 0], [0, 1, 1], [0, 0, 1]]
        """
        import numpy as np  # noqa: PLC0415  (numpy loads only when arrays are built (start-up))

        succ = np.frombuffer(self.succ, dtype=np.int32).astype(np.int64) if len(self.succ) else np.zeros(0, np.int64)
        per_choice = np.diff(np.frombuffer(self.choice_ptr, dtype=np.int64))
        per_state = np.diff(np.frombuffer(self.state_ptr, dtype=np.int64))
        choice_state = np.repeat(np.arange(len(self), dtype=np.int64), per_state)
        actions = np.frombuffer(self.choice_action, dtype=np.int32).astype(np.int64) if len(self.choice_action) \
            else np.zeros(0, np.int64)
        return np.repeat(choice_state, per_choice), np.repeat(actions, per_choice), succ

    def nbytes(self) -> int:
        """Bytes held by the arrays (not counting the probability table)."""
        return sum(a.itemsize * len(a) for a in (self.state_ptr, self.choice_action, self.choice_ptr,
                                                 self.succ, self.prob_id))


class TransitionsWriter:
    """Appends states' choices in state order and makes a :class:`Transitions`.

    >>> w = TransitionsWriter(); w.add_choice(0, [(1, 1.0)]); w.end_state(); w.end_state()
    >>> t = w.finish(); t[0][0], len(t[1])
    (((1, 1.0),), 0)
    """

    def __init__(self, table: ProbabilityTable | None = None) -> None:
        self.table = table if table is not None else ProbabilityTable()
        self.state_ptr = array(_INDEX, [0])
        self.choice_action = array(_ID)
        self.choice_ptr = array(_INDEX, [0])
        self.succ = array(_ID)
        self.prob_id = array(_ID)

    def add_choice(self, a: int, pairs: Iterable[tuple[int, Prob]]) -> None:
        """A choice of the current state from (successor, probability) pairs."""
        index = self.table.index
        for t, p in pairs:
            self.succ.append(t)
            self.prob_id.append(index(p))
        self.choice_action.append(a)
        self.choice_ptr.append(len(self.succ))

    def add_choice_ids(self, a: int, succ: Sequence[int], prob_ids: Sequence[int]) -> None:
        """A choice of the current state from successor and probability-id arrays (same order)."""
        self.succ.extend(succ)
        self.prob_id.extend(prob_ids)
        self.choice_action.append(a)
        self.choice_ptr.append(len(self.succ))

    def end_state(self) -> None:
        self.state_ptr.append(len(self.choice_action))

    def finish(self) -> Transitions:
        return Transitions(self.state_ptr, self.choice_action, self.choice_ptr, self.succ, self.prob_id,
                           self.table.values)
