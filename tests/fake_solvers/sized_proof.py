#!/usr/bin/env python3
"""Fake solver that writes a --mb MB "proof" to the path after --proof, as fast as it can, then
says UNSAT (exit 20)."""
import sys

from _common import options

args = options(mb=2000, proof="")
line = b"1 2 3 4 5 6 7 8 9 10 0\n" * 4096
written = 0
with open(args.proof, "wb") as fh:
    while written < args.mb * 1024 * 1024:
        fh.write(line)
        written += len(line)
print("s UNSATISFIABLE", flush=True)
sys.exit(20)
