"""Pictures of a strategy: the controller graph (``--draw``) and the strategy on a grid
(``--draw-grid``), written as DOT, PNG or SVG.

The data comes from the pure modules :mod:`pomsat.compiler.strategy.graph` (the controller and its DOT
text) and :mod:`pomsat.compiler.strategy.gridview` (cells and glyphs); this module writes files. A ``.dot`` file
is the DOT text itself. For ``.png`` / ``.svg`` the controller is laid out by graphviz's ``dot``
when it is installed and works, and by matplotlib otherwise (a circle of memory states, updates as
curved arrows), so no graphviz binary is required. Grid pictures are always matplotlib's.
matplotlib is the optional ``plots`` extra; without it only ``.dot`` can be written.
"""

from __future__ import annotations

import math
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any

from pomsat.compiler.errors import PomsatError, UsageError
from pomsat.compiler.strategy.gridview import DELTA, GridPicture, grid_picture, read_places
from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy.classes import Strategy
from pomsat.compiler.strategy.graph import (EDGE_LEGEND, ControllerGraph, controller_dot,
                                            controller_graph, edge_lines, node_lines)

GRAPH_SUFFIXES = (".dot", ".png", ".svg")
GRID_SUFFIXES = (".png", ".svg")
DOT_TIMEOUT_S = 30
ENGINES = ("auto", "dot", "matplotlib")


def check_path(path: str | Path, option: str, suffixes: tuple[str, ...]) -> Path:
    """``path`` if its suffix is one this option writes (checked before any solving)."""
    out = Path(path)
    if out.suffix.lower() not in suffixes:
        raise UsageError(f"{option} {out}: the file name must end in "
                         f"{', '.join(suffixes[:-1])} or {suffixes[-1]}")
    if not out.parent.is_dir():
        raise UsageError(f"{option} {out}: no such folder {out.parent}")
    return out


def _pyplot() -> Any:
    try:
        import matplotlib  # noqa: PLC0415  (optional: matplotlib, only when a picture is drawn)
    except ImportError:
        raise UsageError("drawing PNG/SVG needs matplotlib (pip install matplotlib; in a clone of pomsat, pip install '.[plots]'), "
                         "or write .dot") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415  (optional: matplotlib, only when a picture is drawn)

    return plt


# ---- the controller graph ------------------------------------------------------------------------

def draw_controller(pomdp: Pomdp, strategy: Strategy, path: Path, engine: str = "auto") -> str:
    """Write the controller graph to ``path`` (.dot/.png/.svg); returns the engine used."""
    graph = controller_graph(pomdp, strategy)
    text = controller_dot(graph)
    suffix = path.suffix.lower()
    if suffix == ".dot":
        _write_text(path, text)
        return "dot-text"
    if engine in ("auto", "dot") and shutil.which("dot"):
        if _render_with_dot(text, path, suffix[1:]):
            return "graphviz"
        if engine == "dot":
            raise PomsatError(f"graphviz dot could not render {path}")
    elif engine == "dot":
        raise UsageError("graphviz's dot is not installed (use the matplotlib engine)")
    _controller_matplotlib(graph, path)
    return "matplotlib"


def _write_text(path: Path, text: str) -> None:
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise UsageError(f"cannot write {path}: {exc.strerror}") from None


def _render_with_dot(text: str, path: Path, fmt: str) -> bool:
    """True if graphviz wrote ``path``; False (nothing raised) if it failed in any way."""
    with tempfile.TemporaryDirectory(prefix="pomsat-draw-") as tmp:
        source = Path(tmp) / "controller.dot"
        source.write_text(text, encoding="utf-8")
        try:
            done = subprocess.run(["dot", f"-T{fmt}", str(source), "-o", str(path)],
                                  capture_output=True, timeout=DOT_TIMEOUT_S)
        except (OSError, subprocess.TimeoutExpired):
            return False
    return done.returncode == 0 and path.is_file() and path.stat().st_size > 0


def _controller_matplotlib(graph: ControllerGraph, path: Path) -> None:
    """Memory states on a circle (data units are inches), updates as curved arrows.

    A self-update is listed inside its node ("stays on: …") instead of a loop.
    """
    plt = _pyplot()

    n = graph.memory
    texts = {}
    for m in range(n):
        lines = node_lines(graph, m)
        if n > 1 and (m, m) in graph.edges:
            lines += ["stays on:"] + ["  " + line for line in edge_lines(graph, (m, m))]
        texts[m] = "\n".join(lines)
    font = 9
    char_w, line_h = font * 0.62 / 72, font * 1.25 / 72  # inches, DejaVu Sans Mono
    sizes = {m: (max(len(line) for line in t.splitlines()) * char_w + 0.25,
                 (t.count("\n") + 1) * line_h + 0.25) for m, t in texts.items()}
    box_w = max(w for w, _ in sizes.values())
    box_h = max(h for _, h in sizes.values())
    labels = {key: "\n".join(edge_lines(graph, key)) for key in graph.edges if key[0] != key[1]}
    label_w = max([_text_width(t, 8) for t in labels.values()] or [0.0])
    radius = 0.0 if n == 1 else max(1.2, (max(box_w, box_h) + label_w + 0.6)
                                    / (2 * math.sin(math.pi / n)))
    centres = [(radius * math.cos(math.pi / 2 - 2 * math.pi * m / n),
                radius * math.sin(math.pi / 2 - 2 * math.pi * m / n)) for m in range(n)]
    half_x = radius + box_w / 2 + label_w + 1.3
    half_y = radius + box_h / 2 + 0.8
    fig, ax = plt.subplots(figsize=(2 * half_x, 2 * half_y))
    ax.set_position((0, 0, 1, 1))
    ax.set_xlim(-half_x, half_x)
    ax.set_ylim(-half_y, half_y)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.text(0, half_y - 0.25, graph.title, ha="center", va="top", fontsize=11)
    ax.text(0, half_y - 0.55, EDGE_LEGEND, ha="center", va="top", fontsize=8, color="#444444")
    for m, (x, y) in enumerate(centres):
        ax.text(x, y, texts[m], ha="center", va="center", fontsize=font, multialignment="left",
                family="DejaVu Sans Mono", zorder=3,
                bbox={"boxstyle": "round,pad=0.4", "facecolor": "#f4f4ff",
                      "edgecolor": "#333366", "lw": 1.8 if m == graph.initial else 0.8})

    def shrink(m: int, dx: float, dy: float) -> float:
        """Points from node ``m``'s centre to its box edge in direction (dx, dy)."""
        w, h = sizes[m]
        norm = math.hypot(dx, dy) or 1.0
        cx, cy = abs(dx) / norm, abs(dy) / norm
        inches = min(w / 2 / cx if cx else math.inf, h / 2 / cy if cy else math.inf)
        return inches * 72 + 5

    x0, y0 = centres[graph.initial]
    w0, h0 = sizes[graph.initial]
    sx, sy = x0 - w0 / 2 - 0.5, y0 + h0 / 2 + 0.3
    ax.annotate("start", xy=(x0, y0), xytext=(sx, sy), fontsize=9, ha="right", va="bottom",
                arrowprops={"arrowstyle": "-|>", "color": "black", "shrinkA": 2,
                            "shrinkB": shrink(graph.initial, x0 - sx, y0 - sy)})
    rad = 0.2
    for (a, b), label in labels.items():
        (xa, ya), (xb, yb) = centres[a], centres[b]
        dx, dy = xb - xa, yb - ya
        ax.annotate("", xy=(xb, yb), xytext=(xa, ya), zorder=2,
                    arrowprops={"arrowstyle": "-|>", "color": "#555555", "lw": 1.2,
                                "mutation_scale": 14, "connectionstyle": f"arc3,rad={rad}",
                                "shrinkA": shrink(a, dx, dy), "shrinkB": shrink(b, dx, dy)})
        # beside the curve's middle, on its bulging side, clear of the curve
        dist = math.hypot(dx, dy) or 1.0
        away = 0.5 * rad * dist + 0.1 + _text_width(label, 8) / 2
        mx, my = (xa + xb) / 2 + away * dy / dist, (ya + yb) / 2 - away * dx / dist
        ax.text(mx, my, label, fontsize=8, ha="center", va="center", color="#222266", zorder=4,
                bbox={"boxstyle": "round,pad=0.2", "facecolor": "white", "edgecolor": "#ccccdd",
                      "alpha": 0.9})
    _save(fig, path, tight=False)


def _text_width(text: str, size: float) -> float:
    """Roughly the width in inches of ``text``'s longest line at ``size`` points."""
    return max(len(line) for line in text.splitlines()) * size * 0.6 / 72


def _save(fig: Any, path: Path, tight: bool = True) -> None:
    import matplotlib.pyplot as plt  # noqa: PLC0415  (optional: matplotlib, only when a picture is drawn)

    try:
        fig.savefig(path, dpi=110, bbox_inches="tight" if tight else None)
    except OSError as exc:
        raise UsageError(f"cannot write {path}: {exc.strerror}") from None
    finally:
        plt.close(fig)


# ---- the strategy on the grid --------------------------------------------------------------------

#: colours for actions, in the model's action order (enough for the grid families' 2-5 actions)
PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
           "#17becf")


def draw_grid(pomdp: Pomdp, strategy: Strategy, path: Path) -> GridPicture:
    """Draw ``strategy`` on the grid of ``pomdp`` (one panel per memory state and context)."""
    picture = grid_picture(pomdp, strategy)
    plt = _pyplot()
    from matplotlib.lines import Line2D  # noqa: PLC0415  (optional: matplotlib, only when a picture is drawn)
    from matplotlib.patches import Patch, Rectangle  # noqa: PLC0415  (optional: matplotlib, only when a picture is drawn)

    panels = picture.panels or []
    ncols = min(len(panels), 3) or 1
    nrows = max(1, math.ceil(len(panels) / ncols))
    height, width = len(picture.rows), len(picture.cols)
    cell_in = max(0.22, min(0.9, 9.0 / max(width, height)))
    fig, axes = plt.subplots(nrows, ncols, squeeze=False, layout="constrained",
                             figsize=(ncols * width * cell_in + 0.6,
                                      nrows * (height * cell_in + 0.4) + 1.0))
    colours = {a: PALETTE[i % len(PALETTE)] for i, a in enumerate(picture.actions)}
    used: set[str] = set()
    for index, ax in enumerate(axes.flat):
        if index >= len(panels):
            ax.axis("off")
            continue
        panel = panels[index]
        _cells(ax, picture, Rectangle)
        for glyph in panel.glyphs:
            x, y = _anchor(glyph.cell, glyph.slot, picture.slots)
            length = 0.42 if glyph.slot is None else 0.3
            for action, compass in glyph.arrows:
                dr, dc = DELTA[compass]
                used.add(action)
                ax.annotate("", xy=(x + dc * length, y + dr * length), xytext=(x, y),
                            arrowprops={"arrowstyle": "-|>", "color": colours[action],
                                        "lw": 1.6, "mutation_scale": 10,
                                        "shrinkA": 0, "shrinkB": 0})
            for number, action in enumerate(glyph.dots):
                used.add(action)
                ax.plot(x + 0.12 * number, y, "o", color=colours[action],
                        markersize=4 + 6 * length)
            if glyph.slot in ("good", "bad"):
                ax.text(x, y + 0.33, glyph.slot, fontsize=6, ha="center", va="center")
        ax.set_title(panel.title, fontsize=10)
        ax.set_xlim(picture.cols.start - 0.5, picture.cols.stop - 0.5)
        ax.set_ylim(picture.rows.stop - 0.5, picture.rows.start - 0.5)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    handles = [Line2D([0], [0], color=colours[a], lw=2, label=a) for a in picture.actions
               if a in used]
    shown = {(r, c) for r in picture.rows for c in picture.cols}
    handles += [Patch(facecolor=face, edgecolor="grey", label=label) for face, label, cells in
                (("#444444", "wall", picture.walls), ("#8fd18f", "target", picture.targets),
                 ("#f28b82", "trap / avoid", picture.traps), ("#cfe3ff", "start", picture.starts))
                if cells & shown]
    if picture.rocks:
        handles.append(Patch(facecolor="white", edgecolor="#8c564b", lw=2, label="rock"))
    if picture.slots == "heading":
        handles.append(Line2D([0], [0], color="white",
                              label="per heading, from its side of the cell: forward along it, "
                                    "a turn toward the new heading"))
    fig.suptitle(picture.title, fontsize=12)
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 5),
               fontsize=8, frameon=False)
    _save(fig, path)
    return picture


def _cells(ax: Any, picture: GridPicture, rectangle: Any) -> None:
    walls = picture.walls
    for r in picture.rows:
        for c in picture.cols:
            cell = (r, c)
            face = ("#444444" if cell in walls else "#8fd18f" if cell in picture.targets
                    else "#f28b82" if cell in picture.traps else "#cfe3ff"
                    if cell in picture.starts else "white")
            ax.add_patch(rectangle((c - 0.5, r - 0.5), 1, 1, facecolor=face,
                                   edgecolor="#bbbbbb", lw=0.4))
            if cell in picture.rocks:
                ax.add_patch(rectangle((c - 0.42, r - 0.42), 0.84, 0.84, facecolor="none",
                                       edgecolor="#8c564b", lw=1.5))


def _anchor(cell: tuple[int, int], slot: str | None, slots: str | None) -> tuple[float, float]:
    """Where a glyph starts in its cell: the centre, the heading's side, or left/right (rock)."""
    r, c = cell
    if slots == "heading" and slot in DELTA:
        dr, dc = DELTA[slot]
        return c + 0.14 * dc, r + 0.14 * dr
    if slot == "good":
        return c - 0.22, float(r)
    if slot == "bad":
        return c + 0.22, float(r)
    return float(c), float(r)


# ---- the command-line options (solve, verify) ----------------------------------------------------

def add_draw_options(p: Any) -> None:
    """``--draw FILE`` and ``--draw-grid FILE`` on a command that ends with a strategy."""
    p.add_argument("--draw", default=None, metavar="FILE.png|.svg|.dot",
                   help="draw the controller: memory states with the actions they play on each "
                        "observation, updates as edges (graphviz's dot if installed, else "
                        "matplotlib; .dot writes the graph text)")
    p.add_argument("--draw-grid", default=None, metavar="FILE.png|.svg",
                   help="draw the strategy on the grid of a grid family (hallway, comb, escape, "
                        "rocksample, corridor): cells, walls, targets, actions as arrows")


def check_draw_args(args: Any, pomdp: Pomdp) -> None:
    """Refuse a drawing this command cannot make (file name, a model without a grid) before
    any solving is done."""
    if getattr(args, "draw", None):
        check_path(args.draw, "--draw", GRAPH_SUFFIXES)
    if getattr(args, "draw_grid", None):
        check_path(args.draw_grid, "--draw-grid", GRID_SUFFIXES)
        if read_places(pomdp) is None:
            raise UsageError(f"--draw-grid: {getattr(args, 'model', pomdp.name)} is not laid out "
                             "on a grid (its state names are not those of hallway, comb, escape, "
                             "rocksample or corridor); --draw draws its controller")


def draw_from_args(args: Any, pomdp: Pomdp, strategy: Strategy | None) -> list[str]:
    """Write the drawings asked for; one message line per file (or why there is none)."""
    asked = [(option, value) for option, value in (("--draw", getattr(args, "draw", None)),
                                                   ("--draw-grid", getattr(args, "draw_grid", None)))
             if value]
    if not asked:
        return []
    if strategy is None:
        return [f"{option}: no strategy to draw, {value} not written" for option, value in asked]
    lines = []
    for option, value in asked:
        if option == "--draw":
            engine = draw_controller(pomdp, strategy, Path(value))
            lines.append(f"controller drawn to {value} ({engine})")
        else:
            picture = draw_grid(pomdp, strategy, Path(value))
            lines.append(f"strategy drawn on the {picture.family} grid to {value} "
                         f"({len(picture.panels)} panels)")
    return lines
