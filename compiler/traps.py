"""The pure half of the ``traps`` search: strategy variables, base clauses, product chains, traps.

The ``traps`` engine (docs/encodings.md, "traps"; the loop with the SAT solver is
:mod:`pomsat.runners.solve.traps`) decides "is there a winning strategy of class C" by
counterexample-guided search: the SAT solver sees only the strategy's variables, this module turns
each of its models into a strategy, builds the product chain the strategy induces and either
accepts it (every reachable pair reaches a target) or returns *traps* — sets of reachable pairs,
closed under the strategy, with no target — and for each a clause that every strategy keeping the
trap closed and reachable violates. It exists apart from the CNF encodings because its instance
grows with the traps it learns, not with k × pairs, and because everything here is plain Python
and numpy, called in whichever process runs the loop (:class:`Chain` searches small products over
lists — numpy's per-call overhead dominates at a few hundred pairs — and big ones with numpy and
scipy, with the same results).

Variables (numbered densely from 1, :class:`TrapProblem`):

* ``x[m, z, a]`` (obs controller, only for actions enabled at z) or ``x[m, a]`` (paper
  controller): action a is in the set played at memory m (and observation z);
* ``u[m, z', a, m']`` (memory > 1): after a in memory m, on the successor's observation z', the
  memory may become m';
* ``used[i]`` (memory >= 3, symmetry breaking): memory state i is some update's target.

The chain is computed on the states reachable over all actions that lie in the almost-sure
winning region W of the perfect-information MDP (:func:`pomsat.compiler.preprocess.mdp_winning_region`);
a reachable state outside W (an avoid state, or one from which even a fully informed strategy
cannot win) is an absorbing losing pair: reaching it loses whatever is played afterwards.

>>> from pomsat.compiler.formats.native import from_dict
>>> from pomsat.compiler.strategy.classes import StrategyClass
>>> m = from_dict({"states": ["s", "G", "X"], "actions": ["go", "stop"], "initial": "s", "targets": ["G"],
...                "avoid": ["X"], "transitions": {"s": {"go": {"s": "1/2", "G": "1/2"}, "stop": {"X": 1}}}})
>>> p = TrapProblem(m, StrategyClass())
>>> p.num_vars, p.base_clauses           # x[go], x[stop]; stop at the initial state reaches X
(2, [[1, 2], [-2]])
>>> chain = p.chain(p.assignment([1, 2]))  # play both: X is reachable
>>> chain.wins, [t.clause for t in chain.traps()]
(False, [[-2]])
>>> p.chain(p.assignment([1, -2])).wins
True
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable, Sequence

import numpy as np

from pomsat.compiler.model import Pomdp
from pomsat.compiler.preprocess import mdp_winning_region, reachable_states
from pomsat.compiler.strategy.classes import Strategy, StrategyClass

#: kinds of :class:`Trap`
CLOSED, LOSING_STATE = "closed", "losing-state"


# scipy's sparse graphs, for big products only: importing scipy costs about 0.3 s, more than the
# whole search of most small models (the default path's workers would pay it before their first
# chain), so it is imported at the first call
def csr_matrix(*args: Any, **kwargs: Any) -> Any:
    from scipy.sparse import csr_matrix as make  # noqa: PLC0415 - see above

    return make(*args, **kwargs)


def breadth_first_order(*args: Any, **kwargs: Any) -> Any:
    from scipy.sparse.csgraph import breadth_first_order as search  # noqa: PLC0415 - see above

    return search(*args, **kwargs)


def connected_components(*args: Any, **kwargs: Any) -> Any:
    from scipy.sparse.csgraph import connected_components as search  # noqa: PLC0415 - see above

    return search(*args, **kwargs)
#: products up to this many edges get the Python backend of :class:`Chain`, bigger ones numpy; and
#: the Python backend while the last chain reached at most ``PYTHON_CHAIN_PAIRS`` pairs (above that
#: numpy's whole-array steps are cheaper: Python takes ~3 µs a reached pair, numpy ~0.75 ms and
#: little more per pair — intercept:7-2 at ~900 reached pairs, 0.76 ms by numpy and 2.9 ms by
#: Python; obstacle:8 μ = 4 at ~100, 0.97 and 0.31 ms); traps by Python while at most
#: ``PYTHON_TRAP_PAIRS`` pairs lose (avoid:7-2 at ~2,100 losing pairs: scipy's faster)
PYTHON_CHAIN_EDGES, PYTHON_CHAIN_PAIRS, PYTHON_TRAP_PAIRS = 40_000, 300, 1_000


@dataclass(frozen=True)
class Trap:
    """One refutation of a strategy: the learned ``clause`` and what it rests on.

    ``kind``: ``closed`` (a target-free set of ``size`` pairs closed under the strategy, up to
    moves into losing states) or ``losing-state`` (a reachable pair whose state lies outside W);
    ``path``: the length of the path from an initial pair that keeps it reachable; ``pairs``: the
    pairs (state * memory + m) of the set, for tests and checks.
    """

    clause: list[int]
    kind: str
    size: int
    path: int
    pairs: tuple[int, ...]


class Chain:
    """The product chain one strategy (a truth table of the strategy variables) induces.

    Nodes are pairs ``s * mu + m`` (and a root ``n * mu`` before the initial pairs); ``wins``:
    every reachable pair reaches a target pair; :meth:`traps` explains a loss.

    Two backends build it with the same results (reached pairs, breadth-first tree, order, hence
    the same traps and clauses): plain Python over lists when the product is small
    (:attr:`TrapProblem.python_chain`: at a few hundred pairs numpy's and scipy's per-call
    overheads cost more than the whole search), numpy and scipy when it is big. The tree is the
    level-by-level one (each level's pairs in increasing order, a pair's parent the first pair of
    the level before with an edge to it) while the search takes at most :attr:`LEVELS` levels, and
    otherwise the breadth-first tree of the whole product (the parent: the first pair taken from
    the queue, each pair's successors in increasing order) — as scipy's search would give it.
    """

    #: levels the level-by-level search may take before the whole product is built instead (a
    #: strategy that loses near the initial pairs is refuted without building the product)
    LEVELS = 12

    def __init__(self, problem: "TrapProblem", value: np.ndarray) -> None:
        self.problem = problem
        self.root = problem.num_states * problem.mu
        self._paths: dict[int, tuple[int, ...]] = {}
        val = value.tolist()
        val[0] = False  # variable 0 is "no variable" (x_full / u_id hold 0 where a key has none)
        self.val: list[bool] = val
        # the Python backend while the product is small and the last chain reached few pairs
        self.python = problem.python_chain and problem.reached_hint <= PYTHON_CHAIN_PAIRS
        if self.python:
            self._python()
        else:
            self.X, self.U = problem.sigma(value)
            if problem.deep_hint:  # the last chain was deep: the whole product first
                self._full()
                if self._depth() < self.LEVELS:  # shallow after all: the level-by-level tree
                    self._by_levels(self.LEVELS)
                    problem.deep_hint = False
            elif not self._by_levels(self.LEVELS):
                self._full()
                problem.deep_hint = True
            self.losing_list = np.flatnonzero(self.losing).tolist()
        problem.reached_hint = self.reachable_pairs
        #: traps by Python (whichever backend built the chain) while the losing part is small
        self.python_traps = problem.python_chain and len(self.losing_list) <= PYTHON_TRAP_PAIRS

    # -- the Python backend (small products) ---------------------------------------------------
    def _python(self) -> None:
        """Forward search, backward search from the targets, all over lists and dicts."""
        p, mu, root, val = self.problem, self.problem.mu, self.root, self.val
        groups = p.py_groups()
        nx: list[list[int]] = [[i for i, v in enumerate(row) if val[v]] for row in p.py_urows()] if mu > 1 else []
        pred = [-1] * (root + 1)
        adj: dict[int, list[int]] = {}
        frontier = sorted(set(p.initial_list))
        radj: dict[int, list[int]] = {}  # reversed edges, for the backward search
        for q in frontier:
            pred[q] = root
            radj[q] = []
        levels = [frontier]
        while frontier:
            new: list[int] = []
            for q in frontier:
                if mu == 1:
                    out = [d for xv, succ, _ in groups[0][q] if val[xv] for d in succ]
                else:
                    s, m = divmod(q, mu)
                    out = [tb + m2 for xv, succ, _ in groups[m][s] if val[xv] for tb, k in succ for m2 in nx[k]]
                adj[q] = out
                for d in out:
                    if pred[d] < 0:
                        pred[d] = q
                        new.append(d)
                        radj[d] = [q]
                    else:
                        radj[d].append(q)
            if new:
                new.sort()
                levels.append(new)
            frontier = new
        if len(levels) > self.LEVELS:  # the whole product's breadth-first tree (see the class text)
            pred = [-1] * (root + 1)
            order = list(levels[0])
            for q in order:
                pred[q] = root
            for q in order:  # grows while it is read: the queue
                out = adj[q]
                for d in (sorted(set(out)) if len(out) > 1 else out):
                    if pred[d] < 0:
                        pred[d] = q
                        order.append(d)
        else:
            order = [q for level in levels for q in level]
        self.pred, self.order, self.adj = pred, order, adj
        # backward from the reached target pairs
        target = p.target_list
        good = [False] * (root + 1)
        stack = [q for q in order if target[q // mu]]
        for q in stack:
            good[q] = True
        while stack:
            for r in radj[stack.pop()]:
                if not good[r]:
                    good[r] = True
                    stack.append(r)
        self.losing_list = sorted(q for q in order if not good[q])
        self.wins = not self.losing_list

    def _candidates_python(self, look: int) -> tuple[list[tuple[int, str, list[int]]], dict[int, int]]:
        """The reachable losing-state pairs and the bottom SCCs of the rest of the losing part
        (iterative Tarjan), with their ranks (places in the search order)."""
        p, mu = self.problem, self.problem.mu
        if self.python:
            adj = self.adj
            rank = {q: i for i, q in enumerate(self.order)}
        else:
            adj = {q: [] for q in self.losing_list}
            on = self.losing[self.src]
            for a, b in zip(self.src[on].tolist(), self.dst[on].tolist()):
                adj[a].append(b)
            rank_of = np.zeros(self.root + 1, dtype=np.int64)
            rank_of[self.order] = np.arange(len(self.order))
            rank = dict(zip(self.losing_list, rank_of[self.losing_list].tolist()))
        at_ls = p.losing_state_list
        found: list[tuple[int, str, list[int]]] = []
        inner: list[int] = []
        for q in self.losing_list:
            if at_ls[q // mu]:
                found.append((rank[q], LOSING_STATE, [q]))
            else:
                inner.append(q)
        # the successors of a losing pair are losing: inside the losing part, those not at a losing state
        succ = {q: [d for d in adj[q] if not at_ls[d // mu]] for q in inner}
        index: dict[int, int] = {}
        low: dict[int, int] = {}
        comp: dict[int, int] = {}
        comps: list[list[int]] = []
        stack: list[int] = []
        counter = 0
        for v0 in inner:
            if v0 in index:
                continue
            index[v0] = low[v0] = counter
            counter += 1
            stack.append(v0)
            work = [(v0, iter(succ[v0]))]
            while work:
                v, it = work[-1]
                for w in it:
                    if w not in index:
                        index[w] = low[w] = counter
                        counter += 1
                        stack.append(w)
                        work.append((w, iter(succ[w])))
                        break
                    if w not in comp and index[w] < low[v]:  # w on the stack
                        low[v] = index[w]
                else:
                    work.pop()
                    if work:
                        u = work[-1][0]
                        if low[v] < low[u]:
                            low[u] = low[v]
                    if low[v] == index[v]:
                        c = len(comps)
                        members: list[int] = []
                        while True:
                            w = stack.pop()
                            comp[w] = c
                            members.append(w)
                            if w == v:
                                break
                        comps.append(members)
        for c, members in enumerate(comps):
            if all(comp[d] == c for v in members for d in succ[v]):
                members.sort()
                found.append((min(rank[v] for v in members), CLOSED, members))
        found.sort(key=lambda f: f[0])  # ranks differ (the sets are disjoint)
        return found[:look], rank

    def _escape_python(self, nodes: Sequence[int]) -> list[int]:
        p, mu, val = self.problem, self.problem.mu, self.val
        groups = p.py_groups()
        inside = set(nodes)
        lits: set[int] = set()
        for q in nodes:
            s, m = divmod(q, mu)
            for xv, _, live in groups[m][s]:
                if mu == 1:
                    if val[xv]:
                        assert all(t in inside for t in live), "a trap is not closed under its strategy"
                    elif any(t not in inside for t in live):
                        lits.add(xv)
                elif val[xv]:
                    for tb, urow in live:
                        for m2, v in enumerate(urow):
                            if not val[v] and tb + m2 not in inside:
                                lits.add(v)
                elif any(tb + m2 not in inside for tb, _ in live for m2 in range(mu)):
                    lits.add(xv)
        return sorted(v for v in lits if v > 0)

    # -- the numpy backend (big products) ------------------------------------------------------
    def _by_levels(self, max_levels: int) -> bool:
        """The forward search level by level, building only the reached pairs' edges; False (and
        nothing set) when it needs more than ``max_levels`` levels."""
        problem, X, U = self.problem, self.X, self.U
        p, mu = problem, problem.mu
        root = p.num_states * mu
        self.root = root
        # forward: a breadth-first search level by level over the pairs the strategy reaches (only
        # their edges are built: under a poor strategy that is a sliver of the product)
        pred = np.full(root + 1, -1, dtype=np.int64)
        frontier = np.unique(p.initial_pairs)
        pred[frontier] = root
        levels, srcs, dsts = [frontier], [], []
        while frontier.size:
            s, m = frontier // mu, frontier % mu
            lo = p.eptr[s]
            count = p.eptr[s + 1] - lo
            total = int(count.sum())
            if not total:
                break
            which = np.repeat(np.arange(len(frontier)), count)
            e = lo[which] + (np.arange(total) - np.repeat(np.cumsum(count) - count, count))
            mm = m[which]
            played = X[mm, p.e_zs[e], p.e_a[e]]
            e, mm, src = e[played], mm[played], frontier[which[played]]
            if U is None:
                dst = p.e_t[e] * mu
            else:
                rows, nxt = np.nonzero(U[mm, p.e_zt[e], p.e_a[e], :])
                src, dst = src[rows], p.e_t[e[rows]] * mu + nxt
            srcs.append(src)
            dsts.append(dst)
            fresh = pred[dst] < 0
            new, first = np.unique(dst[fresh], return_index=True)
            pred[new] = src[fresh][first]
            frontier = new
            if new.size:
                levels.append(new)
                if len(levels) > max_levels:
                    return False
        self.pred = pred
        self.order = np.concatenate(levels)
        src = np.concatenate(srcs) if srcs else np.zeros(0, np.int64)
        dst = np.concatenate(dsts) if dsts else np.zeros(0, np.int64)
        self.src, self.dst = src, dst
        reach = np.zeros(root + 1, dtype=bool)
        reach[self.order] = True
        # backward from the reachable target pairs, on the reachable part (numbered compactly)
        nodes = self.order
        self._backward(nodes, src, dst, reach)
        return True

    def _backward(self, nodes: np.ndarray, src: np.ndarray, dst: np.ndarray, reach: np.ndarray) -> None:
        """``losing`` and ``wins`` from the reached ``nodes`` and their edges ``src -> dst``."""
        p, mu, root = self.problem, self.problem.mu, self.root
        local = np.full(root + 1, -1, dtype=np.int64)
        local[nodes] = np.arange(len(nodes))
        size = len(nodes) + 1
        tp = np.flatnonzero(p.is_target[nodes // mu])
        bwd = csr_matrix((np.ones(len(src) + len(tp)),
                          (np.concatenate([local[dst], np.full(len(tp), size - 1)]),
                           np.concatenate([local[src], tp]))), shape=(size, size))
        good_local = breadth_first_order(bwd, size - 1, directed=True, return_predecessors=False)
        good = np.zeros(root + 1, dtype=bool)
        good[nodes[good_local[good_local < size - 1]]] = True
        self.reach = reach
        self.losing = reach & ~good
        self.wins = not self.losing.any()

    def _full(self) -> None:
        """The whole product under the strategy at once (numpy), searched by scipy."""
        problem, X, U = self.problem, self.X, self.U
        p, mu = problem, problem.mu
        n_nodes = p.num_states * mu
        root = n_nodes
        self.root = root
        src_parts, dst_parts = [], []
        for m in range(mu):
            idx = np.flatnonzero(X[m].reshape(-1)[p.e_xkey])
            if U is None:
                src_parts.append(p.e_s[idx] * mu + m)
                dst_parts.append(p.e_t[idx] * mu)
                continue
            rows, nxt = np.nonzero(U[m].reshape(-1, mu)[p.e_ukey[idx]])
            src_parts.append(p.e_s[idx[rows]] * mu + m)
            dst_parts.append(p.e_t[idx[rows]] * mu + nxt)
        src = np.concatenate(src_parts) if src_parts else np.zeros(0, np.int64)
        dst = np.concatenate(dst_parts) if dst_parts else np.zeros(0, np.int64)
        self.src, self.dst = src, dst
        init = p.initial_pairs
        size = n_nodes + 1
        fwd = csr_matrix((np.ones(len(src) + len(init)),  # float64: what csgraph converts to anyway
                          (np.concatenate([src, np.full(len(init), root)]), np.concatenate([dst, init]))),
                         shape=(size, size))
        order, pred = breadth_first_order(fwd, root, directed=True, return_predecessors=True)
        self.order, self.pred = order, pred
        reach = np.zeros(size, dtype=bool)
        reach[order] = True
        reach[root] = False
        on = reach[src]  # the backward search needs only the reached pairs' edges
        self.src, self.dst = src[on], dst[on]
        self._backward(order[order != root], self.src, self.dst, reach)

    def _depth(self) -> int:
        """The longest shortest path from an initial pair in the whole product's tree, up to
        :attr:`LEVELS` (the last pair in breadth-first order is a farthest one)."""
        node, steps = int(self.order[-1]), 0
        while node != self.root and self.pred[node] != self.root and steps < self.LEVELS:
            node = int(self.pred[node])
            steps += 1
        return steps

    def _candidates_numpy(self, look: int) -> tuple[list[tuple[int, str, np.ndarray]], np.ndarray]:
        """As :meth:`_candidates_python`, vectorised (scipy's strongly connected components)."""
        p, mu = self.problem, self.problem.mu
        rank = np.full(self.root + 1, np.iinfo(np.int64).max, dtype=np.int64)
        rank[self.order] = np.arange(len(self.order))
        lose = np.flatnonzero(self.losing)
        at_losing_state = p.losing_state[lose // mu]
        found: list[tuple[int, str, np.ndarray]] = []  # (rank of the entry pair, kind, pairs)
        at_l = lose[at_losing_state]
        for q in at_l[np.argsort(rank[at_l], kind="stable")[:look]]:
            found.append((int(rank[q]), LOSING_STATE, np.array([q])))
        inner = lose[~at_losing_state]
        if len(inner):
            local = np.full(self.root + 1, -1, dtype=np.int64)
            local[inner] = np.arange(len(inner))
            on = (local[self.src] >= 0) & (local[self.dst] >= 0)
            ls, ld = local[self.src[on]], local[self.dst[on]]
            graph = csr_matrix((np.ones(len(ls), dtype=np.int8), (ls, ld)), shape=(len(inner), len(inner)))
            ncomp, comp = connected_components(graph, directed=True, connection="strong")
            leaves = np.zeros(ncomp, dtype=bool)
            leaves[comp[ls][comp[ls] != comp[ld]]] = True
            nearest = np.full(ncomp, np.iinfo(np.int64).max, dtype=np.int64)
            np.minimum.at(nearest, comp, rank[inner])
            bottoms = np.flatnonzero(~leaves)
            bottoms = bottoms[np.argsort(nearest[bottoms], kind="stable")[:look]]
            members = np.argsort(comp, kind="stable")
            bounds = np.searchsorted(comp[members], np.arange(ncomp + 1))
            for c in bottoms:
                nodes = inner[members[bounds[c]:bounds[c + 1]]]
                found.append((int(nearest[c]), CLOSED, nodes))
        found.sort(key=lambda f: f[0])  # ranks differ (the sets are disjoint)
        return found[:look], rank

    def _escape_numpy(self, nodes: Sequence[int]) -> list[int]:
        p, mu, X, U = self.problem, self.problem.mu, self.X, self.U
        nodes = np.asarray(nodes, dtype=np.int64)
        inside = np.zeros(self.root + 1, dtype=bool)
        inside[nodes] = True
        s, m = nodes // mu, nodes % mu
        lo, hi = p.eptr[s], p.eptr[s + 1]
        count = hi - lo
        if not count.sum():
            return []
        which = np.repeat(np.arange(len(nodes)), count)
        offsets = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        e = lo[which] + offsets
        mm = m[which]
        a, t, zs, zt = p.e_a[e], p.e_t[e], p.e_zs[e], p.e_zt[e]
        live = ~p.losing_state[t]
        played = X[mm, zs, a]
        outside = np.stack([~inside[t * mu + m2] for m2 in range(mu)], axis=1)  # (edges, mu)
        lits: list[np.ndarray] = []
        unplayed = live & ~played & outside.any(axis=1)
        lits.append(p.x_full[mm[unplayed], zs[unplayed], a[unplayed]])
        if U is not None:
            for m2 in range(mu):
                on = live & played & outside[:, m2] & ~U[mm, zt, a, m2]
                lits.append(p.u_id[mm[on], zt[on], a[on], m2])
        else:
            assert not (live & played & outside[:, 0]).any(), "a trap is not closed under its strategy"
        out = np.unique(np.concatenate(lits))
        return [int(v) for v in out if v > 0]

    # -- both ----------------------------------------------------------------------------------
    @property
    def reachable_pairs(self) -> int:
        return len(self.order) if self.python else int(self.reach.sum())

    def traps(self, max_traps: int = 16) -> list[Trap]:
        """Up to ``max_traps`` refutations, nearest to the initial pairs first: every reachable
        losing-state pair, and every bottom SCC of the losing part (losing-state pairs removed).
        Each clause is falsified by this chain's strategy and by every strategy that keeps the
        set closed and reachable (docs/encodings.md, "traps")."""
        if self.wins:
            return []
        mu = self.problem.mu
        look = 4 * max_traps  # traps may repeat a clause: look a little further than max_traps
        found, rank = self._candidates_python(look) if self.python_traps else self._candidates_numpy(look)
        out: list[Trap] = []
        seen: set[tuple[int, ...]] = set()
        for _, kind, nodes in found:
            if len(out) >= max_traps:
                break
            entry = int(min(nodes, key=rank.__getitem__)) if self.python_traps else int(nodes[np.argmin(rank[nodes])])
            path = self.path_literals(entry)
            if kind == LOSING_STATE and mu > 1 and path:
                # the last update need not be kept: after the last action the play reaches the
                # losing state with whichever memory state the (nonempty) update picks
                path = path[:-1]
            escape = self.escape_literals(nodes) if kind == CLOSED else []
            clause = sorted(set(escape) | set(path), key=abs)
            key = tuple(clause)
            if key in seen:
                continue
            seen.add(key)
            steps = len(self._paths[entry]) // (1 if self.problem.u_id is None else 2)  # = path_length(entry)
            pairs = tuple(nodes.tolist() if isinstance(nodes, np.ndarray) else nodes)
            out.append(Trap(clause, kind, len(nodes), steps, pairs))
        return out

    def path_length(self, node: int) -> int:
        steps = 0
        while self.pred[node] != self.root:
            node = int(self.pred[node])
            steps += 1
        return steps

    def path_literals(self, node: int) -> list[int]:
        """¬x and ¬u of the choices along the search tree's (shortest) path from an initial pair.

        Pure Python over lists (a path is short; numpy per step costs more than the step), with
        the literals of every pair on a path kept for the other traps of this chain."""
        p, mu, val = self.problem, self.problem.mu, self.val
        e_t, e_a, e_zs, e_zt, eptr = p.lists()
        x_full, u_id = p.x_list(), p.u_list()
        pred, root, cache = self.pred, self.root, self._paths
        walk: list[int] = []
        while node not in cache:
            prev = int(pred[node])
            if prev == root or prev < 0:
                cache[node] = ()
                break
            walk.append(node)
            node = prev
        for node in reversed(walk):
            prev = int(pred[node])
            (s, m), (t, m2) = divmod(prev, mu), divmod(node, mu)
            for e in range(eptr[s], eptr[s + 1]):
                if e_t[e] == t and val[x_full[m][e_zs[e]][e_a[e]]] and (
                        u_id is None or val[u_id[m][e_zt[e]][e_a[e]][m2]]):
                    break
            else:  # pragma: no cover - the search's edge exists, so some played action takes it
                raise AssertionError("a path step without a played edge")
            step = (-x_full[m][e_zs[e]][e_a[e]],) if u_id is None else \
                (-x_full[m][e_zs[e]][e_a[e]], -u_id[m][e_zt[e]][e_a[e]][m2])
            cache[node] = cache[prev] + step
        return list(cache[walk[0]] if walk else cache[node])

    def escape_literals(self, nodes: Sequence[int]) -> list[int]:
        """The choices the strategy did not make by which a play could leave ``nodes`` (a closed
        set) other than into a losing state: unplayed actions with a successor pair outside the
        set (under some update), unchosen updates of played actions to a pair outside it."""
        return self._escape_python(nodes) if self.python_traps else self._escape_numpy(nodes)


class TrapProblem:
    """The strategy variables of one (model, class), the base clauses, and the static chain data.

    ``base_clauses``: every action key plays a nonempty set of actions (exactly one if
    deterministic), every update key a nonempty set of memory successors (exactly one if
    deterministic), symmetry breaking over the memory states m1.. (``symmetry``), and one unit
    ¬x[m0, O(s), a] per initial state s and action a with a successor outside W.
    """

    def __init__(self, pomdp: Pomdp, cls: StrategyClass, symmetry: bool = True) -> None:
        self.pomdp, self.cls, self.mu = pomdp, cls, cls.memory
        n, nz, na, mu = pomdp.num_states, pomdp.num_obs, pomdp.num_actions, cls.memory
        self.num_states = n
        reach = np.array(reachable_states(pomdp), dtype=bool)
        win = np.array(mdp_winning_region(pomdp, reach.tolist()), dtype=bool)
        is_target = np.zeros(n, dtype=bool)
        is_target[list(pomdp.targets)] = True
        self.is_target = is_target
        #: reachable non-target states outside W (avoid states among them): absorbing and losing
        self.losing_state = reach & ~win & ~is_target
        live = reach & win & ~is_target
        s_e, a_e, t_e = pomdp.trans.edges()
        on = live[s_e]
        self.e_s, self.e_a, self.e_t = s_e[on], a_e[on], t_e[on]
        obs = np.array(pomdp.obs, dtype=np.int64)
        self.e_zs, self.e_zt = obs[self.e_s], obs[self.e_t]
        self.eptr = np.searchsorted(self.e_s, np.arange(n + 1)).astype(np.int64)
        #: flat indices of each edge's action key (observation, action) and update key (z', action)
        self.e_xkey = self.e_zs * pomdp.num_actions + self.e_a
        self.e_ukey = self.e_zt * pomdp.num_actions + self.e_a
        init = np.array(pomdp.initial_support(), dtype=np.int64)
        self.initial_pairs = init * mu
        self.target_pairs = (np.flatnonzero(is_target)[:, None] * mu + np.arange(mu)[None, :]).reshape(-1)

        top = 0
        obs_enabled = pomdp.obs_enabled()
        self.x_full = np.zeros((mu, nz, na), dtype=np.int64)
        self.action_keys: list[tuple[int, int | None, list[int]]] = []
        if cls.paper_controller:
            for m in range(mu):
                ids = list(range(top + 1, top + 1 + na))
                top += na
                self.x_full[m, :, :] = np.array(ids)[None, :]
                self.action_keys.append((m, None, ids))
        else:
            live_obs = sorted(set(obs[live].tolist()))
            for m in range(mu):
                for z in live_obs:
                    acts = obs_enabled[z]
                    if not acts:
                        continue
                    ids = list(range(top + 1, top + 1 + len(acts)))
                    top += len(acts)
                    self.x_full[m, z, list(acts)] = ids
                    self.action_keys.append((m, z, ids))
        self.u_id: np.ndarray | None = None
        self.update_keys: list[tuple[int, int]] = []
        if mu > 1:
            self.u_id = np.zeros((mu, nz, na, mu), dtype=np.int64)
            if len(self.e_s):
                keys = np.unique(np.stack([self.e_zt, self.e_a], axis=1), axis=0)
                self.update_keys = [(int(z), int(a)) for z, a in keys]
            for m in range(mu):
                for z, a in self.update_keys:
                    self.u_id[m, z, a, :] = np.arange(top + 1, top + 1 + mu)
                    top += mu
        self.num_strategy_vars = top
        self.used_id: dict[int, int] = {}
        if mu >= 3 and symmetry and self.update_keys:
            for i in range(1, mu - 1):
                top += 1
                self.used_id[i] = top
        self.num_vars = top
        self._edge_lists: tuple | None = None
        self._x_list: list | None = None
        self._u_list: list | None = None
        #: chains by the Python backend (see :class:`Chain`) while the product has at most
        #: :data:`PYTHON_CHAIN_EDGES` edges (μ² edges per model edge; μ = 1: one)
        self.python_chain = len(self.e_s) * mu * mu <= PYTHON_CHAIN_EDGES
        self.initial_list: list[int] = self.initial_pairs.tolist()
        self.target_list: list[bool] = is_target.tolist()
        self.losing_state_list: list[bool] = self.losing_state.tolist()
        #: the last chain's reachable pairs (which backend builds the next chain; both give the same)
        self.reached_hint = 0
        #: the last numpy-built chain needed more than Chain.LEVELS levels (the next one tries the whole product first)
        self.deep_hint = False
        self._py_groups: list | None = None
        self._py_urows: list | None = None
        self.base_clauses = self._base_clauses()

    def _base_clauses(self) -> list[list[int]]:
        det = self.cls.deterministic
        rows: list[list[int]] = []

        def one_of(ids: Sequence[int]) -> None:
            rows.append(list(ids))
            if det:
                rows.extend([-ids[i], -ids[j]] for i in range(len(ids)) for j in range(i + 1, len(ids)))

        for _, _, ids in self.action_keys:
            one_of(ids)
        u = self.u_id
        if u is not None:
            for m in range(self.mu):
                for z, a in self.update_keys:
                    one_of([int(v) for v in u[m, z, a, :]])
            # m_i may be an update target only if m_{i-1} is one (m1.. are interchangeable: rename
            # the used ones first; m0 is fixed as the initial memory)
            for i in range(2, self.mu):
                if i - 1 not in self.used_id:
                    break
                for m in range(self.mu):
                    for z, a in self.update_keys:
                        rows.append([-int(u[m, z, a, i]), self.used_id[i - 1]])
                rows.append([-self.used_id[i - 1]] + [int(u[m, z, a, i - 1]) for m in range(self.mu)
                                                      for z, a in self.update_keys])
        # an initial state s (memory m0) playing a with a successor outside W loses at once
        units = set()
        for s in self.pomdp.initial_support():
            lo, hi = int(self.eptr[s]), int(self.eptr[s + 1])
            bad = self.losing_state[self.e_t[lo:hi]]
            for e in lo + np.flatnonzero(bad):
                units.add(-int(self.x_full[0, self.e_zs[e], self.e_a[e]]))
        rows.extend([lit] for lit in sorted(units, key=abs))
        if any(self.losing_state[s] for s in self.pomdp.initial_support()):
            rows.append([])  # an initial state outside W: no strategy of any class
        return rows

    def lists(self) -> tuple[list[int], list[int], list[int], list[int], list[int]]:
        """The edge arrays as Python lists (successor, action, observations, state pointers), once."""
        if self._edge_lists is None:
            self._edge_lists = (self.e_t.tolist(), self.e_a.tolist(), self.e_zs.tolist(), self.e_zt.tolist(),
                                self.eptr.tolist())
        return self._edge_lists

    def x_list(self) -> list:
        if self._x_list is None:
            self._x_list = self.x_full.tolist()
        return self._x_list

    def u_list(self) -> list | None:
        if self._u_list is None and self.u_id is not None:
            self._u_list = self.u_id.tolist()
        return self._u_list

    def py_groups(self) -> list[list[list[tuple[int, list, list]]]]:
        """The product's edges for the Python backend, once: ``[m][s]`` -> per action a of s (in
        the order of s's first edge with a), ``(x variable, successors, live successors)``; a
        successor is the state t (μ = 1) or ``(t * μ, update key)`` (the index of
        :meth:`py_urows`' row), a live one t or ``(t * μ, the μ update variables)``, live: t is
        not a losing state."""
        if self._py_groups is None:
            mu = self.mu
            e_t, e_a, e_zs, e_zt, eptr = self.lists()
            x_full, u_id, losing = self.x_list(), self.u_list(), self.losing_state_list
            ukey = {key: j for j, key in enumerate(self.update_keys)}
            nuk = len(self.update_keys)
            groups: list = []
            for m in range(mu):
                per_state: list = []
                for s in range(self.num_states):
                    by_action: dict[int, tuple[int, list, list]] = {}
                    for e in range(eptr[s], eptr[s + 1]):
                        a, t = e_a[e], e_t[e]
                        if a not in by_action:
                            by_action[a] = (x_full[m][e_zs[e]][a], [], [])
                        _, succ, live = by_action[a]
                        if u_id is None:
                            succ.append(t)
                            if not losing[t]:
                                live.append(t)
                        else:
                            succ.append((t * mu, m * nuk + ukey[(e_zt[e], a)]))
                            if not losing[t]:
                                live.append((t * mu, u_id[m][e_zt[e]][a]))
                    per_state.append(list(by_action.values()))
                groups.append(per_state)
            self._py_groups = groups
        return self._py_groups

    def py_urows(self) -> list[list[int]]:
        """The update variables by update key (memory m, z', a) for the Python backend: row
        ``m * len(update_keys) + j`` holds u[m, z', a, m'] for m' = 0..μ-1."""
        if self._py_urows is None:
            u_id = self.u_list()
            self._py_urows = [] if u_id is None else [u_id[m][z][a] for m in range(self.mu)
                                                      for z, a in self.update_keys]
        return self._py_urows

    def guided_phases(self) -> list[int]:
        """A first guess for the solver (search order only, never a clause): at each observation of
        the obs controller, the action that is *safe* (no successor outside W) at all of the
        observation's live states and gets closest to the targets, true; the others false.

        Distances are graph distances to the targets inside W (:func:`pomsat.compiler.preprocess.distances`).
        The paper controller's memory-only keys get no guess (empty list)."""
        if self.cls.paper_controller or not len(self.e_s):
            return []
        from pomsat.compiler.preprocess import distances  # noqa: PLC0415

        win = (~self.losing_state) & np.isin(np.arange(self.num_states), np.unique(np.concatenate(
            [self.e_s, self.e_t])))
        dist = np.array(distances(self.pomdp, (win | self.is_target).tolist()), dtype=np.float64)
        dist[self.losing_state] = np.inf
        nz, na = self.pomdp.num_obs, self.pomdp.num_actions
        # per choice (state, action): unsafe if a successor is losing, else its best successor's distance
        key = self.e_s * na + self.e_a
        worst = np.zeros(self.num_states * na, dtype=bool)
        np.logical_or.at(worst, key, self.losing_state[self.e_t])
        best = np.full(self.num_states * na, np.inf)
        np.minimum.at(best, key, dist[self.e_t])
        score = np.where(worst, np.inf, best)
        obs = np.array(self.pomdp.obs, dtype=np.int64)
        # per (observation, action): unsafe anywhere = inf, else the mean best distance over its states
        choice_s, choice_a = np.unique(key) // na, np.unique(key) % na
        zkey = obs[choice_s] * na + choice_a
        sc = score[np.unique(key)]
        total = np.zeros(nz * na)
        np.add.at(total, zkey, np.where(np.isinf(sc), 1e9, sc))
        count = np.bincount(zkey, minlength=nz * na)
        table = np.where(count > 0, total / np.maximum(count, 1), np.inf).reshape(nz, na)
        phases: list[int] = []
        for m, z, ids in self.action_keys:
            assert z is not None
            acts = [int(np.argwhere(self.x_full[m, z] == v)[0][0]) for v in ids]
            pick = min(acts, key=lambda a: table[z, a])
            phases.extend(v if a == pick else -v for v, a in zip(ids, acts))
        return phases

    # -- from a model --------------------------------------------------------------------------
    def assignment(self, literals: Iterable[int]) -> np.ndarray:
        """The truth table (index = variable id, 0 unused) of a model's literals."""
        value = np.zeros(self.num_vars + 1, dtype=bool)
        lits = np.array(literals if isinstance(literals, (list, tuple, np.ndarray)) else list(literals),
                        dtype=np.int64).reshape(-1)
        pos = lits[(lits > 0) & (lits <= self.num_vars)]
        value[pos] = True
        return value

    def sigma(self, value: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """The strategy's choices as boolean arrays X[m, z, a] and U[m, z', a, m'] (or None)."""
        X = value[self.x_full] & (self.x_full > 0)
        U = None
        if self.u_id is not None:
            U = value[self.u_id] & (self.u_id > 0)
        return X, U

    def chain(self, value: np.ndarray) -> Chain:
        """The product chain of the strategy ``value`` (a truth table, :meth:`assignment`)."""
        return Chain(self, value)

    def strategy(self, value: np.ndarray) -> Strategy:
        """The :class:`Strategy` of a model (checked by the independent verifier afterwards)."""
        X, U = self.sigma(value)
        pomdp, mu = self.pomdp, self.mu
        actions: dict[tuple[int, int], frozenset[int]] = {}
        for m, z, _ in self.action_keys:
            if z is None:
                aset = frozenset(int(a) for a in np.flatnonzero(X[m, 0, :]))
                for zz in range(pomdp.num_obs):
                    actions[(m, zz)] = aset
            else:
                actions[(m, z)] = frozenset(int(a) for a in np.flatnonzero(X[m, z, :]))
        update: dict[tuple[int, int, int], frozenset[int]] = {}
        if U is not None:
            for m in range(mu):
                for z, a in self.update_keys:
                    nxt = frozenset(int(v) for v in np.flatnonzero(U[m, z, a, :]))
                    if nxt:
                        update[(m, z, a)] = nxt
        return Strategy(self.cls, actions, update, initial_memory=0)

    def strategy_literals(self, strategy: Strategy) -> list[int]:
        """The literals of the strategy variables that write ``strategy`` (for tests: does a learned
        clause exclude a winning strategy?). Keys the problem has no variables for are ignored."""
        lits: list[int] = []
        for m, z, ids in self.action_keys:
            if z is None:  # the paper controller: the set of any observation (all are equal)
                played = next((strategy.act(m, zz) for zz in range(self.pomdp.num_obs) if strategy.act(m, zz)),
                              frozenset())
            else:
                played = strategy.act(m, z)
            for v in ids:
                a = int(np.argwhere(self.x_full[m] == v)[0][1])
                lits.append(v if a in played else -v)
        if self.u_id is not None:
            for m in range(self.mu):
                for z, a in self.update_keys:
                    nxt = strategy.next_memory(m, z, a)
                    lits.extend(int(v) if i in nxt else -int(v) for i, v in enumerate(self.u_id[m, z, a, :]))
        return lits


def clauses_satisfied(clauses: Sequence[Sequence[int]], value: np.ndarray) -> int | None:
    """The index of the first clause ``value`` (a truth table) falsifies, or None.

    >>> clauses_satisfied([[1, -2], [2]], np.array([False, True, True]))
    >>> clauses_satisfied([[1, -2], [-1]], np.array([False, True, True]))
    1
    """
    if not clauses:
        return None
    lens = np.fromiter((len(c) for c in clauses), dtype=np.int64, count=len(clauses))
    if (lens == 0).any():
        return int(np.flatnonzero(lens == 0)[0])
    flat = np.fromiter((lit for c in clauses for lit in c), dtype=np.int64, count=int(lens.sum()))
    var = np.abs(flat)
    truth = np.where(var < len(value), value[np.minimum(var, len(value) - 1)], False)
    sat = np.where(flat > 0, truth, ~truth)
    starts = np.concatenate([[0], np.cumsum(lens)[:-1]])
    ok = np.logical_or.reduceat(sat, starts)
    bad = np.flatnonzero(~ok)
    return int(bad[0]) if len(bad) else None


def dimacs_text(num_vars: int, clauses: Sequence[Sequence[int]], comments: Sequence[str] = ()) -> str:
    """The clauses as a DIMACS CNF (the final instance a ``traps`` run proved UNSAT, for DRAT).

    >>> print(dimacs_text(2, [[1, -2], []]), end="")
    p cnf 2 2
    1 -2 0
    0
    """
    lines = [f"c {c}" for c in comments] + [f"p cnf {num_vars} {len(clauses)}"]
    lines += [" ".join(map(str, c)) + (" 0" if c else "0") for c in clauses]
    return "\n".join(lines) + "\n"
