"""``pomsat solvers [--solvers FILE] [--json]``: every registry entry, found or not, path and version.

The quickest way to see which solvers this machine can run and what a registry file changed.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from pomsat.runners.solvers.registry import SolverEntry, load_registry
from pomsat.runners.cli.commands import COMMANDS


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "solvers",
        help=COMMANDS["solvers"],
        description="List every solver entry of the registry (packaged solvers.yaml, then "
        "$POMSAT_SOLVERS, then --solvers FILE) with whether its binary is found, where, and its version.",
    )
    p.add_argument("--solvers", default=None, metavar="FILE", help="extra solver registry file")
    p.add_argument("--json", action="store_true", help="print a JSON list")
    p.set_defaults(func=run)


def describe(entry: SolverEntry) -> dict[str, Any]:
    """One entry as a JSON-ready dict (asks the version, which runs the binary once)."""
    path = entry.resolve()
    info: dict[str, Any] = {"name": entry.name, "found": path is not None, "path": path,
                            "version": None, "convention": entry.convention, "proof": entry.proof,
                            "source": entry.source}
    if path is not None:
        info["command"] = entry.command()  # a Python module entry: python -P -m MODULE
        try:
            info["version"] = entry.version()
        except OSError as exc:  # listed as a problem of this entry; the others are still shown
            info["error"] = f"cannot run {path}: {exc.strerror or exc}"
    return info


def run(args: argparse.Namespace) -> int:
    registry = load_registry(args.solvers)
    rows = [describe(entry) for entry in registry]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    width = max([len(r["name"]) for r in rows] + [4])
    for r in rows:
        state = "found    " if r["found"] else "not found"
        version = r["version"] or ("-" if not r["found"] else "unknown")
        extra = f"  ({r['error']})" if "error" in r else ""
        where = " ".join(r.get("command") or [r["path"] or "-"])
        print(f"{r['name']:<{width}}  {state}  {version:<10}  {where}{extra}")
    return 0
