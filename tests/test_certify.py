"""``--certify``: UNSAT answers carry a DRAT proof checked by dratify in a child, winning answers a
strategy stamped with the model's fingerprint; tampered proofs and CNFs are rejected (ERROR)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from fakes import FAKES, write_registry
from pomsat.compiler.result import ERROR, NO_STRATEGY, UNSAT, WINNING
from pomsat.runners.process.executor import Limits
from pomsat.runners.solvers.proof_check import REJECTED, VERIFIED, check_drat, check_proof_file
from pomsat.runners.solvers.registry import load_registry

pytest.importorskip("dratify")
UNSAT_MODEL = ["corridor:5", "--deterministic", "--memory", "1"]  # no deterministic memoryless strategy


def pomsat(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pomsat", *args], capture_output=True, text=True, cwd=cwd)


def _solver(name: str) -> None:
    if load_registry().get(name).resolve() is None:
        pytest.skip(f"{name} not installed")


@pytest.mark.parametrize("solver", ["kissat", "cadical"])
def test_unsat_answer_is_certified_by_a_checked_proof(tmp_path: Path, solver: str) -> None:
    _solver(solver)
    r = pomsat("solve", *UNSAT_MODEL, "--solver", solver, "--certify", "--json", "--workdir", str(tmp_path))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["answer"] == NO_STRATEGY and out["status"] == UNSAT
    assert out["certified"] is True and out["certificate"]["kind"] == "drat"
    (proof,) = out["certificate"]["proofs"]
    assert proof["status"] == VERIFIED and proof["proof_bytes"] > 0 and proof["check_s"] >= 0
    assert (tmp_path / proof["proof"]).stat().st_size == proof["proof_bytes"]
    assert out["attempts"][-1]["proof_check"]["status"] == VERIFIED
    assert "check_s" in out["times"]
    text = pomsat("solve", *UNSAT_MODEL, "--solver", solver, "--certify")
    assert "certified: yes" in text.stdout


def test_without_certify_nothing_changes() -> None:
    out = json.loads(pomsat("solve", *UNSAT_MODEL, "--json").stdout)
    assert "certified" not in out and "proof_check" not in out["attempts"][-1]


def test_winning_answer_certificate_is_the_stamped_strategy(tmp_path: Path) -> None:
    strat = tmp_path / "s.yaml"
    r = pomsat("solve", "escape:3", "--memory", "1", "--certify", "--json", "--strategy-out", str(strat))
    out = json.loads(r.stdout)
    assert out["answer"] == WINNING and out["certified"] is True and out["certificate"]["kind"] == "strategy"
    assert f"fingerprint: {out['model']['fingerprint']}" in strat.read_text()
    assert pomsat("verify", "escape:3", str(strat)).returncode == 0
    other = pomsat("verify", "escape:4", str(strat))
    assert other.returncode == 2 and "fingerprint" in other.stderr and "Traceback" not in other.stderr
    assert len(other.stderr.strip().splitlines()) == 1


def test_certify_needs_a_solver_that_writes_checkable_proofs() -> None:
    r = pomsat("solve", *UNSAT_MODEL, "--solver", "minisat", "--certify")
    assert r.returncode == 2 and "writes no proof" in r.stderr and "kissat" in r.stderr


@pytest.fixture()
def unsat_cnf_and_proof(tmp_path: Path) -> tuple[Path, Path]:
    _solver("kissat")
    cnf, proof = tmp_path / "u.cnf", tmp_path / "u.drat"
    assert pomsat("compile", *UNSAT_MODEL, "-o", str(cnf)).returncode == 0
    kissat = load_registry().get("kissat").require()
    assert subprocess.run([kissat, "-q", "-n", str(cnf), "--no-binary", str(proof)]).returncode == 20
    assert check_proof_file(cnf, proof, Limits(time_s=60), tmp_path).status == VERIFIED
    return cnf, proof


def _added(lines: list[str]) -> list[int]:
    return [i for i, line in enumerate(lines) if line.strip() and not line.startswith("d")]


def test_proof_with_a_clause_removed_is_rejected(tmp_path: Path, unsat_cnf_and_proof: tuple[Path, Path]) -> None:
    cnf, proof = unsat_cnf_and_proof
    lines = proof.read_text().splitlines()
    # without its empty clause the proof derives nothing
    bad = tmp_path / "no-empty.drat"
    bad.write_text("".join(l + "\n" for i, l in enumerate(lines) if i != _added(lines)[-1]))
    check = check_proof_file(cnf, bad, Limits(time_s=60), tmp_path)
    assert check.status == REJECTED and "empty clause" in check.reason
    # without a lemma a later step needs, that step is neither RUP nor RAT
    rejected = []
    for i in _added(lines)[:-1]:
        cut = tmp_path / f"cut{i}.drat"
        cut.write_text("".join(l + "\n" for j, l in enumerate(lines) if j != i))
        check = check_drat(str(cnf), str(cut))  # in process: the child is the same function
        if not check["ok"]:
            rejected.append(check)
    assert rejected and all("RUP" in c["reason"] for c in rejected)


def test_tampered_cnf_is_rejected(tmp_path: Path, unsat_cnf_and_proof: tuple[Path, Path]) -> None:
    from pysat.solvers import Minisat22

    cnf, proof = unsat_cnf_and_proof
    text = cnf.read_text().splitlines()
    header = next(i for i, l in enumerate(text) if l.startswith("p "))
    clauses = text[header + 1:]
    parsed = [[int(x) for x in c.split()[:-1]] for c in clauses]
    for drop in range(len(clauses)):  # one clause removed such that the formula becomes satisfiable
        with Minisat22(bootstrap_with=[c for i, c in enumerate(parsed) if i != drop]) as s:
            if s.solve():
                break
    else:
        pytest.fail("no single clause keeps the formula unsatisfiable")
    nv = text[header].split()[2]
    tampered = tmp_path / "tampered.cnf"
    tampered.write_text("\n".join([f"p cnf {nv} {len(clauses) - 1}"] + [c for i, c in enumerate(clauses) if i != drop]) + "\n")
    check = check_proof_file(tampered, proof, Limits(time_s=60), tmp_path)
    assert check.status == REJECTED


def test_missing_proof_is_an_error(tmp_path: Path, unsat_cnf_and_proof: tuple[Path, Path]) -> None:
    cnf, _ = unsat_cnf_and_proof
    check = check_proof_file(cnf, tmp_path / "nothing.drat", Limits(time_s=60), tmp_path)
    assert check.status == ERROR and not check.ok


@pytest.mark.parametrize("drop", ["empty", "1"])
def test_solve_with_a_tampered_proof_is_an_error_not_no_strategy(tmp_path: Path, drop: str) -> None:
    if shutil.which("cadical") is None:
        pytest.skip("cadical not installed")
    reg = write_registry(tmp_path / "solvers.yaml", {"tamper": {
        "binary": sys.executable, "args": [str(FAKES / "drop_proof_clause.py"), "{cnf}", "--drop", drop],
        "convention": "competition", "proof": "drat-text", "proof_args": ["--proof", "{proof}"]}})
    r = pomsat("solve", *UNSAT_MODEL, "--solver", "tamper", "--solvers", str(reg), "--certify", "--json")
    out = json.loads(r.stdout)
    check = out["attempts"][-1]["proof_check"]
    if drop == "1" and check["status"] == VERIFIED:
        pytest.skip("this lemma was not needed by the proof")  # the empty-clause case always is
    assert out["answer"] != NO_STRATEGY and out["status"] == ERROR
    assert check["status"] == REJECTED and out["certified"] is False
    assert "proof check REJECTED" in out["reason"]


def test_suite_key_certify(tmp_path: Path) -> None:
    _solver("kissat")
    suite = tmp_path / "s.yaml"
    suite.write_text("name: c\nlimits: {time_s: 60}\ninstances:\n  - {model: 'corridor:5'}\n"
                     "configurations:\n  - {name: det, memory: 1, deterministic: true, certify: true}\n")
    from pomsat.runners.experiments.suite import expand, load_suite
    from pomsat.runners.experiments.tasks import run_task

    (task,) = list(expand(load_suite(suite)))
    record = run_task(task, tmp_path / "work")
    assert record["answer"] == NO_STRATEGY and record["certified"] is True
    bad = tmp_path / "bad.yaml"
    bad.write_text(suite.read_text().replace("certify: true", "certify: true, solver: minisat"))
    r = pomsat("run", str(bad), "-o", str(tmp_path / "out"))
    assert r.returncode == 2 and "certify" in r.stderr and "Traceback" not in r.stderr


def test_an_answer_without_a_sat_proof_is_not_certified() -> None:
    """The default schedule answers corridor:5 with the explicit algorithm: no DRAT proof of that."""
    r = pomsat("solve", "corridor:5", "--certify", "--json")
    out = json.loads(r.stdout)
    assert out["answer"] == NO_STRATEGY and out["certified"] is False
    assert "no SAT proof" in out["certificate"]["reason"]
    text = pomsat("solve", "corridor:5", "--certify").stdout
    assert "certified: no" in text and "no SAT proof" in text


def test_a_proof_check_out_of_time_is_no_answer(tmp_path: Path) -> None:
    from pomsat.runners.solvers.proof_check import check_limits

    assert check_limits(-1.0, None) is None
    cnf = tmp_path / "f.cnf"
    cnf.write_text("p cnf 1 2\n1 0\n-1 0\n")
    (tmp_path / "f.drat").write_text("0\n")
    check = check_proof_file(cnf, tmp_path / "f.drat", None, tmp_path)
    assert check.status == "TIMEOUT" and not check.ok
