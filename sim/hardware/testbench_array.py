"""cocotb tests of the one-block array (Verilog of :class:`hdl.array.Array`).

Run by ``tests/test_cocotb_array.py`` through ``cocotb_tools.runner``. The parameters come
from the JSON file named by ``$HARMONIC_BENCH`` (written into the build directory):
``config`` (``HarmonicConfig`` fields; one block, a one-level ``schedule``), ``free`` (rows of
0/1) and ``goals`` (list of ``[x, y]``), ``per_iteration`` (check the RAM after every
iteration through the hierarchy, in addition to the host read-back at the end).

The expected iterations are :func:`sim.golden.block_run`'s, the counters and the final status
:class:`sim.golden.GoldenModel`'s. The testbench only awaits events (``iter_end``, ``done``)
between the load and the read-back, so the simulator runs free during the iterations.
"""

from __future__ import annotations

import json
import os

import cocotb
import numpy as np
from cocotb.clock import Clock
from cocotb.triggers import ClockCycles, FallingEdge, First, ReadOnly, RisingEdge

from hdl.params import HarmonicConfig
from sim.golden import GoldenModel, Problem, block_run
from sim.hardware.codec import STATE_NAMES, block_flags, block_values, block_words


def _params():
    with open(os.environ["HARMONIC_BENCH"]) as f:
        d = json.load(f)
    cfg = d["config"]
    config = HarmonicConfig(array=tuple(cfg["array"]), cluster=tuple(cfg["cluster"]),
                            blocks=(1, 1), pmax=cfg["pmax"], schedule=tuple(cfg["schedule"]),
                            iters=cfg["iters"])
    free = np.array(d["free"], dtype=bool)
    goals = [tuple(g) for g in d["goals"]]
    sat = np.zeros(free.shape, dtype=bool)
    for x, y in goals:
        sat[y, x] = True
    return config, ~free | sat, sat, goals, bool(d.get("per_iteration", True))


@cocotb.test()
async def converge_matches_golden(dut):
    """Load a map, run to the end, compare every iteration and the final state."""
    config, const, sat, goals, per_iteration = _params()
    p = config.schedule[0]
    its = block_run(const, sat, p, config.iters)
    # The map's free cells stay free even where no goal reaches them (no `prepare`).
    ref = GoldenModel(config, Problem(const, sat, const.shape, np.zeros_like(const),
                                      goals)).run()
    base = config.block_base(0)
    Clock(dut.clk, 10, unit="ns", impl="gpi").start()   # in C: no Python per edge
    dut.start.value = 0
    dut.host__we.value = 0
    dut.rst.value = 1
    await ClockCycles(dut.clk, 2)
    dut.rst.value = 0

    # The map's flag and Sat words; the clear pass writes the value words.
    for k, words in block_words(config, None, const, p, sat=sat).items():
        for offset, word in words.items():
            await FallingEdge(dut.clk)
            dut.host__cluster.value = k
            dut.host__addr.value = base + offset
            dut.host__wdata.value = word
            dut.host__we.value = 1
    await FallingEdge(dut.clk)
    dut.host__we.value = 0
    dut.start.value = 1
    await FallingEdge(dut.clk)
    dut.start.value = 0

    gr, gc = config.cluster_grid
    rams = [getattr(dut.datapath, f"cluster_{i}_{j}").ram for i in range(gr) for j in range(gc)]
    n = 0
    while True:
        # iter_end is registered: its rising edge is the cycle after the decision. The run
        # ends (done) one cycle after the last one.
        await First(RisingEdge(dut.iter_end), RisingEdge(dut.done))
        await ReadOnly()
        if dut.done.value:
            break
        assert n < len(its), f"more iterations than the golden model ({n + 1})"
        values, changed, _ = its[n]
        assert bool(dut.changed.value) == changed, f"changed flag, iteration {n}"
        if per_iteration:
            got = block_values(config, lambda k, a: int(rams[k][base + a].value), p)
            assert np.array_equal(got, values), f"values after iteration {n}"
        n += 1
    assert n == len(its)
    counters = (int(dut.block_iterations.value), int(dut.sweeps.value), int(dut.cycles.value))
    assert counters == (ref.block_iterations, ref.sweeps, ref.cycles)
    assert STATE_NAMES[int(dut.status.value)] == ref.status
    assert bool(dut.stuck_any.value) == bool(its[-1][2].any())

    # Host read-back of every value word and of the stuck flags.
    await FallingEdge(dut.clk)
    got = {}
    for k in range(config.n_clusters):
        for b in range(p):
            a = base + config.value_address(p, b)
            dut.host__cluster.value = k
            dut.host__addr.value = a
            for _ in range(config.ARRAY_PORT_LATENCY):
                await FallingEdge(dut.clk)
            got[k, a] = int(dut.host__rdata.value)
    assert np.array_equal(block_values(config, lambda k, a: got[k, base + a], p), ref.ints())
    stuck = {}
    for k in range(config.n_clusters):
        dut.host__cluster.value = k
        await FallingEdge(dut.clk)
        stuck[k] = int(dut.host__stuck.value)
    assert np.array_equal(block_flags(config, stuck.__getitem__), its[-1][2])
    dut._log.info("p=%d: %d iterations, %d sweeps, %d cycles, %s, bit-exact", p, *counters,
                  ref.status)
