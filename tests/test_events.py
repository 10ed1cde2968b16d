"""The event engine on its own: every command on every kind of node, against a block RAM.

The engine drives one 1024 x 18 RAM as the array's host word port would (its tree in front,
read data ``ARRAY_PORT_LATENCY`` cycles late); the test checks the node's words after the event, that no other node's bit moved, and
the cycles against ``HarmonicConfig.event_cycles()``.
"""

import random

import pytest
from amaranth.hdl import Elaboratable, Module, Signal
from amaranth.lib import memory
from amaranth.sim import Simulator

from hdl.events import EVENT_CODES, EventEngine, EventLayout
from hdl.params import RAM_DEPTH, RAM_WIDTH, HarmonicConfig

CONFIG = HarmonicConfig(array=(6, 12), cluster=(3, 6), blocks=(1, 2), pmax=12,
                        schedule=(6, 12), iters=3)
BLOCK, BIT, P = 1, 7, 6


class EngineAndRam(Elaboratable):
    """The engine with one cluster RAM on its word port as the array has it: the port's
    tree (``BUS_TREE_STAGES`` registers in front of the RAM), then the RAM's output
    registered ``ARRAY_PORT_LATENCY - BUS_TREE_STAGES - 1`` times, as the cluster's port B and
    the array's read multiplexer are."""

    def __init__(self, config, init):
        self.config = config
        self.engine = EventEngine(config)
        self.init = init
        self.ram = None

    def elaborate(self, platform):
        m = Module()
        m.submodules.engine = engine = self.engine
        m.submodules.ram = self.ram = ram = memory.Memory(shape=RAM_WIDTH, depth=RAM_DEPTH,
                                                          init=self.init)
        rd, wr = ram.read_port(), ram.write_port()
        port = [engine.ram.addr, engine.ram.wdata, engine.ram.we]
        tree = self.config.BUS_TREE_STAGES
        for i in range(tree):
            staged = [Signal.like(v, name=f"tree_{n}_q{i}")
                      for n, v in zip(("addr", "wdata", "we"), port)]
            m.d.sync += [a.eq(b) for a, b in zip(staged, port)]
            port = staged
        addr, wdata, we = port
        m.d.comb += [rd.addr.eq(addr), wr.addr.eq(addr), wr.data.eq(wdata), wr.en.eq(we)]
        data = rd.data
        for i in range(self.config.ARRAY_PORT_LATENCY - tree - 1):
            later = Signal.like(data, name=f"rdata_q{i}")
            m.d.sync += later.eq(data)
            data = later
        m.d.comb += engine.ram.rdata.eq(data)
        return m


def node_words(config, kind_of_node, precision):
    """The node's bit in its block's words 0 .. pmax (flag last) for a node of that kind."""
    lo = config.pmax - precision
    if kind_of_node == "goal":
        return [1] * config.pmax + [1]
    if kind_of_node == "obstacle":
        return [0] * config.pmax + [1]
    # A free node at value 5: bits from word pmax - p on, nothing below (the invariant).
    return [(5 >> (a - lo)) & 1 if a >= lo else 0 for a in range(config.pmax)] + [0]


def expected(config, command, kind_of_node, precision, before):
    """The node's words after ``command`` (the table of ``hdl/events.py``)."""
    pmax = config.pmax
    if command == "set_goal":
        return [1] * (pmax + 1)
    if command == "set_obstacle":
        return [0] * pmax + [1]
    if command == "clear_goal" and kind_of_node == "goal":
        return [int(a >= pmax - precision) for a in range(pmax)] + [0]
    if command == "clear_obstacle" and kind_of_node == "obstacle":
        return [0] * (pmax + 1)
    return before


def run_engine(config, command, kind_of_node, precision):
    """Apply one event; return (node's words before, after, other bits moved, cycles)."""
    rng = random.Random(1)
    base = config.block_base(BLOCK)
    before = node_words(config, kind_of_node, precision)
    init = [rng.getrandbits(RAM_WIDTH) for _ in range(RAM_DEPTH)]
    for a, bit in enumerate(before):
        init[base + a] = init[base + a] & ~(1 << BIT) | bit << BIT
    dut = EngineAndRam(config, init)
    engine = dut.engine
    out = {}

    async def bench(ctx):
        ctx.set(engine.precision, precision)
        ctx.set(engine.event, {"kind": EVENT_CODES[command], "block": BLOCK, "cluster": 0,
                               "top": config.block_base(BLOCK) + config.flag_address,
                               "bit": BIT})
        ctx.set(engine.take, 1)
        t = 0                                    # t = 0: the take cycle
        await ctx.tick()
        ctx.set(engine.take, 0)
        t += 1
        while not ctx.get(engine.done):
            assert ctx.get(engine.busy)
            await ctx.tick()
            t += 1
        await ctx.tick()
        assert not ctx.get(engine.busy)
        # A write set in the last cycle would reach the RAM only 1 + BUS_LATENCY cycles
        # later (the seed-6 miscount): look at the RAM after that.
        await ctx.tick().repeat(1 + config.BUS_LATENCY)
        words = [ctx.get(dut.ram.data[a]) for a in range(RAM_DEPTH)]
        out["after"] = [(words[base + a] >> BIT) & 1 for a in range(config.words_per_block)]
        # Words where anything but the node's bit in its block's words moved.
        out["others"] = [a for a in range(RAM_DEPTH) if words[a] != init[a]
                         and ((words[a] ^ init[a]) & ~(1 << BIT)
                              or not base <= a <= base + config.pmax)]
        out["cycles"] = t + 1                    # the take cycle to the done cycle

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    return before, out["after"], out["others"], out["cycles"]


CASES = [(cmd, node) for cmd in EVENT_CODES for node in ("goal", "obstacle", "free")]


@pytest.mark.parametrize("command,node", CASES, ids=[f"{c}-on-{n}" for c, n in CASES])
def test_event_rewrites_one_node(command, node):
    before, after, others, cycles = run_engine(CONFIG, command, node, P)
    assert after == expected(CONFIG, command, node, P, before)
    assert others == []
    assert cycles == CONFIG.event_cycles()


def test_event_engine_checks_its_config():
    with pytest.raises(TypeError, match="HarmonicConfig, not None"):
        EventEngine(None)
    with pytest.raises(TypeError, match="HarmonicConfig, not '6x12'"):
        EventLayout("6x12")
