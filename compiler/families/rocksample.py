"""RockSample, the paper's variant: a rover on a 3×3 grid must bring home two good rock samples.

After Smith and Simmons (UAI 2004) as the paper (§5) modifies it. The paper gives the rules and
the state counts 9·[(n+2)·2ⁿ⁻¹ − (2n+1)] (351, 909, 2187, 5049, 11367, 25173 for n = 4..9); this
module fixes a reading that has exactly that many product states.

Our reading
-----------
* Cells ``(row, col)`` of a 3×3 grid; the rover starts in the north-west corner (0, 0). Rock i
  lies on ``ROCK_CELLS[i]`` (fixed, distinct; corners and centre first).
* Rock qualities ``q`` (G good / B bad per rock) are fixed at the start, drawn uniformly among the
  configurations with at least two good rocks (the others cannot be won and are left out: the
  paper's "− (2n+1)", one configuration with no good rock and n with one).
* Sample status ``held``: no sample (``-``) or the index of the one good rock whose sample the rover
  carries. A state is (rover cell, q, held), named ``at{r}{c}_{q}_held{h}``, e.g.
  ``at02_GGBB_held1``. Per configuration with g good rocks there are 1 + g statuses, so the
  product has exactly 9·Σ_{g≥2}(1+g)·C(n,g) = 9·[(n+2)·2ⁿ⁻¹ − (2n+1)] states: the paper's count.
* Two absorbing states are added **outside** that count: ``goal`` (second good sample obtained) and
  ``destroyed`` (a bad rock was sampled). ``num_states`` is the paper's count + 2.
* Actions ``north``, ``south``, ``east``, ``west`` (deterministic; into the border: no move) and
  ``sample``: on a cell without a rock it does nothing; on a bad rock the rover is ``destroyed``;
  on a good rock j with no sample it now holds j; holding another good rock i ≠ j the mission is
  complete (``goal``); holding j itself (re-sampling) it has probability ½ of no effect and ½ of
  destroying the sample (held becomes ``-``, so j must be sampled again). All actions are enabled
  everywhere.
* Observations: the rover's cell, and the quality of the rock on it ("The type of the rock is not
  known to the rover, until the rock site is visited"): ``at02``, ``at02_good``, ``at02_bad``.
  The sample status is not observed. ``goal``/``destroyed`` are observed as themselves.
* Targets ``goal``; avoid ``destroyed``.

Memory (measured with ``pomsat solve``, RS4): the paper's μ = 1 (blind) controller cannot win,
since sampling is required on good rocks and fatal on bad ones; the observation-based memoryless
class wins only by randomising between sampling and moving at a good rock (``--deterministic``
memoryless is ``no-strategy``, complete: a deterministic one re-samples the same rock forever);
the paper's controller with μ = 2 (a "move" and a "sample" memory state, switched on the ``_good``
observation) wins with k = 8, as in the paper.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from itertools import product

from pomsat.compiler.families._common import FamilyBuilder
from pomsat.compiler.model import Pomdp

ACTIONS = ("north", "south", "east", "west", "sample")
_DELTA = {"north": (-1, 0), "south": (1, 0), "east": (0, 1), "west": (0, -1)}
GRID = 3
START = (0, 0)
#: Where rock i lies; instances with n rocks use the first n.
ROCK_CELLS: tuple[tuple[int, int], ...] = (
    (0, 2), (2, 0), (2, 2), (1, 1), (0, 1), (1, 0), (1, 2), (2, 1), (0, 0),
)
HALF = Fraction(1, 2)


@dataclass(frozen=True)
class RockSampleParams:
    rocks: int  # n, 1..9 (n ≥ 2 for the goal to be reachable)

    def __post_init__(self) -> None:
        if not 2 <= self.rocks <= len(ROCK_CELLS):
            raise ValueError(f"RockSample needs 2..{len(ROCK_CELLS)} rocks, got {self.rocks}")


#: the size parameter ``pomsat instances --calibrate`` walks (the other parameters stay)
SIZE = "rocks"
PRESETS: dict[str, RockSampleParams] = {f"RS{n}": RockSampleParams(n) for n in range(4, 10)}
ALIASES: dict[str, str] = {str(n): f"RS{n}" for n in range(4, 10)}
ALIASES.update({f"RS[{n}]": f"RS{n}" for n in range(4, 10)})


def paper_count(n: int) -> int:
    """The paper's state count 9·[(n+2)·2ⁿ⁻¹ − (2n+1)] (the product, without goal/destroyed)."""
    return 9 * ((n + 2) * 2 ** (n - 1) - (2 * n + 1))


def state_name(cell: tuple[int, int], quality: str, held: int | None) -> str:
    return f"at{cell[0]}{cell[1]}_{quality}_held{'-' if held is None else held}"


def generate(params: RockSampleParams, targets: tuple[str, ...] = (), avoid: tuple[str, ...] = ()) -> Pomdp:
    """The RockSample POMDP of ``params``; ``targets``/``avoid`` specs replace goal / destroyed."""
    n = params.rocks
    rock_at = {cell: i for i, cell in enumerate(ROCK_CELLS[:n])}
    cells = [(r, c) for r in range(GRID) for c in range(GRID)]
    qualities = ["".join(q) for q in product("GB", repeat=n) if q.count("G") >= 2]

    def step(cell: tuple[int, int], action: str) -> tuple[int, int]:
        dr, dc = _DELTA[action]
        r, c = cell[0] + dr, cell[1] + dc
        return (r, c) if 0 <= r < GRID and 0 <= c < GRID else cell

    keys = [
        (cell, q, held)
        for cell in cells
        for q in qualities
        for held in [None] + [i for i in range(n) if q[i] == "G"]
    ]
    fb = FamilyBuilder(f"rocksample-{n}")
    fb.declare([state_name(*k) for k in keys] + ["goal", "destroyed"], ACTIONS)
    for cell, q, held in keys:
        s = state_name(cell, q, held)
        rock = rock_at.get(cell)
        where = f"at{cell[0]}{cell[1]}"
        fb.observe(s, where if rock is None else f"{where}_{'good' if q[rock] == 'G' else 'bad'}")
        for action in ACTIONS[:4]:
            fb.move(s, action, {state_name(step(cell, action), q, held): 1})
        if rock is None:
            fb.move(s, "sample", {s: 1})
        elif q[rock] == "B":
            fb.move(s, "sample", {"destroyed": 1})
        elif held is None:
            fb.move(s, "sample", {state_name(cell, q, rock): 1})
        elif held != rock:
            fb.move(s, "sample", {"goal": 1})
        else:
            fb.move(s, "sample", {s: HALF, state_name(cell, q, None): HALF})
    # observations are registered in state order, so that written models read back identical
    fb.observe("goal", "goal")
    fb.observe("destroyed", "destroyed")
    fb.absorbing("goal", ACTIONS)
    fb.absorbing("destroyed", ACTIONS)
    start = Fraction(1, len(qualities))
    initial = {state_name(START, q, None): start for q in qualities}
    fb.label("destroyed", ["destroyed"])
    return fb.finish(initial, ["goal"], ["destroyed"], targets, avoid)
