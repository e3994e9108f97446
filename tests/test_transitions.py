"""The model's transitions as flat arrays: the old row shape still reads the same, rows given whole
and entry by entry are merged and checked as before, big JSON objects read member by member from
the file (chunk boundaries, non-ASCII names, any key order), and no Python object per transition."""

from __future__ import annotations

import dataclasses
import gc
import json
import random
from fractions import Fraction
from pathlib import Path

import pytest

from pomsat.compiler.errors import ModelError
from pomsat.compiler.load import load_model
from pomsat.compiler.model import ExactDecimal, PomdpBuilder
from pomsat.compiler.formats import native
from pomsat.compiler.formats.native import from_dict
from pomsat.compiler.transitions import Transitions


def _model(states: int, seed: int = 3, names: str = "s") -> dict:
    rng = random.Random(seed)
    sn = [f"{names}{i}" for i in range(states)]
    probs = [("1/3", "2/3"), (0.25, 0.75), (1, 0), ("0.5", "1/2")]
    trans = {}
    for i, s in enumerate(sn[1:], 1):
        row = {}
        for a in ("b", "a"):  # not the declared order: rows must come out by action id
            p, q = probs[rng.randrange(len(probs))]
            t = sn[rng.randrange(states)]
            u = sn[(i + 1) % states] if sn[(i + 1) % states] != t else sn[0]
            row[a] = {t: p, u: q} if t != u else {t: 1}
        trans[s] = row
    return {"states": sn, "actions": ["a", "b"], "initial": sn[1], "targets": [sn[0]],
            "observations": {s: f"o{i % 7}" for i, s in enumerate(sn)}, "transitions": trans}


def _shape(p) -> list[dict]:
    return [{a: tuple(r[a]) for a in r} for r in p.trans]


def test_the_row_view_reads_like_the_old_shape() -> None:
    p = from_dict(_model(50))
    assert isinstance(p.trans, Transitions)
    for s, row in enumerate(p.trans):
        assert list(row) == sorted(row) == list(p.enabled(s))
        for a, pairs in row.items():
            assert row[a] == pairs and a in row
            assert [t for t, _ in pairs] == sorted(t for t, _ in pairs) == list(p.succ(s, a))
            assert all(q > 0 for _, q in pairs)
    with pytest.raises(KeyError):
        p.trans[1][99]
    # a tuple of dicts (tests and tools build models that way) becomes arrays, and compares equal
    q = dataclasses.replace(p, trans=tuple(_shape(p)))
    assert isinstance(q.trans, Transitions) and q == p and q.trans == tuple(_shape(p))
    assert q.fingerprint() == p.fingerprint()


def test_exact_and_decimal_probabilities_stay_as_written() -> None:
    p = from_dict(_model(40))
    values = {type(v) for r in p.trans for pairs in r.values() for _, v in pairs}
    assert values == {Fraction, ExactDecimal}  # decimals are exact too, but kept apart
    assert Fraction(1, 2) in p.trans.prob_values
    assert "0.5" in [str(v) for v in p.trans.prob_values if type(v) is ExactDecimal]


def test_a_row_given_whole_and_entry_by_entry_is_merged_then_checked() -> None:
    b = PomdpBuilder("m.yaml")
    b.declare_states(["s", "t", "G"])
    b.declare_actions(["go", "stay"])
    assert b.try_add_row("s", "stay", {"s": "1"})
    assert b.try_add_row("s", "go", {"t": "1/2"}) is False  # not a distribution: the caller's checks
    assert b.try_add_row("t", "go", {"G": "1/2", "t": "1/4"}) is False
    b.add_transition("t", "go", "G", "1/2", line=7)
    b.add_transition("t", "go", "t", "1/2", line=8)
    assert b.try_add_row("t", "go", {"G": "1"}) is False  # given entry by entry already
    b.add_transition("s", "go", "t", "1/2", line=3)
    b.add_transition("s", "go", "G", "1/2", line=3)
    b.enable_action("s", "stay", line=4)  # already given whole: nothing changes
    b.set_initial({"s": 1})
    b.add_target("G")
    b.set_observation("s", "o")
    b.set_observation("t", "u")
    b.set_observation("G", "g")
    p = b.build()
    s, t, g = range(3)
    assert p.trans[s][0] == ((t, Fraction(1, 2)), (g, Fraction(1, 2))) and p.trans[s][1] == ((s, Fraction(1)),)
    assert p.trans[t][0] == ((t, Fraction(1, 2)), (g, Fraction(1, 2))) and 1 not in p.trans[t]

    twice = PomdpBuilder("m.yaml")
    twice.declare_states(["s", "G"])
    twice.declare_actions(["go"])
    assert twice.try_add_row("s", "go", {"G": "1"}) and twice.try_add_row("s", "go", {"G": "1"})
    twice.set_initial({"s": 1})
    twice.add_target("G")
    with pytest.raises(ModelError, match="sum to 2"):
        twice.build()


@pytest.mark.parametrize("names", ["s", "ʃé"])  # non-ASCII: byte offsets are not character offsets
@pytest.mark.parametrize("chunk", [3, 64, 1 << 20])
def test_big_objects_are_read_member_by_member_from_the_file(tmp_path: Path, monkeypatch, names: str,
                                                             chunk: int) -> None:
    data = _model(120, names=names)
    expected = from_dict(data)
    monkeypatch.setattr(native, "_CHUNK", chunk)
    for order in (list(data), ["transitions", "observations", "targets", "initial", "actions", "states"]):
        f = tmp_path / "m.json"
        f.write_text(json.dumps({k: data[k] for k in order}, ensure_ascii=False, indent=1 if chunk == 3 else None),
                     encoding="utf-8")
        p = load_model(str(f))
        assert _shape(p) == _shape(expected) and p.obs == expected.obs and p.state_names == expected.state_names


def test_a_bad_member_of_a_big_object_is_reported_with_its_line(tmp_path: Path) -> None:
    data = _model(30)
    f = tmp_path / "m.json"
    text = json.dumps(data, indent=1)
    f.write_text(text.replace('"s7": {', '"s7": {"a": {"s1": "1/3"}, "zz": {}, "x": {', 1))
    with pytest.raises(ModelError) as err:
        load_model(str(f))
    assert err.value.line is not None and "m.json" in str(err.value)
    f.write_text(text.replace('"s7": {', '"s7": 1, "s7": {', 1))
    with pytest.raises(ModelError, match="duplicate key 's7'"):
        load_model(str(f))


def test_loading_a_big_json_model_makes_no_python_object_per_transition(tmp_path: Path) -> None:
    data = _model(20_000)
    f = tmp_path / "m.json"
    f.write_text(json.dumps(data))
    transitions = sum(len(r) for row in data["transitions"].values() for r in row.values())
    del data
    gc.collect()
    before = len(gc.get_objects())
    p = load_model(str(f))
    gc.collect()
    made = len(gc.get_objects()) - before
    assert p.trans.num_transitions > 30_000 and transitions > 30_000
    assert made < 2_000, f"{made} container objects kept for {p.trans.num_transitions} transitions"


def test_a_drn_model_is_read_into_arrays_and_repeated_successors_still_add_up(tmp_path: Path) -> None:
    from pomsat.compiler.formats.writers import write_drn

    big = tmp_path / "big.drn"
    write_drn(from_dict(_model(20_000)), big)
    gc.collect()
    before = len(gc.get_objects())
    p = load_model(str(big), targets=["label:goal"])
    gc.collect()
    assert p.trans.num_transitions > 30_000 and len(gc.get_objects()) - before < 2_000
    # one choice listing a successor twice: the entries add up (then the sum is checked)
    text = ("@type: POMDP\n@nr_states\n2\n@nr_choices\n2\n@model\nstate 0 {0} init\naction go\n"
            "0 : 0.25\n0 : 0.25\n1 : 0.5\nstate 1 {1} goal\naction go\n1 : 1\n")
    small = tmp_path / "twice.drn"
    small.write_text(text)
    q = load_model(str(small), targets=["label:goal"])
    assert q.trans[0][0] == ((0, 0.5), (1, 0.5))
    small.write_text(text.replace("1 : 0.5\n", "1 : 0.75\n", 1))
    with pytest.raises(ModelError, match="sum to 1.25") as err:
        load_model(str(small), targets=["label:goal"])
    assert err.value.line is not None
