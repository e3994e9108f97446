"""Refuel (Storm's gridworlds, CAV 2021): a rover crosses an N×N grid on a tank of E units of
fuel, refuelling at stations on the diagonal, avoiding an obstacle next to the goal.

After the Refuel benchmark of Junges, Jansen and Seshia, "Enforcing almost-sure reachability in
POMDPs" (CAV 2021), as Storm's gridworld collection describes it; written here from that
description (the program below is ours). Preset ``N-E``, e.g. ``refuel:6-8``.

Our reading
-----------
* Cells ``(x, y)``, start ``(0, 0)`` with a full tank (E), goal ``(N−1, N−1)``, obstacle
  ``(N−2, N−2)``; stations at ``(0, 0)``, ``(⌊N/3⌋, ⌊N/3⌋)``, ``(2⌊N/3⌋−1, 2⌊N/3⌋−1)``.
* ``init``: action ``placement`` starts the mission.
* Moves ``west``/``east`` change x, ``north``/``south`` change y, by one cell with probability
  7/10 and two with 3/10, clamped; a move is enabled only away from the border it would cross
  (``west`` needs x > 0, …), only with fuel left, and not on a station with a tank that is not full
  (there the rover must ``refuel``). Each move costs one unit. ``refuel`` fills the tank;
  ``empty`` (no fuel, no station) waits; ``done`` loops on the goal.
* Observations: which borders block, goal, obstacle, may refuel, fuel > 0, tank full, and the fuel
  meter ⌊2·fuel/E⌋ — not the position.
* Targets: the goal; avoid: the obstacle and an empty tank away from a station
  (``label:crash``, ``label:empty``).

Reachable states (exploration stops at the goal and the avoid states, as Storm's builder does
for the property; "Storm": the same count and observation count as Storm 2.0 building its own
model of the family for that instance, checked once by hand, not in the tests):

======== ====== =======
preset   states Storm
======== ====== =======
``4-4``  59
``5-6``  130
``6-8``  270    yes
``7-8``  351
``7-10`` 449
``8-10`` 566
======== ====== =======
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from pomsat.compiler.families._explore import Dist, Program, add, build, flag, slip
from pomsat.compiler.model import Pomdp

ACTIONS = ("placement", "north", "south", "east", "west", "refuel", "empty", "done")
SLIP = Fraction(3, 10)


@dataclass(frozen=True)
class RefuelParams:
    size: int  # N
    energy: int  # E, the tank's capacity

    def __post_init__(self) -> None:
        if self.size < 3 or self.energy < 1:
            raise ValueError(f"Refuel needs N >= 3 and E >= 1, got N={self.size}, E={self.energy}")


_SIZES = ((4, 4), (5, 6), (6, 8), (7, 8), (7, 10), (8, 10))
#: the size parameter ``pomsat instances --calibrate`` walks (the other parameters stay)
SIZE = "size"
PRESETS: dict[str, RefuelParams] = {f"{n}-{e}": RefuelParams(n, e) for n, e in _SIZES}
ALIASES: dict[str, str] = {f"refuel{n}-{e}": f"{n}-{e}" for n, e in _SIZES}

State = tuple[bool, int, int, int]  # started, fuel, x, y


def program(params: RefuelParams) -> Program:
    n, cap = params.size, params.energy
    m = n - 1
    third = n // 3
    stations = {(0, 0), (third, third), (2 * third - 1, 2 * third - 1)}
    done = lambda s: s[0] and s[2] == m and s[3] == m  # noqa: E731
    crash = lambda s: (s[2], s[3]) == (m - 1, m - 1)  # noqa: E731
    can_refuel = lambda s: (s[2], s[3]) in stations and s[1] < cap  # noqa: E731
    empty = lambda s: s[1] == 0 and not can_refuel(s)  # noqa: E731

    def step(s: State) -> dict[str, Dist]:
        started, fuel, x, y = s
        if not started:
            return {"placement": {(True, fuel, 0, 0): Fraction(1)}}
        row: dict[str, Dist] = {}
        if fuel > 0 and not can_refuel(s) and not done(s):
            for action, axis, d, enabled in (("west", 0, -1, x != 0), ("east", 0, 1, x != m),
                                             ("south", 1, 1, y != m), ("north", 1, -1, y != 0)):
                if enabled:
                    dist: Dist = {}
                    for p, v in slip((x, y)[axis], d, 0, m, SLIP):
                        add(dist, (True, fuel - 1, v, y) if axis == 0 else (True, fuel - 1, x, v), p)
                    row[action] = dist
        if can_refuel(s):
            row["refuel"] = {(True, cap, x, y): Fraction(1)}
        if fuel == 0 and not can_refuel(s):
            row["empty"] = {s: Fraction(1)}
        if done(s):
            row["done"] = {s: Fraction(1)}
        return row

    def observe(s: State) -> str:
        started, fuel, x, y = s
        borders = "".join(l for l, b in (("N", x == 0), ("S", x == m), ("W", y == 0), ("E", y == m)) if b)
        return (f"start{flag(started)}_walls-{borders or 'none'}_done{flag(done(s))}_crash{flag(crash(s))}"
                f"_refuel{flag(can_refuel(s))}_fuel{flag(fuel > 0)}_full{flag(fuel == cap)}"
                f"_meter{(2 * fuel) // cap}")

    return Program(
        name=f"refuel-{n}-{cap}",
        actions=ACTIONS,
        initial=(False, cap, 0, 0),
        step=step,
        observe=observe,
        is_goal=done,
        is_bad=lambda s: (crash(s) or empty(s)) and not done(s),
        state_name=lambda s: f"x{s[2]}y{s[3]}f{s[1]}" if s[0] else "init",
        labels={"crash": crash, "empty": empty},
    )


def generate(params: RefuelParams, targets: tuple[str, ...] = (), avoid: tuple[str, ...] = ()) -> Pomdp:
    """The Refuel POMDP of ``params``; ``targets``/``avoid`` specs replace goal / obstacle, empty."""
    return build(program(params), targets, avoid)
