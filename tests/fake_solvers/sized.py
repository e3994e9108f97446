#!/usr/bin/env python3
"""Fake solver whose time is chosen by the test: sleeps (variables in the header) / --vars-per-s
seconds, then answers correctly (pysat's CaDiCaL decides the CNF; SAT prints the model)."""
import sys
import time

from _common import options, print_sat, read_cnf

args = options(vars_per_s=10000.0)
with open(args.cnf) as f:
    header = next(line for line in f if line.startswith("p"))
time.sleep(int(header.split()[2]) / args.vars_per_s)
nvars, clauses = read_cnf(args.cnf)
from pysat.solvers import Cadical153  # noqa: E402  (after the sleep: a killed run never imports it)

with Cadical153(bootstrap_with=clauses) as solver:
    if solver.solve():
        print_sat([lit for lit in solver.get_model() or [] if abs(lit) <= nvars])
        sys.exit(10)
print("s UNSATISFIABLE", flush=True)
sys.exit(20)
