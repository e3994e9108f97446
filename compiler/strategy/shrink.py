"""Greedy shrinking of a verified strategy's supports, for strategies people can read.

A SAT model may play more actions (and allow more memory moves) than needed; dropping one is
kept only if the verifier still accepts the result, so shrinking never turns a winning strategy
into a losing one. The work is bounded (``max_trials`` verifier calls), so on large models only
the first keys are tried, and after a solver run the CPU time is bounded by a share of the solver's
(:func:`shrink_budget`); the answer is winning either way.
"""

from __future__ import annotations

import time

from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy.classes import Strategy, StrategyClass
from pomsat.compiler.strategy.verify import verify


#: shrinking may spend this share of the solver's CPU time (at least SHRINK_FLOOR_S): the
#: answer is the solver's, a smaller strategy is a nicety (RockSample spent 53 % of a task here,
#: and with 0.25 s at least still a tenth of a short one)
SHRINK_SHARE = 0.05
SHRINK_FLOOR_S = 0.05


def shrink_budget(solver_cpu_s: float | None) -> float:
    """CPU seconds shrinking may take after a solver run of ``solver_cpu_s`` CPU seconds.

    >>> shrink_budget(100.0), shrink_budget(0.5), shrink_budget(None)
    (5.0, 0.05, 0.05)
    """
    return max(SHRINK_FLOOR_S, SHRINK_SHARE * (solver_cpu_s or 0.0))


def shrink(pomdp: Pomdp, strategy: Strategy, max_trials: int = 200, budget_s: float | None = None) -> Strategy:
    """Drop actions and memory moves one at a time while the verifier accepts the result.

    At most ``max_trials`` verifier calls, and none started after ``budget_s`` CPU seconds of
    this process (None: no time bound), so the result may depend on the machine's speed; it is
    winning either way.
    """
    trials = 0
    cur = strategy
    stop = None if budget_s is None else time.process_time() + budget_s

    def spent() -> bool:
        return trials >= max_trials or (stop is not None and time.process_time() >= stop)
    paper = cur.cls.paper_controller
    # action keys first (paper controller: one set per memory state, shared by all observations)
    keys = sorted({(m, 0 if paper else z) for (m, z) in cur.actions})
    for m, z in keys:
        for a in sorted(cur.act(m, z)):
            if spent() or len(cur.act(m, z)) <= 1:
                break
            smaller = cur.act(m, z) - {a}
            acts = dict(cur.actions)
            for key in ([k for k in acts if k[0] == m] if paper else [(m, z)]):
                acts[key] = smaller
            cand = Strategy(cur.cls, acts, dict(cur.update), cur.initial_memory)
            trials += 1
            if verify(pomdp, cand).ok:
                cur = cand
    for key in sorted(cur.update):
        for m2 in sorted(cur.update[key]):
            if spent() or len(cur.update[key]) <= 1:
                break
            upd = dict(cur.update)
            upd[key] = upd[key] - {m2}
            cand = Strategy(cur.cls, dict(cur.actions), upd, cur.initial_memory)
            trials += 1
            if verify(pomdp, cand).ok:
                cur = cand
    return cur


def drop_unused_memory(pomdp: Pomdp, strategy: Strategy) -> Strategy:
    """The strategy on the memory states its play can reach, renumbered (the initial one first).

    A solver asked for μ memory states may use fewer; the rest are dead weight in the printed
    strategy and hide how much memory the model really needs. The play is the same, so a winning
    strategy stays winning (the caller verifies again all the same).

    >>> from pomsat.compiler.model import PomdpBuilder
    >>> from pomsat.compiler.strategy.classes import StrategyClass
    >>> b = PomdpBuilder(name="coin")
    >>> b.add_transition("s0", "flip", "s0", "1/2"); b.add_transition("s0", "flip", "G", "1/2")
    >>> b.set_initial({"s0": 1}); b.add_target("G")
    >>> p = b.build()
    >>> s = Strategy(StrategyClass("fsc", 3), {(0, 0): frozenset({0}), (2, 0): frozenset({0})},
    ...              {(0, 0, 0): frozenset({0}), (0, 1, 0): frozenset({0}), (2, 0, 0): frozenset({1})})
    >>> drop_unused_memory(p, s).memory
    1
    """
    obs, trans = pomdp.obs, pomdp.trans
    absorbing = pomdp.targets | pomdp.avoid
    m0 = strategy.initial_memory
    order = [m0]
    index = {m0: 0}
    seen = {(s, m0) for s in pomdp.initial_support()}
    stack = list(seen)
    while stack:
        s, m = stack.pop()
        if s in absorbing:
            continue
        for a in strategy.act(m, obs[s]):
            for t, _ in trans[s].get(a, ()):
                for m2 in strategy.next_memory(m, obs[t], a):
                    if m2 not in index:
                        index[m2] = len(order)
                        order.append(m2)
                    if (t, m2) not in seen:
                        seen.add((t, m2))
                        stack.append((t, m2))
    if len(order) == strategy.memory:
        return strategy
    cls = strategy.cls
    new_cls = type(cls)(cls.kind, len(order), cls.controller, cls.deterministic)
    actions = {(index[m], z): acts for (m, z), acts in strategy.actions.items() if m in index}
    update: dict[tuple[int, int, int], frozenset[int]] = {}
    if len(order) > 1:
        for (m, z2, a), nxt in strategy.update.items():
            kept = frozenset(index[x] for x in nxt if x in index)
            if m in index and kept:
                update[(index[m], z2, a)] = kept
    return Strategy(new_cls, actions, update, 0)


def merge_equivalent_memory(strategy: Strategy) -> Strategy:
    """The quotient of the controller by memory states that behave alike (partition refinement).

    Two memory states are merged when they play the same action set on every observation and
    their updates lead, key by key, to the same classes. The controller's graph is a bisimulation
    quotient of the original, so every product chain keeps its reachable graph up to that
    relation, and almost-sure reachability is unchanged (the caller verifies all the same).

    >>> from pomsat.compiler.strategy.classes import StrategyClass
    >>> a = frozenset({0})
    >>> s = Strategy(StrategyClass("fsc", 3), {(0, 0): a, (1, 0): a, (2, 0): a},
    ...              {(0, 0, 0): frozenset({1}), (1, 0, 0): frozenset({2}), (2, 0, 0): frozenset({0})})
    >>> merge_equivalent_memory(s).memory
    1
    """
    mu = strategy.memory
    if mu == 1:
        return strategy
    obs_keys = sorted({z for _, z in strategy.actions})
    upd_keys = sorted({(z2, a) for _, z2, a in strategy.update})

    def renumber(signatures: list[object]) -> list[int]:
        ids: dict[object, int] = {}
        return [ids.setdefault(sig, len(ids)) for sig in signatures]

    cls_of = renumber([tuple(tuple(sorted(strategy.act(m, z))) for z in obs_keys) for m in range(mu)])
    while True:
        sig = [(cls_of[m], tuple(tuple(sorted({cls_of[x] for x in strategy.update.get((m, z2, a), ())}))
                                 for z2, a in upd_keys)) for m in range(mu)]
        new = renumber(sig)
        if max(new) == max(cls_of):
            break
        cls_of = new
    if max(cls_of) + 1 == mu:
        return strategy
    # the initial memory's class becomes memory state 0
    order = sorted(set(cls_of), key=lambda c: (c != cls_of[strategy.initial_memory], c))
    index = {c: i for i, c in enumerate(order)}
    mem = [index[c] for c in cls_of]
    actions = {(mem[m], z): acts for (m, z), acts in strategy.actions.items()}
    update = {(mem[m], z2, a): frozenset(mem[x] for x in nxt) for (m, z2, a), nxt in strategy.update.items()}
    cls = strategy.cls
    n = len(order)
    if n == 1 and cls.controller == "obs":  # one memory state of the obs controller: memoryless
        return Strategy(type(cls)("memoryless", 1, "obs", cls.deterministic), actions)
    if n == 1:
        update = {}
    return Strategy(type(cls)(cls.kind, n, cls.controller, cls.deterministic), actions, update, 0)


def memoryless_projections(strategy: Strategy) -> list[Strategy]:
    """Memoryless strategies read off a finite-state controller, for the verifier to try.

    A belief-support witness often remembers more than the model needs: where a memoryless
    strategy wins, playing at each observation what every memory state agrees on (the
    intersection of their action sets), or else what the first memory state defining it plays,
    frequently is one. Candidates, cheapest to check first; none is known to win (the caller keeps
    one only if :func:`pomsat.compiler.strategy.verify.verify` accepts it). Empty for a memoryless
    strategy or a paper controller.

    >>> from pomsat.compiler.strategy.classes import StrategyClass
    >>> s = Strategy(StrategyClass("fsc", 2), {(0, 0): frozenset({0, 1}), (1, 0): frozenset({1}), (1, 1): frozenset({0})},
    ...              {(0, 0, 1): frozenset({1})})
    >>> [sorted((z, sorted(a)) for (_, z), a in c.actions.items()) for c in memoryless_projections(s)]
    [[(0, [1]), (1, [0])], [(0, [0, 1]), (1, [0])]]
    """
    if strategy.memory == 1 or strategy.cls.paper_controller:
        return []
    by_obs: dict[int, list[frozenset[int]]] = {}
    for (_m, z), acts in sorted(strategy.actions.items()):
        if acts:
            by_obs.setdefault(z, []).append(acts)
    meet: dict[tuple[int, int], frozenset[int]] = {}
    for z, sets in by_obs.items():
        common = frozenset.intersection(*sets)
        meet[(0, z)] = common or sets[0]
    first = {(0, z): sets[0] for z, sets in by_obs.items()}
    out = []
    for actions in (meet, first):
        cls = StrategyClass("memoryless", 1, "obs", all(len(a) == 1 for a in actions.values()))
        candidate = Strategy(cls, actions)
        if all(candidate.actions != c.actions for c in out):
            out.append(candidate)
    return out


def _merged(strategy: Strategy, i: int, j: int) -> Strategy:
    """Memory state ``j`` folded into ``i``: every update into j goes to i; where i has no action
    set (or update) of its own at a key, it takes j's."""
    def ren(m: int) -> int:
        return i if m == j else m
    actions = {key: acts for key, acts in strategy.actions.items() if key[0] != j}
    for (m, z), acts in strategy.actions.items():
        if m == j:
            actions.setdefault((i, z), acts)
    update = {key: frozenset(ren(x) for x in nxt) for key, nxt in strategy.update.items() if key[0] != j}
    for (m, z2, a), nxt in strategy.update.items():
        if m == j:
            update.setdefault((i, z2, a), frozenset(ren(x) for x in nxt))
    return Strategy(strategy.cls, actions, update, ren(strategy.initial_memory))


def merge_memory_greedy(pomdp: Pomdp, strategy: Strategy, budget_s: float) -> Strategy:
    """Fold memory states into earlier ones, one pair at a time, keeping a fold only when the
    verifier accepts the result (minimisation of the controller as an incompletely specified
    Mealy machine, greedily; where two states disagree at a key, the earlier one's choice stays).

    The belief-support witness keeps one memory state per support class; many of them can share
    one (Storm's obstacle:6: 10 -> 6, its proven minimum, in 21 verifier calls). At most
    ``budget_s`` CPU seconds of this process (no fold is started after that), so the result may
    depend on the machine's speed; it is winning either way (every kept step is verified).

    >>> from pomsat.compiler.model import PomdpBuilder
    >>> b = PomdpBuilder(name="coin")
    >>> b.add_transition("s0", "flip", "s0", "1/2"); b.add_transition("s0", "flip", "G", "1/2")
    >>> b.set_initial({"s0": 1}); b.add_target("G")
    >>> p = b.build()
    >>> s = Strategy(StrategyClass("fsc", 2), {(0, 0): frozenset({0}), (1, 0): frozenset({0})},
    ...              {(0, 0, 0): frozenset({1}), (1, 0, 0): frozenset({0}), (0, 1, 0): frozenset({1}), (1, 1, 0): frozenset({0})})
    >>> merge_memory_greedy(p, s, 1.0).memory
    1
    """
    stop = time.process_time() + budget_s
    cur = strategy
    changed = True
    while changed and cur.memory > 1 and not cur.cls.paper_controller:
        changed = False
        for j in range(cur.memory - 1, 0, -1):
            for i in range(j):
                if time.process_time() >= stop:
                    return cur
                cand = merge_equivalent_memory(drop_unused_memory(pomdp, _merged(cur, i, j)))
                if cand.memory < cur.memory and verify(pomdp, cand).ok:
                    cur, changed = cand, True
                    break
            if changed:
                break
    return cur
