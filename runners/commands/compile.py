"""``pomsat compile MODEL -o OUT.cnf``: write the DIMACS instance and its symbol map."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from pomsat.compiler.compile import preprocess_for
from pomsat.compiler.errors import UsageError
from pomsat.runners.attempt import attempt, fixed_k
from pomsat.runners.options import add_class_options, add_model_options, classes_from_args, k_from_args, model_from_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compile", help="write the CNF (and symbol map) for one class and k")
    add_model_options(p)
    add_class_options(p, allow_auto=False)
    p.add_argument("-o", "--output", required=True, metavar="OUT.cnf[.gz|.xz]")
    p.add_argument("--stats", action="store_true", help="variables and clauses per family")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    classes = classes_from_args(args)
    if len(classes) != 1:
        raise UsageError("compile takes one memory size, not 'auto'")
    cls = classes[0]
    t0 = time.perf_counter()
    pomdp = model_from_args(args)
    load_s = time.perf_counter() - t0
    pre = preprocess_for(pomdp, args.encoding, args.preprocess)
    k = fixed_k(k_from_args(args), args.encoding, pre, cls.memory)
    if pre.initial_losing:
        print("pomsat: note: an initial state is outside the MDP winning region; the CNF is unsatisfiable", file=sys.stderr)
    comp = attempt(pomdp, cls, args.encoding, k, Path(args.output), pre=pre, symmetry=args.symmetry,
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
        print(json.dumps(summary, indent=2))
        return 0
    print(f"wrote {comp.cnf_path} ({comp.num_vars} variables, {comp.num_clauses} clauses, "
          f"k={k if k is not None else '-'}, complete={str(comp.info.complete).lower()}) in {comp.compile_s:.3f}s")
    print(f"symbol map {comp.map_path}; gbd hash {comp.gbd_hash}")
    if args.stats:
        print(f"{'family':8} {'variables':>12} {'clauses':>12}")
        for name in sorted(set(comp.variables_by_family) | set(comp.clauses_by_family)):
            print(f"{name:8} {comp.variables_by_family.get(name, 0):>12} {comp.clauses_by_family.get(name, 0):>12}")
    return 0
