"""Adding a solver is a YAML edit: a copy of an installed solver under a new name, declared in a
user registry file, runs a whole suite through `pomsat bench` with no code change."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from fakes import bench_records

ROOT = Path(__file__).resolve().parent.parent


def test_copied_solver_runs_a_suite(tmp_path: Path) -> None:
    cadical = shutil.which("cadical")
    if cadical is None:
        pytest.skip("cadical is not installed")
    binary = tmp_path / "bin dir" / "my-sat"  # a space in the path: argv lists, no shell
    binary.parent.mkdir()
    shutil.copy2(cadical, binary)
    registry = tmp_path / "my-solvers.yaml"
    registry.write_text(f"""
solvers:
  my-sat:
    description: a renamed copy of cadical
    binary: ["{binary}"]
    args: ["-q", "{{cnf}}"]
    convention: competition
    version_args: ["--version"]
""")
    suite = tmp_path / "suite.yaml"
    suite.write_text(f"""
name: newsolver
solvers: {registry}
limits: {{time_s: 30}}
instances:
  - {{model: {ROOT}/examples/paper-m1.yaml, expected: winning}}
  - {{model: {ROOT}/examples/paper-m3.yaml, expected: winning}}
  - {{model: corridor:5, expected: no-strategy}}
configurations:
  - {{name: my-sat-rank, solver: my-sat, encoding: rank}}
  - {{name: my-sat-fsc2, solver: my-sat, encoding: layered, strategy: fsc, memory: 2}}
""")
    records = bench_records(suite, tmp_path / "results", jobs=2, timeout=300, cwd=tmp_path)
    assert len(records) == 6
    for rec in records:
        assert rec["solver"]["name"] == "my-sat"
        assert rec["verdict"] == "right", rec
        assert rec["status"] in ("SAT", "UNSAT")
