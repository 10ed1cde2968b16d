"""The one writer of a planning result: ``summary.json``, ``potential.npz``, ``potential.png``.

File contents (SPEC section 7): ``summary.json`` is :meth:`PlanResult.summary`;
``potential.npz`` holds ``limbs`` (uint64, rows x cols x ceil(p/64), least significant limb
first), ``precision``, ``obstacle`` and ``goal``; the picture is the potential in log scale
with the robots' paths (the paper's Fig. 1).

A cropped or resampled run stays in the map's own cells: the arrays of ``potential.npz`` are
frame-sized (the map's size, or its size in coarse cells), the cells outside the crop obstacles
of potential 0, and ``offset`` (x, y), ``crop_shape`` (rows, cols) and ``scale`` say where the
computed part is; maps with a world frame add ``resolution``, ``origin`` (x, y of the frame's
lower-left corner) and ``yaw``. The picture shows the computed part with the map's cells on
its axes.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import matplotlib
import numpy as np
from PIL import Image, ImageDraw

from sim.golden import bignum
from sim.maps import Window
from sim.planning.planner import PlanResult
from sim.planning.plot import plot_potential
from sim.planning.robot import RobotRun
from sim.planning.trajectory import Path as TrajPath

__all__ = ["OUTPUT_FILES", "write_outputs", "RUN_FILES", "TRAJECTORY_HEADER",
           "write_run_outputs"]

#: The files :func:`write_outputs` writes.
OUTPUT_FILES = ("summary.json", "potential.npz", "potential.png")


def write_outputs(result: PlanResult, out_dir) -> list[str]:
    """Write ``result`` into the folder ``out_dir`` (which must exist); returns the names."""
    out = Path(out_dir)
    frame = result.frame
    rows, cols = result.grid.free.shape
    problem, p = result.problem, result.precision
    goal = problem.sat[:rows, :cols]
    obstacle = problem.const[:rows, :cols] & ~goal
    (out / "summary.json").write_text(json.dumps(result.summary(), indent=2) + "\n")
    world = {}
    if frame.frame.has_world:
        world = {"resolution": np.float64(frame.frame.resolution),
                 "origin": np.array(frame.frame.origin), "yaw": np.float64(frame.frame.yaw)}
    limbs = bignum.to_limbs64(result.values, p).astype(np.uint64)
    np.savez_compressed(out / "potential.npz", limbs=frame.embed(limbs, 0),
                        precision=np.int64(p), obstacle=frame.embed(obstacle, True),
                        goal=frame.embed(goal, False), offset=np.array(frame.offset),
                        crop_shape=np.array([rows, cols]), scale=np.int64(frame.scale),
                        **world)
    where = ""
    if frame.offset != (0, 0) or (rows, cols) != frame.frame.free.shape:
        where = f" (cropped to {cols}x{rows} at {frame.offset[0]},{frame.offset[1]})"
    plot_potential(bignum.log2(result.values, p), obstacle, goal, result.drawn,
                   out / "potential.png",
                   title=f"{result.grid.name}{where}: {result.status}, p = {p}, "
                         f"{result.block_iterations} block iterations",
                   precision=p, offset=frame.offset)
    return list(OUTPUT_FILES)


# -- the robot in the loop (``harmonic run``) ---------------------------------------------------
#: The files :func:`write_run_outputs` writes.
RUN_FILES = ("summary.json", "trajectory.csv", "run.png", "run.gif")
#: Pixels per cell of the animation (at most; large maps get fewer).
GIF_CELL = 8


def write_run_outputs(summary: dict, run: RobotRun, window: Window, out_dir) -> list[str]:
    """Write a robot run into the folder ``out_dir`` (which must exist); returns the names.

    ``summary`` is written as ``summary.json``; ``trajectory.csv`` has one row per move
    (``cycle,x,y,direction``: the robot's clock, its fixed-point position in the frame's cells,
    the direction in degrees counter-clockwise from east, ``none`` for the start); ``run.png``
    is the final potential with the driven path and the obstacles found; ``run.gif`` the
    potential and the robot over time.
    """
    out = Path(out_dir)
    ox, oy = window.offset
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    with open(out / "trajectory.csv", "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(TRAJECTORY_HEADER)
        for s in run.samples:
            deg = s.degrees
            w.writerow([s.cycle, repr(s.x + ox), repr(s.y + oy),
                        "none" if deg is None else f"{deg:.3f}"])
    rows, cols = window.grid.free.shape
    goal = run.const[:rows, :cols] & run.sat[:rows, :cols]
    obstacle = run.const[:rows, :cols] & ~goal
    p = run.result.precision
    first = run.samples[0]
    path = TrajPath((int(first.x), int(first.y)), [(s.x, s.y) for s in run.samples],
                    run.reached, run.goal)
    found = [(e.x, e.y) for e in run.events if e.kind == "set_obstacle"]
    opened = [(e.x, e.y) for e in run.events if e.kind == "clear_obstacle"]
    plot_potential(bignum.log2(run.result.values, p)[:rows, :cols], obstacle, goal, [path],
                   out / "run.png",
                   title=f"{window.grid.name}: {run.reason}, {run.time} cycles, "
                         f"p = {p}, {len(run.events)} events",
                   precision=p, offset=window.offset,
                   marks=[("obstacle found", "#ff8c00", found),
                          ("opening found", "#00e0ff", opened)])
    _write_gif(run, rows, cols, out / "run.gif")
    return list(RUN_FILES)


#: Header of ``trajectory.csv``.
TRAJECTORY_HEADER = ("cycle", "x", "y", "direction")


def _write_gif(run: RobotRun, rows: int, cols: int, path: Path) -> None:
    """Frames of the potential (log scale, obstacles dark) with the robot's path so far."""
    k = max(1, min(GIF_CELL, 480 // max(rows, cols)))
    cmap = matplotlib.colormaps["viridis"]
    times = np.array([s.cycle for s in run.samples])
    pts = [(s.x * k, s.y * k) for s in run.samples]
    images = []
    for fr in run.frames:
        lv = fr.log2[:rows, :cols]
        finite = np.isfinite(lv)
        lo = float(lv[finite].min()) if finite.any() else -1.0
        norm = np.where(finite, (lv - lo) / max(-lo, 1e-9), 0.0)
        rgb = (cmap(norm)[..., :3] * 255).astype(np.uint8)
        rgb[~finite] = (32, 32, 32)
        img = Image.fromarray(np.kron(rgb, np.ones((k, k, 1), dtype=np.uint8)))
        draw = ImageDraw.Draw(img)
        upto = int(np.searchsorted(times, fr.time, side="right"))
        trail = pts[:max(1, upto)]
        if len(trail) > 1:
            draw.line(trail, fill=(255, 80, 80), width=max(1, k // 4))
        x, y = fr.x * k, fr.y * k
        r = max(2, k // 2)
        draw.ellipse((x - r, y - r, x + r, y + r), fill=(255, 255, 255))
        images.append(img)
    if not images:
        images = [Image.new("RGB", (cols * k, rows * k))]
    images[0].save(path, save_all=True, append_images=images[1:], duration=120, loop=0)
