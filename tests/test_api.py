"""The public API: ``from pomsat import load_model, solve, verify`` as the README shows it, one
installed import name (no top-level ``compiler``/``runners``), and no import cycle in the package."""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

import pomsat
from pomsat.compiler.result import NO_STRATEGY, WINNING
from pomsat.runners.solve.search import SolveResult

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = {"pomsat": ROOT / "pomsat", "pomsat.compiler": ROOT / "compiler", "pomsat.runners": ROOT / "runners"}


def readme_python_api() -> str:
    section = (ROOT / "README.md").read_text().split("## Python API", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```python\n(.*?)```", section, re.S)
    assert block, "no python block in the README's Python API section"
    return block.group(1)


def test_readme_python_api_runs_as_written(tmp_path: Path) -> None:
    script = tmp_path / "api.py"
    script.write_text(readme_python_api())
    proc = subprocess.run([sys.executable, str(script)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("winning True fsc-obs-mu") or proc.stdout.startswith("winning True memoryless")
    assert '"answer": "winning"' in proc.stdout


def test_public_names() -> None:
    for name in ("load_model", "solve", "verify", "from_dict", "StrategyClass", "Strategy", "SolveResult",
                 "SolveRequest", "explicit", "read_strategy", "write_strategy", "UsageError", "__version__"):
        assert name in pomsat.__all__ and getattr(pomsat, name) is not None, name
    with pytest.raises(AttributeError):
        pomsat.no_such_name  # noqa: B018


def test_solve_result_to_json_is_the_cli_json(tmp_path: Path) -> None:
    """The typed result and ``pomsat solve --json`` agree key for key (times and paths aside)."""
    result = pomsat.solve(ROOT / "examples" / "paper-m3.yaml", memory=2, encoding="rank")
    assert isinstance(result, SolveResult) and result.answer == WINNING and result.strategy is not None
    proc = subprocess.run([sys.executable, "-m", "pomsat", "solve", str(ROOT / "examples" / "paper-m3.yaml"),
                           "--memory", "2", "--encoding", "rank", "--json"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    import json

    cli, api = json.loads(proc.stdout), json.loads(result.to_json())
    assert list(cli) == list(api)
    for record in (cli, api):  # the memoryless pass's wall time is a time, too
        record.get("prepass", {}).pop("wall_s", None)
    for key in cli:
        if key not in ("times", "attempts", "solver"):
            assert cli[key] == api[key], key
    assert [a["gbd_hash"] for a in cli["attempts"]] == [a["gbd_hash"] for a in api["attempts"]]


def test_solve_keywords_are_checked() -> None:
    with pytest.raises(pomsat.UsageError, match="memory must be at least 1"):
        pomsat.solve("examples/paper-m1.yaml", memory=0)
    assert pomsat.solve(ROOT / "examples" / "paper-m2.yaml").answer == NO_STRATEGY


def _imports(path: Path, package: str) -> set[str]:
    """The pomsat modules a source file imports (absolute imports; the package uses no relative ones)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found.update(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level:
            raise AssertionError(f"{path}: relative import")
    return {m for m in found if m == "pomsat" or m.startswith("pomsat.")}


def _module_graph() -> dict[str, set[str]]:
    files: dict[str, Path] = {}
    for package, folder in PACKAGES.items():
        for path in folder.rglob("*.py"):
            rel = path.relative_to(folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            files[".".join([package, *parts])] = path
    return {name: {m for m in _imports(path, name) if m in files and m != name} for name, path in files.items()}


def test_the_import_graph_has_no_cycle() -> None:
    """Module-level and function-level imports alike: a cycle is a design knot, not an accident."""
    graph = _module_graph()
    assert "pomsat.compiler.model" in graph and "pomsat.runners.cli.main" in graph
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycle = stack[stack.index(nxt):] + [nxt]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node)


def test_the_pure_half_imports_nothing_impure() -> None:
    graph = _module_graph()
    for name, deps in graph.items():
        if name.startswith("pomsat.compiler"):
            assert not [d for d in deps if d.startswith("pomsat.runners") or d == "pomsat.api"], name


@pytest.mark.slow
def test_installed_pomsat_is_one_import_name(tmp_path: Path) -> None:
    """``pip install .`` (not editable) gives ``pomsat`` and nothing called ``compiler``/``runners``."""
    target = tmp_path / "site"
    build = tmp_path / "build"
    shutil_copy = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-z"], capture_output=True, check=True)
    for rel in shutil_copy.stdout.decode().split("\0"):
        if rel and (ROOT / rel).is_file():
            dst = build / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            dst.write_bytes((ROOT / rel).read_bytes())
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q",
                           "--target", str(target), str(build)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert (target / "pomsat" / "compiler" / "result.py").is_file()
    assert not (target / "compiler").exists() and not (target / "runners").exists()
    # the dependencies from this interpreter's site-packages, pomsat only from the target folder
    deps = sysconfig.get_paths()["purelib"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(target), deps]), "PYTHONNOUSERSITE": "1"}
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    check = ("import sys; sys.path = [p for p in sys.path if 'site-packages' not in p or p == %r] + [%r]\n"
             "import importlib.util as u, pomsat\n"
             "assert pomsat.__file__.startswith(%r), pomsat.__file__\n"
             "assert u.find_spec('compiler') is None and u.find_spec('runners') is None\n"
             "from pomsat import load_model, solve, verify\n"
             "print(solve(load_model('corridor:5'), encoding='rank').answer)\n") % (deps, deps, str(target))
    run = subprocess.run([sys.executable, "-S", "-c", check], cwd=outside, env=env, capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == NO_STRATEGY
