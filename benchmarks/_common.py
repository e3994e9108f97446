"""What the benchmark scripts share: medians, Markdown tables, provenance, and writing OUT.json + OUT.md.

Each script writes its raw figures and a table side by side (``--out results/FOLDER/NAME`` gives
``NAME.json`` and ``NAME.md``), stamped with the command that made them and the machine it ran on,
so that a figure in ``results/`` can be traced to a command and rerun. Scripts run as
``python benchmarks/NAME.py``, so they import this module as ``_common``.

>>> median_or_none([3.0, 1.0, 2.0]), median_or_none([1.0, None]), median_or_none([1.0, None], partial=True)
(2.0, None, 1.0)
>>> print("\\n".join(md_table(["a", "b"], [[1, "x"]], align="lr")))
| a | b |
|---|---:|
| 1 | x |
"""

from __future__ import annotations

import json
import os
import platform
import shlex
import statistics
import sys
import time
from pathlib import Path
from typing import Any, Iterable, Sequence


def median_or_none(values: Iterable[float | None], partial: bool = False) -> float | None:
    """The median of ``values``; None if any is None (a run that timed out or failed), or with
    ``partial`` of those that are not None; None if there are none."""
    values = list(values)
    present = [v for v in values if v is not None]
    if not present or (len(present) != len(values) and not partial):
        return None
    return statistics.median(present)


def command_line(script: str, argv: Sequence[str] | None = None) -> str:
    """``python benchmarks/SCRIPT ARGS`` as typed (arguments shell-quoted), for the record."""
    args = sys.argv[1:] if argv is None else list(argv)
    return " ".join(["python", f"benchmarks/{script}", *(shlex.quote(a) for a in args)])


def machine() -> str:
    """Host, architecture, cores and Python: where the figures were measured."""
    return f"{platform.node()} {platform.machine()} {os.cpu_count()} cores, Python {platform.python_version()}"


def provenance(script: str, argv: Sequence[str] | None = None, **extra: Any) -> dict[str, Any]:
    """The ``meta`` object of a benchmark's JSON: command, machine, date, load average, and ``extra``."""
    return {"command": command_line(script, argv), "machine": machine(), "date": time.strftime("%Y-%m-%d %H:%M:%S"),
            "load_average": os.getloadavg(), **extra}


def md_table(head: Sequence[str], rows: Iterable[Sequence[Any]], align: str = "") -> list[str]:
    """A Markdown table's lines; ``align``: one ``l`` or ``r`` per column (default: all left)."""
    rule = ["---:" if a == "r" else "---" for a in (align or "l" * len(head)).ljust(len(head), "l")]
    return [f"| {' | '.join(head)} |", f"|{'|'.join(rule)}|",
            *(f"| {' | '.join(str(c) for c in row)} |" for row in rows)]


def write_outputs(out: str | os.PathLike[str], data: Any, lines: Sequence[str], *, quiet: bool = False) -> Path:
    """Write ``OUT.json`` (``data``) and ``OUT.md`` (``lines``) beside each other (folders made)."""
    base = Path(out)
    base.parent.mkdir(parents=True, exist_ok=True)
    Path(f"{base}.json").write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    Path(f"{base}.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    if not quiet:
        print(f"wrote {base}.md and {base}.json")
    return base
