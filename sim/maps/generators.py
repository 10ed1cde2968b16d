"""Deterministic map generators (mazes, random obstacles, rooms, corridors, empty rooms).

Every generator returns a :class:`sim.maps.GridMap` and, where it is random, is fully determined
by ``seed`` through :func:`numpy.random.default_rng`. Coordinates are ``(x, y)`` = (column, row).
Bad arguments raise :class:`ValueError` with a one-line message.
"""

from __future__ import annotations

import numpy as np

from sim.maps.grid import GridMap

__all__ = ["corridor", "empty_room", "perfect_maze", "random_obstacles", "rooms"]


def _positive(name: str, value: int, minimum: int = 1) -> int:
    if isinstance(value, bool) or int(value) != value or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def perfect_maze(rows_cells: int, cols_cells: int, *, corridor: int = 1, wall: int = 1,
                 seed: int = 0) -> GridMap:
    """Generate a perfect maze (a spanning tree of a cell grid) by randomized depth-first search.

    Parameters
    ----------
    rows_cells, cols_cells : int
        Maze cells vertically and horizontally.
    corridor : int
        Width of a corridor (side of a maze cell) in grid cells.
    wall : int
        Thickness of the walls in grid cells, outer wall included.
    seed : int
        Seed of the random generator.

    Returns
    -------
    GridMap
        Shape ``(rows_cells * (corridor + wall) + wall, cols_cells * (corridor + wall) + wall)``.
        Exactly one path joins any two maze cells and all free cells are 4-connected. No goals
        or starts.
    """
    rc = _positive("rows_cells", rows_cells)
    cc = _positive("cols_cells", cols_cells)
    c = _positive("corridor", corridor)
    w = _positive("wall", wall)
    pitch = c + w
    free = np.zeros((rc * pitch + w, cc * pitch + w), dtype=bool)
    for i in range(rc):
        for j in range(cc):
            free[w + i * pitch: w + i * pitch + c, w + j * pitch: w + j * pitch + c] = True

    rng = np.random.default_rng(seed)
    visited = np.zeros((rc, cc), dtype=bool)
    start = (int(rng.integers(rc)), int(rng.integers(cc)))
    visited[start] = True
    stack = [start]
    steps = ((-1, 0), (1, 0), (0, -1), (0, 1))
    while stack:
        i, j = stack[-1]
        options = [(i + di, j + dj) for di, dj in steps
                   if 0 <= i + di < rc and 0 <= j + dj < cc and not visited[i + di, j + dj]]
        if not options:
            stack.pop()
            continue
        ni, nj = options[int(rng.integers(len(options)))]
        # Carve the wall between cell (i, j) and its neighbour (ni, nj).
        if ni != i:
            top = w + min(i, ni) * pitch + c
            free[top: top + w, w + j * pitch: w + j * pitch + c] = True
        else:
            left = w + min(j, nj) * pitch + c
            free[w + i * pitch: w + i * pitch + c, left: left + w] = True
        visited[ni, nj] = True
        stack.append((ni, nj))
    return GridMap(free=free, goals=[], starts=[],
                   name=f"maze-{rc}x{cc}-c{c}-w{w}-s{seed}")


def random_obstacles(rows: int, cols: int, density: float, *, seed: int = 0) -> GridMap:
    """Scatter obstacles uniformly at random, like the MovingAI ``random-*`` maps.

    Parameters
    ----------
    rows, cols : int
        Map shape.
    density : float
        Fraction of obstacle cells in ``[0, 1]``; exactly ``round(density * rows * cols)`` cells
        are obstacles.
    seed : int
        Seed of the random generator.

    Returns
    -------
    GridMap
        No outer wall (outside the map counts as obstacle anyway), no goals or starts. Free
        cells need not all be connected.
    """
    r = _positive("rows", rows)
    k = _positive("cols", cols)
    if not 0.0 <= density <= 1.0:
        raise ValueError(f"density must be between 0 and 1, got {density!r}")
    n = r * k
    count = int(round(density * n))
    rng = np.random.default_rng(seed)
    free = np.ones(n, dtype=bool)
    free[rng.choice(n, size=count, replace=False)] = False
    return GridMap(free=free.reshape(r, k), goals=[], starts=[],
                   name=f"random-{r}x{k}-{density:g}-s{seed}")


def _wall_lines(n: int, room_size: int) -> list[int]:
    """Indices of wall rows (or columns) for a rooms map of extent ``n``."""
    lines = [i for i in range(0, n - 2, room_size + 1)]
    return lines + [n - 1]


def rooms(rows: int, cols: int, room_size: int, *, door: int = 1, seed: int = 0) -> GridMap:
    """Generate a grid of rooms separated by 1-thick walls, with a door in every wall segment.

    Parameters
    ----------
    rows, cols : int
        Map shape, outer wall included (at least 3 x 3).
    room_size : int
        Side of a room's interior. The last row and column of rooms take whatever is left
        (between 1 and ``room_size + 1`` cells).
    door : int
        Width of a door; a wall segment shorter than that is opened entirely.
    seed : int
        Seed of the random generator (door positions).

    Returns
    -------
    GridMap
        An outer wall, walls every ``room_size + 1`` cells, and one door in every wall segment
        between two adjacent rooms, so all rooms are connected. No goals or starts.
    """
    r = _positive("rows", rows, 3)
    k = _positive("cols", cols, 3)
    s = _positive("room_size", room_size)
    d = _positive("door", door)
    rng = np.random.default_rng(seed)
    hlines = _wall_lines(r, s)
    vlines = _wall_lines(k, s)
    free = np.ones((r, k), dtype=bool)
    free[hlines, :] = False
    free[:, vlines] = False

    def open_door(lo: int, hi: int) -> tuple[int, int]:
        """Pick a door [a, a + width) inside the free span lo..hi-1."""
        width = min(d, hi - lo)
        a = lo + int(rng.integers(hi - lo - width + 1))
        return a, a + width

    # Doors in vertical wall segments (between horizontally adjacent rooms).
    for x in vlines[1:-1]:
        for top, bottom in zip(hlines[:-1], hlines[1:]):
            a, b = open_door(top + 1, bottom)
            free[a:b, x] = True
    # Doors in horizontal wall segments (between vertically adjacent rooms).
    for y in hlines[1:-1]:
        for left, right in zip(vlines[:-1], vlines[1:]):
            a, b = open_door(left + 1, right)
            free[y, a:b] = True
    return GridMap(free=free, goals=[], starts=[], name=f"rooms-{r}x{k}-{s}-s{seed}")


def corridor(length: int, *, width: int = 1) -> GridMap:
    """Generate a straight corridor surrounded by walls.

    Parameters
    ----------
    length : int
        Free cells along the corridor (columns).
    width : int
        Free cells across the corridor (rows).

    Returns
    -------
    GridMap
        Shape ``(width + 2, length + 2)`` walls included. Start at the left end cell
        ``(1, m)`` and goal at the right end cell ``(length, m)``, with ``m = 1 + (width - 1) //
        2`` the middle row.
    """
    n = _positive("length", length)
    w = _positive("width", width)
    free = np.zeros((w + 2, n + 2), dtype=bool)
    free[1:-1, 1:-1] = True
    m = 1 + (w - 1) // 2
    return GridMap(free=free, goals=[(n, m)], starts=[(1, m)], name=f"corridor-{w}x{n}")


def empty_room(rows: int, cols: int) -> GridMap:
    """Generate an empty room: free interior with a 1-cell outer wall.

    Parameters
    ----------
    rows, cols : int
        Map shape, walls included (at least 3 x 3); the interior is ``(rows - 2) x (cols - 2)``.

    Returns
    -------
    GridMap
        No goals or starts.
    """
    r = _positive("rows", rows, 3)
    k = _positive("cols", cols, 3)
    free = np.zeros((r, k), dtype=bool)
    free[1:-1, 1:-1] = True
    return GridMap(free=free, goals=[], starts=[], name=f"room-{r}x{k}")
