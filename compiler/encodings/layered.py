"""The default encoding: witness edges plus path-length layers, one-sided and pruned.

P[j, s, m] means "a compatible path of length ≤ j leads from (s, m) to a target" and occurs
only positively, so only P ⇒ (chosen witness leads to a P at j-1) is written (docs/encodings.md,
correction 4): ¬E ∨ ¬P_{s,m,j} ∨ P_{t,m',j-1}, a three-literal clause per witness edge and layer,
no Tseitin variables. P_{s,m,j} exists only for dist(s) ≤ j (distance pruning); P_{s,m,0} is
never created for a non-target (correction 1). C_{s,m} → P_{s,m,k}.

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
from pomsat.compiler.strategy import StrategyClass


class LayeredEncoding(WitnessEncoding):
    name = "layered"
    grows_with_k = True

    def __init__(self, pomdp: Pomdp, cls: StrategyClass, pre: Preprocessed, k: int | None,
                 symmetry: bool = True) -> None:
        if k is None or k < 1:
            raise ValueError("the layered encoding needs k >= 1")
        super().__init__(pomdp, cls, pre, k, symmetry)
        self.P = self.pool.family("P", (k + 1, pomdp.num_states, self.mu), ("length", "state", "memory"),
                                  "a compatible path of length <= j to a target exists (j >= dist(s))")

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
                sink.block(cols(-eids[deep], -self.P.ids(j, s[deep], m[deep]), self.P.ids(j - 1, t[deep], m2[deep])))
                sink.block(cols(-eids[short], -self.P.ids(j, s[short], m[short])))

    def emit_final(self, sink: ClauseSink) -> None:
        k, mu = int(self.k), self.mu
        dist = np.array(self.pre.dist, dtype=np.int64)
        sink.label = "P"
        kept = np.array(self.pre.kept_states(), dtype=np.int64)
        ks, km = np.repeat(kept, mu), np.tile(np.arange(mu), len(kept))
        reach_k = dist[ks] <= k
        sink.block(cols(-self.C.ids(ks[reach_k], km[reach_k]), self.P.ids(k, ks[reach_k], km[reach_k])))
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
            sink.block(cols(-eids[deep], -self.P.ids(j, s[deep], m[deep]), self.P.ids(j - 1, t[deep], m2[deep])))
            sink.block(cols(-eids[short], -self.P.ids(j, s[short], m[short])))
