"""Section 6: the speed factor of the modelled hardware over software (paper: up to 200x per
iteration at 128 bits, 540x on a 19008-node maze, up to 800x).

Hardware time is the cycle model's count at :data:`hdl.params.CLOCK_MHZ`; software is timed in
this run with the functions of :mod:`sim.benchmarks` (the same ones ``make bench`` uses). The
steps, each a function: one iteration of a block (:func:`per_iteration`), the paper's maze
(:func:`paper_maze`, :func:`maze_run`), section 5's fastest configurations that fit the RAMs
(:func:`fastest_fitting_speed`, from ``Context.fastest_fitting``), and the cycle model checked
against the simulated hardware (:func:`sim.report.cycles.simulated_cycle_check`).
"""

from __future__ import annotations

import os
import platform

import numpy as np

from hdl.params import CLOCK_MHZ, HarmonicConfig
from sim import golden
from sim.benchmarks import (float64_iteration_time, goal_grid, iteration_times, map_block,
                            schedule_timing)
from sim.maps import generators
from sim.paper import PAPER
from sim.report.common import DEFAULT, Context, Section, Table, compare, figure, save_figure
from sim.report.cycles import cycle_model_table, simulated_cycle_check
from sim.report.runs import central_goal, first_free

__all__ = ["run", "per_iteration", "paper_maze", "maze_run", "fastest_fitting_speed"]

CLOCK_HZ = CLOCK_MHZ * 1e6
#: The map of the per-iteration case, in one block of the default (the paper's) array.
PER_ITERATION_MAP = "AR0402SR"
#: The paper's software figure is per iteration of one block of its array, the default one.
PAPER_BLOCK_NODES = DEFAULT.rows * DEFAULT.cols
PAPER_US = PAPER["software_us_per_iteration_72x66"]
PAPER_S = PAPER["software_seconds_maze19008"]
P_PAPER = PAPER["speed_factor_precision"]


def per_iteration(repeat: int) -> list[dict]:
    """One iteration of a block at the paper's 128 bits and at pmax: hardware vs software.

    Parameters
    ----------
    repeat : int
        Timed calls of the exact iteration at least (20 times as many of the float64 one).

    Returns
    -------
    list of dict
        Per precision: the times in us and the factors over float64, exact and the paper's PC.
    """
    free = map_block(PER_ITERATION_MAP, DEFAULT.array)
    const, sat = goal_grid(free, central_goal(free))
    out = []
    for t in iteration_times(const, sat, (P_PAPER, DEFAULT.pmax), repeat=repeat,
                             float_repeat=repeat * 20, float_min_time=0.2):
        hw = t["hardware_s"]
        out.append({"precision": t["precision"], "hardware_us": hw * 1e6,
                    "float64_us": t["float64_s"] * 1e6, "exact_us": t["exact_s"] * 1e6,
                    "paper_software_us": PAPER_US,
                    "factor_vs_float64": t["float64_s"] / hw, "factor_vs_exact": t["exact_s"] / hw,
                    "factor_vs_paper_pc": PAPER_US * 1e-6 / hw})
    return out


def paper_maze(quick: bool):
    """The maze of the paper's 19008-node run: 2 x 2 blocks of the default array.

    Returns
    -------
    grid : GridMap
        A perfect maze that completes at pmax (the narrowest corridors we found to do so).
    config : HarmonicConfig
        The default configuration (a tiny one with ``quick``).
    how : str
        The generator call.
    """
    if quick:
        g = generators.perfect_maze(3, 3, corridor=4, wall=2, seed=1)
        return g, HarmonicConfig(array=(12, 12), blocks=(2, 2), pmax=64, iters=DEFAULT.iters), \
            "perfect_maze(3, 3, corridor=4, wall=2, seed=1)"
    g = generators.perfect_maze(6, 7, corridor=16, wall=4, seed=1)
    return g, DEFAULT, "perfect_maze(6, 7, corridor=16, wall=4, seed=1)"


def maze_run(maze, cfg: HarmonicConfig, how: str, repeat: int) -> tuple[dict, dict]:
    """The maze in blocks with increasing precision vs plain Jacobi, timed.

    Parameters
    ----------
    maze : GridMap
    cfg : HarmonicConfig
    how : str
        The generator call, recorded.
    repeat : int
        Timed float64 iterations: ten times this at least.

    Returns
    -------
    record : dict
        Cycles, times and speed factors (the ``maze`` entry of the JSON).
    table : dict
        :func:`sim.report.cycles.cycle_model_table` of the run.
    """
    goal = first_free(maze.free)
    table = cycle_model_table(cfg, maze.free, [goal])
    prob = golden.prepare(maze.free, [goal], cfg)
    t = schedule_timing(cfg, prob, final_precision=True)
    t_float_env = float64_iteration_time(prob.const, prob.sat, repeat=repeat * 10, min_time=0.2)
    hw_s = table["cycles"] / CLOCK_HZ
    K, K_final = t.plain_iterations, t.final_iterations
    return {
        "map": how, "map_shape": [maze.rows, maze.cols], "config": cfg.describe(),
        "environment_nodes": cfg.env_shape[0] * cfg.env_shape[1], "free": prob.n_free,
        "goal": list(goal), "status": table["status"], "final_precision": table["precision"],
        "block_iterations": table["block_iterations"], "sweeps": table["sweeps"],
        "cycles": table["cycles"], "hardware_s": hw_s,
        "plain_iterations_at_pmax": K, "plain_iterations_at_final_p": K_final,
        "float64_iteration_s": t_float_env, "software_float64_s": K * t_float_env,
        "software_exact_plain_s": t.plain_s, "golden_blocked_s": t.golden_s,
        "factor_vs_float64": K * t_float_env / hw_s,
        "factor_vs_exact_plain": t.plain_s / hw_s,
        "software_exact_plain_final_p_s": t.final_s,
        "factor_vs_exact_plain_final_p": t.final_s / hw_s,
        "factor_vs_float64_final_p": K_final * t_float_env / hw_s,
        "factor_vs_golden_blocked": t.golden_s / hw_s,
        "factor_vs_paper_pc_4s": PAPER_S / hw_s,
        "paper_hardware_s_implied": PAPER_S / PAPER["speed_factor_maze19008"],
    }, table


def fastest_fitting_speed(fastest: list[dict], repeat: int) -> list[dict]:
    """Speed factors of section 5's fastest configurations that fit the block RAMs.

    Parameters
    ----------
    fastest : list of dict
        :func:`sim.report.blocks.fastest_fitting`: per map the run and its plain-Jacobi
        baseline at the final precision (software that knew the precision needed in advance,
        the fair baseline).
    repeat : int
        Timed float64 iterations: five times this at least.

    Returns
    -------
    list of dict
        Per map: the run, its hardware time and the factors over float64 (iterations x the
        float64 iteration time on an environment of the same size), over exact plain Jacobi
        and over the paper's PC rate scaled by nodes.
    """
    out = []
    for f in fastest:
        shape, blocks = f["array"], f["blocks"]
        env = (blocks[0] * shape[0], blocks[1] * shape[1])
        # Any map of that size: a float64 iteration costs the same whatever the obstacles.
        cst = np.ones(env, bool)
        sat = np.zeros(env, bool)
        sat[0, 0] = True
        cst[1:-1, 1:-1] = False
        tf = float64_iteration_time(cst, sat, repeat=repeat * 5, min_time=0.1)
        Kf = f["plain_iterations_at_final_p"]
        hw = f["cycles"] / CLOCK_HZ
        nodes = env[0] * env[1]
        out.append({"map": f["map"], "blocks": blocks, "array": shape, "I": f["I"],
                    "cycles": f["cycles"], "hardware_s": hw,
                    "final_precision": f["final_precision"],
                    "plain_iterations_at_final_p": Kf, "float64_iteration_s": tf,
                    "factor_vs_float64": Kf * tf / hw,
                    "exact_plain_final_p_s": f["exact_plain_final_p_s"],
                    "factor_vs_exact_plain": f["exact_plain_final_p_s"] / hw,
                    "factor_vs_paper_pc": Kf * PAPER_US * 1e-6 * nodes / PAPER_BLOCK_NODES / hw})
    return out


def _how(maze, cfg, how: str, rec: dict) -> list[str]:
    return [
        f"Hardware time = cycle-model cycles / {CLOCK_MHZ} MHz (an iteration is p + 2 cycles). "
        "Software, measured on this machine in this run "
        f"({platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores, numpy {np.__version__}): a numpy float64 Jacobi iteration "
        "(median of repeated runs) and the exact golden-model iteration (`sim.golden`, "
        f"integers of p bits). Per-iteration case: the {PER_ITERATION_MAP} map in a "
        f"{DEFAULT.rows} x {DEFAULT.cols} block, goal nearest the centre. Maze case: "
        f"`{how}` ({maze.rows} x {maze.cols}) in "
        f"{cfg.blocks[0]} x {cfg.blocks[1]} blocks of {cfg.rows} x {cfg.cols} "
        f"({rec['environment_nodes']} nodes), goal at the top-left free cell, the arithmetic "
        f"schedule to {cfg.pmax}, I = {cfg.iters}: the narrowest-corridor perfect maze of "
        f"the generator that we found complete within {DEFAULT.pmax} bits (1-wide mazes need "
        "thousands of bits, section 3). Software time for the maze: plain Jacobi iterations to "
        f"the fixed point at p = {cfg.pmax} (counted exactly) times the measured float64 "
        "iteration time on the whole environment; also the measured time of exact plain "
        "Jacobi and of the golden model's blocked run."]


def _tables(per_it, rec: dict, table: dict, checks, more) -> list[Table]:
    block = f"{DEFAULT.cols}x{DEFAULT.rows}"   # the paper's word order for its block
    tables = [
        Table(f"One iteration of a {block} block", ["p", "hardware (us)", "numpy float64 (us)",
              "exact golden (us)", "paper's P4 (us)", "factor vs float64",
              "factor vs exact", "factor vs paper's P4", "paper's factor"],
              [[r["precision"], r["hardware_us"], r["float64_us"], r["exact_us"],
                r["paper_software_us"], r["factor_vs_float64"], r["factor_vs_exact"],
                r["factor_vs_paper_pc"], PAPER["speed_factor_p128"]
                if r["precision"] == P_PAPER else None] for r in per_it], "per_iteration"),
        Table(f"The {rec['environment_nodes']}-node maze (ours) vs the paper's",
              ["quantity", "ours", "paper"],
              # The paper's maze run is in its configuration, the default: pmax is its p.
              [["final precision", rec["final_precision"], DEFAULT.pmax],
               ["status", rec["status"], "-"],
               ["plain Jacobi iterations at pmax", rec["plain_iterations_at_pmax"],
                PAPER["iterations_maze19008"]],
               ["block iterations (blocks + increasing p)", rec["block_iterations"], "-"],
               ["hardware cycles (model)", rec["cycles"], "-"],
               ["hardware time (ms)", rec["hardware_s"] * 1e3,
                rec["paper_hardware_s_implied"] * 1e3],
               ["software: float64 Jacobi (s)", rec["software_float64_s"], PAPER_S],
               ["software: exact plain Jacobi (s)", rec["software_exact_plain_s"], "-"],
               ["software: golden model, blocked (s)", rec["golden_blocked_s"], "-"],
               ["speed factor vs float64", rec["factor_vs_float64"],
                PAPER["speed_factor_maze19008"]],
               ["speed factor vs exact plain Jacobi", rec["factor_vs_exact_plain"], "-"],
               [f"plain Jacobi iterations at the final p = {rec['final_precision']}",
                rec["plain_iterations_at_final_p"], "-"],
               ["software: exact plain Jacobi at the final p (s)",
                rec["software_exact_plain_final_p_s"], "-"],
               ["speed factor vs exact plain Jacobi at the final p",
                rec["factor_vs_exact_plain_final_p"], "-"],
               ["speed factor vs float64, iterations of the final p",
                rec["factor_vs_float64_final_p"], "-"],
               [f"speed factor vs the paper's {PAPER_S:g} s PC", rec["factor_vs_paper_pc_4s"],
                PAPER["speed_factor_maze19008"]]], "maze"),
        Table("Cycle model of the maze run (`cycle_model_table`), by kind",
              ["part", "cycles"], [[k, v] for k, v in table["parts"].items()]
              + [["total", table["cycles"]]], "cycle_model"),
        Table("The cycle model against the simulated hardware (the generated Verilog of the "
              "whole design under cocotb, driven through its host bus; "
              "`sim.hardware.runner`)",
              ["map window", "configuration", "simulator", "status", "final p", "model cycles",
               "simulated cycles", "equal", "simulation (s)"],
              [[c["map"], c["config"], c.get("simulator", "-"), c["status"], c["precision"],
                c["model_cycles"],
                c["simulated_cycles"], c["equal"], c["seconds"]] for c in checks], "simulated"),
    ]
    if more:
        tables.append(Table(
            "Section 5's fastest configuration that fits the RAMs, per map, vs plain Jacobi "
            "to the fixed point at the final precision of that run (float64: iterations x the "
            "measured float64 iteration time on the padded environment; exact: measured in "
            f"section 5; paper's PC rate: {PAPER_US:g} us per {block} block iteration scaled "
            "by nodes)",
            ["map", "blocks", "array", "I", "final p", "cycles", "hardware (ms)",
             "plain it. at final p", "float64 it. (us)", "factor vs float64",
             "exact plain at final p (s)", "factor vs exact", "factor vs paper's PC rate"],
            [[m["map"], m["blocks"], m["array"], m["I"], m["final_precision"], m["cycles"],
              m["hardware_s"] * 1e3, m["plain_iterations_at_final_p"],
              m["float64_iteration_s"] * 1e6, m["factor_vs_float64"],
              m["exact_plain_final_p_s"], m["factor_vs_exact_plain"],
              m["factor_vs_paper_pc"]] for m in more], "more"))
    return tables


def _plot(per_it, rec: dict, path) -> None:
    hw = f"hardware {CLOCK_MHZ} MHz"
    fig, ax = figure(figsize=(8, 4.2))
    cases = [(f"1 iteration, {DEFAULT.cols}x{DEFAULT.rows}, p = {r['precision']}",
              {hw: r["hardware_us"] * 1e-6, "numpy float64": r["float64_us"] * 1e-6,
               "exact software": r["exact_us"] * 1e-6,
               "paper's Pentium 4": r["paper_software_us"] * 1e-6}) for r in per_it]
    cases.append((f"maze, {rec['environment_nodes']} nodes",
                  {hw: rec["hardware_s"], "numpy float64": rec["software_float64_s"],
                   "exact software": rec["software_exact_plain_s"],
                   "paper's Pentium 4": PAPER_S}))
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
    save_figure(fig, path)


def _findings(per_it, rec: dict, cfg, exact_factors, factors) -> list[str]:
    p128 = per_it[0]
    K = rec["plain_iterations_at_pmax"]
    return [
        f"At p = {P_PAPER} one hardware iteration takes {p128['hardware_us']:.3f} us: "
        f"{p128['factor_vs_paper_pc']:.0f}x faster than the paper's {PAPER_US:g} us Pentium 4 "
        f"iteration (the paper: up to {PAPER['speed_factor_p128']:g}x), "
        f"{p128['factor_vs_exact']:.0f}x faster than our exact "
        f"{P_PAPER}-bit software ({p128['exact_us']:.0f} us, the same arithmetic as the "
        f"hardware), but only {p128['factor_vs_float64']:.1f}x faster than a numpy float64 "
        f"iteration ({p128['float64_us']:.1f} us), which computes 53-bit approximations.",
        f"Maze: plain Jacobi needs {K} iterations at p = {cfg.pmax} (paper: about "
        f"{PAPER['iterations_maze19008']}). The "
        f"blocked, increasing-precision run ({rec['status']} at p = "
        f"{rec['final_precision']}, {rec['block_iterations']} block iterations) takes "
        f"{rec['hardware_s'] * 1e3:.2f} ms of modelled hardware; the paper's "
        f"{PAPER['speed_factor_maze19008']:g}x on {PAPER_S:g} s implies "
        f"{rec['paper_hardware_s_implied'] * 1e3:.2f} ms. Speed factor: "
        f"{rec['factor_vs_exact_plain']:.0f}x against exact plain Jacobi at {cfg.pmax} "
        f"bits, {rec['factor_vs_golden_blocked']:.0f}x against the exact golden model "
        f"running the same blocked schedule, {rec['factor_vs_float64']:.0f}x against "
        f"float64 Jacobi, {rec['factor_vs_paper_pc_4s']:.0f}x against the paper's "
        f"{PAPER_S:g} s PC time (paper: {PAPER['speed_factor_maze19008']:g}x); against plain "
        f"Jacobi at the final precision "
        f"{rec['final_precision']}: {rec['factor_vs_exact_plain_final_p']:.0f}x "
        f"(exact) and {rec['factor_vs_float64_final_p']:.0f}x (float64). Largest factors "
        f"over this section's maps (the maze at {cfg.pmax}, section 5's maps at their final "
        f"precision): {max(exact_factors):.0f}x vs exact, {max(factors):.0f}x vs float64 "
        f"(paper: up to {PAPER['speed_factor_max']:g}x). A modern CPU runs float64 Jacobi far "
        "faster per node than the 2008 Pentium 4; against software that computes the same bits "
        "the factors are above the paper's."]


def _claims(per_it, rec: dict, exact_factors, factors) -> list[list]:
    p128 = per_it[0]
    K = rec["plain_iterations_at_pmax"]
    f128, fmaze, fmax = (PAPER["speed_factor_p128"], PAPER["speed_factor_maze19008"],
                         PAPER["speed_factor_max"])
    nodes = DEFAULT.env_shape[0] * DEFAULT.env_shape[1]
    return [
        [f"speed factor per iteration, p = {P_PAPER}",
         f"up to {f128:g}x (vs {PAPER_US:g} us on a Pentium 4)",
         f"{p128['factor_vs_exact']:.0f}x vs our exact {P_PAPER}-bit software; "
         f"{p128['factor_vs_float64']:.1f}x vs numpy float64; "
         f"{p128['factor_vs_paper_pc']:.0f}x vs the paper's {PAPER_US:g} us",
         compare(p128["factor_vs_exact"], f128) + " (exact); "
         + compare(p128["factor_vs_float64"], f128) + " (float64)"],
        [f"speed factor, {nodes}-node maze, p = {DEFAULT.pmax}, I = {DEFAULT.iters}",
         f"{fmaze:g}x, about {PAPER['iterations_maze19008']} iterations",
         f"{rec['factor_vs_exact_plain']:.0f}x vs exact plain Jacobi, "
         f"{rec['factor_vs_float64']:.0f}x vs float64, "
         f"{rec['factor_vs_paper_pc_4s']:.0f}x vs the paper's {PAPER_S:g} s; "
         f"{K} plain iterations",
         compare(rec["factor_vs_exact_plain"], fmaze) + " (exact); "
         + compare(rec["factor_vs_float64"], fmaze)
         + " (float64); iterations " + compare(K, PAPER["iterations_maze19008"])],
        ["speed factor, best", f"up to {fmax:g}x",
         f"{max(exact_factors):.0f}x vs exact, {max(factors):.0f}x vs float64",
         compare(max(exact_factors), fmax) + " (exact); "
         + compare(max(factors), fmax) + " (float64)"],
    ]


def run(ctx: Context) -> Section:
    """Section 6 (``speed``): reads ``ctx.fastest_fitting`` when the blocks experiment ran."""
    repeat = 5 if ctx.quick else 31
    per_it = per_iteration(repeat)
    maze, cfg, how = paper_maze(ctx.quick)
    rec, table = maze_run(maze, cfg, how, repeat)
    more = (fastest_fitting_speed(ctx.fastest_fitting, repeat)
            if ctx.fastest_fitting is not None and not ctx.quick else [])
    checks = simulated_cycle_check(ctx.quick)
    factors = [rec["factor_vs_float64"]] + [m["factor_vs_float64"] for m in more]
    exact_factors = [rec["factor_vs_exact_plain"]] + [m["factor_vs_exact_plain"] for m in more]
    _plot(per_it, rec, ctx.fig("speed.png"))
    s = Section("speed", f"6. Speed factor: modelled hardware at {CLOCK_MHZ} MHz vs software")
    s.how = _how(maze, cfg, how, rec)
    s.tables = _tables(per_it, rec, table, checks, more)
    s.figures = [("speed.png", "Time of one iteration and of the maze run: modelled hardware "
                  "vs software (log scale).")]
    s.findings = _findings(per_it, rec, cfg, exact_factors, factors)
    s.data = {"per_iteration": per_it, "maze": rec, "cycle_model": table,
              "section5_best": more, "simulated_cycle_check": checks}
    s.claims = _claims(per_it, rec, exact_factors, factors)
    return s
