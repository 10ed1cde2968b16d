"""cocotb bench of the whole design (``top``), driven only through the host bus.

The job comes as JSON in the file named by ``HARMONIC_JOB`` (written by
:mod:`sim.hardware.runner`); the bench writes what it read back from the hardware to the file
named by ``HARMONIC_RESULT``: a list, one entry per problem. It compares nothing itself: the
caller holds the hardware's answers against the golden model, so the same bench serves
``harmonic simulate``, the tests and the benchmarks.

Job keys: ``config`` (:meth:`HarmonicConfig.as_dict` plus ``schedule``) and ``problems``, each
with ``const`` and ``sat`` (environment-sized 0/1 lists), ``events`` (``[cycle, kind, x, y]``:
sent when the hardware's cycle counter reaches ``cycle``), ``decide`` (``[x, y]`` cells whose
decision to read after the run), ``run_cycles`` (speed measurements only: run that many
cycles, then read the counters and nothing else). The problems run one after the other in the same simulator,
the design reset before each, so one build and one simulator start serve many runs.

Speed: the clock is cocotb's GPI clock (no Python per edge), and while the design computes
the bench waits with one ``Timer`` per poll of ``STATUS`` (:meth:`HostSession.wait_done`), so
the simulator runs free; only the host's bus transfers go cycle by cycle through Python.
"""

from __future__ import annotations

import json
import os
import time

import cocotb
import numpy as np
from cocotb.clock import Clock
from cocotb.triggers import FallingEdge, Timer
from cocotb.utils import get_sim_time

from hdl.host import REGISTERS
from hdl.params import EVENT_CYCLE_READ, HarmonicConfig
from sim.hardware.codec import Status
from sim.hardware.host import HostSession
from sim.hardware.job import read_decisions, run_record


#: Clock period of the bench (ns); the cycle counts do not depend on it.
PERIOD_NS = 10


class CocotbBus:
    """Bus transactions on the ``bus__*`` ports of ``top`` (a transport for
    :class:`~sim.hardware.host.HostSession`): inputs change at a falling edge and are sampled
    at the next rising one."""

    def __init__(self, dut, latency: int):
        self.dut = dut
        #: Cycles from a read to its answer (``HarmonicConfig.HOST_READ_LATENCY``).
        self.latency = latency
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
        """Pipelined reads: one issued per cycle, each answered ``latency`` cycles later."""
        addrs = list(addrs)
        out = []
        for i in range(len(addrs) + self.latency):
            await FallingEdge(self.clk)
            if i >= self.latency:
                assert int(self.dut.bus__rvalid.value) == 1
                out.append(int(self.dut.bus__rdata.value))
            if i < len(addrs):
                self.dut.bus__addr.value = addrs[i]
                self.dut.bus__re.value = 1
            else:
                self.dut.bus__re.value = 0
        return out

    async def wait(self, cycles: int) -> None:
        """Let the design run ``cycles`` cycles: one timer, so the simulator runs free. From
        a falling edge to a falling edge, as the transfers expect."""
        if cycles > 0:
            await Timer(cycles * PERIOD_NS, unit="ns")


def _config(job) -> HarmonicConfig:
    c = job["config"]
    return HarmonicConfig(array=tuple(c["array"]), cluster=tuple(c["cluster"]),
                          blocks=tuple(c["blocks"]), pmax=c["pmax"],
                          schedule=tuple(c["schedule"]), iters=c["iters"])


@cocotb.test()
async def run_job(dut):
    """Every problem of the job: load the map, run with its events, read everything back."""
    with open(os.environ["HARMONIC_JOB"]) as f:
        job = json.load(f)
    config = _config(job)
    # The clock in C (cocotb's default is a Python coroutine, one wake-up per edge).
    Clock(dut.clk, PERIOD_NS, unit="ns", impl="gpi").start()
    bus = CocotbBus(dut, config.HOST_READ_LATENCY)
    host = HostSession(bus, config)
    results = []
    for problem in job["problems"]:
        results.append(await _run_problem(dut, bus, host, problem))
    with open(os.environ["HARMONIC_RESULT"], "w") as f:
        json.dump(results, f)


def _clocks() -> int:
    return int(get_sim_time(unit="ns") // PERIOD_NS)


async def _run_problem(dut, bus: CocotbBus, host: HostSession, problem: dict) -> dict:
    """Reset, load, start, events at their cycles, wait for the end, read back."""
    await FallingEdge(dut.clk)
    dut.rst.value = 1
    await bus.wait(3)
    dut.rst.value = 0
    t_load = time.perf_counter()
    await host.identify()
    await host.load_map(problem["const"], problem["sat"])
    await host.start()
    dut._log.info("map loaded (%.1f s)", time.perf_counter() - t_load)
    t_run, cpu_run, clocks_run = time.perf_counter(), time.process_time(), _clocks()
    accepted = []
    for at, kind, x, y in sorted(problem["events"], key=lambda e: e[0]):
        await host.event_at(at, kind, x, y)
        await bus.wait(EVENT_CYCLE_READ - 1)
        status, ev_cycle = await bus.read_many([REGISTERS["STATUS"], REGISTERS["EVENT_CYCLE"]])
        assert not Status.decode(status).dropped, f"event {kind} at {x},{y} was dropped"
        accepted.append([ev_cycle, kind, x, y])
    if problem.get("run_cycles") is not None:     # a speed measurement: a slice of the run
        await bus.wait(problem["run_cycles"])
        status = await host.status()
    else:
        await bus.wait(8)
        status = await host.wait_done()
    t_read, cpu_read, clocks_read = time.perf_counter(), time.process_time(), _clocks()
    counters = await host.counters()
    dut._log.info("%s at p=%d after %d cycles (%.1f s)", status.state, status.precision,
                  counters.cycles, t_read - t_run)
    if problem.get("run_cycles") is not None:
        values, flags = np.zeros((0, 0), dtype=object), np.zeros((0, 0), dtype=bool)
    else:
        values, flags = await host.read_values(status.precision)
    decisions = await read_decisions(host, problem.get("decide", []))
    t_end = time.perf_counter()
    dut._log.info("values and %d decisions read back (%.1f s)", len(decisions), t_end - t_read)
    return {
        **run_record(status, counters, accepted, values, flags, decisions),
        # The run (start to the end seen by the host) apart from the bus transfers around it.
        "sim_seconds": t_read - t_run,
        "sim_clocks": clocks_read - clocks_run,
        # CPU seconds of the simulator process: a speed that a loaded machine does not blur.
        "sim_cpu_seconds": cpu_read - cpu_run,
        "load_seconds": t_run - t_load,
        "readback_seconds": t_end - t_read,
    }
