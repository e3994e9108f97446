"""The LaTeX description ``pomsat instances`` writes compiles with pdflatex and nothing but a basic TeX
installation (Debian's texlive-latex-base); skipped where no pdflatex is installed."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

SUITE = """
name: tex_check
description: "Every family's text: 50%% of cells, μ ≤ 2, 3×3 grids, #1 & $x_1$ {braces} ~tilde^ back\\\\slash"
instances:
  - model: escape:3
  - model: hallway:HW1,free_cells=120,k=12,seed=3
  - model: rocksample:RS4
  - model: corridor:5
  - model: %(root)s/examples/paper-m1.yaml
configurations:
  - {name: ml_rank, encoding: rank}
  - {name: fsc2, strategy: fsc, memory: 2, controller: paper, encoding: layered, k: 3}
"""


@pytest.mark.skipif(shutil.which("pdflatex") is None, reason="pdflatex is not installed")
def test_description_compiles_with_pdflatex(tmp_path: Path) -> None:
    suite = tmp_path / "suite.yaml"
    suite.write_text(SUITE % {"root": ROOT}, encoding="utf-8")
    out = tmp_path / "family"
    proc = subprocess.run([sys.executable, "-m", "pomsat", "instances", str(suite), "-o", str(out), "-q"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    built = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "instances.tex"],
                           cwd=out, capture_output=True, text=True, timeout=120)
    assert built.returncode == 0, built.stdout[-3000:]
    assert (out / "instances.pdf").stat().st_size > 0
    log = (out / "instances.log").read_text(errors="replace")
    assert "Missing character" not in log and "Undefined control sequence" not in log
