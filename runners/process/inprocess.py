"""Limits for work pomsat does in its own process (loading a task's model), not in a child.

A solver run is limited by its supervisor (:mod:`pomsat.runners.process.supervisor`); loading the model of a
``pomsat bench`` / ``pomsat task`` task happens in pomsat itself, before any solver starts, and a
pathological file must not take the host's memory with it. :func:`memory_ceiling` lowers the
process's soft address-space limit (``RLIMIT_AS``) to what is mapped now plus the task's memory
limit for the duration of a block, so an allocation beyond it raises ``MemoryError`` there, and
restores the limit afterwards. Virtual size slightly overstates what is resident, so the ceiling
errs on the strict side.
"""

from __future__ import annotations

import resource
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
