"""The structural rules of the package: one vocabulary, one class-option parser, strategy files in
one place, a model's fingerprint computed once."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from pomsat.compiler import result
from pomsat.compiler.errors import UsageError
from pomsat.compiler.load import load_model
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.compiler.strategy.files import read_strategy, write_strategy

ROOT = Path(__file__).resolve().parent.parent
SOURCES = [p for d in ("compiler", "runners", "pomsat") for p in (ROOT / d).rglob("*.py")]


def _string_literals(path: Path) -> list[tuple[int, str]]:
    """String constants that are not docstrings."""
    tree = ast.parse(path.read_text(), str(path))
    docstrings = {id(node.body[0].value) for node in ast.walk(tree)
                  if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
                  and node.body and isinstance(node.body[0], ast.Expr)
                  and isinstance(node.body[0].value, ast.Constant)}
    return [(node.lineno, node.value) for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings]


def test_answers_are_spelt_only_in_the_result_module() -> None:
    words = {result.WINNING, result.NO_STRATEGY, result.LOSING}
    hits = [f"{p.relative_to(ROOT)}:{line}: {value!r}" for p in SOURCES if p.name != "result.py"
            for line, value in _string_literals(p) if value in words]
    assert not hits, "\n".join(hits)


def test_vocabulary_is_the_records_words() -> None:
    assert result.ANSWERS == ("winning", "no-strategy", "losing", "unknown")
    assert result.VERDICTS == ("right", "wrong", "unverified", "unknown")
    assert set(result.SOLVER_STATUSES) < set(result.STATUSES)
    assert [result.status_for_limit(x) for x in ("time", "cpu", "memory")] == ["TIMEOUT", "TIMEOUT", "MEMOUT"]
    with pytest.raises(ValueError):
        result.status_for_limit("disk")


def test_class_options_speak_the_callers_language(tmp_path: Path) -> None:
    """The one parser, spelt as the CLI spells options and as suite files spell keys."""
    with pytest.raises(UsageError, match="^--max-memory must be at least 1$"):
        StrategyClass.from_options(memory="auto", max_memory=0, spell=lambda n: "--" + n.replace("_", "-"))
    with pytest.raises(UsageError, match="^strategy memoryless takes no memory other than 1$"):
        StrategyClass.from_options("memoryless", 2)
    assert StrategyClass.from_options(deterministic=True) == (StrategyClass("memoryless", deterministic=True),)
    cli = subprocess.run([sys.executable, "-m", "pomsat", "solve", str(ROOT / "examples" / "paper-m1.yaml"),
                          "--strategy", "memoryless", "--memory", "2"], capture_output=True, text=True, timeout=60)
    assert cli.returncode == 2 and "--strategy memoryless takes no --memory other than 1" in cli.stderr


def test_strategy_files_round_trip(tmp_path: Path) -> None:
    from pomsat.api import solve

    pomdp = load_model(str(ROOT / "examples" / "paper-m3.yaml"))
    found = solve(pomdp, memory=2, encoding="rank")
    for name in ("s.yaml", "s.json"):
        write_strategy(tmp_path / name, found.strategy.to_named(pomdp))
        assert read_strategy(tmp_path / name, pomdp) == found.strategy


def test_an_unwritable_strategy_file_is_a_usage_error(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "pomsat", "solve", str(ROOT / "examples" / "paper-m1.yaml"),
                           "--strategy-out", str(tmp_path / "no" / "such" / "dir.yaml"), "-q"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr.count("\n") == 1 and "dir.yaml" in proc.stderr and ("cannot write" in proc.stderr or "no such folder" in proc.stderr)


def test_fingerprint_is_computed_once() -> None:
    pomdp = load_model("escape:3")
    first = pomdp.fingerprint()
    assert pomdp.fingerprint() is first  # the kept string, not a new hash
    assert load_model("escape:3").fingerprint() == first
