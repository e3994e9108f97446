"""``pomsat generate FAMILY:PRESET -o OUT.yaml|.json|.drn|.pomdp``: write a benchmark instance to a file.

The families are :mod:`pomsat.compiler.families` (``escape:5``, ``rocksample:RS4``, ``hallway:HW3``); any
other model source (a file) is converted the same way. The output format follows OUT's extension.
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

from pomsat.compiler.errors import UsageError
from pomsat.compiler.formats.writers import NATIVE_EXTENSIONS, write_cassandra, write_drn, write_native
from pomsat.runners.cli.options import add_model_options, model_from_args
from pomsat.runners.cli.outputs import check_output_file
from pomsat.runners.cli.commands import COMMANDS


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "generate",
        help=COMMANDS["generate"],
        description="Generate FAMILY:PRESET (or convert a model file) and write it as native YAML/JSON "
        "or Storm DRN or Cassandra .pomdp, chosen by the output's extension. Presets are the paper's instance names: "
        "Escape3..Escape12 (or 3..12), RS4..RS9 (or 4..9), HW1..HW9 (or 1..9).",
    )
    add_model_options(p)
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="output file: .yaml/.yml/.json (native), .drn (Storm explicit) or .pomdp (Cassandra)")
    p.add_argument("--decimal", action="store_true",
                   help="DRN only: write probabilities as decimals instead of exact p/q")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    ext = os.path.splitext(args.output)[1].lower()
    if ext not in NATIVE_EXTENSIONS + (".drn", ".pomdp"):
        raise UsageError(f"{args.output}: unknown output format {ext or '(no extension)'!r}; "
                         f"expected one of {', '.join(NATIVE_EXTENSIONS + ('.drn', '.pomdp'))}")
    check_output_file("-o", args.output)  # before the model is built (one line, exit 2)
    start = time.perf_counter()
    pomdp = model_from_args(args)
    built = time.perf_counter() - start
    if ext == ".drn":
        write_drn(pomdp, args.output, exact=not args.decimal)
    elif ext == ".pomdp":
        write_cassandra(pomdp, args.output)
    else:
        write_native(pomdp, args.output)
    written = time.perf_counter() - start - built
    choices = sum(len(row) for row in pomdp.trans)
    print(f"{args.output}: {pomdp.num_states} states, {pomdp.num_actions} actions, {pomdp.num_obs} observations, "
          f"{choices} choices, {len(pomdp.initial)} initial, {len(pomdp.targets)} targets, {len(pomdp.avoid)} avoid "
          f"(generated in {built:.2f} s, written in {written:.2f} s)")
    return 0
