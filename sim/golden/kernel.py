"""The exact update at compiled speed: a block visit in one call, two interchangeable kernels.

A *kernel* runs the iterations of one block visit (SPEC section 2: the Jacobi update of the
block's free nodes from its values and its border, constants kept, up to ``I`` iterations with
early stop, the stuck count of the first iteration, the edges written to the neighbours'
borders) and plain Jacobi on a whole grid. Two kernels compute the same thing:

- ``"numpy"``, the reference: whole-array :mod:`sim.golden.bignum` operations, one Python
  step per iteration (:mod:`sim.golden.update`);
- ``"numba"``, the fast path: the same 32-bit digits (least significant first,
  ``(digits, rows, cols)``) in loops compiled by numba, every iteration of a visit in one
  call, the carries rippled digit by digit per row (LSB first, as the hardware's serial
  adder) so that no temporary grid is made. The block being computed is copied into two
  ``uint32`` buffers (half the memory traffic of the model's ``uint64`` lanes) that the
  iterations alternate between. Compiled code is cached on
  disk (``cache=True``), so only the first run on a machine pays the compile time.

The tests run both on the same problems and assert equality (``tests/test_kernel.py``).
``HARMONIC_KERNEL=numpy`` selects the reference everywhere; :func:`get` by name.
"""

from __future__ import annotations

import os

import numba
import numpy as np

import sim.golden.bignum as bignum
from sim.golden.update import const_value, stuck, update
from sim.golden.update import jacobi as _jacobi_reference

__all__ = ["KERNELS", "DEFAULT_KERNEL", "Kernel", "NumpyKernel", "NumbaKernel", "get",
           "jacobi", "stuck_mask", "warm_up"]

_MASK = np.uint64((1 << bignum.DIGIT_BITS) - 1)
_SHIFT = np.uint64(bignum.DIGIT_BITS)
_LOW2 = np.uint64(3)
_TWO = np.uint64(2)
_UP = np.uint64(bignum.DIGIT_BITS - 2)
_ZERO = np.uint64(0)
_ALL = np.uint64(0xFFFFFFFFFFFFFFFF)


def _top_digit(precision: int) -> np.uint64:
    """Most significant digit of ``2**precision - 1`` (a goal)."""
    top = precision - bignum.DIGIT_BITS * (bignum.n_digits(precision) - 1)
    return np.uint64((1 << top) - 1)


# -- compiled loops -------------------------------------------------------------------------
# Rows of the padded grid are walked one at a time: for every digit, LSB first, the four
# neighbours' digits and a carry per column are summed; output digit d-1 is complete once
# digit d's two low bits are known (the divide by 4), as in the node's serial adder.
@numba.njit(cache=True, nogil=True)
def _compare_digit(n, c, s, flags):  # pragma: no cover - compiled
    """One digit of the four serial comparisons "neighbour > centre", LSB first.

    ``flags[k, j]`` (0/1 bytes, so that the loop vectorises) is whether neighbour k (N, S,
    E, W) of column j is greater on the digits seen so far: a differing digit decides, an
    equal one keeps the verdict of the lower digits.
    """
    for j in range(flags.shape[1]):
        x = c[j + 1]
        a = n[j + 1]
        flags[0, j] = np.uint8(a > x) | (np.uint8(a == x) & flags[0, j])
        a = s[j + 1]
        flags[1, j] = np.uint8(a > x) | (np.uint8(a == x) & flags[1, j])
        a = c[j + 2]
        flags[2, j] = np.uint8(a > x) | (np.uint8(a == x) & flags[2, j])
        a = c[j]
        flags[3, j] = np.uint8(a > x) | (np.uint8(a == x) & flags[3, j])


@numba.njit(cache=True, nogil=True)
def _stuck_row(flags, cm, out):  # pragma: no cover - compiled
    """Stuck nodes of a row from its comparison flags: free and no neighbour greater.

    Writes 0/1 into ``out`` and returns the row's count.
    """
    count = 0
    for j in range(flags.shape[1]):
        st = (np.uint8(cm[j] == _ZERO)
              & ~(flags[0, j] | flags[1, j] | flags[2, j] | flags[3, j]) & np.uint8(1))
        out[j] = st
        count += st
    return count


@numba.njit(cache=True, nogil=True)
def _iteration(src, dst, cmask, smask, top):  # pragma: no cover - compiled
    """One Jacobi iteration of the interior of padded ``src`` into ``dst``; returns changed.

    ``src`` and ``dst`` hold 32-bit digits (``uint32``), summed in 64 bits. ``cmask``/
    ``smask`` are all-ones words where a node is constant/a goal, ``top`` the top digit of a
    goal's value. (The stuck test is a pass of its own: fused here it slowed this loop.)
    """
    L, R2, C2 = src.shape
    C = C2 - 2
    carry = np.empty(C, np.uint64)
    low = np.empty(C, np.uint64)
    diff = _ZERO
    for i in range(R2 - 2):
        cm = cmask[i]
        sm = smask[i]
        n, c, s = src[0, i], src[0, i + 1], src[0, i + 2]
        for j in range(C):
            t = (np.uint64(n[j + 1]) + np.uint64(s[j + 1]) + np.uint64(c[j])
                 + np.uint64(c[j + 2]))
            carry[j] = t >> _SHIFT
            low[j] = t & _MASK
        for d in range(1, L):
            n, c, s = src[d, i], src[d, i + 1], src[d, i + 2]
            old, out = src[d - 1, i + 1], dst[d - 1, i + 1]
            for j in range(C):
                t = (np.uint64(n[j + 1]) + np.uint64(s[j + 1]) + np.uint64(c[j])
                     + np.uint64(c[j + 2]) + carry[j])
                lo = t & _MASK
                carry[j] = t >> _SHIFT
                v = (low[j] >> _TWO) | ((lo & _LOW2) << _UP)
                v32 = np.uint32((v & ~cm[j]) | (sm[j] & _MASK))
                diff |= np.uint64(v32 ^ old[j + 1])
                out[j + 1] = v32
                low[j] = lo
        old, out = src[L - 1, i + 1], dst[L - 1, i + 1]
        for j in range(C):
            v = (low[j] >> _TWO) | ((carry[j] & _LOW2) << _UP)
            v32 = np.uint32((v & ~cm[j]) | (sm[j] & top))
            diff |= np.uint64(v32 ^ old[j + 1])
            out[j + 1] = v32
    return diff != _ZERO


@numba.njit(cache=True, nogil=True)
def _stuck_pass(src, cmask, mask):  # pragma: no cover - compiled
    """The stuck test alone on padded ``src`` (fills ``mask``, returns the count)."""
    L, R2, C2 = src.shape
    flags = np.zeros((4, C2 - 2), np.uint8)
    n_stuck = 0
    for i in range(R2 - 2):
        flags[:] = 0
        for d in range(L):
            _compare_digit(src[d, i], src[d, i + 1], src[d, i + 2], flags)
        n_stuck += _stuck_row(flags, cmask[i], mask[i])
    return n_stuck


@numba.njit(cache=True, nogil=True)
def _iterate(a, b, cmask, smask, top, iters, mask, stuck_when_changed):  # pragma: no cover
    """Up to ``iters`` iterations between padded buffers ``a`` and ``b`` (same halo), stopping
    after the first that changes nothing, and the stuck test of ``a`` (into ``mask``).

    The stuck test runs before the first iteration, or, unless ``stuck_when_changed``, only
    when that iteration changed nothing (then on the same values; the count is -1 for a
    visit that changed).
    Returns ``(iterations, first_changed, stuck_count, result_in_b)``.
    """
    first = False
    n_stuck = _stuck_pass(a, cmask, mask) if stuck_when_changed else -1
    it = 0
    in_b = False
    while it < iters:
        if in_b:
            changed = _iteration(b, a, cmask, smask, top)
        else:
            changed = _iteration(a, b, cmask, smask, top)
        in_b = not in_b
        it += 1
        if it == 1:
            first = changed
            if not changed and not stuck_when_changed:
                n_stuck = _stuck_pass(a, cmask, mask)
        if not changed:
            break
    return it, first, n_stuck, in_b


@numba.njit(cache=True, nogil=True)
def _masks(const, sat, r0, c0, rows, cols, cmask, smask):  # pragma: no cover - compiled
    """All-ones words where the block's nodes are constant / goals."""
    for i in range(rows):
        for j in range(cols):
            cmask[i, j] = _ALL if const[r0 + i, c0 + j] else _ZERO
            smask[i, j] = _ALL if sat[r0 + i, c0 + j] else _ZERO


@numba.njit(cache=True, nogil=True)
def _copy_row(src, s0, dst, d0, n):  # pragma: no cover - compiled
    """``dst[d0:d0 + n] = src[s0:s0 + n]`` on 1-D rows."""
    for j in range(n):
        dst[d0 + j] = src[s0 + j]


@numba.njit(cache=True, nogil=True)
def _halo(plane, north, south, west, east):  # pragma: no cover - compiled
    """The border of one digit plane of a padded block (corners 0: no node reads them)."""
    rows, cols = plane.shape[0] - 2, plane.shape[1] - 2
    plane[0, 0] = plane[0, cols + 1] = _ZERO
    plane[rows + 1, 0] = plane[rows + 1, cols + 1] = _ZERO
    _copy_row(north, 0, plane[0], 1, cols)
    _copy_row(south, 0, plane[rows + 1], 1, cols)
    for i in range(rows):
        plane[i + 1, 0] = west[i]
        plane[i + 1, cols + 1] = east[i]


@numba.njit(cache=True, nogil=True)
def _visit(values, north, south, west, east, const, sat, bi, bj, rows, cols, iters, top,
           stuck_when_changed, a, b, cmask, smask, mask):  # pragma: no cover - compiled
    """A whole block visit: gather block and border, iterate, scatter values and edges.

    Returns ``(iterations, first_changed, stuck_count)``; the stuck count is that of the
    first iteration's input, as the control unit sums it (-1: not computed, see
    :func:`_iterate`).
    """
    L = values.shape[0]
    nbr, nbc = north.shape[1], north.shape[2]
    r0, c0 = bi * rows, bj * cols
    _masks(const, sat, r0, c0, rows, cols, cmask, smask)
    for d in range(L):
        _halo(a[d], north[d, bi, bj], south[d, bi, bj], west[d, bi, bj], east[d, bi, bj])
        _halo(b[d], north[d, bi, bj], south[d, bi, bj], west[d, bi, bj], east[d, bi, bj])
        for i in range(rows):
            _copy_row(values[d, r0 + i], c0, a[d, i + 1], 1, cols)
    it, first, n_stuck, in_b = _iterate(a, b, cmask, smask, top, iters, mask,
                                        stuck_when_changed)
    res = b if in_b else a
    for d in range(L):
        for i in range(rows):
            _copy_row(res[d, i + 1], 1, values[d, r0 + i], c0, cols)
        # Long-range links: this block's edges go to the opposite borders of its neighbours.
        if bi + 1 < nbr:
            _copy_row(res[d, rows], 1, north[d, bi + 1, bj], 0, cols)
        if bi > 0:
            _copy_row(res[d, 1], 1, south[d, bi - 1, bj], 0, cols)
        for i in range(rows):
            if bj + 1 < nbc:
                west[d, bi, bj + 1, i] = res[d, i + 1, cols]
            if bj > 0:
                east[d, bi, bj - 1, i] = res[d, i + 1, 1]
    return it, first, n_stuck


# -- the two kernels ------------------------------------------------------------------------
class Kernel:
    """What the golden model asks of a kernel; both implementations compute the same."""

    name = ""

    def visit(self, values, north, south, west, east, const, sat, bi: int, bj: int,
              shape, iters: int, precision: int, *, stuck_when_changed: bool = True):
        """One block visit, in place.

        Parameters
        ----------
        values : ndarray of uint64
            Digits of the whole environment, ``(digits, rows, cols)``; the block's part is
            replaced by its values after the visit.
        north, south, west, east : ndarray of uint64
            Border storage, ``(digits, block rows, block cols, edge)``: what every block sees
            beyond its edges; this block's edges are written into its neighbours' slots.
        const, sat : ndarray of bool
            Constant flag and Sat (goal) bit of every node of the environment.
        bi, bj : int
            The block's row and column.
        shape : (int, int)
            Rows and columns of a block (the array).
        iters : int
            Iterations ``I`` of a visit at most (it ends early at one that changes nothing).
        precision : int
            Bits of the values.
        stuck_when_changed : bool
            Count the stuck nodes also when the first iteration changes a node. The control
            unit reads a sweep's count only after a sweep in which no block changed, so the
            golden model passes False and skips the test in the visits that change.

        Returns
        -------
        iterations : int
        first_changed : bool
            Whether the visit's first iteration changed a node (the sweep's Early flag).
        stuck : int or None
            Stuck nodes of the block on the first iteration's input (None when skipped).
        """
        raise NotImplementedError

    def update(self, grid, const, sat, precision: int) -> np.ndarray:
        """One Jacobi iteration of the interior of a padded ``grid`` (halo included):
        the interior's new digits."""
        raise NotImplementedError

    def stuck(self, grid, const) -> np.ndarray:
        """Stuck nodes of the interior of a padded ``grid``."""
        raise NotImplementedError

    def jacobi(self, const, sat, precision: int, *, start=None,
               max_iterations: int | None = None):
        """Plain Jacobi on the whole grid (outside = obstacle) until nothing changes.

        Returns ``(values, iterations)`` as :func:`sim.golden.update.jacobi`.
        """
        raise NotImplementedError

    def stuck_mask(self, values, const, precision: int) -> np.ndarray:
        """Stuck nodes of a whole grid given as digits (outside = obstacle)."""
        return self.stuck(np.pad(values, ((0, 0), (1, 1), (1, 1))), const)


class NumpyKernel(Kernel):
    """The reference: whole-array numpy (:mod:`sim.golden.update`), a Python step per
    iteration."""

    name = "numpy"

    def visit(self, values, north, south, west, east, const, sat, bi, bj, shape, iters,
              precision, *, stuck_when_changed=True):
        rows, cols = shape
        nbr, nbc = north.shape[1:3]
        rs, cs = slice(bi * rows, (bi + 1) * rows), slice(bj * cols, (bj + 1) * cols)
        const, sat = const[rs, cs], sat[rs, cs]
        cv = const_value(sat, precision)
        L = values.shape[0]
        padded = np.zeros((L, rows + 2, cols + 2), dtype=np.uint64)
        padded[:, 0, 1:-1] = north[:, bi, bj]
        padded[:, -1, 1:-1] = south[:, bi, bj]
        padded[:, 1:-1, 0] = west[:, bi, bj]
        padded[:, 1:-1, -1] = east[:, bi, bj]
        padded[:, 1:-1, 1:-1] = values[:, rs, cs]
        first_changed, n_stuck = False, 0
        for it in range(iters):
            new = update(padded, const, cv, precision)
            changed = bool((~bignum.equal(new, padded[:, 1:-1, 1:-1])).any())
            if it == 0:
                first_changed = changed
                n_stuck = (int(stuck(padded, const).sum())
                           if stuck_when_changed or not changed else None)
            padded[:, 1:-1, 1:-1] = new
            if not changed:
                break
        block = padded[:, 1:-1, 1:-1]
        values[:, rs, cs] = block
        if bi + 1 < nbr:
            north[:, bi + 1, bj] = block[:, -1, :]
        if bi > 0:
            south[:, bi - 1, bj] = block[:, 0, :]
        if bj + 1 < nbc:
            west[:, bi, bj + 1] = block[:, :, -1]
        if bj > 0:
            east[:, bi, bj - 1] = block[:, :, 0]
        return it + 1, first_changed, n_stuck

    def update(self, grid, const, sat, precision):
        return update(grid, const, const_value(sat, precision), precision)

    def stuck(self, grid, const):
        return stuck(grid, const)

    def jacobi(self, const, sat, precision, *, start=None, max_iterations=None):
        return jacobi_numpy(const, sat, precision, start=start, max_iterations=max_iterations)


def _masks_of(const, sat):
    """All-ones words where nodes are constant / goals (uint64 grids)."""
    return (np.where(const, _ALL, _ZERO).astype(np.uint64),
            np.where(sat, _ALL, _ZERO).astype(np.uint64))


class NumbaKernel(Kernel):
    """The fast path: the loops of this module compiled by numba, one call per visit.

    Keeps one pair of work buffers (the shape of the last visit's padded block), so a run
    allocates them once.
    """

    name = "numba"

    def __init__(self):
        self._work_key = None
        self._work = None

    def _buffers(self, L: int, rows: int, cols: int):
        key = (L, rows, cols)
        if self._work_key != key:
            self._work = None  # let the old pair go before the new one is made
            self._work = (np.empty((L, rows + 2, cols + 2), np.uint32),
                          np.empty((L, rows + 2, cols + 2), np.uint32),
                          np.empty((rows, cols), np.uint64), np.empty((rows, cols), np.uint64),
                          np.empty((rows, cols), np.uint8))
            self._work_key = key
        return self._work

    def visit(self, values, north, south, west, east, const, sat, bi, bj, shape, iters,
              precision, *, stuck_when_changed=True):
        arrays = (values, north, south, west, east)
        work = [a if a.flags.c_contiguous and a.dtype == np.uint64
                else np.ascontiguousarray(a, dtype=np.uint64) for a in arrays]
        rows, cols = shape
        it, first, n_stuck = _visit(*work, np.ascontiguousarray(const, dtype=np.bool_),
                                    np.ascontiguousarray(sat, dtype=np.bool_), bi, bj, rows,
                                    cols, iters, _top_digit(precision), stuck_when_changed,
                                    *self._buffers(values.shape[0], rows, cols))
        for orig, w in zip(arrays, work):
            if w is not orig:
                orig[...] = w
        return int(it), bool(first), (None if n_stuck < 0 else int(n_stuck))

    def update(self, grid, const, sat, precision):
        src = np.ascontiguousarray(grid, dtype=np.uint32)
        dst = src.copy()
        cmask, smask = _masks_of(const, sat)
        _iteration(src, dst, cmask, smask, _top_digit(precision))
        return dst[:, 1:-1, 1:-1].astype(np.uint64)

    def stuck(self, grid, const):
        src = np.ascontiguousarray(grid, dtype=np.uint32)
        cmask, _ = _masks_of(const, const)
        mask = np.zeros(const.shape, np.uint8)
        _stuck_pass(src, cmask, mask)
        return mask.astype(bool)

    def jacobi(self, const, sat, precision, *, start=None, max_iterations=None):
        const = np.asarray(const, dtype=bool)
        sat = np.asarray(sat, dtype=bool)
        cv = const_value(sat, precision)
        v = np.where(const[None], cv, 0).astype(np.uint64) if start is None else start
        L, (rows, cols) = v.shape[0], const.shape
        a = np.zeros((L, rows + 2, cols + 2), np.uint32)
        a[:, 1:-1, 1:-1] = v
        b = a.copy()
        del v, cv
        cmask, smask = _masks_of(const, sat)
        limit = np.iinfo(np.int64).max if max_iterations is None else int(max_iterations)
        if limit <= 0:
            return a[:, 1:-1, 1:-1].astype(np.uint64), 0
        it, _, _, in_b = _iterate(a, b, cmask, smask, _top_digit(precision), limit,
                                  np.empty(const.shape, np.uint8), False)
        return (b if in_b else a)[:, 1:-1, 1:-1].astype(np.uint64), int(it)


def jacobi_numpy(const, sat, precision, *, start=None, max_iterations=None):
    """The reference plain Jacobi (:func:`sim.golden.update.jacobi`)."""
    return _jacobi_reference(const, sat, precision, start=start, max_iterations=max_iterations)


#: The kernels by name.
KERNELS = {"numba": NumbaKernel, "numpy": NumpyKernel}
#: The kernel used when none is named: ``$HARMONIC_KERNEL``, else numba.
DEFAULT_KERNEL = os.environ.get("HARMONIC_KERNEL", "numba")
_instances: dict[str, Kernel] = {}


def get(name: str | None = None) -> Kernel:
    """The kernel called ``name`` (default :data:`DEFAULT_KERNEL`).

    Raises
    ------
    ValueError
        For an unknown name.
    """
    name = DEFAULT_KERNEL if name is None else name
    if name not in KERNELS:
        raise ValueError(f"unknown kernel {name!r}; expected one of {', '.join(KERNELS)}")
    if name not in _instances:
        _instances[name] = KERNELS[name]()
    return _instances[name]


def jacobi(const, sat, precision: int, *, start=None, max_iterations: int | None = None,
           kernel: str | None = None):
    """Plain Jacobi on the whole grid at one precision until nothing changes, by ``kernel``.

    Returns
    -------
    values : ndarray
        Digits of the fixed point (or of the last iterate when ``max_iterations`` stops it).
    iterations : int
        Iterations done, the last (unchanged) one included.
    """
    return get(kernel).jacobi(const, sat, precision, start=start,
                              max_iterations=max_iterations)


def stuck_mask(values, const, precision: int, *, kernel: str | None = None) -> np.ndarray:
    """Stuck nodes of a whole grid given as digits (outside = obstacle), by ``kernel``."""
    return get(kernel).stuck_mask(values, const, precision)


def warm_up() -> None:
    """Compile (or load from the disk cache) every compiled loop, on a tiny problem."""
    k = get("numba")
    const = np.zeros((3, 6), bool)
    const[0, 0] = True
    sat = const.copy()
    k.jacobi(const, sat, 40, max_iterations=3)
    k.stuck_mask(bignum.zeros(40, (3, 6)), const, 40)
    k.update(np.zeros((2, 5, 8), np.uint64), const, sat, 40)
    border = np.zeros((2, 1, 1, 6), np.uint64)
    side = np.zeros((2, 1, 1, 3), np.uint64)
    k.visit(bignum.zeros(40, (3, 6)), border, border.copy(), side, side.copy(), const, sat,
            0, 0, (3, 6), 6, 40)
