"""Competition-style instance sets: ``pomsat instances SUITE -o DIR``.

Every (instance, configuration) of a suite file becomes one xz-compressed DIMACS file with its
symbol map, a row of ``instances.csv`` (GBD hash, parameters, size, expected status) and a
section of the family's description, rendered from a template. The expected status is earned,
never assumed: ``SAT`` only after a solver's model decoded into a strategy the verifier
accepts, ``UNSAT`` only for a complete instance the solver refuted, ``unknown`` otherwise (or
with ``--no-solve``).

Two configurations can compile one instance to the very same CNF (e.g. a model whose
preprocessing leaves nothing for the encodings to differ on). Only the first file of each GBD hash
is kept; the later rows point at it (``file``), name the row it duplicates (``duplicate_of``),
keep their own symbol map (``map``) and reuse the first solver run, judged under their own
completeness and decoded through their own map.
"""

from __future__ import annotations

import csv
import io
import platform
import tempfile
import time
from pathlib import Path
from typing import Any, Callable, Mapping

import jinja2

from pomsat.compiler import __version__
from pomsat.compiler.compile import preprocess_for
from pomsat.compiler.errors import UsageError
from pomsat.compiler.load import load_model
from pomsat.compiler.result import INSTANCE_UNKNOWN, SAT, UNSAT
from pomsat.compiler.strategy import StrategyClass
from pomsat.compiler.text import one_line
from pomsat.runners.attempt import attempt, fixed_k
from pomsat.runners.executor import Limits
from pomsat.runners.records import write_atomic
from pomsat.runners.registry import load_registry
from pomsat.runners.suite import Suite, config_classes, expand

CSV_FIELDS = ("file", "map", "duplicate_of", "gbd_hash", "instance", "model", "states", "config", "strategy", "memory", "controller",
              "deterministic", "encoding", "k", "complete", "variables", "clauses", "expected", "evidence",
              "solver", "solve_s", "compile_s")


def write_instances(suite: Suite, out_dir: Path, solve: bool = True,
                    progress: Callable[[str], None] | None = None) -> list[dict[str, Any]]:
    out_dir.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda _m: None)
    registry = load_registry(suite.solvers_file)
    rows: list[dict[str, Any]] = []
    seen: set[str] = set()
    firsts: dict[str, dict[str, Any]] = {}  # gbd hash -> the first row, its key and its solver run
    for task in expand(suite):
        key = f"{task.instance_name}__{task.config_name}"
        if key in seen or task.config.get("explicit"):
            continue  # repetitions and explicit configurations produce no instance
        seen.add(key)
        c = task.config
        cls = _one_class(suite, c)
        pomdp = load_model(task.instance, targets=task.targets, avoid=task.avoid)
        pre = preprocess_for(pomdp, c["encoding"], bool(c["preprocess"]))
        k = fixed_k(c["k"], c["encoding"], pre, cls.memory)
        path = out_dir / f"{key}.cnf.xz"
        say(f"compiling {path.name}")
        step = attempt(pomdp, cls, c["encoding"], k, path, pre=pre, symmetry=bool(c["symmetry"]),
                       command_line=["pomsat", "instances", str(suite.path), key])
        comp = step.compiled
        first = firsts.get(comp.gbd_hash)
        if first is not None:
            path.unlink()  # the same CNF is already in the set: one file per hash
            say(f"{key} is the same CNF as {first['row']['file']} (gbd hash {comp.gbd_hash})")
        row = {"file": path.name if first is None else first["row"]["file"], "map": comp.map_path.name,
               "duplicate_of": "" if first is None else first["key"],
               "gbd_hash": comp.gbd_hash, "instance": task.instance_name, "model": pomdp.name,
               "states": pomdp.num_states, "config": c["name"], "strategy": cls.kind, "memory": cls.memory,
               "controller": cls.controller, "deterministic": cls.deterministic, "encoding": c["encoding"],
               "k": "" if k is None else k, "complete": comp.info.complete, "variables": comp.num_vars,
               "clauses": comp.num_clauses, "expected": INSTANCE_UNKNOWN, "evidence": "not solved", "solver": "",
               "solve_s": "", "compile_s": round(comp.compile_s, 3)}
        run = None if first is None else first["run"]
        if solve:
            if run is None:
                entry = registry.get(c["solver"])
                say(f"solving {path.name} with {entry.name}")
                with tempfile.TemporaryDirectory(prefix="pomsat-inst-") as tmp:
                    run = step.solve(entry, Limits.of(suite.limits.time_s, suite.limits.mem_mb), Path(tmp))
                row.update(solver=f"{entry.name} {run.version or ''}".strip(), solve_s=round(run.wall_s, 3))
            else:
                row.update(solver=first["row"]["solver"], solve_s=first["row"]["solve_s"])
            step.check(pomdp, run)
            if run.status == SAT:
                verdict = step.verdict
                assert verdict is not None
                row.update(expected=SAT if verdict.ok else INSTANCE_UNKNOWN,
                           evidence="model checked, strategy verified" if verdict.ok
                           else f"decoded strategy failed verification: {verdict.reason}")
            elif run.status == UNSAT:
                row.update(expected=UNSAT if comp.info.complete else INSTANCE_UNKNOWN,
                           evidence="solver UNSAT, instance complete" if comp.info.complete
                           else f"solver UNSAT below the completeness bound (k={k})")
            else:
                row["evidence"] = f"solver status {run.status}"
        if first is None:
            firsts[comp.gbd_hash] = {"row": row, "key": key, "run": run}
        rows.append(row)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=CSV_FIELDS)
    writer.writeheader()
    writer.writerows(rows)
    write_atomic(out_dir / "instances.csv", buf.getvalue(), force=True)
    write_atomic(out_dir / "README.md", render_description(suite, rows), force=True)
    return rows


def _one_class(suite: Suite, config: Mapping[str, Any]) -> StrategyClass:
    """The one strategy class of an instance (a configuration with ``memory: auto`` names several)."""
    classes = config_classes(config)
    if len(classes) != 1:
        raise UsageError(f"{suite.path}: configuration {config['name']!r}: an instance needs one memory size, "
                         "not 'auto' (give memory: N)")
    return classes[0]


def render_description(suite: Suite, rows: list[dict[str, Any]]) -> str:
    env = jinja2.Environment(loader=jinja2.PackageLoader("pomsat.runners", "templates"), autoescape=False,
                             trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True)
    env.filters["line"] = one_line
    return env.get_template("instances.md.j2").render(
        suite=suite, rows=rows, version=__version__, date=time.strftime("%Y-%m-%d"),
        machine=f"{platform.machine()}, Python {platform.python_version()}")
