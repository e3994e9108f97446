"""pomsat report: Markdown/LaTeX tables, CSV and PNG plots from records alone; wrong answers in red."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from pomsat.runners.bench import bench
from pomsat.runners.records import load_records, write_record
from pomsat.runners.registry import load_registry
from pomsat.runners.report import render_report
from pomsat.runners.suite import load_suite
from pomsat.compiler.errors import UsageError

pd = pytest.importorskip("pandas")
mpimg = pytest.importorskip("matplotlib.image")

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "examples"


def needs(*names: str) -> None:
    registry = load_registry()
    missing = [n for n in names if registry.get(n).resolve() is None]
    if missing:
        pytest.skip(f"solver binaries not installed: {', '.join(missing)}")


@pytest.fixture(scope="module")
def wrong_suite_results(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Real runs of a suite whose `expected` for M1 is wrong (M1 is winning): a wrong verdict."""
    needs("kissat", "minisat")
    tmp = tmp_path_factory.mktemp("report")
    suite_path = tmp / "wrongish.yaml"
    suite_path.write_text(textwrap.dedent(f"""\
        name: wrongish
        limits: {{time_s: 10, mem_mb: 1024}}
        repetitions: 2
        instances:
          - {{model: {EXAMPLES / 'paper-m1.yaml'}, expected: no-strategy}}
          - {{model: {EXAMPLES / 'paper-m2.yaml'}, expected: no-strategy}}
          - {{model: {EXAMPLES / 'paper-m3.yaml'}, expected: winning}}
          - {{model: {EXAMPLES / 'paper-m3.yaml'}, name: m3_no_expectation}}
        configurations:
          - {{name: kissat, solver: kissat}}
          - {{name: minisat, solver: minisat}}
          - {{name: explicit, explicit: true}}
        """))
    summary = bench(load_suite(suite_path), tmp / "results", jobs=2, progress=False)
    assert summary.ran == 4 * 3 * 2
    return tmp / "results" / "wrongish"


def test_report_renders_every_output_and_shows_the_wrong_answer_in_red(wrong_suite_results: Path, tmp_path: Path) -> None:
    records = load_records(wrong_suite_results)
    wrong = [r for r in records if r["verdict"] == "wrong"]
    assert {r["instance"]["name"] for r in wrong} == {"paper-m1"} and len(wrong) == 6
    files = render_report(wrong_suite_results, tmp_path / "out", baseline="minisat", best="kissat")
    assert {p.name for p in files.paths()} == {"report.md", "report.tex", "results.csv", "cactus.png", "scatter.png"}

    md = files.markdown.read_text()
    m1_row = next(line for line in md.splitlines() if line.startswith("| paper-m1 |"))
    assert m1_row.count('<span style="color:red">**WRONG: winning (expected no-strategy)**</span>') == 3
    m3_row = next(line for line in md.splitlines() if line.startswith("| paper-m3 |"))
    assert "color:red" not in m3_row and "WRONG" not in m3_row and "verified" in m3_row
    assert "| m3_no_expectation | 4 |" in md
    assert "Wrong answers" in md and "paper-m1__kissat__r1" in md
    m2_row = next(line for line in md.splitlines() if line.startswith("| paper-m2 |"))
    assert "no-strategy" in m2_row and "complete" in m2_row and "losing" in m2_row

    tex = files.latex.read_text()
    m1_tex = next(line for line in tex.splitlines() if line.startswith("paper-m1 &"))
    assert m1_tex.count(r"\textcolor{red}{\textbf{WRONG: winning (expected no-strategy)}}") == 3
    assert r"m3\_no\_expectation & 4" in tex  # escaped for LaTeX
    assert r"\multicolumn{3}{c|}{explicit}" in tex and tex.count(r"\\") >= 6

    frame = pd.read_csv(files.csv)
    assert len(frame) == len(records) == 24
    assert set(frame["verdict"]) == {"right", "wrong", "unverified"}
    assert set(frame.loc[frame["verdict"] == "wrong", "instance"]) == {"paper-m1"}
    assert set(frame["config"]) == {"kissat", "minisat", "explicit"}
    assert (frame["states"] > 0).all() and frame["time_s"].notna().all()
    assert set(frame.loc[frame["config"] == "explicit", "status"]) == {"EXPLICIT"}

    for png in (files.cactus, files.scatter):
        assert png is not None and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        height, width = mpimg.imread(png).shape[:2]
        assert width > 300 and height > 300


def test_report_command_line(wrong_suite_results: Path, tmp_path: Path) -> None:
    out = subprocess.run([sys.executable, "-m", "pomsat", "report", str(wrong_suite_results), "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=120, cwd=REPO)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "report.md").read_text().startswith("# pomsat report: wrongish")
    assert str(tmp_path / "scatter.png") in out.stdout
    bad = subprocess.run([sys.executable, "-m", "pomsat", "report", str(wrong_suite_results), "--baseline", "nope",
                          "--best", "kissat", "--out", str(tmp_path)], capture_output=True, text=True, timeout=120, cwd=REPO)
    assert bad.returncode == 2 and "no configuration 'nope'" in bad.stderr


def fake(task: str, config: str, answer: str, solve_s: float, rep: int, **extra: object) -> dict:
    """A record as run_task writes it, reduced to what the report reads."""
    base = {
        "schema": 1, "task": f"{task}__{config}__r{rep}", "suite": "fake", "repetition": rep,
        "instance": {"name": task, "states": 7, "source": task, "fingerprint": "f"},
        "config": {"name": config, "explicit": False, "solver": "kissat", "encoding": "layered",
                   "strategy": "memoryless"},
        "status": "SAT" if answer == "winning" else ("TIMEOUT" if answer == "unknown" else "UNSAT"),
        "answer": answer, "complete": answer != "unknown", "verified": answer == "winning",
        "expected": None, "verdict": "unverified" if answer != "unknown" else "unknown",
        "times": {"solve_s": solve_s, "total_s": solve_s}, "limits": {"time_s": 100, "mem_mb": None},
        "finished": "now",
    }
    base.update(extra)
    return base


def test_medians_over_repetitions_and_timeouts_from_hand_made_records(tmp_path: Path) -> None:
    folder = tmp_path / "fake"
    recs = [fake("big", "a", "winning", t, i + 1) for i, t in enumerate((1.0, 7.0, 3.0))]
    recs += [fake("big", "b", "winning", t, i + 1) for i, t in enumerate((0.5, 0.25, 0.75))]
    recs += [fake("slow", "a", "unknown", 100.0, 1), fake("slow", "b", "no-strategy", 42.0, 1)]
    for r in recs:
        write_record(folder / f"{r['task']}.json", r)
    files = render_report(folder, tmp_path / "out")
    md = files.markdown.read_text()
    big = next(line for line in md.splitlines() if line.startswith("| big |"))
    assert "| winning | 3.00 | verified |" in big and "| winning | 0.50 | verified |" in big
    slow = next(line for line in md.splitlines() if line.startswith("| slow |"))
    assert "| - (TIMEOUT) | - |" in slow and "| no-strategy | 42.0 | complete |" in slow
    frame = pd.read_csv(files.csv)
    assert sorted(frame.loc[frame["instance"] == "big", "time_s"]) == [0.25, 0.5, 0.75, 1.0, 3.0, 7.0]
    # the scatter defaults to the first two configurations; one configuration alone has none
    assert files.scatter is not None
    single = tmp_path / "single"
    r = copy.deepcopy(recs[0])
    write_record(single / f"{r['task']}.json", r)
    alone = render_report(single)
    assert alone.scatter is None and any("single configuration" in n for n in alone.notes)
    with pytest.raises(UsageError, match="both"):
        render_report(folder, tmp_path / "x", baseline="a")
    with pytest.raises(UsageError, match="no run records"):
        render_report(tmp_path / "out")
    json.loads((folder / f"{recs[0]['task']}.json").read_text())  # the inputs are untouched JSON
