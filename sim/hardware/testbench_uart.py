"""cocotb bench of the design behind the UART bridge (``uart_top``, :class:`hdl.board.LinkedTop`).

The same job as :mod:`sim.hardware.testbench_top` (:func:`sim.hardware.job.run_job`), with the
host's bus transactions carried by :class:`sim.hardware.uart.UartLink` over a UART model
instead of driven on the bus ports. Job file (``config``, ``problems``) and result file (one
result per problem) as there; the job key ``checks``
(true, or ``"full"`` for the long bursts too) first runs :func:`bridge_checks`: every kind of
host-bus operation round-trips, and damaged frames (a flipped bit, a lost byte, an unknown
command) are refused, reported and not applied. The result then has ``checks``, and ``link``
(bytes and frames moved).
"""

from __future__ import annotations

import json
import os
import time

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import ClockCycles
from cocotb.utils import get_sim_time

from hdl.board import SIM_CLOCKS_PER_BIT, SIM_TIMEOUT
from hdl.host import ID_VALUE, REGISTERS, ram_address
from hdl.params import HarmonicConfig
from hdl.uart import (ANSWER_CHECKSUM, ANSWER_COMMAND, ANSWER_TIMEOUT, MAX_BURST, OP_READ,
                      OP_WRITE, crc8)
from sim.hardware.codec import Status
from sim.hardware.job import run_job
from sim.hardware.uart import CocotbUartPort, LinkError, UartLink, command_frame

PERIOD_NS = 10
#: Simulated seconds an answer may take to start (a whole burst of reads is far shorter).
ANSWER_TIMEOUT_S = 200e-6


def _config(job) -> HarmonicConfig:
    c = job["config"]
    return HarmonicConfig(array=tuple(c["array"]), cluster=tuple(c["cluster"]),
                          blocks=tuple(c["blocks"]), pmax=c["pmax"],
                          schedule=tuple(c["schedule"]), iters=c["iters"])


async def _refused(link: UartLink, frame: bytes, words: int) -> int | None:
    """The answer code of a frame the bridge should refuse (None if it was accepted)."""
    try:
        await link.command(frame, words)
    except LinkError as exc:
        return exc.code
    return None


async def bridge_checks(link: UartLink, port: CocotbUartPort, config: HarmonicConfig, *,
                        full: bool = False) -> dict:
    """Every host-bus operation through the bridge, and damaged frames; returns what was
    seen (the pytest side asserts on it). ``full`` adds bursts longer than one command."""
    out = {}
    out["id"] = (await link.read_many([REGISTERS["ID"]]))[0] == ID_VALUE
    # Registers: single writes, a burst of consecutive registers, reads back in one burst.
    await link.write_many([(REGISTERS["ROBOT_X"], 0x1234), (REGISTERS["ROBOT_Y"], 0x0567)])
    levels = [(REGISTERS["LEVEL"] + i, 4 + i) for i in range(4)]
    await link.write_many(levels + [(REGISTERS["N_LEVELS"], 4)])
    back = await link.read_many([REGISTERS["ROBOT_X"], REGISTERS["ROBOT_Y"]]
                                + [a for a, _ in levels] + [REGISTERS["N_LEVELS"]])
    out["registers"] = back == [0x1234, 0x0567, 4, 5, 6, 7, 4]
    # RAM window: a burst of words of every cluster, read back in bursts.
    ram = [(ram_address(config, k, w), (0x2AAAA ^ (k * 977 + w * 131)) & 0x3FFFF)
           for k in range(config.n_clusters) for w in range(8)]
    await link.write_many(ram)
    out["ram"] = await link.read_many([a for a, _ in ram]) == [d for _, d in ram]
    if full:
        # Longer than one command: a whole MAX_BURST command and the rest in another.
        long = [(ram_address(config, 0, w), w * 3 & 0x3FFFF) for w in range(MAX_BURST + 4)]
        await link.write_many(long)
        out["ram_long"] = await link.read_many([a for a, _ in long]) == [d for _, d in long]
    # Event and control writes: a set-goal event while idle is accepted and counted.
    await link.write_many([(REGISTERS["EVENT"], 0)])
    status = Status.decode((await link.read_many([REGISTERS["STATUS"]]))[0])
    out["event"] = not status.dropped

    # Damaged frames: refused with their code, nothing applied, the link works after.
    good = command_frame(OP_WRITE, REGISTERS["ROBOT_X"], [0x0BAD])
    flipped = bytearray(good)
    flipped[6] ^= 0x10
    out["flipped_code"] = await _refused(link, bytes(flipped), 0)
    bad_crc = good[:-1] + bytes([good[-1] ^ 1])
    out["bad_crc_code"] = await _refused(link, bad_crc, 0)
    port.corrupt = lambda i, b, drop=port.sent + 3: None if i == drop else b
    out["lost_code"] = await _refused(link, good, 0)
    port.corrupt = None
    unknown = bytes([0x3F]) + good[1:5]
    out["unknown_code"] = await _refused(link, unknown + bytes([crc8(unknown)]), 0)
    out["not_applied"] = (await link.read_many([REGISTERS["ROBOT_X"]]))[0] == 0x1234
    beyond = command_frame(OP_READ, 0xFFFFFF, 1)
    out["beyond_code"] = await _refused(link, beyond, 1)
    out["after"] = (await link.read_many([REGISTERS["ID"]]))[0] == ID_VALUE
    out["expected"] = {"flipped_code": ANSWER_CHECKSUM, "bad_crc_code": ANSWER_CHECKSUM,
                       "lost_code": ANSWER_TIMEOUT, "unknown_code": ANSWER_COMMAND,
                       "beyond_code": ANSWER_COMMAND}
    return out


async def _reset(dut):
    dut.rst.value = 1
    await ClockCycles(dut.clk, 3)
    dut.rst.value = 0
    await ClockCycles(dut.clk, 3)


@cocotb.test()
async def run_job_uart(dut):
    """The job's problems through the UART, the design reset before each (and the bridge
    checks first, if asked; their answers go with the first problem's result)."""
    job = json.loads(open(os.environ["HARMONIC_JOB"]).read())
    config = _config(job)
    cocotb.start_soon(Clock(dut.clk, PERIOD_NS, unit="ns").start())
    port = CocotbUartPort(dut.clk, dut.rx, dut.tx, SIM_CLOCKS_PER_BIT, PERIOD_NS)
    link = UartLink(port, answer_timeout_s=ANSWER_TIMEOUT_S, recovery_cycles=2 * SIM_TIMEOUT)
    await _reset(dut)
    checks = (await bridge_checks(link, port, config, full=job["checks"] == "full")
              if job.get("checks") else None)
    results = []
    for problem in job["problems"]:
        await _reset(dut)  # the checks and earlier problems wrote registers and RAM words
        t_wall, t_cpu = time.perf_counter(), time.process_time()
        sent, received = link.stats.sent, link.stats.received
        clocks0 = get_sim_time(unit="ns")
        result = await run_job(link, config, problem["const"], problem["sat"],
                               events=problem["events"], decide=problem.get("decide", []),
                               poll=int(job.get("poll", 500)))
        # The whole job's clocks and time (UART traffic included), so that their ratio is
        # the simulator's speed; the phases' wall times are in the *_seconds of run_job.
        result["sim_seconds"] = time.perf_counter() - t_wall
        result["sim_cpu_seconds"] = time.process_time() - t_cpu
        result["sim_clocks"] = int((get_sim_time(unit="ns") - clocks0) // PERIOD_NS)
        result["link"] = {**link.stats.as_dict(), "job_bytes": link.stats.sent - sent
                          + link.stats.received - received}
        result["checks"] = checks if not results else None
        results.append(result)
    with open(os.environ["HARMONIC_RESULT"], "w") as f:
        json.dump(results, f)
