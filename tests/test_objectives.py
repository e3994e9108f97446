"""--objective: the parser, the loading, the verifier's graph criteria against a brute-force
oracle, and the SAT encodings of Büchi, co-Büchi and safety against the same oracle."""

from __future__ import annotations

import random
from dataclasses import replace
from pathlib import Path

import pytest

from pomsat.compiler.errors import ModelError, UsageError
from pomsat.compiler.load import load_model
from pomsat.compiler.model import Acceptance
from pomsat.compiler.objective import degeneralize, parse
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.compiler.strategy.verify import verify
from oracle_objectives import OBJECTIVE_CLASSES, exists_winning_objective, random_objective_pomdp, strategies, wins
from satcheck import winning_by_sat

MODEL = """\
states: [s, g, x]
actions: [a, b]
initial: s
targets: [g]
labels: {goal: [g], bad: [x]}
transitions:
  s: {a: {s: 1/2, g: 1/2}, b: {x: 1}}
  g: {a: {s: 1}, b: {g: 1}}
  x: {a: {x: 1}, b: {x: 1}}
"""


# -- the parser ---------------------------------------------------------------------------------

@pytest.mark.parametrize("text, canonical, kind", [
    ("F goal", "F goal", "reach"),
    ("a U b", "a U b", "reach"),
    ("!bad U goal", "!bad U goal", "reach"),
    ("F a & G !b", "F a & G !b", "reach"),
    ("G !b & F a", "F a & G !b", "reach"),
    ("G !a", "G !a", "safety"),
    ("G(!a)", "G !a", "safety"),
    ("GF a", "GF a", "buchi"),
    ("G F a", "GF a", "buchi"),
    ("GFp0 & G!p1", "GF p0 & G !p1", "buchi"),
    ("GF a & GF b", "GF a & GF b", "buchi"),
    ("FG a", "FG a", "cobuchi"),
    ("FG a && G !b", "FG a & G !b", "cobuchi"),
    ('Pmax=? [GF "goal"]', "GF goal", "buchi"),
    ('P>=1 [F "goal"]', "F goal", "reach"),
    ("GF obs:left", "GF obs:left", "buchi"),
    ("(GF a) & (G !b)", "GF a & G !b", "buchi"),
])
def test_parse_canonical(text: str, canonical: str, kind: str) -> None:
    obj = parse(text)
    assert (obj.canonical(), obj.kind) == (canonical, kind)
    assert parse(obj.canonical()) == replace(obj, text=obj.canonical())


@pytest.mark.parametrize("text, position, words", [
    ("GF a &", 7, "expected a formula"),
    ("F a & F b", 7, "two reachability"),
    ("GF a & FG b", 8, "Rabin or Streett"),
    ("F a & GF b", 7, "reachability with GF"),
    ("X a", 1, "operator X is not in the fragment"),
    ("a", 1, "bare literal"),
    ('GF "a', 4, "unterminated"),
    ("GF a | b", 6, "unexpected"),
    ("G F G a", 5, "not in the fragment"),
])
def test_parse_errors_name_option_and_position(text: str, position: int, words: str) -> None:
    with pytest.raises(UsageError) as err:
        parse(text)
    msg = str(err.value)
    assert msg.startswith(f"--objective {text!r}: at position {position}:"), msg
    assert words in msg


def test_known_names_keep_capitalised_atoms() -> None:
    assert parse("GF Goal", known={"Goal"}).buchi[0].name == "Goal"
    assert parse("GFGoal", known={"Goal"}).buchi[0].name == "Goal"
    # an atom called G or F, where nothing follows for the operator to apply to
    assert parse("GF G").canonical() == parse("GFG").canonical() == "GF G"
    assert parse("FG G & G !F").canonical() == "FG G & G !F"


def test_capitalised_atom_through_the_loader(tmp_path: Path) -> None:
    path = tmp_path / "cap.yaml"
    path.write_text("states: [s, Goal, G]\nactions: [a]\ninitial: s\ntargets: [G]\n"
                    "transitions:\n  s: {a: {Goal: 1}}\n  Goal: {a: {s: 1}}\n")
    m = load_model(str(path), objective="GF Goal")  # without the model's names: G oal
    assert m.acceptance.sets[0] == frozenset({m.state_names.index("Goal")})


# -- loading -----------------------------------------------------------------------------------

def test_load_reach_objective_is_todays_targets(tmp_path: Path) -> None:
    path = tmp_path / "m.yaml"
    path.write_text(MODEL)
    plain = load_model(str(path), targets=["label:goal"], avoid=["label:bad"])
    via = load_model(str(path), objective="F goal & G !bad")
    assert via == plain and via.fingerprint() == plain.fingerprint()
    until = load_model(str(path), objective="!bad U goal")
    assert until.targets == plain.targets and until.avoid == plain.avoid


def test_load_buchi_keeps_accepting_rows(tmp_path: Path) -> None:
    path = tmp_path / "m.yaml"
    path.write_text(MODEL)
    m = load_model(str(path), objective="GF goal & G !bad")
    g = m.state_names.index("g")
    assert m.targets == frozenset() and m.acceptance == Acceptance("buchi", (frozenset({g}),))
    assert m.enabled(g)  # not absorbing
    assert {m.state_names[s] for s in m.avoid} == {"x"}
    safety = load_model(str(path), objective="G !bad")
    assert safety.acceptance.sets[0] == frozenset(range(3)) and len(safety.avoid) == 1


def test_atoms_written_as_state_specs(tmp_path: Path) -> None:
    path = tmp_path / "m.yaml"
    path.write_text(MODEL)
    plain = load_model(str(path), objective="GF goal & G !bad")
    assert load_model(str(path), objective="GF label:goal & G !states:x") == plain


def test_dead_ends_stay_put() -> None:
    """A reachability model's absorbing goal (no actions) loops under an infinite-play objective:
    GF G on the paper's M3 answers as F G, and the dead end's observation enables every action."""
    m = load_model("examples/paper-m3.yaml", objective="GF G")
    g = m.state_names.index("G")
    assert m.enabled(g) and all(m.succ(g, a) == (g,) for a in m.enabled(g))
    from pomsat.compiler.explicit import explicit

    assert explicit(m).winning == explicit(load_model("examples/paper-m3.yaml")).winning is True


def test_load_errors(tmp_path: Path) -> None:
    path = tmp_path / "m.yaml"
    path.write_text(MODEL)
    with pytest.raises(ModelError, match="unknown atomic proposition 'nope' at position 4"):
        load_model(str(path), objective="GF nope")
    with pytest.raises(UsageError, match="--objective and --target"):
        load_model(str(path), targets=["label:goal"], objective="GF goal")


def test_generalized_buchi_product() -> None:
    m = load_model("corridor:5", objective="GF goal & GF init")
    assert m.acceptance.kind == "buchi" and len(m.acceptance.sets) == 1
    assert m.num_states > load_model("corridor:5").num_states


# -- the verifier against the oracle --------------------------------------------------------------

@pytest.mark.parametrize("kind, sets", [("buchi", 1), ("buchi", 2), ("cobuchi", 1)])
def test_verifier_agrees_with_oracle_on_every_strategy(kind: str, sets: int) -> None:
    rng = random.Random(f"verify-{kind}-{sets}")
    checked = {True: 0, False: 0}
    for i in range(40):
        pomdp = random_objective_pomdp(rng, kind, max_states=4, sets=sets)
        for cls in (StrategyClass("memoryless"), StrategyClass("fsc", 2, "obs", deterministic=True)):
            for st in strategies(pomdp, cls):
                truth = wins(pomdp, st)
                assert verify(pomdp, st).ok == truth, (i, cls.label(), st, pomdp)
                checked[truth] += 1
    assert checked[True] > 50 and checked[False] > 50, checked


def test_generalized_buchi_product_preserves_winning() -> None:
    """A strategy wins GF F0 & GF F1 on the model iff it wins the product's one Büchi set."""
    rng = random.Random("degeneralize")
    for _ in range(30):
        pomdp = random_objective_pomdp(rng, "buchi", max_states=4, sets=2)
        product = degeneralize(pomdp)
        for st in strategies(pomdp, StrategyClass("memoryless")):
            assert verify(pomdp, st).ok == verify(product, st).ok == wins(pomdp, st)


# -- SAT against the oracle ----------------------------------------------------------------------

@pytest.mark.parametrize("cls", OBJECTIVE_CLASSES, ids=lambda c: c.label())
@pytest.mark.parametrize("kind", ["buchi", "cobuchi", "safety"])
def test_sat_agrees_with_oracle(kind: str, cls: StrategyClass, tmp_path: Path) -> None:
    rng = random.Random(f"sat-{kind}-{cls.label()}")
    seen = {True: 0, False: 0}
    encodings = ("rank", "layered") if kind != "cobuchi" else ("rank",)
    for i in range(30):
        pomdp = random_objective_pomdp(rng, "cobuchi" if kind == "cobuchi" else "buchi",
                                       avoid_rate=0.4 if kind == "safety" else 0.15)
        if kind == "safety":
            pomdp = replace(pomdp, acceptance=Acceptance("buchi", (frozenset(range(pomdp.num_states)),)))
        truth = exists_winning_objective(pomdp, cls) is not None
        seen[truth] += 1
        for encoding in encodings:
            for preprocess in (True, False):
                got = winning_by_sat(pomdp, cls, encoding, tmp_path, preprocess=preprocess)
                assert got == truth, (i, encoding, preprocess, pomdp)
    assert seen[True] >= 5 and seen[False] >= 5, seen


def test_paper_encoding_refuses_buchi(tmp_path: Path) -> None:
    pomdp = random_objective_pomdp(random.Random(1), "buchi")
    with pytest.raises(UsageError, match="--encoding paper does not encode GF"):
        winning_by_sat(pomdp, StrategyClass("memoryless"), "paper", tmp_path)


# -- the belief-support algorithm ----------------------------------------------------------------

def test_explicit_buchi_against_oracle_and_verifier() -> None:
    """Exact for general strategies: a winning answer's witness passes the verifier, and a model
    on which some small strategy wins (brute force) is never called losing; with and without the
    MDP-region pruning the answers agree."""
    from pomsat.compiler.explicit import explicit

    rng = random.Random("explicit-buchi")
    seen = {True: 0, False: 0}
    for i in range(120):
        pomdp = random_objective_pomdp(rng, "buchi", sets=1 + (i % 3 == 0))
        product = degeneralize(pomdp)
        result = explicit(product)
        assert explicit(product, prune=False).winning == result.winning, i
        seen[result.winning] += 1
        if result.winning:
            assert result.strategy is not None and verify(product, result.strategy).ok, i
            assert verify(pomdp, result.strategy).ok, i  # the product's strategy wins on the model
        else:
            for cls in (StrategyClass("memoryless"), StrategyClass("fsc", 2, "obs", deterministic=True)):
                assert exists_winning_objective(pomdp, cls) is None, (i, cls.label())
    assert seen[True] >= 10 and seen[False] >= 10, seen


def test_explicit_refuses_cobuchi() -> None:
    from pomsat.compiler.explicit import explicit

    pomdp = random_objective_pomdp(random.Random(3), "cobuchi")
    with pytest.raises(UsageError, match="co-Büchi"):
        explicit(pomdp)


# -- the command line ----------------------------------------------------------------------------

def _cli(*argv: str) -> tuple[int, str, str]:
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-m", "pomsat", *argv], capture_output=True, text=True, timeout=300)
    return proc.returncode, proc.stdout, proc.stderr


@pytest.mark.parametrize("objective, answer", [
    ("GF goal", "winning"), ("FG goal", "winning"), ("G !bad", "winning"), ("F goal & G !bad", "winning"),
    ("GF goal & G !goal", "no-strategy"), ("GF bad & GF goal", "no-strategy"),
    ("FG goal & G !goal", "no-strategy"),  # co-Büchi: outside the MDP region, a general answer
])
def test_solve_objective_without_flags(tmp_path: Path, objective: str, answer: str) -> None:
    import json

    path = tmp_path / "m.yaml"
    path.write_text(MODEL)
    rc, out, err = _cli("solve", str(path), "--objective", objective, "--json", "--time-limit", "60")
    assert rc == 0, err
    result = json.loads(out)
    assert result["answer"] == answer, result
    if answer == "winning":
        assert result["verified"] is True


@pytest.mark.parametrize("command", ["solve", "explicit", "compile", "verify"])
def test_bad_objective_exits_2(tmp_path: Path, command: str) -> None:
    path = tmp_path / "m.yaml"
    path.write_text(MODEL)
    extra = {"compile": ["-o", str(tmp_path / "x.cnf")], "verify": [str(tmp_path / "none.yaml")]}.get(command, [])
    rc, out, err = _cli(command, str(path), *extra, "--objective", "GF goal & FG goal")
    assert rc == 2 and err.count("\n") == 1 and "--objective" in err and "position" in err, err
    assert "Traceback" not in err


# -- pomdps-reveal's examples (tests/data/README.md) ---------------------------------------------

DATA = Path(__file__).parent / "data"


@pytest.mark.parametrize("name, objective", [
    ("revealing_ltl-tiger.pomdp", "GFp0 & G!p1"),
    ("revealing_ltl-tiger-repeating-fixed.pomdp", "GFp0 & G!p1"),
    ("revealing_ltl-corridor-easy.pomdp", "GFp0 & GFp1"),
])
def test_pomdps_reveal_regression_cases_win(name: str, objective: str, tmp_path: Path) -> None:
    """The initial support wins, as pomdps-reveal's own regression tests expect: by the
    belief-support algorithm (witness verified) and by SAT (a memoryless strategy, verified)."""
    from pomsat.compiler.explicit import explicit

    pomdp = load_model(str(DATA / name), objective=objective)
    result = explicit(pomdp)
    assert result.winning and verify(pomdp, result.strategy).ok
    assert winning_by_sat(pomdp, StrategyClass("memoryless"), "rank", tmp_path)


def test_cassandra_atoms_are_labels() -> None:
    pomdp = load_model(str(DATA / "revealing_ltl-tiger.pomdp"), objective="F p0")
    assert {pomdp.obs_names[pomdp.obs[s]] for s in pomdp.targets} == {"done-obs"}
    with pytest.raises(ModelError, match="unknown atomic proposition 'p2'"):
        load_model(str(DATA / "revealing_ltl-tiger.pomdp"), objective="GF p2")
    # atoms also work as --target specs
    same = load_model(str(DATA / "revealing_ltl-tiger.pomdp"), targets=["label:p0"])
    assert same.targets == pomdp.targets


def test_malformed_pomdps_reveal_file_is_refused() -> None:
    with pytest.raises(ModelError) as err:
        load_model(str(DATA / "revealing_ltl-tiger-repeating.pomdp"), objective="GFp0 & G!p1")
    assert ":53:" in str(err.value) and "sum to 1.01" in str(err.value)


@pytest.mark.parametrize("text, words", [
    ("states: 2\nactions: 1\nobservations: o p\natom 0 : q\nstart: 0\nT: * identity\nO: * : * : o 1\n", "unknown observation"),
    ("states: 2\nactions: 1\nobservations: o p\natom 0 :\nstart: 0\nT: * identity\nO: * : * : o 1\n", "expected observations"),
    ("states: 2\nactions: 1\nobservations: o p\natom 0 : o\natom 0 : p\nstart: 0\nT: * identity\nO: * : * : o 1\n", "given twice"),
])
def test_bad_atom_lines(tmp_path: Path, text: str, words: str) -> None:
    path = tmp_path / "m.pomdp"
    path.write_text(text)
    with pytest.raises(ModelError, match=words):
        load_model(str(path), objective="GF p0")


# -- PRISM properties and JANI (stormpy, the optional extra) -----------------------------------------

def _storm_examples() -> Path:
    stormpy = pytest.importorskip("stormpy")
    return Path(stormpy.__file__).parent / "examples" / "files"


def test_prism_property_with_gf_is_an_objective() -> None:
    maze = _storm_examples() / "pomdp" / "maze_2.prism"
    via_prop = load_model(str(maze), prop='Pmax=? [GF "goal"]')
    via_objective = load_model(str(maze), objective='GF "goal"')
    assert via_prop.acceptance is not None and via_prop == via_objective
    reach = load_model(str(maze), prop='Pmax=? [F "goal"]')  # F stays Storm's, as before
    assert reach.acceptance is None and reach.targets


def test_jani_model_reads_through_storm(tmp_path: Path) -> None:
    die = _storm_examples() / "dtmc" / "die.jani"
    m = load_model(str(die), targets=["states:_loc_die=0&s=7&d=1"])
    assert m.num_states == 13 and len(m.targets) == 1
    assert not winning_by_sat(m, StrategyClass("memoryless"), "rank", tmp_path)  # a die shows 1 w.p. 1/6
    with pytest.raises(ModelError, match="target set is empty"):
        load_model(str(die))
    bad = tmp_path / "bad.jani"
    bad.write_text("{ not json")
    with pytest.raises(ModelError, match="Storm could not parse"):
        load_model(str(bad), targets=["label:x"])


@pytest.mark.parametrize("kind", ["buchi", "cobuchi"])
def test_exported_chain_checked_by_storm_ltl(kind: str, tmp_path: Path) -> None:
    """The third check: Storm's own LTL model checking of the exported chain (P=? [GF "goal"] or
    [FG "goal"]) is 1 exactly when the verifier accepts the strategy."""
    from fractions import Fraction

    from pomsat.compiler.strategy.chain import induced_chain, write_chain_drn

    stormpy = pytest.importorskip("stormpy")
    rng = random.Random(f"storm-{kind}")
    seen = {True: 0, False: 0}
    for i in range(12):
        pomdp = degeneralize(random_objective_pomdp(rng, kind, max_states=4, sets=1 + (kind == "buchi" and i % 2)))
        for j, st in enumerate(strategies(pomdp, StrategyClass("memoryless", deterministic=True))):
            if j >= 4:
                break
            chain = induced_chain(pomdp, st)
            drn = tmp_path / "chain.drn"
            write_chain_drn(chain, drn)
            model = stormpy.build_model_from_drn[stormpy.Rational](str(drn))
            prop = stormpy.parse_properties(f'P=? [{chain.operator} "goal"]')[0]
            value = Fraction(str(stormpy.model_checking(model, prop).get_value(model.initial_states[0])))
            ok = verify(pomdp, st).ok
            assert (value == 1) == ok, (i, j, value, pomdp, st)
            seen[ok] += 1
    assert seen[True] and seen[False], seen


def test_instances_of_objectives(tmp_path: Path) -> None:
    """suites/instances-objectives.yaml: Büchi, generalized Büchi, co-Büchi and safety questions as
    DIMACS instances, each solved, checked and its header naming the objective."""
    import csv
    import lzma

    root = Path(__file__).resolve().parent.parent
    rc, out, err = _cli("instances", str(root / "suites" / "instances-objectives.yaml"), "-o", str(tmp_path / "fam"))
    assert rc == 0, err
    rows = list(csv.DictReader(open(tmp_path / "fam" / "instances.csv")))
    assert len(rows) == 8 and {r["expected"] for r in rows} == {"SAT"}, rows
    with lzma.open(tmp_path / "fam" / "corridor-fg__ml-rank.cnf.xz", "rt") as f:
        assert "almost-sure FG (cobuchi)" in f.readline()


# -- reward targets of Cassandra files -------------------------------------------------------------

TIGER = """\
discount: 0.95
values: reward
states: tiger-left tiger-right
actions: listen open-left open-right
observations: tiger-left tiger-right
start: uniform
T: listen
identity
T: open-left
uniform
T: open-right
uniform
O: listen
0.85 0.15
0.15 0.85
O: open-left
uniform
O: open-right
uniform
R: listen : * : * : * -1
R: open-left : tiger-left : * : * -100
R: open-left : tiger-right : * : * 10
R: open-right : tiger-left : * : * 10
R: open-right : tiger-right : * : * -100
"""


def test_cassandra_reward_targets(tmp_path: Path) -> None:
    """--target reward:positive: a step with a positive reward enters a fresh absorbing target;
    --avoid reward:<=-100 likewise a fresh avoid state. The tiger can always collect a reward, but
    never almost surely without risking the -100 (its observations are noisy)."""
    from pomsat.compiler.explicit import explicit

    path = tmp_path / "tiger.pomdp"
    path.write_text(TIGER)
    m = load_model(str(path), targets=["reward:positive"])
    assert [m.state_names[s] for s in m.targets] == ["(reward>0)"]
    assert explicit(m).winning
    assert not explicit(load_model(str(path), targets=["reward:>=10"], avoid=["reward:<=-100"])).winning
    # every step of the tiger is rewarded or charged: avoiding every negative reward leaves only opening
    assert not explicit(load_model(str(path), targets=["reward:positive"], avoid=["reward:negative"])).winning
    costs = tmp_path / "costs.pomdp"
    costs.write_text(TIGER.replace("values: reward", "values: cost"))  # now -1 and -100 are rewards
    assert explicit(load_model(str(costs), targets=["reward:>=100"])).winning
    with pytest.raises(ModelError, match="expected reward:positive"):
        load_model(str(path), targets=["reward:lots"])
    plain = tmp_path / "plain.pomdp"
    plain.write_text("\n".join(line for line in TIGER.splitlines() if not line.startswith("R:")))
    with pytest.raises(ModelError, match="no R: entries"):
        load_model(str(plain), targets=["reward:positive"])


def test_reward_target_is_entering_the_rewarded_state() -> None:
    """hallway.POMDP rewards entering its goal states 56-59 (R: * : * : 56 : * 1, ...): the reward
    target answers what --target states:56,57,58,59 answers."""
    from pomsat.compiler.explicit import explicit

    hallway = str(DATA / "hallway.POMDP")
    assert explicit(load_model(hallway, targets=["reward:positive"])).winning == \
        explicit(load_model(hallway, targets=["states:56,57,58,59"])).winning


@pytest.mark.parametrize("rows, wins", [("0 0\n5 0", True), ("0 0\n0 5", False), ("5 5\n0 0", False)])
def test_reward_matrix_form(tmp_path: Path, rows: str, wins: bool) -> None:
    """``R: a : s`` with a matrix over end states x observations: only the cell of the step taken
    (end state 1, observation 0) counts."""
    from pomsat.compiler.explicit import explicit

    path = tmp_path / "m.pomdp"
    path.write_text("values: reward\nstates: 2\nactions: 1\nobservations: 2\nstart: 0\nT: 0\nidentity\n"
                    "T: 0 : 0 : 1 1.0\nT: 0 : 0 : 0 0.0\nO: * : * : 0 1.0\nR: 0 : 0\n" + rows + "\n")
    assert explicit(load_model(str(path), targets=["reward:positive"])).winning == wins


@pytest.mark.parametrize("cls", [StrategyClass("memoryless"), StrategyClass("fsc", 2, "obs", deterministic=True)],
                         ids=lambda c: c.label())
def test_sat_on_the_product_agrees_with_oracle_on_the_model(cls: StrategyClass, tmp_path: Path) -> None:
    """Generalized Büchi: SAT on the counter product answers what the brute force answers on the
    model itself (the product has the model's strategies)."""
    rng = random.Random(f"gen-buchi-{cls.label()}")
    seen = {True: 0, False: 0}
    for i in range(25):
        pomdp = random_objective_pomdp(rng, "buchi", max_states=4, sets=2)
        truth = exists_winning_objective(pomdp, cls) is not None
        seen[truth] += 1
        assert winning_by_sat(degeneralize(pomdp), cls, "rank", tmp_path) == truth, (i, pomdp)
    assert seen[True] >= 3 and seen[False] >= 3, seen
