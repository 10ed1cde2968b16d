"""Golden model of the decision and position modules (``hdl/decision.py``, ``hdl/position.py``).

Exactly what the hardware computes, in plain Python integers (and numpy for whole grids); see
the sections "Decision" and "Position" of ``docs/architecture.md``.

Decision
--------
For the node nearest the robot, ``dX = vX - v`` for ``X`` in E, N, W, S. Only positive
differences count. They are normalised by one common shift,
``shift = max(0, bitlen(max positive d) - DECISION_BITS)``, ``d' = d >> shift``. The four
triangles (E,N), (N,W), (W,S), (S,E) (indices 0..3) give ``m = pos(a')^2 + pos(b')^2``; the
largest ``m`` wins, the first one on ties; there is no decision when every ``m`` is 0 (no
positive difference: the node is a local maximum, a goal, or stuck). The direction is
``(dx, dy) = a' * u_a + b' * u_b`` with ``u_E = (1, 0)``, ``u_N = (0, -1)``, ``u_W = (-1, 0)``,
``u_S = (0, 1)`` (y grows downwards, as the map rows).

Position
--------
Fixed-point cell coordinates with ``POSITION_FRACTION`` fractional bits; cell ``(X, Y)``
covers ``[X, X+1) x [Y, Y+1)``; block ``(Y // rows) * blocks_cols + X // cols`` (raster order),
local ``(X % cols, Y % rows)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hdl.params import DECISION_BITS, POSITION_FRACTION, HarmonicConfig

__all__ = [
    "Decision",
    "TRIANGLES",
    "UNIT",
    "decide",
    "decide_grid",
    "position",
]

#: Unit vectors ``(x, y)`` of the four neighbours (y grows downwards).
UNIT = {"E": (1, 0), "N": (0, -1), "W": (-1, 0), "S": (0, 1)}
#: The four triangles in tie-breaking order; index = ``Decision.triangle``.
TRIANGLES = (("E", "N"), ("N", "W"), ("W", "S"), ("S", "E"))


@dataclass(frozen=True)
class Decision:
    """Result of :func:`decide`.

    Attributes
    ----------
    valid : bool
        A positive difference exists (some ``m > 0``).
    triangle : int
        Index 0..3 of the winning triangle in :data:`TRIANGLES`, ``-1`` when not valid.
    dx, dy : int
        Direction ``a' * u_a + b' * u_b``, ``(0, 0)`` when not valid.
    magnitude : int
        ``m`` of the winning triangle (0 when not valid). The hardware does not output it.
    """

    valid: bool
    triangle: int
    dx: int
    dy: int
    magnitude: int

    @property
    def outputs(self) -> tuple[bool, int, int, int]:
        """``(valid, triangle, dx, dy)``: what the hardware outputs (triangle -1 if not valid)."""
        return self.valid, self.triangle, self.dx, self.dy


def _check_bits(bits) -> int:
    if not isinstance(bits, int) or isinstance(bits, bool):
        raise TypeError(f"bits must be an integer, not {bits!r}")
    if bits < 1:
        raise ValueError(f"bits must be at least 1, not {bits}")
    return bits


def _check_value(value, what: str) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{what} must be an integer, not {value!r}")
    value = int(value)
    if value < 0:
        raise ValueError(f"{what} must be non-negative, not {value}")
    return value


def decide(v: int, vE: int, vN: int, vW: int, vS: int, *, bits: int = DECISION_BITS) -> Decision:
    """Direction of steepest ascent at a node with value ``v`` and neighbours ``vE..vS``.

    Parameters
    ----------
    v, vE, vN, vW, vS : int
        Non-negative values of the node and of its east, north, west and south neighbours
        (any precision; cells outside the environment count as 0).
    bits : int
        Bits kept after normalisation (``DECISION_BITS``).

    Returns
    -------
    Decision
    """
    bits = _check_bits(bits)
    v = _check_value(v, "v")
    values = {X: _check_value(x, f"v{X}") for X, x in zip("ENWS", (vE, vN, vW, vS))}
    pos = {X: max(0, x - v) for X, x in values.items()}
    shift = max(0, max(pos.values()).bit_length() - bits)
    norm = {X: d >> shift for X, d in pos.items()}
    best, best_m = -1, 0
    for i, (a, b) in enumerate(TRIANGLES):
        m = norm[a] ** 2 + norm[b] ** 2
        if m > best_m:                  # strictly greater: the first triangle wins ties
            best, best_m = i, m
    if best < 0:
        return Decision(False, -1, 0, 0, 0)
    a, b = TRIANGLES[best]
    dx = norm[a] * UNIT[a][0] + norm[b] * UNIT[b][0]
    dy = norm[a] * UNIT[a][1] + norm[b] * UNIT[b][1]
    return Decision(True, best, dx, dy, best_m)


_bit_length = np.frompyfunc(int.bit_length, 1, 1)


def decide_grid(values, free=None, *, bits: int = DECISION_BITS):
    """:func:`decide` at every node of a grid (vectorised).

    Parameters
    ----------
    values : array_like
        2-D array (``values[y, x]``) of non-negative Python ints (object dtype for values of
        more than 63 bits). Cells outside the grid count as 0.
    free : array_like of bool, optional
        Nodes where a decision is wanted; elsewhere (obstacles, goals) the result is
        ``valid = False, (0, 0)``. ``None``: every node, as the hardware computes it.
    bits : int
        Bits kept after normalisation (``DECISION_BITS``), at most 31 (``m`` in int64).

    Returns
    -------
    dx, dy : numpy.ndarray of int64
    valid : numpy.ndarray of bool
    """
    bits = _check_bits(bits)
    if bits > 31:
        raise ValueError(f"decide_grid handles at most 31 bits, not {bits}")
    v = np.asarray(values, dtype=object)
    if v.ndim != 2:
        raise ValueError(f"values must be a 2-D array, not of shape {v.shape}")
    if v.size and any(not isinstance(x, (int, np.integer)) or x < 0 for x in v.flat):
        raise ValueError("values must be non-negative integers")
    if free is not None:
        free = np.asarray(free, dtype=bool)
        if free.shape != v.shape:
            raise ValueError(f"free has shape {free.shape}, values {v.shape}")
    if v.size == 0:
        return (np.zeros(v.shape, dtype=np.int64), np.zeros(v.shape, dtype=np.int64),
                np.zeros(v.shape, dtype=bool))
    v = np.vectorize(int, otypes=[object])(v)
    rows, cols = v.shape
    pad = np.zeros((rows + 2, cols + 2), dtype=object)
    pad[1:-1, 1:-1] = v
    neigh = {"E": pad[1:-1, 2:], "N": pad[:-2, 1:-1], "W": pad[1:-1, :-2], "S": pad[2:, 1:-1]}
    pos = {}
    for X, x in neigh.items():
        d = x - v
        pos[X] = np.where(d > 0, d, 0).astype(object)
    dmax = np.maximum(np.maximum(pos["E"], pos["N"]), np.maximum(pos["W"], pos["S"]))
    shift = np.maximum(_bit_length(dmax).astype(np.int64) - bits, 0).astype(object)
    # After the shift every difference fits in `bits` bits: plain int64 from here on.
    norm = {X: (d >> shift).astype(np.int64) for X, d in pos.items()}
    m = np.stack([norm[a] ** 2 + norm[b] ** 2 for a, b in TRIANGLES])
    tri = np.argmax(m, axis=0)          # argmax returns the first maximum: ties in order
    valid = m.max(axis=0) > 0
    if free is not None:
        valid &= free
    dx = np.zeros(v.shape, dtype=np.int64)
    dy = np.zeros(v.shape, dtype=np.int64)
    for i, (a, b) in enumerate(TRIANGLES):
        sel = valid & (tri == i)
        for X in (a, b):
            dx[sel] += norm[X][sel] * UNIT[X][0]
            dy[sel] += norm[X][sel] * UNIT[X][1]
    return dx, dy, valid


def position(x_fixed: int, y_fixed: int, config: HarmonicConfig, *,
             fraction: int = POSITION_FRACTION) -> tuple[int, int, int]:
    """Block and local node of fixed-point cell coordinates.

    Parameters
    ----------
    x_fixed, y_fixed : int
        Column and row in cell units with ``fraction`` fractional bits.
    config : HarmonicConfig
        Array (block) shape and blocks of the environment.
    fraction : int
        Fractional bits (``POSITION_FRACTION``).

    Returns
    -------
    (block, X, Y) : tuple of int
        Raster block index and the node's column and row inside the block.

    Raises
    ------
    ValueError
        The point lies outside the environment.
    """
    if not isinstance(config, HarmonicConfig):
        raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
    for what, value in (("x", x_fixed), ("y", y_fixed)):
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
            raise TypeError(f"{what} must be a fixed-point integer, not {value!r}")
    x_fixed, y_fixed = int(x_fixed), int(y_fixed)
    X, Y = x_fixed >> fraction, y_fixed >> fraction
    env_rows, env_cols = config.env_shape
    if not (0 <= X < env_cols and 0 <= Y < env_rows):
        raise ValueError(f"position (x, y) = ({x_fixed}, {y_fixed}) / 2^{fraction} = "
                         f"({x_fixed / 2 ** fraction}, {y_fixed / 2 ** fraction}) is outside the "
                         f"environment of {env_cols} columns x {env_rows} rows")
    block = (Y // config.rows) * config.blocks[1] + X // config.cols
    return block, X % config.cols, Y % config.rows
