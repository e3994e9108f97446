"""Contained runs: every process a solver starts stays inside the run's limits and dies with it.

Each test uses a real misbehaving fake solver (``tests/fake_solvers/``): a grandchild that leaves
its session and is reparented, orphans burning CPU time, a solver that outlives a killed pomsat,
a killed bench worker, a solver that prints without end.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
import yaml

from pomsat.runners.process.executor import Limits, execute

from fakes import FAKES, big_drn, kill_survivors, new_marker, survivors, wait_for, write_cnf

PY = sys.executable
REPO = Path(__file__).resolve().parent.parent


def fake(script: str, cnf: Path, marker: str, *extra: str) -> list[str]:
    return [PY, str(FAKES / script), str(cnf), "--marker", marker, *extra]


@pytest.fixture
def cnf(tmp_path: Path) -> Path:
    return write_cnf(tmp_path / "f.cnf", 2, [[1, 2], [-1]])


def seconds_until_gone(marker: str, timeout: float = 5.0) -> float:
    """Seconds until no process with ``marker`` is alive (``timeout`` if some still are)."""
    start = time.monotonic()
    while survivors(marker):
        if time.monotonic() - start > timeout:
            return timeout
        time.sleep(0.01)
    return time.monotonic() - start


# -- 1. escaped descendants ----------------------------------------------------------------------
def test_an_escaped_grandchild_counts_against_the_memory_limit_and_dies(tmp_path: Path, cnf: Path) -> None:
    """setsid + double fork + 300 MB under a 200 MB limit: MEMOUT, the real peak, nothing left."""
    marker = new_marker()
    try:
        out = execute(fake("escape_grow.py", cnf, marker, "--mb", "300"), Limits.of(8, 200), tmp_path)
        left = survivors(marker)
    finally:
        kill_survivors(marker)
    assert out.limit == "memory", out
    assert out.peak_rss_mb > 200
    assert out.containment == "subreaper"
    assert left == []


def test_an_escaped_grandchild_dies_when_the_solver_exits(tmp_path: Path, cnf: Path) -> None:
    marker = new_marker()
    try:
        out = execute(fake("escape_grow.py", cnf, marker, "--mb", "80", "--wait", "0.5"), Limits(wall_s=20), tmp_path)
        left = survivors(marker)  # at once: not a moment later
    finally:
        kill_survivors(marker)
    assert out.returncode == 0 and out.limit is None
    assert out.peak_rss_mb >= 80  # the grandchild's memory is the run's
    assert left == []


def test_cpu_time_of_reparented_orphans_is_counted(tmp_path: Path, cnf: Path) -> None:
    """Four orphans burn 0.5 s each after their parent exited: the run used >= 2 s of CPU."""
    out = execute(fake("orphan_cpu.py", cnf, new_marker(), "--children", "4", "--seconds", "0.5"),
                  Limits(wall_s=60), tmp_path)
    assert out.returncode == 0
    assert out.cpu_s >= 1.9, out.cpu_s


def test_cpu_limit_covers_orphans(tmp_path: Path, cnf: Path) -> None:
    out = execute(fake("orphan_cpu.py", cnf, new_marker(), "--children", "4", "--seconds", "1"),
                  Limits(wall_s=60, cpu_s=1.5), tmp_path)
    assert out.limit == "cpu", out


def test_the_record_says_which_containment_was_in_force(tmp_path: Path, cnf: Path) -> None:
    registry = tmp_path / "solvers.yaml"
    registry.write_text(yaml.safe_dump({"solvers": {"fake": {
        "binary": PY, "args": [str(FAKES / "silent.py"), "{cnf}"], "convention": "competition"}}}))
    out = subprocess.run([PY, "-m", "pomsat", "run", str(cnf), "--solver", "fake", "--solvers", str(registry),
                          "--json"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert '"containment": "subreaper"' in out.stdout


# -- 2. dying with pomsat ------------------------------------------------------------------------
def _fake_registry(tmp_path: Path, marker: str, pidfile: Path, as_name: str = "kissat") -> Path:
    entry = {"binary": PY,
             "args": [str(FAKES / "escape_grow.py"), "{cnf}", "--marker", marker, "--mb", "10",
                      "--pidfile", str(pidfile)],
             "convention": "competition", "version_args": ["-c", "print('fake 1.0')"]}
    path = tmp_path / "fake-solvers.yaml"
    path.write_text(yaml.safe_dump({"solvers": {as_name: entry}}))
    return path


def _suite(tmp_path: Path, tasks: int = 1) -> Path:
    suite = {"name": "hold", "limits": {"time_s": 60, "mem_mb": 1024}, "repetitions": tasks,
             "instances": [{"model": str(REPO / "examples" / "paper-m1.yaml"), "expected": "winning"}],
             "configurations": [{"name": "fake", "solver": "kissat", "encoding": "layered"}]}
    path = tmp_path / "hold.yaml"
    path.write_text(yaml.safe_dump(suite))
    return path


def _env(tmp_path: Path, registry: Path) -> dict[str, str]:
    env = {**os.environ, "POMSAT_SOLVERS": str(registry), "PYTHONPATH": str(REPO)}
    return env


def _command(kind: str, tmp_path: Path, cnf: Path, registry: Path) -> list[str]:
    if kind == "run":
        return [PY, "-m", "pomsat", "run", str(cnf), "--solver", "kissat", "--solvers", str(registry),
                "--time-limit", "60"]
    if kind == "bench":
        return [PY, "-m", "pomsat", "bench", str(_suite(tmp_path)), "--jobs", "1", "--results",
                str(tmp_path / "results"), "-q"]
    run_dir = tmp_path / "run"
    made = subprocess.run([PY, "-m", "pomsat", "array", str(_suite(tmp_path)), "--out", str(run_dir), "--dry-run"],
                          capture_output=True, text=True, env=_env(tmp_path, registry), timeout=60)
    assert made.returncode == 0, made.stderr
    return [PY, "-m", "pomsat", "task", str(run_dir), "0"]


@pytest.mark.parametrize("how", ["SIGHUP", "SIGKILL", "SIGKILL-group"])
@pytest.mark.parametrize("kind", ["run", "bench", "task"])
def test_solvers_die_within_a_second_of_pomsat(tmp_path: Path, cnf: Path, kind: str, how: str) -> None:
    marker = new_marker()
    pidfile = tmp_path / "grandchild.pid"
    registry = _fake_registry(tmp_path, marker, pidfile)
    argv = _command(kind, tmp_path, cnf, registry)
    # a runner started under nohup passes SIGHUP on as ignored, and pomsat rightly keeps a
    # signal its user chose to ignore: the child gets the default disposition, as from a terminal
    proc = subprocess.Popen(argv, env=_env(tmp_path, registry), start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            preexec_fn=lambda: signal.signal(signal.SIGHUP, signal.SIG_DFL))
    try:
        wait_for(pidfile.exists, 60, "the escaped grandchild")
        assert survivors(marker), "the fake solver is not running"
        if how == "SIGKILL-group":
            os.killpg(proc.pid, signal.SIGKILL)
        else:
            proc.send_signal(getattr(signal, how))
        proc.wait(timeout=30)
        gone_after = seconds_until_gone(marker, timeout=5)
    finally:
        if proc.poll() is None:
            proc.kill()
        kill_survivors(marker)
    assert gone_after < 1.0, f"{kind}: solver processes outlived pomsat ({how}) by {gone_after:.2f} s"


# -- 3. a dead worker does not hang the bench ----------------------------------------------------
def test_a_sigkilled_bench_worker_is_an_error_record_and_the_bench_ends(tmp_path: Path) -> None:
    """What the OOM killer does to a worker: its task is an ERROR record, its solver tree dies,
    the other task runs to its end (a TIMEOUT here), and the bench ends."""
    marker = new_marker()
    pids = tmp_path / "pids"
    pids.mkdir()
    registry = _fake_registry(tmp_path, marker, pids / "PID")
    suite = _suite(tmp_path, tasks=2)
    text = suite.read_text().replace("time_s: 60", "time_s: 4")
    suite.write_text(text)
    results = tmp_path / "results"
    proc = subprocess.Popen([PY, "-m", "pomsat", "bench", str(suite), "--jobs", "2", "--results", str(results), "-q"],
                            env=_env(tmp_path, registry), start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        wait_for(lambda: len(list(pids.iterdir())) >= 2, 60, "two escaped grandchildren")
        workers = psutil.Process(proc.pid).children()
        assert len(workers) == 2, workers
        victim = workers[0]
        victim_runs = [p.pid for p in victim.children(recursive=True)]
        victim.send_signal(signal.SIGKILL)
        out, err = proc.communicate(timeout=60)
        gone = seconds_until_gone(marker, timeout=5)
    finally:
        if proc.poll() is None:
            proc.kill()
        kill_survivors(marker)
    assert proc.returncode == 0, err
    assert victim_runs and not any(psutil.pid_exists(p) and psutil.Process(p).status() != "zombie"
                                   for p in victim_runs)
    assert gone < 1.0
    records = sorted((json.loads(p.read_text()) for p in (results / "hold" / "records").glob("*.json")), key=lambda r: r["status"])
    assert [r["status"] for r in records] == ["ERROR", "TIMEOUT"], records
    assert "killed by SIGKILL" in records[0]["reason"]
    assert "ERROR 1" in out and "TIMEOUT 1" in out


# -- 4. bounded output ---------------------------------------------------------------------------
#: runs a command and prints, as its last stderr line, the peak RSS (KB) of its reaped descendants
_MAXRSS = ("import resource, subprocess, sys; r = subprocess.run(sys.argv[1:]); "
           "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, file=sys.stderr); sys.exit(r.returncode)")


def pomsat_run_peak(tmp_path: Path, cnf: Path, *fake_args: str) -> tuple[float, dict]:  # type: ignore[type-arg]
    """Run ``pomsat run --json`` on the chatter fake: (pomsat's peak RSS in MB, the record).

    The peak is ``ru_maxrss`` of pomsat and of what it waited for (the supervisor, the fake
    solver; both small), measured by a wrapper process."""
    registry = tmp_path / "solvers.yaml"
    registry.write_text(yaml.safe_dump({"solvers": {"chatter": {
        "binary": PY, "args": [str(FAKES / "chatter.py"), "{cnf}", *fake_args], "convention": "competition"}}}))
    out = subprocess.run([PY, "-c", _MAXRSS, PY, "-m", "pomsat", "run", str(cnf), "--solver", "chatter",
                          "--solvers", str(registry), "--time-limit", "120", "--json", "--workdir", str(tmp_path / "w")],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode in (0, 10, 20), out.stderr  # pomsat run exits like a competition solver
    return int(out.stderr.strip().splitlines()[-1]) / 1024, json.loads(out.stdout)


def test_500_mb_of_output_is_an_output_limit_error_and_pomsat_stays_small(tmp_path: Path, cnf: Path) -> None:
    peak, record = pomsat_run_peak(tmp_path, cnf, "--mb", "500")
    assert record["status"] == "ERROR" and "output limit 64 MB" in record["message"], record
    assert record["limit"] == "output"
    assert peak < 250, peak
    assert (tmp_path / "w" / "solver.out").stat().st_size < 200 * 2**20  # killed near the limit


def test_50_mb_of_value_lines_keep_pomsat_small(tmp_path: Path, cnf: Path) -> None:
    """Under the output limit, far more literals than the CNF's 2 variables: an error, found while
    streaming, without holding the output."""
    peak, record = pomsat_run_peak(tmp_path, cnf, "--mb", "50")
    assert record["status"] == "ERROR" and "more literals than the CNF's 2 variables" in record["message"], record
    assert peak < 250, peak


def test_a_huge_comment_stream_under_the_limit_is_read_as_it_streams(tmp_path: Path, cnf: Path) -> None:
    peak, record = pomsat_run_peak(tmp_path, cnf, "--mb", "50", "--kind", "c")
    assert record["status"] == "SAT" and record["message"] == "no model printed: answer unverified", record
    assert peak < 250, peak


# -- model loading inside bench / task runs under the task's memory limit --------------------------


def test_model_loading_in_a_task_runs_under_the_tasks_memory_limit(tmp_path: Path) -> None:
    # 150,000 states need well over 100 MB to load: far from the limit whatever heap the forked
    # worker inherits
    model = big_drn(tmp_path / "big.drn", 150_000)
    suite = {"name": "bigload", "limits": {"time_s": 60, "mem_mb": 32}, "repetitions": 1,
             "instances": [{"model": str(model), "target": "label:goal"}],
             "configurations": [{"name": "k", "solver": "kissat", "encoding": "layered"}]}
    path = tmp_path / "bigload.yaml"
    path.write_text(yaml.safe_dump(suite))
    out = subprocess.run([PY, "-m", "pomsat", "bench", str(path), "--jobs", "1", "--results", str(tmp_path / "r"), "-q"],
                         capture_output=True, text=True, timeout=300, env={**os.environ, "PYTHONPATH": str(REPO)})
    assert out.returncode == 0, out.stderr
    (record_file,) = (tmp_path / "r" / "bigload" / "records").glob("*.json")
    record = json.loads(record_file.read_text())
    assert record["status"] == "MEMOUT", (record["reason"], out.stderr[-3000:])
    assert "loading the model took more than the memory limit of 32 MB" in record["reason"]
