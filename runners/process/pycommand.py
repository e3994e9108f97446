"""The command line of a pomsat Python child: never importing from the folder it starts in.

``python -m MODULE`` puts the current folder first on ``sys.path``, so a child started that way
from a folder holding a ``pomsat/`` (a clone's source tree) or a stray ``yaml.py`` imports those
instead of the installed package (``--certify`` once answered "No module named
'pomsat.compiler'" from a clone's root). Every Python child pomsat starts (the function calls of
:mod:`pomsat.runners.process.child`, the python-sat solver program, the SLURM element scripts) gets
its command line from :func:`python_argv`:

* Python 3.11 and later: ``python -P -m MODULE ARGS`` (``-P``, "safe path": no current folder,
  no script folder on ``sys.path``; ``PYTHONPATH`` and the user's site-packages still count, so a
  ``pip install --user`` pomsat is found);
* Python 3.10, which has no ``-P``: ``python -c CODE MODULE ARGS``, where ``CODE`` removes
  ``sys.path[0]`` (the current folder that ``-c`` puts there) and runs the module with
  :func:`runpy.run_module` as ``-m`` would. ``-I`` is not used: it would also drop ``PYTHONPATH``
  and the user's site-packages, where pomsat may be installed.

This module imports only the standard library (the child module imports it before anything else).
"""

from __future__ import annotations

import sys
from typing import Sequence

#: the code of the 3.10 command line: drop the current folder, then run argv[1] as ``-m`` would
SAFE_RUN_CODE = ("import runpy, sys; del sys.path[0]; module = sys.argv.pop(1); "
                 "runpy.run_module(module, run_name='__main__', alter_sys=True)")


def safe_path_flag(version: tuple[int, int] | None = None) -> bool:
    """Whether this Python (or ``version``) has the safe-path flag ``-P`` (3.11+).

    >>> safe_path_flag((3, 10)), safe_path_flag((3, 11)), safe_path_flag((3, 13))
    (False, True, True)
    """
    major, minor = version if version is not None else sys.version_info[:2]
    return (major, minor) >= (3, 11)


def python_argv(module: str, args: Sequence[str] = (), *, python: str | None = None,
                version: tuple[int, int] | None = None) -> list[str]:
    """``python -P -m module args`` (3.11+), or its 3.10 equivalent; ``python``: the interpreter.

    >>> python_argv("pomsat", ["task", "run", "0"], python="py", version=(3, 11))
    ['py', '-P', '-m', 'pomsat', 'task', 'run', '0']
    >>> python_argv("pomsat", ["task"], python="py", version=(3, 10))[3:]
    ['pomsat', 'task']
    """
    exe = python or sys.executable
    if safe_path_flag(version):
        return [exe, "-P", "-m", module, *args]
    return [exe, "-c", SAFE_RUN_CODE, module, *args]
