"""PRISM models as Storm users write them: undefined constants (``--const``), targets and avoid sets
from a property (``--prop``), unlabelled commands, observation and state names from valuations,
errors that point at the user's file. Every answer is compared with Storm's own qualitative
analysis (iterative policy search) on the same file in the same test."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from pomsat.compiler.errors import ModelError, UsageError
from pomsat.compiler.explicit import explicit
from pomsat.compiler.load import load_model

pytest.importorskip("stormpy")
import stormpy  # noqa: E402
import stormpy.pomdp  # noqa: E402,F401  (the pomdp part of stormpy registers itself)

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = Path(stormpy.__file__).parent / "examples" / "files" / "pomdp"

WALK = """\
// a robot walks right towards x=N and must end with y=1; it sees only whether it is near the end
pomdp

const int N;
const int RADIUS;

formula atgoal = x=N & y=1;
formula hazard = x=2 & y=1;

observables
  z
endobservables

module robot
  x : [0..N] init 0;
  y : [0..1] init 0;
  z : [0..1] init 0; // 1: within RADIUS of the end

  // step right (succeeds half of the time)
  [] true -> 1/2 : (x'=min(x+1,N)) & (z'=(N-min(x+1,N)<=RADIUS ? 1 : 0)) + 1/2 : true;
  // flip y
  [] true -> (y'=1-y);
endmodule

label "goal" = atgoal;
label "notbad" = !hazard;
"""


def storm_says(path: Path, prop: str, constants: str | None = None) -> bool:
    """Storm's qualitative analysis of ``prop`` from the initial state: its iterative policy search
    (sound, incomplete: True means Storm found an almost-surely winning strategy)."""
    program = stormpy.parse_prism_program(str(path))
    props = stormpy.parse_properties(prop, program)
    if constants:
        program, props = stormpy.instantiate_constants(program, constants, props)
    options = stormpy.BuilderOptions(props)
    options.set_build_choice_labels()
    options.set_build_choice_origins()  # Storm tells unlabelled commands apart by their origin
    model = stormpy.pomdp.make_canonic(stormpy.build_model(program, options=options))
    prepared = stormpy.pomdp.prepare_for_qualitative_search(model, props[0])
    search = stormpy.pomdp.create_iterative_policy_search(prepared, props[0])
    return bool(search.analyze_for_initial_states(prepared.nr_states))


def pomsat_solve(path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pomsat", "solve", str(path), "--memory", "auto", "-q", *args],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)


@pytest.fixture
def walk(tmp_path: Path) -> Path:
    path = tmp_path / "walk.prism"
    path.write_text(WALK)
    return path


STORM_EXAMPLES = [
    ("maze_2.prism", 'Pmax=? [F "goal"]', None),
    ("maze_2.prism", 'Pmax=? [!"bad" U "goal"]', None),
    ("3x3grid.prism", 'Pmax=? [F "goal"]', None),
    ("maze-concise.prism", "Pmax=? [F goal]", None),  # goal is a formula of the file
    ("maze-concise.prism", "Pmax=? [!bad U goal]", None),
    ("maze_2_par.prism", 'Pmax=? [F "goal"]', "i=1/2"),  # an undefined constant
]


@pytest.mark.parametrize("name,prop,constants", STORM_EXAMPLES)
def test_storm_examples_agree_with_storm(name: str, prop: str, constants: str | None) -> None:
    path = EXAMPLES / name
    if not path.exists():
        pytest.skip(f"this stormpy does not ship {name}")
    storm = storm_says(path, prop, constants)
    pomdp = load_model(str(path), prop=prop, constants=constants)
    exact = explicit(pomdp).winning
    assert exact == storm, (name, prop, exact, storm)  # Storm's search finds these whenever one exists
    args = ["--prop", prop] + (["--const", constants] if constants else [])
    proc = pomsat_solve(path, *args)
    first = proc.stdout.splitlines()[0] if proc.stdout else proc.stderr
    assert first.startswith("answer: winning" if storm else "answer: no-strategy"), (proc.stdout, proc.stderr)
    assert "DRN" not in proc.stdout + proc.stderr


WALK_CASES = [
    ("N=6,RADIUS=2", 'F "goal"', True),
    ("N=6,RADIUS=2", '"notbad" U "goal"', True),
    ("N=6,RADIUS=2", "Pmax=? [F x=N & y=1]", True),  # an expression as target
    ("N=6,RADIUS=2", "P>=1 [!hazard U atgoal]", True),  # formulas of the file
    ("N=4,RADIUS=2", 'F "goal"', True),
    ("N=4,RADIUS=2", 'Pmax=? ["notbad" U "goal"]', False),  # near the end = at the hazard's column
    ("N=4,RADIUS=2", "P>=1 [!hazard U atgoal]", False),
]


@pytest.mark.parametrize("constants,prop,expected", WALK_CASES)
def test_constants_unlabelled_commands_formulas_and_properties_agree_with_storm(
        walk: Path, constants: str, prop: str, expected: bool) -> None:
    full = re.sub(r"^P[^\[]*\[", "Pmax=? [", prop) if prop.startswith("P") else f"Pmax=? [{prop}]"
    assert storm_says(walk, full, constants) is expected
    pomdp = load_model(str(walk), prop=prop, constants=constants)
    assert explicit(pomdp).winning is expected
    proc = pomsat_solve(walk, "--const", constants, "--prop", prop)
    assert proc.stdout.startswith("answer: winning" if expected else "answer: no-strategy"), proc.stdout + proc.stderr
    if expected:  # the strategy reads in the model's terms
        assert "z=0:" in proc.stdout and "line20" in proc.stdout


def test_names_come_from_the_model(walk: Path) -> None:
    p = load_model(str(walk), prop='"notbad" U "goal"', constants="N=6,RADIUS=2")
    assert set(p.obs_names) == {"z=0", "z=1"}
    assert "x=0&y=0&z=0" in p.state_names
    assert [p.state_names[s] for s, _ in p.initial] == ["x=0&y=0&z=0"]
    # unlabelled commands: named by their line, so one command is one action in every state
    assert set(p.action_names) == {"line20", "line22"}
    assert {p.state_names[s] for s in p.targets} == {"x=6&y=1&z=1"}
    assert {p.state_names[s] for s in p.avoid} == {"x=2&y=1&z=0"}
    maze = load_model(str(EXAMPLES / "maze_2.prism"), targets=["label:goal"])
    assert "o=7" in maze.obs_names and {"east", "west", "north", "south"} <= set(maze.action_names)
    # observable "name" = expression: named by which of them hold
    concise = load_model(str(EXAMPLES / "maze-concise.prism"), prop="F goal")
    at = concise.state_names.index("clk=1&x=0&y=1")
    assert concise.obs_names[concise.obs[at]] == "can_u&!can_r&can_d&!can_l&!obs_goal&!obs_bad"
    assert len(set(concise.obs_names)) == concise.num_obs
    # --prop 'F "goal"' and --target label:goal select the same states
    same = load_model(str(EXAMPLES / "maze_2.prism"), prop='F "goal"')
    assert same.targets == maze.targets and same.state_names == maze.state_names


def cli_error(*args: str) -> str:
    proc = subprocess.run([sys.executable, "-m", "pomsat", "explicit", *args],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr and "DRN" not in proc.stderr and "ERROR (" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pomsat: error: "), proc.stderr
    return lines[0]


def test_errors_point_at_the_users_file(walk: Path, tmp_path: Path) -> None:
    # undefined constants: named, with the option that defines them, at the const line
    line = cli_error(str(walk), "--prop", 'F "goal"')
    assert f"{walk}:4:" in line and "N, RADIUS" in line and "--const" in line
    assert "RADIUS" in cli_error(str(walk), "--const", "N=6", "--prop", 'F "goal"')
    assert "--const" in cli_error(str(walk), "--const", "N=6,R=2", "--prop", 'F "goal"')
    assert "unknown label 'bad'" in cli_error(str(walk), "--const", "N=6,RADIUS=2", "--prop", 'F "bad"')
    assert "--prop" in cli_error(str(walk), "--const", "N=6,RADIUS=2", "--prop", "F (")
    assert "Pmin" in cli_error(str(walk), "--const", "N=6,RADIUS=2", "--prop", 'Pmin=? [F "goal"]')
    assert "either" in cli_error(str(walk), "--const", "N=6,RADIUS=2", "--prop", 'F "goal"', "--target", "label:goal")
    assert "PRISM" in cli_error(str(ROOT / "examples" / "paper-m3.yaml"), "--const", "N=1")
    # states of one observation with different commands enabled: the command's line
    bad = tmp_path / "bad.prism"
    bad.write_text(WALK.replace("[] true -> (y'=1-y);", "[flip] x<3 -> (y'=1-y);"))
    line = cli_error(str(bad), "--const", "N=6,RADIUS=2", "--prop", 'F "goal"')
    assert f"{bad}:22:" in line and "[flip]" in line and "share observation z=0" in line
    # two commands with one label enabled in one state
    twice = tmp_path / "twice.prism"
    twice.write_text(WALK.replace("[] true", "[go] true"))
    line = cli_error(str(twice), "--const", "N=6,RADIUS=2", "--prop", 'F "goal"')
    assert f"{twice}:22:" in line and "lines 20 and 22" in line


def test_library_errors_are_typed(walk: Path) -> None:
    with pytest.raises(ModelError) as exc:
        load_model(str(walk), prop='F "goal"')
    assert exc.value.line == 4
    with pytest.raises(UsageError):
        load_model(str(walk), prop="R=? [F \"goal\"]", constants="N=6,RADIUS=2")
