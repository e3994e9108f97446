"""The examples in the package's docstrings run as written (every module of ``pomsat``), from the
repository's root (they name files under ``examples/``)."""

from __future__ import annotations

import doctest
import importlib
import pkgutil
from pathlib import Path

import pytest

import pomsat
import pomsat.compiler
import pomsat.runners

ROOT = Path(__file__).resolve().parent.parent


def _modules() -> list[str]:
    """Every module of the package (the halves are walked apart: an editable install maps them)."""
    names = ["pomsat"]
    for package in (pomsat, pomsat.compiler, pomsat.runners):
        names.append(package.__name__)
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            names.append(info.name)
    return sorted({n for n in names if not n.endswith("__main__")})  # running those starts the command line


@pytest.mark.parametrize("name", _modules())
def test_docstring_examples(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
