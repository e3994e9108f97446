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
        chunks = []
        with os.fdopen(self._fd, "rb") as pipe:
            while True:
                chunk = pipe.read(1 << 20)
                if not chunk:
                    break
                chunks.append(chunk)
        self._reap()
        try:
            reply = pickle.loads(b"".join(chunks))
        except (pickle.UnpicklingError, EOFError, ValueError, AttributeError):
            return None  # killed before it wrote everything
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
            try:
                reply: tuple[str, Any] = (OK, function(*args))
            except BaseException as exc:  # noqa: BLE001 - reported to the parent
                reply = (ERROR, f"{type(exc).__name__}: {exc}")
            with os.fdopen(write_fd, "wb") as pipe:
                pipe.write(pickle.dumps(reply, protocol=pickle.HIGHEST_PROTOCOL))
        except BaseException:  # noqa: BLE001 - the parent sees no value
            code = 1
        finally:
            os._exit(code)
    os.close(write_fd)
    return Forked(pid, read_fd)


def _die_with_parent(parent: int) -> None:
    """Ask the kernel for SIGKILL when the forking thread's process dies (Linux; elsewhere a no-op)."""
    from pomsat.runners.process.supervisor import PR_SET_PDEATHSIG, prctl  # noqa: PLC0415 - standard library only

    prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)
