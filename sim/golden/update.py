"""The canonical arithmetic of SPEC section 2 on exact values (:mod:`sim.golden.bignum`).

Every function works on whole grids of digits (shape ``(digits, rows, cols)``) with the cells
outside a grid counted as obstacles (value 0): the Jacobi update with constants kept, the stuck
test, the constant values. :class:`sim.golden.model.GoldenModel` schedules them as the control
unit does; :func:`jacobi` is the plain reference; the benchmarks time them.
"""

from __future__ import annotations

import numpy as np

import sim.golden.bignum as bignum

__all__ = ["padded", "update", "stuck", "const_value", "stuck_mask", "block_iteration",
           "block_run", "jacobi"]


# -- the update, on a plain grid (outside = obstacle) -----------------------------------------
def padded(digits: np.ndarray) -> np.ndarray:
    """``digits`` with a one-cell halo of zeros (obstacles) around every grid."""
    return np.pad(digits, ((0, 0), (1, 1), (1, 1)))


def update(grid: np.ndarray, const: np.ndarray, constants: np.ndarray, precision: int):
    """One Jacobi update of the interior of ``grid`` (a :func:`padded` grid, halo included).

    Free nodes get ``floor((N + S + E + W) / 4)``; constant nodes (``const``) get
    ``constants`` (as :func:`const_value` gives). Returns the interior's new digits.
    """
    new = bignum.sum4_shr2(grid[:, :-2, 1:-1], grid[:, 2:, 1:-1],
                           grid[:, 1:-1, 2:], grid[:, 1:-1, :-2], precision)
    return np.where(const[None], constants, new)


def stuck(grid: np.ndarray, const: np.ndarray) -> np.ndarray:
    """Free nodes with no strictly greater 4-neighbour, on the values of a :func:`padded`
    ``grid``."""
    centre = grid[:, 1:-1, 1:-1]
    higher = (bignum.greater(grid[:, :-2, 1:-1], centre)
              | bignum.greater(grid[:, 2:, 1:-1], centre)
              | bignum.greater(grid[:, 1:-1, 2:], centre)
              | bignum.greater(grid[:, 1:-1, :-2], centre))
    return ~const & ~higher


def const_value(sat: np.ndarray, precision: int) -> np.ndarray:
    """Digits of the constant nodes: ``2**precision - 1`` where ``sat`` (goal), else 0."""
    return np.where(sat[None], bignum.ones(precision, sat.shape), np.uint64(0))


def stuck_mask(values: np.ndarray, const: np.ndarray, precision: int) -> np.ndarray:
    """Stuck nodes of a whole grid given as digits (outside = obstacle)."""
    return stuck(padded(values), const)


def block_iteration(values, const, sat, precision: int):
    """One Jacobi iteration of a single block whose outside is obstacle.

    Parameters
    ----------
    values : ndarray of object
        Python ints, the block's values at ``precision`` (constants hold 0 or ``2**p - 1``).
    const, sat : ndarray of bool
        Constant flag and Sat (goal) bit of every node.
    precision : int
        Bits of the values.

    Returns
    -------
    new_values : ndarray of object
        Values after the iteration.
    changed : bool
        Whether any node changed.
    stuck : ndarray of bool
        Stuck nodes evaluated on the *input* values (as the hardware's LSB-first comparator
        does during the pass).
    """
    const = np.asarray(const, dtype=bool)
    sat = np.asarray(sat, dtype=bool)
    digits = bignum.from_ints(values, precision)
    grid = padded(digits)
    new = update(grid, const, const_value(sat, precision), precision)
    changed = bool((~bignum.equal(new, digits)).any())
    return bignum.to_ints(new), changed, stuck(grid, const)


def block_run(const, sat, precision: int, iters: int):
    """Every iteration of a one-block run at one precision, in the control's order.

    The block starts as the clear pass leaves it (free nodes 0, goals ``2**p - 1``) and is
    visited until a visit's first iteration changes nothing; a visit ends after ``iters``
    iterations or at the first iteration that changes nothing. This is the schedule of
    :class:`~sim.golden.model.GoldenModel` for one block and one level, iteration by
    iteration (the model itself reports whole visits).

    Parameters
    ----------
    const, sat : ndarray of bool
        Constant flag and Sat (goal) bit of every node of the block (outside = obstacle).
    precision : int
        Bits of the values.
    iters : int
        Iterations ``I`` per visit at most.

    Returns
    -------
    list of (values, changed, stuck)
        :func:`block_iteration`'s result for every iteration, in order.
    """
    values = np.zeros(np.shape(sat), dtype=object)     # Python ints: any precision
    values[np.asarray(sat, dtype=bool)] = (1 << precision) - 1
    out = []
    while True:
        visit = []
        while len(visit) < iters and (not visit or visit[-1][1]):
            values, changed, stuck_nodes = block_iteration(values, const, sat, precision)
            visit.append((values, changed, stuck_nodes))
        out += visit
        if not visit[0][1]:
            return out


def jacobi(const: np.ndarray, sat: np.ndarray, precision: int, *, start=None,
           max_iterations: int | None = None):
    """Plain Jacobi on the whole grid at one precision until nothing changes.

    Returns
    -------
    values : ndarray
        Digits of the fixed point (or of the last iterate when ``max_iterations`` stops it).
    iterations : int
        Iterations done, the last (unchanged) one included.
    """
    cv = const_value(sat, precision)
    v = np.where(const[None], cv, 0).astype(np.uint64) if start is None else start.copy()
    it = 0
    while max_iterations is None or it < max_iterations:
        new = update(padded(v), const, cv, precision)
        it += 1
        if np.array_equal(new, v):
            break
        v = new
    return v, it
