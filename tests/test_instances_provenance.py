"""Every file ``pomsat instances`` writes names, in its header, the command that writes it again byte
for byte: ``pomsat generate-cnf …`` for a family instance, ``pomsat compile …`` for a model file."""

from __future__ import annotations

import lzma
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

SUITE = """
name: provenance
instances:
  - model: escape:3
  - model: hallway:HW1,free_cells=120,k=12,seed=3
  - model: rocksample:RS4
  - model: %(root)s/examples/paper-m2.yaml
configurations:
  - {name: ml-rank, encoding: rank}
  - {name: fsc2-layered, strategy: fsc, memory: 2, controller: paper, encoding: layered, k: 3}
  - {name: det1, memory: 1, deterministic: true, encoding: layered, preprocess: false, symmetry: false}
"""


def _header_command(cnf: Path) -> list[str]:
    with lzma.open(cnf, "rt") as f:
        for line in f:
            if not line.startswith("c"):
                break
            if line.startswith("c command "):
                return shlex.split(line[len("c command "):])
    raise AssertionError(f"{cnf} names no command")


def test_each_header_names_the_command_that_rewrites_the_file(tmp_path: Path) -> None:
    suite = tmp_path / "suite.yaml"
    suite.write_text(SUITE % {"root": ROOT})
    out = tmp_path / "family"
    proc = subprocess.run([sys.executable, "-m", "pomsat", "instances", str(suite), "-o", str(out), "-q",
                           "--no-solve"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    files = sorted(out.glob("*.cnf.xz"))
    assert len(files) == 12
    again = tmp_path / "again"
    again.mkdir()
    shutil.copy(ROOT / "examples" / "paper-m2.yaml", again)
    kinds = set()
    for cnf in files:
        command = _header_command(cnf)
        assert command[0] == "pomsat" and command[-2:] == ["-o", cnf.name], command
        kinds.add(command[1])
        if cnf.name.startswith(("escape", "hallway", "rocksample")):
            assert command[1] == "generate-cnf", command
        run = subprocess.run([sys.executable, "-m", "pomsat", *command[1:]], cwd=again, capture_output=True,
                             text=True, timeout=300)
        assert run.returncode == 0, (command, run.stderr)
        assert (again / cnf.name).read_bytes() == cnf.read_bytes(), command
        stem = cnf.name[: -len(".cnf.xz")]
        assert (again / f"{stem}.map.json").read_bytes() == (out / f"{stem}.map.json").read_bytes(), command
        assert " ".join(command[1:3]) in (out / "README.md").read_text()
    assert kinds == {"generate-cnf", "compile"}
