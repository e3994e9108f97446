"""Storm's qualitative analysis of a DRN file (its iterative policy search, Junges, Jansen and Seshia,
CAV 2021) in a child process under a wall-clock limit: the baseline that pomsat is compared with.

The C++ search cannot be interrupted from Python, so every call runs ``python -m
benchmarks/storm_search.py FILE.drn`` in its own process group, killed when the limit passes.
The child reads the DRN with choice labels, makes the POMDP canonic, prepares it for the
qualitative search of ``Pmax=? [!"avoid" U "goal"]`` (``F "goal"`` when no state is labelled
``avoid``) and asks whether the initial state wins almost surely, with lookahead = the number of
states (the command line's default). Storm's "yes" is sound; its "no" only means the search found
nothing (the search is incomplete). stormpy is an optional dependency (the ``prism`` extra).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

#: Storm's answers as this module reports them
YES, NO, TIMEOUT, ERROR = "yes", "no", "timeout", "error"


@dataclass(frozen=True)
class StormAnswer:
    answer: str  # YES, NO, TIMEOUT or ERROR
    wall_s: float  # the whole child process, parsing included
    search_s: float | None = None  # preparation and search alone, as the child measured it
    states: int | None = None
    detail: str = ""


def storm_qualitative(drn: str | os.PathLike[str], wall_limit_s: float) -> StormAnswer:
    """Storm's iterative search on ``drn`` in a child process killed after ``wall_limit_s``.

    >>> storm_qualitative("/nonexistent.drn", 30).answer
    'error'
    """
    start = time.monotonic()
    cmd = [sys.executable, os.fspath(Path(__file__).resolve()), os.fspath(drn)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        out, err = proc.communicate(timeout=wall_limit_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return StormAnswer(TIMEOUT, time.monotonic() - start)
    wall = time.monotonic() - start
    last = out.strip().splitlines()[-1] if out.strip() else ""
    try:
        data = json.loads(last)
    except ValueError:
        tail = (err.strip().splitlines() or ["no output"])[-1]
        return StormAnswer(ERROR, wall, detail=f"exit {proc.returncode}: {tail}")
    return StormAnswer(YES if data["says_yes"] else NO, wall, data["search_s"], data["states"])


def _child(path: str) -> dict[str, object]:
    import stormpy  # noqa: PLC0415 - optional dependency, imported in the child only
    import stormpy.io  # noqa: PLC0415
    import stormpy.pomdp  # noqa: PLC0415

    options = stormpy.io.DirectEncodingParserOptions()
    options.build_choice_labeling = True
    model = stormpy.build_model_from_drn(path, options=options)
    has_avoid = "avoid" in model.labeling.get_labels()
    formula = 'Pmax=? [!"avoid" U "goal"]' if has_avoid else 'Pmax=? [F "goal"]'
    prop = stormpy.parse_properties(formula)[0]
    start = time.monotonic()
    model = stormpy.pomdp.make_canonic(model)
    prepared = stormpy.pomdp.prepare_for_qualitative_search(model, prop)
    search = stormpy.pomdp.create_iterative_policy_search(prepared, prop)
    says_yes = bool(search.analyze_for_initial_states(prepared.nr_states))
    return {"says_yes": says_yes, "search_s": time.monotonic() - start, "states": model.nr_states}


if __name__ == "__main__":
    print(json.dumps(_child(sys.argv[1])), flush=True)
