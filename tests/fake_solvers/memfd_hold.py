#!/usr/bin/env python3
"""Fake solver: writes --mb MB into a memfd (never mapped: no RSS) in 16 MB chunks and holds it."""
import os

from _common import options, sleep_forever

args = options(mb=3000)
fd = os.memfd_create("pomsat-fake")
chunk = b"x" * (16 * 1024 * 1024)
for _ in range(args.mb // 16):
    os.write(fd, chunk)
print("c memfd written", flush=True)
sleep_forever()
