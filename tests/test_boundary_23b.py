"""Issue 23, part B: where pomsat meets the user's folder, and the CLI's boundary.

Each test fails on the code before these fixes: a child process that imports the current folder's
``pomsat/``, a ``--certify`` "no" without a proof, an output checked only after the work (a
traceback, the answer lost), ``pomsat run`` on a non-CNF exiting 0, ``pysat-*`` listed as found
without python-sat, sbatch abbreviations of pomsat's own options, a manifest id that leaves
``records/``, a 230-character model name, report.md naming plots that were never drawn.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pomsat.compiler.errors import UsageError
from pomsat.runners.process.executor import Limits
from pomsat.runners.process.pycommand import python_argv

ROOT = Path(__file__).resolve().parent.parent
M1 = str(ROOT / "examples" / "paper-m1.yaml")
M2 = str(ROOT / "examples" / "paper-m2.yaml")


def pomsat(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-P", "-m", "pomsat", *args], capture_output=True, text=True,
                          cwd=cwd or ROOT, timeout=300)


def one_line_error(proc: subprocess.CompletedProcess[str], code: int, *words: str) -> None:
    assert proc.returncode == code, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr, proc.stderr
    errors = [line for line in proc.stderr.splitlines() if line.startswith("pomsat: error:")]
    assert len(errors) == 1, proc.stderr
    for word in words:
        assert word in errors[0], errors[0]


@pytest.fixture
def stray_pomsat(tmp_path: Path) -> Path:
    """A folder holding a ``pomsat/`` that must never be imported (an old clone's tree)."""
    folder = tmp_path / "user"
    (folder / "pomsat").mkdir(parents=True)
    (folder / "pomsat" / "__init__.py").write_text("raise ImportError('the pomsat of the current folder')\n")
    return folder


# -- 1. children never import from the current folder -----------------------------------------------

def test_a_child_call_ignores_the_current_folder(stray_pomsat: Path, tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    from pomsat.runners.process.child import call_in_child
    from pomsat.runners.solvers.proof_check import checker_version

    monkeypatch.chdir(stray_pomsat)
    call = call_in_child(checker_version, {}, Limits(wall_s=120), tmp_path / "work")
    assert call.returned, (call.error, call.outcome.stderr_text())
    assert call.value.startswith("dratify")


@pytest.mark.parametrize("version", [(3, 10), (3, 11)])
def test_both_command_forms_drop_the_current_folder(stray_pomsat: Path, version: tuple[int, int]) -> None:
    if version >= (3, 11) and sys.version_info < (3, 11):
        pytest.skip("-P needs Python 3.11")
    out = subprocess.run(python_argv("pomsat", ["--version"], version=version), cwd=stray_pomsat,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.startswith("pomsat "), out.stderr


def test_certify_from_a_folder_with_a_stray_pomsat(stray_pomsat: Path) -> None:
    proc = pomsat("solve", M2, "--strategy", "fsc", "--memory", "2", "--encoding", "rank", "--certify", "--json",
                  cwd=stray_pomsat)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["certified"] is True


def test_pysat_entries_run_as_a_safe_python_module() -> None:
    from pomsat.runners.solvers.registry import load_registry

    entry = load_registry().get("pysat-cadical")
    if entry.resolve() is None:
        pytest.skip("python-sat is not installed")
    assert entry.argv("x.cnf", "m.txt")[:len(python_argv("m")) - 1] == python_argv("m")[:-1]
    assert "pomsat.runners.solvers.pysat_solve" in entry.argv("x.cnf", "m.txt")


# -- 4. every --certify "no" comes certified ------------------------------------------------------------

@pytest.mark.parametrize("encoding", ["rank", "layered"])
def test_paper_m2_no_strategy_is_certified(encoding: str) -> None:
    proc = pomsat("solve", M2, "--strategy", "fsc", "--memory", "2", "--encoding", encoding, "--certify", "--json")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert result["answer"] == "no-strategy" and result["complete"] is True
    assert result["status"] == "UNSAT"  # not PREPROCESS: the CNF states the whole question
    assert result["certified"] is True, result["certificate"]
    assert all(p["status"] == "VERIFIED" for p in result["certificate"]["proofs"])


def test_the_memoryless_pass_is_no_part_of_the_certificate() -> None:
    from pomsat.runners.solvers.proof_check import certificate

    checked = {"status": "UNSAT", "complete": True, "proof_check": {"status": "VERIFIED"}}
    passed = {"status": "UNSAT", "complete": True, "prepass": "memoryless-embedding"}
    assert certificate("no-strategy", "UNSAT", [passed, checked], "f")["certified"] is True
    assert certificate("no-strategy", "UNSAT", [passed, dict(checked, proof_check=None)], "f")["certified"] is False


# -- 5. outputs checked before the work ----------------------------------------------------------------

@pytest.mark.parametrize("option,value,word", [
    ("--export-chain", "/missing/x.drn", "no such folder"),
    ("--strategy-out", "/missing/x.yaml", "no such folder"),
    ("--strategy-out", "/tmp", "is a folder"),
    ("--draw", "/missing/c.dot", "no such folder"),
])
def test_solve_refuses_an_output_it_cannot_write_before_solving(option: str, value: str, word: str) -> None:
    proc = pomsat("solve", M1, "--strategy", "fsc", "--memory", "1", option, value)
    one_line_error(proc, 2, option, word)
    assert "answer:" not in proc.stdout and "compiling" not in proc.stderr  # nothing was solved


def test_an_unwritable_folder_is_found_by_trying() -> None:
    """``os.access`` says yes to root on a read-only mount; the probe file does not."""
    if os.access("/sys", os.W_OK) and os.geteuid() != 0:
        pytest.skip("/sys is writable here")
    proc = pomsat("solve", M1, "--strategy", "fsc", "--memory", "1", "--strategy-out", "/sys/pomsat-x.yaml")
    one_line_error(proc, 2, "--strategy-out", "cannot write in /sys")


@pytest.mark.parametrize("command", [
    ["solve", M1, "--strategy", "fsc", "--memory", "1", "--workdir", "{file}"],
    ["run", "{cnf}", "--workdir", "{file}"],
    ["bench", str(ROOT / "suites" / "smoke.yaml"), "--results", "{file}"],
    ["instances", str(ROOT / "suites" / "smoke.yaml"), "-o", "{file}", "--no-solve"],
    ["report", str(ROOT / "results" / "paper"), "--out", "{file}"],
    ["array", str(ROOT / "suites" / "smoke.yaml"), "--out", "{file}/run", "--dry-run"],
])
def test_a_folder_option_that_is_a_file_is_one_line(tmp_path: Path, command: list[str]) -> None:
    file = tmp_path / "a-file"
    file.write_text("x")
    cnf = tmp_path / "f.cnf"
    cnf.write_text("p cnf 1 1\n1 0\n")
    proc = pomsat(*(part.format(file=file, cnf=cnf) for part in command))
    one_line_error(proc, 2, str(file))
    assert file.read_text() == "x"


def test_a_write_that_fails_after_the_answer_keeps_the_answer(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    from pomsat.runners.cli import main as cli
    from pomsat.runners.cli.commands import solve as solve_command

    def full_disk(*_args: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(solve_command, "write_chain_drn", full_disk)
    code = cli.main(["solve", M1, "--strategy", "fsc", "--memory", "1", "-q", "--export-chain",
                     str(tmp_path / "chain.drn")])
    out, err = capsys.readouterr()
    assert code == 1
    assert "answer: winning" in out
    assert [line for line in err.splitlines() if line.startswith("pomsat: error:")] == [
        f"pomsat: error: --export-chain {tmp_path / 'chain.drn'}: No space left on device"]


# -- 6. pomsat run on a file that is no CNF ------------------------------------------------------------

def test_run_on_a_readme_is_bad_input() -> None:
    proc = pomsat("run", "README.md", "--solver", "kissat")
    one_line_error(proc, 2, "README.md:1", "p cnf")
    assert "s UNKNOWN" not in proc.stdout


# -- 7. compile says which k it picked ----------------------------------------------------------------

def test_compile_names_the_k_it_picked(tmp_path: Path) -> None:
    proc = pomsat("compile", "escape:3", "-o", str(tmp_path / "e3.cnf"), "--strategy", "fsc", "--memory", "1",
                  "--encoding", "layered", "--k", "auto")
    assert proc.returncode == 0, proc.stderr
    assert "k = " in proc.stderr and "completeness bound" in proc.stderr
    note = next(line for line in proc.stderr.splitlines() if "completeness bound" in line)
    made = json.loads(pomsat("compile", "escape:3", "-o", str(tmp_path / "again.cnf"), "--strategy", "fsc",
                             "--memory", "1", "--encoding", "layered", "--json").stdout)
    assert f"about {made['clauses']:,} clauses" in note  # the estimate is exact past the largest distance
    given = pomsat("compile", "hallway:HW1", "-o", str(tmp_path / "hw1-3.cnf"), "--k", "3")
    assert given.returncode == 0 and "completeness bound" not in given.stderr


# -- 8. the smaller ones -------------------------------------------------------------------------------

def test_a_module_solver_is_not_found_without_its_package(tmp_path: Path) -> None:
    registry = tmp_path / "solvers.yaml"
    registry.write_text("solvers:\n  needs-missing:\n    binary: [{module: pomsat.runners.solvers.pysat_solve, "
                        "requires: no_such_package_pomsat}]\n    args: ['{cnf}']\n    convention: competition\n")
    proc = pomsat("solvers", "--solvers", str(registry), "--json")
    assert proc.returncode == 0, proc.stderr
    row = next(r for r in json.loads(proc.stdout) if r["name"] == "needs-missing")
    assert row["found"] is False
    cnf = tmp_path / "f.cnf"
    cnf.write_text("p cnf 1 1\n1 0\n")
    one_line_error(pomsat("run", str(cnf), "--solver", "needs-missing", "--solvers", str(registry)), 2,
                   "needs-missing", "no_such_package_pomsat")


def test_the_time_limit_message_names_the_time_limit() -> None:
    from pomsat.runners.cli.commands.solve import name_time_limit

    text = name_time_limit("solver status TIMEOUT: wall-clock limit 5.49 s (ran 5.50 s)", 20)
    assert "--time-limit 20 s" in text and "5.49 s left" in text
    assert name_time_limit("wall-clock limit 20 s (ran 20.01 s)", 20) == "wall-clock limit 20 s (ran 20.01 s)"


def test_report_without_matplotlib_names_no_plot(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from pomsat.runners.report.render import render_report

    import pomsat.runners.report as report_package

    monkeypatch.setitem(sys.modules, "pomsat.runners.report.plots", None)  # as if matplotlib were missing
    monkeypatch.delattr(report_package, "plots", raising=False)  # imported by an earlier test of the same run
    files = render_report(ROOT / "results" / "paper", tmp_path)
    text = (tmp_path / "report.md").read_text()
    assert "scatter.png" not in text and "cactus.png" not in text
    assert not list(tmp_path.glob("*.png")) and any("no plots" in n for n in files.notes)


def test_a_long_model_name_solves_and_keeps_its_name(tmp_path: Path) -> None:
    name = "m" * 230
    model = tmp_path / "long.yaml"
    model.write_text(Path(M1).read_text().replace("name: paper-m1", f"name: {name}"))
    proc = pomsat("solve", str(model), "--strategy", "fsc", "--memory", "2", "--certify", "--json",
                  "--workdir", str(tmp_path / "work"))
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert result["answer"] == "winning" and result["model"]["name"] == name
    assert all(len(p.name) < 200 for p in (tmp_path / "work").iterdir())


def test_a_manifest_id_that_leaves_records_is_refused(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    made = pomsat("array", str(ROOT / "suites" / "smoke.yaml"), "--out", str(run_dir), "--dry-run")
    assert made.returncode == 0, made.stderr
    manifest = run_dir / "manifest.jsonl"
    lines = manifest.read_text().splitlines()
    first = json.loads(lines[0])
    first["id"] = "../../x"
    manifest.write_text("\n".join([json.dumps(first), *lines[1:]]) + "\n")
    proc = pomsat("task", str(run_dir), "0")
    one_line_error(proc, 2, "manifest.jsonl:1", "../../x")
    assert not (tmp_path / "x.json").exists() and not (run_dir.parent / "x.json").exists()


@pytest.mark.parametrize("text", ["--arr=0", "--outp=x.log", "--err=e.log", "--job=n", "--parti=short"])
def test_abbreviations_of_the_options_pomsat_sets_are_refused(text: str) -> None:
    from pomsat.runners.experiments.slurm.render import parse_sbatch_arg

    with pytest.raises(UsageError, match="abbreviation"):
        parse_sbatch_arg(text)
    assert parse_sbatch_arg("--qos=long") == ("qos", "long")
    assert parse_sbatch_arg("--exclusive") == ("exclusive", None)


# -- 7. competition hygiene: no tautological clause ---------------------------------------------------

@pytest.mark.parametrize("spec,options", [
    ("escape:3", ["--strategy", "fsc", "--memory", "1", "--encoding", "rank"]),
    ("escape:3", ["--strategy", "fsc", "--memory", "2", "--encoding", "rank"]),
    ("hallway:HW1", ["--strategy", "fsc", "--memory", "1", "--encoding", "layered", "--k", "20"]),
    ("rocksample:4", ["--strategy", "fsc", "--memory", "2", "--controller", "paper", "--encoding", "paper",
                      "--k", "6"]),
])
def test_no_tautological_clause(tmp_path: Path, spec: str, options: list[str]) -> None:
    from pomsat.compiler.cnfcheck import iter_clauses

    cnf = tmp_path / "x.cnf"
    proc = pomsat("compile", spec, "-o", str(cnf), *options)
    assert proc.returncode == 0, proc.stderr
    bad = [c for c in iter_clauses(cnf) if any(-x in set(c) for x in c)]
    assert not bad, f"{len(bad)} tautological clauses, e.g. {bad[0]}"
    try:
        import gbdc
    except ImportError:
        return
    assert gbdc.checksani(str(cnf))["no_tautological_clause"] == "yes"
