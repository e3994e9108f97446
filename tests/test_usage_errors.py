"""Usage mistakes are usage errors in every command: exit 2, one line on stderr, no traceback.

Option values are checked by the argparse types of ``runners/cli/options.py`` while the command line
is parsed, so a bad value never reaches a compiler or a solver.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
M3 = str(ROOT / "examples" / "paper-m3.yaml")
SUITE = str(ROOT / "suites" / "smoke.yaml")

CASES = {
    "solve --k 0": ["solve", M3, "--k", "0"],
    "solve --k -3": ["solve", M3, "--k", "-3"],
    "solve --k 1_0": ["solve", M3, "--k", "1_0"],
    "solve --k two": ["solve", M3, "--k", "two"],
    "solve --memory 0": ["solve", M3, "--memory", "0"],
    "solve --memory -1": ["solve", M3, "--memory", "-1"],
    "solve --memory arabic 3": ["solve", M3, "--memory", "\u0663"],
    "solve --max-memory 0": ["solve", M3, "--memory", "auto", "--max-memory", "0"],
    "solve memoryless --memory 2": ["solve", M3, "--strategy", "memoryless", "--memory", "2"],
    "solve --time-limit -1": ["solve", M3, "--time-limit", "-1"],
    "solve --time-limit nan": ["solve", M3, "--time-limit", "nan"],
    "solve --time-limit inf": ["solve", M3, "--time-limit", "inf"],
    "solve --mem-limit 0": ["solve", M3, "--mem-limit", "0"],
    "solve --solver unknown": ["solve", M3, "--solver", "no-such-solver"],
    "solve --solver empty": ["solve", M3, "--solver", ""],
    "solve --target empty": ["solve", M3, "--target", ""],
    "solve --target label:": ["solve", M3, "--target", "label:"],
    "solve --avoid states:": ["solve", M3, "--avoid", "states:"],
    "solve --encoding bogus": ["solve", M3, "--encoding", "bogus"],
    "solve unknown option": ["solve", M3, "--bogus"],
    "solve no model": ["solve"],
    "solve missing model": ["solve", "no-such-model.yaml"],
    "compile --k 0": ["compile", M3, "--k", "0", "-o", "OUT/x.cnf"],
    "compile --max-memory 0": ["compile", M3, "--memory", "auto", "--max-memory", "0", "-o", "OUT/x.cnf"],
    "compile --memory 0": ["compile", M3, "--memory", "0", "-o", "OUT/x.cnf"],
    "compile no output": ["compile", M3],
    "compile --k 10^20": ["compile", M3, "--k", "1" + "0" * 20, "-o", "OUT/x.cnf"],
    "compile unwritable output": ["compile", M3, "-o", "OUT/no/such/folder/x.cnf"],
    "solve unmakeable workdir": ["solve", M3, "--workdir", "/proc/no-such-folder"],
    "explicit --target empty": ["explicit", M3, "--target", ""],
    "run --time-limit -5": ["run", "OUT/x.cnf", "--time-limit", "-5"],
    "run --mem-limit -1": ["run", "OUT/x.cnf", "--mem-limit", "-1"],
    "run --seed -1": ["run", "OUT/x.cnf", "--seed", "-1"],
    "run --solver unknown": ["run", "OUT/x.cnf", "--solver", "no-such-solver"],
    "decode no map": ["decode", M3, "--assignment", "x"],
    "decode missing map": ["decode", M3, "--map", "OUT/none.map.json", "--assignment", "OUT/none.txt"],
    "verify missing strategy": ["verify", M3, "OUT/none.yaml"],
    "generate unknown family": ["generate", "nosuchfamily:1", "-o", "OUT/g.yaml"],
    "solvers missing registry": ["solvers", "--solvers", "OUT/none.yaml"],
    "bench --jobs 0": ["bench", SUITE, "--jobs", "0"],
    "bench missing suite": ["bench", "OUT/none.yaml"],
    "report empty folder": ["report", "OUT"],
    "array --max-parallel 0": ["array", SUITE, "--max-parallel", "0", "--out", "OUT/run", "--dry-run"],
    "task missing run folder": ["task", "OUT/none", "0"],
    "collect missing run folder": ["collect", "OUT/none"],
    "instances missing suite": ["instances", "OUT/none.yaml", "-o", "OUT/inst"],
    "no command": [],
}


@pytest.mark.parametrize("argv", list(CASES.values()), ids=list(CASES))
def test_usage_mistake_exits_2_with_one_line(argv: list[str], tmp_path: Path) -> None:
    argv = [a.replace("OUT", str(tmp_path)) for a in argv]
    proc = subprocess.run([sys.executable, "-m", "pomsat", *argv], capture_output=True, text=True, timeout=120,
                          cwd=tmp_path)
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr
    if argv:  # bare `pomsat` prints the help
        errors = [line for line in proc.stderr.splitlines() if "error" in line]
        assert len(errors) == 1 and proc.stderr.count("\n") == 1, proc.stderr


def test_a_k_beyond_the_completeness_bound_answers(tmp_path: Path) -> None:
    """solve with --k far beyond the completeness bound solves at the bound (same answer)."""
    proc = subprocess.run([sys.executable, "-m", "pomsat", "solve", M3, "--k", "1000000", "--encoding", "paper",
                           "--json"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and '"answer": "winning"' in proc.stdout, proc.stderr
