"""cocotb bench of the robot loop on the whole design (``top``), through the host bus only.

The job comes as JSON in the file named by ``HARMONIC_JOB`` (written by
:func:`sim.hardware.robot_bench.run_robot_hardware`): ``config`` and ``runs``, each a map, a
start, the true world and the robot's timing. Every run resets the design and plays
:func:`sim.hardware.robot_bench.robot_job`; the answers go to ``HARMONIC_RESULT``. It compares
nothing itself: the caller holds them against the golden loop.
"""

from __future__ import annotations

import json
import os
import time

import cocotb
import numpy as np
from cocotb.clock import Clock
from cocotb.triggers import FallingEdge

from hdl.params import HarmonicConfig
from sim.hardware.robot_bench import job_problem, robot_job
from sim.hardware.testbench_top import PERIOD_NS, CocotbBus


def _config(job) -> HarmonicConfig:
    c = job["config"]
    return HarmonicConfig(array=tuple(c["array"]), cluster=tuple(c["cluster"]),
                          blocks=tuple(c["blocks"]), pmax=c["pmax"],
                          schedule=tuple(c["schedule"]), iters=c["iters"])


@cocotb.test()
async def run_robot(dut):
    """Every run of the job: reset, the loop, the array's end, the read-back."""
    with open(os.environ["HARMONIC_JOB"]) as f:
        job = json.load(f)
    config = _config(job)
    Clock(dut.clk, PERIOD_NS, unit="ns", impl="gpi").start()
    bus = CocotbBus(dut, config.HOST_READ_LATENCY)
    results = []
    for run in job["runs"]:
        await FallingEdge(dut.clk)
        dut.rst.value = 1
        await bus.wait(3)
        dut.rst.value = 0
        t0 = time.perf_counter()
        world = None if run["world"] is None else np.array(run["world"], dtype=bool)
        out = await robot_job(bus, config, job_problem(run), tuple(run["start"]), world=world,
                              period=run["period"], step=run["step"], sensor=run["sensor"],
                              max_cycles=run["max_cycles"])
        out["sim_seconds"] = round(time.perf_counter() - t0, 2)
        dut._log.info("robot: %s after %d cycles, array %s (%.1f s)", out["reason"],
                      out["time"], out["status"], out["sim_seconds"])
        results.append(out)
    with open(os.environ["HARMONIC_RESULT"], "w") as f:
        json.dump(results, f)
