"""An encoding whose size does not grow with k: ranks in binary with comparator clauses.

Every kept (s, m) pair carries a rank R[s, m] of B bits, B = bitlength(N - 1) for N kept
non-target pairs. A witness edge into a non-target pair must go strictly down in rank:
E → R[t, m'] < R[s, m], a lexicographic comparator from the most significant bit with one
auxiliary "equal so far" variable per lower bit (3B clauses, B - 1 variables per edge).
Chosen witnesses then form an acyclic graph whose sinks are targets, so every reachable pair
has a compatible path to a target. Conversely a winning strategy's distances to the target are
valid ranks (at most N - 1), so UNSAT is always a complete "no strategy" answer, with no k.

Büchi (docs/encodings.md "Objectives"): accepting pairs have rank 0 and choose no witness, but
reachability propagates through them; every other reachable pair needs a witness of smaller
rank or into an accepting pair. Co-Büchi FG a: a set W[s, m] of pairs inside a, closed under the
strategy (W ∧ A ∧ M → W of the successor), and a witness of a reachable pair outside W goes into
W or down in rank (the comparator's clauses get the literal W of the successor).
"""

from __future__ import annotations

import numpy as np

from pomsat.compiler.dimacs import ClauseSink
from pomsat.compiler.encodings.base import KEPT, cols
from pomsat.compiler.encodings.witness import WitnessEncoding
from pomsat.compiler.model import Pomdp
from pomsat.compiler.preprocess import Preprocessed
from pomsat.compiler.strategy.classes import StrategyClass


class RankEncoding(WitnessEncoding):
    name = "rank"

    def __init__(self, pomdp: Pomdp, cls: StrategyClass, pre: Preprocessed, k: int | None = None,
                 symmetry: bool = True) -> None:
        super().__init__(pomdp, cls, pre, None, symmetry)
        n_pairs = max(1, pre.complete_k(self.mu))
        self.bits = max(1, (n_pairs - 1).bit_length())
        b = self.bits
        self.R = self.pool.family("R", (pomdp.num_states, self.mu, b), ("state", "memory", "bit"),
                                  "rank of the pair in binary, bit 0 least significant")
        # one comparator per witness combination into a kept (non-target) pair
        e = self.edges
        into_kept = e.kind[self.good] == KEPT
        t_good, s_good = e.t[self.good], e.s[self.good]
        per_edge = np.where(into_kept, self.mu * self.mu - ((t_good == s_good) * self.mu), 0)
        self.n_comparisons = int(per_edge.sum())
        self.Q = self.pool.family("Q", (max(1, self.n_comparisons), max(1, b - 1)), ("comparison", "bit"),
                                  "comparator: ranks equal on all bits above this one")
        if pre.inside:
            self.W = self.pool.family("W", (pomdp.num_states, self.mu), ("state", "memory"),
                                      "co-Büchi: the pair is in the closed set inside the objective's set")

    def complete(self) -> bool:
        return True

    def info_extra(self) -> dict[str, int]:
        return {"rank_bits": self.bits}

    def emit_closure(self, sink: ClauseSink) -> None:
        """Co-Büchi: W only inside the set, and closed along every played action and update."""
        e, mu = self.edges, self.mu
        W = self.W
        assert W is not None
        sink.label = "W"
        inside = np.array(self.pre.inside, dtype=bool)
        out = np.array([s for s in self.pre.kept_states() if not inside[s]], dtype=np.int64)
        if len(out):
            sink.block(cols(-W.ids(np.repeat(out, mu), np.tile(np.arange(mu), len(out)))))
        sel = np.flatnonzero(inside[e.s])
        m, m2 = (x.reshape(1, -1) for x in np.meshgrid(np.arange(mu), np.arange(mu), indexing="ij"))
        step = max(1, 65536 // (mu * mu))
        for lo in range(0, len(sel), step):
            idx = sel[lo: lo + step]
            s_, a_, t_, zs_, zt_ = (x[idx].reshape(-1, 1) for x in (e.s, e.a, e.t, e.zs, e.zt))
            lits = [-W.ids(s_, m), -self.action_lit(s_, m, zs_, a_)]
            if self.M is not None:
                lits.append(-self.M.ids(m, zt_, a_, m2))
            stays = np.repeat(inside[e.t[idx]], mu * mu)
            full = cols(*lits, W.ids(t_, m2) + 0 * m)
            sink.block(full[stays])
            sink.block(full[~stays][:, :-1])

    def emit(self, sink: ClauseSink) -> None:
        self.emit_common(sink)
        if self.W is not None:
            self.emit_closure(sink)
        e, b = self.edges, self.bits
        sink.label = "R"
        next_cmp = 0
        for ch in self.witness_chunks():
            inner = e.kind[ch.edge] == KEPT
            eids, m, m2 = ch.ids[inner], ch.m[inner], ch.m2[inner]
            s, t = e.s[ch.edge][inner], e.t[ch.edge][inner]
            idx = np.arange(next_cmp, next_cmp + len(eids))
            next_cmp += len(eids)
            g = -eids  # ¬g for the current "still undecided" literal, starting with ¬E
            extra = () if self.W is None else (self.W.ids(t, m2),)  # co-Büchi: or into W
            for i in range(b - 1, -1, -1):
                x = self.R.ids(t, m2, i)  # successor's bit
                y = self.R.ids(s, m, i)  # own bit
                sink.block(cols(g, *extra, -x, y))
                if i > 0:
                    nxt = self.Q.ids(idx, i - 1)
                    sink.block(cols(g, *extra, -x, nxt))
                    sink.block(cols(g, *extra, y, nxt))
                    g = -nxt
                else:
                    sink.block(cols(g, *extra, -x))
                    sink.block(cols(g, *extra, y))
        assert next_cmp == self.n_comparisons
