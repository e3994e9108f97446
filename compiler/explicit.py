"""The explicit belief-support algorithm: does *any* strategy win almost surely? (docs/semantics.md)

This is the ground truth the SAT encodings are checked against, so it shares no code with the
encoders or their preprocessing; a winning answer comes with a witness controller that the
independent verifier (:mod:`pomsat.compiler.strategy.verify`) checks like every other strategy.

Construction. A *support* B is a nonempty set of states of one observation (the states the
controller cannot tell apart). From B, an action a enabled in B leads to the successor supports
post(B, a) ∩ O⁻¹(z), one per observation z that is seen with positive probability. Absorbing states
(targets, avoid states) of B contribute no successors: the play has ended there.

Fixpoint on (state, support) pairs. A plain MDP over supports alone is wrong (it calls the paper's
M2 winning when s0 and the losing sink share an observation): it forgets *which* state of a support
can still reach the target. So, with W = the supports, repeat until stable:

* allowed(B) = the enabled actions a of B whose successor supports all lie in W;
* Y = the pairs (s, B), s ∈ B, that reach a pair (t, B') with t a target along edges
  (s, B) -a-> (s', post(B, a) ∩ O⁻¹(O(s'))), a ∈ allowed(B), s' ∈ succ(s, a);
* drop from W every B holding a non-target s with (s, B) ∉ Y (avoid states are never in Y).

The model wins iff every initial support (the initial support split by observation) is in W; the
witness strategy plays, in support B, all of allowed(B) and remembers B.

How it is made fast, without changing any answer:

* supports are Python ints, one bit per state *of their observation* (local indices), and the
  successors of each (state, action) are kept split by observation in the same form;
* states outside the perfect-information MDP's almost-sure winning region can never be in a
  winning support (a strategy that wins from a support wins from each of its states, seeing less
  than the MDP does), so actions that may lead there are never explored;
* only supports reachable from the initial ones are built, and *lazily*: a support first explores
  one action (the one whose successors are closest to a target), and only supports that the
  fixpoint then calls losing explore more (twice as many each round). Fewer actions can only make
  fewer supports win, so a winning answer of a round is final; and when every support that lost is
  fully explored, the losing answer is exact too (the winning ones could not help them: any play of
  a losing support that would win leaves it only through supports already winning);
* the fixpoint is computed per round with worklists (support-level safety, pair-level
  reachability as per-support bitmasks), and a round stops as soon as an initial support is lost.

Büchi objectives (``pomdp.acceptance``, one set; safety is Büchi with every state accepting) use
the same fixpoint with the accepting states *not* absorbing: they seed Y like targets, but they
stay live (their support needs an allowed action, and their successors count). The final W is
closed under allowed actions and every pair of it reaches an accepting pair, so the witness (all
allowed actions, remembering the support) visits accepting pairs infinitely often almost surely;
conversely a strategy winning from a support never plays an action that may reach a lost
support, and from each of its pairs it reaches an accepting pair, so no winning support is
dropped: belief-support strategies suffice for almost-sure Büchi, and the answer is exact.
Co-Büchi (FG) is refused: almost-sure co-Büchi is undecidable for general strategies.

The witness's memory is a quotient of the supports: supports of different observations share a
memory state unless they would need different updates on the same (successor observation,
action) key, so its size is at most the largest number of supports of one observation; then
memory states that behave alike are merged (:func:`pomsat.compiler.strategy.shrink.merge_equivalent_memory`).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Callable

from pomsat.compiler.errors import Stopped, UsageError
from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy.shrink import merge_equivalent_memory
from pomsat.compiler.strategy.classes import Strategy, StrategyClass

#: rounds of widening before every support explores all its actions at once
_WIDEN_ROUNDS = 6
#: how often (in supports or worklist steps) the ``stop`` callback is asked
_POLL = 512


class ExplicitStopped(Stopped):
    """The caller's ``stop`` callback asked the algorithm to give up (e.g. a time budget ran out)."""


@dataclass(frozen=True)
class ExplicitResult:
    winning: bool
    supports: int  # belief supports built (reachable from the initial ones)
    pairs: int  # (state, support) pairs of the supports built
    iterations: int  # rounds of the outer fixpoint, summed over the exploration rounds
    reason: str
    #: the witness controller of a winning answer (None when losing, or when the initial support
    #: spans several observations whose first moves a fixed initial memory cannot keep apart)
    strategy: Strategy | None = None
    witness_note: str = ""
    rounds: int = 0  # exploration rounds (widenings)
    witness_supports: int = 0  # supports the witness passes through (before the quotient)


def _bits(x: int) -> list[int]:
    """Indices of the set bits of ``x``, ascending.

    >>> _bits(0b10110)
    [1, 2, 4]
    """
    out = []
    while x:
        low = x & -x
        out.append(low.bit_length() - 1)
        x ^= low
    return out


@dataclass
class _Model:
    """The model's supports of the transition relation in local-bitmask form."""

    pomdp: Pomdp
    cls_states: list[list[int]]  # observation -> its states (local index -> state)
    loc: list[int]  # state -> local index within its observation
    winnable: list[bool]  # state -> in the perfect-information almost-sure winning region
    #: split[s][a] = ((z', local mask of succ(s, a) ∩ O⁻¹(z')), ...), for non-absorbing s
    split: list[dict[int, tuple[tuple[int, int], ...]]]
    safe: list[list[int]]  # state -> its actions whose successors are all winnable
    closeness: list[dict[int, int]]  # state -> action -> min distance of a successor to a target


def _accepting(pomdp: Pomdp) -> frozenset[int]:
    """The Büchi states (visited infinitely often: not absorbing, but winning like targets)."""
    acc = pomdp.acceptance
    if acc is None:
        return frozenset()
    if acc.kind != "buchi":
        raise UsageError("the belief-support algorithm decides reachability and Büchi objectives (GF, G); "
                         "FG (co-Büchi) is undecidable for general strategies: use --strategy memoryless or "
                         "fsc --memory N (SAT, complete for each class)")
    if len(acc.sets) != 1:
        raise ValueError("a generalized Büchi model must be degeneralized first (pomsat.compiler.objective.degeneralize)")
    return acc.sets[0]


def _prepare(pomdp: Pomdp, prune: bool = True) -> _Model:
    n = pomdp.num_states
    obs, trans = pomdp.obs, pomdp.trans
    targets, avoid = pomdp.targets, pomdp.avoid
    cls_states: list[list[int]] = [[] for _ in range(pomdp.num_obs)]
    loc = [0] * n
    for s in range(n):
        loc[s] = len(cls_states[obs[s]])
        cls_states[obs[s]].append(s)
    absorbing = [s in targets or s in avoid for s in range(n)]
    accepting = _accepting(pomdp)

    # perfect-information almost-sure winning region: keep the states that reach a target using
    # only actions whose whole support stays in the current set, until stable (without ``prune``:
    # every non-avoid state, so that only the belief-support fixpoint decides)
    win = [s not in avoid for s in range(n)]
    while True:
        preds: list[list[int]] = [[] for _ in range(n)]
        for s in range(n):
            if win[s] and not absorbing[s]:
                for row in trans[s].values():
                    if all(win[t] for t, _ in row):
                        for t, _ in row:
                            preds[t].append(s)
        reach = [False] * n
        dist = [n + 1] * n
        # Büchi: an accepting state counts only with an action that stays in the region
        queue = deque([t for t in targets if win[t]]
                      + [t for t in sorted(accepting) if win[t] and any(all(win[u] for u, _ in row)
                                                                         for row in trans[t].values())])
        for t in queue:
            reach[t] = True
            dist[t] = 0
        while queue:
            t = queue.popleft()
            for s in preds[t]:
                if not reach[s]:
                    reach[s] = True
                    dist[s] = dist[t] + 1
                    queue.append(s)
        if reach == win or not prune:
            break
        win = reach

    split: list[dict[int, tuple[tuple[int, int], ...]]] = [{} for _ in range(n)]
    safe: list[list[int]] = [[] for _ in range(n)]
    closeness: list[dict[int, int]] = [{} for _ in range(n)]
    for s in range(n):
        if absorbing[s] or not win[s]:
            continue
        for a, row in trans[s].items():
            if not all(win[t] for t, _ in row):
                continue
            by_obs: dict[int, int] = {}
            for t, _ in row:
                z = obs[t]
                by_obs[z] = by_obs.get(z, 0) | (1 << loc[t])
            split[s][a] = tuple(by_obs.items())
            safe[s].append(a)
            closeness[s][a] = min(dist[t] for t, _ in row)
    return _Model(pomdp, cls_states, loc, win, split, safe, closeness)


@dataclass
class _Support:
    obs: int
    mask: int  # local bits of all its states
    live: list[tuple[int, int]]  # (state, local bit) of its non-absorbing states
    target_mask: int
    dead: bool  # holds a state outside the MDP winning region, or live states and no safe action
    candidates: list[int]  # safe actions, most promising first
    width: int = 1  # how many candidates are explored
    #: explored action -> {successor observation: successor support id}
    succ: dict[int, dict[int, int]] = field(default_factory=dict)


class _Search:
    def __init__(self, pomdp: Pomdp, prune: bool = True, stop: Callable[[], bool] | None = None) -> None:
        self.pomdp = pomdp
        self.stop = stop
        self.polls = 0
        self.accepting = _accepting(pomdp)
        self.m = _prepare(pomdp, prune)
        self.ids: dict[tuple[int, int], int] = {}
        self.sups: list[_Support] = []
        self.iterations = 0
        self.full_width = False
        by_obs: dict[int, int] = {}
        for s in pomdp.initial_support():
            z = pomdp.obs[s]
            by_obs[z] = by_obs.get(z, 0) | (1 << self.m.loc[s])
        self.initial = [self.intern(z, mask) for z, mask in sorted(by_obs.items())]

    def poll(self) -> None:
        self.polls += 1
        if self.stop is not None and self.polls % _POLL == 0 and self.stop():
            raise ExplicitStopped("stopped by the caller")

    # -- building supports ---------------------------------------------------------------------
    def intern(self, z: int, mask: int) -> int:
        key = (z, mask)
        bi = self.ids.get(key)
        if bi is not None:
            return bi
        m = self.m
        targets, avoid = self.pomdp.targets, self.pomdp.avoid
        accepting = self.accepting
        states = m.cls_states[z]
        live: list[tuple[int, int]] = []
        tmask = 0
        dead = False
        for i in _bits(mask):
            s = states[i]
            if s in targets:
                tmask |= 1 << i
            elif s in avoid or not m.winnable[s]:
                dead = True
            else:
                live.append((s, 1 << i))
                if s in accepting:  # Büchi: in Y from the start, yet it plays on
                    tmask |= 1 << i
        candidates: list[int] = []
        if live and not dead:
            common = set(m.safe[live[0][0]])
            for s, _ in live[1:]:
                common.intersection_update(m.safe[s])
            # most promising first: the worst state's closest successor, then the sum, then id
            candidates = sorted(common, key=lambda a: (max(m.closeness[s][a] for s, _ in live),
                                                       sum(m.closeness[s][a] for s, _ in live), a))
            dead = not candidates
        bi = len(self.sups)
        self.ids[key] = bi
        sup = _Support(z, mask, live, tmask, dead, candidates)
        if self.full_width:
            sup.width = len(candidates)
        self.sups.append(sup)
        return bi

    def explore(self, bi: int) -> None:
        """Build the successors of the first ``width`` candidate actions of support ``bi``."""
        sup = self.sups[bi]
        split = self.m.split
        for a in sup.candidates[: sup.width]:
            if a in sup.succ:
                continue
            acc: dict[int, int] = {}
            for s, _ in sup.live:
                for z, mask in split[s][a]:
                    acc[z] = acc.get(z, 0) | mask
            sup.succ[a] = {z: self.intern(z, mask) for z, mask in acc.items()}

    def reachable(self) -> list[int]:
        """Supports reachable from the initial ones by explored actions, exploring as it goes."""
        seen = set(self.initial)
        order = list(self.initial)
        head = 0
        while head < len(order):
            bi = order[head]
            head += 1
            sup = self.sups[bi]
            if sup.dead:
                continue
            self.poll()
            self.explore(bi)
            for succ in sup.succ.values():
                for ci in succ.values():
                    if ci not in seen:
                        seen.add(ci)
                        order.append(ci)
        return order

    # -- one round of the nested fixpoint on the explored game ------------------------------------
    def fixpoint(self, order: list[int]) -> tuple[dict[int, set[int]], list[int]]:
        """The winning supports of the explored game (with their allowed actions) and the lost ones.

        Stops early, returning only part of the lost supports, once an initial support is lost
        (see :meth:`_stop_early`)."""
        sups = self.sups
        alive = {bi: not sups[bi].dead for bi in order}
        allowed: dict[int, set[int]] = {bi: set(sups[bi].succ) for bi in order}
        rev: dict[int, list[tuple[int, int]]] = {bi: [] for bi in order}
        for bi in order:
            for a, succ in sups[bi].succ.items():
                for ci in set(succ.values()):
                    rev[ci].append((bi, a))
        lost: list[int] = []
        initial = set(self.initial)

        def remove(start: list[int]) -> None:
            # a dead support starts out not alive, yet its predecessors must lose the actions into it
            stack = list(dict.fromkeys(start))
            for b in stack:
                alive[b] = False
            while stack:
                b = stack.pop()
                lost.append(b)
                for p, a in rev[b]:
                    if alive[p] and a in allowed[p]:
                        allowed[p].discard(a)
                        if not allowed[p] and sups[p].live:
                            alive[p] = False
                            stack.append(p)
            for b in start:
                allowed[b] = set()

        remove([bi for bi in order if sups[bi].dead or (sups[bi].live and not allowed[bi])])
        while True:
            self.iterations += 1
            if self._stop_early(order, lost, initial, alive):
                break
            y = self._reach(order, alive, allowed, rev)
            failing = [bi for bi in order if alive[bi] and y[bi] | sups[bi].target_mask != sups[bi].mask]
            if not failing:
                break
            remove(failing)
        return {bi: allowed[bi] for bi in order if alive[bi]}, lost

    def _stop_early(self, order: list[int], lost: list[int], initial: set[int], alive: dict[int, bool]) -> bool:
        """An initial support is lost, and either a lost support can widen (the next round will)
        or nothing can (the answer is exact: losing)."""
        if all(alive[bi] for bi in initial):
            return False
        return any(self._widenable(bi) for bi in lost) or not any(self._widenable(bi) for bi in order)

    def _widenable(self, bi: int) -> bool:
        sup = self.sups[bi]
        return not sup.dead and sup.width < len(sup.candidates)

    def _reach(self, order: list[int], alive: dict[int, bool], allowed: dict[int, set[int]],
               rev: dict[int, list[tuple[int, int]]]) -> dict[int, int]:
        """Y as local bitmasks: the states of each alive support that reach a target pair."""
        sups, split = self.sups, self.m.split
        y = {bi: sups[bi].target_mask if alive[bi] else 0 for bi in order}
        work = deque(bi for bi in reversed(order) if alive[bi] and sups[bi].live)
        queued = set(work)
        while work:
            self.poll()
            bi = work.popleft()
            queued.discard(bi)
            sup = sups[bi]
            cur = y[bi]
            grew = True
            while grew:  # successors inside the same support: repeat until stable
                grew = False
                for s, bit in sup.live:
                    if cur & bit:
                        continue
                    for a in allowed[bi]:
                        succ = sup.succ[a]
                        if any(mask & (cur if succ[z] == bi else y[succ[z]]) for z, mask in split[s][a]):
                            cur |= bit
                            grew = True
                            break
            if cur != y[bi]:
                y[bi] = cur
                for p, a in rev[bi]:
                    if p != bi and alive[p] and a in allowed[p] and p not in queued:
                        queued.add(p)
                        work.append(p)
        return y

    # -- the rounds ----------------------------------------------------------------------------
    def run(self) -> tuple[bool, dict[int, set[int]], int, int]:
        rounds = 0
        while True:
            rounds += 1
            if rounds > _WIDEN_ROUNDS and not self.full_width:
                self.full_width = True
                for sup in self.sups:
                    sup.width = len(sup.candidates)
            order = self.reachable()
            winning, lost = self.fixpoint(order)
            if all(bi in winning for bi in self.initial):
                return True, winning, rounds, len(order)
            wider = [bi for bi in lost if self._widenable(bi)]
            if not wider:
                return False, winning, rounds, len(order)
            for bi in wider:
                sup = self.sups[bi]
                sup.width = min(len(sup.candidates), 2 * sup.width)


def _names(pomdp: Pomdp, states: list[int]) -> str:
    return "{" + ", ".join(pomdp.state_names[s] for s in sorted(states)) + "}"


def _witness(search: _Search, winning: dict[int, set[int]]) -> tuple[Strategy | None, str, int]:
    """The controller that remembers the support, on a quotient of the supports it passes."""
    sups = search.sups
    order = list(search.initial)
    seen = set(order)
    head = 0
    while head < len(order):
        bi = order[head]
        head += 1
        for a in sorted(winning[bi]):
            for ci in sups[bi].succ[a].values():
                if ci not in seen:
                    seen.add(ci)
                    order.append(ci)
    mem: dict[int, int] = {}
    used: dict[int, set[int]] = {}  # observation -> memory states taken by its supports
    owner: dict[tuple[int, int, int], int] = {}  # (memory, successor observation, action) -> support
    for bi in order:
        sup = sups[bi]
        keys = [(z2, a, ci) for a in sorted(winning[bi]) for z2, ci in sorted(sup.succ[a].items())]
        taken = used.setdefault(sup.obs, set())
        candidates = [0] if bi in search.initial else range(len(order))
        for m in candidates:
            if m in taken:
                continue
            if all(owner.get((m, z2, a), ci) == ci for z2, a, ci in keys):
                break
        else:
            return None, ("the initial supports of several observations need different memory "
                          "updates after their first move, which a fixed initial memory cannot give"), len(order)
        mem[bi] = m
        taken.add(m)
        for z2, a, ci in keys:
            owner[(m, z2, a)] = ci
    mu = max(mem.values()) + 1
    actions = {(mem[bi], sups[bi].obs): frozenset(winning[bi]) for bi in order if winning[bi]}
    deterministic = all(len(acts) == 1 for acts in actions.values())
    if mu == 1:
        return Strategy(StrategyClass("memoryless", 1, "obs", deterministic), actions), "", len(order)
    update = {(m, z2, a): frozenset((mem[ci],)) for (m, z2, a), ci in owner.items()}
    return Strategy(StrategyClass("fsc", mu, "obs", deterministic), actions, update, 0), "", len(order)


def explicit(pomdp: Pomdp, *, witness: bool = True, prune: bool = True,
             stop: Callable[[], bool] | None = None) -> ExplicitResult:
    """Decide whether a general (infinite-memory) strategy wins almost surely.

    With ``witness`` (the default) a winning answer carries the belief-support controller.
    ``prune=False`` skips the MDP winning region (same answers, more work; for tests). ``stop``
    is asked every few hundred steps; when it says True, :class:`ExplicitStopped` is raised.

    >>> from pomsat.compiler.model import PomdpBuilder
    >>> b = PomdpBuilder(name="coin")
    >>> b.add_transition("s0", "flip", "s0", "1/2"); b.add_transition("s0", "flip", "G", "1/2")
    >>> b.set_initial({"s0": 1}); b.add_target("G")
    >>> r = explicit(b.build())
    >>> r.winning, r.strategy.cls.label()
    (True, 'memoryless-det')
    """
    search = _Search(pomdp, prune, stop)
    won, winning, rounds, built = search.run()
    pairs = sum(len(search.sups[bi].live) + bin(search.sups[bi].target_mask).count("1")
                for bi in range(len(search.sups)))
    common = dict(supports=len(search.sups), pairs=pairs, iterations=search.iterations, rounds=rounds)
    if not won:
        first = next(bi for bi in search.initial if bi not in winning)
        z = search.sups[first].obs
        states = [search.m.cls_states[z][i] for i in _bits(search.sups[first].mask)]
        return ExplicitResult(False, reason=f"initial support {_names(pomdp, states)} is not almost-sure winning",
                              **common)
    strategy, note, passed = _witness(search, winning) if witness else (None, "", 0)
    if strategy is not None:
        strategy = merge_equivalent_memory(strategy)
    return ExplicitResult(True, reason="every initial support is almost-sure winning", strategy=strategy,
                          witness_note=note, witness_supports=passed, **common)


def explicit_witness(pomdp: Pomdp) -> Strategy | None:
    """The belief-support strategy behind a "winning" answer, as a finite-state controller.

    None when the model is losing. Raises ValueError when it is winning but the initial support
    spans several observations whose first moves need different memory updates: with a fixed
    initial memory, an update that sees only the successor's observation cannot remember which
    initial observation was seen (check each one on its own, with the model's initial
    distribution restricted to it).
    """
    result = explicit(pomdp)
    if not result.winning:
        return None
    if result.strategy is None:
        raise ValueError(f"explicit_witness: {result.witness_note}")
    return result.strategy
