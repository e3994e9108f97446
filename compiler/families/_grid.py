"""The grid robot both Hallway readings share (:mod:`~pomsat.compiler.families.hallway`,
:mod:`~pomsat.compiler.families.comb`): (cell, heading) states, forward / turn-left / turn-right that fail
with probability 1/10, walls observed relative to the heading, traps that look like open floor and
lead to one absorbing ``destroyed`` state.

A layout only says which cells are free, which are traps, where the goal and the start cells are;
:func:`build` turns it into the POMDP, so the two families differ in their layouts alone.
"""

from __future__ import annotations

from fractions import Fraction
from typing import AbstractSet, Iterable, Mapping, Sequence

from pomsat.compiler.families._common import FamilyBuilder
from pomsat.compiler.model import Pomdp

ACTIONS = ("forward", "turn-left", "turn-right")
HEADINGS = "NESW"  # clockwise
DELTA = {"N": (-1, 0), "E": (0, 1), "S": (1, 0), "W": (0, -1)}
#: Probability that an action has its effect (otherwise the state stays the same).
SUCCESS = Fraction(9, 10)

Cell = tuple[int, int]


def state_name(cell: Cell, heading: str) -> str:
    return f"r{cell[0]}c{cell[1]}{heading}"


def turn(heading: str, by: int) -> str:
    """``heading`` turned ``by`` quarter turns clockwise (negative: anticlockwise)."""
    return HEADINGS[(HEADINGS.index(heading) + by) % 4]


def ahead(cell: Cell, heading: str) -> Cell:
    dr, dc = DELTA[heading]
    return (cell[0] + dr, cell[1] + dc)


def _neighbours(cell: Cell) -> list[Cell]:
    """The cell ahead for each heading of ``HEADINGS``."""
    return [ahead(cell, h) for h in HEADINGS]


def _opened(free: AbstractSet[Cell], traps: AbstractSet[Cell], neighbours: Sequence[Cell]) -> list[bool]:
    """Per heading: is the cell ahead open (free or a trap: traps look like floor)?"""
    return [nxt in free or nxt in traps for nxt in neighbours]


def _walls(opened: Sequence[bool], heading: int) -> str:
    """The observation of ``heading`` (an index into ``HEADINGS``) given :func:`_opened`."""
    return "walls-" + "".join("." if opened[(heading + by) % 4] else letter
                              for letter, by in (("F", 0), ("L", -1), ("R", 1), ("B", 2)))


def observation_of(free: AbstractSet[Cell], traps: AbstractSet[Cell], cell: Cell, heading: str) -> str:
    """``walls-`` and, for F(ront), L(eft), R(ight), B(ack), the letter if that side is a wall,
    ``.`` if it is open (free or a trap: traps look like floor).

    >>> observation_of({(0, 0), (0, 1)}, set(), (0, 0), "E"), observation_of({(0, 0), (0, 1)}, set(), (0, 0), "N")
    ('walls-.LRB', 'walls-FL.B')
    """
    return _walls(_opened(free, traps, _neighbours(cell)), HEADINGS.index(heading))


def build(
    name: str,
    free: AbstractSet[Cell],
    traps: AbstractSet[Cell],
    goal: Cell,
    start: Sequence[Cell],
    labels: Mapping[str, Iterable[str]],
    targets: tuple[str, ...] = (),
    avoid: tuple[str, ...] = (),
) -> Pomdp:
    """The POMDP of a layout: start uniformly in ``start`` facing south; ``targets``/``avoid``
    specs replace the goal cell's four states / ``destroyed``."""
    cells = sorted(free)
    names = {c: tuple(state_name(c, h) for h in HEADINGS) for c in cells}
    fb = FamilyBuilder(name)
    fb.declare([n for c in cells for n in names[c]] + ["destroyed"], ACTIONS)
    fail = 1 - SUCCESS
    for cell in cells:
        here = names[cell]
        neighbours = _neighbours(cell)
        opened = _opened(free, traps, neighbours)  # once per cell, for observation_of's four headings
        for i, s in enumerate(here):
            if cell == goal:
                fb.observe(s, "goal")
                fb.absorbing(s, ACTIONS)
                continue
            fb.observe(s, _walls(opened, i))
            nxt = neighbours[i]
            if nxt in traps:
                fb.move(s, "forward", {"destroyed": SUCCESS, s: fail})
            elif nxt in free:
                fb.move(s, "forward", {names[nxt][i]: SUCCESS, s: fail})
            else:
                fb.move(s, "forward", {s: 1})
            fb.move(s, "turn-left", {here[(i - 1) % 4]: SUCCESS, s: fail})
            fb.move(s, "turn-right", {here[(i + 1) % 4]: SUCCESS, s: fail})
    fb.observe("destroyed", "destroyed")  # after the cells: observations in state order
    fb.absorbing("destroyed", ACTIONS)
    share = Fraction(1, len(start))
    initial = {state_name(c, "S"): share for c in start}
    fb.label("trap", ["destroyed"])
    for label, states in labels.items():
        fb.label(label, states)
    return fb.finish(initial, [state_name(goal, h) for h in HEADINGS], ["destroyed"], targets, avoid)
