#!/usr/bin/env python3
"""Fake solver: forks a child that setsid()s and double-forks a grandchild, which allocates --mb MB
(every page touched) and spins forever; the child exits at once (the grandchild is reparented).
The solver itself waits --wait seconds, says UNKNOWN and exits 0 (with --wait 0 it waits forever).
--pidfile: the grandchild writes its pid there once its memory is allocated ("PID" in the name
is replaced by that pid). --started DIR: the solver drops a file named by its pid there first."""
import os
import time

from _common import options, sleep_forever

args = options(mb=300, wait=0.0, pidfile="", started="")
if args.started:
    open(os.path.join(args.started, str(os.getpid())), "w").close()
if os.fork() == 0:
    os.setsid()
    if os.fork() == 0:
        held = bytearray(args.mb * 1024 * 1024)  # zero-filled: every page touched
        if args.pidfile:
            pidfile = args.pidfile.replace("PID", str(os.getpid()))
            with open(pidfile + ".tmp", "w") as f:
                f.write(str(os.getpid()))
            os.rename(pidfile + ".tmp", pidfile)
        x = 0
        while True:
            x += 1
    os._exit(0)
os.wait()
print("c grandchild escaped", flush=True)
if args.wait > 0:
    time.sleep(args.wait)
    print("s UNKNOWN", flush=True)
else:
    sleep_forever()
