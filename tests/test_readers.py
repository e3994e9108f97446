"""Readers on real files: native YAML/JSON, Storm DRN, Cassandra .pomdp (observation splitting),
PRISM via stormpy; target/avoid specs. Facts checked are those of the input files themselves."""

from __future__ import annotations

import json
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest
import yaml

from pomsat.compiler.errors import ModelError, UsageError
from pomsat.compiler.load import load_model
from pomsat.compiler.model import Pomdp
from pomsat.compiler.formats.native import from_dict
from pomsat.compiler.targets import StateSpec, parse_spec

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
#: real model files (Storm's and Cassandra's), copied into the repository: tests/data/README.md
MODELS = ROOT / "tests" / "data"


def names(p: Pomdp, ids) -> set[str]:
    return {p.state_names[i] for i in ids}


def succ_names(p: Pomdp, state: str, action: str) -> dict[str, object]:
    s = p.state_names.index(state)
    a = p.action_names.index(action)
    return {p.state_names[t]: q for t, q in p.trans[s][a]}


# -- target specs -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "text, kind, parsed",
    [
        ("label:goal", "label", ("goal",)),
        ("!label:notbad", "not-label", ("notbad",)),
        ("obs:20", "obs", ("20",)),
        ("states:a,b", "states", ("a", "b")),
        ("states: 56, 57", "states", ("56", "57")),
    ],
)
def test_parse_spec_forms(text: str, kind: str, parsed: tuple[str, ...]) -> None:
    assert parse_spec(text) == StateSpec(kind, parsed, text.strip())


@pytest.mark.parametrize("text", ["goal", "label:", "state:a", "states:a,,b", "obs:", "!obs:x"])
def test_parse_spec_rejects(text: str) -> None:
    with pytest.raises(UsageError) as exc:
        parse_spec(text)
    assert repr(text) in str(exc.value)
    assert "label:NAME" in str(exc.value) and "states:a,b" in str(exc.value)


# -- native -----------------------------------------------------------------------------------
def test_paper_m3_matches_design_example() -> None:
    p = load_model(str(EXAMPLES / "paper-m3.yaml"))
    assert p.state_names == ("s0", "V", "U", "G")
    assert p.action_names == ("a", "b")
    assert p.obs_names == ("o0", "o1", "o2", "goal")
    assert names(p, p.targets) == {"G"} and not p.avoid
    assert names(p, p.initial_support()) == {"s0"}
    assert succ_names(p, "s0", "a") == {"V": 1} and succ_names(p, "s0", "b") == {"U": 1}
    assert succ_names(p, "V", "b") == {"U": Fraction(1, 3), "s0": Fraction(1, 3), "G": Fraction(1, 3)}
    assert succ_names(p, "U", "a") == {"U": Fraction(1, 2), "s0": Fraction(1, 2)}
    assert p.trans[p.state_names.index("G")] == {}


def test_paper_markov_chains() -> None:
    m1 = load_model(str(EXAMPLES / "paper-m1.yaml"))
    m2 = load_model(str(EXAMPLES / "paper-m2.yaml"))
    for m in (m1, m2):
        assert len(m.action_names) == 1
        assert m.obs_names == m.state_names  # no observations given: every state observed exactly
    assert succ_names(m1, "s0", "go") == {"s0": Fraction(1, 2), "G": Fraction(1, 2)}
    assert succ_names(m2, "s0", "go") == {"s0": Fraction(1, 3), "L": Fraction(1, 3), "G": Fraction(1, 3)}
    assert succ_names(m2, "L", "go") == {"L": 1}
    assert names(m2, m2.targets) == {"G"}


def test_json_reads_like_yaml_and_keeps_lines(tmp_path: Path) -> None:
    data = yaml.safe_load((EXAMPLES / "paper-m3.yaml").read_text())
    path = tmp_path / "m3.json"
    path.write_text(json.dumps(data, indent="\t"))  # tabs: YAML rejects them as indentation
    from_json = load_model(str(path))
    assert from_json.fingerprint() == load_model(str(EXAMPLES / "paper-m3.yaml")).fingerprint()
    data["transitions"]["s0"]["a"] = {"V": "1/2"}
    path.write_text(json.dumps(data, indent=2))
    with pytest.raises(ModelError) as exc:
        load_model(str(path))
    line = next(i for i, text in enumerate(path.read_text().splitlines(), 1) if '"a": {' in text)
    assert exc.value.line == line and "sum to 0.5" in str(exc.value)


def test_from_dict_without_lines() -> None:
    p = from_dict({"states": [0, 1], "actions": ["x"], "initial": {0: 1}, "targets": [1],
                   "transitions": {0: {"x": {1: 1.0}}}})
    assert p.state_names == ("0", "1") and names(p, p.targets) == {"1"}
    with pytest.raises(ModelError) as exc:
        from_dict({"states": [0], "actions": ["x"], "initial": 0, "targets": [0], "transitions": []})
    assert exc.value.line is None and "expected a mapping" in str(exc.value)


def _line_path(path: Path) -> Pomdp:
    """The model as the line-tracking path (YAML composer) reads it."""
    from pomsat.compiler.formats.native import build_native, load_text

    data, lines = load_text(path.read_text(), str(path))
    return build_native(data, str(path), lines)


def _exact_content(p: Pomdp) -> tuple:
    """Everything of a model, probabilities with their types (1 and 1.0 differ)."""
    rows = tuple(tuple(sorted((a, tuple((t, type(q).__name__, q) for t, q in row)) for a, row in r.items()))
                 for r in p.trans)
    return (p.name, p.state_names, p.action_names, p.obs_names, p.obs, rows,
            tuple((s, type(q).__name__, q) for s, q in p.initial), p.targets, p.avoid)


FAST_PATH_YAML = """\
states: [s0, yes, n, on, 2001-01-01, "x*", None, 12]
actions: [a, b]
initial: {s0: 0.5, yes: 1/2}
targets: [on, 12]
avoid: ["x*"]
observations: {s0: o, yes: o, n: z, on: z, 2001-01-01: o, "x*": z, None: z, 12: 12}
transitions:
  s0: {a: {yes: 1, s0: 0}, b: {s0: 1.0}}
  yes: {a: {2001-01-01: 0.25, s0: 3/4}, b: {s0: !!str 1}}
  n: {a: {on: 1}, b: {on: 1}}
  2001-01-01: {a: {n: 1/3, s0: 1/3, yes: 1/3}, b: {s0: 1}}
  None: {a: {12: 1}, b: {s0: 1e-1, n: 9e-1}}
"""


def test_fast_path_reads_what_the_line_path_reads(tmp_path: Path) -> None:
    """A valid file is read without the YAML composer; the result is the same, types included."""
    from pomsat.compiler.families import generate_spec
    from pomsat.compiler.formats.writers import write_native

    paths = [tmp_path / "odd.yaml"]
    paths[0].write_text(FAST_PATH_YAML)
    for spec in ("escape:3", "rocksample:4", "hallway:HW1"):
        for ext in (".json", ".yaml"):
            path = tmp_path / (spec.replace(":", "-") + ext)
            write_native(generate_spec(*spec.split(":")), str(path))
            paths.append(path)
    paths += sorted(EXAMPLES.glob("*.yaml"))
    for path in paths:
        assert _exact_content(load_model(str(path))) == _exact_content(_line_path(path)), path
    odd = load_model(str(paths[0]))
    assert {"yes", "on", "2001-01-01", "None", "12"} <= set(odd.state_names)


def test_valid_json_is_not_composed_as_yaml(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Composing YAML with lines took 23 s for a 10 MB model: only a file with errors is composed."""
    data = yaml.safe_load((EXAMPLES / "paper-m3.yaml").read_text())
    path = tmp_path / "m3.json"
    path.write_text(json.dumps(data, indent=1))
    composed: list[str] = []
    real = yaml.compose
    monkeypatch.setattr(yaml, "compose", lambda *a, **k: composed.append("yes") or real(*a, **k))
    assert load_model(str(path)).fingerprint() == load_model(str(EXAMPLES / "paper-m3.yaml")).fingerprint()
    assert composed == []
    text = path.read_text()
    path.write_text(text.replace('"states": [', '"states": ["s0", ', 1))
    with pytest.raises(ModelError) as exc:  # a state declared twice: composed again for the line
        load_model(str(path))
    line = next(i for i, t in enumerate(path.read_text().splitlines(), 1) if '"states"' in t)
    assert composed and exc.value.line == line + 1 and "declared twice" in str(exc.value)  # the second s0


def test_json_duplicate_key_and_yaml_alias_take_the_line_path(tmp_path: Path) -> None:
    path = tmp_path / "dup.json"
    path.write_text('{"states": ["a", "G"], "actions": ["x"], "initial": "a", "targets": ["G"],\n'
                    ' "transitions": {"a": {"x": {"G": 1}},\n                 "a": {"x": {"a": 1}}}}\n')
    with pytest.raises(ModelError) as exc:
        load_model(str(path))
    assert exc.value.line == 3 and "duplicate key 'a'" in str(exc.value)
    path = tmp_path / "alias.yaml"
    path.write_text("states: [a, G]\nactions: [x]\ninitial: a\ntargets: [G]\n"
                    "transitions:\n  a: {x: &row {G: 1}}\n  G: {x: *row}\n")
    assert _exact_content(load_model(str(path))) == _exact_content(_line_path(path))


NATIVE_LABELS = """\
states: [s0, s1, bad, G]
actions: [a]
initial: s0
targets: [s1]
avoid: [s1]
labels: {goal: [G], danger: [bad], safe: [s0, s1, G]}
transitions:
  s0: {a: {s1: 1/2, bad: 1/2}}
  s1: {a: {G: 1}}
  bad: {a: {bad: 1}}
  G: {a: {G: 1}}
"""


def test_native_labels_and_specs_replace_model_sets(tmp_path: Path) -> None:
    path = tmp_path / "labels.yaml"
    path.write_text(NATIVE_LABELS)
    own = load_model(str(path))
    assert names(own, own.targets) == {"s1"}
    p = load_model(str(path), targets=["label:goal"], avoid=["!label:safe"])
    assert names(p, p.targets) == {"G"}  # the model's own target s1 is replaced
    assert names(p, p.avoid) == {"bad"}  # and so is its avoid set
    assert p.trans[p.state_names.index("s1")]  # s1 is no longer absorbing
    q = load_model(str(path), targets=["states:G", "obs:bad"])  # union; obs = state name here
    assert names(q, q.targets) == {"G", "bad"}


# -- DRN --------------------------------------------------------------------------------------
def test_maze_drn() -> None:
    path = MODELS / "maze.drn"
    p = load_model(str(path), targets=["label:goal"])
    text = path.read_text()
    header = text.split("@model")[0].split()
    assert p.num_states == int(header[header.index("@nr_states") + 1]) == 15
    state_lines = [line for line in text.splitlines() if line.startswith("state ")]
    obs = {line.split("{")[1].split("}")[0] for line in state_lines}
    assert set(p.obs_names) == obs
    goal = [line.split()[1] for line in state_lines if line.split()[-1] == "goal"]
    assert names(p, p.targets) == set(goal)
    init = [line.split()[1] for line in state_lines if line.split()[-1] == "init"]
    assert names(p, p.initial_support()) == set(init)
    choices = int(header[header.index("@nr_choices") + 1])
    # the target's own actions are dropped (targets are absorbing)
    target_choices = sum(1 for _ in goal)
    assert sum(len(row) for row in p.trans) == choices - target_choices
    assert {"east", "west", "north", "south"} <= set(p.action_names)
    # state 0 moves to 1..13 with 13 decimals 0.07692307692 (sum 0.99999999996: tolerated)
    assert sorted(int(t) for t in succ_names(p, "0", "__NOLABEL__")) == list(range(1, 14))


DRN_VARIANTS = """\
// hand-written: rewards before and after the observation, quoted labels, rationals
@type: POMDP
@parameters

@reward_models
steps
@nr_states
3
@nr_choices
3
@model
state 0 [1] {0} init "start here"
\taction go [2]
\t\t1 : 1/3
\t\t2 : 2/3
state 1 {0} [0] mid
\taction go
\t\t0 : 1
state 2 {1} goal
\taction stay
\t\t2 : 1
"""


def test_drn_rewards_quoted_labels_rationals(tmp_path: Path) -> None:
    path = tmp_path / "v.drn"
    path.write_text(DRN_VARIANTS)
    p = load_model(str(path), targets=["label:goal"])
    assert succ_names(p, "0", "go") == {"1": Fraction(1, 3), "2": Fraction(2, 3)}
    assert p.obs[0] == p.obs[1] != p.obs[2]
    q = load_model(str(path), targets=["label:start here", "label:mid"])
    assert names(q, q.targets) == {"0", "1"}
    r = load_model(str(path), targets=["obs:1"])
    assert names(r, r.targets) == {"2"}


def test_drn_placeholders(tmp_path: Path) -> None:
    text = DRN_VARIANTS.replace("@reward_models", "@placeholders\n$third : 1/3\n@reward_models").replace("1 : 1/3", "1 : $third")
    path = tmp_path / "ph.drn"
    path.write_text(text)
    p = load_model(str(path), targets=["label:goal"])
    assert succ_names(p, "0", "go") == {"1": Fraction(1, 3), "2": Fraction(2, 3)}


def test_drn_mdp_every_state_its_own_observation(tmp_path: Path) -> None:
    text = DRN_VARIANTS.replace("@type: POMDP", "@type: MDP").replace(" {0}", "").replace(" {1}", "")
    path = tmp_path / "mdp.drn"
    path.write_text(text)
    p = load_model(str(path), targets=["label:goal"])
    assert p.num_obs == p.num_states == 3 and len(set(p.obs)) == 3


def test_drn_50k_states(tmp_path: Path) -> None:
    """A 50,000-state DRN reads whole (its speed is measured by benchmarks, never asserted here)."""
    n = 50_000
    path = tmp_path / "big.drn"
    with path.open("w") as fh:
        fh.write(f"@type: POMDP\n@parameters\n\n@reward_models\n\n@nr_states\n{n}\n@nr_choices\n{4 * n - 3}\n@model\n")
        for s in range(n):
            if s == n - 1:
                fh.write(f"state {s} {{9}} goal\n\taction done\n\t\t{s} : 1\n")
                continue
            fh.write(f"state {s} {{{s % 9}}}{' init' if s == 0 else ''}\n")
            for a in ("n", "s", "e", "w"):
                fh.write(f"\taction {a}\n\t\t{(s * 7 + 3) % n} : 0.25\n\t\t{s + 1} : 0.75\n")
    p = load_model(str(path), targets=["label:goal"])
    assert p.num_states == n and p.num_obs == 10
    assert p.targets == {n - 1} or set(p.targets) == {n - 1}


# -- Cassandra --------------------------------------------------------------------------------
def _start_support(path: Path) -> int:
    """Positive entries of the file's `start:` vector, read independently of the reader."""
    text = "\n".join(line.split("#")[0] for line in path.read_text().splitlines())
    toks = text.split("start:")[1].split("T:")[0].split()
    return sum(1 for t in toks if float(t) > 0)


def test_mini_hall2() -> None:
    path = MODELS / "mini-hall2.POMDP"
    p = load_model(str(path), targets=["states:12"])  # reward 1 on entering state 12
    # deterministic observations: one copy per state, plus the start copies
    assert p.num_states == 13 + _start_support(path)
    assert set(p.obs_names) == {str(z) for z in range(9)} | {"start"}
    assert names(p, p.targets) == {"12|8"}
    assert load_model(str(path), targets=["obs:8"]).targets == p.targets
    assert names(p, p.initial_support()) == {f"{s}|start" for s in range(12)}
    # the start copy of s behaves like s: T: 0 : 10 : 12 -> the only copy of 12
    assert succ_names(p, "10|start", "0") == succ_names(p, "10|4", "0") == {"12|8": 1.0}


@pytest.mark.parametrize("name, goal_obs, goals", [("hallway", "20", range(56, 60)), ("hallway2", "16", range(68, 72))])
def test_hallways(name: str, goal_obs: str, goals: range) -> None:
    # goals: the files' comments say the goal states are their own observation; R: gives reward
    # 1 on entering them
    path = MODELS / f"{name}.POMDP"
    p = load_model(str(path), targets=[f"obs:{goal_obs}"])
    assert names(p, p.targets) == {f"{g}|{goal_obs}" for g in goals}
    by_state = load_model(str(path), targets=["states:" + ",".join(str(g) for g in goals)])
    assert by_state.targets == p.targets
    assert len(p.initial) == _start_support(path)
    # six-digit decimals whose float sum is not exactly 1: accepted
    assert abs(sum(float(q) for _, q in p.initial) - 1) < 1e-4
    for s in range(p.num_states):
        name_s = p.state_names[s]
        assert name_s.endswith("|" + p.obs_names[p.obs[s]])  # copy s'|z is observed as z
        for row in p.trans[s].values():
            assert abs(sum(float(q) for _, q in row) - 1) < 1e-9
    assert len(set(p.obs)) == len(p.obs_names)


SPLIT = """\
# two observations of state 1, with action-dependent probabilities
discount: 0.95
values: reward
states: s0 s1 goal
actions: left right
observations: dark light
start include: s0
T: * : s0 : s1 1.0
T: right : s0
0.0 0.5 0.5
T: * : s1 : goal 1.0
T: * : goal
reset
O: * : * : dark 1.0
O: left : s1 : dark 0.25
O: left : s1 : light 0.75
O: right : goal
uniform
R: * : * : * : * -1.0
R: left : s0 : s1
1.0 2.0
R: right : s1
0 0
0 0
0 0
"""


def test_cassandra_splitting_and_overrides(tmp_path: Path) -> None:
    path = tmp_path / "split.pomdp"
    path.write_text(SPLIT)
    p = load_model(str(path), targets=["states:goal"])
    # s1 is seen dark (both actions) or light (left only); goal dark or light (right: uniform)
    assert set(p.state_names) == {"s0|dark", "s1|dark", "s1|light", "goal|dark", "goal|light", "s0|start"}
    assert names(p, p.targets) == {"goal|dark", "goal|light"}
    assert names(p, p.initial_support()) == {"s0|start"}
    # left from s0 goes to s1 with 1.0, observed dark 1/4, light 3/4
    assert succ_names(p, "s0|start", "left") == {"s1|dark": 0.25, "s1|light": 0.75}
    # the later row entry overrides the earlier cell entries: right: s1 1/2, goal 1/2 (uniform O)
    assert succ_names(p, "s0|dark", "right") == {"s1|dark": 0.5, "goal|dark": 0.25, "goal|light": 0.25}
    assert succ_names(p, "s1|light", "left") == {"goal|dark": 1.0}
    assert p.obs_names[p.obs[p.state_names.index("s0|start")]] == "start"
    q = load_model(str(path), targets=["obs:light"])
    assert names(q, q.targets) == {"s1|light", "goal|light"}


def test_cassandra_start_observation_reads_in_the_models_terms(tmp_path: Path) -> None:
    """The synthetic observation before the first one is ``start`` in printed strategies (the
    format's own word), ``(start)`` when the file already has an observation called start."""
    path = tmp_path / "split.pomdp"
    path.write_text(SPLIT)
    proc = subprocess.run([sys.executable, "-m", "pomsat", "solve", str(path), "--target", "states:goal", "-q"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "answer: winning" in proc.stdout and "      start:" in proc.stdout
    assert "__" not in proc.stdout
    clash = tmp_path / "clash.pomdp"
    clash.write_text(SPLIT.replace("dark", "start"))
    p = load_model(str(clash), targets=["states:goal"])
    assert "(start)" in p.obs_names and "start" in p.obs_names
    assert names(p, p.initial_support()) == {"s0|(start)"}


def test_cassandra_matrix_identity_and_start_forms(tmp_path: Path) -> None:
    text = """\
states: 3
actions: 2
observations: 3
start: 2
T: 0 identity
T: 1
0.0 1.0 0.0
0.0 0.0 1.0
0.0 0.0 1.0
O: *
1.0 0.0 0.0
0.0 1.0 0.0
0.0 0.0 1.0
"""
    path = tmp_path / "m.pomdp"
    path.write_text(text)
    p = load_model(str(path), targets=["obs:2"])
    assert names(p, p.initial_support()) == {"2|start"}
    assert succ_names(p, "0|0", "0") == {"0|0": 1} and succ_names(p, "0|0", "1") == {"1|1": 1.0}
    path.write_text(text.replace("start: 2", "start exclude: 2"))
    q = load_model(str(path), targets=["obs:2"])
    assert names(q, q.initial_support()) == {"0|start", "1|start"}
    path.write_text(text.replace("start: 2", "start: uniform"))
    assert len(load_model(str(path), targets=["obs:2"]).initial) == 3


# -- PRISM ------------------------------------------------------------------------------------
def test_prism_via_stormpy() -> None:
    stormpy = pytest.importorskip("stormpy")
    examples = Path(stormpy.__file__).parent / "examples" / "files" / "pomdp"
    path = examples / "3x3grid.prism"
    p = load_model(str(path), targets=["label:goal"])
    # 3x3 grid plus the initial state o=0, target (2,0) entered with o=2
    assert p.num_states == 10
    assert len(p.targets) == 1
    assert {"east", "west", "north", "south"} <= set(p.action_names)
    assert len(p.initial) == 1
