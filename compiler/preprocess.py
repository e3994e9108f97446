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


def reachable_states(pomdp: Pomdp) -> list[bool]:
    seen = [False] * pomdp.num_states
    queue = deque(pomdp.initial_support())
    for s in queue:
        seen[s] = True
    while queue:
        s = queue.popleft()
        for row in pomdp.trans[s].values():
            for t, _ in row:
                if not seen[t]:
                    seen[t] = True
                    queue.append(t)
    return seen


def mdp_winning_region(pomdp: Pomdp, within: list[bool]) -> list[bool]:
    """Almost-sure winning states of the perfect-information MDP, restricted to ``within``.

    Classic fixpoint: repeatedly keep the states that can reach a target using only actions
    whose whole support stays inside the current set.
    """
    n = pomdp.num_states
    cur = [within[s] and s not in pomdp.avoid for s in range(n)]
    targets = pomdp.targets
    while True:
        preds: list[list[int]] = [[] for _ in range(n)]
        for s in range(n):
            if not cur[s] or s in targets:
                continue
            for row in pomdp.trans[s].values():
                if all(cur[t] for t, _ in row):
                    for t, _ in row:
                        preds[t].append(s)
        reach = [False] * n
        queue = deque(t for t in targets if cur[t])
        for t in queue:
            reach[t] = True
        while queue:
            t = queue.popleft()
            for s in preds[t]:
                if not reach[s]:
                    reach[s] = True
                    queue.append(s)
        if reach == cur:
            return cur
        cur = reach


def distances(pomdp: Pomdp, region: list[bool]) -> list[int]:
    """Backward BFS distance to a target over edges inside ``region``."""
    n = pomdp.num_states
    preds: list[list[int]] = [[] for _ in range(n)]
    for s in range(n):
        if region[s] and s not in pomdp.targets:
            for row in pomdp.trans[s].values():
                for t, _ in row:
                    if region[t]:
                        preds[t].append(s)
    dist = [UNREACHABLE] * n
    queue = deque(t for t in pomdp.targets)
    for t in queue:
        dist[t] = 0
    while queue:
        t = queue.popleft()
        for s in preds[t]:
            if dist[s] == UNREACHABLE:
                dist[s] = dist[t] + 1
                queue.append(s)
    return dist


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
