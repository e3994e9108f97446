"""Hallway: a robot that sees only the walls around it follows a winding hallway south to the goal,
past trap niches that look like open floor (paper §5, after Littman, Cassandra, Kaelbling 1995).

The paper's layouts are not published, and its state counts (4X + 1) cannot come from its grid
sizes (an 11×8 grid has at most 4·88 + 1 = 353 states; HW1 has 3573). What the paper does tell:
μ = 1 of its controller (a *blind* strategy: one action set everywhere) loses, μ = 2 wins, and a
witness path of at most k steps (HW1 14 … HW9 50) suffices. This layout is built so that all three
hold, with **exactly the paper's state counts** (the earlier comb layouts, family ``comb``, have the
counts but need paths of 29 steps and more on HW1).

Our reading
-----------
* Cells ``(row, col)``, row 0 north, barriers all around. States: (free cell, heading N/E/S/W)
  named ``r{row}c{col}{heading}`` — 4X states — plus one absorbing ``destroyed`` state (entering a
  trap): 4X + 1. The four states of the goal cell are the targets.
* Actions ``forward``, ``turn-left``, ``turn-right``, each with its effect with probability 9/10 and
  otherwise leaving the state unchanged; forward into a barrier leaves the state unchanged.
* Observations relative to the heading (:func:`pomsat.compiler.families._grid.observation_of`):
  ``walls-`` and F/L/R/B for a wall ahead/left/right/behind, ``.`` for an open side (a trap looks
  like open floor), e.g. ``walls-.LR.``.

Layout
------
West: a large *hall* (rows 1..H−2, columns 1..A) of open floor with isolated pillars and traps on
a lattice (cells with both coordinates even, so any choice of them keeps the hall connected); they
bring the free cells to exactly X. A wall column separates it from the east part, except for one
*door* at row 2. East of the door, the *start hallway* (row 2, n₀ cells, a wall to its south): the
robot starts uniformly in one of its cells facing south. From its east end the *stairs* go down:
south d₀ cells, a left corner (to the east), east e₀ cells, a right corner (to the south), …, south
d_j cells to the goal. Each right corner (and the east end of the start hallway) has a trap niche
straight north of it; straight stretches have trap niches beside them. The hall is kept connected
to the stairs (through the door) so that reachability preprocessing keeps all 4X + 1 states and
every strategy class sees the whole model, as in the paper's counts.

Memory (``--controller paper``)
-------------------------------
* μ = 1 loses: a blind strategy playing only ``forward`` stays put at the start hallway's south
  wall (from every start cell but the east end), one playing only turns never moves, and any mix of
  forward and a turn reaches every cell of the stairs with positive probability, trap niches
  included.
* μ = 2 wins (:func:`follower`, checked by the tests with :func:`pomsat.compiler.strategy.verify.verify`): m0 plays
  forward and switches to m1 on seeing a wall ahead; m1 plays turn-left and switches back to m0 on
  ``walls-.LR.`` (the start hallway, heading east), ``walls-..RB`` (a left corner's exit) or
  ``walls-.L..`` (a right corner's exit, past its niche). Three left turns make a right turn; the
  niche makes a right corner look different from a left one (without it, the second left turn at a
  right corner would show ``walls-..RB`` and send the robot back).
* Our strategy needs exactly the paper's k (steps counting turns and the first bump, from the
  westmost start cell): k = n₀ + 4 + Σd + Σe + 4j for j stairs. ``turn-left`` first (initial
  memory playing it) saves the bump, so the best 2-memory strategy needs k − 1 (HW1 with
  ``--encoding paper``: winning at k = 13, ``unknown`` at k = 12).
* Obs-based memoryless strategies (``--strategy memoryless``) are stronger than blind ones and do
  win here (turn by the corner patterns).

======  ==========  ============  ==========  ==========  =====  ==  ===
preset  paper grid  paper states  our grid    our states  n₀     j   k
======  ==========  ============  ==========  ==========  =====  ==  ===
HW1     11×8        3573          43×31       3573        3      0   14
HW2     11×9        4189          44×36       4189        4      0   16
HW3     11×10       4981          46×41       4981        4      0   18
HW4     15×12       9341          67×52       9341        4      1   22
HW5     19×14       15245         87×64       15245       5      1   30
HW6     23×16       22721         108×75      22721       5      2   35
HW7     27×18       31733         130×85      31733       5      2   40
HW8     29×20       39273         144×98      39273       6      3   45
HW9     31×22       47581         154×109     47581       6      3   50
======  ==========  ============  ==========  ==========  =====  ==  ===

(our grid is W×H with the border; ``Layout.render()`` draws it.)
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from pomsat.compiler.families._grid import ACTIONS, HEADINGS, SUCCESS, Cell, ahead, build, observation_of, state_name, turn
from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy.classes import Strategy, StrategyClass

__all__ = ["ACTIONS", "HEADINGS", "SUCCESS", "HallwayParams", "Layout", "PRESETS", "layout", "generate",
           "follower", "follower_steps", "observation", "state_name"]

START_ROW = 2
#: what m1 (turning left) switches back to forward on
FOLLOWER_GO = frozenset({"walls-..RB", "walls-.L..", "walls-.LR."})
#: the hall's free-cell share: the rest are lattice pillars and traps (at most a quarter of it)
HALL_FILL = 0.85


@dataclass(frozen=True)
class HallwayParams:
    free_cells: int  # X: exactly this many free cells (goal included), states = 4X + 1
    k: int  # the steps our follower needs (the paper's k)
    start_cells: int  # n0 >= 2
    stairs: int  # j: left/right corner pairs
    seed: int
    paper_grid: str = "11x8"  # the paper's W×H: our grid keeps its aspect ratio

    @property
    def stretch(self) -> int:
        """Σd + Σe: the forward steps down the stairs."""
        return self.k - (self.start_cells + 4 + 4 * self.stairs)


def _preset(name: str, grid: str, states: int, k: int, n0: int, j: int) -> tuple[str, HallwayParams]:
    return name, HallwayParams((states - 1) // 4, k, n0, j, int(name[2:]), grid)


#: the size parameter ``pomsat instances --calibrate`` walks (the other parameters stay)
SIZE = "free_cells"
PRESETS: dict[str, HallwayParams] = dict(
    [
        _preset("HW1", "11x8", 3573, 14, 3, 0),
        _preset("HW2", "11x9", 4189, 16, 4, 0),
        _preset("HW3", "11x10", 4981, 18, 4, 0),
        _preset("HW4", "15x12", 9341, 22, 4, 1),
        _preset("HW5", "19x14", 15245, 30, 5, 1),
        _preset("HW6", "23x16", 22721, 35, 5, 2),
        _preset("HW7", "27x18", 31733, 40, 5, 2),
        _preset("HW8", "29x20", 39273, 45, 6, 3),
        _preset("HW9", "31x22", 47581, 50, 6, 3),
    ]
)
ALIASES: dict[str, str] = {str(i): f"HW{i}" for i in range(1, 10)}


@dataclass(frozen=True)
class Layout:
    params: HallwayParams
    width: int
    height: int
    free: frozenset[Cell]
    traps: frozenset[Cell]
    goal: Cell
    start: tuple[Cell, ...]  # west to east
    stairs: tuple[Cell, ...]  # the cells from the start hallway's east end to the goal
    door: Cell

    def render(self) -> str:
        """``#`` barrier, ``.`` floor, ``T`` trap, ``G`` goal, ``s`` start, ``D`` door."""
        marks = {self.goal: "G", self.door: "D", **{c: "s" for c in self.start}}
        rows = []
        for r in range(self.height):
            row = []
            for c in range(self.width):
                cell = (r, c)
                if cell in marks:
                    row.append(marks[cell])
                elif cell in self.traps:
                    row.append("T")
                else:
                    row.append("." if cell in self.free else "#")
            rows.append("".join(row))
        return "\n".join(rows)


def _segments(p: HallwayParams, rng: random.Random) -> list[int]:
    """d0, e0, d1, e1, ..., dj: south stretches at least 2, east ones at least 3, summing to
    ``p.stretch``."""
    mins = [2 if i % 2 == 0 else 3 for i in range(2 * p.stairs + 1)]
    spare = p.stretch - sum(mins)
    if spare < 0:
        raise ValueError(f"k = {p.k} is too small for {p.start_cells} start cells and {p.stairs} stairs")
    for _ in range(spare):
        mins[rng.randrange(len(mins))] += 1
    return mins


def _walk(origin: Cell, segments: list[int]) -> tuple[list[Cell], list[tuple[Cell, str]], list[Cell]]:
    """The stair cells from ``origin`` (the start hallway's east end), the straight ones (where
    a niche may go beside) and the right corners (which get a niche north)."""
    cells, straight, right = [origin], [], []
    r, c = origin
    for i, length in enumerate(segments):
        heading = "S" if i % 2 == 0 else "E"
        for step in range(length):
            r, c = ahead((r, c), heading)
            cells.append((r, c))
            if step < length - 1:
                straight.append(((r, c), heading))
        if heading == "E":
            right.append((r, c))
    return cells, straight, right


def _neighbours(cell: Cell) -> list[Cell]:
    return [ahead(cell, h) for h in HEADINGS]


def _hall_size(p: HallwayParams, hall_free: int, band_width: int, min_height: int) -> tuple[int, int]:
    """(A, H): hall width and grid height with the paper grid's aspect ratio."""
    gw, gh = (int(x) for x in p.paper_grid.split("x"))
    best: tuple[float, int, int] | None = None
    for height in range(min_height, min_height + 400):
        a = math.ceil(hall_free / (HALL_FILL * (height - 2)))
        width = a + 1 + band_width
        score = abs(math.log((width / height) / (gw / gh)))
        if best is None or score < best[0]:
            best = (score, a, height)
    assert best is not None
    return best[1], best[2]


def layout(params: HallwayParams) -> Layout:
    """The layout of ``params`` (deterministic in ``params.seed``)."""
    p = params
    if p.start_cells < 2:
        raise ValueError("the start hallway needs at least 2 cells")
    rng = random.Random(p.seed)
    segments = _segments(p, rng)
    east = sum(segments[1::2])
    south = sum(segments[0::2])
    band_width = p.start_cells + east + 2  # start hallway, stairs, a niche column east
    stairs_cells = p.start_cells + south + east  # the start hallway and the stairs below its end
    hall_free = p.free_cells - stairs_cells - 1  # the door
    a, height = _hall_size(p, hall_free, band_width, START_ROW + south + 2)
    width = a + 1 + band_width + 1
    door = (START_ROW, a + 1)
    start = tuple((START_ROW, c) for c in range(a + 2, a + 2 + p.start_cells))
    cells, straight, right = _walk(start[-1], segments)
    path = set(start) | set(cells)
    assert len(path) == stairs_cells
    goal = cells[-1]

    # niches: north of the start hallway's east end and of each right corner (they tell right
    # corners from left ones), and some beside straight stretches; each touches one path cell
    traps: set[Cell] = set()
    band = range(a + 2, width - 1)

    def fits(niche: Cell, owner: Cell) -> bool:
        if niche in path or niche in traps or niche[1] not in band or not 1 <= niche[0] <= height - 2:
            return False
        return all(n == owner or (n not in path and n not in traps) for n in _neighbours(niche))

    for corner in [start[-1], *right]:
        niche = ahead(corner, "N")
        if not fits(niche, corner):
            raise ValueError(f"no room for the niche north of {corner}")
        traps.add(niche)
    for cell, heading in straight:
        if rng.random() > 0.5:
            continue
        niche = ahead(cell, turn(heading, rng.choice((-1, 1))))
        if fits(niche, cell):
            traps.add(niche)

    # the hall: rows 1..H-2, columns 1..a, minus lattice pillars/traps to hit X exactly
    hall = {(r, c) for r in range(1, height - 1) for c in range(1, a + 1)}
    lattice = sorted((r, c) for r, c in hall if r % 2 == 0 and c % 2 == 0 and r <= height - 3 and c <= a - 1)
    remove = len(hall) - hall_free
    if not 1 <= remove <= len(lattice):
        raise ValueError(f"hall of {len(hall)} cells cannot hold {hall_free} free cells")
    taken = rng.sample(lattice, remove)
    hall_traps = set(taken[: max(1, remove // 3)])
    hall -= set(taken)
    traps |= hall_traps
    free = frozenset(hall | path | {door})
    assert len(free) == p.free_cells, (len(free), p.free_cells)
    return Layout(p, width, height, free, frozenset(traps), goal, start, tuple(cells), door)


def observation(lay: Layout, cell: Cell, heading: str) -> str:
    return observation_of(lay.free, lay.traps, cell, heading)


def follower_steps(lay: Layout) -> int:
    """Steps (forward moves, turns and the first bump, no failures) the wall follower of
    :func:`follower` takes from the westmost start cell to the goal; ValueError if it does not
    get there from every start cell."""
    worst = 0
    for cell in lay.start:
        heading, memory, steps, seen = "S", 0, 0, set()
        while cell != lay.goal:
            if (cell, heading, memory) in seen or steps > 10 * lay.params.k + 100:
                raise ValueError(f"the follower loops from start {lay.start}")
            seen.add((cell, heading, memory))
            if memory == 0:
                nxt = ahead(cell, heading)
                if nxt in lay.traps:
                    raise ValueError(f"the follower walks into the trap {nxt}")
                if nxt in lay.free:
                    cell = nxt
                memory = 1 if observation(lay, cell, heading).startswith("walls-F") else 0
            else:
                heading = turn(heading, -1)
                memory = 0 if observation(lay, cell, heading) in FOLLOWER_GO else 1
            steps += 1
        worst = max(worst, steps)
    return worst


def follower(pomdp: Pomdp) -> Strategy:
    """The 2-memory paper-controller wall follower (deterministic): m0 forward, to m1 on a wall
    ahead; m1 turn-left, back to m0 on an observation in :data:`FOLLOWER_GO`."""
    fwd, left = pomdp.action_names.index("forward"), pomdp.action_names.index("turn-left")
    actions: dict[tuple[int, int], frozenset[int]] = {}
    update: dict[tuple[int, int, int], frozenset[int]] = {}
    for z, name in enumerate(pomdp.obs_names):
        actions[(0, z)] = frozenset({fwd})
        actions[(1, z)] = frozenset({left})
        for a in range(pomdp.num_actions):
            update[(0, z, a)] = frozenset({1 if name.startswith("walls-F") else 0})
            update[(1, z, a)] = frozenset({0 if name in FOLLOWER_GO else 1})
    return Strategy(StrategyClass("fsc", 2, "paper", True), actions, update)


def generate(params: HallwayParams, targets: tuple[str, ...] = (), avoid: tuple[str, ...] = ()) -> Pomdp:
    """The Hallway POMDP of ``params``; ``targets``/``avoid`` specs replace goal / destroyed."""
    lay = layout(params)
    labels = {"start": [state_name(c, "S") for c in lay.start],
              "stairs": [state_name(c, h) for c in lay.stairs for h in HEADINGS]}
    name = f"hallway-{lay.width}x{lay.height}-s{params.seed}"
    return build(name, lay.free, lay.traps, lay.goal, lay.start, labels, targets, avoid)
