#!/usr/bin/env python3
"""Fake solver: runs the real CaDiCaL for a text DRAT proof, then writes it with one clause left out.

``--drop empty`` leaves out the empty clause (the proof then derives nothing); ``--drop N`` leaves
out the N-th added clause. It prints CaDiCaL's answer and exits with its code, so an UNSAT answer
arrives with a tampered proof.
"""
import subprocess
import sys
import tempfile

from _common import options

args = options(proof="", drop="empty")
with tempfile.NamedTemporaryFile("r", suffix=".drat") as tmp:
    run = subprocess.run(["cadical", "-q", "-n", args.cnf, "--no-binary", tmp.name], capture_output=True, text=True)
    lines = tmp.read().splitlines()
added = [i for i, line in enumerate(lines) if not line.startswith("d")]
gone = added[-1] if args.drop == "empty" else added[int(args.drop)]
with open(args.proof, "w") as out:
    out.write("".join(line + "\n" for i, line in enumerate(lines) if i != gone))
sys.stdout.write(run.stdout)
sys.exit(run.returncode)
