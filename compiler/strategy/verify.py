"""The independent verifier: does a given strategy win almost surely? (docs/semantics.md)

Every strategy a SAT model decodes to is checked here before it is reported, so this module is
written from docs/semantics.md alone and shares no code with the encoders or the preprocessing.

The strategy wins iff in the finite product chain over (state, memory) pairs, restricted to the
pairs reachable from (s, m0) for s in the initial support, every pair can reach a target pair
(paper Prop. 2/4). From a non-absorbing pair (s, m) the edges are (s, m) -> (t, m') for
a ∈ act(m, O(s)) ∩ enabled(s), t ∈ succ(s, a), m' ∈ next_memory(m, O(t), a). Targets are absorbing
and winning, avoid states absorbing and losing. A reachable non-absorbing pair that plays no action,
or that plays an action with a successor whose memory update is empty, is losing: the strategy is
not defined there, and dropping the branch would hide a losing successor.

Both searches are iterative and linear in the size of the reachable product.

Infinite-play objectives (``pomdp.acceptance``, docs/semantics.md "Objectives") are decided on the
same reachable product by the graph criteria of finite Markov chains: Büchi (each set visited
infinitely often) wins iff from every reachable pair a pair of each set is reachable — every
bottom SCC then meets each set; co-Büchi (eventually always in the set) wins iff every bottom SCC
of the reachable product lies inside the set, found by Tarjan's algorithm. A reachable avoid pair
or an undefined strategy loses, as for reachability.
"""

from __future__ import annotations

from dataclasses import dataclass

from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy.classes import Strategy


@dataclass(frozen=True)
class Verdict:
    """The verifier's judgement: ``ok``, why (``reason``), the product pairs it explored, a losing pair."""

    ok: bool
    reason: str
    reachable_pairs: int = 0
    losing_pair: tuple[str, str] | None = None  # (state name, memory name)


def _names(table: tuple[str, ...], ids: frozenset[int] | set[int]) -> str:
    return "{" + ", ".join(table[i] for i in sorted(ids)) + "}"


def malformed(pomdp: Pomdp, strategy: Strategy) -> str | None:
    """Why ``strategy`` is not a well-formed strategy of its class on ``pomdp`` (None if it is)."""
    cls, mu = strategy.cls, strategy.memory
    an, zn = pomdp.action_names, pomdp.obs_names
    mn = Strategy.memory_name
    if not 0 <= strategy.initial_memory < mu:
        return f"initial memory {strategy.initial_memory} is out of range (memory has {mu} states)"
    obs_enabled = [frozenset(acts) for acts in pomdp.obs_enabled()]
    paper_sets: dict[int, frozenset[int]] = {}
    for (m, z), acts in strategy.actions.items():
        if not 0 <= m < mu:
            return f"action key uses memory {m}, out of range (memory has {mu} states)"
        if not 0 <= z < pomdp.num_obs:
            return f"action key uses observation id {z}, out of range ({pomdp.num_obs} observations)"
        bad = [a for a in acts if not 0 <= a < pomdp.num_actions]
        if bad:
            return f"action id {bad[0]} at ({mn(m)}, {zn[z]!r}) is out of range ({pomdp.num_actions} actions)"
        if cls.deterministic and len(acts) > 1:
            return f"deterministic strategy plays {len(acts)} actions {_names(an, acts)} at ({mn(m)}, {zn[z]!r})"
        if cls.paper_controller:
            first = paper_sets.setdefault(m, acts)
            if first != acts:
                return (
                    f"paper controller plays different action sets in memory {mn(m)}: "
                    f"{_names(an, first)} and {_names(an, acts)} (at observation {zn[z]!r})"
                )
        else:
            for a in sorted(acts):
                if a not in obs_enabled[z]:
                    return f"action {an[a]!r} is not enabled at observation {zn[z]!r}"
    for (m, z, a), succ in strategy.update.items():
        if not 0 <= m < mu:
            return f"update key uses memory {m}, out of range (memory has {mu} states)"
        if not 0 <= z < pomdp.num_obs:
            return f"update key uses observation id {z}, out of range ({pomdp.num_obs} observations)"
        if not 0 <= a < pomdp.num_actions:
            return f"update key uses action id {a}, out of range ({pomdp.num_actions} actions)"
        bad = [x for x in succ if not 0 <= x < mu]
        if bad:
            return f"update ({mn(m)}, {zn[z]!r}, {an[a]!r}) goes to memory {bad[0]}, out of range (memory has {mu} states)"
        if cls.deterministic and len(succ) > 1:
            return (
                f"deterministic strategy has {len(succ)} memory successors "
                f"{_names(tuple(mn(i) for i in range(mu)), succ)} at ({mn(m)}, {zn[z]!r}, {an[a]!r})"
            )
    return None


def verify(pomdp: Pomdp, strategy: Strategy) -> Verdict:
    """Check that ``strategy`` is well formed and wins almost surely on ``pomdp``.

    Independent of the encodings: it builds the product of the model and the strategy and checks
    that every reachable (state, memory) pair can still reach a target.

    >>> from pomsat.compiler.formats.native import from_dict
    >>> from pomsat.compiler.strategy.classes import Strategy, StrategyClass
    >>> m = from_dict({"states": ["s", "G", "X"], "actions": ["go", "stop"], "initial": "s", "targets": ["G"],
    ...                "avoid": ["X"], "transitions": {"s": {"go": {"s": "1/2", "G": "1/2"}, "stop": {"X": 1}}}})
    >>> go, stop = m.action_names.index("go"), m.action_names.index("stop")
    >>> verify(m, Strategy(StrategyClass(), {(0, m.obs[0]): frozenset({go})})).ok
    True
    >>> verify(m, Strategy(StrategyClass(), {(0, m.obs[0]): frozenset({go, stop})})).ok   # may stop in X
    False
    """
    problem = malformed(pomdp, strategy)
    if problem is not None:
        return Verdict(False, problem)

    mu = strategy.memory
    n = pomdp.num_states
    obs, trans = pomdp.obs, pomdp.trans
    # the model's arrays as lists (fast to index): choices of s are sp[s]:sp[s+1], each with its
    # action (ca) and successors succ[cp[c]:cp[c+1]]
    sp, ca, cp, succ = trans.state_ptr.tolist(), trans.choice_action.tolist(), trans.choice_ptr.tolist(), \
        trans.succ.tolist()
    targets, avoid = pomdp.targets, pomdp.avoid
    sn, an, zn = pomdp.state_names, pomdp.action_names, pomdp.obs_names
    mn = Strategy.memory_name

    act_cache: dict[tuple[int, int], frozenset[int]] = {}
    upd_cache: dict[tuple[int, int, int], tuple[int, ...]] = {}

    seen = bytearray(n * mu)
    order: list[int] = []  # reachable pairs s * mu + m, in BFS order
    rev: dict[int, list[int]] = {}
    defect: dict[int, str] = {}  # pair -> why the strategy is undefined there
    target_pairs: list[int] = []

    m0 = strategy.initial_memory
    for s in pomdp.initial_support():
        p = s * mu + m0
        if not seen[p]:
            seen[p] = 1
            order.append(p)

    head = 0
    while head < len(order):
        p = order[head]
        head += 1
        s, m = divmod(p, mu)
        if s in targets:
            target_pairs.append(p)
            continue
        if s in avoid:
            continue
        z = obs[s]
        key = (m, z)
        acts = act_cache.get(key)
        if acts is None:
            acts = act_cache[key] = strategy.act(m, z)
        lo = sp[s]
        enabled = ca[lo:sp[s + 1]]
        played = [(a, lo + enabled.index(a)) for a in acts if a in enabled]
        if not played:
            defect[p] = f"plays no enabled action (act({mn(m)}, {zn[z]!r}) = {_names(an, acts)})"
            continue
        for a, c in played:
            for t in succ[cp[c]:cp[c + 1]]:
                ukey = (m, obs[t], a)
                nxt = upd_cache.get(ukey)
                if nxt is None:
                    nxt = upd_cache[ukey] = tuple(sorted(strategy.next_memory(*ukey)))
                if not nxt:
                    defect.setdefault(
                        p,
                        f"plays {an[a]!r}, which may lead to {sn[t]!r}, but the memory update "
                        f"({mn(m)}, {zn[obs[t]]!r}, {an[a]!r}) is empty",
                    )
                    continue
                base = t * mu
                for m2 in nxt:
                    q = base + m2
                    preds = rev.get(q)
                    if preds is None:
                        rev[q] = [p]
                    else:
                        preds.append(p)
                    if not seen[q]:
                        seen[q] = 1
                        order.append(q)

    if pomdp.acceptance is not None:
        return _infinite_verdict(pomdp, strategy, order, rev, defect)

    # backward search from the target pairs on the reachable subgraph
    good = bytearray(n * mu)
    stack = target_pairs[:]
    for p in stack:
        good[p] = 1
    while stack:
        q = stack.pop()
        for p in rev.get(q, ()):
            if not good[p]:
                good[p] = 1
                stack.append(p)

    losing = [p for p in order if not good[p] or p in defect]
    if not losing:
        return Verdict(True, f"all {len(order)} reachable (state, memory) pairs can reach a target", len(order))
    # report the root cause first: an undefined strategy, then an avoid state, then the first
    # pair (in BFS order) from which no target is reachable
    p = next((q for q in losing if q in defect), None)
    if p is None:
        p = next((q for q in losing if q // mu in avoid), losing[0])
    s, m = divmod(p, mu)
    where = f"pair ({sn[s]}, {mn(m)}) is reachable and"
    if p in defect:
        reason = f"{where} {defect[p]}"
    elif s in avoid:
        reason = f"{where} is an avoid state"
    else:
        reason = f"{where} cannot reach a target"
    return Verdict(False, reason, len(order), (sn[s], mn(m)))


def _infinite_verdict(pomdp: Pomdp, strategy: Strategy, order: list[int], rev: dict[int, list[int]],
                      defect: dict[int, str]) -> Verdict:
    """Büchi or co-Büchi on the reachable product (``order``: its pairs, ``rev``: its edges reversed)."""
    acc = pomdp.acceptance
    assert acc is not None
    mu = strategy.memory
    sn, mn = pomdp.state_names, Strategy.memory_name
    avoid = pomdp.avoid

    def lose(p: int, why: str) -> Verdict:
        s, m = divmod(p, mu)
        return Verdict(False, f"pair ({sn[s]}, {mn(m)}) is reachable and {why}", len(order), (sn[s], mn(m)))

    for p in order:
        if p in defect:
            return lose(p, defect[p])
    for p in order:
        if p // mu in avoid:
            return lose(p, "is an avoid state")
    if acc.kind == "buchi":
        for i, accepting in enumerate(acc.sets):
            good = set(p for p in order if p // mu in accepting)
            stack = list(good)
            while stack:
                q = stack.pop()
                for p in rev.get(q, ()):
                    if p not in good:
                        good.add(p)
                        stack.append(p)
            bad = next((p for p in order if p not in good), None)
            if bad is not None:
                which = "an accepting pair" if len(acc.sets) == 1 else f"a pair of Büchi set {i}"
                return lose(bad, f"cannot reach {which} (visited finitely often)")
        return Verdict(True, f"from all {len(order)} reachable (state, memory) pairs every Büchi set stays reachable",
                       len(order))
    inside = acc.sets[0]
    succ: dict[int, list[int]] = {}
    for q, preds in rev.items():
        for p in preds:
            succ.setdefault(p, []).append(q)
    for comp in _bottom_sccs(order, succ):
        out = next((p for p in comp if p // mu not in inside), None)
        if out is not None:
            return lose(out, "lies in a bottom SCC that leaves the co-Büchi set (visited infinitely often)")
    return Verdict(True, f"every bottom SCC of the {len(order)} reachable pairs lies inside the co-Büchi set",
                   len(order))


def _bottom_sccs(nodes: list[int], succ: dict[int, list[int]]) -> list[list[int]]:
    """The bottom strongly connected components of the graph (iterative Tarjan)."""
    index: dict[int, int] = {}
    low: dict[int, int] = {}
    comp_of: dict[int, int] = {}
    comps: list[list[int]] = []
    stack: list[int] = []
    on_stack: set[int] = set()
    counter = 0
    for root in nodes:
        if root in index:
            continue
        work = [(root, 0)]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, i = work[-1]
            out = succ.get(v, ())
            if i < len(out):
                work[-1] = (v, i + 1)
                w = out[i]
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, 0))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                u = work[-1][0]
                low[u] = min(low[u], low[v])
            if low[v] == index[v]:
                comp: list[int] = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp_of[w] = len(comps)
                    comp.append(w)
                    if w == v:
                        break
                comps.append(comp)
    bottom = []
    for c, comp in enumerate(comps):
        if all(comp_of[w] == c for v in comp for w in succ.get(v, ())):
            bottom.append(comp)
    return bottom
