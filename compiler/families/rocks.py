"""Rocks (Storm's gridworlds, CAV 2021): on an N×N grid, two rocks are each valuable or
dangerous; the robot may sense them (reliably only when adjacent), must not step onto a dangerous
one, and must reach the east edge carrying a valuable rock if there is one.

After the Rocks benchmark of Junges, Jansen and Seshia, "Enforcing almost-sure reachability in
POMDPs" (CAV 2021), as Storm's gridworld collection describes it (two rocks); written here from that
description (the program below is ours). Not the paper's RockSample (:mod:`rocksample`).

Our reading
-----------
* Cells ``(x, y)``, start ``(0, 0)``; rock 1 at ``(1, N−2)``, rock 2 at ``(1, ⌊(N−1)/2⌋)``, each
  valuable with probability 1/2, drawn by ``placement``.
* Moves ``north`` (y−1), ``south`` (y+1), ``east`` (x+1), ``west`` (x−1): one cell with probability
  9/10, two with 1/10, clamped; a move forgets the last sensing results.
* ``r1sense``/``r2sense`` (rock not taken): the result is the rock's quality when the robot is at
  Manhattan distance ≤ 1, else right or wrong with probability 1/2 each. ``r1sample``/``r2sample``
  on the rock's cell toggles whether it is taken. Sensing and sampling are disabled on a
  dangerous rock's cell and on the east edge.
* ``finish`` on the east edge (x = N−1) ends the mission; the goal is a finished mission with a
  rock taken, or with both rocks dangerous.
* Observations: started, taken and last sensing result of each rock, finished, on the east edge,
  on a dangerous rock, goal, at / next to each rock.
* Targets: the goal; avoid: a dangerous rock's cell (``label:danger``) and deadlocks.

Reachable states (exploration stops at the goal and the avoid states, as Storm's builder does
for the property; "Storm": the same count and observation count as Storm 2.0 building its own
model of the family for that instance, checked once by hand, not in the tests):

====== ====== =======
preset states Storm
====== ====== =======
``3``  146
``4``  331
``5``  549
``6``  816
====== ====== =======
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from pomsat.compiler.families._explore import Dist, Program, add, build, flag, slip
from pomsat.compiler.model import Pomdp

ACTIONS = ("placement", "north", "south", "east", "west", "finish", "r1sample", "r1sense", "r2sample", "r2sense")
SLIP = Fraction(1, 10)
HALF = Fraction(1, 2)


@dataclass(frozen=True)
class RocksParams:
    size: int  # N

    def __post_init__(self) -> None:
        if self.size < 3:
            raise ValueError(f"Rocks needs N >= 3, got {self.size}")


#: the size parameter ``pomsat instances --calibrate`` walks (the other parameters stay)
SIZE = "size"
PRESETS: dict[str, RocksParams] = {str(n): RocksParams(n) for n in (3, 4, 5, 6)}
ALIASES: dict[str, str] = {f"rocks{n}": str(n) for n in (3, 4, 5, 6)}

#: started, done, (quality, taken, last sensing result) of rock 1 and 2, x, y
State = tuple[bool, bool, tuple[tuple[bool, bool, bool], ...], int, int]


def program(params: RocksParams) -> Program:
    n = params.size
    m = n - 1
    rocks = ((1, m - 1), (1, m // 2))
    dist_to = lambda i, s: abs(rocks[i][0] - s[3]) + abs(rocks[i][1] - s[4])  # noqa: E731
    finish = lambda s: s[0] and s[3] == m  # noqa: E731
    bad = lambda s: any(dist_to(i, s) == 0 and not s[2][i][0] for i in range(2))  # noqa: E731

    def good(s: State) -> bool:
        r = s[2]
        return finish(s) and s[1] and ((not r[0][0] and not r[1][0]) or r[0][1] or r[1][1])

    def with_rock(s: State, i: int, rock: tuple[bool, bool, bool]) -> State:
        r = list(s[2])
        r[i] = rock
        return (s[0], s[1], tuple(r), s[3], s[4])

    def step(s: State) -> dict[str, Dist]:
        started, done, r, x, y = s
        row: dict[str, Dist] = {}
        if not started:
            dist: Dist = {}
            for q1 in (True, False):
                for q2 in (True, False):
                    add(dist, (True, done, ((q1, r[0][1], r[0][2]), (q2, r[1][1], r[1][2])), x, y), HALF * HALF)
            row["placement"] = dist
            return row
        if not done:
            forgot = tuple((q, t, False) for q, t, _ in r)
            for action, axis, d in (("north", 1, -1), ("south", 1, 1), ("east", 0, 1), ("west", 0, -1)):
                dist = {}
                for p, v in slip((x, y)[axis], d, 0, m, SLIP):
                    add(dist, (True, False, forgot, v, y) if axis == 0 else (True, False, forgot, x, v), p)
                row[action] = dist
        if finish(s) or done:
            row["finish"] = {(started, True, r, x, y): Fraction(1)}
        active = not done and not bad(s) and not finish(s)
        for i in range(2):
            q, taken, last = r[i]
            if active and dist_to(i, s) == 0:
                row[f"r{i + 1}sample"] = {with_rock(s, i, (q, not taken, last)): Fraction(1)}
            if active and not taken:
                right = Fraction(1) if dist_to(i, s) <= 1 else HALF
                dist = {}
                add(dist, with_rock(s, i, (q, taken, q)), right)
                add(dist, with_rock(s, i, (q, taken, not q)), 1 - right)
                row[f"r{i + 1}sense"] = dist
        return row

    def observe(s: State) -> str:
        started, done, r, _, _ = s
        rock_obs = "_".join(f"r{i + 1}t{flag(r[i][1])}o{flag(r[i][2])}at{flag(dist_to(i, s) == 0)}"
                            f"near{flag(dist_to(i, s) <= 1)}" for i in range(2))
        return (f"start{flag(started)}_done{flag(done)}_{rock_obs}_edge{flag(finish(s))}"
                f"_danger{flag(bad(s))}_goal{flag(good(s))}")

    def name(s: State) -> str:
        if not s[0]:
            return "init"
        rocks_part = "_".join(f"r{i + 1}{'G' if q else 'B'}{'T' if t else '-'}{flag(o)}" for i, (q, t, o) in enumerate(s[2]))
        return f"x{s[3]}y{s[4]}_{rocks_part}{'_done' if s[1] else ''}"

    return Program(
        name=f"rocks-{n}",
        actions=ACTIONS,
        initial=(False, False, ((False, False, False), (False, False, False)), 0, 0),
        step=step,
        observe=observe,
        is_goal=good,
        is_bad=lambda s: bad(s) and not good(s),
        state_name=name,
        labels={"danger": bad},
    )


def generate(params: RocksParams, targets: tuple[str, ...] = (), avoid: tuple[str, ...] = ()) -> Pomdp:
    """The Rocks POMDP of ``params``; ``targets``/``avoid`` specs replace goal / dangerous rocks."""
    return build(program(params), targets, avoid)
