"""cocotb bench of the whole design (``top``), driven only through the host bus.

The job comes as JSON in the file named by ``HARMONIC_JOB`` (written by
:mod:`sim.hardware.runner`); the bench writes what it read back from the hardware to the file named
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

from hdl.host import REGISTERS
from hdl.params import HarmonicConfig
from sim.hardware.codec import Status
from sim.hardware.host import HostSession


class CocotbBus:
    """Bus transactions on the ``bus__*`` ports of ``top`` (a transport for
    :class:`~sim.hardware.host.HostSession`): inputs change at a falling edge and are sampled
    at the next rising one."""

    def __init__(self, dut):
        self.dut = dut
        self.clk = dut.clk
        dut.bus__we.value = 0
        dut.bus__re.value = 0
        dut.bus__addr.value = 0
        dut.bus__wdata.value = 0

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

    async def wait(self, cycles: int) -> None:
        if cycles > 0:
            await ClockCycles(self.clk, cycles)


def _config(job) -> HarmonicConfig:
    c = job["config"]
    return HarmonicConfig(array=tuple(c["array"]), cluster=tuple(c["cluster"]),
                          blocks=tuple(c["blocks"]), pmax=c["pmax"],
                          schedule=tuple(c["schedule"]), iters=c["iters"])


@cocotb.test()
async def run_job(dut):
    """Load the map, run with the job's events, read everything back."""
    job = json.loads(open(os.environ["HARMONIC_JOB"]).read())
    config = _config(job)
    poll = int(job.get("poll", 500))
    cocotb.start_soon(Clock(dut.clk, 10, unit="ns").start())
    bus = CocotbBus(dut)
    host = HostSession(bus, config)
    dut.rst.value = 1
    await ClockCycles(dut.clk, 3)
    dut.rst.value = 0
    t_wall = time.perf_counter()

    await host.identify()
    await host.load_map(job["const"], job["sat"])
    await host.start()
    clock = 0
    accepted = []
    for at, kind, x, y in sorted(job["events"]):
        if at > clock:
            await bus.wait(at - clock)
            clock = at
        await host.event(kind, x, y)
        await bus.wait(2)
        status, ev_cycle = await bus.read_many([REGISTERS["STATUS"], REGISTERS["EVENT_CYCLE"]])
        assert not Status.decode(status).dropped, f"event {kind} at {x},{y} was dropped"
        accepted.append([ev_cycle, kind, x, y])
        clock += 8
    await bus.wait(8)
    status = await host.wait_done(poll)
    sim_seconds = time.perf_counter() - t_wall
    counters = await host.counters()
    values, flags = await host.read_values(status.precision)

    decisions = []
    for x, y in job.get("decide", []):
        d = await host.decide(x, y)
        decisions.append({"x": x, "y": y, "valid": int(d.valid), "triangle": d.triangle,
                          "dx": d.dx, "dy": d.dy,
                          "position": [d.local_x, d.local_y, d.block, int(d.inside)]})

    result = {
        "status": status.state,
        "precision": status.precision,
        "cycles": counters.cycles,
        "block_iterations": counters.block_iterations,
        "sweeps": counters.sweeps,
        "events_applied": counters.events,
        "events": accepted,
        "values": [[str(v) for v in row] for row in values],
        "flags": flags.astype(int).tolist(),
        "decisions": decisions,
        "sim_seconds": sim_seconds,
        "sim_clocks": int(get_sim_time(unit="ns") // 10),
    }
    with open(os.environ["HARMONIC_RESULT"], "w") as f:
        json.dump(result, f)
