"""Exit codes, the same in every command (README "Exit codes", runners/cli/exit_codes.py), through the CLI:
0 done (any answer), 1 a failed check, 2 bad input or usage, 10/20 SAT/UNSAT for ``run`` and for
``solve`` / ``explicit --exit-status``, 130 interrupted."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from fakes import fake_entry, new_marker, survivors, write_cnf, write_registry

ROOT = Path(__file__).resolve().parent.parent
EX = ROOT / "examples"
M1, M2, M3 = (str(EX / f"paper-m{i}.yaml") for i in (1, 2, 3))


def pomsat(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pomsat", *args], capture_output=True, text=True, timeout=300,
                          cwd=cwd)


@pytest.mark.parametrize("argv, code", [
    (["solve", M3], 0),
    (["solve", M3, "--exit-status"], 10),
    (["solve", M2, "--exit-status"], 20),
    (["solve", M2], 0),
    (["solve", M3, "--k", "1", "--no-preprocess", "--exit-status"], 0),  # unknown: UNSAT below the bound
    (["explicit", M1], 0),
    (["explicit", M1, "--exit-status"], 10),
    (["explicit", M2, "--exit-status"], 20),
    (["explicit", M2, "--json", "--exit-status"], 20),
], ids=lambda v: " ".join(Path(a).name for a in v) if isinstance(v, list) else str(v))
def test_answer_exit_codes(argv: list[str], code: int) -> None:
    proc = pomsat(*argv)
    assert proc.returncode == code, proc.stdout + proc.stderr


def test_unknown_answer_exits_0_with_exit_status() -> None:
    proc = pomsat("solve", M3, "--k", "1", "--no-preprocess", "--exit-status", "--json")
    assert json.loads(proc.stdout)["answer"] == "unknown" and proc.returncode == 0


def test_run_exits_like_a_competition_solver(tmp_path: Path) -> None:
    sat = write_cnf(tmp_path / "sat.cnf", 2, [[1, 2], [-1]])
    unsat = write_cnf(tmp_path / "unsat.cnf", 1, [[1], [-1]])
    assert pomsat("run", str(sat), "--solver", "kissat").returncode == 10
    assert pomsat("run", str(unsat), "--solver", "minisat").returncode == 20
    marker = new_marker()
    reg = write_registry(tmp_path / "solvers.yaml", {"hang": fake_entry("hang.py", marker),
                                                     "garbage": fake_entry("garbage.py", marker)})
    timeout = pomsat("run", str(sat), "--solver", "hang", "--solvers", str(reg), "--time-limit", "1", "--json")
    assert timeout.returncode == 0 and json.loads(timeout.stdout)["status"] == "TIMEOUT"
    garbage = pomsat("run", str(sat), "--solver", "garbage", "--solvers", str(reg))
    assert garbage.returncode == 0 and "s UNKNOWN" in garbage.stdout


def test_verify_and_decode_of_a_losing_strategy_fail(tmp_path: Path) -> None:
    good = tmp_path / "good.yaml"
    assert pomsat("solve", M3, "--strategy-out", str(good)).returncode == 0
    assert pomsat("verify", M3, str(good)).returncode == 0
    bad = tmp_path / "bad.yaml"
    data = yaml.safe_load(good.read_text())
    data["actions"]["m0"]["o0"] = ["b"]  # b at s0 never reaches G
    bad.write_text(yaml.safe_dump(data))
    proc = pomsat("verify", M3, str(bad))
    assert proc.returncode == 1 and proc.stdout.startswith("not verified"), proc.stdout
    assert pomsat("verify", M3, str(bad), "--json").returncode == 1
    broken = tmp_path / "broken.yaml"
    broken.write_text("class: [")
    assert pomsat("verify", M3, str(broken)).returncode == 2

    cnf = tmp_path / "m3.cnf"
    assert pomsat("compile", M3, "-o", str(cnf)).returncode == 0
    nvars = int(next(line for line in cnf.read_text().splitlines() if line.startswith("p ")).split()[2])
    out = tmp_path / "all-false.txt"  # satisfies nothing, decodes to a strategy that plays nothing
    out.write_text("s SATISFIABLE\nv " + " ".join(str(-v) for v in range(1, nvars + 1)) + " 0\n")
    proc = pomsat("decode", M3, "--map", str(tmp_path / "m3.map.json"), "--assignment", str(out))
    assert proc.returncode == 1 and proc.stdout.startswith("verified: NO"), proc.stdout + proc.stderr


def test_interrupt_exits_130(tmp_path: Path) -> None:
    marker = new_marker()
    reg = write_registry(tmp_path / "solvers.yaml", {"hang": fake_entry("hang.py", marker)})
    # a fixed class: the default path's belief-support witness would answer M3 before any solver ran
    proc = subprocess.Popen([sys.executable, "-m", "pomsat", "solve", M3, "--strategy", "memoryless",
                             "--solver", "hang", "--solvers", str(reg)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120
        while not survivors(marker) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert survivors(marker), "the fake solver never started"
    finally:
        os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    assert survivors(marker) == []
