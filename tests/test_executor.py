"""The executor: argv without a shell, limits, signals, per-run measurements, clean-up."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Iterator

import psutil
import pytest

from pomsat.compiler.errors import UsageError
from pomsat.runners.process.executor import Limits, Terminated, execute

from fakes import FAKES, new_marker, survivors, write_cnf

PY = sys.executable


def fake(script: str, cnf: Path, marker: str, *extra: str) -> list[str]:
    return [PY, str(FAKES / script), str(cnf), "--marker", marker, *extra]


@pytest.fixture
def cnf(tmp_path: Path) -> Path:
    return write_cnf(tmp_path / "f.cnf", 2, [[1, 2], [-1]])


def test_argv_reaches_the_program_unchanged_without_a_shell(tmp_path: Path) -> None:
    strange = ["a b", "it's", '"q"', "$(touch pwned)", "; rm -rf x", "*", "\\n"]
    code = "import json, sys; print(json.dumps(sys.argv[1:])); print('to stderr', file=sys.stderr)"
    out = execute([PY, "-c", code, *strange], Limits(), tmp_path / "w")
    assert json.loads(out.stdout_text()) == strange
    assert out.stderr_text() == "to stderr\n"
    assert out.stdout_path.parent == tmp_path / "w"
    assert not (tmp_path / "pwned").exists() and not Path("pwned").exists()
    assert (out.returncode, out.signal, out.limit, out.signalled) == (0, None, None, False)


def test_exit_codes_and_own_signals(tmp_path: Path) -> None:
    out = execute([PY, "-c", "import sys; sys.exit(3)"], Limits(), tmp_path)
    assert (out.returncode, out.signal, out.signalled) == (3, None, False)
    out = execute([PY, "-c", "import os, signal; os.kill(os.getpid(), signal.SIGSEGV)"], Limits(), tmp_path)
    assert (out.returncode, out.signal, out.signalled) == (-signal.SIGSEGV, signal.SIGSEGV, False)


def test_missing_program_and_bad_limits(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        execute([str(tmp_path / "no-such-binary")], Limits(), tmp_path)
    with pytest.raises(UsageError):
        Limits(wall_s=0)
    with pytest.raises(UsageError):
        Limits(mem_mb=-1)
    assert Limits(time_s=3) == Limits(wall_s=3, cpu_s=3) == Limits.of(3)


def test_wall_limit_soft_signal_then_everything_gone(tmp_path: Path, cnf: Path) -> None:
    marker = new_marker()
    out = execute(fake("hang.py", cnf, marker, "--children", "2"), Limits(wall_s=0.5), tmp_path)
    assert out.limit == "time" and out.signalled
    assert out.signal == signal.SIGTERM
    assert 0.5 <= out.wall_s < 0.8
    assert survivors(marker) == []


def test_cpu_limit(tmp_path: Path, cnf: Path) -> None:
    marker = new_marker()
    out = execute(fake("cpu_hog.py", cnf, marker, "--mb", "1", "--seconds", "20"),
                  Limits(cpu_s=0.6, wall_s=20), tmp_path)
    assert out.limit == "cpu" and out.signal == signal.SIGTERM
    assert 0.6 <= out.cpu_s < 1.0
    assert survivors(marker) == []


def test_memory_limit_kills_at_once(tmp_path: Path) -> None:
    code = "import time\nx = []\nfor i in range(100):\n    x.append(bytearray(20 << 20)); time.sleep(0.02)\ntime.sleep(60)"
    out = execute([PY, "-c", code], Limits(mem_mb=150, wall_s=30), tmp_path)
    assert out.limit == "memory" and out.signal == signal.SIGKILL
    assert 150 <= out.peak_rss_mb < 150 * 1.3
    assert out.wall_s < 5


def test_address_space_rlimit_backs_up_sampling(tmp_path: Path) -> None:
    # One allocation far beyond the limit fails at once in the child (MemoryError), before any sample.
    code = "import sys\ntry:\n    bytearray(8 << 30)\nexcept MemoryError:\n    sys.exit(42)"
    out = execute([PY, "-c", code], Limits(mem_mb=100), tmp_path)
    assert out.returncode == 42


@pytest.mark.parametrize("soft", [signal.SIGINT, signal.SIGTERM])
def test_soft_signal_is_the_entrys(tmp_path: Path, cnf: Path, soft: signal.Signals) -> None:
    log = tmp_path / "got"
    marker = new_marker()
    out = execute(fake("signal_log.py", cnf, marker, "--log", str(log)), Limits(wall_s=0.3), tmp_path,
                  soft_signal=soft)
    assert log.read_text() == soft.name
    assert out.limit == "time" and out.returncode == 0 and "s UNKNOWN" in out.stdout_text()


def test_sigkill_after_the_grace_period(tmp_path: Path, cnf: Path) -> None:
    marker = new_marker()
    start = time.monotonic()
    out = execute(fake("ignore_term.py", cnf, marker, "--children", "2"), Limits(wall_s=0.4, grace_s=0.4), tmp_path)
    elapsed = time.monotonic() - start
    assert out.limit == "time" and out.signal == signal.SIGKILL
    assert 0.8 <= elapsed < 1.3
    assert survivors(marker) == []


def test_escaped_descendants_are_killed(tmp_path: Path, cnf: Path) -> None:
    marker = new_marker()
    out = execute(fake("escape.py", cnf, marker, "--delay", "0.3"), Limits(), tmp_path)
    assert out.returncode == 0 and out.limit is None
    time.sleep(0.05)
    assert survivors(marker) == []


def test_cpu_time_is_per_run_not_cumulative(tmp_path: Path, cnf: Path) -> None:
    first = execute(fake("cpu_hog.py", cnf, new_marker(), "--mb", "1", "--seconds", "0.5"), Limits(), tmp_path)
    assert first.cpu_s >= 0.5
    second = execute([PY, "-S", "-c", "pass"], Limits(), tmp_path)
    assert second.cpu_s < 0.25  # RUSAGE_CHILDREN would include the first run's 0.5 s


def _time_v(path: Path) -> tuple[float, float]:
    text = path.read_text()
    user = float(re.search(r"User time \(seconds\): ([\d.]+)", text).group(1))  # type: ignore[union-attr]
    system = float(re.search(r"System time \(seconds\): ([\d.]+)", text).group(1))  # type: ignore[union-attr]
    kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", text).group(1))  # type: ignore[union-attr]
    return user + system, kb / 1024


@pytest.mark.parametrize("mb", [150, 16])
def test_figures_agree_with_usr_bin_time(tmp_path: Path, cnf: Path, mb: int) -> None:
    """Same run, measured by /usr/bin/time -v (its child) and by the executor (the whole tree,
    /usr/bin/time included).

    150 MB is above pytest's own RSS (wait4's figure is used), 16 MB below it (samples are used).
    """
    gnu_time = shutil.which("time", path="/usr/bin") or ""
    if not gnu_time:
        pytest.skip("/usr/bin/time is not installed (Debian package 'time')")
    report = tmp_path / "time.txt"
    argv = [gnu_time, "-v", "-o", str(report),
            *fake("cpu_hog.py", cnf, new_marker(), "--mb", str(mb), "--seconds", "1.0")]
    out = execute(argv, Limits(), tmp_path)
    assert out.returncode == 0
    cpu, peak = _time_v(report)
    assert cpu >= 0.95  # the hog burnt 1 s; GNU time truncates to hundredths (0.99 seen)
    if mb < 50:
        assert psutil.Process().memory_info().rss / 2**20 > peak  # so this case exercises the samples
    assert abs(out.cpu_s - cpu) <= 0.1 * cpu, (out.cpu_s, cpu)
    assert abs(out.peak_rss_mb - peak) <= 0.1 * peak, (out.peak_rss_mb, peak)


@pytest.fixture
def ctrl_c_raises() -> Iterator[None]:
    """Python's Ctrl-C handler for the test, even if pytest was started with SIGINT ignored (a
    job started with & from a script: Python then installs no handler, and SIGINT does nothing)."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def _interrupt_during_run(tmp_path: Path, cnf: Path, sig: int, expected: type[BaseException]) -> None:
    marker = new_marker()
    timer = threading.Timer(0.4, os.kill, (os.getpid(), sig))
    timer.start()
    start = time.monotonic()
    try:
        with pytest.raises(expected):
            execute(fake("hang.py", cnf, marker, "--children", "2"), Limits(wall_s=30), tmp_path)
    finally:
        timer.cancel()
    assert time.monotonic() - start < 2
    assert survivors(marker) == []


def test_ctrl_c_kills_the_tree_and_reraises(tmp_path: Path, cnf: Path, ctrl_c_raises: None) -> None:
    _interrupt_during_run(tmp_path, cnf, signal.SIGINT, KeyboardInterrupt)


def test_ctrl_c_that_another_thread_receives_still_stops_the_run(tmp_path: Path, cnf: Path,
                                                               ctrl_c_raises: None) -> None:
    # the main thread blocks SIGINT (as while it starts a supervisor), so the kernel hands the
    # signal to a thread that does not (started before the block: a thread inherits the mask);
    # the main thread must still notice it while it waits for the run
    marker = new_marker()
    go = threading.Event()
    sender = threading.Thread(target=lambda: go.wait() and time.sleep(0.4) or os.kill(os.getpid(), signal.SIGINT))
    sender.start()
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    start = time.monotonic()
    try:
        go.set()
        with pytest.raises(KeyboardInterrupt):
            execute(fake("hang.py", cnf, marker, "--children", "2"), Limits(wall_s=30), tmp_path)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
        sender.join()
    assert time.monotonic() - start < 2
    assert survivors(marker) == []


def test_sigterm_to_pomsat_kills_the_tree_and_raises(tmp_path: Path, cnf: Path) -> None:
    if signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        pytest.skip("a SIGTERM handler is already installed in this process")
    _interrupt_during_run(tmp_path, cnf, signal.SIGTERM, Terminated)
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL


def test_large_output_goes_to_files(tmp_path: Path) -> None:
    out = execute([PY, "-c", "import sys; sys.stdout.write('v 1 0\\n' * 1_000_000)"], Limits(wall_s=20), tmp_path)
    assert out.returncode == 0 and out.stdout_path.stat().st_size == 6_000_000


def test_many_trivial_runs_in_a_row(tmp_path: Path, cnf: Path) -> None:
    """Ten runs one after another each come back whole (the overhead per run is measured by
    benchmarks/executor_overhead.py; timings are never asserted in tests)."""
    binary = shutil.which("cadical") or shutil.which("picosat")
    argv = [binary, str(cnf)] if binary else [PY, "-S", "-c", "pass"]
    for _ in range(10):
        out = execute(argv, Limits(wall_s=10, mem_mb=1000), tmp_path)
        assert out.limit is None and out.returncode in (0, 10, 20)
        assert out.wall_s > 0 and out.cpu_s >= 0
