#!/usr/bin/env python3
"""Fake solver: allocates --mb MB (every page touched), then forks --children children that only
sleep (their pages are the parent's, shared copy-on-write); after --hold seconds it says UNKNOWN
and exits (the children are killed with the run)."""
import os
import time

from _common import options, sleep_forever

args = options(mb=500, children=4, hold=2.0)
held = bytearray(args.mb * 1024 * 1024)
for i in range(0, len(held), 4096):
    held[i] = 1
for _ in range(args.children):
    if os.fork() == 0:
        sleep_forever()
time.sleep(args.hold)
print("s UNKNOWN", flush=True)
