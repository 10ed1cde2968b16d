"""The control module on its own: states, counters and cycles against the cycle model.

The array is replaced by scripted Early (changed) and Cvg (stuck) inputs, so that every
branch of the schedule can be driven and its cycle count checked against ``hdl/params.py``.
"""

import pytest
from amaranth.sim import Simulator

from hdl.control import STATUS, Control
from hdl.events import EVENT_CODES
from hdl.params import HarmonicConfig

CONFIG = HarmonicConfig(array=(6, 12), cluster=(3, 6), blocks=(1, 2), pmax=12,
                        schedule=(6, 12), iters=3)


def run_control(config, *, changes, stuck, events=(), limit=20000):
    """Run a whole schedule; ``changes[v]`` is the number of changing iterations of visit
    ``v`` (0 after the list), ``stuck(level)`` the Cvg input. Returns counters and visits.
    """
    dut = Control(config)
    out = {"visits": []}

    async def bench(ctx):
        ctx.set(dut.start, 1)
        await ctx.tick()
        ctx.set(dut.start, 0)
        visit, its = 0, 0
        pending = list(events)
        # The clusters latch BUS_TREE_STAGES cycles after the control's bus (the bus tree);
        # the array's OR tree shows their flags flag_latency cycles later.
        tree = [0] * (config.BUS_TREE_STAGES + config.flag_latency)
        for _ in range(limit):
            if pending and ctx.get(dut.cycles) >= pending[0][0]:
                _, kind, block, cluster, bit = pending.pop(0)
                ctx.set(dut.event, {"kind": EVENT_CODES[kind], "block": block,
                                    "top": config.block_base(block) + config.flag_address,
                                    "cluster": cluster, "bit": bit})
                ctx.set(dut.event_valid, 1)
            else:
                ctx.set(dut.event_valid, 0)
            if ctx.get(dut.bus.node.latch):
                its += 1
                n = changes[visit] if visit < len(changes) else 0
                still = its <= n
                tree.append(int(still))
                if not still or its == config.iters:
                    out["visits"].append((ctx.get(dut.precision), its))
                    visit, its = visit + 1, 0
            else:
                tree.append(0)
            ctx.set(dut.changed, tree.pop(0))
            ctx.set(dut.stuck, stuck(ctx.get(dut.level)))
            if ctx.get(dut.status) in (STATUS["complete"], STATUS["incomplete"]):
                break
            await ctx.tick()
        out.update(status=ctx.get(dut.status), cycles=ctx.get(dut.cycles),
                   sweeps=ctx.get(dut.sweeps), block_iterations=ctx.get(dut.block_iterations),
                   precision=ctx.get(dut.precision), events=ctx.get(dut.events))

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    return out


def model_cycles(config, visits, levels, sweeps, events=0):
    return (config.clear_cycles() + levels * config.LEVEL_CYCLES
            + sweeps * config.SWEEP_END_CYCLES + events * config.event_cycles()
            + sum(config.visit_cycles(p, n) for p, n in visits))


def test_everything_stable_completes_after_one_sweep():
    r = run_control(CONFIG, changes=[], stuck=lambda level: 0)
    assert r["status"] == STATUS["complete"] and r["precision"] == 6
    assert r["sweeps"] == 1 and r["block_iterations"] == CONFIG.n_blocks
    assert r["visits"] == [(6, 1), (6, 1)]
    assert r["cycles"] == model_cycles(CONFIG, r["visits"], levels=1, sweeps=1)


def test_early_stop_and_iteration_limit():
    # Visits change for 5, 1, 0, 0 iterations: I = 3 cuts the first; the next sweep is stable.
    r = run_control(CONFIG, changes=[5, 1], stuck=lambda level: 0)
    assert r["visits"] == [(6, 3), (6, 2), (6, 1), (6, 1)]
    assert r["sweeps"] == 2 and r["block_iterations"] == 7
    assert r["cycles"] == model_cycles(CONFIG, r["visits"], levels=1, sweeps=2)


def test_stuck_nodes_raise_precision_then_end_incomplete():
    r = run_control(CONFIG, changes=[], stuck=lambda level: 1)
    assert r["status"] == STATUS["incomplete"] and r["precision"] == 12
    assert r["visits"] == [(6, 1), (6, 1), (12, 1), (12, 1)]
    assert r["cycles"] == model_cycles(CONFIG, r["visits"], levels=2, sweeps=2)


def test_stuck_only_at_the_first_level():
    r = run_control(CONFIG, changes=[], stuck=lambda level: level == 0)
    assert r["status"] == STATUS["complete"] and r["precision"] == 12


def test_lowering_event_is_held_then_applied_and_the_run_falls():
    # An obstacle added while rising is held until the sweep converges, then applied; the
    # run then sweeps again (falling), and completes.
    r = run_control(CONFIG, changes=[2], stuck=lambda level: 0,
                    events=[(50, "set_obstacle", 1, 0, 3)])
    assert r["events"] == 1 and r["status"] == STATUS["complete"]
    # Sweep 1 changes (event held at the second visit), sweep 2 converges, the held event
    # is applied, sweep 3 (falling) converges: complete.
    assert r["sweeps"] == 3 and r["visits"] == [(6, 3), (6, 1), (6, 1), (6, 1), (6, 1), (6, 1)]
    assert r["cycles"] == model_cycles(CONFIG, r["visits"], levels=1, sweeps=3,
                                       events=1) + CONFIG.HOLD_CYCLES


def test_the_schedule_starts_after_the_decision_cycle():
    # At 30x72 the control decides in cycle 10 of a pass. A schedule from 5 bits (passes of
    # 7 cycles) ran for ever before the check (still running after 6,000 cycles, 850 block
    # iterations of a stable map); from 9 bits every cut pass counted as an iteration too.
    assert HarmonicConfig(array=(30, 72), blocks=(1, 2), pmax=12).lowest_precision == 10
    with pytest.raises(ValueError, match="decides in cycle 10 .* start at 10 bits"):
        HarmonicConfig(array=(30, 72), blocks=(1, 2), pmax=12, schedule=(9, 12))
    config = HarmonicConfig(array=(30, 72), cluster=(3, 6), blocks=(1, 2), pmax=12,
                            schedule=(10, 12), iters=3)
    r = run_control(config, changes=[], stuck=lambda level: 0)
    assert r["status"] == STATUS["complete"] and r["block_iterations"] == config.n_blocks
    assert r["cycles"] == model_cycles(config, r["visits"], levels=1, sweeps=1)


def test_control_checks_its_config():
    with pytest.raises(TypeError, match="HarmonicConfig"):
        Control("66x72")
    with pytest.raises(ValueError, match="levels"):
        Control(HarmonicConfig(array=(6, 12), blocks=(1, 1), pmax=100,
                               schedule=tuple(range(5, 101, 5))))


def test_control_checks_the_datapath_stages(monkeypatch):
    # The clusters and border nodes are built with READ_LATENCY = 3 stages; a config that
    # says otherwise is refused rather than run out of step.
    config = HarmonicConfig(array=(6, 12), blocks=(1, 1), pmax=16)
    monkeypatch.setattr(HarmonicConfig, "READ_LATENCY", 2)
    with pytest.raises(ValueError, match="READ_LATENCY is 2; the datapath has 3 stages"):
        Control(config)
