"""The k race's larger bound compiled in a forked child (on) or after the smaller one (off): A/B.

Each run is a fresh process that loads SPEC and runs the search of ``pomsat solve SPEC --strategy
fsc --memory MU --controller paper`` (two cores, the k race) through
:func:`pomsat.runners.solve.search.solve`; "off" replaces ``runners.search._compile_aside`` by a function
that forks nothing, so both bounds compile in turn as before. The two variants alternate (on, off,
then off, on, ...) so that both see the same machine. Printed per variant: the median wall time of
the search (load included) and the pomsat process's own CPU time (the child's is not in it).

    python benchmarks/forked_compile.py hallway:HW6 2 3
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

CHILD = r'''
import json, resource, sys, time
from pomsat.runners.solve import search
if sys.argv[2] == "off":
    search._compile_aside = lambda *args, **kwargs: None
from pomsat.compiler.load import load_model
from pomsat.compiler.strategy.classes import StrategyClass
t = time.perf_counter()
pomdp = load_model(sys.argv[1])
cls = StrategyClass("fsc", int(sys.argv[3]), controller="paper")
result = search.solve(pomdp, search.SolveRequest(classes=(cls,), jobs=2))
own = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({"answer": result.answer, "wall": time.perf_counter() - t, "self_cpu": own.ru_utime + own.ru_stime}))
'''


def main() -> None:
    spec, mu, reps = sys.argv[1], sys.argv[2], int(sys.argv[3])
    runs: dict[str, list[dict]] = {"on": [], "off": []}
    for i in range(reps):
        for mode in (("on", "off") if i % 2 == 0 else ("off", "on")):
            out = subprocess.run([sys.executable, "-c", CHILD, spec, mode, mu], capture_output=True, text=True,
                                 cwd=REPO, check=True)
            runs[mode].append(json.loads(out.stdout.strip().splitlines()[-1]))
    for mode, rows in runs.items():
        walls = [round(r["wall"], 2) for r in rows]
        print(spec, mode, "wall", round(statistics.median(walls), 2), walls,
              "self_cpu", round(statistics.median(r["self_cpu"] for r in rows), 2), rows[0]["answer"])


if __name__ == "__main__":
    main()
