"""LSB-first bit-serial arithmetic of the node module.

Two operators, each given twice:

- as a *builder function* (:func:`serial_add4`, :func:`serial_greater`) that adds its few
  gates and flip-flops to the caller's :class:`~amaranth.hdl.Module` and returns the result
  signal. The node module uses these, so a node is one flat Verilog module: the paper's array
  has 4752 nodes, and five extra tiny modules per node would be 24 000 module definitions in
  the generated Verilog (Amaranth writes one definition per instance) for no gain in area.
- as a :class:`~amaranth.lib.wiring.Component` (:class:`SerialAdder4`, :class:`SerialGreater`)
  that wraps the builder, for unit tests and for reuse elsewhere (border nodes, decision).

Both operators take one bit of each operand per clock cycle, least significant bit first, and
expect their inputs to be 0 outside a word (the senders gate their bits), which is what makes
the adder's carry empty itself and the comparator hold its result between words.
"""


from amaranth.hdl import Module, Signal, Value
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

__all__ = ["serial_add4", "serial_greater", "SerialAdder4", "SerialGreater"]


def _maj(x, y, z):
    """Majority of three bits (the carry of a full adder)."""
    return (x & y) | (x & z) | (y & z)


def serial_add4(m: Module, a, b, c, d, *, domain: str = "sync", name: str = "add") -> Value:
    """LSB-first sum of four serial bit streams, with a 2-bit carry register.

    Every cycle the four input bits and the carry ``C`` (0..3) are added; the sum bit is
    returned (combinational) and ``C <- total >> 1`` is registered. ``4 + 3 = 7`` fits in three
    bits, so two carry bits are enough. After the last bits of the operands the sum needs two
    more cycles of zero inputs to flush (the sum of four ``p``-bit words has ``p + 2`` bits),
    after which the carry is 0 again: no clear signal is needed between words.

    The sum is written as three full adders rather than ``a + b + c + d + carry`` so that
    synthesis sees plain LUT logic instead of carry-chain adders of width 3.

    Parameters
    ----------
    m : Module
        Module that receives the logic.
    a, b, c, d : Value
        One-bit operands (bit ``k`` of each word in cycle ``k``).
    domain : str
        Clock domain of the carry register.
    name : str
        Prefix of the carry signal names.

    Returns
    -------
    Value
        The sum bit of the current cycle (combinational).
    """
    c0 = Signal(name=f"{name}_carry0")
    c1 = Signal(name=f"{name}_carry1")
    # The partial sums are kept as wires: without this, ABC rebuilds the adder as wide
    # popcount functions of the four inputs (26 instead of about 19 LUT4 per node).
    s1 = Signal(name=f"{name}_s1", attrs={"keep": 1})
    k1 = Signal(name=f"{name}_k1", attrs={"keep": 1})
    k2 = Signal(name=f"{name}_k2", attrs={"keep": 1})
    m.d.comb += [s1.eq(a ^ b ^ c), k1.eq(_maj(a, b, c)), k2.eq(_maj(s1, d, c0))]
    s = s1 ^ d ^ c0
    # total >> 1 = k1 + k2 + c1, a third full adder gives the new 2-bit carry.
    m.d[domain] += [
        c0.eq(k1 ^ k2 ^ c1),
        c1.eq(_maj(k1, k2, c1)),
    ]
    return s


def serial_greater(m: Module, x, y, first, *, domain: str = "sync", name: str = "gt") -> Signal:
    """LSB-first "x > y" comparator: one register, ``gt <- (x & ~y) | (~(x ^ y) & gt)``.

    A more significant differing bit arrives later and overrides what lower bits decided, so
    after the last bit ``gt`` tells whether ``x > y``. ``first`` marks bit 0 of a new pair of
    words and discards the previous result. Between words both inputs are 0 and ``gt`` holds.

    Parameters
    ----------
    m : Module
        Module that receives the logic.
    x, y : Value
        One-bit operands, LSB first.
    first : Value
        High in the cycle of bit 0.
    domain : str
        Clock domain of the register.
    name : str
        Name of the register.

    Returns
    -------
    Signal
        The registered result: ``x > y`` over the bits seen so far (up to the previous cycle).
    """
    gt = Signal(name=name)
    m.d[domain] += gt.eq((x & ~y) | (~(x ^ y) & gt & ~first))
    return gt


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


class SerialGreater(wiring.Component):
    """Component form of :func:`serial_greater`.

    Members
    -------
    x, y : In(1)
        Operand bits, LSB first, 0 outside a word.
    first : In(1)
        High with bit 0 of a new pair of words.
    gt : Out(1)
        Registered ``x > y`` over the bits seen so far.
    """

    x: In(1)
    y: In(1)
    first: In(1)
    gt: Out(1)

    def elaborate(self, platform):
        m = Module()
        m.d.comb += self.gt.eq(serial_greater(m, self.x, self.y, self.first))
        return m
