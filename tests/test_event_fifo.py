"""hdl.event_fifo: cycle for cycle the same as Amaranth's SyncFIFO, flags from registers."""

import numpy as np
import pytest
from amaranth.hdl import Module
from amaranth.lib import fifo
from amaranth.sim import Simulator

from hdl.event_fifo import EventFIFO


@pytest.mark.parametrize("depth", [2, 3, 16])
def test_same_as_syncfifo_under_random_traffic(depth):
    width = 7
    ours, ref = EventFIFO(width=width, depth=depth), fifo.SyncFIFO(width=width, depth=depth)
    m = Module()
    m.submodules.ours, m.submodules.ref = ours, ref
    rng = np.random.default_rng(depth)
    seen = {"cycles": 0, "full": 0, "empty": 0}

    async def bench(ctx):
        for cycle in range(3000):
            # Phases of mostly writes and mostly reads, so the FIFO fills and empties.
            bias = 0.8 if (cycle // 200) % 2 == 0 else 0.2
            w_en, r_en = int(rng.random() < bias), int(rng.random() < 1 - bias)
            data = int(rng.integers(0, 1 << width))
            for dut in (ours, ref):
                ctx.set(dut.w_en, w_en)
                ctx.set(dut.r_en, r_en)
                ctx.set(dut.w_data, data)
            assert ctx.get(ours.r_rdy) == ctx.get(ref.r_rdy), cycle
            assert ctx.get(ours.w_rdy) == ctx.get(ref.w_rdy), cycle
            assert ctx.get(ours.level) == ctx.get(ref.level), cycle
            if ctx.get(ref.r_rdy):
                assert ctx.get(ours.r_data) == ctx.get(ref.r_data), cycle
            seen["full"] += ctx.get(ref.level) == depth
            seen["empty"] += ctx.get(ref.level) == 0
            seen["cycles"] += 1
            await ctx.tick()

    sim = Simulator(m)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    assert seen["cycles"] == 3000 and seen["full"] > 0 and seen["empty"] > 0


def test_constructor_checks():
    with pytest.raises(ValueError, match="depth must be an integer of at least 2"):
        EventFIFO(width=4, depth=1)
    with pytest.raises(ValueError, match="width must be a positive integer"):
        EventFIFO(width=0, depth=4)
