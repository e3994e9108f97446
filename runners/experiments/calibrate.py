"""Hardness in a window: ``pomsat instances SUITE --calibrate --solver S --window LO:HI -o DIR``.

Each (family instance, configuration) of the suite is a *track*: the family's size parameter
(``SIZE`` of its module: hallway's ``free_cells``, escape's ``size``, rocksample's ``rocks`` …)
walks from the suite's value while the class (μ, k, encoding) stays the configuration's. A
candidate is solved by each reference solver under a time limit of 2·HI seconds, and falls
*below* (every decided time < LO), *inside* (the fastest reference solver decided it in
[LO, HI]) or *above* the window (no reference solver decided it within HI: later, or a timeout
or memory out); a candidate the family cannot generate (rocksample has at most 9 rocks) is
*invalid*. A time is the solver calls' wall-clock time, or with ``measure="cpu"`` the CPU time
of the solver's process tree (steadier on a shared machine; a timeout counts as above even if
the solver got less than HI of CPU by then).

The walk (:func:`next_size`) grows the size geometrically (``growth``) until a candidate is
above the window, then bisects the gaps that can hold the window (a gap whose lower end is
below or inside and whose upper end is inside or above), widest first; a track whose smallest
candidate is already above shrinks geometrically first, and one whose smallest is inside
shrinks when no gap is left. A track stops when it has
``per_track`` candidates inside, when no gap is left (the window lies between two adjacent
sizes: the family is clearly outside it there), or after ``max_points`` candidates.

Calibration is a suite run. Every round writes the candidates the walks ask for next as a suite
file (``DIR/calibration/round-NNN.yaml``, all rounds under one suite name, so all records go to
``RESULTS/<suite>-calibration/records/``) and runs it with :func:`pomsat.runners.experiments.bench.bench`: parallel
(``jobs``), one record per candidate and solver, so a second run skips every candidate already
solved. With ``slurm`` the round file is written and not run: ``pomsat array ROUND`` runs it on
the cluster, ``pomsat collect RUN_DIR --results RESULTS`` merges its records, and the same
calibrate command plans the next round from them. When no walk asks for more, the kept
candidates (balanced between SAT and UNSAT per family, :func:`select`) are written by
:func:`pomsat.runners.experiments.instances.write_instances` (``--certify`` applies), their CSV rows with the
reference times (``reference_s``) and the window.
"""

from __future__ import annotations

import fnmatch
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import yaml

from pomsat.compiler.compile import preprocess_for
from pomsat.compiler.encodings import NEEDS_K
from pomsat.compiler.errors import PomsatError, UsageError
from pomsat.compiler.families import family, parse_params, size_field
from pomsat.compiler.load import load_model
from pomsat.compiler.result import MEMOUT, PREPROCESS, SAT, TIMEOUT, TRIVIAL, UNSAT
from pomsat.runners.solve.attempt import fixed_k
from pomsat.runners.experiments.bench import BenchSummary, bench
from pomsat.runners.experiments.instances import is_family_spec, write_instances
from pomsat.runners.experiments.records import load_records, write_atomic
from pomsat.runners.experiments.suite import Instance, Suite, config_classes, load_suite

BELOW, INSIDE, ABOVE, INVALID = "below", "inside", "above", "invalid"
#: solver statuses that decide a candidate (PREPROCESS / TRIVIAL: no solver was needed)
DECIDED_STATUSES = (SAT, UNSAT, PREPROCESS, TRIVIAL)
#: statuses that put a candidate above the window: the solver ran out of its limits
LIMIT_STATUSES = (TIMEOUT, MEMOUT)
#: the configuration keys a round's suite file carries over from the calibrated suite
_CONFIG_KEYS = ("encoding", "controller", "strategy", "memory", "deterministic", "preprocess", "symmetry")


@dataclass(frozen=True)
class Window:
    """The reference time window, in seconds."""

    lo: float
    hi: float

    @staticmethod
    def parse(text: str) -> "Window":
        """``LO:HI`` in seconds, 0 <= LO < HI.

        >>> Window.parse("1:60")
        Window(lo=1.0, hi=60.0)
        >>> Window.parse("60")
        Traceback (most recent call last):
        ...
        pomsat.compiler.errors.UsageError: --window 60: expected LO:HI in seconds (e.g. 10:300)
        """
        lo, sep, hi = text.partition(":")
        try:
            window = Window(float(lo), float(hi)) if sep else None
        except ValueError:
            window = None
        if window is None or not (0 <= window.lo < window.hi) or math.isinf(window.hi):
            raise UsageError(f"--window {text}: expected LO:HI in seconds (e.g. 10:300)")
        return window

    def __str__(self) -> str:
        return f"{self.lo:g}:{self.hi:g}"


@dataclass(frozen=True)
class Point:
    """One candidate of a track as its reference solvers' records tell it."""

    size: int
    where: str  # BELOW, INSIDE, ABOVE or INVALID
    status: str | None = None  # SAT or UNSAT (of the CNF) when a solver decided it
    time_s: float | None = None  # the fastest reference solver's time of a decided candidate
    times: Mapping[str, float] = field(default_factory=dict)  # solver -> its time (any status)
    statuses: Mapping[str, str] = field(default_factory=dict)  # solver -> its status
    k: int | None = None


#: what a reference time is: the solver's wall-clock time, or the CPU time of its process tree
MEASURES = ("wall", "cpu")
#: a round's time limit is this many times HI: the limit covers the search's preprocessing too,
#: and a solver that got only part of a core on a shared machine still gets HI of CPU time
LIMIT_FACTOR = 2.0


def reference_time(record: Mapping[str, Any], measure: str = "wall") -> float:
    """A record's reference time: the solver calls' wall time (``wall``) or CPU time (``cpu``).

    >>> reference_time({"times": {"solve_s": 3.5}, "cpu_s": 1.25}), reference_time({"times": {}, "cpu_s": 1.25}, "cpu")
    (3.5, 1.25)
    """
    return float(record["cpu_s"] if measure == "cpu" else record["times"]["solve_s"])


def classify(runs: Mapping[str, Mapping[str, Any]], window: Window, size: int, measure: str = "wall") -> Point:
    """The point of one candidate from its records (solver -> record): the fastest reference
    solver's time (:func:`reference_time`) against the window.

    >>> rec = lambda status, t: {"status": status, "times": {"solve_s": t}, "cpu_s": t, "k": None}
    >>> classify({"kissat": rec("SAT", 3.0), "minisat": rec("TIMEOUT", 10.0)}, Window(1, 10), 7).where
    'inside'
    >>> classify({"kissat": rec("UNSAT", 0.2)}, Window(1, 10), 7).where
    'below'
    >>> classify({"kissat": rec("TIMEOUT", 10.1)}, Window(1, 10), 7).where
    'above'
    >>> classify({"kissat": rec("SAT", 12.0)}, Window(1, 10), 7).where
    'above'
    >>> classify({"kissat": rec("ERROR", 0.0)}, Window(1, 10), 7).where
    'invalid'
    """
    times = {s: reference_time(r, measure) for s, r in runs.items()}
    statuses = {s: str(r["status"]) for s, r in runs.items()}
    decided = {s: times[s] for s in runs if statuses[s] in DECIDED_STATUSES}
    k = next((r.get("k") for r in runs.values() if r.get("k") is not None), None)
    if decided:
        best = min(decided, key=lambda s: decided[s])
        t = decided[best]
        answers = [statuses[s] for s in decided if statuses[s] in (SAT, UNSAT)]
        where = BELOW if t < window.lo else INSIDE if t <= window.hi else ABOVE
        return Point(size, where, answers[0] if answers else None, t, times, statuses, k)
    if any(statuses[s] in LIMIT_STATUSES for s in runs):
        return Point(size, ABOVE, None, None, times, statuses, k)
    return Point(size, INVALID, None, None, times, statuses, k)


def _order(point: Point, valid_sizes: Sequence[int]) -> int:
    """0 below, 1 inside, 2 above; an invalid size counts as below under every valid size
    (a family too small to generate), as above otherwise."""
    if point.where == INVALID:
        return 0 if valid_sizes and point.size < min(valid_sizes) else 2
    return {BELOW: 0, INSIDE: 1, ABOVE: 2}[point.where]


def next_size(points: Mapping[int, Point], start: int, growth: float = 2.0, per_track: int = 2,
              max_points: int = 10) -> int | None:
    """The next size a track's walk asks for, or None when the track is done (module docstring).

    >>> p = lambda size, where: Point(size, where)
    >>> next_size({}, 5)
    5
    >>> next_size({5: p(5, "below")}, 5)
    10
    >>> next_size({5: p(5, "below"), 10: p(10, "above")}, 5)
    7
    >>> next_size({5: p(5, "below"), 7: p(7, "inside"), 8: p(8, "above")}, 5)
    6
    >>> next_size({5: p(5, "below"), 6: p(6, "below"), 7: p(7, "above")}, 5) is None
    True
    >>> next_size({8: p(8, "above")}, 8)
    4
    >>> next_size({5: p(5, "inside"), 9: p(9, "inside")}, 5, per_track=2) is None
    True
    """
    if not points:
        return start
    if len(points) >= max_points or sum(pt.where == INSIDE for pt in points.values()) >= per_track:
        return None
    sizes = sorted(points)
    valid = [s for s in sizes if points[s].where != INVALID]
    order = {s: _order(points[s], valid) for s in sizes}
    top, bottom = sizes[-1], sizes[0]
    if order[top] <= 1 and points[top].where != INVALID:
        return max(top + 1, math.ceil(top * growth))
    shrink = points[bottom].where != INVALID and bottom > 1
    if order[bottom] == 2 and shrink:
        return max(1, math.floor(bottom / growth))
    gaps = [(b - a, a, b) for a, b in zip(sizes, sizes[1:]) if b - a > 1 and order[a] <= 1 <= order[b]]
    if gaps:
        width, a, b = max(gaps, key=lambda g: (g[0], -g[1]))
        return (a + b) // 2
    if order[bottom] == 1 and shrink:  # nothing below measured yet: smaller sizes may be inside too
        return max(1, math.floor(bottom / growth))
    return None


@dataclass(frozen=True)
class Track:
    """One walk: a family instance of the suite under one of its configurations."""

    instance: Instance
    config: Mapping[str, Any] = field(hash=False)
    family: str
    field: str
    start: int

    @property
    def name(self) -> str:
        return f"{self.instance.name}__{self.config['name']}"

    def spec(self, size: int) -> str:
        """The family spec of the candidate of ``size``: the instance's, with the size field set.

        >>> t = Track(Instance("hallway:HW1,free_cells=120,seed=3", "hw"), {}, "hallway", "free_cells", 120)
        >>> t.spec(500), t.candidate(500)
        ('hallway:HW1,seed=3,free_cells=500', 'hw.free_cells-500')
        """
        fam, _, params = self.instance.source.partition(":")
        kept = [p for p in params.split(",") if p.strip() and p.partition("=")[0].strip() != self.field]
        return f"{fam}:{','.join([*kept, f'{self.field}={size}'])}"

    def candidate(self, size: int) -> str:
        """The candidate's instance name (file-name safe, unique per base instance and size)."""
        return f"{self.instance.name}.{self.field}-{size}"


def tracks_of(suite: Suite) -> list[Track]:
    """The suite's tracks: each family instance under each SAT configuration that applies to it."""
    out = []
    for inst in suite.instances:
        if not is_family_spec(inst.source):
            raise UsageError(f"{suite.path}: instance {inst.name}: calibration walks a family's size, "
                             f"and {inst.source} is a model file (give a family spec such as escape:3)")
        fam = inst.source.partition(":")[0].lower()
        module = family(fam)
        name = module.__name__.rsplit(".", 1)[-1]
        params = _params(inst.source)
        fld = size_field(name)
        for config in suite.configurations:
            if config.get("explicit") or not any(fnmatch.fnmatchcase(inst.name, pat) for pat in config.get("only", ["*"])):
                continue
            if len(config_classes(config)) != 1:
                raise UsageError(f"{suite.path}: configuration {config['name']!r}: an instance needs one memory "
                                 "size, not 'auto' (give memory: N)")
            if isinstance(config.get("k"), str) and config["k"].startswith("$"):
                raise UsageError(f"{suite.path}: configuration {config['name']!r}: calibration takes k: N or "
                                 "auto, not a per-instance $name")
            out.append(Track(inst, config, name, fld, int(getattr(params, fld))))
    return out


def _params(source: str) -> Any:
    fam, _, text = source.partition(":")
    return parse_params(fam, text)


@dataclass
class Calibration:
    """What a calibrate run did and where things are."""

    suite_name: str  # the calibration's suite (records under RESULTS/<suite_name>/)
    results: Path
    rounds: list[Path] = field(default_factory=list)  # the round files written by this run
    ran: int = 0  # tasks run by this run
    skipped: int = 0  # tasks that had a record already
    interrupted: bool = False
    pending: Path | None = None  # with slurm: the round to run on the cluster
    points: dict[str, dict[int, Point]] = field(default_factory=dict)  # track name -> size -> point
    kept: list[tuple[Track, Point]] = field(default_factory=list)
    rows: list[dict[str, Any]] = field(default_factory=list)


def calibrate(suite: Suite, out_dir: Path, window: Window, solvers: Sequence[str] = (), *,
              results: Path | None = None, jobs: int | None = None, growth: float = 2.0,
              per_track: int = 2, per_family: int = 4, max_points: int = 10, slurm: bool = False,
              certify: bool = False, measure: str = "wall", progress: Callable[[str], None] | None = None,
              bar: bool = False) -> Calibration:
    """Walk every track of ``suite`` into ``window`` and write the kept instances to ``out_dir``.

    ``solvers``: the reference solvers (default: each configuration's own); the instances are
    written with the first. See the module docstring for the walk, the rounds and ``slurm``.
    """
    if growth <= 1:
        raise UsageError(f"--growth must be more than 1, not {growth}")
    if measure not in MEASURES:
        raise UsageError(f"--measure {measure}: expected one of {', '.join(MEASURES)}")
    say = progress or (lambda _m: None)
    tracks = tracks_of(suite)
    name = f"{suite.name}-calibration"
    results = results if results is not None else out_dir / "calibration"
    cal = Calibration(suite_name=name, results=results)
    round_dir = out_dir / "calibration"
    round_dir.mkdir(parents=True, exist_ok=True)
    number = len(list(round_dir.glob("round-*.yaml")))
    while True:
        cal.points = _points(tracks, solvers, results / name, window, measure)
        todo = {t.name: s for t in tracks
                if (s := next_size(cal.points[t.name], t.start, growth, per_track, max_points)) is not None}
        if not todo:
            break
        number += 1
        path = round_dir / f"round-{number:03d}.yaml"
        write_atomic(path, _round_text(suite, name, tracks, todo, solvers, window, say), force=True)
        cal.rounds.append(path)
        say(f"round {number}: {len(todo)} candidates ({', '.join(f'{t}={s}' for t, s in todo.items())}) in {path}")
        if slurm:
            cal.pending = path
            return cal
        summary: BenchSummary = bench(load_suite(path), results, jobs=jobs, progress=bar)
        cal.ran += summary.ran
        cal.skipped += summary.skipped
        if summary.interrupted:
            cal.interrupted = True
            return cal
    cal.kept = select(tracks, cal.points, per_family)
    if not cal.kept:
        say("no candidate fell inside the window: nothing to write")
        return cal
    kept_path = round_dir / "kept.yaml"
    write_atomic(kept_path, _kept_text(suite, cal.kept, solvers, window), force=True)
    extra = {f"{t.candidate(p.size)}__{t.config['name']}": _reference_columns(p, window, measure)
             for t, p in cal.kept}
    cal.rows = write_instances(load_suite(kept_path), out_dir, solve=True, progress=progress, certify=certify,
                               extra=extra)
    return cal


def _references(config: Mapping[str, Any], solvers: Sequence[str]) -> list[str]:
    return list(solvers) if solvers else [str(config["solver"])]


def _points(tracks: Sequence[Track], solvers: Sequence[str], suite_dir: Path, window: Window,
            measure: str) -> dict[str, dict[int, Point]]:
    """Each track's candidates that every reference solver has a record of, as points."""
    by_id = {str(r.get("task")): r for r in load_records(suite_dir)} if suite_dir.exists() else {}
    out: dict[str, dict[int, Point]] = {}
    for t in tracks:
        refs = _references(t.config, solvers)
        found: dict[int, Point] = {}
        prefix = f"{t.instance.name}.{t.field}-"
        sizes = {int(task.split("__")[0][len(prefix):]) for task in by_id
                 if task.startswith(prefix) and task.split("__")[0][len(prefix):].isdigit()}
        for size in sorted(sizes):
            runs = {s: by_id.get(f"{t.candidate(size)}__{t.config['name']}.{s}__r1") for s in refs}
            if all(r is not None for r in runs.values()):
                found[size] = classify(runs, window, size, measure)  # type: ignore[arg-type]
        out[t.name] = found
    return out


def _resolved_k(track: Track, size: int) -> int | str | None:
    """The k of a candidate: the configuration's, with ``auto`` of a k encoding resolved (the
    completeness bound), so that the candidate solved is the one CNF an instance is."""
    c = track.config
    if c["encoding"] not in NEEDS_K:
        return None
    if c["k"] != "auto":
        return int(c["k"])
    try:
        pomdp = load_model(track.spec(size))
    except PomsatError:
        return None  # the candidate cannot be generated: its task says so
    pre = preprocess_for(pomdp, c["encoding"], bool(c["preprocess"]))
    return fixed_k("auto", c["encoding"], pre, config_classes(c)[0].memory)


def _k_param(track: Track) -> str | None:
    """The instance parameter that carries a candidate's resolved k (a k encoding with k auto)."""
    c = track.config
    return f"k.{c['name']}" if c["encoding"] in NEEDS_K and c["k"] == "auto" else None


def _instance_entry(instances: list[dict[str, Any]], track: Track, size: int) -> dict[str, Any]:
    """The suite entry of a track's candidate (shared by the tracks of one instance)."""
    cand = track.candidate(size)
    for entry in instances:
        if entry["name"] == cand:
            return entry
    instances.append({"model": track.spec(size), "name": cand, "params": {}})
    return instances[-1]


def _config_entry(track: Track, name: str, solver: str) -> dict[str, Any]:
    config = track.config
    entry: dict[str, Any] = {"name": name, "solver": solver, **{key: config[key] for key in _CONFIG_KEYS}}
    if config["strategy"] == "memoryless":
        entry.pop("memory")
    if config["encoding"] in NEEDS_K:
        k_param = _k_param(track)
        entry["k"] = f"${k_param}" if k_param else config["k"]
    entry["only"] = []
    return entry


def _round_text(suite: Suite, name: str, tracks: Sequence[Track], todo: Mapping[str, int],
                solvers: Sequence[str], window: Window, say: Callable[[str], None]) -> str:
    instances: list[dict[str, Any]] = []
    configs: dict[str, dict[str, Any]] = {}
    for t in tracks:
        if t.name not in todo:
            continue
        size = todo[t.name]
        cand = t.candidate(size)
        entry = _instance_entry(instances, t, size)
        if _k_param(t):
            k = _resolved_k(t, size)
            entry["params"][_k_param(t)] = k if isinstance(k, int) else 1
        for solver in _references(t.config, solvers):
            cname = f"{t.config['name']}.{solver}"
            conf = configs.setdefault(cname, _config_entry(t, cname, solver))
            conf["only"].append(cand)
    data = {"name": name, "description": f"calibration of {suite.name} into the window {window} s",
            "limits": {"time_s": LIMIT_FACTOR * window.hi, "mem_mb": suite.limits.mem_mb}, "instances": instances,
            "configurations": list(configs.values())}
    if suite.solvers_file:
        data["solvers"] = suite.solvers_file
    return (f"# written by pomsat instances --calibrate: the candidates of one round ({suite.path.name})\n"
            + yaml.safe_dump(data, sort_keys=False))


def _spread(points: Sequence[tuple[Track, Point]], n: int) -> list[tuple[Track, Point]]:
    """``n`` of the points, evenly spread over their times (all when there are no more).

    >>> [p.time_s for _, p in _spread([(None, Point(i, "inside", time_s=float(i))) for i in range(7)], 3)]
    [0.0, 3.0, 6.0]
    """
    ordered = sorted(points, key=lambda tp: (tp[1].time_s or 0.0, tp[0].name if tp[0] else "", tp[1].size))
    if n >= len(ordered):
        return list(ordered)
    if n <= 0:
        return []
    if n == 1:
        return [ordered[len(ordered) // 2]]
    return [ordered[round(i * (len(ordered) - 1) / (n - 1))] for i in range(n)]


def select(tracks: Sequence[Track], points: Mapping[str, Mapping[int, Point]],
           per_family: int) -> list[tuple[Track, Point]]:
    """The kept candidates: per family at most ``per_family`` of those inside the window, half SAT
    and half UNSAT where the family has both (the other status fills a shortfall)."""
    by_family: dict[str, list[tuple[Track, Point]]] = {}
    for t in tracks:
        for p in points.get(t.name, {}).values():
            if p.where == INSIDE and p.status in (SAT, UNSAT):
                by_family.setdefault(t.family, []).append((t, p))
    kept: list[tuple[Track, Point]] = []
    for fam in sorted(by_family):
        found = by_family[fam]
        sat = [tp for tp in found if tp[1].status == SAT]
        unsat = [tp for tp in found if tp[1].status == UNSAT]
        take_sat = min(len(sat), max(per_family // 2, per_family - len(unsat)))
        take_unsat = min(len(unsat), per_family - take_sat)
        kept += _spread(sat, take_sat) + _spread(unsat, take_unsat)
    return kept


def _reference_columns(point: Point, window: Window, measure: str) -> dict[str, Any]:
    times = " ".join(f"{s}={point.times[s]:.3f}({point.statuses[s]})" for s in sorted(point.times))
    return {"window_s": str(window), "measure": measure, "reference_s": round(point.time_s or 0.0, 3),
            "reference_runs": times}


def _kept_text(suite: Suite, kept: Sequence[tuple[Track, Point]], solvers: Sequence[str], window: Window) -> str:
    """The suite of the kept candidates: each under its own configuration, solved by the first
    reference solver, at the k its calibration solved (``certify`` stays the configuration's)."""
    instances: list[dict[str, Any]] = []
    configs: dict[str, dict[str, Any]] = {}
    for t, p in kept:
        cand = t.candidate(p.size)
        entry = _instance_entry(instances, t, p.size)
        if _k_param(t):
            entry["params"][_k_param(t)] = int(p.k) if p.k is not None else 1
        cname = str(t.config["name"])
        conf = configs.setdefault(cname, _config_entry(t, cname, _references(t.config, solvers)[0]))
        if t.config.get("certify"):
            conf["certify"] = True
        conf["only"].append(cand)
    data = {"name": suite.name,
            "description": (suite.description or f"Instances of {suite.name}.")
            + f" Calibrated: each instance took its reference solver {window} s.",
            "limits": suite.limits.as_dict(), "instances": instances, "configurations": list(configs.values())}
    if suite.solvers_file:
        data["solvers"] = suite.solvers_file
    return (f"# written by pomsat instances --calibrate: the instances kept from {suite.path.name}\n"
            + yaml.safe_dump(data, sort_keys=False))
