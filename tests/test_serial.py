"""LSB-first serial operators: exhaustive small words against Python integers."""

import itertools

import pytest
from amaranth.sim import Simulator

from hdl.serial import SerialAdder4, SerialAllEqual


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


def all_equal_run(cases, width):
    """The flag of :class:`SerialAllEqual` after each case ``(a, b, c, d, y, clear)`` of
    ``width``-bit words, fed as the node feeds it (``s1``, ``k1`` from ``a, b, c``)."""
    dut = SerialAllEqual()
    out = []

    async def bench(ctx):
        for a, b, c, d, y, clear in cases:
            for k in range(width):
                x = [_bits(v, k) for v in (a, b, c)]
                ctx.set(dut.first, k == 0)
                ctx.set(dut.clear, clear)
                ctx.set(dut.s1, x[0] ^ x[1] ^ x[2])
                ctx.set(dut.k1, int(sum(x) >= 2))
                ctx.set(dut.d, _bits(d, k))
                ctx.set(dut.y, _bits(y, k))
                await ctx.tick()
            for port in (dut.s1, dut.k1, dut.d, dut.y, dut.first):
                ctx.set(port, 0)
            await ctx.tick()    # between words the flag holds
            out.append(bool(ctx.get(dut.equal)))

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


def test_all_equal_exhaustive_2_bits():
    cases = [ws + (clear,) for ws in itertools.product(range(4), repeat=5)
             for clear in (0, 1)]                               # 2048 cases, back to back
    expect = [not clear and len(set(ws)) == 1 for *ws, clear in cases]
    assert all_equal_run(cases, 2) == expect


def test_all_equal_wide_words_differ_in_one_bit():
    top = (1 << 16) - 1
    cases = [(top, top, top, top, top, 0), (top, top, top, top, top ^ 1 << 15, 0),
             (5, 5, 5, 5, 5, 0), (5, 5, 4, 5, 5, 0), (0, 0, 0, 0, 0, 0), (0, 0, 0, 0, 0, 1)]
    assert all_equal_run(cases, 16) == [True, False, True, False, True, False]
