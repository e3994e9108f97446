"""The output limit is for what a solver says besides its model: a big model alone may exceed it
(Hallway HW9 at k = 82, 9M variables, prints about 70 MB of values) and must still count."""

from __future__ import annotations

from pathlib import Path

from pomsat.compiler.result import SAT
from pomsat.runners.process.executor import Limits
from pomsat.runners.solvers.registry import load_registry
from pomsat.runners.solvers.run import run_solver


def test_a_model_larger_than_the_output_limit_is_still_read(tmp_path: Path) -> None:
    nvars = 300_000  # about 2.3 MB of values against a 1 MB output limit
    cnf = tmp_path / "units.cnf"
    cnf.write_text(f"p cnf {nvars} {nvars}\n" + "".join(f"{v} 0\n" for v in range(1, nvars + 1)))
    result = run_solver(load_registry().get("kissat"), cnf, Limits(wall_s=120, max_output_mb=1), tmp_path / "run")
    assert result.status == SAT and result.model_checked
    assert result.assignment is not None and len(result.assignment) == nvars
