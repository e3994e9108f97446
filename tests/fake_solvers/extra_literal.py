#!/usr/bin/env python3
"""Fake solver: a right model, plus one more literal (``--extra``, default 44) beyond the header."""
import sys

from _common import brute_model, options, read_cnf

args = options(extra="44")
nvars, clauses = read_cnf(args.cnf)
model = brute_model(nvars, clauses)
if model is None:
    print("s UNSATISFIABLE")
    sys.exit(20)
print("s SATISFIABLE")
print("v " + " ".join(map(str, model)) + f" {args.extra} 0")
sys.exit(10)
