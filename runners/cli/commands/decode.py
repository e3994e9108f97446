"""``pomsat decode MODEL --map FILE --assignment FILE``: a model solved anywhere → a strategy.

The assignment is a solver's output in the competition form (``s``/``v`` lines) or minisat's
result file (``SAT`` then literals), detected from its first word. It is checked against the
CNF when the CNF is given (``--cnf``), decoded with the symbol map, and verified.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


from pomsat.compiler.cnfcheck import check_model, read_header
from pomsat.compiler.decode import decode
from pomsat.compiler.errors import ModelError, UsageError
from pomsat.compiler.result import SAT
from pomsat.compiler.strategy.files import dump_strategy, write_strategy
from pomsat.compiler.symbols import read_map
from pomsat.compiler.strategy.verify import verify
from pomsat.runners.solvers.conventions import parse
from pomsat.runners.cli.exit_codes import CHECK_FAILED, DONE
from pomsat.runners.cli.options import add_model_options, model_from_args
from pomsat.runners.cli.outputs import check_output_file
from pomsat.runners.cli.commands import COMMANDS


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("decode", help=COMMANDS["decode"])
    add_model_options(p)
    p.add_argument("--map", required=True, metavar="FILE", help="symbol map written by pomsat compile")
    p.add_argument("--assignment", required=True, metavar="FILE", help="solver output (v lines) or minisat result file")
    p.add_argument("--cnf", default=None, metavar="FILE", help="check the model against this CNF first")
    p.add_argument("--strategy-out", default=None, metavar="FILE",
                   help="write the decoded strategy (YAML, or JSON for a .json name)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object: verified, reason, strategy")
    p.set_defaults(func=run)


def read_assignment(path: Path, max_var: int | None = None) -> list[int]:
    """The literals of a solver output file, strictly: a literal beyond ``max_var`` (the CNF's
    variable count) or not in DIMACS form is a :class:`ModelError` naming the file and line."""
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise UsageError(f"cannot read assignment {path}: {exc.strerror}") from None
    words = text.split()
    convention = "minisat" if words and words[0] in ("SAT", "UNSAT", "INDET") else "competition"
    parsed = parse(convention, "" if convention == "minisat" else text, text if convention == "minisat" else None, 0,
                   max_var=max_var, stdout_name="")
    if parsed.error:
        raise ModelError(f"not a usable solver output: {parsed.error}", str(path))
    if parsed.answer != SAT or parsed.assignment is None:
        raise ModelError(f"the output says {parsed.answer or 'nothing'}, not SAT with a model", str(path))
    return parsed.assignment


def run(args: argparse.Namespace) -> int:
    check_output_file("--strategy-out", args.strategy_out)  # before any work (one line, exit 2)
    pomdp = model_from_args(args)
    symmap = read_map(Path(args.map))
    symmap.check_model(pomdp)
    max_var = symmap.num_vars
    if args.cnf:
        try:
            max_var = read_header(args.cnf)[0]
        except OSError as exc:
            raise UsageError(f"cannot read CNF {args.cnf}: {exc.strerror or exc}") from None
        except ValueError as exc:  # the message names the file and line
            raise UsageError(str(exc)) from None
    lits = read_assignment(Path(args.assignment), max_var)
    if args.cnf:
        try:
            bad = check_model(args.cnf, lits)
        except ValueError as exc:
            raise ModelError(f"cannot check the assignment against the CNF: {exc}", args.assignment) from None
        if bad is not None:
            raise ModelError(f"the assignment falsifies clause {bad + 1} of {args.cnf}", args.assignment)
    strategy = decode(symmap, pomdp, lits)
    verdict = verify(pomdp, strategy)
    named = strategy.to_named(pomdp)
    if args.strategy_out:
        write_strategy(args.strategy_out, named, pomdp)
    if args.json:
        print(json.dumps({"verified": verdict.ok, "reason": verdict.reason, "strategy": named}, indent=2))
    else:
        print(f"verified: {'yes' if verdict.ok else 'NO'} ({verdict.reason})")
        print(dump_strategy(named).rstrip())
    return DONE if verdict.ok else CHECK_FAILED  # a strategy that loses is a failed check
