"""pomsat bench: atomic records, real solver runs, error records, and interruption with resume.

The interruption tests start ``python -m pomsat bench`` as a subprocess, interrupt it while
solver processes run (a slow stand-in that holds a child process, then becomes the real kissat),
and check that no process of the run survives, that no record is partial, and that the rerun runs
exactly the missing tasks and leaves the earlier records untouched.
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import psutil
import pytest
import yaml

from fakes import run_env, survivors, wait_for
from pomsat.runners.experiments.bench import bench, choose_jobs, usable_cores
from pomsat.runners.experiments.records import (JSONL_NAME, RecordExists, load_records, read_record, record_files,
                             remove_tmp_of, write_record)
from pomsat.runners.solvers.registry import load_registry
from pomsat.runners.report.render import render_report
from pomsat.runners.experiments.suite import expand, load_suite

REPO = Path(__file__).resolve().parent.parent
SLOW = Path(__file__).resolve().parent / "bench_slow_solver.py"
TINY200 = REPO / "suites" / "tiny200.yaml"


def solver_paths(*names: str) -> dict[str, str]:
    registry = load_registry()
    found = {n: registry.get(n).resolve() for n in names}
    missing = [n for n, p in found.items() if p is None]
    if missing:
        pytest.skip(f"solver binaries not installed: {', '.join(missing)}")
    return {n: str(p) for n, p in found.items()}


def slow_registry(tmp_path: Path, marker: str, real: str, delay: float = 0.4) -> Path:
    """Override kissat (via $POMSAT_SOLVERS, a YAML edit) by the slow stand-in for the real one."""
    wrap = [str(SLOW), "--marker", marker, "--real", real]
    entry = {"binary": sys.executable, "args": [*wrap, "--delay", str(delay), "--", "-q", "{cnf}"],
             "convention": "competition", "version_args": [*wrap, "--delay", "0", "--", "--version"]}
    path = tmp_path / "slow-solvers.yaml"
    path.write_text(yaml.safe_dump({"solvers": {"kissat": entry}}))
    return path


def default_sigint() -> None:
    """In the child: SIGINT as the default, even if this test runs with SIGINT ignored (a job
    started with & from a script), so that the bench installs its Ctrl-C handling."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def bench_cmd(suite: Path, results: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "pomsat", "bench", str(suite), "--jobs", "2", "--results", str(results), "-q", *extra]


def solver_runs(marker: str) -> int:
    """Slow stand-in runs alive now (not counting their held children)."""
    count = 0
    for proc in survivors(marker):
        try:
            count += "--hold" not in proc.cmdline()
        except psutil.NoSuchProcess:
            continue
    return count


def no_survivors(*markers: str, timeout: float = 3.0) -> list[psutil.Process]:
    end = time.monotonic() + timeout
    while True:
        left = [p for m in markers for p in survivors(m)]
        if not left or time.monotonic() > end:
            return left
        time.sleep(0.05)


def assert_whole_records(folder: Path) -> list[Path]:
    files = record_files(folder)
    for path in files:
        rec = read_record(path)  # raises on a partial file
        assert rec["finished"] and rec["task"] == path.stem, path
    assert not list(folder.glob(".*.tmp")) and not list(folder.glob("records/.*.tmp")), "temporary files left behind"
    return files


# -- atomic records ---------------------------------------------------------------------------------
def test_write_record_never_overwrites_unless_forced(tmp_path: Path) -> None:
    path = tmp_path / "s" / "t.json"
    write_record(path, {"task": "t", "n": 1})
    with pytest.raises(RecordExists):
        write_record(path, {"task": "t", "n": 2})
    assert read_record(path)["n"] == 1
    write_record(path, {"task": "t", "n": 3}, force=True)
    assert read_record(path)["n"] == 3
    assert [p.name for p in (tmp_path / "s").iterdir()] == ["t.json"]  # no temporary file left


WRITER = """
import os, sys, time
sys.path.insert(0, {repo!r})
from pomsat.runners.experiments.records import write_record
if {stall}:
    def stall(fd):  # the data is in the temporary file; the rename has not happened yet
        print("WRITTEN", flush=True)
        time.sleep(60)
    os.fsync = stall
for i in range({count}):
    write_record(os.path.join({folder!r}, f"t{{i}}.json"), {{"task": f"t{{i}}", "finished": "x", "pad": "y" * 3_000_000}})
"""


def test_a_writer_killed_mid_write_leaves_no_record(tmp_path: Path) -> None:
    code = WRITER.format(repo=str(REPO), stall=True, count=1, folder=str(tmp_path))
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "WRITTEN"
    tmps = list(tmp_path.glob(".*.tmp"))
    assert len(tmps) == 1 and tmps[0].stat().st_size > 3_000_000  # caught in the middle
    proc.kill()
    proc.wait()
    assert not (tmp_path / "t0.json").exists()
    assert load_records(tmp_path) == []  # the temporary file is not a record
    assert remove_tmp_of(tmp_path, [proc.pid]) == 1
    assert list(tmp_path.iterdir()) == []


def test_records_are_whole_whenever_the_writer_dies(tmp_path: Path) -> None:
    rng = random.Random(4)
    for round_ in range(5):
        folder = tmp_path / f"r{round_}"
        folder.mkdir()
        code = WRITER.format(repo=str(REPO), stall=False, count=40, folder=str(folder))
        proc = subprocess.Popen([sys.executable, "-c", code])
        time.sleep(rng.uniform(0.1, 0.4))
        proc.kill()
        proc.wait()
        for path in record_files(folder):
            assert len(read_record(path)["pad"]) == 3_000_000


# -- jobs -------------------------------------------------------------------------------------------
def test_jobs_never_oversubscribe_cores_or_memory() -> None:
    cores = usable_cores()
    notes: list[str] = []
    assert choose_jobs(None, None, notes) == cores and not notes
    assert choose_jobs(cores + 3, None, notes) == cores and "oversubscribe" in notes[-1]
    total_mb = psutil.virtual_memory().total // 2**20
    assert choose_jobs(cores, int(total_mb * 0.9), notes) == 1


# -- real runs --------------------------------------------------------------------------------------
def test_bench_smoke_suite_with_real_solvers(tmp_path: Path) -> None:
    solver_paths("kissat", "minisat")
    suite = load_suite(REPO / "suites" / "smoke.yaml")
    results = tmp_path / "results"
    summary = bench(suite, results, jobs=2, progress=False)
    assert (summary.ran, summary.skipped, summary.interrupted) == (12, 0, False)
    folder = results / "smoke"
    files = assert_whole_records(folder)
    records = load_records(folder)
    assert len(files) == len(records) == 12
    assert {r["verdict"] for r in records} == {"right"}, [(r["task"], r["status"], r["reason"]) for r in records]
    assert {r["solver"]["name"] for r in records} == {"kissat", "minisat"}
    assert {r["encoding"] for r in records} == {"layered", "paper"}
    assert all(r["solver"]["version"] for r in records if r["solver"]["name"] == "kissat" and r["attempts"])
    for r in records:
        assert r["instance"]["fingerprint"] and r["instance"]["states"] >= 2
        assert r["limits"] == {"time_s": 10.0, "mem_mb": 1024}
        assert r["started"] <= r["finished"] and r["times"]["total_s"] >= r["times"]["solve_s"]
        if r["answer"] == "winning":
            assert r["verified"] and r["strategy"] and r["status"] in ("SAT", "TRIVIAL")
            assert r["cnf"]["clauses"] > 0 and r["attempts"]
        else:
            assert r["complete"] and r["status"] in ("UNSAT", "PREPROCESS")
    lines = (folder / JSONL_NAME).read_text().splitlines()
    assert sorted(json.loads(line)["task"] for line in lines) == sorted(t.id for t in expand(suite))

    mtimes = {p.name: p.stat().st_mtime_ns for p in files}
    again = bench(suite, results, jobs=2, progress=False)
    assert (again.ran, again.skipped) == (0, 12)
    assert {p.name: p.stat().st_mtime_ns for p in record_files(folder)} == mtimes

    redo = bench(suite, results, jobs=2, force=True, filter_text="paper-m3__kissat", progress=False)
    assert (redo.total, redo.ran) == (2, 2)
    changed = {p.name for p in record_files(folder) if p.stat().st_mtime_ns != mtimes[p.name]}
    assert changed == {"paper-m3__kissat-layered__r1.json", "paper-m3__kissat-paper__r1.json"}
    assert len((folder / JSONL_NAME).read_text().splitlines()) == 12  # regenerated, not duplicated


def test_a_model_that_fails_to_load_is_an_error_record_and_the_suite_goes_on(tmp_path: Path) -> None:
    solver_paths("kissat")
    (tmp_path / "broken.yaml").write_text(textwrap.dedent("""\
        states: [s0, G]
        actions: [go]
        initial: s0
        targets: [G]
        transitions:
          s0: {go: {s0: 1/2, G: 1/3}}
        """))
    suite_path = tmp_path / "faults.yaml"
    suite_path.write_text(textwrap.dedent(f"""\
        limits: {{time_s: 10}}
        instances:
          - broken.yaml
          - nosuchfamily:1
          - {{model: {REPO / 'examples' / 'paper-m1.yaml'}, expected: winning}}
        configurations: [{{name: k, solver: kissat}}]
        """))
    summary = bench(load_suite(suite_path), tmp_path / "results", jobs=2, progress=False)
    assert summary.ran == 3
    recs = {r["instance"]["name"]: r for r in load_records(tmp_path / "results" / "faults")}
    assert recs["broken"]["status"] == "ERROR" and "broken.yaml:6" in recs["broken"]["reason"]
    assert recs["broken"]["verdict"] == "unknown"
    assert recs["nosuchfamily-1"]["status"] == "ERROR" and "nosuchfamily" in recs["nosuchfamily-1"]["reason"]
    assert recs["paper-m1"]["answer"] == "winning" and recs["paper-m1"]["verdict"] == "right"


def test_cli_bench_rejects_a_filter_matching_nothing(tmp_path: Path) -> None:
    out = subprocess.run(bench_cmd(REPO / "suites" / "smoke.yaml", tmp_path, "--filter", "zzz"),
                         capture_output=True, text=True, env=run_env(tmp_path), timeout=60)
    assert out.returncode == 2 and "matches --filter" in out.stderr
    assert "Traceback" not in out.stderr


def test_sigterm_to_bench_kills_every_solver_tree(tmp_path: Path) -> None:
    """SIGTERM to the bench parent alone: it must terminate its workers and their solver trees."""
    paths = solver_paths("kissat")
    marker = f"slow-{os.getpid()}-{tmp_path.name}"
    env = run_env(tmp_path, POMSAT_SOLVERS=str(slow_registry(tmp_path, marker, paths["kissat"], delay=30)))
    proc = subprocess.Popen(bench_cmd(REPO / "suites" / "smoke.yaml", tmp_path / "results", "--filter", "kissat"),
                            env=env, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    wait_for(lambda: solver_runs(marker) >= 2, 30, "two slow solver runs")
    os.kill(proc.pid, signal.SIGTERM)
    proc.communicate(timeout=30)
    assert proc.returncode == 130
    assert no_survivors(marker, str(tmp_path)) == []
    assert assert_whole_records(tmp_path / "results" / "smoke") == []  # nothing finished


def test_tiny200_finishes_then_resumes_after_ctrl_c(tmp_path: Path) -> None:
    paths = solver_paths("kissat", "minisat")
    suite = load_suite(TINY200)
    n_tasks = len(expand(suite))
    assert n_tasks >= 200

    # 1. the whole suite, undisturbed
    full = tmp_path / "full"
    start = time.monotonic()
    out = subprocess.run(bench_cmd(TINY200, full), capture_output=True, text=True, env=run_env(tmp_path), timeout=300)
    wall = time.monotonic() - start
    assert out.returncode == 0, out.stderr
    records = load_records(full / "tiny200")
    assert len(records) == n_tasks
    bad = [(r["task"], r["status"], r["answer"], r["expected"], r["reason"]) for r in records if r["verdict"] != "right"]
    assert bad == []
    print(f"tiny200: {n_tasks} tasks in {wall:.1f} s with --jobs 2")
    report = render_report(full / "tiny200", tmp_path / "report")
    md = report.markdown.read_text()
    assert sum(line.startswith(f"| {i.name} |") for i in suite.instances for line in md.splitlines()) == len(suite.instances)
    assert "WRONG" not in md and report.cactus and report.scatter

    # 2. the same suite with slow solver runs, Ctrl-C (SIGINT to the whole process group, as a
    #    terminal sends it) once some records exist and solver trees are running
    marker = f"slow-{os.getpid()}-{tmp_path.name}"
    results = tmp_path / "results"
    folder = results / "tiny200"
    env = run_env(tmp_path, POMSAT_SOLVERS=str(slow_registry(tmp_path, marker, paths["kissat"])))
    proc = subprocess.Popen(bench_cmd(TINY200, results), env=env, start_new_session=True,
                            preexec_fn=default_sigint, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_for(lambda: folder.is_dir() and len(record_files(folder)) >= 12, 120, "a dozen records")
        wait_for(lambda: solver_runs(marker) >= 1, 30, "a running solver")
    finally:
        os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err, err
    assert no_survivors(marker, str(tmp_path)) == []
    files = assert_whole_records(folder)
    done = len(files)
    assert 12 <= done < n_tasks
    before = {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in files}

    # 3. the rerun (normal kissat) runs exactly the missing tasks
    out = subprocess.run(bench_cmd(TINY200, results), capture_output=True, text=True, env=run_env(tmp_path), timeout=300)
    assert out.returncode == 0, out.stderr
    assert f"{n_tasks} tasks, {done} skipped (record exists), {n_tasks - done} run" in out.stdout, out.stdout
    after = assert_whole_records(folder)
    assert len(after) == n_tasks
    for path in after:
        if path.name in before:
            assert (path.stat().st_mtime_ns, path.read_bytes()) == before[path.name], path.name
    merged = [json.loads(line)["task"] for line in (folder / JSONL_NAME).read_text().splitlines()]
    assert sorted(merged) == sorted(t.id for t in expand(suite))
    assert {r["verdict"] for r in load_records(folder)} == {"right"}
