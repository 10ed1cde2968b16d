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

Timing: ``HarmonicConfig.event_cycles()`` = 3 + 2 * (pmax + 1) cycles::

    take    (IDLE, ``take`` high) read the flag word
    FLAG    read the Sat word; the flag word's bit arrives
    SAT     the Sat word's bit arrives
    READ    read word w, w = 0 .. pmax              \\ pmax + 1 times
    WRITE   write word w with the node's bit set    /  (``done`` in the last, w = pmax)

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
    the array) and ``bit`` (node in the cluster word).
    """

    def __init__(self, config: HarmonicConfig):
        config = _check_config(config)
        super().__init__({
            "kind": 2,
            "block": range(max(2, config.n_blocks)),
            "cluster": range(max(2, config.n_clusters)),
            "bit": range(RAM_WIDTH),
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
        The event to apply, sampled in the cycle ``take`` is high.
    take : In(1)
        Start applying ``event``; this cycle is the event's first (only while not ``busy``).
    precision : In(precision_width)
        Current precision ``p`` (a cleared goal's value bits start at word ``pmax - p``).
    busy : Out(1)
        An event is being applied (from the cycle after ``take`` to ``done``).
    done : Out(1)
        Combinational: the event's last cycle (the flag word is written back).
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
        word = Signal(range(wpb + 1))            # word offset of the read-modify-write
        base = Signal(c.address_width)
        m.d.comb += [base.eq(ev.block * wpb), ram.cluster.eq(ev.cluster)]
        node_bit = ram.rdata.bit_select(ev.bit, 1)

        # -- the node's new bit in word `word` (the table of the module docstring) ---------
        kind = ev.kind
        applies = Signal()
        m.d.comb += applies.eq(
            (kind == EVENT_CODES["set_goal"]) | (kind == EVENT_CODES["set_obstacle"])
            | (kind == EVENT_CODES["clear_goal"]) & const & sat
            | (kind == EVENT_CODES["clear_obstacle"]) & const & ~sat)
        is_flag = word == c.flag_address
        upper = word >= (c.pmax - self.precision)   # a bit of the value at precision p
        pattern = Signal()
        with m.Switch(kind):
            with m.Case(EVENT_CODES["set_goal"]):
                m.d.comb += pattern.eq(1)
            with m.Case(EVENT_CODES["set_obstacle"]):
                m.d.comb += pattern.eq(is_flag)
            with m.Case(EVENT_CODES["clear_goal"]):
                m.d.comb += pattern.eq(~is_flag & upper)
            with m.Case(EVENT_CODES["clear_obstacle"]):
                m.d.comb += pattern.eq(0)
        mask = Const(1, RAM_WIDTH) << ev.bit
        new_word = Signal(RAM_WIDTH)
        m.d.comb += new_word.eq(Mux(applies,
                                    ram.rdata & ~mask | pattern.replicate(RAM_WIDTH) & mask,
                                    ram.rdata))

        # -- the read-modify-write sequence --------------------------------------------------
        with m.FSM(name="event_engine") as fsm:
            with m.State("IDLE"):
                with m.If(self.take):
                    # The flag word is read in the take cycle itself, from the event's port
                    # fields: that keeps the event at 3 + 2 * (pmax + 1) cycles.
                    m.d.comb += [self.ram_active.eq(1), ram.cluster.eq(self.event.cluster),
                                 ram.addr.eq(self.event.block * wpb + c.flag_address)]
                    m.d.sync += ev.eq(self.event)
                    m.next = "FLAG"
            with m.State("FLAG"):
                m.d.comb += [self.ram_active.eq(1), ram.addr.eq(base + c.sat_address)]
                m.d.sync += const.eq(node_bit)
                m.next = "SAT"
            with m.State("SAT"):
                m.d.comb += self.ram_active.eq(1)
                m.d.sync += [sat.eq(node_bit), word.eq(0)]
                m.next = "READ"
            with m.State("READ"):
                m.d.comb += [self.ram_active.eq(1), ram.addr.eq(base + word)]
                m.next = "WRITE"
            with m.State("WRITE"):
                m.d.comb += [self.ram_active.eq(1), ram.addr.eq(base + word),
                             ram.wdata.eq(new_word), ram.we.eq(1)]
                m.d.sync += word.eq(word + 1)
                with m.If(is_flag):
                    m.d.comb += self.done.eq(1)
                    m.next = "IDLE"
                with m.Else():
                    m.next = "READ"
        m.d.comb += self.busy.eq(~fsm.ongoing("IDLE"))
        return m
