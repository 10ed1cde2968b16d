"""One-block array (2x2 clusters = 6x12 nodes) under the whole design's control, against the
golden model, every iteration.

Pattern: ``rtl_run(config, case)`` and ``golden_run(config, case)`` return the same record
(values after every iteration, changed flag and stuck map of every iteration, the final state
and the counters); the test is one ``assert`` per field with ``np.array_equal``. The nodes'
stuck flags are compared where the node did not change in the iteration, the only place they
are the paper's stuck test (``hdl/node.py``): every node in an iteration that changed
nothing. The expected counters are the golden model's (:class:`sim.golden.GoldenModel` on one block and one level:
clear pass, level, sweeps), the iterations those of :func:`sim.golden.block_run`.
"""

import numpy as np
import pytest
from amaranth.sim import Simulator

from hdl.array import Array, ArrayDatapath
from hdl.params import HarmonicConfig
from sim.golden import GoldenModel, Problem, block_run
from sim.hardware.codec import STATE_NAMES, block_flags, block_values, block_words, node_bit
from sim.maps import generators

ARRAY = (6, 12)


def config_for(p, pmax=128, iters=6):
    """One block, one level at precision ``p``."""
    return HarmonicConfig(array=ARRAY, cluster=(3, 6), blocks=(1, 1), pmax=pmax,
                          schedule=(p,), iters=iters)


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


# -- golden and RTL runs ----------------------------------------------------------------------
def golden_run(config, case):
    """What the array must do: the iterations of :func:`block_run`, the model's counters."""
    free, goals = case
    const, sat = const_sat(free, goals)
    its = block_run(const, sat, config.schedule[0], config.iters)
    # The case's free cells stay free even where no goal reaches them (no `prepare`): they
    # keep stuck nodes, and so the incomplete ending, under test.
    problem = Problem(const, sat, const.shape, np.zeros_like(const), list(goals))
    r = GoldenModel(config, problem).run()
    values = np.array([v for v, _, _ in its])
    assert np.array_equal(values[-1], r.ints())
    start = np.zeros(sat.shape, dtype=object)            # Python ints: any precision
    start[sat] = (1 << config.schedule[0]) - 1
    before = np.concatenate([start[None], values[:-1]])
    return {"values": values, "changed": np.array([ch for _, ch, _ in its]),
            "unchanged": values == before,
            "stuck": np.array([st for _, _, st in its]), "status": r.status,
            "block_iterations": r.block_iterations, "sweeps": r.sweeps, "cycles": r.cycles}


async def load_and_start(ctx, dut, config, const, sat):
    """Write the map's flag and Sat words through the host port (the clear pass writes the
    value words, as in the whole design), then start the run."""
    base = config.block_base(0)
    for k, words in block_words(config, None, const, 0, sat=sat).items():
        for offset, word in words.items():
            ctx.set(dut.host.cluster, k)
            ctx.set(dut.host.addr, base + offset)
            ctx.set(dut.host.wdata, word)
            ctx.set(dut.host.we, 1)
            await ctx.tick()
    ctx.set(dut.host.we, 0)
    ctx.set(dut.start, 1)
    await ctx.tick()
    ctx.set(dut.start, 0)


def rtl_run(config, case, *, max_cycles=2_000_000):
    """Amaranth simulation of :class:`Array` on ``case``; record of every iteration."""
    free, goals = case
    const, sat = const_sat(free, goals)
    p = config.schedule[0]
    base = config.block_base(0)
    dut = Array(config)
    flat = [cl for row in dut.datapath.clusters for cl in row]
    decision = dut.datapath.clusters[0][0].ctrl.node.latch   # as the nodes see it
    rec = {"values": [], "changed": [], "stuck": []}

    async def bench(ctx):
        def node_flags(k):
            """The latched stuck flags of cluster ``k``'s nodes, as a word."""
            return sum(ctx.get(n.stuck) << node_bit(config, r, c)
                       for r, row in enumerate(flat[k].nodes) for c, n in enumerate(row))

        await load_and_start(ctx, dut, config, const, sat)
        while True:
            # ``until`` samples at the clock edge: this returns in the cycle *after* the
            # decision cycle, where the RAM still holds the iteration's result (the next
            # iteration writes from its cycle 2 on) and the flags have been latched; or in
            # the cycle after the run ended.
            await ctx.tick().until(decision | dut.done)
            if ctx.get(dut.done):
                break
            assert ctx.get(dut.cycles) < max_cycles
            rec["values"].append(block_values(
                config, lambda k, a: ctx.get(flat[k].memory.data[base + a]), p))
            rec["changed"].append(bool(ctx.get(dut.changed)))
            rec["stuck"].append(block_flags(config, node_flags))
        rec["status"] = STATE_NAMES[ctx.get(dut.status)]
        rec["block_iterations"] = ctx.get(dut.block_iterations)
        rec["sweeps"] = ctx.get(dut.sweeps)
        rec["cycles"] = ctx.get(dut.cycles)
        rec["stuck_any"] = bool(ctx.get(dut.stuck_any))
        # Host read-back of the final values and stuck flags through the ports.
        final = {}
        for k in range(len(flat)):
            for n in range(p):
                addr = base + config.value_address(p, n)
                ctx.set(dut.host.cluster, k)
                ctx.set(dut.host.addr, addr)
                await ctx.tick().repeat(config.ARRAY_PORT_LATENCY)
                final[k, addr] = ctx.get(dut.host.rdata)
        rec["readback"] = block_values(config, lambda k, a: final[k, base + a], p)
        host_stuck = {}
        for k in range(len(flat)):
            ctx.set(dut.host.cluster, k)
            host_stuck[k] = ctx.get(dut.host.stuck)
        rec["host_stuck"] = block_flags(config, host_stuck.__getitem__)

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    for key in ("values", "changed", "stuck"):
        rec[key] = np.array(rec[key])
    return rec


# -- tests ------------------------------------------------------------------------------------
FAST = [("room", 8), ("maze", 8), ("random", 16), ("corner", 12), ("edge", 8), ("rooms", 10),
        ("maze", 32)]
SLOW = [("room", 32), ("random", 64), ("maze", 128), ("random", 128), ("edge", 128), ("corner", 64)]


def _check(config, name):
    case = make_case(name)
    ref = golden_run(config, case)
    rtl = rtl_run(config, case)
    assert rtl["values"].shape == ref["values"].shape
    assert np.array_equal(rtl["values"], ref["values"])
    assert np.array_equal(rtl["changed"], ref["changed"])
    valid = ref["unchanged"]
    assert np.array_equal(rtl["stuck"][valid], ref["stuck"][valid])
    assert valid[~ref["changed"]].all()
    assert np.array_equal(rtl["readback"], ref["values"][-1])
    assert np.array_equal(rtl["host_stuck"], ref["stuck"][-1])
    assert rtl["stuck_any"] == bool(ref["stuck"][-1].any())
    assert rtl["status"] == ref["status"]
    assert (rtl["block_iterations"], rtl["sweeps"], rtl["cycles"]) == \
        (ref["block_iterations"], ref["sweeps"], ref["cycles"])


@pytest.mark.parametrize("name,p", FAST, ids=[f"{n}-p{p}" for n, p in FAST])
def test_array_matches_golden(name, p):
    _check(config_for(p), name)


@pytest.mark.slow
@pytest.mark.parametrize("name,p", SLOW, ids=[f"{n}-p{p}" for n, p in SLOW])
def test_array_matches_golden_slow(name, p):
    _check(config_for(p), name)


def test_array_iters_1_and_other_pmax():
    """I = 1 (every visit is one iteration) and pmax 63 (block base arithmetic)."""
    _check(config_for(12, pmax=63, iters=1), "random")


def test_cycles_per_iteration_and_entry():
    """Measured: p + 2 cycles per iteration; between sweeps the visit's decision cycle, the
    sweep end and the block entry; before the first iteration the clear pass and the level."""
    p = 9
    config = config_for(p)
    const, sat = const_sat(*make_case("maze"))
    dut = Array(config)
    decision = dut.datapath.clusters[0][0].ctrl.node.latch   # as the nodes see it
    ends = []

    async def bench(ctx):
        await load_and_start(ctx, dut, config, const, sat)
        t = 0                                    # t = 0: START, the run's uncounted cycle
        while not ctx.get(dut.done):
            if ctx.get(decision):
                ends.append((t, ctx.get(dut.sweeps), ctx.get(dut.cycles)))
            await ctx.tick()
            t += 1

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    gaps = {b[0] - a[0] for a, b in zip(ends, ends[1:]) if a[1] == b[1]}
    assert gaps == {p + 2}
    sweep_gaps = {b[0] - a[0] for a, b in zip(ends, ends[1:]) if a[1] != b[1]}
    assert len(sweep_gaps) == 1 and len({e[1] for e in ends}) > 1
    assert sweep_gaps == {config.block_decide_cycles + config.SWEEP_END_CYCLES
                          + config.BLOCK_ENTER_CYCLES + p + 2}
    # The first decision: after the clear pass, the level cycle, the entry, one iteration;
    # measured from START, and as the cycle counter reads it; the strobe reaches the
    # clusters BUS_LATENCY cycles after the FSM issues it (the control's register, the tree's).
    first = (config.clear_cycles() + config.LEVEL_CYCLES + config.BLOCK_ENTER_CYCLES + p + 2
             + config.BUS_LATENCY)
    assert (ends[0][0], ends[0][2]) == (1 + first, first)


def test_constructor_checks():
    with pytest.raises(TypeError, match="HarmonicConfig, not 42"):
        Array(42)
    with pytest.raises(TypeError, match="HarmonicConfig, not 'x'"):
        ArrayDatapath("x")
    with pytest.raises(TypeError, match="module name .str., not 3"):
        ArrayDatapath(config_for(8), cluster_module=3)
    with pytest.raises(ValueError, match=r"blocks \(1, 1\), not 2x2"):
        Array(HarmonicConfig(array=ARRAY, cluster=(3, 6), blocks=(2, 2), pmax=63))
