"""Position module: robot coordinates to (block, X, Y) of the nearest node.

Semantics: section "Position" of ``docs/architecture.md``; golden model
:func:`sim.golden.decision.position`. Cell ``(X, Y)`` covers ``[X, X+1) x [Y, Y+1)``, so the node is
the integer part of the fixed-point coordinates; block ``(Y // rows) * blocks_cols + X // cols``
(raster order), local ``(X % cols, Y % rows)``.

The array width (72 by default) is no power of two, but there are few blocks: the block column
is found by comparing ``X`` with the multiples ``j * cols`` of the array width and the local
column by subtracting the matching multiple, a constant (likewise for rows). No divider.
"""

from __future__ import annotations

from amaranth.hdl import Array as ValueArray
from amaranth.hdl import Const, Module, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from .params import POSITION_FRACTION, HarmonicConfig

__all__ = ["Position", "divmod_tables"]


def _width(count: int) -> int:
    """Bits of an index ``0 .. count - 1`` (at least 1, so that no port has zero width)."""
    return max(1, (count - 1).bit_length())


def divmod_tables(value, divisor: int, count: int):
    """``value // divisor`` and ``value % divisor`` for ``0 <= value < count``, looked up in two
    tables of constants: Yosys builds a divider for ``//`` and ``%`` by a constant that is no
    power of two (carry chains, the critical path of the window at 9.6 ns on the ECP5); a
    table of ``count`` small constants is a few LUT levels."""
    count = max(2, count)
    quotients = ValueArray(Const(v // divisor, range(max(2, -(-count // divisor))))
                           for v in range(count))
    rests = ValueArray(Const(v % divisor, range(max(2, divisor))) for v in range(count))
    return quotients[value], rests[value]


class Position(wiring.Component):
    """Combinational map from fixed-point (x, y) to block and local node.

    Parameters
    ----------
    config : HarmonicConfig
        Array (block) shape and blocks of the environment.
    fraction : int
        Fractional bits of ``x`` and ``y`` (``POSITION_FRACTION``).

    Members
    -------
    x : In(x_width)
        Column in cell units, ``fraction`` fractional bits; ``x_width`` =
        ``bitlen(env_cols - 1) + fraction`` (16 for the default 144 columns).
    y : In(y_width)
        Row in cell units, ``fraction`` fractional bits; ``y_width`` =
        ``bitlen(env_rows - 1) + fraction`` (16 for the default 132 rows).
    inside : Out(1)
        The cell lies inside the environment (the ports can express points beyond it).
    block : Out(bitlen(n_blocks - 1))
        Raster index of the block, 0 when not ``inside``.
    local_x : Out(bitlen(cols - 1))
        Column of the node in the block, 0 when not ``inside``.
    local_y : Out(bitlen(rows - 1))
        Row of the node in the block, 0 when not ``inside``.
    """

    def __init__(self, config: HarmonicConfig, *, fraction: int = POSITION_FRACTION):
        if not isinstance(config, HarmonicConfig):
            raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
        if not isinstance(fraction, int) or isinstance(fraction, bool):
            raise TypeError(f"fraction must be an integer, not {fraction!r}")
        if fraction < 0:
            raise ValueError(f"fraction must be non-negative, not {fraction}")
        self.config = config
        self.fraction = fraction
        env_rows, env_cols = config.env_shape
        self.x_width = _width(env_cols) + fraction
        self.y_width = _width(env_rows) + fraction
        super().__init__({
            "x":       In(self.x_width),
            "y":       In(self.y_width),
            "inside":  Out(1),
            "block":   Out(_width(config.n_blocks)),
            "local_x": Out(_width(config.cols)),
            "local_y": Out(_width(config.rows)),
        })

    @staticmethod
    def _split(m: Module, node, size: int, count: int, name: str):
        """``node // size`` and ``node % size`` for ``node < size * count``, by comparisons."""
        index = Signal(range(count), name=f"{name}_block")
        local = Signal(_width(size), name=f"{name}_local")
        # Highest multiple first: the first threshold that `node` reaches decides.
        with m.If(node >= (count - 1) * size):
            m.d.comb += [index.eq(count - 1), local.eq(node - (count - 1) * size)]
        for j in range(count - 2, -1, -1):
            with m.Elif(node >= j * size):
                m.d.comb += [index.eq(j), local.eq(node - j * size)]
        return index, local

    def elaborate(self, platform):
        m = Module()
        config, frac = self.config, self.fraction
        env_rows, env_cols = config.env_shape
        (block_rows, block_cols), (rows, cols) = config.blocks, config.array

        node_x = Signal(self.x_width - frac)
        node_y = Signal(self.y_width - frac)
        m.d.comb += [node_x.eq(self.x[frac:]), node_y.eq(self.y[frac:])]

        col_block, local_x = self._split(m, node_x, cols, block_cols, "x")
        row_block, local_y = self._split(m, node_y, rows, block_rows, "y")

        inside = Signal()
        m.d.comb += inside.eq((node_x < env_cols) & (node_y < env_rows))
        m.d.comb += self.inside.eq(inside)
        with m.If(inside):
            m.d.comb += [
                self.block.eq(row_block * block_cols + col_block),
                self.local_x.eq(local_x),
                self.local_y.eq(local_y),
            ]
        return m
