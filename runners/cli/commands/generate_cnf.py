"""``pomsat generate-cnf FAMILY:PARAMS --seed S -o X.cnf.xz``: a CNF instance a competition can regenerate.

The output depends on the arguments alone: the same arguments give a byte-identical file (and GBD
hash) on any machine with the same pomsat. The provenance header names the pomsat version, the
model's fingerprint, the class, the encoding and the canonical generator command (the output by
its file name only); no time, host or absolute path. ``.xz`` and ``.gz`` are written with fixed
settings (gzip with no time stamp).

``PARAMS`` is a preset of the family (``hallway:HW3``, ``escape:5``), a preset with fields
changed (``hallway:HW3,stairs=1``), or every field of the family's parameters
(``escape:size=7``). ``--seed`` sets the ``seed`` field of a family that has one (hallway, comb);
for a family without randomness only ``--seed 0`` is accepted.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pomsat.compiler.compile import preprocess_for
from pomsat.compiler.errors import UsageError
from pomsat.compiler.families import family
from pomsat.compiler.model import Pomdp
from pomsat.runners.solve.attempt import attempt, fixed_k
from pomsat.runners.cli.options import add_class_options, classes_from_args, encoding_of, k_from_args
from pomsat.runners.experiments.generator import canonical_command, family_params
from pomsat.runners.cli.commands import COMMANDS


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("generate-cnf", help=COMMANDS["generate-cnf"],
                       description="Generate FAMILY:PARAMS and compile it for one strategy class; the "
                                   "same arguments give a byte-identical file on any machine.")
    p.add_argument("spec", metavar="FAMILY:PARAMS",
                   help="a family and its parameters: a preset (hallway:HW3), a preset with fields "
                        "changed (hallway:HW3,stairs=1) or every field (escape:size=7)")
    p.add_argument("--seed", type=int, default=None, metavar="S",
                   help="the seed of a family with randomness (default: the preset's); 0 for the others")
    add_class_options(p)
    p.add_argument("-o", "--output", required=True, metavar="OUT.cnf[.gz|.xz]",
                   help="the CNF to write (the symbol map goes beside it as OUT.map.json)")
    p.set_defaults(func=run)


def generate_model(spec: str, seed: int | None) -> Pomdp:
    """The POMDP of ``FAMILY:PARAMS`` with ``seed``."""
    name, params = family_params(spec, seed)
    try:
        return family(name).generate(params)
    except ValueError as exc:  # parameters the family's layout cannot realise
        raise UsageError(f"{spec}: {exc}") from None


def run(args: argparse.Namespace) -> int:
    classes = classes_from_args(args)
    if len(classes) != 1:
        raise UsageError("generate-cnf writes one instance: give --memory N, not auto")
    cls = classes[0]
    pomdp = generate_model(args.spec, args.seed)
    args.encoding = encoding_of(args, pomdp)
    pre = preprocess_for(pomdp, args.encoding, args.preprocess)
    k = fixed_k(k_from_args(args), args.encoding, pre, cls.memory)
    comp = attempt(pomdp, cls, args.encoding, k, Path(args.output), pre=pre, symmetry=args.symmetry,
                   command_line=canonical_command(args)).compiled
    print(f"wrote {comp.cnf_path} ({comp.num_vars} variables, {comp.num_clauses} clauses, "
          f"k={k if k is not None else '-'}, complete={str(comp.info.complete).lower()}); "
          f"gbd hash {comp.gbd_hash}", file=sys.stdout)
    return 0
