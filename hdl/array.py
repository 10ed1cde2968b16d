"""A one-block array of clusters and its block controller.

Two units, kept apart so that the next steps (border nodes, several blocks, increasing
precision, events) change one of them at a time:

- :class:`ArrayDatapath`: the grid of :class:`~hdl.cluster.Cluster` (``config.cluster_grid``),
  their edge links (outside the array nothing drives the edge inputs: 0 = obstacle), the
  Early and Cvg OR gates and the host word access (one cluster at a time).
- :class:`BlockController`: the sequencer of one block: enter the block, up to ``I``
  iterations with early stop, sweeps until a visit's first iteration is stable; status
  and the counters.
- :class:`Array` joins them and is the unit ``gen.verilog.write_unit(..., "array")`` writes.

Cycle accounting (``docs/architecture.md``; the constants live in :mod:`hdl.params`)
---------------------------------------------------------------------------------
A visit is ``E0 E1 E2`` (``BLOCK_ENTER_CYCLES`` = 3: Sat word, flag word, first read
address) then its iterations of ``p + 2`` cycles each. The cycle after an iteration is the
*decision* cycle: the nodes' changed flags are complete there, and the controller either goes
on (the cycle is cycle 0 of the next iteration, which was started speculatively: its first
write is two cycles later) or stops. When it stops, that cycle is the sweep's end
(``SWEEP_END_CYCLES`` = 1, one block = one visit per sweep). So a sweep costs
``SWEEP_END + BLOCK_ENTER + iterations * (p + 2)`` cycles, as the golden model counts. With
several blocks, the decision cycle of a visit that is not the last of its sweep becomes the
next visit's ``E0`` (``ctrl.enter`` may be high together with the speculative cycle 0, the
clusters support it), which keeps ``BLOCK_ENTER`` per visit.
"""

from __future__ import annotations

from amaranth.hdl import Array as ValueArray
from amaranth.hdl import Cat, Module, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.cluster import Cluster, ClusterInstance
from hdl.counters import attach_counters
from hdl.links import ArrayHostLink, ControlBus, join_edges
from hdl.params import MIN_PRECISION, HarmonicConfig

__all__ = ["ArrayDatapath", "BlockController", "Array", "COUNTER_WIDTH"]

#: Width of the status counters (cycles, iterations, sweeps).
COUNTER_WIDTH = 32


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

    Members
    -------
    ctrl : In(ControlBus)
        Broadcast to every cluster.
    host : In(ArrayHostLink)
        Word access to the RAM of cluster ``host.cluster``; ``host.we`` must only be high
        while the controller is idle (:class:`Array` gates it).
    changed : Out(1)
        OR of all changed flags (the paper's Early).
    stuck : Out(1)
        OR of all stuck flags (the paper's Cvg).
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
        wiring.connect(m, wiring.flipped(self.ctrl), *(cl.ctrl for cl in flat))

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

        # -- Host word access: address and data to all, write strobe and read mux by index --
        sel_q = Signal.like(host.cluster)   # read data is one cycle late, so is its select
        m.d.sync += sel_q.eq(host.cluster)
        for k, cl in enumerate(flat):
            m.d.comb += [
                cl.host.addr.eq(host.addr),
                cl.host.wdata.eq(host.wdata),
                cl.host.we.eq(host.we & (host.cluster == k)),
            ]
        m.d.comb += [
            host.rdata.eq(ValueArray(cl.host.rdata for cl in flat)[sel_q]),
            host.stuck.eq(ValueArray(cl.stuck_map for cl in flat)[host.cluster]),
            self.changed.eq(Cat(cl.changed for cl in flat).any()),
            self.stuck.eq(Cat(cl.stuck for cl in flat).any()),
        ]
        return m


class BlockController(wiring.Component):
    """Sequencer of one block: entry, iterations with early stop, sweeps, counters.

    Parameters
    ----------
    config : HarmonicConfig
        ``config.iters`` is ``I``; ``config.pmax`` bounds the precision.

    Members
    -------
    ctrl : Out(ControlBus)
        Block base (block 0), precision and phase strobes to the datapath.
    start : In(1)
        Start a run (when idle) at precision ``precision``.
    precision : In(precision_width)
        Precision of the run, sampled with ``start``
        (``MIN_PRECISION <= p <= pmax``; other values give an undefined result).
    changed_any : In(1)
        OR of the nodes' changed flags (valid in the decision cycle).
    busy : Out(1)
        A run is in progress.
    done : Out(1)
        High from the end of a run until the next ``start``.
    changed : Out(1)
        The last iteration changed the block.
    iter_end : Out(1)
        High in the decision cycle after every iteration (the RAM holds that iteration's
        values, the nodes latch their stuck flags).
    iterations, sweeps, cycles : Out(32)
        Iterations done (the stable ones included), sweeps done, clock cycles spent, since
        the last ``start``.
    """

    def __init__(self, config: HarmonicConfig):
        self.config = config = _check_config(config)
        super().__init__({
            "ctrl": Out(ControlBus(config)),
            "start": In(1),
            "precision": In(config.precision_width),
            "changed_any": In(1),
            "busy": Out(1),
            "done": Out(1),
            "changed": Out(1),
            "iter_end": Out(1),
            "iterations": Out(COUNTER_WIDTH),
            "sweeps": Out(COUNTER_WIDTH),
            "cycles": Out(COUNTER_WIDTH),
        })

    def elaborate(self, platform):
        m = Module()
        config = self.config
        ctrl, node = self.ctrl, self.ctrl.node

        p = Signal(config.precision_width, init=MIN_PRECISION)
        k = Signal(range(config.pmax + 2))          # cycle in the iteration, 0 .. p+1
        its = Signal(range(config.iters + 1))       # iterations done in this visit
        visit_changed = Signal()                    # the visit's first iteration changed
        block = Signal(range(config.n_blocks))      # always 0 here; several blocks later
        done = Signal()
        changed = Signal()
        iterations = Signal(COUNTER_WIDTH)
        sweeps = Signal(COUNTER_WIDTH)
        cycles = Signal(COUNTER_WIDTH)

        attach_counters(m, config, ctrl)
        m.d.comb += [
            ctrl.base.eq(block * config.words_per_block),
            ctrl.precision.eq(p),
            self.done.eq(done),
            self.changed.eq(changed),
            self.iterations.eq(iterations),
            self.sweeps.eq(sweeps),
            self.cycles.eq(cycles),
        ]

        with m.FSM(name="block_fsm") as fsm:
            with m.State("IDLE"):
                with m.If(self.start):
                    m.d.sync += [
                        p.eq(self.precision),
                        done.eq(0),
                        changed.eq(0),
                        iterations.eq(0),
                        sweeps.eq(0),
                        cycles.eq(0),
                    ]
                    m.next = "E0"

            # -- block entry: Sat word, flag word, first read address ---------------------
            with m.State("E0"):
                m.d.comb += ctrl.enter.eq(1)
                m.d.sync += [its.eq(0), k.eq(0)]
                m.next = "E1"
            with m.State("E1"):
                m.d.comb += node.load_sat.eq(1)
                m.next = "E2"
            with m.State("E2"):
                m.d.comb += [node.load_flag.eq(1), ctrl.restart.eq(1)]
                m.next = "ITER"

            # -- iterations: cycle k of p + 2 -----------------------------------------------
            with m.State("ITER"):
                decide = (k == 0) & (its != 0)
                m.d.comb += [
                    node.bit.eq(k < p),
                    node.first.eq(k == 0),
                    node.write.eq(k >= 2),
                    ctrl.restart.eq(k == p + 1),
                    node.latch.eq(decide),
                    self.iter_end.eq(decide),
                ]
                with m.If(k == p + 1):
                    m.d.sync += [k.eq(0), its.eq(its + 1), iterations.eq(iterations + 1)]
                with m.Else():
                    m.d.sync += k.eq(k + 1)
                with m.If(decide):
                    first_changed = Signal()
                    m.d.comb += first_changed.eq(
                        (its == 1) & self.changed_any | (its != 1) & visit_changed)
                    m.d.sync += changed.eq(self.changed_any)
                    with m.If(its == 1):
                        m.d.sync += visit_changed.eq(self.changed_any)
                    with m.If(~self.changed_any | (its == config.iters)):
                        # Stop: this cycle is the end of the sweep (one block per sweep).
                        m.d.sync += sweeps.eq(sweeps + 1)
                        with m.If(first_changed):
                            m.next = "E0"
                        with m.Else():
                            m.d.sync += done.eq(1)
                            m.next = "IDLE"

        busy = ~fsm.ongoing("IDLE")
        m.d.comb += self.busy.eq(busy)
        with m.If(busy):
            m.d.sync += cycles.eq(cycles + 1)
        return m


class Array(wiring.Component):
    """One-block array: :class:`ArrayDatapath` driven by :class:`BlockController`.

    Parameters
    ----------
    config : HarmonicConfig
        Array and cluster shapes, ``pmax``, ``iters``.

    Members
    -------
    start : In(1)
        Start a run at precision ``precision`` (ignored while busy).
    precision : In(precision_width)
        Run-time precision, ``MIN_PRECISION <= p <= pmax``.
    busy, done : Out(1)
        Run in progress; run finished (until the next ``start``).
    changed : Out(1)
        The last iteration changed the block.
    stuck_any : Out(1)
        Some node was stuck in the last iteration (the paper's Cvg; final after the run).
    iter_end : Out(1)
        Registered: high in the cycle after each iteration's decision cycle. The RAM still
        holds that iteration's result (the next iteration writes from its cycle 2 on) and
        ``changed``, ``stuck_any`` and the stuck flags describe it.
    iterations, sweeps, cycles : Out(32)
        Counters of the last run.
    host : In(ArrayHostLink)
        Word access to the cluster RAMs (writes ignored while busy) and the stuck flags.
    """

    def __init__(self, config: HarmonicConfig):
        self.config = config = _check_config(config)
        super().__init__({
            "start": In(1),
            "precision": In(config.precision_width),
            "busy": Out(1),
            "done": Out(1),
            "changed": Out(1),
            "stuck_any": Out(1),
            "iter_end": Out(1),
            "iterations": Out(COUNTER_WIDTH),
            "sweeps": Out(COUNTER_WIDTH),
            "cycles": Out(COUNTER_WIDTH),
            "host": In(ArrayHostLink(config)),
        })
        self.datapath = ArrayDatapath(config)
        self.controller = BlockController(config)

    def elaborate(self, platform):
        m = Module()
        m.submodules.datapath = dp = self.datapath
        m.submodules.controller = ctl = self.controller
        wiring.connect(m, ctl.ctrl, dp.ctrl)
        host = self.host
        # Registered, so that it never glitches (benches wait for its rising edge).
        m.d.sync += self.iter_end.eq(ctl.iter_end)
        m.d.comb += [
            ctl.start.eq(self.start),
            ctl.precision.eq(self.precision),
            ctl.changed_any.eq(dp.changed),
            self.busy.eq(ctl.busy),
            self.done.eq(ctl.done),
            self.changed.eq(ctl.changed),
            self.stuck_any.eq(dp.stuck),
            self.iterations.eq(ctl.iterations),
            self.sweeps.eq(ctl.sweeps),
            self.cycles.eq(ctl.cycles),
            dp.host.cluster.eq(host.cluster),
            dp.host.addr.eq(host.addr),
            dp.host.wdata.eq(host.wdata),
            dp.host.we.eq(host.we & ~ctl.busy),
            host.rdata.eq(dp.host.rdata),
            host.stuck.eq(dp.host.stuck),
        ]
        return m
