"""``pomsat generate … -o X.pomdp``: the Cassandra writer, round-tripped through pomsat's own
Cassandra reader. The reader splits each state by observation and adds start copies, so the
model read back is compared state by state (``s`` ↔ ``s|z``) and by its almost-sure answer."""

from __future__ import annotations

import random
import re
import subprocess
import sys
from pathlib import Path

import pytest

from pomsat.compiler.explicit import explicit
from pomsat.compiler.load import load_model
from pomsat.compiler.model import Pomdp
from pomsat.compiler.formats.writers import write_cassandra

from oracle import random_pomdp

ROOT = Path(__file__).resolve().parent.parent


def read_back(path: Path) -> Pomdp:
    """Read a written file with the target/avoid options its header names."""
    text = path.read_text()
    args = {kind: [m] for kind, m in re.findall(r"^# (?:targets|avoid) \(absorbing\): --(target|avoid) (\S+)$",
                                                 text, re.MULTILINE)}
    return load_model(str(path), targets=args.get("target", []), avoid=args.get("avoid", []))


def numbered(text: str, kind: str) -> dict[str, str]:
    return {m.group(2): m.group(1) for m in re.finditer(rf"^# {kind} (\d+) = (.*)$", text, re.MULTILINE)}


def assert_same_model(orig: Pomdp, back: Pomdp, text: str, answer: bool = True) -> None:
    s_ref = numbered(text, "state") or {n: n for n in orig.state_names}
    a_ref = numbered(text, "action") or {n: n for n in orig.action_names}
    z_ref = numbered(text, "observation") or {n: n for n in orig.obs_names}
    where = {name: i for i, name in enumerate(back.state_names)}
    copy = {s: where[f"{s_ref[orig.state_names[s]]}|{z_ref[orig.obs_names[orig.obs[s]]]}"]
            for s in range(orig.num_states)}
    assert {copy[s] for s in orig.targets} <= back.targets and {copy[s] for s in orig.avoid} <= back.avoid
    for s in range(orig.num_states):
        if s in orig.targets or s in orig.avoid:
            continue
        for a, succ in orig.trans[s].items():
            b = back.action_names.index(a_ref[orig.action_names[a]])
            got = dict(back.trans[copy[s]][b])
            assert {copy[t] for t, _ in succ} == set(got)
            for t, p in succ:
                assert got[copy[t]] == p  # exactly, not within 1e-12
    fresh = re.search(r"^# fresh initial state: (\S+) ", text, re.MULTILINE)
    if fresh is None:  # one initial state, its observation its own: the start copy stands for it
        start = {back.state_names[s].rsplit("|", 1)[0]: p for s, p in back.initial}
        assert start == {s_ref[orig.state_names[s]]: p for s, p in orig.initial}
    else:  # the fresh initial state leads to the initial distribution, whatever the action
        (init,) = [s for s, _ in back.initial]
        assert back.state_names[init] == f"{fresh.group(1)}|" + back.obs_names[back.obs[init]]
        for b in range(back.num_actions):
            assert dict(back.trans[init][b]) == {copy[s]: p for s, p in orig.initial}
    if answer:  # the belief-support algorithm is exponential: small models only
        assert explicit(back).winning == explicit(orig).winning


@pytest.mark.parametrize("model,answer", [("examples/paper-m1.yaml", True), ("examples/paper-m2.yaml", True),
                                          ("examples/paper-m3.yaml", True), ("escape:3", True),
                                          ("corridor:5", True), ("rocksample:4", False), ("hallway:HW1", False)])
def test_generate_pomdp_round_trips(tmp_path: Path, model: str, answer: bool) -> None:
    out = tmp_path / "model.pomdp"
    proc = subprocess.run([sys.executable, "-m", "pomsat", "generate", model, "-o", str(out)],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    orig = load_model(str(ROOT / model) if model.startswith("examples") else model)
    assert_same_model(orig, read_back(out), out.read_text(), answer)


def test_random_models_round_trip(tmp_path: Path) -> None:
    rng = random.Random(5)
    out = tmp_path / "r.pomdp"
    for _ in range(80):
        orig = random_pomdp(rng)
        write_cassandra(orig, out)
        assert_same_model(orig, read_back(out), out.read_text())
