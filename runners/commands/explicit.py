"""``pomsat explicit MODEL``: the belief-support algorithm for general strategies.

See docs/semantics.md and docs/interfaces.md.

Thin wrapper: load the model, time :func:`compiler.explicit.explicit`, check its witness with the
independent verifier, print the answer (and the strategy, with the model's names, as ``solve``).
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

from pomsat.compiler.explicit import explicit
from pomsat.compiler.result import explicit_answer
from pomsat.compiler.verify import verify
from pomsat.runners.options import add_model_options, model_from_args


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "explicit",
        help="decide almost-sure reachability for general strategies (belief-support algorithm)",
        description="Belief-support fixpoint on (state, support) pairs: is there any strategy, "
        "of any memory, that reaches the targets with probability 1? Exponential in the worst case. "
        "A winning answer comes with a witness controller (memory: belief supports), verified.",
    )
    add_model_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    pomdp = model_from_args(args)
    start = time.perf_counter()
    result = explicit(pomdp)
    elapsed = time.perf_counter() - start
    answer = explicit_answer(result.winning)
    verified = False
    verify_s = 0.0
    reason = result.reason
    if result.strategy is not None:
        t1 = time.perf_counter()
        verdict = verify(pomdp, result.strategy)
        verify_s = time.perf_counter() - t1
        verified = verdict.ok
        if not verdict.ok:
            reason += f"; internal error: its witness failed verification: {verdict.reason}"
    elif result.winning:
        reason += f" (no witness controller: {result.witness_note})"
    strategy = result.strategy.to_named(pomdp) if result.strategy is not None and verified else None
    if args.json:
        print(json.dumps({
            "answer": answer,
            "supports": result.supports,
            "pairs": result.pairs,
            "states": pomdp.num_states,
            "time_s": round(elapsed, 6),
            "verify_s": round(verify_s, 6),
            "reason": reason,
            "class": result.strategy.cls.as_dict() if strategy else None,
            "verified": verified,
            "witness_supports": result.witness_supports,
            "strategy": strategy,
        }))
    else:
        print(f"{answer} ({result.supports} supports, {pomdp.num_states} states, {elapsed:.3f} s): {reason}")
        if strategy:
            import yaml

            print(f"witness: {result.strategy.cls.label()}, verified: {'yes' if verified else 'NO'}")
            print("  " + yaml.safe_dump(strategy, sort_keys=False).rstrip().replace("\n", "\n  "))
    return 1 if result.strategy is not None and not verified else 0  # 1: an internal error
