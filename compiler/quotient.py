"""Memoryless strategies by abstraction refinement: a sound, complete and often fast decision of
"does a memoryless (randomised, observation-based) strategy win almost surely?" without SAT.

Why: the complete SAT encodings can take minutes to refute memoryless on gridworlds whose answer
needs memory (Storm's refuel:6-8: layered UNSAT up to k = 112, rank timed out), while a quotient
argument in the style of PAYNT's abstraction refinement refutes it in a few hundred graph checks.

A *family* gives each observation z two action sets, ``must(z) ⊆ may(z)``, and stands for every
memoryless strategy σ with must(z) ⊆ σ(z) ⊆ may(z). Its *quotient MDP* lets each state choose its
own action set between the two, which forgets that the states of one observation must agree: a
state s of observation z plays must(z) and may add any action of may(z). For almost-sure
reachability only the graph matters (the play reaches a target with probability 1 iff every
reachable state can reach one and no avoid state is reachable), so the quotient's almost-sure
winning region is the greatest fixpoint X of

    s ∈ X  iff  every action of must(z) has all its successors in X, some action of may(z) does
              (the *safe* actions), and s reaches a target inside X by safe actions.

**Soundness.** If a strategy σ of the family wins, the states its play reaches form such a set
(each plays σ(z) ⊇ must(z), all safe, and reaches a target by one of them), so they lie in X: if an
initial state is outside X, *no* strategy of the family wins.

**Refinement.** Otherwise the fixpoint's attractor gives every state of X one progress action
b(s). The candidate σ(z) = must(z) ∪ {b(s) : s reached, O(s) = z} is checked on its own chain; if
it wins, that is the answer (the caller verifies it again with :func:`pomsat.compiler.strategy.verify.verify`).
If not, some reached state's b(s) is not in must(z) (when all are, the candidate is must, and the
fixpoint says it wins), and the family is split into "b(s) ∈ σ(z)" (must grows; tried first) and
"b(s) ∉ σ(z)" (may shrinks). Each split strictly shrinks may(z) \\ must(z), so the search ends; a
child's region lies inside its parent's, so its fixpoint starts from there. The answer "no
memoryless strategy" is given only when every leaf is refuted, which by soundness is a proof.

Pure: no process, no clock; ``stop`` is asked between families.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Callable

from pomsat.compiler.errors import Stopped
from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy.classes import Strategy, StrategyClass


class QuotientStopped(Stopped):
    """The caller's ``stop`` callback (or the family limit) ended the search before an answer."""


@dataclass(frozen=True)
class QuotientResult:
    """``winning``: a memoryless strategy wins (``strategy``, not yet verified by the caller) or
    none does (a proof); ``families``: quotient MDPs checked; ``refuted``: of them, refuted."""

    winning: bool
    strategy: Strategy | None
    families: int
    refuted: int


class _Quotient:
    def __init__(self, pomdp: Pomdp) -> None:
        self.pomdp = pomdp
        n = pomdp.num_states
        self.n = n
        self.obs = list(pomdp.obs)
        self.targets = pomdp.targets
        self.avoid = pomdp.avoid
        self.obs_enabled = pomdp.obs_enabled()
        trans = pomdp.trans
        sp, ca, cp, succ = (trans.state_ptr.tolist(), trans.choice_action.tolist(), trans.choice_ptr.tolist(),
                            trans.succ.tolist())
        #: live[s]: s is neither a target nor an avoid state
        self.live = [s not in self.targets and s not in self.avoid for s in range(n)]
        #: out[s][a] = distinct successors of (s, a)
        self.out: list[dict[int, tuple[int, ...]]] = [{} for _ in range(n)]
        #: pred[t] = [(s, a)]: t is a successor of (s, a), s live
        self.pred: list[list[tuple[int, int]]] = [[] for _ in range(n)]
        for s in range(n):
            if not self.live[s]:
                continue
            for c in range(sp[s], sp[s + 1]):
                a = ca[c]
                ts = tuple(sorted(set(succ[cp[c]:cp[c + 1]])))
                self.out[s][a] = ts
                for t in ts:
                    self.pred[t].append((s, a))
        self.initial = pomdp.initial_support()

    # -- the quotient MDP of one family --------------------------------------------------------
    def region(self, must: list[frozenset[int]], may: list[frozenset[int]], start: list[bool]
               ) -> tuple[list[bool], list[int]]:
        """The quotient's almost-sure region inside ``start`` and each of its live states' progress
        action (-1 elsewhere)."""
        obs, out, live, pred = self.obs, self.out, self.live, self.pred
        x = [start[s] and s not in self.avoid for s in range(self.n)]
        while True:
            safe: list[tuple[int, ...]] = [()] * self.n
            for s in range(self.n):
                if not (x[s] and live[s]):
                    continue
                z = obs[s]
                if any(not all(x[t] for t in out[s][a]) for a in must[z] if a in out[s]):
                    x[s] = False
                    continue
                ok = tuple(a for a in may[z] if a in out[s] and all(x[t] for t in out[s][a]))
                if not ok:
                    x[s] = False
                    continue
                safe[s] = ok
            # attractor of the targets inside x by safe actions, in layers
            dist = [-1] * self.n
            queue = deque(t for t in range(self.n) if x[t] and not live[t])
            for t in queue:
                dist[t] = 0
            while queue:
                t = queue.popleft()
                for s, a in pred[t]:
                    if dist[s] < 0 and x[s] and a in safe[s]:
                        dist[s] = dist[t] + 1
                        queue.append(s)
            shrunk = False
            for s in range(self.n):
                if x[s] and dist[s] < 0:
                    x[s] = False
                    shrunk = True
            if not shrunk:
                break
        # progress actions: one that gets closer, preferring must(z), then the observation's
        # most used choice so far (fewer inconsistencies to split on), then the smallest id
        choice = [-1] * self.n
        used: dict[int, dict[int, int]] = {}
        for s in sorted((s for s in range(self.n) if x[s] and live[s]), key=lambda s: dist[s]):
            z = obs[s]
            closer = [a for a in safe[s] if any(dist[t] >= 0 and dist[t] < dist[s] for t in out[s][a])]
            counts = used.setdefault(z, {})
            b = min(closer, key=lambda a: (a not in must[z], -counts.get(a, 0), a))
            choice[s] = b
            counts[b] = counts.get(b, 0) + 1
        return x, choice

    def reached(self, must: list[frozenset[int]], choice: list[int]) -> list[int]:
        """Live states reachable from the initial ones when each plays must(z) ∪ {its choice}."""
        seen = set(self.initial)
        order = list(self.initial)
        head = 0
        out_live = []
        while head < len(order):
            s = order[head]
            head += 1
            if not self.live[s]:
                continue
            out_live.append(s)
            acts = set(must[self.obs[s]]) | ({choice[s]} if choice[s] >= 0 else set())
            for a in acts:
                for t in self.out[s].get(a, ()):
                    if t not in seen:
                        seen.add(t)
                        order.append(t)
        return out_live

    def wins(self, sigma: dict[int, frozenset[int]]) -> bool:
        """Does the memoryless strategy ``sigma`` (observation -> actions) win almost surely?"""
        seen = set(self.initial)
        order = list(self.initial)
        rev: dict[int, list[int]] = {}
        head = 0
        while head < len(order):
            s = order[head]
            head += 1
            if s in self.avoid:
                return False
            if not self.live[s]:
                continue
            acts = [a for a in sigma.get(self.obs[s], ()) if a in self.out[s]]
            if not acts:
                return False
            for a in acts:
                for t in self.out[s][a]:
                    rev.setdefault(t, []).append(s)
                    if t not in seen:
                        seen.add(t)
                        order.append(t)
        good = {s for s in order if s in self.targets}
        stack = list(good)
        while stack:
            t = stack.pop()
            for s in rev.get(t, ()):
                if s not in good:
                    good.add(s)
                    stack.append(s)
        return len(good) == len(order)


def memoryless_quotient(pomdp: Pomdp, *, stop: Callable[[], bool] | None = None,
                        max_families: int | None = None) -> QuotientResult:
    """Decide whether a memoryless strategy wins almost surely, by abstraction refinement.

    Raises :class:`QuotientStopped` when ``stop()`` says True (asked before each family) or after
    ``max_families`` quotients. A winning answer's strategy is still to be verified by the caller.

    >>> from pomsat.compiler.formats.native import from_dict
    >>> m = from_dict({"states": ["l", "r", "G", "X"], "actions": ["left", "right"], "initial": "l",
    ...                "targets": ["G"], "avoid": ["X"], "observations": {"l": "z", "r": "z", "G": "g", "X": "x"},
    ...                "transitions": {"l": {"left": {"r": 1}, "right": {"X": 1}},
    ...                                "r": {"left": {"X": 1}, "right": {"G": 1}}}})
    >>> memoryless_quotient(m).winning   # l and r look alike but need different actions
    False
    """
    q = _Quotient(pomdp)
    num_obs = pomdp.num_obs
    full = [frozenset(q.obs_enabled[z]) for z in range(num_obs)]
    empty = [frozenset()] * num_obs
    stack: list[tuple[list[frozenset[int]], list[frozenset[int]], list[bool]]] = [(empty, full, [True] * q.n)]
    families = refuted = 0
    while stack:
        if stop is not None and stop():
            raise QuotientStopped("stopped by the caller")
        if max_families is not None and families >= max_families:
            raise QuotientStopped(f"no answer after {families} quotient MDPs")
        must, may, start = stack.pop()
        families += 1
        x, choice = q.region(must, may, start)
        if not all(x[s] for s in q.initial):
            refuted += 1
            continue
        reached = q.reached(must, choice)
        sigma: dict[int, set[int]] = {}
        for s in reached:
            z = q.obs[s]
            sigma.setdefault(z, set(must[z])).add(choice[s])
        frozen = {z: frozenset(acts) for z, acts in sigma.items()}
        if q.wins(frozen):
            deterministic = all(len(a) == 1 for a in frozen.values())
            strategy = Strategy(StrategyClass("memoryless", 1, "obs", deterministic),
                                {(0, z): acts for z, acts in frozen.items()})
            return QuotientResult(True, strategy, families, refuted)
        # split on the first reached state whose progress action its observation does not force;
        # prefer an observation whose reached states disagree
        free = [s for s in reached if choice[s] not in must[q.obs[s]]]
        if not free:  # cannot happen (the candidate is must, which the fixpoint says wins)
            refuted += 1
            continue
        picks: dict[int, set[int]] = {}
        for s in free:
            picks.setdefault(q.obs[s], set()).add(choice[s])
        split = next((s for s in free if len(picks[q.obs[s]]) > 1), free[0])
        z, b = q.obs[split], choice[split]
        without = list(may)
        without[z] = may[z] - {b}
        with_b = list(must)
        with_b[z] = must[z] | {b}
        stack.append((must, without, x))  # b not played at z (tried second)
        stack.append((with_b, may, x))  # b played at z (tried first)
    return QuotientResult(False, None, families, refuted)
