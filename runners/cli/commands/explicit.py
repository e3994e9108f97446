"""``pomsat explicit MODEL``: the belief-support algorithm for general strategies.

See docs/semantics.md and docs/interfaces.md.

Thin wrapper: load the model, run :func:`pomsat.runners.solve.explicit.explicit_summary` (the algorithm,
its witness checked by the independent verifier), print the answer (and the strategy, as ``solve``).
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.compiler.strategy.files import dump_strategy
from pomsat.runners.cli.exit_codes import DONE, INTERNAL_ERROR, add_exit_status_option, for_answer
from pomsat.runners.solve.explicit import explicit_summary
from pomsat.runners.cli.options import add_model_options, model_from_args
from pomsat.runners.cli.commands import COMMANDS


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "explicit",
        help=COMMANDS["explicit"],
        description="Belief-support fixpoint on (state, support) pairs: is there any strategy, "
        "of any memory, that reaches the targets with probability 1? Exponential in the worst case. "
        "A winning answer comes with a witness controller (memory: belief supports), verified.",
    )
    add_model_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_exit_status_option(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    pomdp = model_from_args(args)
    data, witness_ok = explicit_summary(pomdp)
    if args.json:
        print(json.dumps(data))
    else:
        print(f"{data['answer']} ({data['supports']} supports, {data['states']} states, {data['time_s']:.3f} s): "
              f"{data['reason']}")
        if data["strategy"]:
            label = StrategyClass.from_dict(data["class"]).label()
            print(f"witness: {label}, verified: {'yes' if data['verified'] else 'NO'}")
            print("  " + dump_strategy(data["strategy"]).rstrip().replace("\n", "\n  "))
    if not witness_ok:
        return INTERNAL_ERROR  # the algorithm's own witness failed the verifier
    return for_answer(data["answer"]) if args.exit_status else DONE
