"""The pieces every experiment of the report is written with.

A section (:class:`Section`) holds what one experiment produced: how, tables (:class:`Table`),
figures, findings, its numbers and its rows of the summary table. :class:`Context` is what an
experiment is given. Numbers are written with :func:`fmt`, comparisons with the paper with
:func:`compare`, lines with :func:`fit_line`; figures are made with :func:`figure` and written
with :func:`save_figure` (matplotlib, Agg, chosen here once for the whole report).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hdl.params import HarmonicConfig  # noqa: E402

__all__ = ["DEFAULT", "MAPS", "MOVINGAI", "log", "round_up", "fmt", "compare", "fit_line",
           "Table", "Section", "Context", "figure", "save_figure"]

#: The paper's configuration, the default of every command: its array, cluster, pmax and I
#: are what the report means by "the paper's".
DEFAULT = HarmonicConfig()

MAPS = Path(__file__).resolve().parents[2] / "examples" / "maps"
MOVINGAI = MAPS / "movingai"


def log(msg: str) -> None:
    """Write one progress line to stderr (stdout stays free for the command line)."""
    print(f"[report] {msg}", file=sys.stderr, flush=True)


def round_up(n: int, m: int) -> int:
    """``n`` rounded up to a multiple of ``m``."""
    return -(-int(n) // m) * m


def fmt(v) -> str:
    """One table cell: about three significant digits, "-" for a missing number.

    Parameters
    ----------
    v : object
        ``None`` and NaN give "-", booleans "yes"/"no", lists of integers "RxC".

    Returns
    -------
    str
    """
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating)):
        v = float(v)
        if math.isnan(v):
            return "-"
        if v == 0:
            return "0"
        a = abs(v)
        if a >= 1e6 or a < 1e-3:
            return f"{v:.3g}"
        if a >= 100:
            return f"{v:.0f}"
        if a >= 10:
            return f"{v:.1f}"
        return f"{v:.3g}"
    if isinstance(v, (list, tuple)):
        return "x".join(str(x) for x in v) if all(isinstance(x, (int, np.integer))
                                                   for x in v) else ", ".join(map(str, v))
    return str(v)


def compare(ours: float, paper: float) -> str:
    """Our figure as a ratio of the paper's, with the side: "0.52x the paper's (below)".

    Parameters
    ----------
    ours, paper : float

    Returns
    -------
    str
        "-" when either figure is missing, ours is not finite or the paper's is 0.
    """
    if ours is None or paper is None or not np.isfinite(ours) or paper == 0:
        return "-"
    r = ours / paper
    side = "above" if r > 1.0 + 1e-9 else "below" if r < 1.0 - 1e-9 else "equal to"
    return f"{r:.2f}x the paper's ({side})"


def fit_line(x, y) -> dict:
    """Least squares ``y = slope * x + intercept``.

    Parameters
    ----------
    x, y : sequence of float

    Returns
    -------
    dict
        ``slope``, ``intercept``, ``r2`` (NaN when fewer than two distinct ``x``) and ``n``.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(x) < 2 or np.ptp(x) == 0:
        return {"slope": float("nan"), "intercept": float("nan"), "r2": float("nan"), "n": len(x)}
    slope, intercept = np.polyfit(x, y, 1)
    pred = slope * x + intercept
    ss_res = float(((y - pred) ** 2).sum())
    ss_tot = float(((y - y.mean()) ** 2).sum())
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0
    return {"slope": float(slope), "intercept": float(intercept), "r2": r2, "n": len(x)}


@dataclass
class Table:
    """A table of a section: a caption, the column headers and rows of raw values.

    ``key`` names the table for a reader of the code; the JSON keeps caption, headers, rows.
    """

    caption: str
    headers: list
    rows: list
    key: str = ""

    def markdown(self) -> str:
        """The table in Markdown, caption in italics above it, cells through :func:`fmt`."""
        lines = [f"*{self.caption}*", "",
                 "| " + " | ".join(self.headers) + " |",
                 "|" + "---|" * len(self.headers)]
        for row in self.rows:
            lines.append("| " + " | ".join(fmt(v) for v in row) + " |")
        return "\n".join(lines)

    def as_json(self) -> dict:
        """Caption, headers and the raw rows (numbers unformatted)."""
        return {"caption": self.caption, "headers": self.headers, "rows": self.rows}


@dataclass
class Section:
    """What one experiment produced; ``key`` is its name in ``--only`` and in the JSON."""

    key: str
    title: str
    how: list = field(default_factory=list)       # paragraphs: how it was produced
    tables: list = field(default_factory=list)
    figures: list = field(default_factory=list)   # (file name, caption)
    findings: list = field(default_factory=list)  # paragraphs: what it shows
    data: dict = field(default_factory=dict)
    claims: list = field(default_factory=list)    # rows of the summary table
    seconds: float = 0.0


@dataclass
class Context:
    """What an experiment is given: where to write, how large to run, and the one figure
    an experiment passes on to a later one.

    Attributes
    ----------
    out : Path
        Output folder of the report.
    quick : bool
        Tiny sizes (a pipeline check).
    fastest_fitting : list of dict, optional
        Set by the blocks experiment (:func:`sim.report.blocks.fastest_fitting`), read by the
        speed experiment: per map, the fastest configuration that fits the block RAMs with its
        plain-Jacobi baseline. ``None`` when the blocks experiment did not run.
    """

    out: Path
    quick: bool
    fastest_fitting: list | None = None

    def fig(self, name: str) -> Path:
        """Path of the figure file ``name`` in the output folder."""
        return self.out / name


def figure(*args, **kwargs):
    """A new matplotlib figure and its axes (``plt.subplots`` on the Agg backend)."""
    return plt.subplots(*args, **kwargs)


def save_figure(fig, path: Path) -> None:
    """Write ``fig`` as a PNG at 100 dpi and free it (a report makes many figures)."""
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
