"""``pomsat explicit MODEL``: the belief-support baseline for general strategies.

See docs/semantics.md and docs/interfaces.md.

Thin wrapper: load the model, time :func:`compiler.explicit.explicit`, print the answer.
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

from pomsat.compiler.explicit import explicit
from pomsat.compiler.result import explicit_answer
from pomsat.runners.options import add_model_options, model_from_args


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "explicit",
        help="decide almost-sure reachability for general strategies (belief-support algorithm)",
        description="Belief-support fixpoint on (state, support) pairs: is there any strategy, "
        "of any memory, that reaches the targets with probability 1? Exponential in the worst case.",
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
    if args.json:
        print(json.dumps({
            "answer": answer,
            "supports": result.supports,
            "pairs": result.pairs,
            "states": pomdp.num_states,
            "time_s": round(elapsed, 6),
            "reason": result.reason,
        }))
    else:
        print(f"{answer} ({result.supports} supports, {pomdp.num_states} states, {elapsed:.3f} s): {result.reason}")
    return 0
