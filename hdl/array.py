"""The array of clusters, and the one-block array unit.

- :class:`ArrayDatapath`: the grid of :class:`~hdl.cluster.Cluster` (``config.cluster_grid``),
  their edge links (the array's outer edges take the border nodes' bits), the Early and Cvg
  OR gates and the host word access (one cluster at a time). The whole design
  (:class:`hdl.top.HarmonicTop`) surrounds it with the border nodes and the control.
- :class:`Array`: one block, the datapath driven by the whole design's
  :class:`~hdl.control.Control`; the unit ``hdl.emit.build_unit(config, "array")`` builds,
  which the array's tests run against the golden model.

The cycles a run spends are the control's, counted by the cycle model of ``hdl/params.py``
(``docs/architecture.md``): clear pass, level, then per sweep the visit of the one block
(``visit_cycles``) and the sweep end.
"""

from __future__ import annotations

from functools import reduce
from operator import or_

from amaranth.hdl import Array as ValueArray
from amaranth.hdl import Cat, Module, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.bus_tree import (BusStage, check_grid, cluster_order, delayed, fan_in, fan_out,
                          tree_parents)
from hdl.cluster import Cluster, ClusterInstance
from hdl.control import COUNTER_WIDTHS, STATUS, Control
from hdl.links import ArrayHostLink, ControlBus, join_edges
from hdl.params import ARRAY_READ_STAGES, HOST_PORT_LATENCY, HarmonicConfig

__all__ = ["ArrayDatapath", "Array", "read_groups"]


def read_groups(rows: int, cols: int) -> list[list[int]]:
    """Groups of the array's read multiplexer: squares of ``s`` x ``s`` clusters of a
    ``rows`` x ``cols`` cluster grid, ``s = round(n ** 0.25)`` for ``n`` clusters (about
    ``sqrt(n)`` groups of about ``sqrt(n)`` clusters), in raster order of the squares.

    Returns
    -------
    list of list of int
        Each group's clusters, raster indices ``i * cols + j``; every cluster in one group.
    """
    check_grid(rows, cols)
    side = max(1, round((rows * cols) ** 0.25))
    return [[i * cols + j for i in range(r0, min(rows, r0 + side))
             for j in range(c0, min(cols, c0 + side))]
            for r0 in range(0, rows, side) for c0 in range(0, cols, side)]


def _check_config(config) -> HarmonicConfig:
    if not isinstance(config, HarmonicConfig):
        raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
    return config


class ArrayDatapath(wiring.Component):
    """Clusters of one block, their links, the OR gates and the host word access.

    Parameters
    ----------
    config : HarmonicConfig
        ``config.cluster_grid`` clusters of ``config.cluster`` nodes.
    cluster_module : str, optional
        Instantiate this Verilog module for every cluster instead of elaborating them
        (:class:`hdl.cluster.ClusterInstance`).

    Members
    -------
    ctrl : In(ControlBus)
        The control's bus; every cluster takes it through a :class:`~hdl.bus_tree.BusStage`
        of its own, so the clusters see it ``config.BUS_TREE_STAGES`` cycles later.
    host : In(ArrayHostLink)
        Word access to the RAM of cluster ``host.cluster``, through a tree of copies like the
        bus's (``BUS_TREE_STAGES`` cycles); ``host.we`` must only be high while the clusters'
        port B is free (:class:`Array` and the top gate it).
    changed : Out(1)
        OR of all changed flags (the paper's Early), through a pipelined OR tree: what the
        nodes held ``config.flag_latency`` cycles before.
    stuck : Out(1)
        OR of all stuck flags (the paper's Cvg), through the same tree.
    cluster_changed : Out(n_clusters)
        Every cluster's OR of its changed flags, combinational (the one-block
        :class:`Array` reports the flags of the cycle itself).
    north_in, south_in : In(cols)
        Bits of the border nodes above and below the array (0 when undriven: obstacle).
    west_in, east_in : In(rows)
        Bits of the border nodes left and right of the array.
    north_w, south_w : Out(cols)
        RAM write bits of the first and last rows (long-range links to the border nodes).
    west_w, east_w : Out(rows)
        RAM write bits of the first and last columns.
    bits : Out(rows * cols)
        Every node's serial bit, row-major (for the decision module's window).
    """

    def __init__(self, config: HarmonicConfig, *, cluster_module: str | None = None):
        self.config = config = _check_config(config)
        if cluster_module is not None and not isinstance(cluster_module, str):
            raise TypeError(f"cluster_module must be a module name (str), not {cluster_module!r}")
        #: Verilog module to instantiate for every cluster (see ClusterInstance), or None.
        self.cluster_module = cluster_module
        R, C = config.array
        super().__init__({
            "ctrl": In(ControlBus(config)),
            "host": In(ArrayHostLink(config)),
            "changed": Out(1),
            "stuck": Out(1),
            "north_in": In(C),
            "south_in": In(C),
            "west_in": In(R),
            "east_in": In(R),
            "north_w": Out(C),
            "south_w": Out(C),
            "west_w": Out(R),
            "east_w": Out(R),
            "bits": Out(R * C),
            "cluster_changed": Out(config.n_clusters),
        })
        gr, gc = config.cluster_grid
        #: Cluster components, ``clusters[i][j]``.
        self.clusters = [[Cluster(config) for _ in range(gc)] for _ in range(gr)]

    def elaborate(self, platform):
        m = Module()
        gr, gc = self.config.cluster_grid
        host = self.host
        flat = [cl for row in self.clusters for cl in row]

        for i in range(gr):
            for j in range(gc):
                cluster = self.clusters[i][j]
                if self.cluster_module is not None:
                    cluster = ClusterInstance(cluster, self.cluster_module)
                m.submodules[f"cluster_{i}_{j}"] = cluster
        # The bus's tree (hdl/bus_tree.py): BUS_TREE_STAGES levels of one-register copies,
        # the last one copy per cluster, each fed by its parent copy. The trees take the
        # clusters along a Hilbert curve (`order[t]` is the t-th), so that a parent's children
        # lie together.
        order = cluster_order(gr, gc)
        stages = self.config.BUS_TREE_STAGES
        level = [wiring.flipped(self.ctrl)]
        for depth, parents in enumerate(tree_parents(len(flat), stages), start=1):
            copies = []
            for q, up in enumerate(parents):
                name = (f"bus_stage_{order[q] // gc}_{order[q] % gc}" if depth == stages
                        else f"bus_stage_l{depth}_{q}")
                m.submodules[name] = stage = BusStage(self.config, stages=1)
                wiring.connect(m, level[up], stage.i)
                copies.append(stage.o)
            level = copies
        for t, k in enumerate(order):
            wiring.connect(m, level[t] if stages else wiring.flipped(self.ctrl), flat[k].ctrl)

        # Neighbouring clusters see each other's edge nodes; the array's outer edges see the
        # border nodes (0 = obstacle when nothing drives them, as in a one-block array).
        cr, cc = self.config.cluster
        cl = self.clusters
        for i in range(gr):
            for j in range(gc):
                if i + 1 < gr:
                    join_edges(m, cl[i][j].south, cl[i + 1][j].north)
                if j + 1 < gc:
                    join_edges(m, cl[i][j].east, cl[i][j + 1].west)
        for j in range(gc):
            xs = slice(j * cc, (j + 1) * cc)
            m.d.comb += [cl[0][j].north.rx.eq(self.north_in[xs]),
                         cl[gr - 1][j].south.rx.eq(self.south_in[xs])]
        for i in range(gr):
            ys = slice(i * cr, (i + 1) * cr)
            m.d.comb += [cl[i][0].west.rx.eq(self.west_in[ys]),
                         cl[i][gc - 1].east.rx.eq(self.east_in[ys])]

        def node_bit(port, y, x):
            return getattr(cl[y // cr][x // cc], port)[(y % cr) * cc + x % cc]

        R, C = self.config.array
        m.d.comb += [
            self.north_w.eq(Cat(node_bit("wbits", 0, x) for x in range(C))),
            self.south_w.eq(Cat(node_bit("wbits", R - 1, x) for x in range(C))),
            self.west_w.eq(Cat(node_bit("wbits", y, 0) for y in range(R))),
            self.east_w.eq(Cat(node_bit("wbits", y, C - 1) for y in range(R))),
            self.bits.eq(Cat(node_bit("bits", y, x) for y in range(R) for x in range(C))),
        ]

        # -- Host word access: through a tree like the bus's, then the read multiplexer ------
        # Address and data reach every cluster through copies (BUS_TREE_STAGES registers,
        # hdl/bus_tree.py), the write strobe too, decoded for its cluster by the last copy:
        # one register drove every RAM's write data at 48 clusters (13 ns of routing).
        # Leaf t of these trees is cluster order[t], as in the bus's tree.
        def by_cluster(copies):
            out = [None] * len(flat)
            for t, k in enumerate(order):
                out[k] = copies[t]
            return out

        addrs = by_cluster(fan_out(m, host.addr, len(flat), name="host_addr", stages=stages))
        wdatas = by_cluster(fan_out(m, host.wdata, len(flat), name="host_wdata",
                                    stages=stages))
        # The write strobe's leaf copy is decoded for its cluster, and so is the read select:
        # bit 0 "write here", bit 1 "read here" (one tree for both).
        leaves = by_cluster(fan_out(
            m, Cat(host.we, host.cluster), len(flat), name="host_we", stages=stages,
            leaf=lambda t, up: Cat(up[0] & (up[1:] == order[t]), up[1:] == order[t])))
        for k, cl_k in enumerate(flat):
            m.d.comb += [cl_k.host.addr.eq(addrs[k]), cl_k.host.wdata.eq(wdatas[k]),
                         cl_k.host.we.eq(leaves[k][0])]
        # The clusters' words are BUS_TREE_STAGES + HOST_PORT_LATENCY cycles late. The read
        # multiplexer has ARRAY_READ_STAGES = 1 register. Each cluster gives its word only
        # when it is the one read ("read here", a copy of its own delayed as long as the word,
        # so the mask sits by its RAM); squares of clusters (read_groups) OR their masked
        # words into a register near them, and the port ORs the groups. Until December 2026
        # the groups were runs of clusters in raster order, multiplexed by selects copied per
        # group: at 30x72 a run was 48 nodes wide, and the RAMs' words on their way to it the
        # second most overused kind of net in router2's heatmap.
        if ARRAY_READ_STAGES != 1:
            raise ValueError(f"the array's read multiplexer has one register stage, not "
                             f"ARRAY_READ_STAGES = {ARRAY_READ_STAGES}")
        masked = []
        for k, cl_k in enumerate(flat):
            here = delayed(m, leaves[k][1], HOST_PORT_LATENCY, name=f"read_here_{k}",
                           replica=True)
            masked.append(cl_k.host.rdata & here.replicate(len(host.rdata)))
        picked = []
        for g, group in enumerate(read_groups(gr, gc)):
            word = Signal.like(host.rdata, name=f"read_group_{g}")
            m.d.sync += word.eq(reduce(or_, [masked[k] for k in group]))
            picked.append(word)
        m.d.comb += [
            host.rdata.eq(reduce(or_, picked)),
            host.stuck.eq(ValueArray(cl.stuck_map for cl in flat)[host.cluster]),
            self.cluster_changed.eq(Cat(cl.changed for cl in flat)),
        ]

        # -- Early and Cvg: pipelined OR trees ----------------------------------------------
        # 4752 flags in one combinational OR would be a dozen LUT levels and a chip-wide net
        # into the control's next state. One register per cluster, then `flag_tree_stages`
        # levels of at most FLAG_OR_FANIN inputs, each over a run of the trees' order (its
        # clusters lie together): `flag_latency` cycles, which the control waits for.
        for name in ("changed", "stuck"):
            level = []
            for t, k in enumerate(order):
                reg = Signal(name=f"{name}_or_0_{t}")
                m.d.sync += reg.eq(getattr(flat[k], name))
                level.append(reg)
            root = fan_in(m, level, name=f"{name}_or", stages=self.config.flag_tree_stages)
            m.d.comb += getattr(self, name).eq(root)
        return m




class Array(wiring.Component):
    """One-block array: :class:`ArrayDatapath` driven by :class:`~hdl.control.Control`.

    The control is the whole design's, so the array's tests see the schedule the whole design
    runs (clear pass, levels ``config.schedule``, sweeps, early stop, completion) on one block.
    What a single block does not need is left out:

    - no border nodes: with one block every border slot belongs to a block that does not
      exist, so the border RAMs would only ever read 0 (outside the environment is obstacle);
      the datapath's undriven edge inputs read the same 0 with no RAM and no logic;
    - no events and no decisions: the control's event input and ``decide`` are tied off
      (the event engine is tested on its own and in the whole design).

    Parameters
    ----------
    config : HarmonicConfig
        Array and cluster shapes, ``pmax``, ``schedule``, ``iters``; ``blocks`` must be
        ``(1, 1)``.

    Members
    -------
    start : In(1)
        Start a run from the map in the RAMs (flag and Sat words; the clear pass writes the
        value words); ignored while running.
    status : Out(2)
        :data:`hdl.control.STATUS` of the run.
    done : Out(1)
        The run has ended (complete or incomplete) and the clusters' last access is done
        (``BUS_TREE_STAGES`` cycles after the control stopped), until the next ``start``.
    iter_end : Out(1)
        Registered: high in the cycle after each iteration's decision cycle. The RAM still
        holds that iteration's result (the next iteration writes from its cycle 2 on) and
        ``changed``, ``stuck_any`` and the nodes' stuck flags describe it.
    changed : Out(1)
        Registered in every decision cycle: the last iteration changed the block.
    stuck_any : Out(1)
        Some node was stuck in the last iteration (the paper's Cvg; final after the run).
    precision : Out(precision_width)
        Precision of the current level.
    cycles, block_iterations, sweeps : Out
        The control's counters (:data:`hdl.control.COUNTER_WIDTHS`).
    host : In(ArrayHostLink)
        Word access to the cluster RAMs (writes ignored while running) and the stuck flags.
    """

    def __init__(self, config: HarmonicConfig):
        self.config = config = _check_config(config)
        if config.blocks != (1, 1):
            raise ValueError(f"the one-block array needs blocks (1, 1), not "
                             f"{config.blocks[0]}x{config.blocks[1]}")
        super().__init__({
            "start": In(1),
            "status": Out(2),
            "done": Out(1),
            "iter_end": Out(1),
            "changed": Out(1),
            "stuck_any": Out(1),
            "precision": Out(config.precision_width),
            "cycles": Out(COUNTER_WIDTHS["cycles"]),
            "block_iterations": Out(COUNTER_WIDTHS["block_iterations"]),
            "sweeps": Out(COUNTER_WIDTHS["sweeps"]),
            "host": In(ArrayHostLink(config)),
        })
        self.datapath = ArrayDatapath(config)
        self.control = Control(config)

    def elaborate(self, platform):
        m = Module()
        m.submodules.datapath = dp = self.datapath
        m.submodules.control = ctl = self.control
        wiring.connect(m, ctl.bus, dp.ctrl)
        host = self.host
        # The clusters run BUS_TREE_STAGES cycles behind the control's bus: the run is done
        # that much after the control stops. The host's port goes through a tree as deep, so
        # its writes may pass a cycle after the control stops (they land after the run's last
        # access) and until the cycle it starts (they land before the run's first).
        drained = delayed(m, ctl.stopped, self.config.BUS_TREE_STAGES, name="drained", init=1)
        port_free = delayed(m, ctl.stopped, 1, name="port_free", init=1)
        m.d.comb += [
            ctl.changed.eq(dp.changed),
            ctl.stuck.eq(dp.stuck),
            ctl.start.eq(self.start),
            self.status.eq(ctl.status),
            self.done.eq(((ctl.status == STATUS["complete"])
                          | (ctl.status == STATUS["incomplete"])) & drained),
            self.stuck_any.eq(dp.stuck),
            self.precision.eq(ctl.precision),
            self.cycles.eq(ctl.cycles),
            self.block_iterations.eq(ctl.block_iterations),
            self.sweeps.eq(ctl.sweeps),
        ]

        # The decision cycle is the nodes' latch strobe, as the clusters see it (after the
        # bus's tree). Both outputs are registered: the nodes clear their changed flags at
        # the end of that cycle, and benches wait for iter_end's rising edge, which must not
        # glitch.
        latch = delayed(m, ctl.bus.node.latch, self.config.BUS_TREE_STAGES, name="latch")
        with m.If(latch):
            m.d.sync += self.changed.eq(dp.cluster_changed.any())
        m.d.sync += self.iter_end.eq(latch)

        # -- host word access, while the control is stopped ----------------------------------
        m.d.comb += [
            dp.host.cluster.eq(host.cluster),
            dp.host.addr.eq(host.addr),
            dp.host.wdata.eq(host.wdata),
            dp.host.we.eq(host.we & port_free),
            host.rdata.eq(dp.host.rdata),
            host.stuck.eq(dp.host.stuck),
        ]
        return m
