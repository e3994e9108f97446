"""Call a Python function in a child process under the executor's limits.

Work that may run away (the belief-support algorithm is exponential) runs in a child so that a
task's time and memory limits hold for it exactly as for a solver binary: the child is started,
measured and killed by :func:`pomsat.runners.process.executor.execute`. The call goes by file, not by
printed output: the parent writes ``call.json`` (the function's ``module:name`` and its keyword
arguments, plain JSON data) and the child, ``python -P -m pomsat.runners.process.child call.json``
(:mod:`~pomsat.runners.process.pycommand`: never the current folder's modules), imports the
function, calls it and writes its return value (plain JSON data) to ``value.json``. A
:class:`~pomsat.compiler.errors.PomsatError` in the child becomes :attr:`ChildCall.error` (exit 2).

This module imports only the standard library at the top, so starting a child costs little more
than the function's own imports.
"""

from __future__ import annotations

import importlib
import json
import sys
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Mapping, Sequence

if TYPE_CHECKING:
    from pomsat.runners.process.executor import Cancel, Limits, ProcessOutcome


@dataclass
class ChildCall:
    """A finished child call: the process outcome, and the value or the error it reported."""

    outcome: "ProcessOutcome"
    value: Any = None
    error: str | None = None

    @property
    def returned(self) -> bool:
        """The function returned (no limit, no signal, no error)."""
        out = self.outcome
        return out.limit is None and out.signal is None and out.returncode == 0 and self.error is None


def function_name(function: Callable[..., Any]) -> str:
    """``module:qualname`` of a module-level function (what the child imports).

    >>> function_name(function_name)
    'pomsat.runners.process.child:function_name'
    """
    name = f"{function.__module__}:{function.__qualname__}"
    if "<" in name or function.__module__ == "__main__":
        raise ValueError(f"{name}: only a module-level function of an importable module can run in a child")
    return name


def call_in_child(function: Callable[..., Any], kwargs: Mapping[str, Any], limits: "Limits", workdir: Path,
                  name: str = "child", cancel: "Cancel | None" = None) -> ChildCall:
    """Run ``function(**kwargs)`` in a child process under ``limits``; files in ``workdir``.

    ``cancel``: a token another thread may use to kill the child (the executor's ``Cancelled``).
    """
    from pomsat.runners.process.executor import execute  # noqa: PLC0415 - the standard library alone at the top
    from pomsat.runners.process.pycommand import python_argv  # noqa: PLC0415 - -P: never the current folder's modules

    workdir.mkdir(parents=True, exist_ok=True)
    call_file, value_file = workdir / f"{name}-call.json", workdir / f"{name}-value.json"
    if value_file.exists():
        value_file.unlink()
    call_file.write_text(json.dumps({"function": function_name(function), "kwargs": dict(kwargs),
                                     "value": str(value_file)}))
    # the value file may be larger than the output limit: only stdout and stderr count (sampled)
    outcome = execute(python_argv("pomsat.runners.process.child", [str(call_file)]), replace(limits, cap_files=False),
                      workdir, name=name, cancel=cancel)
    result = ChildCall(outcome)
    if outcome.limit is None and outcome.signal is None:
        try:
            reply = json.loads(value_file.read_text())
        except FileNotFoundError:
            result.error = _last_line(outcome.stderr_text()) or f"exit code {outcome.returncode}, no value written"
        except json.JSONDecodeError as exc:
            result.error = f"unreadable value file {value_file}: {exc}"
        else:
            result.value, result.error = reply.get("value"), reply.get("error")
    return result


def _last_line(text: str) -> str:
    lines = text.strip().splitlines()
    return lines[-1] if lines else ""


def _write(path: str, data: Mapping[str, Any]) -> None:
    from pomsat.compiler.files import write_atomic  # noqa: PLC0415 - the standard library alone at the top

    write_atomic(path, json.dumps(data), make_parents=False)  # the parent polls for it: whole or absent


def main(argv: Sequence[str] | None = None) -> int:
    """The child's side: ``python -m pomsat.runners.process.child CALL.json``."""
    from pomsat.compiler.errors import PomsatError  # noqa: PLC0415 - the standard library alone at the top

    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 1:
        print("usage: python -m pomsat.runners.process.child CALL.json", file=sys.stderr)
        return 2
    with open(args[0], encoding="utf-8") as fh:
        call = json.load(fh)
    module, _, qualname = call["function"].partition(":")
    function: Any = importlib.import_module(module)
    for part in qualname.split("."):
        function = getattr(function, part)
    try:
        value = function(**call["kwargs"])
    except PomsatError as exc:
        _write(call["value"], {"error": str(exc)})
        return 2
    _write(call["value"], {"value": value})
    return 0


if __name__ == "__main__":
    sys.exit(main())
