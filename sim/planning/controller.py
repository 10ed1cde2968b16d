"""The robot of the loop and what its controller knows: the host software of ``harmonic run``.

:class:`Robot` is the same on the golden model (:class:`sim.planning.robot.RobotLoop`) and on
the hardware (:func:`sim.hardware.robot_bench.robot_job`): its fixed-point position (the
position module's format), its map of the obstacles and goals (the array's map, then what its
sensor found and the file events said), the sensing and the moves.
"""

from __future__ import annotations

import math

import numpy as np

from hdl.params import POSITION_FRACTION
from sim import golden

__all__ = ["STEP", "DEFAULT_SENSOR", "Robot"]

#: Cells the robot moves per tick (the tick period follows from the speed).
STEP = 0.25
#: Default sensor range in cells.
DEFAULT_SENSOR = 3.0

_ONE = 1 << POSITION_FRACTION


class Robot:
    """The robot and what its controller knows: the host software of the loop, the same on
    the golden model (:class:`sim.planning.robot.RobotLoop`) and on the hardware
    (:func:`sim.hardware.robot_bench.robot_job`).

    Parameters
    ----------
    problem : golden.Problem
        The map the array starts from: the robot's map (outside the grid: obstacle).
    start : (int, int)
        Start cell (the robot starts at its centre).
    world : ndarray of bool, optional
        Free cells of the true world (grid-sized); default the map itself.
    step : float
        Cells per move.
    sensor : float
        Range of the sensor in cells.
    """

    def __init__(self, problem: golden.Problem, start, *, world=None, step: float = STEP,
                 sensor: float = DEFAULT_SENSOR):
        rows, cols = problem.map_shape
        env = problem.const.shape
        self.blocked = problem.const & ~problem.sat
        self.goal = problem.const & problem.sat
        self.world = ~self.blocked
        if world is not None:
            self.world = np.zeros(env, dtype=bool)
            self.world[:rows, :cols] = world
        self.map_shape = (rows, cols)
        self.step = step
        self.sensor = float(sensor)
        self.x = start[0] * _ONE + _ONE // 2
        self.y = start[1] * _ONE + _ONE // 2

    @property
    def node(self) -> tuple[int, int]:
        return self.x >> POSITION_FRACTION, self.y >> POSITION_FRACTION

    def at_goal(self) -> bool:
        x, y = self.node
        return bool(self.goal[y, x])

    def known_event(self, kind: str, x: int, y: int) -> None:
        """A goal/obstacle change the host sends from a file: the robot's map follows it."""
        if kind == "set_goal":
            self.goal[y, x], self.blocked[y, x] = True, False
        elif kind == "clear_goal":
            self.goal[y, x] = False
        elif kind == "set_obstacle":
            self.goal[y, x], self.blocked[y, x] = False, True
        elif kind == "clear_obstacle":
            self.blocked[y, x] = False

    def _free(self, x_fixed: int, y_fixed: int) -> bool:
        rows, cols = self.map_shape
        cx, cy = x_fixed >> POSITION_FRACTION, y_fixed >> POSITION_FRACTION
        if not (0 <= cx < cols and 0 <= cy < rows) or x_fixed < 0 or y_fixed < 0:
            return False
        if self.blocked[cy, cx]:
            return False
        x, y = self.node
        # No corner cutting through a diagonal obstacle.
        return (cx, cy) == (x, y) or cx == x or cy == y or not (
            self.blocked[y, cx] and self.blocked[cy, x])

    def move(self, dx: int, dy: int) -> bool:
        """One step along ``(dx, dy)`` (or a slide along its larger component); False if
        every try enters a known obstacle or the direction is zero."""
        norm = math.hypot(dx, dy)
        if norm == 0:
            return False
        sx = round(self.step * dx / norm * _ONE)
        sy = round(self.step * dy / norm * _ONE)
        size = round(self.step * _ONE)
        slides = sorted([(abs(sx), (int(math.copysign(size, sx)), 0)),
                         (abs(sy), (0, int(math.copysign(size, sy))))], key=lambda c: -c[0])
        tries = [(sx, sy)] + [mv for magnitude, mv in slides if magnitude > 0]
        for mx, my in tries:
            if (mx or my) and self._free(self.x + mx, self.y + my):
                self.x, self.y = self.x + mx, self.y + my
                return True
        return False

    def sense(self) -> list[tuple[str, int, int]]:
        """Cells within the sensor's range that differ between the world and the map (the
        map then follows the world); the robot never reports a goal it knows as obstacle."""
        rows, cols = self.map_shape
        px, py = self.x / _ONE, self.y / _ONE
        r = self.sensor
        out = []
        for cy in range(max(0, int(py - r) - 1), min(rows, int(py + r) + 2)):
            for cx in range(max(0, int(px - r) - 1), min(cols, int(px + r) + 2)):
                if (cx + 0.5 - px) ** 2 + (cy + 0.5 - py) ** 2 > r * r:
                    continue
                if self.world[cy, cx] and self.blocked[cy, cx]:
                    self.blocked[cy, cx] = False
                    out.append(("clear_obstacle", cx, cy))
                elif not self.world[cy, cx] and not self.blocked[cy, cx] \
                        and not self.goal[cy, cx]:
                    self.blocked[cy, cx] = True
                    out.append(("set_obstacle", cx, cy))
        return out

    def no_move_reason(self, valid: bool) -> str:
        x, y = self.node
        if not valid:
            return (f"cannot move: no direction at {x},{y} (no ascent of the potential: no "
                    "path to a goal in the map as known)")
        return f"cannot move: every step from {x},{y} enters a known obstacle"
