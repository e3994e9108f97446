"""The report's PNG plots (matplotlib, Agg backend: no display needed).

Kept apart from :mod:`pomsat.runners.report.summary` because matplotlib is an optional extra: importing this
module fails without it, and the report then renders its tables alone.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after choosing the backend)

from pomsat.runners.report.summary import RESOLUTION_S, TIME_LABEL

if TYPE_CHECKING:
    from pomsat.runners.report.summary import Comparison, Table

_FLOOR_S = RESOLUTION_S  # log axes: times below the report's resolution are drawn at it

#: 20 colours (tab20, dark shades first) × 10 markers × 4 line styles: no two of the first 40
#: configurations look alike, and the first 20 differ in colour alone
_COLOURS = [matplotlib.colormaps["tab20"](i) for i in (*range(0, 20, 2), *range(1, 20, 2))]
_MARKERS = ["o", "s", "^", "D", "v", "P", "X", "<", ">", "*"]
_LINES = ["-", "--", "-.", ":"]


def style(i: int) -> dict[str, object]:
    """The line style of the i-th configuration (colour, marker, dash), distinct for i < 40."""
    return {"color": _COLOURS[i % len(_COLOURS)], "marker": _MARKERS[i % len(_MARKERS)],
            "linestyle": _LINES[(i // len(_MARKERS)) % len(_LINES)]}


def cactus(table: "Table", path: Path, limit_s: float | None) -> Path:
    """Instances solved (x) against the time each needed (y, sorted), one line per configuration.

    One measure for every configuration, the explicit algorithm included: the whole task's time.
    """
    n = len(table.configs)
    fig, ax = plt.subplots(figsize=(8 if n <= 8 else 10, 5))
    most = 0
    for i, conf in enumerate(table.configs):
        times = sorted(max(c.time_s or 0.0, _FLOOR_S) for (_, k), c in table.cells.items()
                       if k == conf and c.solved)
        most = max(most, len(times))
        ax.plot(range(1, len(times) + 1), times, markersize=4, linewidth=1.2,
                label=f"{conf} ({len(times)})", drawstyle="steps-post", **style(i))
    if limit_s:
        ax.axhline(limit_s, color="grey", linestyle=":", linewidth=1, label=f"time limit {limit_s:g} s")
    ax.set_yscale("log")
    ax.set_xlabel("instances solved (answer decided, not wrong)")
    ax.set_ylabel(f"{TIME_LABEL}, s\n(median over repetitions; floor {_FLOOR_S:g} s)", fontsize=9)
    ax.set_xlim(0, max(most, 1) + 0.5)
    ax.grid(True, which="both", alpha=0.3)
    if n > 8:  # many configurations: the legend beside the plot, in columns
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), ncol=1 + n // 16)
    else:
        ax.legend(fontsize=8)
    ax.set_title("cactus plot: instances solved within a time")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def scatter(comp: "Comparison", path: Path, limit_s: float | None) -> Path:
    """Per instance: baseline time (x) against best time (y), whole-task times floored at the
    report's resolution; unsolved at the limit; wrong or contradicted answers in red."""
    solved = [t for _, a, b, _ in comp.points for t in (a, b) if t is not None]
    top = limit_s or (max(solved) * 2 if solved else 1.0)
    top = max(top, _FLOOR_S * 10)

    def at(t: float | None) -> float:
        return top if t is None else min(max(t, _FLOOR_S), top)

    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    ok = [(at(a), at(b)) for _, a, b, wrong in comp.points if not wrong]
    bad = [(at(a), at(b)) for _, a, b, wrong in comp.points if wrong]
    if ok:
        ax.scatter(*zip(*ok), s=18, color="tab:blue", label="instances")
    if bad:
        ax.scatter(*zip(*bad), s=40, color="red", marker="x", label="wrong or contradicted answer")
    ax.plot([_FLOOR_S, top], [_FLOOR_S, top], color="grey", linestyle="--", linewidth=1)
    ax.axvline(top, color="grey", linestyle=":", linewidth=1)
    ax.axhline(top, color="grey", linestyle=":", linewidth=1)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(_FLOOR_S / 1.5, top * 1.5)
    ax.set_ylim(_FLOOR_S / 1.5, top * 1.5)
    ax.set_xlabel(f"{comp.baseline}: whole-task time (s)")
    ax.set_ylabel(f"{comp.best}: whole-task time (s)")
    speed = ("" if comp.median_speedup is None else
             f"\nmedian speed-up {comp.median_speedup:.2f}x on the {comp.both - comp.disagree} both decided alike")
    ax.set_title(f"{comp.best} against {comp.baseline}{speed}\n(unsolved at the "
                 + (f"time limit, {top:g} s" if limit_s else "top") + f"; times floored at {_FLOOR_S:g} s)",
                 fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    if ok or bad:
        ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
