"""The least precision at which a map's potential has no stuck node, found exactly.

At precision ``p`` every schedule that keeps computing ends at the same potential, the least
fixed point of the update at ``p`` (SPEC section 2), and the run is complete when that point
has no stuck node (section 3). :func:`find_precision` finds the least such ``p`` in bits, any
integer, on the golden model's arithmetic (:mod:`sim.golden`), by doubling and then bisection.

What it relies on
-----------------
Whether the least fixed point has stuck nodes is not proved to be monotone in ``p``. Bisection
only ever brackets a *change*: its answer ``P`` is a precision whose least fixed point has no
stuck node while the one at ``P - 1`` has some, and both neighbours are computed, never
assumed. ``P`` is the least precision with no stuck node if, once a precision has none, every
higher one has none too; that held at every precision from 4 to 32 bits on 520 random small
maps (random obstacles with one or two goals, perfect mazes, rooms), and the tests compare the
answer with a scan of every precision on small maps. :attr:`PrecisionSearch.stuck` holds the
stuck count of every precision probed, all of those below ``P`` non-zero.

How the fixed points are computed
---------------------------------
Plain Jacobi on the whole map (:func:`sim.golden.jacobi`, the reference), started from the
least fixed point of the highest precision probed so far that still had stuck nodes, shifted
up: raising precision keeps values below the new least fixed point (section 2), and Jacobi
from below climbs to exactly that point, so every probe reuses the work of the ones under
it. This is the increasing-precision part of the paper's scheme; the blocks part only
changes the order of the updates, not the fixed point, and whole-map numpy iterations are the
fastest order here.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Iterable, Sequence

import numpy as np

from hdl.params import MIN_PRECISION, RAM_DEPTH, HarmonicConfig
from sim import golden
from sim.golden import bignum

__all__ = ["PrecisionSearch", "find_precision", "find_precision_for_runs",
           "least_fixed_point", "one_block_problem", "MAX_BITS"]

#: The most bits any configuration holds: one block takes all the words of a block RAM.
MAX_BITS = RAM_DEPTH - 1


def one_block_problem(free: np.ndarray, goals, limit: int = MAX_BITS) -> golden.Problem:
    """``free`` and ``goals`` loaded as one block of the map's own size (no hardware check),
    unreachable free cells as obstacles, as every configuration loads them."""
    free = np.asarray(free, dtype=bool)
    config = HarmonicConfig(array=free.shape, cluster=(1, 1), blocks=(1, 1),
                            pmax=max(int(limit), MIN_PRECISION), hardware=False)
    return golden.prepare(free, goals, config)


def least_fixed_point(const: np.ndarray, sat: np.ndarray, precision: int, *,
                      below: tuple[np.ndarray, int] | None = None) -> tuple[np.ndarray, int]:
    """The least fixed point of the update at ``precision``, and the Jacobi iterations spent.

    Parameters
    ----------
    const, sat : ndarray of bool
        Constant nodes and goals (a :class:`sim.golden.Problem`'s).
    precision : int
    below : (digits, int), optional
        The least fixed point at a lower precision and that precision: shifted up, it is
        below the one sought, so Jacobi starts there instead of at zero.
    """
    start = None
    if below is not None:
        values, p = below
        start = bignum.shift_left(values, precision - p, precision)
        start = np.where(const[None], golden.const_value(sat, precision), start)
    return golden.jacobi(const, sat, precision, start=start)


@dataclass
class PrecisionSearch:
    """What :func:`find_precision` found.

    Attributes
    ----------
    precision : int or None
        The least bits with no stuck node (see the module's notes), ``None`` if the least
        fixed point still has stuck nodes at ``limit``.
    stuck : dict of int to int
        Stuck nodes of the least fixed point at every precision probed.
    limit : int
        Highest precision the search was allowed to probe.
    iterations : int
        Jacobi iterations of all the probes.
    seconds : float
        Wall time.
    """

    precision: int | None
    stuck: dict[int, int] = field(default_factory=dict)
    limit: int = MAX_BITS
    iterations: int = 0
    seconds: float = 0.0

    @property
    def stuck_below(self) -> int | None:
        """Stuck nodes at ``precision - 1`` (``None`` when that is below the minimum)."""
        if self.precision is None:
            return None
        return self.stuck.get(self.precision - 1)

    def as_dict(self) -> dict:
        return {"precision": self.precision, "stuck_below": self.stuck_below,
                "limit": self.limit, "probes": {str(p): n for p, n in sorted(self.stuck.items())},
                "iterations": self.iterations, "seconds": round(self.seconds, 3)}


def find_precision(free: np.ndarray, goals, *, limit: int = MAX_BITS, low: int = MIN_PRECISION,
                   problem: golden.Problem | None = None,
                   on_probe: Callable[[int, int, float], None] | None = None) -> PrecisionSearch:
    """The least precision in bits at which the least fixed point has no stuck node.

    Parameters
    ----------
    free : ndarray of bool
        Passable cells of the map (rows x cols).
    goals : list of (int, int)
    limit : int
        Probe no precision above this (``precision`` is ``None`` if it still has stuck nodes).
    low : int
        The lowest precision considered (the hardware's minimum by default).
    problem : sim.golden.Problem, optional
        ``free`` and ``goals`` already loaded (:func:`one_block_problem`).
    on_probe : callable, optional
        Called after every probe with the precision, its stuck count and its seconds.

    Returns
    -------
    PrecisionSearch
        ``precision`` ``P`` has no stuck node and ``P - 1`` has some (or is below ``low``).
    """
    if limit < low:
        raise ValueError(f"limit {limit} is below the lowest precision {low}")
    t0 = time.perf_counter()
    if problem is None:
        problem = one_block_problem(free, goals, limit)
    const, sat = problem.const, problem.sat
    search = PrecisionSearch(None, limit=limit)
    # The highest precision probed that still has stuck nodes, with its fixed point: every
    # later probe is above it and starts from it.
    lo: tuple[np.ndarray, int] | None = None

    def probe(p: int) -> bool:
        nonlocal lo
        t = time.perf_counter()
        values, its = least_fixed_point(const, sat, p, below=lo)
        search.iterations += its
        n = int(golden.stuck_mask(values, const, p).sum())
        search.stuck[p] = n
        if on_probe is not None:
            on_probe(p, n, time.perf_counter() - t)
        if n:
            lo = (values, p)
        return n == 0

    hi = low
    while not probe(hi):
        if hi >= limit:
            search.seconds = time.perf_counter() - t0
            return search
        hi = min(limit, 2 * hi)
    # Bisection between the last precision with stuck nodes and the first without; it ends
    # with both neighbours probed.
    while lo is not None and hi - lo[1] > 1:
        mid = (lo[1] + hi) // 2
        if probe(mid):
            hi = mid
    search.precision = hi
    search.seconds = time.perf_counter() - t0
    return search


def find_precision_for_runs(free: np.ndarray, goal_sets: Sequence[Iterable[tuple[int, int]]],
                            *, limit: int = MAX_BITS,
                            on_probe: Callable[[int, int, float], None] | None = None
                            ) -> tuple[int | None, list[PrecisionSearch]]:
    """:func:`find_precision` for every goal set (one run of the array each).

    Returns the precision every run needs (the largest, ``None`` as soon as one set has stuck
    nodes at ``limit``) and the searches done; the search stops at the first ``None``.
    """
    searches: list[PrecisionSearch] = []
    for goals in goal_sets:
        searches.append(find_precision(free, list(goals), limit=limit, on_probe=on_probe))
        if searches[-1].precision is None:
            return None, searches
    return max((s.precision for s in searches), default=None), searches
