"""A solver's model back into a strategy, by arithmetic on the symbol map's families.

Reads only the A and M families; all other variables are the encoding's business. The result is
checked afterwards by :mod:`pomsat.compiler.strategy.verify`, which shares no code with the encoders.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np

from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy.classes import Strategy
from pomsat.compiler.symbols import SymbolMap


def truth_table(true_literals: Iterable[int], num_vars: int) -> np.ndarray:
    """Boolean array indexed by variable id (index 0 unused) from a list of literals."""
    if isinstance(true_literals, np.ndarray):
        lits = true_literals[(true_literals > 0) & (true_literals <= num_vars)]
    else:
        lits = np.fromiter((x for x in true_literals if 0 < x <= num_vars), dtype=np.int64)
    table = np.zeros(num_vars + 1, dtype=bool)
    table[lits] = True
    return table


def _size(shape: list[int]) -> int:
    out = 1
    for n in shape:
        out *= n
    return out


def decode(symmap: SymbolMap, pomdp: Pomdp, true_literals: Iterable[int]) -> Strategy:
    cls = symmap.cls
    # families may reserve ids beyond the header's V (ids no clause uses): size the table to cover them
    top = max([symmap.num_vars] + [f["base"] + max(0, _size(f["shape"])) - 1 for f in symmap.data["families"]])
    value = truth_table(true_literals, top)
    fam_a = symmap.family("A")
    if fam_a is None:
        raise ValueError("symbol map has no A family")
    actions: dict[tuple[int, int], frozenset[int]] = {}
    obs_enabled = pomdp.obs_enabled()
    if fam_a.axes[0] == "state":  # the paper's memoryless encoding: per-state variables
        for s in range(pomdp.num_states):
            z = pomdp.obs[s]
            if pomdp.trans[s] and (0, z) not in actions:
                actions[(0, z)] = frozenset(a for a in pomdp.enabled(s) if value[fam_a.id(s, a)])
    elif fam_a.axes == ("memory", "action"):  # paper controller: same set at every observation
        for m in range(cls.memory):
            aset = frozenset(a for a in range(pomdp.num_actions) if value[fam_a.id(m, a)])
            for z in range(pomdp.num_obs):
                actions[(m, z)] = aset
    else:
        for m in range(cls.memory):
            for z, acts in enumerate(obs_enabled):
                if acts:
                    actions[(m, z)] = frozenset(a for a in acts if value[fam_a.id(m, z, a)])
    update: dict[tuple[int, int, int], frozenset[int]] = {}
    fam_m = symmap.family("M")
    if fam_m is not None and cls.memory > 1:
        mu = cls.memory
        # only the keys the clauses define: a key no clause mentions can hold anything (kissat
        # sets such variables true), which would give a deterministic strategy two successors
        keys = symmap.update_keys
        if keys is None:
            keys = [(z, a) for z in range(pomdp.num_obs) for a in range(pomdp.num_actions)]
        for m in range(mu):
            for z, a in keys:
                nxt = frozenset(m2 for m2 in range(mu) if value[fam_m.id(m, z, a, m2)])
                if nxt:
                    update[(m, z, a)] = nxt
    return Strategy(cls=cls, actions=actions, update=update, initial_memory=0)
