"""Test oracle for the infinite-play objectives: random small models and every strategy of a class.

Not a test file. :func:`random_objective_pomdp` builds a small random POMDP with no targets and a
Büchi or co-Büchi acceptance (sometimes avoid states); :func:`strategies` enumerates every
strategy of a small class in support form (all keys, no cuts); :func:`wins` decides a strategy by
its own criterion on the product chain, written apart from the verifier: it computes each
reachable pair's reachable set and calls a pair *bottom* when every pair it reaches reaches it
back. Büchi wins iff no avoid pair is reachable and every bottom pair reaches an accepting pair
(of each set); co-Büchi wins iff every bottom pair lies inside the set.
"""

from __future__ import annotations

import itertools
import random
from fractions import Fraction
from typing import Iterator

from pomsat.compiler.model import Pomdp, PomdpBuilder
from pomsat.compiler.strategy.classes import Strategy, StrategyClass

#: the classes the brute force covers within a test's time (a few thousand strategies each)
OBJECTIVE_CLASSES: tuple[StrategyClass, ...] = (
    StrategyClass("memoryless"),
    StrategyClass("memoryless", deterministic=True),
    StrategyClass("fsc", 1, "paper"),
    StrategyClass("fsc", 2, "obs", deterministic=True),
    StrategyClass("fsc", 2, "paper", deterministic=True),
)


def random_objective_pomdp(rng: random.Random, kind: str, *, max_states: int = 5, sets: int = 1,
                           avoid_rate: float = 0.15) -> Pomdp:
    """2-``max_states`` states, 2 actions, 1-2 observations, every state with every action (some
    avoid states, absorbing), acceptance ``kind`` (``buchi`` with ``sets`` sets, or ``cobuchi``)."""
    n = rng.randint(2, max_states)
    states = [f"s{i}" for i in range(n)]
    actions = ["a", "b"]
    n_obs = rng.randint(1, 2)
    b = PomdpBuilder(name="random-objective")
    b.declare_states(states)
    b.declare_actions(actions)
    for s in states:
        b.set_observation(s, f"o{rng.randint(0, n_obs - 1)}")
    avoid = {s for s in states[1:] if rng.random() < avoid_rate}
    for s in states:
        if s in avoid:
            continue
        for a in actions:
            succ = sorted({rng.randint(0, n - 1) for _ in range(rng.randint(1, 3))})
            for t in succ:
                b.add_transition(s, a, states[t], Fraction(1, len(succ)))
    b.set_initial({states[0]: 1})
    for s in avoid:
        b.add_avoid(s)
    count = sets if kind == "buchi" else 1
    chosen = [[s for s in states if rng.random() < 0.4] or [states[rng.randint(0, n - 1)]] for _ in range(count)]
    b.set_acceptance(kind, chosen)
    return b.build()


def _nonempty(items: list[int], single: bool) -> list[frozenset[int]]:
    if single:
        return [frozenset((x,)) for x in items]
    return [frozenset(c) for r in range(1, len(items) + 1) for c in itertools.combinations(items, r)]


def strategies(pomdp: Pomdp, cls: StrategyClass) -> Iterator[Strategy]:
    """Every strategy of ``cls`` on ``pomdp`` (initial memory m0), all keys assigned."""
    mu, det = cls.memory, cls.deterministic
    obs_enabled = pomdp.obs_enabled()
    zs = [z for z in range(pomdp.num_obs) if obs_enabled[z]]
    if cls.paper_controller:
        choices = [_nonempty(list(range(pomdp.num_actions)), det) for _ in range(mu)]
        action_maps = ({(m, z): sets[m] for m in range(mu) for z in zs} for sets in itertools.product(*choices))
    else:
        keys = [(m, z) for m in range(mu) for z in zs]
        opts = [_nonempty(list(obs_enabled[z]), det) for _, z in keys]
        action_maps = (dict(zip(keys, pick)) for pick in itertools.product(*opts))
    ukeys = [(m, z, a) for m in range(mu) for z in range(pomdp.num_obs) for a in range(pomdp.num_actions)]
    for acts in action_maps:
        if mu == 1:
            yield Strategy(cls, acts)
            continue
        for pick in itertools.product(*[_nonempty(list(range(mu)), det) for _ in ukeys]):
            yield Strategy(cls, acts, dict(zip(ukeys, pick)))


def _successors(pomdp: Pomdp, strategy: Strategy, pair: tuple[int, int]) -> set[tuple[int, int]]:
    s, m = pair
    out: set[tuple[int, int]] = set()
    if s in pomdp.avoid:
        return out
    for a in strategy.act(m, pomdp.obs[s]):
        if a not in pomdp.trans[s]:
            continue
        for t, _ in pomdp.trans[s][a]:
            for m2 in strategy.next_memory(m, pomdp.obs[t], a):
                out.add((t, m2))
    return out


def wins(pomdp: Pomdp, strategy: Strategy) -> bool:
    """The oracle's own decision (see the module docstring)."""
    acc = pomdp.acceptance
    assert acc is not None
    start = [(s, strategy.initial_memory) for s in pomdp.initial_support()]
    reach: dict[tuple[int, int], set[tuple[int, int]]] = {}

    def closure(p: tuple[int, int]) -> set[tuple[int, int]]:
        if p not in reach:
            seen, todo = {p}, [p]
            while todo:
                for q in _successors(pomdp, strategy, todo.pop()):
                    if q not in seen:
                        seen.add(q)
                        todo.append(q)
            reach[p] = seen
        return reach[p]

    reachable: set[tuple[int, int]] = set()
    for p in start:
        reachable |= closure(p)
    for s, m in reachable:
        if s in pomdp.avoid:
            return False
        if not any(a in pomdp.trans[s] for a in strategy.act(m, pomdp.obs[s])):
            return False  # the strategy plays nothing there: undefined, losing
    for p in reachable:
        r = closure(p)
        if not all(p in closure(q) for q in r):
            continue  # not in a bottom SCC
        if acc.kind == "buchi":
            if not all(any(s in part for s, _ in r) for part in acc.sets):
                return False
        elif not all(s in acc.sets[0] for s, _ in r):
            return False
    return True


def exists_winning_objective(pomdp: Pomdp, cls: StrategyClass) -> Strategy | None:
    return next((st for st in strategies(pomdp, cls) if wins(pomdp, st)), None)
