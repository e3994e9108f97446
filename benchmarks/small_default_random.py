"""The default answer path on random models against the brute-force oracle.

For each seed, a random POMDP from ``tests/oracle.py`` (the test oracle's generator), the default
path (:func:`pomsat.runners.solve.auto.solve_auto`, no flags but ``--time-limit``) and the oracle's
smallest memory of the obs controller (``exists_winning`` for μ = 1, 2, … up to the answer's memory).
Counts: winning answers, answers whose memory is the oracle's minimum, answers with
``memory_minimal`` true, and contradictions (a no-strategy the belief-support algorithm calls
winning, a memory_minimal the oracle refutes). In-process, one model after the other.

    python benchmarks/small_default_random.py --seeds 60
"""

from __future__ import annotations

import argparse
import random
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from oracle import SearchLimit, exists_winning, random_pomdp  # noqa: E402  (tests/oracle.py)

from pomsat.compiler.explicit import explicit  # noqa: E402
from pomsat.compiler.result import NO_STRATEGY, WINNING  # noqa: E402
from pomsat.runners.solve.auto import auto_class, solve_auto  # noqa: E402
from pomsat.runners.solve.search import SolveRequest  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=60)
    ap.add_argument("--first-seed", type=int, default=5000)
    ap.add_argument("--time-limit", type=float, default=30.0)
    args = ap.parse_args(argv)
    won = same = minimal = bad = 0
    walls = []
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        rng = random.Random(seed)
        p = random_pomdp(rng, min_states=6, max_states=int(rng.choice([8, 10, 12])), max_actions=3, max_obs=3)
        t0 = time.monotonic()
        r = solve_auto(p, SolveRequest(time_limit=args.time_limit), started=t0)
        walls.append(time.monotonic() - t0)
        if r.answer == NO_STRATEGY and explicit(p).winning:
            bad += 1
            print(f"seed {seed}: CONTRADICTION no-strategy, explicit winning", flush=True)
        if r.answer != WINNING or r.strategy is None:
            continue
        won += 1
        mu = r.strategy.memory
        least = None
        try:
            for m in range(1, mu + 1):
                if exists_winning(p, auto_class(m)) is not None:
                    least = m
                    break
        except SearchLimit:
            least = None
        if least is not None and r.memory_minimal and least < mu:
            bad += 1
            print(f"seed {seed}: CONTRADICTION memory_minimal at {mu}, oracle wins with {least}", flush=True)
        same += least == mu
        minimal += bool(r.memory_minimal)
        print(f"seed {seed}: {p.num_states} states, memory {mu}, minimal {r.memory_minimal}, oracle least {least}, "
              f"{walls[-1]:.2f} s", flush=True)
    print(f"winning {won}; memory equals the oracle's minimum on {same} ({100 * same / max(1, won):.0f} %); "
          f"memory_minimal on {minimal} ({100 * minimal / max(1, won):.0f} %); contradictions {bad}; "
          f"median wall {sorted(walls)[len(walls) // 2]:.2f} s")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
