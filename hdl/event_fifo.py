"""The control's event FIFOs: a synchronous FIFO whose flags are registers.

Behaves cycle for cycle as :class:`amaranth.lib.fifo.SyncFIFO` (first-word fall-through,
``r_data`` valid while ``r_rdy``; a write is readable the cycle after it): the same ports, the
same level, the same data. The difference is where ``r_rdy`` and ``w_rdy`` come from. In
``SyncFIFO`` they compare the level with 0 and ``depth`` combinationally, and the control's
next-state logic, which reads ``r_rdy`` and decides ``r_en`` (and the held FIFOs' ``w_en``) in
the same cycle, put that comparison at the start of a critical path (the incoming FIFO's
level -> ``r_rdy`` -> the hold decision -> a held FIFO's level enable, 8.6 ns on the ECP5).
Here the flags are flip-flops set from the next level: "empty" and "full" next cycle follow
from this cycle's flags, "one entry" and "one free slot" (also registers) and the two
strobes, one LUT level after them.

The head ``r_data`` is a register too: the control's next state reads a bit of it (the
event's kind) in the cycle it decides to take it, and the LUT RAM's read behind the read
pointer was the start of a critical path (8.0 ns). The register takes the entry after the head
(read at a second pointer, ``consume + 1``, also a register) when the head is read, or the
written word when it goes into an empty FIFO, or into one whose only entry is being read.
"""

from __future__ import annotations

from amaranth.hdl import Module, Mux, Signal
from amaranth.lib import memory, wiring
from amaranth.lib.wiring import In, Out

__all__ = ["EventFIFO"]


class EventFIFO(wiring.Component):
    """Synchronous FIFO with registered ``r_rdy`` / ``w_rdy`` (module docstring).

    Parameters
    ----------
    width : int
        Bits of an entry.
    depth : int
        Entries (at least 2).

    Members
    -------
    w_data : In(width)
    w_en : In(1)
        Write ``w_data`` this cycle (ignored while not ``w_rdy``).
    w_rdy : Out(1)
        Not full (a register).
    r_data : Out(width)
        The oldest entry, valid while ``r_rdy``.
    r_en : In(1)
        Remove the oldest entry this cycle (ignored while not ``r_rdy``).
    r_rdy : Out(1)
        Not empty (a register).
    level : Out(range(depth + 1))
        Entries held.
    """

    def __init__(self, *, width: int, depth: int):
        if not isinstance(width, int) or width < 1:
            raise ValueError(f"width must be a positive integer, not {width!r}")
        if not isinstance(depth, int) or depth < 2:
            raise ValueError(f"depth must be an integer of at least 2, not {depth!r}")
        self.width, self.depth = width, depth
        super().__init__({
            "w_data": In(width), "w_en": In(1), "w_rdy": Out(1),
            "r_data": Out(width), "r_en": In(1), "r_rdy": Out(1),
            "level": Out(range(depth + 1)),
        })

    def elaborate(self, platform):
        m = Module()
        depth = self.depth
        level = Signal(range(depth + 1))
        r_rdy = Signal()                 # level != 0
        w_rdy = Signal(init=1)           # level != depth
        one = Signal()                   # level == 1
        one_free = Signal()              # level == depth - 1
        do_read = Signal()
        do_write = Signal()
        m.d.comb += [
            do_read.eq(self.r_en & r_rdy),
            do_write.eq(self.w_en & w_rdy),
            self.r_rdy.eq(r_rdy),
            self.w_rdy.eq(w_rdy),
            self.level.eq(level),
        ]

        m.submodules.storage = storage = memory.Memory(shape=self.width, depth=depth, init=[])
        w_port = storage.write_port()
        r_port = storage.read_port(domain="comb")
        produce = Signal(range(depth))
        consume = Signal(range(depth))
        after = Signal(range(depth), init=1 % depth)   # consume + 1: the entry after the head
        head = Signal(self.width)                      # the entry at `consume`
        m.d.comb += [
            w_port.addr.eq(produce), w_port.data.eq(self.w_data), w_port.en.eq(do_write),
            r_port.addr.eq(after), self.r_data.eq(head),
        ]
        with m.If(do_write):
            m.d.sync += produce.eq(_incr(produce, depth))
        with m.If(do_read):
            m.d.sync += [consume.eq(after), after.eq(_incr(after, depth))]
        # The head next cycle: the written word if the FIFO is empty after this cycle's read,
        # else the next entry on a read, else the same.
        with m.If(do_write & Mux(do_read, one, ~r_rdy)):
            m.d.sync += head.eq(self.w_data)
        with m.Elif(do_read):
            m.d.sync += head.eq(r_port.data)

        with m.If(do_write & ~do_read):
            m.d.sync += [level.eq(level + 1), r_rdy.eq(1), w_rdy.eq(~one_free),
                         one.eq(~r_rdy), one_free.eq(level == depth - 2)]
        with m.If(do_read & ~do_write):
            m.d.sync += [level.eq(level - 1), w_rdy.eq(1), r_rdy.eq(~one),
                         one.eq(level == 2), one_free.eq(~w_rdy)]
        return m


def _incr(value, depth: int):
    """``value + 1`` modulo ``depth`` (the pointers, as in ``SyncFIFO``)."""
    if depth & (depth - 1) == 0:
        return (value + 1)[:len(value)]
    return Mux(value == depth - 1, 0, value + 1)
