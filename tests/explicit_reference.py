"""The belief-support algorithm as first written (plain sets, every reachable support, the whole
(state, support) pair graph): slow, but simple enough to read against docs/semantics.md, so the fast
``compiler.explicit`` is checked against it on random models.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from pomsat.compiler.model import Pomdp


def _split_by_obs(pomdp: Pomdp, states: set[int] | frozenset[int] | tuple[int, ...]) -> dict[int, frozenset[int]]:
    by_obs: dict[int, set[int]] = {}
    for s in states:
        by_obs.setdefault(pomdp.obs[s], set()).add(s)
    return {z: frozenset(b) for z, b in by_obs.items()}


def _names(pomdp: Pomdp, support: frozenset[int]) -> str:
    return "{" + ", ".join(pomdp.state_names[s] for s in sorted(support)) + "}"


@dataclass
class _Fixpoint:
    members: list[frozenset[int]]  # support id -> states
    succ_sup: list[dict[int, dict[int, int]]]  # support -> action -> observation -> support
    in_w: list[bool]  # the greatest fixpoint W
    allowed: list[frozenset[int]]  # actions of each support in W that keep every successor in W
    initial_ids: list[int]
    pairs: int
    iterations: int


def _fixpoint(pomdp: Pomdp) -> _Fixpoint:
    absorbing = pomdp.targets | pomdp.avoid

    # -- reachable supports and their successor supports ----------------------------------------
    ids: dict[frozenset[int], int] = {}
    members: list[frozenset[int]] = []
    #: succ_sup[B][a] = {observation z: support id of post(B, a) ∩ O⁻¹(z)}
    succ_sup: list[dict[int, dict[int, int]]] = []

    def intern(b: frozenset[int]) -> int:
        i = ids.get(b)
        if i is None:
            i = len(members)
            ids[b] = i
            members.append(b)
            succ_sup.append({})
            queue.append(i)
        return i

    queue: deque[int] = deque()
    initial_ids = [intern(b) for b in _split_by_obs(pomdp, pomdp.initial_support()).values()]
    while queue:
        bi = queue.popleft()
        live = [s for s in members[bi] if s not in absorbing]
        if not live:
            continue
        # all live states of one observation have the same enabled actions (validated model)
        for a in pomdp.enabled(live[0]):
            post: set[int] = set()
            for s in live:
                post.update(pomdp.succ(s, a))
            succ_sup[bi][a] = {z: intern(b) for z, b in _split_by_obs(pomdp, post).items()}

    n_sup = len(members)

    # -- the (state, support) pair graph, reversed, edges labelled by (support, action) ---------------
    pair_id: dict[tuple[int, int], int] = {}
    pair_state: list[int] = []
    pair_sup: list[int] = []
    for bi, b in enumerate(members):
        for s in sorted(b):
            pair_id[(s, bi)] = len(pair_state)
            pair_state.append(s)
            pair_sup.append(bi)
    n_pairs = len(pair_state)
    #: rev[p] = [(q, a)]: q -a-> p, where q's support is pair_sup[q]
    rev: list[list[tuple[int, int]]] = [[] for _ in range(n_pairs)]
    for q in range(n_pairs):
        s, bi = pair_state[q], pair_sup[q]
        if s in absorbing:
            continue
        for a, by_obs in succ_sup[bi].items():
            for t in pomdp.succ(s, a):
                rev[pair_id[(t, by_obs[pomdp.obs[t]])]].append((q, a))

    # -- the nested fixpoint --------------------------------------------------------------------
    in_w = [True] * n_sup
    iterations = 0
    while True:
        iterations += 1
        allowed: list[frozenset[int]] = [
            frozenset(a for a, by_obs in succ_sup[bi].items() if all(in_w[c] for c in by_obs.values()))
            if in_w[bi]
            else frozenset()
            for bi in range(n_sup)
        ]
        in_y = [False] * n_pairs
        work: list[int] = []
        for p in range(n_pairs):
            if in_w[pair_sup[p]] and pair_state[p] in pomdp.targets:
                in_y[p] = True
                work.append(p)
        while work:
            p = work.pop()
            for q, a in rev[p]:
                if not in_y[q] and a in allowed[pair_sup[q]]:
                    in_y[q] = True
                    work.append(q)
        removed = 0
        for p in range(n_pairs):
            bi = pair_sup[p]
            if in_w[bi] and not in_y[p] and pair_state[p] not in pomdp.targets:
                in_w[bi] = False
                removed += 1
        if not removed:
            break

    return _Fixpoint(members, succ_sup, in_w, allowed, initial_ids, n_pairs, iterations)




def reference_winning(pomdp: Pomdp) -> bool:
    """Does a general strategy win almost surely (every initial support in W)?"""
    fp = _fixpoint(pomdp)
    return all(fp.in_w[bi] for bi in fp.initial_ids)
