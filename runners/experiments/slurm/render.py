"""SLURM job arrays as text: rendering sbatch scripts and reading scheduler output (no I/O).

pomsat does not schedule anything on a cluster; it writes ordinary job arrays whose elements each
run ``python -P -m pomsat task RUN_DIR INDEX``. Everything here is pure (apart from reading the
template that ships with the package), so the rendering has a golden-file test and the parsing
of ``scontrol``/``squeue``/``sbatch`` output is tested on strings. Running those programs is
:mod:`pomsat.runners.experiments.slurm.io`'s job.

Headroom rule (a job must outlive the limits pomsat enforces on its solver, so that pomsat, not
SLURM, reports TIMEOUT/MEMOUT and writes the record):

* ``--time`` = the largest task ``time_s`` × 1.25 + 300 s (compiling, verifying, Python start-up,
  a slow shared file system), rounded up to a whole minute (SLURM's granularity);
* ``--mem``  = the largest task ``mem_mb`` × 1.25 + 512 MB (pomsat's own process holds the model
  and decodes the model file next to the solver tree the limit applies to), rounded up to MB.

A limit that is absent (None) in every task leaves the directive out (the cluster's default).

Packed elements (``pomsat array --tasks-per-element N``): one array element runs N manifest
lines one after another, each a task of its own with its own limits and record. Its ``--time``
is the largest *sum* of ``time_s`` over an element's tasks × 1.25 + 300 s, its ``--mem`` the
largest single ``mem_mb`` × 1.25 + 512 MB (the tasks run in turn, never together). The script
lists each element's manifest lines in a bash array indexed by ``SLURM_ARRAY_TASK_ID``.

Every user string that reaches the script (run folder, interpreter, job name, partition, account,
passed-through options) is refused if it holds a control or line-separator character (it would
start a new, executable line) and shell-quoted otherwise.
"""

from __future__ import annotations

import math
import re
import shlex
from dataclasses import dataclass
from importlib import resources
from typing import TYPE_CHECKING, Iterable, Mapping, Sequence

if TYPE_CHECKING:
    import jinja2

from pomsat.compiler.errors import UsageError
from pomsat.compiler.text import one_line
from pomsat.runners.process.pycommand import python_argv

DEFAULT_MAX_ARRAY_SIZE = 1001
TEMPLATE = "job.sbatch.j2"

TIME_FACTOR = 1.25
TIME_EXTRA_S = 300
MEM_FACTOR = 1.25
MEM_EXTRA_MB = 512


@dataclass(frozen=True)
class ArrayPart:
    """One sbatch array: manifest lines ``offset + i`` for each array index ``i``.

    A packed array (``elements`` given) instead runs the manifest lines ``elements[i]`` in array
    element ``i``; its ``indices`` are then ``0 .. len(elements) - 1`` and ``offset`` is 0.
    """

    offset: int
    indices: tuple[int, ...]
    elements: tuple[tuple[int, ...], ...] | None = None

    @property
    def manifest_indices(self) -> tuple[int, ...]:
        if self.elements is not None:
            return tuple(i for element in self.elements for i in element)
        return tuple(self.offset + i for i in self.indices)

    @property
    def element_specs(self) -> tuple[str, ...]:
        """Each element's manifest lines as a SLURM-style list (``3,7-9``); () when unpacked."""
        return tuple(compress_indices(e) for e in self.elements) if self.elements else ()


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
    #: further ``--name[=value]`` options, each checked by :func:`parse_sbatch_arg`
    extra: tuple[str, ...] = ()

    @property
    def extra_directives(self) -> tuple[str, ...]:
        """The passed-through options as they appear after ``#SBATCH`` (values quoted)."""
        return tuple(_quoted_option(parse_sbatch_arg(text)) for text in self.extra)

    @property
    def task_command(self) -> str:
        """``PYTHON -P -m pomsat task``, shell-quoted: never the modules of the folder the job starts in.

        (:func:`~pomsat.runners.process.pycommand.python_argv`; ``python`` is the interpreter that
        prepared the run, so its version decides between ``-P`` and the 3.10 form.)
        """
        return " ".join(shlex.quote(part) for part in python_argv("pomsat", ["task"], python=self.python))

    @property
    def array_spec(self) -> str:
        spec = compress_indices(self.array.indices)
        return f"{spec}%{self.max_parallel}" if self.max_parallel else spec


def job_limits(limits: Iterable[Mapping[str, object]]) -> tuple[int | None, int | None]:
    """The (``--time`` seconds, ``--mem`` MB) of an array whose tasks have these limits.

    >>> job_limits([{"time_s": 60, "mem_mb": 1000}])
    (420, 1762)
    """
    return packed_limits([row] for row in limits)


def packed_limits(elements: Iterable[Iterable[Mapping[str, object]]]
                  ) -> tuple[int | None, int | None]:
    """(``--time`` s, ``--mem`` MB) of an array whose elements each run these tasks in turn.

    An element needs the sum of its tasks' times and the largest of their memory limits.

    >>> packed_limits([[{"time_s": 60, "mem_mb": 1000}, {"time_s": 60, "mem_mb": 500}]])
    (480, 1762)
    """
    times: list[float] = []
    mems: list[float] = []
    for element in elements:
        rows = list(element)
        known = [float(row["time_s"]) for row in rows if row.get("time_s") is not None]  # type: ignore[arg-type]
        if known:
            times.append(sum(known))
        mems += [float(row["mem_mb"]) for row in rows if row.get("mem_mb") is not None]  # type: ignore[arg-type]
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


def control_character(text: str) -> str | None:
    """The first control, format or line-separator character of ``text`` (``repr``), or None.

    Such a character would end an ``#SBATCH`` line or the comment it sits in and start a new
    line of the script, which bash would run; quoting cannot help there, so they are refused.

    >>> control_character("short") is None
    True
    >>> control_character("gpu\\ntouch x #")
    "'\\\\n'"
    """
    for char in text:
        if one_line(char) != char:  # the characters every line-oriented writer escapes
            return repr(char)
    return None


def check_script_value(option: str, value: str) -> str:
    """``value`` unchanged if it can go into an sbatch script; a UsageError naming ``option``.

    >>> check_script_value("--partition", "short")
    'short'
    """
    bad = control_character(value)
    if bad is not None:
        raise UsageError(f"{option} {value!r}: control character {bad} is not allowed in a job "
                         "script (control, format and line-separator characters can end or hide "
                         "a line)")
    return value


def pack_indices(indices: Sequence[int], per_element: int,
                 max_array_size: int) -> list[ArrayPart]:
    """Manifest indices in elements of ``per_element`` (in order), as arrays of packed elements.

    Each array has at most ``max_array_size`` elements, numbered from 0.

    >>> [p.element_specs for p in pack_indices([0, 1, 2, 3, 4, 9], 2, 2)]
    [('0-1', '2-3'), ('4,9',)]
    """
    if per_element < 1:
        raise UsageError(f"--tasks-per-element must be at least 1, not {per_element}")
    if max_array_size < 1:
        raise UsageError(f"MaxArraySize must be at least 1, not {max_array_size}")
    values = sorted(set(indices))
    if any(index < 0 for index in values):
        raise UsageError(f"negative task index {values[0]}")
    groups = [tuple(values[i:i + per_element]) for i in range(0, len(values), per_element)]
    parts = []
    for start in range(0, len(groups), max_array_size):
        chunk = tuple(groups[start:start + max_array_size])
        parts.append(ArrayPart(0, tuple(range(len(chunk))), chunk))
    return parts


def parse_index_list(text: str) -> list[int]:
    """The indices of a SLURM-style list (``5``, ``0-9``, ``3,7-9``); a UsageError otherwise.

    >>> parse_index_list("3,7-9")
    [3, 7, 8, 9]
    """
    if not re.fullmatch(r"[0-9]+(-[0-9]+)?(,[0-9]+(-[0-9]+)?)*", text):
        raise UsageError(f"INDEX must be a whole number or a list such as 3,7-9, not {text!r}")
    out: list[int] = []
    for piece in text.split(","):
        lo, _, hi = piece.partition("-")
        if hi and int(hi) < int(lo):
            raise UsageError(f"INDEX range {piece!r} runs backwards")
        out.extend(range(int(lo), int(hi or lo) + 1))
    return out


#: options pomsat writes itself (or that would break its bookkeeping), with what to use instead
RESERVED_OPTIONS = {
    "array": "the suite decides the array", "output": "logs go to RUN_DIR/logs/",
    "error": "logs go to RUN_DIR/logs/", "job-name": "pomsat names the job after the suite",
    "time": "the suite's time limits decide it", "mem": "the suite's memory limits decide it",
    "mem-per-cpu": "the suite's memory limits decide it",
    "cpus-per-task": "pomsat asks for what a task uses", "partition": "use --partition",
    "account": "use --account", "wrap": "pomsat writes the script", "parsable": "pomsat adds it",
    "chdir": "tasks use absolute paths", "open-mode": "pomsat reads the logs",
}

_OPTION = re.compile(r"--([a-z][a-z0-9]*(?:-[a-z0-9]+)*)(?:=(.+))?", re.DOTALL)


def parse_sbatch_arg(text: str) -> tuple[str, str | None]:
    """``(name, value)`` of one ``--name=value`` or ``--name`` sbatch option to pass through.

    Refused (UsageError): control characters, anything that is not exactly one long option
    (short forms, spaces in the name, several options in one string, an empty value) and the
    options pomsat sets itself, written out or abbreviated (sbatch reads ``--arr`` as ``--array``).

    >>> parse_sbatch_arg("--outp=x.log")
    Traceback (most recent call last):
    ...
    pomsat.compiler.errors.UsageError: --sbatch-arg '--outp=x.log': sbatch reads --outp as an abbreviation of --output, which pomsat sets itself (logs go to RUN_DIR/logs/)

    >>> parse_sbatch_arg("--qos=long")
    ('qos', 'long')
    >>> parse_sbatch_arg("--exclusive")
    ('exclusive', None)
    """
    check_script_value("--sbatch-arg", text)
    match = _OPTION.fullmatch(text)
    if not match:
        raise UsageError(f"--sbatch-arg {text!r}: give one sbatch option as --name=value or "
                         "--name (e.g. --sbatch-arg=--qos=long)")
    name, value = match.group(1), match.group(2)
    if name in RESERVED_OPTIONS:
        raise UsageError(f"--sbatch-arg {text!r}: pomsat sets --{name} itself "
                         f"({RESERVED_OPTIONS[name]})")
    # sbatch (getopt_long) takes an unambiguous prefix for the whole name: --arr is --array
    meant = [option for option in RESERVED_OPTIONS if option.startswith(name)]
    if meant:
        raise UsageError(f"--sbatch-arg {text!r}: sbatch reads --{name} as an abbreviation of "
                         f"{' or '.join('--' + m for m in meant)}, which pomsat sets itself "
                         f"({RESERVED_OPTIONS[meant[0]]})")
    return name, value


def _quoted_option(option: tuple[str, str | None]) -> str:
    name, value = option
    return f"--{name}" if value is None else f"--{name}={shlex.quote(value)}"


def check_run_dir(path: str, option: str = "run folder") -> None:
    """Reject run folders SLURM cannot name safely: ``%`` is a filename pattern in ``--output``."""
    check_script_value(option, path)
    if "%" in path:
        raise UsageError(f"{option} {path!r}: SLURM log paths cannot contain '%'")


def _environment() -> jinja2.Environment:
    import jinja2  # noqa: PLC0415  (start-up: jinja2 takes ~0.03 s to import; only an sbatch script needs it, and pomsat task loads this module to read its index list)

    env = jinja2.Environment(undefined=jinja2.StrictUndefined, keep_trailing_newline=True,
                             autoescape=False)
    env.filters["q"] = lambda value: shlex.quote(str(value))
    env.filters["slurm_time"] = slurm_time
    return env


def render_sbatch(ctx: SbatchContext) -> str:
    """The text of one sbatch script for ``ctx`` (see the module docstring for the limits)."""
    check_run_dir(ctx.run_dir)
    for option, value in (("--job-name", ctx.job_name), ("interpreter", ctx.python),
                          ("--partition", ctx.partition), ("--account", ctx.account)):
        if value is not None:
            check_script_value(option, value)
    for text in ctx.extra:
        parse_sbatch_arg(text)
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
