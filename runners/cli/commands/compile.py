"""``pomsat compile MODEL -o OUT.cnf``: write the DIMACS instance and its symbol map.

``--memory`` takes what ``solve`` takes; ``auto`` writes one instance per memory size
(``OUT.m1.cnf`` … ``OUT.m<max>.cnf``), the series ``solve --memory auto`` would try.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from pomsat.compiler.compile import preprocess_for
from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.runners.solve.attempt import attempt, fixed_k
from pomsat.runners.cli.outputs import check_output_file
from pomsat.runners.cli.options import add_class_options, add_model_options, classes_from_args, encoding_of, k_from_args, model_from_args
from pomsat.runners.cli.commands import COMMANDS


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compile", help=COMMANDS["compile"],
                       description="Write the DIMACS CNF of one strategy class (one per memory "
                                   "size with --memory auto) and its symbol map beside it.")
    add_model_options(p)
    add_class_options(p, auto="one CNF per memory size, OUT.m1.cnf, OUT.m2.cnf, ...")
    p.add_argument("-o", "--output", required=True, metavar="OUT.cnf[.gz|.xz]",
                   help="the CNF to write (.gz / .xz compress it); the symbol map goes beside it "
                        "as OUT.map.json")
    p.add_argument("--stats", action="store_true", help="variables and clauses per family")
    p.add_argument("--json", action="store_true",
                   help="print the summary as JSON (a list of them with --memory auto)")
    p.set_defaults(func=run)


def output_for(output: str, memory: int) -> Path:
    """``OUT.cnf[.gz|.xz]`` with ``.m<memory>`` before the ``.cnf`` (for --memory auto).

    >>> str(output_for("runs/x.cnf.xz", 2))
    'runs/x.m2.cnf.xz'
    """
    path = Path(output)
    name = path.name
    at = name.lower().rfind(".cnf")
    stem, rest = (name[:at], name[at:]) if at > 0 else (name, "")
    return path.with_name(f"{stem}.m{memory}{rest}")


def run(args: argparse.Namespace) -> int:
    classes = classes_from_args(args)
    check_output_file("-o", args.output)  # before any work: one line, exit 2
    t0 = time.perf_counter()
    pomdp = model_from_args(args)
    load_s = time.perf_counter() - t0
    auto = args.memory == "auto" and len(classes) > 1
    summaries = []
    for cls in classes:
        output = output_for(args.output, cls.memory) if auto else Path(args.output)
        summaries.append(_compile_one(args, pomdp, cls, output, load_s))
    if args.json:
        print(json.dumps(summaries if auto else summaries[0], indent=2))
    return 0


def _clauses_about(pomdp: Pomdp, cls: StrategyClass, encoding: str, pre: Any, k: int,
                   symmetry: bool) -> int | None:
    """The clauses at ``k``, from counting (not writing) two bounds just past the largest distance
    D of a kept state: layer j holds the states within distance j, so from D on every layer adds
    the same clauses. None where that is not cheap (D + 2 >= k) or the encoding does not grow in k.

    >>> from pomsat.compiler.load import load_model
    >>> from pomsat.compiler.compile import preprocess_for
    >>> m = load_model("hallway:HW1"); pre = preprocess_for(m, "layered", True)
    >>> _clauses_about(m, StrategyClass(), "layered", pre, 400, True) > 100_000
    True
    """
    from pomsat.compiler.dimacs import ClauseCounter  # noqa: PLC0415
    from pomsat.compiler.encodings import encoding_spec, make_encoding  # noqa: PLC0415
    from pomsat.compiler.preprocess import UNREACHABLE  # noqa: PLC0415

    if not encoding_spec(encoding).grows_with_k:
        return None
    far = max([d for s, d in enumerate(pre.dist) if pre.kept[s] and d < UNREACHABLE] or [0])
    if far + 2 >= k:
        return None
    counts = []
    for small in (far + 1, far + 2):
        counter = ClauseCounter()
        make_encoding(encoding, pomdp, cls, pre, small, symmetry).emit(counter)
        counts.append(counter.clauses)
    return counts[0] + (k - far - 1) * (counts[1] - counts[0])


def _compile_one(args: argparse.Namespace, pomdp: Pomdp, cls: StrategyClass, output: Path,
                 load_s: float) -> dict[str, Any]:
    args.encoding = encoding_of(args, pomdp)
    pre = preprocess_for(pomdp, args.encoding, args.preprocess)
    k = fixed_k(k_from_args(args), args.encoding, pre, cls.memory)
    # before the compile, which may take minutes; the output was checked first (run)
    if k is not None and k_from_args(args) in (None, "auto"):  # picked here: say so, it sets the size
        about = _clauses_about(pomdp, cls, args.encoding, pre, k, args.symmetry)
        size = f"; about {about:,} clauses" if about is not None else ""
        print(f"pomsat: note: k = {k}, the completeness bound for {cls.memory} memory state(s) "
              f"({sum(pre.kept)} non-target states kept x {cls.memory}), so that UNSAT is a proof{size}; "
              "--k N writes a smaller instance whose UNSAT proves nothing", file=sys.stderr)
    if pre.initial_losing:
        print("pomsat: note: an initial state is outside the MDP winning region; the CNF is unsatisfiable", file=sys.stderr)
    comp = attempt(pomdp, cls, args.encoding, k, output, pre=pre, symmetry=args.symmetry,
                   command_line=["pomsat", *sys.argv[1:]]).compiled
    summary = {
        "cnf": str(comp.cnf_path), "map": str(comp.map_path), "variables": comp.num_vars,
        "clauses": comp.num_clauses, "gbd_hash": comp.gbd_hash, "k": k, "encoding": args.encoding,
        "complete": comp.info.complete, "class": cls.as_dict(), "load_s": round(load_s, 4),
        "compile_s": round(comp.compile_s, 4),
        "clauses_per_s": round(comp.num_clauses / comp.compile_s) if comp.compile_s > 0 else None,
    }
    if args.stats:
        summary["variables_by_family"] = comp.variables_by_family
        summary["clauses_by_family"] = comp.clauses_by_family
    if args.json:
        return summary
    print(f"wrote {comp.cnf_path} ({comp.num_vars} variables, {comp.num_clauses} clauses, "
          f"k={k if k is not None else '-'}, complete={str(comp.info.complete).lower()}) in {comp.compile_s:.3f}s")
    print(f"symbol map {comp.map_path}; gbd hash {comp.gbd_hash}")
    if args.stats:
        print(f"{'family':8} {'variables':>12} {'clauses':>12}")
        for name in sorted(set(comp.variables_by_family) | set(comp.clauses_by_family)):
            print(f"{name:8} {comp.variables_by_family.get(name, 0):>12} {comp.clauses_by_family.get(name, 0):>12}")
    return summary
