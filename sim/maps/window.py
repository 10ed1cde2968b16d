"""The part of a map that is planned: resampled conservatively, cropped to what goals reach.

A robot's map is mostly unknown space around a few rooms, and its cells may be finer than the
array needs. :func:`coarsen` merges ``k x k`` cells into one, :func:`crop` cuts a box out, and
both keep the world frame: the new grid's origin and resolution are set so that every point
keeps its world position. A :class:`Window` remembers how the planned grid sits in the map it
came from, so that every output can stay in that map's coordinates.

Three grids take part:

- the *source*, the map as read;
- the *frame*, the source coarsened by ``scale`` (the source itself when ``scale`` is 1): its
  cell ``(X, Y)`` covers the source cells ``[kX, kX + k) x [kY, kY + k)``, so the frame is
  aligned on the source's top-left corner and padded with obstacles at the right and bottom;
- the planned *grid*, the frame cropped at ``offset``: its cell ``(x, y)`` is the frame's cell
  ``(x + offset[0], y + offset[1])``.

Outputs are in frame cells (source cells when nothing is resampled) and, for maps with a
resolution and an origin, in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Iterable

import numpy as np
from scipy import ndimage

from sim.maps.grid import GridMap, MapError, Scenario

__all__ = ["Window", "coarsen", "crop", "reachable", "bounding_box", "scale_for_cell"]


def reachable(free: np.ndarray, goals: Iterable[tuple[int, int]]) -> np.ndarray:
    """Free cells 4-connected to one of ``goals`` (the cells the loader keeps free)."""
    free = np.asarray(free, dtype=bool)
    labels, _ = ndimage.label(free)
    wanted = [labels[y, x] for x, y in goals if free[y, x]]
    return np.isin(labels, wanted) & free


def bounding_box(mask: np.ndarray, margin: int = 1) -> tuple[int, int, int, int]:
    """``(x0, y0, x1, y1)`` (ends excluded) of the ``True`` cells plus ``margin`` cells each
    side, clipped to the grid: beyond its edge every cell already counts as an obstacle."""
    ys, xs = np.nonzero(mask)
    if xs.size == 0:
        raise ValueError("bounding_box of an empty mask")
    rows, cols = mask.shape
    return (max(0, int(xs.min()) - margin), max(0, int(ys.min()) - margin),
            min(cols, int(xs.max()) + 1 + margin), min(rows, int(ys.max()) + 1 + margin))


def crop(grid: GridMap, box: tuple[int, int, int, int]) -> GridMap:
    """The cells ``x0 <= x < x1``, ``y0 <= y < y1`` of ``grid`` as a map of their own.

    Goals and starts inside the box move with it (the others are dropped); the origin becomes
    the lower-left corner of the box, so :meth:`GridMap.point_to_world` gives every point the
    world position it had.
    """
    x0, y0, x1, y1 = box
    if not (0 <= x0 < x1 <= grid.cols and 0 <= y0 < y1 <= grid.rows):
        raise ValueError(f"crop box {box} is not inside the {grid.cols}x{grid.rows} map")

    def inside(cells):
        return [(x - x0, y - y0) for x, y in cells if x0 <= x < x1 and y0 <= y < y1]

    origin = grid.point_to_world(x0, y1) if grid.has_world else None
    return GridMap(free=grid.free[y0:y1, x0:x1].copy(), goals=inside(grid.goals),
                   starts=inside(grid.starts), name=grid.name, resolution=grid.resolution,
                   origin=origin, yaw=grid.yaw,
                   unknown=None if grid.unknown is None else grid.unknown[y0:y1, x0:x1].copy())


def coarsen(grid: GridMap, k: int) -> GridMap:
    """Merge every ``k x k`` cells of ``grid`` into one, conservatively.

    A coarse cell is free only if all its cells are free, so it is an obstacle as soon as one
    of them is an obstacle or unknown (a path through free coarse cells never crosses a cell
    the robot could not enter). The grid is aligned on the top-left corner and padded with
    obstacles to a multiple of ``k``; the resolution becomes ``k`` times coarser and the origin
    moves to the padded lower-left corner, so every point keeps its world position.
    """
    if isinstance(k, bool) or int(k) != k or k < 1:
        raise ValueError(f"scale must be a positive integer, got {k!r}")
    k = int(k)
    if k == 1:
        return grid
    rows, cols = -(-grid.rows // k), -(-grid.cols // k)

    def blocks(mask):
        padded = np.zeros((rows * k, cols * k), dtype=bool)
        padded[:grid.rows, :grid.cols] = mask
        return padded.reshape(rows, k, cols, k)

    free = blocks(grid.free).all(axis=(1, 3))
    unknown = None
    if grid.unknown is not None:
        unknown = blocks(grid.unknown).any(axis=(1, 3)) & ~free

    def merged(cells):
        return list(dict.fromkeys((x // k, y // k) for x, y in cells))

    world = grid.has_world
    return GridMap(free=free, goals=merged(grid.goals), starts=merged(grid.starts),
                   name=grid.name, resolution=grid.resolution * k if world else None,
                   origin=grid.point_to_world(0, rows * k) if world else None,
                   yaw=grid.yaw, unknown=unknown)


def scale_for_cell(grid: GridMap, metres: float) -> int:
    """The whole number ``k`` of ``grid``'s cells that make a cell of ``metres``.

    Raises
    ------
    MapError
        The map has no resolution, ``metres`` is smaller than its cells, or not a whole
        multiple of them.
    """
    if not grid.has_world:
        raise MapError(f"map {grid.name!r} has no resolution (not a ROS map): give the "
                       "scale K as a number of its cells instead")
    if not (math.isfinite(metres) and metres > 0):
        raise MapError(f"cell size {metres} m must be a positive number")
    res = grid.resolution
    ratio = metres / res
    if ratio < 1 - 1e-9:
        raise MapError(f"cell size {metres:g} m is smaller than the map's {res:g} m cells "
                       "(resampling only coarsens)")
    k = round(ratio)
    if abs(ratio - k) > 1e-6 * ratio:
        lower, upper = max(1, math.floor(ratio)), math.ceil(ratio)
        raise MapError(f"cell size {metres:g} m is not a whole number of the map's {res:g} m "
                       f"cells ({lower * res:g} or {upper * res:g} m would be)")
    return k


@dataclass(frozen=True)
class Window:
    """The planned grid and where it sits in the map it came from.

    Attributes
    ----------
    source : GridMap
        The map as read.
    frame : GridMap
        ``source`` coarsened by ``scale``.
    grid : GridMap
        ``frame`` cropped at ``offset``: what the array computes.
    scale : int
        Source cells per frame cell along each axis.
    offset : (int, int)
        Frame cell ``(x, y)`` of the grid's cell ``(0, 0)``.
    """

    source: GridMap
    frame: GridMap
    grid: GridMap
    scale: int = 1
    offset: tuple[int, int] = (0, 0)

    @classmethod
    def of(cls, source: GridMap, scale: int = 1) -> "Window":
        """The whole of ``source``, coarsened by ``scale``, not cropped."""
        frame = coarsen(source, scale)
        return cls(source, frame, frame, int(scale))

    # -- placing points given by the user --------------------------------------------------
    def place(self, cell: tuple[int, int], what: str = "cell",
              shown: str | None = None) -> tuple[int, int]:
        """The frame cell of the source cell ``cell``, checked free in both.

        ``what`` names the point in messages (``"goal"``), ``shown`` replaces the whole
        ``"goal X,Y"`` (a world point shows its metres).

        Raises
        ------
        MapError
            Outside the source, not free there, or in a frame cell that is not free.
        """
        x, y = cell
        src = self.source
        shown = shown or f"{what} {x},{y}"
        if not src.contains(x, y):
            raise MapError(f"{shown} is outside the {src.cols}x{src.rows} map")
        if not src.free[y, x]:
            raise MapError(f"{shown} is {src.blocked_word(x, y)}")
        fx, fy = x // self.scale, y // self.scale
        if not self.frame.free[fy, fx]:
            raise MapError(f"{shown} lies in the cell {fx},{fy} of the map resampled "
                           f"by {self.scale}, which is not free (one of its {self.scale}x"
                           f"{self.scale} cells is an obstacle or unknown)")
        return fx, fy

    def place_world(self, point: tuple[float, float], what: str = "point") -> tuple[int, int]:
        """The frame cell that holds the world point ``point`` (metres), checked free.

        Raises
        ------
        MapError
            The map has no world frame, the point is off the map, or its cell is not free.
        """
        wx, wy = point
        src = self.source
        if not src.has_world:
            raise MapError(f"{what} {wx:g},{wy:g} m: the map {src.name!r} has no resolution "
                           "and origin (not a ROS map), give the point in cells instead")
        x, y = src.world_to_cell(wx, wy)
        if not src.contains(x, y):
            (ax, ay), (bx, by) = src.point_to_world(0, src.rows), src.point_to_world(
                src.cols, 0)
            raise MapError(f"{what} {wx:g},{wy:g} m is off the map {src.name!r} (it would be "
                           f"cell {x},{y}; the map spans {ax:g},{ay:g} to {bx:g},{by:g} m)")
        return self.place((x, y), what, f"{what} {wx:g},{wy:g} m (cell {x},{y})")

    # -- cropping -----------------------------------------------------------------------------
    def cropped(self, goals: Iterable[tuple[int, int]], keep: Iterable[tuple[int, int]] = (),
                *, margin: int = 1) -> "Window":
        """This window cut down to the free space that ``goals`` reach, plus ``margin``.

        ``goals`` and ``keep`` are frame cells; the cells of ``keep`` (starts) are kept inside
        too, so that every start has a place in the grid even where no goal reaches it. With
        no goal, the window is returned whole (the caller reports the missing goal).
        """
        if self.grid is not self.frame:
            raise ValueError("a window is cropped once, from its frame")
        goals = list(goals)
        if not goals:
            return self
        mask = reachable(self.frame.free, goals)
        for x, y in keep:
            mask[y, x] = True
        box = bounding_box(mask, margin)
        return replace(self, grid=crop(self.frame, box), offset=box[:2])

    # -- from the grid back to the frame and the world ---------------------------------------
    def to_frame(self, cell: tuple[int, int]) -> tuple[int, int]:
        """Frame cell of the grid's cell ``cell``."""
        return cell[0] + self.offset[0], cell[1] + self.offset[1]

    def to_grid(self, cell: tuple[int, int]) -> tuple[int, int]:
        """Grid cell of the frame cell ``cell`` (which must lie inside the crop)."""
        x, y = cell[0] - self.offset[0], cell[1] - self.offset[1]
        if not self.grid.contains(x, y):
            raise ValueError(f"frame cell {cell} is outside the crop")
        return x, y

    def scenario_to_grid(self, s: Scenario) -> Scenario:
        """``s`` with its start and goal in grid cells (they are frame cells)."""
        return replace(s, start=self.to_grid(s.start), goal=self.to_grid(s.goal))

    def world(self, px: float, py: float) -> tuple[float, float] | None:
        """World position (metres) of the grid point ``(px, py)`` (cell units), or ``None``
        for maps without a world frame."""
        if not self.grid.has_world:
            return None
        return self.grid.point_to_world(px, py)

    def embed(self, array: np.ndarray, fill) -> np.ndarray:
        """A frame-sized copy of the grid-sized ``array`` (rows, cols, ...), ``fill`` around."""
        array = np.asarray(array)
        x0, y0 = self.offset
        out = np.full(self.frame.free.shape + array.shape[2:], fill, dtype=array.dtype)
        out[y0:y0 + self.grid.rows, x0:x0 + self.grid.cols] = array
        return out

    @property
    def free_outside(self) -> int:
        """Free frame cells outside the crop (none of them is reachable from a goal)."""
        return int(self.frame.free.sum()) - int(self.grid.free.sum())

    def as_dict(self) -> dict:
        """How the grid sits in the map, as written to ``summary.json`` under ``frame``."""
        g = self.grid
        out = {"cells": "frame", "scale": self.scale, "offset": list(self.offset),
               "shape": [self.frame.rows, self.frame.cols], "crop": [g.rows, g.cols],
               "source_shape": [self.source.rows, self.source.cols],
               "resolution": g.resolution, "origin": None, "yaw": g.yaw}
        if self.frame.has_world:
            out["origin"] = list(self.frame.origin)
        return out
