"""The cluster RAM's read data is never used when the read met a write to the same word.

The cluster's RAM carries the Yosys attribute ``no_rw_check``: a read that meets a write to
the same address in the same cycle may return the old word, the new one or anything (so do
the border nodes' RAMs, which the same runs poison). On the
ECP5 that lets one DP16KD hold a cluster (without it Yosys keeps Amaranth's "old data on a
collision" across the two ports by doubling the RAM: two DP16KD a cluster, and the 36 x 54
board design no longer fits). The attribute is only safe if no read that meets a write is
ever used. These runs check that on the whole design: every cluster RAM is replaced by one
that inverts a read port's data after such a collision, and the runs stay bit-exact with
the golden model, cycles included.
"""

import types

import numpy as np
import pytest
from amaranth.hdl import Cat, Module, Signal
from amaranth.lib import memory

import hdl.border
import hdl.cluster
from tests.test_top import NARROW, SMALL, _problem, _same, golden_run, rtl_run


class CollisionPoisonMemory(memory.Memory):
    """A :class:`~amaranth.lib.memory.Memory` whose read ports return the inverted word
    (and keep it while not enabled) after a cycle in which they read an address that a
    write port was writing. Counts the collisions it saw in :attr:`hits` (simulation)."""

    def elaborate(self, platform):
        m = Module()
        m.submodules.inner = inner = memory.Memory(shape=self.shape, depth=self.depth,
                                                   init=[])
        self.hit_signals = []
        for w in self.write_ports:
            iw = inner.write_port(domain=w.domain)
            m.d.comb += [iw.addr.eq(w.addr), iw.data.eq(w.data), iw.en.eq(w.en)]
        for r in self.read_ports:
            assert not r.transparent_for, "the cluster's read ports are not transparent"
            ir = inner.read_port(domain=r.domain)
            m.d.comb += [ir.addr.eq(r.addr), ir.en.eq(r.en)]
            collision = Cat(w.en.any() & (w.addr == r.addr) for w in self.write_ports).any()
            poisoned = Signal()
            with m.If(r.en):
                m.d[r.domain] += poisoned.eq(collision)
            m.d.comb += r.data.eq(ir.data ^ poisoned.replicate(len(r.data)))
            self.hit_signals.append(poisoned)
        return m


@pytest.fixture
def poisoned_rams(monkeypatch):
    """Every cluster and border RAM elaborated in the test is a :class:`CollisionPoisonMemory`."""
    made = []

    def factory(*args, **kwargs):
        mem = CollisionPoisonMemory(*args, **kwargs)
        made.append(mem)
        return mem

    monkeypatch.setattr(hdl.cluster, "memory", types.SimpleNamespace(Memory=factory))
    # The border nodes' RAMs carry the same attribute.
    monkeypatch.setattr(hdl.border, "memory", types.SimpleNamespace(Memory=factory))
    return made


def test_the_poison_memory_inverts_a_colliding_read():
    """The fault injection itself: a read of a word being written comes back inverted."""
    from amaranth.sim import Simulator

    mem = CollisionPoisonMemory(shape=8, depth=4, init=[])
    rd, wr = mem.read_port(), mem.write_port()
    seen = []

    async def bench(ctx):
        ctx.set(wr.addr, 1), ctx.set(wr.data, 0x5A), ctx.set(wr.en, 1)
        ctx.set(rd.addr, 2)
        await ctx.tick()                    # write 1; read 2 (no collision)
        seen.append(ctx.get(rd.data))
        ctx.set(rd.addr, 1), ctx.set(wr.data, 0x33)
        await ctx.tick()                    # write 1 again while reading 1: collision
        seen.append(ctx.get(rd.data))
        ctx.set(wr.en, 0)
        await ctx.tick()                    # read 1, no write
        seen.append(ctx.get(rd.data))

    sim = Simulator(mem)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    assert seen == [0x00, 0x5A ^ 0xFF, 0x33]


@pytest.mark.parametrize("case", ["complete", "incomplete", "events"])
def test_whole_design_never_uses_a_colliding_read(poisoned_rams, case):
    if case == "events":
        config, problem = SMALL, _problem(SMALL, seed=4, middle=False)
        ys, xs = np.nonzero(~problem.const)
        goal = problem.goals[0]
        events = [(900, "set_obstacle", int(xs[3]), int(ys[3])),
                  (1500, "clear_goal", *goal),
                  (1510, "set_goal", int(xs[len(xs) // 2]), int(ys[len(xs) // 2]))]
    elif case == "complete":
        config, problem, events = SMALL, _problem(SMALL), []
    else:
        config, problem, events = NARROW, _problem(NARROW, seed=2, middle=False), []
    hits = {}

    def monitor(sim):
        ports = [s for mem in poisoned_rams for s in mem.hit_signals]

        async def count(ctx):
            async for _clk, _rst, *poisoned in ctx.tick().sample(*ports):
                for i, v in enumerate(poisoned):
                    hits[i] = hits.get(i, 0) + int(v)
        sim.add_process(count)

    rtl = rtl_run(config, problem, events, monitor)
    # Port B reads the word it writes in every pass write: the poison is exercised.
    assert poisoned_rams and sum(hits.values()) > 0
    model, r = golden_run(config, problem, rtl["events"])
    _same(rtl, model, r)
