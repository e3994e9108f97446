"""The layer order of pomsat's own modules (docs/architecture.md), checked on their source.

``compiler/`` is pure and imports nothing of ``runners/``; ``runners/`` is a chain of layers,
each importing only the layers below it (and ``compiler``): process <- solvers <- solve <-
experiments <- report <- cli. ``src/pomsat`` (the public API) may import anything. Every import
counts, at the top of a module or inside a function: a lazy import against the order is still an
edge against it.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

#: runners' layers, lowest first
LAYERS = ("process", "solvers", "solve", "experiments", "report", "cli")


def _layer(module: str) -> tuple[str, int] | None:
    """``pomsat.runners.solve.race`` -> ("runners", 2); compiler modules -> ("compiler", -1)."""
    parts = module.split(".")
    if parts[:2] == ["pomsat", "compiler"]:
        return ("compiler", -1)
    if parts[:2] == ["pomsat", "runners"]:
        if len(parts) == 2 or parts[2] not in LAYERS:
            return ("runners", len(LAYERS))  # runners/__init__, __main__: the top
        return ("runners", LAYERS.index(parts[2]))
    return None


def _module_of(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    return "pomsat." + ".".join(rel.parts).removesuffix(".__init__")


def _imports(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text(), str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append((node.lineno, node.module))
            found += [(node.lineno, f"{node.module}.{a.name}") for a in node.names]
    return found


def _sources(folder: str) -> list[Path]:
    return sorted((ROOT / folder).rglob("*.py"))


def _shown(path: Path) -> str:
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else path.name


def violations(sources: list[tuple[Path, str]] | None = None) -> list[str]:
    """Every import against the order, as ``file:line: what``; ``sources``: (file, module name)
    pairs to check instead of the tree (the rule's own tests: probes outside the source tree,
    so that no other test, running at the same time, ever sees them)."""
    bad = []
    if sources is None:
        sources = [(path, _module_of(path)) for path in _sources("compiler") + _sources("runners")]
    for path, module in sources:
        me = _layer(module)
        assert me is not None
        for line, name in _imports(path):
            other = _layer(name)
            if other is None:
                continue
            if me[0] == "compiler" and other[0] == "runners":
                bad.append(f"{_shown(path)}:{line}: compiler imports {name}")
            elif me[0] == "runners" and other[0] == "runners" and other[1] > me[1]:
                bad.append(f"{_shown(path)}:{line}: layer {LAYERS[me[1]] if me[1] < len(LAYERS) else 'top'} "
                           f"imports {name} (layer {LAYERS[other[1]] if other[1] < len(LAYERS) else 'top'})")
    return bad


def test_no_module_imports_against_the_layer_order() -> None:
    assert violations() == []


def test_every_runners_module_is_in_a_layer() -> None:
    loose = [p.name for p in (ROOT / "runners").glob("*.py") if p.name not in ("__init__.py", "__main__.py")]
    assert loose == [], "a module directly under runners/ belongs in one of the layers " + ", ".join(LAYERS)


@pytest.mark.parametrize("line, expected", [
    ("from pomsat.runners.cli.options import ENCODINGS", True),
    ("from pomsat.runners.process.executor import Limits", False),
    ("from pomsat.compiler.model import Pomdp", False),
])
def test_the_check_sees_an_upward_edge(tmp_path: Path, line: str, expected: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    """The rule itself: a solve-layer module importing the cli layer is reported."""
    probe = tmp_path / "_layer_probe.py"
    probe.write_text(line + "\n")
    assert bool(violations([(probe, "pomsat.runners.solve._layer_probe")])) == expected


def test_compiler_importing_runners_is_reported(tmp_path: Path) -> None:
    probe = tmp_path / "_layer_probe.py"
    probe.write_text("def f():\n    from pomsat.runners.process import executor\n")
    found = violations([(probe, "pomsat.compiler._layer_probe")])
    assert found and "compiler imports" in found[0]


#: the modules that may start a process (docs/architecture.md "Who may start a process"): the
#: process layer's doors, and two named exceptions that run a tool of their own with a timeout
STARTS_PROCESSES = frozenset({
    "runners/process/executor.py", "runners/process/supervisor.py", "runners/process/child.py",
    "runners/process/forked.py", "runners/process/pool.py",
    "runners/report/draw.py",  # graphviz's dot, for a controller picture
    "runners/experiments/slurm/io.py",  # sbatch, squeue, scontrol
})
_SPAWNING_MODULES = ("subprocess", "multiprocessing", "pty")
_SPAWNING_CALLS = ("fork", "forkpty", "system", "popen", "spawnv", "spawnve", "spawnl", "posix_spawn",
                   "posix_spawnp", "execv", "execve", "execvp", "execvpe", "execl", "execle", "execlp", "execlpe")


def starters(paths: list[Path], root: Path = ROOT) -> dict[str, list[str]]:
    """Per module: the lines where it imports a process-starting module or calls ``os.fork`` & co."""
    found: dict[str, list[str]] = {}
    for path in paths:
        tree = ast.parse(path.read_text(), str(path))
        for node in ast.walk(tree):
            what = None
            if isinstance(node, ast.Import):
                what = next((a.name for a in node.names if a.name.split(".")[0] in _SPAWNING_MODULES), None)
            elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] in _SPAWNING_MODULES:
                what = node.module
            elif (isinstance(node, ast.Attribute) and node.attr in _SPAWNING_CALLS
                  and isinstance(node.value, ast.Name) and node.value.id == "os"):
                what = f"os.{node.attr}"
            if what is not None:
                found.setdefault(path.relative_to(root).as_posix(), []).append(f"{node.lineno}: {what}")
    return found


def test_only_the_named_modules_start_processes() -> None:
    found = starters(_sources("compiler") + _sources("runners") + _sources("src"))
    assert {m: lines for m, lines in found.items() if m not in STARTS_PROCESSES} == {}


def test_the_process_check_sees_a_fork(tmp_path: Path) -> None:
    (tmp_path / "forks.py").write_text("import os\n\ndef f():\n    return os.fork()\n")
    (tmp_path / "runs.py").write_text("def f():\n    from subprocess import run\n    return run\n")
    (tmp_path / "pure.py").write_text("import os\n\ndef f():\n    return os.getpid()\n")
    assert sorted(starters(sorted(tmp_path.glob("*.py")), tmp_path)) == ["forks.py", "runs.py"]
