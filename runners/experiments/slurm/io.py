"""Talking to SLURM: the only module that runs ``scontrol``, ``sbatch`` and ``squeue``.

Kept apart from :mod:`pomsat.runners.experiments.slurm.render` (pure rendering and parsing) so that everything that can be
tested without a scheduler is. Each function runs one client command with an argv list (never a
shell) in the caller's environment, which must carry ``SLURM_CONF`` when the cluster needs it.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from pomsat.compiler.errors import PomsatError, UsageError
from pomsat.runners.experiments.slurm.render import (DEFAULT_MAX_ARRAY_SIZE, parse_max_array_size, parse_sbatch_parsable,
                           parse_squeue)

CLIENT_TIMEOUT_S = 60


def _run(argv: list[str]) -> subprocess.CompletedProcess[str] | None:
    """Run a client command; None when the program is not installed."""
    program = shutil.which(argv[0])
    if program is None:
        return None
    try:
        return subprocess.run([program, *argv[1:]], capture_output=True, text=True,
                              timeout=CLIENT_TIMEOUT_S)
    except subprocess.TimeoutExpired as exc:
        raise PomsatError(f"{argv[0]} did not answer within {CLIENT_TIMEOUT_S} s") from exc


def have_sbatch() -> bool:
    return shutil.which("sbatch") is not None


def max_array_size() -> int:
    """The cluster's ``MaxArraySize``, or 1001 (SLURM's default) when it cannot be asked."""
    done = _run(["scontrol", "show", "config"])
    if done is None or done.returncode != 0:
        return DEFAULT_MAX_ARRAY_SIZE
    return parse_max_array_size(done.stdout) or DEFAULT_MAX_ARRAY_SIZE


def submit(script: Path) -> str:
    """``sbatch --parsable SCRIPT``; returns the job id or raises with sbatch's message."""
    done = _run(["sbatch", "--parsable", str(script)])
    if done is None:
        raise UsageError("sbatch not found: run on a SLURM login node, or use --dry-run")
    if done.returncode != 0:
        message = (done.stderr or done.stdout).strip() or f"exit {done.returncode}"
        raise PomsatError(f"sbatch {script} failed: {message}")
    return parse_sbatch_parsable(done.stdout)


def queue_states() -> dict[tuple[str, int], str] | None:
    """``{(job id, array index): state}`` of the user's queued array elements.

    None when ``squeue`` is missing or fails (no scheduler here): the caller then knows nothing
    about running tasks, which is different from knowing that none runs.
    """
    done = _run(["squeue", "--me", "-h", "-r", "-o", "%i %t"])
    if done is None or done.returncode != 0:
        return None
    return parse_squeue(done.stdout)
