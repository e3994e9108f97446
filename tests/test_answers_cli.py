"""Answers with their facts, through the CLI.

``pomsat solve --deterministic`` with memory >= 2 and kissat (which sets the variables no clause
constrains to true): every controller and encoding answers ``winning`` on the smallest winning
model, and ``--memory auto --deterministic`` answers instead of stopping. A trivial answer (every
initial state a target) says that one memory state is the smallest."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ONE = """name: one
states: [s, g]
actions: [a]
initial: s
targets: [g]
observations: {s: o, g: goal}
transitions:
  s: {a: {g: 1}}
"""


def solve(*args: str) -> dict:
    proc = subprocess.run([sys.executable, "-m", "pomsat", "solve", *args, "--json"], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.mark.parametrize("controller", ["obs", "paper"])
@pytest.mark.parametrize("encoding", ["layered", "rank", "paper"])
@pytest.mark.parametrize("memory", ["2", "3"])
def test_deterministic_memory_wins_with_kissat(tmp_path: Path, controller: str, encoding: str, memory: str) -> None:
    model = tmp_path / "one.yaml"
    model.write_text(ONE)
    r = solve(str(model), "--memory", memory, "--deterministic", "--controller", controller,
              "--encoding", encoding, "--solver", "kissat")
    assert r["answer"] == "winning" and r["verified"] is True, r


def test_memory_auto_deterministic_answers(tmp_path: Path) -> None:
    """Memory 1 loses on this model, so the search must go on to μ = 2 and answer there."""
    from oracle import memory_needed
    from pomsat.compiler.formats.writers import write_native

    model = tmp_path / "memory-needed.yaml"
    write_native(memory_needed(), model)
    r = solve(str(model), "--memory", "auto", "--deterministic", "--solver", "kissat")
    assert r["answer"] == "winning" and r["class"]["memory"] == 2, r


TRIVIAL = """name: triv
states: [g, s]
actions: [a, b]
initial: g
targets: [g]
observations: {g: goal, s: o}
transitions:
  s: {a: {g: 1}, b: {s: 1}}
"""


@pytest.mark.parametrize("cls", [["--strategy", "memoryless"], ["--memory", "auto"],
                                 ["--memory", "auto", "--deterministic"],
                                 ["--memory", "auto", "--controller", "paper"],
                                 ["--memory", "auto", "--controller", "paper", "--deterministic"]],
                         ids=" ".join)
def test_trivial_answer_is_memory_minimal(tmp_path: Path, cls: list[str]) -> None:
    model = tmp_path / "triv.yaml"
    model.write_text(TRIVIAL)
    r = solve(str(model), *cls)
    assert r["answer"] == "winning" and r["verified"] is True, r
    assert r["memory_minimal"] is True and r["class"]["memory"] == 1, r


def test_trivial_answer_with_fixed_memory_is_verified(tmp_path: Path) -> None:
    model = tmp_path / "triv.yaml"
    model.write_text(TRIVIAL)
    r = solve(str(model), "--memory", "2", "--controller", "paper", "--deterministic")
    assert r["answer"] == "winning" and r["verified"] is True, r
