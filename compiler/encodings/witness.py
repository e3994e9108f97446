"""Witness edges: the part the lean encodings (layered, rank) share.

Instead of the paper's Tseitin-defined disjunction over actions and successors at every path
length, every reachable non-target pair (s, m) *chooses* an outgoing compatible edge
E[e, m, m'] (e = (s, a, t) in the edge table): C_{s,m} → ∨ E, and E → A_{m,z(s),a},
E → M_{m,z(t),a,m'}. What the chosen edge must achieve (a shorter path, a smaller rank) is the
encoding's own part. Edges into states outside W and pair self-loops (t = s, m' = m) can never
be witnesses and get no E literal.

The (edge, m, m') combinations number edges × μ²; they are produced in chunks aligned to state
boundaries (:meth:`WitnessEncoding.witness_chunks`), so memory stays bounded by the chunk size,
not by the size of the CNF.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator

import numpy as np

from pomsat.compiler.dimacs import ClauseSink
from pomsat.compiler.encodings.base import LOSING, Encoding, cols, csr_blocks, state_aligned_chunks
from pomsat.compiler.model import Pomdp
from pomsat.compiler.preprocess import Preprocessed
from pomsat.compiler.strategy.classes import StrategyClass


@dataclass
class WitnessChunk:
    """Witness combinations of a run of consecutive kept states, sorted by (s, m)."""

    ids: np.ndarray  # E literal
    g: np.ndarray  # index into the good-edge list
    m: np.ndarray
    m2: np.ndarray
    edge: np.ndarray  # index into the edge table


class WitnessEncoding(Encoding):
    def __init__(self, pomdp: Pomdp, cls: StrategyClass, pre: Preprocessed, k: int | None,
                 symmetry: bool = True) -> None:
        super().__init__(pomdp, cls, pre, k, symmetry)
        e, mu = self.edges, self.mu
        good = e.kind != LOSING
        if self.recurrent:  # Büchi: an accepting pair has rank 0 and chooses no witness
            good &= ~np.array(pre.accepting, dtype=bool)[e.s]
        self.good = np.nonzero(good)[0]  # indices into the edge table, sorted by s
        self.E = self.pool.family("E", (len(self.good), mu, mu), ("edge", "memory", "memory_next"),
                                  "witness edge chosen at (s, m): edge table order over kept states")
        #: co-Büchi (the rank encoding's): the closed set of pairs the play stays in
        self.W = None

    def witness_chunks(self) -> Iterator[WitnessChunk]:
        e, mu = self.edges, self.mu
        for lo, hi in state_aligned_chunks(e.s[self.good], max(1, 65536 // (mu * mu))):
            n = hi - lo
            g = np.repeat(np.arange(lo, hi), mu * mu)
            m = np.tile(np.repeat(np.arange(mu), mu), n)
            m2 = np.tile(np.arange(mu), n * mu)
            ei = self.good[g]
            ok = ~((e.t[ei] == e.s[ei]) & (m == m2))
            g, m, m2, ei = g[ok], m[ok], m2[ok], ei[ok]
            order = np.lexsort((g, m, e.s[ei]))  # by (s, m), edges in order within
            g, m, m2, ei = g[order], m[order], m2[order], ei[order]
            yield WitnessChunk(self.E.ids(g, m, m2), g, m, m2, ei)

    def emit_witness(self, sink: ClauseSink) -> None:
        e, mu = self.edges, self.mu
        sink.label = "E"
        covered = np.zeros(self.pomdp.num_states * mu, dtype=bool)
        for ch in self.witness_chunks():
            if len(ch.ids) == 0:
                continue
            owner = e.s[ch.edge] * mu + ch.m
            starts = np.flatnonzero(np.r_[True, owner[1:] != owner[:-1]])
            offsets = np.r_[starts, len(owner)].astype(np.int64)
            pairs = owner[starts]
            covered[pairs] = True
            # C_{s,m} → ∨ E over the witness combinations of (s, m) (co-Büchi: or W_{s,m})
            head = -self.C.ids(pairs // mu, pairs % mu)
            if self.W is not None:
                head = np.stack([head, self.W.ids(pairs // mu, pairs % mu)], axis=1)
            for block in csr_blocks(ch.ids, offsets, head):
                sink.block(block)
            # E → A, E → M
            sink.block(cols(-ch.ids, self.a_ids(ch.m, e.zs[ch.edge], e.a[ch.edge])))
            if self.M is not None:
                sink.block(cols(-ch.ids, self.M.ids(ch.m, e.zt[ch.edge], e.a[ch.edge], ch.m2)))
        # kept pairs with no witness combination at all cannot be reachable
        kept = np.array(self.pre.kept_states(), dtype=np.int64)
        pairs = (kept[:, None] * mu + np.arange(mu)[None, :]).reshape(-1)
        bare = pairs[~covered[pairs]]
        if self.W is not None:
            sink.block(cols(-self.C.ids(bare // mu, bare % mu), self.W.ids(bare // mu, bare % mu)))
        else:
            sink.block(cols(-self.C.ids(bare // mu, bare % mu)))

    def emit_common(self, sink: ClauseSink) -> None:
        self.emit_strategy(sink)
        self.emit_initial(sink)
        self.emit_reachability(sink, into_targets=self.recurrent)
        self.emit_symmetry(sink)
        self.emit_witness(sink)
