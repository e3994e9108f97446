"""``pomsat instances``: xz DIMACS files, a pandas-readable CSV whose hashes and sizes match the
files, expected statuses that are earned (SAT verified, UNSAT only when complete)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd

from pomsat.compiler.cnfcheck import strict_check
from pomsat.compiler.dimacs import gbd_hash_of_file

from gbdtools import gbd_tools_hash

ROOT = Path(__file__).resolve().parent.parent

SUITE = """
name: inst-test
limits: {time_s: 30}
instances:
  - model: %(root)s/examples/paper-m1.yaml
  - model: %(root)s/examples/paper-m2.yaml
  - model: corridor:5
configurations:
  - {name: ml-rank, solver: kissat, encoding: rank}
  - {name: ml-layered-k2, solver: minisat, encoding: layered, k: 2}
"""


def test_instance_family(tmp_path: Path) -> None:
    suite = tmp_path / "suite.yaml"
    suite.write_text(SUITE % {"root": ROOT})
    out = tmp_path / "family"
    proc = subprocess.run([sys.executable, "-m", "pomsat", "instances", str(suite), "-o", str(out), "-q"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    df = pd.read_csv(out / "instances.csv")
    assert len(df) == 6
    for row in df.itertuples():
        path = out / row.file
        assert path.name.endswith(".cnf.xz")
        assert strict_check(path) == (row.variables, row.clauses)
        assert gbd_hash_of_file(path) == row.gbd_hash == gbd_tools_hash(path)
        assert (out / row.file.replace(".cnf.xz", ".map.json")).exists()
    expected = {(r.instance, r.config): r.expected for r in df.itertuples()}
    assert expected[("paper-m1", "ml-rank")] == "SAT"
    assert expected[("paper-m2", "ml-rank")] == "UNSAT"
    assert expected[("corridor-5", "ml-rank")] == "UNSAT"  # rank is complete
    # k = 2 is far below the corridor's completeness bound (10 kept states): UNSAT proves nothing
    assert expected[("corridor-5", "ml-layered-k2")] == "unknown"
    readme = (out / "README.md").read_text()
    assert "inst-test" in readme and all(f in readme for f in df.file)
