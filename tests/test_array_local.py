"""The SLURM commands without a scheduler: ``pomsat array --dry-run``, ``pomsat task`` exit codes
and duplicate protection, and the done/failed/missing classification of ``pomsat collect``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pomsat.runners.experiments.rundir import RunDir
from pomsat.runners.experiments.runstate import classify, log_error

REPO = Path(__file__).resolve().parent.parent


def pomsat(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pomsat", *args], capture_output=True,
                          text=True, timeout=120, cwd=REPO, env=env)


def no_slurm_env(tmp_path: Path) -> dict[str, str]:
    """PATH without any SLURM client, so squeue/sbatch/scontrol are 'not installed'."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir(exist_ok=True)
    for tool in ("kissat", "minisat"):
        for folder in os.environ.get("PATH", "").split(os.pathsep):
            if (Path(folder) / tool).exists():
                (bin_dir / tool).symlink_to(Path(folder) / tool)
                break
    return dict(os.environ, PATH=str(bin_dir))


@pytest.fixture
def suite(tmp_path: Path) -> Path:
    path = tmp_path / "small.yaml"
    path.write_text(
        "name: small\nlimits: {time_s: 20, mem_mb: 512}\n"
        f"instances:\n  - {REPO}/examples/paper-m1.yaml\n  - {REPO}/examples/paper-m2.yaml\n"
        "configurations:\n  - {name: kl, solver: kissat, encoding: layered}\n"
        "  - {name: kp, solver: kissat, encoding: paper}\n")
    return path


def test_dry_run_writes_the_run_folder(tmp_path: Path, suite: Path) -> None:
    run_dir = tmp_path / "a run"
    done = pomsat("array", str(suite), "--out", str(run_dir), "--dry-run", "--max-parallel", "3",
                  "--partition", "short", env=no_slurm_env(tmp_path))
    assert done.returncode == 0, done.stderr
    for name in ("manifest.jsonl", "suite.yaml", "job_0.sbatch", "array.json"):
        assert (run_dir / name).is_file(), name
    assert (run_dir / "logs").is_dir() and (run_dir / "records").is_dir()
    assert not (run_dir / "jobs.json").exists()  # nothing was submitted
    lines = [json.loads(l) for l in (run_dir / "manifest.jsonl").read_text().splitlines()]
    assert [l["index"] for l in lines] == [0, 1, 2, 3]
    assert lines[0]["id"] == "paper-m1__kl__r1" and lines[0]["limits"]["time_s"] == 20
    script = (run_dir / "job_0.sbatch").read_text()
    assert "#SBATCH --array=0-3%3\n" in script and "#SBATCH --partition=short\n" in script
    assert "#SBATCH --time=0-00:06:00\n" in script and "#SBATCH --mem=1152M\n" in script
    assert (run_dir / "suite.yaml").read_text() == suite.read_text()

    again = pomsat("array", str(suite), "--out", str(run_dir), "--dry-run")
    assert again.returncode == 2 and "--resubmit" in again.stderr


def test_array_without_sbatch_is_a_usage_error(tmp_path: Path, suite: Path) -> None:
    done = pomsat("array", str(suite), "--out", str(tmp_path / "r"), env=no_slurm_env(tmp_path))
    assert done.returncode == 2 and "sbatch not found" in done.stderr
    assert not (tmp_path / "r").exists()


def test_task_runs_one_manifest_line_once(tmp_path: Path, suite: Path) -> None:
    run_dir = tmp_path / "run"
    env = no_slurm_env(tmp_path)
    assert pomsat("array", str(suite), "--out", str(run_dir), "--dry-run", env=env).returncode == 0
    # index 2 is paper-m2: no strategy (the solver's UNSAT, or preprocessing): still exit 0
    done = pomsat("task", str(run_dir), "2", env=env)
    assert done.returncode == 0, done.stderr
    record_file = run_dir / "records" / "paper-m2__kl__r1.json"
    record = json.loads(record_file.read_text())
    assert record["task"] == "paper-m2__kl__r1" and record["answer"] == "no-strategy"
    before = record_file.read_bytes()
    twice = pomsat("task", str(run_dir), "2", env=env)
    assert twice.returncode == 0 and "exists already" in twice.stdout
    assert record_file.read_bytes() == before
    assert sorted(p.name for p in (run_dir / "records").iterdir() if not p.name.startswith(".")) == ["paper-m2__kl__r1.json"]

    for bad in ("4", "-1", "x"):
        out = pomsat("task", str(run_dir), bad, env=env)
        assert out.returncode == 2 and out.stderr.startswith("pomsat: error:"), (bad, out.stderr)
    out = pomsat("task", str(tmp_path), "0", env=env)
    assert out.returncode == 2 and "not a run folder" in out.stderr


def test_collect_classifies_and_merges(tmp_path: Path, suite: Path) -> None:
    run_path = tmp_path / "run"
    env = no_slurm_env(tmp_path)
    assert pomsat("array", str(suite), "--out", str(run_path), "--dry-run", env=env).returncode == 0
    assert pomsat("task", str(run_path), "0", env=env).returncode == 0
    run_dir = RunDir.at(run_path)
    run_dir.append_job({"job_id": "77", "offset": 0, "indices": [0, 1, 2], "script": "job_0.sbatch"})
    (run_path / "logs" / "77_1.err").write_text("Traceback (most recent call last):\n  boom\n")
    (run_path / "logs" / "77_2.err").write_text(
        "slurmstepd-n1: error: *** JOB 79 ON n1 CANCELLED AT 2026-01-01T00:00:00 ***\n")
    tasks = run_dir.read_manifest()
    states = classify(run_dir, tasks, queue={})
    assert [s.state for s in states] == ["done", "failed", "missing", "missing"]
    assert states[2].reason == "cancelled" and states[3].reason == "never submitted"
    queued = classify(run_dir, tasks, queue={("77", 1): "R", ("77", 2): "PD", ("78", 3): "R"})
    assert [s.state for s in queued] == ["done", "running", "pending", "missing"]

    results = tmp_path / "results"
    out = pomsat("collect", str(run_path), "--results", str(results), "--json", env=env)
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["counts"] == {"done": 1, "running": 0, "pending": 0, "failed": 1, "missing": 2}
    assert summary["squeue"] is False
    merged = results / "small" / "records" / "paper-m1__kl__r1.json"
    assert json.loads(merged.read_text()) == json.loads(
        (run_path / "records" / "paper-m1__kl__r1.json").read_text())
    assert (results / "small" / "records.jsonl").is_file()

    # a different record already in results/ is a conflict and stays as it was
    other = json.loads(merged.read_text())
    other["status"] = "UNKNOWN"
    merged.write_text(json.dumps(other))
    out = pomsat("collect", str(run_path), "--results", str(results), env=env)
    assert out.returncode == 0 and "1 conflicts" in out.stdout and "conflict:" in out.stderr
    assert json.loads(merged.read_text())["status"] == "UNKNOWN"

    # results in the older flat layout: the record there counts, no second one is written
    old = tmp_path / "old-results"
    flat = old / "small" / "paper-m1__kl__r1.json"
    flat.parent.mkdir(parents=True)
    flat.write_text((run_path / "records" / "paper-m1__kl__r1.json").read_text())
    out = pomsat("collect", str(run_path), "--results", str(old), "--json", env=env)
    assert out.returncode == 0, out.stderr
    assert not (old / "small" / "records" / "paper-m1__kl__r1.json").exists()
    assert json.loads(out.stdout)["merged"] == {"folder": str(old / "small"), "added": 0, "already_present": 1,
                                               "conflicts": []}


def test_log_error_lines() -> None:
    assert log_error("pomsat: interrupted\n") is None
    assert log_error("slurmstepd: error: *** JOB 5 ON n CANCELLED AT 2026-01-01T00:00:00 ***") is None
    assert log_error("slurmstepd: error: *** JOB 5 ON n CANCELLED AT 2026-01-01T00:00:00 "
                     "DUE TO TIME LIMIT ***") is not None
    assert log_error("slurmstepd: error: Detected 1 oom-kill event(s) in StepId=5.batch") is not None
    assert log_error("pomsat: error: no task 9") == "pomsat: error: no task 9"
