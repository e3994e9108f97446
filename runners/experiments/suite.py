"""Suite files: which instances to run under which configurations, limits and repetitions.

A suite (YAML, usually in ``suites/``) is expanded into :class:`Task` objects, each one
(instance, configuration, repetition). ``pomsat bench`` runs the tasks in a local pool and the
SLURM path writes them to a manifest and reads them back in other processes, so a task is plain
data with a stable id and a lossless ``as_dict`` / ``from_dict``::

    name: smoke                        # optional, default: the file's stem
    solvers: my-solvers.yaml           # optional extra solver registry (relative to this file)
    limits: {time_s: 10, mem_mb: 2048}
    repetitions: 1
    instances:
      - ../examples/paper-m*.yaml      # file, glob (relative to this file, else to the repo)
      - escape:3                       # family spec
      - model: models/chain.yaml       # a mapping for the optional keys
        name: chain                    # the instance's name in task ids and reports
        target: [states:G]             # target / avoid specs (docs/interfaces.md)
        avoid: []
        expected: winning              # or {config-name: answer, "*": answer}
    configurations:
      - {name: kissat-ml, solver: kissat, encoding: layered}
      - {name: fsc2, solver: kissat, strategy: fsc, memory: 2, k: auto}
      - {name: explicit, explicit: true}

Configuration keys and defaults mean what the command-line class options mean
(:mod:`pomsat.runners.cli.options`): ``solver`` kissat, ``encoding`` layered, ``controller`` obs,
``strategy`` memoryless (fsc when ``memory`` is given), ``memory`` 1 (or ``auto``), ``max_memory``
4, ``k`` auto, ``deterministic``/``preprocess``/``symmetry`` as the flags; ``prepass: true``
runs ``pomsat solve``'s memoryless pass first (off in suites, so a configuration is its encoding).
"""

from __future__ import annotations

import fnmatch
import glob
import os
import re
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any, Mapping, Sequence

from pomsat.compiler.errors import PomsatError, UsageError
from pomsat.compiler.formats.native import load_text
from pomsat.compiler.result import EXPECTABLE
from pomsat.compiler.strategy.classes import StrategyClass, int_or_auto
from pomsat.compiler.encodings import ENCODINGS

SUITE_KEYS = ("name", "description", "solvers", "limits", "repetitions", "instances", "configurations")
INSTANCE_KEYS = ("model", "name", "target", "avoid", "expected", "params")
LIMIT_KEYS = ("time_s", "mem_mb")
SAT_KEYS = ("solver", "encoding", "controller", "strategy", "memory", "max_memory", "k",
            "deterministic", "preprocess", "symmetry", "certify", "prepass", "jobs")
CONFIG_KEYS = ("name", "explicit", "only", *SAT_KEYS)
DEFAULT_LIMITS = {"time_s": 60.0, "mem_mb": None}

_NAME = re.compile(r"^[A-Za-z0-9](?:[A-Za-z0-9.-]|_(?!_))*$")  # filename-safe, no "__" (id separator)
_FAMILY_SPEC = re.compile(r"^[A-Za-z][A-Za-z0-9_-]*:[^/\\]+$")
_GLOB_CHARS = re.compile(r"[*?\[]")
_TRUE = {"true", "yes", "on", "1"}
_FALSE = {"false", "no", "off", "0"}


@dataclass(frozen=True)
class RunLimits:
    """Limits of one task: wall-clock budget of its solver calls (s) and memory per run (MB)."""

    time_s: float | None = 60.0
    mem_mb: int | None = None

    def as_dict(self) -> dict[str, Any]:
        return {"time_s": self.time_s, "mem_mb": self.mem_mb}

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> "RunLimits":
        return RunLimits(time_s=d.get("time_s"), mem_mb=d.get("mem_mb"))


@dataclass(frozen=True)
class Instance:
    """One instance of a suite: a model file (absolute path) or a family spec."""

    source: str
    name: str
    targets: tuple[str, ...] = ()
    avoid: tuple[str, ...] = ()
    #: configuration name (or "*") -> expected answer
    expected: Mapping[str, str] = field(default_factory=dict, hash=False)
    #: per-instance values a configuration refers to as "$name" (e.g. the paper's k per instance)
    params: Mapping[str, Any] = field(default_factory=dict, hash=False)

    def expected_for(self, config: str) -> str | None:
        return self.expected.get(config, self.expected.get("*"))


@dataclass(frozen=True)
class Suite:
    name: str
    path: Path
    instances: tuple[Instance, ...]
    #: normalised configuration dicts (see :func:`_normalise_configuration`), in file order
    configurations: tuple[Mapping[str, Any], ...] = field(hash=False)
    limits: RunLimits
    repetitions: int = 1
    solvers_file: str | None = None
    description: str = ""


@dataclass(frozen=True)
class Task:
    """One run: an instance under one configuration, one repetition. Plain data, picklable."""

    id: str
    suite: str
    instance: str
    targets: tuple[str, ...]
    avoid: tuple[str, ...]
    config: Mapping[str, Any] = field(hash=False)
    limits: RunLimits
    repetition: int
    expected: str | None = None

    @property
    def instance_name(self) -> str:
        return self.id.split("__")[0]

    @property
    def config_name(self) -> str:
        return str(self.config["name"])

    def as_dict(self) -> dict[str, Any]:
        return {
            "id": self.id, "suite": self.suite, "instance": self.instance,
            "targets": list(self.targets), "avoid": list(self.avoid),
            "config": dict(self.config), "limits": self.limits.as_dict(),
            "repetition": self.repetition, "expected": self.expected,
        }

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> "Task":
        missing = [k for k in ("id", "suite", "instance", "config", "limits", "repetition") if k not in d]
        if missing:
            raise UsageError(f"task data lacks {', '.join(missing)}")
        return Task(
            id=str(d["id"]), suite=str(d["suite"]), instance=str(d["instance"]),
            targets=tuple(d.get("targets") or ()), avoid=tuple(d.get("avoid") or ()),
            config=dict(d["config"]), limits=RunLimits.from_dict(d["limits"]),
            repetition=int(d["repetition"]), expected=d.get("expected"),
        )


# -- loading ------------------------------------------------------------------------------------
class _Where:
    """Error messages that name the file, the line (when known) and the key path."""

    def __init__(self, path: Path, lines: Any) -> None:
        self.path = path
        self.lines = lines

    def error(self, keypath: Sequence[str | int], message: str) -> UsageError:
        line = self._line(keypath)
        where = f"{self.path}:{line}" if line else str(self.path)
        key = "".join(f"[{k}]" if isinstance(k, int) else (f".{k}" if i else str(k))
                      for i, k in enumerate(keypath))
        return UsageError(f"{where}: {key}: {message}" if key else f"{where}: {message}")

    def _line(self, keypath: Sequence[str | int]) -> int | None:
        lines, line = self.lines, None
        for k in keypath:
            entry = None
            if isinstance(lines, dict):
                entry = lines.get(str(k))
            elif isinstance(lines, list) and isinstance(k, int) and k < len(lines):
                entry = lines[k]
            if entry is None:
                break
            line, lines = entry
        return line


def config_classes(config: Mapping[str, Any]) -> tuple[StrategyClass, ...]:
    """The strategy classes a normalised SAT configuration searches, smallest memory first."""
    return StrategyClass.from_options(config["strategy"], config["memory"], config["controller"],
                                      bool(config["deterministic"]), max_memory=int(config["max_memory"]))


def _floats(data: Any) -> Any:
    """The suite's numbers as Python numbers: the model reader keeps a written decimal exact
    (:class:`~pomsat.compiler.model.ExactDecimal`), but a suite's limits and windows are seconds and
    megabytes, not probabilities.

    >>> from pomsat.compiler.model import ExactDecimal
    >>> _floats({"limits": {"time_s": ExactDecimal("0.5")}, "n": [1, ExactDecimal("2.5")]})
    {'limits': {'time_s': 0.5}, 'n': [1, 2.5]}
    """
    if isinstance(data, Fraction) and not isinstance(data, int):
        return float(data)
    if isinstance(data, dict):
        return {key: _floats(value) for key, value in data.items()}
    if isinstance(data, list):
        return [_floats(value) for value in data]
    return data


def load_suite(path: str | os.PathLike[str]) -> Suite:
    """Read and validate a suite file; every problem is a UsageError naming the file and key."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise UsageError(f"{path}: cannot read the suite file: {exc.strerror}") from None
    try:
        data, lines = load_text(text, str(path))
    except PomsatError as exc:
        raise UsageError(str(exc)) from None
    data = _floats(data)
    where = _Where(path, lines)
    if not isinstance(data, dict):
        raise where.error([], "a suite file is a mapping with keys " + ", ".join(SUITE_KEYS))
    _unknown_keys(where, [], data, SUITE_KEYS)
    for key in ("instances", "configurations"):
        if key not in data:
            raise where.error([key], "missing (a non-empty list)")
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not _NAME.match(name):
        raise where.error(["name"], f"{name!r} is not a file-name-safe name (letters, digits, '.', '-', single '_')")
    suite_dir = path.resolve().parent
    solvers_file = data.get("solvers")
    if solvers_file is not None:
        if not isinstance(solvers_file, str):
            raise where.error(["solvers"], "expected the path of a solver registry file")
        resolved = _resolve_file(solvers_file, suite_dir)
        if resolved is None:
            raise where.error(["solvers"], f"no such file {solvers_file!r} (relative to {suite_dir})")
        solvers_file = str(resolved)
    configurations = _configurations(where, data["configurations"], solvers_file)
    _check_solvers(where, configurations, solvers_file)
    config_names = [c["name"] for c in configurations]
    instances = _instances(where, data["instances"], suite_dir, config_names)
    limits = _limits(where, data.get("limits", {}))
    reps = data.get("repetitions", 1)
    if isinstance(reps, bool) or not isinstance(reps, int) or reps < 1:
        raise where.error(["repetitions"], f"expected a whole number >= 1, got {reps!r}")
    description = data.get("description") or ""
    return Suite(name=name, path=path.resolve(), instances=tuple(instances),
                 configurations=tuple(configurations), limits=limits, repetitions=reps,
                 solvers_file=solvers_file, description=str(description))


def expand(suite: Suite) -> list[Task]:
    """All tasks of a suite in a deterministic order: instance, then configuration, then repetition."""
    tasks = []
    for inst in suite.instances:
        for config in suite.configurations:
            if not any(fnmatch.fnmatchcase(inst.name, pat) for pat in config.get("only", ["*"])):
                continue
            config = _bind_params(suite, inst, config)
            for rep in range(1, suite.repetitions + 1):
                tasks.append(Task(
                    id=f"{inst.name}__{config['name']}__r{rep}", suite=suite.name, instance=inst.source,
                    targets=inst.targets, avoid=inst.avoid, config=dict(config), limits=suite.limits,
                    repetition=rep, expected=inst.expected_for(config["name"]),
                ))
    return tasks


def _bind_params(suite: Suite, inst: Instance, config: Mapping[str, Any]) -> dict[str, Any]:
    """Replace a configuration's ``k: $name`` by the instance's ``params: {name: N}``."""
    k = config.get("k")
    if not (isinstance(k, str) and k.startswith("$")):
        return dict(config)
    value = inst.params.get(k[1:])
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise UsageError(f"{suite.path}: configuration {config['name']!r} takes k from the instance's "
                         f"params.{k[1:]}, which instance {inst.name!r} does not give as a whole number >= 1")
    return {**dict(config), "k": value}


def _unknown_keys(where: _Where, keypath: list[str | int], data: Mapping[str, Any], known: Sequence[str]) -> None:
    for key in data:
        if key not in known:
            raise where.error([*keypath, key], "unknown key (expected one of: " + ", ".join(known) + ")")


def _limits(where: _Where, data: Any) -> RunLimits:
    if not isinstance(data, dict):
        raise where.error(["limits"], "expected a mapping with keys time_s, mem_mb")
    _unknown_keys(where, ["limits"], data, LIMIT_KEYS)
    values = {**DEFAULT_LIMITS, **data}
    for key in LIMIT_KEYS:
        value = values[key]
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or value <= 0:
            raise where.error(["limits", key], f"expected a positive number (or null for no limit), got {value!r}")
    mem = values["mem_mb"]
    if mem is not None and not float(mem).is_integer():
        raise where.error(["limits", "mem_mb"], f"expected whole megabytes, got {mem!r}")
    time_s = values["time_s"]
    return RunLimits(time_s=float(time_s) if time_s is not None else None,
                     mem_mb=int(mem) if mem is not None else None)


# -- configurations -----------------------------------------------------------------------------
def _as_bool(where: _Where, keypath: list[str | int], value: Any) -> bool:
    if isinstance(value, bool):
        return value
    text = str(value).strip().lower()
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    raise where.error(keypath, f"expected true or false, got {value!r}")


def _configurations(where: _Where, data: Any, solvers_file: str | None) -> list[dict[str, Any]]:
    if not isinstance(data, list) or not data:
        raise where.error(["configurations"], "expected a non-empty list of configurations")
    out: list[dict[str, Any]] = []
    seen: dict[str, int] = {}
    for i, entry in enumerate(data):
        kp: list[str | int] = ["configurations", i]
        if not isinstance(entry, dict):
            raise where.error(kp, "expected a mapping with at least a name")
        _unknown_keys(where, kp, entry, CONFIG_KEYS)
        name = entry.get("name")
        if not isinstance(name, str) or not _NAME.match(name):
            raise where.error([*kp, "name"], f"expected a file-name-safe name (letters, digits, '.', '-', single '_'), got {name!r}")
        if name in seen:
            raise where.error([*kp, "name"], f"duplicate configuration name {name!r} (first at configurations[{seen[name]}])")
        seen[name] = i
        only = entry.get("only", ["*"])
        if isinstance(only, str):
            only = [only]
        if not isinstance(only, list) or not only or not all(isinstance(x, str) and x for x in only):
            raise where.error([*kp, "only"], f"expected instance-name patterns (e.g. [hallway-*]), got {only!r}")
        conf = _normalise_configuration(where, kp, {k: v for k, v in entry.items() if k != "only"}, solvers_file)
        if only != ["*"]:
            conf["only"] = list(only)
        conf["order"] = i  # the suite's order, kept in every record (reports show configurations so)
        out.append(conf)
    return out


def _normalise_configuration(where: _Where, kp: list[str | int], entry: Mapping[str, Any],
                            solvers_file: str | None) -> dict[str, Any]:
    """Defaults filled in and values checked by the same helpers as the command-line options."""
    name = entry["name"]
    if _as_bool(where, [*kp, "explicit"], entry.get("explicit", False)):
        extra = [k for k in SAT_KEYS if k in entry]
        if extra:
            raise where.error([*kp, extra[0]], "an explicit configuration takes no SAT options")
        return {"name": name, "explicit": True}
    strings = {"solver": "kissat", "encoding": "layered", "controller": "obs"}
    conf: dict[str, Any] = {"name": name, "explicit": False}
    for key, default in strings.items():
        value = entry.get(key, default)
        if not isinstance(value, str) or not value:
            raise where.error([*kp, key], f"expected a name, got {value!r}")
        conf[key] = value
    if conf["encoding"] not in ENCODINGS:
        raise where.error([*kp, "encoding"], f"unknown encoding {conf['encoding']!r} (expected one of: {', '.join(ENCODINGS)})")
    if conf["controller"] not in ("obs", "paper"):
        raise where.error([*kp, "controller"], f"unknown controller {conf['controller']!r} (expected obs or paper)")
    strategy = entry.get("strategy")
    if strategy is not None and strategy not in ("memoryless", "fsc"):
        raise where.error([*kp, "strategy"], f"unknown strategy {strategy!r} (expected memoryless or fsc)")
    max_memory = entry.get("max_memory", 4)
    if isinstance(max_memory, bool) or not isinstance(max_memory, int) or max_memory < 1:
        raise where.error([*kp, "max_memory"], f"expected a whole number >= 1, got {max_memory!r}")
    k_ref = entry.get("k") if isinstance(entry.get("k"), str) and str(entry.get("k")).startswith("$") else None
    for key in ("memory", "k"):
        if key == "k" and k_ref is not None:
            continue  # bound per instance by expand()
        try:
            int_or_auto(entry.get(key), key)
        except UsageError as exc:
            raise where.error([*kp, key], str(exc)) from None
    flags = {key: _as_bool(where, [*kp, key], entry.get(key, default))
             for key, default in (("deterministic", False), ("preprocess", True), ("symmetry", True))}
    memory = entry.get("memory")
    try:
        cls = StrategyClass.from_options(strategy, memory, conf["controller"], flags["deterministic"],
                                         max_memory=max_memory)[0]
    except UsageError as exc:
        raise where.error(kp, str(exc)) from None
    k = "auto" if k_ref or entry.get("k") is None else int_or_auto(entry.get("k"), "k")
    conf.update(
        strategy=cls.kind, memory="auto" if memory == "auto" else cls.memory, max_memory=max_memory,
        k=k_ref or k, **flags, solvers_file=solvers_file,
    )
    if cls.kind == "memoryless":
        conf["controller"] = "obs"
    if _as_bool(where, [*kp, "certify"], entry.get("certify", False)):
        conf["certify"] = True  # only when asked: configurations without it keep their old shape
    if _as_bool(where, [*kp, "prepass"], entry.get("prepass", False)):
        conf["prepass"] = True  # the same: only when asked
    if "jobs" in entry:  # solver runs at once (pomsat solve --jobs): 2 races the k schedule's bounds
        jobs = entry["jobs"]
        if isinstance(jobs, bool) or not isinstance(jobs, int) or not 1 <= jobs <= 2:
            raise where.error([*kp, "jobs"], f"expected 1 or 2 solver runs at once, got {jobs!r}")
        if jobs > 1:
            conf["jobs"] = jobs
    return conf


def task_cores(config: Mapping[str, Any]) -> int:
    """The cores one task of this configuration keeps busy: its ``jobs`` (solver runs at once).

    >>> task_cores({"name": "a"}), task_cores({"name": "b", "jobs": 2})
    (1, 2)
    """
    return int(config.get("jobs") or 1)


def _check_solvers(where: _Where, configurations: Sequence[Mapping[str, Any]], solvers_file: str | None) -> None:
    """Every solver named must have a registry entry (whether its binary is found is the run's business)."""
    if all(c["explicit"] for c in configurations):
        return
    from pomsat.runners.solvers.registry import load_registry  # noqa: PLC0415  (loaded on first use: keeps the import light and the module graph acyclic)

    registry = load_registry(solvers_file)
    for i, c in enumerate(configurations):
        if not c["explicit"] and c["solver"] not in registry:
            raise where.error(["configurations", i, "solver"],
                              f"unknown solver {c['solver']!r} (known: {', '.join(registry.names()) or 'none'})")
        if c.get("certify"):
            from pomsat.runners.solvers.proof_check import require_proofs  # noqa: PLC0415  (loaded on first use: keeps the import light and the module graph acyclic)

            try:
                require_proofs(registry.get(c["solver"]), registry)
            except UsageError as exc:
                raise where.error(["configurations", i, "certify"], str(exc)) from None


# -- instances ----------------------------------------------------------------------------------
def _repo_root(start: Path) -> Path:
    for d in (start, *start.parents):
        if (d / "pyproject.toml").exists() or (d / ".git").exists():
            return d
    return Path.cwd()


def _resolve_file(text: str, suite_dir: Path) -> Path | None:
    p = Path(os.path.expanduser(text))
    if p.is_absolute():
        return p if p.exists() else None
    for base in (suite_dir, _repo_root(suite_dir)):
        if (base / p).exists():
            return (base / p).resolve()
    return None


def _glob(pattern: str, suite_dir: Path) -> list[Path]:
    pattern = os.path.expanduser(pattern)
    bases = [Path("/")] if os.path.isabs(pattern) else [suite_dir, _repo_root(suite_dir)]
    for base in bases:
        hits = sorted(glob.glob(str(base / pattern), recursive=True))
        files = [Path(h).resolve() for h in hits if os.path.isfile(h)]
        if files:
            return files
    return []


def _specs(where: _Where, kp: list[str | int], value: Any) -> tuple[str, ...]:
    if value is None:
        return ()
    if isinstance(value, str):
        return (value,)
    if isinstance(value, list) and all(isinstance(v, str) for v in value):
        return tuple(value)
    raise where.error(kp, f"expected a spec or a list of specs (label:NAME, obs:NAME, states:a,b), got {value!r}")


def _expected(where: _Where, kp: list[str | int], value: Any, config_names: Sequence[str]) -> dict[str, str]:
    if value is None:
        return {}
    if isinstance(value, str):
        value = {"*": value}
    if not isinstance(value, dict):
        raise where.error(kp, f"expected an answer ({', '.join(EXPECTABLE)}) or a mapping configuration -> answer")
    for key, answer in value.items():
        if key != "*" and key not in config_names:
            raise where.error([*kp, key], f"no configuration named {key!r} (known: {', '.join(config_names)}, or '*')")
        if answer not in EXPECTABLE:
            raise where.error([*kp, key] if len(value) > 1 or key != "*" else kp,
                              f"unknown answer {answer!r} (expected one of: {', '.join(EXPECTABLE)})")
    return dict(value)


@dataclass(frozen=True)
class _Entry:
    """One instance as listed (a glob gives several), before names are settled."""

    source: str
    file: Path | None
    name: str | None
    targets: tuple[str, ...]
    avoid: tuple[str, ...]
    expected: dict[str, str] = field(hash=False)
    params: dict[str, Any] = field(default_factory=dict, hash=False)
    keypath: tuple[str | int, ...] = ()


def _instances(where: _Where, data: Any, suite_dir: Path, config_names: Sequence[str]) -> list[Instance]:
    if not isinstance(data, list) or not data:
        raise where.error(["instances"], "expected a non-empty list of model files, globs or family specs")
    found: list[_Entry] = []
    for i, entry in enumerate(data):
        found += _instance_entries(where, i, entry, suite_dir, config_names)
    names = _file_names([e.file for e in found if e.file is not None and e.name is None])
    instances: list[Instance] = []
    first: dict[str, _Entry] = {}
    for e in found:
        name = e.name or names[e.file]  # type: ignore[index]
        if name in first:
            raise where.error(list(e.keypath), f"instance name {name!r} is also the name of {first[name].source} "
                                               f"(instances[{first[name].keypath[1]}]); give one of them a name:")
        first[name] = e
        instances.append(Instance(source=e.source, name=name, targets=e.targets, avoid=e.avoid, expected=e.expected,
                                  params=e.params))
    return instances


def _instance_entries(where: _Where, i: int, entry: Any, suite_dir: Path,
                      config_names: Sequence[str]) -> list[_Entry]:
    kp: list[str | int] = ["instances", i]
    if isinstance(entry, str):
        entry = {"model": entry}
        model_kp = kp
    elif isinstance(entry, dict):
        _unknown_keys(where, kp, entry, INSTANCE_KEYS)
        model_kp = [*kp, "model"]
    else:
        raise where.error(kp, "expected a model file, glob, family spec, or a mapping with key model")
    model = entry.get("model")
    if not isinstance(model, str) or not model:
        raise where.error(model_kp, "expected a model file, glob or family spec")
    name = entry.get("name")
    if name is not None and (not isinstance(name, str) or not _NAME.match(name)):
        raise where.error([*kp, "name"], f"expected a file-name-safe name, got {name!r}")
    params = entry.get("params") or {}
    if not isinstance(params, dict):
        raise where.error([*kp, "params"], f"expected a mapping of names to values, got {params!r}")
    common = dict(params=dict(params), targets=_specs(where, [*kp, "target"], entry.get("target")),
                  avoid=_specs(where, [*kp, "avoid"], entry.get("avoid")),
                  expected=_expected(where, [*kp, "expected"], entry.get("expected"), config_names),
                  keypath=tuple(kp))
    if _GLOB_CHARS.search(model):
        files = _glob(model, suite_dir)
        if not files:
            raise where.error(model_kp, f"the pattern {model!r} matches no file (relative to {suite_dir} or the repo)")
        if name is not None and len(files) > 1:
            raise where.error([*kp, "name"], f"one name for the {len(files)} files the pattern matches")
        return [_Entry(source=str(f), file=f, name=name, **common) for f in files]  # type: ignore[arg-type]
    resolved = _resolve_file(model, suite_dir)
    if resolved is not None:
        return [_Entry(source=str(resolved), file=resolved, name=name, **common)]  # type: ignore[arg-type]
    if _FAMILY_SPEC.match(model):
        return [_Entry(source=model, file=None, name=name or _slug(model.replace(":", "-")), **common)]  # type: ignore[arg-type]
    raise where.error(model_kp, f"no such file {model!r} (relative to {suite_dir} or the repo), "
                                "and not a family spec FAMILY:PRESET")


def _slug(text: str) -> str:
    slug = re.sub(r"[^A-Za-z0-9._-]+", "-", text).strip("-.") or "instance"
    return re.sub(r"_{2,}", "_", slug)


def _file_names(files: Sequence[Path]) -> dict[Path, str]:
    """Each file's name: its stem, prefixed by as many parent folders as needed to be unique."""
    unique = sorted(set(files))
    depth = {f: 1 for f in unique}
    while True:
        names = {f: _slug("-".join([*f.parent.parts[len(f.parent.parts) - depth[f] + 1:], f.stem])) for f in unique}
        clash = {}
        for f, n in names.items():
            clash.setdefault(n, []).append(f)
        grown = False
        for group in clash.values():
            if len(group) > 1:
                for f in group:
                    if depth[f] <= len(f.parent.parts):
                        depth[f] += 1
                        grown = True
        if not grown:
            return names
