"""The environment grid every map reader returns, scenarios, and the errors of map input.

Coordinates follow MovingAI everywhere: a cell is ``(x, y)`` with ``x`` the column and ``y``
the row, ``(0, 0)`` the top-left cell, so ``free[y, x]``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["GridMap", "MapError", "Scenario", "file_error", "parse_point", "parse_world_point"]


class MapError(ValueError):
    """A map, scenario or point that cannot be read; the message is one line."""

    def __init__(self, message: str) -> None:
        super().__init__(" ".join(str(message).split()))


def file_error(path: Any, problem: str) -> MapError:
    """Build a :class:`MapError` of the form ``"<path>: <problem>"``."""
    return MapError(f"{path}: {problem}")


# --------------------------------------------------------------------------------------------
# Data classes
# --------------------------------------------------------------------------------------------


#: Cells added before rounding a world point down to its cell (see ``world_to_cell``).
_EDGE = 1e-9


@dataclass(eq=False)
class GridMap:
    """An environment grid.

    Parameters
    ----------
    free : numpy.ndarray
        Boolean array of shape ``(rows, cols)``; ``True`` is passable. Index as ``free[y, x]``.
    goals : list of tuple of int
        Goal cells ``(x, y)`` defined by the map itself (text ``G``); may be empty. Text maps
        list them in row-major order (top row first, left to right).
    starts : list of tuple of int
        Start cells ``(x, y)`` defined by the map itself (text ``S``); may be empty.
    name : str
        Name of the map, normally the file stem.
    resolution : float or None
        Metres per cell for ROS maps, else ``None``.
    origin : tuple of float or None
        World ``(x, y)`` of the lower-left corner of the lower-left cell (ROS), else ``None``.
    yaw : float
        Rotation of the map in the world (ROS ``origin[2]``, radians); 0 for all other maps.
    unknown : numpy.ndarray or None
        Boolean array of the cells of unknown occupancy (ROS maps), which are not free unless
        the reader was told otherwise; ``None`` when the format has no such cells. It only
        lets error messages say "unknown space" rather than "obstacle".

    Notes
    -----
    Image row 0 is the top of the map while world y grows upwards, so row ``y`` of the array is
    ``rows - 1 - y`` cells above the origin.
    """

    free: np.ndarray
    goals: list[tuple[int, int]] = field(default_factory=list)
    starts: list[tuple[int, int]] = field(default_factory=list)
    name: str = "map"
    resolution: float | None = None
    origin: tuple[float, float] | None = None
    yaw: float = 0.0
    unknown: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.free = np.asarray(self.free, dtype=bool)
        if self.free.ndim != 2:
            raise MapError(f"map {self.name!r}: free must be 2-D, got shape {self.free.shape}")
        if self.unknown is not None:
            self.unknown = np.asarray(self.unknown, dtype=bool)
            if self.unknown.shape != self.free.shape:
                raise MapError(f"map {self.name!r}: unknown has shape {self.unknown.shape}, "
                               f"free {self.free.shape}")
        self.goals = [(int(x), int(y)) for x, y in self.goals]
        self.starts = [(int(x), int(y)) for x, y in self.starts]
        if self.origin is not None:
            self.origin = (float(self.origin[0]), float(self.origin[1]))
        if self.resolution is not None:
            self.resolution = float(self.resolution)

    @property
    def rows(self) -> int:
        """Number of rows (map height in cells)."""
        return int(self.free.shape[0])

    @property
    def cols(self) -> int:
        """Number of columns (map width in cells)."""
        return int(self.free.shape[1])

    @property
    def obstacle(self) -> np.ndarray:
        """Boolean array, ``True`` where the cell is not passable (``~free``)."""
        return ~self.free

    def contains(self, x: int, y: int) -> bool:
        """Return whether cell ``(x, y)`` lies inside the map."""
        return 0 <= x < self.cols and 0 <= y < self.rows

    def check_cell(self, point: tuple[int, int], what: str = "cell") -> tuple[int, int]:
        """Check that ``point`` is a free cell of the map and return it as ``(x, y)``.

        Parameters
        ----------
        point : tuple of int
            Cell ``(x, y)``.
        what : str
            Word used in the error message, e.g. ``"goal"`` or ``"start"``.

        Raises
        ------
        MapError
            If the cell is outside the map or on an obstacle.
        """
        x, y = int(point[0]), int(point[1])
        if not self.contains(x, y):
            raise MapError(f"{what} ({x}, {y}) is outside the map {self.name!r} "
                           f"({self.cols} columns x {self.rows} rows)")
        if not self.free[y, x]:
            raise MapError(f"{what} ({x}, {y}) is {self.blocked_word(x, y)} of the map "
                           f"{self.name!r}")
        return x, y

    def blocked_word(self, x: int, y: int) -> str:
        """How to name the non-free cell ``(x, y)``: ``"in unknown space"`` or ``"on an
        obstacle"``."""
        if self.unknown is not None and self.unknown[y, x]:
            return "in unknown space"
        return "on an obstacle"

    @property
    def has_world(self) -> bool:
        """Whether the map carries a resolution and an origin (world coordinates)."""
        return self.resolution is not None and self.origin is not None

    def _frame(self) -> tuple[float, float, float]:
        if not self.has_world:
            raise MapError(f"map {self.name!r} has no resolution/origin (not a ROS map), "
                           "so it has no world coordinates")
        return self.resolution, self.origin[0], self.origin[1]

    def world_to_cell(self, wx: float, wy: float) -> tuple[int, int]:
        """Return the cell ``(x, y)`` that contains the world point ``(wx, wy)``.

        The result is not clipped: use :meth:`contains` to check it is inside the map. A
        cell holds its lower and left edges; a point given on an edge in decimals (0.3 m with
        0.05 m cells) lands where it is written, not a cell short of it where binary floating
        point puts ``0.3 / 0.05`` (5.999...).

        Raises
        ------
        MapError
            If the map has no resolution and origin.
        """
        res, ox, oy = self._frame()
        dx, dy = wx - ox, wy - oy
        if self.yaw:
            c, s = math.cos(self.yaw), math.sin(self.yaw)
            dx, dy = c * dx + s * dy, -s * dx + c * dy
        col = math.floor(dx / res + _EDGE)
        up = math.floor(dy / res + _EDGE)
        return col, self.rows - 1 - up

    def cell_to_world(self, x: int, y: int) -> tuple[float, float]:
        """Return the world coordinates of the centre of cell ``(x, y)``.

        Raises
        ------
        MapError
            If the map has no resolution and origin.
        """
        return self.point_to_world(x + 0.5, y + 0.5)

    def point_to_world(self, px: float, py: float) -> tuple[float, float]:
        """Return the world coordinates of the point ``(px, py)`` in cell units.

        Cell ``(x, y)`` covers ``[x, x + 1) x [y, y + 1)``, as the trajectories' points do, so
        its centre is ``(x + 0.5, y + 0.5)``. map_server's yaw turns the map about its origin
        (the lower-left corner of the lower-left cell), counter-clockwise.

        Raises
        ------
        MapError
            If the map has no resolution and origin.
        """
        res, ox, oy = self._frame()
        dx = px * res
        dy = (self.rows - py) * res
        if self.yaw:
            c, s = math.cos(self.yaw), math.sin(self.yaw)
            dx, dy = c * dx - s * dy, s * dx + c * dy
        return ox + dx, oy + dy

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, GridMap):
            return NotImplemented
        return (self.free.shape == other.free.shape and bool(np.array_equal(self.free, other.free))
                and self.goals == other.goals and self.starts == other.starts
                and self.name == other.name and self.resolution == other.resolution
                and self.origin == other.origin and self.yaw == other.yaw
                and _same_mask(self.unknown, other.unknown))

    def __repr__(self) -> str:
        extra = ""
        if self.resolution is not None:
            extra = f", resolution={self.resolution}, origin={self.origin}, yaw={self.yaw}"
        return (f"GridMap(name={self.name!r}, rows={self.rows}, cols={self.cols}, "
                f"free={int(self.free.sum())}, goals={self.goals}, starts={self.starts}{extra})")


def _same_mask(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return a.shape == b.shape and bool(np.array_equal(a, b))


@dataclass(frozen=True)
class Scenario:
    """One MovingAI scenario problem.

    Attributes
    ----------
    bucket : int
        Difficulty bucket (``floor(optimal_length / 4)`` in the benchmark sets).
    map_name : str
        Map path as written in the file (e.g. ``maps/dao/arena.map``).
    width, height : int
        Size of the map the problem was made for.
    start, goal : tuple of int
        Cells ``(x, y)``.
    optimal_length : float
        Shortest 8-connected path length, diagonal cost sqrt(2), no corner cutting.
    """

    bucket: int
    map_name: str
    width: int
    height: int
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal_length: float


def parse_point(text: str) -> tuple[int, int]:
    """Parse a cell given as ``"X,Y"`` (column, row).

    Parameters
    ----------
    text : str
        Two non-negative integers separated by a comma; spaces around them are allowed.

    Returns
    -------
    tuple of int
        ``(x, y)``.

    Raises
    ------
    MapError
        If the text is not of that form.
    """
    m = re.fullmatch(r"\s*([+-]?\d+)\s*,\s*([+-]?\d+)\s*", str(text))
    if not m:
        raise MapError(f"point {text!r}: expected X,Y with two integers, e.g. 3,4")
    x, y = int(m.group(1)), int(m.group(2))
    if x < 0 or y < 0:
        raise MapError(f"point {text!r}: coordinates must be non-negative (x is the column, "
                       "y the row, 0,0 the top-left cell)")
    return x, y


def parse_world_point(text: str) -> tuple[float, float]:
    """Parse a world point given as ``"X,Y"`` in metres (any sign, decimals allowed).

    Raises
    ------
    MapError
        If the text is not two finite numbers separated by a comma.
    """
    parts = str(text).split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        x, y = float(parts[0]), float(parts[1])
    except ValueError:
        raise MapError(f"point {text!r}: expected X,Y in metres, e.g. 1.5,-0.25") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise MapError(f"point {text!r}: coordinates must be finite numbers")
    return x, y
