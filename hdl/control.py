"""The control module: block-synchronous iteration, precision levels, completion, events.

It is the hardware twin of :class:`sim.golden.GoldenModel`: the same states in the same
order, spending exactly the cycles that ``hdl/params.py`` names (``docs/architecture.md``).

Sequence of a run (the FSM's states)::

    START      not counted: counters to 0, first level, clear pass from block 0
    E0 .. E4   block entry: Sat word, flag word, first read address (BLOCK_ENTER_CYCLES)
    PASS       p + 2 cycles: the clear pass of a block (Sat/0 to every value word) or an
               iteration; cycle ``flag_latency`` of the next iteration decides (early stop:
               no node changed, or I iterations done), when the nodes' changed flags of
               cycle 0 have come through the array's pipelined OR tree
    LEVEL      1 cycle: precision = schedule[level], a rising phase, the first sweep
    BOUNDARY   before every visit: a due event is applied (raising, rising phase) or held
               (HOLD_CYCLES); with none left, this cycle is E0 of the visit
    SWEEP_END, SWEEP_NEXT   SWEEP_END_CYCLES = 2: the last visit's stuck flags into a
               register, then converged? held events, completion, next level or restart
    HELD_RAISE, HELD_LOWER   held events applied at a converged sweep, one after the other
    DONE       counters stop; an event restarts the run at the current precision
    READ_SETUP .. READ_PASS  when stopped: one read-only pass over the robot's block

Every RAM address on the bus comes from registers: the block base is a register stepped by
``pmax + 1`` from block to block (and looked up in a table of constants for the robot's block),
never a product (``docs/architecture.md``, Timing).

Events are applied by :class:`hdl.events.EventEngine` (``HarmonicConfig.event_cycles()``). The state
that takes an event is the engine's take cycle; the control then waits in a state named after
where it goes when the engine is done: ``APPLY`` (back to BOUNDARY), ``APPLY_HELD_RAISE`` and
``APPLY_HELD_LOWER`` (the next held event of that kind, or a rising/falling sweep).
"""

from __future__ import annotations

from amaranth.hdl import Array as ValueArray
from amaranth.hdl import Module, Mux, Signal
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from hdl.bus_tree import delayed
from hdl.counters import attach_counters
from hdl.event_fifo import EventFIFO
from hdl.events import EventEngine, EventLayout
from hdl.links import ArrayHostLink, ControlBus
from hdl.params import HOST_PORT_LATENCY, MIN_PRECISION, HarmonicConfig

__all__ = ["Control", "MAX_LEVELS", "COUNTER_WIDTHS", "STATUS"]

#: Precision levels the schedule register file holds.
MAX_LEVELS = 16
#: Widths of the status counters.
COUNTER_WIDTHS = {"cycles": 48, "block_iterations": 32, "sweeps": 32, "events": 16}
#: Depth of the incoming and of each held event FIFO.
EVENT_FIFO_DEPTH = 16
#: Codes of the ``status`` output.
STATUS = {"idle": 0, "running": 1, "complete": 2, "incomplete": 3}


def _check_config(config) -> HarmonicConfig:
    if not isinstance(config, HarmonicConfig):
        raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
    if len(config.schedule) > MAX_LEVELS:
        raise ValueError(f"schedule has {len(config.schedule)} levels, more than the "
                         f"{MAX_LEVELS} the control holds")
    if config.WRITE_STAGES not in (0, 1):
        # One stage is covered by dropping the cut pass's write in its decision cycle.
        raise ValueError(f"WRITE_STAGES is {config.WRITE_STAGES}; the control handles 0 or 1")
    if config.READ_LATENCY != 3:
        # The clusters and border nodes are built with the three stages (RAM address, RAM
        # output register, send register); the control's restart and `bit` follow them.
        raise ValueError(f"READ_LATENCY is {config.READ_LATENCY}; the datapath has 3 stages")
    return config


class Control(wiring.Component):
    """Sequencer of the whole array.

    Parameters
    ----------
    config : HarmonicConfig

    Members
    -------
    bus : Out(ControlBus)
        Base, precision and strobes to the clusters and the border nodes, registered: one
        cycle after the FSM state that issues them (so are ``block_row``, ``block_col``,
        ``block``, ``border_write``, ``border_clear`` and ``pass_start``). The units take
        them through the bus tree (``hdl/bus_tree.py``), ``config.BUS_TREE_STAGES`` cycles
        later: the nodes see them ``config.BUS_LATENCY`` cycles after the FSM.
    block_row, block_col : Out
        Raster position of the block on the bus (for the border nodes).
    block : Out
        Raster index of the block on the bus (for the decision window).
    border_write, border_clear : Out(1)
        Border RAMs: write the neighbours' slots in this pass; clear the own slot.
    changed, stuck : In(1)
        OR of the nodes' changed and stuck flags through the array's OR tree: what the nodes
        held ``config.flag_latency`` cycles before (the nodes run ``BUS_LATENCY`` cycles
        behind the FSM).
    ram : Out(ArrayHostLink)
        Word access to the cluster RAMs for events (the top gives it to the host when idle).
    ram_active : Out(1)
        ``ram`` is driven by the control (an event is being applied).
    start : In(1)
        Start a run from zero (when idle or done; ignored while running).
    decide : In(1)
        When stopped: run one read-only pass over ``robot_block`` (fresh decision).
    robot_block : In
        Block of the robot (for ``decide``; registered by the top).
    event, event_valid : In
        An event (:class:`hdl.events.EventLayout`) pushed into the incoming FIFO.
    event_ready : Out(1)
        The incoming FIFO has room.
    level_we, level_index, level_value, n_levels_we, n_levels_value : In
        Writes to the schedule register file (initialised from ``config.schedule``).
    levels, n_levels : Out
        The schedule register file.
    status : Out(2)
        :data:`STATUS`: 0 idle, 1 running, 2 complete, 3 incomplete.
    rising, stuck_any : Out(1)
        Phase of the run; the last converged sweep saw stuck nodes.
    precision, level : Out
        Current precision and level index.
    cycles, block_iterations, sweeps, events : Out
        Counters (:data:`COUNTER_WIDTHS`).
    pass_cut : Out(1)
        The speculative pass that follows a visit's last iteration is cut here (its
        decision, if one started, is not a decision of the block).
    pass_start : Out(1)
        Cycle 0 of an iteration (or read-only pass) of block ``block_row/col``.
    stopped : Out(1)
        Idle or done: the host may use the RAM window (unless ``ram_active``).
    """

    def __init__(self, config: HarmonicConfig):
        self.config = config = _check_config(config)
        br, bc = config.blocks
        super().__init__({
            "bus": Out(ControlBus(config)),
            "block_row": Out(range(max(2, br))),
            "block_col": Out(range(max(2, bc))),
            "block": Out(range(max(2, config.n_blocks))),
            "border_write": Out(1),
            "border_clear": Out(1),
            "changed": In(1),
            "stuck": In(1),
            "ram": Out(ArrayHostLink(config)),
            "ram_active": Out(1),
            "start": In(1),
            "decide": In(1),
            "robot_block": In(range(max(2, config.n_blocks))),
            "event": In(EventLayout(config)),
            "event_valid": In(1),
            "event_ready": Out(1),
            "level_we": In(1),
            "level_index": In(range(MAX_LEVELS)),
            "level_value": In(config.precision_width),
            "n_levels_we": In(1),
            "n_levels_value": In(range(MAX_LEVELS + 1)),
            "status": Out(2),
            "rising": Out(1),
            "stuck_any": Out(1),
            "precision": Out(config.precision_width),
            "level": Out(range(MAX_LEVELS)),
            "cycles": Out(COUNTER_WIDTHS["cycles"]),
            "block_iterations": Out(COUNTER_WIDTHS["block_iterations"]),
            "sweeps": Out(COUNTER_WIDTHS["sweeps"]),
            "events": Out(COUNTER_WIDTHS["events"]),
            "pass_start": Out(1),
            "pass_cut": Out(1),
            "stopped": Out(1),
            "levels": Out(config.precision_width).array(MAX_LEVELS),
            "n_levels": Out(range(MAX_LEVELS + 1)),
        })

    def elaborate(self, platform):
        m = Module()
        c = self.config
        # The FSM and the counters drive `pre`; the bus and every output that the datapath
        # reads in step with it are registered once: the strobes leave the control from
        # flip-flops, not from its next-state logic, into the bus tree's copies
        # (hdl/bus_tree.py; BUS_LATENCY counts both).
        pre = ControlBus(c).create(path=("pre",))
        bus, node = pre, pre.node
        for (_, _, out), (_, _, value) in zip(ControlBus(c).flatten(self.bus),
                                              ControlBus(c).flatten(pre)):
            m.d.sync += out.eq(value)
        pass_start = Signal()
        pass_cut = Signal()
        pw, wpb = c.precision_width, c.words_per_block

        # -- schedule register file ------------------------------------------------------
        levels = ValueArray(Signal(pw, init=(c.schedule[i] if i < len(c.schedule) else c.pmax),
                                   name=f"level_{i}") for i in range(MAX_LEVELS))
        n_levels = Signal(range(MAX_LEVELS + 1), init=len(c.schedule))
        with m.If(self.level_we):
            m.d.sync += levels[self.level_index].eq(self.level_value)
        with m.If(self.n_levels_we):
            m.d.sync += n_levels.eq(self.n_levels_value)
        m.d.comb += [self.levels[i].eq(levels[i]) for i in range(MAX_LEVELS)]
        m.d.comb += self.n_levels.eq(n_levels)

        # -- state of the run and counters --------------------------------------------------
        level = Signal(range(MAX_LEVELS))
        p = Signal(pw, init=c.schedule[0])
        block = Signal(range(max(2, c.n_blocks)))
        brow = Signal(range(max(2, c.blocks[0])))
        bcol = Signal(range(max(2, c.blocks[1])))
        k = Signal(range(c.pmax + 3))            # cycle in a pass
        its = Signal(range(c.iters + 1))         # iterations done in this visit
        # ... compared as registers set with it: "some done", "one done", "all I done".
        its_some, its_one, its_all = Signal(), Signal(), Signal()
        sweep_changed = Signal()                 # a visit's first iteration or an event
        sweep_stuck = Signal()                   # Cvg of the sweep's first iterations
        sample_stuck = Signal()                  # this cycle: add the nodes' stuck flags
        rising = Signal(init=1)
        tainted = Signal()                       # a lowering event since the last clear
        stuck_any = Signal()
        status = Signal(2)
        clearing = Signal()                      # pass kind: clear pass
        reading = Signal()                       # pass kind: read-only decision pass
        cycles = Signal(COUNTER_WIDTHS["cycles"])
        block_iterations = Signal(COUNTER_WIDTHS["block_iterations"])
        sweeps = Signal(COUNTER_WIDTHS["sweeps"])
        events = Signal(COUNTER_WIDTHS["events"])
        base = Signal(c.address_width)           # block * (pmax + 1), kept in step with block
        # Block bases of the robot's block: a table of constants, not a multiplier.
        bases = ValueArray(Signal(c.address_width, init=b * wpb, name=f"block_base_{b}")
                           for b in range(max(2, c.n_blocks)))
        # The decision cycle: cycle `flag_latency` of the pass after an iteration (in the
        # FSM's count, BUS_LATENCY more), when the OR tree shows the changed flags the nodes
        # held in its cycle 0 (hdl/params.py).
        decide_k = c.decide_cycle

        # The next level's precision and whether there is one, as registers: the sweep end
        # would otherwise index the level file by a sum in front of `p` (8 LUT levels, the
        # critical path once the bus had its tree). The index `level + 1` is a register too
        # (the sum in front of the level file's multiplexer was a critical path at 7.9 ns).
        # The file's 16:1 multiplexer is two registered 4:1 stages (one was a critical path
        # at 6.8 ns): the four entries whose index has the low bits of `level + 1`, then the
        # one of them its high bits pick. They follow `level` and the file three cycles
        # late; the sweep end that reads them comes a block visit after either changes.
        level_up = Signal(range(MAX_LEVELS + 1))
        level_up_q = Signal.like(level_up)
        next_quad = [Signal(pw, name=f"next_p_{j}") for j in range(MAX_LEVELS // 4)]
        next_p = Signal(pw)
        more_levels = Signal()
        m.d.sync += [level_up.eq(level + 1), level_up_q.eq(level_up),
                     more_levels.eq(level_up < n_levels)]
        m.d.sync += [q.eq(ValueArray(levels[4 * j + i] for i in range(4))[level_up[:2]])
                     for j, q in enumerate(next_quad)]
        m.d.sync += next_p.eq(ValueArray(next_quad)[level_up_q[2:]])

        # The pass's precision and the values of `k` that the comparisons below look for, as
        # registers: they change at least two cycles before a pass uses them (a block entry
        # lies between), and comparing `k` with a register is shorter than with a sum. Each
        # is the value before the one it stands for (k + 1 == x is k == x - 1).
        pass_p = Signal(pw, init=c.pmax)
        # The pass's last cycle, k_last = p + 1; a clear pass runs WRITE_STAGES cycles past
        # its last write (hdl/params.py).
        before_last = Signal.like(k, init=c.pmax)
        # The next pass's first read address leaves READ_LATENCY cycles before its cycle 0
        # (the RAM's address and output registers), in the pass before or at block entry:
        # k_restart = p + 2 - READ_LATENCY.
        before_restart = Signal.like(k, init=c.pmax + 1 - c.READ_LATENCY)
        # The nodes send bit k + 1 while k + 1 < p.
        before_sends = Signal.like(k, init=c.schedule[0] - 2)
        m.d.sync += [pass_p.eq(Mux(clearing, c.pmax, p)),
                     before_last.eq(pass_p + Mux(clearing, c.WRITE_STAGES, 0)),
                     before_restart.eq(pass_p + 1 - c.READ_LATENCY),
                     before_sends.eq(p - 2)]

        # The pass counter's comparisons as registers, each set from k's next value: 0 at a
        # block entry and after a pass (every comparison's value at 0 is known: p >= 5), or
        # k + 1 in a pass (compared through the registers above, which do not change in a
        # pass). So no comparison of `k` runs into the strobes, the bus's write address or
        # the FSM (the critical paths at 7.3-7.7 ns). The FSM asks for the next value by
        # strobe: `k_zero` or `k_step`.
        assert MIN_PRECISION >= 3 and decide_k > 0 and c.READ_LATENCY < MIN_PRECISION + 2
        k_zero, k_step = Signal(), Signal()
        # The decision cycle's registers include what else the decision depends on but the
        # changed flag (the iteration count and the pass kind, which hold through a pass):
        # `changed` meets them in one LUT on its way into the FSM (a critical path at 6.8 ns).
        at_zero = {"first": 1, "sending": 1, "last": 0, "deciding": 0, "deciding_first": 0,
                   "deciding_last": 0, "writing": 0, "clear_tail": 0, "restart": 0}
        k_is_first = Signal(name="k_is_first", init=1)
        before_decide = (k == decide_k - 1) & ~clearing
        at_next = {"first": 0, "sending": k < before_sends, "last": k == before_last,
                   "deciding": before_decide & its_some,
                   "deciding_first": before_decide & its_one,
                   "deciding_last": before_decide & its_some & its_all,
                   "writing": ~k_is_first,
                   "clear_tail": k >= c.pmax + 1, "restart": k == before_restart}
        k_is = {name: Signal(name=f"k_is_{name}", init=v) for name, v in at_zero.items()
                if name != "first"}
        k_is["first"] = k_is_first
        with m.If(k_zero):
            m.d.sync += [k.eq(0)] + [reg.eq(at_zero[name]) for name, reg in k_is.items()]
        with m.Elif(k_step):
            m.d.sync += [k.eq(k + 1)] + [reg.eq(at_next[name]) for name, reg in k_is.items()]

        m.d.comb += [
            bus.base.eq(base),
            bus.precision.eq(pass_p),
            self.status.eq(status),
            self.rising.eq(rising),
            self.stuck_any.eq(stuck_any),
            self.precision.eq(p),
            self.level.eq(level),
            self.cycles.eq(cycles),
            self.block_iterations.eq(block_iterations),
            self.sweeps.eq(sweeps),
            self.events.eq(events),
        ]
        m.d.sync += [
            self.block.eq(block),
            self.block_row.eq(brow),
            self.block_col.eq(bcol),
            self.border_clear.eq(clearing),
            self.border_write.eq(~reading),
            self.pass_start.eq(pass_start),
            self.pass_cut.eq(pass_cut),
        ]

        # `cycles` counts while the status is "running" (from the first clear cycle to the
        # sweep end that stops the run) and in the cycle in which DONE takes an event: the
        # status register, not an OR of the counting states (the FSM state -> that OR -> the
        # counter's 48 enables was a critical path at 7.16 ns, 4 levels, 12x18).
        counting = Signal()                      # this cycle counts in `cycles`
        m.d.comb += counting.eq(status == STATUS["running"])
        with m.If(counting):
            m.d.sync += cycles.eq(cycles + 1)

        # Stuck flags of a first iteration: latched by the nodes in the decision cycle,
        # sampled in the next one, whatever state that is.
        m.d.sync += sample_stuck.eq(0)
        with m.If(sample_stuck):
            m.d.sync += sweep_stuck.eq(sweep_stuck | self.stuck)

        # One pair of address counters for every RAM of the array.
        attach_counters(m, c, bus)

        # -- blocks in raster order ---------------------------------------------------------
        def goto_block(b, row, col):
            return [block.eq(b), brow.eq(row), bcol.eq(col), base.eq(b * wpb)]

        # The next block in raster order and "this is the last block" as registers, a cycle
        # behind the block: moving on loads them, so no adder and no comparison of the block
        # runs into the block registers, the base and the FSM (the decision -> the next
        # block's row and base were critical paths at 7.6-7.7 ns). A block is left at least
        # BLOCK_ENTER_CYCLES after it was entered.
        up_block, up_row, up_col = Signal.like(block), Signal.like(brow), Signal.like(bcol)
        up_base = Signal.like(base)
        last_col = bcol == c.blocks[1] - 1
        m.d.sync += [up_block.eq(block + 1), up_col.eq(Mux(last_col, 0, bcol + 1)),
                     up_row.eq(Mux(last_col, brow + 1, brow)), up_base.eq(base + wpb)]

        def next_block():
            return [block.eq(up_block), bcol.eq(up_col), brow.eq(up_row), base.eq(up_base)]

        def start_sweep():
            return goto_block(0, 0, 0) + [sweep_changed.eq(0), sweep_stuck.eq(0)]

        last_block = Signal()
        m.d.sync += last_block.eq(block == c.n_blocks - 1)

        # The visit's iteration count's comparisons follow it (0 at block entry, +1 after
        # each iteration).
        def its_reset():
            return [its.eq(0), its_some.eq(0), its_one.eq(0), its_all.eq(0)]

        def its_step():
            return [its.eq(its + 1), its_some.eq(1), its_one.eq(~its_some),
                    its_all.eq(its == c.iters - 1)]

        # -- event FIFOs: incoming, held raising, held lowering ----------------------------
        width = EventLayout(c).size
        m.submodules.incoming_events = incoming = EventFIFO(width=width, depth=EVENT_FIFO_DEPTH)
        m.submodules.held_raising = held_raise = EventFIFO(width=width, depth=EVENT_FIFO_DEPTH)
        m.submodules.held_lowering = held_lower = EventFIFO(width=width, depth=EVENT_FIFO_DEPTH)
        m.d.comb += [
            incoming.w_data.eq(self.event.as_value()),
            incoming.w_en.eq(self.event_valid),
            self.event_ready.eq(incoming.w_rdy),
        ]
        head_raising = ~data.View(EventLayout(c), incoming.r_data).kind[1]
        # A held event reaches its FIFO a cycle after the hold, from registers: the hold
        # decision (state, the incoming head) no longer runs into the held FIFO's flags (a
        # critical path at 8.5 ns). The held FIFOs are read at a sweep end, a block visit
        # after any hold.
        hold_raise, hold_lower = Signal(), Signal()
        held_event = Signal(width)
        hold_raise_q = delayed(m, hold_raise, 1, name="hold_raise_q")
        hold_lower_q = delayed(m, hold_lower, 1, name="hold_lower_q")
        m.d.sync += held_event.eq(incoming.r_data)
        m.d.comb += [
            held_raise.w_en.eq(hold_raise_q), held_raise.w_data.eq(held_event),
            held_lower.w_en.eq(hold_lower_q), held_lower.w_data.eq(held_event),
        ]

        # What a sweep end does, but for the stuck check, as registers, at most one of them
        # set: converged (the sweep's changed flag), its held FIFOs, the next level and the
        # taint. None of them changes in a pass's last cycles (holds and takes happen at
        # block entries, the changed flag is set by the pass's first decision cycle, before
        # its cut) or in SWEEP_END, and SWEEP_NEXT follows it, so these registers, a cycle
        # behind, hold its values. The held FIFO's flag -> the sweep end's priority chain ->
        # the FSM was a critical path at 6.8 ns; the changed flag -> the outcome -> the FSM
        # (5 levels) one at 6.4 ns.
        after_sweep = {name: Signal(name=f"after_sweep_{name}") for name in
                       ("raise", "lower", "none", "level", "restart", "incomplete")}
        no_held = ~sweep_changed & ~held_raise.r_rdy & ~held_lower.r_rdy
        m.d.sync += [
            after_sweep["raise"].eq(~sweep_changed & held_raise.r_rdy),
            after_sweep["lower"].eq(~sweep_changed & ~held_raise.r_rdy & held_lower.r_rdy),
            after_sweep["none"].eq(no_held),
            after_sweep["level"].eq(no_held & more_levels),
            after_sweep["restart"].eq(no_held & ~more_levels & tainted),
            after_sweep["incomplete"].eq(no_held & ~more_levels & ~tainted),
        ]

        # -- event engine: read-modify-write of one node's words ---------------------------
        m.submodules.event_engine = engine = EventEngine(c)
        wiring.connect(m, wiring.flipped(self.ram), engine.ram)
        m.d.comb += [engine.precision.eq(p), self.ram_active.eq(engine.ram_active)]

        def take(source):
            """This cycle is the take cycle of the event at the head of ``source``."""
            return [source.r_en.eq(1), engine.take.eq(1)]

        def taken():
            """Registers of the take cycle: count the event; the sweep has changed."""
            return [events.eq(events + 1), sweep_changed.eq(1)]

        def entry_strobes(i, send):
            """Strobes of block entry cycle E<i> (i >= 1; E0 is ``enter``, the Sat word's
            address): the words of port B reach the nodes HOST_PORT_LATENCY cycles after
            their address (the Sat word's, then the flag word's), and the read counter
            restarts READ_LATENCY cycles before the pass's cycle 0."""
            last = i == c.BLOCK_ENTER_CYCLES - 1
            return [node.load_sat.eq(i == HOST_PORT_LATENCY),
                    node.load_flag.eq(i == HOST_PORT_LATENCY + 1),
                    bus.restart.eq(i == c.BLOCK_ENTER_CYCLES - c.READ_LATENCY),
                    # bit 0 of the pass, a cycle ahead (the nodes' send register)
                    node.bit.eq(send & last)]

        # "The state is HELD_RAISE / HELD_LOWER" as registers, set with the next state: they
        # read the held FIFOs and choose the engine's event, so no state decode runs into the
        # held FIFO's flags (FSM state -> r_en -> w_rdy was a critical path at 8.1 ns).
        in_held = {"RAISE": Signal(name="in_held_raise"), "LOWER": Signal(name="in_held_lower")}
        m.d.sync += [flag.eq(0) for flag in in_held.values()]

        def goto_held(kind):
            """Next state HELD_<kind>."""
            m.d.sync += in_held[kind].eq(1)
            m.next = f"HELD_{kind}"

        with m.FSM(name="control") as fsm:
            # -- start: counters to zero, clear pass --------------------------------------
            with m.State("IDLE"):
                with m.If(self.start):
                    m.next = "START"
                with m.Elif(self.decide):
                    m.next = "READ_SETUP"

            with m.State("START"):
                # Not counted: the run's cycle 0 is the first clear cycle.
                m.d.sync += [cycles.eq(0), block_iterations.eq(0), sweeps.eq(0),
                             events.eq(0), level.eq(0), p.eq(levels[0]), rising.eq(1),
                             tainted.eq(0), stuck_any.eq(0), status.eq(STATUS["running"])]
                m.d.sync += goto_block(0, 0, 0) + [clearing.eq(1)]
                m.next = "E0"

            # -- block entry (clear passes and visits) -------------------------------------
            with m.State("BOUNDARY"):
                with m.If(incoming.r_rdy & rising & head_raising):
                    m.d.comb += take(incoming)
                    m.d.sync += taken()
                    m.next = "APPLY"
                with m.Elif(incoming.r_rdy):
                    # Hold: one cycle, then look again.
                    m.d.comb += incoming.r_en.eq(1)
                    with m.If(head_raising):
                        m.d.comb += hold_raise.eq(1)
                    with m.Else():
                        m.d.comb += hold_lower.eq(1)
                with m.Else():
                    m.d.comb += [bus.enter.eq(1), k_zero.eq(1)]
                    m.d.sync += its_reset()
                    m.next = "E1"
            with m.State("E0"):                  # entry without event check (clear pass)
                m.d.comb += [bus.enter.eq(1), k_zero.eq(1)]
                m.d.sync += its_reset()
                m.next = "E1"
            for i in range(1, c.BLOCK_ENTER_CYCLES):
                with m.State(f"E{i}"):
                    m.d.comb += entry_strobes(i, ~clearing)
                    m.next = f"E{i + 1}" if i + 1 < c.BLOCK_ENTER_CYCLES else "PASS"

            # -- a pass: p + 2 cycles; the cycle after an iteration decides ----------------
            with m.State("PASS"):
                decide = k_is["deciding"]
                cut = k_is["deciding_last"] | decide & ~self.changed
                # After the I-th iteration the pass runs on only until the decision: it must
                # not write (a stable block may write, it writes back what it holds).
                last = its_all & ~clearing
                m.d.comb += [
                    # The nodes send bit k + 1 next cycle (their send register); after
                    # the pass's last cycle comes the next iteration's bit 0.
                    node.bit.eq((k_is["sending"] | k_is["last"]) & ~clearing),
                    node.first.eq(k_is["first"]),
                    # Not in a clear pass's extra cycles, nor in the decision cycle of a
                    # pass that is cut there (a stable block's write, a no-op): its
                    # registered write would meet the next block's entry read.
                    node.write.eq(k_is["writing"] & ~last & ~(clearing & k_is["clear_tail"])
                                  & ~(decide & ~self.changed)),
                    bus.restart.eq(k_is["restart"]),
                    node.latch.eq(k_is["first"] & its_some & ~clearing),
                    pass_start.eq(k_is["first"] & ~clearing),
                ]
                with m.If(k_is["last"]):
                    m.d.comb += k_zero.eq(1)
                    with m.If(clearing):
                        # Clear pass done: next block, or the first level.
                        with m.If(last_block):
                            m.d.sync += [clearing.eq(0), level.eq(0), p.eq(levels[0])]
                            m.next = "LEVEL"
                        with m.Else():
                            m.d.sync += next_block()
                            m.next = "E0"
                    with m.Else():
                        m.d.sync += its_step() + [block_iterations.eq(block_iterations + 1)]
                with m.Else():
                    m.d.comb += k_step.eq(1)
                with m.If(k_is["deciding_first"]):
                    m.d.sync += sample_stuck.eq(1)
                    with m.If(self.changed):
                        m.d.sync += sweep_changed.eq(1)
                with m.If(cut):
                    m.d.comb += pass_cut.eq(1)
                    with m.If(last_block):
                        m.next = "SWEEP_END"
                    with m.Else():
                        m.d.sync += next_block()
                        m.next = "BOUNDARY"

            # -- level: a new precision starts a rising phase ------------------------------
            with m.State("LEVEL"):
                m.d.sync += start_sweep() + [rising.eq(1)]
                m.next = "BOUNDARY"

            # -- sweep end: converged? held events, completion, next level -----------------
            # Two cycles (SWEEP_END_CYCLES): the last visit's stuck flags come through the OR
            # tree into `sweep_stuck` in the first, and the second decides from registers
            # only (the tree's output -> the outcome -> the FSM in one cycle was a critical
            # path at 6.8 ns).
            with m.State("SWEEP_END"):
                m.d.sync += sweeps.eq(sweeps + 1)
                m.next = "SWEEP_NEXT"
            with m.State("SWEEP_NEXT"):
                # The outcomes exclude each other (`after_sweep`, converged included): one
                # condition each, no priority chain in front of the state and the registers
                # they load.
                with m.If(sweep_changed):
                    m.d.sync += start_sweep()
                    m.next = "BOUNDARY"
                with m.Else():
                    m.d.sync += stuck_any.eq(sweep_stuck)
                with m.If(after_sweep["raise"]):
                    goto_held("RAISE")
                with m.If(after_sweep["lower"]):
                    goto_held("LOWER")
                with m.If(after_sweep["none"] & ~sweep_stuck):
                    m.d.sync += status.eq(STATUS["complete"])
                    m.next = "DONE"
                with m.If(after_sweep["level"] & sweep_stuck):
                    m.d.sync += [level.eq(level + 1), p.eq(next_p)]
                    m.next = "LEVEL"
                with m.If(after_sweep["restart"] & sweep_stuck):
                    # Values came down from above: restart from zero, first level.
                    m.d.sync += goto_block(0, 0, 0) + [clearing.eq(1), tainted.eq(0)]
                    m.next = "E0"
                with m.If(after_sweep["incomplete"] & sweep_stuck):
                    m.d.sync += status.eq(STATUS["incomplete"])
                    m.next = "DONE"

            # -- events: applied at a boundary, held ones at a converged sweep -------------
            with m.State("APPLY"):
                with m.If(engine.done):
                    m.next = "BOUNDARY"
            for kind, source, rising_after in (("RAISE", held_raise, 1),
                                               ("LOWER", held_lower, 0)):
                with m.State(f"HELD_{kind}"):
                    # The take: `source.r_en` is `in_held[kind]`, below.
                    m.d.comb += engine.take.eq(1)
                    m.d.sync += taken()
                    if not rising_after:
                        m.d.sync += tainted.eq(1)
                    m.next = f"APPLY_HELD_{kind}"
                with m.State(f"APPLY_HELD_{kind}"):
                    with m.If(engine.done & source.r_rdy):
                        goto_held(kind)
                    with m.Elif(engine.done):
                        # All held events of this kind applied: sweep up (or down) again.
                        m.d.sync += start_sweep() + [rising.eq(rising_after)]
                        m.next = "BOUNDARY"

            # -- done: the counters stop; an event restarts the run ------------------------
            with m.State("DONE"):
                # The block registers and the sweep's flags start over in every cycle here
                # (no state after DONE reads them before it sets them): the restart's
                # condition does not run into their enables (the incoming FIFO's flag ->
                # the restart -> the block registers was a critical path at 6.7 ns).
                m.d.sync += start_sweep()
                with m.If(incoming.r_rdy):
                    # Restart at this precision, rising or falling by the event's kind.
                    m.d.comb += [counting.eq(1)] + take(incoming)
                    m.d.sync += taken() + [rising.eq(head_raising), status.eq(STATUS["running"])]
                    with m.If(~head_raising):
                        m.d.sync += tainted.eq(1)
                    m.d.sync += sweep_changed.eq(0)   # after `taken()`: the sweep starts clean
                    m.next = "APPLY"
                with m.Elif(self.start):
                    m.next = "START"
                with m.Elif(self.decide):
                    m.next = "READ_SETUP"

            # -- read-only pass over the robot's block (decision when stopped) ---------------
            with m.State("READ_SETUP"):
                # Not counted: the robot's block and its base into the registers.
                m.d.comb += k_zero.eq(1)
                m.d.sync += [reading.eq(1), block.eq(self.robot_block),
                             brow.eq(self.robot_block // c.blocks[1]),
                             bcol.eq(self.robot_block % c.blocks[1]),
                             base.eq(bases[self.robot_block])]
                m.next = "READ_E0"
            with m.State("READ_E0"):
                m.d.comb += bus.enter.eq(1)
                m.next = "READ_E1"
            for i in range(1, c.BLOCK_ENTER_CYCLES):
                with m.State(f"READ_E{i}"):
                    m.d.comb += entry_strobes(i, 1)
                    m.next = f"READ_E{i + 1}" if i + 1 < c.BLOCK_ENTER_CYCLES else "READ_PASS"
            with m.State("READ_PASS"):
                m.d.comb += [node.bit.eq(k_is["sending"]), node.first.eq(k_is["first"]),
                             pass_start.eq(k_is["first"])]
                with m.If(k_is["last"]):
                    m.d.comb += k_zero.eq(1)
                    m.d.sync += reading.eq(0)
                    m.next = "STOPPED"
                with m.Else():
                    m.d.comb += k_step.eq(1)
            with m.State("STOPPED"):
                m.next = "DONE"
                with m.If(status == STATUS["idle"]):
                    m.next = "IDLE"
        # One flip-flop per state: every strobe, take and FIFO read starts at a state's own
        # register, not at a decode of the 5-bit state (all three critical paths of the
        # 12x18 design at 130-138 MHz started there). Yosys re-encodes on this attribute (the
        # sync domain's reset sets the first state); the ISE netlist has no attributes, its
        # XST script asks for one-hot FSMs (gen/ise.py).
        fsm.state.attrs["fsm_encoding"] = "one-hot"
        m.d.comb += self.stopped.eq(fsm.ongoing("IDLE") | fsm.ongoing("DONE"))
        # The engine's event: the head of the FIFO its state takes from, by the state alone
        # (the engine samples it in every idle cycle; the take only starts it).
        m.d.comb += [held_raise.r_en.eq(in_held["RAISE"]), held_lower.r_en.eq(in_held["LOWER"])]
        with m.If(in_held["RAISE"]):
            m.d.comb += engine.event.eq(held_raise.r_data)
        with m.Elif(in_held["LOWER"]):
            m.d.comb += engine.event.eq(held_lower.r_data)
        with m.Else():
            m.d.comb += engine.event.eq(incoming.r_data)
        return m
