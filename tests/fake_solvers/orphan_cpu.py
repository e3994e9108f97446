#!/usr/bin/env python3
"""Fake solver: starts --children short-lived orphans (fork, the child forks a grandchild and exits
at once, so the grandchild is reparented) that each burn --seconds of CPU time and exit. The
solver waits until they are all done (it cannot wait for them: they are not its children), then
says UNKNOWN and exits 0."""
import os
import time

from _common import options

args = options(children=4, seconds=0.5)
done_dir = os.path.join(os.path.dirname(os.path.abspath(args.cnf)), f".orphan-cpu-{os.getpid()}")  # beside the CNF
os.mkdir(done_dir)
for i in range(args.children):
    if os.fork() == 0:
        if os.fork() == 0:
            x = 0
            while time.process_time() < args.seconds:
                for _ in range(10000):
                    x += 1
            open(f"{done_dir}/{i}", "w").close()
            os._exit(0)
        os._exit(0)
    os.wait()
while len(os.listdir(done_dir)) < args.children:
    time.sleep(0.01)
for name in os.listdir(done_dir):
    os.unlink(f"{done_dir}/{name}")
os.rmdir(done_dir)
time.sleep(0.05)  # the last orphan has exited by now
print("s UNKNOWN", flush=True)
