"""Test helpers for solver runs: fake-solver registry entries, CNF generators, process leak checks.

The fake solvers live in ``tests/fake_solvers/``; a test puts them in a user registry file written
under ``tmp_path`` (which is also how a user adds a solver: a YAML edit, no code).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import uuid
from pathlib import Path
from typing import Any, Iterable, Sequence

import psutil
import yaml

FAKES = Path(__file__).parent / "fake_solvers"


def new_marker() -> str:
    return f"pomsat-fake-{uuid.uuid4().hex[:12]}"


def fake_entry(script: str, marker: str, *extra: str, convention: str = "competition",
               soft_signal: str | None = None) -> dict[str, Any]:
    """A registry entry running ``tests/fake_solvers/SCRIPT`` with this interpreter."""
    entry: dict[str, Any] = {
        "binary": sys.executable,
        "args": [str(FAKES / script), "{cnf}", "--marker", marker, *extra],
        "convention": convention,
    }
    if soft_signal:
        entry["soft_signal"] = soft_signal
    return entry


def write_registry(path: Path, entries: dict[str, dict[str, Any]]) -> Path:
    path.write_text(yaml.safe_dump({"solvers": entries}, sort_keys=False))
    return path


def survivors(marker: str) -> list[psutil.Process]:
    """Live (non-zombie) processes whose command line contains ``marker``."""
    found = []
    for proc in psutil.process_iter(["cmdline", "status"]):
        try:
            if proc.info["status"] == psutil.STATUS_ZOMBIE:
                continue
            if any(marker in part for part in proc.info["cmdline"] or ()):
                found.append(proc)
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
    return found


def kill_survivors(marker: str) -> None:
    """Kill what a test left running (its clean-up, after the assertions)."""
    for proc in survivors(marker):
        try:
            proc.kill()
        except psutil.Error:
            pass


def write_cnf(path: Path, nvars: int, clauses: Iterable[Sequence[int]]) -> Path:
    clauses = [list(c) for c in clauses]
    lines = [f"p cnf {nvars} {len(clauses)}"] + [" ".join(map(str, c + [0])) for c in clauses]
    path.write_text("\n".join(lines) + "\n")
    return path


def pigeonhole(pigeons: int, holes: int) -> tuple[int, list[list[int]]]:
    """Pigeons into holes, one per hole: UNSAT iff pigeons > holes. Variable p*holes+h+1."""
    var = lambda p, h: p * holes + h + 1  # noqa: E731
    clauses = [[var(p, h) for h in range(holes)] for p in range(pigeons)]
    for h in range(holes):
        for p in range(pigeons):
            for q in range(p + 1, pigeons):
                clauses.append([-var(p, h), -var(q, h)])
    return pigeons * holes, clauses


def small_sat() -> tuple[int, list[list[int]]]:
    """A satisfiable 4-variable formula that the all-false assignment falsifies."""
    return 4, [[1, 2], [-1, 3], [-2, -3, 4], [2, 4], [-4, 1, 3]]


REPO = Path(__file__).resolve().parent.parent


def wait_for(predicate, timeout: float, what: str) -> None:  # type: ignore[no-untyped-def]
    """Poll ``predicate`` until it holds; AssertionError naming ``what`` after ``timeout`` s."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(0.01)
    raise AssertionError(f"timed out waiting for {what}")


def run_env(tmp_path: Path, **extra: str) -> dict[str, str]:
    """The environment of a pomsat subprocess: its own TMPDIR, this checkout, no user registry."""
    tmp = tmp_path / "tmp"
    tmp.mkdir(exist_ok=True)
    env = {**os.environ, "TMPDIR": str(tmp), "PYTHONPATH": str(REPO)}
    env.pop("POMSAT_SOLVERS", None)
    env.update(extra)
    return env


def bench_records(suite: Path, results: Path, jobs: int, timeout: float, cwd: Path) -> list[dict[str, Any]]:
    """Run ``pomsat bench SUITE`` (it must exit 0) and return its records, in file-name order."""
    proc = subprocess.run([sys.executable, "-m", "pomsat", "bench", str(suite), "--jobs", str(jobs),
                           "--results", str(results)], capture_output=True, text=True, timeout=timeout, cwd=cwd)
    assert proc.returncode == 0, proc.stderr[-3000:]
    name = yaml.safe_load(suite.read_text())["name"]
    return [json.loads(p.read_text()) for p in sorted((results / name / "records").glob("*.json"))]


def big_drn(path: Path, states: int, half: str = "0.5") -> Path:
    """A valid DRN chain of ``states`` states plus a goal, each going on or to the goal with
    probability ``half`` (written as given: ``0.5`` or ``1/2``); a few MB, slow and large to load."""
    lines = ["@type: POMDP", "@parameters", "", "@reward_models", "", "@nr_states", str(states + 1),
             "@nr_choices", str(states + 1), "@model"]
    for i in range(states):
        lines += [f"state {i} {{0}}" + (" init" if i == 0 else ""), "\taction go",
                  f"\t\t{(i + 1) % states} : {half}", f"\t\t{states} : {half}"]
    lines += [f"state {states} {{1}} goal", "\taction go", f"\t\t{states} : 1"]
    path.write_text("\n".join(lines) + "\n")
    return path
