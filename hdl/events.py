"""The event engine: a goal/obstacle change written into one node's words of a cluster RAM.

An event (SPEC section 2, "Dynamic changes") makes one node a goal or an obstacle, or frees
it. A node owns one bit of every word of its cluster's RAM (``hdl/params.py``, memory
layout), so an event is a read-modify-write of that bit in the flag word, the Sat word and
every value word of the node's block, through the array's host word port. The new bit depends
on the command, on the node's constant flag and Sat bit as read, and on the word::

    command          applies when        value words (bit a of W)      flag word
    set_goal         always              1                             1
    set_obstacle     always              0                             1
    clear_goal       node is a goal      1 from a = pmax - p on        0   (free, at 2^p - 1)
    clear_obstacle   node is an obstacle 0                             0   (free, at 0)

A cleared goal starts at the top so that the run falls from above, a cleared obstacle at 0 so
that it rises from below (the rule of SPEC section 2 needs the values on one side of their
update). The Sat word is a value word (bit ``pmax - 1``), so a goal's Sat bit is set with it.

Timing: ``HarmonicConfig.event_cycles()`` cycles, t = 0 the take cycle. The RAM port's
address, write strobe and data are registers, staged once more like the control bus's
register, then through the array port's tree (``BUS_TREE_STAGES``, as the bus's); the port's
word comes ``ARRAY_PORT_LATENCY`` cycles after its address (the tree, each cluster's port B
output register, the array's read multiplexer's register stage) and is registered again
before it is modified: what the engine sets in cycle t reaches the RAM in t + 1 + d (d =
``BUS_LATENCY``) and a word read comes back in t + 3 + r (r = d - ``BUS_TREE_STAGES`` +
``ARRAY_PORT_LATENCY`` - 1). The flag and Sat words are read first (set at t = 0, 1), then
word w is read (set at 2 + 2w, even) and written (set at 5 + r + hold + 2w, odd, ``hold``
in 0, 1), so they never meet at the port; ``done`` is high when the RAM writes the flag word
(w = pmax), in the last cycle. With d = 2 (the bus's tree, ``hdl/bus_tree.py``) and
``ARRAY_PORT_LATENCY`` = 4 (the port's tree included: r = 4, hold = 0): 11 + 2 * (pmax + 1)
cycles, as before the port had its tree (latency 3, two engine stages) and as with the
array port's latency 2 before its read multiplexer was registered (r = 3, hold = 1); 8 + 2 *
(pmax + 1) with d = 1 and latency 2 (r = 2), 3 + 2 * (pmax + 1) before the bus was
registered.

Which events are taken, when, and where the run goes afterwards is the control's rule
(:class:`hdl.control.Control`); the engine only applies the one event it is given.
"""

from __future__ import annotations

from amaranth.hdl import Const, Module, Mux, Signal
from amaranth.lib import data, wiring
from amaranth.lib.wiring import In, Out

from hdl.links import ArrayHostLink
from hdl.params import RAM_WIDTH, HarmonicConfig

__all__ = ["EventEngine", "EventLayout", "EVENT_CODES"]

#: Host command codes of the events (``docs/architecture.md``, Events). Codes 0 and 1 raise
#: the potential (bit 1 clear), 2 and 3 lower it.
EVENT_CODES = {"set_goal": 0, "clear_obstacle": 1, "set_obstacle": 2, "clear_goal": 3}


def _check_config(config) -> HarmonicConfig:
    if not isinstance(config, HarmonicConfig):
        raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
    return config


class EventLayout(data.StructLayout):
    """An event as the control stores it: command and node location.

    Fields: ``kind`` (2 bits, :data:`EVENT_CODES`), ``block``, ``cluster`` (raster index in
    the array), ``bit`` (node in the cluster word) and ``top``, the address of the block's
    flag word ``block * (pmax + 1) + pmax``, computed where the event enters (the top) so
    that no product lies on a path into the RAM addresses.
    """

    def __init__(self, config: HarmonicConfig):
        config = _check_config(config)
        super().__init__({
            "kind": 2,
            "block": range(max(2, config.n_blocks)),
            "cluster": range(max(2, config.n_clusters)),
            "bit": range(RAM_WIDTH),
            "top": config.address_width,
        })


class EventEngine(wiring.Component):
    """Applies one event to its node's words in the cluster RAM.

    Parameters
    ----------
    config : HarmonicConfig
        Memory layout (``pmax``, words per block) and the widths of the event fields.

    Members
    -------
    event : In(EventLayout)
        The event to apply, sampled in the cycle ``take`` is high (and in every other cycle
        while not ``busy``; only the take's sample is used).
    take : In(1)
        Start applying ``event``; this cycle is the event's first (only while not ``busy``).
    precision : In(precision_width)
        Current precision ``p`` (a cleared goal's value bits start at word ``pmax - p``).
    busy : Out(1)
        An event is being applied (from the cycle after ``take`` to ``done``).
    done : Out(1)
        The event's last cycle (the flag word is written back); a register.
    ram : Out(ArrayHostLink)
        Word access to the cluster RAMs.
    ram_active : Out(1)
        Combinational: ``ram`` is used in this cycle (the take cycle and while ``busy``).
    """

    def __init__(self, config: HarmonicConfig):
        self.config = config = _check_config(config)
        super().__init__({
            "event": In(EventLayout(config)),
            "take": In(1),
            "precision": In(config.precision_width),
            "busy": Out(1),
            "done": Out(1),
            "ram": Out(ArrayHostLink(config)),
            "ram_active": Out(1),
        })

    def elaborate(self, platform):
        m = Module()
        c = self.config
        ram, wpb = self.ram, c.words_per_block

        ev = Signal(EventLayout(c))              # the event being applied
        const = Signal()                         # the node's flags, as read before the change
        sat = Signal()
        # What the RAM port sees comes from registers (set the cycle before), and what it
        # returns is registered before it is used: no path runs from the RAM through the
        # array's read multiplexer and back into every RAM in one cycle.
        addr = Signal(c.address_width)
        we = Signal()
        wdata = Signal(RAM_WIDTH)
        rdata = Signal(RAM_WIDTH)                # the word whose address left 2 + r ago
        m.d.sync += rdata.eq(ram.rdata)
        # The port goes through as many more register stages as the control bus does
        # (BUS_LATENCY: one here like the control's register, then the array port's tree as
        # the bus's), so the RAMs see the engine's accesses in the order the control issued
        # them relative to the passes; the schedule below is shifted by as much.
        port = (addr, we, wdata)
        for i in range(c.BUS_LATENCY - c.BUS_TREE_STAGES):
            staged = tuple(Signal.like(sig, name=f"{sig.name}_stage_{i}") for sig in port)
            m.d.sync += [a.eq(b) for a, b in zip(staged, port)]
            port = staged
        m.d.comb += [ram.cluster.eq(ev.cluster), ram.addr.eq(port[0]), ram.we.eq(port[1]),
                     ram.wdata.eq(port[2])]
        # The node's bit as a one-hot mask, a register loaded with `ev`: the read word's bit
        # is an AND-OR with it and the write's merge uses it as is (`ev.bit`, a 6.9 ns net
        # and the 18:1 bit select behind it were the 24x36 design's critical path, 11.5 ns).
        mask = Signal(RAM_WIDTH)
        node_bit = (rdata & mask).any()

        # -- the node's new bit in word `word` (the table of the module docstring) ---------
        word = Signal(range(wpb + 1))            # word offset of the next write
        kind = ev.kind
        applies = Signal()
        m.d.comb += applies.eq(
            (kind == EVENT_CODES["set_goal"]) | (kind == EVENT_CODES["set_obstacle"])
            | (kind == EVENT_CODES["clear_goal"]) & const & sat
            | (kind == EVENT_CODES["clear_obstacle"]) & const & ~sat)
        is_flag = word == c.flag_address
        # The first word of the value at precision p, as a register: the subtraction in front
        # of the comparison was the critical path once the array's writes were registered.
        # `precision` changes only at a level change, cycles before an event is taken.
        first_value_word = Signal(range(c.pmax + 1))
        m.d.sync += first_value_word.eq(c.pmax - self.precision)
        upper = word >= first_value_word        # a bit of the value at precision p
        # The new bit of word `word`, as a register taken a cycle ahead of the write: `word`
        # changes only with a write and writes are two cycles apart (the comparison, the
        # command's case and the merge in one cycle were the 12x18 design's critical path,
        # 7.1 ns over 7 LUT levels from `first_value_word` into `wdata`).
        pattern = Signal()
        with m.Switch(kind):
            with m.Case(EVENT_CODES["set_goal"]):
                m.d.sync += pattern.eq(1)
            with m.Case(EVENT_CODES["set_obstacle"]):
                m.d.sync += pattern.eq(is_flag)
            with m.Case(EVENT_CODES["clear_goal"]):
                m.d.sync += pattern.eq(~is_flag & upper)
            with m.Case(EVENT_CODES["clear_obstacle"]):
                m.d.sync += pattern.eq(0)

        # -- the sequence (module docstring, Timing): cycle t of the event -----------------
        # The RAM sees at t + 1 + d what is set at t. Reads are set at even t, writes at odd
        # t, so they never meet at the port; a word read at t_r is back (registered) at
        # t_r + 3 + r, and its write is set at the next odd cycle, `hold` cycles later.
        d = c.BUS_LATENCY
        r = d - c.BUS_TREE_STAGES + c.ARRAY_PORT_LATENCY - 1
        hold = 2 * (-(-r // 2)) - r
        first_write = 5 + r + hold
        last_write = first_write + 2 * c.pmax  # the flag word (w = pmax)
        held = rdata
        for i in range(hold):
            later = Signal.like(held, name=f"rdata_hold_{i}")
            m.d.sync += later.eq(held)
            held = later
        new_word = Signal(RAM_WIDTH)
        m.d.comb += new_word.eq(Mux(applies, held & ~mask | pattern.replicate(RAM_WIDTH) & mask,
                                    held))
        t = Signal(range(self.config.event_cycles()))
        last = self.config.event_cycles() - 1
        busy = Signal()
        rnext = Signal(c.address_width)          # next word to read
        wnext = Signal(c.address_width)          # next word to write
        # The schedule's phases as registers, each set a cycle ahead (decoding `t` in front
        # of the address multiplexer was the critical path at 7.4 ns): `at_sat` and `at_base`
        # in t = 1, 2, `writes` from the first write to the last, `at_flag_bit` and
        # `at_sat_bit` when the flag and Sat words are back, `done` in the last cycle.
        at_sat, at_base, writes = Signal(), Signal(), Signal()
        at_flag_bit, at_sat_bit, done = Signal(), Signal(), Signal()
        m.d.sync += [
            at_sat.eq(~busy & self.take),
            at_base.eq(at_sat),
            at_flag_bit.eq(busy & (t == 2 + r)),
            at_sat_bit.eq(at_flag_bit),
            done.eq(busy & (t == last - 1)),
        ]
        with m.If(busy & (t == first_write - 1)):
            m.d.sync += writes.eq(1)
        with m.Elif(t == last_write):
            m.d.sync += writes.eq(0)
        m.d.sync += we.eq(0)
        with m.If(~busy):
            # The event and its first address load in every idle cycle, not only at a take:
            # the take (the control's state and the event FIFO's head) then enables two
            # registers, not every bit of `ev` and `addr` (a critical path at 8.5 ns).
            m.d.sync += [ev.eq(self.event), addr.eq(self.event.top),
                         mask.eq(Const(1, RAM_WIDTH) << self.event.bit)]
            with m.If(self.take):
                m.d.sync += [busy.eq(1), t.eq(1)]
        with m.Else():
            m.d.sync += t.eq(t + 1)
            with m.If(at_sat):                   # the Sat word next
                m.d.sync += addr.eq(ev.top - (c.flag_address - c.sat_address))
            with m.Elif(at_base):                # then word 0
                base = ev.top - c.flag_address
                m.d.sync += [addr.eq(base), rnext.eq(base + 1), wnext.eq(base), word.eq(0)]
            with m.Elif(~t[0]):                  # even t >= 4: read the next word
                m.d.sync += [addr.eq(rnext), rnext.eq(rnext + 1)]
            with m.Elif(writes):
                # Odd t: write word `word`. Exactly pmax + 1 writes: one more would put the
                # node's pattern into word 0 of the next block (the seed-6 miscount).
                m.d.sync += [addr.eq(wnext), wnext.eq(wnext + 1), we.eq(1),
                             wdata.eq(new_word), word.eq(word + 1)]
            with m.If(at_flag_bit):              # the flag word's bit is back
                m.d.sync += const.eq(node_bit)
            with m.If(at_sat_bit):               # the Sat word's bit
                m.d.sync += sat.eq(node_bit)
            with m.If(done):
                m.d.sync += busy.eq(0)
        m.d.comb += [
            self.busy.eq(busy),
            self.done.eq(done),
            self.ram_active.eq(self.take & ~busy | busy),
        ]
        return m
