"""pomsat as a user meets it: the wheel installed non-editable into a fresh venv, run from the clone.

``pip install -e .`` (what the other tests use) hides what a real install lacks: a child process
that imports the clone's source tree instead of the installed package (``python -m`` puts the
current folder first on ``sys.path``), or a data file the package does not carry. This
test builds the wheel from the tracked sources, installs it without dependencies into a venv that
sees this interpreter's site-packages (no download; the venv's own pomsat comes first), checks
that the pomsat imported there is the wheel's, and runs from the clone's root and from another
folder holding a stray ``pomsat/``: ``solve --certify`` on the paper's M2, ``check-proof`` on the proof it kept, a bench with
an ``explicit: true`` configuration, a SLURM element (``pomsat task`` on a run folder written by
``pomsat array --dry-run``) and ``report --layout paper``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: what the wheel is built from (a copy, so that the build leaves no build/ in the clone)
SOURCES = ("pyproject.toml", "README.md", "src", "compiler", "runners")

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def venv(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A venv with the wheel installed (one for every case of this module); its bin folder."""
    base = tmp_path_factory.mktemp("wheel")
    src = base / "src"
    src.mkdir()
    for name in SOURCES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
        else:
            shutil.copy2(ROOT / name, src / name)
    built = subprocess.run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "-q", "-w", str(base / "dist")],
                           capture_output=True, text=True, timeout=600)  # pip's build isolation: setuptools, wheel
    if built.returncode != 0:
        pytest.skip(f"cannot build the wheel here: {built.stderr.strip().splitlines()[-1:]}")
    wheel = next((base / "dist").glob("pomsat-*.whl"))
    env_dir = base / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(env_dir)], check=True, timeout=300)
    bin_dir = env_dir / "bin"
    subprocess.run([str(bin_dir / "python"), "-m", "pip", "install", "--no-deps", "--no-index", "-q", str(wheel)],
                   check=True, timeout=600)
    return bin_dir


def pomsat(bin_dir: Path, cwd: Path, *args: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    """The venv's ``pomsat`` script, run in ``cwd`` with the venv's bin first on PATH."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "POMSAT_SOLVERS")}
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    return subprocess.run([str(bin_dir / "pomsat"), *args], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)


def elsewhere(tmp_path: Path) -> Path:
    """A user's folder that holds a stray ``pomsat/`` (an old clone's tree): nothing may import it."""
    folder = tmp_path / "user"
    (folder / "pomsat").mkdir(parents=True)
    (folder / "pomsat" / "__init__.py").write_text("raise ImportError('the pomsat of the current folder')\n")
    return folder


def test_the_venv_imports_the_wheel_not_the_clone(venv: Path) -> None:
    for cwd in (ROOT, ROOT / "docs"):
        out = subprocess.run([str(venv / "python"), "-c",
                              "import pomsat, pomsat.compiler, pomsat.runners; "
                              "print(pomsat.__file__); print(pomsat.compiler.__file__)"],
                             cwd=cwd, capture_output=True, text=True, timeout=60, check=True)
        for line in out.stdout.split():
            assert Path(line).resolve().is_relative_to(venv.parent.resolve()), line


@pytest.mark.parametrize("where", ["root", "elsewhere"])
def test_certify_and_check_proof(venv: Path, tmp_path: Path, where: str) -> None:
    cwd = ROOT if where == "root" else elsewhere(tmp_path)
    model = str(ROOT / "examples" / "paper-m2.yaml")
    work = tmp_path / "work"
    proc = pomsat(venv, cwd, "solve", model, "--strategy", "fsc", "--memory", "2", "--encoding", "rank",
                  "--certify", "--workdir", str(work), "--json")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert result["answer"] == "no-strategy" and result["certified"] is True, result.get("certificate")
    proofs = sorted(work.glob("*.drat"))
    cnf = Path(str(proofs[0])[:-len(".drat")] + ".cnf")
    assert proofs and cnf.is_file()
    checked = pomsat(venv, cwd, "check-proof", str(cnf), str(proofs[0]))
    assert checked.returncode == 0, checked.stderr
    assert "VERIFIED" in checked.stdout.upper()


@pytest.mark.parametrize("where", ["root", "elsewhere"])
def test_bench_with_an_explicit_configuration(venv: Path, tmp_path: Path, where: str) -> None:
    cwd = ROOT if where == "root" else elsewhere(tmp_path)
    suite = tmp_path / "explicit-suite.yaml"
    suite.write_text(f"name: explicit-suite\nlimits: {{time_s: 60, mem_mb: 2048}}\n"
                     f"instances:\n  - model: {ROOT / 'examples' / 'paper-m1.yaml'}\n"
                     f"  - model: {ROOT / 'examples' / 'paper-m2.yaml'}\n"
                     "configurations:\n  - {name: explicit, explicit: true}\n")
    results = tmp_path / "results"
    proc = pomsat(venv, cwd, "bench", str(suite), "--results", str(results), "-q", "--jobs", "1")
    assert proc.returncode == 0, proc.stderr
    records = [json.loads(p.read_text()) for p in (results / "explicit-suite" / "records").glob("*.json")]
    assert len(records) == 2
    assert all(r["status"] != "ERROR" for r in records), [r.get("reason") for r in records]
    assert sorted(r["answer"] for r in records) == ["losing", "winning"]


def test_slurm_element_from_the_clone_root(venv: Path, tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    made = pomsat(venv, ROOT, "array", str(ROOT / "suites" / "smoke.yaml"), "--out", str(run_dir), "--dry-run")
    assert made.returncode == 0, made.stderr
    script = next(run_dir.glob("job_*.sbatch")).read_text()
    assert " -P -m pomsat task " in script or "runpy" in script  # never the job folder's modules
    element = pomsat(venv, ROOT, "task", str(run_dir), "0")
    assert element.returncode == 0, element.stderr
    records = list((run_dir / "records").glob("*.json"))
    assert len(records) == 1 and json.loads(records[0].read_text())["status"] != "ERROR"
    # the element script itself, as SLURM would start it (#SBATCH lines are comments to bash), in a
    # folder holding a stray pomsat/
    script_path = next(run_dir.glob("job_*.sbatch"))
    ran = subprocess.run(["bash", str(script_path)], cwd=elsewhere(tmp_path), capture_output=True, text=True,
                         timeout=300, env=dict(os.environ, SLURM_ARRAY_TASK_ID="1"))
    assert ran.returncode == 0, ran.stderr
    records = [json.loads(p.read_text()) for p in (run_dir / "records").glob("*.json")]
    assert len(records) == 2 and all(r["status"] != "ERROR" for r in records)


@pytest.mark.parametrize("where", ["root", "elsewhere"])
def test_report_paper_layout_uses_the_packaged_tables(venv: Path, tmp_path: Path, where: str) -> None:
    cwd = ROOT if where == "root" else elsewhere(tmp_path)
    out = tmp_path / "report"
    proc = pomsat(venv, cwd, "report", str(ROOT / "results" / "paper"), "--layout", "paper", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert (out / "paper.md").is_file() and "HW1" in (out / "paper.md").read_text()
