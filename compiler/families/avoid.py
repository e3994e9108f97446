"""Avoid (Storm's gridworlds, CAV 2021): a robot crosses an N×N grid to the south-east corner
without coming next to either of two agents that patrol rows at uncertain speed; it sees them
within radius R.

After the Avoid benchmark of Junges, Jansen and Seshia, "Enforcing almost-sure reachability in
POMDPs" (CAV 2021), as Storm's gridworld collection describes it; written here from that
description (the program below is ours). Family name ``avoid``, preset ``N-R``, e.g.
``avoid:7-2``.

Our reading
-----------
* Robot and agents alternate (the agents first, both at once). Robot at ``(dx, dy)``, start
  ``(0, 0)``, goal ``(N−1, N−1)``: ``north`` (dy−1), ``south`` (dy+1), ``east`` (dx+1), ``west``
  (dx−1), deterministic, enabled only away from the border they would cross.
* Agent 1 patrols row 2, agent 2 row N−2, both starting at x = N−1 heading west: a step moves one
  or two cells (1/2 each, clamped) in the heading; at the row's end the step turns round instead.
* Avoid: the robot within Chebyshev distance 1 of an agent (``label:seen``) — this includes the
  robot on agent 1's cell (``label:crash``).
* Observations: the robot's position and whose turn it is, goal, crash, seen, and each agent's
  position and heading when within Chebyshev distance R.

Reachable states (exploration stops at the goal and the avoid states, as Storm's builder does
for the property; "Storm": the same count and observation count as Storm 2.0 building its own
model of the family for that instance, checked once by hand, not in the tests):

======= ====== =======
preset  states Storm
======= ====== =======
``4-1`` 921
``5-2`` 2409
``6-2`` 5976
``7-2`` 13021
======= ====== =======
"""

from __future__ import annotations

from fractions import Fraction

from pomsat.compiler.families._explore import GridRadius, Dist, Program, add, build, flag, product
from pomsat.compiler.model import Pomdp

ACTIONS = ("placement", "north", "south", "east", "west", "adv", "done")
HALF = Fraction(1, 2)


class AvoidParams(GridRadius):
    FAMILY = "Avoid"


_SIZES = ((4, 1), (5, 2), (6, 2), (7, 2))
#: the size parameter ``pomsat instances --calibrate`` walks (the other parameters stay)
SIZE = "size"
PRESETS: dict[str, AvoidParams] = {f"{n}-{r}": AvoidParams(n, r) for n, r in _SIZES}
ALIASES: dict[str, str] = {f"avoid{n}-{r}": f"{n}-{r}" for n, r in _SIZES}

Agent = tuple[int, int, int]  # x, row, heading (0 east, 1 west)
State = tuple[bool, bool, int, int, Agent, Agent]  # started, robot's turn, dx, dy, agent 1, agent 2


def patrol(agent: Agent, m: int) -> list[tuple[Fraction, Agent]]:
    """One patrol step of an agent on a row of x = 0..m.

    >>> patrol((3, 2, 1), 4)
    [(Fraction(1, 2), (2, 2, 1)), (Fraction(1, 2), (1, 2, 1))]
    >>> patrol((0, 2, 1), 4)
    [(Fraction(1, 1), (0, 2, 0))]
    """
    x, row, heading = agent
    if heading == 0 and x < m:
        return [(HALF, (min(m, x + 1), row, 0)), (HALF, (min(m, x + 2), row, 0))]
    if heading == 1 and x > 0:
        return [(HALF, (max(0, x - 1), row, 1)), (HALF, (max(0, x - 2), row, 1))]
    return [(Fraction(1), (x, row, 1 - heading))]


def program(params: AvoidParams) -> Program:
    n, radius = params.size, params.radius
    m = n - 1
    near = lambda s, a, r: abs(a[0] - s[2]) <= r and abs(a[1] - s[3]) <= r  # noqa: E731
    done = lambda s: s[0] and s[2] == m and s[3] == m  # noqa: E731
    crash = lambda s: (s[2], s[3]) == s[4][:2]  # noqa: E731
    seen = lambda s: near(s, s[4], 1) or near(s, s[5], 1)  # noqa: E731

    def step(s: State) -> dict[str, Dist]:
        started, turn, dx, dy, a1, a2 = s
        if not started:
            return {"placement": {(True, turn, dx, dy, a1, a2): Fraction(1)}}
        row: dict[str, Dist] = {}
        if turn:
            for action, enabled, ex, ey in (("north", dy != 0, dx, dy - 1), ("south", dy != m, dx, dy + 1),
                                            ("east", dx != m, dx + 1, dy), ("west", dx != 0, dx - 1, dy)):
                if enabled and (action == "north" or not done(s)):
                    row[action] = {(True, False, ex, ey, a1, a2): Fraction(1)}
        elif not done(s):
            dist: Dist = {}
            for p, (b1, b2) in product(patrol(a1, m), patrol(a2, m)):
                add(dist, (True, True, dx, dy, b1, b2), p)  # type: ignore[arg-type]
            row["adv"] = dist
        if done(s):
            row["done"] = {s: Fraction(1)}
        return row

    def observe(s: State) -> str:
        started, turn, dx, dy, a1, a2 = s
        agents = "_".join(f"a{i}:{a[0]}.{a[1]}{'EW'[a[2]]}" if near(s, a, radius) else f"a{i}:-"
                          for i, a in ((1, a1), (2, a2)))
        return (f"start{flag(started)}_d{dx}.{dy}_turn{flag(turn)}_done{flag(done(s))}_crash{flag(crash(s))}"
                f"_seen{flag(seen(s))}_{agents}")

    def name(s: State) -> str:
        if not s[0]:
            return "init"
        a1, a2 = s[4], s[5]
        return f"d{s[2]}.{s[3]}_a{a1[0]}{'EW'[a1[2]]}_b{a2[0]}{'EW'[a2[2]]}_{'robot' if s[1] else 'agent'}"

    return Program(
        name=f"avoid-{n}-{radius}",
        actions=ACTIONS,
        initial=(False, False, 0, 0, (m, 2, 1), (m, n - 2, 1)),
        step=step,
        observe=observe,
        is_goal=done,
        is_bad=lambda s: (crash(s) or seen(s)) and not done(s),
        state_name=name,
        labels={"crash": crash, "seen": seen},
    )


def generate(params: AvoidParams, targets: tuple[str, ...] = (), avoid: tuple[str, ...] = ()) -> Pomdp:
    """The Avoid POMDP of ``params``; ``targets``/``avoid`` specs replace goal / detection."""
    return build(program(params), targets, avoid)
