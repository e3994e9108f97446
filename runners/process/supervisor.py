"""The per-run supervisor: one small process per solver run that contains the solver's whole tree.

Why a separate process. A solver may fork, ``setsid()`` and double-fork; a process found through
parent pids from pomsat is lost as soon as its parent exits (it is reparented to init), and its
memory, CPU time and life then escape the run's limits. The supervisor makes itself a *child
subreaper* (``PR_SET_CHILD_SUBREAPER``), so every orphan of the solver's tree is reparented to it
and stays visible; the run's processes are exactly those whose parent chain reaches the
supervisor. Making pomsat itself the subreaper would do the same for one run at a time only, and
would adopt the orphans of everything else pomsat starts. cgroups (BenchExec's way) need a
delegated cgroup v2 subtree, which most users do not have; the subreaper needs nothing.

It dies with pomsat. It leads its own session (a SIGKILL of pomsat's process group does not reach
it), asks for ``PR_SET_PDEATHSIG`` (SIGTERM when pomsat dies, by any signal), and also watches
its stdin, a pipe from pomsat whose end closes when pomsat dies. On SIGTERM, SIGHUP, SIGINT or
end of stdin it SIGKILLs every process of the run, reaps them and exits.

It cannot be taken out from below unnoticed. The solver is started with
``PR_SET_PDEATHSIG(SIGKILL)`` (through ``setpriv --pdeathsig`` where util-linux has it, else by a
fork that sets it before the exec), so a dead supervisor (whoever killed it, the solver included)
means a dead solver at once. While a run is under way the supervisor writes a line to pomsat at
least every 0.2 s, and names the solver and the run's other members as they change; pomsat kills
a supervisor that died, is stopped or falls silent, finds what is left of the run by the
solver's session and process group and by those names, and kills it (``executor.kill_run_tree``).

One supervisor serves the runs of one pomsat process one after the other (a new Python process
per run would cost its start-up, ~20 ms, on every run). What it does for one run (the spec is
one JSON line on stdin, the figures one JSON line on stdout):

* starts the solver in a new session with its death signal, RLIMIT_CORE 0, RLIMIT_AS (when a
  memory limit is set) and RLIMIT_FSIZE (every file it writes stops at the output limit, or the
  proof limit when that is larger and a proof is asked), stdin from /dev/null and stdout / stderr to the given files (created without following
  a symbolic link);
* samples the whole run (the solver at first, then every process whose parent chain reaches the
  supervisor): memory as proportional set size plus the shared memory the run holds (memfds,
  tmpfs files, System V segments; see :meth:`Run.deep`), each process's high-water RSS, CPU time of live processes plus that of
  the reaped ones (``RUSAGE_CHILDREN`` of the supervisor, which every orphan ends up in), and
  the size of the output files. New processes are found at every sample by :class:`Tree`, which
  lists ``/proc`` and reads only the processes it has not placed yet; the time to the next
  sample shrinks as the run's memory or output approaches its limit at the rate it is growing;
* enforces the wall-clock, CPU-time, memory and output limits (the soft signal to the solver's
  group first for time, SIGKILL to everything at once for memory and output);
* when the solver exits, SIGKILLs what is left of the run and reaps it all, so nothing outlives
  the run.

It imports the standard library only and is run as ``python -I -S supervisor.py`` (a few ms to
start). It is Linux-first: without ``prctl`` it still tracks the tree through parent pids
(``containment`` "process-group" in the figures instead of "subreaper").
"""

from __future__ import annotations

import ctypes
import json
import os
import resource
import select
import signal
import sys
import time
import traceback
from typing import Any

PR_SET_PDEATHSIG = 1
PR_SET_CHILD_SUBREAPER = 36
MB = 1024 * 1024

#: seconds between samples: dense at first (short runs still get a figure), then every 50 ms
SAMPLE_STEPS = (0.001, 0.001, 0.002, 0.001, 0.005, 0.01, 0.02, 0.05)
#: the shortest time between samples when a limit comes near
MIN_STEP = 0.002
#: a run growing towards its memory or output limit is sampled again after this share of the
#: time it would need, at its current rate, to reach the limit (so one late sample overshoots
#: the limit by at most about this share of the headroom left)
APPROACH_SHARE = 0.25
#: a full scan of /proc (every process's stat read again, which also catches a reused pid) must
#: not cost more CPU time than this share of the time between full scans (on a host with
#: thousands of processes a scan costs milliseconds); the samples between them place only the
#: processes that are new since the last listing
SCAN_SHARE = 0.01
#: seconds between two signs of life to pomsat while a run is under way (pomsat kills a
#: supervisor that is stopped, or silent for much longer, and the run's whole tree with it)
HEARTBEAT_S = 0.2
#: the most members one line to pomsat names (pomsat also finds the run by its session)
MAX_LISTED = 2048
#: reading every member's ``smaps_rollup`` (its proportional set size: a page shared by n
#: processes counts 1/n in each; the kernel walks the page tables, ~1 ms per GB mapped) and its
#: open files (shared memory held through a file descriptor) must not cost more CPU time than
#: this share of the time between two such reads; between them a member's figure is its RSS
#: times the ratio the last read found, and a figure over the limit is always read afresh
DEEP_SHARE = 0.03
_CLOCK_TICKS = os.sysconf("SC_CLK_TCK")
_PAGE = resource.getpagesize()
_STOP_SIGNALS = (signal.SIGTERM, signal.SIGHUP, signal.SIGINT)

try:
    _LIBC: Any = ctypes.CDLL(None, use_errno=True)
except OSError:  # pragma: no cover - no C library to ask
    _LIBC = None


def prctl(option: int, value: int) -> bool:
    """``prctl(option, value)``; False where it is unavailable (not Linux) or refused."""
    if _LIBC is None or not hasattr(_LIBC, "prctl"):
        return False
    return _LIBC.prctl(option, ctypes.c_ulong(value), ctypes.c_ulong(0), ctypes.c_ulong(0),
                       ctypes.c_ulong(0)) == 0


Info = tuple[int, float, int, str, int]


def _stat(pid: int) -> Info | None:
    """(parent pid, CPU seconds of the process and its reaped children, RSS bytes, state, start
    time in clock ticks since boot)."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            data = f.read()
    except OSError:
        return None
    fields = data[data.rindex(b")") + 2:].split()
    # after "pid (comm)": state ppid pgrp session tty tpgid flags minflt cminflt majflt cmajflt
    # utime stime cutime cstime priority nice threads itrealvalue starttime vsize rss
    cpu = sum(int(x) for x in fields[11:15]) / _CLOCK_TICKS
    return int(fields[1]), cpu, int(fields[21]) * _PAGE, fields[0].decode(), int(fields[19])


def _high_water(pid: int) -> int:
    """The process's high-water RSS (``VmHWM``) in bytes, 0 if gone or a zombie."""
    try:
        with open(f"/proc/{pid}/status", "rb") as f:
            for line in f:
                if line.startswith(b"VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def _rollup(pid: int) -> tuple[int, int] | None:
    """(Pss, Pss_Shmem) of a process in bytes from ``/proc/PID/smaps_rollup``; None if unreadable."""
    pss = shmem = 0
    try:
        with open(f"/proc/{pid}/smaps_rollup", "rb") as f:
            for line in f:
                if line.startswith(b"Pss:"):
                    pss = int(line.split()[1]) * 1024
                elif line.startswith(b"Pss_Shmem:"):
                    shmem = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        return None
    return pss, shmem


def _tmpfs_mounts() -> tuple[str, ...]:
    """Where tmpfs (memory-backed) file systems are mounted, each with a trailing slash."""
    found = []
    try:
        with open("/proc/self/mounts", "rb") as f:
            for line in f:
                parts = line.split()
                if len(parts) > 2 and parts[2] == b"tmpfs":
                    found.append(parts[1].decode(errors="replace").rstrip("/") + "/")
    except OSError:
        pass
    return tuple(found)


_TMPFS = _tmpfs_mounts()
#: smaps_rollup is readable here (Linux 4.14 on): memory is counted as proportional set size
_PSS = _rollup(os.getpid()) is not None


def shared_held(pids: "set[int] | dict[int, Any]", tick: "Any" = None) -> int:
    """Bytes of shared memory the processes hold that no RSS shows: memfds and tmpfs files open
    in them (each file once, its allocated size) and System V segments they created or attached
    last (their resident size). ``tick``: called before each process (the supervisor's heartbeat).

    >>> fd = os.memfd_create("doctest"); os.write(fd, b"x" * 65536)
    65536
    >>> shared_held({os.getpid()}) >= 65536
    True
    >>> os.close(fd)
    """
    seen: set[tuple[int, int]] = set()
    total = 0
    for pid in pids:
        if tick is not None:
            tick()
        try:
            names = os.listdir(f"/proc/{pid}/fd")
        except OSError:
            continue
        for name in names:
            path = f"/proc/{pid}/fd/{name}"
            try:
                target = os.readlink(path)
            except OSError:
                continue
            if target.startswith("/memfd:") or (target.startswith(_TMPFS) and _TMPFS):
                try:
                    st = os.stat(path)
                except OSError:
                    continue
                key = (st.st_dev, st.st_ino)
                if key not in seen:
                    seen.add(key)
                    total += st.st_blocks * 512
    try:
        with open("/proc/sysvipc/shm", "rb") as f:
            next(f, None)
            for line in f:
                fields = line.split()
                if len(fields) >= 15 and (int(fields[4]) in pids or int(fields[5]) in pids):
                    total += int(fields[14])
    except (OSError, ValueError):
        pass
    return total


def _listed() -> set[int]:
    """The pids ``/proc`` lists now (one directory read)."""
    return {int(name) for name in os.listdir("/proc") if name.isdigit()}


def descendants(root: int, listed: set[int] | None = None) -> dict[int, Info]:
    """Every process whose parent chain reaches ``root`` (not ``root`` itself), with its stat;
    ``listed``: the pids of a listing of ``/proc`` already made (default: list it now).

    >>> descendants(os.getpid()) == {} or isinstance(descendants(os.getpid()), dict)
    True
    """
    table: dict[int, Info] = {}
    children: dict[int, list[int]] = {}
    for pid in _listed() if listed is None else listed:
        info = _stat(pid)
        if info is not None:
            table[pid] = info
            children.setdefault(info[0], []).append(pid)
    found: dict[int, Info] = {}
    stack = [root]
    while stack:
        for pid in children.get(stack.pop(), ()):
            if pid not in found:
                found[pid] = table[pid]
                stack.append(pid)
    return found


class Tree:
    """The processes of one run, kept up to date at every sample for the cost of one listing.

    Where the kernel has no ``/proc/PID/task/TID/children``, the only way to see a process the
    run has just forked is to list ``/proc``. Reading every process's ``stat`` at each sample
    costs milliseconds on a busy host, so :meth:`update` reads only the members and the pids it
    has not placed yet. A pid placed outside the run stays outside while it lives: a process's
    parent changes only when that parent dies, and then to init or to the subreaper (which is
    inside). A pid that leaves the listing is forgotten, so a reused one is read afresh; a pid
    reused between two listings is caught by the next ``full`` update, which places everything
    again.

    >>> tree = Tree(os.getpid())
    >>> tree.update(full=True) == {} or all(info[0] > 0 for info in tree.update().values())
    True
    """

    def __init__(self, root: int) -> None:
        self.root = root
        self.members: dict[int, Info] = {}
        self.outside: set[int] = set()

    def update(self, full: bool = False) -> dict[int, Info]:
        """Every live process whose parent chain reaches the root (not the root), with its stat."""
        listed = _listed()
        if full:
            self.members = descendants(self.root, listed)
            self.outside = listed - self.members.keys() - {self.root}
            return self.members
        self.outside &= listed
        members: dict[int, Info] = {}
        for pid in self.members.keys() & listed:
            info = _stat(pid)
            if info is not None:
                members[pid] = info
        unplaced: dict[int, Info] = {}
        for pid in listed - self.outside - members.keys() - {self.root}:
            info = _stat(pid)
            if info is not None:
                unplaced[pid] = info
        placed = True
        while unplaced and placed:  # a new grandchild may be listed before its new parent
            placed = False
            for pid, info in list(unplaced.items()):
                if info[0] == self.root or info[0] in members:
                    members[pid] = unplaced.pop(pid)
                    placed = True
        self.outside.update(unplaced)
        self.members = members
        return members


class Link:
    """The supervisor's lines to pomsat on its stdout: ``.`` (alive), ``s PID:START`` (the
    solver), ``m PID:START ...`` (the run's other members, when they change), and last the
    figures (one JSON object). Only the figures may block: pomsat reads all the time while a run
    is under way, and a line that finds the pipe full is dropped (the next one says the same).

    A run of a few milliseconds sends nothing but its figures (each line wakes pomsat, which
    costs a busy host more than the line): the solver is named with the first list of members
    (from 5 ms on) or the first heartbeat (at 0.2 s), and a list holding the solver alone is not
    sent. Until then a dead supervisor's run is the solver alone, which its death signal kills.
    """

    def __init__(self, fd: int | None) -> None:
        self.fd = fd
        self.last = 0.0
        self.listed: frozenset[int] = frozenset()
        self.pending = b""  # the solver's line, not sent yet
        if fd is not None:
            os.set_blocking(fd, False)

    def _send(self, line: bytes) -> None:
        if self.fd is None:
            return
        try:
            os.write(self.fd, line)
        except BlockingIOError:
            pass

    def beat(self, now: float) -> None:
        if now - self.last >= HEARTBEAT_S:
            self._send(self.pending + b".\n")
            self.pending = b""
            self.last = now

    def solver(self, pid: int, now: float) -> None:
        """A run has started (its solver is ``pid``)."""
        info = _stat(pid)
        self.pending = f"s {pid}:{info[4] if info else 0}\n".encode()
        self.listed = frozenset((pid,))
        self.last = now

    def members(self, members: dict[int, Info], now: float) -> None:
        listed = frozenset(members)
        if self.pending:
            self._send(self.pending)
            self.pending = b""
        if listed != self.listed:
            self.listed = listed
            named = sorted(members)[:MAX_LISTED]
            self._send(("m " + " ".join(f"{pid}:{members[pid][4]}" for pid in named) + "\n").encode())
            self.last = now

    def figures(self, figures: dict[str, Any]) -> None:
        """The run's figures; blocks until they are written (OSError if pomsat is gone)."""
        if self.fd is None:
            return
        data = (json.dumps(figures) + "\n").encode()
        poller = select.poll()
        poller.register(self.fd, select.POLLOUT)
        while data:
            try:
                data = data[os.write(self.fd, data):]
            except BlockingIOError:
                poller.poll(1000)


def _own_rss() -> int:
    with open("/proc/self/statm", "rb") as f:
        return int(f.read().split()[1]) * _PAGE


def _open_output(path: str) -> int:
    """Create (truncate) an output file; a symbolic link there is refused, not followed."""
    return os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)


def _ignored_signals() -> tuple[int, ...]:
    """The signals this process ignores (which an exec would pass on to the solver ignored)."""
    found = []
    for sig in range(1, signal.NSIG):
        try:
            if signal.getsignal(sig) is signal.SIG_IGN:
                found.append(sig)
        except ValueError:
            continue
    return tuple(found)


_IGNORED = _ignored_signals()


def _child_setup(spec: dict[str, Any], out: int, err: int, null: int, supervisor: int, report: int) -> None:
    """In the forked child, before ``exec``: the death signal, a new session, limits, the files.

    ``PR_SET_PDEATHSIG(SIGKILL)`` makes the kernel kill the solver the moment its parent, this
    supervisor, dies by any means (SIGKILL included; a solver that kills its own supervisor
    kills itself with it). It survives ``exec``. Never returns: exec, or ``_exit(127)`` after
    writing the errno to ``report``.
    """
    try:
        # the solver starts with default dispositions and no mask: handlers are reset by exec,
        # but ignored signals stay ignored (Python ignores SIGPIPE and SIGXFSZ)
        for sig in _IGNORED:
            signal.signal(sig, signal.SIG_DFL)
        signal.pthread_sigmask(signal.SIG_SETMASK, ())
        prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
        if os.getppid() != supervisor:  # the supervisor died before the request took effect
            os._exit(127)
        os.setsid()
        resource.setrlimit(resource.RLIMIT_CORE, (0, resource.getrlimit(resource.RLIMIT_CORE)[1]))
        for res, value in ((resource.RLIMIT_AS, spec.get("as_bytes")), (resource.RLIMIT_FSIZE, spec.get("fsize_bytes"))):
            if value is not None:
                hard = resource.getrlimit(res)[1]
                value = int(value if hard == resource.RLIM_INFINITY else min(value, hard))
                resource.setrlimit(res, (value, hard))
        os.dup2(null, 0)
        os.dup2(out, 1)
        os.dup2(err, 2)
        argv = spec["argv"]
        env = spec.get("env")
        os.execvpe(argv[0], argv, dict(os.environ) if env is None else env)
    except OSError as exc:
        try:
            name = None if exc.filename is None else os.fsdecode(exc.filename)  # bytes after a PATH search
            os.write(report, json.dumps([exc.errno, exc.strerror, name]).encode())
        except OSError:
            pass
    except BaseException:  # noqa: BLE001 - the child must never return into the supervisor
        pass
    os._exit(127)


def _setpriv() -> str | None:
    """util-linux's ``setpriv`` if it can set a death signal (``--pdeathsig``, 2.33 on), else None."""
    for folder in ("/usr/bin", "/bin", "/usr/sbin", "/sbin"):
        path = os.path.join(folder, "setpriv")
        if os.access(path, os.X_OK):
            try:
                with open(path, "rb") as f:
                    return path if b"pdeathsig" in f.read() else None
            except OSError:
                return None
    return None


#: the exec shim that gives the solver its death signal at the cost of ``posix_spawn`` (a vfork:
#: no copy of this Python, ~4 ms less than a fork under load); without it, a fork of this process
_SETPRIV = _setpriv()


def _resolve(program: str, env: dict[str, str] | None) -> str:
    """The file ``program`` names (searched in PATH without a slash); OSError as exec would raise."""
    if os.sep in program:
        candidates = [program]
    else:
        path = (env if env is not None else os.environ).get("PATH", os.defpath)
        candidates = [os.path.join(folder or ".", program) for folder in path.split(os.pathsep)]
    denied = None
    for candidate in candidates:
        if os.path.isfile(candidate):
            if os.access(candidate, os.X_OK):
                return candidate
            denied = candidate
    if denied is not None:
        raise PermissionError(13, os.strerror(13), denied)
    raise FileNotFoundError(2, os.strerror(2), program)


def _spawn(spec: dict[str, Any], out: int, err: int) -> int:
    """``posix_spawn`` of ``setpriv --pdeathsig KILL -- SOLVER ARGS`` in a new session. The
    child's resource limits are inherited, so this process lowers its own soft limits for the
    spawn and raises them back afterwards (its own use is far below them)."""
    argv = spec["argv"]
    env = spec.get("env")
    program = _resolve(argv[0], env)
    saved = {res: resource.getrlimit(res) for res in (resource.RLIMIT_CORE, resource.RLIMIT_AS, resource.RLIMIT_FSIZE)}
    null = os.open(os.devnull, os.O_RDONLY | os.O_CLOEXEC)
    try:
        resource.setrlimit(resource.RLIMIT_CORE, (0, saved[resource.RLIMIT_CORE][1]))
        for res, value in ((resource.RLIMIT_AS, spec.get("as_bytes")), (resource.RLIMIT_FSIZE, spec.get("fsize_bytes"))):
            if value is not None:
                hard = saved[res][1]
                resource.setrlimit(res, (int(value if hard == resource.RLIM_INFINITY else min(value, hard)), hard))
        actions = [(os.POSIX_SPAWN_DUP2, null, 0), (os.POSIX_SPAWN_DUP2, out, 1),
                   (os.POSIX_SPAWN_DUP2, err, 2)]
        everything = signal.valid_signals() - {signal.SIGKILL, signal.SIGSTOP}
        shim = [os.path.basename(_SETPRIV or "setpriv"), "--pdeathsig", "KILL", "--", program, *argv[1:]]
        return os.posix_spawn(_SETPRIV, shim, os.environ if env is None else env, file_actions=actions,
                              setsid=True, setsigmask=(), setsigdef=everything)
    finally:
        os.close(null)
        for res, value in saved.items():
            resource.setrlimit(res, value)


def _start(spec: dict[str, Any], out: int, err: int) -> int:
    """Start the solver in a new session, with a death signal; raises OSError if it cannot be executed.

    The death signal (``PR_SET_PDEATHSIG``: SIGKILL when this supervisor dies) must be asked for
    between the fork and the exec, which ``posix_spawn`` alone cannot do. Where ``setpriv`` can,
    it is the exec shim (:func:`_spawn`; the program is resolved here first, so a missing one is
    still a FileNotFoundError). Elsewhere this process forks and the child sets everything up
    in Python before the exec (:func:`_child_setup`; its failure comes back through a
    close-on-exec pipe).
    """
    if _SETPRIV is not None:
        return _spawn(spec, out, err)
    null = os.open(os.devnull, os.O_RDONLY | os.O_CLOEXEC)
    report_r, report_w = os.pipe()
    me = os.getpid()
    try:
        pid = os.fork()
        if pid == 0:
            os.close(report_r)
            _child_setup(spec, out, err, null, me, report_w)
        os.close(report_w)
        chunks = []
        while True:
            chunk = os.read(report_r, 4096)
            if not chunk:
                break
            chunks.append(chunk)
    finally:
        os.close(null)
        os.close(report_r)
    if chunks:  # the exec failed: the child has exited
        os.waitpid(pid, 0)
        number, text, filename = json.loads(b"".join(chunks))
        raise OSError(number, text, filename)
    return pid


class Run:
    """The state of one supervised run; see the module docstring."""

    def __init__(self, spec: dict[str, Any], subreaper: bool) -> None:
        self.spec = spec
        self.subreaper = subreaper
        self.cpu_base = 0.0
        self.me = os.getpid()
        self.wall_s = spec.get("wall_s")
        self.cpu_s_limit = spec.get("cpu_s")
        mem_mb = spec.get("mem_mb")
        self.mem_bytes = None if mem_mb is None else mem_mb * MB
        self.output_bytes = spec.get("max_output_bytes")
        self.proof_files: list[str] = list(spec.get("proof_files") or ())
        self.proof_bytes = spec.get("max_proof_bytes")
        self.proof_size = 0
        self.proof_last: tuple[float, int] | None = None
        self.proof_rate = 0.0
        self.grace_s = float(spec.get("grace_s", 1.0))
        self.soft_signal = int(spec.get("soft_signal", signal.SIGTERM))
        self.pid = 0
        self.limit: str | None = None
        self.signalled = False
        self.kill_at: float | None = None
        self.peak_rss = 0  # largest summed RSS of the run at one sample
        self.peak_hwm = 0  # largest high-water RSS of one process (sampled or from wait4)
        self.live_cpu = 0.0
        self.cpu = 0.0
        self.solver_status: int | None = None
        self.solver_maxrss = 0
        self.end: float | None = None
        self.stop: str | None = None
        self.scan_every = SAMPLE_STEPS[-1]
        self.last_scan = 0.0
        self.tree = Tree(self.me)
        self.last: tuple[float, int, int] | None = None  # (time, summed RSS, output) sampled
        self.last_rates = (0.0, 0.0)  # their growth in bytes per second since the sample before
        self.out_fds: list[int] = []
        self.output_size = 0
        self.link = Link(None)
        #: "pss" (proportional set sizes and held shared memory) or "rss" (smaps_rollup unreadable)
        self.memory_source = "pss" if _PSS else "rss"
        self.ratios: dict[int, tuple[int, float]] = {}  # pid -> (start time, PSS / RSS at the last read)
        self.shared = 0  # shared memory held, at the last read
        # the first read at 50 ms (sooner only to confirm a figure over the limit): a run of a few
        # milliseconds is counted by its RSS and high-water marks, an upper bound of its PSS
        self.last_deep = 0.0
        self.deep_every = SAMPLE_STEPS[-1]

    # -- measuring -----------------------------------------------------------------------------
    def _reaped_cpu(self) -> float:
        usage = resource.getrusage(resource.RUSAGE_CHILDREN)
        return usage.ru_utime + usage.ru_stime - self.cpu_base

    def sample(self, now: float, full: bool) -> None:
        """Measure the run; ``full`` lists its processes (else the solver alone, at the start)."""
        counted = True  # the figure is a measurement (not the estimate between two PSS reads)
        if full:
            scan = now - self.last_scan >= self.scan_every
            t0 = time.process_time()  # CPU time: a scan preempted on a busy host costs nothing more
            members = self.tree.update(full=scan)
            self.link.members(members, now)
            if scan:
                self.scan_every = max(SAMPLE_STEPS[-1], (time.process_time() - t0) / SCAN_SHARE)
                self.last_scan = now
            rss = 0
            live = 0.0
            for pid, info in members.items():
                live += info[1]
                if info[3] != "Z":
                    ratio = self.ratios.get(pid)
                    rss += int(info[2] * ratio[1]) if ratio is not None and ratio[0] == info[4] else info[2]
                    self.peak_hwm = max(self.peak_hwm, _high_water(pid))
            self.cpu = max(self.cpu, live + self._reaped_cpu())
            if self.memory_source == "pss":
                rss += self.shared
                over = self.mem_bytes is not None and rss > self.mem_bytes
                counted = over or now - self.last_deep >= self.deep_every
                if counted:
                    rss = self.deep(members, now)
        else:  # the first milliseconds: the solver alone, cheaply
            rss = 0
            info = _stat(self.pid) if self.solver_status is None else None
            if info is not None and info[3] != "Z":
                rss = info[2]
                self.peak_hwm = max(self.peak_hwm, _high_water(self.pid))
        if counted:
            self.peak_rss = max(self.peak_rss, rss)
        self.output_size = 0
        for fd in self.out_fds:
            try:
                self.output_size += os.fstat(fd).st_size
            except OSError:
                pass
        self.last_rates = self._rates(now, rss)
        if self.proof_files:
            self.sample_proof(now)

    def sample_proof(self, now: float) -> None:
        """The size of the proof files the solver writes, and the rate at which it grows."""
        size = 0
        for path in self.proof_files:
            try:
                size += os.stat(path).st_size
            except OSError:
                pass
        self.proof_size = size
        if self.proof_last is not None and now > self.proof_last[0]:
            self.proof_rate = (size - self.proof_last[1]) / (now - self.proof_last[0])
        self.proof_last = (now, size)

    def deep(self, members: dict[int, Info], now: float) -> int:
        """The run's memory as the kernel counts it: every member's proportional set size (its
        shared memory pages apart) plus the shared memory the run holds, the larger of what its
        mappings show (``Pss_Shmem``) and what its open memfds, tmpfs files and System V segments
        hold. Updates the members' PSS / RSS ratios and when the next such read may be made."""
        t0 = time.process_time()
        total = mapped_shared = 0
        ratios: dict[int, tuple[int, float]] = {}
        for pid, info in members.items():
            if info[3] == "Z":
                continue
            self.link.beat(time.monotonic())  # thousands of members take seconds on a busy host
            roll = _rollup(pid)
            if roll is None:  # gone meanwhile, or unreadable: its RSS, an upper bound
                total += info[2]
                continue
            pss, shmem = roll
            total += pss - shmem
            mapped_shared += shmem
            ratios[pid] = (info[4], (pss - shmem) / info[2] if info[2] else 1.0)
        self.ratios = ratios
        self.shared = max(mapped_shared, shared_held(members, lambda: self.link.beat(time.monotonic())))
        self.last_deep = now
        self.deep_every = (time.process_time() - t0) / DEEP_SHARE
        return total + self.shared

    def _rates(self, now: float, rss: int) -> tuple[float, float]:
        """Bytes per second at which the summed RSS and the output grew since the last sample."""
        previous, self.last = self.last, (now, rss, self.output_size)
        if previous is None or now <= previous[0]:
            return 0.0, 0.0
        span = now - previous[0]
        return (rss - previous[1]) / span, (self.output_size - previous[2]) / span

    def next_step(self, step: float) -> float:
        """``step``, shortened while memory or output grows towards its limit.

        >>> run = Run({"mem_mb": 100}, subreaper=False)
        >>> run.next_step(0.05)
        0.05
        >>> run.peak_rss, run.last_rates = 90 * MB, (1000 * MB, 0.0)  # 10 MB left at 1 GB/s
        >>> run.next_step(0.05)
        0.0025
        """
        shortest = step
        for limit, used, rate in ((self.mem_bytes, max(self.peak_rss, self.peak_hwm), self.last_rates[0]),
                                  (self.output_bytes, self.output_size, self.last_rates[1]),
                                  (self.proof_bytes, self.proof_size, self.proof_rate)):
            if limit is not None and rate > 0:
                shortest = min(shortest, APPROACH_SHARE * max(0, limit - used) / rate)
        return max(MIN_STEP, shortest) if shortest < step else step

    def reap(self) -> None:
        """Collect every exited child (the solver and adopted orphans) without blocking."""
        while True:
            try:
                pid, status, usage = os.wait4(-1, os.WNOHANG)
            except ChildProcessError:
                return
            if pid == 0:
                return
            if pid == self.pid:
                self.solver_status = status
                self.solver_maxrss = usage.ru_maxrss * 1024
                if self.end is None:
                    self.end = time.monotonic()
            else:  # an orphan: its own high-water mark counts
                self.peak_hwm = max(self.peak_hwm, usage.ru_maxrss * 1024)

    # -- acting --------------------------------------------------------------------------------
    def kill_all(self, deadline_s: float = 10.0) -> None:
        """SIGKILL every process of the run until none is left, reaping them all."""
        self.signalled = self.signalled or self.solver_status is None
        give_up = time.monotonic() + deadline_s
        while True:
            try:
                os.killpg(self.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            members = descendants(self.me)
            for pid, info in members.items():
                if info[3] != "Z":
                    try:
                        os.kill(pid, signal.SIGKILL)
                    except (ProcessLookupError, PermissionError):
                        pass
            self.reap()
            if not members or time.monotonic() > give_up:
                return
            self.link.beat(time.monotonic())
            time.sleep(0.001)

    def fire(self, which: str, now: float) -> None:
        """A limit was hit: memory and output kill at once, time and CPU get the soft signal."""
        if self.limit is not None:
            return
        self.limit = which
        if which in ("memory", "output") or self.grace_s == 0:
            self.kill_all()
            return
        self.signalled = True
        try:
            os.killpg(self.pid, self.soft_signal)
        except (ProcessLookupError, PermissionError):
            pass
        self.kill_at = now + self.grace_s

    def check(self, now: float, start: float) -> None:
        peak = max(self.peak_rss, self.peak_hwm)
        if self.mem_bytes is not None and peak > self.mem_bytes:
            self.fire("memory", now)
        if self.output_bytes is not None and self.output_size > self.output_bytes:
            self.fire("output", now)
        if self.proof_bytes is not None and self.proof_size > self.proof_bytes:
            self.fire("output", now)
        if self.cpu_s_limit is not None and self.cpu > self.cpu_s_limit:
            self.fire("cpu", now)
        if self.wall_s is not None and now - start >= self.wall_s:
            self.fire("time", now)
        if self.kill_at is not None and now >= self.kill_at:
            self.kill_at = None
            self.kill_all()

    # -- the run -------------------------------------------------------------------------------
    def run(self, stdin_fd: int, wake_fd: int) -> dict[str, Any]:
        self.cpu_base = self._reaped_cpu()  # earlier runs of this supervisor, all reaped
        self.last_deep = time.monotonic()
        out = _open_output(self.spec["stdout"])
        err = _open_output(self.spec["stderr"])
        self.out_fds = [out, err]
        own_rss = _own_rss()
        start = time.monotonic()
        try:
            self.pid = _start(self.spec, out, err)
        except OSError as exc:
            return {"exec_error": [exc.errno, exc.strerror, exc.filename]}
        self.link.solver(self.pid, start)
        poller = select.poll()
        try:
            pidfd: int | None = os.pidfd_open(self.pid)
            poller.register(pidfd, select.POLLIN)
        except (AttributeError, OSError):
            pidfd = None  # an old kernel: the exit is noticed at the next wake-up
        poller.register(stdin_fd, select.POLLIN | select.POLLHUP)
        poller.register(wake_fd, select.POLLIN)
        steps = iter(SAMPLE_STEPS)
        self.sample(start, full=False)
        next_sample = start + next(steps)
        while self.solver_status is None and self.stop is None:
            now = time.monotonic()
            if now >= next_sample:
                self.sample(now, full=now - start >= 0.005)
                next_sample = now + self.next_step(next(steps, SAMPLE_STEPS[-1]))
            self.check(now, start)
            if self.solver_status is not None:
                break
            self.link.beat(now)
            wake = min(next_sample, self.link.last + HEARTBEAT_S)
            if self.wall_s is not None and self.limit is None:
                wake = min(wake, start + self.wall_s)
            if self.kill_at is not None:
                wake = min(wake, self.kill_at)
            for fd, _ in poller.poll(max(1, int((wake - time.monotonic()) * 1000 + 0.999))):
                if fd == stdin_fd and not os.read(stdin_fd, 4096):
                    self.stop = "pomsat went away"
                    poller.unregister(stdin_fd)
                elif fd == wake_fd:
                    os.read(wake_fd, 4096)
            self.reap()
        end = self.end if self.end is not None else time.monotonic()
        if self.solver_status is None:
            self.sample(time.monotonic(), full=True)
        self.kill_all()
        if pidfd is not None:
            os.close(pidfd)
        if self.solver_status is None:  # stopped, and the solver could not even be killed
            returncode = -signal.SIGKILL
        elif os.WIFSIGNALED(self.solver_status):
            returncode = -os.WTERMSIG(self.solver_status)
        else:
            returncode = os.WEXITSTATUS(self.solver_status)
        self.sample_output()
        if self.proof_files:
            self.sample_proof(time.monotonic())
        # wait4's ru_maxrss also counts the supervisor copy the solver was before exec (at most
        # the supervisor's RSS at the fork): above that it is exact, below it the samples must do.
        waited = self.solver_maxrss if self.solver_maxrss > own_rss else 0
        peak = max(self.peak_rss, self.peak_hwm, waited)
        cpu = max(self.cpu, self._reaped_cpu())
        wall = end - start
        limit = self.limit
        if limit is None and self.stop is None:  # exited by itself, over a limit between samples
            if self.mem_bytes is not None and peak > self.mem_bytes:
                limit = "memory"
            elif self.output_bytes is not None and self.output_size > self.output_bytes:
                limit = "output"
            elif self.proof_bytes is not None and self.proof_size > self.proof_bytes:
                limit = "output"
            elif returncode == -signal.SIGXFSZ:  # a file reached RLIMIT_FSIZE (the output cap)
                limit = "output"
            elif self.cpu_s_limit is not None and cpu > self.cpu_s_limit:
                limit = "cpu"
            elif self.wall_s is not None and wall > self.wall_s:
                limit = "time"
        return {"pid": self.pid, "returncode": returncode, "wall_s": wall, "cpu_s": cpu,
                "peak_rss_bytes": peak, "limit": limit, "signalled": self.signalled,
                "containment": "subreaper" if self.subreaper else "process-group",
                "output_bytes": self.output_size, "stopped": self.stop, "memory_source": self.memory_source,
                "proof_bytes": self.proof_size}

    def sample_output(self) -> None:
        self.output_size = 0
        for fd in self.out_fds:
            try:
                self.output_size += os.fstat(fd).st_size
            finally:
                os.close(fd)
        self.out_fds = []


def _read_spec(fd: int, wake_fd: int, signals: "_Signals") -> dict[str, Any] | None:
    """The next run's spec (one JSON line), or None at end of input or on a stop signal."""
    poller = select.poll()
    poller.register(fd, select.POLLIN | select.POLLHUP)
    poller.register(wake_fd, select.POLLIN)
    data = b""
    while not data.endswith(b"\n"):
        if signals.early is not None:
            return None
        ready = {f for f, _ in poller.poll()}
        if wake_fd in ready:
            os.read(wake_fd, 4096)
        if fd in ready:
            chunk = os.read(fd, 1 << 16)
            if not chunk:
                return None
            data += chunk
    spec = json.loads(data)
    return spec if isinstance(spec, dict) else None


class _Signals:
    """Where a stop signal is noted: the run once it exists, before that a flag."""

    def __init__(self) -> None:
        self.run: Run | None = None
        self.early: str | None = None  # a stop signal between runs

    def handler(self, signum: int, frame: object) -> None:
        name = f"signal {signal.Signals(signum).name}"
        if self.run is None:
            self.early = name
        elif self.run.stop is None:
            self.run.stop = name  # the main loop sees it at its next wake-up (the wakeup fd)


def main() -> int:
    """Serve runs one after the other until stdin ends (pomsat closed it or died) or a signal."""
    signals = _Signals()
    for sig in _STOP_SIGNALS:
        signal.signal(sig, signals.handler)
    wake_r, wake_w = os.pipe()
    os.set_blocking(wake_w, False)
    signal.set_wakeup_fd(wake_w, warn_on_full_buffer=False)
    # pomsat blocks SIGINT / SIGTERM while it starts this process; handlers are in place now
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOP_SIGNALS)
    subreaper = prctl(PR_SET_CHILD_SUBREAPER, 1)
    link = Link(1)
    checked_parent = False
    while True:
        spec = _read_spec(0, wake_r, signals)
        if spec is None:
            return 0
        if not checked_parent:
            prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
            if os.getppid() != spec.get("parent", os.getppid()):
                return 1  # pomsat is gone already
            checked_parent = True
        run = Run(spec, subreaper)
        run.link = link
        signals.run = run
        try:
            figures = run.run(0, wake_r)
        except BaseException:  # noqa: BLE001 - report, and never leave the run behind
            if run.pid:
                run.kill_all()
            figures = {"internal_error": traceback.format_exc()}
        signals.run = None
        try:
            link.figures(figures)
        except OSError:
            return 1  # pomsat is gone
        if run.stop is not None or signals.early is not None:
            return 0


if __name__ == "__main__":
    sys.exit(main())
