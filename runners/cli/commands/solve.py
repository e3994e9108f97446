"""``pomsat solve MODEL``: search for a winning strategy of the asked class, verified."""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from pathlib import Path


from pomsat.compiler.strategy.chain import induced_chain, write_chain_drn
from pomsat.compiler.errors import UsageError
from pomsat.compiler.model import Pomdp
from pomsat.compiler.result import ANSWER_UNKNOWN, NO_STRATEGY, TIMEOUT, WINNING
from pomsat.compiler.strategy.files import dump_strategy, write_strategy
from pomsat.runners.report.draw import add_draw_options, check_draw_args, draw_from_args
from pomsat.compiler.strategy.classes import Strategy, StrategyClass
from pomsat.runners.cli.options import (add_class_options, add_model_options, auto_strategy, classes_from_args, k_from_args,
                                    encoding_of, model_from_args, positive_int, positive_number, printable_name)
from pomsat.runners.cli.exit_codes import DONE, WRITE_FAILED, add_exit_status_option, for_answer
from pomsat.runners.cli.outputs import check_output_file, output_folder, write_after
from pomsat.runners.solve.race import default_jobs
from pomsat.runners.solve.facade import SolveRequest, SolveResult, answer
from pomsat.runners.process.inprocess import DeadlinePassed, wall_deadline
from pomsat.runners.cli.commands import COMMANDS

#: how long past ``--time-limit`` (counted from the command's start) the command may run before
#: it is stopped wherever it is (loading, preprocessing, verifying, shrinking)
BUDGET_GRACE_S = 0.45


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("solve", help=COMMANDS["solve"],
                       description="Compile to SAT, run a solver, decode and verify the strategy.")
    add_model_options(p)
    add_class_options(p, strategy_auto=True)
    p.add_argument("--solver", default="kissat", type=printable_name, help="solver name from solvers.yaml (default kissat)")
    p.add_argument("--solvers", default=None, metavar="FILE", help="extra solver registry file")
    p.add_argument("--time-limit", type=positive_number, default=None, metavar="S", help="wall-clock budget of the compile steps and solver calls (--strategy auto: of the whole "
                        "command, default 120)")
    p.add_argument("--mem-limit", type=positive_number, default=None, metavar="MB", help="memory limit per solver run")
    p.add_argument("--jobs", type=positive_int, default=None, metavar="N",
                   help="solver runs at once with --k auto: 2 races the schedule's bounds in pairs (k0 against "
                        "2*k0), the first definitive answer wins and the other run is killed (default: 2 on a "
                        "machine with two or more cores, else 1)")
    p.add_argument("--no-race", dest="jobs", action="store_const", const=1, help="the same as --jobs 1")
    p.add_argument("--portfolio", "--partner", dest="portfolio", default=None, type=printable_name, metavar="SOLVER",
                   help="when racing, a portfolio of two lanes: an incremental solver (e.g. pysat-glucose-inc) "
                        "takes the whole k schedule while --solver takes it from its second bound; the first "
                        "definitive answer wins (--partner: the older name)")
    p.add_argument("--minimize", action="store_true",
                   help="--strategy auto: after the first verified answer, narrow the strategy's memory with the "
                        "whole time limit (default: at most twice what the first answer took)")
    p.add_argument("--minimize-time", type=positive_number, default=None, metavar="S",
                   help="--strategy auto: narrow for at most S seconds after the first verified answer")
    p.add_argument("--json", action="store_true", help="print the result object as JSON")
    p.add_argument("--certify", action="store_true",
                   help="an answer with its certificate: the solver's DRAT proof of each complete UNSAT, "
                        "checked by an independent checker (dratify) under the same limits; a winning "
                        "strategy verified and written with the model's fingerprint (--strategy-out)")
    p.add_argument("--strategy-out", default=None, metavar="FILE", help="write the strategy (YAML or .json)")
    p.add_argument("--export-chain", default=None, metavar="FILE.drn",
                   help="write the Markov chain the strategy induces (Storm DRN, label goal) for Storm to check")
    p.add_argument("--workdir", default=None, metavar="DIR", help="keep the CNF files and solver outputs here")
    p.add_argument("--no-shrink", dest="shrink", action="store_false", help="report the strategy as decoded")
    p.add_argument("--no-prepass", dest="prepass", action="store_false",
                   help="--strategy fsc --memory N (N >= 2): no memoryless search first (by default a memoryless "
                        "strategy found within a tenth of the time limit (2 s without one), embedded into the class "
                        "and verified, answers winning before the N-memory instance is compiled)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines on stderr")
    add_exit_status_option(p)
    add_draw_options(p)
    p.set_defaults(func=run)


def request_from_args(args: argparse.Namespace, pomdp: Pomdp | None = None) -> SolveRequest:
    classes = (StrategyClass(),) if auto_strategy(args) else classes_from_args(args)
    if args.time_limit is not None and args.time_limit <= 0:
        raise UsageError("--time-limit must be positive")
    return SolveRequest(
        classes=classes, k=k_from_args(args), encoding=encoding_of(args, pomdp), solver=args.solver, time_limit=args.time_limit,
        # --certify: no preprocessing, so each DRAT proof is of a CNF that states the whole question
        # (the MDP-region cut is sound, but no proof covers it: the paper's M2)
        mem_limit_mb=args.mem_limit, preprocess=args.preprocess and not args.certify, symmetry=args.symmetry,
        workdir=_workdir(args.workdir), shrink=args.shrink,
        solvers_file=args.solvers, command_line=["pomsat", *sys.argv[1:]], certify=args.certify,
        jobs=default_jobs() if args.jobs is None else args.jobs, portfolio_solver=args.portfolio, prepass=args.prepass,
    )


def _workdir(text: str | None) -> Path | None:
    """``--workdir``, created now: a folder that cannot be made or written is a usage error, not a traceback."""
    return output_folder("--workdir", text) if text else None


def check_outputs(args: argparse.Namespace) -> None:
    """Every file the command may write, checked before any work (one line, exit 2)."""
    check_chain_path(args.export_chain)
    for option in ("export_chain", "strategy_out", "draw", "draw_grid"):
        check_output_file("--" + option.replace("_", "-"), getattr(args, option, None))


def run(args: argparse.Namespace) -> int:
    started = time.monotonic()  # --time-limit is the command's wall budget, loading included
    check_outputs(args)
    steps: list[str] = []  # the progress so far: where a command stopped at its budget was
    shown = not (args.quiet or args.json)

    def progress(msg: str) -> None:
        steps.append(msg)
        if shown:
            print(f"pomsat: {msg}", file=sys.stderr)

    pomdp: Pomdp | None = None
    req: SolveRequest | None = None
    try:  # the search ends at its time limit by itself; this stops whatever else runs past it
        with wall_deadline(None if args.time_limit is None else args.time_limit + BUDGET_GRACE_S):
            pomdp = model_from_args(args)
            check_draw_args(args, pomdp)
            req = request_from_args(args, pomdp)
            if auto_strategy(args):
                outcome = answer(pomdp, req, auto=True, max_memory=args.max_memory, started=started,
                                 progress=progress,
                                 minimize=args.minimize_time if args.minimize_time is not None else args.minimize)
            else:
                if args.minimize or args.minimize_time is not None:
                    raise UsageError("--minimize and --minimize-time are for --strategy auto (--memory auto "
                                     "already reports the smallest memory size)")
                outcome = answer(pomdp, req, progress=progress)
    except DeadlinePassed:
        return _out_of_budget(args, pomdp, req, steps)
    if req.time_limit is not None and outcome.reason:
        outcome.reason = name_time_limit(outcome.reason, req.time_limit)
    result = outcome.as_dict()
    if args.json:  # the answer first: a file that cannot be written after all does not lose it
        print(outcome.to_json(), flush=True)
    else:
        print(render_text(result), flush=True)
    written = True
    if args.strategy_out and result.get("strategy"):
        written &= write_after(f"--strategy-out {args.strategy_out}",
                               lambda: write_strategy(args.strategy_out, result["strategy"], pomdp))
    written &= write_after("--draw", lambda: [print(f"pomsat: {line}", file=sys.stderr)
                                              for line in draw_from_args(args, pomdp, outcome.strategy)])
    if args.export_chain:
        written &= write_after(f"--export-chain {args.export_chain}",
                               lambda: export_chain(pomdp, outcome.strategy, args.export_chain))
    if not written:
        return WRITE_FAILED
    return for_answer(outcome.answer) if args.exit_status else DONE


def _out_of_budget(args: argparse.Namespace, pomdp: Pomdp | None, req: SolveRequest | None,
                   steps: list[str]) -> int:
    """The answer of a command stopped at its ``--time-limit``: unknown, and where it stopped."""
    if pomdp is None:
        where = " while loading the model"
    elif steps:
        where = f" (the last step: {steps[-1]})"
    else:
        where = " before the search started"
    reason = f"--time-limit {args.time_limit:g} s reached{where}"
    if pomdp is None or req is None:
        result = {"answer": ANSWER_UNKNOWN, "complete": False, "status": TIMEOUT, "reason": reason}
        print(json.dumps(result, indent=2) if args.json else f"answer: {ANSWER_UNKNOWN}\nreason: {reason}", flush=True)
        return for_answer(ANSWER_UNKNOWN) if args.exit_status else DONE
    outcome = SolveResult(pomdp=pomdp, strategy_class=req.classes[0], encoding=req.encoding,
                          solver={"name": req.solver, "version": None}, status=TIMEOUT, reason=reason)
    if pomdp.__dict__.get("_fingerprint") is None:  # not computed yet (seconds on a large model):
        object.__setattr__(pomdp, "fingerprint", lambda: None)  # null, the command is past its budget
    print(outcome.to_json() if args.json else render_text(outcome.as_dict()), flush=True)
    return for_answer(ANSWER_UNKNOWN) if args.exit_status else DONE


def name_time_limit(reason: str, time_limit: float) -> str:
    """A solver run's limit message in terms of ``--time-limit``: the run got what was left of it.

    >>> name_time_limit("solver status TIMEOUT: wall-clock limit 5.49 s (ran 5.50 s)", 20)
    'solver status TIMEOUT: --time-limit 20 s reached (the solver run had the 5.49 s left of it; ran 5.50 s)'
    """
    def sub(m: re.Match[str]) -> str:
        if abs(float(m.group(2)) - time_limit) < 1e-9:
            return m.group(0)
        return (f"--time-limit {time_limit:g} s reached (the solver run had the {m.group(2)} s left of it; "
                f"{m.group(3)})")
    return re.sub(r"(wall-clock|CPU-time) limit ([0-9.]+) s \(((?:ran|used) [0-9.]+ s)\)", sub, reason)


def check_chain_path(path: str | None) -> None:
    """``--export-chain`` takes a ``.drn`` name (checked before any work is done)."""
    if path is not None and not path.lower().endswith(".drn"):
        raise UsageError(f"--export-chain {path}: the chain is written as Storm DRN, FILE.drn")


def export_chain(pomdp: Pomdp, strategy: Strategy | None, path: str) -> None:
    """``--export-chain``: the induced chain of a found strategy; none found, nothing written."""
    if strategy is None:
        print(f"pomsat: no strategy, so no chain written to {path}", file=sys.stderr)
        return
    write_chain_drn(induced_chain(pomdp, strategy), path, pomdp.name)


def render_text(result: dict) -> str:
    cls = result["class"]
    label = "memoryless" if cls["kind"] == "memoryless" else f"fsc, {cls['memory']} memory states, {cls['controller']} controller"
    if cls.get("deterministic"):
        label += ", deterministic"
    if result["answer"] == NO_STRATEGY and result.get("encoding") == "explicit":
        label = "any (general strategies: the belief-support algorithm)"
    lines = [f"answer: {result['answer']}" + (" (complete)" if result["complete"] and result["answer"] == NO_STRATEGY else ""),
             f"class: {label}"]
    if result["answer"] == WINNING:
        lines.append("verified: yes (independent product-chain check)")
        if result.get("memory_minimal") is not None and cls["kind"] == "fsc":
            lines.append(f"smallest memory: {'proven' if result['memory_minimal'] else 'not proven'}")
        elif result.get("memory_minimal") and cls["kind"] == "memoryless":
            lines.append("smallest memory: proven (memoryless: no smaller strategy exists)")
    if result.get("reason"):
        lines.append(f"reason: {result['reason']}")
    if "certificate" in result:
        lines.append(render_certificate(result["certificate"]))
    solver = result["solver"]
    t = result["times"]
    lines.append(f"encoding: {result['encoding']}, k: {result['k'] if result['k'] is not None else '-'}, "
                 f"solver: {solver['name']} {solver.get('version') or ''}".rstrip())
    lines.append(f"cnf: {result['cnf']['variables']} variables, {result['cnf']['clauses']} clauses")
    lines.append(f"times: compile {t['compile_s']:.3f}s, solve {t['solve_s']:.3f}s, verify {t['verify_s']:.3f}s")
    if result.get("strategy"):
        lines.append("strategy:")
        lines.append("  " + dump_strategy(result["strategy"]).rstrip().replace("\n", "\n  "))
    return "\n".join(lines)


def render_certificate(cert: dict) -> str:
    """One line: whether the answer is certified, and by what (proof sizes and check times)."""
    if cert["kind"] == "drat" or cert["proofs"]:
        proofs = ", ".join(f"{p['proof_bytes']} bytes {p['status'].lower()} in {p['check_s']:.3f}s"
                           for p in cert["proofs"]) or "none"
        why = "" if cert["certified"] else f"; {cert['reason']}"
        return f"certified: {'yes' if cert['certified'] else 'no'} ({cert['checker']}: {proofs}{why})"
    return f"certified: {'yes' if cert['certified'] else 'no'} ({cert['reason']})"
