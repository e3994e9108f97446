"""SLURM job arrays as text: rendering sbatch scripts and reading scheduler output (no I/O).

pomsat does not schedule anything on a cluster; it writes ordinary job arrays whose elements each
run ``python -m pomsat task RUN_DIR INDEX``. Everything here is pure (apart from reading the
template that ships with the package), so the rendering has a golden-file test and the parsing
of ``scontrol``/``squeue``/``sbatch`` output is tested on strings. Running those programs is
:mod:`runners.slurm_io`'s job.

Headroom rule (a job must outlive the limits pomsat enforces on its solver, so that pomsat, not
SLURM, reports TIMEOUT/MEMOUT and writes the record):

* ``--time`` = the largest task ``time_s`` × 1.25 + 300 s (compiling, verifying, Python start-up,
  a slow shared file system), rounded up to a whole minute (SLURM's granularity);
* ``--mem``  = the largest task ``mem_mb`` × 1.25 + 512 MB (pomsat's own process holds the model
  and decodes the model file next to the solver tree the limit applies to), rounded up to MB.

A limit that is absent (None) in every task leaves the directive out (the cluster's default).
"""

from __future__ import annotations

import math
import re
import shlex
from dataclasses import dataclass
from importlib import resources
from typing import Iterable, Mapping, Sequence

import jinja2

from pomsat.compiler.errors import UsageError

DEFAULT_MAX_ARRAY_SIZE = 1001
TEMPLATE = "job.sbatch.j2"

TIME_FACTOR = 1.25
TIME_EXTRA_S = 300
MEM_FACTOR = 1.25
MEM_EXTRA_MB = 512


@dataclass(frozen=True)
class ArrayPart:
    """One sbatch array: manifest lines ``offset + i`` for each array index ``i``."""

    offset: int
    indices: tuple[int, ...]

    @property
    def manifest_indices(self) -> tuple[int, ...]:
        return tuple(self.offset + i for i in self.indices)


@dataclass(frozen=True)
class SbatchContext:
    """Everything one ``job_<part>.sbatch`` depends on (paths absolute, as strings)."""

    run_dir: str
    python: str
    job_name: str
    part: int
    array: ArrayPart
    max_parallel: int | None = None
    time_s: int | None = None
    mem_mb: int | None = None
    partition: str | None = None
    account: str | None = None
    cpus: int = 1

    @property
    def array_spec(self) -> str:
        spec = compress_indices(self.array.indices)
        return f"{spec}%{self.max_parallel}" if self.max_parallel else spec


def job_limits(limits: Iterable[Mapping[str, object]]) -> tuple[int | None, int | None]:
    """The (``--time`` seconds, ``--mem`` MB) of an array whose tasks have these limits."""
    rows = list(limits)
    times = [float(row["time_s"]) for row in rows if row.get("time_s") is not None]  # type: ignore[arg-type]
    mems = [float(row["mem_mb"]) for row in rows if row.get("mem_mb") is not None]  # type: ignore[arg-type]
    time_s = None
    if times:
        time_s = math.ceil((max(times) * TIME_FACTOR + TIME_EXTRA_S) / 60) * 60
    mem_mb = math.ceil(max(mems) * MEM_FACTOR + MEM_EXTRA_MB) if mems else None
    return time_s, mem_mb


def slurm_time(seconds: float) -> str:
    """``D-HH:MM:SS`` for a positive number of seconds (rounded up to a whole second)."""
    total = math.ceil(seconds)
    if total <= 0:
        raise UsageError(f"a SLURM time limit must be positive, not {seconds!r} s")
    days, rest = divmod(total, 86400)
    hours, rest = divmod(rest, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{days}-{hours:02d}:{minutes:02d}:{secs:02d}"


def compress_indices(indices: Sequence[int]) -> str:
    """``0-19`` or ``3,7-9,12``: sorted unique indices as a SLURM ``--array`` list."""
    if not indices:
        raise UsageError("an array needs at least one index")
    values = sorted(set(indices))
    runs: list[str] = []
    start = prev = values[0]
    for value in values[1:] + [None]:  # type: ignore[list-item]
        if value is not None and value == prev + 1:
            prev = value
            continue
        runs.append(str(start) if start == prev else f"{start}-{prev}")
        if value is not None:
            start = prev = value
    return ",".join(runs)


def split_indices(indices: Sequence[int], max_array_size: int) -> list[ArrayPart]:
    """Group manifest indices into arrays whose indices stay below ``max_array_size``.

    SLURM's ``MaxArraySize`` bounds the array *index* (not only the count), so manifest line
    ``i`` goes to the array with offset ``(i // max_array_size) * max_array_size``.
    """
    if max_array_size < 1:
        raise UsageError(f"MaxArraySize must be at least 1, not {max_array_size}")
    groups: dict[int, list[int]] = {}
    for index in sorted(set(indices)):
        if index < 0:
            raise UsageError(f"negative task index {index}")
        offset = (index // max_array_size) * max_array_size
        groups.setdefault(offset, []).append(index - offset)
    return [ArrayPart(offset, tuple(local)) for offset, local in sorted(groups.items())]


def check_run_dir(path: str) -> None:
    """Reject run folders SLURM cannot name safely: ``%`` is a filename pattern in ``--output``."""
    if "%" in path or "\n" in path or "\r" in path:
        raise UsageError(f"run folder {path!r}: SLURM log paths cannot contain '%' or newlines")


def _environment() -> jinja2.Environment:
    env = jinja2.Environment(undefined=jinja2.StrictUndefined, keep_trailing_newline=True,
                             autoescape=False)
    env.filters["q"] = lambda value: shlex.quote(str(value))
    env.filters["slurm_time"] = slurm_time
    return env


def render_sbatch(ctx: SbatchContext) -> str:
    """The text of one sbatch script for ``ctx`` (see the module docstring for the limits)."""
    check_run_dir(ctx.run_dir)
    if ctx.max_parallel is not None and ctx.max_parallel < 1:
        raise UsageError(f"--max-parallel must be at least 1, not {ctx.max_parallel}")
    source = resources.files("pomsat.runners").joinpath("templates").joinpath(TEMPLATE).read_text()
    return _environment().from_string(source).render(ctx=ctx)


def sanitize_job_name(name: str) -> str:
    """A job name without characters that confuse ``squeue`` output or shells."""
    cleaned = re.sub(r"[^A-Za-z0-9._+-]+", "_", name).strip("_")
    return cleaned or "pomsat"


# ---- scheduler output ----------------------------------------------------------------------------

def parse_max_array_size(scontrol_config: str) -> int | None:
    """``MaxArraySize`` from ``scontrol show config`` output, or None when it is not there."""
    match = re.search(r"^\s*MaxArraySize\s*=\s*(\d+)\s*$", scontrol_config, re.MULTILINE)
    return int(match.group(1)) if match else None


def parse_sbatch_parsable(output: str) -> str:
    """The job id from ``sbatch --parsable`` (``123`` or ``123;cluster``)."""
    line = output.strip().splitlines()[-1] if output.strip() else ""
    job_id = line.split(";", 1)[0].strip()
    if not job_id.isdigit():
        raise UsageError(f"sbatch --parsable printed {output.strip()!r}, not a job id")
    return job_id


_ARRAY_ID = re.compile(r"^(\d+)_(\d+|\[[^\]]*\])$")


def _expand_bracket(spec: str) -> list[int]:
    body = spec.strip("[]").split("%", 1)[0]
    out: list[int] = []
    for piece in body.split(","):
        if not piece:
            continue
        step = 1
        if ":" in piece:
            piece, step_text = piece.split(":", 1)
            step = int(step_text)
        if "-" in piece:
            lo, hi = piece.split("-", 1)
            out.extend(range(int(lo), int(hi) + 1, step))
        else:
            out.append(int(piece))
    return out


def parse_squeue(output: str) -> dict[tuple[str, int], str]:
    """``{(job id, array index): state}`` from ``squeue -h -o "%i %t"`` (with or without ``-r``).

    Pending ranges such as ``123_[5-9%2]`` are expanded; lines of jobs that are not arrays are
    ignored (they cannot be pomsat tasks).
    """
    states: dict[tuple[str, int], str] = {}
    for line in output.splitlines():
        parts = line.split()
        if len(parts) < 2:
            continue
        match = _ARRAY_ID.match(parts[0])
        if not match:
            continue
        job_id, element = match.groups()
        indices = _expand_bracket(element) if element.startswith("[") else [int(element)]
        for index in indices:
            states[(job_id, index)] = parts[1]
    return states
