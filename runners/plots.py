"""The report's PNG plots (matplotlib, Agg backend: no display needed).

Kept apart from :mod:`runners.report` because matplotlib is an optional extra: importing this
module fails without it, and the report then renders its tables alone.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after choosing the backend)

if TYPE_CHECKING:
    from pomsat.runners.report import Comparison, Table

_FLOOR_S = 1e-3  # log axes: times below a millisecond are drawn at a millisecond


def cactus(table: "Table", path: Path, limit_s: float | None) -> Path:
    """Instances solved (x) against the time each needed (y, sorted), one line per configuration."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    most = 0
    for conf in table.configs:
        times = sorted(max(c.time_s or 0.0, _FLOOR_S) for (i, k), c in table.cells.items()
                       if k == conf and c.solved)
        most = max(most, len(times))
        ax.plot(range(1, len(times) + 1), times, marker="o", markersize=3, linewidth=1.2,
                label=f"{conf} ({len(times)})", drawstyle="steps-post")
    if limit_s:
        ax.axhline(limit_s, color="grey", linestyle=":", linewidth=1, label=f"time limit {limit_s:g} s")
    ax.set_yscale("log")
    ax.set_xlabel("instances solved")
    ax.set_ylabel("time (s, median over repetitions)")
    ax.set_xlim(0, max(most, 1) + 0.5)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("cactus plot: instances solved within a time")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def scatter(comp: "Comparison", path: Path, limit_s: float | None) -> Path:
    """Per instance: baseline time (x) against best time (y); unsolved at the limit; wrong in red."""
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
        ax.scatter(*zip(*bad), s=40, color="red", marker="x", label="wrong answer")
    ax.plot([_FLOOR_S, top], [_FLOOR_S, top], color="grey", linestyle="--", linewidth=1)
    ax.axvline(top, color="grey", linestyle=":", linewidth=1)
    ax.axhline(top, color="grey", linestyle=":", linewidth=1)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(_FLOOR_S / 1.5, top * 1.5)
    ax.set_ylim(_FLOOR_S / 1.5, top * 1.5)
    ax.set_xlabel(f"{comp.baseline} time (s)")
    ax.set_ylabel(f"{comp.best} time (s)")
    ax.set_title(f"{comp.best} against {comp.baseline}\n(unsolved at the "
                 + (f"time limit, {top:g} s)" if limit_s else "top)"), fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    if ok or bad:
        ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
