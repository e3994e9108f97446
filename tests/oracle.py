"""Test oracles: random small POMDPs and a brute-force search over all strategies of a class.

Not a test file. Tests import it as ``from oracle import ...`` (``tests/conftest.py`` puts
``tests/`` on ``sys.path``), as they import every helper module of ``tests/``.

* :func:`random_pomdp` builds a small random valid POMDP from any integer source: a
  ``random.Random`` or a hypothesis ``draw``; :func:`pomdps` is the hypothesis strategy.
* :func:`paper_m1`, :func:`paper_m2`, :func:`paper_m3`, :func:`memory_needed`,
  :func:`randomisation_needed` build hand-made models whose answers are known.
* :func:`exists_winning` decides by exhaustive search whether a strategy of a class wins, and
  returns one (checked by :func:`compiler.verify.verify`) or None.

The search is exhaustive over strategies in support form (a nonempty action set per action key, a
nonempty set of memory successors per update key, initial memory m0) but assigns a key only when
the product exploration under the partial strategy first reaches it: keys never reached cannot
matter. Sound cuts keep it fast (tests/test_explicit.py checks them against the plain search):

* smaller memory first: a winning strategy with μ - 1 memory states is one with μ;
* symmetry: memory states other than m0 are interchangeable, so a new memory state is always the
  lowest-numbered one not used yet;
* optimism: assigned keys only ever gain company, so every completion's reachable set contains
  today's. If a pair reachable now cannot win almost surely even in a relaxed game (any single
  action at an unassigned action key, any memory state at an unassigned update, shared keys not
  kept consistent), no completion wins.

Every strategy returned has been accepted by :func:`compiler.verify.verify`.
"""

from __future__ import annotations

import random
from fractions import Fraction
from itertools import combinations
from typing import Any, Callable, Iterator

from pomsat.compiler.model import Pomdp, PomdpBuilder
from pomsat.compiler.strategy.classes import Strategy, StrategyClass
from pomsat.compiler.strategy.verify import verify

Pick = Callable[[int, int], int]  # pick(lo, hi): an integer in [lo, hi], both included

#: Every class the oracle covers, for parametrised tests.
ORACLE_CLASSES: tuple[StrategyClass, ...] = tuple(
    [StrategyClass("memoryless", 1, "obs", det) for det in (False, True)]
    + [
        StrategyClass("fsc", mu, ctl, det)
        for ctl in ("obs", "paper")
        for mu in (1, 2, 3)
        for det in (False, True)
    ]
)


# -- random models ---------------------------------------------------------------------------------


def _picker(source: random.Random | Callable[..., Any]) -> Pick:
    if isinstance(source, random.Random):
        return source.randint
    from hypothesis import strategies as st  # only needed with a hypothesis draw

    return lambda lo, hi: source(st.integers(lo, hi))


def _subset(pick: Pick, items: list[Any]) -> list[Any]:
    """A random nonempty subset of ``items`` (order kept)."""
    chosen = [x for x in items if pick(0, 1)]
    return chosen or [items[pick(0, len(items) - 1)]]


def random_pomdp(
    source: random.Random | Callable[..., Any],
    *,
    min_states: int = 2,
    max_states: int = 5,
    max_actions: int = 2,
    max_obs: int = 3,
) -> Pomdp:
    """A random valid POMDP: 2–5 states, 1–2 actions, 1–3 observations, ≥1 target.

    Sometimes avoid states, sometimes an initial distribution over two states; observations may
    mix targets and non-targets; different observations may enable different actions (states of
    one observation always enable the same ones, as the builder requires).
    ``source`` is a ``random.Random`` or a hypothesis ``draw``.
    """
    pick = _picker(source)
    n = pick(min_states, max_states)
    # mostly every action: with one action (or one per observation) there is nothing to choose
    k = max_actions if pick(0, 3) else pick(1, max_actions)
    n_obs = pick(1, min(max_obs, n))
    states = [f"s{i}" for i in range(n)]
    actions = ["a", "b", "c", "d"][:k]
    obs_of = [pick(0, n_obs - 1) for _ in range(n)]

    n_targets = pick(1, max(1, n // 2))
    order = list(range(n))
    for i in range(n - 1, 0, -1):  # Fisher–Yates with the picker so hypothesis can shrink it
        j = pick(0, i)
        order[i], order[j] = order[j], order[i]
    targets = set(order[:n_targets])
    rest = order[n_targets:]
    avoid = set(rest[: pick(0, min(1, len(rest)))]) if rest and pick(0, 2) == 0 else set()

    enabled_of_obs = {z: actions if pick(0, 1) else _subset(pick, actions) for z in range(n_obs)}
    b = PomdpBuilder(name="random")
    b.declare_states(states)
    b.declare_actions(actions)
    for s in range(n):
        b.set_observation(states[s], f"o{obs_of[s]}")
    for s in range(n):
        if s in targets or s in avoid:
            continue
        for a in enabled_of_obs[obs_of[s]]:
            # one to three successors: sparse supports make the classes differ
            succ = sorted({pick(0, n - 1) for _ in range(pick(1, 3))})
            p = Fraction(1, len(succ))
            for t in succ:
                b.add_transition(states[s], a, states[t], p)
    # mostly start outside the targets: a target start is a trivial win
    starts = rest if rest and pick(0, 7) else order
    if len(starts) >= 2 and pick(0, 3) == 0:
        i1 = pick(0, len(starts) - 1)
        i2 = (i1 + pick(1, len(starts) - 1)) % len(starts)
        b.set_initial({states[starts[i1]]: Fraction(1, 2), states[starts[i2]]: Fraction(1, 2)})
    else:
        b.set_initial({states[starts[pick(0, len(starts) - 1)]]: 1})
    for t in targets:
        b.add_target(states[t])
    for s in avoid:
        b.add_avoid(states[s])
    return b.build()


def pomdps(**kwargs: int) -> Any:
    """Hypothesis strategy of small random POMDPs (see :func:`random_pomdp`)."""
    from hypothesis import strategies as st

    @st.composite
    def _pomdps(draw: Any) -> Pomdp:
        return random_pomdp(draw, **kwargs)

    return _pomdps()


# -- hand-built models ------------------------------------------------------------------------------


def leaky_target() -> Pomdp:
    """s0 -> {s0, G}; the target G is changed by hand (the builder drops moves out of targets) to
    lead into a losing loop L: whatever follows that edge is wrong (correction 2)."""
    import dataclasses

    b = PomdpBuilder(name="leaky-target")
    b.add_transition("s0", "go", "s0", "1/2")
    b.add_transition("s0", "go", "G", "1/2")
    b.add_transition("L", "go", "L", 1)
    b.set_initial({"s0": 1})
    b.add_target("G")
    p = b.build()
    g, lo, go = p.state_names.index("G"), p.state_names.index("L"), p.action_names.index("go")
    trans = list(p.trans)
    trans[g] = {go: ((lo, Fraction(1)),)}
    return dataclasses.replace(p, trans=tuple(trans))


def paper_m1() -> Pomdp:
    """The paper's Markov chain M1: s0 -> {s0, G}, 1/2 each. Winning."""
    b = PomdpBuilder(name="paper-m1")
    b.add_transition("s0", "go", "s0", Fraction(1, 2))
    b.add_transition("s0", "go", "G", Fraction(1, 2))
    b.set_initial({"s0": 1})
    b.add_target("G")
    return b.build()


def paper_m2(shared_obs: bool = False) -> Pomdp:
    """The paper's M2: s0 -> {L, G, s0}, 1/3 each; L an absorbing non-target. Losing.

    ``shared_obs=True`` gives s0 and L one observation: the trap for a plain MDP over supports,
    where the support {s0, L} looks winning because *some* state of it reaches G."""
    b = PomdpBuilder(name="paper-m2")
    for t in ("L", "G", "s0"):
        b.add_transition("s0", "go", t, Fraction(1, 3))
    b.add_transition("L", "go", "L", 1)
    b.set_initial({"s0": 1})
    b.add_target("G")
    if shared_obs:
        b.set_observation("s0", "o")
        b.set_observation("L", "o")
        b.set_observation("G", "goal")
    return b.build()


def paper_m3() -> Pomdp:
    """The paper's M3 (docs/interfaces.md): winning by playing a at s0, losing by playing only b."""
    b = PomdpBuilder(name="m3")
    b.declare_states(["s0", "V", "U", "G"])
    b.declare_actions(["a", "b"])
    for s, z in (("s0", "o0"), ("V", "o1"), ("U", "o2"), ("G", "goal")):
        b.set_observation(s, z)
    b.add_transition("s0", "a", "V", 1)
    b.add_transition("s0", "b", "U", 1)
    for a in ("a", "b"):
        for t in ("U", "s0", "G"):
            b.add_transition("V", a, t, Fraction(1, 3))
        for t in ("U", "s0"):
            b.add_transition("U", a, t, Fraction(1, 2))
    b.set_initial({"s0": 1})
    b.add_target("G")
    return b.build()


def memory_needed() -> Pomdp:
    """A coin at s0 sends the play left (l) or right (r), seen as ol / or; both then lead to
    cl / cr, which look alike (observation c). At cl only a is safe, at cr only b (the other
    action falls into the avoid state X). Memoryless loses; two memory states remembering
    left/right win (obs controller), and so does the general strategy."""
    b = PomdpBuilder(name="memory-needed")
    obs = {"s0": "start", "l": "ol", "r": "or", "cl": "c", "cr": "c", "G": "goal", "X": "bad"}
    b.declare_states(list(obs))
    b.declare_actions(["a", "b"])
    for s, z in obs.items():
        b.set_observation(s, z)
    b.add_transition("s0", "a", "l", Fraction(1, 2))
    b.add_transition("s0", "a", "r", Fraction(1, 2))
    b.add_transition("l", "a", "cl", 1)
    b.add_transition("r", "a", "cr", 1)
    b.add_transition("cl", "a", "G", 1)
    b.add_transition("cl", "b", "X", 1)
    b.add_transition("cr", "a", "X", 1)
    b.add_transition("cr", "b", "G", 1)
    b.set_initial({"s0": 1})
    b.add_target("G")
    b.add_avoid("X")
    return b.build()


def randomisation_needed() -> Pomdp:
    """x and y look alike; at x, a reaches G and b loops, at y the other way round; the start is
    x or y. Every deterministic memoryless strategy loops forever on one of them; playing both
    actions wins."""
    b = PomdpBuilder(name="randomisation-needed")
    b.declare_states(["x", "y", "G"])
    b.declare_actions(["a", "b"])
    b.set_observation("x", "o")
    b.set_observation("y", "o")
    b.set_observation("G", "goal")
    b.add_transition("x", "a", "G", 1)
    b.add_transition("x", "b", "x", 1)
    b.add_transition("y", "a", "y", 1)
    b.add_transition("y", "b", "G", 1)
    b.set_initial({"x": Fraction(1, 2), "y": Fraction(1, 2)})
    b.add_target("G")
    return b.build()


# -- brute force -----------------------------------------------------------------------------------


def _nonempty_subsets(items: tuple[int, ...] | range, deterministic: bool) -> list[frozenset[int]]:
    items = tuple(items)
    if deterministic:
        return [frozenset((x,)) for x in items]
    return [frozenset(c) for r in range(1, len(items) + 1) for c in combinations(items, r)]


class SearchLimit(Exception):
    """The search explored more partial strategies than its ``node_limit``."""


class _Search:
    """Depth-first search over partial strategies of one class on one model."""

    def __init__(
        self,
        pomdp: Pomdp,
        cls: StrategyClass,
        prune: bool = True,
        node_limit: int | None = None,
        symmetry: bool = True,
    ) -> None:
        self.p = pomdp
        self.symmetry = symmetry
        self.prune = prune
        self.node_limit = node_limit
        self.cls = cls
        self.mu = cls.memory
        self.paper = cls.paper_controller
        self.absorbing = pomdp.targets | pomdp.avoid
        obs_enabled = pomdp.obs_enabled()
        all_actions = tuple(range(pomdp.num_actions))
        # indexed by the action key's second part: the observation, or -1 (paper controller)
        self.act_choices: dict[int, list[frozenset[int]]] = {
            z: _nonempty_subsets(obs_enabled[z], cls.deterministic) for z in range(pomdp.num_obs)
        }
        self.act_choices[-1] = _nonempty_subsets(all_actions, cls.deterministic)
        self.mem_choices = _nonempty_subsets(range(self.mu), cls.deterministic)
        # action key: (m, z) for the obs controller, (m, -1) for the paper controller
        self.actions: dict[tuple[int, int], frozenset[int]] = {}
        self.update: dict[tuple[int, int, int], frozenset[int]] = {}
        self.nodes = 0

    # keys and their current values (None = unassigned)
    def _akey(self, m: int, z: int) -> tuple[int, int]:
        return (m, -1 if self.paper else z)

    def _acts(self, s: int, m: int) -> tuple[frozenset[int] | None, tuple[int, int]]:
        key = self._akey(m, self.p.obs[s])
        return self.actions.get(key), key

    def _moves(self, s: int, m: int) -> Iterator[tuple[int, int, tuple[int, ...] | None]]:
        """(a, t, memory successors or None if unassigned) for the actions played at (s, m)."""
        chosen, _ = self._acts(s, m)
        row = self.p.trans[s]
        for a in chosen or ():
            if a not in row:
                continue
            for t in self.p.succ(s, a):
                if self.mu == 1:
                    yield a, t, (0,)
                else:
                    nxt = self.update.get((m, self.p.obs[t], a))
                    yield a, t, (tuple(nxt) if nxt is not None else None)

    def _can_win(self) -> bytearray:
        """Pairs that may still win almost surely, in a relaxation of the current partial strategy.

        Relaxation (an over-approximation of every completion's product): at a pair whose action key
        is unassigned the controller may pick any single enabled action, at one whose key is
        assigned it plays the whole set; an unassigned memory update may go to any memory state,
        chosen per successor state (shared keys are not kept consistent). On that game the
        greatest fixpoint "stay in W, reach a target with positive probability" contains the
        reachable pairs of every winning completion.
        """
        mu, n, p = self.mu, self.p.num_states, self.p
        size = n * mu
        if not self.prune:
            return bytearray(b"\x01") * size
        # moves[q] = list of moves; a move = list of outcomes; an outcome = tuple of pairs of which
        # the strategy may keep any nonempty part (unassigned update) or must keep all (assigned)
        moves: list[list[list[tuple[bool, tuple[int, ...]]]]] = [[] for _ in range(size)]
        for s in range(n):
            if s in self.absorbing:
                continue
            row = p.trans[s]
            for m in range(mu):
                chosen, _ = self._acts(s, m)
                groups = [tuple(chosen)] if chosen is not None else [(a,) for a in row]
                for group in groups:
                    move: list[tuple[bool, tuple[int, ...]]] = []
                    for a in group:
                        if a not in row:
                            continue
                        for t in p.succ(s, a):
                            if mu == 1:
                                move.append((True, (t,)))
                                continue
                            nxt = self.update.get((m, p.obs[t], a))
                            if nxt is None:
                                move.append((False, tuple(t * mu + x for x in range(mu))))
                            else:
                                move.append((True, tuple(t * mu + x for x in sorted(nxt))))
                    if move:
                        moves[s * mu + m].append(move)
        targets = [t * mu + x for t in p.targets for x in range(mu)]
        in_w = bytearray(b"\x01") * size
        while True:
            rev: list[list[int]] = [[] for _ in range(size)]
            for q in range(size):
                if not in_w[q]:
                    continue
                for move in moves[q]:
                    if all(
                        all(in_w[r] for r in outs) if forced else any(in_w[r] for r in outs)
                        for forced, outs in move
                    ):
                        for _forced, outs in move:
                            for r in outs:
                                if in_w[r]:
                                    rev[r].append(q)
            good = bytearray(size)
            stack = [q for q in targets if in_w[q]]
            for q in stack:
                good[q] = 1
            while stack:
                r = stack.pop()
                for q in rev[r]:
                    if not good[q]:
                        good[q] = 1
                        stack.append(q)
            if good == in_w:
                return good
            in_w = good

    def _analyse(self) -> tuple[str, Any]:
        """('lose', None) | ('complete', None) | ('act', key) | ('upd', key): what to do next."""
        good = self._can_win()
        mu = self.mu
        seen = set()
        queue = []
        for s in self.p.initial_support():
            if s * mu not in seen:
                seen.add(s * mu)
                queue.append(s * mu)
        branch: tuple[str, Any] | None = None
        head = 0
        while head < len(queue):
            p = queue[head]
            head += 1
            if not good[p]:
                return ("lose", None)
            s, m = divmod(p, mu)
            if s in self.absorbing:
                continue
            chosen, akey = self._acts(s, m)
            if chosen is None:
                branch = branch or ("act", akey)
                continue
            for a, t, nxt in self._moves(s, m):
                if nxt is None:
                    branch = branch or ("upd", (m, self.p.obs[t], a))
                    continue
                for m2 in nxt:
                    q = t * mu + m2
                    if q not in seen:
                        seen.add(q)
                        queue.append(q)
        return branch or ("complete", None)

    def _used_memory(self) -> int:
        """Memory states in use are always 0..u-1 (symmetry breaking); return u."""
        used = 1
        for ms in self.update.values():
            used = max(used, max(ms) + 1)
        return used

    def _upd_choices(self) -> list[frozenset[int]]:
        if not self.symmetry:
            return self.mem_choices
        u = self._used_memory()
        out = []
        for c in self.mem_choices:
            new = sorted(x for x in c if x >= u)
            if new == list(range(u, u + len(new))):
                out.append(c)
        return out

    def strategy(self) -> Strategy:
        if self.paper:
            actions = {
                (m, z): acts for (m, _), acts in self.actions.items() for z in range(self.p.num_obs)
            }
        else:
            actions = dict(self.actions)
        update = dict(self.update) if self.mu > 1 else {}
        return Strategy(cls=self.cls, actions=actions, update=update, initial_memory=0)

    def run(self) -> Strategy | None:
        # explicit stack of (kind, key, remaining choices) so deep searches cannot overflow
        stack: list[tuple[str, Any, list[frozenset[int]]]] = []
        while True:
            self.nodes += 1
            if self.node_limit is not None and self.nodes > self.node_limit:
                raise SearchLimit(f"more than {self.node_limit} partial strategies")
            what, key = self._analyse()
            if what == "complete":
                candidate = self.strategy()
                if verify(self.p, candidate).ok:
                    return candidate
            elif what in ("act", "upd"):
                choices = self.act_choices[key[1]] if what == "act" else self._upd_choices()
                stack.append((what, key, list(reversed(choices))))
            # advance to the next untried choice, backtracking as needed
            while stack:
                kind, k, remaining = stack[-1]
                table = self.actions if kind == "act" else self.update
                if remaining:
                    table[k] = remaining.pop()
                    break
                table.pop(k, None)
                stack.pop()
            else:
                return None


#: Default bound on the partial strategies one search explores; past it :class:`SearchLimit` is
#: raised instead of hanging a test run (no model of :func:`random_pomdp` came near it).
NODE_LIMIT = 1_000_000


def exists_winning(
    pomdp: Pomdp,
    cls: StrategyClass,
    *,
    prune: bool = True,
    node_limit: int | None = NODE_LIMIT,
    symmetry: bool = True,
) -> Strategy | None:
    """A strategy of class ``cls`` that wins almost surely on ``pomdp`` (verified), or None if
    no strategy of that class (with initial memory m0) wins. Exhaustive; for small models only.

    A winning strategy with fewer memory states is one with more (the extra states unused), so
    μ - 1 is tried first and its strategy lifted: the μ-search then only runs when it must.

    ``prune=False`` / ``symmetry=False`` switch off the optimistic / the symmetry cut: much slower,
    used to test that the cuts never change an answer. ``node_limit`` (per memory size) raises
    :class:`SearchLimit` when the search explores more partial strategies than that."""
    return search_nodes(pomdp, cls, prune=prune, node_limit=node_limit, symmetry=symmetry)[0]


def search_nodes(
    pomdp: Pomdp,
    cls: StrategyClass,
    *,
    prune: bool = True,
    node_limit: int | None = NODE_LIMIT,
    symmetry: bool = True,
) -> tuple[Strategy | None, int]:
    """Like :func:`exists_winning`, also returning the number of partial strategies explored."""
    nodes = 0
    if cls.memory > 1:
        smaller = StrategyClass(cls.kind, cls.memory - 1, cls.controller, cls.deterministic)
        found, nodes = search_nodes(pomdp, smaller, prune=prune, node_limit=node_limit, symmetry=symmetry)
        if found is not None:
            lifted = Strategy(cls=cls, actions=dict(found.actions), update=dict(found.update), initial_memory=0)
            if cls.memory == 2:  # memory 1 leaves the update implicit (always m0): spell it out
                lifted.update = {
                    (0, z, a): frozenset((0,)) for z in range(pomdp.num_obs) for a in range(pomdp.num_actions)
                }
            verdict = verify(pomdp, lifted)
            if not verdict.ok:
                raise AssertionError(f"lifting a winning {smaller.label()} strategy failed: {verdict.reason}")
            return lifted, nodes
    search = _Search(pomdp, cls, prune, node_limit, symmetry)
    return search.run(), nodes + search.nodes
