"""The run supervisor cannot be taken out from below, and memory figures are the kernel's.

Each test runs a real misbehaving fake solver (``tests/fake_solvers/``): one that SIGKILLs or
SIGSTOPs its own supervisor, a supervisor killed from outside mid-run, 1 GB held in a memfd, a
parent whose copy-on-write children share its pages. Timings are only generous bounds against a
hang, never speed.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import psutil
import pytest
import yaml

from pomsat.runners.process.executor import Limits, execute
from pomsat.runners.process.supervisor import shared_held

from fakes import FAKES, kill_survivors, new_marker, survivors, wait_for, write_cnf

PY = sys.executable
REPO = Path(__file__).resolve().parent.parent

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux process containment")


@pytest.fixture
def cnf(tmp_path: Path) -> Path:
    return write_cnf(tmp_path / "f.cnf", 2, [[1, 2], [-1]])


def fake(script: str, cnf: Path, marker: str, *extra: str) -> list[str]:
    return [PY, str(FAKES / script), str(cnf), "--marker", marker, *extra]


def gone_within(marker: str, seconds: float) -> bool:
    end = time.monotonic() + seconds
    while survivors(marker):
        if time.monotonic() > end:
            return False
        time.sleep(0.02)
    return True


def kill_stopped_supervisors() -> None:
    """A stopped supervisor left behind by a failing test (so it cannot hold the next one)."""
    for proc in psutil.process_iter(["cmdline", "status"]):
        try:
            if proc.info["status"] == psutil.STATUS_STOPPED and any("supervisor.py" in a for a in proc.info["cmdline"] or ()):
                proc.kill()
        except psutil.Error:
            continue


def registry(tmp_path: Path, *args: str) -> Path:
    path = tmp_path / "attack.yaml"
    path.write_text(yaml.safe_dump({"solvers": {"attack": {
        "binary": PY, "args": [str(FAKES / "hit_parent.py"), "{cnf}", *args], "convention": "competition"}}}))
    return path


def pomsat_run(tmp_path: Path, cnf: Path, reg: Path, time_limit: float) -> subprocess.Popen[str]:
    return subprocess.Popen([PY, "-m", "pomsat", "run", str(cnf), "--solver", "attack", "--solvers", str(reg),
                             "--time-limit", str(time_limit), "--json", "--workdir", str(tmp_path / "w")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env={**os.environ, "PYTHONPATH": str(REPO)})


# -- the solver attacks its supervisor -----------------------------------------------------------
@pytest.mark.parametrize("setsid", ["0", "1"])
def test_a_solver_that_sigkills_its_supervisor_dies_with_its_children(tmp_path: Path, cnf: Path, setsid: str) -> None:
    """os.kill(os.getppid(), SIGKILL) with two burners (in its session, or escaped with setsid):
    the outcome says the supervisor died, and nothing of the run is left."""
    marker = new_marker()
    try:
        out = execute(fake("hit_parent.py", cnf, marker, "--children", "2", "--setsid", setsid, "--delay", "0.3"),
                      Limits.of(20, 500), tmp_path)
        clean = gone_within(marker, 1.0)
    finally:
        kill_survivors(marker)
    assert out.supervisor_error is not None and "SIGKILL" in out.supervisor_error, out
    assert out.signal == signal.SIGKILL and out.limit is None
    assert clean, "processes of the run outlived its supervisor"


def test_pomsat_run_records_a_killed_supervisor_as_an_error_without_a_traceback(tmp_path: Path, cnf: Path) -> None:
    marker = new_marker()
    proc = pomsat_run(tmp_path, cnf, registry(tmp_path, "--marker", marker, "--children", "1"), 10)
    try:
        out, err = proc.communicate(timeout=60)
        clean = gone_within(marker, 1.0)
    finally:
        if proc.poll() is None:
            proc.kill()
        kill_survivors(marker)
    assert "Traceback" not in err, err
    record = json.loads(out)
    assert record["status"] == "ERROR", record
    assert record["message"].startswith("supervisor died: the run supervisor was killed by SIGKILL"), record
    assert clean


def test_a_solver_that_stops_its_supervisor_cannot_hold_pomsat_run(tmp_path: Path, cnf: Path) -> None:
    """SIGSTOP to the supervisor under --time-limit 3: pomsat kills it and the run, and ends."""
    marker = new_marker()
    proc = pomsat_run(tmp_path, cnf, registry(tmp_path, "--marker", marker, "--signal", "STOP"), 3)
    try:
        out, err = proc.communicate(timeout=20)  # hang guard; it ends about a second after the stop
        clean = gone_within(marker, 1.0)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        kill_survivors(marker)
        kill_stopped_supervisors()
    record = json.loads(out)
    assert record["status"] == "ERROR" and "was stopped" in record["message"], (record, err)
    assert clean


def test_sigterm_ends_pomsat_while_its_supervisor_is_stopped(tmp_path: Path, cnf: Path) -> None:
    marker = new_marker()
    pidfile = tmp_path / "solver.pid"
    proc = pomsat_run(tmp_path, cnf, registry(tmp_path, "--marker", marker, "--signal", "STOP",
                                              "--pidfile", str(pidfile)), 60)
    try:
        wait_for(pidfile.exists, 60, "the solver's stop signal")
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=20)
        clean = gone_within(marker, 1.0)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        kill_survivors(marker)
        kill_stopped_supervisors()
    assert proc.returncode is not None
    assert clean


def test_a_supervisor_killed_from_outside_is_reported_and_not_run_again(tmp_path: Path, cnf: Path) -> None:
    """The supervisor SIGKILLed mid-run: execute reports it, the solver and its child are gone,
    and no second copy of the solver was started."""
    marker = new_marker()
    started: set[int] = set()
    stop = threading.Event()

    def attack() -> None:
        first_seen: float | None = None
        killed = False
        while not stop.is_set():
            for proc in survivors(marker):
                try:
                    parent = proc.parent()
                    if parent is not None and "supervisor.py" in " ".join(parent.cmdline()):
                        started.add(proc.pid)  # a solver (its child's parent is the solver)
                        first_seen = first_seen or time.monotonic()
                        if not killed and time.monotonic() - first_seen > 0.5:
                            parent.kill()
                            killed = True
                except psutil.Error:
                    continue
            time.sleep(0.02)

    watcher = threading.Thread(target=attack, daemon=True)
    watcher.start()
    try:
        out = execute(fake("hang.py", cnf, marker, "--children", "1"), Limits.of(8, 500), tmp_path)
        clean = gone_within(marker, 1.0)
    finally:
        stop.set()
        watcher.join(5)
        kill_survivors(marker)
    assert out.supervisor_error is not None and "SIGKILL" in out.supervisor_error, out
    assert out.wall_s < 8, "the run went on to its time limit: a second copy ran"
    assert len(started) == 1, started
    assert clean


def test_the_executor_is_usable_after_a_supervisor_died(tmp_path: Path, cnf: Path) -> None:
    marker = new_marker()
    try:
        first = execute(fake("hit_parent.py", cnf, marker), Limits.of(20, 500), tmp_path)
    finally:
        kill_survivors(marker)
    assert first.supervisor_error is not None
    again = execute(["true"], Limits.of(10, 100), tmp_path)
    assert again.returncode == 0 and again.supervisor_error is None


# -- memory as the kernel counts it ---------------------------------------------------------------
def test_memory_held_in_a_memfd_counts_against_the_limit(tmp_path: Path, cnf: Path) -> None:
    """1 GB written into a memfd, never mapped (no RSS at all), under a 300 MB limit: MEMOUT (the
    file cap raised: by default a memfd, like any file of the run, stops at the output limit)."""
    out = execute(fake("memfd_hold.py", cnf, new_marker(), "--mb", "1000"),
                  Limits(time_s=30, mem_mb=300, max_output_mb=2000), tmp_path)
    assert out.limit == "memory", out
    assert out.peak_rss_mb > 300
    assert out.memory_source == "pss"


def test_copy_on_write_children_count_once(tmp_path: Path, cnf: Path) -> None:
    """A 300 MB parent and 4 sleeping children sharing its pages: 1.5 GB of summed RSS, ~300 MB
    of PSS; no MEMOUT under 1000 MB and a peak near the parent's size."""
    out = execute(fake("cow_fork.py", cnf, new_marker(), "--mb", "300", "--children", "4", "--hold", "1.5"),
                  Limits.of(30, 1000), tmp_path)
    assert out.limit is None and out.returncode == 0, out
    assert 290 < out.peak_rss_mb < 700, out.peak_rss_mb


def test_a_hundred_copy_on_write_children_are_no_memout(tmp_path: Path, cnf: Path) -> None:
    """100 MB shared by 101 processes is 10 GB of summed RSS and ~100 MB of PSS."""
    out = execute(fake("cow_fork.py", cnf, new_marker(), "--mb", "100", "--children", "100", "--hold", "2"),
                  Limits.of(60, 800), tmp_path)
    assert out.limit is None and out.supervisor_error is None, out  # busy reading, never silent
    assert out.peak_rss_mb < 800


def test_private_memory_over_the_limit_is_still_a_memout(tmp_path: Path, cnf: Path) -> None:
    """Three children allocating 400 MB each (private pages): PSS equals RSS, MEMOUT under 500."""
    out = execute(fake("fork_memory.py", cnf, new_marker(), "--children", "3", "--mb", "400"),
                  Limits.of(30, 500), tmp_path)
    assert out.limit == "memory", out


def test_shared_held_counts_each_memfd_once() -> None:
    fd = os.memfd_create("pomsat-test")
    try:
        os.write(fd, b"x" * (4 << 20))
        again = os.dup(fd)
        try:
            held = shared_held({os.getpid()})
        finally:
            os.close(again)
    finally:
        os.close(fd)
    assert 4 << 20 <= held < 8 << 20


# -- everything a run writes is bounded -----------------------------------------------------------
def test_every_file_of_a_run_stops_at_the_output_limit(tmp_path: Path, cnf: Path) -> None:
    """A solver printing 200 MB as fast as it can under a 16 MB output limit: the file on disk is
    the limit and a byte (RLIMIT_FSIZE), whatever the sampling saw."""
    out = execute(fake("chatter.py", cnf, new_marker(), "--mb", "200", "--kind", "c"),
                  Limits(wall_s=60, max_output_mb=16), tmp_path, name="chat")
    assert out.limit == "output", out
    assert (tmp_path / "chat.out").stat().st_size <= 16 * 2**20 + 1


def test_a_memfd_is_a_file_of_the_run_too(tmp_path: Path, cnf: Path) -> None:
    """Under the default limits the fake's 1 GB memfd write fails at the output limit (EFBIG)."""
    out = execute(fake("memfd_hold.py", cnf, new_marker(), "--mb", "1000"), Limits.of(30, 4000), tmp_path)
    assert out.returncode != 0 and out.peak_rss_mb < 500, out
    assert "File too large" in out.stderr_text()


def _run_sized_proof(tmp_path: Path, cnf: Path, proof: Path, mb: int):
    """Run the fake that writes an ``mb``-MB DRAT proof, under a 32 MB proof limit."""
    from pomsat.runners.solvers.registry import load_registry
    from pomsat.runners.solvers.run import run_solver

    reg = tmp_path / "prf.yaml"
    reg.write_text(yaml.safe_dump({"solvers": {"prf": {
        "binary": PY, "args": [str(FAKES / "sized_proof.py"), "{cnf}", "--mb", str(mb)], "convention": "competition",
        "proof": "drat-text", "proof_args": ["--proof", "{proof}"]}}}))
    return run_solver(load_registry(reg).get("prf"), cnf, Limits(wall_s=60, max_proof_mb=32), tmp_path / "w", proof=proof)


def test_a_proof_counts_against_its_own_limit(tmp_path: Path, cnf: Path) -> None:
    proof = tmp_path / "p.drat"
    result = _run_sized_proof(tmp_path, cnf, proof, mb=300)
    assert result.status == "ERROR" and result.message.startswith("proof limit 32 MB"), result
    # sampled (dense near the limit); the hard cap on every file is the larger limit, the output's
    assert proof.stat().st_size <= (64 + 1) * 2**20 + 1


def test_an_old_proof_file_is_not_the_runs(tmp_path: Path, cnf: Path) -> None:
    proof = tmp_path / "p.drat"
    proof.write_bytes(b"x" * (40 << 20))
    result = _run_sized_proof(tmp_path, cnf, proof, mb=1)
    assert result.status == "UNSAT", result


def test_a_c_program_past_the_file_cap_dies_of_sigxfsz_and_is_an_output_limit(tmp_path: Path) -> None:
    """``yes`` (C, default dispositions: the supervisor's ignored SIGXFSZ is not passed on)."""
    if shutil.which("yes") is None:
        pytest.skip("no yes(1)")
    out = execute(["yes"], Limits(wall_s=30, max_output_mb=1), tmp_path)
    assert out.signal == signal.SIGXFSZ and out.limit == "output", out
    assert (tmp_path / "run.out").stat().st_size == 2**20 + 1


# -- both ways of starting the solver give it its death signal -------------------------------------
@pytest.mark.parametrize("way", ["setpriv", "fork"])
def test_the_solver_dies_with_whoever_started_it(tmp_path: Path, way: str) -> None:
    """A helper process plays the supervisor: it starts ``sleep 60`` with supervisor._start and
    exits at once; the kernel kills the sleep (PR_SET_PDEATHSIG), with setpriv as the exec shim
    or with the fork fallback."""
    from pomsat.runners.process import supervisor

    if way == "setpriv" and supervisor._SETPRIV is None:
        pytest.skip("no setpriv with --pdeathsig")
    marker = new_marker()
    pidfile = tmp_path / "pid"
    script = (
        "import os, sys\n"
        "from pomsat.runners.process import supervisor\n"
        f"supervisor._SETPRIV = None if {way!r} == 'fork' else supervisor._SETPRIV\n"
        "out = os.open(os.devnull, os.O_WRONLY)\n"
        f"pid = supervisor._start({{'argv': ['sleep', '60', {marker!r}]}}, out, out)\n"
        f"open({str(pidfile)!r}, 'w').write(str(pid))\n"
        "os._exit(0)\n")
    try:
        subprocess.run([PY, "-c", script], check=True, timeout=60, env={**os.environ, "PYTHONPATH": str(REPO)})
        sleeper = int(pidfile.read_text())
        gone = gone_within(marker, 5.0)
    finally:
        kill_survivors(marker)
    assert sleeper > 0 and gone, "the solver outlived the process that started it"


@pytest.mark.parametrize("way", ["setpriv", "fork"])
def test_a_missing_program_is_file_not_found_either_way(way: str) -> None:
    from pomsat.runners.process import supervisor

    if way == "setpriv" and supervisor._SETPRIV is None:
        pytest.skip("no setpriv with --pdeathsig")
    saved = supervisor._SETPRIV
    supervisor._SETPRIV = None if way == "fork" else saved
    out = os.open(os.devnull, os.O_WRONLY)
    try:
        with pytest.raises(FileNotFoundError):
            supervisor._start({"argv": ["no-such-solver-anywhere"]}, out, out)
        pid = supervisor._start({"argv": ["sh", "-c", "exit 3"]}, out, out)
        assert os.WEXITSTATUS(os.waitpid(pid, 0)[1]) == 3
    finally:
        supervisor._SETPRIV = saved
        os.close(out)


def test_a_bench_whose_solver_kills_its_supervisor_records_errors_and_leaves_nothing(tmp_path: Path) -> None:
    marker = new_marker()
    registry = tmp_path / "fake-solvers.yaml"
    registry.write_text(yaml.safe_dump({"solvers": {"kissat": {
        "binary": PY, "args": [str(FAKES / "hit_parent.py"), "{cnf}", "--marker", marker],
        "convention": "competition", "version_args": ["-c", "print('fake 1.0')"]}}}))
    suite = tmp_path / "hit.yaml"
    suite.write_text(yaml.safe_dump({
        "name": "hit", "limits": {"time_s": 30, "mem_mb": 1024}, "repetitions": 2,
        "instances": [{"model": str(REPO / "examples" / "paper-m1.yaml"), "expected": "winning"}],
        "configurations": [{"name": "fake", "solver": "kissat", "encoding": "layered"}]}))
    try:
        out = subprocess.run([PY, "-m", "pomsat", "bench", str(suite), "--jobs", "1", "--results",
                              str(tmp_path / "r"), "-q"], capture_output=True, text=True, timeout=300,
                             env={**os.environ, "POMSAT_SOLVERS": str(registry), "PYTHONPATH": str(REPO)})
        clean = gone_within(marker, 1.0)
    finally:
        kill_survivors(marker)
    assert out.returncode == 0, out.stderr
    records = [json.loads(p.read_text()) for p in (tmp_path / "r" / "hit" / "records").glob("*.json")]
    assert len(records) == 2
    for record in records:
        assert record["status"] == "ERROR" and "supervisor died" in record["reason"], record["reason"]
    assert clean
