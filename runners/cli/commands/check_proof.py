"""``pomsat check-proof CNF PROOF``: re-check a stored DRAT proof with the independent checker.

What ``solve --certify`` and ``instances --certify`` did, from the files alone: the proof (text
DRAT, plain or ``.xz``) is checked against the CNF (plain, ``.gz``, ``.xz``) by dratify in a child
process under ``--time-limit`` / ``--mem-limit``. Exit 0 if the proof is verified, 1 if it is
rejected or the check could not finish, 2 for unreadable input.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path
from typing import Any

from pomsat.compiler.errors import UsageError
from pomsat.runners.cli.exit_codes import CHECK_FAILED, DONE
from pomsat.runners.cli.options import positive_number
from pomsat.runners.solvers.proof_check import check_limits, check_proof_file, require_checker
from pomsat.runners.cli.commands import COMMANDS


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("check-proof", help=COMMANDS["check-proof"],
                              description="Check a text DRAT proof (plain or .xz) of a CNF with dratify, "
                                          "in a child process under the limits given.")
    p.add_argument("cnf", metavar="CNF", help="the DIMACS CNF (plain, .gz or .xz)")
    p.add_argument("proof", metavar="PROOF", help="its text DRAT proof (plain or .xz)")
    p.add_argument("--time-limit", type=positive_number, default=None, metavar="S", help="limit for the check")
    p.add_argument("--mem-limit", type=positive_number, default=None, metavar="MB", help="memory limit for the check")
    p.add_argument("--json", action="store_true", help="print the check's result as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    require_checker()
    for path in (args.cnf, args.proof):
        if not os.path.isfile(path):
            raise UsageError(f"{path}: no such file")
    with tempfile.TemporaryDirectory(prefix="pomsat-check-") as tmp:
        check = check_proof_file(args.cnf, args.proof, check_limits(args.time_limit, args.mem_limit), Path(tmp))
    if args.json:
        print(json.dumps(check.as_dict()))
    else:
        print(f"{check.status.lower()} ({check.checker}, {check.proof_bytes} bytes, {check.check_s:.3f}s): {check.reason}")
    return DONE if check.ok else CHECK_FAILED
