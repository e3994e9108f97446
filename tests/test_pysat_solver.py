"""python-sat's solvers as registry entries (pysat-cadical, pysat-glucose): the child program
pomsat-pysat solves real CNFs, its models are checked and its strategies verified like any solver's."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("pysat")
if shutil.which("pomsat-pysat") is None:
    pytest.skip("pomsat-pysat is not installed (pip install -e .)", allow_module_level=True)

ROOT = Path(__file__).resolve().parent.parent


def pomsat(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pomsat", *args], capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize("solver", ["pysat-cadical", "pysat-glucose"])
def test_pysat_solvers_win_and_prove(solver: str) -> None:
    won = pomsat("solve", "rocksample:RS4", "--strategy", "fsc", "--memory", "2", "--controller", "paper",
                 "--solver", solver, "--json")
    rec = json.loads(won.stdout)
    assert rec["answer"] == "winning" and rec["verified"] and rec["solver"]["name"] == solver
    # the paper's mu = 1 Hallway question has no strategy (rank encoding: complete)
    lost = pomsat("solve", "hallway:HW1", "--strategy", "fsc", "--memory", "1", "--controller", "paper",
                  "--encoding", "rank", "--solver", solver, "--json")
    rec = json.loads(lost.stdout)
    assert rec["answer"] == "no-strategy" and rec["complete"], lost.stderr


def test_pomsat_pysat_reads_comments_anywhere(tmp_path: Path) -> None:
    cnf = tmp_path / "c.cnf"
    cnf.write_text("c top\np cnf 3 3\n1 2 0\nc in the middle\n-1 0\n-2\n 3 0\n")
    out = subprocess.run(["pomsat-pysat", str(cnf)], capture_output=True, text=True, timeout=60)
    assert out.returncode == 10 and "s SATISFIABLE" in out.stdout
    assert "v -1 2 3" in out.stdout
    cnf.write_text("p cnf 1 2\n1 0\n-1 0\n")
    out = subprocess.run(["pomsat-pysat", "--solver", "glucose4", str(cnf)], capture_output=True, text=True)
    assert out.returncode == 20 and "s UNSATISFIABLE" in out.stdout
