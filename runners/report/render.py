"""Every output of ``pomsat report``, rendered from the records: tables, CSV, the paper layout, plots.

The tables, cells and comparisons are :mod:`pomsat.runners.report.summary`'s; the paper layout
(:mod:`pomsat.runners.report.paper`) and the plots (:mod:`pomsat.runners.report.plots`, matplotlib being an
optional extra) build on them. This module sits above all three, so none of them imports another
back.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from pomsat.compiler.files import write_atomic
from pomsat.compiler.errors import UsageError
from pomsat.runners.experiments.records import load_records
from pomsat.runners.report.summary import (LAYOUTS, RESOLUTION_S, TIME_KEY, TIME_LABEL, Comparison, build_table, compare,
                                   config_summary, contradictions, pick_pair, template_environment, time_limit,
                                   wrong_records, write_csv)


@dataclass
class ReportFiles:
    markdown: Path
    latex: Path
    csv: Path
    cactus: Path | None = None
    scatter: Path | None = None
    paper: Path | None = None
    paper_scatter: Path | None = None
    speed: Path | None = None
    notes: list[str] = field(default_factory=list)

    def paths(self) -> list[Path]:
        return [p for p in (self.markdown, self.latex, self.csv, self.paper, self.speed, self.cactus, self.scatter,
                            self.paper_scatter) if p is not None]


def render_report(results_dir: str | Path, out_dir: str | Path | None = None, baseline: str | None = None,
                  best: str | None = None, order: Sequence[str] | None = None, layout: str = "plain",
                  also: Sequence[str | Path] = (), paper_tables: str | Path | None = None,
                  fast: str | None = None) -> ReportFiles:
    """Render every output of the report from the records under ``results_dir``.

    ``baseline``/``best``: the scatter plot's pair (default: the first two configurations in the
    suite's order); ``order``: configuration names in the order to show them (e.g. from
    :func:`suite_order`). ``layout="paper"`` also writes ``paper.md``: the paper's tables
    (``paper_tables``, default ``runners/data/paper-tables.csv``) beside the measurements, with
    the runs of the results folders ``also`` (e.g. ``results/paper-nopre``) as extra columns.
    ``layout="speed"`` also writes ``speed.md`` (:mod:`pomsat.runners.report.speed`): the role
    ``fast`` against every other role.
    """
    if layout not in LAYOUTS:
        raise UsageError(f"unknown report layout {layout!r} (expected one of: {', '.join(LAYOUTS)})")
    results_dir = Path(results_dir)
    records = load_records(results_dir)
    if not records:
        raise UsageError(f"{results_dir}: no run records (*.json) found")
    out = Path(out_dir) if out_dir is not None else results_dir
    out.mkdir(parents=True, exist_ok=True)
    table = build_table(records, order)
    pair = pick_pair(table, baseline, best)
    comparison = compare(table, *pair) if pair else None
    suites = sorted({str(r.get("suite")) for r in records})
    found = contradictions(table)
    context = {
        "title": ", ".join(suites), "table": table, "summary": config_summary(table),
        "wrong": wrong_records(records), "comparison": comparison, "records": len(records),
        "time_limit": time_limit(records), "time_key": TIME_KEY, "time_label": TIME_LABEL,
        "resolution_s": RESOLUTION_S, "contradictions": found,
        "hosts": sorted({str(r.get("host")) for r in records}),
        "versions": sorted({str(r.get("pomsat_version")) for r in records}),
    }
    try:  # before the text: report.md names the plots only when they are drawn
        from pomsat.runners.report import plots  # noqa: PLC0415 - matplotlib, an optional extra
    except ImportError as exc:  # matplotlib is an optional extra
        plots, no_plots = None, exc
    context["plots"] = plots is not None
    env = template_environment()
    files = ReportFiles(markdown=out / "report.md", latex=out / "report.tex", csv=out / "results.csv")
    write_atomic(files.markdown, env.get_template("report.md.j2").render(**context), make_parents=False)
    write_atomic(files.latex, env.get_template("report.tex.j2").render(**context), make_parents=False)
    write_csv(records, files.csv)
    paper_pair = None
    if layout == "paper":
        from pomsat.runners.report import paper as report_paper  # noqa: PLC0415 - for this layout only

        paper_pair = Comparison("paper configuration", "pomsat's best")
        files.paper = report_paper.render(records, table, out / "paper.md", [load_records(a) for a in also],
                                          paper_tables, paper_pair)
    if layout == "speed":
        from pomsat.runners.report import speed as report_speed  # noqa: PLC0415 - for this layout only

        more = [r for folder in also for r in load_records(folder)]
        files.speed = report_speed.render([*records, *more], out / "speed.md", fast, table.configs)
    if plots is None:
        files.notes.append(f"no plots: {no_plots} (pip install matplotlib; in a clone of pomsat, pip install '.[plots]')")
        return files
    files.cactus = plots.cactus(table, out / "cactus.png", time_limit(records))
    if comparison is not None:
        files.scatter = plots.scatter(comparison, out / "scatter.png", time_limit(records))
    else:
        files.notes.append("no scatter plot: the records hold a single configuration")
    if paper_pair is not None and paper_pair.points:
        files.paper_scatter = plots.scatter(paper_pair, out / "paper-scatter.png", time_limit(records))
    return files
