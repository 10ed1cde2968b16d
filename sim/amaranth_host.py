"""Host-bus driver for Amaranth async testbenches (the twin of :class:`sim.bench_top.HostDriver`).

Used by the tests of the whole design in Amaranth's simulator: the same bus transactions as
the cocotb bench, through ``ctx.set``/``ctx.get`` and ``await ctx.tick()``.
"""

from __future__ import annotations

from hdl.control import EVENT_CODES
from hdl.host import REGISTERS, ram_address
from hdl.params import HarmonicConfig

__all__ = ["AmaranthHost", "load_items", "value_addresses"]


def load_items(config: HarmonicConfig, const, sat):
    """(address, data) writes loading a map: flag and Sat words of every cluster and block."""
    (R, C), (cr, cc), (gr, gc) = config.array, config.cluster, config.cluster_grid
    items = []
    for b in range(config.n_blocks):
        bi, bj = divmod(b, config.blocks[1])
        base = config.block_base(b)
        for i in range(gr):
            for j in range(gc):
                flag = satw = 0
                for r in range(cr):
                    for q in range(cc):
                        y, x = bi * R + i * cr + r, bj * C + j * cc + q
                        flag |= int(const[y][x]) << (r * cc + q)
                        satw |= int(sat[y][x]) << (r * cc + q)
                k = i * gc + j
                items.append((ram_address(config, k, base + config.flag_address), flag))
                items.append((ram_address(config, k, base + config.sat_address), satw))
    return items


def value_addresses(config: HarmonicConfig, precision: int):
    """For every (block, cluster): the bus addresses of its value words and flag word."""
    offsets = [config.value_address(precision, k) for k in range(precision)]
    out = []
    for b in range(config.n_blocks):
        base = config.block_base(b)
        for k in range(config.n_clusters):
            out.append((b, k, [ram_address(config, k, base + a)
                               for a in offsets + [config.flag_address]]))
    return out


def unpack_values(config: HarmonicConfig, words_by_cluster, env_shape):
    """Values and flags of the environment from the words read per (block, cluster)."""
    import numpy as np
    (R, C), (cr, cc), (gr, gc) = config.array, config.cluster, config.cluster_grid
    values = np.zeros(env_shape, dtype=object)
    flags = np.zeros(env_shape, dtype=bool)
    for (b, k), words in words_by_cluster.items():
        bi, bj = divmod(b, config.blocks[1])
        i, j = divmod(k, gc)
        for r in range(cr):
            for q in range(cc):
                bit = r * cc + q
                v = 0
                for n, w in enumerate(words[:-1]):
                    v |= ((w >> bit) & 1) << n
                y, x = bi * R + i * cr + r, bj * C + j * cc + q
                values[y, x] = v
                flags[y, x] = bool((words[-1] >> bit) & 1)
    return values, flags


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
