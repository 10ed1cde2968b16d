"""The whole design (paper, Fig. 2): node array, border nodes, control, decision, position,
host/robot interface.

::

                 +-------------------- host bus (hdl/host.py) --------------------+
                 |                         |                     |                 |
             schedule, start,         events (x, y)          robot (x, y)     RAM window
             counters, status              |                     |                 |
                 v                  Position -> FIFO        Position               |
             +---------+  ControlBus  +----------------------------------+         |
             | Control |------------->|  clusters of 3x6 nodes + RAMs    |<--------+
             +---------+              |  (ArrayDatapath)                 |
                 |  block             +----------------------------------+
                 v                        ^ edge bits       | node bits
             +---------+  edge values     |                 v
             | Border  |------------------+        window (robot node and its
             +---------+                           4 neighbours) -> Decision

The robot's window (:mod:`hdl.window`) is a tap per cluster over its nodes' bits and the bits
around them (two registered stages, column offset and row offset), a registered OR tree over
the taps and a register stage by the decision, so the decision module sees the five streams
``config.WINDOW_LATENCY`` cycles after the nodes do.
"""

from __future__ import annotations

from amaranth.hdl import Array as ValueArray
from amaranth.hdl import Cat, Const, Module, Mux, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In

from hdl.array import ArrayDatapath
from hdl.border import Border
from hdl.bus_tree import delayed
from hdl.control import Control
from hdl.decision import Decision
from hdl.host import HostBus, HostInterface
from hdl.params import HarmonicConfig
from hdl.position import Position, divmod_tables
from hdl.window import Window

__all__ = ["HarmonicTop"]

class HarmonicTop(wiring.Component):
    """Top level of the harmonic-control design.

    Parameters
    ----------
    config : HarmonicConfig

    cluster_module : str, optional
        Instantiate this Verilog module for every cluster instead of elaborating them
        (:class:`hdl.cluster.ClusterInstance`; ``gen/generate.py`` writes it once).

    Members
    -------
    bus : In(HostBus)
        Host/robot register bus (``hdl/host.py`` documents the register map).
    """

    def __init__(self, config: HarmonicConfig, *, cluster_module: str | None = None):
        if not isinstance(config, HarmonicConfig):
            raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
        self.config = config
        super().__init__({"bus": In(HostBus(config))})
        self.datapath = ArrayDatapath(config, cluster_module=cluster_module)
        self.border = Border(config, stages=config.BUS_TREE_STAGES)
        self.control = Control(config)
        self.host = HostInterface(config)

    def elaborate(self, platform):
        m = Module()
        c = self.config
        R, C = c.array
        cr, cc = c.cluster
        gr, gc = c.cluster_grid
        m.submodules.datapath = dp = self.datapath
        m.submodules.border = border = self.border
        m.submodules.control = ctl = self.control
        m.submodules.host = host = self.host
        m.submodules.window = window = Window(c)
        m.submodules.decision = decision = Decision(c)
        m.submodules.robot_position = robot_pos = Position(c)
        m.submodules.event_position = event_pos = Position(c, fraction=0)
        wiring.connect(m, wiring.flipped(self.bus), host.bus)

        # -- control bus, border nodes, Early and Cvg -------------------------------------
        # The clusters take the bus through copies of its registers (hdl/bus_tree.py), the
        # border's RAMs through a tree of their own, with the block they run in step.
        wiring.connect(m, ctl.bus, dp.ctrl)
        tree = c.BUS_TREE_STAGES
        wiring.connect(m, ctl.bus, border.ctrl)
        m.d.comb += [
            border.block_row.eq(ctl.block_row),
            border.block_col.eq(ctl.block_col),
            border.write_en.eq(ctl.border_write),
            border.clear.eq(ctl.border_clear),
            dp.north_in.eq(border.north),
            dp.south_in.eq(border.south),
            dp.west_in.eq(border.west),
            dp.east_in.eq(border.east),
            border.from_north.eq(dp.north_w),
            border.from_south.eq(dp.south_w),
            border.from_west.eq(dp.west_w),
            border.from_east.eq(dp.east_w),
            ctl.changed.eq(dp.changed),
            ctl.stuck.eq(dp.stuck),
        ]

        # -- RAM word port: the control while it applies an event, else the host ----------
        # Who drives the port is a register: the engine's first access reaches the RAM
        # 1 + BUS_LATENCY cycles after its take cycle, so the flag set in the take cycle is
        # early enough, and the event FIFO -> take -> owner path no longer runs into every
        # cluster's write enable. The port reaches the clusters through a tree as deep as the
        # bus's (hdl/array.py), so whatever passes here lands BUS_TREE_STAGES cycles later,
        # as the control's bus does a cycle after the FSM: the host's window is the control
        # stopped a cycle ago and the engine not the owner. A host access then lands before
        # the first access of a run that starts (the FSM's first bus cycle lands
        # BUS_LATENCY later) or of the engine (which the owner register already excludes),
        # and after the last access of a run that stopped.
        engine_port = delayed(m, ctl.ram_active, 1, name="engine_port")
        # Both terms registered apart (not their AND): the FSM state and the take stay one
        # register away from the host's write gate (a critical path at 9.1 ns).
        ram_free = Signal()
        m.d.comb += ram_free.eq(delayed(m, ctl.stopped, 1, name="ram_free_stopped")
                                & ~engine_port)
        with m.If(engine_port):
            m.d.comb += [
                dp.host.cluster.eq(ctl.ram.cluster),
                dp.host.addr.eq(ctl.ram.addr),
                dp.host.wdata.eq(ctl.ram.wdata),
                dp.host.we.eq(ctl.ram.we),
            ]
        with m.Else():
            m.d.comb += [
                dp.host.cluster.eq(host.ram.cluster),
                dp.host.addr.eq(host.ram.addr),
                dp.host.wdata.eq(host.ram.wdata),
                dp.host.we.eq(host.ram.we & ram_free),
            ]
        m.d.comb += [ctl.ram.rdata.eq(dp.host.rdata), host.ram.rdata.eq(dp.host.rdata),
                     host.ram.stuck.eq(dp.host.stuck), host.ram_free.eq(ram_free)]

        # -- host registers <-> control -----------------------------------------------------
        m.d.comb += [
            ctl.start.eq(host.start),
            ctl.decide.eq(host.decide),
            ctl.level_we.eq(host.level_we),
            ctl.level_index.eq(host.level_index),
            ctl.level_value.eq(host.level_value),
            ctl.n_levels_we.eq(host.n_levels_we),
            ctl.n_levels_value.eq(host.n_levels_value),
            host.status.eq(ctl.status),
            host.rising.eq(ctl.rising),
            host.stuck_any.eq(ctl.stuck_any),
            host.event_ready.eq(ctl.event_ready),
            host.precision.eq(ctl.precision),
            host.level.eq(ctl.level),
            host.cycles.eq(ctl.cycles),
            host.block_iterations.eq(ctl.block_iterations),
            host.sweeps.eq(ctl.sweeps),
            host.events.eq(ctl.events),
        ]
        m.d.comb += [host.levels[i].eq(ctl.levels[i]) for i in range(len(ctl.levels))]
        m.d.comb += host.n_levels.eq(ctl.n_levels)

        # -- events: (x, y) registered, -> position registered, -> (block, cluster, bit)
        # registered, then the FIFO (EVENT_INPUT_STAGES = 3) ----------------------------------
        in_x, in_y = Signal.like(host.event_x), Signal.like(host.event_y)
        in_kind, in_valid = Signal.like(host.event_kind), Signal()
        m.d.sync += [in_x.eq(host.event_x), in_y.eq(host.event_y),
                     in_kind.eq(host.event_kind), in_valid.eq(host.event_xy_valid)]
        # The event's cycle is the counter as the second stage takes it, carried along: the
        # host sees the EVENT_CYCLE of a one-stage path (the cycle after its write), the
        # control takes the event two cycles later (EVENT_LATENCY = EVENT_INPUT_STAGES).
        ev_cycle, at_cycle = Signal(32), Signal(32)
        m.d.sync += [ev_cycle.eq(ctl.cycles[:32]), at_cycle.eq(ev_cycle)]
        m.d.comb += [event_pos.x.eq(in_x), event_pos.y.eq(in_y)]
        # Second stage: the position module's outputs. Its comparisons and subtractions are
        # carry chains; the cluster and bit tables, their adders and the division of the
        # local column by the cluster width follow in the third stage.
        at_valid, at_inside = Signal(), Signal()
        at_kind = Signal.like(in_kind)
        at_block = Signal.like(event_pos.block)
        lx, ly = Signal.like(event_pos.local_x), Signal.like(event_pos.local_y)
        m.d.sync += [at_valid.eq(in_valid), at_inside.eq(event_pos.inside),
                     at_kind.eq(in_kind), at_block.eq(event_pos.block),
                     lx.eq(event_pos.local_x), ly.eq(event_pos.local_y)]
        ev_valid = Signal()
        # "A valid event inside the map" as one register: the FIFO's write is it and `w_rdy`
        # (the valid and the inside flags -> the write -> the FIFO's flags -> `w_rdy` was a
        # critical path at 6.45 ns, 4 levels, 12x18).
        ev_wanted = Signal()
        ev = Signal.like(ctl.event)
        # Flag-word address of every block: constants, so the event carries its address
        # (no product between the FIFO and the RAMs).
        tops = ValueArray(Const(b * c.words_per_block + c.flag_address, c.address_width)
                          for b in range(max(2, c.n_blocks)))
        # Cluster index and node bit as tables of the local row and column, then one add:
        # Yosys would otherwise spend a DSP multiplier on each product and build a divider
        # (carry chains, the critical path at 9.6 ns) for each // and % by the cluster shape.
        cluster_of_row = ValueArray(Const((y // cr) * gc, len(ev.cluster))
                                    for y in range(max(2, R)))
        bit_of_row = ValueArray(Const((y % cr) * cc, len(ev.bit)) for y in range(max(2, R)))
        cluster_of_col, bit_of_col = divmod_tables(lx, cc, C)
        m.d.sync += [
            ev_valid.eq(at_valid),
            ev_wanted.eq(at_valid & at_inside),
            ev.kind.eq(at_kind),
            ev.block.eq(at_block),
            ev.top.eq(tops[at_block]),
            ev.cluster.eq(cluster_of_row[ly] + cluster_of_col),
            ev.bit.eq(bit_of_row[ly] + bit_of_col),
        ]
        push = Signal()
        m.d.comb += [
            push.eq(ev_wanted & ctl.event_ready),
            ctl.event.eq(ev),
            ctl.event_valid.eq(push),
            host.event_pushed.eq(push),
            host.event_cycle.eq(at_cycle),
            host.event_dropped.eq(ev_valid & ~push),
        ]

        # -- robot position, window and decision ---------------------------------------------
        # The position module's outputs are registered: the window selects, the control and
        # the host's POSITION register take them from registers.
        m.d.comb += [robot_pos.x.eq(host.robot_x), robot_pos.y.eq(host.robot_y)]
        rp_block, rp_x, rp_y, rp_inside = (Signal.like(getattr(robot_pos, f), name=f"robot_{f}")
                                           for f in ("block", "local_x", "local_y", "inside"))
        m.d.sync += [rp_block.eq(robot_pos.block), rp_x.eq(robot_pos.local_x),
                     rp_y.eq(robot_pos.local_y), rp_inside.eq(robot_pos.inside)]
        m.d.comb += ctl.robot_block.eq(rp_block)
        m.d.comb += [
            window.bits.eq(dp.bits),
            window.north.eq(border.north), window.south.eq(border.south),
            window.west.eq(border.west), window.east.eq(border.east),
            window.x.eq(rp_x), window.y.eq(rp_y),
        ]
        # Registered as often as the window's selects, so that a pass takes a position write
        # in both or in neither (POSITION_LATENCY); the block changes at least five cycles
        # (E0 .. E4) before a pass starts.
        here = delayed(m, rp_inside & (rp_block == ctl.block), c.SELECT_LATENCY,
                       name="robot_here")
        # The window runs in step with the nodes: the control's pass strobes and `bit` go
        # through as many registers as the bus's tree.
        pass_start = delayed(m, ctl.pass_start, tree, name="window_pass_start")
        pass_cut = delayed(m, ctl.pass_cut, tree, name="window_pass_cut")
        start = Signal(c.WINDOW_LATENCY)
        m.d.sync += start.eq(Cat(pass_start & here, start[:-1]))
        # The decision cycle of a visit's last iteration also raises pass_start (a next
        # iteration starts there speculatively); only a pass that goes on is read, so the
        # robot never gets a decision made of the streams that follow the visit.
        # The `bit` strobe as the nodes take it; they send the bit a cycle later (their send
        # register). It is read in the pass's cycle 3 (start[2]): a pass that goes on sends
        # bit 4 next at every precision (p >= MIN_PRECISION = 5), a pass cut at its first
        # cycle sends nothing. A later cycle would miss the passes of p = 5 (their last bit
        # strobe is cycle 3). The decision registers its start (copies of it: it selects in
        # every serial stage) from `arm`, a cycle ahead: WINDOW_LATENCY - 5 registers after
        # that flag; the top's own copy, `decision_start`, marks the decision in flight.
        sending = delayed(m, ctl.bus.node.bit, tree, name="window_bit",
                          replica=True)
        goes_on = Signal()
        m.d.sync += goes_on.eq(start[2] & sending)
        arm = delayed(m, goes_on, c.WINDOW_LATENCY - 5, name="decision_arm")
        decision_start = Signal()
        m.d.sync += decision_start.eq(arm)
        # The decision samples the precision with `arm`, through a register of the top's: the
        # control's `p` reaches it as one net that may cross the chip. The sample is `p` of
        # cycle BUS_TREE_STAGES + 4 of the pass (pass_start is registered, then the tree,
        # `start`'s three and `goes_on`), and `p` changes only between sweeps: more than
        # p + 4 cycles after the sweep's last pass starts (its p + 2 cycles, the decision
        # cycle, SWEEP_END, SWEEP_NEXT), BLOCK_ENTER_CYCLES + 2 or more before the next pass
        # starts. So the sample is the pass's precision, as it was at the start's cycle.
        precision = delayed(m, ctl.precision, 1, name="decision_precision")
        # A pass cut after a visit's last iteration (its speculative start, hdl/control.py)
        # gives no decision: its cut, delayed like its start, marks the decision in flight,
        # and only unmarked ones are kept for the host.
        cut = Signal(c.WINDOW_LATENCY)
        m.d.sync += cut.eq(Cat(pass_cut, cut[:-1]))
        spoilt = Signal()
        with m.If(decision_start):
            m.d.sync += spoilt.eq(0)
        with m.If(cut[-1]):
            m.d.sync += spoilt.eq(1)
        keep = Signal()
        m.d.comb += keep.eq(decision.done & ~spoilt & ~cut[-1])
        dir_valid, dir_triangle = Signal(), Signal.like(decision.triangle)
        dir_dx, dir_dy = Signal.like(decision.dx), Signal.like(decision.dy)
        # Freshness: a position write reaches the window's selects and `here`
        # POSITION_LATENCY cycles after the host's write. `moved` is the write delayed to the
        # cycle before that: a pass starting then (or earlier) did not use the new position
        # and is marked stale, the next one is the first to use it, so a decision is fresh
        # exactly when its pass used the last position written.
        moved_at = Signal(c.POSITION_LATENCY - 1)
        m.d.sync += moved_at.eq(Cat(host.robot_moved, moved_at[:-1]))
        moved = Signal()
        m.d.comb += moved.eq(moved_at[-1])
        # Travels with `start`: no position write since the pass began (the decision is fresh).
        clean = Signal(c.WINDOW_LATENCY)
        m.d.sync += clean.eq(Mux(moved, 0, Cat(pass_start & here, clean[:-1])))
        dir_fresh = Signal()
        with m.If(keep):
            m.d.sync += dir_fresh.eq(decision.fresh & ~moved)
        with m.Elif(moved):
            m.d.sync += dir_fresh.eq(0)
        decisions = Signal(8)
        with m.If(keep):
            m.d.sync += [decisions.eq(decisions + 1), dir_valid.eq(decision.valid),
                         dir_triangle.eq(decision.triangle), dir_dx.eq(decision.dx),
                         dir_dy.eq(decision.dy)]
        m.d.comb += [
            decision.arm.eq(arm),
            decision.start_fresh.eq(clean[-1]),
            decision.moved.eq(moved),
            host.dir_fresh.eq(dir_fresh),
            decision.precision.eq(precision),
            decision.h.eq(window.h), decision.e.eq(window.e), decision.n.eq(window.n),
            decision.w.eq(window.w), decision.s.eq(window.s),
            host.dir_valid.eq(dir_valid),
            host.dir_triangle.eq(dir_triangle),
            host.dir_dx.eq(dir_dx),
            host.dir_dy.eq(dir_dy),
            host.decisions.eq(decisions),
            host.pos_block.eq(rp_block),
            host.pos_x.eq(rp_x),
            host.pos_y.eq(rp_y),
            host.pos_inside.eq(rp_inside),
        ]
        return m
