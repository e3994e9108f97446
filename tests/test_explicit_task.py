"""A suite's ``explicit`` configuration: the belief-support algorithm runs as a function in a child
process under the task's limits (no command-line output is parsed)."""

from __future__ import annotations

from pathlib import Path

from pomsat.compiler.result import EXPLICIT, TIMEOUT, WINNING
from pomsat.runners.process.child import call_in_child
from pomsat.runners.process.executor import Limits
from pomsat.runners.solve.explicit import explicit_task
from pomsat.runners.experiments.suite import expand, load_suite
from pomsat.runners.experiments.tasks import run_task

ROOT = Path(__file__).resolve().parent.parent


def _task(tmp_path: Path, instance: str, limits: str = "{time_s: 60}"):
    suite = tmp_path / "explicit.yaml"
    suite.write_text(f"limits: {limits}\ninstances: [{instance}]\nconfigurations:\n  - {{name: explicit, explicit: true}}\n")
    (task,) = expand(load_suite(suite))
    return task


def test_explicit_task_runs_the_function_in_a_child(tmp_path: Path) -> None:
    record = run_task(_task(tmp_path, f"{ROOT}/examples/paper-m1.yaml"), workdir=tmp_path / "work")
    assert record["status"] == EXPLICIT and record["answer"] == WINNING and record["complete"], record
    assert record["explicit"]["supports"] >= 1 and record["explicit"]["pairs"] >= 1
    assert record["cpu_s"] > 0 and record["peak_rss_mb"] > 0  # measured by the executor on the child
    assert (tmp_path / "work" / "explicit-value.json").is_file()  # the value came by file


def test_explicit_task_obeys_the_time_limit(tmp_path: Path) -> None:
    # no Python child starts, imports pomsat and loads a model within 10 ms
    record = run_task(_task(tmp_path, f"{ROOT}/examples/paper-m1.yaml", "{time_s: 0.01}"))
    assert record["status"] == TIMEOUT and record["answer"] == "unknown", record
    assert "explicit algorithm stopped at the" in record["reason"]


def test_an_error_in_the_child_is_reported_not_raised(tmp_path: Path) -> None:
    call = call_in_child(explicit_task, {"source": str(tmp_path / "missing.yaml")}, Limits.of(60), tmp_path)
    assert not call.returned and call.outcome.returncode == 2
    assert call.error and "missing.yaml" in call.error

