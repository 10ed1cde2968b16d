"""One 3x6 cluster driven by a Python sequencer: host load, block entry, iterations, edges.

The cluster's north neighbours are driven through ``north.rx`` with a fixed row of values,
the other sides are open (0 = obstacle); the reference is a 4-neighbour sum in Python ints.
The stuck flags are the node's "all four neighbours equal" flag (``hdl/node.py``), which is
the paper's stuck test for every node that did not change (asserted here too).
"""

import numpy as np
import pytest
from amaranth.sim import Simulator

from hdl.cluster import Cluster
from hdl.counters import WithCounters
from hdl.params import HOST_PORT_LATENCY, HarmonicConfig

ROWS, COLS = 3, 6


def reference(values, const, sat, north_row, p):
    pad = np.zeros((ROWS + 2, COLS + 2), dtype=object)
    pad[1:-1, 1:-1] = values
    pad[0, 1:-1] = north_row
    new = np.empty_like(values)
    stuck = np.zeros(values.shape, dtype=bool)
    equal = np.zeros(values.shape, dtype=bool)
    for r in range(ROWS):
        for c in range(COLS):
            nb = [pad[r, c + 1], pad[r + 2, c + 1], pad[r + 1, c], pad[r + 1, c + 2]]
            new[r, c] = ((1 << p) - 1 if sat[r, c] else 0) if const[r, c] else sum(nb) >> 2
            stuck[r, c] = not const[r, c] and not any(x > values[r, c] for x in nb)
            equal[r, c] = not const[r, c] and all(x == values[r, c] for x in nb)
    unchanged = new == values
    assert np.array_equal(equal[unchanged], stuck[unchanged])
    return new, equal


def word(bits):
    return sum(int(b) << i for i, b in enumerate(bits))


def cluster_run(config, base, p, values, const, north_row, iterations):
    dut = Cluster(config)
    rec = {"values": [], "stuck": [], "changed": [], "south": []}
    top = base + config.flag_address

    async def bench(ctx):
        # Host writes: value bits (MSB-aligned at precision p) and the flag word.
        ctx.set(dut.host.we, 1)
        for k in range(p):
            ctx.set(dut.host.addr, base + config.value_address(p, k))
            ctx.set(dut.host.wdata, word(((int(v) >> k) & 1) for v in values.flat))
            await ctx.tick()
        ctx.set(dut.host.addr, top)
        ctx.set(dut.host.wdata, word(const.flat))
        await ctx.tick()
        ctx.set(dut.host.we, 0)
        # Host read-back of the flag word (HOST_PORT_LATENCY cycles).
        ctx.set(dut.host.addr, top)
        await ctx.tick().repeat(HOST_PORT_LATENCY)
        assert ctx.get(dut.host.rdata) == word(const.flat)

        ctx.set(dut.ctrl.base, base)
        ctx.set(dut.ctrl.precision, p)
        nc = dut.ctrl.node
        # Block entry (hdl/control.py): E0 the Sat word's address, E1 the flag word's, both
        # loaded HOST_PORT_LATENCY cycles later; the first read address READ_LATENCY = 3
        # cycles before cycle 0, and `bit` a cycle ahead of the nodes' bits.
        ctx.set(dut.ctrl.enter, 1)
        await ctx.tick()
        ctx.set(dut.ctrl.enter, 0)
        await ctx.tick()
        ctx.set(nc.load_sat, 1)
        ctx.set(dut.ctrl.restart, 1)
        await ctx.tick()
        ctx.set(dut.ctrl.restart, 0)
        ctx.set(nc.load_sat, 0)
        ctx.set(nc.load_flag, 1)
        await ctx.tick()
        ctx.set(nc.load_flag, 0)
        ctx.set(nc.bit, 1)
        await ctx.tick()
        for it in range(iterations):
            south = []
            for k in range(p + 2):
                ctx.set(nc.bit, k + 1 < p or k == p + 1 and it + 1 < iterations)
                ctx.set(nc.first, k == 0)
                ctx.set(nc.write, k >= 2)
                ctx.set(nc.latch, k == 0 and it > 0)
                ctx.set(dut.ctrl.restart, k == p + 2 - config.READ_LATENCY)
                ctx.set(dut.north.rx, word(((int(v) >> k) & 1) if k < p else 0
                                            for v in north_row))
                if k == 0 and it > 0:
                    rec["changed"].append(ctx.get(dut.changed))
                south.append(ctx.get(dut.south.tx))
                await ctx.tick()
            rec["south"].append(south)
            if it > 0:
                rec["stuck"].append(ctx.get(dut.stuck_map))
        for name in ("bit", "first", "write"):
            ctx.set(getattr(nc, name), 0)
        ctx.set(dut.ctrl.restart, 0)
        ctx.set(nc.latch, 1)
        rec["changed"].append(ctx.get(dut.changed))
        await ctx.tick()
        ctx.set(nc.latch, 0)
        rec["stuck"].append(ctx.get(dut.stuck_map))
        rec["stuck_or"] = ctx.get(dut.stuck)
        # Final values through the host port.
        words = []
        for k in range(p):
            ctx.set(dut.host.addr, base + config.value_address(p, k))
            await ctx.tick().repeat(HOST_PORT_LATENCY)
            words.append(ctx.get(dut.host.rdata))
        rec["final"] = np.array([sum(((w >> i) & 1) << k for k, w in enumerate(words))
                                 for i in range(ROWS * COLS)], dtype=object).reshape(ROWS, COLS)

    sim = Simulator(WithCounters(dut, config))
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    return rec


@pytest.mark.parametrize("pmax,block,p", [(16, 0, 8), (16, 3, 16), (63, 2, 12), (255, 3, 40)],
                         ids=["pmax16-b0-p8", "pmax16-b3-p16", "pmax63-b2-p12", "pmax255-b3-p40"])
def test_cluster_iterations(pmax, block, p):
    config = HarmonicConfig(array=(ROWS, COLS), blocks=(1, 4), pmax=pmax, schedule=(pmax,))
    rng = np.random.default_rng(p)
    const = rng.random((ROWS, COLS)) < 0.3
    sat = const & (rng.random((ROWS, COLS)) < 0.5)
    values = np.array([[int(rng.integers(0, 1 << min(p, 62))) for _ in range(COLS)]
                       for _ in range(ROWS)], dtype=object)
    values[const] = 0
    values[sat] = (1 << p) - 1
    # A plateau: node (1, 2) and its four neighbours free at one value, so that the first
    # iteration has a stuck node that did not change.
    plus = ([1, 0, 2, 1, 1], [2, 2, 2, 1, 3])
    const[plus] = sat[plus] = False
    values[plus] = int(rng.integers(0, 1 << min(p, 62)))
    north_row = np.array([int(rng.integers(0, 1 << min(p, 62))) for _ in range(COLS)],
                         dtype=object)
    iterations = 3
    rec = cluster_run(config, config.block_base(block), p, values, const, north_row,
                      iterations)
    v = values
    for it in range(iterations):
        south = [word(((int(x) >> k) & 1) if k < p else 0 for x in v[-1]) for k in range(p + 2)]
        assert rec["south"][it] == south
        new, stuck = reference(v, const, sat, north_row, p)
        assert stuck[1, 2] or it > 0
        assert rec["stuck"][it] == word(stuck.flat)
        assert rec["changed"][it] == int(any(a != b for a, b in zip(new.flat, v.flat)))
        v = new
    assert np.array_equal(rec["final"], v)
    assert rec["stuck_or"] == int(rec["stuck"][-1] != 0)


def test_constructor_checks():
    with pytest.raises(TypeError, match="HarmonicConfig, not 'cfg'"):
        Cluster("cfg")
    big = HarmonicConfig(array=(4, 6), cluster=(4, 6), blocks=(1, 1), pmax=16, hardware=False)
    with pytest.raises(ValueError, match="cluster 4x6 has 24 nodes"):
        Cluster(big)
    deep = HarmonicConfig(array=(3, 6), blocks=(1, 1), pmax=2000, hardware=False)
    with pytest.raises(ValueError, match="pmax 2000 needs 2001 words"):
        Cluster(deep)
