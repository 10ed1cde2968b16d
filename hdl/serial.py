"""LSB-first bit-serial arithmetic of the node module.

Two operators:

- the four-input adder, as a *builder function* (:func:`serial_add4`,
  :func:`serial_add4_parts`) that adds its flip-flops to the caller's
  :class:`~amaranth.hdl.Module` and returns the sum bit, and as a
  :class:`~amaranth.lib.wiring.Component` (:class:`SerialAdder4`) for unit tests and for
  reuse elsewhere (border nodes, decision);
- the stuck test's equality flag, :class:`SerialAllEqual` ("all four neighbour streams
  equal the node's"), fed from the adder's first full adder.

The adder's three full adders are :class:`FullAdder` submodules, so each is a Verilog module
of its own. That is a hand mapping for Yosys: with the hierarchy kept, ABC maps every module
on its own, and a full adder is exactly two LUT3. Given the node as one flat module, ABC
merged the adder, the carry registers' inputs and the changed flag into 6- to 8-input
functions that ``synth_xilinx -family xc4v`` builds from LUT4s and MUXF5..F8 (a node of 32
LUT4 and 44 MUXF instead of 11 LUT4). The whole design writes the cluster module once
(:class:`hdl.cluster.ClusterInstance`), so this adds 54 small module definitions, not 14 000.

Both operators take one bit of each operand per clock cycle, least significant bit first, and
expect their inputs to be 0 outside a word (the senders gate their bits), which is what makes
the adder's carry empty itself and the equality flag hold its result between words.
"""


from amaranth.hdl import Module, Signal, Value
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

__all__ = ["FullAdder", "serial_add4", "serial_add4_parts", "SerialAllEqual", "SerialAdder4"]


def _maj(x, y, z):
    """Majority of three bits (the carry of a full adder)."""
    return (x & y) | (x & z) | (y & z)


class FullAdder(wiring.Component):
    """Combinational full adder: ``s = a ^ b ^ c``, ``carry = majority(a, b, c)``.

    A component, not an expression, so that it is a module of its own in the Verilog and
    synthesis maps it alone (module docstring).

    Members
    -------
    a, b, c : In(1)
        Operand bits.
    s, carry : Out(1)
        Sum and carry bits.
    """

    a: In(1)
    b: In(1)
    c: In(1)
    s: Out(1)
    carry: Out(1)

    def elaborate(self, platform):
        m = Module()
        m.d.comb += [self.s.eq(self.a ^ self.b ^ self.c),
                     self.carry.eq(_maj(self.a, self.b, self.c))]
        return m


def _full_adder(m: Module, name: str, a, b, c) -> FullAdder:
    m.submodules[name] = fa = FullAdder()
    m.d.comb += [fa.a.eq(a), fa.b.eq(b), fa.c.eq(c)]
    return fa


def serial_add4(m: Module, a, b, c, d, *, domain: str = "sync", name: str = "add") -> Value:
    """LSB-first sum of four serial bit streams, with a 2-bit carry register.

    Every cycle the four input bits and the carry ``C`` (0..3) are added; the sum bit is
    returned (combinational) and ``C <- total >> 1`` is registered. ``4 + 3 = 7`` fits in three
    bits, so two carry bits are enough. After the last bits of the operands the sum needs two
    more cycles of zero inputs to flush (the sum of four ``p``-bit words has ``p + 2`` bits),
    after which the carry is 0 again: no clear signal is needed between words.

    The sum is three :class:`FullAdder` submodules (``<name>_fa0`` .. ``<name>_fa2``) and two
    carry flip-flops: six LUT3 in all.

    Parameters
    ----------
    m : Module
        Module that receives the logic.
    a, b, c, d : Value
        One-bit operands (bit ``k`` of each word in cycle ``k``).
    domain : str
        Clock domain of the carry register.
    name : str
        Prefix of the carry signal and full adder names.

    Returns
    -------
    Value
        The sum bit of the current cycle (combinational).
    """
    return serial_add4_parts(m, a, b, c, d, domain=domain, name=name)[0]


def serial_add4_parts(m: Module, a, b, c, d, *, domain: str = "sync",
                      name: str = "add") -> tuple[Value, Value, Value]:
    """:func:`serial_add4` that also returns the first full adder's outputs.

    Returns
    -------
    (Value, Value, Value)
        The sum bit, ``a ^ b ^ c`` and the majority of ``a, b, c``. The node reuses the last
        two: ``a``, ``b`` and ``c`` are equal exactly when those two are, which makes its
        neighbour-equality test one LUT4 (:mod:`hdl.node`).
    """
    c0 = Signal(name=f"{name}_carry0")
    c1 = Signal(name=f"{name}_carry1")
    fa0 = _full_adder(m, f"{name}_fa0", a, b, c)              # a + b + c = 2 k1 + s1
    fa1 = _full_adder(m, f"{name}_fa1", fa0.s, d, c0)          # s1 + d + c0 = 2 k2 + s
    # total >> 1 = k1 + k2 + c1: the third full adder gives the new 2-bit carry.
    fa2 = _full_adder(m, f"{name}_fa2", fa0.carry, fa1.carry, c1)
    m.d[domain] += [c0.eq(fa2.s), c1.eq(fa2.carry)]
    return fa1.s, fa0.s, fa0.carry


class SerialAllEqual(wiring.Component):
    """LSB-first "four streams all equal ``y``" flag, from the first full adder of
    :func:`serial_add4_parts` (its ``s1``, ``k1``) and the fourth stream ``d``.

    ``a``, ``b`` and ``c`` are equal exactly when their sum bit equals their majority, so
    the mismatch of one cycle is one LUT4 of ``(s1, k1, d, y)``. The flag restarts at bit 0
    (``first``), clears at any mismatch (the flip-flop's synchronous reset) and holds between
    words, where every stream is 0. ``clear`` forces it to 0 (a constant node). A module of
    its own so that synthesis does not merge ``y``'s logic into the mismatch LUT.

    Members
    -------
    s1, k1 : In(1)
        ``a ^ b ^ c`` and majority of ``a, b, c``.
    d, y : In(1)
        The fourth stream and the reference stream.
    first : In(1)
        High with bit 0 of a new word.
    clear : In(1)
        Hold the flag at 0.
    equal : Out(1)
        Registered: all four streams equalled ``y`` on every bit since ``first``.
    """

    s1: In(1)
    k1: In(1)
    d: In(1)
    y: In(1)
    first: In(1)
    clear: In(1)
    equal: Out(1)

    def elaborate(self, platform):
        m = Module()
        mismatch = Signal()
        m.d.comb += mismatch.eq(~((self.s1 == self.k1) & (self.k1 == self.d)
                                  & (self.d == self.y)))
        # No global reset: it would be a fifth input of the reset function.
        equal = Signal(reset_less=True)
        with m.If(mismatch):
            m.d.sync += equal.eq(0)
        with m.Else():
            m.d.sync += equal.eq((self.first | equal) & ~self.clear)
        m.d.comb += self.equal.eq(equal)
        return m


class SerialAdder4(wiring.Component):
    """Component form of :func:`serial_add4`.

    Members
    -------
    a, b, c, d : In(1)
        Operand bits, LSB first, 0 outside a word.
    s : Out(1)
        Sum bit of the current cycle (combinational).
    """

    a: In(1)
    b: In(1)
    c: In(1)
    d: In(1)
    s: Out(1)

    def elaborate(self, platform):
        m = Module()
        m.d.comb += self.s.eq(serial_add4(m, self.a, self.b, self.c, self.d))
        return m
