"""Section 8: the paper's Fig. 1, trajectories from spread starts on a maze with two goals.

A maze of about 100 x 100 cells in 2 x 2 blocks at pmax (a 98 x 98 maze in blocks of 51 x 54),
the robot's paths (decision module) drawn on the log2 potential.
"""

from __future__ import annotations

from hdl.params import CLOCK_MHZ, RAM_DEPTH, HarmonicConfig
from sim.golden import bignum
from sim.maps import generators
from sim.planning.planner import spread_starts, trace_paths
from sim.planning.plot import plot_potential
from sim.report.common import DEFAULT, Context, Section, Table
from sim.report.runs import central_goal, run_golden

__all__ = ["run"]


def _maze(quick: bool):
    """The maze, its configuration, the generator call and the starts per side."""
    if quick:
        grid = generators.perfect_maze(3, 3, corridor=5, wall=2, seed=3)
        cfg = HarmonicConfig(array=(12, 12), blocks=(2, 2), pmax=64, iters=DEFAULT.iters)
        return grid, cfg, "perfect_maze(3, 3, corridor=5, wall=2, seed=3)", 4
    grid = generators.perfect_maze(8, 8, corridor=10, wall=2, seed=3)
    cfg = HarmonicConfig(array=(51, 54), blocks=(2, 2), pmax=DEFAULT.pmax, iters=DEFAULT.iters)
    return grid, cfg, "perfect_maze(8, 8, corridor=10, wall=2, seed=3)", 10


def run(ctx: Context) -> Section:
    """Section 8 (``figure1``): the trajectories picture and its run."""
    grid, cfg, how_map, n_spread = _maze(ctx.quick)
    goals = [central_goal(grid.free, 0.9, 0.1), central_goal(grid.free, 0.1, 0.9)]
    starts = [s for s in spread_starts(grid.free, n_spread) if s not in goals]
    problem, r, dt = run_golden(cfg, grid.free, goals)
    rr, cc = grid.free.shape
    vals = r.values[:, :rr, :cc]
    ints = bignum.to_ints(vals)
    goal_mask = problem.sat[:rr, :cc]
    traced = trace_paths(ints, problem, starts)
    disc = [dp for dp, _ in traced]
    paths = [rp for _, rp in traced]
    obstacle = problem.const[:rr, :cc] & ~goal_mask
    plot_potential(bignum.log2(vals, r.precision), obstacle, goal_mask, paths,
                   ctx.fig("figure1.png"),
                   title=f"{grid.rows}x{grid.cols} maze, two goals, {len(starts)} spread "
                         f"starts: {r.status} at p = {r.precision}", precision=r.precision)
    s = Section("figure1", "8. The paper's Fig. 1: trajectories on a 100 x 100 maze")
    s.how = [
        f"`sim.maps.generators.{how_map}` ({grid.rows} x {grid.cols}), two goals (free cells "
        "nearest (0.9, 0.1) and (0.1, 0.9) of the map), starts = "
        f"`sim.planning.planner.spread_starts(free, {n_spread})` (equally spread). "
        f"Configuration: {cfg.describe()}; blocks * (pmax + 1) = {cfg.n_blocks} * "
        f"{cfg.pmax + 1} = {cfg.n_blocks * (cfg.pmax + 1)} <= {RAM_DEPTH} words of "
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
