"""What every command of the command line shares: configuration flags, map input, errors,
output folders that are never half-written, progress lines.

The configuration flags' defaults are read from :class:`hdl.params.HarmonicConfig`, the one
source of truth of the design's parameters.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable

import numpy as np

from hdl.params import HarmonicConfig
from sim.maps import (GridMap, MapError, Scenario, Window, load_map, parse_point,
                      parse_world_point, reachable, read_scen, scale_for_cell)
from sim.golden import Event
from sim.planning.autoconfig import AUTO, Choice, choose_config
from sim.planning.events import EventFileError, read_events
from sim.planning.planner import select_scenarios
from sim.planning.precision import find_precision_for_runs

__all__ = ["UsageError", "DEFAULTS", "add_config_args", "config_from_args", "choice_from_args",
           "add_map_args", "add_events_arg", "MapInput", "load_map_input", "describe_window",
           "choose", "show_probe", "world_values", "Staging", "Progress"]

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
                   help="increasing precision levels (default arithmetic up to pmax); auto: "
                        "arithmetic up to the least precision with no stuck node")
    g.add_argument("--precision", type=int, default=None, metavar="P",
                   help="a single precision level P (same as --schedule P)")
    g.add_argument("--iters", type=int, default=d.iters, metavar="I",
                   help=f"iterations per block visit at most (default {d.iters})")


def config_from_args(args, map_shape: tuple[int, int] | None = None,
                     needed: Callable[[int], int | None] | None = None) -> HarmonicConfig:
    """Build the one configuration object from the flags (``UsageError`` on bad values)."""
    return choice_from_args(args, map_shape, needed).config


def choice_from_args(args, map_shape: tuple[int, int] | None = None,
                     needed: Callable[[int], int | None] | None = None,
                     name: str = "map") -> Choice:
    """The configuration the flags ask for and how the rest was chosen.

    With a map (``map_shape``), what the flags leave open is chosen for it
    (:func:`sim.planning.autoconfig.choose_config`; ``needed`` is its precision finder);
    without one (``generate``), the flags and the defaults are taken as they are.
    """
    array = _pair(args.array, "--array")
    cluster = _pair(args.cluster, "--cluster")
    blocks = _pair(args.blocks, "--blocks") if args.blocks is not None else None
    if args.schedule is not None and args.precision is not None:
        raise UsageError("give --schedule or --precision, not both")
    schedule = None
    if args.schedule == AUTO:
        if map_shape is None:
            raise UsageError("--schedule auto needs a map (it runs the precision finder on it)")
        schedule = AUTO
    elif args.schedule is not None:
        try:
            schedule = tuple(int(s) for s in args.schedule.split(","))
        except ValueError:
            raise UsageError(f"--schedule {args.schedule!r}: expected P1,P2,... integers or "
                             "auto") from None
    elif args.precision is not None:
        schedule = (args.precision,)
    try:
        if map_shape is not None:
            return choose_config(map_shape, array=array, cluster=cluster, iters=args.iters,
                                 blocks=blocks, pmax=args.pmax, schedule=schedule,
                                 needed=needed, name=name)
        pmax = args.pmax
        if pmax is None:
            pmax = max(DEFAULTS.pmax, schedule[-1]) if schedule else DEFAULTS.pmax
        return Choice(HarmonicConfig(array=array, cluster=cluster,
                                     blocks=blocks or DEFAULTS.blocks, pmax=pmax,
                                     schedule=schedule, iters=args.iters), (), "as given")
    except (TypeError, ValueError) as exc:
        raise UsageError(str(exc)) from None


# -- map input ----------------------------------------------------------------------------------
def add_map_args(p: argparse.ArgumentParser, *, scenarios: bool = True) -> None:
    """The map, its goals and starts (and scenarios), resampling and cropping."""
    p.add_argument("map", help="MovingAI .map, ROS .yaml, image, or text map")
    p.add_argument("--goal", action="append", metavar="X,Y", help="goal cell (repeatable)")
    p.add_argument("--start", action="append", metavar="X,Y", help="start cell (repeatable)")
    p.add_argument("--goal-world", action="append", metavar="X,Y",
                   help="goal in metres, for maps with an origin and a resolution (repeatable)")
    p.add_argument("--start-world", action="append", metavar="X,Y",
                   help="start in metres (repeatable)")
    if scenarios:
        p.add_argument("--scen", metavar="FILE", help="MovingAI .scen file")
        p.add_argument("--limit", type=int, metavar="N",
                       help="N scenarios spread evenly over the file (all buckets)")
    else:
        # Accepted (and ignored) as before; the hardware run takes the goals and starts.
        p.add_argument("--scen", default=None, help=argparse.SUPPRESS)
        p.add_argument("--limit", type=int, default=None, help=argparse.SUPPRESS)
    g = p.add_argument_group("map grid")
    g.add_argument("--no-crop", action="store_true",
                   help="compute the whole map (default: the bounding box of the free space "
                        "the goals reach, plus one cell)")
    g.add_argument("--cell", type=float, metavar="METRES",
                   help="coarser cells of this size; a cell is free only if all the map's "
                        "cells in it are")
    g.add_argument("--scale", type=int, metavar="K",
                   help="coarser cells of K x K of the map's cells (as --cell)")


def add_events_arg(p: argparse.ArgumentParser) -> None:
    """``--events FILE``: goal/obstacle changes at given cycles (:mod:`sim.planning.events`)."""
    p.add_argument("--events", metavar="FILE",
                   help="CSV cycle,kind,x,y of goal/obstacle changes (kind set_goal, "
                        "clear_goal, set_obstacle, clear_obstacle; x, y map cells), applied "
                        "when the cycle counter reaches cycle")


#: Flags whose value may start with a minus sign.
WORLD_FLAGS = ("--goal-world", "--start-world")


def world_values(argv: list[str]) -> list[str]:
    """``argv`` with ``--goal-world -1.5,2`` written ``--goal-world=-1.5,2``.

    World coordinates are often negative (a ROS origin is seldom the map's corner), and
    argparse takes a value that starts with ``-`` and is not a plain number for a flag.
    """
    out, i = [], 0
    while i < len(argv):
        if argv[i] in WORLD_FLAGS and i + 1 < len(argv) and argv[i + 1][:1] == "-" \
                and argv[i + 1][1:2] in set("0123456789."):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
            continue
        out.append(argv[i])
        i += 1
    return out


@dataclass
class MapInput:
    """A map with the goals, starts and scenarios given for it, checked, in ``grid``'s cells.

    ``grid`` is ``window.grid``: the map resampled and cropped as the flags say. ``goals`` are
    the given ones, else the map's own; ``map_starts`` the map's own starts; ``events`` the
    ``--events`` file's, in grid cells.
    """

    grid: GridMap
    goals: list[tuple[int, int]]
    starts: list[tuple[int, int]]
    scenarios: list[Scenario]
    window: Window
    map_starts: list[tuple[int, int]]
    events: list[Event] = field(default_factory=list)

    @property
    def all_goals(self) -> list[tuple[int, int]]:
        """The goals, or with none given the scenarios' goals."""
        return self.goals or list(dict.fromkeys(s.goal for s in self.scenarios))


def _scale(args, source: GridMap) -> int:
    if args.cell is not None and args.scale is not None:
        raise UsageError("give --cell or --scale, not both")
    if args.scale is not None:
        if args.scale < 1:
            raise UsageError(f"--scale {args.scale}: must be at least 1")
        return args.scale
    if args.cell is not None:
        if not source.has_world:
            raise UsageError(f"--cell {args.cell:g}: the map {source.name!r} has no resolution "
                             "(not a ROS map): give --scale K, in cells of the map")
        try:
            return scale_for_cell(source, args.cell)
        except MapError as exc:
            raise UsageError(f"--cell {args.cell:g}: {exc}") from None
    return 1


def load_map_input(args, also_free: Callable[[Window], np.ndarray] | None = None) -> MapInput:
    """Read ``args.map``, resample and crop it, and place every goal, start and scenario.

    ``also_free(window)`` gives frame-sized cells to treat as free when cropping (the true
    world of ``harmonic run``): the crop then keeps all the space the goals reach in either.
    """
    try:
        source = load_map(args.map)
        given = {"goal": [parse_point(g) for g in args.goal or []],
                 "start": [parse_point(s) for s in args.start or []]}
        world = {"goal": [parse_world_point(g) for g in args.goal_world or []],
                 "start": [parse_world_point(s) for s in args.start_world or []]}
        scen = read_scen(args.scen) if args.scen else []
    except MapError as exc:
        raise UsageError(str(exc)) from None
    if args.limit is not None and args.limit < 1:
        raise UsageError(f"--limit {args.limit}: must be at least 1")
    window = Window.of(source, _scale(args, source))
    events = _events(args, source, window)
    try:
        placed = {what: [window.place(c, what) for c in given[what]]
                  + [window.place_world(w, what) for w in world[what]]
                  for what in ("goal", "start")}
        goals = list(dict.fromkeys(placed["goal"]
                                   or [window.place(c, "map goal") for c in source.goals]))
        starts = placed["start"]
        map_starts = list(dict.fromkeys(window.place(c, "map start") for c in source.starts))
        scen = [replace(s, start=window.place(s.start, "scenario start"),
                        goal=window.place(s.goal, "scenario goal"))
                for s in select_scenarios(scen, args.limit)]
    except MapError as exc:
        raise UsageError(str(exc)) from None
    keep = starts + map_starts + [s.start for s in scen] + [(e.x, e.y) for e in events]
    if also_free is not None and goals:
        ys, xs = np.nonzero(reachable(window.frame.free | also_free(window), goals))
        keep += [(int(x), int(y)) for x, y in zip(xs, ys)]
    if not args.no_crop:
        window = window.cropped(goals + [s.goal for s in scen], keep=keep)
    return MapInput(window.grid, [window.to_grid(g) for g in goals],
                    [window.to_grid(s) for s in starts], [window.scenario_to_grid(s) for s in scen],
                    window, [window.to_grid(s) for s in map_starts],
                    [replace(e, x=e.x - window.offset[0], y=e.y - window.offset[1])
                     for e in events])


def _events(args, source: GridMap, window: Window) -> list[Event]:
    """The ``--events`` file's events in the map's cells (checked), or none."""
    path = getattr(args, "events", None)
    if path is None:
        return []
    try:
        events = read_events(path, source.free.shape)
    except EventFileError as exc:
        raise UsageError(str(exc)) from None
    if window.scale > 1 and events:
        # An event names one of the map's cells; a coarse cell holds several of them.
        raise UsageError(f"--events {path}: events are in the map's cells and cannot be "
                         f"used with --scale/--cell (a coarse cell is {window.scale}x"
                         f"{window.scale} of them)")
    return events


def describe_window(window: Window) -> str | None:
    """One line on how the map was resampled and cropped, or ``None`` if it was not."""
    parts = []
    frame, grid = window.frame, window.grid
    if window.scale > 1:
        size = f" of {frame.resolution:g} m" if frame.has_world else ""
        parts.append(f"resampled by {window.scale} to {frame.cols}x{frame.rows} cells{size} "
                     "(a cell is free only if all of its cells are)")
    if grid.free.shape != frame.free.shape:
        parts.append(f"cropped to {grid.cols}x{grid.rows} cells at {window.offset[0]},"
                     f"{window.offset[1]} (the free space the goals reach, plus one cell; "
                     "--no-crop keeps the whole map)")
    return "  map " + "; ".join(parts) if parts else None


def choose(args, inp: MapInput, goal_sets, header: str, *, quiet: bool = False) -> Choice:
    """The configuration for the map of ``inp``; the precision finder runs on ``goal_sets``
    when the map does not fit the default pmax.

    Nothing is printed before the choice is made, so that a map that cannot be made to fit
    gets one line (the finder's probes are shown on a terminal only); then ``header``, how the
    map was resampled and cropped, what was chosen automatically and why (even when
    ``quiet``), and the configuration.
    """
    window = inp.window
    name = " ".join(["resampled"] * (window.scale > 1) + ["cropped"] * (
        window.grid.free.shape != window.frame.free.shape) + ["map"])
    shown = show_probe if sys.stderr.isatty() and not quiet else None
    choice = choice_from_args(args, inp.grid.free.shape, lambda limit: find_precision_for_runs(
        inp.grid.free, goal_sets, limit=limit, on_probe=shown)[0], name)
    line = describe_window(inp.window)
    auto = set(choice.chosen) - {"blocks"}
    lines = [header] + ([line] if line else []) + (
        [f"  automatic configuration: {choice.reason}"] if auto else []) + [
        f"  {choice.config.describe()}"]
    for text in lines:
        if not quiet or text.startswith("  automatic"):
            print(text, file=sys.stderr)
    return choice


def show_probe(p: int, stuck: int, seconds: float) -> None:
    """Progress of the precision finder, one line per precision probed."""
    print(f"    {p} bits: {stuck} stuck nodes at the least fixed point ({seconds:.1f} s)",
          file=sys.stderr)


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
