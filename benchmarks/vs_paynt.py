"""pomsat ``solve --minimize`` beside PAYNT's finite-state-controller synthesis, to the proven
smallest memory, on the same DRN files (Storm's CAV'21 gridworlds, as ``vs_storm.py``).

For each instance ``FAMILY:PRESET`` the DRN is written by ``pomsat generate``; then, one run after
the other (never two at once), each the whole process under the same wall limit:

* **paynt**: ``paynt DIR --sketch X.drn --props P --fsc-synthesis`` with ``P`` =
  ``P>=1 [!"avoid" U "goal"]`` (PAYNT rewrites it to ``F "goal"``; the avoid states are sinks, so
  it is the same question). PAYNT tries memory k = 1, 2, … in turn and keeps going after its first
  feasible k; its *proven minimum* is the first feasible k when every smaller k said "feasible: no"
  (explored 100 %), and its time is the log's time stamp of that "feasible: yes" from the process's
  start (the process itself runs on to the limit and is killed there). PAYNT decides P ≥ 1
  numerically (model checking of the quotient MDPs).
* **pomsat**: ``pomsat solve X.drn --target label:goal --avoid label:avoid --minimize
  --time-limit T --json``; its time is the whole process when the memory is proven minimal, and
  its ``first_answer_s`` otherwise is not counted as a proof.

Every controller PAYNT prints for a feasible k is converted (:func:`paynt_fsc`) into a pomsat
strategy and checked by pomsat's exact verifier; a rejected one is reported under the table
("disagreements"), never dropped. PAYNT's controller reads its memory update on the *current*
observation (``A(z,m)``, ``M(z,m)``), pomsat's on the next one, so the converted controller's memory
states are pairs (PAYNT memory, observation it was set at), reduced to those the play reaches.
PAYNT is an optional benchmark dependency (``pip install paynt``); without it the column says
``no paynt`` and only pomsat runs.

    python benchmarks/vs_paynt.py --limit 120 --reps 3
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import json
import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent

#: the instances of the issue's comparison (Storm's CAV'21 parameters, as benchmarks/vs_storm.py)
INSTANCES = ["obstacle:6", "obstacle:8", "intercept:5-1", "evade:4-1", "refuel:6-8", "rocks:4",
             "intercept:7-1", "evade:6-2", "avoid:5-2", "avoid:7-2", "refuel:5-6", "refuel:7-8",
             "intercept:7-2"]
PROPERTY = 'P>=1 [!"avoid" U "goal"]'

_STAMP = re.compile(r"^(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3}) - ")
_K = re.compile(r"Synthesizing optimal k=(\d+) controller")
_HOLE = re.compile(r"([AM])\((\d+),(\d+)\)=([^,\s]+)")


def parse_paynt_log(text: str, started: dt.datetime) -> dict[str, Any]:
    """What a PAYNT ``--fsc-synthesis`` log says: per k, feasible or not, explored %, the time
    stamp (seconds after ``started``) and the printed assignment of a feasible k.

    >>> log = ("2026-01-01 10:00:01,000 - x.py:1 - Synthesizing optimal k=1 controller ...\\n"
    ...        "explored: 100 %\\nfeasible: no\\n"
    ...        "2026-01-01 10:00:02,500 - x.py:1 - Synthesizing optimal k=2 controller ...\\n"
    ...        "2026-01-01 10:00:03,000 - synthesizer.py:198 - A(1,0)=east, M(1,0)=1\\nexplored: 0 %\\nfeasible: yes\\n")
    >>> r = parse_paynt_log(log, dt.datetime(2026, 1, 1, 10, 0, 0))
    >>> r["minimum"], r["proven"], r["found_s"], r["ks"][1]["holes"]
    (2, True, 3.0, [('A', 1, 0, 'east'), ('M', 1, 0, '1')])
    """
    ks: list[dict[str, Any]] = []
    last_stamp = None
    for line in text.splitlines():
        m = _STAMP.match(line)
        if m:
            last_stamp = dt.datetime.strptime(m.group(1), "%Y-%m-%d %H:%M:%S,%f")
        km = _K.search(line)
        if km:
            ks.append({"k": int(km.group(1)), "feasible": None, "explored": None, "holes": None, "at_s": None})
            continue
        if not ks:
            continue
        cur = ks[-1]
        if "printing synthesized assignment" in line:
            continue
        if cur["holes"] is None and _HOLE.search(line) and "synthesizer.py" in line:
            cur["holes"] = [(h, int(z), int(mem), v) for h, z, mem, v in _HOLE.findall(line)]
        if line.startswith("explored:"):
            cur["explored"] = line.split(":", 1)[1].strip()
        if line.startswith("feasible:"):
            cur["feasible"] = line.split(":", 1)[1].strip() == "yes"
            cur["at_s"] = (last_stamp - started).total_seconds() if last_stamp is not None else None
    minimum, proven, found_s = None, False, None
    for i, k in enumerate(ks):
        if k["feasible"]:
            minimum, found_s = k["k"], k["at_s"]
            proven = all(p["feasible"] is False and p["explored"] == "100 %" for p in ks[:i]) and ks[0]["k"] == 1
            break
    refuted = max((k["k"] for k in ks if k["feasible"] is False and k["explored"] == "100 %"), default=0)
    return {"ks": ks, "minimum": minimum, "proven": proven, "found_s": found_s, "refuted_up_to": refuted}


def paynt_fsc(pomdp: Any, holes: list[tuple[str, int, int, str]], k: int) -> Any:
    """PAYNT's controller (``A(z,m)`` action, ``M(z,m)`` next memory, both at the current
    observation ``z``; memory 0 first) as a pomsat strategy of the obs controller.

    pomsat's update reads the *next* observation, so the memory states are pairs (m, z): PAYNT's
    memory m, set when z was seen; act((m, z), z) = A(z, m), update((m, z), z', a) = (M(z, m), z').
    Only the pairs the play reaches are built (a walk of the product from the initial states); an
    observation PAYNT prints with fewer memory values reads a larger m as 0. A
    hole PAYNT does not print has one option: the observation's only action, memory 0. The caller
    verifies the result. Raises ValueError when the initial states span several observations (a
    fixed initial memory cannot know which one was seen first) or a needed hole is missing.
    """
    from pomsat.compiler.strategy.classes import Strategy, StrategyClass  # noqa: PLC0415
    from pomsat.compiler.strategy.shrink import merge_equivalent_memory  # noqa: PLC0415

    zname = {name: z for z, name in enumerate(pomdp.obs_names)}
    act: dict[tuple[int, int], int] = {}
    upd: dict[tuple[int, int], int] = {}
    for h, z_paynt, m, value in holes:
        z = zname[str(z_paynt)]
        if h == "A":
            act[(z, m)] = pomdp.action_names.index(value)
        else:
            upd[(z, m)] = int(value)
    enabled = pomdp.obs_enabled()
    absorbing = pomdp.targets | pomdp.avoid
    init_obs = {pomdp.obs[s] for s in pomdp.initial_support()}
    if len(init_obs) != 1:
        raise ValueError("initial states of several observations")

    # PAYNT gives observations their own memory sizes: an observation printed with memory 0 only
    # has one memory value, and a larger memory arriving there is read as 0 (checked by the verifier)
    sizes: dict[int, int] = {}
    for _, z_paynt, m_paynt, _ in holes:
        zz = zname[str(z_paynt)]
        sizes[zz] = max(sizes.get(zz, 1), m_paynt + 1)

    def clamp(z: int, m: int) -> int:
        return m if m < sizes.get(z, 1) else 0

    def action(z: int, m: int) -> int:
        if (z, m) in act:
            return act[(z, m)]
        if len(enabled[z]) == 1:
            return enabled[z][0]
        raise ValueError(f"no action printed for observation {pomdp.obs_names[z]}, memory {m}")

    z0 = next(iter(init_obs))
    ids: dict[tuple[int, int], int] = {(0, z0): 0}
    pairs = [(0, z0)]  # memory id -> (PAYNT memory, observation)
    actions: dict[tuple[int, int], frozenset[int]] = {}
    update: dict[tuple[int, int, int], frozenset[int]] = {}
    seen = {(s, 0) for s in pomdp.initial_support()}
    stack = list(seen)
    while stack:
        s, n = stack.pop()
        if s in absorbing:
            continue
        z = pomdp.obs[s]
        m = clamp(z, pairs[n][0])
        a = action(z, m)
        actions[(n, z)] = frozenset((a,))
        nxt_m = upd.get((z, m), 0)
        for t, _ in pomdp.trans[s][a]:
            z2 = pomdp.obs[t]
            n2 = ids.get((nxt_m, z2), -1)
            if n2 < 0:
                n2 = ids[(nxt_m, z2)] = len(pairs)
                pairs.append((nxt_m, z2))
            update[(n, z2, a)] = frozenset((n2,))
            if (t, n2) not in seen:
                seen.add((t, n2))
                stack.append((t, n2))
    if len(ids) == 1:
        return Strategy(StrategyClass("memoryless", 1, "obs", True), actions)
    return merge_equivalent_memory(Strategy(StrategyClass("fsc", len(ids), "obs", True), actions, update, 0))


def run_paynt(drn: Path, limit: float, workdir: Path) -> tuple[dict[str, Any], float, str]:
    """One PAYNT process on ``drn``: (parsed log, wall seconds, log text). PAYNT goes on to larger k
    after its first feasible one until killed, so it is stopped as soon as its log proves the
    minimum (a feasible k after every smaller one explored and infeasible), else at ``limit``."""
    props = workdir / "props.props"
    props.write_text(PROPERTY + "\n")
    sketch = workdir / drn.name
    shutil.copy(drn, sketch)
    started = dt.datetime.now()
    t0 = time.monotonic()
    proc = subprocess.Popen(["paynt", str(workdir), "--sketch", sketch.name, "--props", props.name, "--fsc-synthesis"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stdout or []), daemon=True)
    reader.start()
    while proc.poll() is None and time.monotonic() - t0 < limit:
        time.sleep(0.2)
        if parse_paynt_log("".join(list(lines)), started)["proven"]:
            break
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    reader.join(timeout=10)
    wall = time.monotonic() - t0
    out = "".join(lines)
    return parse_paynt_log(out, started), wall, out


def run_pomsat(drn: Path, limit: float) -> dict[str, Any]:
    """One ``pomsat solve --minimize`` process: answer, memory, minimal, wall seconds."""
    cmd = [sys.executable, "-m", "pomsat", "solve", str(drn), "--target", "label:goal", "--avoid", "label:avoid",
           "--minimize", "--time-limit", str(limit), "--json"]
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=limit + 30)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return {"answer": "timeout", "memory": None, "minimal": False, "wall_s": time.monotonic() - t0}
    wall = time.monotonic() - t0
    try:
        data = json.loads(out)
    except ValueError:
        return {"answer": "error", "memory": None, "minimal": False, "wall_s": wall}
    mem = (data.get("class") or {}).get("memory") if data.get("answer") == "winning" else None
    return {"answer": data.get("answer"), "memory": mem, "minimal": bool(data.get("memory_minimal")), "wall_s": wall,
            "verified": data.get("verified")}


def check_fscs(drn: Path, parsed: dict[str, Any]) -> list[str]:
    """Convert and verify every FSC PAYNT printed; the problems found (empty: all accepted)."""
    import pomsat  # noqa: PLC0415
    from pomsat.compiler.strategy.verify import verify  # noqa: PLC0415

    pomdp = pomsat.load_model(str(drn), targets=["label:goal"], avoid=["label:avoid"])
    out = []
    for k in parsed["ks"]:
        if not k["feasible"]:
            continue
        if not k["holes"]:
            out.append(f"k={k['k']}: feasible but no assignment printed")
            continue
        try:
            strategy = paynt_fsc(pomdp, k["holes"], k["k"])
        except (ValueError, KeyError) as exc:
            out.append(f"k={k['k']}: not converted ({exc})")
            continue
        verdict = verify(pomdp, strategy)
        if not verdict.ok:
            out.append(f"k={k['k']}: pomsat's verifier rejects PAYNT's controller: {verdict.reason}")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--limit", type=float, default=120.0, help="wall limit of every run (pomsat's --time-limit), s")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--out", default=str(ROOT / "results" / "vs-paynt"))
    ap.add_argument("instances", nargs="*")
    args = ap.parse_args(argv)
    instances = args.instances or INSTANCES
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    have_paynt = shutil.which("paynt") is not None
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
    tmp = Path(tempfile.mkdtemp(prefix="vs-paynt-"))
    rows: list[dict[str, Any]] = []
    for spec in instances:
        drn = tmp / (spec.replace(":", "-") + ".drn")
        subprocess.run([sys.executable, "-m", "pomsat", "generate", spec, "-o", str(drn)], check=True, capture_output=True)
        row: dict[str, Any] = {"instance": spec}
        p_times, p_min, p_proven, problems = [], None, False, []
        s_times, s_mem, s_min = [], None, False
        paynt_on, pomsat_on = have_paynt, True  # a tool whose first run proves nothing is not run again
        for rep in range(args.reps):
            if paynt_on:
                work = tmp / f"{drn.stem}-paynt-{rep}"
                work.mkdir()
                parsed, wall, log = run_paynt(drn, args.limit, work)
                (out / "logs").mkdir(exist_ok=True)
                (out / "logs" / f"{drn.stem}-{rep + 1}.log").write_text(log)
                if parsed["proven"] or not p_proven:
                    p_min, p_proven = parsed["minimum"], parsed["proven"]
                row["paynt_refuted_up_to"] = parsed["refuted_up_to"]
                if p_proven and parsed["found_s"] is not None:
                    p_times.append(parsed["found_s"])
                problems += [f"run {rep + 1} {msg}" for msg in check_fscs(drn, parsed)]
                print(f"{spec} paynt run {rep + 1}: minimum {p_min} proven {p_proven} at {parsed['found_s']} "
                      f"(refuted up to {parsed['refuted_up_to']}); {len(problems)} problems", flush=True)
                paynt_on = bool(p_times)
            if not pomsat_on:
                continue
            r = run_pomsat(drn, args.limit)
            if r["minimal"] or not s_min:
                s_mem, s_min = r["memory"], r["minimal"]
            if r["minimal"]:
                s_times.append(r["wall_s"])
            print(f"{spec} pomsat run {rep + 1}: {r['answer']} memory {r['memory']} minimal {r['minimal']} "
                  f"{r['wall_s']:.2f}s", flush=True)
            pomsat_on = bool(s_times)
        row.update(paynt_min=p_min if have_paynt else "no paynt", paynt_proven=p_proven,
                   paynt_s=round(statistics.median(p_times), 2) if p_times else "",
                   paynt_runs=len(p_times), pomsat_memory=s_mem, pomsat_proven=s_min,
                   pomsat_s=round(statistics.median(s_times), 2) if s_times else "", pomsat_runs=len(s_times),
                   problems="; ".join(problems))
        if p_proven and s_min and p_min != s_mem:
            row["problems"] = (row["problems"] + "; " if row["problems"] else "") + \
                f"proven minima differ: PAYNT {p_min}, pomsat {s_mem}"
        rows.append(row)
        write(out, rows, args, have_paynt)
    return 1 if any(r["problems"] for r in rows) else 0


def write(out: Path, rows: list[dict[str, Any]], args: argparse.Namespace, have_paynt: bool) -> None:
    fields = sorted({k for r in rows for k in r}, key=lambda k: (k != "instance", k))
    with (out / "table.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    cmd = f"python benchmarks/vs_paynt.py --limit {args.limit:g} --reps {args.reps}" + \
        (" " + " ".join(args.instances) if args.instances else "")
    lines = [f"Command: `{cmd}` (whole processes one after the other, wall limit {args.limit:g} s each; medians "
             f"of the runs that proved the minimum, their count in brackets; a tool whose first run proves nothing is run once). The machine is shared (2 cores, "
             "other jobs running): the figures are noisy.", "",
             "| instance | PAYNT minimum | proven | s | pomsat memory | proven | s | faster |",
             "|---|---:|---|---:|---:|---|---:|---|"]
    both = faster = 0
    for r in rows:
        fast = ""
        if r["paynt_proven"] and r["pomsat_proven"] and r["paynt_s"] != "" and r["pomsat_s"] != "":
            both += 1
            fast = "pomsat" if float(r["pomsat_s"]) <= float(r["paynt_s"]) else "PAYNT"
            faster += fast == "pomsat"
        elif r["paynt_proven"] and not r["pomsat_proven"]:
            fast = "PAYNT only"
        elif r["pomsat_proven"] and not r["paynt_proven"]:
            fast = "pomsat only"
        lines.append(f"| {r['instance']} | {r['paynt_min'] if r['paynt_min'] is not None else '-'} | "
                     f"{'yes' if r['paynt_proven'] else 'no'} | {r['paynt_s'] or '-'} [{r['paynt_runs']}] | "
                     f"{r['pomsat_memory'] if r['pomsat_memory'] is not None else '-'} | "
                     f"{'yes' if r['pomsat_proven'] else 'no'} | {r['pomsat_s'] or '-'} [{r['pomsat_runs']}] | {fast} |")
    p_proven = sum(bool(r["paynt_proven"]) for r in rows)
    covered = sum(bool(r["paynt_proven"] and r["pomsat_proven"]) for r in rows)
    lines += ["", f"PAYNT proves the minimum on {p_proven} of {len(rows)}; pomsat proves it on {covered} of those "
              f"and on {sum(bool(r['pomsat_proven']) for r in rows)} in all; where both do ({both}), pomsat is "
              f"at least as fast on {faster}." if have_paynt else "PAYNT is not installed: only pomsat ran.",
              "Disagreements (PAYNT controllers rejected by pomsat's verifier, or different proven minima): "
              + ("; ".join(f"{r['instance']}: {r['problems']}" for r in rows if r["problems"]) or "none.")]
    (out / "table.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    raise SystemExit(main())
