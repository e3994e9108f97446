"""The DIMACS pomsat writes: exact header, strict competition form, compression, GBD hash,
provenance comments, and acceptance by real solver binaries."""

from __future__ import annotations

import gzip
import hashlib
import lzma
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pomsat.compiler.cnfcheck import iter_clauses, read_header, strict_check
from pomsat.compiler.compile import compile_to_file
from pomsat.compiler.dimacs import ClauseCounter, DimacsWriter, gbd_hash_of_file
from pomsat.compiler.load import load_model
from pomsat.compiler.strategy.classes import StrategyClass

from gbdtools import gbd_tools_hash

ROOT = Path(__file__).resolve().parent.parent
M3 = ROOT / "examples" / "paper-m3.yaml"


def read_bytes(path: Path) -> bytes:
    if path.name.endswith(".gz"):
        return gzip.decompress(path.read_bytes())
    if path.name.endswith(".xz"):
        return lzma.decompress(path.read_bytes())
    return path.read_bytes()


def test_writer_hash_matches_reference_on_hand_made_clauses(tmp_path: Path) -> None:
    blocks = [np.array([[1, -2], [3, 4]]), np.array([[-1, 2, -3]]), np.array([[5]])]
    counter = ClauseCounter()
    for b in blocks:
        counter.block(b)
    path = tmp_path / "small.cnf"
    w = DimacsWriter(path, 5, counter.clauses, ["a comment", ""])
    for b in blocks:
        w.block(b)
    w.clause([-5, 1])
    with pytest.raises(RuntimeError):  # one clause more than declared is an internal error
        w.close()
    w = DimacsWriter(path, 5, counter.clauses + 1, ["a comment", ""])
    for b in blocks:
        w.block(b)
    w.clause([-5, 1])
    digest = w.close()
    text = path.read_bytes()
    assert text == b"c a comment\nc\np cnf 5 5\n1 -2 0\n3 4 0\n-1 2 -3 0\n5 0\n-5 1 0\n"
    assert digest == gbd_tools_hash(path) == gbd_hash_of_file(path)
    assert digest == hashlib.md5(b"1 -2 0 3 4 0 -1 2 -3 0 5 0 -5 1 0").hexdigest()


@pytest.mark.parametrize("suffix", [".cnf", ".cnf.gz", ".cnf.xz"])
@pytest.mark.parametrize("encoding", ["layered", "rank", "paper"])
def test_compiled_files_are_strict_dimacs_with_gbd_hash(tmp_path: Path, suffix: str, encoding: str) -> None:
    pomdp = load_model(str(M3))
    out = tmp_path / f"m3{suffix}"
    comp = compile_to_file(pomdp, StrategyClass("fsc", 2, "obs"), encoding, 4 if encoding != "rank" else None, out,
                           command_line=["pomsat", "compile", "m3"])
    assert strict_check(out) == (comp.num_vars, comp.num_clauses) == read_header(out)
    raw = read_bytes(out)
    assert comp.gbd_hash == gbd_tools_hash(out) == gbd_hash_of_file(out)
    head = raw.split(b"p cnf")[0].decode()
    for needle in ("pomsat", "fingerprint " + pomdp.fingerprint(), "fsc-obs-mu2", f"encoding {encoding}",
                   "command pomsat compile m3"):
        assert needle in head
    assert sum(1 for _ in iter_clauses(out)) == comp.num_clauses
    assert comp.map_path.exists() and comp.map_path.name == "m3.map.json"


@pytest.mark.parametrize("solver", ["minisat", "cadical", "kissat"])
def test_real_solvers_accept_the_files(tmp_path: Path, solver: str) -> None:
    from pomsat.runners.solvers.registry import load_registry

    path = load_registry().get(solver).resolve()
    if path is None:
        pytest.skip(f"{solver} is not installed")
    cls = StrategyClass("fsc", 2, "obs")
    for model, expect in ((M3, 10), (ROOT / "examples" / "paper-m2.yaml", 20)):
        pomdp = load_model(str(model))
        cnf = tmp_path / f"{model.stem}.cnf"
        compile_to_file(pomdp, cls, "rank", None, cnf, preprocess_enabled=False)
        argv = [path, str(cnf)] + ([str(tmp_path / "out.txt")] if solver == "minisat" else [])
        proc = subprocess.run(argv, capture_output=True, text=True, timeout=60)
        assert proc.returncode == expect, (solver, model.name, proc.stdout[-500:], proc.stderr[-500:])


@pytest.mark.parametrize("suffix", [".cnf", ".cnf.gz", ".cnf.xz"])
def test_compile_prints_and_stores_gbd_tools_hash(tmp_path: Path, suffix: str) -> None:
    """The hash ``pomsat compile`` prints and writes into the symbol map is gbd-tools' own."""
    import json
    import sys

    out = tmp_path / f"m3{suffix}"
    proc = subprocess.run([sys.executable, "-m", "pomsat", "compile", str(M3), "-o", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    expected = gbd_tools_hash(out)
    assert f"gbd hash {expected}" in proc.stdout
    assert json.loads((tmp_path / "m3.map.json").read_text())["cnf"]["gbd_hash"] == expected


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 40), st.integers(0, 6), st.integers(1, 18), st.integers(0, 2**32))
def test_vectorised_blocks_are_the_text_python_formats(n: int, w: int, digits: int, seed: int) -> None:
    from pomsat.compiler.dimacs import format_block

    rng = np.random.default_rng(seed)
    lits = rng.integers(1, 10 ** digits, size=(n, w)) * rng.choice([-1, 1], size=(n, w))
    text, ends = format_block(lits)
    expected = "".join("".join(f"{x} " for x in row) + "0\n" for row in lits.tolist()).encode()
    assert text.tobytes() == expected
    assert ends.tolist() == [i for i, c in enumerate(expected) if c == 10]


def test_a_block_cut_into_chunks_hashes_as_gbd_tools_does(tmp_path: Path, monkeypatch) -> None:
    from pomsat.compiler import dimacs

    monkeypatch.setattr(dimacs, "_CHUNK_ROWS", 3)
    lits = np.arange(1, 31, dtype=np.int64).reshape(10, 3) * np.array([1, -1, 1])
    path = tmp_path / "x.cnf"
    w = DimacsWriter(path, 30, 11)
    w.block(lits)
    w.clause([-7])
    assert w.close() == gbd_hash_of_file(path) == gbd_tools_hash(path)
