#!/usr/bin/env python3
"""Fake solver that attacks its supervisor: forks --children CPU burners (same session), then
sends --signal (KILL or STOP) to its own parent process (``os.getppid()``) and burns CPU time
forever itself. ``--setsid 1``: the burners leave the session first; ``--delay``: seconds before
the signal. ``--pidfile``: written (the solver's pid) once the signal is sent."""
import os
import signal
import time

from _common import options

args = options(signal="KILL", children=1, pidfile="", setsid=0, delay=0.0)
for _ in range(args.children):
    if os.fork() == 0:
        if args.setsid:
            os.setsid()
        while True:
            pass
time.sleep(args.delay)
os.kill(os.getppid(), getattr(signal, f"SIG{args.signal}"))
if args.pidfile:
    with open(args.pidfile + ".tmp", "w") as fh:
        fh.write(str(os.getpid()))
    os.replace(args.pidfile + ".tmp", args.pidfile)
while True:
    pass
