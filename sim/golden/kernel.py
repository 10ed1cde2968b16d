"""The exact update at compiled speed: a block visit in one call, two interchangeable kernels.

A *kernel* runs the iterations of one block visit (SPEC section 2: the Jacobi update of the
block's free nodes from its values and its border, constants kept, up to ``I`` iterations with
early stop, the stuck count of the first iteration, the edges written to the neighbours'
borders) and plain Jacobi on a whole grid. Two kernels compute the same thing:

- ``"numpy"``, the reference: whole-array :mod:`sim.golden.bignum` operations, one Python
  step per iteration (:mod:`sim.golden.update`);
- ``"numba"``, the fast path: loops compiled by numba, every iteration of a visit in one
  call. The block being computed is packed into 62-bit words (``uint64``: four words and a
  carry still fit, and a value takes about half as many words as 32-bit digits) in two
  buffers that the iterations alternate between, then unpacked into the model's digits.
  Carries ripple word by word per row (LSB first, as the hardware's serial adder), so no
  temporary grid is made. Compiled code is cached on disk (``cache=True``): only the first
  run on a machine pays the compile time.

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
_LOW2 = np.uint64(3)
_TWO = np.uint64(2)
_ZERO = np.uint64(0)
_ALL = np.uint64(0xFFFFFFFFFFFFFFFF)


# -- compiled loops -------------------------------------------------------------------------
# The compiled loops work on 62-bit words (uint64, least significant first): four words and a
# carry still fit 64 bits, and a value takes about half as many words as 32-bit digits. A
# visit packs its block and border into words and unpacks the result (_pack, _unpack). Rows
# of a padded grid are walked one at a time: for every word, LSB first, the four neighbours'
# words and each column's previous partial sum are added; output word k is complete once
# word k+1's two low bits are known (the divide by 4), as in the node's serial adder.
_WORD = 62
_WMASK = np.uint64((1 << _WORD) - 1)
_WSHIFT = np.uint64(_WORD)
_WUP = np.uint64(_WORD - 2)


def n_words(precision: int) -> int:
    """62-bit words of a value of ``precision`` bits."""
    return max(1, -(-precision // _WORD))


def _top_word(precision: int) -> np.uint64:
    """Most significant word of ``2**precision - 1`` (a goal)."""
    return np.uint64((1 << (precision - _WORD * (n_words(precision) - 1))) - 1)


@numba.njit(cache=True, nogil=True)
def _pack(src, dst):  # pragma: no cover - compiled
    """32-bit digits ``src`` (digits, n) into 62-bit words ``dst`` (words, n)."""
    L32, n = src.shape
    for k in range(dst.shape[0]):
        q, r = divmod(_WORD * k, 32)
        for j in range(n):
            v = src[q, j] >> np.uint64(r)
            if q + 1 < L32:
                v |= src[q + 1, j] << np.uint64(32 - r)
            if r > 2 and q + 2 < L32:
                v |= src[q + 2, j] << np.uint64(64 - r)
            dst[k, j] = v & _WMASK


@numba.njit(cache=True, nogil=True)
def _unpack(src, dst):  # pragma: no cover - compiled
    """62-bit words ``src`` (words, n) into 32-bit digits ``dst`` (digits, n)."""
    W, n = src.shape
    for q in range(dst.shape[0]):
        k, r = divmod(32 * q, _WORD)
        for j in range(n):
            v = src[k, j] >> np.uint64(r)
            if r > _WORD - 32 and k + 1 < W:
                v |= src[k + 1, j] << np.uint64(_WORD - r)
            dst[q, j] = v & _MASK


@numba.njit(cache=True, nogil=True)
def _pack_block(values, r0, c0, dst):  # pragma: no cover - compiled
    """The block of 32-bit digits ``values[:, r0:, c0:]`` into the interior of padded
    ``dst`` (62-bit words); the same as :func:`_pack` row by row, in contiguous loops."""
    L32 = values.shape[0]
    rows, cols = dst.shape[1] - 2, dst.shape[2] - 2
    for k in range(dst.shape[0]):
        q, r = divmod(_WORD * k, 32)
        lo_shift = np.uint64(r)
        mid_shift = np.uint64(32 - r)
        hi_shift = np.uint64(64 - r) if r > 2 else np.uint64(0)
        has_mid = q + 1 < L32
        has_hi = r > 2 and q + 2 < L32
        for i in range(rows):
            # Row views from column 0, so that indices are plain j (vectorised loops).
            out = dst[k, i + 1, 1:cols + 1]
            a = values[q, r0 + i, c0:c0 + cols]
            if has_hi:
                m = values[q + 1, r0 + i, c0:c0 + cols]
                h = values[q + 2, r0 + i, c0:c0 + cols]
                for j in range(cols):
                    out[j] = (((a[j] >> lo_shift) | (m[j] << mid_shift) | (h[j] << hi_shift))
                              & _WMASK)
            elif has_mid:
                m = values[q + 1, r0 + i, c0:c0 + cols]
                for j in range(cols):
                    out[j] = ((a[j] >> lo_shift) | (m[j] << mid_shift)) & _WMASK
            else:
                for j in range(cols):
                    out[j] = (a[j] >> lo_shift) & _WMASK


@numba.njit(cache=True, nogil=True)
def _unpack_block(src, values, r0, c0):  # pragma: no cover - compiled
    """The interior of padded ``src`` (62-bit words) into the block ``values[:, r0:, c0:]``
    of 32-bit digits; :func:`_unpack` in contiguous loops."""
    W = src.shape[0]
    rows, cols = src.shape[1] - 2, src.shape[2] - 2
    for q in range(values.shape[0]):
        k, r = divmod(32 * q, _WORD)
        lo_shift = np.uint64(r)
        hi_shift = np.uint64(_WORD - r)
        has_hi = r > _WORD - 32 and k + 1 < W
        for i in range(rows):
            out = values[q, r0 + i, c0:c0 + cols]
            a = src[k, i + 1, 1:cols + 1]
            if has_hi:
                h = src[k + 1, i + 1, 1:cols + 1]
                for j in range(cols):
                    out[j] = ((a[j] >> lo_shift) | (h[j] << hi_shift)) & _MASK
            else:
                for j in range(cols):
                    out[j] = (a[j] >> lo_shift) & _MASK


@numba.njit(cache=True, nogil=True)
def _iteration(src, dst, keep, goal, top):  # pragma: no cover - compiled
    """One Jacobi iteration of the interior of padded ``src`` into ``dst`` (62-bit words);
    returns whether a node changed.

    ``keep`` is all ones where a node is free, ``goal`` all ones where it is a goal, ``top``
    the top word of a goal's value. (The stuck test is a pass of its own: fused here it
    slowed this loop.)
    """
    W, R2, C2 = src.shape
    C = C2 - 2
    prev = np.empty(C, np.uint64)  # last word's sum: its low 62 bits and the carry above
    diff = _ZERO
    for i in range(R2 - 2):
        kp = keep[i]
        gl = goal[i]
        n, c, s = src[0, i], src[0, i + 1], src[0, i + 2]
        for j in range(C):
            prev[j] = n[j + 1] + s[j + 1] + c[j] + c[j + 2]
        for d in range(1, W):
            n, c, s = src[d, i], src[d, i + 1], src[d, i + 2]
            old, out = src[d - 1, i + 1], dst[d - 1, i + 1]
            for j in range(C):
                p = prev[j]
                t = n[j + 1] + s[j + 1] + c[j] + c[j + 2] + (p >> _WSHIFT)
                v = ((p & _WMASK) >> _TWO) | ((t & _LOW2) << _WUP)
                v = (v & kp[j]) | (gl[j] & _WMASK)
                diff |= v ^ old[j + 1]
                out[j + 1] = v
                prev[j] = t
        old, out = src[W - 1, i + 1], dst[W - 1, i + 1]
        for j in range(C):
            p = prev[j]
            v = ((p & _WMASK) >> _TWO) | (((p >> _WSHIFT) & _LOW2) << _WUP)
            v = (v & kp[j]) | (gl[j] & top)
            diff |= v ^ old[j + 1]
            out[j + 1] = v
    return diff != _ZERO


@numba.njit(cache=True, nogil=True)
def _compare_digit(n, c, s, flags):  # pragma: no cover - compiled
    """One word of the four serial comparisons "neighbour > centre", LSB first.

    ``flags[k, j]`` (0/1 bytes, so that the loop vectorises) is whether neighbour k (N, S,
    E, W) of column j is greater on the words seen so far: a differing word decides, an
    equal one keeps the verdict of the lower words.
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
def _stuck_pass(src, keep, mask):  # pragma: no cover - compiled
    """Stuck nodes of padded ``src``: free, no strictly greater neighbour (fills ``mask``
    with 0/1, returns the count)."""
    W, R2, C2 = src.shape
    C = C2 - 2
    flags = np.zeros((4, C), np.uint8)
    n_stuck = 0
    for i in range(R2 - 2):
        flags[:] = 0
        for d in range(W):
            _compare_digit(src[d, i], src[d, i + 1], src[d, i + 2], flags)
        kp = keep[i]
        row = mask[i]
        for j in range(C):
            st = (np.uint8(kp[j] != _ZERO)
                  & ~(flags[0, j] | flags[1, j] | flags[2, j] | flags[3, j]) & np.uint8(1))
            row[j] = st
            n_stuck += st
    return n_stuck


@numba.njit(cache=True, nogil=True)
def _iterate(a, b, keep, goal, top, iters, mask, stuck_when_changed):  # pragma: no cover
    """Up to ``iters`` iterations between padded buffers ``a`` and ``b`` (same halo), stopping
    after the first that changes nothing, and the stuck test of ``a`` (into ``mask``).

    The stuck test runs before the first iteration, or, unless ``stuck_when_changed``, only
    when that iteration changed nothing (then on the same values; the count is -1 for a
    visit that changed). Returns ``(iterations, first_changed, stuck_count, result_in_b)``.
    """
    first = False
    n_stuck = _stuck_pass(a, keep, mask) if stuck_when_changed else -1
    it = 0
    in_b = False
    while it < iters:
        if in_b:
            changed = _iteration(b, a, keep, goal, top)
        else:
            changed = _iteration(a, b, keep, goal, top)
        in_b = not in_b
        it += 1
        if it == 1:
            first = changed
            if not changed and not stuck_when_changed:
                n_stuck = _stuck_pass(a, keep, mask)
        if not changed:
            break
    return it, first, n_stuck, in_b


@numba.njit(cache=True, nogil=True)
def _masks(const, sat, r0, c0, keep, goal):  # pragma: no cover - compiled
    """All-ones words where the block's nodes (from ``r0, c0``) are free / goals."""
    rows, cols = keep.shape
    for i in range(rows):
        c, s = const[r0 + i, c0:c0 + cols], sat[r0 + i, c0:c0 + cols]
        kp, gl = keep[i], goal[i]
        for j in range(cols):
            kp[j] = _ZERO if c[j] else _ALL
            gl[j] = _ALL if s[j] else _ZERO


@numba.njit(cache=True, nogil=True)
def _visit(values, north, south, west, east, const, sat, bi, bj, rows, cols, iters, top,
           stuck_when_changed, a, b, keep, goal, mask):  # pragma: no cover - compiled
    """A whole block visit: gather block and border, iterate, scatter values and edges.

    Returns ``(iterations, first_changed, stuck_count)``; the stuck count is that of the
    first iteration's input, as the control unit sums it (-1: not computed, see
    :func:`_iterate`).
    """
    nbr, nbc = north.shape[1], north.shape[2]
    r0, c0 = bi * rows, bj * cols
    _masks(const, sat, r0, c0, keep, goal)
    a[:, 0, :] = _ZERO  # the corners: no node reads them
    a[:, rows + 1, :] = _ZERO
    _pack(north[:, bi, bj, :], a[:, 0, 1:cols + 1])
    _pack(south[:, bi, bj, :], a[:, rows + 1, 1:cols + 1])
    _pack(west[:, bi, bj, :], a[:, 1:rows + 1, 0])
    _pack(east[:, bi, bj, :], a[:, 1:rows + 1, cols + 1])
    _pack_block(values, r0, c0, a)
    b[:, 0, :] = a[:, 0, :]
    b[:, rows + 1, :] = a[:, rows + 1, :]
    b[:, 1:rows + 1, 0] = a[:, 1:rows + 1, 0]
    b[:, 1:rows + 1, cols + 1] = a[:, 1:rows + 1, cols + 1]
    it, first, n_stuck, in_b = _iterate(a, b, keep, goal, top, iters, mask,
                                        stuck_when_changed)
    res = b if in_b else a
    if first:  # a visit that changed nothing leaves the block's values as they were
        _unpack_block(res, values, r0, c0)
    # Long-range links: this block's edges go to the opposite borders of its neighbours.
    if bi + 1 < nbr:
        _unpack(res[:, rows, 1:cols + 1], north[:, bi + 1, bj, :])
    if bi > 0:
        _unpack(res[:, 1, 1:cols + 1], south[:, bi - 1, bj, :])
    if bj + 1 < nbc:
        _unpack(res[:, 1:rows + 1, cols], west[:, bi, bj + 1, :])
    if bj > 0:
        _unpack(res[:, 1:rows + 1, 1], east[:, bi, bj - 1, :])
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


class NumbaKernel(Kernel):
    """The fast path: the loops of this module compiled by numba, one call per visit.

    Keeps one set of work buffers (the shape of the last visit's padded block), so a run
    allocates them once.
    """

    name = "numba"

    def __init__(self):
        self._work_key = None
        self._work = None

    def _buffers(self, words: int, rows: int, cols: int):
        key = (words, rows, cols)
        if self._work_key != key:
            self._work = None  # let the old set go before the new one is made
            self._work = (np.empty((words, rows + 2, cols + 2), np.uint64),
                          np.empty((words, rows + 2, cols + 2), np.uint64),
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
                                    cols, iters, _top_word(precision), stuck_when_changed,
                                    *self._buffers(n_words(precision), rows, cols))
        for orig, w in zip(arrays, work):
            if w is not orig:
                orig[...] = w
        return int(it), bool(first), (None if n_stuck < 0 else int(n_stuck))

    @staticmethod
    def _words(digits, precision: int) -> np.ndarray:
        """A grid of 32-bit digits as 62-bit words (same grid shape)."""
        digits = np.ascontiguousarray(digits, dtype=np.uint64)
        out = np.empty((n_words(precision), *digits.shape[1:]), np.uint64)
        _pack(digits.reshape(digits.shape[0], -1), out.reshape(out.shape[0], -1))
        return out

    @staticmethod
    def _digits(words, precision: int) -> np.ndarray:
        """62-bit words back to 32-bit digits."""
        words = np.ascontiguousarray(words)
        out = np.empty((bignum.n_digits(precision), *words.shape[1:]), np.uint64)
        _unpack(words.reshape(words.shape[0], -1), out.reshape(out.shape[0], -1))
        return out

    @staticmethod
    def _flags(const, sat):
        c = np.asarray(const, dtype=bool)
        return (np.where(c, _ZERO, _ALL).astype(np.uint64),
                np.where(np.asarray(sat, dtype=bool), _ALL, _ZERO).astype(np.uint64))

    def update(self, grid, const, sat, precision):
        src = self._words(grid, precision)
        dst = src.copy()
        keep, goal = self._flags(const, sat)
        _iteration(src, dst, keep, goal, _top_word(precision))
        return self._digits(dst[:, 1:-1, 1:-1], precision)

    def stuck(self, grid, const):
        # Any precision that holds the digits: comparisons do not depend on it.
        src = self._words(grid, bignum.DIGIT_BITS * grid.shape[0])
        keep, _ = self._flags(const, const)
        mask = np.zeros(np.shape(const), np.uint8)
        _stuck_pass(src, keep, mask)
        return mask.astype(bool)

    def jacobi(self, const, sat, precision, *, start=None, max_iterations=None):
        const = np.asarray(const, dtype=bool)
        sat = np.asarray(sat, dtype=bool)
        if start is None:
            start = np.where(const[None], const_value(sat, precision), 0).astype(np.uint64)
        a = np.pad(self._words(start, precision), ((0, 0), (1, 1), (1, 1)))
        b = a.copy()
        keep, goal = self._flags(const, sat)
        limit = np.iinfo(np.int64).max if max_iterations is None else int(max_iterations)
        if limit <= 0:
            return self._digits(a[:, 1:-1, 1:-1], precision), 0
        it, _, _, in_b = _iterate(a, b, keep, goal, _top_word(precision), limit,
                                  np.empty(const.shape, np.uint8), False)
        return self._digits((b if in_b else a)[:, 1:-1, 1:-1], precision), int(it)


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
