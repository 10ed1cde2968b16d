"""Border nodes on their own: edge values written for the neighbouring block, streamed back."""

import pytest
from amaranth.sim import Simulator

from hdl.border import Border
from hdl.counters import WithCounters
from hdl.params import HarmonicConfig

CONFIG = HarmonicConfig(array=(6, 12), cluster=(3, 6), blocks=(2, 3), pmax=16,
                        schedule=(8, 16), iters=2)


async def _pass(ctx, dut, config, block, precision, drive=None, clear=False, write=True):
    """Enter ``block`` and run one pass; return the border bits seen at cycles 0..p-1."""
    bi, bj = divmod(block, config.blocks[1])
    ctx.set(dut.block_row, bi)
    ctx.set(dut.block_col, bj)
    ctx.set(dut.ctrl.base, block * config.words_per_block)
    ctx.set(dut.ctrl.precision, config.pmax if clear else precision)
    ctx.set(dut.clear, clear)
    ctx.set(dut.write_en, write)
    ctx.set(dut.ctrl.restart, 1)             # E1: first read address (READ_LATENCY = 3)
    await ctx.tick()
    ctx.set(dut.ctrl.restart, 0)
    await ctx.tick()
    p = config.pmax if clear else precision
    ctx.set(dut.ctrl.node.bit, not clear)    # `bit` leads the bits by a cycle
    await ctx.tick()
    seen = {s: [] for s in ("north", "south", "west", "east")}
    for k in range(p + 2):
        ctx.set(dut.ctrl.node.first, k == 0)
        ctx.set(dut.ctrl.node.bit, k + 1 < p and not clear)
        ctx.set(dut.ctrl.node.write, k >= 2)
        ctx.set(dut.ctrl.restart, k == p + 2 - config.READ_LATENCY)
        if drive is not None and k >= 2:
            for side, bits in drive(k - 2).items():
                ctx.set(getattr(dut, side), bits)
        if k < p:
            for s in seen:
                seen[s].append(ctx.get(getattr(dut, s)))
        await ctx.tick()
    return seen


def _value(stream, i):
    return sum(((w >> i) & 1) << n for n, w in enumerate(stream))


def test_edges_go_to_the_opposite_border_of_the_neighbouring_block():
    config = CONFIG
    dut = Border(config)
    p = 8
    south_row = [(7 * x + 3) % 256 for x in range(config.cols)]   # block (0,1)'s last row
    east_col = [(11 * y + 5) % 256 for y in range(config.rows)]    # its last column
    result = {}

    def drive(bit):
        return {"from_south": sum(((v >> bit) & 1) << x for x, v in enumerate(south_row)),
                "from_east": sum(((v >> bit) & 1) << y for y, v in enumerate(east_col))}

    async def bench(ctx):
        for b in range(config.n_blocks):                # clear pass
            await _pass(ctx, dut, config, b, p, clear=True)
        await _pass(ctx, dut, config, 1, p, drive=drive)  # compute block (0, 1)
        result["below"] = await _pass(ctx, dut, config, 4, p, write=False)   # block (1, 1)
        result["right"] = await _pass(ctx, dut, config, 2, p, write=False)   # block (0, 2)
        result["other"] = await _pass(ctx, dut, config, 0, p, write=False)   # block (0, 0)

    sim = Simulator(WithCounters(dut, config))
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    below, right, other = result["below"], result["right"], result["other"]
    assert [_value(below["north"], x) for x in range(config.cols)] == south_row
    assert [_value(right["west"], y) for y in range(config.rows)] == east_col
    # Nothing else was written: the other slots still read 0 (obstacle).
    for seen in (below, right, other):
        for side in ("south", "east"):
            assert all(w == 0 for w in seen[side])
    assert all(w == 0 for w in right["north"]) and all(w == 0 for w in other["north"])
    assert dut.n_rams == 4


def test_no_slot_beyond_the_environment_is_written():
    config = HarmonicConfig(array=(6, 12), cluster=(3, 6), blocks=(1, 2), pmax=16,
                            schedule=(8,), iters=1)
    dut = Border(config)
    ones = {"from_north": (1 << 12) - 1, "from_south": (1 << 12) - 1,
            "from_west": (1 << 6) - 1, "from_east": (1 << 6) - 1}
    result = {}

    async def bench(ctx):
        for b in range(config.n_blocks):
            await _pass(ctx, dut, config, b, 8, clear=True)
        await _pass(ctx, dut, config, 0, 8, drive=lambda bit: ones)
        result["b0"] = await _pass(ctx, dut, config, 0, 8, write=False)
        result["b1"] = await _pass(ctx, dut, config, 1, 8, write=False)

    sim = Simulator(WithCounters(dut, config))
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    b0, b1 = result["b0"], result["b1"]
    assert all(w == 0 for side in ("north", "south", "west", "east") for w in b0[side])
    assert all(w == (1 << 6) - 1 for w in b1["west"])        # block 0's east column
    assert all(w == 0 for side in ("north", "south", "east") for w in b1[side])


def test_border_checks_its_config():
    with pytest.raises(TypeError, match="HarmonicConfig"):
        Border((6, 12))
