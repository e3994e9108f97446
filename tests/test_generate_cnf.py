"""``pomsat generate-cnf``: the same arguments give a byte-identical CNF (and map, and GBD hash),
wherever and whenever it runs, for every family; no time, host or absolute path in the header."""

from __future__ import annotations

import lzma
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pomsat.compiler.dimacs import gbd_hash_of_file
from pomsat.compiler.families import FAMILIES

#: a small instance of every family (a new family needs one here)
SMALL = {
    "corridor": "corridor:5",
    "escape": "escape:3",
    "rocksample": "rocksample:RS4",
    "hallway": "hallway:HW1,free_cells=120,k=12",
    "comb": "comb:HW1,free_cells=40,width=20",
    "obstacle": "obstacle:4",
    "refuel": "refuel:4-4",
    "rocks": "rocks:3",
    "evade": "evade:4-1",
    "intercept": "intercept:5-1",
    "avoid": "avoid:4-1",
}
SEEDED = ("hallway", "comb")


def generate(cwd: Path, spec: str, out: str, *extra: str) -> subprocess.CompletedProcess[str]:
    cwd.mkdir(parents=True, exist_ok=True)
    return subprocess.run([sys.executable, "-m", "pomsat", "generate-cnf", spec, "--memory", "1",
                           "--encoding", "rank", *extra, "-o", out], capture_output=True, text=True, cwd=cwd)


def test_every_family_has_a_small_instance() -> None:
    assert set(SMALL) == set(FAMILIES)


@pytest.mark.parametrize("name", sorted(SMALL))
def test_same_arguments_same_bytes(tmp_path: Path, name: str) -> None:
    seed = ["--seed", "7"] if name in SEEDED else ["--seed", "0"]
    a = generate(tmp_path / "one", SMALL[name], "x.cnf.xz", *seed)  # relative output
    assert a.returncode == 0, a.stderr
    time.sleep(1.1)  # a time stamp would differ now
    b_dir = tmp_path / "elsewhere" / "deeper"
    b = generate(b_dir, SMALL[name], str(b_dir / "x.cnf.xz"), *seed)  # absolute output, another folder
    assert b.returncode == 0, b.stderr
    one, two = tmp_path / "one" / "x.cnf.xz", b_dir / "x.cnf.xz"
    assert one.read_bytes() == two.read_bytes()
    assert (tmp_path / "one" / "x.map.json").read_bytes() == (b_dir / "x.map.json").read_bytes()
    assert gbd_hash_of_file(one) == gbd_hash_of_file(two)
    with lzma.open(one, "rt") as fh:
        header = [line for line in fh if line.startswith("c")]
    text = "".join(header)
    assert str(tmp_path) not in text and socket.gethostname() not in text and time.strftime("%Y") not in text
    assert f"command pomsat generate-cnf {SMALL[name]}" in text
    if name in SEEDED:  # the seed is a real argument: another seed, another layout
        c = generate(tmp_path / "three", SMALL[name], "x.cnf.xz", "--seed", "8")
        assert c.returncode == 0, c.stderr
        assert gbd_hash_of_file(tmp_path / "three" / "x.cnf.xz") != gbd_hash_of_file(one)


def test_gzip_output_has_no_time_stamp(tmp_path: Path) -> None:
    generate(tmp_path / "a", "corridor:5", "x.cnf.gz")
    time.sleep(1.1)
    generate(tmp_path / "b", "corridor:5", "x.cnf.gz")
    assert (tmp_path / "a" / "x.cnf.gz").read_bytes() == (tmp_path / "b" / "x.cnf.gz").read_bytes()


@pytest.mark.parametrize("spec,message", [
    ("escape", "FAMILY:PARAMS"), ("escape:size=x", "whole number"), ("escape:colour=3", "not FIELD=VALUE"),
    ("nosuch:1", "unknown model family"), ("hallway:HW1,free_cells=53,k=10", "cannot hold"),
])
def test_bad_specs_are_usage_errors(tmp_path: Path, spec: str, message: str) -> None:
    r = generate(tmp_path, spec, "x.cnf")
    assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr


def test_seed_of_a_family_without_randomness(tmp_path: Path) -> None:
    r = generate(tmp_path, "escape:3", "x.cnf", "--seed", "4")
    assert r.returncode == 2 and "no randomness" in r.stderr
