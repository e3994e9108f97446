"""``pomsat verify MODEL STRATEGY``: check a strategy file against a model.

See docs/semantics.md and docs/interfaces.md.

The strategy is a strategy file (:mod:`pomsat.compiler.strategy.files`, for example written
by ``pomsat solve --strategy-out``). Exit 0 if it wins, 1 if it does not (the check failed);
exit 2 if the file cannot be read as a strategy for this model.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

from pomsat.compiler.strategy.chain import induced_chain, write_chain_drn
from pomsat.compiler.strategy.files import read_strategy
from pomsat.compiler.strategy.verify import verify
from pomsat.runners.report.draw import add_draw_options, check_draw_args, draw_from_args
from pomsat.runners.cli.exit_codes import CHECK_FAILED, DONE
from pomsat.runners.cli.commands.solve import check_chain_path
from pomsat.runners.cli.options import add_model_options, model_from_args
from pomsat.runners.cli.outputs import check_output_file
from pomsat.runners.cli.commands import COMMANDS


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "verify",
        help=COMMANDS["verify"],
        description="Build the product chain of the model and the strategy and check that every "
        "reachable (state, memory) pair can reach a target.",
    )
    add_model_options(p)
    p.add_argument("strategy_file", metavar="STRATEGY", help="strategy file (.yaml/.yml/.json)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_draw_options(p)
    p.add_argument("--export-chain", default=None, metavar="FILE.drn",
                   help="also write the Markov chain the strategy induces (Storm DRN, label goal) for Storm to check")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    check_chain_path(args.export_chain)
    for option in ("export_chain", "draw", "draw_grid"):  # before any work (one line, exit 2)
        check_output_file("--" + option.replace("_", "-"), getattr(args, option, None))
    pomdp = model_from_args(args)
    check_draw_args(args, pomdp)
    strategy = read_strategy(args.strategy_file, pomdp)
    start = time.perf_counter()
    verdict = verify(pomdp, strategy)
    elapsed = time.perf_counter() - start
    for line in draw_from_args(args, pomdp, strategy):  # a losing strategy is drawn too
        print(f"pomsat: {line}", file=sys.stderr)
    if args.export_chain:
        write_chain_drn(induced_chain(pomdp, strategy), args.export_chain, pomdp.name)
    if args.json:
        print(json.dumps({
            "verified": verdict.ok,
            "reason": verdict.reason,
            "reachable_pairs": verdict.reachable_pairs,
            "losing_pair": list(verdict.losing_pair) if verdict.losing_pair else None,
            "class": strategy.cls.as_dict(),
            "time_s": round(elapsed, 6),
        }))
    else:
        word = "verified" if verdict.ok else "not verified"
        print(f"{word} ({strategy.cls.label()}, {verdict.reachable_pairs} reachable pairs): {verdict.reason}")
    return DONE if verdict.ok else CHECK_FAILED
