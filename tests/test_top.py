"""The whole design in Amaranth's simulator, driven through the host bus only."""

import numpy as np
import pytest
from amaranth.sim import Simulator

from hdl.host import ID_VALUE, REGISTERS
from hdl.params import EVENT_CYCLE_READ, HarmonicConfig
from hdl.top import HarmonicTop
from sim import golden
from sim.golden import bignum
from sim.maps import generators
from sim.hardware.amaranth_host import amaranth_session

# One cluster in 2x2 blocks keeps the Amaranth runs short; LARGE (four clusters) is the slow twin.
SMALL = HarmonicConfig(array=(3, 6), cluster=(3, 6), blocks=(2, 2), pmax=24,
                       schedule=(8, 16, 24), iters=3)
NARROW = HarmonicConfig(array=(3, 6), cluster=(3, 6), blocks=(2, 2), pmax=12,
                        schedule=(6, 12), iters=3)   # too few bits for its map: incomplete
LARGE = HarmonicConfig(array=(6, 12), cluster=(3, 6), blocks=(2, 2), pmax=24,
                       schedule=(8, 16, 24), iters=3)


def _problem(config, seed=1, middle=True):
    er, ec = config.env_shape
    grid = generators.random_obstacles(er, ec - 1, 0.15, seed=seed)
    ys, xs = np.nonzero(grid.free)
    i = len(xs) // 2 if middle else -1
    return golden.prepare(grid.free, [(int(xs[i]), int(ys[i]))], config)


def rtl_run(config, problem, events=(), monitor=None):
    """Load, start, (events at given clocks), wait, read everything back; ``monitor(sim)``
    may add processes to the simulator before it runs."""
    dut = HarmonicTop(config)
    out = {}

    async def bench(ctx):
        host = amaranth_session(ctx, dut.bus, config)
        out["id"] = await host.read(REGISTERS["ID"])
        await host.load_map(problem.const, problem.sat, verify=False)
        await host.start()
        accepted, clock = [], 0
        for at, kind, x, y in events:
            await host.bus.wait(max(1, at - clock))
            await host.event(kind, x, y)
            await host.bus.wait(EVENT_CYCLE_READ - 1)
            accepted.append((await host.read(REGISTERS["EVENT_CYCLE"]), kind, x, y))
            clock = at + 6
        status = await host.wait_done(poll=64)
        counters = await host.counters()
        values, flags = await host.read_values(status.precision)
        out.update(status=status.state, precision=status.precision, cycles=counters.cycles,
                   block_iterations=counters.block_iterations, sweeps=counters.sweeps,
                   events_applied=counters.events, values=values, flags=flags, events=accepted)

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    if monitor is not None:
        monitor(sim)
    sim.run()
    return out


def golden_run(config, problem, accepted=()):
    model = golden.GoldenModel(config, problem,
                               [golden.Event(int(c), k, x, y) for c, k, x, y in accepted])
    r = model.run()
    return model, r


def _same(rtl, model, r):
    assert rtl["id"] == ID_VALUE
    assert (rtl["status"], rtl["precision"]) == (r.status, r.precision)
    assert (rtl["sweeps"], rtl["block_iterations"]) == (r.sweeps, r.block_iterations)
    assert rtl["events_applied"] == r.events_applied
    assert rtl["cycles"] == r.cycles
    assert np.array_equal(rtl["values"], bignum.to_ints(r.values))
    assert np.array_equal(rtl["flags"], model.const)


@pytest.mark.parametrize("config", [SMALL, pytest.param(LARGE, marks=pytest.mark.slow)],
                         ids=["3x6", "6x12"])
def test_top_runs_four_blocks_to_completion_like_the_golden_model(config):
    problem = _problem(config)
    rtl = rtl_run(config, problem)
    model, r = golden_run(config, problem)
    assert r.status == "complete" and r.precision == 24
    _same(rtl, model, r)


@pytest.mark.parametrize("config", [NARROW, pytest.param(LARGE, marks=pytest.mark.slow)],
                         ids=["3x6", "6x12"])
def test_top_reports_incomplete_like_the_golden_model(config):
    problem = _problem(config, seed=2, middle=False)
    rtl = rtl_run(config, problem)
    model, r = golden_run(config, problem)
    assert r.status == "incomplete"
    _same(rtl, model, r)


def test_top_events_match_the_golden_model_replay():
    problem = _problem(SMALL, seed=4, middle=False)
    free = ~problem.const
    ys, xs = np.nonzero(free)
    goal = problem.goals[0]
    events = [(900, "set_obstacle", int(xs[3]), int(ys[3])),
              (1500, "clear_goal", *goal),
              (1510, "set_goal", int(xs[len(xs) // 2]), int(ys[len(xs) // 2]))]
    rtl = rtl_run(SMALL, problem, events)
    model, r = golden_run(SMALL, problem, rtl["events"])
    assert r.events_applied == 3
    _same(rtl, model, r)
