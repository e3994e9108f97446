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


def violations() -> list[str]:
    bad = []
    for path in _sources("compiler") + _sources("runners"):
        me = _layer(_module_of(path))
        assert me is not None
        for line, name in _imports(path):
            other = _layer(name)
            if other is None:
                continue
            if me[0] == "compiler" and other[0] == "runners":
                bad.append(f"{path.relative_to(ROOT)}:{line}: compiler imports {name}")
            elif me[0] == "runners" and other[0] == "runners" and other[1] > me[1]:
                bad.append(f"{path.relative_to(ROOT)}:{line}: layer {LAYERS[me[1]] if me[1] < len(LAYERS) else 'top'} "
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
    module = ROOT / "runners" / "solve" / "_layer_probe.py"
    module.write_text(line + "\n")
    try:
        found = [v for v in violations() if "_layer_probe" in v]
    finally:
        module.unlink()
    assert bool(found) == expected


def test_compiler_importing_runners_is_reported() -> None:
    module = ROOT / "compiler" / "_layer_probe.py"
    module.write_text("def f():\n    from pomsat.runners.process import executor\n")
    try:
        found = [v for v in violations() if "_layer_probe" in v]
    finally:
        module.unlink()
    assert found and "compiler imports" in found[0]
