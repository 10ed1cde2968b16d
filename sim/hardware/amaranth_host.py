"""The host bus in an Amaranth async testbench: a transport for :class:`HostSession`.

Used by the tests of the whole design in Amaranth's simulator: the same host procedures as
the cocotb testbench (:mod:`sim.hardware.host`), through ``ctx.set``/``ctx.get`` and
``await ctx.tick()``.
"""

from __future__ import annotations

from hdl.params import HarmonicConfig
from sim.hardware.host import HostSession

__all__ = ["AmaranthBus", "amaranth_session"]


class AmaranthBus:
    """Bus transactions on :class:`hdl.host.HostBus` in an Amaranth async testbench."""

    def __init__(self, ctx, bus, latency: int):
        self.ctx = ctx
        self.bus = bus
        #: Cycles from a read to its answer (``HarmonicConfig.HOST_READ_LATENCY``).
        self.latency = latency

    async def write_many(self, items) -> None:
        ctx, bus = self.ctx, self.bus
        for addr, data in items:
            ctx.set(bus.addr, addr)
            ctx.set(bus.wdata, data & 0xFFFFFFFF)
            ctx.set(bus.we, 1)
            await ctx.tick()
        ctx.set(bus.we, 0)

    async def read_many(self, addrs) -> list[int]:
        ctx, bus = self.ctx, self.bus
        addrs = list(addrs)
        out = []
        for i in range(len(addrs) + self.latency):
            if i >= self.latency:
                assert ctx.get(bus.rvalid)
                out.append(ctx.get(bus.rdata))
            if i < len(addrs):
                ctx.set(bus.addr, addrs[i])
                ctx.set(bus.re, 1)
            else:
                ctx.set(bus.re, 0)
            await ctx.tick()
        return out

    async def wait(self, cycles: int) -> None:
        if cycles > 0:
            await self.ctx.tick().repeat(cycles)


def amaranth_session(ctx, bus, config: HarmonicConfig) -> HostSession:
    """A :class:`HostSession` on the design's ``bus`` in testbench context ``ctx``."""
    return HostSession(AmaranthBus(ctx, bus, config.HOST_READ_LATENCY), config)
