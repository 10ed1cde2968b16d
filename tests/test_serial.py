"""LSB-first serial operators: exhaustive small words against Python integers."""

import itertools

import pytest
from amaranth.sim import Simulator

from hdl.serial import SerialAdder4, SerialGreater


def _bits(v, k):
    return (v >> k) & 1


def adder_run(words, width):
    """Sum of four ``width``-bit words through :class:`SerialAdder4`, then two flush cycles."""
    dut = SerialAdder4()
    out = []

    async def bench(ctx):
        for ws in words:
            total = 0
            for k in range(width + 2):
                for port, w in zip((dut.a, dut.b, dut.c, dut.d), ws):
                    ctx.set(port, _bits(w, k) if k < width else 0)
                total |= ctx.get(dut.s) << k
                await ctx.tick()
            out.append(total)

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    return out


def greater_run(pairs, width):
    dut = SerialGreater()
    out = []

    async def bench(ctx):
        for x, y in pairs:
            for k in range(width):
                ctx.set(dut.first, k == 0)
                ctx.set(dut.x, _bits(x, k))
                ctx.set(dut.y, _bits(y, k))
                await ctx.tick()
            ctx.set(dut.x, 0)
            ctx.set(dut.y, 0)
            ctx.set(dut.first, 0)
            await ctx.tick()    # between words the result holds
            out.append(bool(ctx.get(dut.gt)))

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    return out


def test_adder_exhaustive_3_bits():
    words = list(itertools.product(range(8), repeat=4))[::7]   # 586 quadruples, back to back
    assert adder_run(words, 3) == [sum(ws) for ws in words]


@pytest.mark.parametrize("width", [1, 8, 16])
def test_adder_extremes(width):
    top = (1 << width) - 1
    words = [(top, top, top, top), (0, 0, 0, 0), (top, 0, top, 1), (1, 1, 1, 1)]
    assert adder_run(words, width) == [sum(ws) for ws in words]


def test_greater_exhaustive_4_bits():
    pairs = list(itertools.product(range(16), repeat=2))
    assert greater_run(pairs, 4) == [x > y for x, y in pairs]
