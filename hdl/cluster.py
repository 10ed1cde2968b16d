"""A cluster: ``rows x cols`` nodes (3x6 by default) sharing one 1024 x 18 block RAM.

Node ``(r, c)`` of the cluster owns bit ``r * cols + c`` of every RAM word. The read address
("R", the LSB-first pass) and the write address ("W", two words behind) come on the control
bus from the array's one pair of *Counters* (:mod:`hdl.counters`; the paper has a pair per
cluster); the block base and the precision are run-time inputs, so one bitstream computes any
block at any precision ``p <= pmax``.

RAM ports (one RAMB16 on Virtex-4)
-----------------------------------
- port A, read only: address ``raddr`` (R counter);
- port B, read and write on the *same* address ``waddr``: the iteration's writes, the block
  entry reads (Sat and flag words) and the host's word reads and writes. Sharing the write
  address with the second read is what lets Yosys map the memory to a single true dual-port
  RAMB16 (``TOOLCHAIN.md``); three distinct addresses would need two.

Port B takes the controller's write address while its registered write strobe is high
(``WRITE_STAGES`` after ``write``: the write data, strobe and address are registered), the
control bus's ``waddr`` in ``enter`` and the cycle after (E0, E1: the Sat and flag words, which
the nodes load from the port's output register two cycles later), and the host's address
otherwise;
:mod:`hdl.counters` gives the timing.
"""

from __future__ import annotations

from amaranth.hdl import Cat, ClockSignal, Elaboratable, Instance, Module, Mux, ResetSignal, Signal
from amaranth.lib import memory, wiring
from amaranth.lib.wiring import In, Out

from hdl.bus_tree import delayed
from hdl.links import ControlBus, EdgeLink, HostWordLink
from hdl.node import Node
from hdl.params import HOST_PORT_LATENCY, RAM_DEPTH, RAM_WIDTH, HarmonicConfig

__all__ = ["Cluster", "ClusterInstance"]


class Cluster(wiring.Component):
    """Nodes of one cluster, their RAM and the shared address counters.

    Parameters
    ----------
    config : HarmonicConfig
        ``config.cluster`` gives the node grid, ``config.pmax`` the block layout.

    Members
    -------
    ctrl : In(ControlBus)
        Block base, precision and phase strobes from the controller.
    host : In(HostWordLink)
        Word access to the RAM while the controller is idle.
    north, south : Out(EdgeLink(cols))
        Top and bottom rows: ``tx`` = this cluster's edge bits, ``rx`` = the neighbours'.
    west, east : Out(EdgeLink(rows))
        Left and right columns, likewise.
    bits : Out(rows * cols)
        Every node's serial output bit (for the decision module).
    wbits : Out(rows * cols)
        Every node's RAM write bit (the array's edge nodes feed the border nodes with it).
    changed : Out(1)
        OR of the nodes' changed flags.
    stuck : Out(1)
        OR of the nodes' stuck flags.
    stuck_map : Out(rows * cols)
        The nodes' stuck flags.
    """

    def __init__(self, config: HarmonicConfig):
        if not isinstance(config, HarmonicConfig):
            raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
        rows, cols = config.cluster
        if rows * cols > RAM_WIDTH:
            raise ValueError(f"cluster {rows}x{cols} has {rows * cols} nodes, more than the "
                             f"{RAM_WIDTH} bits of a RAM word")
        if config.words_per_block > RAM_DEPTH:
            raise ValueError(f"pmax {config.pmax} needs {config.words_per_block} words per "
                             f"block, more than the {RAM_DEPTH} of a RAM")
        self.config = config
        self.shape = (rows, cols)
        n = rows * cols
        super().__init__({
            "ctrl": In(ControlBus(config)),
            "host": In(HostWordLink(config)),
            "north": Out(EdgeLink(cols)),
            "south": Out(EdgeLink(cols)),
            "west": Out(EdgeLink(rows)),
            "east": Out(EdgeLink(rows)),
            "bits": Out(n),
            "wbits": Out(n),
            "changed": Out(1),
            "stuck": Out(1),
            "stuck_map": Out(n),
        })
        #: Node components, ``nodes[r][c]`` (testbenches read their flags).
        self.nodes = [[Node(config) for _ in range(cols)] for _ in range(rows)]
        #: The RAM of the last elaboration (testbenches read its contents).
        self.memory = None

    def elaborate(self, platform):
        m = Module()
        config = self.config
        rows, cols = self.shape
        aw = config.address_width
        ctrl, node_ctrl, host = self.ctrl, self.ctrl.node, self.host

        # -- RAM: port A reads at raddr, port B reads and writes at waddr ------------------
        # ``no_rw_check``: no read that meets a write to its word is ever used (port B reads
        # the word it writes; tests/test_collisions.py checks the rest). Without it Yosys
        # keeps "old data" across the ports on the ECP5 by doubling the RAM (two DP16KD).
        m.submodules.ram = mem = memory.Memory(shape=RAM_WIDTH, depth=RAM_DEPTH, init=[],
                                               attrs={"no_rw_check": 1})
        self.memory = mem
        rd = mem.read_port()
        wr = mem.write_port()
        rb = mem.read_port()

        # -- Addresses: the array's one pair of Counters drives them (hdl/counters.py) ------
        # The nodes' writes are registered with their strobe and address (WRITE_STAGES): the
        # path from a neighbour's bit through the adder ends at a flip-flop next to the node,
        # not at the RAM. The copies of the strobe and address stay copies (hdl/bus_tree.py).
        stages = config.WRITE_STAGES
        write_q = delayed(m, node_ctrl.write, stages, name="write", replica=True)
        waddr_q = delayed(m, ctrl.waddr, stages, name="write_addr", replica=True)
        node_wdata = Signal(RAM_WIDTH)
        wdata_q = delayed(m, node_wdata, stages, name="write_data")
        # The controller reads port B at block entry: the Sat word in E0 (`enter`), the flag
        # word in E1; the nodes load them from the port's output register (`host_rdata`).
        entry = Signal()
        entered = delayed(m, ctrl.enter, 1, name="entered", replica=True)
        waddr = Signal(aw)
        m.d.comb += [
            entry.eq(ctrl.enter | entered),
            waddr.eq(Mux(write_q, waddr_q, Mux(entry, ctrl.waddr, host.addr))),
        ]
        raddr = ctrl.raddr

        # Port A's output goes through a register before the nodes (then the nodes' send
        # registers: READ_LATENCY = 3): the RAM's clock-to-out would otherwise be the first
        # 5.8 ns of a node's path (nextpnr-ecp5). The read counter runs as much earlier.
        rdata = Signal(RAM_WIDTH, reset_less=True)
        m.d.sync += rdata.eq(rd.data)
        # Port B's word is registered too (HOST_PORT_LATENCY = 2), for the host port (before
        # the array's read multiplexer) and for the nodes' block-entry loads alike: the RAM's
        # outputs each drive one register, which a vendor tool packs into the RAM.
        host_rdata = Signal(RAM_WIDTH, reset_less=True)
        m.d[{1: "comb", 2: "sync"}[HOST_PORT_LATENCY]] += host_rdata.eq(rb.data)
        m.d.comb += [
            rd.addr.eq(raddr),
            wr.addr.eq(waddr),
            rb.addr.eq(waddr),
            wr.en.eq(write_q | host.we),
            wr.data.eq(Mux(write_q, wdata_q, host.wdata)),
            host.rdata.eq(host_rdata),
        ]

        # -- Nodes and their links ----------------------------------------------------------
        def out_bit(r, c):
            return self.nodes[r][c].out.bit

        changed, stuck, bits = [], [], []
        for r in range(rows):
            for c in range(cols):
                i = r * cols + c
                node = self.nodes[r][c]
                m.submodules[f"node_{r}_{c}"] = node
                wiring.connect(m, wiring.flipped(node_ctrl), node.ctrl)
                m.d.comb += [
                    node.ram.rdata.eq(rdata[i]),
                    node.ram.ldata.eq(host_rdata[i]),
                    node_wdata[i].eq(node.ram.wdata),
                    node.north.bit.eq(out_bit(r - 1, c) if r > 0 else self.north.rx[c]),
                    node.south.bit.eq(out_bit(r + 1, c) if r + 1 < rows else self.south.rx[c]),
                    node.west.bit.eq(out_bit(r, c - 1) if c > 0 else self.west.rx[r]),
                    node.east.bit.eq(out_bit(r, c + 1) if c + 1 < cols else self.east.rx[r]),
                ]
                changed.append(node.changed)
                stuck.append(node.stuck)
                bits.append(node.out.bit)

        # -- Edges and status ---------------------------------------------------------------
        m.d.comb += [
            self.north.tx.eq(Cat(out_bit(0, c) for c in range(cols))),
            self.south.tx.eq(Cat(out_bit(rows - 1, c) for c in range(cols))),
            self.west.tx.eq(Cat(out_bit(r, 0) for r in range(rows))),
            self.east.tx.eq(Cat(out_bit(r, cols - 1) for r in range(rows))),
            self.bits.eq(Cat(bits)),
            self.wbits.eq(node_wdata[:rows * cols]),
            self.stuck_map.eq(Cat(stuck)),
            self.changed.eq(Cat(changed).any()),
            self.stuck.eq(Cat(stuck).any()),
        ]
        return m


class ClusterInstance(Elaboratable):
    """An instance of a separately generated cluster module, wired to ``cluster``'s ports.

    Amaranth writes one Verilog module per instance; the paper's array has 264 clusters of
    18 nodes, so the full design instantiates one generated ``module_name`` (the Verilog of
    :class:`Cluster`, written once) instead, which keeps the Verilog small and its
    generation fast. The port names are Amaranth's for a converted component: the signature
    paths joined by ``__``, plus ``clk`` and ``rst``.

    Parameters
    ----------
    cluster : Cluster
        Provides the port signals (its own ``elaborate`` is not used).
    module_name : str
        Name of the Verilog module of the cluster.
    """

    def __init__(self, cluster: Cluster, module_name: str):
        if not isinstance(cluster, Cluster):
            raise TypeError(f"cluster must be a Cluster, not {cluster!r}")
        self.cluster = cluster
        self.module_name = module_name
        # The cluster and its nodes only lend their port signals here: tell Amaranth that
        # their not being elaborated is intended.
        cluster._MustUse__silence = True
        for row in cluster.nodes:
            for node in row:
                node._MustUse__silence = True

    def elaborate(self, platform):
        m = Module()
        ports = {"i_clk": ClockSignal(), "i_rst": ResetSignal()}
        for path, member, value in self.cluster.signature.flatten(self.cluster):
            name = "__".join(str(p) for p in path)
            ports[("i_" if member.flow == In else "o_") + name] = value
        m.submodules.cluster = Instance(self.module_name, **ports)
        return m
