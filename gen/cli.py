"""The ``harmonic`` command line: ``plan``, ``precision``, ``generate``, ``simulate``, ``run``,
``build``, ``board run``, ``report``.

Bad input gets one line on stderr and exit status 2, and nothing is written to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from gen import board, generate, run, simulate
from gen.options import (Staging, Progress, UsageError, add_config_args, add_events_arg,
                         add_map_args, choose,
                         config_from_args, describe_window, load_map_input, show_probe,
                         world_values)
from gen.synth import SynthError
from hdl.params import MIN_PRECISION
from sim import report
from sim.maps import reachable
from sim.planning.outputs import write_outputs
from sim.planning.planner import goal_runs, plan, spread_starts
from sim.planning.precision import MAX_BITS, find_precision_for_runs

__all__ = ["main"]


def cmd_plan(args) -> int:
    inp = load_map_input(args)
    grid = inp.grid
    goals = inp.goals
    starts = inp.starts
    if args.spread:
        starts = starts + spread_starts(grid.free, args.spread, reachable(grid.free,
                                                                          inp.all_goals))
    if not starts and not inp.scenarios:
        starts = inp.map_starts
    runs = goal_runs(goals, starts, inp.scenarios)
    if not runs:
        raise UsageError("no goal: give --goal X,Y (or G cells in the map, or --scen FILE)")
    staging = Staging(Path(args.out))
    source = inp.window.source
    choice = choose(args, inp, [r.goals for r in runs],
                    f"harmonic plan {source.name}: {source.rows}x{source.cols} map")
    config = choice.config
    progress = Progress(len(config.schedule), enabled=not args.quiet)

    def on_run(run, result, seconds):
        progress.close()
        if not args.quiet:
            goals = run.goals
            print(f"  goals {goals[:3]}{'...' if len(goals) > 3 else ''}: "
                  f"{result.status} at p={result.precision}, {result.sweeps} sweeps, "
                  f"{result.block_iterations} block iterations, {result.cycles} cycles "
                  f"({seconds:.2f} s)", file=sys.stderr)

    try:
        result = plan(config, grid, runs, map_name=str(args.map), progress=progress,
                      on_run=on_run, window=inp.window, auto=choice.as_dict(),
                      events=inp.events)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    with staging as tmp:
        write_outputs(result, tmp)
    print(f"wrote {args.out}/summary.json, potential.npz, potential.png: {result.status} "
          f"at p={result.precision}, {result.reached}/{len(result.records)} paths reach a goal",
          file=sys.stderr)
    return 0


def cmd_precision(args) -> int:
    inp = load_map_input(args)
    goal_sets = [r.goals for r in goal_runs(inp.goals, [], inp.scenarios)]
    if not goal_sets:
        raise UsageError("no goal: give --goal X,Y (or G cells in the map, or --scen FILE)")
    if not MIN_PRECISION <= args.max_bits:
        raise UsageError(f"--max-bits {args.max_bits}: must be at least {MIN_PRECISION}")
    if not args.json:
        line = describe_window(inp.window)
        if line:
            print(line, file=sys.stderr)
    bits, searches = find_precision_for_runs(inp.grid.free, goal_sets, limit=args.max_bits,
                                             on_probe=None if args.json else show_probe)
    if args.json:
        runs = [{"goals": [list(inp.window.to_frame(g)) for g in goals], **s.as_dict()}
                for goals, s in zip(goal_sets, searches)]
        print(json.dumps({"map": str(args.map), "precision": bits, "max_bits": args.max_bits,
                          "frame": inp.window.as_dict(), "runs": runs}))
    elif bits is None:
        print(f"{inp.grid.name}: stuck nodes remain at {args.max_bits} bits (--max-bits)")
    else:
        below = [s.stuck_below for s in searches if s.precision == bits][0]
        print(f"{inp.grid.name}: {bits} bits (the least fixed point has no stuck node at "
              f"{bits} bits" + (f" and {below} at {bits - 1})" if below
                                else f", the hardware's least precision)" if bits == MIN_PRECISION
                                else ")"))
    return 0 if bits is not None else 1


# -- generate / simulate ------------------------------------------------------------------------
def cmd_generate(args) -> int:
    config = config_from_args(args)
    staging = Staging(Path(args.out))
    with staging as tmp:
        try:
            report = generate.generate(config, tmp, unit=args.unit, quiet=args.quiet,
                                       area=args.area)
        except SynthError as exc:
            raise UsageError(str(exc)) from None
    print(f"wrote {args.out}: {', '.join(report['files'])}", file=sys.stderr)
    return 0


def cmd_simulate(args) -> int:
    return simulate.cmd_simulate(args)


def cmd_report(args) -> int:
    argv = ["--out", args.out] + (["--quick"] if args.quick else []) + (
        ["--only", args.only] if args.only else [])
    return report.main(argv)


# -- entry point -----------------------------------------------------------------------------
def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="harmonic", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    plan = sub.add_parser("plan", help="run the golden model on a map and draw trajectories")
    add_map_args(plan)
    add_events_arg(plan)
    plan.add_argument("--spread", type=int, default=0, metavar="N",
                      help="add about N x N equally spread starts, on cells a goal reaches")
    add_config_args(plan)
    plan.add_argument("--out", required=True, metavar="DIR")
    plan.add_argument("-q", "--quiet", action="store_true")
    plan.set_defaults(func=cmd_plan)

    prec = sub.add_parser("precision", help="the least precision at which the potential of a "
                          "map has no stuck node")
    add_map_args(prec)
    prec.add_argument("--max-bits", type=int, default=MAX_BITS, metavar="P",
                      help=f"search no higher (default {MAX_BITS}, the most one block holds)")
    prec.add_argument("--json", action="store_true",
                      help="print one JSON object (key precision) on stdout")
    prec.set_defaults(func=cmd_precision)

    gen = sub.add_parser("generate", help="write the Verilog and the Virtex-4 project")
    add_config_args(gen)
    gen.add_argument("--unit", choices=("node", "cluster", "top"), default="top")
    gen.add_argument("--area", action="store_true",
                     help="also synthesise with Yosys (xc4v): area per unit in area.json/.md")
    gen.add_argument("--out", required=True, metavar="DIR")
    gen.add_argument("-q", "--quiet", action="store_true")
    gen.set_defaults(func=cmd_generate)

    sim = sub.add_parser("simulate", help="run the generated design in cocotb on a map")
    add_map_args(sim, scenarios=False)
    add_events_arg(sim)
    add_config_args(sim)
    simulate.add_simulator_args(sim)
    sim.add_argument("--link", default="bus",
                     help="bus (driven directly) or uart (through the UART bridge)")
    sim.add_argument("--out", required=True, metavar="DIR")
    sim.add_argument("-q", "--quiet", action="store_true")
    sim.set_defaults(func=cmd_simulate)

    run.add_run_parser(sub)

    build = sub.add_parser("build", help="bitstream of the design for a board (PyPI tools)")
    board.add_build_args(build)
    build.set_defaults(func=board.cmd_build)

    brd = sub.add_parser("board", help="run a job on a board")
    brd_sub = brd.add_subparsers(dest="board_command", required=True)
    brun = brd_sub.add_parser("run", help="the simulate job against a board on a serial port")
    add_map_args(brun, scenarios=False)
    add_events_arg(brun)
    board.add_run_args(brun)
    brun.set_defaults(func=board.cmd_board_run)

    rep = sub.add_parser("report", help="rerun the paper's experiments into DIR/report.md")
    rep.add_argument("--out", required=True, metavar="DIR")
    rep.add_argument("--quick", action="store_true", help="tiny sizes (checks the pipeline)")
    rep.add_argument("--only", metavar="NAME,...", help="run only these experiments")
    rep.set_defaults(func=cmd_report)
    return p


def main(argv=None) -> int:
    parser = _parser()
    # argparse's own errors already print usage and exit 2; keep them to one line.
    parser.error = lambda message: (_die(f"harmonic: {message}"))  # type: ignore[assignment]
    for action in parser._subparsers._group_actions:  # noqa: SLF001
        for sp in action.choices.values():
            sp.error = lambda message, sp=sp: _die(f"{sp.prog}: {message}")
    args = parser.parse_args(world_values(sys.argv[1:] if argv is None else list(argv)))
    try:
        return args.func(args)
    except UsageError as exc:
        return _die(f"harmonic {args.command}: {exc}")
    except KeyboardInterrupt:
        return _die("interrupted", 130)


def _die(message: str, code: int = 2):
    print(message, file=sys.stderr)
    sys.exit(code)


if __name__ == "__main__":
    sys.exit(main())
