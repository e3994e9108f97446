"""The one code path that runs an external process under limits and measures it.

Every solver run (and every version query) goes through :func:`execute`, so limits, measurements
and clean-up are implemented, tested and trusted once:

* argv lists only, never a shell (paths with spaces or quotes are safe);
* the child leads a new session and process group, so a terminal's Ctrl-C reaches pomsat only, and
  pomsat can signal the whole group;
* wall-clock and CPU-time limits: the entry's soft signal to the group first (SIGINT makes minisat
  print its result, SIGTERM otherwise), SIGKILL to the group after a grace period;
* a memory limit on the whole process tree: the tree's summed RSS and each process's high-water
  RSS (``VmHWM``) are sampled (the main process alone at 0, 1, 2 and 4 ms, the whole tree with
  psutil from 5 ms on, then every 50 ms) and the group is killed at once when the limit is
  exceeded; an address-space rlimit (a generous multiple of the limit) in the child backs the
  sampling up;
* per-run CPU time and max RSS from ``os.wait4`` on the child itself (not the cumulative
  RUSAGE_CHILDREN). CPU time is the larger of wait4's and the sampled tree's. Peak RSS is the
  largest of the sampled tree sum, the sampled high-water marks and wait4's ``ru_maxrss`` -- the
  latter only when it exceeds pomsat's own RSS at the fork, because Linux counts in it the pomsat
  copy the child was before its exec (a 300 MB pomsat makes ``true`` report 300 MB). A run that
  stays below pomsat's RSS and grows in its last few milliseconds is therefore under-reported;
* no core dumps (RLIMIT_CORE 0 in the child);
* after the child exits, every leftover member of its group and every descendant seen by the
  sampler (even one that left the group) is killed;
* if pomsat itself is interrupted (Ctrl-C, or SIGTERM while in the main thread), the child's
  tree is killed and reaped before the exception propagates.

The executor owns limit outcomes: a run whose measured wall time, CPU time or peak memory exceeds
its limit reports that limit, even if the process exited by itself.
"""

from __future__ import annotations

import os
import resource
import select
import signal
import subprocess
import threading
import time
from contextlib import contextmanager
from dataclasses import InitVar, dataclass, field
from pathlib import Path
from typing import Callable, Iterator, Sequence

import psutil

from pomsat.compiler.errors import UsageError

MB = 1024 * 1024

#: seconds between samples: dense at first (short runs still get a figure), then every 50 ms
_SAMPLE_STEPS = (0.001, 0.001, 0.002, 0.001, 0.005, 0.01, 0.02, 0.05)


class Terminated(KeyboardInterrupt):
    """pomsat received SIGTERM while a child ran; raised after the child's tree is killed."""


@dataclass(frozen=True)
class Limits:
    """Resource limits of one run; None means unlimited.

    ``grace_s``: time between the soft signal and SIGKILL. ``address_space_factor``: the child's
    RLIMIT_AS is ``max(factor * mem_mb, mem_mb + 1024)`` MB, far above what the RSS sampling
    allows, so it only stops allocation bursts the sampling cannot see. ``time_s`` (constructor
    only) sets both ``wall_s`` and ``cpu_s``, like :meth:`of`.
    """

    wall_s: float | None = None
    cpu_s: float | None = None
    mem_mb: float | None = None
    grace_s: float = 1.0
    address_space_factor: float = 4.0
    time_s: InitVar[float | None] = None

    def __post_init__(self, time_s: float | None) -> None:
        if time_s is not None:
            if self.wall_s is not None or self.cpu_s is not None:
                raise UsageError("give time_s, or wall_s and cpu_s, not both")
            object.__setattr__(self, "wall_s", time_s)
            object.__setattr__(self, "cpu_s", time_s)
        for name in ("wall_s", "cpu_s", "mem_mb"):
            value = getattr(self, name)
            if value is not None and not value > 0:
                raise UsageError(f"limit {name} must be positive, got {value}")
        if self.grace_s < 0:
            raise UsageError(f"grace period must not be negative, got {self.grace_s}")

    @classmethod
    def of(cls, time_limit: float | None = None, mem_limit: float | None = None,
           grace_s: float = 1.0) -> "Limits":
        """The usual ``--time-limit S --mem-limit MB``: S bounds both wall-clock and CPU time."""
        return cls(wall_s=time_limit, cpu_s=time_limit, mem_mb=mem_limit, grace_s=grace_s)

    def address_space_bytes(self) -> int | None:
        if self.mem_mb is None:
            return None
        mb = max(self.address_space_factor * self.mem_mb, self.mem_mb + 1024)
        return int(mb * MB)

    def as_dict(self) -> dict[str, float | None]:
        return {"wall_s": self.wall_s, "cpu_s": self.cpu_s, "mem_mb": self.mem_mb, "grace_s": self.grace_s}


@dataclass(frozen=True)
class ProcessOutcome:
    """What happened to one process.

    ``returncode`` follows :mod:`subprocess` (``-N`` if killed by signal N); ``signal`` is N or
    None. ``limit`` is None, "time" (wall clock), "cpu" or "memory". ``signalled`` is True if
    pomsat sent the process any signal (limit or clean-up), so a death by signal without it is a
    crash.
    """

    argv: list[str]
    returncode: int
    signal: int | None
    wall_s: float
    cpu_s: float
    peak_rss_mb: float
    limit: str | None
    stdout_path: Path
    stderr_path: Path
    signalled: bool = False

    def stdout_text(self) -> str:
        return self.stdout_path.read_text(errors="replace")

    def stderr_text(self) -> str:
        return self.stderr_path.read_text(errors="replace")


def _memory(proc: psutil.Process) -> tuple[int, int]:
    """(current RSS, high-water RSS since exec) of one process in bytes; (0, 0) if gone."""
    try:
        with open(f"/proc/{proc.pid}/status", "rb") as f:
            data = f.read()
    except (FileNotFoundError, ProcessLookupError):
        return 0, 0
    except PermissionError:
        data = b""
    rss = hwm = -1
    for line in data.splitlines():
        if line.startswith(b"VmRSS:"):
            rss = int(line.split()[1]) * 1024
        elif line.startswith(b"VmHWM:"):
            hwm = int(line.split()[1]) * 1024
    if rss < 0:  # a zombie (no memory left), or no /proc: ask psutil
        try:
            rss = proc.memory_info().rss
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            return 0, 0
    return rss, max(hwm, rss)


class _Tree:
    """Samples the child's process tree: summed RSS, per-process high water, CPU, members seen.

    The first samples (under 5 ms) read the main process's memory only, which is cheap; later
    ones scan the whole tree (about 1 ms with psutil) and its CPU times.
    """

    def __init__(self, pid: int, start: float) -> None:
        self.root = psutil.Process(pid)
        self.start = start
        self.seen: set[psutil.Process] = {self.root}
        self.peak_rss = 0  # largest summed RSS of the tree at one sample
        self.peak_hwm = 0  # largest high-water RSS of a single process
        self.cpu_s = 0.0

    def sample(self, now: float) -> None:
        members = [self.root]
        full = now - self.start >= 0.005
        if full:
            try:
                members += self.root.children(recursive=True)
            except psutil.NoSuchProcess:
                pass
        rss = 0
        cpu = 0.0
        for proc in members:
            current, high = _memory(proc)
            rss += current
            self.peak_hwm = max(self.peak_hwm, high)
            if not full:
                continue  # CPU time to the millisecond is not worth a second file read
            try:
                t = proc.cpu_times()
            except (psutil.NoSuchProcess, psutil.AccessDenied):
                continue
            # children_* hold the time of descendants already reaped, so nothing is counted twice
            cpu += t.user + t.system + t.children_user + t.children_system
            self.seen.add(proc)
        self.peak_rss = max(self.peak_rss, rss)
        self.cpu_s = max(self.cpu_s, cpu)

    def kill_escaped(self) -> None:
        """SIGKILL every descendant seen so far that still runs (those that left the group too)."""
        for proc in self.seen:
            if proc.pid == self.root.pid:
                continue
            try:
                if proc.is_running():  # compares the creation time: a reused pid is left alone
                    proc.kill()
            except psutil.NoSuchProcess:
                continue


def _killpg(pgid: int, sig: int) -> None:
    try:
        os.killpg(pgid, sig)
    except ProcessLookupError:
        pass  # nobody left in the group


def _exited(pid: int) -> bool:
    """Has the child exited? (It stays a zombie, so its pid and group id cannot be reused yet.)"""
    return os.waitid(os.P_PID, pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None


class _ExitWaiter:
    """Sleeps until the child exits or a timeout passes (a pidfd wakes up at once on exit)."""

    def __init__(self, pid: int) -> None:
        self.poll: select.poll | None = None
        self.fd: int | None = None
        try:
            self.fd = os.pidfd_open(pid)
        except (AttributeError, OSError):
            return  # old kernel: plain sleeping, exit noticed at the next wake-up
        self.poll = select.poll()
        self.poll.register(self.fd, select.POLLIN)

    def wait(self, timeout: float) -> None:
        timeout = max(timeout, 0.0)
        if self.poll is None:
            time.sleep(timeout)
        else:
            self.poll.poll(max(1, int(timeout * 1000 + 0.999)))

    def close(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None


@contextmanager
def _sigterm_raises() -> Iterator[None]:
    """While a child runs, SIGTERM to pomsat raises :class:`Terminated` instead of killing pomsat.

    Only in the main thread and only if nobody installed a SIGTERM handler already.
    """
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        yield
        return

    def handler(signum: int, frame: object) -> None:
        raise Terminated(f"pomsat received signal {signum}")

    signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


#: held back while the child is being started, so that Ctrl-C cannot arrive after fork but
#: before Popen returns (the child would then run on with nobody left to kill it)
_START_SIGNALS = {signal.SIGINT, signal.SIGTERM}


def _preexec(limits: Limits) -> Callable[[], None]:
    """Runs in the child between fork and exec.

    Always given, even without a memory limit: it makes subprocess fork rather than vfork, and a
    forked child's pre-exec memory (which Linux folds into its ``ru_maxrss``) is at most pomsat's
    current RSS, whereas a vforked one's is pomsat's all-time peak.
    """
    limit = limits.address_space_bytes()

    def apply() -> None:
        # execute() blocks SIGINT/SIGTERM around Popen; the solver must get them again.
        signal.pthread_sigmask(signal.SIG_UNBLOCK, _START_SIGNALS)
        # A crashing solver in a suite must not fill the disk with core files.
        resource.setrlimit(resource.RLIMIT_CORE, (0, resource.getrlimit(resource.RLIMIT_CORE)[1]))
        if limit is not None:
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    return apply


def _own_rss() -> int:
    """pomsat's current resident set size in bytes."""
    try:
        with open("/proc/self/statm", "rb") as f:
            return int(f.read().split()[1]) * resource.getpagesize()
    except FileNotFoundError:  # no /proc
        return psutil.Process().memory_info().rss


@dataclass
class _Watch:
    """The limit-enforcement state of one running child."""

    proc: subprocess.Popen[bytes]
    limits: Limits
    soft_signal: int
    start: float
    tree: _Tree
    limit: str | None = None
    kill_at: float | None = None
    signalled: bool = False
    steps: Iterator[float] = field(default_factory=lambda: iter(_SAMPLE_STEPS))

    def next_step(self) -> float:
        return next(self.steps, _SAMPLE_STEPS[-1])

    def kill(self) -> None:
        self.signalled = True
        _killpg(self.proc.pid, signal.SIGKILL)
        self.tree.kill_escaped()

    def fire(self, which: str, now: float) -> None:
        """A limit was hit: memory kills at once, time and CPU get the soft signal first."""
        if self.limit is not None:
            return
        self.limit = which
        if which == "memory" or self.limits.grace_s == 0:
            self.kill()
            return
        self.signalled = True
        _killpg(self.proc.pid, self.soft_signal)
        self.kill_at = now + self.limits.grace_s

    def run(self) -> float:
        """Enforce the limits until the child exits; return the time it was seen to exit."""
        limits = self.limits
        waiter = _ExitWaiter(self.proc.pid)
        try:
            self.tree.sample(self.start)  # Popen returns after exec, so this is the solver
            next_sample = self.start + self.next_step()
            wall_deadline = self.start + limits.wall_s if limits.wall_s is not None else None
            while True:
                if _exited(self.proc.pid):
                    return time.monotonic()
                now = time.monotonic()
                if now >= next_sample:
                    self.tree.sample(now)
                    next_sample = now + self.next_step()
                    peak = max(self.tree.peak_rss, self.tree.peak_hwm)
                    if limits.mem_mb is not None and peak > limits.mem_mb * MB:
                        self.fire("memory", now)
                    if limits.cpu_s is not None and self.tree.cpu_s > limits.cpu_s:
                        self.fire("cpu", now)
                if wall_deadline is not None and now >= wall_deadline:
                    self.fire("time", now)
                if self.kill_at is not None and now >= self.kill_at:
                    self.kill()
                    self.kill_at = None
                wake = next_sample
                if wall_deadline is not None and self.limit is None:
                    wake = min(wake, wall_deadline)
                if self.kill_at is not None:
                    wake = min(wake, self.kill_at)
                waiter.wait(wake - now)
        finally:
            waiter.close()


def _reap(proc: subprocess.Popen[bytes]) -> tuple[int, resource.struct_rusage]:
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = -os.WTERMSIG(status) if os.WIFSIGNALED(status) else os.WEXITSTATUS(status)
    return proc.returncode, usage


def execute(argv: Sequence[str | os.PathLike[str]], limits: Limits, workdir: Path,
            soft_signal: int = signal.SIGTERM, *, name: str = "run",
            env: dict[str, str] | None = None) -> ProcessOutcome:
    """Run ``argv`` under ``limits``; stdout and stderr go to ``workdir/NAME.out`` and ``.err``.

    Raises OSError if the program cannot be started (e.g. FileNotFoundError); re-raises
    KeyboardInterrupt / :class:`Terminated` after killing the child's tree.
    """
    args = [os.fspath(a) for a in argv]
    if not args:
        raise UsageError("empty command line")
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    stdout_path = workdir / f"{name}.out"
    stderr_path = workdir / f"{name}.err"
    proc: subprocess.Popen[bytes] | None = None
    watch: _Watch | None = None
    with _sigterm_raises():
        try:
            own_rss = _own_rss()
            with open(stdout_path, "wb") as out, open(stderr_path, "wb") as err:
                start = time.monotonic()
                old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, _START_SIGNALS)
                try:
                    proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=out, stderr=err,
                                            start_new_session=True, preexec_fn=_preexec(limits),
                                            env=env, close_fds=True)
                finally:
                    # a signal that arrived meanwhile is delivered here, with proc known
                    signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)
            watch = _Watch(proc, limits, soft_signal, start, _Tree(proc.pid, start))
            end = watch.run()
            signalled = watch.signalled  # before the clean-up below, which only hits leftovers
            watch.kill()  # leftovers of the group and escaped descendants
            returncode, usage = _reap(proc)
        except BaseException:
            if proc is not None and proc.returncode is None:
                _killpg(proc.pid, signal.SIGKILL)
                if watch is not None:
                    watch.tree.kill_escaped()
                _reap(proc)
            raise
    wall = end - start
    tree = watch.tree
    cpu = max(usage.ru_utime + usage.ru_stime, tree.cpu_s)
    # wait4's ru_maxrss also counts the pomsat copy the child was before exec (less than pomsat's
    # RSS at the fork): above that it is exact, below it the samples must do.
    waited = usage.ru_maxrss * 1024  # KiB on Linux
    peak = max(tree.peak_rss, tree.peak_hwm, waited if waited > own_rss else 0) / MB
    limit = watch.limit
    if limit is None:  # exited by itself, but over a limit between two samples
        if limits.mem_mb is not None and peak > limits.mem_mb:
            limit = "memory"
        elif limits.cpu_s is not None and cpu > limits.cpu_s:
            limit = "cpu"
        elif limits.wall_s is not None and wall > limits.wall_s:
            limit = "time"
    sig = -returncode if returncode < 0 else None
    return ProcessOutcome(argv=args, returncode=returncode, signal=sig, wall_s=wall, cpu_s=cpu,
                          peak_rss_mb=peak, limit=limit, stdout_path=stdout_path,
                          stderr_path=stderr_path, signalled=signalled)
