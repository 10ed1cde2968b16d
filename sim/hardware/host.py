"""The host program of the design, over any transport of the host bus.

:class:`HostSession` holds every procedure a host runs against ``hdl/host.py`` (identify, load
a map, start, send events, wait for the end, read counters, values and decisions). It talks to
the bus only through a *transport* with three coroutines, so the same code drives the design
in cocotb, in Amaranth's simulator, and (later) through a UART bridge:

``write_many(items)``
    back-to-back writes of ``(address, data)`` pairs;
``read_many(addresses)``
    pipelined reads, returning the words in order;
``wait(cycles)``
    let the design run ``cycles`` clock cycles with the bus idle (a simulator runs free
    then: the host's transfers are the only cycle-by-cycle traffic).
"""

from __future__ import annotations

from dataclasses import dataclass

from hdl.host import ID_VALUE, REGISTERS
from hdl.params import HarmonicConfig
from sim.hardware.codec import (Decision, Status, cell_centre, event_word, load_items,
                                unpack_values, value_addresses)

__all__ = ["HostSession", "Counters", "HardwareError", "event_lead"]


def event_lead(config: HarmonicConfig) -> int:
    """Cycles between reading the counter and an event write taking effect: ``clock()``
    reads ``CYCLES_LO`` second of three, waits for the last answer, then the write's
    cycle."""
    return 2 + config.HOST_READ_LATENCY


class HardwareError(RuntimeError):
    """The hardware answered something a host cannot go on from (one line)."""


@dataclass(frozen=True)
class Counters:
    """Counters of the last run."""

    cycles: int
    block_iterations: int
    sweeps: int
    events: int


class HostSession:
    """Host procedures over a bus transport (see the module's description).

    Parameters
    ----------
    transport
        Has ``write_many``, ``read_many`` and ``wait`` coroutines.
    config : HarmonicConfig
        The configuration the design was generated for.
    """

    def __init__(self, transport, config: HarmonicConfig):
        self.bus = transport
        self.config = config

    async def write(self, addr: int, data: int) -> None:
        await self.bus.write_many([(addr, data)])

    async def read(self, addr: int) -> int:
        return (await self.bus.read_many([addr]))[0]

    async def identify(self) -> None:
        """Check the ``ID`` register."""
        ident = await self.read(REGISTERS["ID"])
        if ident != ID_VALUE:
            raise HardwareError(f"ID register reads {ident:#x}, not {ID_VALUE:#x}")

    async def load_map(self, const, sat, *, verify: bool = True) -> None:
        """Write the flag and Sat words of every cluster and block (and read them back)."""
        items = load_items(self.config, const, sat)
        await self.bus.write_many(items)
        if verify:
            back = await self.bus.read_many([a for a, _ in items])
            bad = [(hex(a), d, b) for (a, d), b in zip(items, back) if b != d]
            if bad:
                raise HardwareError(f"map words read back differ: {bad[:4]}")

    async def start(self) -> None:
        await self.write(REGISTERS["CONTROL"], 1)

    async def event(self, kind: str, x: int, y: int) -> None:
        """Send a goal/obstacle event (``kind`` as :data:`hdl.events.EVENT_CODES`)."""
        await self.write(REGISTERS["EVENT"], event_word(kind, x, y))

    async def status(self) -> Status:
        return Status.decode(await self.read(REGISTERS["STATUS"]))

    async def clock(self) -> tuple[Status, int]:
        """``STATUS`` and the cycle counter, read back to back."""
        status, lo, hi = await self.bus.read_many(
            [REGISTERS[n] for n in ("STATUS", "CYCLES_LO", "CYCLES_HI")])
        return Status.decode(status), lo | hi << 32

    async def event_at(self, cycle: int, kind: str, x: int, y: int) -> None:
        """Send an event when the cycle counter reaches ``cycle`` (at once if the run has
        ended, or the counter is past it). The hardware's ``EVENT_CYCLE`` says when it took
        the event: the golden model replays it there."""
        status, now = await self.clock()
        # The write lands event_lead cycles after the counter was read; the wait is exact in
        # cycles, so reading the counter again would only make the event late.
        left = cycle - now - event_lead(self.config)
        if not status.done and left > 0:
            await self.bus.wait(left)
        await self.event(kind, x, y)

    async def wait_done(self, poll: int = 500) -> Status:
        """Poll ``STATUS`` until the run is complete or incomplete: first every ``poll``
        cycles, then every 1/16 of the cycles waited so far, so a long run costs few polls
        and overruns its end by at most about 6 % (the counters stop at the end anyway)."""
        waited = 0
        while True:
            status = await self.status()
            if status.done:
                return status
            step = max(poll, waited // 16)
            await self.bus.wait(step)
            waited += step

    async def counters(self) -> Counters:
        lo, hi, iters, sweeps, events = await self.bus.read_many(
            [REGISTERS[n] for n in ("CYCLES_LO", "CYCLES_HI", "BLOCK_ITERATIONS", "SWEEPS",
                                    "EVENTS")])
        return Counters(lo | hi << 32, iters, sweeps, events)

    async def read_values(self, precision: int):
        """Every node's value at ``precision`` and its constant flag (environment-sized)."""
        words = {}
        for block, cluster, addrs in value_addresses(self.config, precision):
            words[(block, cluster)] = await self.bus.read_many(addrs)
        return unpack_values(self.config, words, self.config.env_shape)

    async def decide(self, x: int, y: int, *, poll: int = 16) -> Decision:
        """Put the robot at the centre of cell ``(x, y)``, ask for a decision (read-only pass
        when the control is stopped) and read it."""
        before = Decision.count_of(await self.read(REGISTERS["DECISION"]))
        await self.bus.write_many([(REGISTERS["ROBOT_X"], cell_centre(x)),
                                   (REGISTERS["ROBOT_Y"], cell_centre(y)),
                                   (REGISTERS["CONTROL"], 2)])
        while True:
            await self.bus.wait(poll)
            dec = await self.read(REGISTERS["DECISION"])
            if Decision.count_of(dec) != before:
                break
        direction, position = await self.bus.read_many([REGISTERS["DIRECTION"],
                                                        REGISTERS["POSITION"]])
        return Decision.decode(direction, dec, position)
