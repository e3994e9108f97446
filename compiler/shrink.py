"""Greedy shrinking of a verified strategy's supports, for strategies people can read.

A SAT model may play more actions (and allow more memory moves) than needed; dropping one is
kept only if the verifier still accepts the result, so shrinking never turns a winning strategy
into a losing one. The work is bounded (``max_trials`` verifier calls), so on large models only
the first keys are tried; the answer is winning either way.
"""

from __future__ import annotations

from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy import Strategy
from pomsat.compiler.verify import verify


def shrink(pomdp: Pomdp, strategy: Strategy, max_trials: int = 200) -> Strategy:
    trials = 0
    cur = strategy
    paper = cur.cls.paper_controller
    # action keys first (paper controller: one set per memory state, shared by all observations)
    keys = sorted({(m, 0 if paper else z) for (m, z) in cur.actions})
    for m, z in keys:
        for a in sorted(cur.act(m, z)):
            if trials >= max_trials or len(cur.act(m, z)) <= 1:
                break
            smaller = cur.act(m, z) - {a}
            acts = dict(cur.actions)
            for key in ([k for k in acts if k[0] == m] if paper else [(m, z)]):
                acts[key] = smaller
            cand = Strategy(cur.cls, acts, dict(cur.update), cur.initial_memory)
            trials += 1
            if verify(pomdp, cand).ok:
                cur = cand
    for key in sorted(cur.update):
        for m2 in sorted(cur.update[key]):
            if trials >= max_trials or len(cur.update[key]) <= 1:
                break
            upd = dict(cur.update)
            upd[key] = upd[key] - {m2}
            cand = Strategy(cur.cls, dict(cur.actions), upd, cur.initial_memory)
            trials += 1
            if verify(pomdp, cand).ok:
                cur = cand
    return cur
