"""Solver runs end to end: each fault gives its recorded status and leaves no process behind;
real solvers decide small formulas with checked models; a new solver is only a YAML entry."""

from __future__ import annotations

import json
import lzma
import signal
import time
from pathlib import Path

import pytest

from pomsat.compiler.result import CRASH, ERROR, MEMOUT, SAT, TIMEOUT, UNKNOWN, UNSAT
from pomsat.runners.cli.main import main
from pomsat.runners.process.executor import Limits
from pomsat.runners.solvers.registry import load_registry
from pomsat.runners.solvers.run import SolverResult, run_solver

from fakes import fake_entry, new_marker, pigeonhole, small_sat, survivors, write_cnf, write_registry

INSTALLED = ("kissat", "cadical", "minisat", "picosat", "cryptominisat5")


@pytest.fixture
def sat_cnf(tmp_path: Path) -> Path:
    return write_cnf(tmp_path / "sat.cnf", *small_sat())


@pytest.fixture
def unsat_cnf(tmp_path: Path) -> Path:
    return write_cnf(tmp_path / "php43.cnf", *pigeonhole(4, 3))


@pytest.fixture(scope="module")
def hard_cnf(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Pigeonhole 11 -> 10: minutes for any CDCL solver, so a 1 s limit always fires."""
    return write_cnf(tmp_path_factory.mktemp("hard") / "php1110.cnf", *pigeonhole(11, 10))


def run_fake(tmp_path: Path, cnf: Path, script: str, *extra: str, limits: Limits | None = None,
             **entry_options: str) -> tuple[SolverResult, str, float]:
    """Run one fake through a user registry file; return the result, its marker and the elapsed time."""
    marker = new_marker()
    user = write_registry(tmp_path / "fakes.yaml", {"fake": fake_entry(script, marker, *extra, **entry_options)})
    entry = load_registry(user).get("fake")
    start = time.monotonic()
    result = run_solver(entry, cnf, limits if limits is not None else Limits(), tmp_path / "work")
    return result, marker, time.monotonic() - start


def assert_gone(marker: str) -> None:
    time.sleep(0.05)  # killed processes need a moment to turn into zombies
    assert survivors(marker) == []


class TestFaults:
    def test_crash(self, tmp_path: Path, sat_cnf: Path) -> None:
        result, marker, _ = run_fake(tmp_path, sat_cnf, "crash.py")
        assert result.status == CRASH and result.signal == signal.SIGSEGV
        assert "SIGSEGV" in result.message
        assert result.verdict("SAT") == "unknown"
        assert_gone(marker)

    def test_hang_with_children_is_gone_within_3_s_of_a_2_s_limit(self, tmp_path: Path, sat_cnf: Path) -> None:
        result, marker, elapsed = run_fake(tmp_path, sat_cnf, "hang.py", "--children", "3",
                                           limits=Limits.of(2.0))
        assert result.status == TIMEOUT and result.limit == "time"
        assert 2.0 <= elapsed < 3.0
        assert_gone(marker)

    def test_ignoring_sigterm_gets_sigkill_after_the_grace(self, tmp_path: Path, sat_cnf: Path) -> None:
        result, marker, elapsed = run_fake(tmp_path, sat_cnf, "ignore_term.py", "--children", "2",
                                           limits=Limits.of(1.0, grace_s=0.5))
        assert result.status == TIMEOUT and result.signal == signal.SIGKILL
        assert 1.5 <= elapsed < 2.2
        assert_gone(marker)

    def test_memory_hungry_fork_tree_is_stopped_near_its_limit(self, tmp_path: Path, sat_cnf: Path) -> None:
        # three children grow 10 MB every 20 ms each, towards 3 x 400 MB
        result, marker, elapsed = run_fake(tmp_path, sat_cnf, "fork_memory.py", "--children", "3",
                                           "--mb", "400", limits=Limits(mem_mb=300, wall_s=30))
        assert result.status == MEMOUT and result.limit == "memory"
        assert 300 <= result.peak_rss_mb < 300 * 1.35, result.peak_rss_mb
        assert elapsed < 5
        assert "memory limit 300 MB" in result.message
        assert_gone(marker)

    def test_garbage(self, tmp_path: Path, sat_cnf: Path) -> None:
        result, marker, _ = run_fake(tmp_path, sat_cnf, "garbage.py")
        assert result.status == ERROR and "not a c, s or v line" in result.message
        assert_gone(marker)

    def test_sat_with_a_wrong_model(self, tmp_path: Path, sat_cnf: Path) -> None:
        result, marker, _ = run_fake(tmp_path, sat_cnf, "wrong_model.py")
        assert result.status == ERROR and not result.model_checked
        assert "falsifies clause 1 of 5" in result.message
        assert result.answer is None
        assert_gone(marker)

    def test_unsat_claim_on_a_satisfiable_formula(self, tmp_path: Path, sat_cnf: Path) -> None:
        # the status is what the solver said; the verdict against what is known is "wrong"
        result, marker, _ = run_fake(tmp_path, sat_cnf, "claim_unsat.py")
        assert result.status == UNSAT
        assert result.verdict("SAT") == "wrong"
        assert result.verdict(None) == "unverified"
        assert_gone(marker)

    def test_silent_exit_0_is_unknown_but_a_silent_failure_is_an_error(self, tmp_path: Path, sat_cnf: Path) -> None:
        result, _, _ = run_fake(tmp_path, sat_cnf, "silent.py")
        assert result.status == UNKNOWN
        result, _, _ = run_fake(tmp_path, sat_cnf, "silent.py", "--exit-code", "3")
        assert result.status == ERROR and "exit code 3" in result.message

    def test_s_line_contradicting_the_exit_code(self, tmp_path: Path, sat_cnf: Path) -> None:
        result, _, _ = run_fake(tmp_path, sat_cnf, "contradiction.py")
        assert result.status == ERROR and "exit code 20" in result.message

    def test_late_answer_is_kept_but_does_not_count(self, tmp_path: Path, sat_cnf: Path) -> None:
        result, marker, _ = run_fake(tmp_path, sat_cnf, "late.py", "--delay", "1.3",
                                     limits=Limits.of(1.0, grace_s=2.0))
        assert result.status == TIMEOUT and result.late_answer == SAT
        assert result.answer is None and result.verdict("SAT") == "unknown"
        assert "too late" in result.message
        assert_gone(marker)

    def test_a_good_run_after_the_faults(self, tmp_path: Path, sat_cnf: Path) -> None:
        binary = load_registry().get("cadical").resolve() or load_registry().get("kissat").resolve()
        if binary is None:
            pytest.skip("no cadical or kissat")
        user = write_registry(tmp_path / "u.yaml", {"ok": {"binary": binary, "args": ["-q", "{cnf}"],
                                                           "convention": "competition"}})
        result = run_solver(load_registry(user).get("ok"), sat_cnf, Limits.of(10), tmp_path / "w")
        assert result.status == SAT and result.model_checked and result.verdict() == "right"


def test_a_model_check_past_the_wall_limit_is_a_timeout(tmp_path: Path, sat_cnf: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    """The solver answers SAT in time, but reading and checking its model count against the wall
    limit too: when the check passes it, the run is TIMEOUT with the SAT as a late answer. (The
    real case, the paper encoding's HW7 CNF under a 100 s limit, takes minutes: the check's clock
    is moved on instead, right after the solver ran.)"""
    binary = load_registry().get("cadical").resolve() or load_registry().get("kissat").resolve()
    if binary is None:
        pytest.skip("no cadical or kissat")
    user = write_registry(tmp_path / "u.yaml", {"ok": {"binary": binary, "args": ["-q", "{cnf}"],
                                                       "convention": "competition"}})
    import pomsat.runners.solvers.run as solver_run

    real = time.monotonic
    calls = {"n": 0}

    def clock() -> float:  # the run's start, then a minute later
        calls["n"] += 1
        return real() + (0.0 if calls["n"] == 1 else 60.0)

    monkeypatch.setattr(solver_run, "_clock", clock)
    result = run_solver(load_registry(user).get("ok"), sat_cnf, Limits.of(10), tmp_path / "w")
    monkeypatch.undo()
    assert result.status == TIMEOUT and result.late_answer == SAT and not result.model_checked
    assert "checking its model" in result.message and result.answer is None


def needs(name: str) -> str:
    if load_registry().get(name).resolve() is None:
        pytest.skip(f"{name} is not installed")
    return name


@pytest.mark.parametrize("name", INSTALLED)
def test_real_solver_decides_small_formulas(tmp_path: Path, name: str, sat_cnf: Path, unsat_cnf: Path) -> None:
    entry = load_registry().get(needs(name))
    sat = run_solver(entry, sat_cnf, Limits.of(20), tmp_path / "sat")
    assert sat.status == SAT and sat.model_checked, sat.message
    assert sat.verdict("SAT") == "right" and sat.assignment is not None and sat.assignment.size
    unsat = run_solver(entry, unsat_cnf, Limits.of(20), tmp_path / "unsat")
    assert unsat.status == UNSAT and unsat.verdict("UNSAT") == "right"
    assert unsat.returncode == 20 and unsat.cpu_s < 5 and unsat.version == entry.version()
    record = sat.as_dict()
    assert "assignment" not in record and record["answer"] == SAT
    json.dumps(record)


@pytest.mark.parametrize("name", ["minisat", "kissat"])
def test_real_solver_timeout(tmp_path: Path, name: str, hard_cnf: Path) -> None:
    """minisat gets SIGINT (it prints INDET and exits 0), kissat SIGTERM; both are TIMEOUT."""
    entry = load_registry().get(needs(name))
    start = time.monotonic()
    result = run_solver(entry, hard_cnf, Limits.of(1.0), tmp_path / "w")
    assert result.status == TIMEOUT and result.late_answer is None
    assert time.monotonic() - start < 2.5
    if name == "minisat":
        assert result.returncode == 0 and (tmp_path / "w" / "model.txt").read_text().startswith("INDET")


def test_compressed_input_is_unpacked_for_solvers_that_cannot_read_it(tmp_path: Path, sat_cnf: Path) -> None:
    entry = load_registry().get(needs("picosat"))  # picosat rejects .xz and still exits 0
    packed = tmp_path / "sat.cnf.xz"
    packed.write_bytes(lzma.compress(sat_cnf.read_bytes()))
    result = run_solver(entry, packed, Limits.of(20), tmp_path / "w")
    assert result.status == SAT and result.model_checked
    assert result.argv[-1] == str(tmp_path / "w" / "input.cnf")


def test_new_solver_is_a_yaml_entry(tmp_path: Path, sat_cnf: Path, unsat_cnf: Path,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    """A copy of an installed solver under a new name, in a user file, with no code change."""
    base = next((n for n in ("cadical", "kissat", "picosat") if load_registry().get(n).resolve()), None)
    if base is None:
        pytest.skip("no competition-format solver installed")
    user = tmp_path / "my-solvers.yaml"
    user.write_text(f"solvers:\n  my-copy:\n    binary: {load_registry().get(base).resolve()}\n"
                    f"    args: [\"{{cnf}}\"]\n    convention: competition\n")
    assert main(["run", str(sat_cnf), "--solver", "my-copy", "--solvers", str(user), "--json"]) == 10
    record = json.loads(capsys.readouterr().out)
    assert record["solver"] == "my-copy" and record["status"] == SAT and record["model_checked"]
    for key in ("wall_s", "cpu_s", "peak_rss_mb", "version", "answer"):
        assert key in record
    assert main(["run", str(unsat_cnf), "--solver", "my-copy", "--solvers", str(user)]) == 20
    out = capsys.readouterr().out
    assert "s UNSATISFIABLE" in out.splitlines()


def test_run_command_prints_competition_output(tmp_path: Path, sat_cnf: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    needs("kissat")
    assert main(["run", str(sat_cnf), "--solver", "kissat", "--time-limit", "10", "--mem-limit", "500"]) == 10
    lines = capsys.readouterr().out.splitlines()
    assert "s SATISFIABLE" in lines
    values = [int(t) for line in lines if line.startswith("v ") for t in line.split()[1:]]
    assert values[-1] == 0 and len(values) == 5
    assert all(line[0] in "csv" for line in lines)
