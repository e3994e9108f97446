#!/usr/bin/env python3
"""Fake solver: prints --mb MB of --kind lines ("v": value lines repeating the literals 1 and 2,
"c": comments), as fast as it can, then "s SATISFIABLE" and exits 10."""
import sys

from _common import options

args = options(mb=100.0, kind="v")
lits = " ".join(["1", "2"] * 6000)
line = (f"v {lits}\n" if args.kind == "v" else "c " + "x" * 78 + "\n").encode()
out = sys.stdout.buffer
written = 0
while written < args.mb * 1024 * 1024:
    out.write(line)
    written += len(line)
out.write(b"s SATISFIABLE\n")
out.flush()
sys.exit(10)
