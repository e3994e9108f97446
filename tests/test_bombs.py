"""Bombs in tiny files: each exits 2 with one line naming the file, under a memory ceiling and a
timeout, through the CLI — a YAML "billion laughs" (as a model, a strategy file, a suite and a
solver registry), a Cassandra file declaring 10^12 states, and Cassandra files whose ``uniform``
rows or matrices over many states would spread out to 10^12 probabilities."""

from __future__ import annotations

import resource
import subprocess
import sys
from pathlib import Path

import pytest

from pomsat.compiler.formats import yaml_limits
from pomsat.compiler.errors import ModelError

ROOT = Path(__file__).resolve().parent.parent
M3 = str(ROOT / "examples" / "paper-m3.yaml")
CEILING = 1 << 30  # 1 GiB of address space: the interpreter and numpy fit, a bomb does not


def laughs(key: str = "states") -> str:
    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for prev, cur in zip("abcdefgh", "bcdefghi"):
        lines.append(f"{cur}: &{cur} [" + ",".join([f"*{prev}"] * 9) + "]")
    lines.append(f"{key}: *i")
    return "\n".join(lines) + "\n"


def limited() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (CEILING, CEILING))


def pomsat(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pomsat", *args], capture_output=True, text=True, timeout=60,
                          preexec_fn=limited)


def assert_refused(proc: subprocess.CompletedProcess[str], path: Path, words: str) -> None:
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-2000:])
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert str(path) in proc.stderr and words in proc.stderr, proc.stderr


CASSANDRA = {
    "declared 10^12 states": ("states: 1000000000000\nactions: 2\nobservations: 2\nT: * uniform\nO: * uniform\n",
                              "declares 1000000000000 states"),
    "10^6 states, a uniform row": ("states: 1000000\nactions: 1\nobservations: 1\nstart: 0\n"
                                   "T: 0 : 0 uniform\nO: * uniform\n", "declares 1000000 states"),
    "uniform rows everywhere": ("states: 90000\nactions: 1\nobservations: 1\nstart: 0\nT: * : * uniform\n"
                                "O: * uniform\n", "spread out to more than"),
    "uniform matrix": ("states: 90000\nactions: 3\nobservations: 1\nstart: 0\nT: * uniform\nO: * uniform\n",
                       "spread out to more than"),
    "wildcard cells": ("states: 90000\nactions: 1\nobservations: 1\nstart: 0\nT: * : * : * 0.5\nO: * uniform\n",
                       "spread out to more than"),
    "10^12 observations": ("states: 2\nactions: 1\nobservations: 1000000000000\nT: * uniform\nO: * uniform\n",
                           "declares 1000000000000 observations"),
}


@pytest.mark.parametrize("name", list(CASSANDRA))
def test_cassandra_bombs(tmp_path: Path, name: str) -> None:
    text, words = CASSANDRA[name]
    path = tmp_path / "bomb.pomdp"
    path.write_text(text)
    assert_refused(pomsat("solve", str(path), "--target", "states:1"), path, words)


def test_yaml_billion_laughs_model(tmp_path: Path) -> None:
    path = tmp_path / "laughs.yaml"
    path.write_text(laughs())
    assert len(path.read_bytes()) < 600
    assert_refused(pomsat("solve", str(path)), path, "billion laughs")
    assert_refused(pomsat("explicit", str(path)), path, "billion laughs")


def test_yaml_billion_laughs_strategy_suite_registry(tmp_path: Path) -> None:
    strategy = tmp_path / "strategy.yaml"
    strategy.write_text(laughs("actions"))
    assert_refused(pomsat("verify", M3, str(strategy)), strategy, "billion laughs")
    suite = tmp_path / "suite.yaml"
    suite.write_text(laughs("instances"))
    assert_refused(pomsat("bench", str(suite), "--results", str(tmp_path / "r")), suite, "billion laughs")
    registry = tmp_path / "solvers.yaml"
    registry.write_text(laughs("solvers"))
    assert_refused(pomsat("solvers", "--solvers", str(registry)), registry, "billion laughs")


def test_aliases_within_bounds_still_work(tmp_path: Path) -> None:
    """Aliases for repeated rows are ordinary YAML: a model using them reads and solves."""
    path = tmp_path / "m3.yaml"
    text = (ROOT / "examples" / "paper-m3.yaml").read_text()
    text = text.replace("U:  {a: {U: 1/2, s0: 1/2}, b: {U: 1/2, s0: 1/2}}",
                        "U:  {a: &half {U: 1/2, s0: 1/2}, b: *half}")
    assert "*half" in text
    path.write_text(text)
    proc = pomsat("solve", str(path))
    assert proc.returncode == 0 and "answer: winning" in proc.stdout, proc.stderr


def test_expansion_is_counted_without_expanding() -> None:
    import yaml

    node = yaml.compose(laughs())
    assert yaml_limits.expanded_nodes(node, 10**12) > 9**9  # counted exactly, memoised
    with pytest.raises(ModelError, match="billion laughs"):
        yaml_limits.check_expansion(node, laughs(), "x.yaml")
