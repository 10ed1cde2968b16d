"""The host bus over the UART bridge (``hdl/uart.py``): a transport for :class:`HostSession`.

:class:`UartLink` turns :class:`~sim.hardware.host.HostSession`'s bus transactions into the
bridge's frames (runs of consecutive addresses become one burst command) and checks every
answer. It moves bytes through a *port* with two coroutines, ``send(data)`` and
``recv(n, timeout_s)``, and one to let time pass, ``sleep(cycles)``; the ports are the only
difference between a simulation and a board:

- :class:`CocotbUartPort`: a UART model on the testbench side of a cocotb simulation (the
  ``rx``/``tx`` ports of ``uart_top``), bit times in simulated time;
- :class:`SerialPort`: a real serial port through pyserial (``harmonic board run``).

A refused or damaged frame raises :class:`LinkError` with the bridge's answer code: nothing of
a refused write was applied. After a refused frame the link waits for the bridge's timeout, so
the rest of the frame has been dropped before the next command goes out.
"""

from __future__ import annotations

import asyncio

import cocotb
import numpy as np
import serial
from cocotb.triggers import ClockCycles, Event, FallingEdge, First, Timer

from hdl.params import HarmonicConfig
from hdl.uart import (ANSWER_CHECKSUM, ANSWER_COMMAND, ANSWER_OK, ANSWER_TIMEOUT, HEADER_BYTES,
                      MAX_BURST, OP_READ, OP_WRITE, crc8)
from sim.hardware.codec import load_items, value_addresses

__all__ = ["LinkError", "ANSWER_NAMES", "command_frame", "runs", "UartLink", "LinkStats",
           "CocotbUartPort", "SerialPort", "frame_bytes", "traffic"]

ANSWER_NAMES = {ANSWER_OK: "ok", ANSWER_CHECKSUM: "checksum or framing error",
                ANSWER_COMMAND: "unknown command or address",
                ANSWER_TIMEOUT: "bytes missing (frame timed out)"}


class LinkError(RuntimeError):
    """A frame was refused by the bridge, or its answer was missing or damaged (one line)."""

    def __init__(self, message: str, code: int | None = None):
        super().__init__(message)
        self.code = code


def command_frame(op: int, addr: int, words) -> bytes:
    """One command: ``op``, ``count - 1``, address, data (writes) and CRC-8."""
    count = len(words) if op == OP_WRITE else words
    if not 1 <= count <= MAX_BURST:
        raise ValueError(f"a command moves 1 to {MAX_BURST} words, not {count}")
    body = bytes([op, count - 1]) + (addr & 0xFFFFFF).to_bytes(3, "little")
    if op == OP_WRITE:
        body += b"".join((w & 0xFFFFFFFF).to_bytes(4, "little") for w in words)
    return body + bytes([crc8(body)])


def runs(addresses):
    """Split addresses into ``(first, count)`` runs of consecutive ones, in order, each at most
    :data:`MAX_BURST` long."""
    out = []
    for a in addresses:
        if out and a == out[-1][0] + out[-1][1] and out[-1][1] < MAX_BURST:
            out[-1][1] += 1
        else:
            out.append([a, 1])
    return [tuple(r) for r in out]


class LinkStats:
    """Bytes and frames moved, for the throughput figures."""

    def __init__(self):
        self.sent = 0
        self.received = 0
        self.frames = 0

    def as_dict(self) -> dict:
        return {"bytes_sent": self.sent, "bytes_received": self.received,
                "frames": self.frames}


class UartLink:
    """Bus transport over a byte port (module description).

    Parameters
    ----------
    port
        Has ``send``, ``recv`` and ``sleep`` coroutines.
    answer_timeout_s : float
        How long to wait for an answer's bytes (the port's clock: simulated or real seconds).
    recovery_cycles : int
        Clocks to wait after a refused frame (at least the bridge's timeout).
    """

    def __init__(self, port, *, answer_timeout_s: float, recovery_cycles: int):
        self.port = port
        self.answer_timeout_s = answer_timeout_s
        self.recovery_cycles = recovery_cycles
        self.stats = LinkStats()

    async def command(self, frame: bytes, words: int) -> list[int]:
        """Send one command frame; return the words of its answer (``words`` of them)."""
        await self.port.send(frame)
        self.stats.sent += len(frame)
        self.stats.frames += 1
        head = await self.port.recv(1, self.answer_timeout_s)
        if len(head) < 1:
            raise LinkError(f"no answer to command {frame[0]:#04x} at {_addr(frame):#x}")
        code = head[0]
        body = await self.port.recv((4 * words if code == ANSWER_OK else 0) + 1,
                                    self.answer_timeout_s)
        answer = head + body
        self.stats.received += len(answer)
        if code != ANSWER_OK:
            await self.port.sleep(self.recovery_cycles)
            what = ANSWER_NAMES.get(code, f"answer code {code:#04x}")
            raise LinkError(f"bridge refused command {frame[0]:#04x} at {_addr(frame):#x}: "
                            f"{what}", code)
        if len(answer) < 4 * words + 2 or crc8(answer[:-1]) != answer[-1]:
            await self.port.sleep(self.recovery_cycles)
            raise LinkError(f"answer to command {frame[0]:#04x} at {_addr(frame):#x} is "
                            f"damaged or short ({len(answer)} bytes)")
        data = answer[1:-1]
        return [int.from_bytes(data[4 * i: 4 * i + 4], "little") for i in range(words)]

    # -- the HostSession transport -------------------------------------------------------------
    async def write_many(self, items) -> None:
        items = list(items)
        i = 0
        for first, count in runs([a for a, _ in items]):
            await self.command(command_frame(OP_WRITE, first,
                                             [d for _, d in items[i: i + count]]), 0)
            i += count

    async def read_many(self, addrs) -> list[int]:
        out = []
        for first, count in runs(list(addrs)):
            out += await self.command(command_frame(OP_READ, first, count), count)
        return out

    async def wait(self, cycles: int) -> None:
        await self.port.sleep(cycles)


def _addr(frame: bytes) -> int:
    return int.from_bytes(frame[2:5], "little")


class CocotbUartPort:
    """A UART on the testbench side of a cocotb simulation (8N1).

    Parameters
    ----------
    clk
        The design's clock (``sleep`` counts its cycles).
    rx
        The design's serial input (driven here).
    tx
        The design's serial output (received here, by a background task).
    clocks_per_bit : int
    period_ns : float
        Clock period.
    """

    def __init__(self, clk, rx, tx, clocks_per_bit: int, period_ns: float):
        self.clk = clk
        self.rx = rx
        self.tx = tx
        self.bit_ns = clocks_per_bit * period_ns
        self.received = bytearray()
        self._event = Event()
        #: The tests' damaged line: a function (index of the byte, byte) -> byte or None (lost).
        self.corrupt = None
        #: Bytes sent so far.
        self.sent = 0
        rx.value = 1
        self._task = cocotb.start_soon(self._receive())

    async def _receive(self):
        while True:
            await FallingEdge(self.tx)
            await Timer(self.bit_ns / 2, unit="ns")
            if int(self.tx.value) != 0:
                continue  # a glitch, not a start bit
            byte = 0
            for i in range(8):
                await Timer(self.bit_ns, unit="ns")
                byte |= int(self.tx.value) << i
            await Timer(self.bit_ns, unit="ns")  # the middle of the stop bit
            self.received.append(byte)
            self._event.set()

    async def send(self, data: bytes) -> None:
        for byte in data:
            if self.corrupt is not None:
                byte = self.corrupt(self.sent, byte)
            self.sent += 1
            if byte is None:
                continue  # the damaged line lost it
            for bit in [0] + [(byte >> i) & 1 for i in range(8)] + [1]:
                self.rx.value = bit
                await Timer(self.bit_ns, unit="ns")

    async def recv(self, n: int, timeout_s: float) -> bytes:
        # The timeout runs from the last byte that arrived, as a host's read timeout does.
        while len(self.received) < n:
            self._event.clear()
            timer = Timer(timeout_s * 1e9, unit="ns")
            if await First(self._event.wait(), timer) is timer:
                break
        out = bytes(self.received[:n])
        del self.received[:n]
        return out

    async def sleep(self, cycles: int) -> None:
        if cycles > 0:
            await ClockCycles(self.clk, cycles)


class SerialPort:
    """A real serial port (pyserial), 8N1.

    Parameters
    ----------
    device : str
        ``/dev/ttyUSB0``, ``COM3``, or a pyserial URL (``rfc2217://host:port``, ``loop://``).
    baud : int
    clock_hz : float
        The board's clock (``sleep`` turns cycles into seconds).
    """

    def __init__(self, device: str, baud: int, clock_hz: float):
        try:
            self.serial = serial.serial_for_url(device, baudrate=baud, timeout=0.5)
        except (serial.SerialException, OSError) as exc:
            raise LinkError(f"cannot open serial port {device}: {exc}") from None
        self.clock_hz = clock_hz
        self.serial.reset_input_buffer()

    async def send(self, data: bytes) -> None:
        self.serial.write(data)
        self.serial.flush()

    async def recv(self, n: int, timeout_s: float) -> bytes:
        self.serial.timeout = timeout_s
        return self.serial.read(n)

    async def sleep(self, cycles: int) -> None:
        await asyncio.sleep(cycles / self.clock_hz)

    def close(self) -> None:
        self.serial.close()


def frame_bytes(op: int, count: int) -> tuple[int, int]:
    """Bytes of one command of ``count`` words and of its OK answer."""
    data = 4 * count
    if op == OP_WRITE:
        return HEADER_BYTES + data + 1, 2
    return HEADER_BYTES + 1, data + 2


def traffic(config: HarmonicConfig, precision: int) -> dict:
    """Line bytes and commands of loading a map (with its read-back check) and of reading
    back every value at ``precision``, as :class:`UartLink` sends them for
    :class:`~sim.hardware.host.HostSession`."""
    out = {}
    load = [a for a, _ in load_items(config, np.zeros(config.env_shape, bool),
                                     np.zeros(config.env_shape, bool))]
    reads = [a for _, _, addrs in value_addresses(config, precision) for a in addrs]
    for name, op, addrs in (("load", OP_WRITE, load), ("verify", OP_READ, load),
                            ("read_values", OP_READ, reads)):
        sent = received = 0
        chunks = runs(addrs)
        for _, count in chunks:
            s, r = frame_bytes(op, count)
            sent, received = sent + s, received + r
        out[name] = {"words": len(addrs), "commands": len(chunks), "bytes_sent": sent,
                     "bytes_received": received}
    return out
