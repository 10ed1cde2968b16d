"""The node module (paper, Fig. 3): Update, Stable, Maximum, Mem and Saturation.

One node holds one grid point of the block being computed. Its value lives in one bit column
of the cluster RAM (``docs/architecture.md``, memory layout); per iteration of ``p + 2``
cycles the node

- sends its own bit ``h_k`` (RAM bit, or Sat for a constant node) to its four neighbours,
  gated to 0 outside ``k < p`` (``ctrl.bit``) so that the neighbours' carries flush;
- **Update**: adds the four neighbour bits with :func:`hdl.serial.serial_add4`; sum bit
  ``s_k`` is written at bit ``k - 2`` (the cluster's write address runs two words behind the
  read address), which divides by 4;
- **Stable**: compares the written bit with ``h_{k-2}`` (own bit delayed two cycles) and sets
  ``changed``;
- **Maximum**: four LSB-first comparators :func:`hdl.serial.serial_greater` (neighbour >
  self) during the same pass; ``stuck = ~const & ~(gt_N | gt_E | gt_S | gt_W)`` is latched
  after the pass;
- **Mem and Saturation**: the constant flag and the Sat bit are registers loaded from the RAM
  at block entry (``load_sat``, ``load_flag`` with the word on ``ram.ldata``), or set by the
  control (``sel`` makes the node constant with value ``sat``); a constant node sends and
  writes Sat instead of the sum.
"""


from amaranth.hdl import Module, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.links import NodeControl, NodeRamLink, SerialLink
from hdl.params import HarmonicConfig
from hdl.serial import serial_add4, serial_greater

__all__ = ["Node"]


class Node(wiring.Component):
    """Bit-serial node module.

    Parameters
    ----------
    config : HarmonicConfig
        Configuration of the design (the node itself has no width parameter: everything is
        one bit wide and the precision is set at run time by the strobes).

    Members
    -------
    out : Out(SerialLink)
        The node's bit to its four neighbours (and, later, to the decision module).
    north, east, south, west : In(SerialLink)
        The neighbours' bits (0 when not driven: outside the environment = obstacle).
    ram : Out(NodeRamLink)
        The node's bit of the cluster RAM words (read on R, read and written on W).
    ctrl : In(NodeControl)
        Phase strobes of the controller.
    sel : In(1)
        Saturation order: make the node constant with value ``sat_in`` (kept until the next
        block entry reloads the flag from the RAM).
    sat_in : In(1)
        Sat value for ``sel`` (1 = goal, 0 = obstacle).
    changed : Out(1)
        Registered: a written bit differed from the stored one in the current iteration
        (complete in the cycle after the iteration, when ``ctrl.latch`` is high).
    stuck : Out(1)
        Registered: free node with no strictly greater neighbour in the last latched
        iteration.
    const : Out(1)
        Registered constant flag.
    sat : Out(1)
        Registered Sat bit.
    """

    out: Out(SerialLink())
    north: In(SerialLink())
    east: In(SerialLink())
    south: In(SerialLink())
    west: In(SerialLink())
    ram: Out(NodeRamLink())
    ctrl: In(NodeControl())
    sel: In(1)
    sat_in: In(1)
    changed: Out(1)
    stuck: Out(1)
    const: Out(1)
    sat: Out(1)

    def __init__(self, config: HarmonicConfig):
        if not isinstance(config, HarmonicConfig):
            raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
        self.config = config
        super().__init__()

    def elaborate(self, platform):
        m = Module()
        ctrl = self.ctrl

        # The flags keep the synchronous reset although they are loaded at block entry:
        # with it, Yosys (xc4v) puts each next-state function in one LUT4 instead of
        # splitting it into a CE and a D function (22 instead of 27 LUT4 per node).

        # -- Mem and Saturation ------------------------------------------------------------
        const = Signal()
        sat = Signal()
        with m.If(ctrl.load_flag):
            m.d.sync += const.eq(self.ram.ldata)
        with m.Elif(self.sel):
            m.d.sync += const.eq(1)
        with m.If(ctrl.load_sat):
            m.d.sync += sat.eq(self.ram.ldata)
        with m.Elif(self.sel):
            m.d.sync += sat.eq(self.sat_in)
        m.d.comb += [self.const.eq(const), self.sat.eq(sat)]

        # Own bit h_k: Sat for a constant node, else the RAM bit; 0 outside the word.
        h = Signal()
        m.d.comb += [
            h.eq(ctrl.bit & (const | self.ram.rdata) & (~const | sat)),
            self.out.bit.eq(h),
        ]

        # -- Update: serial sum of the four neighbours, written 2 bits lower ---------------
        s = serial_add4(m, self.north.bit, self.east.bit, self.south.bit, self.west.bit,
                        name="sum")
        wbit = Signal()
        m.d.comb += [
            wbit.eq(const & sat | ~const & s),
            self.ram.wdata.eq(wbit),
        ]

        # -- Stable: written bit vs stored bit (own bit two cycles ago) --------------------
        h_d1 = Signal(reset_less=True)
        h_d2 = Signal(reset_less=True)
        m.d.sync += [h_d1.eq(h), h_d2.eq(h_d1)]
        changed = Signal()
        m.d.sync += changed.eq(~ctrl.first & (changed | (ctrl.write & (wbit ^ h_d2))))
        m.d.comb += self.changed.eq(changed)

        # -- Maximum: LSB-first "neighbour > self" during the update pass ------------------
        gts = [serial_greater(m, link.bit, h, ctrl.first, name=f"gt_{d}")
               for d, link in (("n", self.north), ("e", self.east),
                               ("s", self.south), ("w", self.west))]
        higher = gts[0] | gts[1] | gts[2] | gts[3]
        stuck = Signal()
        with m.If(ctrl.latch):
            m.d.sync += stuck.eq(~const & ~higher)
        m.d.comb += self.stuck.eq(stuck)
        return m
