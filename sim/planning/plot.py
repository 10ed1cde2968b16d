"""Pictures of potentials and trajectories (the paper's Fig. 1)."""

from __future__ import annotations

from pathlib import Path as FsPath

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["plot_potential"]


def plot_potential(log2_values: np.ndarray, obstacle: np.ndarray, goal: np.ndarray, paths,
                   out: str | FsPath, *, title: str = "", precision: int | None = None,
                   offset: tuple[int, int] = (0, 0), marks=()) -> None:
    """Write a PNG of the potential in log scale with trajectories on top.

    Parameters
    ----------
    log2_values : ndarray of float
        ``log2(v / 2**p)`` per cell (``-inf`` for 0).
    obstacle, goal : ndarray of bool
    paths : iterable of :class:`sim.planning.trajectory.Path`
    out : path of the PNG
    offset : (int, int)
        Map cell of the arrays' cell ``(0, 0)``: the axes show the map's cells, so a cropped
        potential is drawn where it lies in the map.
    marks : iterable of (label, colour, cells)
        Cells ``(x, y)`` of the arrays to mark with a square (e.g. obstacles a robot found).
    """
    rows, cols = obstacle.shape
    ox, oy = offset
    shown = np.where(obstacle | ~np.isfinite(log2_values), np.nan, log2_values)
    finite = shown[np.isfinite(shown)]
    vmin = float(finite.min()) if finite.size else -1.0
    # About 8 inches on the long side, whatever the map's size.
    side = 8.0 / max(rows, cols)
    fig, ax = plt.subplots(figsize=(max(3.0, cols * side) + 1.6, max(3.0, rows * side) + 0.8),
                           dpi=110)
    cmap = plt.get_cmap("viridis").with_extremes(bad="#202020")
    im = ax.imshow(shown, cmap=cmap, vmin=vmin, vmax=0.0, interpolation="nearest",
                   extent=(ox, ox + cols, oy + rows, oy))
    cb = fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    cb.set_label("log2 potential" + (f" (p = {precision})" if precision else ""))
    gy, gx = np.nonzero(goal)
    for path in paths:
        pts = np.asarray(path.points, dtype=float)
        colour = "#ff5050" if path.reached else "#ffffff"
        ax.plot(pts[:, 0] + ox, pts[:, 1] + oy, "-", color=colour, lw=1.2, alpha=0.9)
        ax.plot(pts[0, 0] + ox, pts[0, 1] + oy, "o", color=colour, ms=3)
    ax.plot(gx + 0.5 + ox, gy + 0.5 + oy, "*", color="#ffd700", ms=12, mec="black", mew=0.6,
            ls="none", label="goal")
    for label, colour, cells in marks:
        cells = np.asarray(list(cells), dtype=float).reshape(-1, 2)
        if len(cells):
            ax.plot(cells[:, 0] + 0.5 + ox, cells[:, 1] + 0.5 + oy, "s", color=colour,
                    ms=4, mec="black", mew=0.4, ls="none", label=label)
    ax.set_xlim(ox, ox + cols)
    ax.set_ylim(oy + rows, oy)
    ax.set_xlabel("x (column)")
    ax.set_ylabel("y (row)")
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
