"""Host/robot interface: a word-addressed register bus that a board bridge can drive.

Bus protocol (all signals synchronous to ``clk``):

- write: ``addr``, ``wdata`` and ``we`` high for one cycle; done at that clock edge;
- read: ``addr`` and ``re`` high for one cycle; ``rdata`` is valid, with ``rvalid`` high,
  ``config.HOST_READ_LATENCY`` cycles later (every register and RAM word alike: 5 with one
  level of the bus's tree, ``hdl/params.py``); one read may
  start every cycle.

Register map (word addresses; ``R`` read, ``W`` write):

========  ====  ==============================================================================
address   mode  contents
========  ====  ==============================================================================
0x000     R     ``ID`` = 0x4841524D ("HARM")
0x001     R     ``CONFIG0``: array rows [7:0], cols [15:8], blocks rows [23:16], cols [31:24]
0x002     R     ``CONFIG1``: pmax [15:0], I [23:16], cluster rows [27:24], cols [31:28]
0x004     W     ``CONTROL``: bit 0 start a run, bit 1 decide (read pass when stopped)
0x005     R     ``STATUS``: [1:0] 0 idle 1 running 2 complete 3 incomplete; [2] rising;
                [3] stuck seen; [4] event FIFO has room; [5] RAM window usable;
                [6] an event was dropped (outside or FIFO full); [15:8] level;
                [31:16] precision
0x008     R     ``CYCLES_LO`` (reading it latches ``CYCLES_HI``)
0x009     R     ``CYCLES_HI``
0x00A     R     ``BLOCK_ITERATIONS``
0x00B     R     ``SWEEPS``
0x00C     R     ``EVENTS`` applied
0x010     W     ``EVENT``: x [15:0], y [29:16], kind [31:30] (0 set goal, 1 clear obstacle,
                2 set obstacle, 3 clear goal)
0x011     R     ``EVENT_CYCLE``: cycle counter when the last event entered the control FIFO
0x018     W/R   ``ROBOT_X`` (cells, ``POSITION_FRACTION`` fractional bits)
0x019     W/R   ``ROBOT_Y``
0x01A     W     ``ROBOT_OBSTACLE``: the robot reports an unknown obstacle at x [15:0],
                y [29:16] (a set-obstacle event)
0x01C     R     ``DIRECTION``: dx [15:0], dy [31:16] (signed)
0x01D     R     ``DECISION``: [0] valid, [2:1] triangle, [3] fresh (its pass began after the
                last ``ROBOT_X``/``ROBOT_Y`` write), [15:8] decisions made (mod 256)
0x01E     R     ``POSITION``: local X [7:0], local Y [15:8], block [23:16], [24] inside
0x020+i   W/R   ``LEVEL[i]``: precision of level i (i < 16)
0x030     W/R   ``N_LEVELS``
RAM       W/R   ``addr[MSB] = 1``: word ``addr[9:0]`` of cluster ``addr[MSB-1:10]`` (18 bits),
                only while ``STATUS[5]`` (the control is stopped)
========  ====  ==============================================================================
"""

from __future__ import annotations

from amaranth.hdl import Cat, Const, Module, Mux, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.control import COUNTER_WIDTHS, MAX_LEVELS
from hdl.links import ArrayHostLink
from hdl.params import DECISION_BITS, RAM_WIDTH, HarmonicConfig

__all__ = ["HostBus", "HostInterface", "REGISTERS", "ID_VALUE", "ram_address"]

ID_VALUE = 0x4841524D
REGISTERS = {
    "ID": 0x000, "CONFIG0": 0x001, "CONFIG1": 0x002, "CONTROL": 0x004, "STATUS": 0x005,
    "CYCLES_LO": 0x008, "CYCLES_HI": 0x009, "BLOCK_ITERATIONS": 0x00A, "SWEEPS": 0x00B,
    "EVENTS": 0x00C, "EVENT": 0x010, "EVENT_CYCLE": 0x011, "ROBOT_X": 0x018,
    "ROBOT_Y": 0x019, "ROBOT_OBSTACLE": 0x01A, "DIRECTION": 0x01C, "DECISION": 0x01D,
    "POSITION": 0x01E, "LEVEL": 0x020, "N_LEVELS": 0x030,
}


def address_width(config: HarmonicConfig) -> int:
    """Width of the bus address: RAM window flag, cluster index, word."""
    return 1 + max(1, (config.n_clusters - 1).bit_length()) + config.address_width


def ram_address(config: HarmonicConfig, cluster: int, word: int) -> int:
    """Bus address of ``word`` of ``cluster``'s RAM."""
    aw = address_width(config)
    return (1 << (aw - 1)) | (cluster << config.address_width) | word


class HostBus(wiring.Signature):
    """The host register bus, from the host's side.

    Members
    -------
    addr : Out(address_width)
    wdata : Out(32)
    we, re : Out(1)
    rdata : In(32)
        The answer to a read, in the cycle of ``rvalid`` (any value in other cycles).
    rvalid : In(1)
    """

    def __init__(self, config: HarmonicConfig):
        self.config = config
        super().__init__({
            "addr": Out(address_width(config)),
            "wdata": Out(32),
            "we": Out(1),
            "re": Out(1),
            "rdata": In(32),
            "rvalid": In(1),
        })

    def __eq__(self, other):
        return type(other) is HostBus and other.config == self.config

    def __hash__(self):
        return hash((HostBus, self.config))


class HostInterface(wiring.Component):
    """Register file and RAM window behind :class:`HostBus`.

    Parameters
    ----------
    config : HarmonicConfig

    Members
    -------
    bus : In(HostBus)
        The host.
    start, decide : Out(1)
        Strobes to the control.
    event, event_valid : Out
        Event (x, y already converted by the top) to the control FIFO: see ``event_xy``.
    event_xy_valid : Out(1)
        A host or robot event arrived: ``event_kind``, ``event_x``, ``event_y``.
    event_kind : Out(2)
    event_x, event_y : Out(16)
    event_pushed : In(1)
        The top pushed an event into the control FIFO this cycle (latch ``EVENT_CYCLE``).
    event_cycle : In(32)
        Cycle counter when the pushed event entered the top's first register stage (its
        ``EVENT_CYCLE``; the control sees it ``EVENT_LATENCY`` cycles later).
    event_dropped : In(1)
        The top dropped an event (outside the environment, or FIFO full).
    robot_x, robot_y : Out(16)
        Robot position registers.
    robot_moved : Out(1)
        ``ROBOT_X`` or ``ROBOT_Y`` is written in this cycle.
    level_we, level_index, level_value, n_levels_we, n_levels_value : Out
        Schedule writes.
    ram : Out(ArrayHostLink)
        RAM window to the array (only used while ``ram_free``).
    ram_free : In(1)
        The control is stopped and not applying an event.
    status, rising, stuck_any, event_ready, precision, level : In
    cycles, block_iterations, sweeps, events : In
        Status and counters of the control.
    dir_valid, dir_triangle, dir_dx, dir_dy, dir_fresh, decisions : In
        Last decision.
    pos_block, pos_x, pos_y, pos_inside : In
        Robot position module outputs.
    levels, n_levels : In
        Read-back of the schedule.
    """

    def __init__(self, config: HarmonicConfig):
        if not isinstance(config, HarmonicConfig):
            raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
        self.config = config
        pw = config.precision_width
        super().__init__({
            "bus": In(HostBus(config)),
            "start": Out(1),
            "decide": Out(1),
            "event_xy_valid": Out(1),
            "event_kind": Out(2),
            "event_x": Out(16),
            "event_y": Out(16),
            "event_pushed": In(1),
            "event_cycle": In(32),
            "event_dropped": In(1),
            "robot_x": Out(16),
            "robot_y": Out(16),
            "robot_moved": Out(1),
            "level_we": Out(1),
            "level_index": Out(range(MAX_LEVELS)),
            "level_value": Out(pw),
            "n_levels_we": Out(1),
            "n_levels_value": Out(range(MAX_LEVELS + 1)),
            "ram": Out(ArrayHostLink(config)),
            "ram_free": In(1),
            "status": In(2),
            "rising": In(1),
            "stuck_any": In(1),
            "event_ready": In(1),
            "precision": In(pw),
            "level": In(range(MAX_LEVELS)),
            "cycles": In(COUNTER_WIDTHS["cycles"]),
            "block_iterations": In(COUNTER_WIDTHS["block_iterations"]),
            "sweeps": In(COUNTER_WIDTHS["sweeps"]),
            "events": In(COUNTER_WIDTHS["events"]),
            "dir_valid": In(1),
            "dir_triangle": In(2),
            "dir_dx": In(DECISION_BITS + 1),
            "dir_dy": In(DECISION_BITS + 1),
            "dir_fresh": In(1),
            "decisions": In(8),
            "pos_block": In(8),
            "pos_x": In(8),
            "pos_y": In(8),
            "pos_inside": In(1),
            "levels": In(pw).array(MAX_LEVELS),
            "n_levels": In(range(MAX_LEVELS + 1)),
        })

    def elaborate(self, platform):
        m = Module()
        c = self.config
        bus = self.bus
        aw = address_width(c)
        is_ram = bus.addr[aw - 1]
        reg = bus.addr[: aw - 1]
        wd = bus.wdata

        # -- writes ------------------------------------------------------------------------
        robot_x = Signal(16)
        robot_y = Signal(16)
        dropped = Signal()
        m.d.comb += [self.robot_x.eq(robot_x), self.robot_y.eq(robot_y)]
        with m.If(self.event_dropped):
            m.d.sync += dropped.eq(1)
        with m.If(bus.we & ~is_ram):
            with m.Switch(reg):
                with m.Case(REGISTERS["CONTROL"]):
                    m.d.comb += [self.start.eq(wd[0]), self.decide.eq(wd[1])]
                    with m.If(wd[0]):
                        m.d.sync += dropped.eq(0)
                with m.Case(REGISTERS["EVENT"]):
                    m.d.comb += [self.event_xy_valid.eq(1), self.event_kind.eq(wd[30:32]),
                                 self.event_x.eq(wd[0:16]), self.event_y.eq(wd[16:30])]
                with m.Case(REGISTERS["ROBOT_OBSTACLE"]):
                    m.d.comb += [self.event_xy_valid.eq(1), self.event_kind.eq(2),
                                 self.event_x.eq(wd[0:16]), self.event_y.eq(wd[16:30])]
                with m.Case(REGISTERS["ROBOT_X"]):
                    m.d.sync += robot_x.eq(wd[0:16])
                    m.d.comb += self.robot_moved.eq(1)
                with m.Case(REGISTERS["ROBOT_Y"]):
                    m.d.sync += robot_y.eq(wd[0:16])
                    m.d.comb += self.robot_moved.eq(1)
                with m.Case(REGISTERS["N_LEVELS"]):
                    m.d.comb += [self.n_levels_we.eq(1), self.n_levels_value.eq(wd)]
                for i in range(MAX_LEVELS):
                    with m.Case(REGISTERS["LEVEL"] + i):
                        m.d.comb += [self.level_we.eq(1), self.level_index.eq(i),
                                     self.level_value.eq(wd)]

        # -- RAM window (read: ARRAY_PORT_LATENCY cycles, registered once more below) -------
        ram = self.ram
        m.d.comb += [
            ram.cluster.eq(bus.addr[c.address_width: aw - 1]),
            ram.addr.eq(bus.addr[: c.address_width]),
            ram.wdata.eq(wd[:RAM_WIDTH]),
            ram.we.eq(bus.we & is_ram & self.ram_free),
        ]

        # -- reads: registered register value, then the output stage -----------------------
        cycles_hi = Signal(32)
        event_cycle = Signal(32)
        with m.If(self.event_pushed):
            m.d.sync += event_cycle.eq(self.event_cycle)
        # The registers' multiplexer in two stages, each registered: the registers of a
        # 16-address bank (``reg >> 4``) in the read's cycle, the bank in the next (one 32:1
        # multiplexer was 10 levels, a 6.3 ns path at 12x18). Both stages are the first two
        # of the ARRAY_PORT_LATENCY stages every read takes, so a read is not slower.
        values = {REGISTERS["LEVEL"] + i: self.levels[i] for i in range(MAX_LEVELS)}
        for name, v in (
            ("ID", Const(ID_VALUE, 32)),
            ("CONFIG0", Const(c.rows | c.cols << 8 | c.blocks[0] << 16 | c.blocks[1] << 24,
                              32)),
            ("CONFIG1", Const(c.pmax | c.iters << 16 | c.cluster[0] << 24
                              | c.cluster[1] << 28, 32)),
            ("STATUS", Cat(self.status, self.rising, self.stuck_any, self.event_ready,
                           self.ram_free, dropped, Const(0, 1), self.level,
                           Const(0, 8 - len(self.level)), self.precision)),
            ("CYCLES_LO", self.cycles[:32]),
            ("CYCLES_HI", cycles_hi),
            ("BLOCK_ITERATIONS", self.block_iterations),
            ("SWEEPS", self.sweeps),
            ("EVENTS", self.events),
            ("EVENT_CYCLE", event_cycle),
            ("ROBOT_X", robot_x),
            ("ROBOT_Y", robot_y),
            ("DIRECTION", Cat(self.dir_dx, self.dir_dy)),
            ("DECISION", Cat(self.dir_valid, self.dir_triangle, self.dir_fresh, Const(0, 4),
                             self.decisions)),
            ("POSITION", Cat(self.pos_x, self.pos_y, self.pos_block, self.pos_inside)),
            ("N_LEVELS", self.n_levels),
        ):
            values[REGISTERS[name]] = v
        banks = {}
        for address, v in values.items():
            banks.setdefault(address >> 4, {})[address & 15] = v
        bank_q = {b: Signal(32, name=f"bank_q{b}") for b in banks}
        for b, regs in banks.items():
            with m.Switch(reg[:4]):
                for index, v in regs.items():
                    with m.Case(index):
                        m.d.sync += bank_q[b].eq(v)
                with m.Default():
                    m.d.sync += bank_q[b].eq(0)
        reg_q = Signal.like(reg)
        m.d.sync += reg_q.eq(reg)
        value = Signal(32)      # the register's value, a cycle after its address
        with m.Switch(reg_q[4:]):
            for b in banks:
                with m.Case(b):
                    m.d.comb += value.eq(bank_q[b])
        with m.If(bus.re & ~is_ram & (reg == REGISTERS["CYCLES_LO"])):
            m.d.sync += cycles_hi.eq(self.cycles[32:])

        # The RAM port answers ARRAY_PORT_LATENCY cycles after its address; a register's
        # value is staged as often, so every read takes HOST_READ_LATENCY cycles.
        re_q0, ram_q0 = Signal(name="re_q"), Signal(name="ram_q")
        m.d.sync += [re_q0.eq(bus.re), ram_q0.eq(is_ram)]
        value_q, re_q, ram_q = value, re_q0, ram_q0
        for i in range(c.ARRAY_PORT_LATENCY - 1):
            staged = (Signal(32, name=f"value_q{i}"), Signal(name=f"re_q{i}"),
                      Signal(name=f"ram_q{i}"))
            m.d.sync += [a.eq(b) for a, b in zip(staged, (value_q, re_q, ram_q))]
            value_q, re_q, ram_q = staged
        # `rdata` holds what it holds between answers (only the cycle of `rvalid` counts):
        # zeroing it unless `rvalid` was a reset of its 32 flip-flops from a LUT of `re_q` and
        # `ram_q`, which the placer put apart from both (24x36: 8.63 ns, two nets of 4.3 and
        # 2.7 ns, the critical path at 115.9 MHz).
        m.d.sync += [
            bus.rvalid.eq(re_q),
            bus.rdata.eq(Mux(ram_q, ram.rdata, value_q)),
        ]
        return m

