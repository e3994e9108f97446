"""``pomsat instances``: xz DIMACS files, a pandas-readable CSV whose hashes and sizes match the
files, expected statuses that are earned (SAT verified, UNSAT only when complete)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from pomsat.compiler.cnfcheck import strict_check
from pomsat.compiler.dimacs import gbd_hash_of_file

from gbdtools import gbd_tools_hash

from pomsat.runners.solvers.registry import load_registry

ROOT = Path(__file__).resolve().parent.parent

#: the suites below run minisat (an optional binary: Debian's package) beside kissat
needs_minisat = pytest.mark.skipif(load_registry().get("minisat").resolve() is None,
                                   reason="minisat is not installed")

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


@needs_minisat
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


DUP_SUITE = """
name: dup-test
limits: {time_s: 30}
instances:
  - model: %(root)s/examples/paper-m2.yaml
  - model: %(root)s/examples/paper-m1.yaml
configurations:
  - {name: rank, solver: kissat, encoding: rank}
  - {name: layered-k8, solver: minisat, encoding: layered, k: 8}
"""


@needs_minisat
def test_identical_cnfs_are_kept_once_and_flagged(tmp_path: Path) -> None:
    """M2 compiles to one CNF under rank and under layered k = 8: one file, the second row flagged."""
    suite = tmp_path / "suite.yaml"
    suite.write_text(DUP_SUITE % {"root": ROOT})
    out = tmp_path / "family"
    proc = subprocess.run([sys.executable, "-m", "pomsat", "instances", str(suite), "-o", str(out), "-q"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    df = pd.read_csv(out / "instances.csv", keep_default_na=False)
    assert len(df) == 4
    files = sorted(p.name for p in out.glob("*.cnf.xz"))
    assert len(files) == df.gbd_hash.nunique() == len(set(df.file))  # one file per hash
    for row in df.itertuples():
        assert gbd_tools_hash(out / row.file) == row.gbd_hash
        assert (out / row.map).exists()
    m2 = df[df.instance == "paper-m2"].set_index("config")
    assert m2.loc["rank", "gbd_hash"] == m2.loc["layered-k8", "gbd_hash"]
    assert m2.loc["rank", "duplicate_of"] == ""
    assert m2.loc["layered-k8", "duplicate_of"] == "paper-m2__rank"
    assert m2.loc["layered-k8", "file"] == "paper-m2__rank.cnf.xz"
    assert not (out / "paper-m2__layered-k8.cnf.xz").exists()
    assert (m2.expected == "UNSAT").all()
    firsts = df[df.duplicate_of == ""]
    assert set(firsts.file) == set(files)
    assert "in 3 files (1 the same CNF as another" in proc.stdout


def test_memory_auto_is_a_usage_error_naming_the_suite(tmp_path: Path) -> None:
    """An instance is one CNF: a configuration searching memory sizes cannot be one (exit 2, one line)."""
    suite = tmp_path / "auto.yaml"
    suite.write_text(f"instances: [{ROOT}/examples/paper-m1.yaml]\n"
                     "configurations:\n  - {name: fsc-auto, strategy: fsc, memory: auto, max_memory: 2}\n")
    proc = subprocess.run([sys.executable, "-m", "pomsat", "instances", str(suite), "-o", str(tmp_path / "out"), "-q"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(suite) in lines[0] and "fsc-auto" in lines[0] and "auto" in lines[0], lines
    assert not list((tmp_path / "out").glob("*.cnf.xz"))
