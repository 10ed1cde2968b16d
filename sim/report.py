"""The experiments of the paper, rerun: ``python -m sim.report --out DIR [--quick]``.

Runs every experiment of ``docs/report.md`` with the golden model (``sim/golden/model.py``) and its
cycle model (``hdl/params.py``), and writes

- ``DIR/report.md``: one section per experiment, each saying how it was produced (maps,
  seeds, parameters), with tables and PNG figures, and a summary that compares our numbers
  with the paper's own figures (``SPEC.md`` section 5), as ratios;
- ``DIR/report.json``: every number of the report;
- ``DIR/*.png``: the figures (matplotlib, Agg).

Every number is computed in the run; only the paper's reference figures are typed in
(:data:`PAPER`). ``--quick`` runs tiny sizes of every experiment (a pipeline check for CI, not a
result). Progress lines go to stderr: which experiment, and how long it took.

:func:`cycle_model_table` returns the cycle model's counts for a configuration and a map,
broken down by kind, so that the cycle counts of the simulated hardware can be compared with
them later.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy import ndimage, sparse  # noqa: E402
from scipy.sparse import linalg as splinalg  # noqa: E402

from hdl.params import (CLOCK_MHZ, MIN_PRECISION, RAM_DEPTH, HarmonicConfig,  # noqa: E402
                        arithmetic_schedule)
from sim import golden
from sim.golden import bignum
from sim.maps import generators  # noqa: E402
from sim.maps import load_map, read_scen  # noqa: E402

__all__ = ["main", "cycle_model_table", "min_bits", "bfs_distance", "PAPER", "EXPERIMENTS"]

ROOT = Path(__file__).resolve().parents[1]
MAPS = ROOT / "examples" / "maps"
MOVINGAI = MAPS / "movingai"
CLUSTER = (3, 6)

#: The paper's own figures (SPEC.md section 5): the only numbers of the report typed in.
PAPER = {
    "cycles_per_iteration": "p + 2",
    "clock_mhz": 150,
    "software_us_per_iteration_72x66": 200.0,   # Pentium 4, 2 GHz
    "speed_factor_p128": 200.0,                 # "up to 200x"
    "speed_factor_max": 800.0,                  # "up to 800x"
    "speed_factor_maze19008": 540.0,            # 19008 nodes, 4 blocks, p = 255, I = 6
    "iterations_maze19008": 20000,              # "about 20000 iterations"
    "software_seconds_maze19008": 4.0,          # "some 4 seconds on a PC"
    "blocks_increasing_gain": (2.0, 4.0),       # "divides the computation time by 2 to 4"
    "increasing_precision_gain": 2.0,           # "about 2x when very large precisions"
    "corridor_bits_per_cell": math.log2(1.0 / (2.0 - math.sqrt(3.0))),  # O(L); 1.9 per cell
}


# =============================================================================================
# Helpers
# =============================================================================================
def _log(msg: str) -> None:
    print(f"[report] {msg}", file=sys.stderr, flush=True)


def _round_up(n: int, m: int) -> int:
    return -(-int(n) // m) * m


def one_block_config(shape, pmax: int, schedule=None, iters: int = 6) -> HarmonicConfig:
    """One block covering ``shape`` (rounded up to whole 3x6 clusters)."""
    array = (_round_up(shape[0], CLUSTER[0]), _round_up(shape[1], CLUSTER[1]))
    return HarmonicConfig(array=array, cluster=CLUSTER, blocks=(1, 1), pmax=pmax,
                          schedule=schedule, iters=iters,
                          hardware=pmax + 1 <= RAM_DEPTH)


def blocked_config(shape, array, pmax: int, schedule=None, iters: int = 6) -> HarmonicConfig:
    """Blocks of ``array`` covering ``shape``; ``hardware=False`` when the RAM is too small."""
    blocks = (-(-shape[0] // array[0]), -(-shape[1] // array[1]))
    fits = blocks[0] * blocks[1] * (pmax + 1) <= RAM_DEPTH
    return HarmonicConfig(array=tuple(array), cluster=CLUSTER, blocks=blocks, pmax=pmax,
                          schedule=schedule, iters=iters, hardware=fits)


def bfs_distance(free: np.ndarray, goals) -> np.ndarray:
    """4-connected BFS distance of every free cell to the nearest goal (-1 if unreachable)."""
    free = np.asarray(free, dtype=bool)
    rows, cols = free.shape
    dist = np.full(free.shape, -1, dtype=np.int64)
    q = deque()
    for x, y in goals:
        dist[y, x] = 0
        q.append((y, x))
    while q:
        y, x = q.popleft()
        d = dist[y, x] + 1
        for ny, nx in ((y - 1, x), (y + 1, x), (y, x - 1), (y, x + 1)):
            if 0 <= ny < rows and 0 <= nx < cols and free[ny, nx] and dist[ny, nx] < 0:
                dist[ny, nx] = d
                q.append((ny, nx))
    return dist


def goal_distance(free, goals) -> int:
    """L: BFS distance from the goals to the farthest reachable free cell."""
    return int(bfs_distance(free, goals).max())


def central_goal(free: np.ndarray, fx: float = 0.5, fy: float = 0.5) -> tuple[int, int]:
    """Free cell of the largest 4-connected component nearest to ``(fx, fy)`` of the map."""
    labels, n = ndimage.label(free)
    if n == 0:
        raise ValueError("map has no free cell")
    sizes = ndimage.sum(np.ones_like(labels), labels, index=np.arange(1, n + 1))
    big = labels == (1 + int(np.argmax(sizes)))
    ys, xs = np.nonzero(big)
    rows, cols = free.shape
    i = int(np.argmin((xs + 0.5 - fx * cols) ** 2 + (ys + 0.5 - fy * rows) ** 2))
    return int(xs[i]), int(ys[i])


def first_free(free: np.ndarray) -> tuple[int, int]:
    """The first free cell in raster order (a maze's top-left corner cell)."""
    ys, xs = np.nonzero(free)
    return int(xs[0]), int(ys[0])


def run_golden(config: HarmonicConfig, free, goals):
    """Golden-model run; returns (problem, result, seconds)."""
    problem = golden.prepare(free, goals, config)
    t0 = time.perf_counter()
    result = golden.GoldenModel(config, problem).run()
    return problem, result, time.perf_counter() - t0


def min_bits(free, goals, *, start: int = 16, limit: int = 4096, iters: int = 64):
    """Smallest single-level precision with status ``complete`` (bisection).

    Doubles ``p`` from ``start`` until a run is complete, then bisects between the last
    incomplete and the first complete precision. Every probe is a golden-model run of one
    block with the schedule ``(p,)``. Completeness is not proved to be monotone in ``p``; the
    answer is a precision that is complete while ``p - 1`` is not.

    Returns
    -------
    dict
        ``bits`` (None if still incomplete at ``limit``), ``probes``, ``iterations`` and
        ``cycles`` of the complete run at ``bits``.
    """
    shape = np.asarray(free).shape
    cache: dict[int, golden.Result] = {}

    def probe(p: int) -> bool:
        if p not in cache:
            cfg = one_block_config(shape, p, (p,), iters)
            cache[p] = run_golden(cfg, free, goals)[1]
        return cache[p].status == "complete"

    lo, hi = MIN_PRECISION - 1, max(MIN_PRECISION, start)
    while not probe(hi):
        lo = hi
        if hi >= limit:
            return {"bits": None, "probes": len(cache), "iterations": None, "cycles": None}
        hi = min(limit, hi * 2)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if probe(mid):
            hi = mid
        else:
            lo = mid
    r = cache[hi]
    return {"bits": hi, "probes": len(cache), "iterations": r.block_iterations,
            "cycles": r.cycles}


def cycle_model_table(config: HarmonicConfig, free=None, goals=None, *, problem=None) -> dict:
    """The cycle model's counts for ``config`` on a map, broken down by kind.

    Runs the golden model (which adds up exactly the cycles of ``docs/architecture.md``,
    "Cycle model") and splits the total into the clear pass, level changes, sweep ends, block
    entries and iteration cycles per precision. The parts add up to ``cycles``, the number the
    simulated hardware must count; this function computes no simulated number itself.

    Parameters
    ----------
    config : HarmonicConfig
    free : ndarray of bool, optional
        Passable cells of the map (with ``goals``), unless ``problem`` is given.
    goals : list of (x, y), optional
    problem : golden.Problem, optional

    Returns
    -------
    dict
        ``cycles``, ``status``, ``precision``, ``sweeps``, ``block_iterations``, ``visits``,
        ``parts`` (cycles by kind) and ``per_precision`` (block iterations and cycles at each
        precision), plus ``seconds_at_clock`` (at ``CLOCK_MHZ``).
    """
    if problem is None:
        problem = golden.prepare(free, goals, config)
    per_p: dict[int, dict] = {}
    visits = [0]

    def on_visit(model, block, iterations, changed):
        visits[0] += 1
        d = per_p.setdefault(model.precision, {"block_iterations": 0, "visits": 0,
                                               "by_length": {}})
        d["block_iterations"] += iterations
        d["visits"] += 1
        d["by_length"][iterations] = d["by_length"].get(iterations, 0) + 1

    model = golden.GoldenModel(config, problem, on_visit=on_visit)
    r = model.run()
    c = config
    it_cycles = sum(d["block_iterations"] * c.iteration_cycles(p) for p, d in per_p.items())
    visit_total = sum(_visit_cycles(c, p, n) * k for p, d in per_p.items()
                      for n, k in d["by_length"].items())
    parts = {
        "clear pass": c.clear_cycles(),
        "level starts": c.LEVEL_CYCLES * len(per_p),
        "sweep ends": c.SWEEP_END_CYCLES * r.sweeps,
        "block visit overhead (enter, decide)": visit_total - it_cycles,
        "iterations (p + 2 each)": it_cycles,
        "events": c.event_cycles() * r.events_applied,
    }
    other = r.cycles - sum(parts.values())
    if other:
        # The cycle model grew a kind this breakdown does not know: say so, do not hide it.
        parts["other (not broken down)"] = other
        _log(f"cycle_model_table: {other} cycles not broken down (cycle model changed?)")
    return {
        "config": c.describe(), "status": r.status, "precision": r.precision,
        "sweeps": r.sweeps, "block_iterations": r.block_iterations, "visits": visits[0],
        "cycles": r.cycles, "parts": parts,
        "per_precision": {int(p): {"block_iterations": d["block_iterations"],
                                   "visits": d["visits"],
                                   "iteration_cycles": d["block_iterations"]
                                   * c.iteration_cycles(p)}
                          for p, d in sorted(per_p.items())},
        "seconds_at_clock": r.cycles / (CLOCK_MHZ * 1e6),
    }


def _visit_cycles(c: HarmonicConfig, p: int, iterations: int) -> int:
    """Cycles of one block visit of ``iterations`` iterations, as the cycle model counts."""
    if hasattr(c, "visit_cycles"):
        return c.visit_cycles(p, iterations)
    return c.BLOCK_ENTER_CYCLES + iterations * c.iteration_cycles(p)


def _fit_line(x, y) -> dict:
    """Least squares y = slope * x + intercept, with R^2."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(x) < 2 or np.ptp(x) == 0:
        return {"slope": float("nan"), "intercept": float("nan"), "r2": float("nan"), "n": len(x)}
    slope, intercept = np.polyfit(x, y, 1)
    pred = slope * x + intercept
    ss_res = float(((y - pred) ** 2).sum())
    ss_tot = float(((y - y.mean()) ** 2).sum())
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0
    return {"slope": float(slope), "intercept": float(intercept), "r2": r2, "n": len(x)}


def _median_time(fn, repeat: int, min_time: float = 0.0) -> float:
    fn()
    times = []
    t_start = time.perf_counter()
    while len(times) < repeat or time.perf_counter() - t_start < min_time:
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _float_step_fn(const: np.ndarray, sat: np.ndarray):
    """A numpy float64 Jacobi iteration on the grid (outside = 0): the software baseline."""
    cval = np.where(sat, 1.0, 0.0)
    free = ~const
    state = {"v": cval.copy()}
    pad = np.zeros((const.shape[0] + 2, const.shape[1] + 2))

    def step():
        pad[1:-1, 1:-1] = state["v"]
        new = 0.25 * (pad[:-2, 1:-1] + pad[2:, 1:-1] + pad[1:-1, 2:] + pad[1:-1, :-2])
        state["v"] = np.where(free, new, cval)
        return state["v"]
    return step


def _fmt(v) -> str:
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


def _compare(ours: float, paper: float) -> str:
    """'0.52x the paper's (below)'-style comparison."""
    if ours is None or paper is None or not np.isfinite(ours) or paper == 0:
        return "-"
    r = ours / paper
    side = "above" if r > 1.0 + 1e-9 else "below" if r < 1.0 - 1e-9 else "equal to"
    return f"{r:.2f}x the paper's ({side})"


@dataclass
class Table:
    caption: str
    headers: list
    rows: list
    key: str = ""

    def markdown(self) -> str:
        lines = [f"*{self.caption}*", "",
                 "| " + " | ".join(self.headers) + " |",
                 "|" + "---|" * len(self.headers)]
        for row in self.rows:
            lines.append("| " + " | ".join(_fmt(v) for v in row) + " |")
        return "\n".join(lines)

    def as_json(self) -> dict:
        return {"caption": self.caption, "headers": self.headers, "rows": self.rows}


@dataclass
class Section:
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
    out: Path
    quick: bool
    results: dict = field(default_factory=dict)   # key -> Section, for later experiments

    def fig(self, name: str) -> Path:
        return self.out / name


def _savefig(fig, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


# =============================================================================================
# 1. Iterations to converge vs nodes
# =============================================================================================
def _jacobi_eigenvalue(const: np.ndarray) -> float:
    """Largest eigenvalue of the Jacobi iteration matrix on the free nodes (symmetric)."""
    fy, fx = np.nonzero(~const)
    n = len(fy)
    if n == 0:
        return 0.0
    idx = -np.ones(const.shape, dtype=np.int64)
    idx[fy, fx] = np.arange(n)
    r, c = [], []
    for dy, dx in ((0, 1), (1, 0)):
        ny, nx = fy + dy, fx + dx
        ok = (ny < const.shape[0]) & (nx < const.shape[1])
        j = np.full(n, -1)
        j[ok] = idx[ny[ok], nx[ok]]
        m = j >= 0
        r.append(np.arange(n)[m])
        c.append(j[m])
    r, c = np.concatenate(r), np.concatenate(c)
    A = sparse.csr_matrix((np.full(2 * len(r), 0.25), (np.concatenate([r, c]),
                                                       np.concatenate([c, r]))), shape=(n, n))
    if n < 3:
        return float(np.linalg.eigvalsh(A.toarray()).max())
    return float(splinalg.eigsh(A, k=1, which="LA", tol=1e-10, return_eigenvectors=False,
                                maxiter=100000)[0])


def _linear_word(r2: float) -> str:
    return "linear" if r2 >= 0.95 else "roughly linear" if r2 >= 0.8 else "not linear"


def exp_iterations(ctx: Context) -> Section:
    p = 64
    if ctx.quick:
        room_sizes, rand_sizes, maze_cells = (6, 10, 14), (8, 12, 16), (3, 5, 7)
    else:
        room_sizes = (8, 16, 24, 32, 48, 64, 80, 96)
        rand_sizes = (10, 20, 30, 40, 60, 80, 100)
        maze_cells = (4, 8, 12, 16, 24, 32, 40, 48)
    seed = 1
    families = []
    for n in room_sizes:
        g = generators.empty_room(n + 2, n + 2)
        families.append(("empty room", f"{n}x{n}", g.free, central_goal(g.free)))
    for density, label in ((0.05, "random 5 %"), (0.2, "random 20 %")):
        for n in rand_sizes:
            g = generators.random_obstacles(n, n, density, seed=seed)
            families.append((label, f"{n}x{n}", g.free, central_goal(g.free)))
    for k in maze_cells:
        g = generators.perfect_maze(k, k, corridor=1, wall=1, seed=seed)
        families.append(("perfect maze", f"{g.rows}x{g.cols}", g.free, central_goal(g.free)))
    rows, data = [], []
    for fam, size, free, goal in families:
        cfg = one_block_config(free.shape, p, (p,))
        prob = golden.prepare(free, [goal], cfg)
        t0 = time.perf_counter()
        v, it = golden.jacobi(prob.const, prob.sat, p)
        dt = time.perf_counter() - t0
        nodes = prob.n_free
        nonzero = int((np.any(v != 0, axis=0) & ~prob.const).sum())
        stuck = int(golden.stuck_mask(v, prob.const, p).sum())
        L = goal_distance(~prob.const | prob.sat, [goal])
        lam = _jacobi_eigenvalue(prob.const)
        rec = {"family": fam, "size": size, "nodes": nodes, "L": L, "iterations": it,
               "nonzero_share": nonzero / max(1, nodes), "stuck": stuck, "seconds": dt,
               "goal": list(goal), "lambda_max": lam, "inv_one_minus_lambda": 1 / (1 - lam)}
        data.append(rec)
        rows.append([fam, size, nodes, L, 1 / (1 - lam), it, it * (1 - lam),
                     rec["nonzero_share"], stuck])
    fams = list(dict.fromkeys(r["family"] for r in data))
    fits = {}
    for fam in fams:
        d = [r for r in data if r["family"] == fam]
        it = [r["iterations"] for r in d]
        fits[fam] = {"vs_nodes": _fit_line([r["nodes"] for r in d], it),
                     "vs_L2": _fit_line([r["L"] ** 2 for r in d], it),
                     "vs_inv_gap": _fit_line([r["inv_one_minus_lambda"] for r in d], it)}
    fit_rows = [[fam, f["vs_nodes"]["slope"], f["vs_nodes"]["intercept"], f["vs_nodes"]["r2"],
                 f["vs_L2"]["r2"], f["vs_inv_gap"]["slope"], f["vs_inv_gap"]["r2"],
                 f["vs_nodes"]["n"]] for fam, f in fits.items()]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for k, fam in enumerate(fams):
        f = fits[fam]
        d = [r for r in data if r["family"] == fam]
        x = np.array([r["nodes"] for r in d])
        y = np.array([r["iterations"] for r in d])
        col = f"C{k}"
        ax[0].plot(x, y, "o", color=col, label=f"{fam} (R^2 = {f['vs_nodes']['r2']:.3f})")
        xs = np.linspace(0, x.max(), 50)
        ax[0].plot(xs, f["vs_nodes"]["slope"] * xs + f["vs_nodes"]["intercept"], "-",
                   color=col, lw=0.8)
        ax[1].plot([r["inv_one_minus_lambda"] for r in d], y, "o", color=col, label=fam)
    ax[0].set_xlabel("free nodes")
    ax[0].set_ylabel(f"Jacobi iterations to the fixed point (p = {p})")
    ax[0].legend(fontsize=8)
    ax[0].set_title("iterations vs nodes, least-squares lines per family", fontsize=9)
    ax[1].set_xscale("log")
    ax[1].set_yscale("log")
    ax[1].set_xlabel("1 / (1 - lambda_max) of the Jacobi matrix")
    ax[1].set_ylabel("iterations")
    ax[1].set_title("iterations vs 1/(1 - lambda_max) (log-log)", fontsize=9)
    ax[1].legend(fontsize=8)
    _savefig(fig, ctx.fig("iterations_vs_nodes.png"))

    s = Section("iterations", "1. Iterations to converge vs number of nodes")
    s.how = [
        f"Plain Jacobi (`sim.golden.jacobi`, exact integers) at the fixed precision p = {p}, "
        "from all-zero free nodes until an iteration changes nothing (the count includes that "
        "last, unchanged iteration). One goal: the free cell of the largest component nearest "
        "the map centre. Maps: `sim.maps.generators.empty_room(n+2, n+2)` (n x n interior), "
        f"`random_obstacles(n, n, density, seed={seed})` with density 0.05 and 0.2 "
        "(unreachable cells loaded as obstacles), `perfect_maze(k, k, corridor=1, wall=1, "
        f"seed={seed})`. Nodes = free nodes connected to the goal (goal excluded). L = BFS "
        "distance from the goal to the farthest free cell. lambda_max = largest eigenvalue of "
        "the Jacobi matrix on the free nodes (scipy `eigsh`), i.e. the contraction rate "
        "(section 2). 'nonzero' = share of free nodes whose fixed-point value is not 0 at this "
        "precision; 'stuck' = stuck nodes of the fixed point at this precision."]
    s.tables = [
        Table(f"Iterations to the fixed point at p = {p}",
              ["family", "map", "nodes", "L", "1/(1 - lambda_max)", "iterations",
               "iterations * (1 - lambda_max)", "nonzero share", "stuck"], rows, "iterations"),
        Table("Least-squares fits per family: iterations = slope * nodes + intercept; R^2 of "
              "the lines against L^2 and against 1/(1 - lambda_max)",
              ["family", "slope (iterations per node)", "intercept", "R^2 vs nodes",
               "R^2 vs L^2", "slope vs 1/(1 - lambda_max)", "R^2 vs 1/(1 - lambda_max)",
               "maps"], fit_rows, "fits"),
    ]
    s.figures = [("iterations_vs_nodes.png",
                  "Iterations to the fixed point vs free nodes (left) and vs the inverse "
                  "spectral gap 1/(1 - lambda_max) (right).")]
    parts = [f"{fam}: {_linear_word(fits[fam]['vs_nodes']['r2'])} in the number of nodes "
             f"(R^2 {fits[fam]['vs_nodes']['r2']:.3f}, {fits[fam]['vs_nodes']['slope']:.3g} "
             "iterations per node)" for fam in fams]
    maze_nz = min(r["nonzero_share"] for r in data if r["family"] == "perfect maze")
    non_maze = [r for r in data if r["family"] != "perfect maze" and r["nonzero_share"] == 1]
    gap_fit = _fit_line([r["inv_one_minus_lambda"] for r in non_maze],
                        [r["iterations"] for r in non_maze])
    s.findings = [
        "; ".join(parts) + ".",
        f"What the iteration count follows is the contraction rate: over all maps whose fixed "
        f"point is non-zero everywhere (mazes excluded), iterations = "
        f"{gap_fit['slope']:.1f} / (1 - lambda_max) {gap_fit['intercept']:+.0f} with R^2 "
        f"{gap_fit['r2']:.3f} (about p ln 2 / (1 - lambda) = {p * math.log(2):.1f} / "
        "(1 - lambda), the paper's estimate of k). 1/(1 - lambda) grows like the square of the "
        "largest open extent, so it is proportional to the number of nodes in an open square "
        "room (the paper's claim holds there), but obstacles scattered over the map keep "
        "lambda away from 1: "
        + "; ".join(f"{fam}: 1/(1 - lambda) {min(r['inv_one_minus_lambda'] for r in d):.1f} "
                    f"to {max(r['inv_one_minus_lambda'] for r in d):.1f} while the nodes go "
                    f"from {min(r['nodes'] for r in d)} to {max(r['nodes'] for r in d)}"
                    for fam in fams if fam.startswith("random")
                    for d in [[r for r in data if r["family"] == fam]]) + ".",
        f"Perfect mazes with 1-wide corridors at p = {p}: the potential decays by about 1.9 "
        f"bits per corridor cell, so only the part within about "
        f"{p / PAPER['corridor_bits_per_cell']:.0f} cells of the goal holds non-zero values "
        f"(nonzero share down to {maze_nz:.3f}; the rest is stuck at 0) and only that part has "
        "to converge: the count stays flat. Their growth would be in path length, at a precision "
        "that grows with it (section 3)."]
    s.data = {"precision": p, "maps": data, "fits": fits, "fit_vs_inv_gap_all": gap_fit}
    s.claims = [["iterations to converge", "linear in the number of nodes",
                 "; ".join(f"{fam}: R^2 {fits[fam]['vs_nodes']['r2']:.3f}" for fam in fams)
                 + f"; all non-maze maps vs 1/(1 - lambda): R^2 {gap_fit['r2']:.3f}",
                 "holds for open rooms only"
                 if fits["empty room"]["vs_nodes"]["r2"] >= 0.95 else "-"]]
    return s


# =============================================================================================
# 2. Contraction coefficient
# =============================================================================================
def _room_with_wall_goal(n: int, m: int):
    """n x m free interior, walls around, the goal in the middle of the top wall."""
    free = np.zeros((n + 2, m + 2), dtype=bool)
    free[1:-1, 1:-1] = True
    goal = ((m + 1) // 2, 0)
    free[0, goal[0]] = True
    return free, goal


def _measure_rate(n: int, m: int, hi: float = 1e-3, lo: float = 1e-11):
    free, (gx, gy) = _room_with_wall_goal(n, m)
    const = ~free
    const[gy, gx] = True
    sat = np.zeros_like(free)
    sat[gy, gx] = True
    idx = -np.ones(free.shape, dtype=np.int64)
    fy, fx = np.nonzero(~const)
    idx[fy, fx] = np.arange(len(fy))
    # Fixed point: (I - A) x = b on the free nodes (sparse direct solve).
    rws, cls, b = [], [], np.zeros(len(fy))
    for dy, dx in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        ny, nx = fy + dy, fx + dx
        ok = (ny >= 0) & (ny < free.shape[0]) & (nx >= 0) & (nx < free.shape[1])
        ny, nx, src = ny[ok], nx[ok], np.nonzero(ok)[0]
        j = idx[ny, nx]
        inner = j >= 0
        rws.append(src[inner])
        cls.append(j[inner])
        b[src[~inner]] += 0.25 * sat[ny[~inner], nx[~inner]]
    r = np.concatenate(rws)
    c = np.concatenate(cls)
    A = sparse.csr_matrix((np.full(len(r), 0.25), (r, c)), shape=(len(fy), len(fy)))
    x_star = splinalg.spsolve((sparse.identity(len(fy), format="csc") - A.tocsc()), b)
    star = np.zeros(free.shape)
    star[fy, fx] = x_star
    star[gy, gx] = 1.0
    step = _float_step_fn(const, sat)
    e0 = float(np.abs(star[~const]).max())
    errs, k = [], 0
    lam = 0.5 * (math.cos(math.pi / (n + 1)) + math.cos(math.pi / (m + 1)))
    max_it = int(60 / (1 - lam)) + 1000
    while k < max_it:
        v = step()
        k += 1
        e = float(np.abs(v - star)[~const].max())
        errs.append(e)
        if e < lo * e0:
            break
    errs = np.array(errs)
    ks = np.arange(1, len(errs) + 1)
    win = (errs <= hi * e0) & (errs >= lo * e0)
    fit = _fit_line(ks[win], np.log(errs[win]))
    rate = math.exp(fit["slope"])
    tail = errs[win]
    two_step = math.sqrt(tail[-1] / tail[-3]) if len(tail) >= 3 else float("nan")
    return {"N": n, "M": m, "rate_slope": rate, "rate_two_step": two_step,
            "gamma_paper": 1 - (math.pi ** 2 / 4) * (1 / n ** 2 + 1 / m ** 2),
            "lambda_exact": lam, "iterations_in_window": int(win.sum()),
            "iterations": int(len(errs))}


def exp_contraction(ctx: Context) -> Section:
    sizes = ((6, 6), (10, 10), (8, 24)) if ctx.quick else \
        ((8, 8), (16, 16), (32, 32), (48, 48), (64, 64), (96, 96), (16, 64), (32, 96), (8, 128))
    data = [_measure_rate(n, m) for n, m in sizes]
    rows = []
    for d in data:
        d["ratio_to_paper"] = (1 - d["rate_slope"]) / (1 - d["gamma_paper"])
        d["ratio_to_exact"] = (1 - d["rate_slope"]) / (1 - d["lambda_exact"])
        rows.append([f"{d['N']}x{d['M']}", d["rate_slope"], d["rate_two_step"], d["gamma_paper"],
                     d["lambda_exact"], 1 - d["rate_slope"], 1 - d["gamma_paper"],
                     d["ratio_to_paper"], d["ratio_to_exact"]])
    fig, ax = plt.subplots(figsize=(6.2, 4.4))
    x = np.array([1 - d["gamma_paper"] for d in data])
    ax.loglog(x, [1 - d["rate_slope"] for d in data], "o", label="measured 1 - rate (float64)")
    ax.loglog(x, [1 - d["lambda_exact"] for d in data], "x", label="1 - (cos(pi/(N+1)) + "
              "cos(pi/(M+1)))/2")
    xs = np.geomspace(x.min() / 1.5, x.max() * 1.5, 20)
    ax.loglog(xs, xs, "k-", lw=0.8, label="1 - gamma (paper's formula)")
    for d, xi in zip(data, x):
        ax.annotate(f"{d['N']}x{d['M']}", (xi, 1 - d["rate_slope"]), fontsize=7,
                    xytext=(4, -8), textcoords="offset points")
    ax.set_xlabel("1 - gamma,  gamma = 1 - (pi^2/4)(1/N^2 + 1/M^2)")
    ax.set_ylabel("1 - measured convergence rate")
    ax.legend(fontsize=8)
    ax.set_title("contraction: measured vs the paper's gamma", fontsize=9)
    _savefig(fig, ctx.fig("contraction.png"))
    s = Section("contraction", "2. Contraction coefficient")
    s.how = [
        "N x M empty rooms (free interior of N rows and M columns, walls around) with the goal "
        "in the middle of the top wall, so the free nodes are exactly the N x M interior. "
        "The fixed point H* is solved directly (scipy sparse LU). Jacobi in float64 runs from "
        "zero; the error is e_k = max |H_k - H*| over the free nodes. The rate is exp(slope) of "
        "a least-squares line through log e_k over the asymptotic window "
        "1e-11 <= e_k / e_0 <= 1e-3; 'two-step' is sqrt(e_{k+2} / e_k) at the end of the window."]
    s.tables = [Table("Measured convergence rate vs the paper's gamma",
                      ["N x M", "rate (slope)", "rate (two-step)", "gamma (paper)",
                       "exact eigenvalue", "1 - rate", "1 - gamma", "(1 - rate)/(1 - gamma)",
                       "(1 - rate)/(1 - eigenvalue)"], rows, "contraction")]
    s.figures = [("contraction.png", "1 - measured rate against 1 - gamma; the line is "
                  "equality with the paper's formula.")]
    big = max(data, key=lambda d: d["N"] * d["M"])
    ratios = [d["ratio_to_paper"] for d in data]
    s.findings = [
        f"The measured rate matches the largest eigenvalue of the Jacobi matrix, "
        f"(cos(pi/(N+1)) + cos(pi/(M+1)))/2, to within a factor "
        f"{max(abs(d['ratio_to_exact'] - 1) for d in data) + 1:.4f} on 1 - rate. The paper's gamma "
        f"uses N and M where the exact value has N+1 and M+1, so 1 - rate is below "
        f"1 - gamma (ratio {min(ratios):.3f} to {max(ratios):.3f}, the smallest rooms furthest "
        f"off); for the {big['N']}x{big['M']} room the ratio is {big['ratio_to_paper']:.3f}."]
    s.data = {"rooms": data}
    s.claims = [["contraction coefficient", "gamma ~ 1 - (pi^2/4)(1/N^2 + 1/M^2)",
                 f"(1 - measured)/(1 - gamma) = {min(ratios):.3f} .. {max(ratios):.3f} "
                 f"({big['N']}x{big['M']}: {big['ratio_to_paper']:.3f})",
                 _compare(big["ratio_to_paper"], 1.0)]]
    return s


# =============================================================================================
# 3. Precision needed
# =============================================================================================
def corridor_bits_per_cell(width: int) -> float:
    """Decay of the potential per cell along a corridor of ``width``, in bits.

    The slowest mode across a corridor of width w is ``sin(pi j / (w + 1))``; along the
    corridor it decays as ``exp(-a x)`` with ``cosh(a) = 2 - cos(pi / (w + 1))``. For w = 1 this
    is ``log2(1 / (2 - sqrt(3))) = 1.90`` bits per cell (the paper's O(L)).
    """
    a = math.acosh(2.0 - math.cos(math.pi / (width + 1)))
    return a / math.log(2.0)


#: Bundled maps too large for the precision bisection (the 512 x 512 scale-test map).
_SCALE_TEST_CELLS = 100_000


def _bundled_maps():
    """(name, free, goal) of the bundled MovingAI and ROS maps (goal of the last scenario),
    the scale-test map excepted."""
    out = []
    for path in sorted(MOVINGAI.glob("*.map")):
        grid = load_map(path)
        if grid.rows * grid.cols > _SCALE_TEST_CELLS:
            continue
        scen = [s for s in (MOVINGAI / f"{path.name}.scen", MOVINGAI / f"{path.stem}-random-1.scen")
                if s.exists()]
        if scen:
            goal = read_scen(scen[0])[-1].goal
        else:
            goal = central_goal(grid.free)
        out.append((path.stem, grid.free, goal))
    ros = MAPS / "ros" / "lse_arena.yaml"
    if ros.exists():
        grid = load_map(ros)
        out.append(("lse_arena (ROS)", grid.free, central_goal(grid.free)))
    return out


def exp_precision(ctx: Context) -> Section:
    q = ctx.quick
    cases = []
    lengths = (8, 16, 24) if q else (8, 16, 24, 32, 48, 64, 96, 128, 160)
    for w in (1, 2, 3):
        lens = lengths if w == 1 else (lengths if q else lengths[:-1])
        for L in lens:
            g = generators.corridor(L, width=w)
            cases.append((f"corridor w={w}", f"{w}x{L}", g.free, g.goals[0]))
    room_sizes = (8, 12) if q else (8, 16, 32, 48, 64, 96)
    for n in room_sizes:
        g = generators.empty_room(n + 2, n + 2)
        cases.append(("empty room", f"{n}x{n}", g.free, first_free(g.free)))
    rooms_sizes = (12, 20) if q else (16, 32, 48, 64, 96)
    for n in rooms_sizes:
        g = generators.rooms(n, n, 7, door=2, seed=1)
        cases.append(("rooms (7, doors 2)", f"{n}x{n}", g.free, central_goal(g.free)))
    rand_sizes = (10, 16) if q else (16, 32, 48, 64, 96, 128)
    for density, label in ((0.05, "random 5 %"), (0.2, "random 20 %")):
        for n in rand_sizes:
            g = generators.random_obstacles(n, n, density, seed=1)
            cases.append((label, f"{n}x{n}", g.free, central_goal(g.free, 0.0, 0.0)))
    for k in ((2, 3) if q else (3, 4, 6, 8, 12, 16)):
        g = generators.perfect_maze(k, k, corridor=1, wall=1, seed=1)
        cases.append(("perfect maze (1-wide)", f"{g.rows}x{g.cols}", g.free, first_free(g.free)))
    if q:
        g = load_map(MOVINGAI / "empty-8-8.map")
        cases.append(("MovingAI/ROS", "empty-8-8", g.free, (0, 0)))
    else:
        for name, free, goal in _bundled_maps():
            cases.append(("MovingAI/ROS", name, free, goal))
    data, rows = [], []
    for fam, name, free, goal in cases:
        cfg = one_block_config(free.shape, 64, (64,))
        prob = golden.prepare(free, [goal], cfg)
        reach = ~prob.const[: free.shape[0], : free.shape[1]] | prob.sat[: free.shape[0],
                                                                          : free.shape[1]]
        L = goal_distance(reach, [goal])
        t0 = time.perf_counter()
        mb = min_bits(reach, [goal], start=max(16, _round_up(int(1.2 * L), 8))
                      if fam.startswith("corridor w=1") else 16)
        dt = time.perf_counter() - t0
        rec = {"family": fam, "map": name, "free": int(reach.sum()), "L": L, **mb,
               "seconds": dt, "goal": list(goal)}
        rec["bits_per_cell"] = mb["bits"] / L if mb["bits"] and L else None
        data.append(rec)
        rows.append([fam, name, rec["free"], L, mb["bits"], rec["bits_per_cell"],
                     math.log2(L) if L > 0 else None, mb["probes"]])
    fits = {}
    for fam in dict.fromkeys(r["family"] for r in data):
        d = [r for r in data if r["family"] == fam and r["bits"]]
        fits[fam] = {"vs_L": _fit_line([r["L"] for r in d], [r["bits"] for r in d]),
                     "vs_log2L": _fit_line([math.log2(max(1, r["L"])) for r in d],
                                           [r["bits"] for r in d])}
    fit_rows = []
    for fam, f in fits.items():
        theory = corridor_bits_per_cell(int(fam[-1])) if fam.startswith("corridor") else None
        fit_rows.append([fam, f["vs_L"]["slope"], f["vs_L"]["intercept"], f["vs_L"]["r2"],
                         theory, f["vs_log2L"]["slope"], f["vs_log2L"]["r2"]])
    # figure
    fig, ax = plt.subplots(figsize=(7.5, 5))
    markers = {"corridor w=1": "o", "corridor w=2": "s", "corridor w=3": "^",
               "empty room": "D", "rooms (7, doors 2)": "v", "random 5 %": "X",
               "random 20 %": "P", "perfect maze (1-wide)": "h", "MovingAI/ROS": "*"}
    for fam in fits:
        d = [r for r in data if r["family"] == fam and r["bits"]]
        ax.plot([r["L"] for r in d], [r["bits"] for r in d], markers.get(fam, "o"), label=fam,
                ms=7 if fam == "MovingAI/ROS" else 5)
    Ls = np.array([r["L"] for r in data if r["L"] > 0])
    xs = np.geomspace(max(2, Ls.min()), Ls.max() * 1.1, 50)
    ax.plot(xs, PAPER["corridor_bits_per_cell"] * xs, "k-", lw=0.8, label="1.9 L (1-wide corridor)")
    ax.plot(xs, 4 * np.log2(xs), "k--", lw=0.8, label="4 log2 L (reference)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("L = longest BFS distance from the goal")
    ax.set_ylabel("minimum precision for completeness (bits)")
    ax.legend(fontsize=7)
    ax.set_title("precision needed vs L", fontsize=9)
    _savefig(fig, ctx.fig("precision_vs_L.png"))
    c1 = fits["corridor w=1"]["vs_L"]
    s = Section("precision", "3. Precision needed for completeness")
    s.how = [
        "For each map and goal, the smallest single-level precision p (schedule `(p,)`, one "
        "block covering the map, `HarmonicConfig(..., hardware=False)` beyond 1023 bits) for "
        "which the golden model ends with status `complete` (no stuck node): doubling from 16 "
        "(from about 1.2 L for 1-wide corridors) until complete, then bisection; p - 1 is "
        "incomplete. Maps: `sim.maps.generators.corridor(L, width=w)` (goal at the right end), "
        "`empty_room(n+2, n+2)` (goal in the top-left corner), `rooms(n, n, 7, door=2, seed=1)` "
        "(goal nearest the centre), `random_obstacles(n, n, d, seed=1)` with d = 0.05 and 0.2 "
        "(goal nearest the top-left corner, unreachable cells as obstacles), "
        "`perfect_maze(k, k, corridor=1, wall=1, seed=1)` (goal in the top-left corner cell), "
        "and the bundled MovingAI/ROS maps "
        "(goal of the last scenario of the map's .scen file, else the free cell nearest the "
        "centre). L = BFS distance from the goal to the farthest reachable free cell."]
    s.tables = [
        Table("Minimum bits for completeness", ["family", "map", "free", "L", "bits",
              "bits / L", "log2 L", "probes"], rows, "bits"),
        Table("Fits per family: bits = slope * L + c and bits = slope * log2 L + c; theory = "
              "acosh(2 - cos(pi/(w+1)))/ln 2 bits per cell for a corridor of width w",
              ["family", "bits per cell (slope)", "intercept", "R^2 vs L", "theory (bits/cell)",
               "bits per doubling of L", "R^2 vs log2 L"], fit_rows, "fits"),
    ]
    s.figures = [("precision_vs_L.png", "Minimum bits vs L (log-log) with the 1.9 L line of a "
                  "1-wide corridor and a log2 L reference.")]
    others = [fam for fam in fits if not fam.startswith("corridor") and fits[fam]["vs_L"]["n"] >= 3]
    loglike = [f for f in others if fits[f]["vs_log2L"]["r2"] > fits[f]["vs_L"]["r2"]]
    linear = [f for f in others if f not in loglike]

    def desc(f):
        ff = fits[f]
        return (f"{f} ({ff['vs_L']['slope']:.2f} bits per cell, R^2 {ff['vs_L']['r2']:.3f}; "
                f"{ff['vs_log2L']['slope']:.1f} bits per doubling of L, R^2 "
                f"{ff['vs_log2L']['r2']:.3f})")
    game = [r for r in data if r["family"] == "MovingAI/ROS" and r["bits"]]
    s.findings = [
        f"1-wide corridors: {c1['slope']:.3f} bits per cell (R^2 {c1['r2']:.4f}), against the "
        f"paper's log2(1/(2 - sqrt 3)) = {PAPER['corridor_bits_per_cell']:.3f}: O(L) bits. "
        "Wider corridors need fewer bits per cell, as the slowest transverse mode's decay "
        "predicts (theory column).",
        ("Closer to log L than to L: " + "; ".join(desc(f) for f in loglike) + ". "
         if loglike else "")
        + ("Closer to linear in L: " + "; ".join(desc(f) for f in linear) + ". "
           if linear else ""),
        ("Obstacles scattered everywhere (random maps) or walls every few cells (rooms, "
         "mazes) act as sinks all along the way, so the potential decays exponentially with "
         "the distance to the goal and the bits needed grow in proportion to L, with a smaller "
         "constant than a 1-wide corridor; open space (the empty room) gives the paper's "
         "log L. " if "empty room" in loglike and any(f.startswith("random") for f in linear)
         else "")
        + (f"The bundled game/benchmark maps need {min(r['bits'] for r in game)} to "
           f"{max(r['bits'] for r in game)} bits for L = {min(r['L'] for r in game)} to "
           f"{max(r['L'] for r in game)} ({min(r['bits'] / r['L'] for r in game):.2f} to "
           f"{max(r['bits'] / r['L'] for r in game):.2f} bits per cell of L). "
           if game else "")
        + ("The paper's 'about log L in likely environments' holds for open environments; "
           "for cluttered ones we find O(L) bits with a constant below 1.9." if linear else
           "The paper's 'about log L in likely environments' holds for these maps.")]
    s.data = {"maps": data, "fits": fits, "closer_to_log": loglike, "closer_to_linear": linear}
    s.claims = [
        ["precision, 1-wide corridor", f"O(L): {PAPER['corridor_bits_per_cell']:.2f} bits per cell",
         f"{c1['slope']:.3f} bits per cell (R^2 {c1['r2']:.4f})",
         _compare(c1["slope"], PAPER["corridor_bits_per_cell"])],
        ["precision, likely environments", "about log L bits",
         ("log-like: " + ", ".join(f"{f} ({fits[f]['vs_log2L']['slope']:.1f} bits per doubling "
                                   f"of L)" for f in loglike) + "; " if loglike else "")
         + ("linear in L: " + ", ".join(f"{f} ({fits[f]['vs_L']['slope']:.2f} bits per cell)"
                                       for f in linear) if linear else ""),
         "holds for open maps only" if linear else "holds"],
    ]
    return s


# =============================================================================================
# 4. Increasing precision alone vs one fixed precision
# =============================================================================================
def _schedules(pmax: int) -> list[tuple[str, tuple[int, ...]]]:
    out = [("fixed pmax", (pmax,))]
    for T in (2, 4, 8, 16, 32):
        if T <= pmax // 2:
            out.append((f"arithmetic T={T}", arithmetic_schedule(pmax, T)))
    doubling = []
    p = 8
    while p < pmax:
        doubling.append(p)
        p *= 2
    out.append(("doubling from 8", tuple(doubling + [pmax])))
    quarter = tuple(sorted({max(MIN_PRECISION, pmax // 8), max(MIN_PRECISION, pmax // 4),
                            max(MIN_PRECISION, pmax // 2), pmax}))
    out.append(("doubling pmax/8..pmax", quarter))
    return out


def exp_increasing(ctx: Context) -> Section:
    if ctx.quick:
        maps = [("corridor 1x24", generators.corridor(24).free, generators.corridor(24).goals[0])]
        g = generators.perfect_maze(3, 3, corridor=2, wall=1, seed=1)
        maps.append(("maze 3x3 cells, corridor 2", g.free, first_free(g.free)))
    else:
        maps = []
        for L, w in ((80, 1), (160, 2), (200, 3)):
            g = generators.corridor(L, width=w)
            maps.append((f"corridor {w}x{L}", g.free, g.goals[0]))
        g = generators.perfect_maze(6, 7, corridor=8, wall=2, seed=1)
        maps.append(("maze 6x7 cells, corridor 8 (62x72)", g.free, first_free(g.free)))
        g = load_map(MOVINGAI / "maze-32-32-2.map")
        goal = read_scen(MOVINGAI / "maze-32-32-2-random-1.scen")[-1].goal
        maps.append(("MovingAI maze-32-32-2", g.free, goal))
        g = generators.rooms(64, 64, 7, door=1, seed=1)
        maps.append(("rooms 64x64 (7, doors 1)", g.free, first_free(g.free)))
    rows, data = [], []
    for name, free, goal in maps:
        mb = min_bits(free, [goal])
        need = mb["bits"]
        for label, pmax in (("tight", need), ("2x", 2 * need)):
            base = None
            for sname, sched in _schedules(pmax):
                cfg = one_block_config(free.shape, pmax, sched, iters=6)
                _, r, dt = run_golden(cfg, free, [goal])
                if base is None:
                    base = r
                rec = {"map": name, "bits_needed": need, "pmax_choice": label, "pmax": pmax,
                       "schedule_name": sname, "schedule": list(sched), "status": r.status,
                       "final_precision": r.precision, "block_iterations": r.block_iterations,
                       "cycles": r.cycles, "gain": base.cycles / r.cycles, "seconds": dt}
                data.append(rec)
                rows.append([name, need, pmax, sname, r.status, r.precision,
                             r.block_iterations, r.cycles, rec["gain"]])
    inc = [r for r in data if r["schedule_name"] != "fixed pmax" and r["status"] == "complete"]
    best = max((r for r in inc if r["pmax_choice"] == "tight"), key=lambda r: r["gain"])
    loose = [r["gain"] for r in inc if r["pmax_choice"] == "2x"
             and r["schedule_name"].startswith("arithmetic")]
    by_map = {}
    for r in inc:
        if r["schedule_name"].startswith("arithmetic") and r["pmax_choice"] == "tight":
            key = (r["map"], r["pmax_choice"])
            if key not in by_map or r["gain"] > by_map[key]["gain"]:
                by_map[key] = r
    arith_best = [r["gain"] for r in by_map.values()]
    fig, ax = plt.subplots(figsize=(8, 4.4))
    names = list(dict.fromkeys(r["map"] for r in data))
    snames = list(dict.fromkeys(r["schedule_name"] for r in data if r["schedule_name"] !=
                                "fixed pmax"))
    width = 0.8 / max(1, len(snames))
    for j, sn in enumerate(snames):
        vals = []
        for n in names:
            d = [r["gain"] for r in data if r["map"] == n and r["schedule_name"] == sn
                 and r["pmax_choice"] == "tight"]
            vals.append(d[0] if d else np.nan)
        ax.bar(np.arange(len(names)) + j * width, vals, width, label=sn)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.axhline(PAPER["increasing_precision_gain"], color="r", ls="--", lw=0.8, label="paper: 2x")
    ax.set_xticks(np.arange(len(names)) + 0.4 - width / 2)
    ax.set_xticklabels(names, rotation=20, ha="right", fontsize=7)
    ax.set_ylabel("cycles at fixed pmax / cycles with the schedule")
    ax.set_title("increasing precision alone, one block, pmax = bits needed", fontsize=9)
    ax.legend(fontsize=6, ncol=2)
    _savefig(fig, ctx.fig("increasing_precision.png"))
    s = Section("increasing", "4. Increasing precision alone vs one fixed precision")
    s.how = [
        "One block covering the map (the array rounded up to whole 3x6 clusters), I = 6. pmax "
        "= the minimum bits for completeness of the map (section 3's bisection; 'tight') and "
        "twice that ('2x', a safety margin as a user without an oracle would take). Baseline: "
        "the single level pmax. Schedules: arithmetic p_i = ceil(i pmax / T) (at least 4 bits), "
        "doubling 8, 16, 32, ... then pmax, and pmax/8, pmax/4, pmax/2, pmax. A run stops at the "
        "first level where it is complete. Cycles = the cycle model (`Result.cycles`). Gain = "
        "baseline cycles / schedule cycles. Maps: `corridor(L, width=w)`, "
        "`perfect_maze(6, 7, corridor=8, wall=2, seed=1)` and `rooms(64, 64, 7, door=1, "
        "seed=1)` with the goal at the first free cell in raster order, corridors with the goal "
        "at the right end, and the MovingAI maze-32-32-2 (corridors 2 wide) with the goal of "
        "the last scenario of its .scen file; all need more than 100 bits."]
    s.tables = [Table("Cycles of one block with an increasing precision vs one fixed "
                      "precision", ["map", "bits needed", "pmax", "schedule", "status",
                                    "final p", "block iterations", "cycles",
                                    "gain vs fixed pmax"], rows, "increasing")]
    s.figures = [("increasing_precision.png", "Gain of each schedule over the fixed pmax "
                  "('tight' pmax).")]
    tight_fixed = {r["map"]: r for r in data if r["pmax_choice"] == "tight"
                   and r["schedule_name"] == "fixed pmax"}
    t8 = [r for r in data if r["pmax_choice"] == "tight" and r["schedule_name"] ==
          "arithmetic T=8"]
    extra_it = [r["block_iterations"] / tight_fixed[r["map"]]["block_iterations"] for r in t8]
    mean_p = [(r["cycles"] / r["block_iterations"] - 2) / r["pmax"] for r in t8]
    best_T = {r["map"]: r["schedule_name"] for r in by_map.values()}
    s.findings = [
        f"pmax = the bits needed ('tight'): the best arithmetic schedule per map saves "
        f"{min(arith_best):.2f}x to {max(arith_best):.2f}x of the cycles "
        f"(best T per map: {', '.join(sorted(set(best_T.values())))}); best of all schedules "
        f"{best['gain']:.2f}x ({best['map']}, {best['schedule_name']}). That is below the "
        "paper's 2x. The paper's argument (each level costs iterations in proportion to the "
        "bits it adds, so the cycles go as the sum of p_i (p_i - p_{i-1}), about pmax^2 / 2) "
        "gives 2x; here, with T = 8, the levels take "
        f"{min(extra_it):.2f}x to {max(extra_it):.2f}x the iterations of the single level "
        f"(every level must propagate its new low bits across the whole map again) at an "
        f"average word of {min(mean_p):.2f} to {max(mean_p):.2f} pmax, and the two effects "
        "leave less than 2x. More levels (T = 16, 32) make it worse.",
        "pmax = twice the need ('2x', what a user without an oracle would set): "
        f"{min(loose):.2f}x to {max(loose):.2f}x, mostly because a schedule stops at the first "
        "complete level below pmax, which a single level cannot do."
        if loose else ""]
    s.data = {"runs": data, "best_arithmetic_gain_per_map":
              {f"{k[0]} ({k[1]})": v["gain"] for k, v in by_map.items()}}
    s.claims = [["increasing precision alone", "about 2x when very large precisions are needed",
                 f"best arithmetic schedule {min(arith_best):.2f}x .. {max(arith_best):.2f}x "
                 f"per map (one block, pmax = bits needed); "
                 + (f"{min(loose):.2f}x .. {max(loose):.2f}x with pmax = 2x the need"
                    if loose else ""), _compare(max(arith_best),
                                                   PAPER["increasing_precision_gain"])]]
    return s


# =============================================================================================
# 5. Blocks + increasing precision vs one block at pmax
# =============================================================================================
def exp_blocks(ctx: Context) -> Section:
    pmax = 255
    if ctx.quick:
        g = generators.perfect_maze(3, 4, corridor=4, wall=2, seed=1)
        maps = [("maze 3x4 cells, corridor 4", g.free, first_free(g.free), [(6, 12), (12, 24)])]
        I_values, pmax = (1, 6), 64
    else:
        g = generators.perfect_maze(6, 7, corridor=8, wall=2, seed=1)
        maps = [("maze 62x72 (6x7 cells, corridor 8)", g.free, first_free(g.free),
                 [(33, 36), (21, 24), (12, 12)])]
        for name in ("arena", "den009d", "AR0402SR"):
            grid = load_map(MOVINGAI / f"{name}.map")
            r, c = grid.free.shape
            shapes = [(_round_up(-(-r // 2), 3), _round_up(-(-c // 2), 6)),
                      (_round_up(-(-r // 3), 3), _round_up(-(-c // 3), 6))]
            maps.append((name, grid.free, central_goal(grid.free), shapes))
        I_values = (1, 2, 3, 6, 12, 24)
    sched = arithmetic_schedule(pmax)
    data, rows, base_rows = [], [], []
    for name, free, goal, shapes in maps:
        # Baselines: plain Jacobi (one block covering the map) at one precision.
        one = one_block_config(free.shape, pmax, sched, iters=6)
        _, r_inc1, _ = run_golden(one, free, [goal])
        baselines = {}
        for label, p in (("pmax", pmax), ("final p", r_inc1.precision)):
            if p in {b["p"] for b in baselines.values()}:
                baselines[label] = dict(next(b for b in baselines.values() if b["p"] == p))
                continue
            cfg = one_block_config(free.shape, p, (p,))
            prob = golden.prepare(free, [goal], cfg)
            t0 = time.perf_counter()
            _, K = golden.jacobi(prob.const, prob.sat, p)
            baselines[label] = {"p": p, "iterations": K, "seconds": time.perf_counter() - t0}
        env_nodes_one = one.env_shape[0] * one.env_shape[1]
        base_rows.append([name, list(free.shape), r_inc1.precision, baselines["pmax"]["iterations"],
                          baselines["final p"]["p"], baselines["final p"]["iterations"],
                          r_inc1.block_iterations, r_inc1.cycles,
                          baselines["pmax"]["seconds"], baselines["final p"]["seconds"]])
        for shape in [one.array] + list(shapes):
            for I in I_values:
                if tuple(shape) == tuple(one.array):
                    cfg = one_block_config(free.shape, pmax, sched, iters=I)
                else:
                    cfg = blocked_config(free.shape, shape, pmax, sched, iters=I)
                _, r, dt = run_golden(cfg, free, [goal])
                B = cfg.n_blocks
                bn = cfg.rows * cfg.cols
                env = cfg.env_shape[0] * cfg.env_shape[1]
                rec = {"map": name, "array": list(cfg.array), "blocks": list(cfg.blocks),
                       "I": I, "hardware_fits": cfg.hardware, "status": r.status,
                       "final_precision": r.precision, "sweeps": r.sweeps,
                       "block_iterations": r.block_iterations, "cycles": r.cycles,
                       "node_updates": r.block_iterations * bn, "seconds": dt}
                for label, b in baselines.items():
                    # Same array, plain Jacobi at that precision over all blocks: every
                    # iteration visits the B blocks once (enter + p + 2 cycles each).
                    same = b["iterations"] * B * _visit_cycles(cfg, b["p"], 1)
                    upd = b["iterations"] * env
                    key = "pmax" if label == "pmax" else "final_p"
                    rec[f"plain_cycles_same_array_{key}"] = same
                    rec[f"cycle_gain_{key}"] = same / r.cycles
                    rec[f"plain_node_updates_{key}"] = upd
                    rec[f"update_gain_{key}"] = upd / rec["node_updates"]
                one_rec = next((x for x in data if x["map"] == name and x["I"] == I
                                and x["blocks"] == [1, 1]), None)
                rec["update_gain_vs_one_block"] = (one_rec["node_updates"] / rec["node_updates"]
                                                   if one_rec else 1.0)
                data.append(rec)
                rows.append([name, f"{cfg.blocks[0]}x{cfg.blocks[1]} of "
                             f"{cfg.rows}x{cfg.cols}", I, cfg.hardware, r.status, r.precision,
                             r.block_iterations, rec["node_updates"], r.cycles,
                             rec["cycle_gain_pmax"], rec["cycle_gain_final_p"],
                             rec["update_gain_pmax"], rec["update_gain_final_p"],
                             rec["update_gain_vs_one_block"]])
    small = [r for r in data if r["I"] <= 6 and r["blocks"] != [1, 1]
             and r["status"] == "complete"]
    multi = [r for r in data if r["blocks"] != [1, 1] and r["status"] == "complete"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharex=True)
    styles = ("-", "--", ":", "-.")
    for m, (name, *_rest) in enumerate(maps):
        for k, shape in enumerate(dict.fromkeys(tuple(r["array"]) for r in data
                                                 if r["map"] == name)):
            d = [r for r in data if r["map"] == name and tuple(r["array"]) == shape]
            lab = f"{name.split(' ')[0]} {d[0]['blocks'][0]}x{d[0]['blocks'][1]}"
            for ax, key in zip(axes, ("cycle_gain_final_p", "cycle_gain_pmax")):
                ax.plot([r["I"] for r in d], [r[key] for r in d], marker="o",
                        ls=styles[k % len(styles)], color=f"C{m}", label=lab, lw=0.9, ms=3)
    for ax in axes:
        ax.set_xscale("log", base=2)
        ax.set_xticks(list(I_values))
        ax.set_xticklabels([str(i) for i in I_values])
        ax.axhspan(*PAPER["blocks_increasing_gain"], color="r", alpha=0.08, label="paper: 2-4x")
        ax.axhline(1.0, color="k", lw=0.6)
        ax.set_xlabel("I (iterations per block visit at most)")
    axes[1].set_yscale("log")
    axes[0].set_ylabel("cycle gain vs plain Jacobi at the final p (same array)")
    axes[1].set_ylabel(f"cycle gain vs plain Jacobi at pmax = {pmax} (same array)")
    axes[0].legend(fontsize=6, ncol=2)
    _savefig(fig, ctx.fig("blocks_gain.png"))
    s = Section("blocks", "5. Blocks + increasing precision vs one block at pmax")
    s.how = [
        f"Golden model with the arithmetic schedule {','.join(map(str, sched))} (T = 8, "
        f"pmax = {pmax}), early stop, I in {', '.join(map(str, I_values))}, for one block "
        "covering the map and several smaller block shapes (multiples of the 3x6 cluster; the "
        "map is padded with obstacles to whole blocks). Configurations with "
        "blocks * (pmax + 1) > 1024 do not fit the block RAMs ('fits' = no): they are "
        "golden-model studies (`hardware=False`). Baselines, plain Jacobi (`sim.golden.jacobi`) "
        "from zero to the fixed point on the whole map: (a) at pmax = 255; (b) at the final "
        "precision the increasing run reached with one block (the least precision of the "
        "schedule that is complete, which a fixed-precision user would have to know in "
        "advance). Gains: **cycles** = the same array (same block shape) iterating plain "
        "Jacobi over all B blocks, K_plain * B * (cycles of a one-iteration block visit: enter, p + 2, decide), divided by the run's "
        "cycles; **node updates** = K_plain * (nodes of the padded environment) divided by "
        "block_iterations * (nodes of a block). Maps: `perfect_maze(6, 7, corridor=8, wall=2, "
        "seed=1)` (goal: top-left free cell), MovingAI arena, den009d, AR0402SR (goal: free "
        "cell nearest the centre)."]
    s.tables = [
        Table("Plain Jacobi baselines (one block covering the map)",
              ["map", "shape", "final p (increasing, 1 block, I=6)",
               f"plain iterations at {pmax}",
               "final p", "plain iterations at final p", "block iterations (increasing, 1 "
               "block)", "cycles (increasing, 1 block)",
               f"exact plain Jacobi at {pmax} (s)", "exact plain Jacobi at final p (s)"],
              base_rows, "baselines"),
        Table("Blocks + increasing precision: cycles and node updates, with gains over plain "
              "Jacobi", ["map", "blocks of array", "I", "fits", "status", "final p",
                         "block iterations", "node updates", "cycles",
                         f"cycle gain vs {pmax}", "cycle gain vs final p",
                         f"update gain vs {pmax}", "update gain vs final p",
                         "update gain vs 1 block (same I)"], rows, "blocks"),
    ]
    s.figures = [("blocks_gain.png", "Cycle gain vs I, against the same array running plain "
                  "Jacobi at the final precision (left) and at pmax (right, log scale); colour = "
                  "map, line style = block shape.")]
    cg = [r["cycle_gain_pmax"] for r in small]
    cgf = [r["cycle_gain_final_p"] for r in small]
    ug = [r["update_gain_final_p"] for r in small]
    best_I = {}
    for r in multi:
        k = (r["map"], tuple(r["array"]))
        if k not in best_I or r["cycles"] < best_I[k]["cycles"]:
            best_I[k] = r
    vs_one = [r["update_gain_vs_one_block"] for r in small]
    by_shape = {}
    for r in small:
        nb = r["blocks"][0] * r["blocks"][1]
        by_shape.setdefault(nb, []).append(r["update_gain_vs_one_block"])
    lo, hi = PAPER["blocks_increasing_gain"]
    s.findings = [
        f"Several blocks, I <= 6, against plain Jacobi at the final precision (the fair "
        f"baseline): {min(cgf):.2f}x to {max(cgf):.2f}x fewer cycles on the same array and "
        f"{min(ug):.2f}x to {max(ug):.2f}x fewer node updates; the paper reports 2x to 4x. "
        f"Against plain Jacobi at pmax = {pmax}: {min(cg):.2f}x to {max(cg):.2f}x, large "
        f"because these maps need only {min(b[2] for b in base_rows)} to "
        f"{max(b[2] for b in base_rows)} bits and a fixed 255-bit run pays for all 255 (and "
        "converges slower to its finer fixed point).",
        "The blocks alone (node updates of one block covering the map divided by the "
        "blocked run's, same schedule and I): "
        + ", ".join(f"{nb} blocks: {min(v):.2f}x to {max(v):.2f}x"
                    for nb, v in sorted(by_shape.items()))
        + ". Iterating a block on its own with early stop saves updates where parts of the map "
          "are still, and more so with smaller blocks, up to a point. The best I per map and "
          "shape is " + ", ".join(sorted({str(v["I"]) for v in best_I.values()}, key=int))
        + "; large I wastes iterations in blocks whose borders are stale, as the paper says "
          "('provided that I is not too large')."]
    s.data = {"pmax": pmax, "schedule": list(sched), "runs": data,
              "baselines": [dict(zip(["map", "shape", "final_p_increasing", "plain_it_255",
                                      "final_p", "plain_it_final_p", "block_iterations",
                                      "cycles", "plain_s_255", "plain_s_final_p"], b))
                            for b in base_rows]}
    s.claims = [["blocks + increasing precision vs plain iteration",
                 "computation time divided by 2 to 4 (small I, early stop)",
                 f"vs plain Jacobi at the final p: cycles (same array) / {min(cgf):.2f} .. "
                 f"{max(cgf):.2f}, node updates / {min(ug):.2f} .. {max(ug):.2f}; vs plain "
                 f"Jacobi at pmax {pmax}: cycles / {min(cg):.2f} .. {max(cg):.2f} "
                 "(blocks, I <= 6)",
                 f"fair baseline: best {max(cgf):.2f}x = {max(cgf) / lo:.2f}x the paper's low end "
                 f"({'below' if max(cgf) < lo else 'above'}); vs {pmax} bits: "
                 f"{min(cg) / lo:.2f}x its low end .. {max(cg) / hi:.2f}x its high end"]]
    return s


# =============================================================================================
# 6. Speed factor
# =============================================================================================
def simulated_cycle_check(quick: bool) -> list[dict]:
    """Model cycles vs cycles counted by the simulated hardware on windows of real maps."""
    import shutil as _shutil

    from scipy import ndimage as _nd

    from sim.hardware import runner as gsim

    if _shutil.which("iverilog") is None:
        return [{"map": "-", "config": "-", "status": "not run: Icarus Verilog is missing "
                 "(apt-get install iverilog)", "precision": None, "model_cycles": None,
                 "simulated_cycles": None, "equal": None, "seconds": None}]
    cases = [("random-32-32-10", (12, 24), (2, 2)), ("room-32-32-4", (18, 24), (3, 2))]
    out = []
    for name, (rows, cols), blocks in cases[:1] if quick else cases:
        free = load_map(MOVINGAI / f"{name}.map").free[:rows, :cols].copy()
        labels, _ = _nd.label(free)
        biggest = np.bincount(labels.ravel())[1:].argmax() + 1
        ys, xs = np.nonzero(labels == biggest)
        goal = (int(xs[len(xs) // 2]), int(ys[len(xs) // 2]))
        cfg = HarmonicConfig(array=(6, 12), cluster=(3, 6), blocks=blocks, pmax=64,
                             schedule=(16, 32, 48, 64), iters=4)
        problem = golden.prepare(free, [goal], cfg)
        t0 = time.perf_counter()
        hw = gsim.run_hardware(cfg, problem.const, problem.sat, sim="icarus")
        seconds = time.perf_counter() - t0
        model, ref = gsim.golden_replay(cfg, problem, hw["events"])
        out.append({"map": f"{name} [{rows}x{cols}]", "config": cfg.describe(),
                    "status": hw["status"], "precision": hw["precision"],
                    "model_cycles": ref.cycles, "simulated_cycles": hw["cycles"],
                    "equal": hw["cycles"] == ref.cycles
                    and not gsim.compare(cfg, model, ref, hw), "seconds": seconds})
    return out


def _paper_maze(quick: bool):
    """The 19008-node maze: 2 x 2 blocks of 66 x 72, a perfect maze that completes at 255."""
    if quick:
        g = generators.perfect_maze(3, 3, corridor=4, wall=2, seed=1)
        return g, HarmonicConfig(array=(12, 12), blocks=(2, 2), pmax=64, iters=6), \
            "perfect_maze(3, 3, corridor=4, wall=2, seed=1)"
    g = generators.perfect_maze(6, 7, corridor=16, wall=4, seed=1)
    return g, HarmonicConfig(array=(66, 72), blocks=(2, 2), pmax=255, iters=6), \
        "perfect_maze(6, 7, corridor=16, wall=4, seed=1)"


def exp_speed(ctx: Context) -> Section:
    q = ctx.quick
    repeat = 5 if q else 31
    clock = CLOCK_MHZ * 1e6
    # -- per iteration on a 72x66 block ------------------------------------------------------
    grid = load_map(MOVINGAI / "AR0402SR.map")
    free = np.zeros((66, 72), bool)
    free[: grid.rows, : grid.cols] = grid.free
    goal = central_goal(free)
    const, sat = ~free, np.zeros_like(free)
    const[goal[1], goal[0]] = sat[goal[1], goal[0]] = True
    t_float = _median_time(_float_step_fn(const, sat), repeat * 20, 0.2)
    per_it = []
    for p in (128, 255):
        v, _ = golden.jacobi(const, sat, p, max_iterations=50)
        cv = golden.const_value(sat, p)
        t_exact = _median_time(lambda: golden.update(golden.padded(v), const, cv, p), repeat)
        hw = HarmonicConfig().iteration_cycles(p) / clock
        per_it.append({"precision": p, "hardware_us": hw * 1e6, "float64_us": t_float * 1e6,
                       "exact_us": t_exact * 1e6,
                       "paper_software_us": PAPER["software_us_per_iteration_72x66"],
                       "factor_vs_float64": t_float / hw, "factor_vs_exact": t_exact / hw,
                       "factor_vs_paper_pc": PAPER["software_us_per_iteration_72x66"] * 1e-6 / hw})
    # -- the 19008-node maze ------------------------------------------------------------------
    maze, cfg, maze_how = _paper_maze(q)
    mgoal = first_free(maze.free)
    table = cycle_model_table(cfg, maze.free, [mgoal])
    prob = golden.prepare(maze.free, [mgoal], cfg)
    t0 = time.perf_counter()
    golden.GoldenModel(cfg, prob).run()
    t_golden_blocked = time.perf_counter() - t0
    t0 = time.perf_counter()
    _, K = golden.jacobi(prob.const, prob.sat, cfg.pmax)
    t_exact_plain = time.perf_counter() - t0
    t0 = time.perf_counter()
    _, K_final = golden.jacobi(prob.const, prob.sat, table["precision"]) \
        if table["precision"] != cfg.pmax else (None, K)
    t_exact_final = time.perf_counter() - t0 if table["precision"] != cfg.pmax \
        else t_exact_plain
    t_float_env = _median_time(_float_step_fn(prob.const, prob.sat), repeat * 10, 0.2)
    hw_s = table["cycles"] / clock
    maze_rec = {
        "map": maze_how, "map_shape": [maze.rows, maze.cols], "config": cfg.describe(),
        "environment_nodes": cfg.env_shape[0] * cfg.env_shape[1], "free": prob.n_free,
        "goal": list(mgoal), "status": table["status"], "final_precision": table["precision"],
        "block_iterations": table["block_iterations"], "sweeps": table["sweeps"],
        "cycles": table["cycles"], "hardware_s": hw_s,
        "plain_iterations_at_pmax": K, "plain_iterations_at_final_p": K_final,
        "float64_iteration_s": t_float_env, "software_float64_s": K * t_float_env,
        "software_exact_plain_s": t_exact_plain, "golden_blocked_s": t_golden_blocked,
        "factor_vs_float64": K * t_float_env / hw_s,
        "factor_vs_exact_plain": t_exact_plain / hw_s,
        "software_exact_plain_final_p_s": t_exact_final,
        "factor_vs_exact_plain_final_p": t_exact_final / hw_s,
        "factor_vs_float64_final_p": K_final * t_float_env / hw_s,
        "factor_vs_golden_blocked": t_golden_blocked / hw_s,
        "factor_vs_paper_pc_4s": PAPER["software_seconds_maze19008"] / hw_s,
        "paper_hardware_s_implied": PAPER["software_seconds_maze19008"]
        / PAPER["speed_factor_maze19008"],
    }
    # -- best hardware-valid configurations of section 5 --------------------------------------
    more = []
    sec5 = ctx.results.get("blocks")
    if sec5 is not None and not q:
        base = {b["map"]: b for b in sec5.data["baselines"]}
        for name in dict.fromkeys(r["map"] for r in sec5.data["runs"]):
            runs = [r for r in sec5.data["runs"] if r["map"] == name and r["hardware_fits"]
                    and r["status"] == "complete"]
            if not runs:
                continue
            best = min(runs, key=lambda r: r["cycles"])
            shape = best["array"]
            env = (best["blocks"][0] * shape[0], best["blocks"][1] * shape[1])
            cst = np.ones(env, bool)
            sat_ = np.zeros(env, bool)
            sat_[0, 0] = True
            cst[1:-1, 1:-1] = False
            tf = _median_time(_float_step_fn(cst, sat_), repeat * 5, 0.1)
            # Fair software baseline: plain Jacobi to the fixed point at the precision the
            # hardware run ended at (software that knew the precision needed in advance).
            Kf = base[name]["plain_it_final_p"]
            t_exact_f = base[name]["plain_s_final_p"]
            hw = best["cycles"] / clock
            more.append({"map": name, "blocks": best["blocks"], "array": shape, "I": best["I"],
                         "cycles": best["cycles"], "hardware_s": hw,
                         "final_precision": best["final_precision"],
                         "plain_iterations_at_final_p": Kf, "float64_iteration_s": tf,
                         "factor_vs_float64": Kf * tf / hw,
                         "exact_plain_final_p_s": t_exact_f,
                         "factor_vs_exact_plain": t_exact_f / hw,
                         "factor_vs_paper_pc": Kf * PAPER["software_us_per_iteration_72x66"]
                         * 1e-6 * best["blocks"][0] * best["blocks"][1] * shape[0] * shape[1]
                         / (66 * 72) / hw})
    s = Section("speed", "6. Speed factor: modelled hardware at 150 MHz vs software")
    s.how = [
        f"Hardware time = cycle-model cycles / {CLOCK_MHZ} MHz (an iteration is p + 2 cycles). "
        f"Software, measured on this machine in this run ({platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores, numpy {np.__version__}): a numpy float64 Jacobi iteration "
        "(median of repeated runs) and the exact golden-model iteration (`sim.golden`, "
        "integers of p bits). Per-iteration case: the AR0402SR map in a 66 x 72 block, goal "
        "nearest the centre. Maze case: "
        f"`{maze_how}` ({maze.rows} x {maze.cols}) in "
        f"{cfg.blocks[0]} x {cfg.blocks[1]} blocks of {cfg.rows} x {cfg.cols} "
        f"({maze_rec['environment_nodes']} nodes), goal at the top-left free cell, the arithmetic "
        f"schedule to {cfg.pmax}, I = {cfg.iters}: the narrowest-corridor perfect maze of "
        "the generator that we found complete within 255 bits (1-wide mazes need thousands of "
        "bits, section 3). Software time for the maze: plain Jacobi iterations to the fixed "
        f"point at p = {cfg.pmax} (counted exactly) times the measured float64 iteration time on "
        "the whole environment; also the measured time of exact plain Jacobi and of the "
        "golden model's blocked run."]
    s.tables = [
        Table("One iteration of a 72x66 block", ["p", "hardware (us)", "numpy float64 (us)",
              "exact golden (us)", "paper's P4 (us)", "factor vs float64",
              "factor vs exact", "factor vs paper's P4", "paper's factor"],
              [[r["precision"], r["hardware_us"], r["float64_us"], r["exact_us"],
                r["paper_software_us"], r["factor_vs_float64"], r["factor_vs_exact"],
                r["factor_vs_paper_pc"], PAPER["speed_factor_p128"] if r["precision"] == 128
                else None] for r in per_it], "per_iteration"),
        Table(f"The {maze_rec['environment_nodes']}-node maze (ours) vs the paper's",
              ["quantity", "ours", "paper"],
              [["final precision", maze_rec["final_precision"], 255],
               ["status", maze_rec["status"], "-"],
               ["plain Jacobi iterations at pmax", K, PAPER["iterations_maze19008"]],
               ["block iterations (blocks + increasing p)", maze_rec["block_iterations"], "-"],
               ["hardware cycles (model)", maze_rec["cycles"], "-"],
               ["hardware time (ms)", hw_s * 1e3, maze_rec["paper_hardware_s_implied"] * 1e3],
               ["software: float64 Jacobi (s)", maze_rec["software_float64_s"],
                PAPER["software_seconds_maze19008"]],
               ["software: exact plain Jacobi (s)", t_exact_plain, "-"],
               ["software: golden model, blocked (s)", t_golden_blocked, "-"],
               ["speed factor vs float64", maze_rec["factor_vs_float64"],
                PAPER["speed_factor_maze19008"]],
               ["speed factor vs exact plain Jacobi", maze_rec["factor_vs_exact_plain"], "-"],
               [f"plain Jacobi iterations at the final p = {maze_rec['final_precision']}",
                K_final, "-"],
               ["software: exact plain Jacobi at the final p (s)", t_exact_final, "-"],
               ["speed factor vs exact plain Jacobi at the final p",
                maze_rec["factor_vs_exact_plain_final_p"], "-"],
               ["speed factor vs float64, iterations of the final p",
                maze_rec["factor_vs_float64_final_p"], "-"],
               ["speed factor vs the paper's 4 s PC", maze_rec["factor_vs_paper_pc_4s"],
                PAPER["speed_factor_maze19008"]]], "maze"),
        Table("Cycle model of the maze run (`cycle_model_table`), by kind",
              ["part", "cycles"], [[k, v] for k, v in table["parts"].items()]
              + [["total", table["cycles"]]], "cycle_model"),
    ]
    checks = simulated_cycle_check(q)
    s.tables.append(Table(
        "The cycle model against the simulated hardware (the generated Verilog of the whole "
        "design under cocotb + Icarus, driven through its host bus; `sim.hardware.runner`)",
        ["map window", "configuration", "status", "final p", "model cycles",
         "simulated cycles", "equal", "simulation (s)"],
        [[c["map"], c["config"], c["status"], c["precision"], c["model_cycles"],
          c["simulated_cycles"], c["equal"], c["seconds"]] for c in checks], "simulated"))
    if more:
        s.tables.append(Table(
            "Section 5's fastest configuration that fits the RAMs, per map, vs plain Jacobi "
            "to the fixed point at the final precision of that run (float64: iterations x the "
            "measured float64 iteration time on the padded environment; exact: measured in "
            "section 5; paper's PC rate: 200 us per 72x66 block iteration scaled by nodes)",
            ["map", "blocks", "array", "I", "final p", "cycles", "hardware (ms)",
             "plain it. at final p", "float64 it. (us)", "factor vs float64",
             "exact plain at final p (s)", "factor vs exact", "factor vs paper's PC rate"],
            [[m["map"], m["blocks"], m["array"], m["I"], m["final_precision"], m["cycles"],
              m["hardware_s"] * 1e3, m["plain_iterations_at_final_p"],
              m["float64_iteration_s"] * 1e6, m["factor_vs_float64"],
              m["exact_plain_final_p_s"], m["factor_vs_exact_plain"],
              m["factor_vs_paper_pc"]] for m in more], "more"))
    fig, ax = plt.subplots(figsize=(8, 4.2))
    cases = [(f"1 iteration, 72x66, p = {r['precision']}",
              {"hardware 150 MHz": r["hardware_us"] * 1e-6, "numpy float64": r["float64_us"] * 1e-6,
               "exact software": r["exact_us"] * 1e-6,
               "paper's Pentium 4": r["paper_software_us"] * 1e-6}) for r in per_it]
    cases.append((f"maze, {maze_rec['environment_nodes']} nodes",
                  {"hardware 150 MHz": hw_s, "numpy float64": maze_rec["software_float64_s"],
                   "exact software": t_exact_plain,
                   "paper's Pentium 4": PAPER["software_seconds_maze19008"]}))
    kinds = list(cases[0][1])
    w = 0.8 / len(kinds)
    for j, kd in enumerate(kinds):
        ax.bar(np.arange(len(cases)) + j * w, [c[1][kd] for c in cases], w, label=kd)
    ax.set_yscale("log")
    ax.set_xticks(np.arange(len(cases)) + 0.4 - w / 2)
    ax.set_xticklabels([c[0] for c in cases], fontsize=8)
    ax.set_ylabel("seconds")
    ax.set_title("modelled hardware vs software measured in this run (and the paper's PC)",
                 fontsize=9)
    ax.legend(fontsize=7)
    _savefig(fig, ctx.fig("speed.png"))
    s.figures = [("speed.png", "Time of one iteration and of the maze run: modelled hardware "
                  "vs software (log scale).")]
    p128 = per_it[0]
    factors = [maze_rec["factor_vs_float64"]] + [m["factor_vs_float64"] for m in more]
    exact_factors = [maze_rec["factor_vs_exact_plain"]] + [m["factor_vs_exact_plain"]
                                                           for m in more]
    s.findings = [
        f"At p = 128 one hardware iteration takes {p128['hardware_us']:.3f} us: "
        f"{p128['factor_vs_paper_pc']:.0f}x faster than the paper's 200 us Pentium 4 iteration "
        f"(the paper: up to 200x), {p128['factor_vs_exact']:.0f}x faster than our exact "
        f"128-bit software ({p128['exact_us']:.0f} us, the same arithmetic as the hardware), "
        f"but only {p128['factor_vs_float64']:.1f}x faster than a numpy float64 iteration "
        f"({p128['float64_us']:.1f} us), which computes 53-bit approximations.",
        f"Maze: plain Jacobi needs {K} iterations at p = {cfg.pmax} (paper: about 20000). The "
        f"blocked, increasing-precision run ({maze_rec['status']} at p = "
        f"{maze_rec['final_precision']}, {maze_rec['block_iterations']} block iterations) takes "
        f"{hw_s * 1e3:.2f} ms of modelled hardware; the paper's 540x on 4 s implies "
        f"{maze_rec['paper_hardware_s_implied'] * 1e3:.2f} ms. Speed factor: "
        f"{maze_rec['factor_vs_exact_plain']:.0f}x against exact plain Jacobi at {cfg.pmax} "
        f"bits, {maze_rec['factor_vs_golden_blocked']:.0f}x against the exact golden model "
        f"running the same blocked schedule, {maze_rec['factor_vs_float64']:.0f}x against "
        f"float64 Jacobi, {maze_rec['factor_vs_paper_pc_4s']:.0f}x against the paper's 4 s PC "
        f"time (paper: 540x); against plain Jacobi at the final precision "
        f"{maze_rec['final_precision']}: {maze_rec['factor_vs_exact_plain_final_p']:.0f}x "
        f"(exact) and {maze_rec['factor_vs_float64_final_p']:.0f}x (float64). Largest factors "
        f"over this section's maps (the maze at 255, section 5's maps at their final "
        f"precision): {max(exact_factors):.0f}x vs exact, {max(factors):.0f}x vs float64 "
        "(paper: up to 800x). A modern CPU runs float64 Jacobi far faster per node than the "
        "2008 Pentium 4; against software that computes the same bits the factors are above "
        "the paper's."]
    s.data = {"per_iteration": per_it, "maze": maze_rec, "cycle_model": table,
              "section5_best": more, "simulated_cycle_check": checks}
    s.claims = [
        ["speed factor per iteration, p = 128", "up to 200x (vs 200 us on a Pentium 4)",
         f"{p128['factor_vs_exact']:.0f}x vs our exact 128-bit software; "
         f"{p128['factor_vs_float64']:.1f}x vs numpy float64; "
         f"{p128['factor_vs_paper_pc']:.0f}x vs the paper's 200 us",
         _compare(p128["factor_vs_exact"], PAPER["speed_factor_p128"]) + " (exact); "
         + _compare(p128["factor_vs_float64"], PAPER["speed_factor_p128"]) + " (float64)"],
        ["speed factor, 19008-node maze, p = 255, I = 6", "540x, about 20000 iterations",
         f"{maze_rec['factor_vs_exact_plain']:.0f}x vs exact plain Jacobi, "
         f"{maze_rec['factor_vs_float64']:.0f}x vs float64, "
         f"{maze_rec['factor_vs_paper_pc_4s']:.0f}x vs the paper's 4 s; {K} plain iterations",
         _compare(maze_rec["factor_vs_exact_plain"], PAPER["speed_factor_maze19008"])
         + " (exact); " + _compare(maze_rec["factor_vs_float64"],
                                   PAPER["speed_factor_maze19008"])
         + " (float64); iterations " + _compare(K, PAPER["iterations_maze19008"])],
        ["speed factor, best", "up to 800x",
         f"{max(exact_factors):.0f}x vs exact, {max(factors):.0f}x vs float64",
         _compare(max(exact_factors), PAPER["speed_factor_max"]) + " (exact); "
         + _compare(max(factors), PAPER["speed_factor_max"]) + " (float64)"],
    ]
    return s


# =============================================================================================
# 7. Public benchmark: MovingAI scenarios
# =============================================================================================
def exp_movingai(ctx: Context) -> Section:
    from sim.planning.trajectory import discrete_path, robot_path

    per_map = 3 if ctx.quick else 10
    names = ["empty-8-8", "maze-32-32-2"] if ctx.quick else \
        ["empty-8-8", "empty-32-32", "maze-32-32-2", "random-32-32-10", "room-32-32-4",
         "lak105d", "den009d", "arena"]
    pmax = 255
    rows, data = [], []
    for name in names:
        path = MOVINGAI / f"{name}.map"
        scen_path = next(p for p in (MOVINGAI / f"{name}.map.scen",
                                     MOVINGAI / f"{name}-random-1.scen") if p.exists())
        grid = load_map(path)
        scen = read_scen(scen_path)
        idx = np.linspace(0, len(scen) - 1, per_map).round().astype(int)
        chosen = [scen[i] for i in dict.fromkeys(idx.tolist())]
        cfg = blocked_config(grid.free.shape, (66, 72), pmax, None, 6)
        recs = []
        for sc in chosen:
            problem, r, dt = run_golden(cfg, grid.free, [sc.goal])
            rr, cc = grid.free.shape
            ints = bignum.to_ints(r.values[:, :rr, :cc])
            goal_mask = problem.sat[:rr, :cc]
            fr = ~problem.const[:rr, :cc] | goal_mask
            dp = discrete_path(ints, goal_mask, sc.start)
            rp = robot_path(ints, fr, goal_mask, sc.start)
            ratio = rp.length / sc.optimal_length if rp.reached and sc.optimal_length > 0 \
                else None
            recs.append({"start": list(sc.start), "goal": list(sc.goal),
                         "optimal_length": sc.optimal_length, "status": r.status,
                         "precision": r.precision, "cycles": r.cycles,
                         "discrete_reached": dp.reached, "robot_reached": rp.reached,
                         "robot_length": rp.length, "ratio": ratio, "seconds": dt})
        ratios = [x["ratio"] for x in recs if x["ratio"] is not None]
        summary = {"map": name, "scen": scen_path.name, "scenarios": len(recs),
                   "complete": sum(x["status"] == "complete" for x in recs),
                   "discrete_reached": sum(x["discrete_reached"] for x in recs),
                   "robot_reached": sum(x["robot_reached"] for x in recs),
                   "ratio_mean": float(np.mean(ratios)) if ratios else None,
                   "ratio_min": float(np.min(ratios)) if ratios else None,
                   "ratio_max": float(np.max(ratios)) if ratios else None,
                   "precision_mean": float(np.mean([x["precision"] for x in recs])),
                   "precision_max": max(x["precision"] for x in recs),
                   "cycles_mean": float(np.mean([x["cycles"] for x in recs])),
                   "runs": recs}
        data.append(summary)
        n = len(recs)
        rows.append([name, f"{grid.rows}x{grid.cols}", n, f"{summary['complete']}/{n}",
                     f"{summary['discrete_reached']}/{n}", f"{summary['robot_reached']}/{n}",
                     summary["ratio_mean"], summary["ratio_min"], summary["ratio_max"],
                     summary["precision_mean"], summary["precision_max"],
                     summary["cycles_mean"] / (CLOCK_MHZ * 1e6) * 1e3])
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.boxplot([[x["ratio"] for x in d["runs"] if x["ratio"] is not None] or [np.nan]
                for d in data], showmeans=True)
    ax.set_xticks(np.arange(1, len(data) + 1))
    ax.set_xticklabels([d["map"] for d in data], rotation=20, ha="right", fontsize=8)
    ax.axhline(1.0, color="k", lw=0.6)
    ax.set_ylabel("robot path length / optimal octile length")
    ax.set_title("MovingAI scenarios: path-length ratio of the robot path", fontsize=9)
    _savefig(fig, ctx.fig("movingai_ratio.png"))
    tot = sum(d["scenarios"] for d in data)
    disc = sum(d["discrete_reached"] for d in data)
    rob = sum(d["robot_reached"] for d in data)
    all_ratios = [x["ratio"] for d in data for x in d["runs"] if x["ratio"] is not None]
    s = Section("movingai", "7. Public benchmark: MovingAI scenarios")
    s.how = [
        f"For each bundled MovingAI map with a scenario file, {per_map} scenarios spread evenly "
        "over the file (indices `linspace(0, n-1, k)`, so every length bucket is sampled); one "
        "golden-model run per scenario with that scenario's goal, in the paper's configuration "
        f"(array 66x72, blocks as the map needs, pmax {pmax}, arithmetic schedule T = 8, "
        "I = 6). Discrete path: steepest 4-neighbour ascent (`sim.planning.trajectory.discrete_path`); "
        "robot path: the decision module's direction in steps of 0.25 cell "
        "(`robot_path`). Ratio = robot path length / the scenario's optimal octile length "
        "(a continuous path may cut corners of the octile grid, so a ratio slightly below 1 is "
        "possible). Precision = the final precision of the run."]
    s.tables = [Table("MovingAI scenarios", ["map", "size", "scenarios", "complete",
                                            "discrete reached", "robot reached",
                                            "length ratio mean", "min", "max",
                                            "final p mean", "final p max",
                                            "hardware ms (mean)"], rows, "movingai")]
    s.figures = [("movingai_ratio.png", "Robot path length / optimum per map (box: quartiles, "
                  "triangle: mean).")]
    s.findings = [f"{disc}/{tot} discrete paths and {rob}/{tot} robot paths reach the goal; "
                  f"robot path length / optimum: mean "
                  f"{np.mean(all_ratios) if all_ratios else float('nan'):.3f}, range "
                  f"{min(all_ratios) if all_ratios else float('nan'):.3f} .. "
                  f"{max(all_ratios) if all_ratios else float('nan'):.3f}."]
    s.data = {"maps": data, "total": tot, "discrete_reached": disc, "robot_reached": rob,
              "ratio_mean": float(np.mean(all_ratios)) if all_ratios else None}
    s.claims = [["MovingAI benchmark (no paper figure)", "-",
                 f"{disc}/{tot} discrete, {rob}/{tot} robot paths reach the goal; length "
                 f"ratio mean {np.mean(all_ratios) if all_ratios else float('nan'):.3f}", "-"]]
    return s


# =============================================================================================
# 8. The paper's Fig. 1
# =============================================================================================
def exp_figure1(ctx: Context) -> Section:
    from sim.planning.planner import spread_starts
    from sim.planning.plot import plot_potential
    from sim.planning.trajectory import discrete_path, robot_path

    if ctx.quick:
        grid = generators.perfect_maze(3, 3, corridor=5, wall=2, seed=3)
        cfg = HarmonicConfig(array=(12, 12), blocks=(2, 2), pmax=64, iters=6)
        how_map, n_spread = "perfect_maze(3, 3, corridor=5, wall=2, seed=3)", 4
    else:
        grid = generators.perfect_maze(8, 8, corridor=10, wall=2, seed=3)
        cfg = HarmonicConfig(array=(51, 54), blocks=(2, 2), pmax=255, iters=6)
        how_map, n_spread = "perfect_maze(8, 8, corridor=10, wall=2, seed=3)", 10
    goals = [central_goal(grid.free, 0.9, 0.1), central_goal(grid.free, 0.1, 0.9)]
    starts = [s for s in spread_starts(grid.free, n_spread) if s not in goals]
    problem, r, dt = run_golden(cfg, grid.free, goals)
    rr, cc = grid.free.shape
    vals = r.values[:, :rr, :cc]
    ints = bignum.to_ints(vals)
    goal_mask = problem.sat[:rr, :cc]
    fr = ~problem.const[:rr, :cc] | goal_mask
    paths = [robot_path(ints, fr, goal_mask, s) for s in starts]
    disc = [discrete_path(ints, goal_mask, s) for s in starts]
    obstacle = problem.const[:rr, :cc] & ~goal_mask
    plot_potential(bignum.log2(vals, r.precision), obstacle, goal_mask, paths,
                   ctx.fig("figure1.png"),
                   title=f"{grid.rows}x{grid.cols} maze, two goals, {len(starts)} spread "
                         f"starts: {r.status} at p = {r.precision}", precision=r.precision)
    s = Section("figure1", "8. The paper's Fig. 1: trajectories on a 100 x 100 maze")
    s.how = [
        f"`sim.maps.generators.{how_map}` ({grid.rows} x {grid.cols}), two goals (free cells nearest "
        "(0.9, 0.1) and (0.1, 0.9) of the map), starts = `sim.planning.planner.spread_starts(free, "
        f"{n_spread})` (equally spread). Configuration: {cfg.describe()}; blocks * (pmax + 1) "
        f"= {cfg.n_blocks} * {cfg.pmax + 1} = {cfg.n_blocks * (cfg.pmax + 1)} <= 1024 words of "
        "a block RAM. Robot paths (decision module) drawn on the log2 potential."]
    reached = sum(p.reached for p in paths)
    dreached = sum(p.reached for p in disc)
    s.tables = [Table("Fig. 1 run", ["map", "config", "status", "final p", "sweeps",
                                     "block iterations", "cycles", "hardware ms", "starts",
                                     "robot reached", "discrete reached", "golden s"],
                      [[f"{grid.rows}x{grid.cols}", f"{cfg.blocks[0]}x{cfg.blocks[1]} of "
                        f"{cfg.rows}x{cfg.cols}, I={cfg.iters}", r.status, r.precision, r.sweeps,
                        r.block_iterations, r.cycles, r.cycles / (CLOCK_MHZ * 1e3),
                        len(starts), reached, dreached, dt]], "figure1")]
    s.figures = [("figure1.png", "Generated trajectories (log2 potential; red = reached a "
                  "goal, white = did not; stars = goals).")]
    s.findings = [f"{reached}/{len(starts)} robot paths and {dreached}/{len(starts)} discrete "
                  f"paths reach a goal; run {r.status} at p = {r.precision}."]
    s.data = {"map": how_map, "shape": [grid.rows, grid.cols], "goals": [list(g) for g in goals],
              "config": cfg.as_dict(), "status": r.status, "precision": r.precision,
              "sweeps": r.sweeps, "block_iterations": r.block_iterations, "cycles": r.cycles,
              "starts": len(starts), "robot_reached": reached, "discrete_reached": dreached}
    s.claims = [["Fig. 1 (100x100, two goals, spread starts)", "complete trajectories",
                 f"{reached}/{len(starts)} robot paths reach a goal ({r.status}, p = "
                 f"{r.precision})", "-"]]
    return s


EXPERIMENTS = [
    ("iterations", exp_iterations),
    ("contraction", exp_contraction),
    ("precision", exp_precision),
    ("increasing", exp_increasing),
    ("blocks", exp_blocks),
    ("speed", exp_speed),
    ("movingai", exp_movingai),
    ("figure1", exp_figure1),
]


# =============================================================================================
# Writing
# =============================================================================================
def _jsonable(o):
    if isinstance(o, dict):
        return {str(k): _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating, float)):
        v = float(o)
        return v if math.isfinite(v) else None
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return _jsonable(o.tolist())
    if isinstance(o, Path):
        return str(o)
    return o


def _write(ctx: Context, sections: list[Section], total_s: float) -> None:
    mode = "quick (tiny sizes: a pipeline check, not a result)" if ctx.quick else "full"
    md = ["# harmonic-hdl: the paper's experiments, rerun", "",
          f"Generated by `python -m sim.report --out {ctx.out}{' --quick' if ctx.quick else ''}` "
          f"({mode}) in {total_s:.0f} s on {platform.machine()} with {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, numpy {np.__version__}. Every number below is "
          "computed in this run by the golden model (`sim/golden/model.py`) and its cycle model "
          "(`hdl/params.py`), except the paper's own figures, quoted as the paper's. "
          "All numbers are also in `report.json`.", "",
          "## Summary: ours vs the paper", "",
          "| claim | paper | ours | ours / paper |", "|---|---|---|---|"]
    for s in sections:
        for c in s.claims:
            md.append("| " + " | ".join(str(x) for x in c) + " |")
    md.append("")
    md.append("| experiment | seconds |")
    md.append("|---|---|")
    for s in sections:
        md.append(f"| {s.title} | {s.seconds:.1f} |")
    md.append("")
    for s in sections:
        md += [f"## {s.title}", "", "**How it was produced.** " + " ".join(s.how), ""]
        for t in s.tables:
            md += [t.markdown(), ""]
        for f, cap in s.figures:
            md += [f"![{cap}]({f})", "", f"*Figure: {cap}*", ""]
        if s.findings:
            md += ["**What it shows.** " + " ".join(s.findings), ""]
    (ctx.out / "report.md").write_text("\n".join(md))
    js = {"mode": "quick" if ctx.quick else "full", "seconds": total_s,
          "machine": {"machine": platform.machine(), "processor": platform.processor(),
                      "cpus": os.cpu_count(), "python": platform.python_version(),
                      "numpy": np.__version__},
          "paper": PAPER,
          "summary": [dict(zip(["claim", "paper", "ours", "ratio"], c))
                      for s in sections for c in s.claims]}
    for s in sections:
        js[s.key] = {"title": s.title, "how": s.how, "seconds": s.seconds,
                     "tables": [t.as_json() for t in s.tables],
                     "figures": [f for f, _ in s.figures], "findings": s.findings, **s.data}
    (ctx.out / "report.json").write_text(json.dumps(_jsonable(js), indent=1) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sim.report",
                                 description="Rerun the paper's experiments; write DIR/report.md, "
                                             "DIR/report.json and figures.")
    ap.add_argument("--out", default="build/report", metavar="DIR")
    ap.add_argument("--quick", action="store_true", help="tiny sizes of every experiment")
    ap.add_argument("--only", default=None, metavar="NAME,...",
                    help="run only these experiments (" + ", ".join(k for k, _ in EXPERIMENTS)
                    + ")")
    args = ap.parse_args(argv)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"python -m sim.report: cannot create --out {out}: {exc.strerror}", file=sys.stderr)
        return 2
    chosen = EXPERIMENTS
    if args.only:
        want = [w.strip() for w in args.only.split(",") if w.strip()]
        unknown = [w for w in want if w not in dict(EXPERIMENTS)]
        if unknown:
            print(f"python -m sim.report: unknown experiment {unknown[0]!r}", file=sys.stderr)
            return 2
        chosen = [(k, f) for k, f in EXPERIMENTS if k in want]
    ctx = Context(out=out, quick=args.quick)
    t_all = time.perf_counter()
    sections = []
    _log(f"{'quick' if args.quick else 'full'} report into {out}")
    for i, (key, fn) in enumerate(chosen, 1):
        _log(f"experiment {key} ({i}/{len(chosen)}) ...")
        t0 = time.perf_counter()
        s = fn(ctx)
        s.seconds = time.perf_counter() - t0
        ctx.results[key] = s
        sections.append(s)
        _log(f"experiment {key}: {s.seconds:.1f} s")
    total = time.perf_counter() - t_all
    _write(ctx, sections, total)
    _log(f"wrote {out}/report.md and {out}/report.json in {total:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
