"""Result files under attack: planted symbolic links, two benches on one folder, a full disk,
JSON files that are not records. Real benches (real solvers or fake ones), real file systems."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from pomsat.compiler.errors import UsageError
from pomsat.runners.experiments.records import JSONL_NAME, load_records, write_atomic, write_record

from fakes import FAKES, new_marker, run_env, survivors, wait_for

PY = sys.executable
REPO = Path(__file__).resolve().parent.parent
SMOKE = REPO / "suites" / "smoke.yaml"


def bench(suite: Path, results: Path, env: dict[str, str], *extra: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    return subprocess.run([PY, "-m", "pomsat", "bench", str(suite), "--results", str(results), "-q", *extra],
                          capture_output=True, text=True, env=env, timeout=timeout)


def slow_suite(tmp_path: Path, marker: str, tasks: int, time_s: float) -> tuple[Path, Path, Path]:
    """A suite of ``tasks`` tasks whose solver (a fake standing in for kissat) runs until the
    time limit; returns (suite, registry, the folder where each solver run drops a file first)."""
    pids = tmp_path / "pids"
    pids.mkdir()
    entry = {"binary": PY, "args": [str(FAKES / "escape_grow.py"), "{cnf}", "--marker", marker, "--mb", "1",
                                    "--started", str(pids)],
             "convention": "competition", "version_args": ["-c", "print('fake 1.0')"]}
    registry = tmp_path / "fake-solvers.yaml"
    registry.write_text(yaml.safe_dump({"solvers": {"kissat": entry}}))
    suite = {"name": "slow", "limits": {"time_s": time_s, "mem_mb": 1024}, "repetitions": tasks,
             "instances": [{"model": str(REPO / "examples" / "paper-m1.yaml"), "expected": "winning"}],
             "configurations": [{"name": "fake", "solver": "kissat", "encoding": "layered"}]}
    path = tmp_path / "slow.yaml"
    path.write_text(yaml.safe_dump(suite))
    return path, registry, pids


# -- 5. symbolic links are never followed ---------------------------------------------------------
def test_a_link_planted_at_the_temporary_name_is_not_followed(tmp_path: Path) -> None:
    victim = tmp_path / "victim"
    victim.write_text("precious\n")
    folder = tmp_path / "records"
    folder.mkdir()
    for pid in range(os.getpid() - 2, os.getpid() + 3):  # the names a writer used to pick
        (folder / f".t.json.{pid}.tmp").symlink_to(victim)
    write_record(folder / "t.json", {"task": "t"})
    assert victim.read_text() == "precious\n"
    assert json.loads((folder / "t.json").read_text()) == {"task": "t"}


def test_records_jsonl_swapped_for_a_link_mid_run_is_replaced_not_written_through(tmp_path: Path) -> None:
    marker = new_marker()
    suite, registry, pids = slow_suite(tmp_path, marker, tasks=2, time_s=1.5)
    results = tmp_path / "results"
    victim = tmp_path / "victim"
    victim.write_text("precious\n")
    proc = subprocess.Popen([PY, "-m", "pomsat", "bench", str(suite), "--jobs", "1", "--results", str(results), "-q"],
                            env=run_env(tmp_path, POMSAT_SOLVERS=str(registry)), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        wait_for(lambda: any(pids.iterdir()), 60, "the first run")
        jsonl = results / "slow" / JSONL_NAME
        jsonl.unlink()
        jsonl.symlink_to(victim)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert victim.read_text() == "precious\n"
    assert not jsonl.is_symlink()
    assert len(jsonl.read_text().splitlines()) == 2
    assert survivors(marker) == []


def test_a_dangling_link_at_a_record_path_is_an_error_naming_it(tmp_path: Path) -> None:
    results = tmp_path / "results"
    folder = results / "smoke" / "records"
    folder.mkdir(parents=True)
    link = folder / "paper-m1__kissat-layered__r1.json"
    link.symlink_to(tmp_path / "nowhere")
    out = bench(SMOKE, results, run_env(tmp_path), "--filter", "paper-m1__kissat-layered", "--jobs", "1")
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr
    assert str(link) in out.stderr and "symbolic link" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
    with pytest.raises(UsageError, match="symbolic link"):
        load_records(folder)


def test_write_atomic_replaces_a_link_never_its_target(tmp_path: Path) -> None:
    victim = tmp_path / "victim"
    victim.write_text("precious\n")
    path = tmp_path / "records.jsonl"
    path.symlink_to(victim)
    write_atomic(path, "new\n", force=True)
    assert victim.read_text() == "precious\n" and not path.is_symlink() and path.read_text() == "new\n"


# -- 6. two benches, one folder ---------------------------------------------------------------------
def test_two_benches_on_one_folder_run_each_task_once(tmp_path: Path) -> None:
    marker = new_marker()
    suite, registry, pids = slow_suite(tmp_path, marker, tasks=6, time_s=0.6)
    results = tmp_path / "results"
    env = run_env(tmp_path, POMSAT_SOLVERS=str(registry))
    argv = [PY, "-m", "pomsat", "bench", str(suite), "--jobs", "2", "--results", str(results), "-q"]
    first = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    second = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    outs = [p.communicate(timeout=300) for p in (first, second)]
    assert first.returncode == 0 and second.returncode == 0, outs
    runs = len(list(pids.iterdir()))  # one pid file per solver run
    assert runs == 6, (runs, outs)
    records = load_records(results / "slow")
    assert sorted(r["task"] for r in records) == [f"paper-m1__fake__r{i}" for i in range(1, 7)]
    assert len((results / "slow" / JSONL_NAME).read_text().splitlines()) == 6
    ran = [int(re.search(r"skipped \(record exists\), (\d+) run", out).group(1)) for out, _ in outs]  # type: ignore[union-attr]
    assert sum(ran) == 6, outs  # what each bench reports running adds up: no task twice


# -- 7. a full disk ---------------------------------------------------------------------------------
@pytest.fixture
def small_tmpfs(tmp_path: Path):  # type: ignore[no-untyped-def]
    """A 256 KB tmpfs mounted for the test (root only), unmounted after."""
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mnt)], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs: {done.stderr.strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def _fill(mnt: Path, leave: int) -> None:
    """Fill the file system but ``leave`` bytes."""
    st = os.statvfs(mnt)
    free = st.f_bavail * st.f_frsize
    with open(mnt / "filler", "wb") as f:
        f.write(b"x" * max(0, free - leave))


def test_a_full_disk_is_one_line_exit_1_whole_records_and_no_leftovers(tmp_path: Path, small_tmpfs: Path) -> None:
    results = small_tmpfs / "results"
    (results / "smoke").mkdir(parents=True)
    _fill(small_tmpfs, leave=3 * 4096)
    env = run_env(tmp_path)
    out = bench(SMOKE, results, env, "--jobs", "2")
    assert out.returncode == 1, (out.stdout, out.stderr)
    assert "Traceback" not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "No space left on device" in lines[0] and "errno 28" in lines[0], out.stderr
    assert str(results / "smoke") in lines[0]
    folder = results / "smoke"
    for path in folder.rglob("*.json"):
        json.loads(path.read_text())  # whole
    jsonl = folder / JSONL_NAME
    if jsonl.exists():
        for line in jsonl.read_text().splitlines():
            json.loads(line)
    assert [p.name for p in folder.rglob(".*.tmp")] == []
    assert list((tmp_path / "tmp").iterdir()) == []  # no temporary folders left behind


def test_a_full_disk_in_pomsat_task_is_one_line_exit_1(tmp_path: Path, small_tmpfs: Path) -> None:
    run_dir = small_tmpfs / "run"
    env = run_env(tmp_path)
    made = subprocess.run([PY, "-m", "pomsat", "array", str(SMOKE), "--out", str(run_dir), "--dry-run"],
                          capture_output=True, text=True, env=env, timeout=60)
    assert made.returncode == 0, made.stderr
    _fill(small_tmpfs, leave=0)
    out = subprocess.run([PY, "-m", "pomsat", "task", str(run_dir), "0"], capture_output=True, text=True, env=env,
                         timeout=120)
    assert out.returncode == 1, (out.stdout, out.stderr)
    assert "Traceback" not in out.stderr
    assert "errno 28" in out.stderr and str(run_dir / "records") in out.stderr
    assert [p.name for p in run_dir.rglob(".*.tmp")] == []


# -- 8. records that are not records ----------------------------------------------------------------
def test_json_that_is_not_a_record_is_a_warning_and_the_task_runs(tmp_path: Path) -> None:
    results = tmp_path / "results"
    folder = results / "smoke" / "records"
    folder.mkdir(parents=True)
    bad = {"paper-m1__kissat-layered__r1": "[1, 2]\n", "paper-m2__kissat-layered__r1": '{"task": 5}\n'}
    for task, text in bad.items():
        (folder / f"{task}.json").write_text(text)
    out = bench(SMOKE, results, run_env(tmp_path), "--filter", "kissat-layered", "--jobs", "2")
    assert out.returncode == 0, out.stderr
    for task in bad:
        assert f"warning: {folder / task}.json: " in out.stderr, out.stderr
    assert "3 tasks, 0 skipped (record exists), 3 run" in out.stdout, out.stdout
    records = {r["task"]: r for r in load_records(folder)}
    assert set(bad) <= set(records) and all(records[t]["verdict"] == "right" for t in bad)
    merged = [json.loads(line)["task"] for line in (folder.parent / JSONL_NAME).read_text().splitlines()]
    assert sorted(merged) == sorted(records)


def test_load_records_warns_about_json_that_is_not_a_record(tmp_path: Path) -> None:
    write_record(tmp_path / "a.json", {"task": "a"})
    (tmp_path / "b.json").write_text('{"task": 5}')
    (tmp_path / "jobs.json").write_text("[]")  # a run folder's own file: no warning
    said: list[str] = []
    assert [r["task"] for r in load_records(tmp_path, said.append)] == ["a"]
    assert said == [f"{tmp_path / 'b.json'}: not a pomsat run record (no task id); left out"]
