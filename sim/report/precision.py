"""Section 3: the precision needed for completeness (paper: O(L) in a 1-wide corridor of
length L, about log L in likely environments).

The least single-level precision with no stuck node (:func:`sim.report.runs.min_bits`) on
corridors, rooms, random maps, mazes and the bundled maps, against L.
"""

from __future__ import annotations

import math
import time

import numpy as np

from sim import golden
from sim.maps import generators, load_map, read_scen
from sim.paper import PAPER
from sim.report.common import (MAPS, MOVINGAI, Context, Section, Table, compare, figure,
                               fit_line, round_up, save_figure)
from sim.report.runs import (central_goal, first_free, goal_distance, min_bits,
                             one_block_config, scenario_file)

__all__ = ["run", "corridor_bits_per_cell"]

#: Precision of the preparation run that tells the reachable cells (any precision would do).
_PREPARE_BITS = 64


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
        scen = scenario_file(path.stem)
        if scen:
            goal = read_scen(scen)[-1].goal
        else:
            goal = central_goal(grid.free)
        out.append((path.stem, grid.free, goal))
    ros = MAPS / "ros" / "lse_arena.yaml"
    if ros.exists():
        grid = load_map(ros)
        out.append(("lse_arena (ROS)", grid.free, central_goal(grid.free)))
    return out


def _maps(q: bool) -> list[tuple]:
    """(family, name, free, goal) of every map."""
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
    return cases


def _measure(cases) -> tuple[list[dict], list[list]]:
    """L and the minimum bits of every map: the records and the table rows."""
    data, rows = [], []
    for fam, name, free, goal in cases:
        cfg = one_block_config(free.shape, _PREPARE_BITS, (_PREPARE_BITS,))
        prob = golden.prepare(free, [goal], cfg)
        reach = ~prob.const[: free.shape[0], : free.shape[1]] | prob.sat[: free.shape[0],
                                                                          : free.shape[1]]
        L = goal_distance(reach, [goal])
        t0 = time.perf_counter()
        mb = min_bits(reach, [goal], start=max(16, round_up(int(1.2 * L), 8))
                      if fam.startswith("corridor w=1") else 16)
        dt = time.perf_counter() - t0
        rec = {"family": fam, "map": name, "free": int(reach.sum()), "L": L, **mb,
               "seconds": dt, "goal": list(goal)}
        rec["bits_per_cell"] = mb["bits"] / L if mb["bits"] and L else None
        data.append(rec)
        rows.append([fam, name, rec["free"], L, mb["bits"], rec["bits_per_cell"],
                     math.log2(L) if L > 0 else None, mb["probes"]])
    return data, rows


def _fits(data: list[dict]) -> dict:
    """Per family: lines of the bits against L and against log2 L."""
    fits = {}
    for fam in dict.fromkeys(r["family"] for r in data):
        d = [r for r in data if r["family"] == fam and r["bits"]]
        fits[fam] = {"vs_L": fit_line([r["L"] for r in d], [r["bits"] for r in d]),
                     "vs_log2L": fit_line([math.log2(max(1, r["L"])) for r in d],
                                          [r["bits"] for r in d])}
    return fits


def _plot(data: list[dict], fits: dict, path) -> None:
    paper_bits = PAPER["corridor_bits_per_cell"]
    fig, ax = figure(figsize=(7.5, 5))
    markers = {"corridor w=1": "o", "corridor w=2": "s", "corridor w=3": "^",
               "empty room": "D", "rooms (7, doors 2)": "v", "random 5 %": "X",
               "random 20 %": "P", "perfect maze (1-wide)": "h", "MovingAI/ROS": "*"}
    for fam in fits:
        d = [r for r in data if r["family"] == fam and r["bits"]]
        ax.plot([r["L"] for r in d], [r["bits"] for r in d], markers.get(fam, "o"), label=fam,
                ms=7 if fam == "MovingAI/ROS" else 5)
    Ls = np.array([r["L"] for r in data if r["L"] > 0])
    xs = np.geomspace(max(2, Ls.min()), Ls.max() * 1.1, 50)
    ax.plot(xs, paper_bits * xs, "k-", lw=0.8, label=f"{paper_bits:.1f} L (1-wide corridor)")
    ax.plot(xs, 4 * np.log2(xs), "k--", lw=0.8, label="4 log2 L (reference)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("L = longest BFS distance from the goal")
    ax.set_ylabel("minimum precision for completeness (bits)")
    ax.legend(fontsize=7)
    ax.set_title("precision needed vs L", fontsize=9)
    save_figure(fig, path)


def run(ctx: Context) -> Section:
    """Section 3 (``precision``): minimum bits for completeness vs L."""
    data, rows = _measure(_maps(ctx.quick))
    fits = _fits(data)
    fit_rows = []
    for fam, f in fits.items():
        theory = corridor_bits_per_cell(int(fam[-1])) if fam.startswith("corridor") else None
        fit_rows.append([fam, f["vs_L"]["slope"], f["vs_L"]["intercept"], f["vs_L"]["r2"],
                         theory, f["vs_log2L"]["slope"], f["vs_log2L"]["r2"]])
    _plot(data, fits, ctx.fig("precision_vs_L.png"))
    paper_bits = PAPER["corridor_bits_per_cell"]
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
    s.figures = [("precision_vs_L.png", f"Minimum bits vs L (log-log) with the "
                  f"{paper_bits:.1f} L line of a 1-wide corridor and a log2 L reference.")]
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
        f"paper's log2(1/(2 - sqrt 3)) = {paper_bits:.3f}: O(L) bits. "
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
           f"for cluttered ones we find O(L) bits with a constant below {paper_bits:.1f}."
           if linear else
           "The paper's 'about log L in likely environments' holds for these maps.")]
    s.data = {"maps": data, "fits": fits, "closer_to_log": loglike, "closer_to_linear": linear}
    s.claims = [
        ["precision, 1-wide corridor", f"O(L): {paper_bits:.2f} bits per cell",
         f"{c1['slope']:.3f} bits per cell (R^2 {c1['r2']:.4f})",
         compare(c1["slope"], paper_bits)],
        ["precision, likely environments", "about log L bits",
         ("log-like: " + ", ".join(f"{f} ({fits[f]['vs_log2L']['slope']:.1f} bits per doubling "
                                   f"of L)" for f in loglike) + "; " if loglike else "")
         + ("linear in L: " + ", ".join(f"{f} ({fits[f]['vs_L']['slope']:.2f} bits per cell)"
                                       for f in linear) if linear else ""),
         "holds for open maps only" if linear else "holds"],
    ]
    return s
