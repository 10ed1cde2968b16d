"""The ``harmonic`` command line: ``plan``, ``generate``, ``simulate``, ``report``.

Bad input gets one line on stderr and exit status 2, and nothing is written to ``--out``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gen import generate, simulate
from gen.options import (Staging, Progress, UsageError, add_config_args, add_map_args,
                         config_from_args, load_map_input)
from sim import report
from sim.planning.outputs import write_outputs
from sim.planning.planner import goal_runs, plan, spread_starts

__all__ = ["main"]


def cmd_plan(args) -> int:
    inp = load_map_input(args)
    grid = inp.grid
    config = config_from_args(args, grid.free.shape)
    goals = inp.goals or list(grid.goals)
    starts = inp.starts
    if args.spread:
        starts = starts + spread_starts(grid.free, args.spread)
    if not starts and not inp.scenarios:
        starts = list(grid.starts)
    runs = goal_runs(goals, starts, inp.scenarios)
    if not runs:
        raise UsageError("no goal: give --goal X,Y (or G cells in the map, or --scen FILE)")
    staging = Staging(Path(args.out))
    print(f"harmonic plan {grid.name}: {grid.rows}x{grid.cols} map, {config.describe()}",
          file=sys.stderr)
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
                      on_run=on_run)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    with staging as tmp:
        write_outputs(result, tmp)
    print(f"wrote {args.out}/summary.json, potential.npz, potential.png: {result.status} "
          f"at p={result.precision}, {result.reached}/{len(result.records)} paths reach a goal",
          file=sys.stderr)
    return 0


# -- generate / simulate ------------------------------------------------------------------------
def cmd_generate(args) -> int:
    config = config_from_args(args)
    staging = Staging(Path(args.out))
    with staging as tmp:
        report = generate.generate(config, tmp, unit=args.unit, quiet=args.quiet)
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
    plan.add_argument("--spread", type=int, default=0, metavar="N",
                      help="add N x N equally spread starts")
    add_config_args(plan)
    plan.add_argument("--out", required=True, metavar="DIR")
    plan.add_argument("-q", "--quiet", action="store_true")
    plan.set_defaults(func=cmd_plan)

    gen = sub.add_parser("generate", help="write the Verilog and the Virtex-4 project")
    add_config_args(gen)
    gen.add_argument("--unit", choices=("node", "cluster", "top"), default="top")
    gen.add_argument("--out", required=True, metavar="DIR")
    gen.add_argument("-q", "--quiet", action="store_true")
    gen.set_defaults(func=cmd_generate)

    sim = sub.add_parser("simulate", help="run the generated design in cocotb on a map")
    add_map_args(sim, scenarios=False)
    add_config_args(sim)
    sim.add_argument("--sim", default="icarus", help="icarus or verilator")
    sim.add_argument("--out", required=True, metavar="DIR")
    sim.add_argument("-q", "--quiet", action="store_true")
    sim.set_defaults(func=cmd_simulate)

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
    args = parser.parse_args(argv)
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
