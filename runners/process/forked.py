"""A pure Python function in a forked child: its own core, no share of the parent's GIL, killable.

``--strategy auto`` runs the belief-support algorithm beside the SAT attempts. In a thread it
would compete for the interpreter lock with the compile steps of the SAT attempts (both are
Python), and it could only stop at its own polls. A forked child has the model already loaded
(no re-reading, no import), computes on its own core, and is killed outright when the schedule is
over. The value comes back pickled through a pipe; the child asks the kernel to kill it when
pomsat dies (``PR_SET_PDEATHSIG``), so it never outlives the command.

Where ``os.fork`` does not exist, :func:`start` returns None and the caller runs the function in
a thread instead.
"""

from __future__ import annotations

import os
import pickle
import signal
import threading
from typing import Any, Callable

#: what a child that raised sends back: ("error", "ExceptionName: message")
ERROR = "error"
OK = "ok"


class Forked:
    """A running child computing ``function(*args)``; :meth:`wait` gives ``(OK, value)``,
    ``(ERROR, text)``, or None when it was killed or died without a value.

    >>> child = start(sum, ([1, 2, 3],))
    >>> child is None or child.wait() == (OK, 6)
    True
    """

    def __init__(self, pid: int, fd: int) -> None:
        self.pid, self._fd = pid, fd
        self._lock = threading.Lock()
        self._reaped = False
        self.killed = False

    def wait(self) -> tuple[str, Any] | None:
        """Block until the child has written its value and exited (or was killed)."""
        reply = _read_reply(self._fd)
        self._reap()
        return None if self.killed else reply

    def kill(self) -> None:
        """SIGKILL the child (nothing happens if it already exited)."""
        with self._lock:
            if self._reaped:
                return
            self.killed = True
            try:
                os.kill(self.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass

    def _reap(self) -> None:
        with self._lock:
            if not self._reaped:
                os.waitpid(self.pid, 0)
                self._reaped = True


def start(function: Callable[..., Any], args: tuple[Any, ...]) -> Forked | None:
    """Fork a child that computes ``function(*args)`` and pipes the pickled value back.

    Call it from the main thread before other threads start (a fork copies only the calling
    thread; the child runs pure code and leaves with ``os._exit``).
    """
    if not hasattr(os, "fork"):
        return None
    read_fd, write_fd = os.pipe()
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:  # the child: compute, write, leave without running the parent's exit handlers
        code = 0
        try:
            os.close(read_fd)
            _die_with_parent(parent)
            _compute_and_write(function, args, write_fd)
        except BaseException:  # noqa: BLE001 - the parent sees no value
            code = 1
        finally:
            os._exit(code)
    os.close(write_fd)
    return Forked(pid, read_fd)


def _compute_and_write(function: Callable[..., Any], args: tuple[Any, ...], write_fd: int) -> None:
    """A child's work: ``function(*args)`` (or the exception it raised, as text), pickled into ``write_fd``."""
    try:
        reply: tuple[str, Any] = (OK, function(*args))
    except BaseException as exc:  # noqa: BLE001 - reported to the parent
        reply = (ERROR, f"{type(exc).__name__}: {exc}")
    with os.fdopen(write_fd, "wb") as pipe:
        pipe.write(pickle.dumps(reply, protocol=pickle.HIGHEST_PROTOCOL))


def _run_job(payload: bytes, context: Any) -> Any:
    """A zygote worker's job: the pickled ``(function, args)`` called as ``function(context, *args)``."""
    function, args = pickle.loads(payload)
    return function(context, *args)


def _read_reply(fd: int) -> tuple[str, Any] | None:
    """What a child pickled into the pipe ``fd`` (read to EOF), or None if it died before it wrote all."""
    chunks = []
    with os.fdopen(fd, "rb") as pipe:
        while True:
            chunk = pipe.read(1 << 20)
            if not chunk:
                break
            chunks.append(chunk)
    try:
        return pickle.loads(b"".join(chunks))  # type: ignore[no-any-return]
    except (pickle.UnpicklingError, EOFError, ValueError, AttributeError):
        return None  # killed before it wrote everything


def _die_with_parent(parent: int) -> None:
    """Ask the kernel for SIGKILL when the forking thread's process dies (Linux; elsewhere a no-op)."""
    from pomsat.runners.process.supervisor import PR_SET_PDEATHSIG, prctl  # noqa: PLC0415 - standard library only

    prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)


class Zygote:
    """A forked copy of this process, made before any thread starts, that forks one worker per job.

    :func:`start` may only fork from a process without other threads. A schedule that starts
    work while its threads run (the default answer path's traps searches) forks this copy first;
    it holds the loaded model and the imported modules, and each job it forks computes
    ``function(*args)`` on a core of its own — no share of the parent's interpreter lock — and can
    be killed at once. The value comes back pickled through a pipe the parent made (its write end
    handed to the copy over a Unix socket); the copy dies with the parent, each worker with the
    copy (``PR_SET_PDEATHSIG``). A job is ``function(context, *args)``: the ``context`` given to
    :meth:`create` (the model) is never pickled, only ``function`` and ``args`` are. Where
    ``os.fork`` or ``socket.send_fds`` does not exist, :meth:`create` returns None and the caller
    computes in a thread.

    >>> z = Zygote.create([1, 2, 3])
    >>> job = z.submit(sum, ()) if z is not None else None
    >>> job is None or job.wait() == (OK, 6)
    True
    >>> z is None or z.close()
    """

    def __init__(self, pid: int, sock: Any) -> None:
        self.pid, self._sock = pid, sock
        self._lock = threading.Lock()  # one request and its reply at a time
        self._closing = threading.Lock()
        self._closed = False

    @classmethod
    def create(cls, context: Any = None, preload: tuple[str, ...] = ()) -> "Zygote | None":
        """Fork the copy (from the main thread, before other threads start), or None. The copy
        imports the modules named in ``preload`` first (in its own process, while this one goes on;
        a job sent meanwhile waits), so that no worker imports them."""
        import socket  # noqa: PLC0415 - only where a schedule forks workers

        if not hasattr(os, "fork") or not hasattr(socket, "send_fds"):
            return None
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        parent = os.getpid()
        pid = os.fork()
        if pid == 0:  # the copy: serve jobs until the parent closes the socket or dies
            code = 0
            try:
                ours.close()
                _die_with_parent(parent)
                _preload(preload)
                _serve(theirs, context)
            except BaseException:  # noqa: BLE001 - the parent's jobs see no value
                code = 1
            finally:
                os._exit(code)
        theirs.close()
        return cls(pid, ours)

    def submit(self, function: Callable[..., Any], args: tuple[Any, ...]) -> "Job | None":
        """Start ``function(context, *args)`` in a worker; None when the copy is gone (compute elsewhere)."""
        import socket  # noqa: PLC0415 - see create

        read_fd, write_fd = os.pipe()
        try:
            payload = pickle.dumps((function, args), protocol=pickle.HIGHEST_PROTOCOL)
            with self._lock:
                if self._closed:
                    os.close(read_fd)
                    return None
                socket.send_fds(self._sock, [len(payload).to_bytes(8, "little") + payload], [write_fd])
                pid = int.from_bytes(_read_exactly(self._sock, 8), "little", signed=True)
        except (OSError, EOFError, pickle.PicklingError):
            os.close(read_fd)
            return None
        finally:
            os.close(write_fd)
        if pid <= 0:
            os.close(read_fd)
            return None
        return Job(self, pid, read_fd)

    def _signal(self, pid: int, term: bool) -> None:
        """Ask the copy to SIGKILL (or SIGTERM) its worker ``pid``: only the copy knows whether
        that worker was reaped, so a signal never reaches a recycled pid."""
        with self._lock:
            if self._closed:
                return
            try:
                self._sock.sendall((_TERM + pid if term else -pid).to_bytes(8, "little", signed=True))
            except OSError:
                pass  # the copy is gone, and its workers with it (PR_SET_PDEATHSIG)

    def close(self) -> None:
        """End the copy (its workers die with it) and reap it. The copy is killed first, without
        the lock: a :meth:`submit` waiting for a busy copy's reply then ends at once (EOF)."""
        with self._closing:
            if self._closed:
                return
            self._closed = True
        try:
            os.kill(self.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        with self._lock:
            self._sock.close()
        os.waitpid(self.pid, 0)


class Job:
    """One worker of a :class:`Zygote`: :meth:`wait` as :meth:`Forked.wait`, :meth:`kill` kills it."""

    def __init__(self, zygote: Zygote, pid: int, fd: int) -> None:
        self.pid, self._fd, self._zygote = pid, fd, zygote
        self.killed = False

    def fileno(self) -> int:
        """The pipe the value comes through (readable at EOF when the worker ended): for ``select``."""
        return self._fd

    def wait(self) -> tuple[str, Any] | None:
        """Block until the worker has written its value and exited (or was killed)."""
        reply = _read_reply(self._fd)
        return None if self.killed else reply

    def kill(self) -> None:
        """SIGKILL the worker (nothing happens if it already ended); :meth:`wait` then gives None."""
        self.killed = True
        self._zygote._signal(self.pid, term=False)

    def stop(self) -> None:
        """SIGTERM the worker: a job that handles it ends early with its value."""
        self._zygote._signal(self.pid, term=True)


def _preload(modules: tuple[str, ...]) -> None:
    """Import ``modules`` in the zygote; one that fails is left for the job that needs it to report."""
    import importlib  # noqa: PLC0415 - only in the zygote

    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError:
            pass


#: a request ``_TERM + pid`` asks the zygote to SIGTERM worker pid (``-pid``: SIGKILL; a length: a job)
_TERM = 1 << 48


def _read_exactly(sock: Any, n: int) -> bytes:
    data = b""
    while len(data) < n:
        chunk = sock.recv(n - len(data))
        if not chunk:
            raise EOFError("the zygote closed its socket")
        data += chunk
    return data


def _serve(sock: Any, context: Any) -> None:
    """The copy's loop: a request is a length, a pickled (function, args) and the pipe's write end;
    a negative number asks to kill that worker. Workers are reaped as they end."""
    import select  # noqa: PLC0415 - see Zygote.create
    import socket  # noqa: PLC0415 - see Zygote.create

    me = os.getpid()
    alive: set[int] = set()
    while True:
        while alive:  # reap what ended, so that a kill never hits a recycled pid
            try:
                pid, _ = os.waitpid(-1, os.WNOHANG)
            except ChildProcessError:
                alive.clear()
                break
            if pid == 0:
                break
            alive.discard(pid)
        ready, _, _ = select.select([sock], [], [], 0.05)
        if not ready:
            continue
        msg, fds, _, _ = socket.recv_fds(sock, 8, 1)
        if not msg:
            return  # the parent closed the socket
        msg += _read_exactly(sock, 8 - len(msg)) if len(msg) < 8 else b""
        n = int.from_bytes(msg, "little", signed=True)
        if n < 0 or n >= _TERM:
            target, sig = (-n, signal.SIGKILL) if n < 0 else (n - _TERM, signal.SIGTERM)
            if target in alive:
                try:
                    os.kill(target, sig)
                except ProcessLookupError:
                    pass
            for fd in fds:
                os.close(fd)
            continue
        payload = _read_exactly(sock, n)
        if not fds:
            sock.sendall((0).to_bytes(8, "little", signed=True))
            continue
        write_fd = fds[0]
        pid = os.fork()
        if pid == 0:  # a worker
            code = 0
            try:
                sock.close()
                _die_with_parent(me)
                _compute_and_write(_run_job, (payload, context), write_fd)
            except BaseException:  # noqa: BLE001 - the parent sees no value
                code = 1
            finally:
                os._exit(code)
        os.close(write_fd)
        alive.add(pid)
        sock.sendall(pid.to_bytes(8, "little", signed=True))
