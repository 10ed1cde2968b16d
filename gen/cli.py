"""The ``harmonic`` command line: ``plan``, ``generate``, ``simulate``.

Bad input gets one line on stderr and exit status 2, and nothing is written to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from hdl.params import HarmonicConfig

__all__ = ["main", "UsageError"]


class UsageError(Exception):
    """Bad input: reported as one line, exit status 2."""


# -- configuration flags (the same for every command) ---------------------------------------
def _pair(text: str, flag: str) -> tuple[int, int]:
    try:
        r, c = text.lower().split("x")
        r, c = int(r), int(c)
    except ValueError:
        raise UsageError(f"{flag} {text!r}: expected ROWSxCOLS, e.g. 66x72") from None
    if r < 1 or c < 1:
        raise UsageError(f"{flag} {text}: rows and columns must be positive")
    return r, c


def add_config_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("configuration")
    g.add_argument("--array", default="66x72", metavar="RxC",
                   help="nodes of the physical array = block shape (default 66x72)")
    g.add_argument("--cluster", default="3x6", metavar="RxC",
                   help="nodes sharing one block RAM (default 3x6)")
    g.add_argument("--blocks", default=None, metavar="RxC",
                   help="blocks of the environment (default: as many as the map needs)")
    g.add_argument("--pmax", type=int, default=None, metavar="P",
                   help="largest precision in bits (default 255, or the schedule's top)")
    g.add_argument("--schedule", default=None, metavar="P1,P2,...",
                   help="increasing precision levels (default arithmetic up to pmax)")
    g.add_argument("--precision", type=int, default=None, metavar="P",
                   help="a single precision level P (same as --schedule P)")
    g.add_argument("--iters", type=int, default=6, metavar="I",
                   help="iterations per block visit at most (default 6)")


def config_from_args(args, map_shape: tuple[int, int] | None = None) -> HarmonicConfig:
    """Build the one configuration object from the flags (``UsageError`` on bad values)."""
    array = _pair(args.array, "--array")
    cluster = _pair(args.cluster, "--cluster")
    if args.blocks is not None:
        blocks = _pair(args.blocks, "--blocks")
    elif map_shape is not None:
        blocks = (math.ceil(map_shape[0] / array[0]), math.ceil(map_shape[1] / array[1]))
    else:
        blocks = (2, 2)
    if args.schedule is not None and args.precision is not None:
        raise UsageError("give --schedule or --precision, not both")
    schedule = None
    if args.schedule is not None:
        try:
            schedule = tuple(int(s) for s in args.schedule.split(","))
        except ValueError:
            raise UsageError(f"--schedule {args.schedule!r}: expected P1,P2,... integers") from None
    elif args.precision is not None:
        schedule = (args.precision,)
    pmax = args.pmax
    if pmax is None:
        pmax = max(255, schedule[-1]) if schedule else 255
    try:
        return HarmonicConfig(array=array, cluster=cluster, blocks=blocks, pmax=pmax,
                              schedule=schedule, iters=args.iters)
    except (TypeError, ValueError) as exc:
        hint = ""
        if args.blocks is None and map_shape is not None and "1024" in str(exc):
            hint = (f" (a {map_shape[0]}x{map_shape[1]} map needs {blocks[0]}x{blocks[1]} blocks "
                    f"of {array[0]}x{array[1]}: give a larger --array or a smaller --pmax)")
        raise UsageError(f"{exc}{hint}") from None


# -- output that is never half-written ---------------------------------------------------
class _Staging:
    """Write into a temporary folder next to ``out``; move the files in only on success."""

    def __init__(self, out: Path):
        self.out = out
        if out.exists() and not out.is_dir():
            raise UsageError(f"--out {out}: exists and is not a folder")
        for parent in out.resolve().parents:
            if parent.exists():
                if not parent.is_dir() or not os.access(parent, os.W_OK):
                    raise UsageError(f"--out {out}: cannot write in {parent}")
                break

    def __enter__(self) -> Path:
        self.out.resolve().parent.mkdir(parents=True, exist_ok=True)
        self.tmp = Path(tempfile.mkdtemp(prefix=".harmonic-", dir=self.out.resolve().parent))
        return self.tmp

    def __exit__(self, exc_type, exc, tb):
        try:
            if exc_type is None:
                self.out.mkdir(exist_ok=True)
                for item in sorted(self.tmp.iterdir()):
                    dest = self.out / item.name
                    if dest.is_dir():
                        shutil.rmtree(dest)
                    os.replace(item, dest)
        finally:
            shutil.rmtree(self.tmp, ignore_errors=True)
        return False


class _Progress:
    """One status line per second on stderr for long runs."""

    def __init__(self, total_levels: int, enabled: bool = True):
        self.t0 = self.last = time.monotonic()
        self.levels = total_levels
        self.enabled = enabled
        self.shown = False
        self.tty = sys.stderr.isatty()

    def __call__(self, model) -> None:
        now = time.monotonic()
        if not self.enabled or now - self.last < 1.0:
            return
        self.last, self.shown = now, True
        line = (f"  level {model.level + 1}/{self.levels} p={model.precision} "
                f"sweep {model.sweeps} block iterations {model.block_iterations} "
                f"cycles {model.cycles} ({now - self.t0:.0f} s)")
        print(("\r" + line) if self.tty else line, end="" if self.tty else "\n",
              file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.shown and self.tty:
            print(file=sys.stderr)


# -- plan -----------------------------------------------------------------------------------
def _load(args):
    from sim.maps import MapError, load_map, parse_point, read_scen

    try:
        grid = load_map(args.map)
        goals = [parse_point(g) for g in args.goal or []]
        starts = [parse_point(s) for s in args.start or []]
        scen = read_scen(args.scen) if args.scen else []
    except MapError as exc:
        raise UsageError(str(exc)) from None
    if args.limit is not None:
        if args.limit < 1:
            raise UsageError(f"--limit {args.limit}: must be at least 1")
        if len(scen) > args.limit:
            # Spread evenly over the file, so that every bucket (length class) is sampled.
            scen = [scen[i] for i in np.linspace(0, len(scen) - 1, args.limit).round().astype(int)]
    for what, pts in (("goal", goals), ("start", starts)):
        for x, y in pts:
            if not (0 <= x < grid.cols and 0 <= y < grid.rows):
                raise UsageError(f"{what} {x},{y} is outside the {grid.cols}x{grid.rows} map")
            if not grid.free[y, x]:
                raise UsageError(f"{what} {x},{y} is on an obstacle")
    for s in scen:
        for what, (x, y) in (("start", s.start), ("goal", s.goal)):
            if not (0 <= x < grid.cols and 0 <= y < grid.rows) or not grid.free[y, x]:
                raise UsageError(f"scenario {what} {x},{y} is not a free cell of {grid.name}")
    return grid, goals, starts, scen


def spread_starts(free: np.ndarray, n: int) -> list[tuple[int, int]]:
    """About ``n`` x ``n`` free cells spread evenly over the map (the paper's Fig. 1)."""
    rows, cols = free.shape
    out = []
    for fy in (np.arange(n) + 0.5) / n:
        for fx in (np.arange(n) + 0.5) / n:
            x, y = int(fx * cols), int(fy * rows)
            if free[y, x]:
                out.append((x, y))
    return out


def _run_one(config, grid, goals, starts, progress):
    from sim import bignum, golden
    from sim.trajectory import discrete_path, robot_path

    try:
        problem = golden.prepare(grid.free, goals, config)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    model = golden.GoldenModel(config, problem, progress=progress)
    t0 = time.perf_counter()
    result = model.run()
    seconds = time.perf_counter() - t0
    rows, cols = grid.free.shape
    values = result.values[:, :rows, :cols]
    ints = bignum.to_ints(values)
    goal_mask = problem.sat[:rows, :cols]
    free = ~problem.const[:rows, :cols] | goal_mask
    paths = []
    for s in starts:
        if problem.unreachable[s[1], s[0]]:
            from sim.trajectory import Path as TPath
            paths.append((TPath(s), TPath(s)))
            continue
        paths.append((discrete_path(ints, goal_mask, s),
                      robot_path(ints, free, goal_mask, s)))
    return problem, result, values, paths, seconds


def cmd_plan(args) -> int:
    grid, goals, starts, scen = _load(args)
    config = config_from_args(args, grid.free.shape)
    if not goals:
        goals = list(grid.goals)
    if args.spread:
        starts = starts + spread_starts(grid.free, args.spread)
    if not starts and not scen:
        starts = list(grid.starts)
    # One run per goal set: the given/map goals for all starts, or each scenario's own goal.
    runs = []
    if goals:
        runs.append((goals, starts + [s.start for s in scen], scen))
    elif scen:
        by_goal: dict = {}
        for s in scen:
            by_goal.setdefault(s.goal, []).append(s)
        runs = [([g], [s.start for s in ss], ss) for g, ss in by_goal.items()]
    else:
        raise UsageError("no goal: give --goal X,Y (or G cells in the map, or --scen FILE)")
    staging = _Staging(Path(args.out))
    print(f"harmonic plan {grid.name}: {grid.rows}x{grid.cols} map, {config.describe()}",
          file=sys.stderr)
    records, first = [], None
    totals = {"sweeps": 0, "block_iterations": 0, "cycles": 0, "seconds": 0.0}
    progress = _Progress(len(config.schedule), enabled=not args.quiet)
    for run_goals, run_starts, run_scen in runs:
        problem, result, values, paths, seconds = _run_one(config, grid, run_goals, run_starts,
                                                           progress)
        if first is None:
            first = (problem, result, values, paths)
        for k in ("sweeps", "block_iterations", "cycles"):
            totals[k] += getattr(result, k)
        totals["seconds"] += seconds
        optimum = {}
        if goals:
            optimum = {len(starts) + i: s.optimal_length for i, s in enumerate(run_scen)}
        else:
            optimum = {i: s.optimal_length for i, s in enumerate(run_scen)}
        for i, (dp, rp) in enumerate(paths):
            rec = {"start": list(dp.start), "reached": dp.reached,
                   "goal": list(dp.goal) if dp.goal else None,
                   "discrete_steps": len(dp.points) - 1,
                   "robot": rp.as_dict(), "status": result.status}
            if i in optimum:
                rec["optimal_length"] = optimum[i]
                if rp.reached and optimum[i] > 0:
                    rec["length_ratio"] = round(rp.length / optimum[i], 4)
            records.append(rec)
        progress.close()
        if not args.quiet:
            print(f"  goals {run_goals[:3]}{'...' if len(run_goals) > 3 else ''}: "
                  f"{result.status} at p={result.precision}, {result.sweeps} sweeps, "
                  f"{result.block_iterations} block iterations, {result.cycles} cycles "
                  f"({seconds:.2f} s)", file=sys.stderr)
    problem, result, values, paths = first
    statuses = {r["status"] for r in records} | {result.status}
    ratios = [r["length_ratio"] for r in records if "length_ratio" in r]
    summary = {
        "map": str(args.map),
        "map_shape": [grid.rows, grid.cols],
        "status": "complete" if statuses == {"complete"} else "incomplete",
        "precision": result.precision,
        "schedule": list(config.schedule),
        "sweeps": totals["sweeps"],
        "block_iterations": totals["block_iterations"],
        "cycles": totals["cycles"],
        "hardware_seconds_at_150MHz": totals["cycles"] / 150e6,
        "golden_seconds": round(totals["seconds"], 3),
        "free": problem.n_free,
        "unreachable": int(problem.unreachable.sum()),
        "stuck": result.stuck,
        "goals": [list(g) for g in problem.goals],
        "runs": len(runs),
        "paths": records,
        "reached": sum(r["reached"] for r in records),
        "robot_reached": sum(r["robot"]["reached"] for r in records),
        "path_length_ratio": round(float(np.mean(ratios)), 4) if ratios else None,
        "config": config.as_dict(),
    }
    _write_plan(staging, summary, problem, result, values, paths, grid, config)
    print(f"wrote {args.out}/summary.json, potential.npz, potential.png: {summary['status']} "
          f"at p={summary['precision']}, {summary['reached']}/{len(records)} paths reach a goal",
          file=sys.stderr)
    return 0


def _write_plan(staging, summary, problem, result, values, paths, grid, config):
    from sim import bignum
    from sim.plot import plot_potential

    rows, cols = grid.free.shape
    with staging as tmp:
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        np.savez_compressed(
            tmp / "potential.npz",
            limbs=bignum.to_limbs64(values, result.precision).astype(np.uint64),
            precision=np.int64(result.precision),
            obstacle=problem.const[:rows, :cols] & ~problem.sat[:rows, :cols],
            goal=problem.sat[:rows, :cols])
        plot_potential(bignum.log2(values, result.precision),
                       problem.const[:rows, :cols] & ~problem.sat[:rows, :cols],
                       problem.sat[:rows, :cols], [rp for _, rp in paths], tmp / "potential.png",
                       title=f"{grid.name}: {result.status}, p = {result.precision}, "
                             f"{result.block_iterations} block iterations",
                       precision=result.precision)


# -- generate / simulate ------------------------------------------------------------------------
def cmd_generate(args) -> int:
    from gen import generate

    config = config_from_args(args)
    staging = _Staging(Path(args.out))
    with staging as tmp:
        report = generate.generate(config, tmp, unit=args.unit, quiet=args.quiet)
    print(f"wrote {args.out}: {', '.join(report['files'])}", file=sys.stderr)
    return 0


def cmd_simulate(args) -> int:
    if args.sim not in ("icarus", "verilator"):
        raise UsageError(f"--sim {args.sim!r}: unknown simulator; choose icarus or verilator")
    from gen import simulate

    grid, goals, starts, _ = _load(args)
    config = config_from_args(args, grid.free.shape)
    goals = goals or list(grid.goals)
    if not goals:
        raise UsageError("no goal: give --goal X,Y (or G cells in the map)")
    staging = _Staging(Path(args.out))
    return simulate.simulate(config, grid, goals, starts or list(grid.starts), args.sim, staging,
                             quiet=args.quiet)


def cmd_report(args) -> int:
    from sim import report

    argv = ["--out", args.out] + (["--quick"] if args.quick else []) + (
        ["--only", args.only] if args.only else [])
    return report.main(argv)


# -- entry point -----------------------------------------------------------------------------
def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="harmonic", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    plan = sub.add_parser("plan", help="run the golden model on a map and draw trajectories")
    plan.add_argument("map", help="MovingAI .map, ROS .yaml, image, or text map")
    plan.add_argument("--goal", action="append", metavar="X,Y", help="goal cell (repeatable)")
    plan.add_argument("--start", action="append", metavar="X,Y", help="start cell (repeatable)")
    plan.add_argument("--spread", type=int, default=0, metavar="N",
                      help="add N x N equally spread starts")
    plan.add_argument("--scen", metavar="FILE", help="MovingAI .scen file")
    plan.add_argument("--limit", type=int, metavar="N",
                      help="N scenarios spread evenly over the file (all buckets)")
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
    sim.add_argument("map")
    sim.add_argument("--goal", action="append", metavar="X,Y")
    sim.add_argument("--start", action="append", metavar="X,Y")
    sim.add_argument("--scen", default=None, help=argparse.SUPPRESS)
    sim.add_argument("--limit", type=int, default=None, help=argparse.SUPPRESS)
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
