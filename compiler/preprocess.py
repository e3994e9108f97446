"""Sound preprocessing before encoding (docs/encodings.md).

* keep only states reachable from the initial support (over all actions; absorbing states stop);
* the perfect-information MDP almost-sure winning region W: a state outside W is never in a
  winning strategy's reachable set, whatever the strategy sees, so its C variables are false;
  an initial state outside W means "no strategy" of any class, with no solver call;
* graph distances to the targets inside W, so that P_{s,m,j} with j < dist(s) can be omitted.

With preprocessing off every state is kept and distances are taken as 1 (nothing is pruned).
The completeness bound k* (docs/encodings.md) is the number of non-target (state, memory) pairs kept:
a shortest compatible path to a target visits each non-target pair at most once.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from pomsat.compiler.model import Pomdp

UNREACHABLE = 1 << 30


@dataclass(frozen=True)
class Preprocessed:
    kept: tuple[bool, ...]  # state -> encoded as a (possibly reachable) non-target state
    dist: tuple[int, ...]  # state -> distance to targets within W (0 for targets)
    initial_losing: tuple[int, ...]  # initial states outside W (non-empty: no strategy at all)
    enabled: bool

    def kept_states(self) -> list[int]:
        return [s for s, k in enumerate(self.kept) if k]

    def complete_k(self, memory: int) -> int:
        """Smallest k for which UNSAT of the path-layer encodings is a proof (at least 1)."""
        return max(1, sum(self.kept) * memory)


def _edges(pomdp: Pomdp) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(state, choice, successor) of every transition, from the model's arrays."""
    t = pomdp.trans
    s_e, _, t_e = t.edges()
    per_choice = np.diff(np.frombuffer(t.choice_ptr, dtype=np.int64))
    return s_e, np.repeat(np.arange(t.num_choices, dtype=np.int64), per_choice), t_e


def _backward_bfs(n: int, starts: list[int], src: np.ndarray, dst: np.ndarray) -> list[int]:
    """BFS distance from every state to ``starts`` over the edges ``src[i] -> dst[i]``."""
    order = np.argsort(dst, kind="stable")
    ptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(dst, minlength=n), out=ptr[1:])
    preds, bounds = src[order].tolist(), ptr.tolist()
    dist = [UNREACHABLE] * n
    queue = deque(starts)
    for t in starts:
        dist[t] = 0
    while queue:
        t = queue.popleft()
        d = dist[t] + 1
        for i in range(bounds[t], bounds[t + 1]):
            s = preds[i]
            if dist[s] == UNREACHABLE:
                dist[s] = d
                queue.append(s)
    return dist


def reachable_states(pomdp: Pomdp) -> list[bool]:
    t = pomdp.trans
    sp, cp, succ = t.state_ptr.tolist(), t.choice_ptr.tolist(), t.succ.tolist()
    seen = [False] * pomdp.num_states
    queue = deque(pomdp.initial_support())
    for s in queue:
        seen[s] = True
    while queue:
        s = queue.popleft()
        for k in range(cp[sp[s]], cp[sp[s + 1]]):  # the choices of s are consecutive
            u = succ[k]
            if not seen[u]:
                seen[u] = True
                queue.append(u)
    return seen


def mdp_winning_region(pomdp: Pomdp, within: list[bool]) -> list[bool]:
    """Almost-sure winning states of the perfect-information MDP, restricted to ``within``.

    Classic fixpoint: repeatedly keep the states that can reach a target using only actions
    whose whole support stays inside the current set.
    """
    n = pomdp.num_states
    is_target = np.zeros(n, dtype=bool)
    is_target[list(pomdp.targets)] = True
    is_avoid = np.zeros(n, dtype=bool)
    is_avoid[list(pomdp.avoid)] = True
    cur = np.array(within, dtype=bool) & ~is_avoid
    s_e, c_e, t_e = _edges(pomdp)
    num_choices = pomdp.trans.num_choices
    while True:
        # a choice is safe when its whole support is in the current set
        leaves = np.bincount(c_e, weights=~cur[t_e], minlength=num_choices) > 0
        on = ~leaves[c_e] & cur[s_e] & ~is_target[s_e]
        starts = np.nonzero(cur & is_target)[0].tolist()
        reach = np.array(_backward_bfs(n, starts, s_e[on], t_e[on])) != UNREACHABLE
        if np.array_equal(reach, cur):
            return cur.tolist()
        cur = reach


def distances(pomdp: Pomdp, region: list[bool]) -> list[int]:
    """Backward BFS distance to a target over edges inside ``region``."""
    n = pomdp.num_states
    inside = np.array(region, dtype=bool)
    is_target = np.zeros(n, dtype=bool)
    is_target[list(pomdp.targets)] = True
    s_e, _, t_e = _edges(pomdp)
    on = inside[s_e] & ~is_target[s_e] & inside[t_e]
    return _backward_bfs(n, sorted(pomdp.targets), s_e[on], t_e[on])


def preprocess(pomdp: Pomdp, enabled: bool = True) -> Preprocessed:
    n = pomdp.num_states
    targets = pomdp.targets
    if not enabled:
        kept = tuple(s not in targets for s in range(n))
        dist = tuple(0 if s in targets else 1 for s in range(n))
        return Preprocessed(kept, dist, (), False)
    reach = reachable_states(pomdp)
    win = mdp_winning_region(pomdp, reach)
    dist = distances(pomdp, win)
    kept = tuple(win[s] and s not in targets for s in range(n))
    losing_init = tuple(s for s in pomdp.initial_support() if not win[s])
    return Preprocessed(kept, tuple(dist), losing_init, True)
