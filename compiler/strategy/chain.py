"""The Markov chain a strategy induces on a model, for other tools to check (``--export-chain``).

pomsat's verifier (:mod:`pomsat.compiler.strategy.verify`) is independent of the encoders; this module gives a
third, independent check to the field's anchor tool: the product of the POMDP and the
finite-state controller, written as a DTMC in Storm's DRN, on which Storm computes
``P=? [F "goal"]`` itself. The strategy is in support form, so the chain plays the actions of
``act(m, z)`` uniformly and moves to the memory states of ``next_memory(m, z', a)`` uniformly:
any distribution with these supports has the same almost-sure behaviour, and this one is exact.

States of the chain are the (state, memory) pairs reachable from the initial distribution
(targets and avoid states absorbing, as in pomsat's semantics), plus, where needed:

* an extra initial state when the initial distribution has more than one state (DRN has
  initial states, not distributions), leading to the pairs ``(s, m0)`` with the initial
  probabilities;
* one sink labelled ``undefined`` that receives the mass the strategy leaves undefined (a pair
  that plays no enabled action, a successor whose memory update is empty) -- losing, as in the
  verifier.

* one unreachable state labelled ``goal`` when no target pair is reachable (Storm knows a DRN
  label only from a state that carries it, and ``P=? [F "goal"]`` must still be 0 then).

Labels: ``init``; ``goal`` on target pairs; ``avoid`` on avoid pairs; ``undefined`` on the sink.
With a Büchi or co-Büchi objective (``pomdp.acceptance``, one set) targets are none and ``goal``
marks the pairs of the set (minus avoid pairs), and the property is ``P=? [GF "goal"]`` or
``P=? [FG "goal"]`` (:attr:`Chain.operator`).
"""

from __future__ import annotations

import os
from collections import deque
from dataclasses import dataclass
from fractions import Fraction
from typing import IO

from pomsat.compiler.model import Pomdp, Prob
from pomsat.compiler.strategy.classes import Strategy


@dataclass(frozen=True)
class Chain:
    """A finite DTMC: ``rows[i]`` the successors of state ``i`` with probabilities (summing to 1)."""

    names: tuple[str, ...]
    rows: tuple[tuple[tuple[int, Prob], ...], ...]
    initial: int
    labels: dict[str, frozenset[int]]
    #: the path operator of the property Storm checks on ``goal``: F (reachability), GF, FG
    operator: str = "F"

    @property
    def num_states(self) -> int:
        return len(self.names)


def _add(row: dict[int, Prob], t: int, p: Prob) -> None:
    row[t] = row.get(t, 0) + p


def induced_chain(pomdp: Pomdp, strategy: Strategy) -> Chain:
    """The reachable product of ``pomdp`` and ``strategy`` as a DTMC (see the module docstring).

    >>> from pomsat.compiler.load import load_model
    >>> from pomsat.compiler.strategy.classes import StrategyClass
    >>> p = load_model("corridor:5")
    >>> play_all = Strategy(StrategyClass("memoryless"), {(0, z): frozenset(range(p.num_actions))
    ...                                                   for z in range(p.num_obs)})
    >>> c = induced_chain(p, play_all)
    >>> sorted(c.labels)
    ['avoid', 'goal', 'init', 'undefined']
    """
    obs, trans = pomdp.obs, pomdp.trans
    sn, mn = pomdp.state_names, Strategy.memory_name
    index: dict[tuple[int, int], int] = {}
    names: list[str] = []
    rows: list[dict[int, Prob]] = []
    queue: deque[tuple[int, int]] = deque()

    def state(s: int, m: int) -> int:
        key = (s, m)
        i = index.get(key)
        if i is None:
            i = index[key] = len(names)
            names.append(f"({sn[s]}, {mn(m)})")
            rows.append({})
            queue.append(key)
        return i

    extra_init = len(pomdp.initial) > 1
    if extra_init:
        names.append("(initial distribution)")
        rows.append({})
        init = 0
        for s, p in pomdp.initial:
            _add(rows[0], state(s, strategy.initial_memory), p)
    else:
        init = state(pomdp.initial[0][0], strategy.initial_memory)
    sink = -1  # allocated on first use
    undefined_mass: dict[int, Prob] = {}
    while queue:
        s, m = queue.popleft()
        i = index[(s, m)]
        if s in pomdp.targets or s in pomdp.avoid:
            rows[i][i] = 1
            continue
        played = sorted(a for a in strategy.act(m, obs[s]) if a in trans[s])
        if not played:
            undefined_mass[i] = 1
            continue
        share = Fraction(1, len(played))
        for a in played:
            for t, p in trans[s][a]:
                nxt = sorted(strategy.next_memory(m, obs[t], a))
                if not nxt:
                    undefined_mass[i] = undefined_mass.get(i, 0) + share * p
                    continue
                for m2 in nxt:
                    _add(rows[i], state(t, m2), share * p / len(nxt))
    if undefined_mass:
        sink = len(names)
        names.append("(strategy undefined)")
        rows.append({sink: 1})
        for i, p in undefined_mass.items():
            _add(rows[i], sink, p)
    goal = frozenset(i for (s, _m), i in index.items() if s in pomdp.targets)
    acc = pomdp.acceptance
    if acc is not None:  # Büchi / co-Büchi: goal marks the (first) set; Storm checks GF or FG "goal"
        goal = frozenset(i for (s, _m), i in index.items() if s in acc.sets[0] and s not in pomdp.avoid)
    if not goal:  # Storm knows a DRN label only from a state that carries it
        goal = frozenset((len(names),))
        names.append("(no target pair is reachable; this state is not either)")
        rows.append({len(rows): 1})
    labels = {
        "init": frozenset((init,)),
        "goal": goal,
        "avoid": frozenset(i for (s, _m), i in index.items() if s in pomdp.avoid),
        "undefined": frozenset((sink,)) if sink >= 0 else frozenset(),
    }
    operator = "F" if acc is None else acc.label()
    return Chain(tuple(names), tuple(tuple(sorted(r.items())) for r in rows), init, labels, operator)


def _probability(p: Prob) -> str:
    if isinstance(p, Fraction):
        return str(p.numerator) if p.denominator == 1 else f"{p.numerator}/{p.denominator}"
    return repr(float(p))


def write_chain_drn(chain: Chain, path: str | os.PathLike[str], model_name: str = "") -> None:
    """Write ``chain`` as a DTMC in Storm's DRN (exact ``p/q`` where the model was exact); a
    comment line per state gives its (model state, memory state)."""
    with open(path, "w", encoding="utf-8") as out:
        _stream_chain(chain, out, model_name)


def _stream_chain(chain: Chain, out: IO[str], model_name: str) -> None:
    state_labels: dict[int, list[str]] = {}
    for label in ("init", "goal", "avoid", "undefined"):
        for i in sorted(chain.labels.get(label, ())):
            state_labels.setdefault(i, []).append(label)
    out.write("// Exported by pomsat: the Markov chain a strategy induces on a model\n")
    if model_name:
        out.write(f"// Model: {' '.join(model_name.split())}\n")
    out.write(f'// Storm: P=? [{chain.operator} "goal"] is 1 exactly when the strategy wins almost surely\n')
    out.write("@type: DTMC\n@parameters\n\n@reward_models\n\n")
    out.write(f"@nr_states\n{chain.num_states}\n@nr_choices\n{chain.num_states}\n@model\n")
    for i, row in enumerate(chain.rows):
        out.write(f"// {' '.join(chain.names[i].split())}\n")
        out.write(f"state {i} {' '.join(state_labels.get(i, ()))}".rstrip() + "\n\taction 0\n")
        for t, p in row:
            out.write(f"\t\t{t} : {_probability(p)}\n")
