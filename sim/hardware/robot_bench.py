"""The robot loop on the generated hardware: the host's controller over the bus, and its runner.

:func:`robot_job` is the controller of :class:`sim.planning.robot.RobotLoop` (the same
:class:`~sim.planning.robot.Robot`: sensing, moves, its map) talking to the design only
through a :class:`~sim.hardware.host.HostSession` transport, on the schedule the golden loop
replays:

- a tick at robot clock ``T`` is due at counter ``t = T - idle``. The host reads the clock,
  waits exactly so that its reads of ``TICK_READS`` (``CYCLES_LO``, ``DECISION``,
  ``DIRECTION``) fall on ``t``, ``t + 1``, ``t + 2``; the counter read says whether the array
  still ran at ``t`` (it reads ``t``) or had stopped (it reads less);
- running: it senses, moves along the direction if ``DECISION`` is valid and fresh (bit 3: its
  pass began after the last position write), and writes from ``t + writes_at(config)`` on the events,
  then ``ROBOT_X``, ``ROBOT_Y``;
- stopped: time jumps (no idle clock is simulated): it senses, asks for a decision on request
  (``CONTROL`` bit 1, the read-only pass), moves, writes; events restart the array and the
  robot's clock keeps the jump (``idle = T - stopped``).

Every event's ``EVENT_CYCLE`` is computed from that schedule and checked against the design
on the last event of each tick (the one the register still holds). When the robot is done the
host waits for the array's end and reads the counters and every value. :func:`run_robot_hardware`
builds the design for Icarus or Verilator (the shared cache of :mod:`sim.hardware.runner`)
and runs :mod:`sim.hardware.testbench_robot` on it in one simulator process.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from hdl.host import REGISTERS
from hdl.params import EVENT_CYCLE_READ, HarmonicConfig
from sim import golden
from sim.golden import bignum
from sim.hardware.codec import Decision, Status, event_word
from sim.hardware.host import HardwareError, HostSession
from sim.hardware.runner import ROOT, SimulationError, build, default_simulator, simulator_env
from sim.planning.controller import Robot
from sim.planning.robot import EVENT_PUSH, TICK_READS, stopped_event_cycle, writes_at

__all__ = ["robot_job", "run_robot_hardware", "compare_loop", "job_problem", "FRESH_BIT",
           "MIN_PERIOD"]

#: ``DECISION`` bit saying the decision's pass began after the last position write.
FRESH_BIT = 3
#: Shortest tick period the host keeps on the bus: a clock read (5 cycles) and its lead, the
#: tick's reads and writes, the read-back of ``EVENT_CYCLE``, with room for a few events.
MIN_PERIOD = 48


def clock_lead(config: HarmonicConfig) -> int:
    """Cycles from the ``CYCLES_LO`` read of :meth:`HostSession.clock` to the first read of
    the next call when it does not wait: ``CYCLES_HI`` follows, and the call ends with its
    answer."""
    return 1 + config.HOST_READ_LATENCY


#: Cycles between two reads of ``DECISION`` while the read-only pass runs.
DECIDE_POLL = 8


def _signed16(v: int) -> int:
    return v - ((v >> 15) & 1) * (1 << 16)


async def robot_job(transport, config: HarmonicConfig, problem: golden.Problem, start, *,
                    world, period: int, step: float, sensor: float, max_cycles: int) -> dict:
    """Run the robot loop on the design behind ``transport``.

    Returns
    -------
    dict
        ``reached``, ``reason``, ``time`` (robot clock at the end), ``samples``
        (``[cycle, x_fixed, y_fixed, dx, dy]``), ``events`` (``[time, cycle, kind, x, y]``),
        ``checked_event_cycles`` (how many the design confirmed), and after the array's end
        ``status``, ``precision``, ``cycles``, ``block_iterations``, ``sweeps``,
        ``events_applied``, ``values`` (decimal strings), ``flags``.
    """
    host = HostSession(transport, config)
    await host.identify()
    await host.load_map(problem.const, problem.sat)
    robot = Robot(problem, start, world=world, step=step, sensor=sensor)
    samples = [[0, robot.x, robot.y, None, None]]
    events: list[list] = []
    checked = 0
    idle = 0
    next_tick = period
    # The robot stands at its start before the array starts (the golden loop's first passes
    # see it there).
    await transport.write_many([(REGISTERS["ROBOT_X"], robot.x), (REGISTERS["ROBOT_Y"], robot.y)])
    await host.start()
    reached, reason, end = False, "", 0

    async def send(items, batch, cycles):
        """Write the tick's events and position; check the last event's EVENT_CYCLE."""
        nonlocal checked
        if items:
            await transport.write_many(items)
        if batch:
            # The last event is in STATUS and EVENT_CYCLE EVENT_CYCLE_READ cycles after its
            # write; the position writes after it count towards that.
            await transport.wait(EVENT_CYCLE_READ - 1 - (len(items) - len(batch)))
            status, ev_cycle = await transport.read_many([REGISTERS["STATUS"],
                                                          REGISTERS["EVENT_CYCLE"]])
            if Status.decode(status).dropped:
                raise HardwareError(f"an event of the tick at {batch[0][0]} was dropped")
            if ev_cycle != cycles[-1]:
                raise HardwareError(f"EVENT_CYCLE {ev_cycle}, the host's schedule says "
                                    f"{cycles[-1]}")
            checked += 1

    while True:
        tick_time = next_tick
        t = tick_time - idle
        status, now = await host.clock()
        running = not status.done
        if running:
            left = t - now - clock_lead(config)
            if left < 0:
                raise HardwareError(f"tick at counter {t} missed (the bus was busy until "
                                    f"{now}): the tick period {period} is too short")
            await transport.wait(left)
            counter, dec, direction = await transport.read_many(
                [REGISTERS[n] for n in TICK_READS])
            if counter > t:
                raise HardwareError(f"counter {counter} read at the tick's cycle {t}")
            running = counter == t
            stopped = counter
        else:
            stopped = now
        next_tick += period
        if robot.at_goal():
            reached, reason, end = True, "reached the goal", tick_time
            break
        if tick_time > max_cycles:
            reason, end = f"cycle limit {max_cycles} reached", tick_time
            break
        sensed = robot.sense()
        if not running:
            # On request: the read-only pass over the robot's block.
            before = Decision.count_of(await host.read(REGISTERS["DECISION"]))
            await host.write(REGISTERS["CONTROL"], 2)
            while True:
                await transport.wait(DECIDE_POLL)
                dec = await host.read(REGISTERS["DECISION"])
                if Decision.count_of(dec) != before:
                    break
            direction = await host.read(REGISTERS["DIRECTION"])
            cycles = [stopped_event_cycle(stopped, i) for i in range(len(sensed))]
            usable = bool(dec & 1)
        else:
            w = t + writes_at(config)
            cycles = [w + i + EVENT_PUSH for i in range(len(sensed))]
            usable = bool(dec & 1) and bool(dec >> FRESH_BIT & 1)
        dx, dy = _signed16(direction & 0xFFFF), _signed16(direction >> 16 & 0xFFFF)
        moved = usable and robot.move(dx, dy)
        if moved:
            samples.append([tick_time, robot.x, robot.y, dx, dy])
        items = [(REGISTERS["EVENT"], event_word(k, x, y)) for k, x, y in sensed]
        if moved:
            items += [(REGISTERS["ROBOT_X"], robot.x), (REGISTERS["ROBOT_Y"], robot.y)]
        batch = [[tick_time, c, k, x, y] for c, (k, x, y) in zip(cycles, sensed)]
        await send(items, batch, cycles)
        events += batch
        if moved and robot.at_goal():
            reached, reason, end = True, "reached the goal", tick_time
            break
        if not running:
            if not moved and not sensed:
                reason, end = robot.no_move_reason(bool(dec & 1)), tick_time
                break
            if sensed:
                idle = tick_time - stopped
    status = await host.wait_done()
    counters = await host.counters()
    values, flags = await host.read_values(status.precision)
    return {
        "reached": reached, "reason": reason, "time": end, "samples": samples,
        "events": events, "checked_event_cycles": checked,
        "status": status.state, "precision": status.precision, "cycles": counters.cycles,
        "block_iterations": counters.block_iterations, "sweeps": counters.sweeps,
        "events_applied": counters.events,
        "values": [[str(v) for v in row] for row in values],
        "flags": flags.astype(int).tolist(),
    }


def run_robot_hardware(config: HarmonicConfig, runs, *, sim: str | None = None,
                       quiet: bool = True) -> list[dict]:
    """Run robot loops on the design in one simulator process (one build, one start).

    Parameters
    ----------
    runs : sequence of dict
        Each with ``problem`` (golden.Problem), ``start``, ``world`` (grid-sized bool or
        None), ``period``, ``step``, ``sensor``, ``max_cycles``; the design is reset before
        each.
    sim : str, optional
        ``icarus`` or ``verilator`` (default :func:`sim.hardware.runner.default_simulator`).

    Returns
    -------
    list of dict
        :func:`robot_job`'s answers, ``values`` as an object array of ints, ``flags`` as
        bool, plus ``sim_seconds`` (wall time of the loop in the simulator) and
        ``build_seconds`` (0 when the build came from the cache).
    """
    sim = sim or default_simulator()
    made = build(config, sim, quiet=quiet)
    env = simulator_env(sim)
    work = Path(tempfile.mkdtemp(prefix="robot-", dir=made.path))
    job = {"config": config.as_dict(), "runs": [_run_job(r) for r in runs]}
    (work / "job.json").write_text(json.dumps(job))
    run_env = dict(os.environ, **env, HARMONIC_JOB=str(work / "job.json"),
                   HARMONIC_RESULT=str(work / "result.json"),
                   PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
                   COCOTB_RESULTS_FILE=str(work / "results.xml"))
    code = (
        "from cocotb_tools.runner import get_runner\n"
        f"r = get_runner({sim!r})\n"
        f"r.test(test_module='sim.hardware.testbench_robot', hdl_toplevel='top', "
        f"hdl_toplevel_lang='verilog', build_dir={str(made.path)!r}, test_dir={str(work)!r}, "
        f"results_xml={str(work / 'results.xml')!r}, timescale=('1ns', '1ps'), "
        f"log_file={str(work / 'sim.log')!r})\n")
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", code], env=run_env, cwd=work,
                          capture_output=True, text=True)
    (work / "runner.log").write_text(proc.stdout + proc.stderr)
    if proc.returncode != 0 or not (work / "result.json").exists():
        raise SimulationError(f"{sim} robot loop failed; see {work / 'sim.log'}")
    results = json.loads((work / "result.json").read_text())
    if isinstance(results, dict) and "error" in results:
        raise SimulationError(f"{sim} robot loop: {results['error']}; see {work / 'sim.log'}")
    for r in results:
        r["values"] = np.array([[int(v) for v in row] for row in r["values"]], dtype=object)
        r["flags"] = np.array(r["flags"], dtype=bool)
        r["build_seconds"] = made.seconds if made.made_now else 0.0
        r["process_seconds"] = round(time.perf_counter() - t0, 2)
    if "HARMONIC_KEEP" not in os.environ:
        shutil.rmtree(work, ignore_errors=True)
    return results


def _run_job(r: dict) -> dict:
    p = r["problem"]
    world = r.get("world")
    return {"const": p.const.astype(int).tolist(), "sat": p.sat.astype(int).tolist(),
            "map_shape": list(p.map_shape), "start": list(r["start"]),
            "world": None if world is None else np.asarray(world).astype(int).tolist(),
            "period": r["period"], "step": r["step"], "sensor": r["sensor"],
            "max_cycles": r["max_cycles"]}


def job_problem(run: dict) -> golden.Problem:
    """The :class:`golden.Problem` of a job entry (the bench's side of :func:`_run_job`)."""
    const = np.array(run["const"], dtype=bool)
    sat = np.array(run["sat"], dtype=bool)
    return golden.Problem(const, sat, tuple(run["map_shape"]), np.zeros_like(const), [])


def compare_loop(run, final: golden.Result, hw: dict) -> list[str]:
    """Differences between the golden loop (``run``: a :class:`sim.planning.robot.RobotRun`,
    ``final``: :func:`sim.planning.robot.replay_to_end` of its events) and the hardware's
    (:func:`robot_job`); empty when they are equal."""
    diffs = []
    gold_samples = [[s.cycle, s.x_fixed, s.y_fixed, *(s.direction or (None, None))]
                    for s in run.samples]
    if gold_samples != hw["samples"]:
        first = next((i for i, (a, b) in enumerate(zip(gold_samples, hw["samples"]))
                      if a != b), min(len(gold_samples), len(hw["samples"])))
        diffs.append(f"trajectory: {len(hw['samples'])} samples on the hardware, "
                     f"{len(gold_samples)} golden, first difference at {first}: hardware "
                     f"{hw['samples'][first:first + 1]}, golden {gold_samples[first:first + 1]}")
    gold_events = [[e.time, e.cycle, e.kind, e.x, e.y] for e in run.events]
    if gold_events != hw["events"]:
        diffs.append(f"events: hardware {hw['events'][:6]}, golden {gold_events[:6]}")
    for key, want in (("reached", run.reached), ("reason", run.reason), ("time", run.time),
                      ("status", final.status), ("precision", final.precision),
                      ("cycles", final.cycles), ("block_iterations", final.block_iterations),
                      ("sweeps", final.sweeps), ("events_applied", final.events_applied)):
        if hw[key] != want:
            diffs.append(f"{key}: hardware {hw[key]!r}, golden {want!r}")
    gold = bignum.to_ints(final.values)
    if not np.array_equal(hw["values"], gold):
        diffs.append(f"values differ at {int((hw['values'] != gold).sum())} nodes")
    return diffs
