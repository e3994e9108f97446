"""pomsat report: Markdown/LaTeX tables, CSV and PNG plots from records alone; wrong answers in red."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from pomsat.runners.experiments.bench import bench
from pomsat.runners.experiments.records import load_records, write_record
from pomsat.runners.solvers.registry import load_registry
from pomsat.runners.report.render import render_report
from pomsat.runners.experiments.suite import load_suite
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
    assert r"\multicolumn{3}{c|}{kissat}" in tex and r"\multicolumn{3}{c}{explicit}" in tex  # the suite's order
    assert tex.count(r"\\") >= 6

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


# -- configuration order, one time measure, speed-ups, contradictions, layouts ----------------------
from pomsat.runners.report import plots  # noqa: E402  (matplotlib is checked above)
from pomsat.runners.experiments.bench import pending_tasks  # noqa: E402
from pomsat.runners.experiments.records import RECORDS_DIR, existing_record, record_path  # noqa: E402
from pomsat.runners.report.summary import (RESOLUTION_S, TIME_LABEL, build_table, compare,  # noqa: E402
                                   contradictions)
from pomsat.runners.experiments.suite import expand  # noqa: E402


def cls_record(task: str, config: str, answer: str, total_s: float, *, kind: str = "fsc", memory: int = 1,
               controller: str = "obs", order: int | None = None, explicit: bool = False,
               solve_s: float | None = None) -> dict:
    """A record of one class (or of the explicit algorithm) with a whole-task time."""
    r = fake(task, config, answer, total_s, 1)
    r["config"] = ({"name": config, "explicit": True} if explicit else
                   {"name": config, "explicit": False, "solver": "kissat", "encoding": "rank", "strategy": kind,
                    "memory": memory, "controller": controller})
    if order is not None:
        r["config"]["order"] = order
    r["class"] = None if explicit else {"kind": kind, "memory": memory, "controller": controller,
                                        "deterministic": False}
    r["times"] = {"load_s": 0.1, "compile_s": 0.2, "solve_s": total_s if solve_s is None else solve_s,
                  "verify_s": 0.0, "total_s": total_s}
    if explicit:
        r["status"] = "EXPLICIT"
    return r


def write_all(folder: Path, records: list[dict]) -> Path:
    for r in records:
        write_record(folder / RECORDS_DIR / f"{r['task']}.json", r)
    return folder


def test_configurations_in_the_suites_order_and_the_scatter_pair(tmp_path: Path) -> None:
    recs = [cls_record(i, c, "winning", t, order=o)
            for i in ("m1", "m2") for c, o, t in (("zeta", 0, 2.0), ("alpha", 1, 1.0), ("mid", 2, 3.0))]
    folder = write_all(tmp_path / "ordered", recs)
    assert build_table(recs).configs == ["zeta", "alpha", "mid"]  # not alphabetical
    files = render_report(folder, tmp_path / "out")
    md = files.markdown.read_text()
    assert "## alpha against zeta" in md  # the suite's first two
    header = next(line for line in md.splitlines() if line.startswith("| Instance |"))
    assert header.index("zeta") < header.index("alpha") < header.index("mid")
    out = subprocess.run([sys.executable, "-m", "pomsat", "report", str(folder), "--out", str(tmp_path / "p"),
                          "--pair", "mid", "alpha"], capture_output=True, text=True, timeout=120, cwd=REPO)
    assert out.returncode == 0, out.stderr
    assert "## alpha against mid" in (tmp_path / "p" / "report.md").read_text()
    # records without a position: a suite file gives the order
    for r in recs:
        del r["config"]["order"]
    assert build_table(recs).configs == ["alpha", "mid", "zeta"]
    assert build_table(recs, ["mid", "zeta", "alpha"]).configs == ["mid", "zeta", "alpha"]


def test_suite_files_give_each_configuration_its_position(tmp_path: Path) -> None:
    suite_path = tmp_path / "s.yaml"
    suite_path.write_text(textwrap.dedent(f"""\
        name: s
        instances: [{{model: {EXAMPLES / 'paper-m3.yaml'}}}]
        configurations: [{{name: zz, solver: kissat}}, {{name: aa, explicit: true}}]
        """))
    tasks = expand(load_suite(suite_path))
    assert [(t.config["name"], t.config["order"]) for t in tasks] == [("zz", 0), ("aa", 1)]
    from pomsat.runners.report.summary import suite_order
    assert suite_order(suite_path) == ["zz", "aa"]


def test_one_time_measure_floored_speedups_over_questions_both_decided(tmp_path: Path) -> None:
    # "a" is the explicit algorithm: its time is the whole task too, not the algorithm's own
    recs = [cls_record("q1", "a", "winning", 0.001, explicit=True, solve_s=0.0005),
            cls_record("q1", "b", "winning", 0.002),
            cls_record("q2", "a", "winning", 1.0, explicit=True, solve_s=0.1),
            cls_record("q2", "b", "winning", 0.5, solve_s=0.4),
            cls_record("q3", "a", "winning", 4.0, explicit=True), cls_record("q3", "b", "winning", 1.0),
            cls_record("q4", "a", "unknown", 100.0, explicit=True), cls_record("q4", "b", "winning", 3.0),
            cls_record("q5", "a", "losing", 2.0, explicit=True), cls_record("q5", "b", "winning", 1.0)]
    table = build_table(recs)
    assert table.cell("q2", "a").time_s == 1.0 and table.cell("q2", "b").time_s == 0.5  # total_s
    comp = compare(table, "a", "b")
    # q1: 0.01 / 0.01 (both floored) = 1; q2: 2; q3: 4 -> median 2; q4: only b; q5: answers differ
    assert comp.median_speedup == 2.0 and RESOLUTION_S == 0.01
    assert (comp.both, comp.disagree, comp.only_best, comp.only_baseline) == (4, 1, 1, 0)
    files = render_report(write_all(tmp_path / "t", recs), tmp_path / "out")
    md = files.markdown.read_text()
    assert TIME_LABEL in md and "floored at 0.01 s" in md and "2.00x" in md
    frame = pd.read_csv(files.csv)
    assert sorted(frame.loc[frame["config"] == "a", "time_s"]) == [0.001, 1.0, 2.0, 4.0, 100.0]


def test_contradicting_configurations_are_flagged(tmp_path: Path) -> None:
    recs = [
        # blind (paper controller, one memory state) loses, memoryless wins: no contradiction
        cls_record("ok", "blind", "no-strategy", 1.0, controller="paper"),
        cls_record("ok", "memoryless", "winning", 1.0, kind="memoryless"),
        cls_record("ok", "fsc2", "winning", 1.0, memory=2),
        cls_record("ok", "explicit", "winning", 1.0, explicit=True),
        # memoryless wins where two memory states (a larger class) are said to lose
        cls_record("bad", "blind", "no-strategy", 1.0, controller="paper"),
        cls_record("bad", "memoryless", "winning", 1.0, kind="memoryless"),
        cls_record("bad", "fsc2", "no-strategy", 1.0, memory=2),
        cls_record("bad", "explicit", "winning", 1.0, explicit=True),
        # the explicit algorithm says no strategy of any kind, yet one configuration wins
        cls_record("worse", "blind", "winning", 1.0, controller="paper"),
        cls_record("worse", "explicit", "losing", 1.0, explicit=True),
    ]
    found = {(c.instance, c.winning, c.losing) for c in contradictions(build_table(recs))}
    assert found == {("bad", "memoryless", "fsc2"), ("worse", "blind", "explicit")}
    files = render_report(write_all(tmp_path / "c", recs), tmp_path / "out")
    md = files.markdown.read_text()
    assert "CONTRADICTIONS: 2" in md and "## <span style=\"color:red\">Contradictions</span>" in md
    bad = next(line for line in md.splitlines() if line.startswith("| bad |"))
    ok = next(line for line in md.splitlines() if line.startswith("| ok |"))
    assert bad.count("CONTRADICTED") == 2 and "CONTRADICTED" not in ok
    assert "% CONTRADICTIONS" in files.latex.read_text()


def test_styles_tell_a_dozen_and_more_configurations_apart(tmp_path: Path) -> None:
    styles = [plots.style(i) for i in range(40)]
    assert len({(s["color"], s["marker"], s["linestyle"]) for s in styles}) == 40
    assert len({s["color"] for s in styles[:20]}) == 20 and len({s["marker"] for s in styles[:10]}) == 10
    recs = [cls_record(f"i{n}", f"conf{c:02d}", "winning", 0.1 * (c + 1) * (n + 1), order=c)
            for c in range(14) for n in range(4)]
    files = render_report(write_all(tmp_path / "many", recs), tmp_path / "out")
    height, width = mpimg.imread(files.cactus).shape[:2]
    assert width > 900 and height > 450


def test_records_folder_and_the_old_flat_layout(tmp_path: Path) -> None:
    """bench writes records/; report and bench read the old flat layout too; records/ wins."""
    suite_path = tmp_path / "lay.yaml"
    suite_path.write_text(textwrap.dedent(f"""\
        name: lay
        instances: [{{model: {EXAMPLES / 'paper-m3.yaml'}}}, {{model: {EXAMPLES / 'paper-m2.yaml'}}}]
        configurations: [{{name: ex, explicit: true}}]
        """))
    suite = load_suite(suite_path)
    m3, m2 = expand(suite)
    results = tmp_path / "results"
    assert record_path(results, m3) == results / "lay" / "records" / f"{m3.id}.json"
    old = fake("paper-m3", "ex", "winning", 1.0, 1, suite="lay")
    old["task"] = m3.id
    write_record(results / "lay" / f"{m3.id}.json", old)  # the old layout
    assert existing_record(results, m3) == results / "lay" / f"{m3.id}.json"
    assert pending_tasks([m3, m2], results, force=False) == ([m2], 1)  # not run again
    assert [r["task"] for r in load_records(results / "lay")] == [m3.id]
    newer = {**old, "answer": "losing", "finished": "later"}
    write_record(record_path(results, m3), newer)
    assert existing_record(results, m3) == record_path(results, m3)
    assert [r["answer"] for r in load_records(results / "lay")] == ["losing"]  # one record, records/ wins
    summary = bench(suite, results, jobs=1, progress=False)
    assert (summary.ran, summary.skipped) == (1, 1)
    assert (results / "lay" / "records" / f"{m2.id}.json").is_file()
    assert not (results / "lay" / f"{m2.id}.json").exists()
    files = render_report(results / "lay")
    assert files.markdown.parent == results / "lay"  # generated beside records/
    assert {r["task"] for r in load_records(results / "lay")} == {m3.id, m2.id}


def test_paper_layout_from_records(tmp_path: Path) -> None:
    def rec(inst: str, conf: str, answer: str, t: float, status: str, suite: str = "paper", **kw: object) -> dict:
        r = cls_record(inst, conf, answer, t, controller="paper", **kw)
        r.update(status=status, suite=suite, complete=answer == "no-strategy")
        r["instance"]["states"] = 3573
        return r
    recs = [rec("hallway-HW1", "paper-mu1", "unknown", 40.0, "UNSAT"),  # UNSAT at the paper's k: no proof
            rec("hallway-HW1", "best-mu1", "no-strategy", 2.0, "UNSAT"),
            rec("hallway-HW1", "paper-mu2", "unknown", 120.0, "TIMEOUT", memory=2),
            rec("hallway-HW1", "best-mu2", "winning", 5.0, "SAT", memory=2),
            rec("hallway-HW1", "explicit", "unknown", 120.0, "TIMEOUT", explicit=True)]
    nopre = [rec("hallway-HW1", "paper-mu1", "unknown", 1.0, "UNSAT", suite="paper-nopre")]
    folder = write_all(tmp_path / "paper", recs)
    write_all(tmp_path / "paper-nopre", nopre)
    out = subprocess.run([sys.executable, "-m", "pomsat", "report", str(folder), "--layout", "paper",
                          "--also", str(tmp_path / "paper-nopre")], capture_output=True, text=True, timeout=120,
                         cwd=tmp_path)  # not the checkout: the paper's tables are found all the same
    assert out.returncode == 0, out.stderr
    md = (folder / "paper.md").read_text()
    hw1 = next(line for line in md.splitlines() if line.startswith("| HW1 |"))
    assert "| 3573 / 3573 | 128.9 | – (TO) | 1 | 0.1 | 40.00 UNSAT@k (no proof) | 2.00 UNSAT (complete) | 20.0× |" in hw1
    assert "| 1.00 UNSAT@k (no proof) | 0.5× |" in hw1  # the paper-nopre columns
    assert "| – (TO) | 5.00 SAT ✓ |  |" in hw1
    assert "## Escape" not in md  # no records of that family
    assert "over the 1 questions both decided: **20.0×**" in md and "None: no configuration" in md
    assert (folder / "paper-scatter.png").is_file() and (folder / "report.md").is_file()
    bad = subprocess.run([sys.executable, "-m", "pomsat", "report", str(folder), "--layout", "paper",
                          "--paper-tables", str(tmp_path / "nope.csv")], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "nope.csv" in bad.stderr and "Traceback" not in bad.stderr
    bad = subprocess.run([sys.executable, "-m", "pomsat", "report", str(folder), "--also", str(folder)],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "--layout paper" in bad.stderr
