"""The robot's decision window: its node's serial stream and its four neighbours'.

The decision module (:mod:`hdl.decision`) needs, in every pass over the robot's block, the bit
streams of the robot's node ``(y, x)`` and of its four neighbours, which are array nodes or,
on the array's edges, border nodes. They are picked out of the *padded* matrix of bits:
``rows + 2`` by ``cols + 2``, the array's node bits framed by the border nodes' bits (the
corners are never a neighbour and read 0). The robot's node is ``(y + 1, x + 1)`` there.

Picking 5 bits out of 4,900 in one multiplexer is a deep, wide tree; the window cuts it into
four registered stages along the cluster grid, so that each stage is a small multiplexer, and
registers the five streams once more, at the decision's end::

    stage 1  column band: the cols + 2 padded columns  x // cc * cc .. + cc + 1  (cc + 2 wide),
             one of grid_cols bands, for every padded row
    stage 2  row band: padded rows  y // cr * cr .. + cr + 1  of that band (cr + 2 high), one
             of grid_rows bands: a (cr + 2) x (cc + 2) patch
    stage 3  the patch's rows y % cr .. + 2 (the robot's row and the rows above and below it),
             one of cr row offsets
    stage 4  the five bits at column offset x % cc of those rows, one of cc offsets
    stage 5  the five streams again: the stages before sit by the array's bits, the decision
             module elsewhere (one 5.2 ns net between them at 24x36, 5.3 ns at 12x18)

(stage 3 and 4 were one: an 18:1 multiplexer of the 12x18 design's 3x6 clusters, a critical
path at 6.9 ns on the ECP5.)

The selects (band indices and offsets) are registered from ``x`` and ``y``, then once more,
the column band as a copy for every group of ``cr`` padded rows, next to the rows it selects
(one register driving every row's stage 1 was a chip-wide net, 12.2 ns of routing at 24x36):
stage 1 uses them :data:`SELECT_LATENCY` cycles after ``x`` and ``y``. They are static while
the robot stays on its node. The streams come out :data:`WINDOW_LATENCY` cycles after the
nodes send them.
"""

from __future__ import annotations

from amaranth.hdl import Array as ValueArray
from amaranth.hdl import Cat, Const, Module, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.bus_tree import REPLICA_ATTRS
from hdl.params import HarmonicConfig
from hdl.position import divmod_tables

__all__ = ["Window", "WINDOW_LATENCY", "SELECT_LATENCY"]

#: Register stages between the nodes' bits and the window's outputs.
WINDOW_LATENCY = 5
#: Register stages between ``x``, ``y`` and the selects of stage 1 (a position's part of
#: ``hdl.params.POSITION_LATENCY``).
SELECT_LATENCY = 2


class Window(wiring.Component):
    """Registered multiplexer tree from the array's bits to the robot's five streams.

    Parameters
    ----------
    config : HarmonicConfig
        Array and cluster shapes.

    Members
    -------
    bits : In(rows * cols)
        Every node's serial bit, row-major (:class:`hdl.array.ArrayDatapath`).
    north, south : In(cols)
        Bits of the border nodes above and below the array.
    west, east : In(rows)
        Bits of the border nodes left and right of the array.
    x, y : In
        Robot's node in the block (column, row); a pass uses them if they were set
        :data:`SELECT_LATENCY` cycles before the nodes send its first bit.
    h, n, e, s, w : Out(1)
        Registered: the streams of the robot's node and of its northern, eastern, southern
        and western neighbours, :data:`WINDOW_LATENCY` cycles after ``bits``.
    """

    def __init__(self, config: HarmonicConfig):
        if not isinstance(config, HarmonicConfig):
            raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
        self.config = config
        R, C = config.array
        super().__init__({
            "bits": In(R * C),
            "north": In(C),
            "south": In(C),
            "west": In(R),
            "east": In(R),
            "x": In(range(max(2, C))),
            "y": In(range(max(2, R))),
            "h": Out(1), "n": Out(1), "e": Out(1), "s": Out(1), "w": Out(1),
        })

    def elaborate(self, platform):
        m = Module()
        c = self.config
        R, C = c.array
        cr, cc = c.cluster
        gr, gc = c.cluster_grid

        # -- padded bit matrix: border nodes around the array's node bits ------------------
        zero = Const(0, 1)
        padded = [[zero] + [self.north[x] for x in range(C)] + [zero]]
        for y in range(R):
            padded.append([self.west[y]] + [self.bits[y * C + x] for x in range(C)]
                          + [self.east[y]])
        padded.append([zero] + [self.south[x] for x in range(C)] + [zero])

        # -- selects, registered: band indices and offsets in the band ---------------------
        band_x = Signal(range(max(2, gc)))
        band_y = Signal(range(max(2, gr)))
        off_x = Signal(range(max(2, cc)))
        off_y = Signal(range(max(2, cr)))
        x_band, x_off = divmod_tables(self.x, cc, C)
        y_band, y_off = divmod_tables(self.y, cr, R)
        m.d.sync += [band_x.eq(x_band), off_x.eq(x_off), band_y.eq(y_band), off_y.eq(y_off)]
        # The column band once more, a copy per group of cr padded rows; the others in step.
        groups = (R + 2 + cr - 1) // cr
        # Equal copies: marked so that synthesis does not merge them back into one (hdl.bus_tree).
        band_x_copy = [Signal.like(band_x, name=f"window_band_x_{g}", attrs=dict(REPLICA_ATTRS))
                       for g in range(groups)]
        off_x0, off_y0, band_y0 = Signal.like(off_x), Signal.like(off_y), Signal.like(band_y)
        m.d.sync += [copy.eq(band_x) for copy in band_x_copy]
        m.d.sync += [off_x0.eq(off_x), off_y0.eq(off_y), band_y0.eq(band_y)]

        # -- stage 1: column band of every padded row --------------------------------------
        cols = []
        for r, row in enumerate(padded):
            bands = ValueArray(Cat(*row[j * cc: j * cc + cc + 2]) for j in range(gc))
            sig = Signal(cc + 2, name=f"window_cols_{r}")
            m.d.sync += sig.eq(bands[band_x_copy[r // cr]])
            cols.append(sig)
        off_x1, off_y1, band_y1 = Signal.like(off_x), Signal.like(off_y), Signal.like(band_y)
        m.d.sync += [off_x1.eq(off_x0), off_y1.eq(off_y0), band_y1.eq(band_y0)]

        # -- stage 2: row band of those columns: a (cr + 2) x (cc + 2) patch ---------------
        bands = ValueArray(Cat(*cols[i * cr: i * cr + cr + 2]) for i in range(gr))
        patch = Signal((cr + 2) * (cc + 2), name="window_patch")
        m.d.sync += patch.eq(bands[band_y1])
        off_x2, off_y2 = Signal.like(off_x), Signal.like(off_y)
        m.d.sync += [off_x2.eq(off_x1), off_y2.eq(off_y1)]

        # -- stage 3: the three patch rows around the robot's row -------------------------
        rows = []
        for dy in (-1, 0, 1):
            options = ValueArray(patch[(oy + 1 + dy) * (cc + 2): (oy + 2 + dy) * (cc + 2)]
                                 for oy in range(cr))
            sig = Signal(cc + 2, name=f"window_row_{dy + 1}")
            m.d.sync += sig.eq(options[off_y2])
            rows.append(sig)
        off_x3 = Signal.like(off_x)
        m.d.sync += off_x3.eq(off_x2)

        # -- stage 4: the five streams at the robot's column offset ------------------------
        def pick(row, dx):
            """Bit off_x + 1 + dx of a patch row."""
            return ValueArray(row[ox + 1 + dx] for ox in range(cc))[off_x3]

        north, here, south = rows
        picked = {name: Signal(name=f"window_{name}") for name in "hnswe"}
        m.d.sync += [
            picked["h"].eq(pick(here, 0)),
            picked["n"].eq(pick(north, 0)),
            picked["s"].eq(pick(south, 0)),
            picked["w"].eq(pick(here, -1)),
            picked["e"].eq(pick(here, 1)),
        ]

        # -- stage 5: the streams registered again, for the placer to put by the decision --
        m.d.sync += [getattr(self, name).eq(bit) for name, bit in picked.items()]
        return m
