"""The robot's decision window: its node's serial stream and its four neighbours'.

The decision module (:mod:`hdl.decision`) needs, in every pass over the robot's block, the bit
streams of the robot's node ``(y, x)`` and of its four neighbours, which are array nodes or,
on the array's edges, border nodes. They are picked out of the *padded* matrix of bits:
``rows + 2`` by ``cols + 2``, the array's node bits framed by the border nodes' bits (the
corners are never a neighbour and read 0). The robot's node is ``(y + 1, x + 1)`` there.

Picking 5 bits out of 4,900 in one multiplexer is a deep, wide tree. The window cuts it into
registered stages, and the first two sit by the clusters: every cluster has a *tap* that picks
the five streams out of its own patch, the padded rows ``i * cr .. + cr + 1`` and columns
``j * cc .. + cc + 1`` (its nodes and the nodes around them), and gives 0 unless the robot is
on one of its nodes; then an OR of the taps::

    stage 1  per cluster: the padded columns x % cc .. + 2 of its patch (the robot's column and
             the ones left and right of it), one of cc column offsets
    stage 2  per cluster: the five bits at row offset y % cr, one of cr row offsets, masked by
             "the robot is in this cluster" (y // cr == i and x // cc == j)
    stage 3  an OR tree over the taps, the clusters along the trees' Hilbert curve
    ..       (``config.WINDOW_TREE_STAGES`` levels, as deep as the bus's tree, at least 2)
    last     the five streams again: the stages before sit by the array's bits, the decision
             module elsewhere (one 5.2 ns net between them at 24x36, 5.3 ns at 12x18)

Both stages' multiplexers are trees of 2:1 multiplexers (:func:`_mux`): Yosys maps them to
62 LUT4 a tap (xc4v), where an ``Array`` of the same bits took 94.

(Until December 2026 stages 1 and 2 picked a column band out of every padded row and then a row
band out of those, each a multiplexer across the whole array: at 30x72 every node's bit crossed
the chip to its row's multiplexer, the most overused kind of net in router2's heatmap.)

The selects (band indices and offsets) are registered from ``x`` and ``y``, then copied
through a tree over the clusters like the bus's (:func:`hdl.bus_tree.fan_out`,
``config.WINDOW_TREE_STAGES`` levels), whose leaf, a cluster's copy by its tap, decodes the
cluster's band match: one register driving every cluster's tap would be a chip-wide net (one
driving every padded row was 12.2 ns of routing at 24x36; a copy per row of clusters driving
its row's taps, 10.7 ns at 24x36, 9.7 ns at 30x72). Stage 1 uses them
``config.SELECT_LATENCY`` cycles after ``x`` and ``y``, stage 2 a copy of the row offset and
the band match a cycle later. They are static while the robot stays on its node. The streams
come out ``config.WINDOW_LATENCY`` cycles after the nodes send them (:mod:`hdl.params`).
"""

from __future__ import annotations

from amaranth.hdl import Cat, Const, Module, Mux, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.bus_tree import cluster_order, fan_in, fan_out
from hdl.params import HarmonicConfig
from hdl.position import divmod_tables

__all__ = ["Window"]


def _mux(values, sel):
    """``values[sel]`` as a tree of 2:1 multiplexers, select bit 0 first (an odd one out
    goes up a level as it is). For ``sel < len(values)``; above, some element.

    Yosys maps an ``Array`` of 6 to 6 LUT4 (xc4v, two MUXF5) and this tree to 4 LUT3, a
    MUXF5 and an inverter: the window has 16 such multiplexers a cluster."""
    level = list(values)
    for bit in range(len(sel)):
        if len(level) == 1:
            break
        level = [Mux(sel[bit], level[k + 1], level[k]) if k + 1 < len(level) else level[k]
                 for k in range(0, len(level), 2)]
    return level[0]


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
        ``config.SELECT_LATENCY`` cycles before the nodes send its first bit.
    h, n, e, s, w : Out(1)
        Registered: the streams of the robot's node and of its northern, eastern, southern
        and western neighbours, ``config.WINDOW_LATENCY`` cycles after ``bits``.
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
        # Then through a tree to a copy per cluster, by its tap (hdl/bus_tree.py, the
        # clusters along the trees' Hilbert curve): one register driving every tap would be
        # a chip-wide net. The leaf keeps the offsets and decodes its cluster's band match.
        order = cluster_order(gr, gc)
        wx, wy = len(off_x), len(off_y)

        def leaf(t, up):
            i, j = divmod(order[t], gc)
            match = (up[wx + wy:wx + wy + len(band_x)] == j) & (up[wx + wy + len(band_x):] == i)
            return Cat(up[:wx + wy], match)

        selects = [None] * (gr * gc)
        for t, copy in enumerate(fan_out(m, Cat(off_x, off_y, band_x, band_y), gr * gc,
                                         name="window_select", stages=c.WINDOW_TREE_STAGES,
                                         leaf=leaf)):
            selects[order[t]] = copy

        # -- stages 1 and 2: a tap per cluster, on its own nodes and the ones around it -----
        taps = []
        for i in range(gr):
            for j in range(gc):
                copy = selects[i * gc + j]
                ox, oy, match = copy[:wx], copy[wx:wx + wy], copy[wx + wy]
                # The cluster's patch: padded rows i*cr .. +cr+1, columns j*cc .. +cc+1.
                patch = [padded[i * cr + r][j * cc: j * cc + cc + 2] for r in range(cr + 2)]

                def column(r, dx):
                    """Bit ox + 1 + dx of patch row r."""
                    return _mux([patch[r][ox_ + 1 + dx] for ox_ in range(cc)], ox)

                # Stage 1: the robot's column and the ones left and right of it.
                mid = Signal(cr + 2, name=f"window_mid_{i}_{j}")
                west = Signal(cr, name=f"window_west_{i}_{j}")
                east = Signal(cr, name=f"window_east_{i}_{j}")
                here = Signal(name=f"window_here_{i}_{j}")
                # The row offset a cycle later, for stage 2.
                oy1 = Signal.like(oy, name=f"window_off_y1_{i}_{j}")
                m.d.sync += [
                    mid.eq(Cat(column(r, 0) for r in range(cr + 2))),
                    west.eq(Cat(column(r, -1) for r in range(1, cr + 1))),
                    east.eq(Cat(column(r, 1) for r in range(1, cr + 1))),
                    here.eq(match),
                    oy1.eq(oy),
                ]

                # Stage 2: the five streams at the robot's row, 0 unless the robot is here.
                def row(bits, dy):
                    """Bit oy + dy of ``bits``."""
                    return _mux([bits[oy_ + dy] for oy_ in range(cr)], oy1)

                tap = Signal(5, name=f"window_tap_{i}_{j}")
                m.d.sync += tap.eq(Cat(row(mid, 1), row(mid, 0), row(east, 0), row(mid, 2),
                                       row(west, 0)) & here.replicate(5))
                taps.append(tap)

        # -- stages 3 ..: the OR of the taps, a tree over the clusters ----------------------
        # The bus tree's wiring read upwards (hdl/bus_tree.py, fan_in): a register ORs the
        # taps, or the registers, it would feed, so that a group's taps lie together.
        streams = fan_in(m, [taps[k] for k in order], name="window_or",
                         stages=c.WINDOW_TREE_STAGES)
        picked = dict(zip("hnesw", streams))

        # -- last stage: the streams registered again, for the placer to put by the decision --
        m.d.sync += [getattr(self, name).eq(bit) for name, bit in picked.items()]
        return m
