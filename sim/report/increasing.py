"""Section 4: increasing precision alone vs one fixed precision (paper: about 2x when very
large precisions are needed).

One block covering the map, pmax = the bits the map needs (and twice that); the cycles of
arithmetic and doubling schedules against the single level pmax.
"""

from __future__ import annotations

import numpy as np

from hdl.params import MIN_PRECISION, arithmetic_schedule
from sim.maps import generators, load_map, read_scen
from sim.paper import PAPER
from sim.report.common import (DEFAULT, MOVINGAI, Context, Section, Table, compare, figure,
                               save_figure)
from sim.report.runs import first_free, min_bits, one_block_config, run_golden, scenario_file

__all__ = ["run", "schedules"]


def schedules(pmax: int) -> list[tuple[str, tuple[int, ...]]]:
    """The schedules compared, by name: the single level first (the baseline), then
    arithmetic for several T, doubling from 8, and pmax/8, pmax/4, pmax/2, pmax."""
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


def _maps(quick: bool) -> list[tuple]:
    """(name, free, goal) of every map; all but the quick ones need more than 100 bits."""
    if quick:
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
        goal = read_scen(scenario_file("maze-32-32-2"))[-1].goal
        maps.append(("MovingAI maze-32-32-2", g.free, goal))
        g = generators.rooms(64, 64, 7, door=1, seed=1)
        maps.append(("rooms 64x64 (7, doors 1)", g.free, first_free(g.free)))
    return maps


def _measure(maps) -> tuple[list[dict], list[list]]:
    """Every schedule at pmax = need and 2 x need on every map: records and table rows."""
    rows, data = [], []
    for name, free, goal in maps:
        mb = min_bits(free, [goal])
        need = mb["bits"]
        for label, pmax in (("tight", need), ("2x", 2 * need)):
            base = None
            for sname, sched in schedules(pmax):
                cfg = one_block_config(free.shape, pmax, sched, iters=DEFAULT.iters)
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
    return data, rows


def _plot(data: list[dict], path) -> None:
    gain = PAPER["increasing_precision_gain"]
    fig, ax = figure(figsize=(8, 4.4))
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
    ax.axhline(gain, color="r", ls="--", lw=0.8, label=f"paper: {gain:g}x")
    ax.set_xticks(np.arange(len(names)) + 0.4 - width / 2)
    ax.set_xticklabels(names, rotation=20, ha="right", fontsize=7)
    ax.set_ylabel("cycles at fixed pmax / cycles with the schedule")
    ax.set_title("increasing precision alone, one block, pmax = bits needed", fontsize=9)
    ax.legend(fontsize=6, ncol=2)
    save_figure(fig, path)


def run(ctx: Context) -> Section:
    """Section 4 (``increasing``): schedules vs the single level pmax, one block."""
    data, rows = _measure(_maps(ctx.quick))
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
    _plot(data, ctx.fig("increasing_precision.png"))
    gain = PAPER["increasing_precision_gain"]
    cr, cc = DEFAULT.cluster
    s = Section("increasing", "4. Increasing precision alone vs one fixed precision")
    s.how = [
        f"One block covering the map (the array rounded up to whole {cr}x{cc} clusters), "
        f"I = {DEFAULT.iters}. pmax "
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
        f"paper's {gain:g}x. The paper's argument (each level costs iterations in proportion to "
        "the bits it adds, so the cycles go as the sum of p_i (p_i - p_{i-1}), about pmax^2 / 2) "
        f"gives {gain:g}x; here, with T = 8, the levels take "
        f"{min(extra_it):.2f}x to {max(extra_it):.2f}x the iterations of the single level "
        f"(every level must propagate its new low bits across the whole map again) at an "
        f"average word of {min(mean_p):.2f} to {max(mean_p):.2f} pmax, and the two effects "
        f"leave less than {gain:g}x. More levels (T = 16, 32) make it worse.",
        "pmax = twice the need ('2x', what a user without an oracle would set): "
        f"{min(loose):.2f}x to {max(loose):.2f}x, mostly because a schedule stops at the first "
        "complete level below pmax, which a single level cannot do."
        if loose else ""]
    s.data = {"runs": data, "best_arithmetic_gain_per_map":
              {f"{k[0]} ({k[1]})": v["gain"] for k, v in by_map.items()}}
    s.claims = [["increasing precision alone",
                 f"about {gain:g}x when very large precisions are needed",
                 f"best arithmetic schedule {min(arith_best):.2f}x .. {max(arith_best):.2f}x "
                 f"per map (one block, pmax = bits needed); "
                 + (f"{min(loose):.2f}x .. {max(loose):.2f}x with pmax = 2x the need"
                    if loose else ""), compare(max(arith_best), gain)]]
    return s
