"""A strategy on the grid of a grid family: what to draw in each cell (pure; no plotting here).

The grid families (``hallway``/``comb``, ``escape``, ``rocksample``, ``corridor``) name their
states after cells, so a strategy can be shown where the robot is: ``pomsat solve … --draw-grid
FILE.png`` draws the cells, walls, targets and traps, and in each cell the actions the strategy
plays there as arrows (:mod:`pomsat.runners.report.draw` does the drawing). This module reads the layout back
from the state names and transitions of any :class:`~pomsat.compiler.model.Pomdp` (so it works on a
generated model and on one loaded from a file the generator wrote), and lists one
:class:`Glyph` per (memory state, context, cell, slot) that the strategy can reach:

* ``r{row}c{col}{heading}`` (hallway, comb): one slot per heading; ``forward`` points along the
  heading, the turns point to the new heading;
* ``R{r}.{c}_A{r}.{c}`` (escape): the robot's cell; one picture per agent observation
  (``agent-none``, ``agent-N`` …), since that is what the robot decides on besides the walls;
* ``at{r}{c}_{rocks}_held{h}`` (rocksample): the rover's cell; on a rock, one slot for the rock
  seen good and one for bad;
* ``a{i}`` / ``b{i}`` (corridor): the two corridors as two rows.

Compass actions (``north`` …, ``east``/``west``) are arrows; any other action (``sample``) is a
dot. Target (trap) cells are the cells whose states are all target (avoid) states, and the cell
beyond an edge where one action leads to a non-grid target or avoid state (the hallway's traps,
the corridor's ends).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Callable

from pomsat.compiler.errors import UsageError
from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy.classes import Strategy
from pomsat.compiler.strategy.graph import reachable_pairs

Cell = tuple[int, int]
HEADINGS = "NESW"
DELTA: dict[str, Cell] = {"N": (-1, 0), "E": (0, 1), "S": (1, 0), "W": (0, -1)}
COMPASS = {"north": "N", "east": "E", "south": "S", "west": "W"}
#: a reading may leave this many states off the grid (goal, caught, destroyed, init …)
OFF_GRID = 4
#: cells shown around the part of the grid the strategy visits
CROP_MARGIN = 2


@dataclass(frozen=True)
class Place:
    """Where one state is drawn: its cell, the slot inside the cell and the picture's context."""

    cell: Cell
    slot: str | None = None
    context: str | None = None


@dataclass(frozen=True)
class Glyph:
    """What the strategy plays at one (cell, slot) of one picture, with a direction per action.

    ``arrows``: (action, compass letter) for actions that move somewhere; ``dots``: the others.
    """

    cell: Cell
    slot: str | None
    arrows: tuple[tuple[str, str], ...]
    dots: tuple[str, ...]


@dataclass
class Panel:
    title: str
    glyphs: list[Glyph] = field(default_factory=list)


@dataclass
class GridPicture:
    """Everything a grid drawing needs, in cell coordinates (row 0 at the top)."""

    title: str
    family: str
    rows: range
    cols: range
    free: set[Cell]
    targets: set[Cell]
    traps: set[Cell]
    starts: set[Cell]
    rocks: set[Cell]
    panels: list[Panel]
    actions: tuple[str, ...]
    #: "heading": the slots are headings; "quality": rock seen good / bad; None: one per cell
    slots: str | None = None

    @property
    def walls(self) -> set[Cell]:
        return {(r, c) for r in self.rows for c in self.cols} - self.free - self.targets \
            - self.traps


def _heading(name: str, obs: str) -> Place | None:
    m = re.fullmatch(r"r(\d+)c(\d+)([NESW])", name)
    return Place((int(m[1]), int(m[2])), m[3]) if m else None


def _escape(name: str, obs: str) -> Place | None:
    m = re.fullmatch(r"R(\d+)\.(\d+)_A(\d+)\.(\d+)", name)
    if not m:
        return None
    context = obs.rsplit("_", 1)[-1] if "_agent-" in obs else None
    return Place((int(m[1]), int(m[2])), None, context)


def _rocks(name: str, obs: str) -> Place | None:
    m = re.fullmatch(r"at(\d)(\d)_([GB]+)_held(.+)", name)
    if not m:
        return None
    slot = "good" if obs.endswith("_good") else "bad" if obs.endswith("_bad") else None
    return Place((int(m[1]), int(m[2])), slot)


def _corridor(name: str, obs: str) -> Place | None:
    m = re.fullmatch(r"([ab])(\d+)", name)
    return Place(("ab".index(m[1]), int(m[2]))) if m else None


#: family name, how its states are placed, what its slots mean
READINGS: tuple[tuple[str, Callable[[str, str], Place | None], str | None], ...] = (
    ("hallway", _heading, "heading"), ("escape", _escape, None),
    ("rocksample", _rocks, "quality"), ("corridor", _corridor, None),
)


def read_places(pomdp: Pomdp) -> tuple[str, dict[int, Place], str | None] | None:
    """(family, state -> place, slot kind) if ``pomdp``'s states are named like a grid family's."""
    for family, place, slots in READINGS:
        places = {}
        for s, name in enumerate(pomdp.state_names):
            where = place(name, pomdp.obs_names[pomdp.obs[s]])
            if where is not None:
                places[s] = where
        if places and pomdp.num_states - len(places) <= OFF_GRID:
            return family, places, slots
    return None


def _direction(action: str, place: Place) -> str | None:
    if action in COMPASS:
        return COMPASS[action]
    if place.slot in DELTA:  # a heading
        turn = {"forward": 0, "turn-left": -1, "turn-right": 1}.get(action)
        if turn is not None:
            return HEADINGS[(HEADINGS.index(place.slot) + turn) % 4]
    return None


def _step(cell: Cell, compass: str) -> Cell:
    return (cell[0] + DELTA[compass][0], cell[1] + DELTA[compass][1])


def grid_picture(pomdp: Pomdp, strategy: Strategy) -> GridPicture:
    """The layout of ``pomdp`` and the glyphs of ``strategy`` on its reachable pairs.

    A UsageError if the model is not one of the grid families'.

    >>> from pomsat.compiler.families import generate_spec
    >>> p = generate_spec("corridor", "C5")
    >>> from pomsat.compiler.strategy.classes import StrategyClass
    >>> east = frozenset({p.action_names.index("east")})
    >>> pic = grid_picture(p, Strategy(StrategyClass(), {(0, p.obs_names.index("corridor")): east}))
    >>> pic.family, sorted(pic.targets), sorted(pic.traps), len(pic.panels[0].glyphs)
    ('corridor', [(0, 5), (1, -1)], [(0, -1), (1, 5)], 6)
    """
    found = read_places(pomdp)
    if found is None:
        raise UsageError(f"model {pomdp.name!r} is not laid out on a grid (its state names are "
                         "not those of hallway, comb, escape, rocksample or corridor)")
    family, places, slots = found
    free = {p.cell for p in places.values()}
    by_cell: dict[Cell, set[int]] = {}
    for s, place in places.items():
        by_cell.setdefault(place.cell, set()).add(s)
    # a target (trap) cell: every state in it is a target (avoid) state, as the hallway's goal;
    # escape's avoid pairs (robot on the agent's cell) do not make a cell a trap
    targets = {cell for cell, states in by_cell.items() if states <= pomdp.targets}
    traps = {cell for cell, states in by_cell.items() if states <= pomdp.avoid}
    starts = {places[s].cell for s in pomdp.initial_support() if s in places}
    rocks = {p.cell for p in places.values() if p.slot in ("good", "bad")}
    an = pomdp.action_names
    for s, place in places.items():  # a single step off the grid into a target or avoid state
        for a, row in pomdp.trans[s].items():
            compass = _direction(an[a], place)
            others = {t for t, _ in row if t != s}
            if compass is None or len(others) != 1:
                continue
            (t,) = others
            beyond = _step(place.cell, compass)
            if t in places or beyond in free:
                continue
            if t in pomdp.targets:
                targets.add(beyond)
            elif t in pomdp.avoid:
                traps.add(beyond)
    panels: dict[tuple[int, str | None], dict[tuple[Cell, str | None], set[str]]] = {}
    for s, m in reachable_pairs(pomdp, strategy):
        place = places.get(s)
        if place is None or s in pomdp.targets or s in pomdp.avoid:
            continue
        played = {an[a] for a in strategy.act(m, pomdp.obs[s]) if a in pomdp.trans[s]}
        cells = panels.setdefault((m, place.context), {})
        cells.setdefault((place.cell, place.slot), set()).update(played)
    out = []
    for (m, context), cells in sorted(panels.items(), key=lambda kv: (kv[0][0], kv[0][1] or "")):
        title = Strategy.memory_name(m) + (f", {context}" if context else "")
        panel = Panel(title)
        for (cell, slot), played in sorted(cells.items(), key=lambda kv: (kv[0][0], kv[0][1] or "")):
            place = Place(cell, slot)
            arrows = tuple((a, d) for a in sorted(played)
                           if (d := _direction(a, place)) is not None)
            dots = tuple(a for a in sorted(played) if _direction(a, place) is None)
            panel.glyphs.append(Glyph(cell, slot, arrows, dots))
        out.append(panel)
    every = free | targets | traps
    pad = 1 if family == "hallway" else 0  # the hallway layouts have walls all around
    rows = range(min(r for r, _ in every) - pad, max(r for r, _ in every) + pad + 1)
    cols = range(min(c for _, c in every) - pad, max(c for _, c in every) + pad + 1)
    # the part the strategy visits (and its targets), with a margin: a large layout's unvisited
    # rooms would shrink the cells that matter to dots
    seen = {g.cell for panel in out for g in panel.glyphs} | starts
    seen |= {cell for cell in targets | traps
             if any(abs(cell[0] - r) + abs(cell[1] - c) <= 1 for r, c in seen)}
    if seen:
        rows = range(max(rows.start, min(r for r, _ in seen) - CROP_MARGIN),
                     min(rows.stop, max(r for r, _ in seen) + CROP_MARGIN + 1))
        cols = range(max(cols.start, min(c for _, c in seen) - CROP_MARGIN),
                     min(cols.stop, max(c for _, c in seen) + CROP_MARGIN + 1))
    return GridPicture(f"{pomdp.name}: {strategy.cls.label()}", family, rows, cols, free,
                       targets, traps, starts, rocks, out, tuple(an), slots)
