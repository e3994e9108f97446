"""The generator command of an instance file: ``pomsat generate-cnf`` spelt out canonically.

An instance's provenance header names the command that writes it again byte for byte; the
``generate-cnf`` command and the instance families (:mod:`pomsat.runners.experiments.instances`)
both build it here, so the two cannot drift apart.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from pomsat.compiler.errors import UsageError
from pomsat.compiler.families import family, parse_params
from pomsat.compiler.strategy.classes import StrategyClass


def family_params(spec: str, seed: int | None) -> tuple[str, Any]:
    """The family name and parameter object of ``FAMILY:PARAMS`` (see the module's text).

    >>> family_params("escape:size=7", None)
    ('escape', EscapeParams(size=7))
    >>> family_params("hallway:HW1,stairs=1", 5)[1].seed
    5
    """
    name, sep, rest = spec.partition(":")
    if not sep or not rest:
        raise UsageError(f"{spec}: expected FAMILY:PARAMS (e.g. hallway:HW3 or escape:size=7)")
    module = family(name)
    return module.__name__.rsplit(".", 1)[-1], parse_params(name, rest, seed)


def canonical_command(args: argparse.Namespace) -> list[str]:
    """The generator command as the header records it: every option spelt out, the output by name."""
    out = ["pomsat", "generate-cnf", args.spec]
    if args.seed is not None:
        out += ["--seed", str(args.seed)]
    if args.strategy is not None:
        out += ["--strategy", args.strategy]
    if args.memory is not None:
        out += ["--memory", str(args.memory)]
    out += ["--controller", args.controller, "--encoding", args.encoding, "--k", str(args.k)]
    out += ["--deterministic"] * bool(args.deterministic) + ["--no-preprocess"] * (not args.preprocess)
    out += ["--no-symmetry"] * (not args.symmetry)
    return out + ["-o", Path(args.output).name]


def generator_command(spec: str, cls: StrategyClass, encoding: str, k: int | None, output: str,
                      preprocess: bool = True, symmetry: bool = True) -> list[str]:
    """The canonical ``pomsat generate-cnf`` command that writes ``output``: the instance of family
    spec ``spec`` compiled for ``cls`` with ``encoding`` and ``k`` (None: the encoding takes none).

    It is the command the file's header names, so running it (in the file's folder) writes the
    file again byte for byte.

    >>> " ".join(generator_command("escape:3", StrategyClass(), "rank", None, "e.cnf.xz"))
    'pomsat generate-cnf escape:3 --strategy memoryless --controller obs --encoding rank --k auto -o e.cnf.xz'
    >>> " ".join(generator_command("hallway:HW1", StrategyClass("fsc", 2), "layered", 30, "h.cnf", preprocess=False))
    'pomsat generate-cnf hallway:HW1 --strategy fsc --memory 2 --controller obs --encoding layered --k 30 --no-preprocess -o h.cnf'
    """
    memoryless = cls.kind == "memoryless"
    args = SimpleNamespace(spec=spec, seed=None, strategy="memoryless" if memoryless else "fsc",
                           memory=None if memoryless else cls.memory, controller=cls.controller,
                           encoding=encoding, k="auto" if k is None else k, deterministic=cls.deterministic,
                           preprocess=preprocess, symmetry=symmetry, output=output)
    return canonical_command(args)  # type: ignore[arg-type]
