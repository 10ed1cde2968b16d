"""The node module (paper, Fig. 3): Update, Stable, Maximum, Mem and Saturation.

One node holds one grid point of the block being computed. Its value lives in one bit column
of the cluster RAM (``docs/architecture.md``, memory layout); per iteration of ``p + 2``
cycles the node

- sends its own bit ``h_k`` (RAM bit, or Sat for a constant node) to its four neighbours,
  gated to 0 outside ``k < p`` so that the neighbours' carries flush. ``h`` is a register
  (the node's send register, the last of ``READ_LATENCY`` stages): the RAM bit and the
  strobe ``ctrl.bit`` come a cycle before, so every path into a neighbour's adder starts at
  a flip-flop, not at the RAM through a LUT;
- **Update**: adds the four neighbour bits with :func:`hdl.serial.serial_add4`; sum bit
  ``s_k`` is written at bit ``k - 2`` (the cluster's write address runs two words behind the
  read address), which divides by 4;
- **Stable**: compares the written bit with ``h_{k-2}`` (own bit delayed two cycles) and sets
  ``changed``;
- **Maximum**: one serial equality flag, "all four neighbour words equal the node's word",
  during the same pass; ``stuck = ~const & equal`` is latched after the pass. This is the
  paper's "no strictly greater neighbour" wherever the node did not change in the pass
  (see below), which is the only place the control reads it;
- **Mem and Saturation**: the constant flag and the Sat bit are registers loaded from the RAM
  at block entry (``load_sat``, ``load_flag`` with the word on ``ram.ldata``); a constant
  node sends and writes Sat instead of the sum. Goals and obstacles change through the RAM
  (:mod:`hdl.events`), so the node has no Sel/Sat inputs of its own.

Why equality is enough for Maximum
-----------------------------------
The control reads the stuck flags only in a converged sweep (every block's first iteration
changed nothing, ``hdl/control.py``). A free node that did not change satisfies
``v = floor((N + E + S + W) / 4)``, so ``N + E + S + W >= 4v``. If no neighbour is greater
than ``v``, the sum is also ``<= 4v``, hence exactly ``4v`` with every neighbour ``<= v``:
all four equal ``v``. Conversely, four neighbours equal to ``v`` are not greater. So, for
every node that did not change, "no neighbour greater" == "all four neighbours equal", and
one flip-flop replaces the four LSB-first comparators. ``tests/test_stuck.py`` checks it
against the golden definition at every converged sweep on many maps. (Away from convergence
the flag is not the paper's stuck test and nothing reads it there.)

Area (Yosys ``synth_xilinx -family xc4v``, inside a cluster; ``make synth``): 12 LUT4 and
10 flip-flops.
"""


from amaranth.hdl import Module, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.links import NodeControl, NodeRamLink, SerialLink
from hdl.params import HarmonicConfig
from hdl.serial import SerialAllEqual, serial_add4_parts

__all__ = ["Node", "ChangedFlag"]


class ChangedFlag(wiring.Component):
    """Stable's flag: "a written bit differed" since the iteration's first bit.

    A module of its own so that synthesis keeps ``differs`` one LUT of the node and the next
    state another (merged, ABC spread the node's Stable logic over 15 LUT4 and 3 MUXF on the
    Virtex-4 instead of 12 LUT4).

    Members
    -------
    differs : In(1)
        A bit is written this cycle and differs from the stored one.
    first : In(1)
        The iteration's first cycle: the flag restarts (wins over ``differs``).
    changed : Out(1)
        Registered: ``differs`` was high since the last ``first``.
    """

    differs: In(1)
    first: In(1)
    changed: Out(1)

    def elaborate(self, platform):
        m = Module()
        # No global reset (`first` restarts it), no enable: the next state is a LUT on the
        # flip-flop's D input (see the node's Stable).
        changed = Signal(reset_less=True)
        m.d.sync += changed.eq(~self.first & (changed | self.differs))
        m.d.comb += self.changed.eq(changed)
        return m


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
    changed : Out(1)
        Registered: a written bit differed from the stored one in the current iteration
        (complete in the cycle after the iteration, when ``ctrl.latch`` is high).
    stuck : Out(1)
        Registered: free node whose four neighbour words all equal its own word in the last
        latched iteration; equal to "no strictly greater neighbour" when the node did not
        change in that iteration (module docstring).
    """

    out: Out(SerialLink())
    north: In(SerialLink())
    east: In(SerialLink())
    south: In(SerialLink())
    west: In(SerialLink())
    ram: Out(NodeRamLink())
    ctrl: In(NodeControl())
    changed: Out(1)
    stuck: Out(1)

    def __init__(self, config: HarmonicConfig):
        if not isinstance(config, HarmonicConfig):
            raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
        self.config = config
        super().__init__()

    def elaborate(self, platform):
        m = Module()
        ctrl = self.ctrl

        # -- Mem and Saturation: loaded at block entry (a flip-flop enable, no LUT) --------
        const = Signal(name="constant")
        sat = Signal()
        with m.If(ctrl.load_flag):
            m.d.sync += const.eq(self.ram.ldata)
        with m.If(ctrl.load_sat):
            m.d.sync += sat.eq(self.ram.ldata)

        # Own bit h_k: Sat for a constant node, else the RAM bit; 0 outside the word. A
        # register: `ctrl.bit` and the RAM bit come a cycle ahead (bit 0 in the last entry
        # cycle, after both flags are loaded: one LUT4).
        h = Signal()
        m.d.sync += h.eq(ctrl.bit & (const | self.ram.rdata) & (~const | sat))
        m.d.comb += self.out.bit.eq(h)

        # -- Update: serial sum of the four neighbours, written 2 bits lower ---------------
        n, e, s_, w = self.north.bit, self.east.bit, self.south.bit, self.west.bit
        s, s1, k1 = serial_add4_parts(m, n, e, s_, w, name="sum")
        wbit = Signal()
        m.d.comb += [
            wbit.eq(const & sat | ~const & s),
            self.ram.wdata.eq(wbit),
        ]

        # -- Stable: written bit vs stored bit (own bit two cycles ago) --------------------
        # Reset like `h` and the adder's carries (no enable, the global reset): on the ECP5
        # the two flip-flops of a slice share enable and reset, and reset-less ones found no
        # slice by their node (30x72: median 17 tiles from `h`, some across the chip).
        h_d1 = Signal()
        h_d2 = Signal()
        m.d.sync += [h_d1.eq(h), h_d2.eq(h_d1)]
        # A constant node writes Sat, which its stored bit already is: only a free node's
        # sum is compared. Cleared by `first` only (no global reset). The next state is a
        # LUT's output, not an enable: the ECP5 packs a flip-flop with the LUT on its D
        # input, so the flag stays by its node. (With `differs` as its enable and `first` as
        # its reset it needed no LUT, but no other flip-flop of a slice shares that enable:
        # at 30x72 the placer put it 12 tiles (median) from its cluster, and at 24x36 the
        # neighbour's bit -> the adder -> `differs` -> a flag 17 tiles off was the critical
        # path, 9.58 ns with 8.35 ns of routing.)
        m.submodules.stable = stable = ChangedFlag()
        m.d.comb += [stable.differs.eq(ctrl.write & ~const & (s ^ h_d2)),
                     stable.first.eq(ctrl.first),
                     self.changed.eq(stable.changed)]

        # -- Maximum: "all four neighbours equal the node" during the update pass ----------
        m.submodules.maximum = eq = SerialAllEqual()
        m.d.comb += [eq.s1.eq(s1), eq.k1.eq(k1), eq.d.eq(w), eq.y.eq(h),
                     eq.first.eq(ctrl.first), eq.clear.eq(const)]
        stuck = Signal()
        with m.If(ctrl.latch):
            m.d.sync += stuck.eq(eq.equal)
        m.d.comb += self.stuck.eq(stuck)
        return m
