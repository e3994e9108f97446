"""CI runs the smallest instance of each of the paper's families end to end, both the paper's
configuration and pomsat's best, through the same suite machinery as the reproduction."""

from __future__ import annotations

from pathlib import Path

import pytest

from pomsat.runners.solvers.registry import load_registry
from fakes import bench_records

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.skipif(load_registry().get("minisat").resolve() is None,
                    reason="minisat is not installed (the paper's configuration runs it)")
def test_smallest_instance_of_each_family(tmp_path: Path) -> None:
    full = (ROOT / "suites" / "paper.yaml").read_text()
    head, rest = full.split("instances:\n", 1)
    _, configs = rest.split("configurations:\n", 1)
    smallest = ["hallway:HW1", "escape:Escape3", "rocksample:RS4"]
    keep = [line for line in rest.split("configurations:\n")[0].splitlines()
            if any(f"'{spec}'" in line for spec in smallest)]
    assert len(keep) == 3, keep
    suite = tmp_path / "paper-smallest.yaml"
    # a shorter limit than the reproduction's: the paper configuration may time out on HW1 (minisat
    # on the paper encoding), which the record then says; everything else decides within it
    head = head.replace("name: paper", "name: paper-smallest").replace("time_s: 120", "time_s: 40")
    assert "time_s: 40" in head
    suite.write_text(head + "instances:\n" + "\n".join(keep)
                     + "\nconfigurations:\n" + configs)
    records = {r["task"]: r for r in bench_records(suite, tmp_path / "results", jobs=2, timeout=1200, cwd=tmp_path)}
    by = {k.split("__r")[0]: r for k, r in records.items()}
    # explicit: winning for general strategies (on HW1 it needs minutes, as in the paper: 129 s)
    for name in ("escape-Escape3", "rocksample-RS4"):
        assert by[f"{name}__explicit"]["answer"] == "winning"
    assert by["hallway-HW1__explicit"]["answer"] == "winning" or by["hallway-HW1__explicit"]["status"] == "TIMEOUT"
    # the paper's SAT questions come out winning and verified in both configurations
    for task in ("escape-Escape3__paper-mu5", "escape-Escape3__best-mu5",
                 "rocksample-RS4__paper-mu2-rs", "rocksample-RS4__best-mu2-rs"):
        assert by[task]["answer"] == "winning" and by[task]["verified"] is True, (task, by[task]["reason"])
    # no record is an error, and no decided answer contradicts another
    for r in records.values():
        assert r["status"] != "ERROR", (r["task"], r["reason"])
    for name in ("hallway-HW1", "escape-Escape3", "rocksample-RS4"):
        answers = {r["answer"] for k, r in by.items() if k.startswith(name + "__paper") or k.startswith(name + "__best-mu")}
        if name == "hallway-HW1":
            assert by["hallway-HW1__best-mu2"]["answer"] == "winning"
            assert by["hallway-HW1__best-mu1"]["answer"] == "no-strategy"
        assert answers <= {"winning", "no-strategy", "unknown"}
