"""The paper's *Counters*: read and write word addresses of the block RAMs.

The paper gives every cluster its own pair; here one pair, next to the controller, drives
the addresses of every RAM of the array (clusters and border nodes all read and write the
same word offsets in lock-step), which takes three adders, two counters and two multiplexers
out of each of the 264 clusters. Timing, for block base ``B`` and precision ``p``
(``top = B + pmax`` is the flag word)::

    cycle      E0        E1        E2        E3, E4    k = 0 .. p-4    p-3, p-2   p - 1     p, p + 1
    raddr      -         -         top - p   R + 1     R + 1           -          top - p   R + 1
    waddr      top - 1   top       -         -         W (writes at k = 2 .. p+1, bit k - 2)

``raddr`` is combinational (it feeds the RAMs' registered address); the nodes send the bits of
an address's word ``READ_LATENCY`` = 3 cycles later (the RAM's address register, the register
on its output, the nodes' send registers), so the read counter restarts (``restart``) three
cycles before a pass's cycle 0: in ``E2`` at block entry, in cycle ``p - 1`` of the pass
before. The W counter is
loaded with bit 0's word (``top - p``) in cycle 0 (``first``) and counted on ``write``. The
clusters and the border nodes register ``waddr`` with the write data (``WRITE_STAGES``), so a
write reaches the RAM a cycle after the table shows it.
"""

from __future__ import annotations

from amaranth.hdl import Elaboratable, Module, Mux, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.params import HarmonicConfig

__all__ = ["Counters", "attach_counters", "WithCounters"]


class Counters(wiring.Component):
    """R and W address counters.

    Parameters
    ----------
    config : HarmonicConfig

    Members
    -------
    base, precision : In
        Block base word and precision of the pass.
    restart, first, write, enter, load_sat : In(1)
        The controller's strobes (``hdl.links.ControlBus``).
    raddr : Out(address_width)
        Port A address.
    waddr : Out(address_width)
        Port B address for the pass: W counter while writing, the Sat word in ``E0``, the
        flag word in ``E1``.
    """

    def __init__(self, config: HarmonicConfig):
        if not isinstance(config, HarmonicConfig):
            raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
        self.config = config
        aw = config.address_width
        super().__init__({
            "base": In(aw),
            "precision": In(config.precision_width),
            "restart": In(1),
            "first": In(1),
            "write": In(1),
            "enter": In(1),
            "load_sat": In(1),
            "raddr": Out(aw),
            "waddr": Out(aw),
        })

    def elaborate(self, platform):
        m = Module()
        aw = self.config.address_width
        top = Signal(aw)
        start = Signal(aw)
        m.d.comb += [
            top.eq(self.base + self.config.flag_address),
            start.eq(top - self.precision),
        ]
        r_cnt = Signal(aw)
        m.d.comb += self.raddr.eq(Mux(self.restart, start, r_cnt + 1))
        m.d.sync += r_cnt.eq(self.raddr)
        w_cnt = Signal(aw)
        with m.If(self.first):
            # Bit 0's word; the first write (bit 0) is two cycles later.
            m.d.sync += w_cnt.eq(start)
        with m.Elif(self.write):
            m.d.sync += w_cnt.eq(w_cnt + 1)
        with m.If(self.write):
            m.d.comb += self.waddr.eq(w_cnt)
        with m.Elif(self.enter):
            m.d.comb += self.waddr.eq(top - 1)
        with m.Else():
            m.d.comb += self.waddr.eq(top)
        return m


def attach_counters(m: Module, config: HarmonicConfig, bus, *, name: str = "counters"):
    """Add a :class:`Counters` to ``m`` that drives ``bus.raddr`` and ``bus.waddr`` from the
    other members of the control bus ``bus`` (driven by the caller)."""
    counters = Counters(config)
    m.submodules[name] = counters
    m.d.comb += [
        counters.base.eq(bus.base),
        counters.precision.eq(bus.precision),
        counters.restart.eq(bus.restart),
        counters.first.eq(bus.node.first),
        counters.write.eq(bus.node.write),
        counters.enter.eq(bus.enter),
        counters.load_sat.eq(bus.node.load_sat),
        bus.raddr.eq(counters.raddr),
        bus.waddr.eq(counters.waddr),
    ]
    return counters


class WithCounters(Elaboratable):
    """A unit that takes a control bus (a cluster, the border nodes) together with the
    counters that drive its addresses, for simulating or synthesising it on its own.

    Parameters
    ----------
    unit : Elaboratable
        Has a ``ctrl`` port (``In(ControlBus)``); the test bench drives everything on it but
        ``raddr`` and ``waddr``.
    config : HarmonicConfig
    """

    def __init__(self, unit, config: HarmonicConfig):
        self.unit = unit
        self.config = config

    def elaborate(self, platform):
        m = Module()
        m.submodules.unit = self.unit
        attach_counters(m, self.config, self.unit.ctrl)
        return m
