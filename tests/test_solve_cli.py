"""`pomsat solve` end to end with real solver binaries: the paper's examples, every class,
the JSON object of docs/interfaces.md, strategy files, decode of a solver output produced outside."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EX = ROOT / "examples"
CLASSES = [
    ["--strategy", "memoryless"],
    ["--strategy", "fsc", "--memory", "1"],
    ["--strategy", "fsc", "--memory", "2"],
    ["--strategy", "fsc", "--memory", "1", "--controller", "paper"],
    ["--strategy", "fsc", "--memory", "2", "--controller", "paper"],
    ["--strategy", "fsc", "--memory", "auto", "--max-memory", "3"],
]


def pomsat(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pomsat", *args], capture_output=True, text=True,
                          timeout=300, cwd=cwd)


def solve_json(*args: str) -> dict:
    proc = pomsat("solve", *args, "--json")
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.mark.parametrize("solver", ["kissat", "minisat", "cadical"])
def test_m3_winning_strategy_plays_a_at_s0(solver: str) -> None:
    if solver != "kissat" and shutil.which(solver) is None:
        pytest.skip(f"{solver} not installed")
    for encoding in ("layered", "rank", "paper"):
        # --no-race: this solver alone (racing, kissat's sat_partner may answer first)
        r = solve_json(str(EX / "paper-m3.yaml"), "--solver", solver, "--encoding", encoding, "--no-race")
        assert r["answer"] == "winning" and r["verified"] is True and r["complete"] is True
        assert r["strategy"]["actions"]["m0"]["o0"] == ["a"], r["strategy"]
        assert r["solver"]["name"] == solver
        for key in ("class", "k", "cnf", "times", "strategy"):
            assert key in r
        assert r["cnf"]["clauses"] > 0 and r["times"]["solve_s"] >= 0


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: " ".join(c))
def test_m2_no_strategy_complete_for_every_class(cls: list[str]) -> None:
    for encoding in ("layered", "rank", "paper"):
        r = solve_json(str(EX / "paper-m2.yaml"), *cls, "--encoding", encoding)
        assert r["answer"] == "no-strategy" and r["complete"] is True, (encoding, r["reason"])


def test_m1_winning_and_explicit_answers() -> None:
    assert solve_json(str(EX / "paper-m1.yaml"))["answer"] == "winning"
    for model, answer in (("paper-m1.yaml", "winning"), ("paper-m2.yaml", "losing"), ("paper-m3.yaml", "winning")):
        proc = pomsat("explicit", str(EX / model), "--json")
        assert proc.returncode == 0 and json.loads(proc.stdout)["answer"] == answer


def test_fixed_k_below_the_bound_is_unknown_not_no_strategy() -> None:
    # twin corridors: no strategy exists, but UNSAT at k = 3 proves nothing
    r = solve_json("corridor:5", "--k", "3")
    assert r["answer"] == "unknown" and r["complete"] is False
    assert "completeness bound" in r["reason"]
    r = solve_json("corridor:5", "--encoding", "rank")
    assert r["answer"] == "no-strategy" and r["complete"] is True


def test_strategy_out_compile_and_decode_round_trip(tmp_path: Path) -> None:
    strat = tmp_path / "s.yaml"
    proc = pomsat("solve", str(EX / "paper-m3.yaml"), "--strategy", "fsc", "--memory", "2", "--strategy-out", str(strat), "-q")
    assert proc.returncode == 0, proc.stderr
    assert "answer: winning" in proc.stdout
    proc = pomsat("verify", str(EX / "paper-m3.yaml"), str(strat), "--json")
    assert json.loads(proc.stdout)["verified"] is True
    # a CNF solved "elsewhere": compile, run minisat by hand, decode its result file
    if shutil.which("minisat") is None:
        pytest.skip("minisat not installed")
    cnf = tmp_path / "m3.cnf"
    assert pomsat("compile", str(EX / "paper-m3.yaml"), "-o", str(cnf), "--strategy", "fsc", "--memory", "2").returncode == 0
    out = tmp_path / "minisat.out"
    subprocess.run(["minisat", str(cnf), str(out)], capture_output=True, timeout=60)
    proc = pomsat("decode", str(EX / "paper-m3.yaml"), "--map", str(tmp_path / "m3.map.json"),
                  "--assignment", str(out), "--cnf", str(cnf), "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["verified"] is True
    # and a map from another model is refused with exit 2
    proc = pomsat("decode", str(EX / "paper-m1.yaml"), "--map", str(tmp_path / "m3.map.json"), "--assignment", str(out))
    assert proc.returncode == 2 and "symbol map" in proc.stderr and "Traceback" not in proc.stderr


def test_bad_usage_exits_2_without_traceback() -> None:
    for args in (["solve", str(EX / "paper-m3.yaml"), "--memory", "x"],
                 ["solve", str(EX / "paper-m3.yaml"), "--solver", "nosuchsolver"],
                 ["solve", "nosuchfile.yaml"],
                 ["solve", str(EX / "paper-m3.yaml"), "--controller", "paper"]):
        proc = pomsat(*args)
        assert proc.returncode == 2, (args, proc.stderr)
        assert "Traceback" not in proc.stderr and proc.stderr.strip()


def test_the_quick_start_says_its_memory_is_proven_minimal() -> None:
    """The README's first command: M3's default answer is memoryless, and the text says that this
    is the smallest memory (as it says 'smallest memory: proven' for a minimal FSC)."""
    proc = pomsat("solve", str(EX / "paper-m3.yaml"))
    assert proc.returncode == 0, proc.stderr
    assert "class: memoryless" in proc.stdout
    assert "smallest memory: proven" in proc.stdout
