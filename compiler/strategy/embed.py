"""A memoryless strategy written as a finite-state controller of a bigger class (a cheap pass).

The μ-memory instances grow with μ²; a memoryless observation-based strategy σ (observation →
nonempty action set) that wins is also a winning strategy of a μ-memory class whenever the class
can express it, and a memoryless instance is small. :func:`embed_memoryless` writes σ in the
asked class, or says it does not fit (None):

* **obs controller** (any μ): A(m, z) = σ(z) and U(m, z', a) = {m0} for every memory state m;
  every memory state plays like m0, only m0 is ever reached.
* **paper controller** (actions by memory alone): one memory state per distinct support
  S_0..S_{r-1} that σ plays at the observations it can reach, A(m_i) = S_i, and
  U(m, z', a) = {m_j} with S_j = σ(z'): the memory holds "the support of the observation just
  seen". It fits only if r ≤ μ and all non-target initial states' observations have the same
  support (that support's memory state is m0). Memory states beyond r copy m0's set.
* **deterministic** classes: only if every support played at a reachable observation is one
  action (the strategy shrunk after a memoryless solve often is).

The product chain of the embedding is the memoryless chain with each state paired with one memory
state, so the embedding wins iff σ does; callers still verify it (:func:`pomsat.compiler.strategy.verify.verify`)
before they report it. Pure: no process, no clock.
"""

from __future__ import annotations

from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy.classes import Strategy, StrategyClass
from pomsat.compiler.strategy.graph import reachable_pairs


def reachable_observations(pomdp: Pomdp, strategy: Strategy) -> set[int]:
    """Observations of the non-absorbing states a memoryless ``strategy`` can reach.

    >>> from pomsat.compiler.formats.native import from_dict
    >>> m = from_dict({"states": ["s", "u", "G"], "actions": ["go"], "initial": "s", "targets": ["G"],
    ...                "observations": {"s": "zs", "u": "zu", "G": "zg"},
    ...                "transitions": {"s": {"go": {"G": 1}}, "u": {"go": {"G": 1}}}})
    >>> go = frozenset({0})
    >>> sigma = Strategy(StrategyClass(), {(0, z): go for z in range(m.num_obs) if m.obs_enabled()[z]})
    >>> sorted(m.obs_names[z] for z in reachable_observations(m, sigma))
    ['zs']
    """
    absorbing = pomdp.targets | pomdp.avoid
    return {pomdp.obs[s] for s, _ in reachable_pairs(pomdp, strategy) if s not in absorbing}


def embed_memoryless(pomdp: Pomdp, strategy: Strategy, cls: StrategyClass) -> Strategy | None:
    """``strategy`` (memoryless) as a strategy of class ``cls``, or None when that class cannot express it.

    Winning is preserved both ways (see the module's text), but the caller verifies the result.

    >>> from pomsat.compiler.formats.native import from_dict
    >>> from pomsat.compiler.strategy.verify import verify
    >>> m = from_dict({"states": ["l", "r", "G", "X"], "actions": ["left", "right"], "initial": "l",
    ...                "targets": ["G"], "avoid": ["X"], "observations": {"l": "zl", "r": "zr", "G": "zg", "X": "zx"},
    ...                "transitions": {"l": {"left": {"r": 1}, "right": {"X": 1}},
    ...                                "r": {"left": {"X": 1}, "right": {"G": 1}}}})
    >>> left, right = m.action_names.index("left"), m.action_names.index("right")
    >>> zl, zr = m.obs_names.index("zl"), m.obs_names.index("zr")
    >>> sigma = Strategy(StrategyClass(), {(0, zl): frozenset({left}), (0, zr): frozenset({right})})
    >>> paper2 = embed_memoryless(m, sigma, StrategyClass("fsc", 2, "paper", deterministic=True))
    >>> paper2.to_named(m)["actions"], verify(m, paper2).ok
    ({'m0': ['left'], 'm1': ['right']}, True)
    >>> embed_memoryless(m, sigma, StrategyClass("fsc", 1, "paper")) is None   # two supports, one memory state
    True
    >>> verify(m, embed_memoryless(m, sigma, StrategyClass("fsc", 3, "obs"))).ok
    True
    """
    if strategy.cls.kind != "memoryless" and (strategy.memory != 1 or strategy.cls.paper_controller):
        raise ValueError(f"embed_memoryless takes a memoryless strategy, got class {strategy.cls.label()}")
    sigma = {z: acts for (m, z), acts in strategy.actions.items() if m == 0 and acts}
    reached = reachable_observations(pomdp, strategy)
    if cls.deterministic and any(len(sigma[z]) > 1 for z in reached if z in sigma):
        return None
    if cls.paper_controller:
        return _paper(pomdp, sigma, reached, cls)
    if cls.deterministic:  # an observation it cannot reach: any one of its actions will do
        sigma = {z: acts if z in reached else frozenset((min(acts),)) for z, acts in sigma.items()}
    mu = cls.memory
    actions = {(m, z): acts for m in range(mu) for z, acts in sigma.items()}
    played = sorted(frozenset().union(*sigma.values())) if sigma else []
    update = {(m, z2, a): frozenset((0,)) for m in range(mu) for z2 in range(pomdp.num_obs)
              for a in played} if mu > 1 else {}
    return Strategy(cls, actions, update, initial_memory=0)


def _paper(pomdp: Pomdp, sigma: dict[int, frozenset[int]], reached: set[int], cls: StrategyClass) -> Strategy | None:
    """The paper controller's embedding: one memory state per support (m0 the initial states')."""
    absorbing = pomdp.targets | pomdp.avoid
    starts = {sigma.get(pomdp.obs[s], frozenset()) for s in pomdp.initial_support() if s not in absorbing}
    if len(starts) > 1:
        return None  # the initial memory would have to depend on the initial observation
    supports = sorted({sigma[z] for z in reached if z in sigma}, key=sorted)
    first = next(iter(starts), frozenset())
    if first in supports:
        supports.remove(first)
        supports.insert(0, first)
    if not supports:  # nothing reachable needs an action: play anything the model has
        supports = [first or frozenset((0,))]
    if len(supports) > cls.memory:
        return None
    index = {acts: i for i, acts in enumerate(supports)}
    sets = supports + [supports[0]] * (cls.memory - len(supports))
    actions = {(m, z): sets[m] for m in range(cls.memory) for z in range(pomdp.num_obs)}
    goes = [frozenset((index.get(sigma.get(z2, frozenset()), 0),)) for z2 in range(pomdp.num_obs)]
    played = sorted(frozenset().union(*supports))
    update = {(m, z2, a): goes[z2] for m in range(cls.memory) for z2 in range(pomdp.num_obs)
              for a in played} if cls.memory > 1 else {}
    return Strategy(cls, actions, update, initial_memory=0)
