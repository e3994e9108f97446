"""Evade (Storm's gridworlds, CAV 2021): a robot crosses an N×N grid to the south-east corner
without meeting a faster agent that it sees only within radius R, or after scanning.

After the Evade benchmark of Junges, Jansen and Seshia, "Enforcing almost-sure reachability in
POMDPs" (CAV 2021), as Storm's gridworld collection describes it; written here from that
description (the program below is ours). Preset ``N-R``, e.g. ``evade:6-2``.

Our reading
-----------
* Robot and agent alternate (the agent first). Robot at ``(dx, dy)``, start ``(0, 0)``, goal
  ``(N−1, N−1)``; agent at ``(ax, ay)``, start ``(N−2, N−1)``, never in the top row (ay ≥ 1).
* Robot: ``north`` (dy−1), ``south`` (dy+1), ``east`` (dx+1), ``west`` (dx−1), deterministic,
  clamped, ending its turn; ``scan`` reveals the agent's position until the agent's next move and
  keeps the turn (``north`` stays enabled on the goal, as in Storm's model).
* Agent (``adv``): one step in a compass direction with probability 1/8 each, two steps in one
  with 1/16 each, one diagonal step with 1/16 each; clamped into its area.
* Observations: the robot's position and whose turn it is, goal, caught, and the agent's position
  when within Chebyshev distance R or just scanned.
* Targets: the robot on the goal; avoid: robot and agent on one cell (``label:crash``).

Reachable states (exploration stops at the goal and the avoid states, as Storm's builder does
for the property; "Storm": the same count and observation count as Storm 2.0 building its own
model of the family for that instance, checked once by hand, not in the tests):

======= ====== =======
preset  states Storm
======= ====== =======
``4-1`` 734
``5-1`` 1942
``5-2`` 1942   yes
``6-2`` 4232
``7-2`` 8108
======= ====== =======
"""

from __future__ import annotations

from fractions import Fraction

from pomsat.compiler.families._explore import GridRadius, MOVES, Dist, Program, add, build, clamp, flag
from pomsat.compiler.model import Pomdp

ACTIONS = ("placement", "north", "south", "east", "west", "scan", "adv")


class EvadeParams(GridRadius):
    FAMILY = "Evade"
    MIN_SIZE = 3


_SIZES = ((4, 1), (5, 1), (5, 2), (6, 2), (7, 2))
#: the size parameter ``pomsat instances --calibrate`` walks (the other parameters stay)
SIZE = "size"
PRESETS: dict[str, EvadeParams] = {f"{n}-{r}": EvadeParams(n, r) for n, r in _SIZES}
ALIASES: dict[str, str] = {f"evade{n}-{r}": f"{n}-{r}" for n, r in _SIZES}

#: started, robot's turn, just scanned, dx, dy, ax, ay
State = tuple[bool, bool, bool, int, int, int, int]


def agent_moves(ax: int, ay: int, m: int) -> list[tuple[Fraction, tuple[int, int]]]:
    """The agent's step: 1/8 for each compass step, 1/16 for each double or diagonal step.

    >>> sum(p for p, _ in agent_moves(2, 2, 5))
    Fraction(1, 1)
    """
    cx = lambda v: clamp(v, 0, m)  # noqa: E731
    cy = lambda v: clamp(v, 1, m)  # noqa: E731
    e, s = Fraction(1, 8), Fraction(1, 16)
    return [(e, (cx(ax - 1), ay)), (e, (cx(ax + 1), ay)), (e, (ax, cy(ay - 1))), (e, (ax, cy(ay + 1))),
            (s, (cx(ax - 2), ay)), (s, (cx(ax + 2), ay)), (s, (ax, cy(ay - 2))), (s, (ax, cy(ay + 2))),
            (s, (cx(ax - 1), cy(ay - 1))), (s, (cx(ax + 1), cy(ay - 1))),
            (s, (cx(ax - 1), cy(ay + 1))), (s, (cx(ax + 1), cy(ay + 1)))]


def program(params: EvadeParams) -> Program:
    n, radius = params.size, params.radius
    m = n - 1
    done = lambda s: s[0] and s[3] == m and s[4] == m  # noqa: E731
    crash = lambda s: (s[3], s[4]) == (s[5], s[6])  # noqa: E731

    def step(s: State) -> dict[str, Dist]:
        started, turn, scanned, dx, dy, ax, ay = s
        if not started:
            return {"placement": {(True, turn, scanned, dx, dy, ax, ay): Fraction(1)}}
        row: dict[str, Dist] = {}
        if turn:
            for action, (ddx, ddy) in MOVES.items():
                if action == "north" or not done(s):
                    nxt = (True, False, scanned, clamp(dx + ddx, 0, m), clamp(dy + ddy, 0, m), ax, ay)
                    row[action] = {nxt: Fraction(1)}
            if not done(s):
                row["scan"] = {(True, True, True, dx, dy, ax, ay): Fraction(1)}
        elif not done(s):
            dist: Dist = {}
            for p, (bx, by) in agent_moves(ax, ay, m):
                add(dist, (True, True, False, dx, dy, bx, by), p)
            row["adv"] = dist
        return row

    def observe(s: State) -> str:
        started, turn, scanned, dx, dy, ax, ay = s
        seen = scanned or (abs(ax - dx) <= radius and abs(ay - dy) <= radius)
        agent = f"a{ax}.{ay}" if seen else "a-"
        return (f"start{flag(started)}_d{dx}.{dy}_turn{flag(turn)}_done{flag(done(s))}"
                f"_crash{flag(crash(s))}_{agent}")

    return Program(
        name=f"evade-{n}-{radius}",
        actions=ACTIONS,
        initial=(False, False, False, 0, 0, m - 1, m),
        step=step,
        observe=observe,
        is_goal=done,
        is_bad=lambda s: crash(s) and not done(s),
        state_name=lambda s: (f"d{s[3]}.{s[4]}_a{s[5]}.{s[6]}_{'robot' if s[1] else 'agent'}{'_scanned' if s[2] else ''}"
                              if s[0] else "init"),
        labels={"crash": crash},
    )


def generate(params: EvadeParams, targets: tuple[str, ...] = (), avoid: tuple[str, ...] = ()) -> Pomdp:
    """The Evade POMDP of ``params``; ``targets``/``avoid`` specs replace goal / capture."""
    return build(program(params), targets, avoid)
