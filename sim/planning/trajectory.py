"""Trajectories on a computed potential.

Two ways to climb the potential from a start:

- :func:`discrete_path`: steepest ascent over the 4 neighbours (move to the strictly greatest
  neighbour). With no stuck node it always reaches a goal: every free node has a strictly
  greater neighbour, so the values strictly increase and the walk cannot cycle.
- :func:`robot_path`: the continuous path of a robot that follows the direction of the
  decision module (:func:`sim.golden.decision.decide`, the hardware's arithmetic) in small steps,
  with the nearest node given by the position module's rule (cell ``(X, Y)`` covers
  ``[X, X+1) x [Y, Y+1)``). Where a step would enter an obstacle, the robot takes one
  discrete step instead, as a robot's low-level controller would.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from sim.golden.decision import decide

__all__ = ["Path", "discrete_path", "robot_path", "octile_length", "octile_distance"]

# E, N, W, S in (dx, dy), the decision module's order.
_STEPS = ((1, 0), (0, -1), (-1, 0), (0, 1))


@dataclass
class Path:
    """A trajectory: points in cell coordinates (cell centres are at ``X + 0.5``)."""

    start: tuple[int, int]
    points: list[tuple[float, float]] = field(default_factory=list)
    reached: bool = False
    goal: tuple[int, int] | None = None
    fallback_steps: int = 0

    @property
    def length(self) -> float:
        pts = np.asarray(self.points, dtype=float)
        if len(pts) < 2:
            return 0.0
        return float(np.hypot(*np.diff(pts, axis=0).T).sum())

    def as_dict(self) -> dict:
        return {"start": list(self.start), "reached": self.reached,
                "goal": list(self.goal) if self.goal else None,
                "length": round(self.length, 4), "points": len(self.points),
                "fallback_steps": self.fallback_steps}


def _value(values, x, y):
    rows, cols = values.shape
    if 0 <= x < cols and 0 <= y < rows:
        return values[y, x]
    return 0


def _best_neighbour(values, x, y):
    best, here = None, values[y, x]
    for dx, dy in _STEPS:
        v = _value(values, x + dx, y + dy)
        if v > here and (best is None or v > best[0]):
            best = (v, x + dx, y + dy)
    return None if best is None else best[1:]


def discrete_path(values: np.ndarray, goal: np.ndarray, start: tuple[int, int]) -> Path:
    """Steepest 4-neighbour ascent from ``start`` until a goal.

    Parameters
    ----------
    values : ndarray of object
        Python ints of the potential (obstacles 0).
    goal : ndarray of bool
        Goal cells.
    start : (int, int)
        ``(x, y)`` of a free cell.
    """
    x, y = start
    path = Path(start, [(x + 0.5, y + 0.5)])
    for _ in range(values.size + 1):
        if goal[y, x]:
            path.reached, path.goal = True, (x, y)
            return path
        nxt = _best_neighbour(values, x, y)
        if nxt is None:
            return path
        x, y = nxt
        path.points.append((x + 0.5, y + 0.5))
    return path


def robot_path(values: np.ndarray, free: np.ndarray, goal: np.ndarray, start: tuple[int, int],
               *, step: float = 0.25, max_steps: int | None = None, decider=None) -> Path:
    """Continuous path following the decision module's direction from ``start``.

    Parameters
    ----------
    values : ndarray of object
        Python ints of the potential.
    free : ndarray of bool
        Cells the robot may enter (goals included).
    goal : ndarray of bool
    start : (int, int)
    step : float
        Step length in cells.
    max_steps : int, optional
        Default: 8 steps per cell of the map.
    decider : callable, optional
        ``decider(x, y)`` gives the decision (``valid``, ``dx``, ``dy``) at node ``(x, y)``;
        default :func:`sim.golden.decision.decide` on ``values`` (e.g. the simulated hardware's
        decisions read through the host interface instead).
    """
    def default_decider(x, y):
        return decide(values[y, x], _value(values, x + 1, y), _value(values, x, y - 1),
                      _value(values, x - 1, y), _value(values, x, y + 1))

    decider = decider or default_decider

    rows, cols = values.shape
    px, py = start[0] + 0.5, start[1] + 0.5
    path = Path(start, [(px, py)])
    limit = max_steps if max_steps is not None else 8 * values.size
    for _ in range(limit):
        x, y = int(math.floor(px)), int(math.floor(py))
        if goal[y, x]:
            path.reached, path.goal = True, (x, y)
            path.points.append((x + 0.5, y + 0.5))  # end at the goal node, as the scenarios do
            return path
        d = decider(x, y)
        moved = False
        if d.valid:
            norm = math.hypot(d.dx, d.dy)
            nx, ny = px + step * d.dx / norm, py + step * d.dy / norm
            cx, cy = int(math.floor(nx)), int(math.floor(ny))
            if 0 <= cx < cols and 0 <= cy < rows and free[cy, cx]:
                # Corner cutting through a diagonal obstacle is not allowed either.
                if (cx, cy) == (x, y) or free[y, cx] or free[cy, x]:
                    px, py, moved = nx, ny, True
        if not moved:
            nxt = _best_neighbour(values, x, y)
            if nxt is None:
                return path
            px, py = nxt[0] + 0.5, nxt[1] + 0.5
            path.fallback_steps += 1
        path.points.append((px, py))
    return path


def octile_length(points) -> float:
    """Length of a cell path with 8-connected octile costs (for comparing with MovingAI)."""
    pts = np.asarray(points, dtype=float)
    if len(pts) < 2:
        return 0.0
    d = np.abs(np.diff(pts, axis=0))
    return float((np.maximum(d[:, 0], d[:, 1]) + (math.sqrt(2) - 1)
                  * np.minimum(d[:, 0], d[:, 1])).sum())


def octile_distance(free: np.ndarray, goals) -> np.ndarray:
    """Shortest 8-connected distance from every free cell to the nearest of ``goals``.

    The MovingAI rules (``maps/README.md``): straight steps cost 1, diagonal steps sqrt(2) and
    need both orthogonal neighbours free (no corner cutting). Cells no goal reaches get
    ``inf``. This is the optimum of the starts that do not come with a scenario's.
    """
    free = np.asarray(free, dtype=bool)
    rows, cols = free.shape
    index = np.arange(rows * cols).reshape(rows, cols)
    src, dst, cost = [], [], []
    for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
        # Pairs a -> b = a + (dx, dy) with both cells free (diagonally, both corners too).
        ya = slice(max(0, -dy), rows - max(0, dy))
        yb = slice(ya.start + dy, ya.stop + dy)
        xa, xb = slice(0, cols - dx), slice(dx, cols)
        ok = free[ya, xa] & free[yb, xb]
        if dx and dy:
            ok &= free[ya, xb] & free[yb, xa]
        src.append(index[ya, xa][ok])
        dst.append(index[yb, xb][ok])
        cost.append(np.full(int(ok.sum()), math.sqrt(2) if dx and dy else 1.0))
    src, dst, cost = np.concatenate(src), np.concatenate(dst), np.concatenate(cost)
    graph = coo_matrix((cost, (src, dst)), shape=(rows * cols,) * 2).tocsr()
    sources = [index[y, x] for x, y in goals]
    dist = dijkstra(graph, directed=False, indices=sources, min_only=True)
    return np.where(free.ravel(), dist, np.inf).reshape(rows, cols)
