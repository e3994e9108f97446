"""A task runs once however it is started, and a bad file among the records does not stop a bench.

``pomsat task`` takes the same per-task claim as ``pomsat bench`` (two array elements given the
same task run its solver once); a truncated or non-UTF-8 file in ``records/`` is warned about,
left out of ``records.jsonl``, and its task runs again. The solver is a fake that hangs until its
2 s limit (``tests/fake_solvers/hang.py``).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import yaml

from pomsat.runners.experiments.records import claim, load_records

from fakes import FAKES, new_marker, survivors

PY = sys.executable
REPO = Path(__file__).resolve().parent.parent
TASK = "paper-m1__fake__r1"


def _setup(tmp_path: Path, marker: str, tasks: int = 1) -> tuple[Path, dict[str, str]]:
    registry = tmp_path / "fake-solvers.yaml"
    registry.write_text(yaml.safe_dump({"solvers": {"kissat": {
        "binary": PY, "args": [str(FAKES / "hang.py"), "{cnf}", "--marker", marker], "convention": "competition",
        "version_args": ["-c", "print('fake 1.0')"]}}}))
    suite = {"name": "claims", "limits": {"time_s": 2, "mem_mb": 1024}, "repetitions": tasks,
             "instances": [{"model": str(REPO / "examples" / "paper-m1.yaml"), "expected": "winning"}],
             "configurations": [{"name": "fake", "solver": "kissat", "encoding": "layered"}]}
    path = tmp_path / "claims.yaml"
    path.write_text(yaml.safe_dump(suite))
    env = {**os.environ, "POMSAT_SOLVERS": str(registry), "PYTHONPATH": str(REPO)}
    return path, env


def test_pomsat_task_leaves_a_claimed_task_alone(tmp_path: Path) -> None:
    marker = new_marker()
    suite, env = _setup(tmp_path, marker)
    run_dir = tmp_path / "run"
    made = subprocess.run([PY, "-m", "pomsat", "array", str(suite), "--out", str(run_dir), "--dry-run"],
                          capture_output=True, text=True, env=env, timeout=120)
    assert made.returncode == 0, made.stderr
    record = run_dir / "records" / f"{TASK}.json"
    with claim(record) as mine:  # another element is running the task
        assert mine
        out = subprocess.run([PY, "-m", "pomsat", "task", str(run_dir), "0"], capture_output=True, text=True,
                             env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "holds the task's claim" in out.stdout, out.stdout
    assert not record.exists()
    assert survivors(marker) == []
    again = subprocess.run([PY, "-m", "pomsat", "task", str(run_dir), "0"], capture_output=True, text=True,
                           env=env, timeout=120)  # the claim released: it runs now
    assert again.returncode == 0, again.stderr
    assert json.loads(record.read_text())["status"] == "TIMEOUT"


def test_a_truncated_or_non_utf8_record_is_skipped_and_its_task_run_again(tmp_path: Path) -> None:
    marker = new_marker()
    suite, env = _setup(tmp_path, marker)
    results = tmp_path / "results"
    records = results / "claims" / "records"
    records.mkdir(parents=True)
    (records / f"{TASK}.json").write_text('{"a":')
    (records / "stray.json").write_bytes(b'{"task": "\xe9"}')
    out = subprocess.run([PY, "-m", "pomsat", "bench", str(suite), "--jobs", "1", "--results", str(results), "-q"],
                         capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "the task will run again" in out.stderr
    assert "stray.json" in out.stderr and "left out" in out.stderr  # said once, like the other
    assert out.stderr.count(f"{TASK}.json") == 1, out.stderr
    assert json.loads((records / f"{TASK}.json").read_text())["status"] == "TIMEOUT"
    lines = (results / "claims" / "records.jsonl").read_text().splitlines()
    assert [json.loads(line)["task"] for line in lines] == [TASK]


def test_load_records_still_refuses_an_unreadable_file_by_default(tmp_path: Path) -> None:
    (tmp_path / "bad.json").write_text('{"a":')
    try:
        load_records(tmp_path)
    except Exception as exc:  # noqa: BLE001 - the kind is checked below
        assert "not a valid record" in str(exc)
    else:
        raise AssertionError("an unreadable record file was accepted")
    assert load_records(tmp_path, warn=lambda message: None, skip_unreadable=True) == []
