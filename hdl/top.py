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

The robot's window is two registered multiplexer stages (rows, then columns) over the
array's bits and the border nodes' bits, so the decision module sees the five streams two
cycles after the nodes do.
"""

from __future__ import annotations

from amaranth.hdl import Array as ValueArray
from amaranth.hdl import Cat, Const, Module, Mux, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In

from hdl.array import ArrayDatapath
from hdl.border import Border
from hdl.control import Control
from hdl.decision import Decision
from hdl.host import HostBus, HostInterface
from hdl.params import HarmonicConfig
from hdl.position import Position

__all__ = ["HarmonicTop", "WINDOW_LATENCY"]

#: Register stages between the nodes' bits and the decision module.
WINDOW_LATENCY = 2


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
        self.border = Border(config)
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
        m.submodules.decision = decision = Decision(c)
        m.submodules.robot_position = robot_pos = Position(c)
        m.submodules.event_position = event_pos = Position(c, fraction=0)
        wiring.connect(m, wiring.flipped(self.bus), host.bus)

        # -- control bus, border nodes, Early and Cvg -------------------------------------
        wiring.connect(m, ctl.bus, dp.ctrl, border.ctrl)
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
        ram_free = Signal()
        m.d.comb += ram_free.eq(ctl.stopped & ~ctl.ram_active)
        with m.If(ctl.ram_active):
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

        # -- events: (x, y) -> (block, cluster, bit), one register stage, then the FIFO -----
        m.d.comb += [event_pos.x.eq(host.event_x), event_pos.y.eq(host.event_y)]
        ev_valid = Signal()
        ev_inside = Signal()
        ev = Signal.like(ctl.event)
        lx, ly = event_pos.local_x, event_pos.local_y
        m.d.sync += [
            ev_valid.eq(host.event_xy_valid),
            ev_inside.eq(event_pos.inside),
            ev.kind.eq(host.event_kind),
            ev.block.eq(event_pos.block),
            ev.cluster.eq((ly // cr) * gc + lx // cc),
            ev.bit.eq((ly % cr) * cc + lx % cc),
        ]
        push = Signal()
        m.d.comb += [
            push.eq(ev_valid & ev_inside & ctl.event_ready),
            ctl.event.eq(ev),
            ctl.event_valid.eq(push),
            host.event_pushed.eq(push),
            host.event_dropped.eq(ev_valid & ~push),
        ]

        # -- robot position, window and decision ---------------------------------------------
        m.d.comb += [robot_pos.x.eq(host.robot_x), robot_pos.y.eq(host.robot_y),
                     ctl.robot_block.eq(robot_pos.block)]
        # Padded bit matrix: border nodes around the array's node bits.
        zero = Const(0, 1)
        padded = [[zero] + [border.north[x] for x in range(C)] + [zero]]
        for y in range(R):
            padded.append([border.west[y]] + [dp.bits[y * C + x] for x in range(C)]
                          + [border.east[y]])
        padded.append([zero] + [border.south[x] for x in range(C)] + [zero])
        rows = [Cat(*row) for row in padded]
        yp = Signal(range(R + 2))
        xp = Signal(range(C + 2))
        m.d.comb += [yp.eq(robot_pos.local_y + 1), xp.eq(robot_pos.local_x + 1)]
        row_m, row_0, row_p = (Signal(C + 2, name=f"window_row_{n}") for n in ("n", "c", "s"))
        xq = Signal.like(xp)
        ym, ys = Signal.like(yp), Signal.like(yp)
        m.d.comb += [ym.eq(yp - 1), ys.eq(yp + 1)]
        m.d.sync += [
            row_m.eq(ValueArray(rows)[ym]),
            row_0.eq(ValueArray(rows)[yp]),
            row_p.eq(ValueArray(rows)[ys]),
            xq.eq(xp),
        ]
        xw, xe = Signal.like(xp), Signal.like(xp)
        m.d.comb += [xw.eq(xq - 1), xe.eq(xq + 1)]
        h, e, n, w, s = (Signal(name=f"window_{d}") for d in "hensw")
        m.d.sync += [
            h.eq(row_0.bit_select(xq, 1)),
            e.eq(row_0.bit_select(xe, 1)),
            w.eq(row_0.bit_select(xw, 1)),
            n.eq(row_m.bit_select(xq, 1)),
            s.eq(row_p.bit_select(xq, 1)),
        ]
        here = Signal()
        m.d.comb += here.eq(robot_pos.inside & (robot_pos.block == ctl.block_row * c.blocks[1]
                                                + ctl.block_col))
        start = Signal(WINDOW_LATENCY)
        m.d.sync += start.eq(Cat(ctl.pass_start & here, start[:-1]))
        # Travels with `start`: no position write since the pass began (the decision is fresh).
        clean = Signal(WINDOW_LATENCY)
        m.d.sync += clean.eq(Mux(host.robot_moved, 0, Cat(ctl.pass_start & here, clean[:-1])))
        decisions = Signal(8)
        with m.If(decision.done):
            m.d.sync += decisions.eq(decisions + 1)
        # The decision cycle of a visit's last iteration also raises pass_start (a next
        # iteration starts there speculatively); only a pass that goes on is read, so the
        # robot never gets a decision made of the streams that follow the visit.
        in_pass = Signal()
        m.d.comb += in_pass.eq(ctl.bus.node.bit)
        m.d.comb += [
            decision.start.eq(start[-1] & in_pass),
            decision.start_fresh.eq(clean[-1]),
            decision.moved.eq(host.robot_moved),
            host.dir_fresh.eq(decision.fresh),
            decision.precision.eq(ctl.precision),
            decision.h.eq(h), decision.e.eq(e), decision.n.eq(n),
            decision.w.eq(w), decision.s.eq(s),
            host.dir_valid.eq(decision.valid),
            host.dir_triangle.eq(decision.triangle),
            host.dir_dx.eq(decision.dx),
            host.dir_dy.eq(decision.dy),
            host.decisions.eq(decisions),
            host.pos_block.eq(robot_pos.block),
            host.pos_x.eq(robot_pos.local_x),
            host.pos_y.eq(robot_pos.local_y),
            host.pos_inside.eq(robot_pos.inside),
        ]
        return m
