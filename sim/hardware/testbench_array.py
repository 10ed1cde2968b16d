"""cocotb tests of the one-block array (Verilog of :class:`hdl.array.Array`).

Run by ``tests/test_cocotb_array.py`` through ``cocotb_tools.runner``. The parameters come
from the JSON file named by ``$HARMONIC_BENCH`` (written into the build directory):
``config`` (``HarmonicConfig`` fields), ``precision``, ``free`` (rows of 0/1) and ``goals``
(list of ``[x, y]``), ``per_iteration`` (check the RAM after every iteration through the
hierarchy, in addition to the host read-back at the end).

The testbench only awaits events (``iter_end``, ``done``) between the loads and the
read-back, so the simulator runs free during the iterations.
"""

from __future__ import annotations

import json
import os

import cocotb
import numpy as np
from cocotb.clock import Clock
from cocotb.triggers import ClockCycles, FallingEdge, ReadOnly, RisingEdge

from hdl.params import HarmonicConfig
from sim.golden import block_iteration


def _params():
    with open(os.environ["HARMONIC_BENCH"]) as f:
        d = json.load(f)
    cfg = d["config"]
    config = HarmonicConfig(array=tuple(cfg["array"]), cluster=tuple(cfg["cluster"]),
                            blocks=(1, 1), pmax=cfg["pmax"], schedule=(cfg["pmax"],),
                            iters=cfg["iters"])
    free = np.array(d["free"], dtype=bool)
    sat = np.zeros(free.shape, dtype=bool)
    for x, y in d["goals"]:
        sat[y, x] = True
    return config, d["precision"], ~free | sat, sat, bool(d.get("per_iteration", True))


def _golden(config, const, sat, p):
    """Values/changed/stuck of every iteration and the counters, as the controller runs."""
    v = np.zeros(const.shape, dtype=object)
    v[sat] = (1 << p) - 1
    out = {"values": [], "changed": [], "stuck": []}
    sweeps = 0
    while True:
        sweeps += 1
        first = None
        for _ in range(config.iters):
            v, ch, st = block_iteration(v, const, sat, p)
            out["values"].append(v)
            out["changed"].append(ch)
            out["stuck"].append(st)
            first = ch if first is None else first
            if not ch:
                break
        if not first:
            break
    n = len(out["values"])
    out["counters"] = (n, sweeps, sweeps * (config.SWEEP_END_CYCLES + config.BLOCK_ENTER_CYCLES)
                       + n * config.iteration_cycles(p))
    return out, v


def _words(config, values, const, p):
    cr, cc = config.cluster
    gr, gc = config.cluster_grid
    for i in range(gr):
        for j in range(gc):
            block = list(values[i * cr:(i + 1) * cr, j * cc:(j + 1) * cc].flat)
            flags = const[i * cr:(i + 1) * cr, j * cc:(j + 1) * cc].flat
            for k in range(p):
                yield i * gc + j, config.value_address(p, k), sum(
                    ((int(x) >> k) & 1) << b for b, x in enumerate(block))
            yield i * gc + j, config.flag_address, sum(int(f) << b for b, f in enumerate(flags))


def _unpack(config, word_of, p):
    cr, cc = config.cluster
    gr, gc = config.cluster_grid
    v = np.zeros(config.array, dtype=object)
    for i in range(gr):
        for j in range(gc):
            words = [word_of(i, j, config.value_address(p, k)) for k in range(p)]
            for r in range(cr):
                for c in range(cc):
                    b = r * cc + c
                    v[i * cr + r, j * cc + c] = sum(((w >> b) & 1) << k
                                                    for k, w in enumerate(words))
    return v


@cocotb.test()
async def converge_matches_golden(dut):
    """Load a map, run to convergence, compare every iteration and the final state."""
    config, p, const, sat, per_iteration = _params()
    ref, final = _golden(config, const, sat, p)
    cocotb.start_soon(Clock(dut.clk, 10, unit="ns").start())
    dut.start.value = 0
    dut.host__we.value = 0
    dut.rst.value = 1
    await ClockCycles(dut.clk, 2)
    dut.rst.value = 0

    start = np.zeros(const.shape, dtype=object)
    start[sat] = (1 << p) - 1
    for idx, addr, word in _words(config, start, const, p):
        await FallingEdge(dut.clk)
        dut.host__cluster.value = idx
        dut.host__addr.value = addr
        dut.host__wdata.value = word
        dut.host__we.value = 1
    await FallingEdge(dut.clk)
    dut.host__we.value = 0
    dut.precision.value = p
    dut.start.value = 1
    await FallingEdge(dut.clk)
    dut.start.value = 0

    gr, gc = config.cluster_grid
    rams = [[getattr(dut.datapath, f"cluster_{i}_{j}").ram for j in range(gc)]
            for i in range(gr)]
    n = 0
    while True:
        await RisingEdge(dut.iter_end)   # registered: the cycle after the decision
        await ReadOnly()
        assert n < len(ref["values"]), f"more iterations than the golden model ({n + 1})"
        assert bool(dut.changed.value) == ref["changed"][n], f"changed flag, iteration {n}"
        if per_iteration:
            got = _unpack(config, lambda i, j, a: int(rams[i][j][a].value), p)
            assert np.array_equal(got, ref["values"][n]), f"values after iteration {n}"
        n += 1
        if dut.done.value:
            break
    assert n == len(ref["values"])
    counters = (int(dut.iterations.value), int(dut.sweeps.value), int(dut.cycles.value))
    assert counters == ref["counters"]
    assert bool(dut.stuck_any.value) == bool(ref["stuck"][-1].any())

    # Host read-back of every value word and of the stuck flags.
    await FallingEdge(dut.clk)
    got = {}
    for i in range(gr):
        for j in range(gc):
            for k in range(p):
                a = config.value_address(p, k)
                dut.host__cluster.value = i * gc + j
                dut.host__addr.value = a
                await FallingEdge(dut.clk)
                got[i, j, a] = int(dut.host__rdata.value)
    assert np.array_equal(_unpack(config, lambda i, j, a: got[i, j, a], p), final)
    cr, cc = config.cluster
    stuck = np.zeros(config.array, dtype=bool)
    for i in range(gr):
        for j in range(gc):
            dut.host__cluster.value = i * gc + j
            await FallingEdge(dut.clk)
            w = int(dut.host__stuck.value)
            for r in range(cr):
                for c in range(cc):
                    stuck[i * cr + r, j * cc + c] = (w >> (r * cc + c)) & 1
    assert np.array_equal(stuck, ref["stuck"][-1])
    dut._log.info("p=%d: %d iterations, %d sweeps, %d cycles, bit-exact", p, *counters)
