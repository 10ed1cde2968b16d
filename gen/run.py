"""``harmonic run``: the robot in the loop, driven by the decisions while the potential converges.

The array starts from the map given; the robot starts at ``--start`` at once and is steered by
the decision module (:mod:`sim.planning.robot` says how, and when it acts); ``--world`` is the
true environment, whose differences from the map the robot's sensor finds within ``--sensor``
cells and sends as events. ``--sim golden`` runs the loop on the golden model;
``--sim icarus|verilator`` runs it too, then the same controller on the generated design
through the host bus (:mod:`sim.hardware.robot_bench`), and holds the two against each other:
trajectory, every event, the array's counters and values at its end (exit status 1 when they
differ). Outputs: ``summary.json``, ``trajectory.csv``, ``run.png`` and ``run.gif``
(:func:`sim.planning.outputs.write_run_outputs`).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from gen.options import (Staging, UsageError, add_config_args, add_events_arg, add_map_args,
                         choose, load_map_input)
from hdl.params import CLOCK_MHZ
from sim import golden
from sim.maps import MapError, coarsen, load_map
from sim.hardware.robot_bench import MIN_PERIOD, compare_loop, run_robot_hardware
from sim.hardware.runner import SimulationError
from sim.planning.outputs import write_run_outputs
from sim.planning.robot import (DEFAULT_SENSOR, DEFAULT_SPEED, RobotLoop, replay_to_end,
                                run_scenarios, run_summary, tick_period)

__all__ = ["add_run_parser", "cmd_run", "SIMS"]

#: What ``--sim`` takes: the golden loop alone, or it and the generated design in cocotb.
SIMS = ("golden", "icarus", "verilator")


def add_run_parser(sub) -> argparse.ArgumentParser:
    """The ``run`` sub-command's flags."""
    p = sub.add_parser("run", help="drive a robot with the decisions while the potential "
                                   "converges")
    add_map_args(p)
    add_events_arg(p)
    p.add_argument("--hide", type=int, default=0, metavar="K",
                   help="with --scen: hide K random obstacle cells of MAP (the true world) "
                        "from the robot's map, anew for each scenario")
    p.add_argument("--seed", type=int, default=0, help="of the hidden cells (default 0)")
    p.add_argument("--world", metavar="TRUE_MAP",
                   help="the real environment (same size as MAP); differences are found by "
                        "the robot's sensor (default: MAP itself)")
    p.add_argument("--sensor", type=float, default=DEFAULT_SENSOR, metavar="R",
                   help=f"sensor range in cells (default {DEFAULT_SENSOR:g})")
    p.add_argument("--speed", type=float, default=DEFAULT_SPEED, metavar="V",
                   help=f"cells per 1000 clock cycles (default {DEFAULT_SPEED:.3g}: 0.5 m/s on "
                        "5 cm cells at 150 MHz)")
    p.add_argument("--max-cycles", type=int, default=None, metavar="N",
                   help="stop the robot's clock here (default: 16 ticks per cell of the map, "
                        "plus 1000 iterations at pmax per cell for the array)")
    p.add_argument("--sim", default="golden",
                   help="golden (the golden loop), or icarus / verilator: the golden loop and "
                        "the generated design in cocotb, held against each other")
    add_config_args(p)
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("-q", "--quiet", action="store_true")
    p.set_defaults(func=cmd_run)
    return p


def _world(args):
    """The true world's map (``None`` without ``--world``)."""
    if args.world is None:
        return None
    try:
        return load_map(args.world)
    except MapError as exc:
        raise UsageError(f"--world: {exc}") from None


def cmd_run(args) -> int:
    """The command: check the input, run the loop, write."""
    if args.sim not in SIMS:
        raise UsageError(f"--sim {args.sim!r}: unknown; choose {', '.join(SIMS)}")
    if not args.speed > 0:
        raise UsageError(f"--speed {args.speed:g}: must be positive (cells per 1000 cycles)")
    if args.sim != "golden":
        if args.scen or args.events is not None:
            raise UsageError(f"--sim {args.sim}: the hardware loop runs one start without "
                             "--scen or --events; use --sim golden for those")
        if tick_period(args.speed) < MIN_PERIOD:
            raise UsageError(f"--speed {args.speed:g}: a tick every {tick_period(args.speed)} "
                             f"cycles is shorter than the host needs on the bus ({MIN_PERIOD}); "
                             f"at most {1000 * 0.25 / MIN_PERIOD:g} on --sim {args.sim}")
    if not args.sensor >= 0:
        raise UsageError(f"--sensor {args.sensor:g}: must not be negative")
    if args.max_cycles is not None and args.max_cycles < 1:
        raise UsageError(f"--max-cycles {args.max_cycles}: must be positive")
    world = _world(args)
    coarse = {}

    def world_frame(window):
        """The world resampled as the map is (checked to be of the map's size)."""
        src = window.source
        if world.free.shape != src.free.shape:
            raise UsageError(f"--world {args.world}: {world.cols}x{world.rows} cells, but the "
                             f"map is {src.cols}x{src.rows} (they must be the same size)")
        coarse["frame"] = coarsen(world, window.scale).free
        return coarse["frame"]

    inp = load_map_input(args, world_frame if world is not None else None)
    if args.scen:
        return _scenarios(args, inp)
    if args.hide:
        raise UsageError("--hide K needs --scen FILE (it hides cells per scenario)")
    if not inp.goals:
        raise UsageError("no goal: give --goal X,Y (or G cells in the map)")
    starts = inp.starts or inp.map_starts
    if len(starts) != 1:
        raise UsageError(f"give one start (--start X,Y), not {len(starts)}")
    start = starts[0]
    staging = Staging(Path(args.out))
    choice = choose(args, inp, [inp.goals], f"harmonic run {inp.grid.name} on {args.sim}",
                    quiet=args.quiet)
    config = choice.config
    try:
        problem = golden.prepare(inp.grid.free, inp.goals, config)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    rows, cols = inp.grid.free.shape
    ox, oy = inp.window.offset
    world_free = inp.grid.free if world is None else \
        coarse["frame"][oy:oy + rows, ox:ox + cols]
    loop = RobotLoop(config, problem, start, world=world_free, speed=args.speed,
                     sensor=args.sensor, events=inp.events, max_cycles=args.max_cycles)
    run = loop.run()
    summary = run_summary(run, map_name=str(args.map), world_name=args.world,
                          window=inp.window, config=config, start=start,
                          world_free=np.asarray(world_free, dtype=bool), speed=args.speed,
                          sensor=args.sensor, auto=choice.as_dict())
    # The array alone on the robot's map, for comparison with the drive.
    summary["plan_cycles"] = golden.GoldenModel(config, problem).run().cycles
    diffs = []
    if args.sim != "golden":
        diffs = _hardware(args, config, problem, start, world_free, loop, run, summary)
    with staging as tmp:
        write_run_outputs(summary, run, inp.window, tmp)
    print(f"{'reached' if run.reached else 'not reached'}: {run.reason}; {run.time} cycles "
          f"({run.seconds:.3g} s at {CLOCK_MHZ} MHz), {len(run.events)} events, path "
          f"{run.length:.2f} cells; wrote {args.out}", file=sys.stderr)
    if args.sim != "golden":
        print("hardware and golden loop agree" if not diffs else "MISMATCH", file=sys.stderr)
        for d in diffs:
            print(f"  {d}", file=sys.stderr)
    return 1 if diffs else 0


def _hardware(args, config, problem, start, world_free, loop, run, summary) -> list[str]:
    """The loop on the generated design; its comparison with the golden loop goes into
    ``summary`` (``simulator``, ``match``, ``differences``, the array at its end, wall
    times). Returns the differences."""
    t0 = time.perf_counter()
    final = replay_to_end(config, problem, run.events)
    golden_seconds = time.perf_counter() - t0
    t0 = time.perf_counter()
    try:
        hw = run_robot_hardware(config, [dict(
            problem=problem, start=start, world=world_free, period=loop.period,
            step=loop.robot.step, sensor=loop.robot.sensor, max_cycles=loop.max_cycles)],
            sim=args.sim, quiet=args.quiet)[0]
    except SimulationError as exc:
        raise UsageError(str(exc)) from None
    seconds = time.perf_counter() - t0
    diffs = compare_loop(run, final, hw)
    summary.update({
        "simulator": args.sim, "match": not diffs, "differences": diffs,
        "compared": "trajectory, events (EVENT_CYCLE read back for the last of each tick), "
                    "end, and the array run on to its end: status, precision, cycles, block "
                    "iterations, sweeps, events applied, every value",
        "final": {"status": hw["status"], "precision": hw["precision"],
                  "cycles": hw["cycles"], "block_iterations": hw["block_iterations"],
                  "sweeps": hw["sweeps"], "events_applied": hw["events_applied"]},
        "event_cycles_read_back": hw["checked_event_cycles"],
        "simulation_seconds": round(seconds, 2), "build_seconds": hw["build_seconds"],
        "loop_seconds": hw["sim_seconds"], "golden_replay_seconds": round(golden_seconds, 2),
    })
    return diffs


def _scenarios(args, inp) -> int:
    """Scenario mode: every scenario's loop with ``--hide`` cells hidden; one summary."""
    if args.world is not None or args.events is not None or inp.goals or inp.starts:
        raise UsageError("--scen runs the scenarios' starts and goals on MAP as the true "
                         "world: give no --world, --events, --goal or --start with it")
    if args.hide < 0:
        raise UsageError(f"--hide {args.hide}: must not be negative")
    if not inp.scenarios:
        raise UsageError(f"--scen {args.scen}: no scenario")
    staging = Staging(Path(args.out))
    choice = choose(args, inp, [[s.goal] for s in inp.scenarios],
                    f"harmonic run {inp.grid.name}: {len(inp.scenarios)} scenarios, "
                    f"{args.hide} hidden obstacle cells each", quiet=args.quiet)
    config = choice.config
    ox, oy = inp.window.offset

    def on_run(i, run, rec):
        if not args.quiet:
            print(f"  scenario {i + 1}/{len(inp.scenarios)}: {rec['reason']}, "
                  f"{rec['cycles']} cycles, ratio {rec['path_length_ratio']}",
                  file=sys.stderr)

    try:
        runs = run_scenarios(config, inp.grid.free, inp.scenarios, args.hide, seed=args.seed,
                             speed=args.speed, sensor=args.sensor,
                             max_cycles=args.max_cycles, on_run=on_run)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    records = []
    for _, rec in runs:
        rec = dict(rec, start=[rec["start"][0] + ox, rec["start"][1] + oy],
                   goal=[rec["goal"][0] + ox, rec["goal"][1] + oy],
                   hidden=[[x + ox, y + oy] for x, y in rec["hidden"]])
        records.append(rec)
    reached = [r for r in records if r["reached"]]
    ratios = [r["path_length_ratio"] for r in reached if r["path_length_ratio"]]
    first_run, first = runs[0]
    summary = run_summary(first_run, map_name=str(args.map), world_name=None,
                          window=inp.window, config=config,
                          start=inp.scenarios[0].start, world_free=inp.grid.free,
                          speed=args.speed, sensor=args.sensor, auto=choice.as_dict())
    summary.update({
        "scenarios": records, "runs": len(records), "hide": args.hide, "seed": args.seed,
        "reached": len(reached),
        "path_length_ratio": round(float(np.mean(ratios)), 4) if ratios else None,
        "cycles_to_goal_mean": round(float(np.mean([r["cycles"] for r in reached])), 1)
        if reached else None,
        "plan_cycles_mean": round(float(np.mean([r["plan_cycles"] for r in records])), 1),
        "drawn": "the first scenario (trajectory.csv, run.png, run.gif)",
    })
    with staging as tmp:
        write_run_outputs(summary, first_run, inp.window, tmp)
    print(f"{len(reached)}/{len(records)} scenarios reached the goal, mean path ratio "
          f"{summary['path_length_ratio']}; wrote {args.out}", file=sys.stderr)
    return 0
