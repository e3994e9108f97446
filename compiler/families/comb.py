"""Comb: the first Hallway reading (family ``comb``, presets HW1..HW9) — a robot that sees only
the walls around it must turn at the right places to reach a goal to the south, past trap shafts it
cannot tell from the right one (paper §5).

This was the ``hallway`` family until the layout of :mod:`pomsat.compiler.families.hallway` replaced it:
these comb layouts have the paper's state counts but need witness paths far longer than the
paper's k (HW1: 29 against 14), and with the paper's controller μ = 2 was not found winning. Kept as
a harder, differently shaped family with the same parameters.

After Littman, Cassandra and Kaelbling (1995) as the paper describes its instances: a grid with
barriers and traps, actions forward / turn left / turn right that may all fail (the state stays
the same), an observation "wall or no wall" for each direction, a random start in a designated
region facing south, the goal to the south. The paper's layouts are not published and its state
counts (4X + 1) cannot be derived from its grid sizes: an 11×8 grid has at most 4·88 + 1 = 353
(cell, heading) states, the paper's HW1 has 3573. So our layouts are generated (deterministically,
one fixed seed per preset) on a finer grid with the paper's aspect ratio, with exactly the paper's
number X of free cells: **our state counts equal the paper's** (table below). Paths are therefore
longer than the paper's k (14..50); use ``--k auto`` (or a complete encoding), not the paper's k.

Our reading
-----------
* Cells ``(row, col)``, row 0 north; barriers all around. States: (free cell, heading N/E/S/W)
  named ``r{row}c{col}{heading}`` — 4X states — plus one absorbing ``destroyed`` state (entering a
  trap): 4X + 1, the paper's form. The four states of the goal cell are the targets.
* Actions ``forward``, ``turn-left``, ``turn-right``, each succeeding with probability 9/10 and
  otherwise leaving the state unchanged; forward into a barrier leaves the state unchanged too.
  All actions are enabled everywhere.
* Observations are relative to the heading, as in Littman's hallway: ``walls-`` followed by the
  sides with a wall among F(ront), L(eft), R(ight), B(ack), ``.`` for an open side, e.g.
  ``walls-.LR.`` (a corridor ahead and behind). A trap looks like open floor.
* The layout is a stack of L levels. Level i is a west–east hallway (row ``h_i``), a *sign* (a
  one-cell niche in the wall north of the hallway) just east of the level's *goal shaft* (a
  1-wide corridor going south to the next level's hallway, or to the goal cell on the last level),
  and *trap shafts*: 1-wide dead ends going south whose last cell is a trap. Shafts look the same
  from inside and from the hallway; only the sign tells the goal shaft. The robot starts anywhere
  in the level-0 hallway east of the sign, facing south (uniformly); among these cells is a trap
  shaft's top.
* Targets: the goal cell (label ``goal``); avoid: ``destroyed`` (labels ``avoid``, ``trap``).

Memory. No observation-based memoryless strategy wins: it must go forward when facing south at a
shaft top (``walls-...B``) and down a shaft (``walls-.LR.``) to use the goal shaft, and a start
state at a trap shaft's top then walks into the trap. Two memory states win (the tests verify one
on HW1, HW2, HW4): walk west; remember having just passed the sign (the niche on the right,
``walls-.L..``); at the next shaft top turn left and go down; forget on the next plain corridor
cell. Measured with ``pomsat solve``: HW1 ``--memory 2`` is winning with k = 29 (1.5 s); HW1
memoryless is ``unknown`` after 500 s (layered, k deepened to 928); on a small instance
(``HallwayParams(22, 1, 5, 45, 3)``) memoryless is ``no-strategy`` (complete) and μ = 2 winning.
The paper's μ = 2 is with its controller (actions chosen by memory alone); on the small instance
that class (μ = 2, 3) was still ``unknown`` after 150 s with the rank encoding.

Counts (paper vs ours; grids are ours, the paper's are W×H in its table):

======  ===========  =============  ==============  =========
preset  paper grid   paper states   our grid (W×H)  our states
======  ===========  =============  ==============  =========
HW1     11×8         3573           142×20          3573
HW2     11×9         4189           146×22          4189
HW3     11×10        4981           154×24          4981
HW4     15×12        9341           206×34          9341
HW5     19×14        15245          262×42          15245
HW6     23×16        22721          316×50          22721
HW7     27×18        31733          356×62          31733
HW8     29×20        39273          402×68          39273
HW9     31×22        47581          438×74          47581
======  ===========  =============  ==============  =========
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from pomsat.compiler.families._grid import ACTIONS, HEADINGS, SUCCESS, Cell, build, observation_of, state_name
from pomsat.compiler.model import Pomdp

__all__ = ["ACTIONS", "HEADINGS", "SUCCESS", "HallwayParams", "Layout", "layout", "state_name", "observation", "generate"]


@dataclass(frozen=True)
class HallwayParams:
    width: int  # columns of the grid, border included
    levels: int  # L
    depth: int  # D: rows of shafts below each hallway
    free_cells: int  # X: exactly this many free cells (goal cell included), states = 4X + 1
    seed: int
    paper_grid: str = ""  # the paper's W×H, for the record

    @property
    def height(self) -> int:
        return self.levels * (self.depth + 2) + 2


def _preset(name: str, paper_grid: str, paper_states: int, width: int, levels: int, depth: int, seed: int) -> tuple[str, HallwayParams]:
    return name, HallwayParams(width, levels, depth, (paper_states - 1) // 4, seed, paper_grid)


#: The paper's instances: levels L and shaft depth D grow with the paper's k, the width is about
#: 15% more than the narrowest in which the paper's X fits (room for the seeded randomness).
#: the size parameter ``pomsat instances --calibrate`` walks (the other parameters stay)
SIZE = "free_cells"
PRESETS: dict[str, HallwayParams] = dict(
    [
        _preset("HW1", "11x8", 3573, 142, 1, 16, 1),
        _preset("HW2", "11x9", 4189, 146, 1, 18, 2),
        _preset("HW3", "11x10", 4981, 154, 1, 20, 3),
        _preset("HW4", "15x12", 9341, 206, 2, 14, 4),
        _preset("HW5", "19x14", 15245, 262, 2, 18, 5),
        _preset("HW6", "23x16", 22721, 316, 2, 22, 6),
        _preset("HW7", "27x18", 31733, 356, 3, 18, 7),
        _preset("HW8", "29x20", 39273, 402, 3, 20, 8),
        _preset("HW9", "31x22", 47581, 438, 3, 22, 9),
    ]
)
ALIASES: dict[str, str] = {str(i): f"HW{i}" for i in range(1, 10)}


@dataclass(frozen=True)
class Layout:
    """A generated grid: free cells, trap cells, the goal cell and the start cells."""

    params: HallwayParams
    free: frozenset[Cell]
    traps: frozenset[Cell]
    goal: Cell
    start: tuple[Cell, ...]
    signs: tuple[Cell, ...]  # the niche of each level
    goal_shafts: tuple[int, ...]  # the goal shaft's column of each level

    def render(self) -> str:
        """The layout as text: ``#`` barrier, ``.`` floor, ``T`` trap, ``G`` goal, ``s`` start."""
        rows = []
        for r in range(self.params.height):
            line = []
            for c in range(self.params.width):
                cell = (r, c)
                if cell == self.goal:
                    line.append("G")
                elif cell in self.traps:
                    line.append("T")
                elif cell in self.start:
                    line.append("s")
                elif cell in self.free:
                    line.append(".")
                else:
                    line.append("#")
            rows.append("".join(line))
        return "\n".join(rows)


def layout(params: HallwayParams) -> Layout:
    """Generate the layout of ``params`` (deterministic in ``params.seed``)."""
    p = params
    W, L, D = p.width, p.levels, p.depth
    if D < 3 or L < 1 or W < 12:
        raise ValueError(f"hallway too small: width {W}, levels {L}, depth {D}")
    rng = random.Random(p.seed)
    hall = [1 + i * (D + 2) + 1 for i in range(L)]  # hallway row of each level

    # goal shaft columns: each level's lies 3..7 west of the previous one (the robot always walks
    # west: it arrives at g_{i-1}, needs a plain cell west of it, then the sign at g_i + 1); the
    # level-0 sign leaves a start region of 6..12 cells at the east end
    g: list[int] = [rng.randint(W - 14, W - 8)]
    for _ in range(1, L):
        g.append(g[-1] - 3 - rng.randint(0, 4))
    if g[-1] < 2:
        raise ValueError(f"hallway of width {W} too narrow for {L} levels")

    free: set[Cell] = set()
    for i in range(L):
        h = hall[i]
        free.update((h, c) for c in range(1, W - 1))
        free.add((h - 1, g[i] + 1))  # the sign
        last = D if i == L - 1 else D + 1  # through the next level's niche row
        free.update((h + d, g[i]) for d in range(1, last + 1))
    base = len(free)

    # trap shafts: depth d free cells, then the trap; columns at least 2 apart
    max_depth = D - 2
    shafts: dict[tuple[int, int], int] = {}  # (level, column) -> depth
    allowed: list[tuple[int, int]] = []
    for i in range(L):
        forbidden = {g[i] - 1, g[i], g[i] + 1}  # the goal shaft, its neighbours, the sign's column
        if i > 0:
            forbidden |= {g[i - 1] - 1, g[i - 1]}  # the arrival cell and the plain cell west of it
        cols = [c for c in range(1, W - 1) if c not in forbidden]
        taken: set[int] = set()
        for c in cols:  # a random set of columns, no two adjacent
            if c - 1 not in taken and rng.random() < 0.9:
                taken.add(c)
                allowed.append((i, c))
    # a trap shaft in the start region makes memoryless strategies lose (see the docstring)
    start_cols = list(range(g[0] + 2, W - 2))
    reserved = next(((0, c) for c in start_cols if (0, c) in allowed), None)
    if reserved is None:
        raise ValueError("no room for a trap shaft in the start region")
    target = p.free_cells
    need = target - base
    if need < 1 or need > len(allowed) * max_depth:
        raise ValueError(
            f"{target} free cells do not fit (at least {base + 1}, at most {base + len(allowed) * max_depth})"
        )
    # choose shafts and depths, then adjust one cell at a time to hit the count exactly
    shafts[reserved] = 1
    for key in allowed:
        if key != reserved and rng.random() < 0.8:
            shafts[key] = rng.randint(1, max_depth)
    total = sum(shafts.values())
    keys = sorted(shafts)
    while total > need:
        key = rng.choice(keys)
        if shafts[key] > 1:
            shafts[key] -= 1
            total -= 1
        elif key != reserved:
            del shafts[key]
            keys.remove(key)
            total -= 1
    spare = [k for k in allowed if k not in shafts]
    while total < need:
        growable = [k for k in keys if shafts[k] < max_depth]
        if spare and (not growable or rng.random() < 0.3):
            key = spare.pop(rng.randrange(len(spare)))
            shafts[key] = 1
            keys.append(key)
        else:
            key = rng.choice(growable)
            shafts[key] += 1
        total += 1

    traps: set[Cell] = set()
    for (i, c), d in shafts.items():
        h = hall[i]
        free.update((h + k, c) for k in range(1, d + 1))
        traps.add((h + d + 1, c))
    assert len(free) == target
    start = tuple((hall[0], c) for c in range(g[0] + 2, W - 1))
    goal = (hall[-1] + D, g[-1])
    signs = tuple((hall[i] - 1, g[i] + 1) for i in range(L))
    return Layout(p, frozenset(free), frozenset(traps), goal, start, signs, tuple(g))


def observation(lay: Layout, cell: Cell, heading: str) -> str:
    return observation_of(lay.free, lay.traps, cell, heading)


def generate(params: HallwayParams, targets: tuple[str, ...] = (), avoid: tuple[str, ...] = ()) -> Pomdp:
    """The comb Hallway POMDP of ``params``; ``targets``/``avoid`` specs replace goal / destroyed."""
    lay = layout(params)
    signs = {"sign": [state_name(c, h) for c in lay.signs for h in HEADINGS]}
    name = f"comb-{params.width}x{params.height}-s{params.seed}"
    return build(name, lay.free, lay.traps, lay.goal, lay.start, signs, targets, avoid)
