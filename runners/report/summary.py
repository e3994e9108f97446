"""``pomsat report``: tables, a CSV and plots from run records alone (docs/records.md).

Everything is computed from the JSON records under a results folder; nothing is re-run and the
suite file is not needed. Layout follows the paper's tables: one row per instance with its number
of states, then per configuration the answer, the time and how the answer is certified (a winning
strategy *verified* by the independent checker, a *complete* no-strategy proof, or the *explicit*
algorithm). Repetitions are summarised by their median time. Every table, plot and ratio uses one
measure for every configuration, the explicit algorithm included: the whole task's wall-clock time
(``times.total_s``: load + compile + solve + verify); the CSV has every time.

Configurations are shown in the suite's order (the records' ``config.order``, or a suite file's
order, else by name). Speed-ups are medians over the questions both configurations decided with
the same answer, each time floored at :data:`RESOLUTION_S`. Configurations whose answers
contradict each other on one instance — a winning answer for a class contained in a class another
configuration (or the explicit algorithm) proved hopeless — are flagged (:func:`contradictions`).

A wrong answer (verdict ``wrong``: the answer contradicts the suite's ``expected``) is shown in red
with a WRONG marker in every table, and listed again below the tables: it is never hidden.

Outputs in ``out``: ``report.md``, ``report.tex`` (a table fragment needing booktabs and xcolor),
``results.csv`` (one row per record) and, when matplotlib is installed, ``cactus.png`` (instances
solved against time, one line per configuration) and ``scatter.png`` (two configurations against
each other, log axes, unsolved runs at the time limit). ``layout="paper"`` adds ``paper.md``, the
paper's tables beside the measurements (:mod:`pomsat.runners.report.paper`).
"""

from __future__ import annotations

import csv
import re
import statistics
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Sequence

if TYPE_CHECKING:
    import jinja2

from pomsat.compiler.encodings import NEEDS_K
from pomsat.compiler.errors import UsageError
from pomsat.compiler.text import md_escape, one_line, tex_escape
from pomsat.compiler.result import (ANSWER_UNKNOWN, DECIDED, EXPLICIT, PREPROCESS, VERDICTS, WINNING, WRONG,
                                    same_answer)

TEMPLATES = Path(__file__).resolve().parent.parent / "templates"
TIME_KEY = "total_s"
#: what :func:`record_time` measures, as the plots' axes and the reports name it
TIME_LABEL = "whole-task wall time (load + compile + solve + verify)"
#: times below this are taken as this in ratios (and drawn at it): the resolution of a ratio
RESOLUTION_S = 0.01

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
    """The whole task's wall time (older records without ``total_s``: the sum of its parts).

    >>> record_time({"times": {"load_s": 0.5, "compile_s": 1, "solve_s": 2, "verify_s": 0.25}})
    3.75
    >>> record_time({"times": {"solve_s": 2, "total_s": 4}})
    4.0
    """
    times = record.get("times") or {}
    if times.get(TIME_KEY) is not None:
        return float(times[TIME_KEY])
    return float(sum(float(times.get(k) or 0.0) for k in ("load_s", "compile_s", "solve_s", "verify_s")))


def floored(seconds: float) -> float:
    """A time as ratios use it: at least :data:`RESOLUTION_S`.

    >>> floored(0.001), floored(2.5)
    (0.01, 2.5)
    """
    return max(float(seconds), RESOLUTION_S)


def speedup(slow_s: float, fast_s: float) -> float:
    """``slow_s / fast_s`` with both floored at the resolution (two instant runs: 1.0).

    >>> speedup(0.0, 0.002), speedup(1.0, 0.0)
    (1.0, 100.0)
    """
    return floored(slow_s) / floored(fast_s)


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
    contradicted: bool = False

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
        flag = " CONTRADICTED" if self.contradicted else ""
        if self.decided or "/" in self.answer:
            return self.answer + flag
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


def config_order(records: Iterable[Mapping[str, Any]], order: Sequence[str] | None = None) -> list[str]:
    """The configurations in the suite's order: ``order`` (e.g. a suite file's) first, then by each
    record's ``config.order`` (its position in the suite), then by name.

    >>> recs = [{"config": {"name": "zeta", "order": 0}}, {"config": {"name": "alpha", "order": 1}}]
    >>> config_order(recs), config_order(recs, ["alpha"])
    (['zeta', 'alpha'], ['alpha', 'zeta'])
    """
    records = list(records)
    names = {config_name(r) for r in records}
    given = [n for n in (order or ()) if n in names]
    position: dict[str, int] = {}
    for r in records:
        pos = (r.get("config") or {}).get("order")
        if isinstance(pos, int) and not isinstance(pos, bool):
            position.setdefault(config_name(r), pos)
    rest = sorted(names - set(given), key=lambda n: (n not in position, position.get(n, 0), natural_key(n)))
    return given + rest


def suite_order(path: str | Path) -> list[str]:
    """The configuration names of a suite file, in its order."""
    from pomsat.runners.experiments.suite import load_suite  # noqa: PLC0415  (loaded on first use: keeps the import light and the module graph acyclic)

    return [str(c["name"]) for c in load_suite(path).configurations]


def build_table(records: Sequence[Mapping[str, Any]], order: Sequence[str] | None = None) -> Table:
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
    configs = config_order(records, order)
    cells = {key: Cell.of(sorted(rs, key=lambda r: int(r.get("repetition") or 0))) for key, rs in groups.items()}
    table = Table(instances, configs, states, cells, labels)
    for c in contradictions(table):
        for conf in (c.winning, c.losing):
            table.cells[(c.instance, conf)].contradicted = True
    return table


# -- contradictions -------------------------------------------------------------------------------
#: a class that contains every other: general strategies (the explicit algorithm, preprocessing)
GENERAL = ("general", 1 << 30, False)


def class_key(record: Mapping[str, Any]) -> tuple[str, int, bool] | None:
    """(controller, memory, deterministic) of the class a record's answer speaks about.

    Memoryless is the obs controller with one memory state; the explicit algorithm's answer, and a
    no-strategy found by preprocessing (the start lies outside the MDP's winning region), speak
    about general strategies. None when the class is unknown (e.g. an unresolved memory).

    >>> class_key({"config": {"explicit": True}})[0]
    'general'
    >>> class_key({"class": {"kind": "memoryless", "deterministic": False}})
    ('obs', 1, False)
    >>> class_key({"class": {"kind": "fsc", "memory": 2, "controller": "paper", "deterministic": True}})
    ('paper', 2, True)
    """
    conf = record.get("config") or {}
    if conf.get("explicit") or (record.get("status") == PREPROCESS and record.get("answer") != WINNING):
        return GENERAL
    cls = record.get("class") or {}
    kind = cls.get("kind", conf.get("strategy"))
    deterministic = bool(cls.get("deterministic", conf.get("deterministic", False)))
    if kind == "memoryless":
        return ("obs", 1, deterministic)
    memory = cls.get("memory", conf.get("memory"))
    if isinstance(memory, bool) or not isinstance(memory, int):
        return None
    return (str(cls.get("controller", conf.get("controller")) or "obs"), memory, deterministic)


def contained(small: tuple[str, int, bool], big: tuple[str, int, bool]) -> bool:
    """Is every strategy of class ``small`` one of class ``big``?

    More memory, the obs controller over the paper's (which sees the memory alone), and randomised
    over deterministic supports each contain the other; general strategies contain all.

    >>> contained(("paper", 1, False), ("obs", 1, False)), contained(("obs", 1, False), ("paper", 2, False))
    (True, False)
    >>> contained(("obs", 2, True), ("obs", 3, False)), contained(("obs", 2, False), ("obs", 3, True))
    (True, False)
    """
    if big == GENERAL:
        return True
    if small == GENERAL:
        return False
    controller = small[0] == big[0] or (small[0] == "paper" and big[0] == "obs")
    return controller and small[1] <= big[1] and (small[2] or not big[2])


@dataclass(frozen=True)
class Contradiction:
    """On ``instance``, ``winning`` found a strategy in a class where ``losing`` proved none exists."""

    instance: str
    winning: str
    losing: str
    why: str


def contradictions(table: Table) -> list[Contradiction]:
    """Every pair of configurations whose decided answers on one instance cannot both be right.

    A winning answer of class A contradicts a no-strategy (or losing) answer of a class containing
    A — the same class, more memory, the obs controller, randomised, or general strategies (the
    explicit algorithm). A configuration whose repetitions disagree contradicts itself.
    """
    found: list[Contradiction] = []
    for inst in table.instances:
        cells = [(conf, table.cell(inst, conf)) for conf in table.configs]
        decided = [(conf, cell) for conf, cell in cells if cell is not None]
        for conf, cell in decided:
            answers = {str(r.get("answer")) for r in cell.records} & set(DECIDED)
            if len(answers) > 1:
                found.append(Contradiction(inst, conf, conf, "its repetitions answer " + " and ".join(sorted(answers))))
        for win_conf, win in decided:
            if win.answer != WINNING:
                continue
            for lose_conf, lose in decided:
                if lose.answer not in DECIDED or lose.answer == WINNING or "/" in lose.answer:
                    continue
                a, b = class_key(win.records[0]), class_key(lose.records[0])
                if a is None or b is None or not contained(a, b):
                    continue
                what = "no strategy of any kind" if b == GENERAL else "no strategy of a class containing it"
                found.append(Contradiction(inst, win_conf, lose_conf,
                                           f"{win_conf} found a winning strategy, {lose_conf} says {what}"))
    return found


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
            "contradicted": sum(c.contradicted for c in cells),
            "statuses": ", ".join(f"{k} {v}" for k, v in sorted(statuses.items())),
        })
    return rows


def wrong_records(records: Iterable[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    return sorted((r for r in records if r.get("verdict") == WRONG), key=lambda r: str(r["task"]))


@dataclass
class Comparison:
    """Two configurations on the instances both ran: ``baseline`` on x, ``best`` on y."""

    baseline: str
    best: str
    both: int = 0
    only_baseline: int = 0
    only_best: int = 0
    disagree: int = 0
    median_speedup: float | None = None
    points: list[tuple[str, float | None, float | None, bool]] = field(default_factory=list)
    resolution_s: float = RESOLUTION_S


def _same_answer(a: Cell, b: Cell) -> bool:
    return same_answer(a.answer, b.answer)


def compare(table: Table, baseline: str, best: str) -> Comparison:
    """Solved-by-both counts and the median speed-up over the questions both decided alike.

    Each time is floored at :data:`RESOLUTION_S` before dividing, so instant runs do not make
    ratios of noise; a question the two answer differently is counted in ``disagree`` instead.
    """
    comp = Comparison(baseline, best)
    speedups = []
    for inst in table.instances:
        a, b = table.cell(inst, baseline), table.cell(inst, best)
        if a is None or b is None:
            continue
        ta = a.time_s if a.solved else None
        tb = b.time_s if b.solved else None
        comp.points.append((inst, ta, tb, a.wrong or b.wrong or a.contradicted or b.contradicted))
        if ta is not None and tb is not None:
            comp.both += 1
            if _same_answer(a, b):
                speedups.append(speedup(ta, tb))
            else:
                comp.disagree += 1
        elif ta is not None:
            comp.only_baseline += 1
        elif tb is not None:
            comp.only_best += 1
    if speedups:
        comp.median_speedup = statistics.median(speedups)
    return comp


def pick_pair(table: Table, baseline: str | None, best: str | None) -> tuple[str, str] | None:
    """The scatter plot's two configurations: the ones asked, else the suite's first two."""
    if (baseline is None) != (best is None):
        raise UsageError("give both configurations of --pair A B (or --baseline and --best), or neither")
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


def template_environment() -> jinja2.Environment:
    """The report templates' environment, with the escaping filters (md, tex, line, time)."""
    import jinja2  # noqa: PLC0415  (start-up: jinja2 takes ~0.03 s to import; only rendering a report needs it)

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


#: the report's layouts (``paper`` adds the paper's tables beside the measurements)
LAYOUTS = ("plain", "paper", "speed")
