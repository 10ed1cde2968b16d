"""One-block array (2x2 clusters = 6x12 nodes) against the golden model, every iteration.

Pattern: ``rtl_run(config, case)`` and ``golden_run(config, case)`` return the same record
(values after every iteration, changed flag and stuck map of every iteration, counters); the
test is one ``assert`` per field with ``np.array_equal``.
"""

import numpy as np
import pytest
from amaranth.sim import Simulator

from hdl.array import Array, ArrayDatapath, BlockController
from hdl.params import HarmonicConfig
from sim.maps import generators
from sim.golden import block_iteration

ARRAY = (6, 12)


def config_for(pmax=128, iters=6):
    return HarmonicConfig(array=ARRAY, cluster=(3, 6), blocks=(1, 1), pmax=pmax,
                          schedule=(pmax,), iters=iters)


# -- maps (6x12 windows) ----------------------------------------------------------------------
def _with_goal(free, goal):
    free = np.array(free, dtype=bool)
    x, y = goal
    free[y, x] = True
    return free, [goal]


def _centre_free(free):
    ys, xs = np.nonzero(free)
    i = len(xs) // 2
    return int(xs[i]), int(ys[i])


def make_case(name):
    """``(free, goals)`` of a named 6x12 map."""
    if name == "room":
        return _with_goal(generators.empty_room(*ARRAY).free, (6, 3))
    if name == "maze":
        free = generators.perfect_maze(3, 6, seed=1).free[:6, :12]
        return _with_goal(free, _centre_free(free))
    if name == "random":
        free = generators.random_obstacles(*ARRAY, 0.25, seed=3).free
        return _with_goal(free, _centre_free(free))
    if name == "rooms":
        free = generators.rooms(*ARRAY, 3, seed=2).free[:6, :12]
        return _with_goal(free, (1, 1))
    if name == "corner":
        free = generators.random_obstacles(*ARRAY, 0.2, seed=5).free
        return _with_goal(free, (0, 0))
    if name == "edge":
        free = generators.random_obstacles(*ARRAY, 0.3, seed=7).free
        return _with_goal(free, (11, 2))
    raise KeyError(name)


def const_sat(free, goals):
    sat = np.zeros(free.shape, dtype=bool)
    for x, y in goals:
        sat[y, x] = True
    return ~free | sat, sat


def initial_values(const, sat, p):
    v = np.zeros(const.shape, dtype=object)
    v[sat] = (1 << p) - 1
    return v


# -- RAM image of a block ---------------------------------------------------------------------
def ram_words(config, values, const, p, block=0):
    """``{cluster index: {address: word}}`` that loads ``values`` (p bits) and the flags."""
    cr, cc = config.cluster
    gr, gc = config.cluster_grid
    base = config.block_base(block)
    out = {}
    for i in range(gr):
        for j in range(gc):
            words = {}
            for k in range(p):
                w = 0
                for r in range(cr):
                    for c in range(cc):
                        w |= ((int(values[i * cr + r, j * cc + c]) >> k) & 1) << (r * cc + c)
                words[base + config.value_address(p, k)] = w
            w = 0
            for r in range(cr):
                for c in range(cc):
                    w |= int(const[i * cr + r, j * cc + c]) << (r * cc + c)
            words[base + config.flag_address] = w
            out[i * gc + j] = words
    return out


def values_from_words(config, read, p, block=0):
    """Block values (object array) from ``read(cluster_index, address) -> word``."""
    cr, cc = config.cluster
    gr, gc = config.cluster_grid
    base = config.block_base(block)
    v = np.zeros(config.array, dtype=object)
    for i in range(gr):
        for j in range(gc):
            words = [read(i * gc + j, base + config.value_address(p, k)) for k in range(p)]
            for r in range(cr):
                for c in range(cc):
                    b = r * cc + c
                    v[i * cr + r, j * cc + c] = sum(((w >> b) & 1) << k
                                                    for k, w in enumerate(words))
    return v


# -- golden and RTL runs ----------------------------------------------------------------------
def golden_run(config, case, p):
    """What the controller must do: visits of up to I iterations until a stable first one."""
    free, goals = case
    const, sat = const_sat(free, goals)
    v = initial_values(const, sat, p)
    values, changed, stuck = [], [], []
    sweeps = 0
    while True:
        sweeps += 1
        first = None
        for it in range(config.iters):
            v, ch, st = block_iteration(v, const, sat, p)
            values.append(v)
            changed.append(ch)
            stuck.append(st)
            first = ch if first is None else first
            if not ch:
                break
        if not first:
            break
    n = len(values)
    cycles = (sweeps * (config.SWEEP_END_CYCLES + config.BLOCK_ENTER_CYCLES)
              + n * config.iteration_cycles(p))
    return {"values": np.array(values), "changed": np.array(changed),
            "stuck": np.array(stuck), "iterations": n, "sweeps": sweeps, "cycles": cycles}


def _stuck_map(config, node_stuck):
    cr, cc = config.cluster
    out = np.zeros(config.array, dtype=bool)
    for i, row in enumerate(node_stuck):
        for j, cl in enumerate(row):
            for r in range(cr):
                for c in range(cc):
                    out[i * cr + r, j * cc + c] = cl[r][c]
    return out


def rtl_run(config, case, p, *, max_cycles=2_000_000):
    """Amaranth simulation of :class:`Array` on ``case``; record of every iteration."""
    free, goals = case
    const, sat = const_sat(free, goals)
    dut = Array(config)
    clusters = dut.datapath.clusters
    flat = [cl for row in clusters for cl in row]
    rec = {"values": [], "changed": [], "stuck": []}

    async def bench(ctx):
        for idx, words in ram_words(config, initial_values(const, sat, p), const, p).items():
            for addr, word in words.items():
                ctx.set(dut.host.cluster, idx)
                ctx.set(dut.host.addr, addr)
                ctx.set(dut.host.wdata, word)
                ctx.set(dut.host.we, 1)
                await ctx.tick()
        ctx.set(dut.host.we, 0)
        ctx.set(dut.precision, p)
        ctx.set(dut.start, 1)
        await ctx.tick()
        ctx.set(dut.start, 0)
        while True:
            # ``until`` samples at the clock edge: this returns in the cycle *after* the
            # decision cycle, where the RAM still holds the iteration's result (the next
            # iteration writes from its cycle 2 on) and the flags have been latched.
            await ctx.tick().until(dut.controller.iter_end)
            rec["values"].append(values_from_words(
                config, lambda i, a: ctx.get(flat[i].memory.data[a]), p))
            rec["changed"].append(bool(ctx.get(dut.changed)))
            rec["stuck"].append(_stuck_map(config, [[[[ctx.get(n.stuck) for n in nr]
                                                      for nr in cl.nodes] for cl in row]
                                                    for row in clusters]))
            if ctx.get(dut.done):
                break
        rec["iterations"] = ctx.get(dut.iterations)
        rec["sweeps"] = ctx.get(dut.sweeps)
        rec["cycles"] = ctx.get(dut.cycles)
        rec["stuck_any"] = bool(ctx.get(dut.stuck_any))
        # Host read-back of the final values and stuck flags through the ports.
        final = {}
        for idx in range(len(flat)):
            for k in range(p):
                addr = config.value_address(p, k)
                ctx.set(dut.host.cluster, idx)
                ctx.set(dut.host.addr, addr)
                await ctx.tick()
                final[idx, addr] = ctx.get(dut.host.rdata)
        rec["readback"] = values_from_words(config, lambda i, a: final[i, a], p)
        gc = config.cluster_grid[1]
        cr, cc = config.cluster
        host_stuck = np.zeros(config.array, dtype=bool)
        for idx in range(len(flat)):
            ctx.set(dut.host.cluster, idx)
            word = ctx.get(dut.host.stuck)
            i, j = divmod(idx, gc)
            for r in range(cr):
                for c in range(cc):
                    host_stuck[i * cr + r, j * cc + c] = (word >> (r * cc + c)) & 1
        rec["host_stuck"] = host_stuck

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    for key in ("values", "changed", "stuck"):
        rec[key] = np.array(rec[key])
    return rec


# -- tests ------------------------------------------------------------------------------------
FAST = [("room", 8), ("maze", 8), ("random", 16), ("corner", 12), ("edge", 8), ("rooms", 10),
        ("maze", 32), ("random", 64), ("maze", 128)]
SLOW = [("room", 32), ("random", 128), ("edge", 128), ("corner", 64)]


def _check(config, name, p):
    case = make_case(name)
    ref = golden_run(config, case, p)
    rtl = rtl_run(config, case, p)
    assert rtl["values"].shape == ref["values"].shape
    assert np.array_equal(rtl["values"], ref["values"])
    assert np.array_equal(rtl["changed"], ref["changed"])
    assert np.array_equal(rtl["stuck"], ref["stuck"])
    assert np.array_equal(rtl["readback"], ref["values"][-1])
    assert np.array_equal(rtl["host_stuck"], ref["stuck"][-1])
    assert rtl["stuck_any"] == bool(ref["stuck"][-1].any())
    assert (rtl["iterations"], rtl["sweeps"], rtl["cycles"]) == \
        (ref["iterations"], ref["sweeps"], ref["cycles"])


@pytest.mark.parametrize("name,p", FAST, ids=[f"{n}-p{p}" for n, p in FAST])
def test_array_matches_golden(name, p):
    _check(config_for(128), name, p)


@pytest.mark.slow
@pytest.mark.parametrize("name,p", SLOW, ids=[f"{n}-p{p}" for n, p in SLOW])
def test_array_matches_golden_slow(name, p):
    _check(config_for(128), name, p)


def test_array_iters_1_and_other_pmax():
    """I = 1 (every visit is one iteration) and pmax 63 (block base arithmetic)."""
    _check(config_for(63, iters=1), "random", 12)


def test_cycles_per_iteration_and_entry():
    """Measured: p + 2 cycles per iteration, BLOCK_ENTER_CYCLES + SWEEP_END per sweep."""
    config = config_for(128)
    p = 9
    case = make_case("maze")
    dut = Array(config)
    ends = []

    async def bench(ctx):
        free, goals = case
        const, sat = const_sat(free, goals)
        for idx, words in ram_words(config, initial_values(const, sat, p), const, p).items():
            for addr, word in words.items():
                ctx.set(dut.host.cluster, idx)
                ctx.set(dut.host.addr, addr)
                ctx.set(dut.host.wdata, word)
                ctx.set(dut.host.we, 1)
                await ctx.tick()
        ctx.set(dut.host.we, 0)
        ctx.set(dut.precision, p)
        ctx.set(dut.start, 1)
        await ctx.tick()
        ctx.set(dut.start, 0)
        t = 0
        while not ctx.get(dut.done):
            if ctx.get(dut.controller.iter_end):
                ends.append((t, ctx.get(dut.controller.sweeps)))
            await ctx.tick()
            t += 1

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    gaps = {b[0] - a[0] for a, b in zip(ends, ends[1:]) if a[1] == b[1]}
    assert gaps == {p + 2}
    # Between sweeps: the sweep-end (decision) cycle, the block entry, one iteration.
    sweep_gaps = {b[0] - a[0] for a, b in zip(ends, ends[1:]) if a[1] != b[1]}
    assert sweep_gaps == {config.SWEEP_END_CYCLES + config.BLOCK_ENTER_CYCLES + p + 2}
    # First iteration ends BLOCK_ENTER + p + 2 cycles after the start (t counts from E0).
    assert ends[0][0] == config.BLOCK_ENTER_CYCLES + p + 2


def test_constructor_checks():
    with pytest.raises(TypeError, match="HarmonicConfig, not 42"):
        Array(42)
    with pytest.raises(TypeError, match="HarmonicConfig, not 'x'"):
        ArrayDatapath("x")
    with pytest.raises(TypeError, match="HarmonicConfig, not None"):
        BlockController(None)
