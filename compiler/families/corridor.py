"""Twin corridors: a family where "no strategy" needs a complete encoding, not a larger k.

Two corridors of N cells look identical to the robot. In corridor ``a`` the goal lies past the
east end and a trap past the west end; in corridor ``b`` it is the other way round. The robot
starts in the middle of either corridor (probability 1/2 each) and sees only "corridor".
With full observation the MDP wins everywhere (so preprocessing cannot answer), but no strategy
of any class wins: the robot never learns which corridor it is in. A proof with the layered
encoding needs k ≥ 2N·μ (every kept (state, memory) pair), i.e. k ≥ 1000 for ``corridor:500``;
the rank encoding answers at once.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

from pomsat.compiler.families._common import FamilyBuilder
from pomsat.compiler.model import Pomdp

ACTIONS = ("east", "west")


@dataclass(frozen=True)
class CorridorParams:
    length: int


#: the size parameter ``pomsat instances --calibrate`` walks (the other parameters stay)
SIZE = "length"
PRESETS: dict[str, CorridorParams] = {f"C{n}": CorridorParams(n) for n in (5, 50, 500, 1000)}
ALIASES: dict[str, str] = {str(n): f"C{n}" for n in (5, 50, 500, 1000)}


def generate(params: CorridorParams, targets: Sequence[str] = (), avoid: Sequence[str] = ()) -> Pomdp:
    n = params.length
    if n < 1:
        raise ValueError("a corridor has at least one cell")
    fb = FamilyBuilder(f"corridor-{n}")
    cells = [f"{c}{i}" for c in "ab" for i in range(n)]
    fb.declare(cells + ["goal", "trap"], ACTIONS)
    for state in cells:
        fb.observe(state, "corridor")
    fb.observe("goal", "goal")
    fb.observe("trap", "trap")
    one = Fraction(1)
    for c, east_end, west_end in (("a", "goal", "trap"), ("b", "trap", "goal")):
        for i in range(n):
            fb.move(f"{c}{i}", "east", {f"{c}{i + 1}" if i + 1 < n else east_end: one})
            fb.move(f"{c}{i}", "west", {f"{c}{i - 1}" if i > 0 else west_end: one})
    fb.absorbing("goal", ACTIONS)
    fb.absorbing("trap", ACTIONS)
    mid = n // 2
    return fb.finish({f"a{mid}": Fraction(1, 2), f"b{mid}": Fraction(1, 2)}, ["goal"], ["trap"], targets, avoid)
