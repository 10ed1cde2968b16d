"""Section 7: the public MovingAI benchmark (no paper figure).

Scenarios spread over each bundled map's scenario file, one golden-model run per scenario in
the paper's configuration; do the discrete ascent and the robot (decision module) reach the
goal, and how long is the robot's path against the scenario's optimum?
"""

from __future__ import annotations

import numpy as np

from hdl.params import CLOCK_MHZ
from sim.golden import bignum
from sim.maps import load_map, read_scen
from sim.planning.planner import trace_paths
from sim.report.common import DEFAULT, MOVINGAI, Context, Section, Table, figure, save_figure
from sim.report.runs import blocked_config, run_golden, scenario_file

__all__ = ["run"]


def _scenarios(name: str, per_map: int) -> tuple:
    """The map, its scenario file and ``per_map`` scenarios spread evenly over the file (so
    that every length bucket is sampled)."""
    scen_path = scenario_file(name)
    grid = load_map(MOVINGAI / f"{name}.map")
    scen = read_scen(scen_path)
    idx = np.linspace(0, len(scen) - 1, per_map).round().astype(int)
    return grid, scen_path, [scen[i] for i in dict.fromkeys(idx.tolist())]


def _map_summary(name: str, per_map: int) -> tuple[dict, list]:
    """Every chosen scenario of one map: the map's summary record and its table row."""
    grid, scen_path, chosen = _scenarios(name, per_map)
    cfg = blocked_config(grid.free.shape, DEFAULT.array, DEFAULT.pmax, None, DEFAULT.iters)
    recs = []
    for sc in chosen:
        problem, r, dt = run_golden(cfg, grid.free, [sc.goal])
        rr, cc = grid.free.shape
        ints = bignum.to_ints(r.values[:, :rr, :cc])
        [(dp, rp)] = trace_paths(ints, problem, [sc.start])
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
    n = len(recs)
    row = [name, f"{grid.rows}x{grid.cols}", n, f"{summary['complete']}/{n}",
           f"{summary['discrete_reached']}/{n}", f"{summary['robot_reached']}/{n}",
           summary["ratio_mean"], summary["ratio_min"], summary["ratio_max"],
           summary["precision_mean"], summary["precision_max"],
           summary["cycles_mean"] / (CLOCK_MHZ * 1e6) * 1e3]
    return summary, row


def _plot(data: list[dict], path) -> None:
    fig, ax = figure(figsize=(8, 4))
    ax.boxplot([[x["ratio"] for x in d["runs"] if x["ratio"] is not None] or [np.nan]
                for d in data], showmeans=True)
    ax.set_xticks(np.arange(1, len(data) + 1))
    ax.set_xticklabels([d["map"] for d in data], rotation=20, ha="right", fontsize=8)
    ax.axhline(1.0, color="k", lw=0.6)
    ax.set_ylabel("robot path length / optimal octile length")
    ax.set_title("MovingAI scenarios: path-length ratio of the robot path", fontsize=9)
    save_figure(fig, path)


def run(ctx: Context) -> Section:
    """Section 7 (``movingai``): MovingAI scenarios in the paper's configuration."""
    per_map = 3 if ctx.quick else 10
    names = ["empty-8-8", "maze-32-32-2"] if ctx.quick else \
        ["empty-8-8", "empty-32-32", "maze-32-32-2", "random-32-32-10", "room-32-32-4",
         "lak105d", "den009d", "arena"]
    pmax = DEFAULT.pmax
    data, rows = [], []
    for name in names:
        summary, row = _map_summary(name, per_map)
        data.append(summary)
        rows.append(row)
    _plot(data, ctx.fig("movingai_ratio.png"))
    tot = sum(d["scenarios"] for d in data)
    disc = sum(d["discrete_reached"] for d in data)
    rob = sum(d["robot_reached"] for d in data)
    all_ratios = [x["ratio"] for d in data for x in d["runs"] if x["ratio"] is not None]
    s = Section("movingai", "7. Public benchmark: MovingAI scenarios")
    s.how = [
        f"For each bundled MovingAI map with a scenario file, {per_map} scenarios spread evenly "
        "over the file (indices `linspace(0, n-1, k)`, so every length bucket is sampled); one "
        "golden-model run per scenario with that scenario's goal, in the paper's configuration "
        f"(array {DEFAULT.rows}x{DEFAULT.cols}, blocks as the map needs, pmax {pmax}, "
        f"arithmetic schedule T = 8, I = {DEFAULT.iters}). Discrete path: steepest 4-neighbour "
        "ascent (`sim.planning.trajectory.discrete_path`); "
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
