"""Solver outputs are parsed strictly: only ASCII ``-?[1-9][0-9]*`` and ``0`` are literals, and a
literal beyond the CNF's variable count is an error naming the file and the line — through
``pomsat decode`` (with and without ``--cnf``) and ``pomsat run`` (a fake solver that prints one
literal too many)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from fakes import fake_entry, new_marker, write_cnf, write_registry

ROOT = Path(__file__).resolve().parent.parent
M3 = str(ROOT / "examples" / "paper-m3.yaml")


def pomsat(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pomsat", *args], capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def solved(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[str]]:
    """M3 compiled and solved by kissat: the CNF (map beside it) and the solver's v-line literals."""
    tmp = tmp_path_factory.mktemp("m3")
    cnf = tmp / "m3.cnf"
    assert pomsat("compile", M3, "-o", str(cnf)).returncode == 0
    proc = pomsat("run", str(cnf), "--solver", "kissat")
    lits = [t for line in proc.stdout.splitlines() if line.startswith("v ") for t in line[2:].split()]
    assert lits[-1] == "0"
    return cnf, lits[:-1]


def decode(cnf: Path, text: str, tmp: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    out = tmp / "out.txt"
    out.write_text(text)
    return pomsat("decode", M3, "--map", str(cnf.with_name("m3.map.json")), "--assignment", str(out), *extra)


def test_the_real_output_decodes(solved: tuple[Path, list[str]], tmp_path: Path) -> None:
    cnf, lits = solved
    proc = decode(cnf, "s SATISFIABLE\nv " + " ".join(lits) + " 0\n", tmp_path, "--cnf", str(cnf))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("verified: yes")


@pytest.mark.parametrize("bad", ["44", "-1000000", "1" + "0" * 100, "1_0", "+5", "\u0663", "05", "-0", "1.0"])
@pytest.mark.parametrize("with_cnf", [True, False])
def test_bad_literal_is_an_error_naming_file_and_line(solved: tuple[Path, list[str]], tmp_path: Path,
                                                       bad: str, with_cnf: bool) -> None:
    cnf, lits = solved
    text = "c a comment\ns SATISFIABLE\nv " + " ".join(lits) + "\nv " + bad + " 0\n"
    proc = decode(cnf, text, tmp_path, *(["--cnf", str(cnf)] if with_cnf else []))
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert f"{tmp_path / 'out.txt'}: " in proc.stderr and "line 4" in proc.stderr, proc.stderr


def test_minisat_result_file_is_strict_too(solved: tuple[Path, list[str]], tmp_path: Path) -> None:
    cnf, lits = solved
    proc = decode(cnf, "SAT\n" + " ".join(lits) + " 44 0\n", tmp_path, "--cnf", str(cnf))
    assert proc.returncode == 2 and "result file line 2: literal 44 beyond the CNF's" in proc.stderr, proc.stderr


def test_run_rejects_a_literal_beyond_the_header(tmp_path: Path) -> None:
    marker = new_marker()
    reg = write_registry(tmp_path / "solvers.yaml", {"extra": fake_entry("extra_literal.py", marker)})
    cnf = write_cnf(tmp_path / "f.cnf", 3, [[1, 2], [-1, 3]])
    proc = pomsat("run", str(cnf), "--solver", "extra", "--solvers", str(reg), "--json")
    record = json.loads(proc.stdout)
    assert record["status"] == "ERROR", record
    assert "stdout line 2: literal 44 beyond the CNF's 3 variables" in record["message"], record
