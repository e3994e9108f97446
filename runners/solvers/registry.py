"""The solver registry: which SAT solvers pomsat knows, how to find and call them.

Adding or changing a solver is a YAML edit, never code. The packaged ``solvers.yaml`` is read
first, then the file named by the environment variable ``POMSAT_SOLVERS`` (several files may be
separated by ``os.pathsep``), then a user file (``--solvers FILE``); a later file adds entries or
overrides single keys of an entry with the same name. File format::

    solvers:
      NAME:
        binary: [kissat, {package: sage_wheels, file: bin/kissat}]  # alternatives, in order
        args: ["-q", "{cnf}"]              # required; must use {cnf}; may use {model_file}
        convention: competition            # a key of pomsat.runners.solvers.conventions.PARSERS
        time_limit_args: ["--time={time_limit}"]   # optional parts, added only when the value
        seed_args: ["--seed={seed}"]               #   is given, right after the binary
        sat_args: ["--sat"]                # optional: added for a run expected to be SAT (the
                                           #   larger bound of a race), right after the binary
        proof: drat-text                   # drat-binary | drat-text | frat | none (default)
        proof_args: ["--no-binary", "{proof}"]     # appended at the end when a proof is asked
        version_args: ["--version"]        # optional; no version query without it
        version_regex: "version (\\S+)"    # optional; group 1 (or the match), else first line
        soft_signal: SIGTERM               # sent first at a time limit; SIGINT for minisat
        compressed: [gz, xz]               # compressed inputs it reads itself (others: unpacked)
        sat_partner: cadical               # optional: another entry's name; it runs a k race's larger
                                           #   bound, and this entry joins it there once the smaller
                                           #   bound is refuted (runners/solve/race.py); first answer wins
        incremental: cadical195            # optional: a python-sat solver name; pomsat solve then
                                           #   solves a k schedule in one child, incrementally
                                           #   (runners/solve/incremental.py); files still go to binary
        description: "..."

A binary alternative is a name looked up on PATH (``kissat``), a path (contains ``/``; relative
to the YAML file's folder; ``~`` expanded), or ``{name: N}``, ``{path: P}``,
``{package: PKG, file: F}`` (a file inside an installed Python package, found without importing
it), or ``{module: M, requires: PKG}`` (a Python program run as ``python -P -m M`` by this
interpreter, never from the current folder (:mod:`pomsat.runners.process.pycommand`); found when
``PKG``, a top-level package, can be imported: ``pysat-*`` need python-sat). ``{time_limit}`` is rendered in whole seconds (rounded up), ``{seed}`` as an integer; seed 0
means the solver's own default, so ``seed_args`` are only added for a nonzero seed. ``{{`` and
``}}`` stand for literal braces.
"""

from __future__ import annotations

import importlib.resources
import importlib.util
import math
import os
import re
import shutil
import signal
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

import yaml

from pomsat.compiler.formats import yaml_limits
from pomsat.compiler.errors import UsageError
from pomsat.runners.process.pycommand import python_argv
from pomsat.runners.solvers.conventions import PARSERS

ENV_VAR = "POMSAT_SOLVERS"
PROOF_FORMATS = ("drat-binary", "drat-text", "frat", "none")
COMPRESSIONS = ("gz", "xz", "bz2")
VERSION_TIMEOUT_S = 5.0

_KEYS = {
    "binary", "args", "convention", "time_limit_args", "seed_args", "proof", "proof_args",
    "version_args", "version_regex", "soft_signal", "compressed", "description", "incremental", "sat_args",
    "sat_partner",
}
_REQUIRED = ("binary", "args", "convention")
_BASE_PLACEHOLDERS = frozenset({"cnf", "model_file"})
#: placeholders each template list may use
_ALLOWED = {
    "args": _BASE_PLACEHOLDERS,
    "time_limit_args": _BASE_PLACEHOLDERS | {"time_limit"},
    "seed_args": _BASE_PLACEHOLDERS | {"seed"},
    "sat_args": _BASE_PLACEHOLDERS,
    "proof_args": _BASE_PLACEHOLDERS | {"proof"},
    "version_args": frozenset(),
}
_TOKEN = re.compile(r"\{\{|\}\}|\{([A-Za-z_][A-Za-z0-9_]*)\}|[{}]")
_SIGNALS = {"SIGINT": signal.SIGINT, "SIGTERM": signal.SIGTERM, "SIGHUP": signal.SIGHUP,
            "SIGUSR1": signal.SIGUSR1, "SIGUSR2": signal.SIGUSR2, "SIGKILL": signal.SIGKILL}


def _placeholders(template: str) -> list[str] | None:
    """Names used in ``template``, or None if its braces are unbalanced."""
    names = []
    for m in _TOKEN.finditer(template):
        text = m.group(0)
        if text in ("{{", "}}"):
            continue
        if m.group(1) is None:
            return None
        names.append(m.group(1))
    return names


def _render(template: str, values: Mapping[str, str]) -> str:
    def sub(m: re.Match[str]) -> str:
        text = m.group(0)
        if text == "{{":
            return "{"
        if text == "}}":
            return "}"
        return values[m.group(1)]

    return _TOKEN.sub(sub, template)


@dataclass(frozen=True)
class BinarySpec:
    """One way of finding a solver's executable."""

    kind: str  # "name" (on PATH), "path", "package", or "module" (a Python program: python -P -m value)
    value: str
    file: str | None = None  # the package's file; for a module, the top-level package it requires
    base_dir: str | None = None  # folder of the YAML file that named it (for relative paths)

    def find(self) -> str | None:
        """The executable (for a module: this interpreter, when the module and what it requires import)."""
        if self.kind == "module":
            return sys.executable if all(_importable(m) for m in (self.value, self.file) if m) else None
        if self.kind == "name":
            found = shutil.which(self.value)
            return os.path.abspath(found) if found else None
        if self.kind == "path":
            path = Path(os.path.expanduser(self.value))
            if not path.is_absolute() and self.base_dir:
                path = Path(self.base_dir) / path
            return _executable(path)
        try:
            spec = importlib.util.find_spec(self.value)
        except (ImportError, ValueError):
            return None
        if spec is None:
            return None
        roots = list(spec.submodule_search_locations or [])
        if not roots and spec.origin:
            roots = [os.path.dirname(spec.origin)]
        for root in roots:
            found = _executable(Path(root) / (self.file or ""))
            if found:
                return found
        return None

    def command(self, found: str) -> list[str]:
        """The start of the command line once :meth:`find` gave ``found``."""
        return python_argv(self.value, python=found) if self.kind == "module" else [found]

    def describe(self) -> str:
        if self.kind == "module":
            return f"Python module {self.value}" + (f" (needs Python package {self.file})" if self.file else "")
        if self.kind == "package":
            return f"{self.file} in Python package {self.value}"
        return f"{self.value} on PATH" if self.kind == "name" else self.value


def _importable(module: str) -> bool:
    """Can ``module`` be imported (found without running it; a dotted name imports its parents)?

    >>> _importable("json"), _importable("no_such_module_pomsat")
    (True, False)
    """
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def _executable(path: Path) -> str | None:
    if path.is_file() and os.access(path, os.X_OK):
        return os.path.abspath(path)  # not resolve(): keep the name the user gave, symlink or not
    return None


#: versions already asked: (binary path, its mtime, version args, regex) -> version
_VERSIONS: dict[tuple[str, float, tuple[str, ...], str | None], str | None] = {}


@dataclass(frozen=True)
class SolverEntry:
    """One registry entry (see the module docstring for the meaning of each field)."""

    name: str
    binary: tuple[BinarySpec, ...]
    args: tuple[str, ...]
    convention: str
    time_limit_args: tuple[str, ...] = ()
    seed_args: tuple[str, ...] = ()
    proof: str = "none"
    proof_args: tuple[str, ...] = ()
    version_args: tuple[str, ...] = ()
    version_regex: str | None = None
    soft_signal: int = signal.SIGTERM
    compressed: tuple[str, ...] = ()
    description: str = ""
    source: str = ""  # the file(s) that defined it
    #: a python-sat solver name: ``pomsat solve`` runs the k schedule in it incrementally
    incremental: str | None = None
    #: another entry started beside this one on a race's larger bound once the smaller is refuted
    sat_partner: str | None = None
    #: arguments for a run expected to be SAT (kissat's ``--sat``)
    sat_args: tuple[str, ...] = ()

    def resolve(self) -> str | None:
        """Absolute path of the first binary alternative found, or None."""
        for spec in self.binary:
            found = spec.find()
            if found:
                return found
        return None

    def require(self) -> str:
        """Like :meth:`resolve`, but a UsageError saying what was tried if nothing is found."""
        return self.command()[0]

    def command(self) -> list[str]:
        """The start of a run's command line: the binary found (``python -P -m M`` for a module).

        A UsageError saying what was tried if nothing is found.
        """
        for spec in self.binary:
            found = spec.find()
            if found:
                return spec.command(found)
        tried = "; ".join(spec.describe() for spec in self.binary)
        raise UsageError(f"solver {self.name!r}: binary not found (tried {tried})")

    def uses_model_file(self) -> bool:
        return any("model_file" in (_placeholders(t) or ()) for t in self.args)

    def reads(self, path: str | os.PathLike[str]) -> bool:
        """Can the solver read this file as it is (plain, or a compression it lists)?"""
        suffix = str(path).rsplit(".", 1)[-1]
        return suffix not in COMPRESSIONS or suffix in self.compressed

    def argv(self, cnf: str | os.PathLike[str], model_file: str | os.PathLike[str],
             proof: str | os.PathLike[str] | None = None, time_limit: float | None = None,
             seed: int = 0, seek_sat: bool = False) -> list[str]:
        """The command line for one run (the binary must be found).

        A proof asked of a solver that writes none is refused first, installed or not.
        ``seek_sat``: the run is expected to be SAT (``sat_args`` are added).
        """
        if proof is not None and self.proof == "none":
            raise UsageError(f"solver {self.name!r} writes no proofs (proof: none in {self.source})")
        values = {"cnf": os.fspath(cnf), "model_file": os.fspath(model_file)}
        optional: list[str] = []
        if time_limit is not None and self.time_limit_args:
            values["time_limit"] = str(max(1, math.ceil(time_limit)))
            optional += [_render(t, values) for t in self.time_limit_args]
        if seed and self.seed_args:
            values["seed"] = str(int(seed))
            optional += [_render(t, values) for t in self.seed_args]
        if seek_sat:
            optional += [_render(t, values) for t in self.sat_args]
        out = [*self.command(), *optional, *(_render(t, values) for t in self.args)]
        if proof is not None:
            values["proof"] = os.fspath(proof)
            out += [_render(t, values) for t in self.proof_args]
        return out

    def version(self) -> str | None:
        """The solver's version, asked once per binary (5 s limit); None if it has no way to tell."""
        path = self.resolve()
        if path is None or not self.version_args:
            return None
        key = (path, os.stat(path).st_mtime, self.version_args, self.version_regex)
        if key not in _VERSIONS:
            _VERSIONS[key] = self._ask_version(path)
        return _VERSIONS[key]

    def _ask_version(self, path: str) -> str | None:
        from pomsat.runners.process.executor import Limits, execute  # noqa: PLC0415  (the executor imports nothing from here)

        with tempfile.TemporaryDirectory(prefix="pomsat-version-") as tmp:
            outcome = execute([*self.command(), *self.version_args], Limits(wall_s=VERSION_TIMEOUT_S, max_output_mb=1),
                              Path(tmp), name="version")
            text = "" if outcome.limit else outcome.stdout_text() + "\n" + outcome.stderr_text()
        if outcome.limit is not None:
            return None
        if self.version_regex:
            m = re.search(self.version_regex, text)
            if m is None:
                return None
            return (m.group(1) if m.groups() else m.group(0)).strip() or None
        for line in text.splitlines():
            if line.strip():
                return line.strip()
        return None


class Registry:
    """Solver entries by name, in the order the files define them."""

    def __init__(self, entries: Iterable[SolverEntry], files: Iterable[str] = ()) -> None:
        self._entries = {e.name: e for e in entries}
        self.files = list(files)

    def names(self) -> list[str]:
        return list(self._entries)

    def get(self, name: str) -> SolverEntry:
        try:
            return self._entries[name]
        except KeyError:
            known = ", ".join(self._entries) or "none"
            raise UsageError(f"unknown solver {name!r} (known: {known})") from None

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[SolverEntry]:
        return iter(self._entries.values())

    def __len__(self) -> int:
        return len(self._entries)


def default_file() -> Path:
    """The registry shipped with pomsat (``runners/data/solvers.yaml``)."""
    return Path(str(importlib.resources.files("pomsat.runners") / "data" / "solvers.yaml"))


def _fail(path: str, entry: str | None, key: str | None, message: str) -> UsageError:
    where = path
    if entry is not None:
        where += f": solver {entry!r}"
    if key is not None:
        where += f": key {key!r}"
    return UsageError(f"{where}: {message}")


def _string_list(value: Any, path: str, entry: str, key: str) -> tuple[str, ...]:
    if isinstance(value, str) or not isinstance(value, list) or \
            not all(isinstance(v, (str, int, float)) and not isinstance(v, bool) for v in value):
        raise _fail(path, entry, key, "must be a list of strings")
    return tuple(str(v) for v in value)


def _templates(value: Any, path: str, entry: str, key: str) -> tuple[str, ...]:
    items = _string_list(value, path, entry, key)
    for item in items:
        names = _placeholders(item)
        if names is None:
            raise _fail(path, entry, key, f"unbalanced braces in {item!r} (write {{{{ or }}}} for a literal brace)")
        for name in names:
            if name not in _ALLOWED[key]:
                allowed = ", ".join("{" + n + "}" for n in sorted(_ALLOWED[key])) or "none"
                raise _fail(path, entry, key, f"unknown placeholder {{{name}}} in {item!r} (allowed here: {allowed})")
    return items


def _binary(value: Any, path: str, entry: str) -> tuple[BinarySpec, ...]:
    base = os.path.dirname(os.path.abspath(path))
    items = value if isinstance(value, list) else [value]
    specs = []
    for item in items:
        if isinstance(item, str) and item:
            kind = "path" if ("/" in item or item.startswith("~")) else "name"
            specs.append(BinarySpec(kind, item, base_dir=base))
        elif isinstance(item, dict) and set(item) in ({"name"}, {"path"}, {"package", "file"}, {"module"},
                                                      {"module", "requires"}) and \
                all(isinstance(v, str) and v for v in item.values()):
            if "module" in item:
                specs.append(BinarySpec("module", item["module"], item.get("requires")))
            elif "package" in item:
                specs.append(BinarySpec("package", item["package"], item["file"]))
            else:
                kind = next(iter(item))
                specs.append(BinarySpec(kind, item[kind], base_dir=base))
        else:
            raise _fail(path, entry, "binary",
                        f"{item!r} is not a name, a path, {{name: N}}, {{path: P}}, {{package: PKG, file: F}} "
                        "or {module: M, requires: PKG}")
    if not specs:
        raise _fail(path, entry, "binary", "no alternative given")
    return tuple(specs)


def _fields(raw: Mapping[str, Any], path: str, entry: str) -> dict[str, Any]:
    """Validate one file's keys of one entry and convert them to SolverEntry fields."""
    out: dict[str, Any] = {}
    for key, value in raw.items():
        if key not in _KEYS:
            raise _fail(path, entry, str(key), f"unknown key (known: {', '.join(sorted(_KEYS))})")
        if key == "binary":
            out[key] = _binary(value, path, entry)
        elif key in _ALLOWED:
            out[key] = _templates(value, path, entry, key)
        elif key == "convention":
            if value not in PARSERS:
                raise _fail(path, entry, key, f"unknown convention {value!r} (known: {', '.join(PARSERS)})")
            out[key] = value
        elif key == "proof":
            if value not in PROOF_FORMATS:
                raise _fail(path, entry, key, f"{value!r} is not one of {', '.join(PROOF_FORMATS)}")
            out[key] = value
        elif key == "soft_signal":
            if value not in _SIGNALS:
                raise _fail(path, entry, key, f"{value!r} is not one of {', '.join(_SIGNALS)}")
            out[key] = int(_SIGNALS[value])
        elif key == "compressed":
            items = _string_list(value, path, entry, key)
            bad = [c for c in items if c not in COMPRESSIONS]
            if bad:
                raise _fail(path, entry, key, f"{bad[0]!r} is not one of {', '.join(COMPRESSIONS)}")
            out[key] = items
        elif key == "version_regex":
            if not isinstance(value, str):
                raise _fail(path, entry, key, "must be a string")
            try:
                re.compile(value)
            except re.error as exc:
                raise _fail(path, entry, key, f"bad regular expression: {exc}") from None
            out[key] = value
        elif key == "description":
            out[key] = str(value)
        elif key == "sat_partner":
            if not isinstance(value, str) or not value or value == entry:
                raise _fail(path, entry, key, "must name another solver of the registry (e.g. cadical)")
            out[key] = value
        elif key == "incremental":
            if not isinstance(value, str) or not value:
                raise _fail(path, entry, key, "must be a python-sat solver name (e.g. cadical195)")
            out[key] = value
    return out


def _check_entry(fields: dict[str, Any], sources: dict[str, str], entry: str) -> None:
    """Cross-key rules, checked once all files are merged."""
    for key in _REQUIRED:
        if key not in fields:
            raise _fail(sources.get("", "?"), entry, key, "missing (required: binary, args, convention)")
    if not any("cnf" in (_placeholders(t) or ()) for t in fields["args"]):
        raise _fail(sources["args"], entry, "args", "must contain {cnf}")
    proof = fields.get("proof", "none")
    proof_args = fields.get("proof_args", ())
    if proof != "none" and not any("proof" in (_placeholders(t) or ()) for t in proof_args):
        raise _fail(sources.get("proof_args", sources["proof"]), entry, "proof_args",
                    f"must contain {{proof}} since proof is {proof}")


def _read(path: str) -> dict[str, Any]:
    try:
        with open(path, encoding="utf-8") as f:
            data = yaml_limits.safe_load(f.read(), path)
    except FileNotFoundError:
        raise UsageError(f"{path}: solver registry file not found") from None
    except yaml.YAMLError as exc:
        raise UsageError(f"{path}: not valid YAML: {exc}") from None
    if data is None:
        return {}
    if not isinstance(data, dict) or set(data) - {"solvers"}:
        raise _fail(path, None, None, "expected a mapping with the single key 'solvers'")
    solvers = data.get("solvers") or {}
    if not isinstance(solvers, dict):
        raise _fail(path, None, "solvers", "must map solver names to entries")
    for name, raw in solvers.items():
        if not isinstance(name, str) or not name or not isinstance(raw, dict):
            raise _fail(path, str(name), None, "an entry must be a mapping of keys")
    return solvers


def registry_files(user_file: str | os.PathLike[str] | None = None) -> list[str]:
    """The registry files read, in order: packaged default, $POMSAT_SOLVERS, user file."""
    files = [str(default_file())]
    env = os.environ.get(ENV_VAR, "")
    files += [p for p in env.split(os.pathsep) if p]
    if user_file is not None:
        files.append(os.fspath(user_file))
    return files


def load_registry(user_file: str | os.PathLike[str] | None = None) -> Registry:
    """Read the packaged registry, then $POMSAT_SOLVERS, then ``user_file``."""
    files = registry_files(user_file)
    merged: dict[str, dict[str, Any]] = {}
    sources: dict[str, dict[str, str]] = {}
    for path in files:
        for name, raw in _read(path).items():
            fields = _fields(raw, path, name)
            merged.setdefault(name, {}).update(fields)
            src = sources.setdefault(name, {"": path})
            src.update({key: path for key in fields})
            src[""] = path
    entries = []
    for name, fields in merged.items():
        _check_entry(fields, sources[name], name)
        files_used = sorted(set(sources[name].values()), key=files.index)
        entries.append(SolverEntry(name=name, source=", ".join(files_used), **fields))
    return Registry(entries, files)
