"""cocotb bench of the whole design (``top``), driven only through the host bus.

The job comes as JSON in the file named by ``HARMONIC_JOB`` (written by
:mod:`gen.simulate`); the bench writes what it read back from the hardware to the file named
by ``HARMONIC_RESULT``. It compares nothing itself: the caller holds the hardware's answers
against the golden model, so the same bench serves ``harmonic simulate`` and the tests.

Job keys: ``config`` (:meth:`HarmonicConfig.as_dict` plus ``schedule``), ``const`` and ``sat``
(environment-sized 0/1 lists), ``events`` (``[clock, kind, x, y]``: written ``clock`` cycles
after the start), ``decide`` (``[x, y]`` cells whose decision to read after the run), ``poll``.
"""

from __future__ import annotations

import json
import os
import time

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import ClockCycles, FallingEdge
from cocotb.utils import get_sim_time

from hdl.control import EVENT_CODES
from hdl.host import ID_VALUE, REGISTERS
from hdl.params import POSITION_FRACTION, HarmonicConfig
from sim.host_ops import load_items, unpack_values, value_addresses


class HostDriver:
    """Drives :class:`hdl.host.HostBus` (writes at a falling edge, sampled at the next rise)."""

    def __init__(self, dut):
        self.dut = dut
        self.clk = dut.clk
        dut.bus__we.value = 0
        dut.bus__re.value = 0
        dut.bus__addr.value = 0
        dut.bus__wdata.value = 0

    async def write(self, addr: int, data: int) -> None:
        await self.write_many([(addr, data)])

    async def write_many(self, items) -> None:
        """Back-to-back writes, one per cycle."""
        for addr, data in items:
            await FallingEdge(self.clk)
            self.dut.bus__addr.value = addr
            self.dut.bus__wdata.value = data & 0xFFFFFFFF
            self.dut.bus__we.value = 1
        await FallingEdge(self.clk)
        self.dut.bus__we.value = 0

    async def read_many(self, addrs) -> list[int]:
        """Pipelined reads: one issued per cycle, each answered two cycles later."""
        addrs = list(addrs)
        out = []
        for i in range(len(addrs) + 2):
            await FallingEdge(self.clk)
            if i >= 2:
                assert int(self.dut.bus__rvalid.value) == 1
                out.append(int(self.dut.bus__rdata.value))
            if i < len(addrs):
                self.dut.bus__addr.value = addrs[i]
                self.dut.bus__re.value = 1
            else:
                self.dut.bus__re.value = 0
        return out

    async def read(self, addr: int) -> int:
        return (await self.read_many([addr]))[0]


def _config(job) -> HarmonicConfig:
    c = job["config"]
    return HarmonicConfig(array=tuple(c["array"]), cluster=tuple(c["cluster"]),
                          blocks=tuple(c["blocks"]), pmax=c["pmax"],
                          schedule=tuple(c["schedule"]), iters=c["iters"])


async def _read_values(host: HostDriver, config: HarmonicConfig, precision: int):
    """Every node's value at ``precision`` and its flag, read through the RAM window."""
    words = {}
    for block, cluster, addrs in value_addresses(config, precision):
        words[(block, cluster)] = await host.read_many(addrs)
    return unpack_values(config, words, config.env_shape)


@cocotb.test()
async def run_job(dut):
    """Load the map, run with the job's events, read everything back."""
    job = json.loads(open(os.environ["HARMONIC_JOB"]).read())
    config = _config(job)
    poll = int(job.get("poll", 500))
    cocotb.start_soon(Clock(dut.clk, 10, unit="ns").start())
    host = HostDriver(dut)
    dut.rst.value = 1
    await ClockCycles(dut.clk, 3)
    dut.rst.value = 0
    t_wall = time.perf_counter()

    ident = await host.read(REGISTERS["ID"])
    assert ident == ID_VALUE, f"ID register reads {ident:#x}"
    load = load_items(config, job["const"], job["sat"])
    await host.write_many(load)
    back = await host.read_many([a for a, _ in load])
    bad = [(hex(a), d, b) for (a, d), b in zip(load, back) if b != d]
    assert not bad, f"map words read back differ: {bad[:4]}"
    await host.write(REGISTERS["CONTROL"], 1)
    clock = 0
    accepted = []
    for at, kind, x, y in sorted(job["events"]):
        if at > clock:
            await ClockCycles(dut.clk, at - clock)
            clock = at
        word = (x & 0xFFFF) | (y & 0x3FFF) << 16 | EVENT_CODES[kind] << 30
        await host.write(REGISTERS["EVENT"], word)
        await ClockCycles(dut.clk, 2)
        status, ev_cycle = await host.read_many([REGISTERS["STATUS"], REGISTERS["EVENT_CYCLE"]])
        assert not (status >> 6) & 1, f"event {kind} at {x},{y} was dropped"
        accepted.append([ev_cycle, kind, x, y])
        clock += 8
    await ClockCycles(dut.clk, 8)
    while True:
        status = await host.read(REGISTERS["STATUS"])
        if status & 3 in (2, 3):
            break
        await ClockCycles(dut.clk, poll)
    sim_seconds = time.perf_counter() - t_wall
    lo, hi, iters, sweeps, events = await host.read_many(
        [REGISTERS[n] for n in ("CYCLES_LO", "CYCLES_HI", "BLOCK_ITERATIONS", "SWEEPS",
                                "EVENTS")])
    precision = status >> 16
    values, flags = await _read_values(host, config, precision)

    decisions = []
    half = 1 << (POSITION_FRACTION - 1)
    for x, y in job.get("decide", []):
        before = (await host.read(REGISTERS["DECISION"])) >> 8 & 0xFF
        await host.write_many([(REGISTERS["ROBOT_X"], (x << POSITION_FRACTION) + half),
                               (REGISTERS["ROBOT_Y"], (y << POSITION_FRACTION) + half),
                               (REGISTERS["CONTROL"], 2)])
        while True:
            await ClockCycles(dut.clk, 16)
            dec = await host.read(REGISTERS["DECISION"])
            if (dec >> 8) & 0xFF != before:
                break
        direction, position = await host.read_many([REGISTERS["DIRECTION"],
                                                    REGISTERS["POSITION"]])
        dx, dy = direction & 0xFFFF, direction >> 16
        dx -= (dx >> 15) << 16
        dy -= (dy >> 15) << 16
        decisions.append({"x": x, "y": y, "valid": dec & 1, "triangle": (dec >> 1) & 3,
                          "dx": dx, "dy": dy, "position": position})

    result = {
        "status": {2: "complete", 3: "incomplete"}[status & 3],
        "precision": precision,
        "cycles": lo | hi << 32,
        "block_iterations": iters,
        "sweeps": sweeps,
        "events_applied": events,
        "events": accepted,
        "values": [[str(v) for v in row] for row in values],
        "flags": flags.astype(int).tolist(),
        "decisions": decisions,
        "sim_seconds": sim_seconds,
        "sim_clocks": int(get_sim_time(unit="ns") // 10),
    }
    with open(os.environ["HARMONIC_RESULT"], "w") as f:
        json.dump(result, f)
