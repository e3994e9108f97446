"""Docstrings and comments name pomsat's modules by their importable names: ``pomsat.compiler.X``
and ``pomsat.runners.X`` that resolve (a module, or an attribute of one), never the folder-relative
``compiler.X`` / ``runners.X``, which no ``import`` takes."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BARE = re.compile(r"(?<![\w./-])(?:compiler|runners)\.[a-z_][\w.]*")
DOTTED = re.compile(r"(?<![\w./-])pomsat\.(?:compiler|runners)(?:\.[A-Za-z_]\w*)*")


def _sources() -> list[Path]:
    return sorted(p for folder in ("compiler", "runners", "src") for p in (ROOT / folder).rglob("*.py"))


def resolves(name: str) -> bool:
    """``pomsat.runners.solve.race.race`` -> True: a module, then attributes of it."""
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for attr in parts[i:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


def test_no_folder_relative_module_names() -> None:
    found = [f"{p.relative_to(ROOT)}:{n}: {m.group(0)}" for p in _sources()
             for n, line in enumerate(p.read_text().splitlines(), 1) for m in BARE.finditer(line)]
    assert found == []


def test_every_named_module_resolves() -> None:
    names = {m.group(0).rstrip(".") for p in _sources() for m in DOTTED.finditer(p.read_text())}
    assert sorted(n for n in names if not resolves(n)) == []
