"""Two versions of pomsat side by side, for benchmarks that measure a baseline in the same run.

A git revision is checked out into a temporary worktree, and a folder with ``pomsat/`` laid out as
the installed package (``compiler/`` and ``runners/`` inside it) is put first on ``PYTHONPATH`` of
the measured child. Children must not run inside a checkout: ``python -c`` and ``-m`` put the
current folder first on ``sys.path`` (:data:`NEUTRAL_CWD`).
"""

from __future__ import annotations

import json
import os
import subprocess
import tempfile
from pathlib import Path
from contextlib import contextmanager
from typing import Callable, Iterator

ROOT = Path(__file__).resolve().parent.parent
NEUTRAL_CWD = tempfile.gettempdir()


def import_path(tree: Path, dest: Path) -> Path:
    """A folder that makes ``import pomsat`` load the code of checkout ``tree``."""
    pkg = dest / "pomsat"
    pkg.mkdir(parents=True)
    for part in ("compiler", "runners"):
        (pkg / part).symlink_to(tree / part)
    top = tree / "src" / "pomsat" if (tree / "src" / "pomsat").is_dir() else tree / "pomsat"  # before 5e4b831: pomsat/
    for item in top.iterdir():
        (pkg / item.name).symlink_to(item)
    return dest


def checkout(ref: str, dest: Path) -> Path:
    """A detached worktree of revision ``ref`` at ``dest`` (remove it with :func:`remove`)."""
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(dest), ref], check=True,
                   capture_output=True)
    return dest


def remove(dest: Path) -> None:
    subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(dest)], capture_output=True)


def env_for(path: Path) -> dict[str, str]:
    """The environment of a child that runs the code at ``path`` (from :func:`import_path`)."""
    return dict(os.environ, PYTHONPATH=str(path) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def interleaved(codes: list[tuple[str, Path]], reps: int, run: Callable[[dict[str, str]], dict],
                tag: str = "") -> dict[str, list[dict]]:
    """``reps`` results of ``run(env)`` per version (label, :func:`import_path` folder), the
    versions taking turns so that they share the machine's load; each result is printed."""
    runs: dict[str, list[dict]] = {label: [] for label, _ in codes}
    for _ in range(reps):
        for label, path in codes:
            result = run(env_for(path))
            runs[label].append(result)
            print(tag, label, json.dumps(result), flush=True)
    return runs


def short_sha(ref: str) -> str:
    return subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", ref], capture_output=True, text=True,
                          check=True).stdout.strip()


@contextmanager
def versions(tmp: Path, baseline: str | None) -> Iterator[list[tuple[str, Path]]]:
    """[(label, import folder)]: revision ``baseline`` (if given; labelled with its commit) first,
    then this checkout; the baseline's worktree is removed afterwards."""
    codes = [("this checkout", import_path(ROOT, tmp / "this-path"))]
    tree = None
    try:
        if baseline:
            tree = checkout(baseline, tmp / "baseline")
            codes.insert(0, (f"baseline {short_sha(baseline)}", import_path(tree, tmp / "baseline-path")))
        yield codes
    finally:
        if tree is not None:
            remove(tree)
