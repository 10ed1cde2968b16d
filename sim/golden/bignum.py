"""Exact fixed-point arrays of any precision, as numpy arrays of 32-bit digits.

A value array of precision ``p`` is a ``uint64`` array of shape ``(L, *grid)`` with
``L = ceil(p / 32)`` digits, least significant first, each digit below ``2**32``. Holding
32-bit digits in 64-bit lanes leaves room for the sum of four digits and a carry, so every
operation is a handful of whole-array numpy operations whatever the precision: no Python
loop over nodes, and only short loops over digits where a carry has to ripple.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "DIGIT_BITS",
    "n_digits",
    "zeros",
    "ones",
    "from_ints",
    "to_ints",
    "to_limbs64",
    "from_limbs64",
    "sum4_shr2",
    "equal",
    "greater",
    "shift_left",
    "log2",
]

DIGIT_BITS = 32
_MASK = np.uint64((1 << DIGIT_BITS) - 1)
_SHIFT = np.uint64(DIGIT_BITS)


def n_digits(precision: int) -> int:
    """Digits needed for ``precision`` bits."""
    return max(1, -(-precision // DIGIT_BITS))


def zeros(precision: int, shape) -> np.ndarray:
    """Zero values of ``precision`` bits on a grid of ``shape``."""
    return np.zeros((n_digits(precision), *shape), dtype=np.uint64)


def ones(precision: int, shape=()) -> np.ndarray:
    """The value ``2**precision - 1`` (a goal) broadcast on ``shape``."""
    digits = np.full(n_digits(precision), _MASK, dtype=np.uint64)
    top = precision - DIGIT_BITS * (len(digits) - 1)
    digits[-1] = np.uint64((1 << top) - 1)
    return np.broadcast_to(digits.reshape((-1,) + (1,) * len(shape)),
                           (len(digits), *shape)).copy()


def from_ints(values, precision: int) -> np.ndarray:
    """Digits of an array of non-negative Python ints below ``2**precision``."""
    values = np.asarray(values, dtype=object)
    out = zeros(precision, values.shape)
    flat = values.reshape(-1)
    for i, v in enumerate(flat):  # conversion helper for tests and I/O, not the model
        v = int(v)
        if v < 0 or v >> precision:
            raise ValueError(f"value {v} does not fit {precision} bits")
        for d in range(out.shape[0]):
            out[(d, *np.unravel_index(i, values.shape))] = (v >> (DIGIT_BITS * d)) & 0xFFFFFFFF
    return out


def to_ints(digits: np.ndarray) -> np.ndarray:
    """Object array of Python ints from digits (exact)."""
    out = np.zeros(digits.shape[1:], dtype=object)
    for d in range(digits.shape[0] - 1, -1, -1):
        out = out * (1 << DIGIT_BITS) + digits[d].astype(object)
    return out


def to_limbs64(digits: np.ndarray, precision: int) -> np.ndarray:
    """64-bit limbs, least significant first, moved to the last axis.

    Returns an array of shape ``(*grid, ceil(precision / 64))``, as ``potential.npz`` stores.
    """
    n64 = max(1, -(-precision // 64))
    pad = np.zeros((2 * n64, *digits.shape[1:]), dtype=np.uint64)
    pad[: digits.shape[0]] = digits
    limbs = pad[0::2] | (pad[1::2] << _SHIFT)
    return np.moveaxis(limbs, 0, -1).copy()


def from_limbs64(limbs: np.ndarray, precision: int) -> np.ndarray:
    """Inverse of :func:`to_limbs64`."""
    limbs = np.moveaxis(np.asarray(limbs, dtype=np.uint64), -1, 0)
    out = np.empty((2 * limbs.shape[0], *limbs.shape[1:]), dtype=np.uint64)
    out[0::2] = limbs & _MASK
    out[1::2] = limbs >> _SHIFT
    return out[: n_digits(precision)].copy()


def _propagate(total: np.ndarray) -> np.ndarray:
    """Ripple carries until every digit is below 2**32 (in place, returns ``total``)."""
    while True:
        carry = total >> _SHIFT
        if not carry.any():
            return total
        total &= _MASK
        total[1:] += carry[:-1]


def sum4_shr2(a, b, c, d, precision: int) -> np.ndarray:
    """``(a + b + c + d) >> 2`` exactly, the free-node update.

    The sum has ``precision + 2`` bits and the result fits ``precision`` bits again.
    """
    L = a.shape[0]
    total = np.zeros((L + 1, *a.shape[1:]), dtype=np.uint64)
    total[:L] = a
    total[:L] += b
    total[:L] += c
    total[:L] += d
    _propagate(total)
    out = (total[:L] >> np.uint64(2)) | ((total[1:] & np.uint64(3)) << np.uint64(DIGIT_BITS - 2))
    return out


def equal(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Elementwise ``a == b`` on the grid."""
    return np.all(a == b, axis=0)


def greater(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Elementwise ``a > b`` on the grid: the most significant differing digit decides."""
    gt = np.zeros(a.shape[1:], dtype=bool)
    decided = np.zeros(a.shape[1:], dtype=bool)
    for d in range(a.shape[0] - 1, -1, -1):
        gt |= ~decided & (a[d] > b[d])
        decided |= a[d] != b[d]
    return gt


def shift_left(digits: np.ndarray, bits: int, precision: int) -> np.ndarray:
    """``v << bits`` as a value of ``precision`` bits (the caller knows it fits)."""
    if bits < 0:
        raise ValueError(f"shift must be non-negative, not {bits}")
    L = n_digits(precision)
    whole, part = divmod(bits, DIGIT_BITS)
    out = np.zeros((L + 1, *digits.shape[1:]), dtype=np.uint64)
    n = min(digits.shape[0], L - whole)
    if n > 0:
        src = digits[:n]
        out[whole:whole + n] |= (src << np.uint64(part)) & _MASK
        if part:
            out[whole + 1:whole + n + 1] |= src >> np.uint64(DIGIT_BITS - part)
    return out[:L].copy()


def log2(digits: np.ndarray, precision: int) -> np.ndarray:
    """``log2(v / 2**precision)`` as float64 (``-inf`` for 0), accurate for any precision."""
    shape = digits.shape[1:]
    out = np.full(shape, -np.inf)
    found = np.zeros(shape, dtype=bool)
    for d in range(digits.shape[0] - 1, -1, -1):
        hi = digits[d].astype(np.float64)
        lo = digits[d - 1].astype(np.float64) / 2.0 ** DIGIT_BITS if d > 0 else 0.0
        here = ~found & (digits[d] > 0)
        with np.errstate(divide="ignore"):
            val = np.log2(hi + lo) + DIGIT_BITS * d - precision
        out[here] = np.broadcast_to(val, shape)[here]
        found |= here
    return out
