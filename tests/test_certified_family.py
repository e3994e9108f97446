"""A small certified instance family end to end: ``pomsat instances --certify`` writes SAT and UNSAT
instances, checked proofs, stamped strategies, the CSV and the description; then every UNSAT proof
and every strategy is re-checked from the folder alone (``pomsat check-proof``, ``pomsat verify``)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from pomsat.compiler.dimacs import gbd_hash_of_file
from pomsat.runners.experiments.instances import SAT_CERTIFIED, UNSAT_CERTIFIED

pytest.importorskip("dratify")
ROOT = Path(__file__).resolve().parent.parent

SUITE = """
name: certified-small
description: "SAT and UNSAT instances with their certificates."
limits: {time_s: 60}
instances:
  - model: %(root)s/examples/paper-m1.yaml
  - model: %(root)s/examples/paper-m2.yaml
  - model: corridor:5
configurations:
  - {name: ml-rank, encoding: rank}
  - {name: det-layered, memory: 1, deterministic: true}
"""


def pomsat(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pomsat", *args], capture_output=True, text=True, timeout=300)


def test_certified_family_rechecked_from_the_files(tmp_path: Path) -> None:
    suite = tmp_path / "suite.yaml"
    suite.write_text(SUITE % {"root": ROOT})
    made = tmp_path / "made"
    proc = pomsat("instances", str(suite), "-o", str(made), "--certify", "-q")
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "copy"  # only the folder travels
    shutil.copytree(made, out)
    shutil.rmtree(made)
    df = pd.read_csv(out / "instances.csv", keep_default_na=False)
    assert set(df.expected) == {SAT_CERTIFIED, UNSAT_CERTIFIED}
    readme = (out / "README.md").read_text()
    for row in df.itertuples():
        assert gbd_hash_of_file(out / row.file) == row.gbd_hash
        assert row.gbd_hash in readme
        if row.expected == UNSAT_CERTIFIED:
            check = json.loads((out / row.proof.replace(".drat.xz", ".drat.check.json")).read_text())
            assert check["status"] == "VERIFIED" and check["gbd_hash"] == row.gbd_hash
            again = pomsat("check-proof", str(out / row.file), str(out / row.proof), "--time-limit", "60")
            assert again.returncode == 0 and again.stdout.startswith("verified"), again.stdout + again.stderr
        else:
            again = pomsat("verify", str(out / row.model_file), str(out / row.strategy_file))
            assert again.returncode == 0 and again.stdout.startswith("verified"), again.stdout + again.stderr
    tex = (out / "instances.tex").read_text()
    for row in df.itertuples():
        assert row.gbd_hash in tex and "generator: `pomsat" in readme
    assert "generate-cnf corridor:5" in readme  # a family instance names the deterministic generator
    if shutil.which("pdflatex"):
        built = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "instances.tex"],
                               cwd=out, capture_output=True, text=True, timeout=120)
        assert built.returncode == 0, built.stdout[-2000:]
    # a proof is checked against its own CNF only: another instance's CNF rejects it
    unsat = df[df.expected == UNSAT_CERTIFIED]
    sat = df[df.expected == SAT_CERTIFIED]
    wrong = pomsat("check-proof", str(out / sat.file.iloc[0]), str(out / unsat.proof.iloc[-1]))
    assert wrong.returncode == 1 and wrong.stdout.startswith("rejected")
