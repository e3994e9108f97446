"""What every encoding shares: the strategy variables (A, M), reachability (C), the edge table.

An encoding is an object built once per (model, class, k); it allocates its variable families
in the constructor and then ``emit(sink)`` streams all clauses to a sink as numpy blocks, so it
can be run twice (count, then write) without ever holding the CNF in memory.

Variable families common to all encodings (paper notation, docs/encodings.md):
  A[m, z, a]      action a is played in memory m at observation z (obs controller)
  A[m, a]         ... in memory m, whatever is observed (paper controller)
  M[m, z, a, m']  after a in memory m, seeing z (successor's observation), memory may become m'
  C[s, m]         the pair (s, m) is reachable under the strategy
Clause groups are labelled so that ``compile --stats`` can count them per family.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pomsat.compiler.dimacs import ClauseSink
from pomsat.compiler.model import Pomdp
from pomsat.compiler.preprocess import Preprocessed
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.compiler.varpool import Family, VarPool

TARGET, KEPT, LOSING = 0, 1, 2



@dataclass
class EdgeTable:
    """Every transition (s, a, t) out of a kept state, as parallel int arrays."""

    s: np.ndarray
    a: np.ndarray
    t: np.ndarray
    zs: np.ndarray  # observation of s
    zt: np.ndarray  # observation of t
    kind: np.ndarray  # TARGET / KEPT / LOSING for t

    @staticmethod
    def build(pomdp: Pomdp, kept: tuple[bool, ...], accepting: tuple[bool, ...] = ()) -> "EdgeTable":
        """Edges out of kept states; with Büchi ``accepting`` states also out of those, and an
        edge into one is of kind TARGET (rank 0, but reachability propagates through it)."""
        kept_arr = np.array(kept, dtype=bool)
        acc_arr = np.array(accepting, dtype=bool) if accepting else None
        source = kept_arr if acc_arr is None else kept_arr | acc_arr
        s_arr, a_arr, t_arr = pomdp.trans.edges()  # in (state, action, successor) order
        if not source.all():
            on = source[s_arr]
            s_arr, a_arr, t_arr = s_arr[on], a_arr[on], t_arr[on]
        obs = np.array(pomdp.obs, dtype=np.int64)
        is_target = np.zeros(pomdp.num_states, dtype=bool)
        is_target[list(pomdp.targets)] = True
        if acc_arr is not None:
            is_target |= acc_arr
        kind = np.where(is_target[t_arr], TARGET, np.where(kept_arr[t_arr], KEPT, LOSING)) if len(t_arr) else t_arr
        return EdgeTable(s_arr, a_arr, t_arr, obs[s_arr], obs[t_arr], kind.astype(np.int64))

    def __len__(self) -> int:
        return len(self.s)


def clauses_by_width(rows: list[list[int]]) -> dict[int, np.ndarray]:
    """Group variable-width clauses into equal-width numpy blocks."""
    groups: dict[int, list[list[int]]] = {}
    for r in rows:
        groups.setdefault(len(r), []).append(r)
    return {w: np.array(g, dtype=np.int64).reshape(len(g), w) for w, g in sorted(groups.items())}


def csr_blocks(values: np.ndarray, offsets: np.ndarray, head: np.ndarray | None = None):
    """Clauses given in CSR form (row r = values[offsets[r]:offsets[r+1]], optionally preceded by
    the literal head[r], or the literals head[r, :] of a 2-D head) as equal-width numpy blocks,
    one per distinct row length."""
    lengths = np.diff(offsets)
    for w in np.unique(lengths):
        rows = np.nonzero(lengths == w)[0]
        body = values[offsets[rows][:, None] + np.arange(w)[None, :]] if w else np.zeros((len(rows), 0), np.int64)
        if head is not None:
            h = head[rows]
            body = np.concatenate([h[:, None] if h.ndim == 1 else h, body], axis=1)
        if body.shape[1]:
            yield body


def state_aligned_chunks(states: np.ndarray, size: int) -> list[tuple[int, int]]:
    """Split a sorted state array into runs of about ``size`` entries that never cut a state."""
    n = len(states)
    bounds = [0]
    while bounds[-1] < n:
        cut = bounds[-1] + size
        if cut >= n:
            bounds.append(n)
            break
        # extend to the end of the state at the cut
        cut = int(np.searchsorted(states, states[cut], side="right"))
        bounds.append(cut)
    return list(zip(bounds[:-1], bounds[1:]))


def cols(*columns: np.ndarray) -> np.ndarray:
    """Stack equal-length literal columns into an (n, w) clause block."""
    return np.stack([np.asarray(c, dtype=np.int64).reshape(-1) for c in columns], axis=1)


@dataclass
class EncodingInfo:
    """What the symbol map and the search need to know about one compiled instance."""

    encoding: str
    cls: StrategyClass
    k: int | None
    complete: bool  # UNSAT of this instance proves "no strategy of this class"
    families: list[Family]
    num_vars: int
    extra: dict[str, Any] = field(default_factory=dict)
    #: the (observation, action) update keys whose memory successors the clauses define (None
    #: without memory): the decoder reads exactly these, so encoder and decoder agree on them
    update_keys: list[tuple[int, int]] | None = None


class Encoding:
    """Base class: strategy and reachability variables, their clauses, and shared helpers."""

    name = "base"

    def __init__(self, pomdp: Pomdp, cls: StrategyClass, pre: Preprocessed, k: int | None,
                 symmetry: bool = True) -> None:
        self.pomdp = pomdp
        self.cls = cls
        self.pre = pre
        self.k = k
        self.mu = cls.memory
        self.symmetry = symmetry
        self.pool = VarPool()
        acc = pomdp.acceptance
        if acc is not None and len(acc.sets) != 1:
            raise ValueError("a generalized Büchi model must be degeneralized first (pomsat.compiler.objective.degeneralize)")
        # which encodings encode which objective is their EncodingSpec's (make_encoding checks it)
        #: Büchi: accepting states of W are encoded (they propagate reachability) but need no witness
        self.recurrent = bool(pre.accepting)
        self.edges = EdgeTable.build(pomdp, pre.kept, pre.accepting)
        self.obs_enabled = pomdp.obs_enabled()
        nz, na, mu = pomdp.num_obs, pomdp.num_actions, self.mu
        if cls.paper_controller:
            self.A = self.pool.family("A", (mu, na), ("memory", "action"), "action support per memory state")
        else:
            self.A = self.pool.family("A", (mu, nz, na), ("memory", "observation", "action"),
                                      "action support per memory state and observation")
        self.M: Family | None = None
        if mu > 1:
            self.M = self.pool.family("M", (mu, nz, na, mu), ("memory", "observation", "action", "memory_next"),
                                      "memory update on the successor's observation")
        self.C = self.pool.family("C", (pomdp.num_states, mu), ("state", "memory"), "reachable pairs")
        self.update_keys = self._update_keys()
        self.allocate_symmetry()

    # -- literal helpers ----------------------------------------------------------------------
    def a_ids(self, m: np.ndarray | int, z: np.ndarray | int, a: np.ndarray | int) -> np.ndarray:
        if self.cls.paper_controller:
            return self.A.ids(m, a)
        return self.A.ids(m, z, a)

    def _update_keys(self) -> list[tuple[int, int]]:
        """(z, a) combinations that can occur from a kept state: the update keys to define."""
        e = self.edges
        if len(e) == 0:
            return []
        pairs = np.unique(np.stack([e.zt, e.a], axis=1), axis=0)
        return [(int(z), int(a)) for z, a in pairs]

    def info_extra(self) -> dict[str, Any]:
        return {}

    def info(self) -> EncodingInfo:
        return EncodingInfo(self.name, self.cls, self.k, self.complete(), list(self.pool), self.pool.top,
                            self.info_extra(), list(self.update_keys) if self.M is not None else None)

    def complete(self) -> bool:
        raise NotImplementedError

    # -- clause groups shared by the lean encodings -------------------------------------------
    def emit_strategy(self, sink: ClauseSink) -> None:
        """At least one action per action key, one memory successor per update key; at most one
        of each for deterministic strategies (the paper's pairwise XOR is unsatisfiable for three
        or more actions, so at-most-one is written as pairwise ¬x ∨ ¬y)."""
        mu = self.mu
        sink.label = "A"
        rows: list[list[int]] = []
        if self.cls.paper_controller:
            keys = [(m, None, tuple(range(self.pomdp.num_actions))) for m in range(mu)]
        else:
            keys = [(m, z, acts) for m in range(mu) for z, acts in enumerate(self.obs_enabled) if acts]
        for m, z, acts in keys:
            lits = [int(self.a_ids(m, z if z is not None else 0, a)) for a in acts]
            rows.append(lits)
            if self.cls.deterministic:
                for i in range(len(lits)):
                    for j in range(i + 1, len(lits)):
                        rows.append([-lits[i], -lits[j]])
        for block in clauses_by_width(rows).values():
            sink.block(block)
        if self.M is None:
            return
        sink.label = "M"
        rows = []
        for m in range(mu):
            for z, a in self.update_keys:
                lits = [int(self.M.id(m, z, a, m2)) for m2 in range(mu)]
                rows.append(lits)
                if self.cls.deterministic:
                    for i in range(mu):
                        for j in range(i + 1, mu):
                            rows.append([-lits[i], -lits[j]])
        for block in clauses_by_width(rows).values():
            sink.block(block)

    def emit_initial(self, sink: ClauseSink) -> None:
        """Correction 3: every state of the initial support is reachable with memory m0."""
        sink.label = "C"
        live = [k or a for k, a in zip(self.pre.kept, self.pre.accepting)] if self.recurrent else self.pre.kept
        init = [s for s in self.pomdp.initial_support() if live[s]]
        if init:
            sink.block(cols(self.C.ids(np.array(init), 0)))
        # an initial state outside W: no strategy at all, so the instance must be UNSAT
        lost = [s for s in self.pomdp.initial_support() if not live[s] and s not in self.pomdp.targets]
        if lost:
            c = self.C.ids(np.array(lost[:1]), 0)
            sink.block(cols(c))
            sink.block(cols(-c))

    def action_lit(self, s: np.ndarray, m: np.ndarray, zs: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The A literal of playing ``a`` at state ``s`` (observation ``zs``) in memory ``m``."""
        return self.a_ids(m, zs, a)

    def emit_reachability(self, sink: ClauseSink, into_targets: bool = False) -> None:
        """C_{s,m} ∧ A ∧ M → C_{t,m'} for every transition out of a kept state (correction 2:
        nothing propagates out of targets or avoid states, which are never kept). Into a target
        nothing is needed (``into_targets`` writes it anyway, as the paper does); into a state
        outside W the clause forbids the combination. Chunked: memory stays bounded."""
        e, mu = self.edges, self.mu
        sink.label = "C"
        sel = np.flatnonzero(e.kind != TARGET) if not into_targets else np.arange(len(e))
        m, m2 = (x.reshape(1, -1) for x in np.meshgrid(np.arange(mu), np.arange(mu), indexing="ij"))
        for lo in range(0, len(sel), max(1, 65536 // (mu * mu))):
            idx = sel[lo: lo + max(1, 65536 // (mu * mu))]
            s_, a_, t_, zs_, zt_ = (x[idx].reshape(-1, 1) for x in (e.s, e.a, e.t, e.zs, e.zt))
            lits = [-self.C.ids(s_, m), -self.action_lit(s_, m, zs_, a_)]
            if self.M is not None:
                lits.append(-self.M.ids(m, zt_, a_, m2))
            kept = np.repeat(e.kind[idx] != LOSING, mu * mu)
            # a self-loop that keeps the memory state is C_{s,m} -> C_{s,m}: a tautology, not written
            # (competition hygiene: checksani's no_tautological_clause; the models are the same)
            loop = ((s_ == t_) & (m == m2)).reshape(-1)
            full = cols(*lits, self.C.ids(t_, m2) + 0 * m)
            sink.block(full[kept & ~loop])
            sink.block(full[~kept][:, :-1])

    def emit_symmetry(self, sink: ClauseSink) -> None:
        """Memory states m1..m_{μ-1} are interchangeable: require m_i to be an update target only
        if m_{i-1} is one (sound: rename the reachable ones first, send unused keys to m0)."""
        if self.M is None or self.mu < 3 or not self.symmetry or not self.update_keys:
            return
        sink.label = "U"
        used = self.pool.families["U"]
        rows: list[list[int]] = []
        for i in range(2, self.mu):
            for m in range(self.mu):
                for z, a in self.update_keys:
                    rows.append([-int(self.M.id(m, z, a, i)), int(used.id(i - 1))])
            rows.append([-int(used.id(i - 1))] + [int(self.M.id(m, z, a, i - 1))
                                                 for m in range(self.mu) for z, a in self.update_keys])
        for block in clauses_by_width(rows).values():
            sink.block(block)

    def allocate_symmetry(self) -> None:
        """Symmetry variables must exist before emit runs twice; allocate them up front."""
        if self.M is not None and self.mu >= 3 and self.symmetry and self.update_keys:
            if "U" not in self.pool.families:
                self.pool.family("U", (self.mu,), ("memory",), "memory state used as an update target")

    def emit(self, sink: ClauseSink) -> None:
        raise NotImplementedError

    # whether emit_permanent at k is a prefix of emit_permanent at any larger k (an incremental
    # solver then keeps those clauses and swaps only emit_final) is the encoding's
    # EncodingSpec.grows_with_k (pomsat.compiler.encodings.ENCODINGS)

    def emit_permanent(self, sink: ClauseSink) -> None:
        """The clauses a larger k keeps; with :meth:`emit_final`, the same clauses as :meth:`emit`."""
        self.emit(sink)

    def emit_final(self, sink: ClauseSink) -> None:
        """The clauses a larger k replaces (for the layered encoding: reachable pairs need P at k)."""
