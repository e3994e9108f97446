"""Solve and proof-check times of an instance family's files (a benchmark, not a test).

For each row of ``DIR/instances.csv`` with its CNF in ``DIR`` (regenerate missing ones with the
``generator`` line of ``DIR/README.md``), runs the row's solver on the file REPS times (with a
text DRAT proof for an UNSAT row, as ``pomsat instances --certify`` does) and, for an UNSAT row,
checks the stored proof ``KEY.drat.xz`` with dratify REPS times (in a child, as ``pomsat
check-proof`` does). Reports medians of the solver's wall and CPU time and of the check's time.
No baseline: the family's CSV holds the times measured when it was written, in another run.

The machine is shared: wall times are noisy, the solver's CPU time less so.

    python benchmarks/instance_family.py results/instances/calibrated [--reps 3] [--time-limit 900]
"""

from __future__ import annotations

import argparse
import csv
import json
import platform
import statistics
import tempfile
from pathlib import Path

from pomsat.runners.process.executor import Limits
from pomsat.runners.solvers.proof_check import check_proof_file
from pomsat.runners.solvers.registry import load_registry
from pomsat.runners.solvers.run import run_solver


def measure(folder: Path, reps: int, time_limit: float) -> list[dict]:
    registry = load_registry()
    limits = Limits.of(time_limit, None)
    rows = []
    with open(folder / "instances.csv", newline="") as f:
        table = [r for r in csv.DictReader(f) if not r["duplicate_of"]]
    for r in table:
        cnf = folder / r["file"]
        entry = registry.get(r["solver"].split()[0])
        unsat = r["expected"].startswith("unsat")
        solves, checks = [], []
        for _ in range(reps):
            with tempfile.TemporaryDirectory(prefix="pomsat-bench-") as tmp:
                proof = Path(tmp) / "proof.drat" if unsat else None
                run = run_solver(entry, cnf, limits, Path(tmp), proof=proof)
                solves.append({"status": run.status, "wall_s": run.wall_s, "cpu_s": run.cpu_s})
            if unsat and r["proof"]:
                with tempfile.TemporaryDirectory(prefix="pomsat-bench-") as tmp:
                    check = check_proof_file(cnf, folder / r["proof"], limits, Path(tmp))
                    checks.append({"status": check.status, "check_s": check.check_s})
        row = {"instance": r["file"][: -len(".cnf.xz")], "expected": r["expected"], "clauses": int(r["clauses"]),
               "reference_s": r.get("reference_s", ""), "measure": r.get("measure", ""),
               "solve_wall_s": statistics.median(s["wall_s"] for s in solves),
               "solve_cpu_s": statistics.median(s["cpu_s"] for s in solves),
               "statuses": sorted({s["status"] for s in solves}),
               "proof_bytes": r["proof_bytes"], "runs": solves, "checks": checks,
               "check_s": statistics.median(c["check_s"] for c in checks) if checks else None,
               "check_statuses": sorted({c["status"] for c in checks})}
        rows.append(row)
        print(f"{row['instance']}: {row['statuses']} solve {row['solve_wall_s']:.2f} s wall, "
              f"{row['solve_cpu_s']:.2f} s CPU; check {row['check_s']}", flush=True)
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--time-limit", type=float, default=900)
    args = ap.parse_args()
    rows = measure(args.folder, args.reps, args.time_limit)
    command = f"python benchmarks/instance_family.py {args.folder} --reps {args.reps} --time-limit {args.time_limit:g}"
    (args.folder / "times.json").write_text(json.dumps({"command": command, "machine": platform.machine(),
                                                        "python": platform.python_version(), "rows": rows},
                                                       indent=1) + "\n")
    lines = [f"# Solve and proof-check times (medians of {args.reps} runs)", "",
             f"Made by `{command}` ({platform.machine()}, Python {platform.python_version()}; the machine "
             "was shared with other jobs, so wall times are noisy; the solver's CPU time is steadier).", "",
             "| instance | expected | clauses | calibration s | solve wall s | solve CPU s | proof bytes | check s |",
             "|---|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        check = f"{r['check_s']:.1f}" if r["check_s"] is not None else "-"
        lines.append(f"| {r['instance']} | {r['expected']} | {r['clauses']} | {r['reference_s']} ({r['measure']}) | "
                     f"{r['solve_wall_s']:.2f} | {r['solve_cpu_s']:.2f} | {r['proof_bytes'] or '-'} | {check} |")
    (args.folder / "times.md").write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
