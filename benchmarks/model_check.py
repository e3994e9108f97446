"""Reading a solver's model and checking it against the CNF, before and after (a benchmark).

It exists because on HW5 (mu = 2, layered, k = 60: 2.2M variables) reading kissat's model and
checking it against the CNF took about as long as a fifth of the solver's own time. The CNF is
compiled and solved once (kissat); then, REPS times per version in fresh processes (interleaved
with ``--baseline REF``), the CPU time of ``conventions.parse`` of the solver's output and of
``cnfcheck.check_model_detail`` of the model against the file.

    python benchmarks/model_check.py [--reps 3] [--baseline REF] [--spec hallway:HW5] [--memory 2] [--k 60]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import checkouts  # benchmarks/checkouts.py, beside this script

_CHILD = r'''
import json, sys, time
from pomsat.runners.solvers.conventions import parse
from pomsat.compiler.cnfcheck import check_model_detail, read_header
cnf, out, code = sys.argv[1], open(sys.argv[2]).read(), int(sys.argv[3])
nvars = read_header(cnf)[0]
t = time.process_time(); parsed = parse("competition", out, None, code, max_var=nvars); p = time.process_time() - t
t = time.process_time(); r = check_model_detail(cnf, parsed.assignment); c = time.process_time() - t
print(json.dumps({"parse_s": p, "check_s": c, "literals": len(parsed.assignment), "falsified": r.falsified}))
'''


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--baseline", default=None)
    ap.add_argument("--spec", default="hallway:HW5")
    ap.add_argument("--memory", type=int, default=2)
    ap.add_argument("--k", type=int, default=60)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        cnf = tmp / "x.cnf"
        subprocess.run([sys.executable, "-m", "pomsat", "compile", args.spec, "--strategy", "fsc", "--memory",
                        str(args.memory), "--controller", "paper", "--encoding", "layered", "--k", str(args.k),
                        "-o", str(cnf)], check=True, capture_output=True, cwd=checkouts.NEUTRAL_CWD,
                       env=checkouts.env_for(checkouts.import_path(checkouts.ROOT, tmp / "compile-path")))
        kissat = json.loads(subprocess.run([sys.executable, "-m", "pomsat", "solvers", "--json"], capture_output=True,
                                           text=True, check=True, cwd=checkouts.NEUTRAL_CWD).stdout)
        binary = next(s["path"] for s in kissat if s["name"] == "kissat")
        solved = subprocess.run([binary, "-q", str(cnf)], capture_output=True, text=True)
        out = tmp / "out.txt"
        out.write_text(solved.stdout)
        with checkouts.versions(tmp, args.baseline) as codes:
            def one(env: dict[str, str]) -> dict:
                return json.loads(subprocess.run([sys.executable, "-c", _CHILD, str(cnf), str(out), str(solved.returncode)],
                                                 capture_output=True, text=True, check=True, env=env,
                                                 cwd=checkouts.NEUTRAL_CWD).stdout)
            runs = checkouts.interleaved(codes, args.reps, one, args.spec)
    print(f"# python benchmarks/model_check.py {' '.join(sys.argv[1:])}")
    for label, rs in runs.items():
        print(f"{label}: parse {statistics.median(r['parse_s'] for r in rs):.2f} s, check "
              f"{statistics.median(r['check_s'] for r in rs):.2f} s CPU (medians of {len(rs)}; "
              f"{rs[0]['literals']:,} literals)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
