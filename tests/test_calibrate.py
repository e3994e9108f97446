"""``pomsat instances --calibrate --window LO:HI``: walks a family's size into a time window, keeps
instances inside it (SAT and UNSAT balanced), resumes from its records, runs as SLURM rounds.

The walk is driven by a fake solver whose time the test chooses (``tests/fake_solvers/sized.py``
sleeps in proportion to the CNF's variables, then answers correctly), so what is asserted is the
behaviour: kept times lie inside the window and match the records, a candidate above the window
stopped the growth, a second run solves nothing again.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fakes import fake_entry, new_marker, write_registry
from pomsat.runners.experiments.calibrate import Point, Track, Window, next_size, select
from pomsat.runners.experiments.suite import Instance

REPO = Path(__file__).resolve().parent.parent


def pomsat(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pomsat", *args], capture_output=True, text=True,
                          timeout=600, cwd=cwd or REPO)


def _records(folder: Path) -> dict[str, dict]:
    return {p.stem: json.loads(p.read_text()) for p in folder.glob("*.json")}


def test_the_walk_keeps_only_times_inside_the_window_and_resumes(tmp_path: Path) -> None:
    marker = new_marker()
    registry = write_registry(tmp_path / "solvers.yaml", {
        "fake-ml": fake_entry("sized.py", marker, "--vars-per-s", "20000"),
        "fake-fsc": fake_entry("sized.py", marker, "--vars-per-s", "100000"),
    })
    suite = tmp_path / "cal.yaml"
    suite.write_text(f"name: walk\nsolvers: {registry}\nlimits: {{time_s: 60}}\ninstances: [escape:3]\n"
                     "configurations:\n"
                     "  - {name: ml, solver: fake-ml, encoding: rank, strategy: memoryless}\n"
                     "  - {name: fsc3, solver: fake-fsc, encoding: rank, strategy: fsc, memory: 3, controller: paper}\n")
    out = tmp_path / "family"
    args = ("instances", str(suite), "-o", str(out), "--calibrate", "--window", "0.5:6", "--growth", "1.3",
            "--per-family", "2", "-j", "2", "-q")
    done = pomsat(*args)
    assert done.returncode == 0, done.stderr
    records = _records(out / "calibration" / "walk-calibration" / "records")
    # the growth went past the window (escape:5 sleeps about 6 s, escape:6 12 s: which one the walk
    # tries first depends on the times it measured), then bisected back
    above = [r for r in records.values() if r["status"] == "TIMEOUT" or r["times"]["solve_s"] > 6]
    assert above, records
    assert len(list((out / "calibration").glob("round-*.yaml"))) >= 2
    inside = {r["status"] for r in records.values()
              if r["status"] in ("SAT", "UNSAT") and 0.5 <= r["times"]["solve_s"] <= 6}
    df = pd.read_csv(out / "instances.csv", keep_default_na=False)
    assert 1 <= len(df) <= 2  # escape:4 sleeps 1.5 s: inside however loaded the machine
    assert set(df.expected) == inside  # one of each status the window holds: balanced
    for row in df.itertuples():
        assert 0.5 <= row.reference_s <= 6 and row.window_s == "0.5:6" and row.measure == "wall"
        record = records[f"{row.instance}__{row.config}.fake-{row.config.rstrip('3')}__r1"]
        assert round(record["times"]["solve_s"], 3) == row.reference_s
        assert record["status"] == row.expected
        assert row.reference_runs.startswith("fake-")
        assert (out / row.file).exists()
    readme = (out / "README.md").read_text()
    assert "calibrated: the reference solver took" in readme

    again = pomsat(*args)
    assert again.returncode == 0, again.stderr
    assert "calibration: 0 candidates solved by this run" in again.stdout
    assert _records(out / "calibration" / "walk-calibration" / "records").keys() == records.keys()


def test_calibrate_with_kissat_certifies_the_kept_instances(tmp_path: Path) -> None:
    suite = tmp_path / "cal.yaml"
    suite.write_text("name: small-window\nlimits: {time_s: 120}\ninstances: [escape:3, corridor:5]\n"
                     "configurations:\n"
                     "  - {name: ml, encoding: rank, strategy: memoryless, only: [escape-*]}\n"
                     "  - {name: det, encoding: layered, memory: 1, deterministic: true, only: [corridor-*]}\n")
    out = tmp_path / "family"
    args = ("instances", str(suite), "-o", str(out), "--calibrate", "--solver", "kissat", "--window", "0:2",
            "--max-points", "3", "--certify", "-q")
    done = pomsat(*args)
    assert done.returncode == 0, done.stderr
    df = pd.read_csv(out / "instances.csv", keep_default_na=False)
    assert set(df.expected) <= {"sat (strategy verified)", "unsat (drat-checked)"}
    assert "unsat (drat-checked)" in set(df.expected) and "sat (strategy verified)" in set(df.expected)
    for row in df.itertuples():
        assert 0 <= row.reference_s <= 2
        if row.expected.startswith("unsat"):
            assert (out / row.proof).exists() and row.check_s != ""
            check = pomsat("check-proof", str(out / row.file), str(out / row.proof))
            assert check.returncode == 0, check.stdout + check.stderr
    # the corridor's layered k was the completeness bound of each candidate (k auto, resolved)
    corridor = df[df.instance.str.startswith("corridor")]
    assert (corridor.complete.astype(str) == "True").all()
    again = pomsat(*args)
    assert again.returncode == 0 and "0 candidates solved by this run" in again.stdout, again.stderr


def test_calibration_rounds_run_through_array_and_collect(tmp_path: Path) -> None:
    """--slurm writes a round and stops; `pomsat array` (a dry run; the elements run by `pomsat task`,
    as sbatch would) and `pomsat collect` bring its records back; the next call goes on."""
    suite = tmp_path / "cal.yaml"
    suite.write_text("name: cluster\nlimits: {time_s: 60}\ninstances: [escape:3]\n"
                     "configurations:\n  - {name: ml, solver: kissat, encoding: rank, strategy: memoryless}\n")
    out, results = tmp_path / "family", tmp_path / "results"
    args = ("instances", str(suite), "-o", str(out), "--calibrate", "--window", "0:30", "--per-track", "2",
            "--max-points", "2", "--slurm", "--results", str(results), "-q")
    for number in (1, 2):
        step = pomsat(*args)
        assert step.returncode == 0, step.stderr
        round_file = out / "calibration" / f"round-{number:03d}.yaml"
        assert f"next round: {round_file}" in step.stdout and "pomsat array" in step.stdout
        run_dir = tmp_path / f"run{number}"
        assert pomsat("array", str(round_file), "--out", str(run_dir), "--dry-run").returncode == 0
        tasks = (run_dir / "manifest.jsonl").read_text().splitlines()
        assert len(tasks) == 1
        assert pomsat("task", str(run_dir), "0").returncode == 0
        collect = pomsat("collect", str(run_dir), "--results", str(results))
        assert collect.returncode == 0 and "1 new" in collect.stdout, collect.stdout + collect.stderr
    last = pomsat(*args)
    assert last.returncode == 0, last.stderr
    assert "next round" not in last.stdout and "wrote 2 instances" in last.stdout
    df = pd.read_csv(out / "instances.csv")
    assert sorted(df.instance) == ["escape-3.size-3", "escape-3.size-6"]


@pytest.mark.parametrize("extra, message", [
    ((), "--calibrate needs --window"),
    (("--window", "5"), "expected LO:HI"),
    (("--window", "9:3"), "expected LO:HI"),
    (("--window", "0:1", "--growth", "1"), "--growth must be more than 1"),
])
def test_bad_calibration_options_are_one_line(tmp_path: Path, extra: tuple[str, ...], message: str) -> None:
    suite = tmp_path / "cal.yaml"
    suite.write_text("instances: [escape:3]\nconfigurations:\n  - {name: ml, encoding: rank}\n")
    done = pomsat("instances", str(suite), "-o", str(tmp_path / "o"), "--calibrate", *extra)
    assert done.returncode == 2 and message in done.stderr and "Traceback" not in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def test_a_model_file_cannot_be_calibrated(tmp_path: Path) -> None:
    suite = tmp_path / "cal.yaml"
    suite.write_text(f"instances: [{REPO}/examples/paper-m1.yaml]\nconfigurations:\n  - {{name: ml, encoding: rank}}\n")
    done = pomsat("instances", str(suite), "-o", str(tmp_path / "o"), "--calibrate", "--window", "0:1")
    assert done.returncode == 2 and "model file" in done.stderr and str(suite) in done.stderr, done.stderr


@settings(max_examples=300, deadline=None)
@given(start=st.integers(1, 200), scale=st.floats(0.01, 50), power=st.floats(0.5, 3), lo=st.floats(0, 50),
       width=st.floats(0.1, 500), growth=st.floats(1.1, 4), per_track=st.integers(1, 3))
def test_the_walk_on_monotone_times_finds_the_window_when_a_size_lies_inside(
        start: int, scale: float, power: float, lo: float, width: float, growth: float, per_track: int) -> None:
    """Times growing with the size: the walk ends; with room enough it finds a size inside the window
    whenever one exists between the sizes it measured below and above; it never measures one twice."""
    window = Window(lo, lo + width)
    time_of = lambda size: scale * size ** power  # noqa: E731
    points: dict[int, Point] = {}
    asked: list[int] = []
    while (size := next_size(points, start, growth, per_track, max_points=60)) is not None:
        assert size not in points and size >= 1
        asked.append(size)
        t = time_of(size)
        where = "below" if t < window.lo else "inside" if t <= window.hi else "above"
        points[size] = Point(size, where, "SAT", t if where != "above" else None)
        assert len(asked) <= 60
    inside = [s for s, p in points.items() if p.where == "inside"]
    if len(asked) < 60 and len(inside) < per_track:
        below = [s for s, p in points.items() if p.where == "below"]
        above = [s for s, p in points.items() if p.where == "above"]
        lower = max(below, default=0)
        upper = min(above, default=lower + 1)
        between = [s for s in range(lower + 1, upper) if s not in points]
        assert not any(window.lo <= time_of(s) <= window.hi for s in between), (asked, points)


def test_select_balances_sat_and_unsat_per_family() -> None:
    track = lambda fam, config: Track(Instance(f"{fam}:3", fam), {"name": config}, fam, "size", 3)  # noqa: E731
    a, b, c = track("escape", "ml"), track("escape", "fsc3"), track("rocksample", "ml")
    points = {
        a.name: {n: Point(n, "inside", "SAT", float(n)) for n in range(3, 9)},
        b.name: {4: Point(4, "inside", "UNSAT", 2.0), 5: Point(5, "above")},
        c.name: {n: Point(n, "inside", "SAT", float(n)) for n in range(2, 5)} | {6: Point(6, "below", "SAT", 0.1)},
    }
    kept = select([a, b, c], points, per_family=4)
    escape = [(t.name, p.status) for t, p in kept if t.family == "escape"]
    assert sorted(s for _, s in escape) == ["SAT", "SAT", "SAT", "UNSAT"]  # one UNSAT: SAT fills the rest
    assert [p.size for t, p in kept if t is a] == [3, 5, 8]  # spread over the window's times
    assert sorted(p.size for t, p in kept if t is c) == [2, 3, 4]  # only the points inside
    two = select([a, b], points, per_family=2)
    assert sorted(p.status for _, p in two) == ["SAT", "UNSAT"]
