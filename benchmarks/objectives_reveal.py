"""pomsat on the example POMDPs of pomdps-reveal, every objective their .tlsf files give.

The public repository gaperez64/pomdps-reveal ships Cassandra files with ``atom N:`` lines and,
beside each, a TLSF file whose GUARANTEES list one LTL specification per line. For every
``*.pomdp`` under 400 KB with a ``.tlsf`` this script reads each specification (``&&`` is ``&``,
TLSF's ``\\!`` is ``!``), and

* answers it by ``pomsat solve MODEL --objective SPEC`` with no class options (the default path:
  for reachability the auto schedule, for GF/FG/G the objective schedule), recording the answer,
  the strategy's memory and the wall time;
* answers it by the belief-support algorithm alone (``pomsat explicit``; not for FG, which it
  refuses), recording the answer and its time.

A malformed file (rows that do not sum to 1) and a specification outside pomsat's fragment
(X, ->) are rows too, saying so. A second table asks every well-formed model the objectives of
:data:`EXTRA` that its atoms allow (their headers have almost no FG): co-Büchi on real models
(SAT only), and more Büchi questions beside the belief supports. The tables go to
``results/objectives/reveal.md`` and the rows to ``reveal.json``::

    python benchmarks/objectives_reveal.py PATH/TO/pomdps-reveal/examples --time-limit 30
"""

from __future__ import annotations

import argparse
import json
import re
import time
from pathlib import Path
from typing import Any

from pomsat.compiler.errors import ModelError, UsageError
from pomsat.compiler.explicit import explicit
from pomsat.compiler.load import load_model
from pomsat.compiler.objective import parse
from pomsat.compiler.strategy.verify import verify
from pomsat.runners.solve.facade import answer
from pomsat.runners.solve.request import SolveRequest

MAX_BYTES = 400_000
#: objectives asked of every well-formed model beyond its headers (when it has the atoms)
EXTRA = ("GF p0", "FG p0", "GF p0 & G !p1", "FG !p1", "GF p0 & GF p1")


def specifications(tlsf: Path) -> list[str]:
    """The GUARANTEES of a TLSF file, one per line, in pomsat's spelling."""
    text = tlsf.read_text()
    m = re.search(r"GUARANTEES\s*\{(.*?)\}", text, re.S)
    if not m:
        return []
    out = []
    for line in m.group(1).splitlines():
        line = line.split("//", 1)[0].strip().rstrip(";").strip()
        if line:
            out.append(line.replace("\\!", "!").replace("&&", "&"))
    return out


def run_one(model: Path, spec: str, time_limit: float) -> dict[str, Any]:
    row: dict[str, Any] = {"model": model.name, "objective": spec}
    try:
        kind = parse(spec).kind
    except UsageError as exc:
        row.update(kind="-", answer="outside the fragment", note=str(exc).split(": ", 2)[-1])
        return row
    row["kind"] = kind
    try:
        t0 = time.perf_counter()
        pomdp = load_model(str(model), objective=spec)
        row["load_s"] = round(time.perf_counter() - t0, 3)
    except (ModelError, UsageError) as exc:
        row.update(answer="refused", note=str(exc))
        return row
    row["states"] = pomdp.num_states
    started = time.monotonic()
    result = answer(pomdp, SolveRequest(time_limit=time_limit), auto=True, started=started)
    row.update(answer=result.answer, solve_s=round(time.monotonic() - started, 3),
               memory=result.strategy.memory if result.strategy is not None else None,
               verified=result.verified)
    if kind == "cobuchi":
        row["explicit"] = "-"
        return row
    t1 = time.perf_counter()
    ex = explicit(pomdp)
    row["explicit_s"] = round(time.perf_counter() - t1, 4)
    row["explicit"] = "winning" if ex.winning else "losing"
    row["explicit_supports"] = ex.supports
    if ex.strategy is not None:
        row["explicit_memory"] = ex.strategy.memory
        row["explicit_verified"] = verify(pomdp, ex.strategy).ok
    return row


def extra_table(rows: list[dict[str, Any]]) -> list[str]:
    lines = ["", "## Beyond the headers", "",
             "Every model that reads, asked " + ", ".join(f"`{e}`" for e in EXTRA) + " where it has the atoms "
             "(same columns).", "",
             "| model | objective | kind | states | solve | memory | s | belief supports | supports | s |",
             "|---|---|---|---:|---|---:|---:|---|---:|---:|"]
    for r in rows:
        lines.append(
            f"| {r['model']} | `{r['objective']}` | {r.get('kind', '-')} | {r.get('states', '')} | {r['answer']} | "
            f"{r.get('memory') if r.get('memory') is not None else ''} | {r.get('solve_s', '')} | {r.get('explicit', '')} | "
            f"{r.get('explicit_supports', '')} | {r.get('explicit_s', '')} |")
    counts = {a: sum(r["answer"] == a for r in rows) for a in ("winning", "no-strategy", "unknown", "refused")}
    both = [r for r in rows if r.get("explicit") in ("winning", "losing") and r["answer"] in ("winning", "no-strategy")]
    agree = sum((r["answer"] == "winning") == (r["explicit"] == "winning") for r in both)
    fg = [r for r in rows if r.get("kind") == "cobuchi"]
    lines += ["", f"{len(rows)} rows: {counts['winning']} winning, {counts['no-strategy']} no-strategy, "
              f"{counts['unknown']} unknown, {counts['refused']} refused (a malformed row that these objectives "
              f"reach; F p0 does not read the rows of p0's states); `solve` and the belief supports agree on "
              f"{agree} of the {len(both)} rows both decide; {len(fg)} co-Büchi rows ({sum(r['answer'] == 'winning' for r in fg)} "
              "winning; co-Büchi is `no-strategy` only outside the MDP's almost-sure region, else `unknown`).", ""]
    return lines


def table(rows: list[dict[str, Any]], command: str) -> str:
    lines = [
        f"# pomsat on pomdps-reveal's examples: `{command}`",
        "",
        "Generated by the command above (the examples of gaperez64/pomdps-reveal at commit b836b4b, every "
        "`*.pomdp` under 400 KB with a `.tlsf`; one row per GUARANTEES line). `solve`: `pomsat solve MODEL "
        "--objective SPEC` with no class options (answer, memory of the verified strategy, wall seconds); "
        "`belief supports`: the belief-support algorithm alone (`pomsat explicit`, general strategies; FG is "
        "not decided by it). pomdps-reveal's own answers are not here: its solver needs spot, which this "
        "machine does not have.",
        "",
        "| model | objective | kind | states | solve | memory | s | belief supports | supports | s |",
        "|---|---|---|---:|---|---:|---:|---|---:|---:|",
    ]
    for r in rows:
        note = f" ({r['note'][:70]})" if r.get("note") and r["answer"] in ("refused", "outside the fragment") else ""
        lines.append(
            f"| {r['model']} | `{r['objective']}` | {r.get('kind', '-')} | {r.get('states', '')} | {r['answer']}{note} | "
            f"{r.get('memory') if r.get('memory') is not None else ''} | {r.get('solve_s', '')} | {r.get('explicit', '')} | "
            f"{r.get('explicit_supports', '')} | {r.get('explicit_s', '')} |")
    answered = [r for r in rows if r["answer"] in ("winning", "no-strategy", "unknown")]
    agree = [r for r in answered if r.get("explicit") in ("winning", "losing")
             and (r["answer"] == "winning") != (r["explicit"] == "losing")
             and r["answer"] != "unknown"]
    lines += ["", f"{len(rows)} rows: {len(answered)} answered by `solve` "
              f"({sum(r['answer'] == 'winning' for r in answered)} winning, "
              f"{sum(r['answer'] == 'no-strategy' for r in answered)} no-strategy, "
              f"{sum(r['answer'] == 'unknown' for r in answered)} unknown), "
              f"{sum(r['answer'] == 'refused' for r in rows)} refused (malformed files), "
              f"{sum(r['answer'] == 'outside the fragment' for r in rows)} outside the fragment; "
              f"`solve` and the belief-support algorithm agree on {len(agree)} of the "
              f"{sum(1 for r in answered if r.get('explicit') in ('winning', 'losing') and r['answer'] != 'unknown')} "
              "rows both decide.", ""]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("examples", type=Path)
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent.parent / "results" / "objectives")
    args = ap.parse_args()
    rows: list[dict[str, Any]] = []
    extra: list[dict[str, Any]] = []
    for model in sorted(args.examples.glob("*.pomdp")):
        tlsf = model.with_suffix(".tlsf")
        if model.stat().st_size >= MAX_BYTES or not tlsf.exists():
            continue
        for spec in specifications(tlsf):
            row = run_one(model, spec, args.time_limit)
            print(json.dumps(row), flush=True)
            rows.append(row)
        try:
            atoms = set(re.findall(r"^atom\s+(\d+)", model.read_text(), re.M))
            load_model(str(model), objective="G !p0" if "0" in atoms else "F p0")
        except (ModelError, UsageError):
            continue  # malformed, or no atom 0
        for spec in EXTRA:
            if all(a in atoms for a in re.findall(r"p(\d+)", spec)):
                row = run_one(model, spec, args.time_limit)
                print(json.dumps(row), flush=True)
                extra.append(row)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "reveal.json").write_text(json.dumps({"headers": rows, "extra": extra}, indent=1) + "\n")
    (args.out / "reveal.md").write_text(table(rows, command_line(args.time_limit)) + "\n".join(extra_table(extra)))


def command_line(time_limit: float) -> str:
    return f"python benchmarks/objectives_reveal.py pomdps-reveal/examples --time-limit {time_limit:g}"


if __name__ == "__main__":
    main()
