"""Border nodes: the edges of the neighbouring blocks, stored per block.

``2 * (rows + cols)`` border nodes surround the array (paper, Fig. 2). For every block they
store, in block RAMs of their own (18 border nodes per 1024 x 18 RAM, block slots at the same
base addresses as the clusters), the values of the nodes just outside that block's edges, and
they stream them to the array's edge nodes, LSB first, in step with the clusters.

They are written while the block that *owns* the values is computed (long-range links from
each edge of the array to the opposite border): while block ``(i, j)`` runs, its last row goes
to the north border slot of block ``(i + 1, j)``, its first row to the south slot of ``(i - 1,
j)``, its last column to the west slot of ``(i, j + 1)`` and its first column to the east slot
of ``(i, j - 1)``, with the bits and at the offsets the edge nodes write their own RAMs. Slots
with no neighbouring block are never written and read 0: outside the environment is obstacle.
"""

from __future__ import annotations

from amaranth.hdl import Cat, Const, Module, Mux, Signal
from amaranth.lib import memory, wiring
from amaranth.lib.wiring import In, Out

from hdl.bus_tree import delayed, fan_out
from hdl.links import ControlBus
from hdl.params import RAM_DEPTH, RAM_WIDTH, HarmonicConfig

__all__ = ["Border", "SIDES", "border_rams"]


def border_rams(config: HarmonicConfig) -> int:
    """Block RAMs of the border nodes: 18 border nodes per RAM on each side."""
    return 2 * (-(-config.cols // RAM_WIDTH)) + 2 * (-(-config.rows // RAM_WIDTH))

#: Border sides: (name, length attribute, source edge, block step to the slot written).
SIDES = (
    ("north", "cols", "from_south", (1, 0)),
    ("south", "cols", "from_north", (-1, 0)),
    ("west", "rows", "from_east", (0, 1)),
    ("east", "rows", "from_west", (0, -1)),
)


class Border(wiring.Component):
    """The four sides of border nodes with their RAMs and counters.

    Parameters
    ----------
    config : HarmonicConfig
    stages : int
        Registers between the inputs and the RAMs (default 0): the control the RAMs use
        (the bus's members, the block, the write enable and the clear) reaches each RAM
        through a tree of copies this deep (:func:`hdl.bus_tree.fan_out`, along the
        border), so no one register drives every border node. The whole design passes
        ``config.BUS_TREE_STAGES`` and the control's bus, as the clusters get it.

    Members
    -------
    ctrl : In(ControlBus)
        The same control bus as the clusters (its ``raddr``/``waddr`` address the border
        RAMs too), ``stages`` cycles ahead of them.
    block_row, block_col : In
        Block being computed (raster position).
    write_en : In(1)
        Write the edge values of this pass (low for a read-only pass).
    clear : In(1)
        Clear pass: write 0 into this block's own slots instead.
    from_north, from_south : In(cols)
        Write bits of the array's first and last rows.
    from_west, from_east : In(rows)
        Write bits of the array's first and last columns.
    north, south : Out(cols)
        Bits of the border nodes above and below the array (0 outside a word).
    west, east : Out(rows)
        Bits of the border nodes left and right of the array.
    """

    def __init__(self, config: HarmonicConfig, *, stages: int = 0):
        if not isinstance(config, HarmonicConfig):
            raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
        if not isinstance(stages, int) or stages < 0:
            raise ValueError(f"stages must be a non-negative integer, not {stages!r}")
        self.config = config
        self.stages = stages
        br, bc = config.blocks
        super().__init__({
            "ctrl": In(ControlBus(config)),
            "block_row": In(range(max(2, br))),
            "block_col": In(range(max(2, bc))),
            "write_en": In(1),
            "clear": In(1),
            "from_north": In(config.cols),
            "from_south": In(config.cols),
            "from_west": In(config.rows),
            "from_east": In(config.rows),
            "north": Out(config.cols),
            "south": Out(config.cols),
            "west": Out(config.rows),
            "east": Out(config.rows),
        })
        #: ``memories[side]``: the RAMs of the last elaboration (testbenches read them).
        self.memories: dict[str, list] = {}

    @property
    def n_rams(self) -> int:
        """Block RAMs used by the border nodes."""
        return border_rams(self.config)

    def elaborate(self, platform):
        m = Module()
        c = self.config
        br, bc = c.blocks
        node = self.ctrl.node
        raddr, w_addr = self.ctrl.raddr, self.ctrl.waddr
        self.memories = {}

        # Each side's write strobe, as the bus and the block give it now. The slot a side
        # writes belongs to the neighbouring block (di, dj) away, if it exists: its RAMs add
        # that block's offset to their own copy of the bus's address, behind the tree, so the
        # tree carries one address, not four, and no adder sits between the control's
        # address register and the tree's first copies.
        strobes, deltas = [], []
        for side, length_attr, source, (di, dj) in SIDES:
            if di > 0:
                exists = self.block_row < br - 1
            elif di < 0:
                exists = self.block_row > 0
            elif dj > 0:
                exists = self.block_col < bc - 1
            else:
                exists = self.block_col > 0
            deltas.append((di * bc + dj) * c.words_per_block % RAM_DEPTH)
            strobes.append(node.write & (self.clear | self.write_en & exists))
        # The RAMs around the array, side after side, each with its copy of the control
        # (the address, its side's write strobe, the read address, the bit strobe, the
        # clear), `stages` later.
        rams = [(s_, k) for s_, (side, length_attr, _, _) in enumerate(SIDES)
                for k in range(-(-getattr(c, length_attr) // RAM_WIDTH))]
        aw = c.address_width

        def leaf(t, up):
            side = rams[t][0]
            return Cat(up[:aw], up[aw + side], up[aw + len(SIDES):])

        copies = fan_out(m, Cat(w_addr, *strobes, raddr, node.bit, self.clear), len(rams),
                         name="border_ctrl", stages=self.stages, leaf=leaf)

        copies = iter(copies)                   # in the order of `rams`
        for (side, length_attr, source, _), delta in zip(SIDES, deltas):
            length = getattr(c, length_attr)
            out_bits = []
            self.memories[side] = []
            src_now = getattr(self, source)
            for k in range(-(-length // RAM_WIDTH)):
                copy = next(copies)
                w_addr_k, we_now = copy[:aw], copy[aw]
                raddr_k, bit_k, clear_k = copy[aw + 1:2 * aw + 1], copy[2 * aw + 1], copy[-1]
                lo, hi = k * RAM_WIDTH, min(length, (k + 1) * RAM_WIDTH)
                # The clear pass zeroes this block's own slot; otherwise write the neighbour's.
                shifted = (w_addr_k + Const(delta, aw))[:aw]
                waddr_now = Mux(clear_k, w_addr_k, shifted)
                # Registered like the clusters' writes (WRITE_STAGES), data included, so the
                # edge nodes' adders end at flip-flops, not at these RAMs.
                stages = c.WRITE_STAGES
                waddr = delayed(m, waddr_now, stages, name=f"{side}_waddr_{k}")
                we = delayed(m, we_now, stages, name=f"{side}_we_{k}")
                src = delayed(m, Cat(src_now[i] & ~clear_k for i in range(lo, hi)), stages,
                              name=f"{side}_wdata_{k}")
                # ``no_rw_check`` as in the cluster: a read never meets a write to its word
                # (writes go to the neighbour's slot, or words behind the reads in the clear
                # pass; tests/test_collisions.py). Without it Yosys puts a bypass between
                # this RAM's output and its register (the critical path once the writes were
                # registered).
                mem = memory.Memory(shape=hi - lo, depth=RAM_DEPTH, init=[],
                                    attrs={"no_rw_check": 1})
                m.submodules[f"{side}_ram_{k}"] = mem
                self.memories[side].append(mem)
                rd = mem.read_port()
                wr = mem.write_port()
                m.d.comb += [
                    rd.addr.eq(raddr_k),
                    wr.addr.eq(waddr),
                    wr.en.eq(we),
                    wr.data.eq(src),
                ]
                # Registered like the clusters' port A, in step with them.
                q = Signal(hi - lo, name=f"{side}_rdata_{k}", reset_less=True)
                m.d.sync += q.eq(rd.data)
                # Gated to 0 outside a word, as the nodes do, so the edge nodes' carries
                # flush, and registered like the nodes' send registers (READ_LATENCY = 3).
                send = Signal(hi - lo, name=f"{side}_send_{k}")
                m.d.sync += send.eq(q & bit_k.replicate(hi - lo))
                out_bits.append(send)
            m.d.comb += getattr(self, side).eq(Cat(*out_bits))
        return m
