"""``pomsat report``: tables, a CSV and plots from run records alone (docs/records.md).

Everything is computed from the JSON records under a results folder; nothing is re-run and the
suite file is not needed. Layout follows the paper's tables: one row per instance with its number
of states, then per configuration the answer, the time and how the answer is certified (a winning
strategy *verified* by the independent checker, a *complete* no-strategy proof, or the *explicit*
algorithm). Repetitions are summarised by their median time. The time is the solver's (the sum of
its runs' wall times; the algorithm's own time for the explicit configuration), as in the paper;
the CSV has every time.

A wrong answer (verdict ``wrong``: the answer contradicts the suite's ``expected``) is shown in red
with a WRONG marker in every table, and listed again below the tables: it is never hidden.

Outputs in ``out``: ``report.md``, ``report.tex`` (a table fragment needing booktabs and xcolor),
``results.csv`` (one row per record) and, when matplotlib is installed, ``cactus.png`` (instances
solved against time, one line per configuration) and ``scatter.png`` (two configurations against
each other, log axes, unsolved runs at the time limit).
"""

from __future__ import annotations

import csv
import re
import statistics
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import jinja2

from pomsat.compiler.encodings import NEEDS_K
from pomsat.compiler.errors import UsageError
from pomsat.compiler.text import one_line
from pomsat.runners.records import load_records
from pomsat.compiler.result import (ANSWER_UNKNOWN, DECIDED, EXPLICIT, RIGHT, UNVERIFIED, VERDICT_UNKNOWN, VERDICTS,
                                    WINNING, WRONG)

TEMPLATES = Path(__file__).resolve().parent / "templates"
TIME_KEY = "solve_s"

CSV_COLUMNS = (
    "task", "suite", "instance", "source", "states", "fingerprint", "config", "repetition",
    "explicit", "kind", "memory", "controller", "deterministic", "k", "encoding", "solver",
    "solver_version", "status", "answer", "complete", "verified", "expected", "verdict",
    "time_s", "load_s", "compile_s", "solve_s", "verify_s", "total_s", "cpu_s", "peak_rss_mb",
    "variables", "clauses", "attempts", "time_limit_s", "mem_limit_mb", "reason", "host",
    "pomsat_version", "started", "finished",
)


def natural_key(text: str) -> list[Any]:
    """``escape-10`` after ``escape-9``."""
    return [int(part) if part.isdigit() else part.lower() for part in re.split(r"(\d+)", text)]


def record_time(record: Mapping[str, Any]) -> float:
    return float((record.get("times") or {}).get(TIME_KEY) or 0.0)


def config_name(record: Mapping[str, Any]) -> str:
    return str((record.get("config") or {}).get("name") or "?")


def instance_name(record: Mapping[str, Any]) -> str:
    inst = record.get("instance") or {}
    return str(inst.get("name") or str(record["task"]).split("__")[0])


# -- cells ----------------------------------------------------------------------------------------
@dataclass
class Cell:
    """One instance under one configuration: its repetitions summarised."""

    records: list[Mapping[str, Any]]
    answer: str = ""
    time_s: float | None = None
    cert: str = ""
    wrong: bool = False
    expected: str | None = None
    solved: bool = False
    statuses: str = ""

    @staticmethod
    def of(records: list[Mapping[str, Any]]) -> "Cell":
        cell = Cell(records)
        answers = sorted({str(r.get("answer") or ANSWER_UNKNOWN) for r in records})
        cell.answer = "/".join(answers)
        cell.time_s = statistics.median(record_time(r) for r in records)
        cell.wrong = any(r.get("verdict") == WRONG for r in records)
        cell.expected = next((r.get("expected") for r in records if r.get("expected")), None)
        cell.solved = all(r.get("answer") in DECIDED for r in records) and not cell.wrong
        cell.statuses = "/".join(sorted({str(r.get("status")) for r in records}))
        if len(answers) == 1 and answers[0] in DECIDED:
            if all(r.get("status") == EXPLICIT for r in records):
                cell.cert = "explicit"
            elif answers[0] == WINNING and all(r.get("verified") for r in records):
                cell.cert = "verified"
            elif answers[0] != WINNING and all(r.get("complete") for r in records):
                cell.cert = "complete"
        return cell

    @property
    def decided(self) -> bool:
        return self.answer in DECIDED

    def answer_text(self) -> str:
        """The answer, or for an undecided cell the statuses (the paper's "-" with the reason)."""
        if self.decided or "/" in self.answer:
            return self.answer
        return f"- ({self.statuses})"

    def shown_time(self) -> float | None:
        """The time a table shows: none ("-", as in the paper) when nothing was decided."""
        return self.time_s if self.decided else None

    def wrong_text(self) -> str:
        return f"WRONG: {self.answer}" + (f" (expected {self.expected})" if self.expected else "")


@dataclass
class Table:
    instances: list[str]
    configs: list[str]
    states: dict[str, Any]
    cells: dict[tuple[str, str], Cell]
    config_labels: dict[str, str] = field(default_factory=dict)

    def cell(self, instance: str, config: str) -> Cell | None:
        return self.cells.get((instance, config))


def config_label(record: Mapping[str, Any]) -> str:
    c = record.get("config") or {}
    if c.get("explicit"):
        return "explicit belief-support algorithm"
    cls = c.get("strategy", "memoryless")
    if cls == "fsc":
        cls = f"fsc, memory {c.get('memory')}, {c.get('controller')} controller"
    if c.get("deterministic"):
        cls += ", deterministic"
    k = f", k {c.get('k')}" if c.get("encoding") in NEEDS_K else ""
    return f"{c.get('solver')}, {c.get('encoding')} encoding, {cls}{k}"


def build_table(records: Sequence[Mapping[str, Any]]) -> Table:
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    states: dict[str, Any] = {}
    labels: dict[str, str] = {}
    for r in records:
        inst, conf = instance_name(r), config_name(r)
        groups.setdefault((inst, conf), []).append(r)
        st = (r.get("instance") or {}).get("states")
        if st is not None or inst not in states:
            states[inst] = st
        labels.setdefault(conf, config_label(r))
    instances = sorted({i for i, _ in groups}, key=natural_key)
    configs = sorted({c for _, c in groups}, key=natural_key)
    cells = {key: Cell.of(sorted(rs, key=lambda r: int(r.get("repetition") or 0))) for key, rs in groups.items()}
    return Table(instances, configs, states, cells, labels)


# -- summaries ------------------------------------------------------------------------------------
def config_summary(table: Table) -> list[dict[str, Any]]:
    rows = []
    for conf in table.configs:
        cells = [c for (i, k), c in table.cells.items() if k == conf]
        records = [r for c in cells for r in c.records]
        solved_times = [c.time_s or 0.0 for c in cells if c.solved]
        statuses: dict[str, int] = {}
        for r in records:
            statuses[str(r.get("status"))] = statuses.get(str(r.get("status")), 0) + 1
        rows.append({
            "config": conf, "label": table.config_labels.get(conf, ""), "tasks": len(records),
            "instances": len(cells), "solved": len(solved_times),
            **{v: sum(r.get("verdict") == v for r in records) for v in VERDICTS},
            "time_solved_s": sum(solved_times),
            "statuses": ", ".join(f"{k} {v}" for k, v in sorted(statuses.items())),
        })
    return rows


def wrong_records(records: Iterable[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    return sorted((r for r in records if r.get("verdict") == WRONG), key=lambda r: str(r["task"]))


@dataclass
class Comparison:
    baseline: str
    best: str
    both: int = 0
    only_baseline: int = 0
    only_best: int = 0
    median_speedup: float | None = None
    points: list[tuple[str, float | None, float | None, bool]] = field(default_factory=list)


def compare(table: Table, baseline: str, best: str) -> Comparison:
    comp = Comparison(baseline, best)
    speedups = []
    for inst in table.instances:
        a, b = table.cell(inst, baseline), table.cell(inst, best)
        if a is None or b is None:
            continue
        ta = a.time_s if a.solved else None
        tb = b.time_s if b.solved else None
        comp.points.append((inst, ta, tb, a.wrong or b.wrong))
        if ta is not None and tb is not None:
            comp.both += 1
            speedups.append(max(ta, 1e-6) / max(tb, 1e-6))
        elif ta is not None:
            comp.only_baseline += 1
        elif tb is not None:
            comp.only_best += 1
    if speedups:
        comp.median_speedup = statistics.median(speedups)
    return comp


def pick_pair(table: Table, baseline: str | None, best: str | None) -> tuple[str, str] | None:
    if (baseline is None) != (best is None):
        raise UsageError("give both --baseline CONFIG and --best CONFIG, or neither")
    for name in (baseline, best):
        if name is not None and name not in table.configs:
            raise UsageError(f"no configuration {name!r} in the records (known: {', '.join(table.configs)})")
    if baseline is not None and best is not None:
        return baseline, best
    return (table.configs[0], table.configs[1]) if len(table.configs) >= 2 else None


# -- CSV --------------------------------------------------------------------------------------------
def csv_row(r: Mapping[str, Any]) -> dict[str, Any]:
    inst = r.get("instance") or {}
    conf = r.get("config") or {}
    cls = r.get("class") or {}
    times = r.get("times") or {}
    limits = r.get("limits") or {}
    cnf = r.get("cnf") or {}
    solver = r.get("solver") or {}
    return {
        "task": r.get("task"), "suite": r.get("suite"), "instance": instance_name(r),
        "source": inst.get("source"), "states": inst.get("states"), "fingerprint": inst.get("fingerprint"),
        "config": config_name(r), "repetition": r.get("repetition"), "explicit": bool(conf.get("explicit")),
        "kind": cls.get("kind", conf.get("strategy")), "memory": cls.get("memory", conf.get("memory")),
        "controller": cls.get("controller", conf.get("controller")),
        "deterministic": cls.get("deterministic", conf.get("deterministic")), "k": r.get("k"),
        "encoding": r.get("encoding"), "solver": solver.get("name"), "solver_version": solver.get("version"),
        "status": r.get("status"), "answer": r.get("answer"), "complete": r.get("complete"),
        "verified": r.get("verified"), "expected": r.get("expected"), "verdict": r.get("verdict"),
        "time_s": record_time(r), "load_s": times.get("load_s"), "compile_s": times.get("compile_s"),
        "solve_s": times.get("solve_s"), "verify_s": times.get("verify_s"), "total_s": times.get("total_s"),
        "cpu_s": r.get("cpu_s"), "peak_rss_mb": r.get("peak_rss_mb"), "variables": cnf.get("variables"),
        "clauses": cnf.get("clauses"), "attempts": len(r.get("attempts") or []),
        "time_limit_s": limits.get("time_s"), "mem_limit_mb": limits.get("mem_mb"),
        "reason": r.get("reason"), "host": r.get("host"), "pomsat_version": r.get("pomsat_version"),
        "started": r.get("started"), "finished": r.get("finished"),
    }


def write_csv(records: Sequence[Mapping[str, Any]], path: Path) -> None:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=CSV_COLUMNS)
        writer.writeheader()
        for r in records:
            writer.writerow({k: ("" if v is None else v) for k, v in csv_row(r).items()})


# -- text tables ------------------------------------------------------------------------------------
_TEX_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
                "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}"}


def tex_escape(text: Any) -> str:
    """LaTeX-safe text on one line (a newline in a name must not end a ``%`` comment)."""
    return "".join(_TEX_SPECIAL.get(ch, ch) for ch in one_line(text))


def md_escape(text: Any) -> str:
    """Markdown-table-safe text on one line: no cell separator, no raw HTML."""
    return one_line(text).replace("|", "\\|").replace("<", "&lt;")


def fmt_time(seconds: float | None) -> str:
    if seconds is None:
        return "-"
    if seconds < 10:
        return f"{seconds:.2f}"
    return f"{seconds:.1f}"


def md_cells(cell: Cell | None) -> str:
    """The three Markdown cells (answer, time, certificate) of one configuration; wrong in red."""
    if cell is None:
        return " n/a | | "
    if cell.wrong:
        red = '<span style="color:red">{}</span>'
        return (f" {red.format('**' + md_escape(cell.wrong_text()) + '**')} | {red.format(fmt_time(cell.time_s))} "
                f"| {red.format(cell.cert or '-')} ")
    return f" {md_escape(cell.answer_text())} | {fmt_time(cell.shown_time())} | {cell.cert} "


def tex_cells(cell: Cell | None) -> str:
    """The three LaTeX cells of one configuration; a wrong answer in red."""
    if cell is None:
        return "n/a & & "
    if cell.wrong:
        return (f"\\textcolor{{red}}{{\\textbf{{{tex_escape(cell.wrong_text())}}}}} & "
                f"\\textcolor{{red}}{{{fmt_time(cell.time_s)}}} & \\textcolor{{red}}{{{cell.cert or '-'}}}")
    return f"{tex_escape(cell.answer_text())} & {fmt_time(cell.shown_time())} & {cell.cert}"


def _environment() -> jinja2.Environment:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), autoescape=False,
                             undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
                             keep_trailing_newline=True)
    env.filters.update(tex=tex_escape, md=md_escape, line=one_line, time=fmt_time)
    env.globals.update(md_cells=md_cells, tex_cells=tex_cells)
    return env


def time_limit(records: Sequence[Mapping[str, Any]]) -> float | None:
    limits = [float((r.get("limits") or {}).get("time_s")) for r in records
              if (r.get("limits") or {}).get("time_s") is not None]
    return max(limits) if limits else None


@dataclass
class ReportFiles:
    markdown: Path
    latex: Path
    csv: Path
    cactus: Path | None = None
    scatter: Path | None = None
    notes: list[str] = field(default_factory=list)

    def paths(self) -> list[Path]:
        return [p for p in (self.markdown, self.latex, self.csv, self.cactus, self.scatter) if p is not None]


def render_report(results_dir: str | Path, out_dir: str | Path | None = None, baseline: str | None = None,
                  best: str | None = None) -> ReportFiles:
    """Render every output of the report from the records under ``results_dir``."""
    results_dir = Path(results_dir)
    records = load_records(results_dir)
    if not records:
        raise UsageError(f"{results_dir}: no run records (*.json) found")
    out = Path(out_dir) if out_dir is not None else results_dir
    out.mkdir(parents=True, exist_ok=True)
    table = build_table(records)
    pair = pick_pair(table, baseline, best)
    comparison = compare(table, *pair) if pair else None
    suites = sorted({str(r.get("suite")) for r in records})
    context = {
        "title": ", ".join(suites), "table": table, "summary": config_summary(table),
        "wrong": wrong_records(records), "comparison": comparison, "records": len(records),
        "time_limit": time_limit(records), "time_key": TIME_KEY,
        "hosts": sorted({str(r.get("host")) for r in records}),
        "versions": sorted({str(r.get("pomsat_version")) for r in records}),
    }
    env = _environment()
    files = ReportFiles(markdown=out / "report.md", latex=out / "report.tex", csv=out / "results.csv")
    files.markdown.write_text(env.get_template("report.md.j2").render(**context), encoding="utf-8")
    files.latex.write_text(env.get_template("report.tex.j2").render(**context), encoding="utf-8")
    write_csv(records, files.csv)
    try:
        from pomsat.runners import plots
    except ImportError as exc:  # matplotlib is an optional extra
        files.notes.append(f"no plots: {exc} (pip install 'pomsat[plots]')")
        return files
    files.cactus = plots.cactus(table, out / "cactus.png", time_limit(records))
    if comparison is not None:
        files.scatter = plots.scatter(comparison, out / "scatter.png", time_limit(records))
    else:
        files.notes.append("no scatter plot: the records hold a single configuration")
    return files
