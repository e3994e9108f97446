"""Exact numbers in, exact files out.

* Every reader takes a probability at its exact value, in every notation it accepts: ``1e-400``
  (quoted or not in YAML, a JSON number, DRN, Cassandra) is 1/10^400, not the float 0 — which made
  ``s0 -a-> G`` with probability 1e-400 a proven "no-strategy".
* Every writer writes exactly (or refuses): 1/10^400 and 1 - 10^-300 come back as themselves from
  native YAML/JSON, DRN (exact and ``--decimal``) and Cassandra files; a Cassandra file keeps the
  initial observation (a fresh initial state), so a model whose two start states need different
  first actions stays winning.
* A property test writes random small models in each format and reads them back: the same
  fingerprint (the model the format is documented to give back) and the same answer.
* Bad input refused in one line: documents nested thousands deep (the C YAML loader crashed the
  interpreter; JSON raised RecursionError), a DRN declaring 10^12 states.
"""

from __future__ import annotations

import dataclasses
import io
import json
import re
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pomsat.compiler.errors import ModelError, UsageError
from pomsat.compiler.explicit import explicit
from pomsat.compiler.formats import native
from pomsat.compiler.formats.native import from_dict
from pomsat.compiler.formats.writers import cassandra_row, write_cassandra, write_drn, write_native
from pomsat.compiler.load import load_model
from pomsat.compiler.model import ExactDecimal, Pomdp, parse_probability
from pomsat.compiler.transitions import Transitions

from test_cassandra_writer import assert_same_model, read_back

ROOT = Path(__file__).resolve().parent.parent
TINY = Fraction(1, 10**400)
NEAR_ONE = 1 - Fraction(1, 10**300)
REST = f"{10**400 - 1}/{10**400}"  # 1 - 1/10^400, written exactly


def pomsat(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pomsat", *args], capture_output=True, text=True, timeout=120,
                          cwd=ROOT)


def assert_refused(proc: subprocess.CompletedProcess[str], path: Path, words: str) -> None:
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-2000:])
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr[-2000:]
    assert str(path) in proc.stderr and words in proc.stderr, proc.stderr


# -- numbers in ---------------------------------------------------------------------------------
def tiny_yaml(value: str) -> str:
    return (f"states: [s0, G]\nactions: [a]\ninitial: s0\ntargets: [G]\n"
            f"transitions:\n  s0: {{a: {{G: {value}, s0: \"{REST}\"}}}}\n")


TINY_DRN = f"""@type: POMDP
@parameters

@reward_models

@nr_states
2
@nr_choices
2
@model
state 0 {{0}} init
\taction a
\t\t1 : 1e-400
\t\t0 : {REST}
state 1 {{1}} goal
\taction a
\t\t1 : 1
"""

TINY_POMDP = f"""discount: 1.0
values: reward
states: s0 G
actions: a
observations: o g
start: s0
T: a : s0 : G 1e-400
T: a : s0 : s0 0.{'9' * 399}
T: a : G : G 1
O: a : s0 : o 1
O: a : G : g 1
"""


@pytest.mark.parametrize("name, text", [
    ("quoted.yaml", tiny_yaml('"1e-400"')),
    ("plain.yaml", tiny_yaml("1e-400")),  # a string to PyYAML (no point): read exactly
    ("float.yaml", tiny_yaml("1.0e-400")),  # a YAML float: read from its text, not as a float
    ("upper.yaml", tiny_yaml("1.0E-400")),
    ("number.json", json.dumps({"states": ["s0", "G"], "actions": ["a"], "initial": "s0", "targets": ["G"],
                                "transitions": {"s0": {"a": {"G": "@", "s0": REST}}}}).replace('"@"', "1e-400")),
    ("m.drn", TINY_DRN),
    ("m.pomdp", TINY_POMDP),
], ids=["quoted", "plain", "float", "upper", "json", "drn", "pomdp"])
def test_a_tiny_probability_is_read_exactly_and_wins(tmp_path: Path, name: str, text: str) -> None:
    path = tmp_path / name
    path.write_text(text)
    target = {".drn": ["label:goal"], ".pomdp": ["states:G"]}.get(path.suffix, [])
    m = load_model(str(path), targets=target)
    probs = {p for row in m.trans for succ in row.values() for _, p in succ}
    assert 0 < min(probs) <= Fraction(1, 10**399)  # the tiny step is there, not rounded away
    assert explicit(m).winning  # was: losing (1e-400 read as 0.0, G unreachable)


def test_a_tiny_probability_wins_through_the_cli(tmp_path: Path) -> None:
    """The reproduction: ``pomsat explicit`` said losing, ``solve --strategy memoryless`` no-strategy."""
    path = tmp_path / "m.yaml"
    path.write_text(tiny_yaml('"1e-400"'))
    proc = pomsat("explicit", str(path))
    assert proc.returncode in (0, 10), proc.stderr
    assert "winning" in proc.stdout and "losing" not in proc.stdout, proc.stdout
    proc = pomsat("solve", str(path), "--strategy", "memoryless")  # was: no-strategy
    assert proc.returncode == 0 and "answer: winning" in proc.stdout, (proc.stdout, proc.stderr[-1000:])


@pytest.mark.parametrize("text, value", [
    ("2.5E-3", Fraction(1, 400)), ("1e-400", TINY), (".5", Fraction(1, 2)), ("1.0", Fraction(1)),
    ("0." + "9" * 300, NEAR_ONE), ("3/4", Fraction(3, 4)), ("1", Fraction(1)), ("5e-1", Fraction(1, 2)),
], ids=["2.5E-3", "1e-400", ".5", "1.0", "0.9(300)", "3/4", "1", "5e-1"])
def test_every_notation_is_exact(text: str, value: Fraction) -> None:
    assert parse_probability(text) == value
    assert type(parse_probability(text)) is (Fraction if "." not in text and "e" not in text.lower() else ExactDecimal)


def test_everyday_decimals_keep_their_text() -> None:
    """A decimal's text is what the float's was (so fingerprints of models with 0.1 or 1e-05 stay)."""
    for x in (0.1, 0.25, 1e-05, 0.333333, 1.0, 0.0001, 1.5e-07, 0.7):
        assert str(ExactDecimal(repr(x))) == repr(x)
    assert str(ExactDecimal("0.100")) == "0.1" and str(ExactDecimal("1e-400")) == "1e-400"


@pytest.mark.parametrize("name, text, line", [
    ("m.yaml", tiny_yaml('"1e-99999999999"'), 6),
    ("m.yaml", tiny_yaml("1.0e-99999"), 6),  # a YAML float too long to hold exactly: refused, not rounded
    ("m.drn", TINY_DRN.replace("1e-400", "1e-99999"), 13),
    ("m.pomdp", TINY_POMDP.replace("1e-400", "1e-99999"), 7),
], ids=["quoted", "yaml-float", "drn", "pomdp"])
def test_a_value_that_cannot_be_held_exactly_is_refused_with_its_line(tmp_path: Path, name: str, text: str,
                                                                       line: int) -> None:
    path = tmp_path / name
    path.write_text(text)
    target = {".drn": ["label:goal"], ".pomdp": ["states:G"]}.get(path.suffix, [])
    with pytest.raises(ModelError) as info:
        load_model(str(path), targets=target)
    assert info.value.path == str(path) and info.value.line == line, str(info.value)
    assert "4000 digits" in str(info.value) and "never rounds" in str(info.value)


def test_json_numbers_are_decimals_on_both_paths() -> None:
    text = '{"states": ["s", "G"], "actions": ["a"], "initial": "s", "targets": ["G"], ' \
           '"transitions": {"s": {"a": {"G": 2.5E-3, "s": 0.9975}}}}'
    fast = native.fast_load(text, "m.json")
    slow, _ = native.load_text(text, "m.json")
    for data in (fast, slow):
        row = dict(data["transitions"]["s"]["a"])
        assert parse_probability(row["G"]) == Fraction(1, 400) and parse_probability(row["s"]) == Fraction(399, 400)


# -- files out ----------------------------------------------------------------------------------
def extreme_model() -> Pomdp:
    """1/10^400 and 1 - 10^-300, as fractions and as decimals, and a 1/3 (no finite decimal)."""
    return from_dict({
        "states": ["s0", "s1", "G", "X"], "actions": ["a", "b"], "initial": {"s0": "1/3", "s1": "2/3"},
        "targets": ["G"], "avoid": ["X"], "observations": {"s0": "z", "s1": "z", "G": "g", "X": "x"},
        "transitions": {
            "s0": {"a": {"G": f"1/{10**400}", "s0": REST}, "b": {"X": "1e-300", "s1": "0." + "9" * 300}},
            "s1": {"a": {"G": "1e-400", "s1": "0." + "9" * 400}, "b": {"s0": "1/3", "s1": "2/3"}},
        },
    })


def probabilities(p: Pomdp) -> set[Fraction]:
    return {Fraction(q) for row in p.trans for succ in row.values() for _, q in succ}


def test_extreme_probabilities_survive_every_writer(tmp_path: Path) -> None:
    m = extreme_model()
    assert {TINY, NEAR_ONE, Fraction(1, 10**300), 1 - TINY} <= probabilities(m)
    for name in ("m.yaml", "m.json"):
        write_native(m, tmp_path / name)
        assert load_model(str(tmp_path / name)).fingerprint() == m.fingerprint()
    for exact in (True, False):
        write_drn(m, tmp_path / "m.drn", exact=exact)
        text = (tmp_path / "m.drn").read_text()
        assert "\t\t2 : 0\n" not in text and "1e-400" in text and "0." + "9" * 300 in text
        back = load_model(str(tmp_path / "m.drn"), targets=["label:goal"], avoid=["label:avoid"])
        assert probabilities(back) == probabilities(m) | {Fraction(1, 3), Fraction(2, 3)}
    write_cassandra(m, tmp_path / "m.pomdp")
    text = (tmp_path / "m.pomdp").read_text()
    assert re.search(r" 0$", text, re.MULTILINE) is None  # no probability written as 0
    assert_same_model(m, read_back(tmp_path / "m.pomdp"), text)


def test_the_decimal_writers_wrote_zero_before() -> None:
    """What the old writers did (``repr(float(p))``): both values became 0 — now every digit."""
    out = io.StringIO()
    write_drn(extreme_model(), out, exact=False)
    lines = out.getvalue().splitlines()
    assert "\t\t2 : 1e-400" in lines and f"\t\t0 : 0.{'9' * 400}" in lines
    assert not [line for line in lines if line.endswith(": 0") or line.endswith(": 0.0")]


def test_drn_decimal_keeps_a_fraction_that_has_no_decimal() -> None:
    out = io.StringIO()
    write_drn(extreme_model(), out, exact=False)
    assert "\t\t0 : 1/3" in out.getvalue().splitlines()


TWO_STARTS = {
    "states": ["s1", "s2", "G", "X"], "actions": ["a", "b"], "initial": {"s1": "1/2", "s2": "1/2"},
    "targets": ["G"], "avoid": ["X"], "observations": {"s1": "z1", "s2": "z2", "G": "g", "X": "x"},
    "transitions": {"s1": {"a": {"G": 1}, "b": {"X": 1}}, "s2": {"a": {"X": 1}, "b": {"G": 1}}},
}


def test_the_initial_observation_survives_every_format(tmp_path: Path) -> None:
    """s1 needs a, s2 needs b, the agent sees which: winning natively and as DRN, and (now) as the
    written .pomdp — its start was played before any observation, so it was losing."""
    m = from_dict(TWO_STARTS)
    assert explicit(m).winning
    write_native(m, tmp_path / "m.yaml")
    write_drn(m, tmp_path / "m.drn")
    write_cassandra(m, tmp_path / "m.pomdp")
    assert explicit(load_model(str(tmp_path / "m.yaml"))).winning
    assert explicit(load_model(str(tmp_path / "m.drn"), targets=["label:goal"], avoid=["label:avoid"])).winning
    text = (tmp_path / "m.pomdp").read_text()
    assert "start: init\n" in text and "# fresh initial state: init " in text
    assert explicit(read_back(tmp_path / "m.pomdp")).winning


def test_the_initial_observation_through_generate(tmp_path: Path) -> None:
    src = tmp_path / "two.yaml"
    write_native(from_dict(TWO_STARTS), src)
    out = tmp_path / "two.pomdp"
    proc = pomsat("generate", str(src), "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    proc = pomsat("explicit", str(out), "--target", "states:G", "--avoid", "states:X")
    assert "winning" in proc.stdout and "losing" not in proc.stdout, (proc.stdout, proc.stderr)


def test_one_start_state_with_its_own_observation_needs_no_fresh_state() -> None:
    out = io.StringIO()
    write_cassandra(load_model(str(ROOT / "examples" / "paper-m1.yaml")), out)
    assert "fresh initial state" not in out.getvalue()


def test_cassandra_refuses_a_row_that_sums_to_one_only_within_the_tolerance() -> None:
    m = from_dict({"states": ["s", "t", "G"], "actions": ["a"], "initial": "s", "targets": ["G"],
                   "transitions": {"s": {"a": {"t": "0.33333", "G": "0.66666"}}, "t": {"a": {"G": 1}}}})
    with pytest.raises(UsageError, match="not exactly 1"):
        write_cassandra(m, io.StringIO())


def test_cassandra_rows_of_thirds_come_back_exactly() -> None:
    from pomsat.compiler.formats.cassandra import _normalizer
    for values in ([Fraction(1, 3), Fraction(2, 3)], [Fraction(1, 7)] * 7, [TINY / 3, 1 - TINY / 3],
                   [Fraction(1, 10**400), Fraction(1, 3), 1 - Fraction(1, 3) - Fraction(1, 10**400)]):
        read = [parse_probability(x) for x in cassandra_row(values)]
        norm = _normalizer(dict(enumerate(read)))
        assert [x * norm for x in read] == values


def test_storm_reads_what_the_drn_writer_writes(tmp_path: Path) -> None:
    stormpy = pytest.importorskip("stormpy")
    m = from_dict(TWO_STARTS | {"transitions": {"s1": {"a": {"G": "1/3", "s1": "2/3"}, "b": {"X": 1}},
                                                "s2": {"a": {"X": "0.25", "s2": "0.75"}, "b": {"G": 1}}}})
    for exact in (True, False):
        path = tmp_path / f"m{exact}.drn"
        write_drn(m, path, exact=exact)
        model = stormpy.build_model_from_drn(str(path))
        assert model.nr_states == m.num_states + 1  # the extra initial state
        matrix = model.transition_matrix
        values = sorted(e.value for s in range(2) for e in matrix.get_row(matrix.get_row_group_start(s)))
        assert values == pytest.approx(sorted([1 / 3, 2 / 3, 0.25, 0.75]))


# -- the property test --------------------------------------------------------------------------
#: (low, high) splits of 1 into two parts, in several notations: exact fractions, decimals, both
SPLITS = [
    (f"1/{10**400}", REST), ("1e-400", "0." + "9" * 400), (f"1/{10**300}", f"{10**300 - 1}/{10**300}"),
    ("1e-300", "0." + "9" * 300), ("1/3", "2/3"), ("0.25", "0.75"), ("1/2", "0.5"), ("1e-400", REST),
    ("1/7", "6/7"), ("0.1", "9/10"),
]


@st.composite
def models(draw: st.DrawFn) -> Pomdp:
    """Small random models named as DRN names them (states and observations by number, observations
    in order of first appearance), so that a DRN file reads back with the same fingerprint."""
    n = draw(st.integers(3, 5))
    n_targets = draw(st.integers(1, 2))
    live = list(range(n - n_targets))  # the last states are targets; state 0 lives (enables every action)
    avoid = {s for s in live[1:] if draw(st.booleans()) and draw(st.booleans())}
    live = [s for s in live if s not in avoid]
    raw_obs = [draw(st.integers(0, 2)) for _ in range(n)]
    order: dict[int, int] = {}
    obs = [order.setdefault(z, len(order)) for z in raw_obs]
    actions = ["a", "b"][:draw(st.integers(1, 2))]
    trans: dict[str, dict[str, dict[str, str]]] = {}
    for s in live:
        trans[str(s)] = {}
        for a in actions:
            t, u = draw(st.integers(0, n - 1)), draw(st.integers(0, n - 1))
            low, high = draw(st.sampled_from(SPLITS))
            trans[str(s)][a] = {str(t): "1"} if t == u else {str(t): low, str(u): high}
    k = draw(st.integers(1, 3))
    first = sorted(set([live[0]] + [draw(st.sampled_from(live)) for _ in range(k - 1)]))
    if len(first) == 1:
        initial: str | dict[str, str] = str(first[0])
    elif len(first) == 2:
        low, high = draw(st.sampled_from(SPLITS))
        initial = {str(first[0]): low, str(first[1]): high}
    else:
        initial = {str(s): "1/3" for s in first}
    return from_dict({"states": [str(s) for s in range(n)], "actions": actions, "initial": initial,
                      "targets": [str(s) for s in range(n - n_targets, n)], "avoid": [str(s) for s in sorted(avoid)],
                      "observations": {str(s): str(obs[s]) for s in range(n)}, "transitions": trans})


def as_values(p: Pomdp) -> Pomdp:
    """The model with every probability a plain Fraction: what a decimal writer can promise (the
    values; ``1/4`` comes back written ``0.25``, a decimal, the same number)."""
    t = p.trans
    trans = Transitions(t.state_ptr, t.choice_action, t.choice_ptr, t.succ, t.prob_id,
                        [Fraction(v) for v in t.prob_values])
    return dataclasses.replace(p, trans=trans, initial=tuple((s, Fraction(q)) for s, q in p.initial))


def drn_shape(p: Pomdp) -> Pomdp:
    """The model a DRN file of ``p`` reads back as (see compiler/formats/writers.py): with an initial
    distribution, one more state (observed alone) whose action ``start`` leads to it."""
    if len(p.initial) == 1:
        return p
    n, sn = p.num_states, p.state_names
    data = {
        "states": [*sn, str(n)], "actions": [*p.action_names, "start"], "initial": str(n),
        "targets": [sn[s] for s in sorted(p.targets)], "avoid": [sn[s] for s in sorted(p.avoid)],
        "observations": {**{sn[s]: p.obs_names[p.obs[s]] for s in range(n)}, str(n): str(p.num_obs)},
        "transitions": {**{sn[s]: {p.action_names[a]: {sn[t]: q for t, q in succ} for a, succ in p.trans[s].items()}
                           for s in range(n) if p.trans[s]},
                        str(n): {"start": {sn[s]: q for s, q in p.initial}}},
    }
    return from_dict(data)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(m=models())
def test_every_format_reads_back_the_same_model_and_answer(tmp_path: Path, m: Pomdp) -> None:
    answer = explicit(m).winning
    for name in ("m.yaml", "m.json"):
        write_native(m, tmp_path / name)
        back = load_model(str(tmp_path / name))
        assert back.fingerprint() == m.fingerprint()
    labels = {"targets": ["label:goal"], "avoid": ["label:avoid"] if m.avoid else []}
    write_drn(m, tmp_path / "m.drn")
    back = load_model(str(tmp_path / "m.drn"), **labels)
    assert back.fingerprint() == drn_shape(m).fingerprint()
    assert explicit(back).winning == answer
    write_drn(m, tmp_path / "d.drn", exact=False)
    back = load_model(str(tmp_path / "d.drn"), **labels)
    assert as_values(back).fingerprint() == as_values(drn_shape(m)).fingerprint()
    write_cassandra(m, tmp_path / "m.pomdp")
    # the reader renames (one state per observation, s|z) and adds a start state: compared state by
    # state, every probability exactly, and the answer (assert_same_model)
    assert_same_model(m, read_back(tmp_path / "m.pomdp"), (tmp_path / "m.pomdp").read_text())


# -- bad input ----------------------------------------------------------------------------------
@pytest.mark.parametrize("name, text", [
    ("deep.json", '{"states": ' + "[" * 100_000 + "]" * 100_000 + "}"),
    ("deep.yaml", "states: " + "[" * 100_000 + "]" * 100_000 + "\n"),
    ("dashes.yaml", "states:\n" + "- " * 50_000 + "x\n"),
    ("braces.yaml", "states: " + "{a: " * 50_000 + "}" * 50_000 + "\n"),
], ids=["json", "yaml", "dashes", "braces"])
def test_a_deeply_nested_model_is_refused_in_one_line(tmp_path: Path, name: str, text: str) -> None:
    path = tmp_path / name
    path.write_text(text)
    assert_refused(pomsat("solve", str(path)), path, "nests deeper than")


@pytest.mark.parametrize("name, text", [
    ("deep.json", "[" * 100_000 + "]" * 100_000),
    ("deep.yaml", "[" * 100_000 + "]" * 100_000),
], ids=["json", "yaml"])
def test_a_deeply_nested_strategy_file_is_refused_in_one_line(tmp_path: Path, name: str, text: str) -> None:
    path = tmp_path / name
    path.write_text(text)
    assert_refused(pomsat("verify", "examples/paper-m1.yaml", str(path)), path, "nests deeper than")


def test_a_model_nesting_a_little_deeper_than_it_should_gets_the_usual_message(tmp_path: Path) -> None:
    path = tmp_path / "m.yaml"
    path.write_text("states: " + "[" * 50 + "]" * 50 + "\nactions: [a]\ninitial: s\ntargets: [s]\ntransitions: {}\n")
    with pytest.raises(ModelError) as info:
        load_model(str(path))
    assert "nests deeper" not in str(info.value)


def test_a_tiny_drn_declaring_a_trillion_states_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "big.drn"
    path.write_text("@type: POMDP\n@parameters\n\n@reward_models\n\n@nr_states\n1000000000000\n@nr_choices\n1\n"
                    "@model\nstate 0 {0} init\n\taction a\n\t\t0 : 1\n")
    assert path.stat().st_size < 200
    proc = pomsat("solve", str(path), "--target", "label:init")
    assert_refused(proc, path, "@nr_states is 1000000000000")
    assert f"{path}:7:" in proc.stderr


def test_a_drn_stream_without_a_size_is_bounded_too() -> None:
    from pomsat.compiler.formats import drn
    lines = ["@type: POMDP", "@parameters", "", "@reward_models", "", "@nr_states", str(10**12), "@model"]
    with pytest.raises(ModelError, match="up to"):
        drn.parse_drn(iter(lines), "stream.drn", ["label:init"])
