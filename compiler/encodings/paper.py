"""The paper's clause set (Sections 3 and 4), the baseline every figure is compared against.

Exactly the paper's constraints, full Tseitin equivalences included, with only the soundness
corrections 1-3 of docs/encodings.md (¬P_{s,m,0} for non-targets, no C-propagation out of targets or
avoid states, C for every initial state) and no preprocessing:

  memoryless (Section 3): per-state A[s, a] with A_{s,a} ⇔ A_{s',a} for states of one
    observation (written as a chain over the observation's states, which is equivalent to the
    paper's all-pairs version and linear instead of quadratic in the class size);
    P_{s,j} ⇔ ∨_a [A_{s,a} ∧ ∨_{t ∈ δ(s,a)} P_{t,j-1}] via X = A ∧ Y, Y = ∨ P.
  fsc (Section 4): A[m, a] (paper controller) or A[m, z, a] (obs), M[m, z, a, m'] over every
    (z, a), P_{s,m,j} ⇔ ∨_a [A ∧ ∨_{t,m'} (M_{m,z(t),a,m'} ∧ P_{t,m',j-1})] via X, Y and Z.
    For μ = 1 the single update variable is forced true by its "at least one" clause and is
    left out, so Z = P.
"""

from __future__ import annotations

import numpy as np

from pomsat.compiler.dimacs import ClauseSink
from pomsat.compiler.encodings.base import Encoding, clauses_by_width, cols, csr_blocks
from pomsat.compiler.model import Pomdp
from pomsat.compiler.preprocess import Preprocessed
from pomsat.compiler.strategy.classes import StrategyClass


class PaperEncoding(Encoding):
    name = "paper"

    def __init__(self, pomdp: Pomdp, cls: StrategyClass, pre: Preprocessed, k: int | None,
                 symmetry: bool = False, ablate: frozenset[int] = frozenset()) -> None:
        """``ablate`` drops corrections 1-3 (docs/encodings.md) — only for the tests that show
        each correction is needed; never reachable from the command line."""
        if k is None or k < 1:
            raise ValueError("the paper encoding needs k >= 1")
        if pre.enabled:
            raise ValueError("the paper encoding runs without preprocessing")
        self.ablate = ablate
        if 2 in ablate:  # also propagate out of targets and avoid states, as the paper writes it
            pre = Preprocessed(tuple(True for _ in pre.kept), pre.dist, pre.initial_losing, pre.enabled)
        super().__init__(pomdp, cls, pre, k, symmetry=False)
        n, na, mu = pomdp.num_states, pomdp.num_actions, self.mu
        self.per_state = cls.kind == "memoryless"
        if self.per_state:
            # Section 3: action variables per state; replaces the family the base allocated
            del self.pool.families["A"]
            self.A = self.pool.family("A", (n, na), ("state", "action"),
                                      "action support per state, equal within an observation")
        self.P = self.pool.family("P", (k + 1, n, mu), ("length", "state", "memory"),
                                  "a compatible path of length <= j to the target exists")
        self.X = self.pool.family("X", (k + 1, n, mu, na), ("length", "state", "memory", "action"),
                                  "Tseitin: A ∧ Y")
        self.Y = self.pool.family("Y", (k + 1, n, mu, na), ("length", "state", "memory", "action"),
                                  "Tseitin: some successor continues the path")
        self.Z = None
        if self.M is not None:
            self.Z = self.pool.family("Z", (k + 1, len(self.edges), mu, mu),
                                      ("length", "edge", "memory", "memory_next"), "Tseitin: M ∧ P")
        # (state, action) groups of the edge table, in order
        e = self.edges
        key = e.s * na + e.a
        self.sa_keys, self.sa_start = np.unique(key, return_index=True)
        self.sa_end = np.append(self.sa_start[1:], len(key))

    def _update_keys(self) -> list[tuple[int, int]]:
        return [(z, a) for z in range(self.pomdp.num_obs) for a in range(self.pomdp.num_actions)]

    def complete(self) -> bool:
        return self.k is not None and self.k >= self.pre.complete_k(self.mu)

    def action_lit(self, s, m, zs, a):  # type: ignore[override]
        return self._a_lit(s, m, a)

    def _a_lit(self, s: np.ndarray, m: np.ndarray | int, a: np.ndarray) -> np.ndarray:
        if self.per_state:
            return self.A.ids(s, a)
        return self.a_ids(m, np.asarray(self.pomdp.obs)[s], a)

    def emit_strategy_paper(self, sink: ClauseSink) -> None:
        if not self.per_state:
            self.emit_strategy(sink)
            return
        p = self.pomdp
        sink.label = "A"
        rows: list[list[int]] = []
        members: dict[int, list[int]] = {}
        for s in range(p.num_states):
            acts = p.enabled(s)
            if not acts:
                continue
            lits = [int(self.A.id(s, a)) for a in acts]
            rows.append(lits)
            if self.cls.deterministic:
                rows += [[-lits[i], -lits[j]] for i in range(len(lits)) for j in range(i + 1, len(lits))]
            members.setdefault(p.obs[s], []).append(s)
        for states in members.values():
            for s1, s2 in zip(states, states[1:]):
                for a in p.enabled(s1):
                    x, y = int(self.A.id(s1, a)), int(self.A.id(s2, a))
                    rows += [[-x, y], [x, -y]]
        for block in clauses_by_width(rows).values():
            sink.block(block)

    def emit(self, sink: ClauseSink) -> None:
        p, e, mu, k = self.pomdp, self.edges, self.mu, int(self.k)
        n, na = p.num_states, p.num_actions
        self.emit_strategy_paper(sink)
        # initial pairs and reachability (into targets too, as the paper writes it)
        sink.label = "C"
        initial = p.initial_support()[:1] if 3 in self.ablate else p.initial_support()
        sink.block(cols(self.C.ids(np.array(initial), 0)))
        self.emit_reachability(sink, into_targets=True)
        # P at length 0, C → P_k
        sink.label = "P"
        targets = np.array(sorted(p.targets), dtype=np.int64)
        nontarget = np.array([s for s in range(n) if s not in p.targets], dtype=np.int64)
        allm = np.arange(mu)
        for j in range(k + 1):
            sink.block(cols(self.P.ids(j, targets[:, None], allm[None, :])))
        if 1 not in self.ablate:
            sink.block(cols(-self.P.ids(0, nontarget[:, None], allm[None, :])))
        every = np.arange(n)
        sink.block(cols(-self.C.ids(every[:, None], allm[None, :]), self.P.ids(k, every[:, None], allm[None, :])))
        # the Tseitin definitions, layer by layer
        enabled_count = np.diff(np.frombuffer(p.trans.state_ptr, dtype=np.int64))
        acting = nontarget[enabled_count[nontarget] > 0]
        dead = nontarget[enabled_count[nontarget] == 0]
        act_lists = [np.array(p.enabled(s), dtype=np.int64) for s in acting]
        act_vals = np.concatenate(act_lists) if act_lists else np.zeros(0, np.int64)
        act_state = np.repeat(acting, [len(x) for x in act_lists]) if act_lists else np.zeros(0, np.int64)
        act_off = np.concatenate([[0], np.cumsum([len(x) for x in act_lists])]).astype(np.int64)
        sa_s, sa_a = self.sa_keys // na, self.sa_keys % na
        for j in range(1, k + 1):
            sink.label = "P"
            sink.block(cols(-self.P.ids(j, dead[:, None], allm[None, :])))
            for mm in range(mu):
                # P ⇔ ∨_a X_a
                xs = self.X.ids(j, act_state, mm, act_vals)
                head = -self.P.ids(j, acting, mm)
                for block in csr_blocks(xs, act_off, head):
                    sink.block(block)
                sink.block(cols(self.P.ids(j, act_state, mm), -xs))
                # X ⇔ A ∧ Y
                sink.label = "X"
                av = self._a_lit(act_state, mm, act_vals)
                yv = self.Y.ids(j, act_state, mm, act_vals)
                sink.block(cols(-xs, av))
                sink.block(cols(-xs, yv))
                sink.block(cols(xs, -av, -yv))
                # Y ⇔ ∨ (successor terms)
                sink.label = "Y"
                ysa = self.Y.ids(j, sa_s, mm, sa_a)
                if self.Z is None:
                    terms = self.P.ids(j - 1, e.t, mm)
                    offs = np.concatenate([self.sa_start, [len(e)]]).astype(np.int64)
                    owner = np.repeat(np.arange(len(self.sa_keys)), self.sa_end - self.sa_start)
                else:
                    eidx = np.repeat(np.arange(len(e)), mu)
                    mn = np.tile(np.arange(mu), len(e))
                    terms = self.Z.ids(j, eidx, mm, mn)
                    offs = np.concatenate([self.sa_start * mu, [len(e) * mu]]).astype(np.int64)
                    owner = np.repeat(np.arange(len(self.sa_keys)), (self.sa_end - self.sa_start) * mu)
                for block in csr_blocks(terms, offs, -ysa):
                    sink.block(block)
                sink.block(cols(ysa[owner], -terms))
                if self.Z is not None:
                    # Z ⇔ M ∧ P
                    sink.label = "Z"
                    mv = self.M.ids(mm, e.zt[eidx], e.a[eidx], mn)  # type: ignore[union-attr]
                    pv = self.P.ids(j - 1, e.t[eidx], mn)
                    sink.block(cols(-terms, mv))
                    sink.block(cols(-terms, pv))
                    sink.block(cols(terms, -mv, -pv))
