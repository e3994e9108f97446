"""``pomsat report --layout speed``: one configuration's speed against baselines, from the records.

A speed claim is a ratio against a baseline measured in the same run, a median over repetitions,
with the baseline's own answers beside it. This layout writes ``speed.md`` from a suite whose
configurations are named ``ROLE-anything`` (``class-mu2``, ``nopre-mu2``, ``minisat-mu2``): the
*role* is the name up to its first ``-``. The fast role (``fast``, default: the role of the suite's
first configuration) is compared with every other role, question by question, where a question is
one instance and one strategy class (kind, memory, controller), so that ``class-mu5`` meets
``nopre-mu5`` on the same Escape instance and never ``nopre-mu4``.

Per question and role it takes the median of the repetitions' whole-task wall times
(:func:`~pomsat.runners.report.summary.record_time`); a role *decides* a question when every repetition
gave the same decided answer. The ratio is the baseline's median ÷ the fast role's, both floored
at the report's resolution, over the questions both decide with the same answer; a family's
figure is the median of its questions' ratios (a family: the instance name up to its first
``-``). The *solver share* of a task is the solver runs' CPU (the record's ``cpu_s`` with the race
runs that were killed or overridden) over that plus pomsat's own CPU in the task
(``pomsat_cpu_s``: loading, compiling, reading models, decoding, verifying, shrinking; the
supervisor processes' sampling is not counted).

>>> recs = [_example("hallway-HW1", "class-mu2", 1.0, 0.8), _example("hallway-HW1", "nopre-mu2", 5.0, 1.0)]
>>> rows, ratios = speed_tables(recs, "class")
>>> [(r.role, r.median_s) for r in rows], ratios[("hallway", "nopre")].ratios
([('class', 1.0), ('nopre', 5.0)], [5.0])
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from pomsat.compiler.files import write_atomic
from pomsat.compiler.result import DECIDED, WINNING
from pomsat.runners.report.summary import TIME_LABEL, RESOLUTION_S, md_escape, natural_key, record_time, speedup

#: a task the solver share is judged on takes at least this long (the target counts tasks over 1 s)
SHARE_MIN_S = 1.0
#: the share the solver should have of such a task
SHARE_TARGET = 0.8


def role_of(config: str) -> str:
    """The role of a configuration name: up to its first ``-``.

    >>> role_of("nopre-mu2"), role_of("class")
    ('nopre', 'class')
    """
    return config.split("-", 1)[0]


def family_of(instance: str) -> str:
    """``hallway-HW1`` -> ``hallway``."""
    return instance.split("-", 1)[0]


def question_of(record: Mapping[str, Any]) -> tuple[str, str]:
    """(instance, strategy class label) of a record."""
    conf = record.get("config") or {}
    cls = record.get("class") or {}
    kind = cls.get("kind") or conf.get("strategy") or "?"
    memory = cls.get("memory") or conf.get("memory") or "?"
    controller = cls.get("controller") or conf.get("controller") or ""
    label = f"{kind} μ={memory}" + (f" {controller}" if kind == "fsc" and controller else "")
    return str((record.get("instance") or {}).get("name") or record.get("task", "?").split("__")[0]), label


def solver_cpu(record: Mapping[str, Any]) -> float:
    """The solver runs' CPU of a task: its attempts' and its race runs' that were killed or
    overridden (they ran on the task's cores too)."""
    total = float(record.get("cpu_s") or 0.0)
    for race in record.get("race") or ():
        for run in [*(race.get("killed") or ()), *(race.get("overridden") or ())]:
            total += float(run.get("cpu_s") or 0.0)
    return total  # the memoryless pass's runs are among the attempts and races already


def solver_share(record: Mapping[str, Any]) -> float | None:
    """Solver CPU over solver + pomsat CPU; None for a record without ``pomsat_cpu_s``.

    >>> solver_share({"cpu_s": 3.0, "pomsat_cpu_s": 1.0})
    0.75
    """
    own = record.get("pomsat_cpu_s")
    if own is None:
        return None
    solver = solver_cpu(record)
    return solver / (solver + float(own)) if solver + float(own) > 0 else None


@dataclass
class Row:
    """One question and role: its repetitions summed up."""

    family: str
    instance: str
    cls: str
    role: str
    config: str
    times: list[float]
    answers: list[str]
    shares: list[float]
    solver_s: list[float] = field(default_factory=list)

    @property
    def median_s(self) -> float:
        return statistics.median(self.times)

    @property
    def decided(self) -> str | None:
        """The answer every repetition gave, if decided; else None."""
        return self.answers[0] if self.answers and len(set(self.answers)) == 1 and self.answers[0] in DECIDED else None

    @property
    def share(self) -> float | None:
        return statistics.median(self.shares) if self.shares else None


@dataclass
class Ratios:
    """The fast role against one baseline role in one family."""

    ratios: list[float] = field(default_factory=list)
    slow_ratios: list[float] = field(default_factory=list)  # where the baseline took >= 10 s
    #: the baseline's solver CPU alone ÷ the fast role's whole task: the baseline with no
    #: overhead of its own, the strongest reading of it
    solver_only: list[float] = field(default_factory=list)
    undecided: list[str] = field(default_factory=list)


def speed_tables(records: Sequence[Mapping[str, Any]], fast: str) -> tuple[list[Row], dict[tuple[str, str], Ratios]]:
    """The rows (one per question and role, in instance order) and the ratios per (family, role)."""
    groups: dict[tuple[str, str, str], list[Mapping[str, Any]]] = {}
    for r in records:
        conf = r.get("config") or {}
        if conf.get("explicit"):
            continue
        instance, cls = question_of(r)
        groups.setdefault((instance, cls, str(conf.get("name") or "?")), []).append(r)
    rows = []
    for (instance, cls, config), recs in groups.items():
        shares = [s for s in map(solver_share, recs) if s is not None]
        rows.append(Row(family_of(instance), instance, cls, role_of(config), config,
                        [record_time(r) for r in recs], [str(r.get("answer")) for r in recs], shares,
                        [solver_cpu(r) for r in recs]))
    rows.sort(key=lambda row: (natural_key(row.instance), row.cls, row.role != fast, row.config))
    by_question: dict[tuple[str, str], dict[str, Row]] = {}
    for row in rows:
        by_question.setdefault((row.instance, row.cls), {})[row.role] = row
    ratios: dict[tuple[str, str], Ratios] = {}
    for (instance, cls), roles in by_question.items():
        mine = roles.get(fast)
        if mine is None:
            continue
        for role, other in roles.items():
            if role == fast:
                continue
            entry = ratios.setdefault((mine.family, role), Ratios())
            if mine.decided is not None and other.decided == mine.decided:
                ratio = speedup(other.median_s, mine.median_s)
                entry.ratios.append(ratio)
                entry.solver_only.append(speedup(statistics.median(other.solver_s), mine.median_s))
                if other.median_s >= 10.0:
                    entry.slow_ratios.append(ratio)
            else:
                entry.undecided.append(f"{instance} {cls} ({other.decided or ', '.join(sorted(set(other.answers)))}, "
                                       f"{other.median_s:.0f} s)")
    return rows, ratios


def _fmt(values: Sequence[float], bold: bool = True) -> str:
    if not values:
        return "–"
    text = f"{statistics.median(values):.1f}×"
    return f"**{text}**" if bold else text


def render(records: Sequence[Mapping[str, Any]], path: Path, fast: str | None = None,
           order: Sequence[str] | None = None) -> Path:
    """Write ``speed.md``; ``fast``: the role to compare (default: the first configuration's role)."""
    configs = list(order or []) or sorted({str((r.get("config") or {}).get("name")) for r in records})
    fast = fast or role_of(configs[0])
    rows, ratios = speed_tables(records, fast)
    reps = sorted({len(row.times) for row in rows})
    lines = ["# Speed: `" + md_escape(fast) + "` against the other configurations", "",
             "Generated by `pomsat report RESULTS_DIR --layout speed` from the run records alone. Times: the "
             f"{TIME_LABEL}, median of {'/'.join(map(str, reps))} repetitions; ratio = baseline median ÷ "
             f"`{md_escape(fast)}` median (floored at {RESOLUTION_S:g} s) over the questions both decide with "
             "the same answer in every repetition; a family's ratio is the median of its questions' ratios. "
             "The baseline's solver CPU alone leaves out what pomsat spends around the baseline's solver "
             "(compiling its encoding, reading and checking its model): the baseline at its strongest. "
             "Solver share: the solver runs' CPU over that and pomsat's own CPU in the task.", "",
             "## Ratios per family", "",
             "| family | baseline | questions both decide | median ratio | min–max | median where the baseline "
             "takes ≥ 10 s | median against the baseline's solver CPU alone | not decided by the baseline |",
             "|---|---|---:|---:|---|---|---:|---|"]
    for (family, role), entry in sorted(ratios.items()):
        span = f"{min(entry.ratios):.1f}×–{max(entry.ratios):.1f}×" if entry.ratios else ""
        slow = f"{_fmt(entry.slow_ratios)} ({len(entry.slow_ratios)})" if entry.slow_ratios else "–"
        lines.append(f"| {md_escape(family)} | {md_escape(role)} | {len(entry.ratios)} | {_fmt(entry.ratios)} | "
                     f"{span} | {slow} | {_fmt(entry.solver_only, bold=False)} | {md_escape('; '.join(entry.undecided))} |")
    long_tasks = [row for row in rows if row.role == fast and row.median_s >= SHARE_MIN_S and row.share is not None]
    met = [row for row in long_tasks if row.share is not None and row.share >= SHARE_TARGET]
    lines += ["", "## Solver share", "",
              f"`{md_escape(fast)}` tasks over {SHARE_MIN_S:g} s: {len(long_tasks)}; with a solver share of at least "
              f"{SHARE_TARGET:.0%}: {len(met)}"
              + (f" ({', '.join(md_escape(r.instance) for r in met)})" if met else "") + ".", "",
              "## Every question", "",
              "| family | instance | class | configuration | n | answers | median s | min–max s | solver share |",
              "|---|---|---|---|---:|---|---:|---|---:|"]
    for row in rows:
        share = f"{row.share:.0%}" if row.share is not None else "–"
        answers = ", ".join(f"{a}×{row.answers.count(a)}" if row.answers.count(a) > 1 else a
                            for a in dict.fromkeys(row.answers))
        lines.append(f"| {md_escape(row.family)} | {md_escape(row.instance)} | {md_escape(row.cls)} | "
                     f"{md_escape(row.config)} | {len(row.times)} | {md_escape(answers)} | {row.median_s:.2f} | "
                     f"{min(row.times):.2f}–{max(row.times):.2f} | {share} |")
    write_atomic(path, "\n".join(lines) + "\n", make_parents=False)
    return path


def _example(instance: str, config: str, seconds: float, solver_s: float) -> dict[str, Any]:
    """A minimal record, for the examples above."""
    return {"instance": {"name": instance}, "config": {"name": config, "strategy": "fsc", "memory": 2},
            "class": {"kind": "fsc", "memory": 2, "controller": "paper"}, "answer": WINNING,
            "times": {"total_s": seconds}, "cpu_s": solver_s, "pomsat_cpu_s": seconds - solver_s}
