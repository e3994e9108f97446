"""The explicit belief-support algorithm: does *any* strategy win almost surely? (docs/semantics.md)

This is the ground truth the SAT encodings are checked against, so it is written for clarity and
correctness rather than speed, and shares no code with the encoders.

Construction. A *support* B is a nonempty set of states of one observation (the states the
controller cannot tell apart). From B, an action a enabled in B leads to the successor supports
post(B, a) ∩ O⁻¹(z), one per observation z that is seen with positive probability. Absorbing states
(targets, avoid states) of B contribute no successors: the play has ended there.

Fixpoint on (state, support) pairs. A plain MDP over supports alone is wrong (it calls the paper's
M2 winning when s0 and the losing sink share an observation): it forgets *which* state of a support
can still reach the target. So, with W = all reachable supports, repeat until stable:

* allowed(B) = the enabled actions a of B whose successor supports all lie in W;
* Y = the pairs (s, B), s ∈ B, that reach a pair (t, B') with t a target along edges
  (s, B) -a-> (s', post(B, a) ∩ O⁻¹(O(s'))), a ∈ allowed(B), s' ∈ succ(s, a);
* drop from W every B holding a non-target s with (s, B) ∉ Y (avoid states are never in Y).

The model wins iff every initial support (the initial support split by observation) is in W; the
witness strategy plays, in support B, all of allowed(B) uniformly.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy import Strategy, StrategyClass


@dataclass(frozen=True)
class ExplicitResult:
    winning: bool
    supports: int  # reachable belief supports explored
    pairs: int  # (state, support) pairs of the product
    iterations: int  # rounds of the outer fixpoint
    reason: str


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


def explicit(pomdp: Pomdp) -> ExplicitResult:
    """Decide whether a general (infinite-memory) strategy wins almost surely."""
    fp = _fixpoint(pomdp)
    losing = [bi for bi in fp.initial_ids if not fp.in_w[bi]]
    if losing:
        reason = f"initial support {_names(pomdp, fp.members[losing[0]])} is not almost-sure winning"
    else:
        reason = "every initial support is almost-sure winning"
    return ExplicitResult(
        winning=not losing,
        supports=len(fp.members),
        pairs=fp.pairs,
        iterations=fp.iterations,
        reason=reason,
    )


def explicit_witness(pomdp: Pomdp) -> Strategy | None:
    """The belief-support strategy behind a "winning" answer, as a finite-state controller.

    Memory state i stands for the i-th support of W (m0 for the initial support). In support B the
    controller plays all of allowed(B) and moves to the successor support it observes. None when
    the model is losing. Its memory is the number of winning supports, so it is for checking
    answers, not for users.

    The initial support must lie in one observation: with a fixed initial memory, an update that
    sees only the successor's observation cannot remember which initial observation was seen, so
    no such controller can follow the initial supports of several observations (check each one on
    its own, with the model's initial distribution restricted to it).
    """
    fp = _fixpoint(pomdp)
    if len(fp.initial_ids) != 1:
        raise ValueError("explicit_witness needs an initial support inside one observation")
    if not fp.in_w[fp.initial_ids[0]]:
        return None
    winning = fp.initial_ids + [bi for bi in range(len(fp.members)) if fp.in_w[bi] and bi != fp.initial_ids[0]]
    mem_of = {bi: i for i, bi in enumerate(winning)}
    actions: dict[tuple[int, int], frozenset[int]] = {}
    update: dict[tuple[int, int, int], frozenset[int]] = {}
    for bi in winning:
        if not fp.allowed[bi]:
            continue  # only absorbing states: nothing to play
        m = mem_of[bi]
        actions[(m, pomdp.obs[next(iter(fp.members[bi]))])] = fp.allowed[bi]
        for a in fp.allowed[bi]:
            for z2, ci in fp.succ_sup[bi][a].items():
                update[(m, z2, a)] = frozenset((mem_of[ci],))
    cls = StrategyClass("fsc", len(winning), "obs", False)
    return Strategy(cls=cls, actions=actions, update=update, initial_memory=0)
