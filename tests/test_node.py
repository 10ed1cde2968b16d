"""One node against hand-computed bit streams (Update, Stable, Maximum, Saturation).

The stuck flag is "all four neighbours equal the node" (``hdl/node.py``); where the node did
not change it is the paper's "no strictly greater neighbour", which ``tests/test_stuck.py``
checks on whole runs.
"""

import pytest
from amaranth.sim import Simulator

from hdl.node import Node
from hdl.params import HarmonicConfig

CONFIG = HarmonicConfig(array=(3, 6), blocks=(1, 1), pmax=16)


def node_iteration(p, own, nbs, *, flag=None, sat=None):
    """Drive one iteration as the controller does; return what the node wrote and flagged.

    ``own`` is the node's stored value (RAM bits), ``nbs`` the (N, E, S, W) values. With
    ``flag``/``sat`` the node first goes through a block entry (E2: Sat, E3: flag, E4). The RAM
    bit and ``bit`` come a cycle ahead of the cycle the node sends them (its send register).
    """

    def ahead(ctx, k):
        """Strobe and RAM bit of cycle k + 1."""
        ctx.set(dut.ctrl.bit, k + 1 < p)
        ctx.set(dut.ram.rdata, (own >> (k + 1)) & 1 if k + 1 < p else 0)
    dut = Node(CONFIG)
    out = {"written": [], "sent": []}

    async def bench(ctx):
        if flag is not None:
            ctx.set(dut.ram.ldata, sat)
            ctx.set(dut.ctrl.load_sat, 1)
            await ctx.tick()
            ctx.set(dut.ctrl.load_sat, 0)
            ctx.set(dut.ram.ldata, flag)
            ctx.set(dut.ctrl.load_flag, 1)
            await ctx.tick()
            ctx.set(dut.ctrl.load_flag, 0)
        ahead(ctx, -1)
        await ctx.tick()
        links = (dut.north, dut.east, dut.south, dut.west)
        for k in range(p + 2):
            ahead(ctx, k)
            ctx.set(dut.ctrl.first, k == 0)
            ctx.set(dut.ctrl.write, k >= 2)
            for link, v in zip(links, nbs):
                ctx.set(link.bit, (v >> k) & 1 if k < p else 0)
            out["sent"].append(ctx.get(dut.out.bit))
            if k >= 2:
                out["written"].append(ctx.get(dut.ram.wdata))
            await ctx.tick()
        for name in ("bit", "first", "write"):
            ctx.set(getattr(dut.ctrl, name), 0)
        ctx.set(dut.ctrl.latch, 1)
        out["changed"] = ctx.get(dut.changed)
        await ctx.tick()
        ctx.set(dut.ctrl.latch, 0)
        out["stuck"] = ctx.get(dut.stuck)

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    return out


def test_update_divides_by_four():
    # 15 + 3 + 0 + 1 = 19 = 0b10011, >> 2 = 4 = 0b0100 -> written LSB first 0, 0, 1, 0.
    out = node_iteration(4, own=5, nbs=(15, 3, 0, 1))
    assert out["written"] == [0, 0, 1, 0]
    assert out["sent"] == [1, 0, 1, 0, 0, 0]      # own value 5 = 0b0101, then two zeros
    assert out["changed"] == 1                    # 4 != 5
    assert out["stuck"] == 0                      # north (15) > 5


def test_stable_and_stuck():
    # Neighbours 6, 6, 6, 2: sum 20, >> 2 = 5 = own value -> unchanged; 6 > 5 -> not stuck.
    out = node_iteration(4, own=5, nbs=(6, 6, 6, 2))
    assert out["written"] == [1, 0, 1, 0]
    assert (out["changed"], out["stuck"]) == (0, 0)
    # A local maximum of a changing node (neighbours 2, 3, 4, 4 below 5): not all equal,
    # so the flag is 0 (the control never reads it for a node that changed).
    out = node_iteration(4, own=5, nbs=(2, 3, 4, 4))
    assert out["written"] == [1, 1, 0, 0]          # 13 >> 2 = 3
    assert (out["changed"], out["stuck"]) == (1, 0)


@pytest.mark.parametrize("odd", range(4), ids=["north", "east", "south", "west"])
@pytest.mark.parametrize("bit", [0, 3, 5])
def test_one_differing_bit_clears_stuck(odd, bit):
    # Every neighbour but one equals the node; the odd one differs in a single bit: lower
    # (bits 0, 3, 5 of 0b101001 are set) or higher (bits 1, 4, 6 are clear). Never stuck.
    own = 0b101001
    nbs = [own] * 4
    nbs[odd] = own ^ (1 << bit)
    assert node_iteration(6, own=own, nbs=tuple(nbs))["stuck"] == 0
    nbs[odd] = own ^ (1 << (bit + 1))             # bits 1, 4, 6: higher by that bit
    assert node_iteration(7, own=own, nbs=tuple(nbs))["stuck"] == 0


def test_equal_neighbours_are_not_greater():
    # All neighbours equal to the node: "strictly greater" fails -> stuck.
    out = node_iteration(6, own=37, nbs=(37, 37, 37, 37))
    assert out["written"] == [1, 0, 1, 0, 0, 1]    # 148 >> 2 = 37
    assert (out["changed"], out["stuck"]) == (0, 1)


def test_wide_word_full_carry():
    # Four all-ones 8-bit words: sum 1020 = 0b1111111100, >> 2 = 255.
    out = node_iteration(8, own=0, nbs=(255,) * 4)
    assert out["written"] == [1] * 8
    assert (out["changed"], out["stuck"]) == (1, 0)


@pytest.mark.parametrize("sat,written", [(1, [1, 1, 1, 1, 1]), (0, [0] * 5)],
                         ids=["goal", "obstacle"])
def test_constant_node_writes_sat(sat, written):
    # A constant node sends and writes Sat whatever the RAM and the neighbours say, never
    # changes (its RAM holds Sat repeated) and is never stuck.
    own = 31 if sat else 0
    out = node_iteration(5, own=own ^ 0b10101, nbs=(31, 0, 7, 9), flag=1, sat=sat)
    assert out["written"] == written
    assert out["sent"] == [sat] * 5 + [0, 0]
    assert out["stuck"] == 0
    out = node_iteration(5, own=own, nbs=(31, 0, 7, 9), flag=1, sat=sat)
    assert out["changed"] == 0


def test_free_node_after_entry():
    out = node_iteration(4, own=5, nbs=(15, 3, 0, 1), flag=0, sat=1)
    assert out["written"] == [0, 0, 1, 0]          # flag 0: Sat is ignored
    assert out["changed"] == 1


def test_isolated_free_node_is_stuck():
    # Obstacles (0) all around a free node at 0: unchanged and stuck (no goal reaches it).
    out = node_iteration(5, own=0, nbs=(0, 0, 0, 0), flag=0, sat=0)
    assert out["written"] == [0] * 5
    assert (out["changed"], out["stuck"]) == (0, 1)


def test_constant_node_is_never_stuck():
    out = node_iteration(5, own=0, nbs=(0, 0, 0, 0), flag=1, sat=0)
    assert (out["changed"], out["stuck"]) == (0, 0)


def test_constructor_check():
    with pytest.raises(TypeError, match="HarmonicConfig, not 3"):
        Node(3)
