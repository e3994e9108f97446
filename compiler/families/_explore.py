"""Families described as a step function over tuples, expanded by reachability.

Storm's gridworlds (:mod:`~pomsat.compiler.families._explore`) are guarded-command programs: a state is
a valuation of a few variables, each action is enabled under a guard and yields a distribution over
valuations. Writing each family as such a step function and exploring from the initial valuation
gives exactly the reachable states, with no hand-counted product. Exploration stops at goal and
bad states (they are absorbing targets / avoid states in pomsat); a reached state with no enabled
action (a deadlock, which Storm would give a self-loop) is an avoid state labelled ``deadlock``.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from fractions import Fraction
from typing import Callable, ClassVar, Hashable, Mapping, Sequence

from pomsat.compiler.families._common import FamilyBuilder
from pomsat.compiler.model import Pomdp

State = Hashable
Dist = dict[State, Fraction]


def add(dist: Dist, state: State, p: Fraction) -> None:
    """``dist[state] += p`` (probability-zero branches are dropped, as Storm drops them).

    >>> d: Dist = {}
    >>> add(d, (1,), Fraction(1, 2)); add(d, (1,), Fraction(1, 4)); add(d, (2,), Fraction(0))
    >>> d
    {(1,): Fraction(3, 4)}
    """
    if p:
        dist[state] = dist.get(state, Fraction(0)) + p


def product(*dists: Sequence[tuple[Fraction, object]]) -> list[tuple[Fraction, tuple[object, ...]]]:
    """The product of independent branch lists ``[(p, update), …]``: ``[(p1·p2…, (u1, u2, …))]``.

    >>> product([(Fraction(1, 2), 'a'), (Fraction(1, 2), 'b')], [(Fraction(1), 'x')])
    [(Fraction(1, 2), ('a', 'x')), (Fraction(1, 2), ('b', 'x'))]
    """
    out: list[tuple[Fraction, tuple[object, ...]]] = [(Fraction(1), ())]
    for branches in dists:
        out = [(p * q, us + (u,)) for p, us in out for q, u in branches]
    return out


@dataclass(frozen=True)
class GridRadius:
    """The parameters of a gridworld with agents: grid size N and view radius R (Evade, Intercept,
    Avoid). A family subclasses it with its ``FAMILY`` name and smallest ``MIN_SIZE``.

    >>> class Demo(GridRadius):
    ...     FAMILY = "Demo"
    >>> Demo(5, 1)
    Demo(size=5, radius=1)
    >>> Demo(2, 1)
    Traceback (most recent call last):
    ...
    ValueError: Demo needs N >= 4 and R >= 0, got N=2, R=1
    """

    FAMILY: ClassVar[str] = ""
    MIN_SIZE: ClassVar[int] = 4
    size: int  # N
    radius: int  # R

    def __post_init__(self) -> None:
        if self.size < self.MIN_SIZE or self.radius < 0:
            raise ValueError(f"{self.FAMILY} needs N >= {self.MIN_SIZE} and R >= 0, "
                             f"got N={self.size}, R={self.radius}")


@dataclass(frozen=True)
class Program:
    """A family as a program: actions, an initial state and what each state does and shows."""

    name: str
    actions: tuple[str, ...]
    initial: State
    step: Callable[[State], Mapping[str, Dist]]
    observe: Callable[[State], str]
    is_goal: Callable[[State], bool]
    is_bad: Callable[[State], bool]
    state_name: Callable[[State], str]
    #: further labels: label -> predicate (``--target label:NAME`` selects them)
    labels: Mapping[str, Callable[[State], bool]] = ()  # type: ignore[assignment]

    def reachable(self) -> tuple[list[State], dict[State, Mapping[str, Dist]]]:
        """The states reached from ``initial`` (breadth first) and the rows of the live ones."""
        order: list[State] = [self.initial]
        seen = {self.initial}
        rows: dict[State, Mapping[str, Dist]] = {}
        queue = deque(order)
        while queue:
            s = queue.popleft()
            if self.is_goal(s) or self.is_bad(s):
                continue
            row = self.step(s)
            if not row:
                continue
            rows[s] = row
            for dist in row.values():
                for t in dist:
                    if t not in seen:
                        seen.add(t)
                        order.append(t)
                        queue.append(t)
        return order, rows


def build(program: Program, targets: tuple[str, ...] = (), avoid: tuple[str, ...] = ()) -> Pomdp:
    """The POMDP of ``program``: its reachable states, goal states as targets, bad states (not
    goal) and deadlocks as avoid states; ``targets``/``avoid`` specs replace them."""
    order, rows = program.reachable()
    names = {s: program.state_name(s) for s in order}
    if len(set(names.values())) != len(order):
        raise ValueError(f"{program.name}: two states share a name")
    fb = FamilyBuilder(program.name)
    fb.declare([names[s] for s in order], program.actions)
    goal, bad, deadlock = [], [], []
    for s in order:
        fb.observe(names[s], program.observe(s))
        if program.is_goal(s):
            goal.append(names[s])
        elif program.is_bad(s):
            bad.append(names[s])
        elif s not in rows:
            deadlock.append(names[s])
        row = rows.get(s)
        if row is None:
            fb.absorbing(names[s], program.actions[:1])
            continue
        for action in program.actions:
            if action in row:
                fb.move(names[s], action, {names[t]: p for t, p in row[action].items()})
    fb.label("bad", bad)
    fb.label("deadlock", deadlock)
    for label, pred in dict(program.labels).items():
        fb.label(label, [names[s] for s in order if pred(s)])
    return fb.finish({names[program.initial]: 1}, goal, bad + deadlock, targets, avoid)


#: the robot's four compass moves on a grid whose y axis points south: action -> (dx, dy)
MOVES: dict[str, tuple[int, int]] = {"north": (0, -1), "south": (0, 1), "east": (1, 0), "west": (-1, 0)}


def clamp(v: int, lo: int, hi: int) -> int:
    """``v`` clamped into ``lo..hi``.

    >>> clamp(-1, 0, 5), clamp(7, 0, 5), clamp(3, 0, 5)
    (0, 5, 3)
    """
    return max(lo, min(hi, v))


def slip(v: int, d: int, lo: int, hi: int, p_slip: Fraction) -> list[tuple[Fraction, int]]:
    """A move by ``d`` (±1) that goes two cells instead with probability ``p_slip``, clamped.

    >>> slip(4, 1, 0, 5, Fraction(1, 10))
    [(Fraction(9, 10), 5), (Fraction(1, 10), 5)]
    """
    out = [(1 - p_slip, clamp(v + d, lo, hi))]
    if p_slip:
        out.append((p_slip, clamp(v + 2 * d, lo, hi)))
    return out


def flag(b: bool) -> str:
    """``1``/``0`` for observation and state names."""
    return "1" if b else "0"
