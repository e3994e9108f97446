"""Every bad-input case (docs/interfaces.md) in every format: the message names the file, the line
of the offending entry and what was expected; through the CLI (`pomsat explicit`) the exit code is 2
with one `pomsat: error:` line and no traceback."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from pomsat.compiler.errors import ModelError, PomsatError, UsageError
from pomsat.compiler.load import load_model

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Case:
    id: str
    filename: str
    text: str
    expect: tuple[str, ...]  # substrings of the message
    marker: str | None = None  # the offending line is the first one containing this; None: no line
    targets: tuple[str, ...] = ()
    avoid: tuple[str, ...] = ()
    error: type[PomsatError] = ModelError
    occurrence: int = 1  # which line containing the marker


NATIVE = """\
states:
  - s0
  - s1
  - G
actions: [a, b]
initial: s0
targets: [G]
transitions:
  s0:
    a: {s1: 1}
    b: {G: 1/2, s0: 1/2}
  s1:
    a: {G: 1}
    b: {s0: 1}
"""


def native(old: str, new: str) -> str:
    assert old in NATIVE, old
    return NATIVE.replace(old, new, 1)


DRN = """\
// a small POMDP
@type: POMDP
@parameters

@reward_models

@nr_states
3
@nr_choices
4
@model
state 0 {0} init
\taction a
\t\t1 : 1/2
\t\t2 : 1/2
\taction b
\t\t0 : 1
state 1 {1}
\taction a
\t\t2 : 1
state 2 {2} goal
\taction a
\t\t2 : 1
"""


def drn(old: str, new: str) -> str:
    assert old in DRN, old
    return DRN.replace(old, new, 1)


CASSANDRA = """\
# two states and a goal
discount: 0.95
values: reward
states: s0 s1 goal
actions: a b
observations: o1 o2
start:
0.5 0.5 0.0
T: * : * : goal 1.0
T: a : s0
0.0 0.5 0.5
O: * : * : o1 1.0
O: * : goal : o2 1.0
O: * : goal : o1 0.0
R: * : * : goal : * 1.0
"""


def cass(old: str, new: str) -> str:
    assert old in CASSANDRA, old
    return CASSANDRA.replace(old, new, 1)


CASES = [
    # -- native YAML ---------------------------------------------------------------------------
    Case("native-unknown-successor", "m.yaml", native("a: {G: 1}", "a: {H: 1}"), ("unknown state 'H'", "expected one of"), "a: {H: 1}"),
    Case("native-unknown-action", "m.yaml", native("b: {s0: 1}", "c: {s0: 1}"), ("unknown action 'c'", "expected one of: a, b"), "c: {s0: 1}"),
    Case("native-unknown-state-key", "m.yaml", native("  s1:\n", "  X:\n"), ("unknown state 'X'",), "  X:"),
    Case("native-fractions-not-one", "m.yaml", native("b: {G: 1/2, s0: 1/2}", "b: {G: 1/3, s0: 1/3}"),
         ("state 's0', action 'b'", "sum to 0.666667, expected 1"), "b: {G: 1/3"),
    Case("native-decimals-outside-tolerance", "m.yaml", native("b: {G: 1/2, s0: 1/2}", "b: {G: 0.333, s0: 0.333, s1: 0.333}"),
         ("sum to 0.999, expected 1",), "b: {G: 0.333"),
    Case("native-initial-not-one", "m.yaml", native("initial: s0", "initial: {s0: 1/2, s1: 1/4}"),
         ("initial probabilities sum to 0.75, expected 1",), "initial:"),
    Case("native-obs-different-actions", "m.yaml",
         native("transitions:", "observations:\n  s0: o\n  s1: o\n  G: g\ntransitions:").replace("    b: {s0: 1}\n", ""),
         ("states 's0' and 's1' share observation 'o'", "different enabled actions ([a, b] vs [a])"), "  s1: o"),
    Case("native-no-action", "m.yaml", native("  s1:\n    a: {G: 1}\n    b: {s0: 1}\n", ""),
         ("state 's1' is neither a target nor an avoid state but has no action",), "  - s1"),
    Case("native-empty-targets", "m.yaml", native("targets: [G]", "targets: []"), ("the target set is empty",)),
    Case("native-missing-targets", "m.yaml", native("targets: [G]\n", ""), ("missing key 'targets'", "--target"), "states:"),
    Case("native-missing-key", "m.yaml", native("initial: s0\n", ""), ("missing key 'initial'", "a state name or a mapping"), "states:"),
    Case("native-unknown-key", "m.yaml", native("targets:", "target:"), ("unknown key 'target'", "expected one of"), "target:"),
    Case("native-transitions-wrong-type", "m.yaml", NATIVE.split("transitions:")[0] + "transitions: [s0, s1]\n",
         ("transitions: expected a mapping state -> action -> successor -> probability, got a list",), "transitions:"),
    Case("native-row-wrong-type", "m.yaml", native("a: {G: 1}", "a: G"),
         ("state 's1', action 'a': expected a mapping successor -> probability, got 'G'",), "a: G"),
    Case("native-bad-probability", "m.yaml", native("a: {G: 1}", "a: {G: lots}"), ("expected a probability", "'lots'"), "a: {G: lots}"),
    Case("native-probability-above-one", "m.yaml", native("a: {G: 1}", "a: {G: 3/2}"), ("in [0, 1]), got '3/2'",), "a: {G: 3/2}"),
    Case("native-duplicate-key", "m.yaml", native("  s1:\n", "  s0:\n"), ("duplicate key 's0'", "first given on line 9"), "  s0:", occurrence=2),
    Case("native-yaml-syntax", "m.yaml", native("    b: {s0: 1}\n", "    b: {s0: 1\n  G:\n"), ("not valid YAML",), "  G:"),
    Case("native-not-a-mapping", "m.yaml", "- just\n- a list\n", ("expected a mapping with keys states, actions", "got a list"), "- just"),
    Case("native-states-wrong-type", "m.yaml", native("states:\n  - s0\n  - s1\n  - G\n", "states: {s0: 1}\n"),
         ("states: expected a list of state names, got a mapping",), "states:"),
    # -- native JSON ---------------------------------------------------------------------------
    Case("json-syntax", "m.json", '{\n  "states": ["s0",\n  "actions": ["a"]\n}\n', ("not valid JSON",), '"actions"'),
    Case("json-unknown-state", "m.json",
         '{"states": ["s0", "G"], "actions": ["a"], "initial": "s0", "targets": ["G"],\n'
         ' "transitions": {\n   "s0": {"a": {"Q": 1}}\n }}\n', ("unknown state 'Q'",), '"Q"'),
    # -- DRN -----------------------------------------------------------------------------------
    Case("drn-no-target", "m.drn", DRN, ("the target set is empty", "use --target label:NAME", "labels in this file: goal, init")),
    Case("drn-unknown-successor", "m.drn", drn("\t\t0 : 1\n", "\t\t7 : 1\n"), ("successor 7 is out of range", "expected 0..2"), "\t\t7 : 1", ("label:goal",)),
    Case("drn-not-one", "m.drn", drn("\t\t2 : 1/2\n", "\t\t2 : 1/3\n"), ("state '0', action 'a'", "sum to 0.833333, expected 1"),
         "\taction a", ("label:goal",)),
    Case("drn-decimals-outside-tolerance", "m.drn", drn("\t\t1 : 1/2\n\t\t2 : 1/2\n", "\t\t1 : 0.5\n\t\t2 : 0.499\n"),
         ("sum to 0.999, expected 1",), "\taction a", ("label:goal",)),
    Case("drn-malformed-line", "m.drn", drn("\t\t2 : 1\nstate 2", "\t\t2 - 1\nstate 2"),
         ("expected `state N ...`, `action NAME` or `SUCCESSOR : PROBABILITY`",), "\t\t2 - 1", ("label:goal",)),
    Case("drn-bad-probability", "m.drn", drn("\t\t0 : 1\n", "\t\t0 : x1\n"), ("expected a probability", "'x1'"), "\t\t0 : x1", ("label:goal",)),
    Case("drn-dtmc", "m.drn", drn("@type: POMDP", "@type: DTMC"), ("@type DTMC is not supported", "POMDP and MDP"), "@type", ("label:goal",)),
    Case("drn-parametric", "m.drn", drn("@parameters\n\n", "@parameters\np q\n"), ("parametric models are not supported", "p q"), "p q", ("label:goal",)),
    Case("drn-missing-observation", "m.drn", drn("state 1 {1}", "state 1"), ("expected an observation {N}",), "state 1", ("label:goal",)),
    Case("drn-obs-different-actions", "m.drn", drn("state 1 {1}", "state 1 {0}"),
         ("states '0' and '1' share observation '0'", "different enabled actions"), "state 1", ("label:goal",)),
    Case("drn-no-action", "m.drn", drn("state 1 {1}\n\taction a\n\t\t2 : 1\n", "state 1 {1}\n").replace("@nr_choices\n4", "@nr_choices\n3"),
         ("state 1 is neither a target nor an avoid state but has no action",), "state 1", ("label:goal",)),
    Case("drn-choices-mismatch", "m.drn", drn("@nr_choices\n4", "@nr_choices\n5"), ("@nr_choices is 5 but 4 actions are listed",), None, ("label:goal",)),
    Case("drn-states-mismatch", "m.drn", drn("@nr_states\n3", "@nr_states\n4"), ("@nr_states is 4 but 3 states are listed",), None, ("label:goal",)),
    Case("drn-unknown-label", "m.drn", DRN, ("--target label:nope: unknown label 'nope'", "labels in the model: goal, init"), None, ("label:nope",)),
    Case("drn-spec-selects-nothing", "m.drn", drn("state 1 {1}", "state 1 {1} goal").replace("state 0 {0} init", "state 0 {0} init goal"),
         ("--avoid !label:goal selects no state",), None, ("label:init",), ("!label:goal",)),
    Case("drn-bad-spec", "m.drn", DRN, ("bad state spec 'goal'", "label:NAME, !label:NAME, obs:NAME or states:a,b"), None, ("goal",),
         error=UsageError),
    Case("drn-no-header", "m.drn", "state 0 {0} init\n", ("expected a header line",), "state 0", ("label:goal",)),
    # -- Cassandra -----------------------------------------------------------------------------
    Case("pomdp-no-target", "m.pomdp", CASSANDRA, ("the target set is empty", "--target states:NAME or --target obs:NAME")),
    Case("pomdp-unknown-state", "m.pomdp", cass("T: a : s0\n", "T: a : s9\n"), ("unknown state 's9'", "a number or *"), "T: a : s9",
         ("states:goal",)),
    Case("pomdp-not-one", "m.pomdp", cass("0.0 0.5 0.5", "0.0 0.5 0.4"), ("action 'a' in state 's0' sum to 0.9, expected 1",),
         "T: a : s0", ("states:goal",)),
    Case("pomdp-short-row", "m.pomdp", cass("0.0 0.5 0.5", "0.5 0.5"), ("expected 3 probabilities", "got 2 before 'O'"),
         "O: * : * : o1", ("states:goal",)),
    Case("pomdp-bad-statement", "m.pomdp", cass("R: *", "Q: 1\nR: *"), ("expected a statement", "got 'Q'"), "Q: 1", ("states:goal",)),
    Case("pomdp-probability-above-one", "m.pomdp", cass("O: * : goal : o2 1.0", "O: * : goal : o2 2.0"),
         ("expected a probability in [0, 1]", "'2.0'"), "O: * : goal : o2", ("states:goal",)),
    Case("pomdp-start-outside-tolerance", "m.pomdp", cass("0.5 0.5 0.0", "0.5 0.501 0.0"), ("initial probabilities sum to 1.001, expected 1",),
         "start:", ("states:goal",)),
    Case("pomdp-missing-O-row", "m.pomdp", cass("O: * : * : o1 1.0\n", "O: * : s0 : o1 1.0\nO: * : goal : o1 1.0\n"),
         ("O: no observation probabilities for action 'a' and end state 's1'",), None, ("states:goal",)),
    Case("pomdp-missing-T-row", "m.pomdp", cass("T: * : * : goal 1.0\n", "T: * : goal : goal 1.0\n"),
         ("T: no transition probabilities for action 'b' in state 's0'",), None, ("states:goal",)),
    Case("pomdp-unknown-target", "m.pomdp", CASSANDRA, ("--target states:zz: unknown state 'zz'", "goal, s0, s1)"), None, ("states:zz",)),
    Case("pomdp-unknown-obs", "m.pomdp", CASSANDRA, ("--target obs:o9: unknown observation 'o9'", "o1, o2"), None, ("obs:o9",)),
    Case("pomdp-missing-states", "m.pomdp", "actions: 2\nobservations: 2\nT: 0 : 0 : 0 1.0\n", ("states used before `states:`",), "T: 0",
         ("states:0",)),
]


def write(case: Case, tmp_path: Path) -> Path:
    path = tmp_path / case.filename
    path.write_text(case.text)
    return path


def expected_line(case: Case) -> int | None:
    if case.marker is None:
        return None
    hits = [i for i, line in enumerate(case.text.splitlines(), 1) if case.marker in line]
    assert len(hits) >= case.occurrence, f"marker {case.marker!r} not in the case text"
    return hits[case.occurrence - 1]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_message(case: Case, tmp_path: Path) -> None:
    path = write(case, tmp_path)
    with pytest.raises(case.error) as exc:
        load_model(str(path), targets=case.targets, avoid=case.avoid)
    message = str(exc.value)
    for part in case.expect:
        assert part in message, f"{part!r} not in {message!r}"
    if case.error is ModelError:
        line = expected_line(case)
        assert exc.value.line == line, message
        where = f"{path}:{line}: " if line is not None else f"{path}: "
        assert message.startswith(where), message


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pomsat", "explicit", *args],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)


def assert_clean_usage_error(proc: subprocess.CompletedProcess[str], *parts: str) -> None:
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("pomsat: error: "), proc.stderr
    for part in parts:
        assert part in last, (part, last)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_cli_exit_code(case: Case, tmp_path: Path) -> None:
    path = write(case, tmp_path)
    args = [str(path)]
    for t in case.targets:
        args += ["--target", t]
    for a in case.avoid:
        args += ["--avoid", a]
    proc = cli(*args)
    line = expected_line(case)
    parts = list(case.expect)
    if case.error is ModelError:
        parts.append(f"{path}:{line}: " if line is not None else f"{path}: ")
    assert_clean_usage_error(proc, *parts)


# -- tolerances that must pass ------------------------------------------------------------------
def test_decimals_within_tolerance_pass(tmp_path: Path) -> None:
    path = tmp_path / "ok.yaml"
    path.write_text(native("b: {G: 1/2, s0: 1/2}", "b: {G: 0.33333, s0: 0.33333, s1: 0.33333}"))
    load_model(str(path))  # sums to 0.99999
    d = tmp_path / "ok.drn"
    d.write_text(drn("\t\t1 : 1/2\n\t\t2 : 1/2\n", "\t\t1 : 0.50003\n\t\t2 : 0.5\n"))
    load_model(str(d), targets=["label:goal"])
    c = tmp_path / "ok.pomdp"
    c.write_text(cass("0.5 0.5 0.0", "0.50004 0.5 0.0"))
    load_model(str(c), targets=["states:goal"])


def test_fractions_must_be_exact(tmp_path: Path) -> None:
    path = tmp_path / "third.yaml"
    path.write_text(native("b: {G: 1/2, s0: 1/2}", "b: {G: 1/3, s0: 1/3, s1: 1/3}"))
    load_model(str(path))  # exactly 1 (the case native-fractions-not-one checks 1/3 + 1/3 fails)


# -- PRISM --------------------------------------------------------------------------------------
PRISM_SNIPPET = "import sys; sys.modules['stormpy'] = None; from pomsat.runners.cli.main import main; sys.exit(main(sys.argv[1:]))"


def test_prism_without_stormpy(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "m.prism"
    path.write_text("pomdp\nmodule m\n x : [0..1] init 0;\n [a] x=0 -> (x'=1);\nendmodule\nlabel \"goal\" = x=1;\n")
    monkeypatch.setitem(sys.modules, "stormpy", None)  # import stormpy -> ImportError
    with pytest.raises(UsageError) as exc:
        load_model(str(path), targets=["label:goal"])
    assert "pip install stormpy" in str(exc.value) and "pomsat[" not in str(exc.value)  # pomsat is not on PyPI
    proc = subprocess.run([sys.executable, "-c", PRISM_SNIPPET, "explicit", str(path), "--target", "label:goal"],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert_clean_usage_error(proc, "pip install stormpy")


def test_prism_syntax_error(tmp_path: Path) -> None:
    pytest.importorskip("stormpy")
    path = tmp_path / "bad.prism"
    path.write_text("pomdp\nmodule m\n x : [0..1] init 0;\n [a] x=0 -> (x'=1;\nendmodule\n")
    with pytest.raises(ModelError) as exc:
        load_model(str(path), targets=["label:goal"])
    assert exc.value.line == 4 and str(exc.value).startswith(f"{path}:4: PRISM:")
    assert_clean_usage_error(cli(str(path), "--target", "label:goal"), f"{path}:4:")
