"""Limits for work pomsat does in its own process (loading a task's model), not in a child.

A solver run is limited by its supervisor (:mod:`pomsat.runners.process.supervisor`); loading the model of a
``pomsat bench`` / ``pomsat task`` task happens in pomsat itself, before any solver starts, and a
pathological file must not take the host's memory with it. :func:`memory_ceiling` lowers the
process's soft address-space limit (``RLIMIT_AS``) to what is mapped now plus the task's memory
limit for the duration of a block, so an allocation beyond it raises ``MemoryError`` there, and
restores the limit afterwards. Virtual size slightly overstates what is resident, so the ceiling
errs on the strict side. :func:`wall_deadline` does the same for time: the task's time limit
bounds its loading too (a 400,000-state model took 30 s to load under a 3 s limit).
"""

from __future__ import annotations

import math
import resource
import signal
import threading
from contextlib import contextmanager
from typing import Iterator

MB = 1024 * 1024


def mapped_bytes() -> int:
    """This process's virtual size (``VmSize``) in bytes.

    >>> mapped_bytes() > 0
    True
    """
    with open("/proc/self/statm", "rb") as f:
        return int(f.read().split()[0]) * resource.getpagesize()


@contextmanager
def memory_ceiling(mem_mb: float | None) -> Iterator[None]:
    """Within the block, at most ``mem_mb`` MB more may be mapped (None: no ceiling).

    >>> with memory_ceiling(64):
    ...     try:
    ...         _ = bytearray(256 * MB)
    ...     except MemoryError:
    ...         print("refused")
    refused
    """
    if mem_mb is None:
        yield
        return
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    ceiling = mapped_bytes() + int(mem_mb * MB)
    for bound in (soft, hard):
        if bound != resource.RLIM_INFINITY:
            ceiling = min(ceiling, bound)
    resource.setrlimit(resource.RLIMIT_AS, (ceiling, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


class DeadlinePassed(BaseException):
    """The block of :func:`wall_deadline` ran past its deadline.

    A BaseException, like KeyboardInterrupt, so that no ``except Exception`` in the interrupted
    code turns it into an ordinary error."""


@contextmanager
def wall_deadline(seconds: float | None) -> Iterator[None]:
    """Within the block, :class:`DeadlinePassed` is raised once ``seconds`` of wall-clock time
    have passed (None: no deadline).

    A timer thread sends SIGALRM to the main thread itself at the deadline (a signal sent to the
    process could be taken by another thread and wait for the main thread's next bytecode), so a
    main thread blocked in a read, a wait or a lock is interrupted too. In the main thread only,
    and only when no real-time timer is armed already (a bench worker's stop grace uses SIGALRM's
    default action): elsewhere the block runs without a deadline. A long call into C (a numpy
    sort) finishes first.

    >>> with wall_deadline(0.05):
    ...     try:
    ...         while True:
    ...             pass
    ...     except DeadlinePassed:
    ...         print("stopped")
    stopped
    """
    if (seconds is None or not math.isfinite(seconds) or threading.current_thread() is not threading.main_thread()
            or signal.getitimer(signal.ITIMER_REAL)[0] > 0):
        yield
        return
    armed = threading.Event()  # set while the block runs: a late timer must not hit the caller
    armed.set()
    main = threading.main_thread().ident
    assert main is not None

    def expired(signum: int, frame: object) -> None:
        if armed.is_set():
            armed.clear()
            raise DeadlinePassed(f"past the deadline of {seconds:g} s")

    def fire() -> None:
        if armed.is_set():
            signal.pthread_kill(main, signal.SIGALRM)

    previous = signal.signal(signal.SIGALRM, expired)
    timer = threading.Timer(max(float(seconds), 0.001), fire)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        armed.clear()
        timer.cancel()
        timer.join()
        signal.signal(signal.SIGALRM, previous)
