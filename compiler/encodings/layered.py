"""The default encoding: witness edges plus path-length layers, one-sided and pruned.

P[j, s, m] means "a compatible path of length ≤ j leads from (s, m) to a target" and occurs
only positively, so only P ⇒ (chosen witness leads to a P at j-1) is written (docs/encodings.md,
correction 4): ¬E ∨ ¬P_{s,m,j} ∨ P_{t,m',j-1}, a three-literal clause per witness edge and layer,
no Tseitin variables. P_{s,m,j} exists only for dist(s) ≤ j (distance pruning); P_{s,m,0} is
never created for a non-target (correction 1). C_{s,m} → P_{s,m,k}.

P is numbered compactly, layer by layer (:class:`Layers`): layer j holds the kept states with
dist(s) ≤ j, in order of (dist, state), μ ids each; the ids a rectangular (k + 1) × |S| × μ block
would reserve for pruned, losing or target states are never handed out (Hallway HW5 at k = 50:
1.9M ids, 315K of them used, before). A solver then reads, stores and prints only variables that
occur, and the ids of layers 1..k do not depend on k (what the incremental solver needs).

UNSAT is a proof of "no strategy" only when k reaches the completeness bound (preprocess).

For an incremental solver the same clauses come in another order (:meth:`emit_permanent`,
:meth:`emit_final`): the strategy, witness and layer clauses layer by layer, j = 1..k, which a
larger k only extends, then the k-dependent ones (C_{s,m} → P_{s,m,k}, ¬C_{s,m} for dist(s) > k).
"""

from __future__ import annotations

import numpy as np

from pomsat.compiler.dimacs import ClauseSink
from pomsat.compiler.encodings.base import KEPT, cols
from pomsat.compiler.encodings.witness import WitnessEncoding
from pomsat.compiler.model import Pomdp
from pomsat.compiler.preprocess import Preprocessed
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.compiler.varpool import Family, VarPool


class LayeredEncoding(WitnessEncoding):
    name = "layered"  # grows_with_k in its EncodingSpec (pomsat.compiler.encodings)

    def __init__(self, pomdp: Pomdp, cls: StrategyClass, pre: Preprocessed, k: int | None,
                 symmetry: bool = True) -> None:
        if k is None or k < 1:
            raise ValueError("the layered encoding needs k >= 1")
        super().__init__(pomdp, cls, pre, k, symmetry)
        self.layers = Layers(pre, k, self.pool, self.mu)
        self.P = self.layers.family

    def complete(self) -> bool:
        return self.k is not None and self.k >= self.pre.complete_k(self.mu)

    def emit(self, sink: ClauseSink) -> None:
        self.emit_common(sink)
        k, e = int(self.k), self.edges
        dist = np.array(self.pre.dist, dtype=np.int64)
        self.emit_final(sink)
        for ch in self.witness_chunks():
            inner = e.kind[ch.edge] == KEPT  # a witness into a target needs no layer clause
            eids, m, m2 = ch.ids[inner], ch.m[inner], ch.m2[inner]
            s, t = e.s[ch.edge][inner], e.t[ch.edge][inner]
            ds, dt = dist[s], dist[t]
            for j in range(1, k + 1):
                here = ds <= j
                deep = here & (dt <= j - 1)
                short = here & ~(dt <= j - 1)
                sink.block(cols(-eids[deep], -self.layers.ids(j, s[deep], m[deep]), self.layers.ids(j - 1, t[deep], m2[deep])))
                sink.block(cols(-eids[short], -self.layers.ids(j, s[short], m[short])))

    def emit_final(self, sink: ClauseSink) -> None:
        k, mu = int(self.k), self.mu
        dist = np.array(self.pre.dist, dtype=np.int64)
        sink.label = "P"
        kept = np.array(self.pre.kept_states(), dtype=np.int64)
        ks, km = np.repeat(kept, mu), np.tile(np.arange(mu), len(kept))
        reach_k = dist[ks] <= k
        sink.block(cols(-self.C.ids(ks[reach_k], km[reach_k]), self.layers.ids(k, ks[reach_k], km[reach_k])))
        sink.block(cols(-self.C.ids(ks[~reach_k], km[~reach_k])))

    def emit_permanent(self, sink: ClauseSink) -> None:
        self.emit_common(sink)
        e = self.edges
        dist = np.array(self.pre.dist, dtype=np.int64)
        parts: list[tuple[np.ndarray, ...]] = []
        for ch in self.witness_chunks():
            inner = e.kind[ch.edge] == KEPT
            parts.append((ch.ids[inner], ch.m[inner], ch.m2[inner], e.s[ch.edge][inner], e.t[ch.edge][inner]))
        if not parts:
            return
        eids, m, m2, s, t = (np.concatenate(col) for col in zip(*parts))
        ds, dt = dist[s], dist[t]
        sink.label = "P"
        for j in range(1, int(self.k) + 1):
            here = ds <= j
            deep = here & (dt <= j - 1)
            short = here & ~(dt <= j - 1)
            sink.block(cols(-eids[deep], -self.layers.ids(j, s[deep], m[deep]), self.layers.ids(j - 1, t[deep], m2[deep])))
            sink.block(cols(-eids[short], -self.layers.ids(j, s[short], m[short])))


class Layers:
    """Compact ids of the path variables P[j, s, m]: only kept states with 1 ≤ dist(s) ≤ j ≤ k.

    Layer j lists the kept states with dist(s) ≤ j in order of (dist, state), so every layer
    begins with the one before it and a state's place in it (its rank) is the same in every layer.
    The id of P[j, s, m] is ``base + μ · (start[j] + rank[s]) + m``, ``start[j]`` the number of
    state slots of layers 1..j-1; the symbol map shows P as one block of ``slot × memory``.

    >>> from pomsat.compiler.preprocess import Preprocessed
    >>> pre = Preprocessed(kept=(True, True, False, True), dist=(1, 2, 0, 1), initial_losing=(), enabled=True)
    >>> lay = Layers(pre, 3, VarPool(), 2)
    >>> lay.sizes.tolist()  # states per layer j = 0..3
    [0, 2, 3, 3]
    >>> lay.family.shape, lay.ids(1, 3, 1).item(), lay.ids(2, 1, 0).item(), lay.ids(3, 0, 0).item()
    ((8, 2), 4, 9, 11)
    """

    def __init__(self, pre: Preprocessed, k: int, pool: VarPool, mu: int) -> None:
        dist = np.array(pre.dist, dtype=np.int64)
        kept = np.array(pre.kept, dtype=bool)
        key = np.where(kept, dist, np.iinfo(np.int64).max)
        order = np.lexsort((np.arange(len(dist)), key))  # by (dist, state); not kept last
        self.rank = np.empty(len(dist), dtype=np.int64)
        self.rank[order] = np.arange(len(dist))
        d = np.clip(dist[kept], 0, k + 1)
        #: sizes[j]: kept states with dist ≤ j (the states of layer j), j = 0..k
        self.sizes = np.cumsum(np.bincount(d, minlength=k + 2))[: k + 1]
        self.start = np.zeros(k + 2, dtype=np.int64)  # start[j]: slots of layers 1..j-1
        self.start[2:] = np.cumsum(self.sizes[1:])
        self.mu = mu
        self.family: Family = pool.family(
            "P", (int(self.start[-1]), mu), ("slot", "memory"),
            "a compatible path of length <= j to a target exists; slot = (layer j's first slot) + "
            "the rank of s among the kept states by (dist, state), only for 1 <= dist(s) <= j <= k")

    def ids(self, j: int, s: np.ndarray | int, m: np.ndarray | int) -> np.ndarray:
        """Ids of P[j, s, m] (vectorised over ``s`` and ``m``); the caller keeps dist(s) ≤ j."""
        slot = self.start[j] + self.rank[np.asarray(s, dtype=np.int64)]
        return self.family.base + self.mu * slot + np.asarray(m, dtype=np.int64)
