"""The one code path that runs an external process under limits and measures it.

Every solver run (and every version query) goes through :func:`execute`, so limits, measurements
and clean-up are implemented, tested and trusted once. The work is done by a per-run supervisor
process (:mod:`pomsat.runners.process.supervisor`), which pomsat starts and waits for:

* argv lists only, never a shell (paths with spaces or quotes are safe);
* the child leads a new session and process group, so a terminal's Ctrl-C reaches pomsat only;
* containment: the supervisor is a child subreaper, so every process the solver starts stays
  visible to it whatever it does to its session or parent (``setsid``, double fork); the run's
  limits and figures cover all of them and all of them are killed when the run ends. The record
  says which containment was in force (``containment``: "subreaper", or "process-group" where
  ``prctl`` is unavailable);
* wall-clock and CPU-time limits: the entry's soft signal to the solver's group first (SIGINT
  makes minisat print its result, SIGTERM otherwise), SIGKILL to everything after a grace period;
* a memory limit on the whole tree: the run's memory as the kernel counts it (proportional set
  sizes plus the shared memory the run holds in memfds, tmpfs files and System V segments;
  ``memory_source`` "pss", or "rss" where ``smaps_rollup`` is unreadable) and each process's
  high-water RSS are sampled (the solver alone at 0, 1, 2 and 4 ms, the whole tree from 5 ms on,
  then every 50 ms) and everything is killed at once past the limit; an address-space rlimit (a
  generous multiple of the limit) in the solver backs the sampling up;
* an output limit (``max_output_mb``, default 64 MB, stdout and stderr together): the output goes
  to files in the run folder and a solver printing more is killed (limit "output"); every file
  the solver writes is capped by ``RLIMIT_FSIZE`` at that limit (or at the proof limit,
  ``max_proof_mb``, when it is larger and a proof is asked), and proof files count against the
  proof limit;
* CPU time counts every process of the run, the reaped orphans too (they are the supervisor's
  children); peak RSS is the largest of the sampled tree sum, the sampled high-water marks,
  orphans' ``ru_maxrss`` and the solver's (the latter only above the supervisor's RSS at the
  fork, which Linux counts in it);
* no core dumps (RLIMIT_CORE 0 in the child);
* it dies with pomsat: the supervisor leads its own session, has ``PR_SET_PDEATHSIG`` and watches
  a pipe from pomsat, so pomsat killed by any signal (SIGKILL of its process group included)
  takes the whole run with it within milliseconds. If pomsat is interrupted (Ctrl-C, or SIGTERM /
  SIGHUP while in the main thread) the run is killed and reaped before the exception propagates;
* the supervisor cannot be taken out from below: the solver has ``PR_SET_PDEATHSIG(SIGKILL)``
  (a dead supervisor means a dead solver), and pomsat watches the supervisor's heartbeat: one that
  died, was stopped (0.5 s) or fell silent (5 s) is killed with the run's whole tree
  (:func:`kill_run_tree`), and the outcome says so (``supervisor_error``); the run is not retried.

The executor owns limit outcomes: a run whose measured wall time, CPU time, peak memory or output
exceeds its limit reports that limit, even if the process exited by itself.
"""

from __future__ import annotations

import atexit
import json
import os
import select
import signal
import subprocess
import sys
import threading
import time
from contextlib import contextmanager
from dataclasses import InitVar, dataclass
from pathlib import Path
from typing import Any, Iterator, Sequence

from pomsat.compiler.errors import UsageError

MB = 1024 * 1024
#: the supervisor runs as a script (``python -I -S``): it imports the standard library only
SUPERVISOR = Path(__file__).with_name("supervisor.py")
#: default cap on what a run may print (stdout and stderr together), in MB
DEFAULT_OUTPUT_MB = 64.0
#: default cap on the proof a run writes (the files given as ``proof_files``), in MB
DEFAULT_PROOF_MB = 2048.0
#: signals that stop pomsat cleanly while a run is under way (SIGHUP: the terminal went away)
STOP_SIGNALS = (signal.SIGTERM, signal.SIGHUP)


class Terminated(KeyboardInterrupt):
    """pomsat received SIGTERM or SIGHUP while a child ran; raised after the child's tree is killed."""


class Cancelled(Exception):
    """The run was stopped through its :class:`Cancel` token (its whole tree killed and reaped).

    ``figures``: what the supervisor measured of the killed run (``cpu_s``, ``wall_s``, ...), or {}.
    """

    def __init__(self, message: str, figures: dict[str, Any] | None = None) -> None:
        super().__init__(message)
        self.figures: dict[str, Any] = dict(figures or {})


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity where the system tells).

    >>> usable_cores() >= 1
    True
    """
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


class Cancel:
    """A token another thread uses to stop a run started with ``execute(..., cancel=token)``.

    The run gets a supervisor of its own; :meth:`cancel` sends it SIGTERM (it kills the run's
    whole tree and reports), and :func:`execute` then raises :class:`Cancelled`. A token
    cancelled before the run starts stops it before any process is started. A token made with
    a ``parent`` is cancelled with it (an attempt's token cancels the runs its race started).

    >>> token = Cancel(); token.cancel(); token.cancelled
    True
    >>> outer = Cancel(); inner = Cancel(outer); outer.cancel(); inner.cancelled
    True
    """

    def __init__(self, parent: "Cancel | None" = None) -> None:
        self._lock = threading.Lock()
        self._supervisor: "_Supervisor | None" = None
        self._children: list[Cancel] = []
        self.cancelled = False
        if parent is not None:
            parent._adopt(self)

    def cancel(self) -> None:
        with self._lock:
            self.cancelled = True
            if self._supervisor is not None and self._supervisor.proc.poll() is None:
                self._supervisor.proc.send_signal(signal.SIGTERM)
            children = list(self._children)
        for child in children:
            child.cancel()

    def _adopt(self, child: "Cancel") -> None:
        with self._lock:
            self._children.append(child)
            now = self.cancelled
        if now:
            child.cancel()

    def _attach(self, supervisor: "_Supervisor | None") -> None:
        with self._lock:
            self._supervisor = supervisor
            if supervisor is not None and self.cancelled and supervisor.proc.poll() is None:
                supervisor.proc.send_signal(signal.SIGTERM)


@dataclass(frozen=True)
class Limits:
    """Resource limits of one run; None means unlimited.

    ``grace_s``: time between the soft signal and SIGKILL. ``address_space_factor``: the child's
    RLIMIT_AS is ``max(factor * mem_mb, mem_mb + 1024)`` MB, far above what the RSS sampling
    allows, so it only stops allocation bursts the sampling cannot see. ``time_s`` (constructor
    only) sets both ``wall_s`` and ``cpu_s``, like :meth:`of`. ``max_output_mb``: what the run may
    print (stdout and stderr together) before it is killed with limit "output"; ``max_proof_mb``:
    the same for the proof files of the run (``execute(..., proof_files=...)``).

    >>> Limits.of(10, 500).as_dict()["max_output_mb"]
    64.0
    """

    wall_s: float | None = None
    cpu_s: float | None = None
    mem_mb: float | None = None
    grace_s: float = 1.0
    address_space_factor: float = 4.0
    time_s: InitVar[float | None] = None
    max_output_mb: float | None = DEFAULT_OUTPUT_MB
    max_proof_mb: float | None = DEFAULT_PROOF_MB
    #: also cap every file the run writes at the larger of the output and proof limits
    #: (``RLIMIT_FSIZE``: a write past it fails and the writer gets SIGXFSZ), so the output limit
    #: holds to the byte for one file whatever the sampling sees
    cap_files: bool = True

    def __post_init__(self, time_s: float | None) -> None:
        if time_s is not None:
            if self.wall_s is not None or self.cpu_s is not None:
                raise UsageError("give time_s, or wall_s and cpu_s, not both")
            object.__setattr__(self, "wall_s", time_s)
            object.__setattr__(self, "cpu_s", time_s)
        for name in ("wall_s", "cpu_s", "mem_mb", "max_output_mb", "max_proof_mb"):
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

    def file_size_bytes(self, proofs: bool) -> int | None:
        """The run's ``RLIMIT_FSIZE``: one byte over the output limit (the proof limit if larger
        and a proof is written), so a run stopped by it is seen over its limit; None: no cap.

        >>> Limits(max_output_mb=1).file_size_bytes(proofs=False)
        1048577
        >>> Limits(max_output_mb=1, max_proof_mb=2).file_size_bytes(proofs=True)
        2097153
        """
        caps = [self.max_output_mb, self.max_proof_mb if proofs else None]
        if not self.cap_files or any(c is None for c in caps[: 2 if proofs else 1]):
            return None
        return int(max(c for c in caps if c is not None) * MB) + 1

    def address_space_bytes(self) -> int | None:
        if self.mem_mb is None:
            return None
        mb = max(self.address_space_factor * self.mem_mb, self.mem_mb + 1024)
        return int(mb * MB)

    def as_dict(self) -> dict[str, float | None]:
        return {"wall_s": self.wall_s, "cpu_s": self.cpu_s, "mem_mb": self.mem_mb, "grace_s": self.grace_s,
                "max_output_mb": self.max_output_mb, "max_proof_mb": self.max_proof_mb}


@dataclass(frozen=True)
class ProcessOutcome:
    """What happened to one process.

    ``returncode`` follows :mod:`subprocess` (``-N`` if killed by signal N); ``signal`` is N or
    None. ``limit`` is None, "time" (wall clock), "cpu", "memory" or "output". ``signalled`` is
    True if pomsat sent the process any signal (limit or clean-up), so a death by signal without
    it is a crash. ``containment``: how the run's processes were kept together ("subreaper" or
    "process-group"). ``output_bytes``: what it printed (stdout and stderr).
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
    containment: str = "subreaper"
    output_bytes: int = 0
    #: what the run wrote to its proof files
    proof_bytes: int = 0
    #: why the run has no figures of its supervisor ("the run supervisor was SIGKILLed", ...):
    #: the supervisor died or stopped answering, pomsat killed the run's whole tree (not retried)
    supervisor_error: str | None = None
    #: where the memory figure comes from ("pss": proportional set sizes plus the shared memory
    #: the run holds; "rss": summed resident sizes, where smaps_rollup is unreadable)
    memory_source: str = "pss"

    def stdout_text(self) -> str:
        return self.stdout_path.read_text(errors="replace")

    def stderr_text(self) -> str:
        return self.stderr_path.read_text(errors="replace")


@contextmanager
def _sigterm_raises() -> Iterator[None]:
    """While a child runs, SIGTERM or SIGHUP to pomsat raises :class:`Terminated` instead of
    killing pomsat (which would leave the clean-up to the supervisor alone).

    Only in the main thread and only for the signals nobody installed a handler for already.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    mine = [sig for sig in STOP_SIGNALS if signal.getsignal(sig) is signal.SIG_DFL]

    def handler(signum: int, frame: object) -> None:
        raise Terminated(f"pomsat received signal {signum}")

    for sig in mine:
        signal.signal(sig, handler)
    try:
        yield
    finally:
        for sig in mine:
            signal.signal(sig, signal.SIG_DFL)


#: held back while the supervisor is being started, so that Ctrl-C cannot arrive after fork but
#: before Popen returns (the run would then start with nobody waiting for it)
_START_SIGNALS = {signal.SIGINT, signal.SIGALRM, *STOP_SIGNALS}  # SIGALRM: a command's wall deadline
#: how long the wait for a supervisor's figures blocks at a time: a signal the kernel hands to
#: another thread (the main thread had it blocked while a supervisor started) does not interrupt
#: the main thread's read, and Python runs its handler only once that thread runs bytecode again
_WAKE_MS = 100
#: a supervisor seen stopped (SIGSTOP, a debugger) this long without a word is killed with its run
STOPPED_S = 0.5
#: a supervisor silent this long while not stopped is killed with its run: it writes a line every
#: 0.2 s, and a busy host may keep a runnable process off the CPU for a second or two
SILENT_S = 5.0


class _NotStarted(Exception):
    """The spec could not be handed to the supervisor (it exited between runs): nothing ran."""


def _proc_stat(pid: int) -> list[bytes] | None:
    """The fields of ``/proc/PID/stat`` after the command name (state first), None if gone."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            data = f.read()
    except OSError:
        return None
    return data[data.rindex(b")") + 2:].split()


def _signal(pid: int, sig: int) -> None:
    try:
        os.kill(pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


def kill_run_tree(solver: tuple[int, int] | None, members: dict[int, int]) -> int:
    """Kill what is left of a run whose supervisor is gone; returns how many processes were killed.

    The run is found three ways: the solver's session and process group (it leads both; a pid
    is never reused while a group or session of that number has a member), the members the
    supervisor last listed (pid to start time, so a reused pid is left alone), and the children
    of any process found. Everything found is stopped first (SIGSTOP: a frozen process forks no
    more and its children keep their parent), the listing repeated until nothing new turns up,
    and then all of it is SIGKILLed.

    >>> kill_run_tree(None, {})  # nothing named: nothing is touched
    0
    """
    if solver is not None:
        members = {**members, solver[0]: solver[1]}
    leader = solver[0] if solver is not None else None
    if leader is not None:
        fields = _proc_stat(leader)
        if fields is not None and int(fields[19]) != solver[1]:  # type: ignore[index]
            leader = None  # the number is another process's now: its session is not the run's
    found: set[int] = set()
    for _ in range(100):
        new = set()
        for name in os.listdir("/proc"):
            if not name.isdigit():
                continue
            pid = int(name)
            if pid in found or pid == os.getpid():
                continue
            fields = _proc_stat(pid)
            if fields is None or fields[0] in (b"Z", b"X"):
                continue
            ppid, group, session, started = int(fields[1]), int(fields[2]), int(fields[3]), int(fields[19])
            if (members.get(pid) == started or ppid in found
                    or (leader is not None and leader in (group, session))):
                new.add(pid)
        if not new:
            break
        for pid in new:
            _signal(pid, signal.SIGSTOP)
        found |= new
    for pid in found:
        _signal(pid, signal.SIGKILL)
    return len(found)


def _spec(args: list[str], limits: Limits, soft_signal: int, stdout_path: Path, stderr_path: Path,
          env: dict[str, str] | None, proof_files: Sequence[str] = ()) -> dict[str, Any]:
    return {
        "argv": args, "env": env, "stdout": str(stdout_path), "stderr": str(stderr_path),
        "wall_s": limits.wall_s, "cpu_s": limits.cpu_s, "mem_mb": limits.mem_mb,
        "grace_s": limits.grace_s, "soft_signal": int(soft_signal),
        "as_bytes": limits.address_space_bytes(),
        "max_output_bytes": None if limits.max_output_mb is None else int(limits.max_output_mb * MB),
        "proof_files": list(proof_files),
        "max_proof_bytes": None if limits.max_proof_mb is None or not proof_files else int(limits.max_proof_mb * MB),
        "fsize_bytes": limits.file_size_bytes(bool(proof_files)),
        "parent": os.getpid(),
    }


class _Supervisor:
    """One supervisor process and its two pipes; see :mod:`pomsat.runners.process.supervisor`."""

    def __init__(self) -> None:
        self.owner = os.getpid()
        #: (pid, start time) of the current run's solver and of its other members, as last told
        self.solver: tuple[int, int] | None = None
        self.members: dict[int, int] = {}
        old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, _START_SIGNALS)
        try:
            self.proc = subprocess.Popen(
                [sys.executable, "-I", "-S", str(SUPERVISOR)], stdin=subprocess.PIPE,
                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, start_new_session=True,
                close_fds=True)
        finally:
            # a signal that arrived meanwhile is delivered here, with the supervisor known
            signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)

    def usable(self) -> bool:
        """Alive, this process's own, and not stopped (a stopped idle supervisor is replaced)."""
        if self.owner != os.getpid() or self.proc.poll() is not None:
            return False
        fields = _proc_stat(self.proc.pid)
        return fields is not None and fields[0] not in (b"T", b"t")

    def run(self, spec: dict[str, Any]) -> dict[str, Any]:
        """One run: send the spec, wait for the figures while watching the supervisor.

        Raises :class:`_NotStarted` if the spec cannot be sent. A supervisor that dies, is
        stopped or falls silent is killed with the run's whole tree, and the figures are then
        ``{"supervisor_error": why}``: the run is not started again.
        """
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.solver = None
        self.members = {}
        try:
            self.proc.stdin.write(json.dumps(spec).encode() + b"\n")
            self.proc.stdin.flush()  # stdin stays open: its end closing tells that pomsat died
        except BrokenPipeError:
            raise _NotStarted() from None
        fd = self.proc.stdout.fileno()
        ready = select.poll()
        ready.register(fd, select.POLLIN | select.POLLHUP)
        pending = b""
        heard = time.monotonic()
        wall = spec.get("wall_s")
        overrun = None if wall is None else heard + wall + float(spec.get("grace_s") or 0) + 60
        while True:
            # back in Python between polls: a pending Ctrl-C or SIGTERM handler runs here
            if ready.poll(_WAKE_MS):
                chunk = os.read(fd, 1 << 16)
                if not chunk:
                    return self._lost(self._death())
                heard = time.monotonic()
                pending += chunk
                while b"\n" in pending:
                    line, pending = pending.split(b"\n", 1)
                    if line.startswith(b"{"):
                        try:
                            figures = json.loads(line)
                        except json.JSONDecodeError:
                            return self._lost("the run supervisor wrote unreadable figures")
                        return figures if isinstance(figures, dict) else {}
                    self._note(line)
                continue
            now = time.monotonic()
            fields = _proc_stat(self.proc.pid)
            state = fields[0] if fields is not None else b"X"
            if state in (b"T", b"t") and now - heard >= STOPPED_S:
                return self._lost(f"the run supervisor was stopped (state {state.decode()}) for "
                                  f"{now - heard:.1f} s")
            if now - heard >= SILENT_S:
                return self._lost(f"the run supervisor said nothing for {now - heard:.1f} s")
            if overrun is not None and now > overrun:
                return self._lost(f"the run supervisor let the run pass its wall limit of {wall:g} s by 60 s")

    def _note(self, line: bytes) -> None:
        """Keep what a supervisor's line says about the run (its solver, its members)."""
        kind, _, rest = line.partition(b" ")
        try:
            pairs = [tuple(int(x) for x in item.split(b":")) for item in rest.split()]
        except ValueError:
            return
        if kind == b"s" and pairs:
            self.solver = (pairs[0][0], pairs[0][1])
        elif kind == b"m":
            self.members = {pid: start for pid, start in pairs}

    def _death(self) -> str:
        try:
            code = self.proc.wait(timeout=2)
        except subprocess.TimeoutExpired:
            return "the run supervisor closed its pipe"
        if code < 0:
            try:
                return f"the run supervisor was killed by {signal.Signals(-code).name}"
            except ValueError:
                return f"the run supervisor was killed by signal {-code}"
        return f"the run supervisor exited with status {code} before it reported"

    def _lost(self, why: str) -> dict[str, Any]:
        """Kill the supervisor and whatever is left of its run; the figures say why."""
        self.kill()
        killed = kill_run_tree(self.solver, self.members)
        figures: dict[str, Any] = {"supervisor_error": why, "tree_killed": killed}
        if self.solver is not None:
            figures["pid"] = self.solver[0]
        return figures

    def kill(self) -> None:
        """SIGKILL the supervisor and reap it (the solver's death signal takes the solver along)."""
        if self.proc.poll() is None:
            self.proc.kill()
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            pass

    def stop(self) -> None:
        """Ask it to kill its run (SIGTERM, and SIGCONT if it was stopped) and wait until it has;
        SIGKILL it and its run's tree if it has not within 3 s."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            self.proc.send_signal(signal.SIGCONT)
            try:
                self.proc.wait(timeout=3)
            except subprocess.TimeoutExpired:
                self.kill()
        kill_run_tree(getattr(self, "solver", None), getattr(self, "members", {}))
        self.close()

    def close(self) -> None:
        """Close the pipes (an idle supervisor then exits) and reap it."""
        for pipe in (self.proc.stdin, self.proc.stdout):
            if pipe is not None:
                try:
                    pipe.close()
                except BrokenPipeError:
                    pass
        if self.owner == os.getpid():
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()

    def forget(self) -> None:
        """In a forked child: drop the parent's pipes without touching its supervisor."""
        for pipe in (self.proc.stdin, self.proc.stdout):
            if pipe is not None:
                try:
                    os.close(pipe.fileno())
                except (OSError, ValueError):
                    pass


#: the supervisor this process reuses (one run at a time; a concurrent run gets its own)
_shared: _Supervisor | None = None
_shared_lock = threading.Lock()


def _forget_after_fork() -> None:
    global _shared, _shared_lock
    if _shared is not None:
        _shared.forget()
    _shared = None
    _shared_lock = threading.Lock()


def _close_shared() -> None:
    if _shared is not None and _shared.usable():
        _shared.close()


os.register_at_fork(after_in_child=_forget_after_fork)
atexit.register(_close_shared)


def _cancellable(spec: dict[str, Any], cancel: Cancel) -> dict[str, Any]:
    """Run one spec through a supervisor of its own that ``cancel`` can stop."""
    if cancel.cancelled:
        raise Cancelled("cancelled before it started")
    supervisor = _Supervisor()
    cancel._attach(supervisor)
    try:
        figures = supervisor.run(spec)
    except _NotStarted:
        figures = {"internal_error": "the run supervisor exited before it took the run"}
    except BaseException:
        supervisor.stop()
        raise
    finally:
        cancel._attach(None)
    supervisor.close()
    if cancel.cancelled:
        raise Cancelled("cancelled", figures)
    return figures


def _supervised(spec: dict[str, Any]) -> dict[str, Any]:
    """Run one spec through the shared supervisor (or a private one if it is busy)."""
    global _shared
    shared = _shared_lock.acquire(blocking=False)
    try:
        for attempt in (1, 2):
            if shared:
                if _shared is None or not _shared.usable():
                    _shared = _Supervisor()
                supervisor = _shared
            else:
                supervisor = _Supervisor()
            try:
                figures = supervisor.run(spec)
            except _NotStarted:  # it exited between two runs (its starting thread ended): nothing
                supervisor.close()  # ran, so a new supervisor may take the run once
                if shared:
                    _shared = None
                if attempt == 2:
                    return {"internal_error": "the run supervisor exited before it took the run"}
                continue
            except BaseException:
                supervisor.stop()
                if shared:
                    _shared = None
                raise
            if not shared:
                supervisor.close()
            elif "supervisor_error" in figures:
                supervisor.close()
                _shared = None
            return figures  # a run whose supervisor died is reported so, never run again
        return {}
    finally:
        if shared:
            _shared_lock.release()


def execute(argv: Sequence[str | os.PathLike[str]], limits: Limits, workdir: Path,
            soft_signal: int = signal.SIGTERM, *, name: str = "run",
            env: dict[str, str] | None = None, cancel: Cancel | None = None,
            proof_files: Sequence[str | os.PathLike[str]] = ()) -> ProcessOutcome:
    """Run ``argv`` under ``limits``; stdout and stderr go to ``workdir/NAME.out`` and ``.err``.

    ``proof_files``: files the run writes whose sizes count against ``limits.max_proof_mb``.

    Raises OSError if the program cannot be started (e.g. FileNotFoundError); re-raises
    KeyboardInterrupt / :class:`Terminated` after killing the run; raises :class:`Cancelled`
    when ``cancel`` was cancelled (the run killed and reaped first).

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     out = execute(["true"], Limits.of(10, 100), Path(tmp))
    >>> (out.returncode, out.limit, out.containment)
    (0, None, 'subreaper')
    """
    args = [os.fspath(a) for a in argv]
    if not args:
        raise UsageError("empty command line")
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    stdout_path = workdir / f"{name}.out"
    stderr_path = workdir / f"{name}.err"
    spec = _spec(args, limits, soft_signal, stdout_path, stderr_path, env, [os.fspath(f) for f in proof_files])
    started = time.monotonic()
    with _sigterm_raises():
        figures = _supervised(spec) if cancel is None else _cancellable(spec, cancel)
    if "exec_error" in figures:
        number, text, filename = figures["exec_error"]
        raise OSError(number, text, filename)
    if "supervisor_error" in figures:
        return ProcessOutcome(
            argv=args, returncode=-signal.SIGKILL, signal=signal.SIGKILL, wall_s=time.monotonic() - started,
            cpu_s=0.0, peak_rss_mb=0.0, limit=None, stdout_path=stdout_path, stderr_path=stderr_path,
            signalled=True, containment="subreaper", output_bytes=0,
            supervisor_error=str(figures["supervisor_error"]))
    if "returncode" not in figures:
        detail = figures.get("internal_error") or "it exited without a report"
        raise RuntimeError(f"the run supervisor of {args[0]} failed: {detail}")
    returncode = int(figures["returncode"])
    return ProcessOutcome(
        argv=args, returncode=returncode, signal=-returncode if returncode < 0 else None,
        wall_s=float(figures["wall_s"]), cpu_s=float(figures["cpu_s"]),
        peak_rss_mb=figures["peak_rss_bytes"] / MB, limit=figures["limit"],
        stdout_path=stdout_path, stderr_path=stderr_path, signalled=bool(figures["signalled"]),
        containment=str(figures["containment"]), output_bytes=int(figures["output_bytes"]),
        memory_source=str(figures.get("memory_source", "rss")), proof_bytes=int(figures.get("proof_bytes", 0)))
