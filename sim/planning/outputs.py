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

import json
from pathlib import Path

import numpy as np

from sim.golden import bignum
from sim.planning.planner import PlanResult
from sim.planning.plot import plot_potential

__all__ = ["OUTPUT_FILES", "write_outputs"]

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
