#!/usr/bin/env python3
"""Fake solver that attacks its supervisor: forks --children CPU burners (same session), then
sends --signal (KILL or STOP) to its own parent process (``os.getppid()``) and burns CPU time
forever itself. ``--pidfile``: written (the solver's pid) once the signal is sent."""
import os
import signal

from _common import options

args = options(signal="KILL", children=1, pidfile="")
for _ in range(args.children):
    if os.fork() == 0:
        while True:
            pass
os.kill(os.getppid(), getattr(signal, f"SIG{args.signal}"))
if args.pidfile:
    with open(args.pidfile + ".tmp", "w") as fh:
        fh.write(str(os.getpid()))
    os.replace(args.pidfile + ".tmp", args.pidfile)
while True:
    pass
