"""sbatch rendering without a scheduler: golden file, MaxArraySize splitting, time/mem headroom,
and parsing of scontrol/sbatch/squeue output."""

from __future__ import annotations

import os
import shlex
import subprocess
from pathlib import Path

import pytest

from pomsat.compiler.errors import UsageError
from pomsat.runners.process.pycommand import python_argv
from pomsat.runners.experiments.slurm.render import (DEFAULT_MAX_ARRAY_SIZE, ArrayPart, SbatchContext, compress_indices,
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
    task = python_argv("pomsat", ["task"], python="/opt/py env/bin/python3")  # -P: not the job folder's modules
    assert argv[:len(task) + 2] == ["exec", *task, "/scratch/pomsat runs/paper m1"]
    assert argv[len(task) + 2] == "$((SLURM_ARRAY_TASK_ID + 1001))"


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
    task = python_argv("pomsat", ["task"], python=str(fake))[1:]
    assert done.stdout.split("|")[:len(task) + 2] == [*task, str(tmp_path / "run 'x'"), "2007"]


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


# ---- user strings cannot add lines; packed elements; passed-through options -----------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from pomsat.runners.experiments.slurm.render import (RESERVED_OPTIONS, check_script_value, pack_indices,  # noqa: E402
                                  packed_limits, parse_index_list, parse_sbatch_arg)

GOLDEN_PACKED = Path(__file__).resolve().parent / "golden" / "job_packed.sbatch"
#: characters that end a line for bash, for sbatch's directive parser or for a text reader
LINE_BREAKERS = ("\n", "\r", "\x0b", "\x0c", "\x00", "\x1b", "\x85", "\u2028", "\u2029",
                 "\u202e", "\xad")


def packed_context() -> SbatchContext:
    tasks = {i: {"time_s": 60, "mem_mb": 1024 if i % 2 else 2048} for i in range(11)}
    part = pack_indices([0, 1, 2, 3, 4, 5, 6, 7, 9, 10], 3, DEFAULT_MAX_ARRAY_SIZE)[0]
    time_s, mem_mb = packed_limits([tasks[i] for i in element] for element in part.elements)
    return SbatchContext(
        run_dir="/scratch/pomsat runs/paper m1", python="/opt/py env/bin/python3",
        job_name="pomsat-paper", part=2, array=part, max_parallel=4, time_s=time_s,
        mem_mb=mem_mb, partition="short", account="proj-42",
        extra=("--qos=long", "--exclusive", "--comment=two words #not a comment"))


def test_golden_file_packed() -> None:
    assert render_sbatch(packed_context()) == GOLDEN_PACKED.read_text()


def test_packed_script_runs_each_elements_list(tmp_path: Path) -> None:
    fake = tmp_path / "fake python"
    fake.write_text('#!/bin/sh\nprintf "%s|" "$@"\n')
    fake.chmod(0o755)
    ctx = SbatchContext(run_dir=str(tmp_path / "run"), python=str(fake), job_name="j", part=0,
                        array=pack_indices(list(range(5, 30)), 4, 1000)[0])
    script = tmp_path / "job.sbatch"
    script.write_text(render_sbatch(ctx))
    seen = []
    for element in range(7):
        done = subprocess.run(["bash", str(script)], capture_output=True, text=True,
                              env=dict(os.environ, SLURM_ARRAY_TASK_ID=str(element)))
        assert done.returncode == 0, done.stderr
        seen.append(done.stdout.split("|")[len(python_argv("pomsat", ["task"], python=str(fake)))])
    assert seen == ["5-8", "9-12", "13-16", "17-20", "21-24", "25-28", "29"]
    assert [i for spec in seen for i in parse_index_list(spec)] == list(range(5, 30))


def test_packed_limits_sum_times_and_take_the_largest_memory() -> None:
    ctx = packed_context()
    # elements (0,1,2) (3,4,5) (6,7,9) (10,): 3 x 60 s x 1.25 + 300 s = 525 s -> 540 s
    assert ctx.array.element_specs == ("0-2", "3-5", "6-7,9", "10")
    assert (ctx.time_s, ctx.mem_mb) == (540, 3072)
    assert ctx.array_spec == "0-3%4"
    assert pack_indices(range(7), 2, 3) == [
        ArrayPart(0, (0, 1, 2), ((0, 1), (2, 3), (4, 5))), ArrayPart(0, (0,), ((6,),))]
    with pytest.raises(UsageError):
        pack_indices(range(3), 0, 10)


@pytest.mark.parametrize("field", ["run_dir", "python", "job_name", "partition", "account"])
@pytest.mark.parametrize("breaker", LINE_BREAKERS)
def test_control_characters_are_refused_everywhere(field: str, breaker: str) -> None:
    values = {"run_dir": "/r", "python": "/p", "job_name": "j", "partition": "short",
              "account": "a"}
    values[field] = f"gpu{breaker}touch x #"
    with pytest.raises(UsageError, match="control character"):
        render_sbatch(SbatchContext(part=0, array=ArrayPart(0, (0,)), **values))


@pytest.mark.parametrize("breaker", LINE_BREAKERS)
def test_control_characters_in_passed_through_options_are_refused(breaker: str) -> None:
    with pytest.raises(UsageError, match="control character"):
        render_sbatch(SbatchContext(run_dir="/r", python="/p", job_name="j", part=0,
                                    array=ArrayPart(0, (0,)), extra=(f"--qos=a{breaker}b",)))


SAFE_TEXT = st.text(st.characters(blacklist_categories=("Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp")),
                    min_size=1,
                    max_size=30)


@settings(max_examples=200, deadline=None)
@given(partition=SAFE_TEXT, account=SAFE_TEXT, comment=SAFE_TEXT)
def test_any_other_value_stays_one_quoted_directive(partition: str, account: str,
                                                    comment: str) -> None:
    ctx = SbatchContext(run_dir="/r", python="/p", job_name="j", part=0,
                        array=ArrayPart(0, (0, 1)), partition=partition, account=account,
                        extra=(f"--comment={comment}",))
    lines = render_sbatch(ctx).splitlines()
    baseline = render_sbatch(SbatchContext(run_dir="/r", python="/p", job_name="j", part=0,
                                           array=ArrayPart(0, (0, 1)), partition="p",
                                           account="a", extra=("--comment=c",))).splitlines()
    assert len(lines) == len(baseline)
    assert [l for l in lines if not l.startswith("#")] == [l for l in baseline
                                                           if not l.startswith("#")]
    directives = {}
    for line in lines:
        if line.startswith("#SBATCH "):
            words = shlex.split(line[len("#SBATCH "):])
            assert len(words) == 1, line
            name, _, value = words[0].partition("=")
            directives[name] = value
    assert (directives["--partition"], directives["--account"], directives["--comment"]) \
        == (partition, account, comment)


def test_check_script_value() -> None:
    assert check_script_value("--partition", "gpu short") == "gpu short"
    with pytest.raises(UsageError, match=r"--partition 'gpu\\ntouch x #': control character"):
        check_script_value("--partition", "gpu\ntouch x #")


@pytest.mark.parametrize("text, parsed", [
    ("--qos=long", ("qos", "long")), ("--exclusive", ("exclusive", None)),
    ("--gres=gpu:1", ("gres", "gpu:1")), ("--comment=a b=c", ("comment", "a b=c")),
    ("--mail-type=END,FAIL", ("mail-type", "END,FAIL")),
])
def test_sbatch_args_accepted(text: str, parsed: tuple) -> None:
    assert parse_sbatch_arg(text) == parsed


@pytest.mark.parametrize("text, message", [
    ("-q long", "one sbatch option"), ("qos=long", "one sbatch option"),
    ("--qos", None), ("--qos=", "one sbatch option"), ("--qos long", "one sbatch option"),
    ("--qos=long --exclusive", None), ("--QOS=long", "one sbatch option"),
    ("--", "one sbatch option"), ("", "one sbatch option"),
    ("--qos=long\n#SBATCH --exclusive", "control character"),
    ("--array=0-3", "sets --array itself"), ("--output=/tmp/x", "sets --output itself"),
    ("--time=1:00", "sets --time itself"), ("--partition=gpu", "use --partition"),
])
def test_sbatch_args_refused(text: str, message: str | None) -> None:
    if message is None:  # a valid single option (the value may hold spaces: it is quoted)
        parse_sbatch_arg(text)
        return
    with pytest.raises(UsageError, match=message):
        parse_sbatch_arg(text)


def test_every_reserved_option_is_refused() -> None:
    for name in RESERVED_OPTIONS:
        with pytest.raises(UsageError, match=f"sets --{name} itself"):
            parse_sbatch_arg(f"--{name}=x")


def test_index_lists() -> None:
    assert parse_index_list("7") == [7]
    assert parse_index_list("0-2,5,9-10") == [0, 1, 2, 5, 9, 10]
    for bad in ("", "1_0", "+5", "-1", "3-1", "1,,2", "١", "1 2"):
        with pytest.raises(UsageError):
            parse_index_list(bad)
