"""Section 1: iterations to converge vs the number of nodes (paper: linear).

Plain exact Jacobi at one precision to its fixed point on generated maps of growing size;
least-squares lines against the nodes, against L^2 and against the inverse spectral gap
1/(1 - lambda_max) of the Jacobi matrix, which is what the count really follows.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy import sparse
from scipy.sparse import linalg as splinalg

from sim import golden
from sim.maps import generators
from sim.paper import PAPER
from sim.report.common import Context, Section, Table, figure, fit_line, save_figure
from sim.report.runs import central_goal, goal_distance, one_block_config

__all__ = ["run", "jacobi_eigenvalue"]

#: Precision of the runs: high enough that open rooms have no stuck node.
PRECISION = 64
SEED = 1


def jacobi_eigenvalue(const: np.ndarray) -> float:
    """Largest eigenvalue of the Jacobi iteration matrix on the free nodes.

    Parameters
    ----------
    const : ndarray of bool
        Constant nodes (obstacles and goals); the others are the free nodes.

    Returns
    -------
    float
        The contraction rate of plain Jacobi on this map (the matrix is symmetric).
    """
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
        # Too small for ARPACK (eigsh); a dense solve is exact here.
        return float(np.linalg.eigvalsh(A.toarray()).max())
    return float(splinalg.eigsh(A, k=1, which="LA", tol=1e-10, return_eigenvectors=False,
                                maxiter=100000)[0])


def _linear_word(r2: float) -> str:
    return "linear" if r2 >= 0.95 else "roughly linear" if r2 >= 0.8 else "not linear"


def _maps(quick: bool) -> list[tuple]:
    """(family, size, free, goal) of every map, sizes growing within a family."""
    if quick:
        room_sizes, rand_sizes, maze_cells = (6, 10, 14), (8, 12, 16), (3, 5, 7)
    else:
        room_sizes = (8, 16, 24, 32, 48, 64, 80, 96)
        rand_sizes = (10, 20, 30, 40, 60, 80, 100)
        maze_cells = (4, 8, 12, 16, 24, 32, 40, 48)
    families = []
    for n in room_sizes:
        g = generators.empty_room(n + 2, n + 2)
        families.append(("empty room", f"{n}x{n}", g.free, central_goal(g.free)))
    for density, label in ((0.05, "random 5 %"), (0.2, "random 20 %")):
        for n in rand_sizes:
            g = generators.random_obstacles(n, n, density, seed=SEED)
            families.append((label, f"{n}x{n}", g.free, central_goal(g.free)))
    for k in maze_cells:
        g = generators.perfect_maze(k, k, corridor=1, wall=1, seed=SEED)
        families.append(("perfect maze", f"{g.rows}x{g.cols}", g.free, central_goal(g.free)))
    return families


def _measure(families, p: int) -> tuple[list[dict], list[list]]:
    """Iterations, nodes, L and lambda_max of every map: the records and the table rows."""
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
        lam = jacobi_eigenvalue(prob.const)
        rec = {"family": fam, "size": size, "nodes": nodes, "L": L, "iterations": it,
               "nonzero_share": nonzero / max(1, nodes), "stuck": stuck, "seconds": dt,
               "goal": list(goal), "lambda_max": lam, "inv_one_minus_lambda": 1 / (1 - lam)}
        data.append(rec)
        rows.append([fam, size, nodes, L, 1 / (1 - lam), it, it * (1 - lam),
                     rec["nonzero_share"], stuck])
    return data, rows


def _fits(data: list[dict]) -> dict:
    """Per family: lines of the iterations against nodes, L^2 and 1/(1 - lambda_max)."""
    fits = {}
    for fam in dict.fromkeys(r["family"] for r in data):
        d = [r for r in data if r["family"] == fam]
        it = [r["iterations"] for r in d]
        fits[fam] = {"vs_nodes": fit_line([r["nodes"] for r in d], it),
                     "vs_L2": fit_line([r["L"] ** 2 for r in d], it),
                     "vs_inv_gap": fit_line([r["inv_one_minus_lambda"] for r in d], it)}
    return fits


def _plot(data: list[dict], fits: dict, p: int, path) -> None:
    fig, ax = figure(1, 2, figsize=(11, 4.2))
    for k, (fam, f) in enumerate(fits.items()):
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
    save_figure(fig, path)


def run(ctx: Context) -> Section:
    """Section 1 (``iterations``): iterations to the fixed point vs nodes."""
    p = PRECISION
    data, rows = _measure(_maps(ctx.quick), p)
    fits = _fits(data)
    fams = list(fits)
    fit_rows = [[fam, f["vs_nodes"]["slope"], f["vs_nodes"]["intercept"], f["vs_nodes"]["r2"],
                 f["vs_L2"]["r2"], f["vs_inv_gap"]["slope"], f["vs_inv_gap"]["r2"],
                 f["vs_nodes"]["n"]] for fam, f in fits.items()]
    _plot(data, fits, p, ctx.fig("iterations_vs_nodes.png"))

    s = Section("iterations", "1. Iterations to converge vs number of nodes")
    s.how = [
        f"Plain Jacobi (`sim.golden.jacobi`, exact integers) at the fixed precision p = {p}, "
        "from all-zero free nodes until an iteration changes nothing (the count includes that "
        "last, unchanged iteration). One goal: the free cell of the largest component nearest "
        "the map centre. Maps: `sim.maps.generators.empty_room(n+2, n+2)` (n x n interior), "
        f"`random_obstacles(n, n, density, seed={SEED})` with density 0.05 and 0.2 "
        "(unreachable cells loaded as obstacles), `perfect_maze(k, k, corridor=1, wall=1, "
        f"seed={SEED})`. Nodes = free nodes connected to the goal (goal excluded). L = BFS "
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
    gap_fit = fit_line([r["inv_one_minus_lambda"] for r in non_maze],
                       [r["iterations"] for r in non_maze])
    bits_per_cell = PAPER["corridor_bits_per_cell"]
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
        f"Perfect mazes with 1-wide corridors at p = {p}: the potential decays by about "
        f"{bits_per_cell:.1f} bits per corridor cell, so only the part within about "
        f"{p / bits_per_cell:.0f} cells of the goal holds non-zero values "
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
