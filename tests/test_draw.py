"""Pictures of strategies: the controller graph's DOT text (checked by graphviz itself when it is
installed), PNG/SVG through ``pomsat solve --draw`` with and without graphviz, and the strategy on
the grid of the grid families (the layout read back from the model, the glyphs, and the pixels of
the PNG)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from fractions import Fraction
from pathlib import Path

import pytest

from pomsat.compiler.families import generate_spec, hallway
from pomsat.compiler.load import load_model
from pomsat.compiler.formats.native import from_dict
from pomsat.compiler.strategy.classes import Strategy, StrategyClass
from pomsat.compiler.strategy.graph import controller_dot, controller_graph
from pomsat.compiler.strategy.gridview import grid_picture
from pomsat.compiler.strategy.verify import verify

REPO = Path(__file__).resolve().parent.parent
M3 = REPO / "examples" / "paper-m3.yaml"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
needs_dot = pytest.mark.skipif(shutil.which("dot") is None, reason="graphviz's dot not installed")


def pomsat(*args: str, env: dict[str, str] | None = None, cwd: Path = REPO) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pomsat", *args], capture_output=True, text=True,
                          timeout=300, cwd=cwd, env=env)


def m3_two_memory(p):
    """m0 plays b (to U), switches to m1 on U's observation; m1 plays a at s0 (M3's winner)."""
    a, b = p.action_names.index("a"), p.action_names.index("b")
    z = {name: p.obs_names.index(name) for name in p.obs_names}
    actions = {(0, z["o0"]): frozenset({b}), (1, z["o0"]): frozenset({a}),
               (1, z["o1"]): frozenset({b}), (1, z["o2"]): frozenset({b})}
    update = {(0, z["o2"], b): frozenset({1})}
    for zz in z.values():
        for act in (a, b):
            update[(1, zz, act)] = frozenset({1})
    return Strategy(StrategyClass("fsc", 2, "obs", False), actions, update)


def test_controller_graph_of_m3() -> None:
    p = load_model(str(M3))
    strategy = m3_two_memory(p)
    assert verify(p, strategy).ok
    graph = controller_graph(p, strategy)
    assert graph.tables == {0: [("o0", ["b"])], 1: [("o0", ["a"]), ("o1", ["b"]), ("o2", ["b"])]}
    assert graph.edges == {(0, 1): [("o2", "b")],
                           (1, 1): [("o0", "b"), ("o1", "a"), ("o2", "b"), ("goal", "b")]}
    dot = controller_dot(graph)
    assert 'm0 [label="m0 (initial)\\lo0 → b\\l"];' in dot
    assert 'm0 -> m1 [label="o2 / b\\l"];' in dot
    assert "start -> m0;" in dot


def tricky_model():
    """One observation and one action whose names hold quotes, backslashes, braces, newlines."""
    return from_dict({
        "name": 'bad"name\n}', "states": ["s", "t", "g"], "actions": ['go "x"\n}', "b\\"],
        "initial": "s", "targets": ["g"],
        "observations": {"s": 'o"1\n} digraph {', "t": "o2", "g": "goal"},
        "transitions": {"s": {'go "x"\n}': {"t": Fraction(1, 2), "g": Fraction(1, 2)},
                              "b\\": {"s": 1}},
                        "t": {'go "x"\n}': {"g": 1}, "b\\": {"t": 1}}}})


def two_memory_for(p):
    go = p.action_names.index('go "x"\n}')
    actions = {(m, z): frozenset({go}) for m in range(2) for z in range(p.num_obs)}
    update = {(m, z, a): frozenset({1 - m}) for m in range(2) for z in range(p.num_obs)
              for a in range(p.num_actions)}
    return Strategy(StrategyClass("fsc", 2, "obs", False), actions, update)


def test_names_cannot_break_the_dot_text() -> None:
    p = tricky_model()
    dot = controller_dot(controller_graph(p, two_memory_for(p)))
    # one statement a line, nothing of the names outside a quoted string
    assert dot.count("\n") == len(dot.splitlines())
    assert all(line.startswith(("digraph", "  ", "}")) for line in dot.splitlines()), dot
    assert dot.rstrip().endswith("}") and dot.count("digraph") == 1 + dot.count("} digraph {")


@needs_dot
def test_graphviz_reads_the_dot_text_back() -> None:
    p = tricky_model()
    graph = controller_graph(p, two_memory_for(p))
    done = subprocess.run(["dot", "-Tjson"], input=controller_dot(graph), capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    names = sorted(o["name"] for o in data["objects"])
    assert names == ["m0", "m1", "start"]
    labels = {o["name"]: o["label"] for o in data["objects"]}
    # the name as one_line writes it (a backslash and an n), in DOT's escaping: one label line
    assert 'o"1\\\\n} digraph { → go "x"\\\\n}\\l' in labels["m0"], labels["m0"]
    assert len(data["edges"]) == 1 + len(graph.edges)


def test_solve_draws_dot_png_and_svg(tmp_path: Path) -> None:
    done = pomsat("solve", str(M3), "--memory", "2", "-q", "--draw", str(tmp_path / "c.dot"))
    assert done.returncode == 0, done.stderr
    text = (tmp_path / "c.dot").read_text()
    assert text.startswith("digraph controller {") and "m1 [label=" in text
    assert f"controller drawn to {tmp_path / 'c.dot'}" in done.stderr
    for suffix in (".png", ".svg"):
        out = tmp_path / f"c{suffix}"
        done = pomsat("solve", str(M3), "--memory", "2", "-q", "--draw", str(out))
        assert done.returncode == 0, done.stderr
        engine = "graphviz" if shutil.which("dot") else "matplotlib"
        assert f"({engine})" in done.stderr
        check_picture(out)


def check_picture(path: Path) -> None:
    data = path.read_bytes()
    if path.suffix == ".png":
        assert data.startswith(PNG_MAGIC) and len(data) > 2000
    else:
        root = ET.fromstring(data)
        assert root.tag.endswith("svg")


def test_without_graphviz_matplotlib_draws(tmp_path: Path) -> None:
    """PATH without dot: the same command draws with matplotlib (no graphviz needed)."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for tool in ("kissat",):  # the solver, if it comes from PATH at all
        if shutil.which(tool):
            (bin_dir / tool).symlink_to(shutil.which(tool))
    env = dict(os.environ, PATH=str(bin_dir))
    for suffix in (".png", ".svg"):
        out = tmp_path / f"c{suffix}"
        done = pomsat("solve", str(M3), "--memory", "2", "-q", "--draw", str(out), env=env)
        assert done.returncode == 0, done.stderr
        assert "(matplotlib)" in done.stderr
        check_picture(out)
    svg = (tmp_path / "c.svg").read_text()
    assert "m0 (initial)" in svg or "initial" in svg  # text kept as text in the SVG


def test_matplotlib_controller_png_has_every_node_and_label(tmp_path: Path) -> None:
    from pomsat.runners.report.draw import draw_controller

    p = tricky_model()
    out = tmp_path / "c.svg"
    assert draw_controller(p, two_memory_for(p), out, engine="matplotlib") == "matplotlib"
    svg = out.read_text()
    for text in ("m0 (initial)", "m1", "start", "o2 / go"):
        assert text in svg, text


def test_bad_drawing_requests_are_one_line_usage_errors(tmp_path: Path) -> None:
    for args, fragment in (
            (["--draw", str(tmp_path / "x.pdf")], "must end in .dot, .png or .svg"),
            (["--draw", str(tmp_path / "nowhere" / "x.png")], "no such folder"),
            (["--draw-grid", str(tmp_path / "x.dot")], "must end in .png or .svg"),
            (["--draw-grid", str(tmp_path / "x.png")], "is not laid out on a grid")):
        done = pomsat("solve", str(M3), "-q", *args)
        assert done.returncode == 2, (args, done.stderr)
        assert done.stderr.count("\n") == 1 and fragment in done.stderr, done.stderr
    assert list(tmp_path.iterdir()) == []


def test_no_strategy_no_picture(tmp_path: Path) -> None:
    out = tmp_path / "c.png"
    done = pomsat("solve", "corridor:C5", "--encoding", "rank", "-q", "--draw", str(out))
    assert done.returncode == 0 and "no-strategy" in done.stdout
    assert "no strategy to draw" in done.stderr and not out.exists()


def test_verify_draws_a_strategy_file(tmp_path: Path) -> None:
    strategy_file = tmp_path / "s.yaml"
    assert pomsat("solve", "escape:3", "--k", "2", "-q", "--strategy-out",
                  str(strategy_file)).returncode == 0
    done = pomsat("verify", "escape:3", str(strategy_file), "--draw", str(tmp_path / "c.dot"),
                  "--draw-grid", str(tmp_path / "g.png"))
    assert done.returncode == 0, done.stderr
    assert "strategy drawn on the escape grid" in done.stderr
    check_picture(tmp_path / "g.png")


# ---- the grid ------------------------------------------------------------------------------------

def test_hallway_follower_on_the_grid() -> None:
    p = generate_spec("hallway", "HW1")
    picture = grid_picture(p, hallway.follower(p))
    lay = hallway.layout(hallway.PRESETS["HW1"])
    assert picture.family == "hallway" and picture.slots == "heading"
    assert picture.targets == {lay.goal}
    assert picture.starts == set(lay.start)
    assert picture.free == set(lay.free)
    assert picture.traps <= set(lay.traps) and picture.traps  # the traps next to the route
    assert [panel.title for panel in picture.panels] == ["m0", "m1"]
    m0 = {(g.cell, g.slot): g for g in picture.panels[0].glyphs}
    for cell in lay.start:  # facing south at the start: m0 goes forward, i.e. south
        assert m0[(cell, "S")].arrows == (("forward", "S"),)
    m1 = {(g.cell, g.slot): g for g in picture.panels[1].glyphs}
    assert all(g.arrows[0][0] == "turn-left" for g in m1.values())
    assert all(g.arrows == (("turn-left", "E"),) for (c, h), g in m1.items() if h == "S")
    # the drawing shows the stairs, not the whole hall (the hall is never visited)
    assert len(picture.cols) < 15 and lay.goal[0] in picture.rows


def test_escape_pictures_one_panel_per_agent_observation() -> None:
    from test_families import border_strategy

    p = generate_spec("escape", "Escape3")
    picture = grid_picture(p, border_strategy(p))
    assert picture.family == "escape" and not picture.traps and not picture.targets
    titles = [panel.title for panel in picture.panels]
    assert "m0, agent-none" in titles and all(t.startswith("m0, agent-") for t in titles)
    assert picture.free == {(r, c) for r in range(3) for c in range(3)}
    assert all(not g.dots for panel in picture.panels for g in panel.glyphs)


def test_corridor_ends_and_rocksample_rocks() -> None:
    p = generate_spec("corridor", "C5")
    east = frozenset({p.action_names.index("east")})
    picture = grid_picture(p, Strategy(StrategyClass(), {(0, p.obs_names.index("corridor")): east}))
    assert picture.targets == {(0, 5), (1, -1)} and picture.traps == {(0, -1), (1, 5)}
    r = generate_spec("rocksample", "RS4")
    everything = frozenset(range(r.num_actions))
    rover = Strategy(StrategyClass(), {(0, z): everything for z in range(r.num_obs)})
    pic = grid_picture(r, rover)
    from pomsat.compiler.families.rocksample import ROCK_CELLS

    assert pic.rocks == set(ROCK_CELLS[:4])
    slots = {g.slot for g in pic.panels[0].glyphs if g.cell in pic.rocks}
    assert slots == {"good", "bad"}
    assert all(g.dots == ("sample",) for g in pic.panels[0].glyphs)


def colours_in(path: Path) -> set[tuple[int, int, int]]:
    import matplotlib.image

    image = matplotlib.image.imread(str(path))
    rgb = (image[..., :3] * 255).round().astype(int).reshape(-1, 3)
    return {tuple(int(v) for v in row) for row in rgb[:: max(1, len(rgb) // 200000)]}


def test_grid_png_through_the_cli(tmp_path: Path) -> None:
    out = tmp_path / "hw.png"
    strategy_file = tmp_path / "follower.yaml"
    p = generate_spec("hallway", "HW1")
    import yaml

    strategy_file.write_text(yaml.safe_dump(hallway.follower(p).to_named(p), sort_keys=False))
    done = pomsat("verify", "hallway:HW1", str(strategy_file), "--draw-grid", str(out))
    assert done.returncode == 0, done.stderr
    assert "hallway grid" in done.stderr and "(2 panels)" in done.stderr
    check_picture(out)
    seen = colours_in(out)
    from pomsat.runners.report.draw import PALETTE

    def hexrgb(h: str) -> tuple[int, int, int]:
        return tuple(int(h[i:i + 2], 16) for i in (1, 3, 5))  # type: ignore[return-value]

    near = lambda c, want: max(abs(a - b) for a, b in zip(c, want)) <= 3  # noqa: E731
    for colour in ("#8fd18f", "#f28b82", "#444444", PALETTE[0], PALETTE[1]):  # target, trap,
        assert any(near(c, hexrgb(colour)) for c in seen), colour  # wall, forward, turn-left
