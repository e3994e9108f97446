"""Containment figures: what the executor records for misbehaving solvers, against the truth.

For each case a real fake solver (``tests/fake_solvers/``) misbehaves and the script prints what
pomsat recorded beside what really happened (medians of ``--runs`` runs, default 3):

* escape: a grandchild that setsid()s, double-forks and holds 800 MB under a 500 MB limit:
  recorded status and peak vs the real peak, and seconds until the grandchild died after
  pomsat returned (5 s means still alive, killed by this script);
* orphan CPU: four reparented orphans burning 1 s of CPU time each: recorded vs real CPU time;
* pomsat killed: ``pomsat run`` SIGKILLed while its solver runs: seconds until the solver tree died;
* output: pomsat's peak RSS while the solver prints 500 MB (``ru_maxrss`` of pomsat and what it
  waited for).

It uses whatever ``pomsat`` the interpreter imports, so the same script measures two checkouts:
``python benchmarks/containment_figures.py [--runs N]``. Results go to stdout (and
``results/containment_figures.txt`` with ``--save``).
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--save", action="store_true")
    args = parser.parse_args()
    import pomsat

    lines = [f"pomsat from {Path(pomsat.__file__).parent.parent}; {os.cpu_count()} cores, load "
             f"{os.getloadavg()[0]:.1f} (a shared, noisy machine); medians of {args.runs} runs"]
    with tempfile.TemporaryDirectory(prefix="pomsat-figures-") as tmp:
        work = Path(tmp)
        cnf = work / "f.cnf"
        cnf.write_text("p cnf 2 2\n1 2 0\n-1 0\n")
        for case in (escape, orphan_cpu, pomsat_killed, output):
            runs = [case(work, cnf) for _ in range(args.runs)]
            merged: dict[str, object] = {}
            for key, value in runs[0].items():
                values = [r[key] for r in runs]
                merged[key] = statistics.median(values) if all(isinstance(v, (int, float)) for v in values) else values[0]
            lines.append(f"{case.__name__}: {json.dumps(merged)}")
            print(lines[-1], flush=True)
    if args.save:
        out = Path(__file__).resolve().parent.parent / "results" / "containment_figures.txt"
        with open(out, "a", encoding="utf-8") as fh:
            fh.write("\n".join(lines) + "\n\n")


if __name__ == "__main__":
    signal.signal(signal.SIGINT, signal.default_int_handler)
    main()
