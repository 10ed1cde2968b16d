"""UART bridge: the host-bus transactions of ``hdl/host.py`` over a serial line.

A board has no PCI bus; its USB serial port (8N1, no flow control) carries the same register
and RAM-window reads and writes that the simulation testbenches put on :class:`HostBus`. Every
command is one frame with a checksum and gets one answer, so that a corrupted or lost byte is
detected and reported to the host, never applied.

Frames (bytes, multi-byte fields little-endian)::

    command  host -> board:  op | count-1 | addr[7:0] addr[15:8] addr[23:16] | data | crc
    answer   board -> host:  code | data | crc

- ``op`` is :data:`OP_WRITE` or :data:`OP_READ`; a command moves ``count`` (1 ..
  :data:`MAX_BURST`) 32-bit words at the consecutive bus addresses ``addr``, ``addr + 1``, ...
- A write carries ``4 * count`` data bytes. They are buffered and put on the bus only after the
  frame's checksum has been checked, so a corrupted write changes nothing.
- ``code`` is :data:`ANSWER_OK` or an error: :data:`ANSWER_CHECKSUM` (checksum or a stop bit
  wrong), :data:`ANSWER_COMMAND` (unknown op, or an address beyond the bus),
  :data:`ANSWER_TIMEOUT` (the line went quiet for ``timeout`` clocks in the middle of a
  frame: bytes were lost). Only an OK answer to a read carries data (``4 * count`` bytes).
- After a refused frame the bridge drops what still arrives until the line has been quiet
  for ``timeout`` clocks, so the rest of a damaged frame is not taken for a new command.
  It takes a command only after answering the previous one: the host must not send ahead.
- ``crc`` is CRC-8 (polynomial x^8 + x^2 + x + 1, i.e. 0x07, initial value 0, no reflection)
  of every byte before it in the frame; :func:`crc8` is the reference.
"""


from amaranth.hdl import Cat, Const, Module, Signal
from amaranth.lib import memory, wiring
from amaranth.lib.wiring import In, Out

from hdl.host import HostBus
from hdl.params import HarmonicConfig

__all__ = ["OP_WRITE", "OP_READ", "ANSWER_OK", "ANSWER_CHECKSUM", "ANSWER_COMMAND",
           "ANSWER_TIMEOUT", "MAX_BURST", "HEADER_BYTES", "CRC_POLY", "crc8", "crc8_step",
           "UartRx", "UartTx", "UartBridge"]

OP_WRITE = 0x57  # "W"
OP_READ = 0x52   # "R"
ANSWER_OK = 0x00
ANSWER_CHECKSUM = 0x01
ANSWER_COMMAND = 0x02
ANSWER_TIMEOUT = 0x03
#: Words one command moves at most (the count field is one byte, count - 1).
MAX_BURST = 256
#: op, count - 1 and three address bytes.
HEADER_BYTES = 5
CRC_POLY = 0x07


def crc8(data: bytes, crc: int = 0) -> int:
    """CRC-8 of ``data`` (the frames' checksum, polynomial :data:`CRC_POLY`)."""
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ CRC_POLY) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc


def crc8_step(crc, byte):
    """The CRC after one more byte, as a combinational Amaranth value (the loop of
    :func:`crc8` unrolled into XOR gates)."""
    bits = [crc[i] ^ byte[i] for i in range(8)]
    for _ in range(8):
        top = bits[7]
        # Shift left; the bit shifted out is XORed in at the polynomial's terms x^0, x^1, x^2.
        bits = [top] + bits[:7]
        bits[1] = bits[1] ^ top
        bits[2] = bits[2] ^ top
    return Cat(*bits)


def _check_divisor(clocks_per_bit):
    if not isinstance(clocks_per_bit, int) or clocks_per_bit < 4:
        raise ValueError(f"clocks_per_bit must be an integer >= 4, not {clocks_per_bit!r}")


class UartRx(wiring.Component):
    """UART receiver, 8N1, LSB first.

    Parameters
    ----------
    clocks_per_bit : int
        Clock cycles per bit (clock frequency / baud rate, rounded).

    Members
    -------
    rx : In(1)
        The line (idle high); synchronised here.
    data : Out(8)
        The last byte, valid with ``valid``.
    valid : Out(1)
        One-cycle strobe: a byte arrived.
    error : Out(1)
        With ``valid``: the stop bit was low (a framing error).
    idle : Out(1)
        No byte is being received.
    """

    rx: In(1, init=1)
    data: Out(8)
    valid: Out(1)
    error: Out(1)
    idle: Out(1)

    def __init__(self, clocks_per_bit: int):
        _check_divisor(clocks_per_bit)
        self.clocks_per_bit = clocks_per_bit
        super().__init__()

    def elaborate(self, platform):
        m = Module()
        n = self.clocks_per_bit
        # Two flip-flops against metastability: the line is asynchronous to the clock.
        sync = Signal(2, init=0b11)
        m.d.sync += sync.eq(Cat(self.rx, sync[0]))
        line = sync[1]
        timer = Signal(range(n + n // 2 + 1))
        bit = Signal(range(10))
        shift = Signal(9)
        m.d.sync += self.valid.eq(0)
        with m.FSM():
            with m.State("IDLE"):
                m.d.comb += self.idle.eq(1)
                with m.If(~line):
                    # First sample in the middle of bit 0: one and a half bit times after the
                    # start bit's edge, of which the synchroniser and this state took three.
                    m.d.sync += [timer.eq(n + n // 2 - 3), bit.eq(0)]
                    m.next = "BITS"
            with m.State("BITS"):
                with m.If(timer != 0):
                    m.d.sync += timer.eq(timer - 1)
                with m.Else():
                    m.d.sync += [shift.eq(Cat(shift[1:], line)), timer.eq(n - 1),
                                 bit.eq(bit + 1)]
                    with m.If(bit == 8):
                        # The stop bit is the ninth sample; back to IDLE while it lasts.
                        m.d.sync += [self.data.eq(shift[1:]), self.error.eq(~line),
                                     self.valid.eq(1)]
                        m.next = "IDLE"
        return m


class UartTx(wiring.Component):
    """UART transmitter, 8N1, LSB first.

    Parameters
    ----------
    clocks_per_bit : int

    Members
    -------
    data : In(8)
    valid : In(1)
        Send ``data``; taken when ``ready``.
    ready : Out(1)
        The transmitter is idle.
    tx : Out(1)
        The line (idle high).
    """

    data: In(8)
    valid: In(1)
    ready: Out(1)
    tx: Out(1, init=1)

    def __init__(self, clocks_per_bit: int):
        _check_divisor(clocks_per_bit)
        self.clocks_per_bit = clocks_per_bit
        super().__init__()

    def elaborate(self, platform):
        m = Module()
        n = self.clocks_per_bit
        timer = Signal(range(n))
        shift = Signal(10, init=0x3FF)  # start bit, 8 data bits, stop bit; LSB goes out first
        left = Signal(range(11))
        m.d.comb += [self.tx.eq(shift[0]), self.ready.eq(left == 0)]
        with m.If(left == 0):
            with m.If(self.valid):
                m.d.sync += [shift.eq(Cat(Const(0, 1), self.data, Const(1, 1))),
                             left.eq(10), timer.eq(n - 1)]
        with m.Elif(timer != 0):
            m.d.sync += timer.eq(timer - 1)
        with m.Else():
            m.d.sync += [shift.eq(Cat(shift[1:], Const(1, 1))), left.eq(left - 1),
                         timer.eq(n - 1)]
        return m


class UartBridge(wiring.Component):
    """Frames of the serial line (module description) to :class:`HostBus` transactions.

    Parameters
    ----------
    config : HarmonicConfig
        The design on the bus (its address width).
    clocks_per_bit : int
        Clock frequency / baud rate.
    timeout : int
        Clock cycles without a byte after which a started frame is abandoned and answered
        with :data:`ANSWER_TIMEOUT`.

    Members
    -------
    rx : In(1)
        Serial line from the host.
    tx : Out(1)
        Serial line to the host.
    bus : Out(HostBus)
        The design's host bus.
    activity : Out(1)
        A frame is being received or answered.
    fault : Out(1)
        The last frame was refused (sticky until a frame is accepted).
    """

    def __init__(self, config: HarmonicConfig, clocks_per_bit: int, timeout: int):
        if not isinstance(config, HarmonicConfig):
            raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
        _check_divisor(clocks_per_bit)
        if not isinstance(timeout, int) or timeout < 20 * clocks_per_bit:
            raise ValueError(f"timeout must be an integer of at least two byte times "
                             f"({20 * clocks_per_bit} clocks), not {timeout!r}")
        self.config = config
        self.clocks_per_bit = clocks_per_bit
        self.timeout = timeout
        super().__init__({
            "rx": In(1, init=1),
            "tx": Out(1, init=1),
            "bus": Out(HostBus(config)),
            "activity": Out(1),
            "fault": Out(1),
        })

    def elaborate(self, platform):
        m = Module()
        m.submodules.rx = rx = UartRx(self.clocks_per_bit)
        m.submodules.tx = tx = UartTx(self.clocks_per_bit)
        m.d.comb += [rx.rx.eq(self.rx), self.tx.eq(tx.tx)]
        # Write data waits here until the frame's checksum is known.
        m.submodules.buffer = buffer = memory.Memory(shape=32, depth=MAX_BURST, init=[])
        wport = buffer.write_port()
        rport = buffer.read_port()
        bus = self.bus
        aw = len(bus.addr)

        op = Signal(8)
        count = Signal(8)             # words - 1
        addr = Signal(24)
        index = Signal(8)             # word being received, written or read
        byte = Signal(2)              # byte within the word
        header = Signal(range(HEADER_BYTES))
        word = Signal(32)
        crc = Signal(8)
        bad = Signal()                # a framing error in this frame
        code = Signal(8)
        idle_timer = Signal(range(self.timeout + 1))

        # -- the line going quiet in the middle of a frame ------------------------------------
        receiving = Signal()
        with m.If(rx.valid | ~receiving | ~rx.idle):
            m.d.sync += idle_timer.eq(self.timeout)
        with m.Elif(idle_timer != 0):
            m.d.sync += idle_timer.eq(idle_timer - 1)
        timed_out = receiving & (idle_timer == 0)

        def answer(value):
            return [code.eq(value), crc.eq(0)]

        m.d.comb += [bus.addr.eq(addr + index), wport.addr.eq(index), wport.data.eq(word),
                     rport.addr.eq(index)]
        with m.FSM():
            # -- receive: header, write data, checksum ----------------------------------------
            with m.State("OP"):
                with m.If(rx.valid):
                    m.d.sync += [op.eq(rx.data), crc.eq(crc8_step(Const(0, 8), rx.data)),
                                 bad.eq(rx.error), header.eq(1)]
                    m.next = "HEADER"
            with m.State("HEADER"):
                m.d.comb += receiving.eq(1)
                with m.If(timed_out):
                    m.d.sync += answer(ANSWER_TIMEOUT)
                    m.next = "CODE"
                with m.Elif(rx.valid):
                    m.d.sync += [crc.eq(crc8_step(crc, rx.data)), bad.eq(bad | rx.error),
                                 header.eq(header + 1), index.eq(0), byte.eq(0)]
                    with m.Switch(header):
                        with m.Case(1):
                            m.d.sync += count.eq(rx.data)
                        with m.Case(2):
                            m.d.sync += addr[0:8].eq(rx.data)
                        with m.Case(3):
                            m.d.sync += addr[8:16].eq(rx.data)
                        with m.Case(4):
                            m.d.sync += addr[16:24].eq(rx.data)
                    with m.If(header == HEADER_BYTES - 1):
                        m.next = "DATA"
                        with m.If(op != OP_WRITE):
                            m.next = "CHECK"
            with m.State("DATA"):
                m.d.comb += receiving.eq(1)
                with m.If(timed_out):
                    m.d.sync += answer(ANSWER_TIMEOUT)
                    m.next = "CODE"
                with m.Elif(rx.valid):
                    m.d.sync += [crc.eq(crc8_step(crc, rx.data)), bad.eq(bad | rx.error),
                                 word.eq(Cat(word[8:], rx.data)), byte.eq(byte + 1)]
                    with m.If(byte == 3):
                        m.next = "STORE"
            with m.State("STORE"):
                m.d.comb += wport.en.eq(1)
                m.d.sync += index.eq(index + 1)
                m.next = "DATA"
                with m.If(index == count):
                    m.next = "CHECK"
            with m.State("CHECK"):
                m.d.comb += receiving.eq(1)
                with m.If(timed_out):
                    m.d.sync += answer(ANSWER_TIMEOUT)
                    m.next = "CODE"
                with m.Elif(rx.valid):
                    m.d.sync += index.eq(0)
                    with m.If(bad | (rx.data != crc)):
                        m.d.sync += answer(ANSWER_CHECKSUM)
                        m.next = "CODE"
                    with m.Elif(addr[aw:] != 0):
                        m.d.sync += answer(ANSWER_COMMAND)
                        m.next = "CODE"
                    with m.Elif(op == OP_WRITE):
                        m.next = "WRITE"
                    with m.Elif(op == OP_READ):
                        m.next = "READ"
                    with m.Else():
                        m.d.sync += answer(ANSWER_COMMAND)
                        m.next = "CODE"

            # -- the checked frame on the bus -------------------------------------------------
            with m.State("WRITE"):
                # The buffer's read port answers one cycle after its address.
                m.next = "WRITE_WORD"
            with m.State("WRITE_WORD"):
                m.d.comb += [bus.wdata.eq(rport.data), bus.we.eq(1)]
                m.d.sync += index.eq(index + 1)
                m.next = "WRITE"
                with m.If(index == count):
                    m.d.sync += answer(ANSWER_OK)
                    m.next = "CODE"
            with m.State("READ"):
                m.d.comb += bus.re.eq(1)
                m.next = "READ_WAIT"
            with m.State("READ_WAIT"):
                with m.If(bus.rvalid):
                    m.d.sync += word.eq(bus.rdata)
                    with m.If(index == 0):
                        m.d.sync += answer(ANSWER_OK)
                        m.next = "CODE"
                    with m.Else():
                        m.d.sync += byte.eq(0)
                        m.next = "SEND_WORD"

            # -- answer: code, read data, checksum --------------------------------------------
            with m.State("CODE"):
                m.d.comb += [tx.data.eq(code), tx.valid.eq(1)]
                with m.If(tx.ready):
                    m.d.sync += [crc.eq(crc8_step(crc, code)), byte.eq(0)]
                    with m.If((code == ANSWER_OK) & (op == OP_READ)):
                        m.next = "SEND_WORD"
                    with m.Else():
                        m.next = "SEND_CRC"
            with m.State("SEND_WORD"):
                m.d.comb += [tx.data.eq(word[:8]), tx.valid.eq(1)]
                with m.If(tx.ready):
                    m.d.sync += [crc.eq(crc8_step(crc, word[:8])), word.eq(word >> 8),
                                 byte.eq(byte + 1)]
                    with m.If(byte == 3):
                        m.d.sync += index.eq(index + 1)
                        m.next = "READ"
                        with m.If(index == count):
                            m.next = "SEND_CRC"
            with m.State("SEND_CRC"):
                m.d.comb += [tx.data.eq(crc), tx.valid.eq(1)]
                with m.If(tx.ready):
                    m.d.sync += [self.fault.eq(code != ANSWER_OK), crc.eq(0), index.eq(0)]
                    m.next = "DRAIN"
            with m.State("DRAIN"):
                # Bytes that arrived while answering a refused frame are its rest: they
                # are dropped until the line is quiet, so the next frame starts clean.
                m.d.comb += receiving.eq(1)
                with m.If(tx.ready & (code == ANSWER_OK)):
                    m.next = "OP"
                with m.Elif(timed_out):
                    m.next = "OP"
        m.d.comb += self.activity.eq(~rx.idle | ~tx.ready)
        return m
