"""The paper's *Counters*: read and write word addresses of one block RAM.

Shared by the 18 nodes of a cluster, and by the border node RAMs, which read and write the
same word offsets as the clusters (``docs/architecture.md``). Timing, for block base ``B`` and
precision ``p`` (``top = B + pmax`` is the flag word)::

    cycle      E0        E1        E2        k = 0 .. p-2    p-1, p    p + 1
    raddr      -         -         top - p   R + 1           -         top - p
    waddr                                    W (writes at k = 2 .. p+1, bit k - 2)

``raddr`` is combinational (it feeds the RAM's registered address); ``waddr`` is the
registered W counter, loaded with bit 0 in cycle 0 (``first``) and counted on ``write``.
"""

from __future__ import annotations

from amaranth.hdl import Module, Mux, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.links import ControlBus
from hdl.params import HarmonicConfig

__all__ = ["Counters"]


class Counters(wiring.Component):
    """R and W address counters of one RAM.

    Parameters
    ----------
    config : HarmonicConfig

    Members
    -------
    ctrl : In(ControlBus)
        Block base, precision, ``restart`` and the node strobes ``first``/``write``.
    raddr : Out(address_width)
        Read address of the LSB-first pass (combinational).
    waddr : Out(address_width)
        Write address, two words behind (registered counter).
    top : Out(address_width)
        Flag word of the block (``base + pmax``), combinational.
    """

    def __init__(self, config: HarmonicConfig):
        if not isinstance(config, HarmonicConfig):
            raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
        self.config = config
        aw = config.address_width
        super().__init__({
            "ctrl": In(ControlBus(config)),
            "raddr": Out(aw),
            "waddr": Out(aw),
            "top": Out(aw),
        })

    def elaborate(self, platform):
        m = Module()
        ctrl, aw = self.ctrl, self.config.address_width
        start = Signal(aw)
        m.d.comb += [
            self.top.eq(ctrl.base + self.config.flag_address),
            start.eq(self.top - ctrl.precision),
        ]
        r_cnt = Signal(aw)
        m.d.comb += self.raddr.eq(Mux(ctrl.restart, start, r_cnt + 1))
        m.d.sync += r_cnt.eq(self.raddr)
        w_cnt = Signal(aw)
        with m.If(ctrl.node.first):
            # r_cnt holds bit 0 here; the first write (bit 0) is two cycles later.
            m.d.sync += w_cnt.eq(r_cnt)
        with m.Elif(ctrl.node.write):
            m.d.sync += w_cnt.eq(w_cnt + 1)
        m.d.comb += self.waddr.eq(w_cnt)
        return m
