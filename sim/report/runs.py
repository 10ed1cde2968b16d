"""Configurations, goals, distances and golden-model runs that several experiments share.

The cluster shape comes from the default configuration (:data:`sim.report.common.DEFAULT`);
configurations that do not fit the block RAMs are built with ``hardware=False``, so that the
golden model can study them (the tables say "fits" = no).
"""

from __future__ import annotations

import time
from collections import deque
from pathlib import Path

import numpy as np
from scipy import ndimage

from hdl.params import MIN_PRECISION, RAM_DEPTH, HarmonicConfig
from sim import golden
from sim.report.common import DEFAULT, MOVINGAI, round_up

__all__ = ["one_block_config", "blocked_config", "bfs_distance", "goal_distance",
           "central_goal", "first_free", "scenario_file", "run_golden", "min_bits"]


def one_block_config(shape, pmax: int, schedule=None, iters: int = DEFAULT.iters
                     ) -> HarmonicConfig:
    """One block covering ``shape``, rounded up to whole clusters of the default shape.

    Parameters
    ----------
    shape : (int, int)
        Rows and columns of the map.
    pmax : int
    schedule : tuple of int, optional
        Default: arithmetic up to ``pmax``.
    iters : int

    Returns
    -------
    HarmonicConfig
        ``hardware=False`` when ``pmax + 1`` words do not fit a block RAM.
    """
    cluster = DEFAULT.cluster
    array = (round_up(shape[0], cluster[0]), round_up(shape[1], cluster[1]))
    return HarmonicConfig(array=array, cluster=cluster, blocks=(1, 1), pmax=pmax,
                          schedule=schedule, iters=iters,
                          hardware=pmax + 1 <= RAM_DEPTH)


def blocked_config(shape, array, pmax: int, schedule=None, iters: int = DEFAULT.iters
                   ) -> HarmonicConfig:
    """Blocks of ``array`` covering ``shape``.

    Parameters
    ----------
    shape : (int, int)
        Rows and columns of the map.
    array : (int, int)
        Block shape, a multiple of the default cluster.
    pmax : int
    schedule : tuple of int, optional
    iters : int

    Returns
    -------
    HarmonicConfig
        ``hardware=False`` when ``blocks * (pmax + 1)`` words do not fit a block RAM.
    """
    blocks = (-(-shape[0] // array[0]), -(-shape[1] // array[1]))
    fits = blocks[0] * blocks[1] * (pmax + 1) <= RAM_DEPTH
    return HarmonicConfig(array=tuple(array), cluster=DEFAULT.cluster, blocks=blocks,
                          pmax=pmax, schedule=schedule, iters=iters, hardware=fits)


def bfs_distance(free: np.ndarray, goals) -> np.ndarray:
    """4-connected BFS distance of every free cell to the nearest goal.

    Parameters
    ----------
    free : ndarray of bool
        Passable cells (goals included).
    goals : list of (x, y)

    Returns
    -------
    ndarray of int64
        Distance in cells, -1 where no goal can be reached.
    """
    free = np.asarray(free, dtype=bool)
    rows, cols = free.shape
    dist = np.full(free.shape, -1, dtype=np.int64)
    q = deque()
    for x, y in goals:
        dist[y, x] = 0
        q.append((y, x))
    while q:
        y, x = q.popleft()
        d = dist[y, x] + 1
        for ny, nx in ((y - 1, x), (y + 1, x), (y, x - 1), (y, x + 1)):
            if 0 <= ny < rows and 0 <= nx < cols and free[ny, nx] and dist[ny, nx] < 0:
                dist[ny, nx] = d
                q.append((ny, nx))
    return dist


def goal_distance(free, goals) -> int:
    """L: BFS distance from the goals to the farthest reachable free cell."""
    return int(bfs_distance(free, goals).max())


def central_goal(free: np.ndarray, fx: float = 0.5, fy: float = 0.5) -> tuple[int, int]:
    """The free cell of the largest 4-connected component nearest to ``(fx, fy)`` of the map.

    Parameters
    ----------
    free : ndarray of bool
    fx, fy : float
        Position as fractions of the width and height (0.5, 0.5 is the centre).

    Returns
    -------
    (int, int)
        ``(x, y)`` of the cell.
    """
    labels, n = ndimage.label(free)
    if n == 0:
        raise ValueError("map has no free cell")
    sizes = ndimage.sum(np.ones_like(labels), labels, index=np.arange(1, n + 1))
    big = labels == (1 + int(np.argmax(sizes)))
    ys, xs = np.nonzero(big)
    rows, cols = free.shape
    i = int(np.argmin((xs + 0.5 - fx * cols) ** 2 + (ys + 0.5 - fy * rows) ** 2))
    return int(xs[i]), int(ys[i])


def first_free(free: np.ndarray) -> tuple[int, int]:
    """The first free cell in raster order (a maze's top-left corner cell), as ``(x, y)``."""
    ys, xs = np.nonzero(free)
    return int(xs[0]), int(ys[0])


def scenario_file(name: str) -> Path | None:
    """The bundled MovingAI scenario file of the map ``name`` (either naming), or ``None``."""
    for path in (MOVINGAI / f"{name}.map.scen", MOVINGAI / f"{name}-random-1.scen"):
        if path.exists():
            return path
    return None


def run_golden(config: HarmonicConfig, free, goals):
    """One golden-model run of ``config`` on a map.

    Returns
    -------
    problem : golden.Problem
    result : golden.Result
    seconds : float
        Time of the run (the preparation excluded).
    """
    problem = golden.prepare(free, goals, config)
    t0 = time.perf_counter()
    result = golden.GoldenModel(config, problem).run()
    return problem, result, time.perf_counter() - t0


def min_bits(free, goals, *, start: int = 16, limit: int = 4096, iters: int = 64) -> dict:
    """Smallest single-level precision with status ``complete`` (bisection).

    Doubles ``p`` from ``start`` until a run is complete, then bisects between the last
    incomplete and the first complete precision. Every probe is a golden-model run of one
    block with the schedule ``(p,)``. Completeness is not proved to be monotone in ``p``; the
    answer is a precision that is complete while ``p - 1`` is not.

    Parameters
    ----------
    free : ndarray of bool
    goals : list of (x, y)
    start, limit : int
        First probe and largest precision tried.
    iters : int
        I of the probes (a single block, so it changes the cycles only).

    Returns
    -------
    dict
        ``bits`` (None if still incomplete at ``limit``), ``probes``, ``iterations`` and
        ``cycles`` of the complete run at ``bits``.
    """
    shape = np.asarray(free).shape
    cache: dict[int, golden.Result] = {}

    def probe(p: int) -> bool:
        if p not in cache:
            cfg = one_block_config(shape, p, (p,), iters)
            cache[p] = run_golden(cfg, free, goals)[1]
        return cache[p].status == "complete"

    lo, hi = MIN_PRECISION - 1, max(MIN_PRECISION, start)
    while not probe(hi):
        lo = hi
        if hi >= limit:
            return {"bits": None, "probes": len(cache), "iterations": None, "cycles": None}
        hi = min(limit, hi * 2)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if probe(mid):
            hi = mid
        else:
            lo = mid
    r = cache[hi]
    return {"bits": hi, "probes": len(cache), "iterations": r.block_iterations,
            "cycles": r.cycles}
