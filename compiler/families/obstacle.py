"""Obstacle (Storm's gridworlds, CAV 2021): find the exit of an N×N grid with five known static
obstacles, blind but for "am I done" and "have I crashed".

After the Obstacle benchmark of Junges, Jansen and Seshia, "Enforcing almost-sure reachability in
POMDPs" (CAV 2021), as Storm's gridworld collection describes it; written here from that
description (the program below is ours).

Our reading
-----------
* Cells ``(x, y)``, ``0 ≤ x, y < N``; the exit is ``(N−1, N−1)``. Obstacles at ``(N−2, N−2)``,
  ``(N−1, 1)``, ``(1, 0)``, ``(N−1, N−2)``, ``(N−4, N−2)``.
* ``init``: action ``placement`` puts the robot uniformly on one of ``(N−3, N−2)``, ``(1, 1)``,
  ``(2, 1)``, ``(1, 3)``.
* Actions ``north`` (y−1), ``south`` (y+1), ``east`` (x+1), ``west`` (x−1): one cell with
  probability 9/10, two cells with 1/10 (slipping), clamped at the border.
* Observations: whether the robot is placed, at the exit, on an obstacle (``start1_done0_crash0``).
* Targets: the exit; avoid: the obstacles (``label:crash``).

Reachable states (exploration stops at the goal and the avoid states, as Storm's builder does
for the property; "Storm": the same count and observation count as Storm 2.0 building its own
model of the family for that instance, checked once by hand, not in the tests):

====== ====== =======
preset states Storm
====== ====== =======
``4``  17
``5``  26
``6``  37     yes
``7``  50
``8``  65
``10`` 101
====== ====== =======
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from pomsat.compiler.families._explore import Dist, Program, add, build, flag, slip
from pomsat.compiler.model import Pomdp

ACTIONS = ("placement", "north", "south", "east", "west")
SLIP = Fraction(1, 10)


@dataclass(frozen=True)
class ObstacleParams:
    size: int  # N

    def __post_init__(self) -> None:
        if self.size < 4:
            raise ValueError(f"Obstacle needs N >= 4, got {self.size}")


#: the size parameter ``pomsat instances --calibrate`` walks (the other parameters stay)
SIZE = "size"
PRESETS: dict[str, ObstacleParams] = {str(n): ObstacleParams(n) for n in (4, 5, 6, 7, 8, 10)}
ALIASES: dict[str, str] = {f"obstacle{n}": str(n) for n in (4, 5, 6, 7, 8, 10)}

State = tuple[bool, int, int]  # started, x, y


def obstacles(n: int) -> frozenset[tuple[int, int]]:
    """The five obstacle cells of an N×N grid.

    >>> sorted(obstacles(6))
    [(1, 0), (2, 4), (4, 4), (5, 1), (5, 4)]
    """
    m = n - 1
    return frozenset({(m - 1, m - 1), (m, 1), (1, 0), (m, m - 1), (m - 3, m - 1)})


def program(params: ObstacleParams) -> Program:
    n = params.size
    m = n - 1
    obst = obstacles(n)
    done = lambda s: s[0] and s[1] == m and s[2] == m  # noqa: E731
    crash = lambda s: (s[1], s[2]) in obst  # noqa: E731

    def step(s: State) -> dict[str, Dist]:
        started, x, y = s
        if not started:
            dist: Dist = {}
            for cell in ((m - 2, m - 1), (1, 1), (2, 1), (1, 3)):
                add(dist, (True, *cell), Fraction(1, 4))
            return {"placement": dist}
        if done(s):
            return {}
        row: dict[str, Dist] = {}
        for action, axis, d in (("north", 1, -1), ("south", 1, 1), ("east", 0, 1), ("west", 0, -1)):
            dist = {}
            for p, v in slip((x, y)[axis], d, 0, m, SLIP):
                add(dist, (True, v, y) if axis == 0 else (True, x, v), p)
            row[action] = dist
        return row

    return Program(
        name=f"obstacle-{n}",
        actions=ACTIONS,
        initial=(False, 0, 0),
        step=step,
        observe=lambda s: f"start{flag(s[0])}_done{flag(done(s))}_crash{flag(crash(s))}",
        is_goal=done,
        is_bad=lambda s: crash(s) and not done(s),
        state_name=lambda s: f"x{s[1]}y{s[2]}" if s[0] else "init",
        labels={"crash": crash},
    )


def generate(params: ObstacleParams, targets: tuple[str, ...] = (), avoid: tuple[str, ...] = ()) -> Pomdp:
    """The Obstacle POMDP of ``params``; ``targets``/``avoid`` specs replace exit / obstacles."""
    return build(program(params), targets, avoid)
