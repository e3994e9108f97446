#!/usr/bin/env python3
"""Fake solver for races: hangs (with --children children) on a CNF whose path contains --hang,
crashes (exit 1, no answer) on one whose path contains --crash, answers UNSAT at once (exit 20)
on one whose path contains --unsat; runs the real solver --real (competition output) on any
other CNF."""
import os
import sys

from _common import options, sleep_forever

args = options(hang="", crash="", unsat="", real="kissat", children=1)
if args.unsat and args.unsat in args.cnf:
    print("s UNSATISFIABLE", flush=True)
    sys.exit(20)
if args.crash and args.crash in args.cnf:
    print("c crashing", flush=True)
    sys.exit(1)
if args.hang and args.hang in args.cnf:
    for _ in range(args.children):
        if os.fork() == 0:
            sleep_forever()
    print("c hanging", flush=True)
    sleep_forever()
os.execv(args.real, [args.real, "-q", args.cnf])
