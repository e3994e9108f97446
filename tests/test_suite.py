"""Suite files: parsing, error messages naming file/line/key, deterministic expansion, Task round-trip."""

from __future__ import annotations

import json
import re
import textwrap
from pathlib import Path

import pytest

from pomsat.compiler.errors import UsageError
from pomsat.runners.experiments.suite import Task, expand, load_suite

REPO = Path(__file__).resolve().parent.parent
M1 = REPO / "examples" / "paper-m1.yaml"


def write_suite(folder: Path, text: str, name: str = "s.yaml") -> Path:
    path = folder / name
    path.write_text(textwrap.dedent(text))
    return path


BASE = f"""\
name: t
instances:
  - {M1}
configurations:
  - {{name: a, solver: kissat}}
"""


def test_shipped_suites_expand_to_the_promised_sizes() -> None:
    smoke = load_suite(REPO / "suites" / "smoke.yaml")
    tiny = load_suite(REPO / "suites" / "tiny200.yaml")
    assert len(expand(smoke)) == 3 * 2 * 2
    assert {c["solver"] for c in smoke.configurations} == {"kissat", "minisat"}
    assert {c["encoding"] for c in smoke.configurations} == {"layered", "paper"}
    assert len(expand(tiny)) >= 200
    for inst in (*smoke.instances, *tiny.instances):
        assert Path(inst.source).is_file(), inst


def test_expansion_is_deterministic_unique_and_filename_safe() -> None:
    suite_path = REPO / "suites" / "tiny200.yaml"
    first = expand(load_suite(suite_path))
    second = expand(load_suite(suite_path))
    assert [t.as_dict() for t in first] == [t.as_dict() for t in second]
    ids = [t.id for t in first]
    assert len(set(ids)) == len(ids)
    assert all(re.fullmatch(r"[A-Za-z0-9._-]+", i) for i in ids)
    # order: instance, then configuration, then repetition
    suite = load_suite(suite_path)
    n_conf, reps = len(suite.configurations), suite.repetitions
    assert ids[0] == f"{suite.instances[0].name}__{suite.configurations[0]['name']}__r1"
    assert ids[1] == f"{suite.instances[0].name}__{suite.configurations[0]['name']}__r2"
    assert ids[reps] == f"{suite.instances[0].name}__{suite.configurations[1]['name']}__r1"
    assert ids[n_conf * reps].startswith(suite.instances[1].name + "__")
    for t in first:
        assert t.instance_name == t.id.split("__")[0] and t.config_name == t.config["name"]


def test_task_round_trips_through_json() -> None:
    suite = load_suite(REPO / "suites" / "tiny200.yaml")
    for task in expand(suite)[::17]:
        back = Task.from_dict(json.loads(json.dumps(task.as_dict())))
        assert back == task
        assert back.as_dict() == task.as_dict()
    with pytest.raises(UsageError, match="lacks"):
        Task.from_dict({"id": "x"})


def test_expected_per_configuration_and_targets(tmp_path: Path) -> None:
    path = write_suite(tmp_path, f"""\
        instances:
          - model: {M1}
            target: states:G
            avoid: [obs:x, obs:y]
            expected: {{"*": no-strategy, b: winning}}
        configurations:
          - {{name: a}}
          - {{name: b, memory: 2}}
          - {{name: ex, explicit: true}}
        limits: {{time_s: 5, mem_mb: 100}}
        repetitions: 2
        """)
    suite = load_suite(path)
    assert suite.name == "s"  # default: the file's stem
    tasks = expand(suite)
    assert len(tasks) == 6
    by_conf = {t.config["name"]: t for t in tasks}
    assert by_conf["a"].expected == "no-strategy" and by_conf["b"].expected == "winning"
    assert by_conf["ex"].expected == "no-strategy"
    assert by_conf["a"].targets == ("states:G",) and by_conf["a"].avoid == ("obs:x", "obs:y")
    assert by_conf["b"].config["strategy"] == "fsc" and by_conf["b"].config["memory"] == 2
    assert by_conf["a"].config["strategy"] == "memoryless" and by_conf["a"].config["k"] == "auto"
    assert by_conf["ex"].config == {"name": "ex", "explicit": True, "order": 2}  # its place in the suite
    assert tasks[0].limits.time_s == 5 and tasks[0].limits.mem_mb == 100


def test_globs_resolve_relative_to_the_suite_then_the_repo(tmp_path: Path) -> None:
    (tmp_path / "pyproject.toml").write_text("")
    for folder in ("models/x", "models/y"):
        (tmp_path / folder).mkdir(parents=True)
        (tmp_path / folder / "m.yaml").write_text(M1.read_text())
    (tmp_path / "models" / "solo.yaml").write_text(M1.read_text())
    (tmp_path / "suites").mkdir()
    path = write_suite(tmp_path / "suites", """\
        instances:
          - models/*/m.yaml
          - models/solo.yaml
          - escape:3
        configurations: [{name: a}]
        """)
    suite = load_suite(path)
    names = [i.name for i in suite.instances]
    # the same stem in two folders: the folder makes the names unique; a family spec keeps its form
    assert names == ["x-m", "y-m", "solo", "escape-3"]
    assert suite.instances[2].source == str((tmp_path / "models" / "solo.yaml").resolve())
    assert suite.instances[3].source == "escape:3"


@pytest.mark.parametrize("change, where, message", [
    ("bogus: 1\n", "bogus", "unknown key"),
    ("repetitions: 0\n", "repetitions", "whole number"),
    ("limits: {time_s: -1}\n", "limits.time_s", "positive"),
    ("limits: {cpu: 3}\n", "limits.cpu", "unknown key"),
    ("configurations:\n  - {name: a, encoding: fancy}\n", "configurations[0].encoding", "unknown encoding"),
    ("configurations:\n  - {name: a, colour: red}\n", "configurations[0].colour", "unknown key"),
    ("configurations:\n  - {name: a, memory: two}\n", "configurations[0].memory", "whole number"),
    ("configurations:\n  - {name: a, strategy: memoryless, memory: 3}\n", "configurations[0]", "memoryless"),
    ("configurations:\n  - {name: a, controller: paper}\n", "configurations[0]", "controller paper needs strategy fsc"),
    ("configurations:\n  - {name: a, deterministic: maybe}\n", "configurations[0].deterministic", "true or false"),
    ("configurations:\n  - {name: a, solver: nosuchsat}\n", "configurations[0].solver", "unknown solver"),
    ("configurations:\n  - {name: a}\n  - {name: a}\n", "configurations[1].name", "duplicate"),
    ("configurations:\n  - {name: a__b}\n", "configurations[0].name", "file-name-safe"),
    ("configurations:\n  - {name: e, explicit: true, solver: kissat}\n", "configurations[0].solver", "explicit"),
    ("configurations: []\n", "configurations", "non-empty"),
    ("instances:\n  - nosuchfile.yaml\n", "instances[0]", "no such file"),
    ("instances:\n  - nothing/*.yaml\n", "instances[0]", "matches no file"),
    (f"instances:\n  - {{model: {M1}, expected: maybe}}\n", "instances[0].expected", "unknown answer"),
    (f"instances:\n  - {{model: {M1}, expected: {{zz: winning}}}}\n", "instances[0].expected.zz", "no configuration"),
    (f"instances:\n  - {{model: {M1}, targets: x}}\n", "instances[0].targets", "unknown key"),
    (f"instances:\n  - {M1}\n  - {M1}\n", "instances[1]", "also the name"),
])
def test_errors_name_the_file_line_and_key(tmp_path: Path, change: str, where: str, message: str) -> None:
    top = change.split(":", 1)[0]
    kept = "".join(block for block in re.split(r"(?m)^(?=\S)", BASE) if block and not block.startswith(top + ":"))
    path = write_suite(tmp_path, kept + change)
    with pytest.raises(UsageError) as err:
        load_suite(path)
    text = str(err.value)
    assert text.startswith(f"{path}:"), text
    assert re.match(rf"{re.escape(str(path))}:\d+: ", text), text  # the line is known
    assert f" {where}: " in text, text
    assert message in text, text


def test_unreadable_or_malformed_files(tmp_path: Path) -> None:
    with pytest.raises(UsageError, match="cannot read"):
        load_suite(tmp_path / "missing.yaml")
    bad = write_suite(tmp_path, "instances: [a\n", "bad.yaml")
    with pytest.raises(UsageError, match=r"bad\.yaml:\d+: not valid YAML"):
        load_suite(bad)
    listing = write_suite(tmp_path, "- a\n- b\n", "list.yaml")
    with pytest.raises(UsageError, match="mapping"):
        load_suite(listing)
    missing = write_suite(tmp_path, "configurations: [{name: a}]\n", "noinst.yaml")
    with pytest.raises(UsageError, match="instances: missing"):
        load_suite(missing)


def test_configuration_takes_k_from_instance_params(tmp_path: Path) -> None:
    """The paper chose k per instance: `k: $k` in a configuration binds `params: {k: N}`."""
    suite_file = tmp_path / "s.yaml"
    suite_file.write_text(
        "name: perk\n"
        "instances:\n"
        "  - {model: 'corridor:5', params: {k: 7}}\n"
        "  - {model: 'corridor:50', params: {k: 70}}\n"
        "configurations:\n"
        "  - {name: fixed, encoding: layered, k: 3}\n"
        "  - {name: per-instance, encoding: paper, k: $k}\n"
    )
    tasks = {t.id: t for t in expand(load_suite(suite_file))}
    assert tasks["corridor-5__per-instance__r1"].config["k"] == 7
    assert tasks["corridor-50__per-instance__r1"].config["k"] == 70
    assert tasks["corridor-50__fixed__r1"].config["k"] == 3
    suite_file.write_text(suite_file.read_text().replace("params: {k: 70}", "params: {}"))
    with pytest.raises(UsageError, match="params.k"):
        expand(load_suite(suite_file))


def test_configuration_only_runs_on_matching_instances(tmp_path: Path) -> None:
    suite_file = tmp_path / "s.yaml"
    suite_file.write_text(
        "name: only\n"
        "instances: ['corridor:5', 'escape:3']\n"
        "configurations:\n"
        "  - {name: everywhere}\n"
        "  - {name: corridors, only: [corridor-*]}\n"
    )
    ids = sorted(t.id for t in expand(load_suite(suite_file)))
    assert ids == ["corridor-5__corridors__r1", "corridor-5__everywhere__r1", "escape-3__everywhere__r1"]
    suite_file.write_text(suite_file.read_text().replace("[corridor-*]", "[]"))
    with pytest.raises(UsageError, match="only"):
        load_suite(suite_file)
