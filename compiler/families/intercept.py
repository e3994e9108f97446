"""Intercept (Storm's gridworlds, CAV 2021): a robot must meet an agent on an N×N grid before the
agent leaves by one of two exits; it sees the agent within radius R or in a camera corridor.

After the Intercept benchmark of Junges, Jansen and Seshia, "Enforcing almost-sure reachability in
POMDPs" (CAV 2021), as Storm's gridworld collection describes it (the four-direction variant);
written here from that description (the program below is ours). Preset ``N-R``, e.g.
``intercept:7-1``.

Our reading
-----------
* Robot and agent alternate (the agent first). Robot at ``(dx, dy)``, start ``(0, 3)``; agent at
  ``(ax, ay)``, start ``(N−2, N−1)``. Exits at ``(0, N−2)`` and ``(1, 0)``.
* Robot: ``north`` (dy−1), ``south`` (dy+1), ``east`` (dx+1), ``west`` (dx−1), deterministic,
  clamped. Agent (``adv``): one step in a compass direction, 1/4 each, clamped.
* The goal: robot and agent on one cell (``finished`` loops there). Avoid: the agent on an exit
  (``label:exit``), unless it is met there.
* Observations: the robot's position and whose turn it is, met, agent on an exit, and the agent's
  position when within Chebyshev distance R or in the camera rows ``⌊(N−1)/2⌋`` and the one below.

Reachable states (exploration stops at the goal and the avoid states, as Storm's builder does
for the property; "Storm": the same count and observation count as Storm 2.0 building its own
model of the family for that instance, checked once by hand, not in the tests):

======= ====== =======
preset  states Storm
======= ====== =======
``5-1`` 1201   yes
``6-1`` 2521
``7-1`` 4705
``8-1`` 8065
``7-2`` 4705
======= ====== =======
"""

from __future__ import annotations

from fractions import Fraction

from pomsat.compiler.families._explore import GridRadius, MOVES, Dist, Program, add, build, clamp, flag
from pomsat.compiler.model import Pomdp

ACTIONS = ("placement", "north", "south", "east", "west", "adv", "finished")
QUARTER = Fraction(1, 4)


class InterceptParams(GridRadius):
    FAMILY = "Intercept"


_SIZES = ((5, 1), (6, 1), (7, 1), (8, 1), (7, 2))
#: the size parameter ``pomsat instances --calibrate`` walks (the other parameters stay)
SIZE = "size"
PRESETS: dict[str, InterceptParams] = {f"{n}-{r}": InterceptParams(n, r) for n, r in _SIZES}
ALIASES: dict[str, str] = {f"intercept{n}-{r}": f"{n}-{r}" for n, r in _SIZES}

#: started, robot's turn, dx, dy, ax, ay
State = tuple[bool, bool, int, int, int, int]


def program(params: InterceptParams) -> Program:
    n, radius = params.size, params.radius
    m = n - 1
    camera = ((m // 2), (m // 2) + 1)
    done = lambda s: s[0] and (s[2], s[3]) == (s[4], s[5])  # noqa: E731
    left = lambda s: (s[4], s[5]) in ((0, m - 1), (1, 0))  # noqa: E731

    def step(s: State) -> dict[str, Dist]:
        started, turn, dx, dy, ax, ay = s
        if not started:
            return {"placement": {(True, turn, dx, dy, ax, ay): Fraction(1)}}
        row: dict[str, Dist] = {}
        if turn:
            for action, (ddx, ddy) in MOVES.items():
                if action == "north" or not done(s):
                    row[action] = {(True, False, clamp(dx + ddx, 0, m), clamp(dy + ddy, 0, m), ax, ay): Fraction(1)}
        elif not done(s):
            dist: Dist = {}
            for bx, by in ((ax - 1, ay), (ax + 1, ay), (ax, ay - 1), (ax, ay + 1)):
                add(dist, (True, True, dx, dy, clamp(bx, 0, m), clamp(by, 0, m)), QUARTER)
            row["adv"] = dist
        if done(s):
            row["finished"] = {s: Fraction(1)}
        return row

    def observe(s: State) -> str:
        started, turn, dx, dy, ax, ay = s
        seen = camera[0] <= ay <= camera[1] or (abs(ax - dx) <= radius and abs(ay - dy) <= radius)
        agent = f"a{ax}.{ay}" if seen else "a-"
        return f"start{flag(started)}_d{dx}.{dy}_turn{flag(turn)}_done{flag(done(s))}_exit{flag(left(s))}_{agent}"

    return Program(
        name=f"intercept-{n}-{radius}",
        actions=ACTIONS,
        initial=(False, False, 0, 3, m - 1, m),
        step=step,
        observe=observe,
        is_goal=done,
        is_bad=lambda s: left(s) and not done(s),
        state_name=lambda s: f"d{s[2]}.{s[3]}_a{s[4]}.{s[5]}_{'robot' if s[1] else 'agent'}" if s[0] else "init",
        labels={"exit": left},
    )


def generate(params: InterceptParams, targets: tuple[str, ...] = (), avoid: tuple[str, ...] = ()) -> Pomdp:
    """The Intercept POMDP of ``params``; ``targets``/``avoid`` specs replace meeting / exits."""
    return build(program(params), targets, avoid)
