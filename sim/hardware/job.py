"""The host's planning job, over any transport: what a simulation bench and a board both run.

:func:`run_job` identifies the design (its ``ID`` and configuration words), loads the map,
starts, sends the events at their clocks, waits for the end and reads back the counters, every
value and the decisions asked for, through :class:`~sim.hardware.host.HostSession`. The caller
holds the answers against the golden model (:func:`sim.hardware.runner.compare`); the transport
(cocotb bus, cocotb UART, serial port) is the only difference between the places it runs.
"""

from __future__ import annotations

import time

from hdl.host import REGISTERS
from hdl.params import EVENT_CYCLE_READ, HarmonicConfig
from sim.hardware.codec import Status
from sim.hardware.host import HardwareError, HostSession

__all__ = ["run_job", "config_words", "read_decisions", "run_record"]

#: Clocks between an event write and the read of its acceptance (``STATUS`` first, so from
#: ``EVENT_CYCLE_READ`` on).
EVENT_SETTLE = EVENT_CYCLE_READ - 1


def event_step(config: HarmonicConfig) -> int:
    """Clocks the job counts for one event's exchange: the write, the wait, two reads and
    their answer, one spare."""
    return 1 + EVENT_SETTLE + 2 + config.HOST_READ_LATENCY + 1


def config_words(config: HarmonicConfig) -> list[int]:
    """``CONFIG0`` and ``CONFIG1`` as the design of ``config`` reports them (``hdl/host.py``)."""
    return [config.rows | config.cols << 8 | config.blocks[0] << 16 | config.blocks[1] << 24,
            config.pmax | config.iters << 16 | config.cluster[0] << 24
            | config.cluster[1] << 28]


async def run_job(transport, config: HarmonicConfig, const, sat, *, events=(), decide=(),
                  poll: int = 500) -> dict:
    """Run one problem on the design behind ``transport`` and return what it read back.

    Parameters
    ----------
    transport
        A bus transport (``write_many``, ``read_many``, ``wait``).
    const, sat : nested lists or arrays of 0/1
        Environment-sized constant flags and Sat bits.
    events : iterable of (clock, kind, x, y)
        Written about ``clock`` cycles after the start (the hardware's own cycle counter at
        acceptance is what is returned).
    decide : iterable of (x, y)
        Cells whose decision is read after the run.
    poll : int
        Clocks between two reads of ``STATUS``.

    Returns
    -------
    dict
        ``load_seconds``, ``run_seconds``, ``readback_seconds`` (wall time of the phases),
        ``status``, ``precision``, ``cycles``, ``block_iterations``, ``sweeps``,
        ``events_applied``, ``events`` (accepted ``[cycle, kind, x, y]``), ``values``
        (decimal strings), ``flags``, ``decisions``.
    """
    t_load = time.perf_counter()
    host = HostSession(transport, config)
    await host.identify()
    words = await transport.read_many([REGISTERS["CONFIG0"], REGISTERS["CONFIG1"]])
    if words != config_words(config):
        raise HardwareError(f"the design reports CONFIG0/1 = {words[0]:#010x}/{words[1]:#010x}, "
                            f"not those of {config.describe()}")
    await host.load_map(const, sat)
    t_run = time.perf_counter()
    await host.start()
    clock = 0
    accepted = []
    for at, kind, x, y in sorted(events):
        if at > clock:
            await transport.wait(at - clock)
            clock = at
        await host.event(kind, x, y)
        await transport.wait(EVENT_SETTLE)
        status, ev_cycle = await transport.read_many([REGISTERS["STATUS"],
                                                      REGISTERS["EVENT_CYCLE"]])
        if Status.decode(status).dropped:
            raise HardwareError(f"event {kind} at {x},{y} was dropped")
        accepted.append([ev_cycle, kind, x, y])
        clock += event_step(config)
    await transport.wait(event_step(config))
    status = await host.wait_done(poll)
    t_read = time.perf_counter()
    counters = await host.counters()
    values, flags = await host.read_values(status.precision)

    decisions = await read_decisions(host, decide)
    return {
        "load_seconds": t_run - t_load, "run_seconds": t_read - t_run,
        "readback_seconds": time.perf_counter() - t_read,
        **run_record(status, counters, accepted, values, flags, decisions),
    }


async def read_decisions(host: HostSession, decide) -> list[dict]:
    """The decision and position outputs at every ``(x, y)`` of ``decide``, as the runner
    compares them with the golden model."""
    decisions = []
    for x, y in decide:
        d = await host.decide(x, y)
        decisions.append({"x": x, "y": y, "valid": int(d.valid), "triangle": d.triangle,
                          "dx": d.dx, "dy": d.dy,
                          "position": [d.local_x, d.local_y, d.block, int(d.inside)]})
    return decisions


def run_record(status: Status, counters, accepted, values, flags, decisions) -> dict:
    """What a host job read back, in the keys ``sim.hardware.runner.compare`` reads."""
    return {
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
    }
