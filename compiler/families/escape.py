"""Escape: a robot on an N×N grid must never be caught by a randomly moving agent (paper §5).

After the case study of Svoreňová, Chmelík, Leahy, Eniser, Chatterjee, Černá and Belta (HSCC 2015)
as the paper uses it. The paper gives only the outline (four deterministic moves, barrier
observations, the agent seen when adjacent, ``N⁴ + 3`` states, "there is always a path directly to
the goal state, so k = 2 was sufficient"); this module fixes a reading that has exactly those
counts and that property.

Our reading
-----------
* Cells ``(row, col)``, row 0 is the north edge, col 0 the west edge. The only barriers are the
  grid's border.
* States: every pair (robot cell, agent cell) — ``N⁴`` states named ``R{r}.{c}_A{r}.{c}`` — plus
  ``init``, ``goal`` and ``caught``: ``N⁴ + 3`` exactly. The ``N²`` pairs with robot and agent on
  the same cell are part of the product but never reached (a capture leads to ``caught``); they
  are avoid states (absorbing, losing), so they need no actions.
* Actions ``north``, ``south``, ``east``, ``west``, deterministic; a move into the border leaves
  the robot where it is (bumping is the robot's only way to stand still, and the only reason a
  sure escape exists: with moves into the border disabled the robot must always move, and
  ``explicit`` finds no winning strategy even for N = 3). All four actions are enabled everywhere.
* One step from (R, A) with action d: the robot moves to R'. If R' = A the robot walked into the
  agent: ``caught``. Otherwise the mission ends successfully with probability 1/10 (``goal``: the
  safety objective "avoid the agent forever" turned into reachability, as a stopping time), and with
  probability 9/10 the agent makes a lazy random walk step: it moves to each of its in-grid
  neighbours or stays, uniformly; if it lands on R' the robot is ``caught``.
  Hence ``goal`` is one step away from every pair state and two from ``init`` (k = 2), and the
  goal is reached almost surely iff the strategy never risks a capture.
* ``init``: every action deploys the robot to the north-west corner (0, 0) and the agent uniformly
  on one of the other N² − 1 cells (the robot sees it if it lands adjacent).
* Observations: the barriers around the robot (``walls-`` followed by the blocked directions among
  N, S, E, W, or ``none``) and where the agent is if it is on a 4-adjacent cell (``agent-N`` …, or
  ``agent-none``), e.g. ``walls-NW_agent-S``; ``init``, ``goal`` and ``caught`` are observed as
  themselves (the unreachable same-cell pairs are observed as ``caught``).
* Targets: ``goal``; avoid: ``caught`` and the same-cell pairs.

What this reading implies (checked in ``tests/test_families.py``): general strategies win
(``pomsat.compiler.explicit``), and so does a *memoryless* deterministic observation strategy — stay on
the border, bump into a wall while the agent is unseen, flee along the border when it is adjacent
— verified with ``pomsat.compiler.strategy.verify``; ``pomsat solve escape:3 --k 2`` finds one with k = 2.

**Disagreement with the paper.** The paper reports μ = 4 UNSAT and μ = 5 SAT with its controller
(actions chosen by the memory state alone). Here four memory states that each play one direction,
switching on the observation, emulate the memoryless strategy, and the SAT path agrees:
``--strategy fsc --memory 4 --controller paper`` is winning (verified, k = 2) on Escape3, 4 and 5;
μ = 3 is ``no-strategy`` (complete) on Escape3. So in this reading the paper's controller needs
4 memory states, not 5. Any reading with a dummy initial state and a deterministic memoryless
winner gives μ ≤ 4, so the paper's model must need genuine memory; two variants we tried do not
give that either: moves into the border disabled (no strategy wins at all, N = 3..6) and the robot
deployed in the centre (general strategies lose for N = 3 and 5).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from pomsat.compiler.families._common import FamilyBuilder
from pomsat.compiler.model import Pomdp

ACTIONS = ("north", "south", "east", "west")
_DELTA = {"north": (-1, 0), "south": (1, 0), "east": (0, 1), "west": (0, -1)}
_LETTER = {"north": "N", "south": "S", "east": "E", "west": "W"}

#: Probability that the mission ends (successfully) after a robot move that did not hit the agent.
MISSION_END = Fraction(1, 10)


@dataclass(frozen=True)
class EscapeParams:
    size: int  # N: the grid is N×N

    def __post_init__(self) -> None:
        if self.size < 2:
            raise ValueError(f"Escape needs a grid of at least 2×2, got {self.size}")


#: the size parameter ``pomsat instances --calibrate`` walks (the other parameters stay)
SIZE = "size"
PRESETS: dict[str, EscapeParams] = {f"Escape{n}": EscapeParams(n) for n in range(3, 13)}
ALIASES: dict[str, str] = {str(n): f"Escape{n}" for n in range(3, 13)}

Cell = tuple[int, int]


def state_name(robot: Cell, agent: Cell) -> str:
    return f"R{robot[0]}.{robot[1]}_A{agent[0]}.{agent[1]}"


def _walls(n: int, cell: Cell) -> str:
    r, c = cell
    blocked = [("N", r == 0), ("S", r == n - 1), ("E", c == n - 1), ("W", c == 0)]
    letters = "".join(l for l, b in blocked if b)
    return letters or "none"


def _agent_dir(robot: Cell, agent: Cell) -> str:
    dr, dc = agent[0] - robot[0], agent[1] - robot[1]
    return {(-1, 0): "N", (1, 0): "S", (0, 1): "E", (0, -1): "W"}.get((dr, dc), "none")


def observation(n: int, robot: Cell, agent: Cell) -> str:
    if robot == agent:
        return "caught"
    return f"walls-{_walls(n, robot)}_agent-{_agent_dir(robot, agent)}"


def generate(params: EscapeParams, targets: tuple[str, ...] = (), avoid: tuple[str, ...] = ()) -> Pomdp:
    """The Escape POMDP of ``params``; ``targets``/``avoid`` specs replace goal / capture."""
    n = params.size
    cells = [(r, c) for r in range(n) for c in range(n)]
    inside = lambda r, c: 0 <= r < n and 0 <= c < n  # noqa: E731

    def step(cell: Cell, action: str) -> Cell:
        dr, dc = _DELTA[action]
        r, c = cell[0] + dr, cell[1] + dc
        return (r, c) if inside(r, c) else cell

    def agent_moves(cell: Cell) -> list[Cell]:
        return [cell] + [step(cell, a) for a in ACTIONS if step(cell, a) != cell]

    names = {(rb, ag): state_name(rb, ag) for rb in cells for ag in cells}
    fb = FamilyBuilder(f"escape-{n}")
    fb.declare(["init", "goal", "caught"] + list(names.values()), ACTIONS)
    fb.observe("init", "init")
    fb.observe("goal", "goal")
    fb.observe("caught", "caught")

    moves = {cell: agent_moves(cell) for cell in cells}
    dists: dict[tuple[Cell, Cell], dict[str, Fraction]] = {}
    # one probability object per number of agent moves: rows that share their objects are
    # parsed once by the builder (it memoises rows by the objects' identities)
    shares = {k: (1 - MISSION_END) / k for k in {len(m) for m in moves.values()}}

    def after_move(r2: Cell, ag: Cell) -> dict[str, Fraction]:
        """Successor distribution once the robot stands on r2 ≠ ag (shared by up to 5 moves)."""
        dist = dists.get((r2, ag))
        if dist is None:
            dist = {"goal": MISSION_END}
            share = shares[len(moves[ag])]
            for a2 in moves[ag]:  # distinct cells: each successor once
                dist["caught" if a2 == r2 else names[(r2, a2)]] = share
            dists[(r2, ag)] = dist
        return dist

    collisions: list[str] = []
    for (rb, ag), s in names.items():
        fb.observe(s, observation(n, rb, ag))
        if rb == ag:
            collisions.append(s)
            fb.absorbing(s, ACTIONS)
            continue
        for action in ACTIONS:
            r2 = step(rb, action)
            if r2 == ag:
                fb.move(s, action, {"caught": 1})
                continue
            fb.move(s, action, after_move(r2, ag))

    fb.absorbing("goal", ACTIONS)
    fb.absorbing("caught", ACTIONS)
    start = (0, 0)
    deploy = {names[(start, ag)]: Fraction(1, n * n - 1) for ag in cells if ag != start}
    for action in ACTIONS:
        fb.move("init", action, deploy)
    fb.label("caught", ["caught"] + collisions)
    return fb.finish({"init": 1}, ["goal"], ["caught"] + collisions, targets, avoid)
