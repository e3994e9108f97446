"""Containment figures: what the executor records for misbehaving solvers, against the truth.

For each case a real fake solver (``tests/fake_solvers/``) misbehaves and the script prints what
pomsat recorded beside what really happened (medians of ``--runs`` runs, default 3):

* escape: a grandchild that setsid()s, double-forks and holds 800 MB under a 500 MB limit:
  recorded status and peak vs the real peak, and seconds until the grandchild died after
  pomsat returned (5 s means still alive, killed by this script);
* orphan CPU: four reparented orphans burning 1 s of CPU time each: recorded vs real CPU time;
* pomsat killed: ``pomsat run`` SIGKILLed while its solver runs: seconds until the solver tree died;
* output: pomsat's peak RSS while the solver prints 500 MB (``ru_maxrss`` of pomsat and what it
  waited for);
* the attacks on the supervisor (``ISSUE20``): a solver that SIGKILLs or SIGSTOPs its supervisor (``pomsat
  run``, ``pomsat bench``, SIGTERM to pomsat meanwhile), a supervisor SIGKILLed from outside,
  3 GB held in a memfd, copy-on-write children, a fast writer, a 1 GB proof, two ``pomsat task``
  of one task at once, a bench with unreadable record files. ``--cases a,b`` runs some of them.

It uses whatever ``pomsat`` the interpreter imports, so the same script measures two checkouts:
``python benchmarks/containment_figures.py [--runs N]``. Results go to stdout (and
``results/containment/containment_figures.txt`` with ``--save``).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path

import psutil

from pomsat.runners.process.executor import Limits, execute

FAKES = Path(__file__).resolve().parent.parent / "tests" / "fake_solvers"
PY = sys.executable


def alive(marker: str) -> list[psutil.Process]:
    found = []
    for proc in psutil.process_iter(["cmdline", "status"]):
        try:
            if proc.info["status"] != psutil.STATUS_ZOMBIE and any(marker in a for a in proc.info["cmdline"] or ()):
                found.append(proc)
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
    return found


def until_gone(marker: str, cap: float = 5.0) -> float:
    start = time.monotonic()
    while alive(marker):
        if time.monotonic() - start >= cap:
            for proc in alive(marker):
                proc.kill()
            return cap
        time.sleep(0.01)
    return time.monotonic() - start


def escape(work: Path, cnf: Path) -> dict[str, object]:
    marker = f"fig-{uuid.uuid4().hex[:10]}"
    argv = [PY, str(FAKES / "escape_grow.py"), str(cnf), "--marker", marker, "--mb", "800"]
    out = execute(argv, Limits.of(10, 500), work)
    return {"limit": out.limit, "recorded_peak_mb": round(out.peak_rss_mb, 1), "real_peak_mb": ">= 800",
            "orphan_died_after_s": round(until_gone(marker), 2)}


def orphan_cpu(work: Path, cnf: Path) -> dict[str, object]:
    argv = [PY, str(FAKES / "orphan_cpu.py"), str(cnf), "--marker", "fig", "--children", "4", "--seconds", "1"]
    out = execute(argv, Limits(wall_s=60), work)
    return {"recorded_cpu_s": round(out.cpu_s, 2), "real_cpu_s": ">= 4"}


def pomsat_killed(work: Path, cnf: Path) -> dict[str, object]:
    marker = f"fig-{uuid.uuid4().hex[:10]}"
    pidfile = work / f"gc-{marker}.pid"
    registry = work / "reg.yaml"
    registry.write_text(json.dumps({"solvers": {"hold": {
        "binary": PY, "args": [str(FAKES / "escape_grow.py"), "{cnf}", "--marker", marker, "--mb", "10",
                               "--pidfile", str(pidfile)], "convention": "competition"}}}))
    proc = subprocess.Popen([PY, "-m", "pomsat", "run", str(cnf), "--solver", "hold", "--solvers", str(registry),
                             "--time-limit", "60"], start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    while not pidfile.exists():
        time.sleep(0.01)
    proc.kill()
    proc.wait()
    return {"solvers_died_after_s": round(until_gone(marker), 2)}


def output(work: Path, cnf: Path) -> dict[str, object]:
    registry = work / "chat.yaml"
    registry.write_text(json.dumps({"solvers": {"chatter": {
        "binary": PY, "args": [str(FAKES / "chatter.py"), "{cnf}", "--mb", "500"], "convention": "competition"}}}))
    wrapper = ("import resource, subprocess, sys; r = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL); "
               "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    done = subprocess.run([PY, "-c", wrapper, PY, "-m", "pomsat", "run", str(cnf), "--solver", "chatter",
                           "--solvers", str(registry), "--time-limit", "300", "--workdir", str(work / "w")],
                          capture_output=True, text=True, timeout=900)
    return {"pomsat_peak_rss_mb": round(int(done.stdout.split()[-1]) / 1024, 1)}


# -- the attacks on the supervisor, memory figures, bounded writes, records -------------
def _registry(work: Path, name: str, script: str, *args: str, **fields: object) -> Path:
    path = work / f"{name}.yaml"
    path.write_text(json.dumps({"solvers": {name: {"binary": PY, "args": [str(FAKES / script), "{cnf}", *args],
                                                   "convention": "competition", **fields}}}))
    return path


def _pomsat_run(work: Path, cnf: Path, registry: Path, name: str, limit: float, *,
                term_after: float | None = None, cap: float = 60.0) -> tuple[float, int | None, str]:
    """``pomsat run --json`` on a fake: (seconds until it ended, exit code or None if still running
    at ``cap``, the last line of stderr). ``term_after``: SIGTERM it after that many seconds."""
    start = time.monotonic()
    proc = subprocess.Popen([PY, "-m", "pomsat", "run", str(cnf), "--solver", name, "--solvers", str(registry),
                             "--time-limit", str(limit), "--json", "--workdir", str(work / f"w-{name}")],
                            start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if term_after is not None:
        try:
            proc.wait(timeout=term_after)
        except subprocess.TimeoutExpired:
            proc.terminate()
    try:
        out, err = proc.communicate(timeout=cap)
        code: int | None = proc.returncode
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        code = None
    lines = [line for line in err.strip().splitlines() if line.strip()]
    try:
        status = json.loads(out).get("status", "")
        reason = json.loads(out).get("message", "")
    except (json.JSONDecodeError, AttributeError):
        status, reason = "", ""
    tail = lines[-1][:80] if lines else f"{status} {reason[:60]}".strip()
    return round(time.monotonic() - start, 2), code, tail


def _count_alive(marker: str) -> int:
    count = len(alive(marker))
    for proc in alive(marker):
        proc.kill()
    return count


def solver_kills_supervisor(work: Path, cnf: Path) -> dict[str, object]:
    """The solver SIGKILLs its parent and burns CPU (with one burner child): what pomsat run says
    and how many of the fake's processes are still alive 1 s after it ended."""
    marker = f"fig-{uuid.uuid4().hex[:10]}"
    registry = _registry(work, "hitk", "hit_parent.py", "--marker", marker, "--signal", "KILL")
    wall, code, tail = _pomsat_run(work, cnf, registry, "hitk", 10)
    time.sleep(1)
    return {"ended_after_s": wall, "exit": code, "says": tail, "alive_after_1s": _count_alive(marker)}


def solver_stops_supervisor(work: Path, cnf: Path) -> dict[str, object]:
    """The solver SIGSTOPs its parent: ``pomsat run --time-limit 3`` (capped at 30 s by this script)."""
    marker = f"fig-{uuid.uuid4().hex[:10]}"
    registry = _registry(work, "hits", "hit_parent.py", "--marker", marker, "--signal", "STOP")
    wall, code, tail = _pomsat_run(work, cnf, registry, "hits", 3, cap=30)
    time.sleep(1)
    alive_after = _count_alive(marker)
    for proc in psutil.process_iter(["cmdline", "status"]):  # a stopped supervisor left behind
        try:
            if proc.info["status"] == psutil.STATUS_STOPPED and "supervisor.py" in " ".join(proc.info["cmdline"] or ()):
                proc.kill()
        except psutil.Error:
            continue
    return {"ended_after_s": wall, "exit": code, "says": tail, "alive_after_1s": alive_after}


def sigterm_with_stopped_supervisor(work: Path, cnf: Path) -> dict[str, object]:
    """As above with ``--time-limit 60``, and SIGTERM to pomsat after 1 s (capped at 30 s)."""
    marker = f"fig-{uuid.uuid4().hex[:10]}"
    registry = _registry(work, "hitt", "hit_parent.py", "--marker", marker, "--signal", "STOP")
    wall, code, tail = _pomsat_run(work, cnf, registry, "hitt", 60, term_after=1.0, cap=30)
    time.sleep(1)
    alive_after = _count_alive(marker)
    for proc in psutil.process_iter(["cmdline", "status"]):
        try:
            if proc.info["status"] == psutil.STATUS_STOPPED and "supervisor.py" in " ".join(proc.info["cmdline"] or ()):
                proc.kill()
        except psutil.Error:
            continue
    return {"ended_after_s": wall, "exit": code, "alive_after_1s": alive_after}


def supervisor_killed_from_outside(work: Path, cnf: Path) -> dict[str, object]:
    """``execute`` of a hanging fake; its supervisor SIGKILLed after 1 s: what execute returned,
    solver copies started, and processes alive 1 s later."""
    import threading

    marker = f"fig-{uuid.uuid4().hex[:10]}"
    argv = [PY, str(FAKES / "hang.py"), str(cnf), "--marker", marker, "--children", "1"]
    starts: set[int] = set()
    result: dict[str, object] = {}

    def watch() -> None:
        end = time.monotonic() + 8
        killed = False
        while time.monotonic() < end:
            found = alive(marker)
            starts.update(p.pid for p in found if p.ppid() not in {q.pid for q in found})
            if found and not killed and time.monotonic() > end - 7:
                try:
                    psutil.Process(found[0].pid).parent().kill()  # the supervisor (or the shim's parent)
                except psutil.Error:
                    pass
                killed = True
            time.sleep(0.05)

    watcher = threading.Thread(target=watch)
    watcher.start()
    start = time.monotonic()
    try:
        out = execute(argv, Limits.of(5, 500), work)
        result["returned"] = f"rc {out.returncode} limit {out.limit} {getattr(out, 'supervisor_error', None) or ''}".strip()
    except Exception as exc:  # noqa: BLE001 - the figure is what happened
        result["returned"] = f"{type(exc).__name__}: {str(exc)[:60]}"
    result["ended_after_s"] = round(time.monotonic() - start, 2)
    watcher.join()
    result["solver_copies_started"] = len(starts)
    time.sleep(1)
    result["alive_after_1s"] = _count_alive(marker)
    return result


def memfd_memory(work: Path, cnf: Path) -> dict[str, object]:
    """3 GB written into a memfd (never mapped) under a 500 MB limit."""
    argv = [PY, str(FAKES / "memfd_hold.py"), str(cnf), "--mb", "3000"]
    try:  # the file cap raised where pomsat has one (by default it stops the memfd at 64 MB)
        limits = Limits(time_s=10, mem_mb=500, max_output_mb=4000)
    except TypeError:
        limits = Limits.of(10, 500)
    out = execute(argv, limits, work)
    return {"limit": out.limit, "recorded_peak_mb": round(out.peak_rss_mb, 1), "real_mb": ">= 3000",
            "source": getattr(out, "memory_source", "rss")}


def cow_memory(work: Path, cnf: Path) -> dict[str, object]:
    """A 500 MB parent forks 4 sleepers (copy-on-write) under a 2000 MB limit."""
    argv = [PY, str(FAKES / "cow_fork.py"), str(cnf), "--mb", "500", "--children", "4"]
    out = execute(argv, Limits.of(10, 2000), work)
    return {"limit": out.limit, "recorded_peak_mb": round(out.peak_rss_mb, 1), "real_mb": "~510 (PSS)",
            "source": getattr(out, "memory_source", "rss")}


def cow_many(work: Path, cnf: Path) -> dict[str, object]:
    """A 100 MB parent forks 1,000 sleepers under a 1900 MB limit (100 GB of summed RSS)."""
    argv = [PY, str(FAKES / "cow_fork.py"), str(cnf), "--mb", "100", "--children", "1000", "--hold", "3"]
    out = execute(argv, Limits.of(120, 1900), work)
    return {"limit": out.limit, "recorded_peak_mb": round(out.peak_rss_mb, 1), "summed_rss_mb": ">= 100000",
            "source": getattr(out, "memory_source", "rss"),
            "supervisor_error": getattr(out, "supervisor_error", None)}


def fast_output(work: Path, cnf: Path) -> dict[str, object]:
    """A solver printing 500 MB as fast as it can under the 64 MB output limit: MB on disk."""
    argv = [PY, str(FAKES / "chatter.py"), str(cnf), "--mb", "500", "--kind", "c"]
    out = execute(argv, Limits(wall_s=60), work, name="chat")
    return {"limit": out.limit, "on_disk_mb": round(((work / "chat.out").stat().st_size
                                                      + (work / "chat.err").stat().st_size) / 2**20, 1)}


def big_proof(work: Path, cnf: Path) -> dict[str, object]:
    """A registry entry with ``proof: drat-text`` writing a 1 GB proof (``run_solver(proof=...)``,
    what ``solve --certify`` does) under a 256 MB proof limit (where pomsat has one): MB on disk
    and the status."""
    from pomsat.runners.solvers.registry import load_registry
    from pomsat.runners.solvers.run import run_solver

    registry = _registry(work, "prf", "sized_proof.py", "--mb", "1000", proof="drat-text",
                         proof_args=["--proof", "{proof}"])
    proof = work / "big.drat"
    try:
        limits = Limits(wall_s=60, max_proof_mb=256)  # type: ignore[call-arg]
    except TypeError:  # a pomsat without a proof limit
        limits = Limits(wall_s=60)
    result = run_solver(load_registry(registry).get("prf"), cnf, limits, work / "w-prf", proof=proof)
    size = proof.stat().st_size / 2**20 if proof.exists() else 0.0
    if proof.exists():
        proof.unlink()
    return {"proof_on_disk_mb": round(size, 1), "says": f"{result.status} {result.message[:60]}"}


def _hold_suite(work: Path, name: str, marker: str, tasks: int = 1,
                script: tuple[str, ...] = ("hang.py", "--children", "0")) -> tuple[Path, Path]:
    registry = _registry(work, "kissat", script[0], "--marker", marker, *script[1:],
                         version_args=["-c", "print('fake 1.0')"])
    repo = Path(__file__).resolve().parent.parent
    suite = {"name": name, "limits": {"time_s": 2, "mem_mb": 1024}, "repetitions": tasks,
             "instances": [{"model": str(repo / "examples" / "paper-m1.yaml"), "expected": "winning"}],
             "configurations": [{"name": "fake", "solver": "kissat", "encoding": "layered"}]}
    path = work / f"{name}.json"
    path.write_text(json.dumps(suite))
    return path, registry


def bench_solver_kills_supervisor(work: Path, cnf: Path) -> dict[str, object]:
    """``pomsat bench`` of 2 tasks whose solver SIGKILLs its supervisor (one burner child each):
    the records' statuses, seconds, and the fake's processes alive 1 s after the bench ended."""
    marker = f"fig-{uuid.uuid4().hex[:10]}"
    name = f"hit{uuid.uuid4().hex[:6]}"
    suite, registry = _hold_suite(work, name, marker, tasks=2, script=("hit_parent.py", "--signal", "KILL"))
    results = work / f"res-{marker}"
    start = time.monotonic()
    done = subprocess.run([PY, "-m", "pomsat", "bench", str(suite), "--jobs", "1", "--results", str(results), "-q"],
                          env={**os.environ, "POMSAT_SOLVERS": str(registry)}, capture_output=True, text=True,
                          timeout=300)
    wall = round(time.monotonic() - start, 2)
    time.sleep(1)
    records = [json.loads(p.read_text()) for p in sorted((results / name / "records").glob("*.json"))]
    return {"exit": done.returncode, "statuses": [r.get("status") for r in records], "bench_s": wall,
            "reason": (records[0].get("reason") or "")[:70] if records else "", "alive_after_1s": _count_alive(marker)}


def two_tasks_at_once(work: Path, cnf: Path) -> dict[str, object]:
    """Two ``pomsat task RUN 0`` at once (a 2 s TIMEOUT task; one task's search runs the fake
    2-3 times): how many elements ran it, solver processes started, records."""
    marker = f"fig-{uuid.uuid4().hex[:10]}"
    suite, registry = _hold_suite(work, f"twice{uuid.uuid4().hex[:6]}", marker)
    env = {**os.environ, "POMSAT_SOLVERS": str(registry)}
    run_dir = work / f"run-{marker}"
    subprocess.run([PY, "-m", "pomsat", "array", str(suite), "--out", str(run_dir), "--dry-run"], env=env,
                   capture_output=True, check=True, timeout=120)
    procs = [subprocess.Popen([PY, "-m", "pomsat", "task", str(run_dir), "0"], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.DEVNULL, text=True) for _ in range(2)]
    seen: set[int] = set()
    while any(p.poll() is None for p in procs):
        seen.update(p.pid for p in alive(marker))
        time.sleep(0.02)
    said = [p.stdout.read() if p.stdout else "" for p in procs]
    ran = sum("nothing to do" not in text for text in said)
    records = list((run_dir / "records").glob("*.json"))
    return {"elements_that_ran_it": ran, "solver_processes": len(seen), "records": len(records)}


def bad_record(work: Path, cnf: Path) -> dict[str, object]:
    """A bench of 4 tasks with a truncated record and a non-UTF-8 file in records/: exit code and
    how many tasks ran."""
    marker = f"fig-{uuid.uuid4().hex[:10]}"
    name = f"bad{uuid.uuid4().hex[:6]}"
    suite, registry = _hold_suite(work, name, marker, tasks=4)
    env = {**os.environ, "POMSAT_SOLVERS": str(registry)}
    results = work / f"res-{marker}"
    records = results / name / "records"
    records.mkdir(parents=True)
    (records / "truncated.json").write_text('{"a":')
    (records / "latin1.json").write_bytes(b'{"task": "\xe9"}')
    seen: set[int] = set()
    proc = subprocess.Popen([PY, "-m", "pomsat", "bench", str(suite), "--jobs", "2", "--results", str(results), "-q"],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    while proc.poll() is None:
        seen.update(p.pid for p in alive(marker))
        time.sleep(0.05)
    err = proc.stderr.read() if proc.stderr else ""
    written = [p for p in records.glob("*.json") if p.name not in ("truncated.json", "latin1.json")]
    return {"exit": proc.returncode, "tasks_run": len(seen), "records_written": len(written),
            "last_stderr": (err.strip().splitlines() or [""])[-1][:70]}


ISSUE20 = (solver_kills_supervisor, bench_solver_kills_supervisor, solver_stops_supervisor, sigterm_with_stopped_supervisor,
           supervisor_killed_from_outside, memfd_memory, cow_memory, cow_many, fast_output, big_proof,
           two_tasks_at_once, bad_record)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--save", action="store_true")
    parser.add_argument("--cases", default="", help="comma-separated case names (default: all)")
    args = parser.parse_args()
    import pomsat

    lines = [f"pomsat from {Path(pomsat.__file__).parent.parent}; {os.cpu_count()} cores, load "
             f"{os.getloadavg()[0]:.1f} (a shared, noisy machine); medians of {args.runs} runs"]
    with tempfile.TemporaryDirectory(prefix="pomsat-figures-") as tmp:
        work = Path(tmp)
        cnf = work / "f.cnf"
        cnf.write_text("p cnf 2 2\n1 2 0\n-1 0\n")
        cases = (escape, orphan_cpu, pomsat_killed, output, *ISSUE20)
        if args.cases:
            cases = tuple(c for c in cases if c.__name__ in args.cases.split(","))
        for case in cases:
            runs = [case(work, cnf) for _ in range(args.runs)]
            merged: dict[str, object] = {}
            for key in runs[0]:
                values = [r[key] for r in runs]
                merged[key] = statistics.median(values) if all(isinstance(v, (int, float)) for v in values) else values[0]
            lines.append(f"{case.__name__}: {json.dumps(merged)}")
            print(lines[-1], flush=True)
    if args.save:
        out = Path(__file__).resolve().parent.parent / "results" / "containment" / "containment_figures.txt"
        with open(out, "a", encoding="utf-8") as fh:
            fh.write("\n".join(lines) + "\n\n")


if __name__ == "__main__":
    signal.signal(signal.SIGINT, signal.default_int_handler)
    main()
