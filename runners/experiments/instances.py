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
import json
import lzma
import os
import platform
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any, Callable, Mapping

from pomsat.compiler import __version__
from pomsat.compiler.compile import Compiled, preprocess_for
from pomsat.compiler.errors import UsageError
from pomsat.compiler.families import FAMILIES
from pomsat.compiler.load import load_model
from pomsat.compiler.model import Pomdp
from pomsat.compiler.result import INSTANCE_UNKNOWN, SAT, UNSAT
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.compiler.strategy.files import write_strategy
from pomsat.compiler.text import one_line, token
from pomsat.compiler.formats.writers import write_native
from pomsat.runners.solve.attempt import Attempt, attempt, fixed_k
from pomsat.runners.experiments.generator import generator_command
from pomsat.runners.process.executor import Limits
from pomsat.runners.solvers.proof_check import ProofCheck, require_proofs
from pomsat.runners.experiments.records import write_atomic
from pomsat.runners.solvers.registry import load_registry
from pomsat.runners.experiments.suite import Suite, config_classes, expand

CSV_FIELDS = ("file", "map", "duplicate_of", "gbd_hash", "instance", "model", "states", "config", "strategy", "memory", "controller",
              "deterministic", "encoding", "k", "complete", "variables", "clauses", "expected", "evidence",
              "solver", "solve_s", "compile_s", "proof", "proof_bytes", "check_s", "strategy_file",
              "model_file")

#: the expected status of a certified instance (``--certify``): the CNF's status and how it was earned
SAT_CERTIFIED = "sat (strategy verified)"
UNSAT_CERTIFIED = "unsat (drat-checked)"


def write_instances(suite: Suite, out_dir: Path, solve: bool = True,
                    progress: Callable[[str], None] | None = None, certify: bool = False,
                    extra: Mapping[str, Mapping[str, Any]] | None = None) -> list[dict[str, Any]]:
    """Write the suite's instances, CSV and description into ``out_dir``; the CSV's rows.

    ``certify`` (or a configuration's ``certify: true``): each UNSAT instance's text DRAT proof is
    checked (:mod:`pomsat.runners.solvers.proof_check`) and stored beside it (``KEY.drat.xz`` and
    ``KEY.drat.check.json``), each winning strategy is written stamped with its model
    (``KEY.strategy.yaml``, the model beside it as ``INSTANCE.model.yaml``), and the expected
    status says how it was earned. ``extra``: more CSV columns per ``KEY`` (``INSTANCE__CONFIG``),
    e.g. a calibration's reference times.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda _m: None)
    registry = load_registry(suite.solvers_file)
    rows: list[dict[str, Any]] = []
    details: list[dict[str, Any]] = []  # per row, for the description only (not in the CSV)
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
        command = regenerate_command(task.instance, cls, c, k, path.name)
        step = attempt(pomdp, cls, c["encoding"], k, path, pre=pre, symmetry=bool(c["symmetry"]),
                       command_line=command)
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
               "solve_s": "", "compile_s": round(comp.compile_s, 3), "proof": "", "proof_bytes": "",
               "check_s": "", "strategy_file": "", "model_file": ""}
        run = None if first is None else first["run"]
        check = None if first is None else first.get("check")
        certified = certify or bool(c.get("certify"))
        if solve:
            if run is None:
                entry = registry.get(c["solver"])
                if certified:
                    require_proofs(entry, registry)
                say(f"solving {path.name} with {entry.name}")
                limits = Limits.of(suite.limits.time_s, suite.limits.mem_mb)
                with tempfile.TemporaryDirectory(prefix="pomsat-inst-") as tmp:
                    proof = Path(tmp) / "proof.drat" if certified else None
                    run = step.solve(entry, limits, Path(tmp), proof=proof)
                    if proof is not None and run.status == UNSAT:
                        say(f"checking the proof of {path.name} ({proof.stat().st_size if proof.exists() else 0} bytes)")
                        check = store_proof(step.certify(proof, limits, Path(tmp)), path, out_dir, comp.gbd_hash)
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
            if certified:
                _certified_row(row, run.status, step, check, pomdp, out_dir / f"{key}.strategy.yaml")
        row.update((extra or {}).get(key, {}))
        if first is None:
            firsts[comp.gbd_hash] = {"row": row, "key": key, "run": run, "check": check}
        rows.append(row)
        details.append(_details(task.instance, pomdp, comp, command))
    buf = io.StringIO()
    more = [name for columns in (extra or {}).values() for name in columns if name not in CSV_FIELDS]
    writer = csv.DictWriter(buf, fieldnames=[*CSV_FIELDS, *dict.fromkeys(more)])
    writer.writeheader()
    writer.writerows(rows)
    write_atomic(out_dir / "instances.csv", buf.getvalue(), force=True)
    write_atomic(out_dir / "README.md", render_description(suite, rows, details), force=True)
    write_atomic(out_dir / "instances.tex", render_description(suite, rows, details, "instances.tex.j2"), force=True)
    return rows


def is_family_spec(source: str) -> bool:
    """Whether a suite instance's source is a family spec (``escape:3``), not a model file."""
    fam, sep, _params = source.partition(":")
    return bool(sep) and not os.path.exists(source) and fam.lower() in FAMILIES


def regenerate_command(source: str, cls: StrategyClass, config: Mapping[str, Any], k: int | None,
                       output: str) -> list[str]:
    """The command that writes an instance's file again, byte for byte, in the file's folder: the
    canonical ``generate-cnf`` command of a family instance (the one its header names), ``compile``
    of a model file (the model by its file name)."""
    if is_family_spec(source):
        return generator_command(source, cls, config["encoding"], k, output, preprocess=bool(config["preprocess"]),
                                 symmetry=bool(config["symmetry"]))
    options = ["--memory", str(cls.memory), "--controller", cls.controller, "--encoding", config["encoding"],
               "--k", "auto" if k is None else str(k)]
    if cls.kind == "memoryless":
        options = ["--strategy", "memoryless", *options]
    options += ["--deterministic"] * cls.deterministic + ["--no-preprocess"] * (not config["preprocess"])
    options += ["--no-symmetry"] * (not config["symmetry"])
    return ["pomsat", "compile", os.path.basename(source), *options, "-o", output]


def _details(source: str, pomdp: Pomdp, comp: Compiled, command: list[str]) -> dict[str, Any]:
    """What the description says of one instance beyond its CSV row: what the model is, what the CNF
    encodes (variables and clauses per group), and the command that regenerates the file."""
    fam = source.partition(":")[0]
    return {"about": _first_paragraph(FAMILIES[fam.lower()].__doc__) if is_family_spec(source) else
            f"the model {pomdp.name} ({os.path.basename(source)})",
            "variables_by_family": dict(comp.variables_by_family),
            "clauses_by_family": dict(sorted(comp.clauses_by_family.items())),
            "command": " ".join(token(a) for a in command)}


def _first_paragraph(doc: str | None) -> str:
    """The first paragraph of a docstring, on one line.

    >>> _first_paragraph("Escape: a robot flees.\\n\\nMore text.")
    'Escape: a robot flees.'
    """
    return " ".join((doc or "").strip().split("\n\n")[0].split())


def _stem(cnf: Path) -> str:
    """``KEY`` of ``KEY.cnf.xz``."""
    return cnf.name[: cnf.name.lower().rfind(".cnf")]


def store_proof(check: ProofCheck | None, cnf: Path, out_dir: Path, gbd_hash: str) -> ProofCheck | None:
    """Keep a checked proof beside its instance: ``KEY.drat.xz`` and the check's ``KEY.drat.check.json``."""
    if check is None:
        return None
    stem = _stem(cnf)
    record = {**check.as_dict(), "cnf": cnf.name, "gbd_hash": gbd_hash, "proof": f"{stem}.drat.xz"}
    if os.path.isfile(check.proof):
        with open(check.proof, "rb") as src, lzma.open(out_dir / f"{stem}.drat.xz", "wb", preset=6) as dst:
            shutil.copyfileobj(src, dst, 1 << 20)
        check.proof = str(out_dir / f"{stem}.drat.xz")
    write_atomic(out_dir / f"{stem}.drat.check.json", json.dumps(record, indent=2) + "\n", force=True)
    return check


def _certified_row(row: dict[str, Any], status: str, step: Attempt, check: ProofCheck | None, pomdp: Pomdp,
                   strategy_path: Path) -> None:
    """The expected status of a certified instance: the CNF's status, and how it was earned."""
    if status == SAT and step.verified and step.strategy is not None:
        write_strategy(strategy_path, step.strategy.to_named(pomdp), pomdp)
        model_path = strategy_path.with_name(f"{row['instance']}.model.yaml")
        if not model_path.exists():  # the model too, so the strategy is re-checked from the folder alone
            write_native(pomdp, model_path)
        row.update(expected=SAT_CERTIFIED, strategy_file=strategy_path.name, model_file=model_path.name)
    elif status == UNSAT and check is not None:
        row.update(proof=Path(check.proof).name, proof_bytes=check.proof_bytes, check_s=round(check.check_s, 3))
        if check.ok:  # the proof is about the CNF: UNSAT whether or not the instance is complete
            row["expected"] = UNSAT_CERTIFIED
            row["evidence"] += f"; DRAT proof checked by {check.checker}"
        else:
            row["expected"] = INSTANCE_UNKNOWN
            row["evidence"] = f"ERROR: proof check {check.status}: {check.reason}"
    elif row["expected"] != INSTANCE_UNKNOWN:
        row["expected"] = INSTANCE_UNKNOWN  # earned, but without a certificate
        row["evidence"] += "; no certificate"


def _one_class(suite: Suite, config: Mapping[str, Any]) -> StrategyClass:
    """The one strategy class of an instance (a configuration with ``memory: auto`` names several)."""
    classes = config_classes(config)
    if len(classes) != 1:
        raise UsageError(f"{suite.path}: configuration {config['name']!r}: an instance needs one memory size, "
                         "not 'auto' (give memory: N)")
    return classes[0]


#: characters of the families' descriptions that pdflatex's utf8 input may not know, as math
_TEX_MATH = {"×": r"$\times$", "μ": r"$\mu$", "≤": r"$\le$", "≥": r"$\ge$", "→": r"$\to$", "·": r"$\cdot$"}


def render_description(suite: Suite, rows: list[dict[str, Any]], details: list[dict[str, Any]] | None = None,
                       template: str = "instances.md.j2") -> str:
    """The family's description (Markdown, or LaTeX with ``instances.tex.j2``) of the CSV's ``rows``."""
    import jinja2  # noqa: PLC0415  (start-up: jinja2 takes ~0.03 s to import; only the description needs it)

    from pomsat.compiler.text import tex_escape  # noqa: PLC0415  (loaded on first use: keeps the import light and the module graph acyclic)

    env = jinja2.Environment(loader=jinja2.PackageLoader("pomsat.runners", "templates"), autoescape=False,
                             trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True)
    env.filters["line"] = one_line
    env.filters["tex"] = lambda text: "".join(_TEX_MATH.get(ch, ch) for ch in tex_escape(text))
    return env.get_template(template).render(
        suite=suite, rows=rows, details=details or [{} for _ in rows], version=__version__,
        date=time.strftime("%Y-%m-%d"), machine=f"{platform.machine()}, Python {platform.python_version()}")
