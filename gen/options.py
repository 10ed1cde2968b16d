"""What every command of the command line shares: configuration flags, map input, errors,
output folders that are never half-written, progress lines.

The configuration flags' defaults are read from :class:`hdl.params.HarmonicConfig`, the one
source of truth of the design's parameters.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from hdl.params import HarmonicConfig
from sim.maps import GridMap, MapError, Scenario, load_map, parse_point, read_scen
from sim.planning.planner import select_scenarios

__all__ = ["UsageError", "DEFAULTS", "add_config_args", "config_from_args", "add_map_args",
           "MapInput", "load_map_input", "Staging", "Progress"]

#: The default design (SPEC section 4), whose fields are the flags' defaults.
DEFAULTS = HarmonicConfig()


class UsageError(Exception):
    """Bad input: reported as one line, exit status 2."""


# -- configuration flags (the same for every command) ---------------------------------------
def _shape_text(shape) -> str:
    return f"{shape[0]}x{shape[1]}"


def _pair(text: str, flag: str) -> tuple[int, int]:
    try:
        r, c = text.lower().split("x")
        r, c = int(r), int(c)
    except ValueError:
        raise UsageError(f"{flag} {text!r}: expected ROWSxCOLS, e.g. "
                         f"{_shape_text(DEFAULTS.array)}") from None
    if r < 1 or c < 1:
        raise UsageError(f"{flag} {text}: rows and columns must be positive")
    return r, c


def add_config_args(p: argparse.ArgumentParser) -> None:
    """The configuration flags of SPEC section 7."""
    d = DEFAULTS
    g = p.add_argument_group("configuration")
    g.add_argument("--array", default=_shape_text(d.array), metavar="RxC",
                   help=f"nodes of the physical array = block shape (default "
                        f"{_shape_text(d.array)})")
    g.add_argument("--cluster", default=_shape_text(d.cluster), metavar="RxC",
                   help=f"nodes sharing one block RAM (default {_shape_text(d.cluster)})")
    g.add_argument("--blocks", default=None, metavar="RxC",
                   help="blocks of the environment (default: as many as the map needs)")
    g.add_argument("--pmax", type=int, default=None, metavar="P",
                   help=f"largest precision in bits (default {d.pmax}, or the schedule's top)")
    g.add_argument("--schedule", default=None, metavar="P1,P2,...",
                   help="increasing precision levels (default arithmetic up to pmax)")
    g.add_argument("--precision", type=int, default=None, metavar="P",
                   help="a single precision level P (same as --schedule P)")
    g.add_argument("--iters", type=int, default=d.iters, metavar="I",
                   help=f"iterations per block visit at most (default {d.iters})")


def config_from_args(args, map_shape: tuple[int, int] | None = None) -> HarmonicConfig:
    """Build the one configuration object from the flags (``UsageError`` on bad values)."""
    array = _pair(args.array, "--array")
    cluster = _pair(args.cluster, "--cluster")
    if args.blocks is not None:
        blocks = _pair(args.blocks, "--blocks")
    elif map_shape is not None:
        blocks = (math.ceil(map_shape[0] / array[0]), math.ceil(map_shape[1] / array[1]))
    else:
        blocks = DEFAULTS.blocks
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
        pmax = max(DEFAULTS.pmax, schedule[-1]) if schedule else DEFAULTS.pmax
    try:
        return HarmonicConfig(array=array, cluster=cluster, blocks=blocks, pmax=pmax,
                              schedule=schedule, iters=args.iters)
    except (TypeError, ValueError) as exc:
        hint = ""
        if args.blocks is None and map_shape is not None and "1024" in str(exc):
            hint = (f" (a {map_shape[0]}x{map_shape[1]} map needs {blocks[0]}x{blocks[1]} blocks "
                    f"of {array[0]}x{array[1]}: give a larger --array or a smaller --pmax)")
        raise UsageError(f"{exc}{hint}") from None


# -- map input ----------------------------------------------------------------------------------
def add_map_args(p: argparse.ArgumentParser, *, scenarios: bool = True) -> None:
    """The map, its goals and starts (and scenarios)."""
    p.add_argument("map", help="MovingAI .map, ROS .yaml, image, or text map")
    p.add_argument("--goal", action="append", metavar="X,Y", help="goal cell (repeatable)")
    p.add_argument("--start", action="append", metavar="X,Y", help="start cell (repeatable)")
    if scenarios:
        p.add_argument("--scen", metavar="FILE", help="MovingAI .scen file")
        p.add_argument("--limit", type=int, metavar="N",
                       help="N scenarios spread evenly over the file (all buckets)")
    else:
        # Accepted (and ignored) as before; the hardware run takes the goals and starts.
        p.add_argument("--scen", default=None, help=argparse.SUPPRESS)
        p.add_argument("--limit", type=int, default=None, help=argparse.SUPPRESS)


@dataclass
class MapInput:
    """A map with the goals, starts and scenarios given for it, checked."""

    grid: GridMap
    goals: list[tuple[int, int]]
    starts: list[tuple[int, int]]
    scenarios: list[Scenario]


def load_map_input(args) -> MapInput:
    """Read ``args.map`` and check every goal, start and scenario against it."""
    try:
        grid = load_map(args.map)
        goals = [parse_point(g) for g in args.goal or []]
        starts = [parse_point(s) for s in args.start or []]
        scen = read_scen(args.scen) if args.scen else []
    except MapError as exc:
        raise UsageError(str(exc)) from None
    if args.limit is not None and args.limit < 1:
        raise UsageError(f"--limit {args.limit}: must be at least 1")
    scen = select_scenarios(scen, args.limit)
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
    return MapInput(grid, goals, starts, scen)


# -- output that is never half-written ---------------------------------------------------
class Staging:
    """Write into a temporary folder next to ``out``; move the files in only on success."""

    def __init__(self, out: Path):
        self.out = out = Path(out)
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


class Progress:
    """One status line per second on stderr for long runs (a golden-model progress hook)."""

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
        self.shown = False
