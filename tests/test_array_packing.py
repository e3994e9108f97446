"""``pomsat array`` options through the CLI without a scheduler: user strings that would inject
lines into the job script, ``--sbatch-arg``, ``--tasks-per-element``, and ``pomsat collect``'s
bounded summary of a 10,000-task run."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pomsat.runners.experiments.rundir import RunDir
from test_array_local import no_slurm_env, pomsat

REPO = Path(__file__).resolve().parent.parent


def suite_file(folder: Path, name: str, instances: list[str], repetitions: int = 1) -> Path:
    """A suite of these instances under kissat layered (kl) and paper (kp), 20 s and 512 MB."""
    path = folder / f"{name}.yaml"
    path.write_text(
        f"name: {name}\nlimits: {{time_s: 20, mem_mb: 512}}\nrepetitions: {repetitions}\n"
        "instances:\n" + "".join(f"  - {source}\n" for source in instances)
        + "configurations:\n  - {name: kl, solver: kissat, encoding: layered}\n"
        "  - {name: kp, solver: kissat, encoding: paper}\n")
    return path


@pytest.fixture
def suite(tmp_path: Path) -> Path:
    return suite_file(tmp_path, "small", [f"{REPO}/examples/paper-m1.yaml",
                                          f"{REPO}/examples/paper-m2.yaml", "escape:Escape3"])


@pytest.mark.parametrize("option, value", [
    ("--partition", "gpu\ntouch x #"), ("--account", "a\rtouch x"),
    ("--partition", "gpu\u2028touch x"), ("--sbatch-arg", "--qos=long\ntouch x #"),
    ("--sbatch-arg", "--qos=x\x0b"), ("--out", "run\ntouch x"),
])
def test_injection_is_a_one_line_usage_error(tmp_path: Path, suite: Path, option: str,
                                             value: str) -> None:
    out = tmp_path / "run"
    args = ["array", str(suite), "--dry-run", f"{option}={value}"]  # = : value may start with --
    if option != "--out":
        args += ["--out", str(out)]
    else:
        args[-1] = f"--out={tmp_path / value}"
    done = pomsat(*args, env=no_slurm_env(tmp_path))
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("pomsat: error: "), done.stderr
    assert "control character" in done.stderr and option.lstrip("-").split("-")[0] in done.stderr
    assert "Traceback" not in done.stderr
    assert sorted(tmp_path.iterdir()) == [tmp_path / "bin", suite], "nothing may be written"


@pytest.mark.parametrize("value, message", [
    ("-q long", "one sbatch option"), ("--qos=long --exclusive=x", None),
    ("--array=0-3", "sets --array itself"), ("--output=/tmp/x", "sets --output itself"),
])
def test_sbatch_arg_validation_through_the_cli(tmp_path: Path, suite: Path, value: str,
                                               message: str | None) -> None:
    done = pomsat("array", str(suite), "--dry-run", "--out", str(tmp_path / "run"),
                  f"--sbatch-arg={value}", env=no_slurm_env(tmp_path))
    if message is None:  # one option whose value holds a space: quoted, one directive
        assert done.returncode == 0, done.stderr
        script = (tmp_path / "run" / "job_0.sbatch").read_text()
        assert "#SBATCH --qos='long --exclusive=x'\n" in script
        return
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert message in done.stderr


def test_packed_run_folder_and_resubmission(tmp_path: Path, suite: Path) -> None:
    env = no_slurm_env(tmp_path)
    run_path = tmp_path / "packed run"
    done = pomsat("array", str(suite), "--dry-run", "--out", str(run_path),
                  "--tasks-per-element", "4", "--sbatch-arg=--qos=long",
                  "--sbatch-arg=--comment=pomsat # test", env=env)
    assert done.returncode == 0, done.stderr
    script = (run_path / "job_0.sbatch").read_text()
    # 6 tasks in elements of 4: two elements; time 4 x 20 s x 1.25 + 300 s = 400 s -> 7 min
    assert "#SBATCH --array=0-1\n" in script and "#SBATCH --time=0-00:07:00\n" in script
    assert "#SBATCH --mem=1152M\n" in script
    assert "#SBATCH --qos=long\n#SBATCH --comment='pomsat # test'\n" in script
    assert "elements=(\n  0-3 4-5\n)\n" in script
    options = json.loads((run_path / "array.json").read_text())
    assert options["tasks_per_element"] == 4
    assert options["sbatch_args"] == ["--qos=long", "--comment=pomsat # test"]

    # what element 1 runs: manifest lines 4 and 5, one record each
    element = pomsat("task", str(run_path), "4-5", env=env)
    assert element.returncode == 0, element.stderr
    assert element.stdout.count("pomsat task ") == 2
    records = sorted(p.name for p in (run_path / "records").iterdir() if not p.name.startswith("."))
    assert len(records) == 2 and all(name.startswith("escape") for name in records), records
    for path in (run_path / "records").glob("*.json"):
        record = json.loads(path.read_text())
        assert record["limits"]["time_s"] == 20 and record["status"] != "ERROR", record

    # the resubmission keeps the packing and the options; the command line can change them
    again = pomsat("array", str(run_path), "--resubmit", "--dry-run", env=env)
    assert again.returncode == 0, again.stderr
    assert "4 to resubmit" in again.stdout
    second = (run_path / "job_1.sbatch").read_text()
    assert "elements=(\n  0-3\n)\n" in second and "#SBATCH --qos=long\n" in second
    third = pomsat("array", str(run_path), "--resubmit", "--dry-run", "--tasks-per-element", "1",
                   "--sbatch-arg=--qos=short", env=env)
    assert third.returncode == 0, third.stderr
    text = (run_path / "job_2.sbatch").read_text()
    assert "elements=(" not in text and "#SBATCH --array=0-3\n" in text
    assert "#SBATCH --qos=short\n" in text and "--qos=long" not in text
    bad = pomsat("array", str(run_path), "--resubmit", "--dry-run", "--partition", "a\nb", env=env)
    assert bad.returncode == 2 and not (run_path / "job_3.sbatch").exists()


def test_packed_element_tasks_are_classified_per_task(tmp_path: Path, suite: Path) -> None:
    """One element's log speaks for the tasks of that element that have no record."""
    env = no_slurm_env(tmp_path)
    run_path = tmp_path / "run"
    assert pomsat("array", str(suite), "--dry-run", "--out", str(run_path),
                  "--tasks-per-element", "3", env=env).returncode == 0
    assert pomsat("task", str(run_path), "0", env=env).returncode == 0
    run_dir = RunDir.at(run_path)
    run_dir.append_job({"job_id": "40", "offset": 0, "indices": list(range(6)),
                        "elements": [[0, 1, 2], [3, 4, 5]], "script": "job_0.sbatch"})
    (run_path / "logs" / "40_0.err").write_text(
        "slurmstepd: error: *** JOB 41 ON n1 CANCELLED AT 2026-01-01T00:00:00 DUE TO TIME LIMIT ***\n")
    out = pomsat("collect", str(run_path), "--results", str(tmp_path / "res"), "--json", env=env)
    assert out.returncode == 0, out.stderr
    tasks = json.loads(out.stdout)["tasks"]
    assert [(t["state"], t["element"]) for t in tasks] == [
        ("done", "40_0"), ("failed", "40_0"), ("failed", "40_0"),
        ("missing", "40_1"), ("missing", "40_1"), ("missing", "40_1")]


def test_collect_summarises_ten_thousand_tasks_in_a_few_lines(tmp_path: Path) -> None:
    suite = suite_file(tmp_path, "big", [f"{REPO}/examples/paper-m1.yaml"], repetitions=5000)
    env = no_slurm_env(tmp_path)
    run_path = tmp_path / "run"
    assert pomsat("array", str(suite), "--dry-run", "--out", str(run_path),
                  env=env).returncode == 0
    assert pomsat("task", str(run_path), "0-2", env=env).returncode == 0
    run_dir = RunDir.at(run_path)
    run_dir.append_job({"job_id": "91", "offset": 0, "indices": list(range(10000)),
                        "script": "job_0.sbatch"})
    for index in range(100, 600):
        (run_path / "logs" / f"91_{index}.err").write_text(
            "Traceback (most recent call last):\n  File x\nMemoryError\n")
    for index in range(3000, 3100):
        (run_path / "logs" / f"91_{index}.err").write_text(
            f"slurmstepd: error: *** JOB {index} ON n1 CANCELLED AT 2026-01-01T00:00:{index % 60:02d}"
            " DUE TO TIME LIMIT ***\n")
    for index in range(5000, 10000, 2):  # 2,500 scattered failures
        (run_path / "logs" / f"91_{index}.err").write_text("pomsat: error: no such file\n")

    done = pomsat("collect", str(run_path), "--results", str(tmp_path / "res"), env=env)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert len(lines) <= 15, done.stdout
    assert f"{run_path}: 10000 tasks: 3 done, 0 running, 0 pending, 3100 failed, 6897 missing" \
        in lines[0]
    failed = [line for line in lines if line.startswith("  failed     3100: ")]
    assert failed == ["  failed     3100: 100-599,3000-3099,5000,5002,5004,5006,5008,5010,5012,"
                      "5014,5016,5018 (+2490 more ranges)"], done.stdout
    assert "  missing    6897: 3-99,600-2999,3100-4999,5001,5003,5005,5007,5009,5011,5013,5015," \
        "5017 (+2491 more ranges)" in lines
    assert any(line.startswith("      2500 pomsat: error: no such file  (e.g. 5000 ")
               for line in lines), done.stdout
    assert any(line.startswith("       500 Traceback (most recent call last):  (e.g. 100 ")
               for line in lines), done.stdout
    assert any(line.startswith("       100 slurmstepd: error: *** JOB # ON n# CANCELLED")
               for line in lines), done.stdout
    assert max(len(line) for line in lines) < 250

    full = json.loads(pomsat("collect", str(run_path), "--results", str(tmp_path / "res"),
                             "--json", env=env).stdout)
    assert len(full["tasks"]) == 10000
    assert full["ranges"]["failed"].startswith("100-599,3000-3099,5000,5002,")
    assert full["ranges"]["done"] == "0-2"
    assert sum(t["state"] == "failed" for t in full["tasks"]) == 3100
