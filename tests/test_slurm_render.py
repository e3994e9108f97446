"""sbatch rendering without a scheduler: golden file, MaxArraySize splitting, time/mem headroom,
and parsing of scontrol/sbatch/squeue output."""

from __future__ import annotations

import os
import shlex
import subprocess
from pathlib import Path

import pytest

from pomsat.compiler.errors import UsageError
from pomsat.runners.slurm import (DEFAULT_MAX_ARRAY_SIZE, ArrayPart, SbatchContext, compress_indices,
                           job_limits, parse_max_array_size, parse_sbatch_parsable, parse_squeue,
                           render_sbatch, sanitize_job_name, slurm_time, split_indices)

GOLDEN = Path(__file__).resolve().parent / "golden" / "job.sbatch"


def golden_context() -> SbatchContext:
    time_s, mem_mb = job_limits([{"time_s": 60, "mem_mb": 1024}, {"time_s": 30, "mem_mb": 2048}])
    return SbatchContext(
        run_dir="/scratch/pomsat runs/paper m1", python="/opt/py env/bin/python3",
        job_name="pomsat-paper", part=1, array=ArrayPart(1001, tuple(range(0, 20))),
        max_parallel=2, time_s=time_s, mem_mb=mem_mb, partition="short", account="proj-42")


def test_golden_file() -> None:
    assert render_sbatch(golden_context()) == GOLDEN.read_text()


def test_rendered_script_is_valid_bash_and_quotes_paths(tmp_path: Path) -> None:
    text = render_sbatch(golden_context())
    script = tmp_path / "job.sbatch"
    script.write_text(text)
    assert subprocess.run(["bash", "-n", str(script)]).returncode == 0
    directives = [line for line in text.splitlines() if line.startswith("#SBATCH")]
    options = dict(shlex.split(line[len("#SBATCH "):])[0].split("=", 1) for line in directives)
    assert options["--output"] == "/scratch/pomsat runs/paper m1/logs/%A_%a.out"
    assert options["--error"] == "/scratch/pomsat runs/paper m1/logs/%A_%a.err"
    assert options["--array"] == "0-19%2"
    assert options["--cpus-per-task"] == "1"
    assert options["--partition"] == "short" and options["--account"] == "proj-42"
    exec_line = text.strip().splitlines()[-1]
    argv = shlex.split(exec_line)
    assert argv[:6] == ["exec", "/opt/py env/bin/python3", "-m", "pomsat", "task",
                        "/scratch/pomsat runs/paper m1"]
    assert argv[6] == "$((SLURM_ARRAY_TASK_ID + 1001))"


def test_script_body_computes_the_manifest_index(tmp_path: Path) -> None:
    """Run the rendered body with a fake interpreter: the index is array id + offset."""
    fake = tmp_path / "fake python"
    fake.write_text('#!/bin/sh\nprintf "%s|" "$@"\n')
    fake.chmod(0o755)
    ctx = SbatchContext(run_dir=str(tmp_path / "run 'x'"), python=str(fake), job_name="j",
                        part=0, array=ArrayPart(2002, (5,)))
    script = tmp_path / "job.sbatch"
    script.write_text(render_sbatch(ctx))
    done = subprocess.run(["bash", str(script)], capture_output=True, text=True,
                          env=dict(os.environ, SLURM_ARRAY_TASK_ID="5"))
    assert done.returncode == 0, done.stderr
    assert done.stdout.split("|")[:5] == ["-m", "pomsat", "task", str(tmp_path / "run 'x'"),
                                          "2007"]


def test_optional_directives_are_left_out() -> None:
    text = render_sbatch(SbatchContext(run_dir="/r", python="/p", job_name="j", part=0,
                                       array=ArrayPart(0, (3, 7, 8, 9))))
    assert "#SBATCH --array=3,7-9\n" in text
    for absent in ("--time", "--mem", "--partition", "--account"):
        assert absent not in text


def test_run_dir_with_percent_is_refused() -> None:
    with pytest.raises(UsageError, match="%"):
        render_sbatch(SbatchContext(run_dir="/r/100%", python="/p", job_name="j", part=0,
                                    array=ArrayPart(0, (0,))))


def test_headroom_rule() -> None:
    # --time: max time_s * 1.25 + 300 s, up to a whole minute; --mem: max mem_mb * 1.25 + 512
    assert job_limits([{"time_s": 60, "mem_mb": 1000}]) == (420, 1762)
    assert job_limits([{"time_s": 10, "mem_mb": 256}, {"time_s": 1000, "mem_mb": 100}]) \
        == (1560, 832)
    assert job_limits([{"time_s": None, "mem_mb": None}]) == (None, None)
    time_s, mem_mb = job_limits([{"time_s": 1800, "mem_mb": 8192}])
    assert time_s is not None and time_s >= 1800 + 300 and time_s % 60 == 0
    assert mem_mb is not None and mem_mb >= 8192 + 512


def test_slurm_time_format() -> None:
    assert slurm_time(420) == "0-00:07:00"
    assert slurm_time(90061) == "1-01:01:01"
    assert slurm_time(0.2) == "0-00:00:01"
    with pytest.raises(UsageError):
        slurm_time(0)


def test_split_by_max_array_size() -> None:
    parts = split_indices(range(2500), DEFAULT_MAX_ARRAY_SIZE)
    assert [(p.offset, p.indices[0], p.indices[-1], len(p.indices)) for p in parts] == \
        [(0, 0, 1000, 1001), (1001, 0, 1000, 1001), (2002, 0, 497, 498)]
    assert [i for p in parts for i in p.manifest_indices] == list(range(2500))
    assert all(max(p.indices) < DEFAULT_MAX_ARRAY_SIZE for p in parts)


def test_split_explicit_indices_for_resubmission() -> None:
    parts = split_indices([9, 3, 7, 1005, 3], 1001)
    assert parts == [ArrayPart(0, (3, 7, 9)), ArrayPart(1001, (4,))]
    assert compress_indices(parts[0].indices) == "3,7,9"
    assert split_indices(range(5), 2) == [ArrayPart(0, (0, 1)), ArrayPart(2, (0, 1)),
                                          ArrayPart(4, (0,))]


def test_compress_indices() -> None:
    assert compress_indices(range(20)) == "0-19"
    assert compress_indices([12, 3, 7, 8, 9]) == "3,7-9,12"
    with pytest.raises(UsageError):
        compress_indices([])


def test_parse_scheduler_output() -> None:
    config = "Configuration data as of x\nMaxArraySize            = 40001\nMaxJobCount = 10000\n"
    assert parse_max_array_size(config) == 40001
    assert parse_max_array_size("nothing here") is None
    assert parse_sbatch_parsable("4711\n") == "4711"
    assert parse_sbatch_parsable("4711;cluster-a\n") == "4711"
    with pytest.raises(UsageError):
        parse_sbatch_parsable("sbatch: error: nope")
    states = parse_squeue("12_[3-5,9%2] PD\n12_1 R\n13 R\n14_[0-6:3] PD\n")
    assert states == {("12", 3): "PD", ("12", 4): "PD", ("12", 5): "PD", ("12", 9): "PD",
                      ("12", 1): "R", ("14", 0): "PD", ("14", 3): "PD", ("14", 6): "PD"}


def test_job_name_is_sanitized() -> None:
    assert sanitize_job_name("pomsat-paper m1/x") == "pomsat-paper_m1_x"
    assert sanitize_job_name("!!!") == "pomsat"
