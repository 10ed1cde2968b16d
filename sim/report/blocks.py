"""Section 5: blocks + increasing precision vs plain iteration (paper: computation time divided
by 2 to 4, for a small I with early stop).

Every map runs in one block covering it and in smaller block shapes, for several I, with the
arithmetic schedule; the cycles and node updates are compared with plain Jacobi on the same
array at pmax and at the final precision. The fastest configuration that fits the block RAMs
is passed on to the speed experiment (:func:`fastest_fitting`, ``Context.fastest_fitting``).
"""

from __future__ import annotations

from hdl.params import RAM_DEPTH, arithmetic_schedule
from sim import golden
from sim.benchmarks import timed_jacobi
from sim.maps import generators, load_map
from sim.paper import PAPER
from sim.report.common import (DEFAULT, MOVINGAI, Context, Section, Table, figure, round_up,
                               save_figure)
from sim.report.runs import (blocked_config, central_goal, first_free, one_block_config,
                             run_golden)

__all__ = ["run", "fastest_fitting"]

#: Largest I counted as "small" in the comparison with the paper: the paper's own I.
SMALL_I = DEFAULT.iters
#: Keys of a baseline record in the JSON (kept as they were when pmax was always 255).
_BASELINE_KEYS = ["map", "shape", "final_p_increasing", "plain_it_255", "final_p",
                  "plain_it_final_p", "block_iterations", "cycles", "plain_s_255",
                  "plain_s_final_p"]


def _maps(quick: bool):
    """(name, free, goal, block shapes) of every map, the values of I and pmax."""
    if quick:
        g = generators.perfect_maze(3, 4, corridor=4, wall=2, seed=1)
        maps = [("maze 3x4 cells, corridor 4", g.free, first_free(g.free), [(6, 12), (12, 24)])]
        return maps, (1, 6), 64
    g = generators.perfect_maze(6, 7, corridor=8, wall=2, seed=1)
    maps = [("maze 62x72 (6x7 cells, corridor 8)", g.free, first_free(g.free),
             [(33, 36), (21, 24), (12, 12)])]
    cr, cc = DEFAULT.cluster
    for name in ("arena", "den009d", "AR0402SR"):
        grid = load_map(MOVINGAI / f"{name}.map")
        r, c = grid.free.shape
        # Halves and thirds of the map, rounded up to whole clusters.
        shapes = [(round_up(-(-r // 2), cr), round_up(-(-c // 2), cc)),
                  (round_up(-(-r // 3), cr), round_up(-(-c // 3), cc))]
        maps.append((name, grid.free, central_goal(grid.free), shapes))
    return maps, (1, 2, 3, 6, 12, 24), DEFAULT.pmax


def _baselines(free, goal, pmax: int, sched) -> tuple[dict, object, list]:
    """Plain Jacobi to the fixed point at pmax and at the final precision of the increasing
    run of one block: the baselines, that run's config, and the baseline table row."""
    one = one_block_config(free.shape, pmax, sched, iters=DEFAULT.iters)
    _, r_inc1, _ = run_golden(one, free, [goal])
    baselines = {}
    for label, p in (("pmax", pmax), ("final p", r_inc1.precision)):
        if p in {b["p"] for b in baselines.values()}:
            baselines[label] = dict(next(b for b in baselines.values() if b["p"] == p))
            continue
        prob = golden.prepare(free, [goal], one_block_config(free.shape, p, (p,)))
        K, seconds = timed_jacobi(prob.const, prob.sat, p)
        baselines[label] = {"p": p, "iterations": K, "seconds": seconds}
    row = [list(free.shape), r_inc1.precision, baselines["pmax"]["iterations"],
           baselines["final p"]["p"], baselines["final p"]["iterations"],
           r_inc1.block_iterations, r_inc1.cycles,
           baselines["pmax"]["seconds"], baselines["final p"]["seconds"]]
    return baselines, one, row


def _record(name: str, cfg, I: int, baselines: dict, free, goal, data: list) -> dict:
    """One blocked run with its gains over the baselines and over one block (same I)."""
    _, r, dt = run_golden(cfg, free, [goal])
    env = cfg.env_shape[0] * cfg.env_shape[1]
    rec = {"map": name, "array": list(cfg.array), "blocks": list(cfg.blocks),
           "I": I, "hardware_fits": cfg.hardware, "status": r.status,
           "final_precision": r.precision, "sweeps": r.sweeps,
           "block_iterations": r.block_iterations, "cycles": r.cycles,
           "node_updates": r.block_iterations * cfg.rows * cfg.cols, "seconds": dt}
    for label, b in baselines.items():
        # Same array, plain Jacobi at that precision over all blocks: every iteration
        # visits the B blocks once (enter + p + 2 cycles + decide each).
        same = b["iterations"] * cfg.n_blocks * cfg.visit_cycles(b["p"], 1)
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
    return rec


def _measure(maps, I_values, pmax: int, sched):
    """All runs: records, table rows, baseline rows."""
    data, rows, base_rows = [], [], []
    for name, free, goal, shapes in maps:
        baselines, one, base_row = _baselines(free, goal, pmax, sched)
        base_rows.append([name] + base_row)
        for shape in [one.array] + list(shapes):
            for I in I_values:
                if tuple(shape) == tuple(one.array):
                    cfg = one_block_config(free.shape, pmax, sched, iters=I)
                else:
                    cfg = blocked_config(free.shape, shape, pmax, sched, iters=I)
                rec = _record(name, cfg, I, baselines, free, goal, data)
                data.append(rec)
                rows.append([name, f"{cfg.blocks[0]}x{cfg.blocks[1]} of "
                             f"{cfg.rows}x{cfg.cols}", I, cfg.hardware, rec["status"],
                             rec["final_precision"], rec["block_iterations"],
                             rec["node_updates"], rec["cycles"],
                             rec["cycle_gain_pmax"], rec["cycle_gain_final_p"],
                             rec["update_gain_pmax"], rec["update_gain_final_p"],
                             rec["update_gain_vs_one_block"]])
    return data, rows, base_rows


def fastest_fitting(runs: list[dict], baselines: list[dict]) -> list[dict]:
    """Per map, the run with the fewest cycles among those that fit the block RAMs and end
    complete, with the plain-Jacobi baseline at its final precision.

    Parameters
    ----------
    runs : list of dict
        The ``runs`` of this section's data.
    baselines : list of dict
        The ``baselines`` of this section's data.

    Returns
    -------
    list of dict
        ``map``, ``blocks``, ``array``, ``I``, ``cycles``, ``final_precision``,
        ``plain_iterations_at_final_p`` and ``exact_plain_final_p_s`` (measured here).
    """
    base = {b["map"]: b for b in baselines}
    out = []
    for name in dict.fromkeys(r["map"] for r in runs):
        fits = [r for r in runs if r["map"] == name and r["hardware_fits"]
                and r["status"] == "complete"]
        if not fits:
            continue
        best = min(fits, key=lambda r: r["cycles"])
        out.append({"map": name, "blocks": best["blocks"], "array": best["array"],
                    "I": best["I"], "cycles": best["cycles"],
                    "final_precision": best["final_precision"],
                    "plain_iterations_at_final_p": base[name]["plain_it_final_p"],
                    "exact_plain_final_p_s": base[name]["plain_s_final_p"]})
    return out


def _plot(data: list[dict], maps, I_values, pmax: int, path) -> None:
    lo, hi = PAPER["blocks_increasing_gain"]
    fig, axes = figure(1, 2, figsize=(11, 4.6), sharex=True)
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
        ax.axhspan(lo, hi, color="r", alpha=0.08, label=f"paper: {lo:g}-{hi:g}x")
        ax.axhline(1.0, color="k", lw=0.6)
        ax.set_xlabel("I (iterations per block visit at most)")
    axes[1].set_yscale("log")
    axes[0].set_ylabel("cycle gain vs plain Jacobi at the final p (same array)")
    axes[1].set_ylabel(f"cycle gain vs plain Jacobi at pmax = {pmax} (same array)")
    axes[0].legend(fontsize=6, ncol=2)
    save_figure(fig, path)


def run(ctx: Context) -> Section:
    """Section 5 (``blocks``); sets ``ctx.fastest_fitting`` for the speed experiment."""
    maps, I_values, pmax = _maps(ctx.quick)
    sched = arithmetic_schedule(pmax)
    data, rows, base_rows = _measure(maps, I_values, pmax, sched)
    _plot(data, maps, I_values, pmax, ctx.fig("blocks_gain.png"))
    lo, hi = PAPER["blocks_increasing_gain"]
    cr, cc = DEFAULT.cluster
    s = Section("blocks", "5. Blocks + increasing precision vs one block at pmax")
    s.how = [
        f"Golden model with the arithmetic schedule {','.join(map(str, sched))} (T = 8, "
        f"pmax = {pmax}), early stop, I in {', '.join(map(str, I_values))}, for one block "
        f"covering the map and several smaller block shapes (multiples of the {cr}x{cc} "
        "cluster; the map is padded with obstacles to whole blocks). Configurations with "
        f"blocks * (pmax + 1) > {RAM_DEPTH} do not fit the block RAMs ('fits' = no): they are "
        "golden-model studies (`hardware=False`). Baselines, plain Jacobi (`sim.golden.jacobi`) "
        f"from zero to the fixed point on the whole map: (a) at pmax = {pmax}; (b) at the final "
        "precision the increasing run reached with one block (the least precision of the "
        "schedule that is complete, which a fixed-precision user would have to know in "
        "advance). Gains: **cycles** = the same array (same block shape) iterating plain "
        "Jacobi over all B blocks, K_plain * B * (cycles of a one-iteration block visit: "
        "enter, p + 2, decide), divided by the run's "
        "cycles; **node updates** = K_plain * (nodes of the padded environment) divided by "
        "block_iterations * (nodes of a block). Maps: `perfect_maze(6, 7, corridor=8, wall=2, "
        "seed=1)` (goal: top-left free cell), MovingAI arena, den009d, AR0402SR (goal: free "
        "cell nearest the centre)."]
    s.tables = [
        Table("Plain Jacobi baselines (one block covering the map)",
              ["map", "shape", f"final p (increasing, 1 block, I={DEFAULT.iters})",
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
    small = [r for r in data if r["I"] <= SMALL_I and r["blocks"] != [1, 1]
             and r["status"] == "complete"]
    multi = [r for r in data if r["blocks"] != [1, 1] and r["status"] == "complete"]
    cg = [r["cycle_gain_pmax"] for r in small]
    cgf = [r["cycle_gain_final_p"] for r in small]
    ug = [r["update_gain_final_p"] for r in small]
    best_I = {}
    for r in multi:
        k = (r["map"], tuple(r["array"]))
        if k not in best_I or r["cycles"] < best_I[k]["cycles"]:
            best_I[k] = r
    by_shape = {}
    for r in small:
        nb = r["blocks"][0] * r["blocks"][1]
        by_shape.setdefault(nb, []).append(r["update_gain_vs_one_block"])
    s.findings = [
        f"Several blocks, I <= {SMALL_I}, against plain Jacobi at the final precision (the fair "
        f"baseline): {min(cgf):.2f}x to {max(cgf):.2f}x fewer cycles on the same array and "
        f"{min(ug):.2f}x to {max(ug):.2f}x fewer node updates; the paper reports {lo:g}x to "
        f"{hi:g}x. Against plain Jacobi at pmax = {pmax}: {min(cg):.2f}x to {max(cg):.2f}x, "
        f"large because these maps need only {min(b[2] for b in base_rows)} to "
        f"{max(b[2] for b in base_rows)} bits and a fixed {pmax}-bit run pays for all {pmax} "
        "(and converges slower to its finer fixed point).",
        "The blocks alone (node updates of one block covering the map divided by the "
        "blocked run's, same schedule and I): "
        + ", ".join(f"{nb} blocks: {min(v):.2f}x to {max(v):.2f}x"
                    for nb, v in sorted(by_shape.items()))
        + ". Iterating a block on its own with early stop saves updates where parts of the map "
          "are still, and more so with smaller blocks, up to a point. The best I per map and "
          "shape is " + ", ".join(sorted({str(v["I"]) for v in best_I.values()}, key=int))
        + "; large I wastes iterations in blocks whose borders are stale, as the paper says "
          "('provided that I is not too large')."]
    baselines = [dict(zip(_BASELINE_KEYS, b)) for b in base_rows]
    s.data = {"pmax": pmax, "schedule": list(sched), "runs": data, "baselines": baselines}
    s.claims = [["blocks + increasing precision vs plain iteration",
                 f"computation time divided by {lo:g} to {hi:g} (small I, early stop)",
                 f"vs plain Jacobi at the final p: cycles (same array) / {min(cgf):.2f} .. "
                 f"{max(cgf):.2f}, node updates / {min(ug):.2f} .. {max(ug):.2f}; vs plain "
                 f"Jacobi at pmax {pmax}: cycles / {min(cg):.2f} .. {max(cg):.2f} "
                 f"(blocks, I <= {SMALL_I})",
                 f"fair baseline: best {max(cgf):.2f}x = {max(cgf) / lo:.2f}x the paper's low end "
                 f"({'below' if max(cgf) < lo else 'above'}); vs {pmax} bits: "
                 f"{min(cg) / lo:.2f}x its low end .. {max(cg) / hi:.2f}x its high end"]]
    ctx.fastest_fitting = fastest_fitting(data, baselines)
    return s
