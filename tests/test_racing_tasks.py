"""Suite configurations that race (``jobs: 2``): validated, run as `pomsat solve` runs them, and
counted as two cores and two runs' memory by bench and by SLURM arrays; and the speed layout of
the report that compares them with their baselines."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from pomsat.compiler.errors import UsageError
from pomsat.runners.experiments.bench import bench, choose_jobs
from pomsat.runners.process.executor import usable_cores
from pomsat.runners.experiments.records import RECORDS_DIR, write_record
from pomsat.runners.report.render import render_report
from pomsat.runners.report.speed import solver_share, speed_tables
from pomsat.runners.experiments.suite import expand, load_suite

REPO = Path(__file__).resolve().parent.parent


def suite_file(tmp_path: Path, configurations: str, instances: str = "  - {model: 'hallway:HW1'}\n") -> Path:
    path = tmp_path / "race.yaml"
    path.write_text("name: race\nlimits: {time_s: 60, mem_mb: 2000}\nrepetitions: 1\ninstances:\n" + instances
                    + "configurations:\n" + textwrap.indent(textwrap.dedent(configurations), "  "))
    return path


@pytest.mark.parametrize("value", ["3", "0", "true", "two"])
def test_jobs_must_be_one_or_two_and_the_error_names_the_line(tmp_path: Path, value: str) -> None:
    path = suite_file(tmp_path, f"- {{name: c, strategy: fsc, memory: 2, jobs: {value}}}\n")
    with pytest.raises(UsageError, match=r"race\.yaml:7: configurations\[0\]\.jobs: expected 1 or 2"):
        load_suite(path)


def test_jobs_is_kept_only_when_it_races(tmp_path: Path) -> None:
    suite = load_suite(suite_file(tmp_path, "- {name: a, jobs: 2}\n- {name: b, jobs: 1}\n- {name: c}\n"))
    assert [c.get("jobs") for c in suite.configurations] == [2, None, None]


def test_bench_counts_a_racing_task_as_two_cores_and_two_runs_of_memory() -> None:
    notes: list[str] = []
    assert choose_jobs(None, None, notes, per_task=2) == max(1, usable_cores() // 2)
    notes = []
    assert choose_jobs(usable_cores() + 4, None, notes, per_task=2) == max(1, usable_cores() // 2)
    assert "2 solver runs each" in notes[0]


def test_a_racing_task_runs_the_race_and_records_its_cpu(tmp_path: Path) -> None:
    """HW1 at mu = 2 with the class flags of pomsat solve: the race's two bounds, the record saying
    who won, pomsat's own CPU beside the solvers'."""
    suite = load_suite(suite_file(tmp_path, "- {name: class-mu2, strategy: fsc, memory: 2, controller: paper, "
                                            "jobs: 2, prepass: true}\n"))
    summary = bench(suite, tmp_path / "results", progress=False)
    assert summary.ran == 1 and summary.jobs == max(1, usable_cores() // 2)
    (record,) = [json.loads(p.read_text()) for p in (tmp_path / "results" / "race" / RECORDS_DIR).glob("*.json")]
    assert record["answer"] == "winning" and record["verified"]
    assert record["race"] and record["race"][0]["bounds"][:2] == [11, 22]
    assert record["pomsat_cpu_s"] > 0 and 0 < solver_share(record) < 1


def test_an_array_of_racing_tasks_asks_slurm_for_two_cpus_and_twice_the_memory(tmp_path: Path) -> None:
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    path = suite_file(tmp_path / "a", "- {name: race2, jobs: 2}\n")
    plain = suite_file(tmp_path / "b", "- {name: one}\n")
    scripts = {}
    for name, suite in (("race", path), ("plain", plain)):
        out = tmp_path / f"run-{name}"
        done = subprocess.run([sys.executable, "-m", "pomsat", "array", str(suite), "--out", str(out), "--dry-run"],
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        scripts[name] = (out / "job_0.sbatch").read_text()
    assert "#SBATCH --cpus-per-task=2" in scripts["race"] and "#SBATCH --cpus-per-task=1" in scripts["plain"]
    mem = {name: int(next(l for l in s.splitlines() if l.startswith("#SBATCH --mem=")).split("=")[1].rstrip("M"))
           for name, s in scripts.items()}
    assert mem["race"] - mem["plain"] >= 2000  # a second run of the 2000 MB limit


def _record(instance: str, config: str, rep: int, seconds: float, answer: str = "winning",
            memory: int = 2, solver_s: float = 1.0, pomsat_s: float = 0.25) -> dict:
    return {"task": f"{instance}__{config}__r{rep}", "suite": "s", "repetition": rep,
            "instance": {"name": instance}, "answer": answer, "status": "SAT", "verified": answer == "winning",
            "complete": True, "config": {"name": config, "explicit": False, "strategy": "fsc", "memory": memory,
                                         "controller": "paper", "solver": "kissat", "encoding": "layered"},
            "class": {"kind": "fsc", "memory": memory, "controller": "paper", "deterministic": False},
            "times": {"total_s": seconds}, "cpu_s": solver_s, "pomsat_cpu_s": pomsat_s,
            "limits": {"time_s": 100, "mem_mb": 1000}}


def test_speed_tables_pair_questions_by_instance_and_class_and_take_medians() -> None:
    recs = [_record("hallway-HW1", "class-mu2", r, t) for r, t in ((1, 1.0), (2, 2.0), (3, 9.0))]
    recs += [_record("hallway-HW1", "nopre-mu2", r, t) for r, t in ((1, 20.0), (2, 30.0), (3, 25.0))]
    recs += [_record("escape-E3", "class-mu5", 1, 0.5, memory=5), _record("escape-E3", "nopre-mu4", 1, 50.0, memory=4),
             _record("escape-E3", "nopre-mu5", 1, 5.0, memory=5)]
    recs += [_record("hallway-HW2", "class-mu2", 1, 1.0), _record("hallway-HW2", "nopre-mu2", 1, 100.0, "unknown")]
    rows, ratios = speed_tables(recs, "class")
    assert ratios[("hallway", "nopre")].ratios == [12.5]  # 25 s / 2 s, medians of three
    assert ratios[("hallway", "nopre")].slow_ratios == [12.5]
    assert ratios[("escape", "nopre")].ratios == [10.0]  # mu = 5 meets mu = 5 only
    assert ratios[("hallway", "nopre")].undecided == ["hallway-HW2 fsc μ=2 paper (unknown, 100 s)"]
    assert [r.config for r in rows if r.instance == "hallway-HW1"] == ["class-mu2", "nopre-mu2"]


def test_speed_layout_writes_speed_md_and_fast_needs_it(tmp_path: Path) -> None:
    folder = tmp_path / "res"
    for rec in [_record("hallway-HW1", "class-mu2", 1, 2.0, solver_s=1.8, pomsat_s=0.2),
                _record("hallway-HW1", "nopre-mu2", 1, 30.0)]:
        write_record(folder / RECORDS_DIR / f"{rec['task']}.json", rec)
    files = render_report(folder, tmp_path / "out", layout="speed")
    text = files.speed.read_text()
    assert "| hallway | nopre | 1 | **15.0×** |" in text and "| 0.5× |" in text  # 1 s of solver CPU / 2 s
    assert "with a solver share of at least 80%: 1 (hallway-HW1)" in text
    done = subprocess.run([sys.executable, "-m", "pomsat", "report", str(folder), "--fast", "class"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "--fast needs --layout speed" in done.stderr


def test_the_shipped_speed_suite_expands_with_its_baselines_beside_each_question() -> None:
    suite = load_suite(REPO / "suites" / "paper-speed.yaml")
    tasks = expand(suite)
    roles = {(t.instance_name, t.config["name"].split("-")[0]) for t in tasks}
    for name in ("hallway-HW1", "escape-Escape3", "rocksample-RS4"):
        assert (name, "class") in roles and (name, "nopre") in roles
    assert all(t.config.get("jobs") == 2 for t in tasks if t.config["name"].startswith("class"))
