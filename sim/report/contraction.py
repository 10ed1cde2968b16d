"""Section 2: the contraction coefficient (paper: gamma ~ 1 - (pi^2/4)(1/N^2 + 1/M^2)).

The error of float64 Jacobi in N x M empty rooms, against the directly solved fixed point:
its asymptotic decay rate is compared with the paper's gamma and with the exact largest
eigenvalue of the Jacobi matrix.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import sparse
from scipy.sparse import linalg as splinalg

from sim.benchmarks import float64_step
from sim.paper import PAPER, contraction_gamma
from sim.report.common import Context, Section, Table, compare, figure, fit_line, save_figure

__all__ = ["run", "measure_rate"]


def _room_with_wall_goal(n: int, m: int):
    """n x m free interior, walls around, the goal in the middle of the top wall."""
    free = np.zeros((n + 2, m + 2), dtype=bool)
    free[1:-1, 1:-1] = True
    goal = ((m + 1) // 2, 0)
    free[0, goal[0]] = True
    return free, goal


def measure_rate(n: int, m: int, hi: float = 1e-3, lo: float = 1e-11) -> dict:
    """Asymptotic convergence rate of float64 Jacobi in an ``n`` x ``m`` empty room.

    Parameters
    ----------
    n, m : int
        Rows and columns of the free interior.
    hi, lo : float
        The window of relative errors the rate is fitted in (past the transient, above the
        float64 noise).

    Returns
    -------
    dict
        ``rate_slope`` (exp of the fitted slope of log e_k), ``rate_two_step``,
        ``gamma_paper``, ``lambda_exact`` and the iteration counts.
    """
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
    step = float64_step(const, sat)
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
    fit = fit_line(ks[win], np.log(errs[win]))
    rate = math.exp(fit["slope"])
    tail = errs[win]
    two_step = math.sqrt(tail[-1] / tail[-3]) if len(tail) >= 3 else float("nan")
    return {"N": n, "M": m, "rate_slope": rate, "rate_two_step": two_step,
            "gamma_paper": contraction_gamma(n, m),
            "lambda_exact": lam, "iterations_in_window": int(win.sum()),
            "iterations": int(len(errs))}


def _plot(data: list[dict], path) -> None:
    fig, ax = figure(figsize=(6.2, 4.4))
    x = np.array([1 - d["gamma_paper"] for d in data])
    ax.loglog(x, [1 - d["rate_slope"] for d in data], "o", label="measured 1 - rate (float64)")
    ax.loglog(x, [1 - d["lambda_exact"] for d in data], "x", label="1 - (cos(pi/(N+1)) + "
              "cos(pi/(M+1)))/2")
    xs = np.geomspace(x.min() / 1.5, x.max() * 1.5, 20)
    ax.loglog(xs, xs, "k-", lw=0.8, label="1 - gamma (paper's formula)")
    for d, xi in zip(data, x):
        ax.annotate(f"{d['N']}x{d['M']}", (xi, 1 - d["rate_slope"]), fontsize=7,
                    xytext=(4, -8), textcoords="offset points")
    ax.set_xlabel(f"1 - gamma,  gamma = {PAPER['contraction_gamma']}")
    ax.set_ylabel("1 - measured convergence rate")
    ax.legend(fontsize=8)
    ax.set_title("contraction: measured vs the paper's gamma", fontsize=9)
    save_figure(fig, path)


def run(ctx: Context) -> Section:
    """Section 2 (``contraction``): measured rates vs the paper's gamma."""
    sizes = ((6, 6), (10, 10), (8, 24)) if ctx.quick else \
        ((8, 8), (16, 16), (32, 32), (48, 48), (64, 64), (96, 96), (16, 64), (32, 96), (8, 128))
    data = [measure_rate(n, m) for n, m in sizes]
    rows = []
    for d in data:
        d["ratio_to_paper"] = (1 - d["rate_slope"]) / (1 - d["gamma_paper"])
        d["ratio_to_exact"] = (1 - d["rate_slope"]) / (1 - d["lambda_exact"])
        rows.append([f"{d['N']}x{d['M']}", d["rate_slope"], d["rate_two_step"], d["gamma_paper"],
                     d["lambda_exact"], 1 - d["rate_slope"], 1 - d["gamma_paper"],
                     d["ratio_to_paper"], d["ratio_to_exact"]])
    _plot(data, ctx.fig("contraction.png"))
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
    s.claims = [["contraction coefficient", f"gamma ~ {PAPER['contraction_gamma']}",
                 f"(1 - measured)/(1 - gamma) = {min(ratios):.3f} .. {max(ratios):.3f} "
                 f"({big['N']}x{big['M']}: {big['ratio_to_paper']:.3f})",
                 compare(big["ratio_to_paper"], 1.0)]]
    return s
