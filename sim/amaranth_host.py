"""Host-bus driver for Amaranth async testbenches (the twin of :class:`sim.bench_top.HostDriver`).

Used by the tests of the whole design in Amaranth's simulator: the same bus transactions as
the cocotb bench, through ``ctx.set``/``ctx.get`` and ``await ctx.tick()``.
"""

from __future__ import annotations

from hdl.control import EVENT_CODES
from hdl.host import REGISTERS
from sim.host_ops import load_items, unpack_values, value_addresses

__all__ = ["AmaranthHost", "load_items", "unpack_values", "value_addresses"]


class AmaranthHost:
    """Bus transactions in an Amaranth async testbench."""

    def __init__(self, ctx, bus):
        self.ctx = ctx
        self.bus = bus

    async def write_many(self, items) -> None:
        ctx, bus = self.ctx, self.bus
        for addr, data in items:
            ctx.set(bus.addr, addr)
            ctx.set(bus.wdata, data & 0xFFFFFFFF)
            ctx.set(bus.we, 1)
            await ctx.tick()
        ctx.set(bus.we, 0)

    async def write(self, addr: int, data: int) -> None:
        await self.write_many([(addr, data)])

    async def read_many(self, addrs) -> list[int]:
        ctx, bus = self.ctx, self.bus
        addrs = list(addrs)
        out = []
        for i in range(len(addrs) + 2):
            if i >= 2:
                assert ctx.get(bus.rvalid)
                out.append(ctx.get(bus.rdata))
            if i < len(addrs):
                ctx.set(bus.addr, addrs[i])
                ctx.set(bus.re, 1)
            else:
                ctx.set(bus.re, 0)
            await ctx.tick()
        return out

    async def read(self, addr: int) -> int:
        return (await self.read_many([addr]))[0]

    async def event(self, kind: str, x: int, y: int) -> None:
        await self.write(REGISTERS["EVENT"], x | y << 16 | EVENT_CODES[kind] << 30)

    async def wait_done(self, poll: int = 64) -> int:
        """Poll STATUS until the run is complete or incomplete; returns STATUS."""
        while True:
            status = await self.read(REGISTERS["STATUS"])
            if status & 3 in (2, 3):
                return status
            await self.ctx.tick().repeat(poll)
