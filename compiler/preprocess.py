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
    #: Büchi models (docs/encodings.md "Objectives"): state -> an accepting state of W, encoded
    #: with rank 0 and still propagating reachability (``kept`` holds the non-accepting ones);
    #: empty for reachability and co-Büchi
    accepting: tuple[bool, ...] = ()
    #: co-Büchi models: state -> in W and inside the co-Büchi set (may belong to the closed set)
    inside: tuple[bool, ...] = ()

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


def _safe_closure(pomdp: Pomdp, cur: np.ndarray) -> np.ndarray:
    """The largest subset of ``cur`` in which every state has an action whose support stays in it."""
    s_e, c_e, t_e = _edges(pomdp)
    n, num_choices = pomdp.num_states, pomdp.trans.num_choices
    choice_state = np.repeat(np.arange(n, dtype=np.int64), np.diff(np.frombuffer(pomdp.trans.state_ptr, dtype=np.int64)))
    cur = cur.copy()
    while True:
        leaves = np.bincount(c_e, weights=~cur[t_e], minlength=num_choices) > 0
        has_safe = np.zeros(n, dtype=bool)
        has_safe[choice_state[~leaves]] = True
        nxt = cur & has_safe
        if np.array_equal(nxt, cur):
            return cur
        cur = nxt


def _reach_within(pomdp: Pomdp, cur: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """States of ``cur`` that reach ``goal`` over actions whose support stays in ``cur``."""
    s_e, c_e, t_e = _edges(pomdp)
    leaves = np.bincount(c_e, weights=~cur[t_e], minlength=pomdp.trans.num_choices) > 0
    on = ~leaves[c_e] & cur[s_e]
    starts = np.nonzero(cur & goal)[0].tolist()
    return np.array(_backward_bfs(pomdp.num_states, starts, s_e[on], t_e[on])) != UNREACHABLE


def mdp_infinite_region(pomdp: Pomdp, within: list[bool]) -> list[bool]:
    """Almost-sure winning states of the perfect-information MDP for the model's Büchi or co-Büchi
    objective, restricted to ``within``.

    Büchi: the largest W (minus avoid states) in which every state has an action staying in W and
    reaches an accepting state of W over such actions (playing all of them uniformly then visits
    the accepting states infinitely often). Co-Büchi: the states that almost surely reach the
    largest closed subset of the co-Büchi set.
    """
    acc = pomdp.acceptance
    assert acc is not None
    n = pomdp.num_states
    is_avoid = np.zeros(n, dtype=bool)
    is_avoid[list(pomdp.avoid)] = True
    cur = np.array(within, dtype=bool) & ~is_avoid
    if acc.kind == "cobuchi":
        inside = np.zeros(n, dtype=bool)
        inside[list(acc.sets[0])] = True
        core = _safe_closure(pomdp, cur & inside)
        while True:  # almost-sure reachability of the closed core, as mdp_winning_region does
            cur = _safe_closure(pomdp, cur)
            reach = _reach_within(pomdp, cur, core) & cur
            if np.array_equal(reach, cur):
                return cur.tolist()
            cur = reach
    accepting = np.zeros(n, dtype=bool)
    for part in acc.sets:  # one set after degeneralize; a model read by hand may have several
        accepting[list(part)] = True
    while True:
        cur = _safe_closure(pomdp, cur)
        reach = _reach_within(pomdp, cur, accepting) & cur
        if len(acc.sets) > 1:
            for part in acc.sets:
                goal = np.zeros(n, dtype=bool)
                goal[list(part)] = True
                reach &= _reach_within(pomdp, cur, goal)
        if np.array_equal(reach, cur):
            return cur.tolist()
        cur = reach


def _preprocess_infinite(pomdp: Pomdp, enabled: bool) -> Preprocessed:
    n = pomdp.num_states
    acc = pomdp.acceptance
    assert acc is not None
    if enabled:
        win = mdp_infinite_region(pomdp, reachable_states(pomdp))
    else:
        win = [s not in pomdp.avoid for s in range(n)]
    member = np.zeros(n, dtype=bool)
    member[list(acc.sets[0])] = True
    region = np.array(win, dtype=bool)
    losing_init = tuple(s for s in pomdp.initial_support() if not win[s])
    if acc.kind == "cobuchi":
        kept = tuple(region.tolist())
        return Preprocessed(kept, tuple([0] * n), losing_init, enabled, inside=tuple((region & member).tolist()))
    accepting = region & member
    dist = _backward_bfs(n, np.nonzero(accepting)[0].tolist(), *_inner_edges(pomdp, region, accepting))
    if not enabled:
        dist = [0 if a else 1 for a in accepting.tolist()]
    kept = tuple((region & ~accepting).tolist())
    return Preprocessed(kept, tuple(dist), losing_init, enabled, accepting=tuple(accepting.tolist()))


def _inner_edges(pomdp: Pomdp, region: np.ndarray, stop: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s_e, _, t_e = _edges(pomdp)
    on = region[s_e] & ~stop[s_e] & region[t_e]
    return s_e[on], t_e[on]


def preprocess(pomdp: Pomdp, enabled: bool = True) -> Preprocessed:
    if pomdp.acceptance is not None:
        return _preprocess_infinite(pomdp, enabled)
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
