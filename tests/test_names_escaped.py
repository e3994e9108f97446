"""User strings never become CNF, extra lines or markup: every file sink escapes or refuses them.

The attack: a model named ``"m3\\np cnf 1 2\\n1 0\\n-1 0\\nc"`` (or a model *file* of that name) on
the paper's winning M3. Written raw into the ``c model …`` comment, minisat reads the injected
header and clauses (``no-strategy (complete)`` for a winning model); kissat and cadical reject
the file. After the fix every solver answers ``winning`` and the CNF is strict DIMACS.
"""

from __future__ import annotations

import doctest
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from pomsat.compiler import text
from pomsat.compiler.cnfcheck import strict_check
from pomsat.compiler.errors import UsageError
from pomsat.compiler.load import load_model
from pomsat.compiler.formats.writers import write_drn
from pomsat.compiler.text import md_escape, tex_escape

ROOT = Path(__file__).resolve().parent.parent
M3 = ROOT / "examples" / "paper-m3.yaml"
EVIL = "m3\np cnf 1 2\n1 0\n-1 0\nc"


def pomsat(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pomsat", *args], capture_output=True, text=True, timeout=300)


def evil_model(tmp_path: Path, file_name: str = "m3.yaml") -> Path:
    src = M3.read_text()
    lines = [f"name: {json.dumps(EVIL)}" if line.startswith("name:") else line for line in src.splitlines()]
    path = tmp_path / file_name
    path.write_text("\n".join(lines) + "\n")
    assert load_model(str(path)).name == EVIL
    return path


@pytest.mark.parametrize("solver", ["minisat", "kissat", "cadical"])
@pytest.mark.parametrize("where", ["model name", "file name"])
def test_injected_name_is_still_winning(tmp_path: Path, solver: str, where: str) -> None:
    if shutil.which(solver) is None and solver != "kissat":
        pytest.skip(f"{solver} not installed")
    model = evil_model(tmp_path, EVIL + ".yaml" if where == "file name" else "m3.yaml")
    proc = pomsat("solve", str(model), "--solver", solver, "--encoding", "rank", "--json",
                  "--workdir", str(tmp_path / "work"))
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert result["answer"] == "winning" and result["verified"] is True, result
    assert result["model"]["name"] == EVIL  # the record keeps the name itself (JSON escapes it)
    cnfs = sorted((tmp_path / "work").glob("*.cnf"))
    assert cnfs
    for cnf in cnfs:
        strict_check(cnf)  # raises at the first deviation from competition DIMACS
        head = cnf.read_text().split("p cnf", 1)[0].splitlines()
        assert all(line.startswith("c") for line in head)


def test_compile_comments_quote_names(tmp_path: Path) -> None:
    model = evil_model(tmp_path)
    out = tmp_path / "x.cnf"
    proc = pomsat("compile", str(model), "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    lines = out.read_text().splitlines()
    assert sum(line.startswith("p ") for line in lines) == 1
    assert f"c model {json.dumps(EVIL)} fingerprint" in "\n".join(lines)
    assert json.loads(out.with_name("x.map.json").read_text())["model"]["name"] == EVIL


def test_dimacs_comments_are_one_ascii_line_each(tmp_path: Path) -> None:
    from pomsat.compiler.dimacs import DimacsWriter

    w = DimacsWriter(tmp_path / "c.cnf", 1, 1, ["a\nb", "x\u2028y\x1b[2J", "caf\u00e9"])
    w.clause([1])
    w.close()
    raw = (tmp_path / "c.cnf").read_bytes()
    assert raw == b"c a\\nb\nc x\\u2028y\\u001b[2J\nc caf\\u00e9\np cnf 1 1\n1 0\n"


def test_drn_writer_quotes_the_name_and_refuses_unwritable_actions(tmp_path: Path) -> None:
    pomdp = load_model(str(evil_model(tmp_path)))
    out = tmp_path / "m.drn"
    write_drn(pomdp, out)
    assert "// Model: m3\\np cnf 1 2\\n1 0\\n-1 0\\nc\n" in out.read_text()
    assert load_model(str(out), targets=["label:goal"]).num_states == pomdp.num_states
    bad = tmp_path / "bad.yaml"
    bad.write_text(M3.read_text().replace("[a, b]", '[a, "b\\n\\tx"]').replace("b:", '"b\\n\\tx":'))
    with pytest.raises(UsageError) as err:
        write_drn(load_model(str(bad)), tmp_path / "bad.drn")
    assert str(err.value).startswith('action "b\\n\\tx" cannot be written to DRN')
    assert not (tmp_path / "bad.drn").exists()


def test_report_cells_stay_on_one_line() -> None:
    assert md_escape("a\n| b | <script>") == "a\\n\\| b \\| &lt;script>"
    assert "\n" not in tex_escape("x\n\\input{/etc/passwd}")
    assert tex_escape("a\nb") == "a\\textbackslash{}nb"


def test_error_messages_are_one_line(tmp_path: Path) -> None:
    missing = tmp_path / "no\nsuch.yaml"
    proc = pomsat("solve", str(missing))
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "no\\nsuch.yaml" in proc.stderr


def test_run_prints_solver_messages_as_one_comment_line() -> None:
    from pomsat.runners.cli.commands.run import print_competition
    from pomsat.runners.solvers.run import SolverResult
    import contextlib
    import io

    res = SolverResult(status="ERROR", solver="x", version="1\ns SATISFIABLE", argv=[], wall_s=0, cpu_s=0,
                       peak_rss_mb=0, returncode=1, signal=None, message="boom\ns SATISFIABLE\nv 1 0")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        print_competition(res)
    lines = buf.getvalue().splitlines()
    assert [line for line in lines if not line.startswith("c ")] == ["s UNKNOWN"], lines


def test_text_doctests() -> None:
    assert doctest.testmod(text).failed == 0
