"""The robot in the loop (issue 13): ``sim.planning.robot`` and ``harmonic run``."""

import csv
import json

import numpy as np
import pytest
from PIL import Image

from amaranth.sim import Simulator

from cases import cli_run
from hdl.host import REGISTERS
from hdl.params import MIN_PRECISION, HarmonicConfig
from hdl.top import HarmonicTop
from sim import golden
from sim.hardware.amaranth_host import amaranth_session
from sim.golden import bignum
from sim.hardware.codec import Decision, cell_centre
from sim.hardware.robot_bench import compare_loop, run_robot_hardware
from sim.maps import generators, load_map, reachable
from sim.planning.events import write_events
from sim.planning.robot import (RobotLoop, hide_obstacles, pass_decision, replay_to_end,
                                tick_period)
from sim.planning.trajectory import octile_distance

MAPS = "examples/maps"
SMALL = HarmonicConfig(array=(12, 18), cluster=(3, 6), blocks=(3, 2), pmax=64)


def harmonic(*args):
    """``harmonic`` in this process: its exit status and what it printed on stderr."""
    return cli_run(*args)


def _loop(world, known, goal, start, config=SMALL, **kw):
    problem = golden.prepare(known, [goal], config)
    return RobotLoop(config, problem, start, world=world, **kw).run()


def _far_pair(free, rng):
    ys, xs = np.nonzero(free)
    i, j = rng.choice(len(xs), size=2, replace=False)
    return (int(xs[i]), int(ys[i])), (int(xs[j]), int(ys[j]))


@pytest.mark.parametrize("seed", range(4))
def test_hidden_obstacles_reached_when_the_world_connects(seed):
    world = load_map(f"{MAPS}/movingai/lak105d.map").free
    rng = np.random.default_rng(seed)
    goal, start = _far_pair(world & reachable(world, [(24, 8)]), rng)
    known = hide_obstacles(world, 12, rng)
    r = _loop(world, known, goal, start, speed=float(rng.choice([0.05, 5.0])))
    connected = np.isfinite(octile_distance(world, [goal])[start[1], start[0]])
    assert connected
    if r.result.status == "complete":
        assert r.reached, r.reason
        assert r.goal == goal
    # Every cell the robot stood on is free in the world.
    for s in r.samples:
        assert world[int(s.y), int(s.x)]


def test_hidden_obstacle_becomes_an_event_when_seen():
    free = load_map(f"{MAPS}/two-rooms.txt").free
    world = free.copy()
    world[2, 9] = False                      # a pillar the map does not have
    r = _loop(world, free, (13, 4), (1, 1), config=HarmonicConfig(
        array=(6, 6), cluster=(3, 6), blocks=(2, 3), pmax=64), speed=0.01)
    assert r.reached
    assert [(e.kind, e.x, e.y, e.source) for e in r.events] == [
        ("set_obstacle", 9, 2, "sensor")]
    assert r.result.events_applied == 1
    assert r.const[2, 9] and not r.sat[2, 9]


def test_idle_time_is_jumped_over_at_a_realistic_speed():
    free = load_map(f"{MAPS}/two-rooms.txt").free
    cfg = HarmonicConfig(array=(6, 6), cluster=(3, 6), blocks=(2, 3), pmax=64)
    r = _loop(free, free, (13, 4), (1, 1), config=cfg)       # default speed
    assert r.reached
    period = tick_period(10.0 / 150e6 * 1000)
    assert r.period == period == 3_750_000
    # The array converged long before the first move; the drive is whole ticks after it.
    assert r.first_convergence < period
    assert all(s.cycle % period == 0 for s in r.samples)
    assert r.result.cycles == r.first_convergence


def test_robot_moves_while_the_array_still_computes():
    free = load_map(f"{MAPS}/two-rooms.txt").free
    cfg = HarmonicConfig(array=(6, 6), cluster=(3, 6), blocks=(2, 3), pmax=64)
    r = _loop(free, free, (13, 4), (1, 1), config=cfg, speed=20.0)
    assert r.reached
    moving = [s for s in r.samples[1:] if s.cycle < r.first_convergence]
    assert moving, "no move before the array first stopped"


def test_goal_moved_during_the_run_is_reached(tmp_path):
    events = tmp_path / "events.csv"
    write_events(events, [golden.Event(3000, "clear_goal", 13, 4),
                          golden.Event(3000, "set_goal", 8, 1)])
    out = tmp_path / "out"
    r = harmonic("run", f"{MAPS}/two-rooms.txt", "--goal", "13,4", "--start", "1,5",
                 "--array", "6x6", "--pmax", "64", "--speed", "2", "--events", events,
                 "--out", out, "-q")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["reached"] and s["goal"] == [8, 1]
    assert [e["kind"] for e in s["events"]] == ["clear_goal", "set_goal"]
    assert s["events_applied"] == 2


def test_boxed_in_robot_stops_with_a_reason(tmp_path):
    text = (tmp_path / "map.txt")
    text.write_text("##########\n#........#\n#........#\n#.......G#\n##########\n")
    world = tmp_path / "world.txt"
    world.write_text("##########\n#..#.....#\n#..#.....#\n####....G#\n##########\n")
    out = tmp_path / "out"
    r = harmonic("run", text, "--start", "1,1", "--world", world, "--array", "6x6",
                 "--pmax", "32", "--speed", "1", "--out", out, "-q")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert not s["reached"]
    assert s["reason"].startswith("cannot move")
    assert s["optimal_length"] is None
    assert {e["kind"] for e in s["events"]} == {"set_obstacle"}


def test_run_outputs(tmp_path):
    out = tmp_path / "out"
    r = harmonic("run", f"{MAPS}/two-rooms.txt", "--goal", "13,4", "--start", "1,1",
                 "--array", "6x6", "--pmax", "64", "--speed", "5", "--out", out, "-q")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    for key in ("reached", "cycles", "seconds_at_150MHz", "path_length", "path_length_ratio",
                "events_seen", "precision", "hardware_cycles", "first_convergence_cycles",
                "plan_cycles"):
        assert key in s
    assert s["reached"] and 0.8 < s["path_length_ratio"] < 1.3
    with open(out / "trajectory.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["cycle", "x", "y", "direction"]
    assert rows[1] == ["0", "1.5", "1.5", "none"]
    cycles = [int(r[0]) for r in rows[1:]]
    assert cycles == sorted(cycles) and cycles[-1] <= s["cycles"]
    assert int(float(rows[-1][1])) == 13 and int(float(rows[-1][2])) == 4
    assert Image.open(out / "run.png").format == "PNG"
    gif = Image.open(out / "run.gif")
    assert gif.format == "GIF" and gif.n_frames > 1


@pytest.mark.parametrize("args, message", [
    (["--start", "0,0"], "start 0,0 is"),
    (["--start", "1,1", "--world", f"{MAPS}/room-3x3.txt"], "must be the same size"),
    (["--start", "1,1", "--speed", "0"], "--speed 0: must be positive"),
    (["--start", "1,1", "--sim", "modelsim"], "--sim 'modelsim': unknown"),
    (["--start", "1,1", "--sim", "icarus", "--speed", "20"], "shorter than the host needs"),
])
def test_bad_input_one_line_exit_2(tmp_path, args, message):
    out = tmp_path / "out"
    r = harmonic("run", f"{MAPS}/two-rooms.txt", "--goal", "13,4", *args, "--array", "6x6",
                 "--pmax", "64", "--out", out)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and message in r.stderr, r.stderr
    assert not out.exists()


def test_scenario_mode_hides_obstacles_and_sums_up(tmp_path):
    out = tmp_path / "out"
    r = harmonic("run", f"{MAPS}/movingai/lak105d.map", "--scen",
                 f"{MAPS}/movingai/lak105d.map.scen", "--limit", "3", "--hide", "8",
                 "--speed", "1", "--array", "12x18", "--pmax", "96", "--out", out, "-q")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["runs"] == 3 == len(s["scenarios"])
    world = load_map(f"{MAPS}/movingai/lak105d.map").free
    for rec in s["scenarios"]:
        assert len(rec["hidden"]) == 8
        assert all(not world[y, x] for x, y in rec["hidden"])
        if rec["status"] == "complete":
            assert rec["reached"]
    assert s["reached"] == sum(rec["reached"] for rec in s["scenarios"])
    assert all(rec["plan_cycles"] > 0 for rec in s["scenarios"])


# -- the golden loop's decision timing against the design (Amaranth simulation) ----------------
def _rtl_decision_changes(config, problem, x_fixed, y_fixed, n_cycles):
    """Counter values at which a host read of ``DECISION`` first returns each new decision,
    with its valid bit and triangle, for a robot standing at ``(x_fixed, y_fixed)``."""
    dut = HarmonicTop(config)
    out = {}

    async def bench(ctx):
        host = amaranth_session(ctx, dut.bus, config)
        await host.load_map(problem.const, problem.sat, verify=False)
        await host.bus.write_many([(REGISTERS["ROBOT_X"], x_fixed),
                                   (REGISTERS["ROBOT_Y"], y_fixed)])
        await host.start()
        # Past the run's uncounted first cycles (START), so that the counter goes up by one
        # every cycle from the first read on (no decision comes that early).
        await host.bus.wait(4)
        # One read a cycle: the counter, then DECISION at every following counter value.
        out["words"] = await host.bus.read_many(
            [REGISTERS["CYCLES_LO"]] + [REGISTERS["DECISION"]] * n_cycles)

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    first, *words = out["words"]
    changes, count = [], Decision.count_of(words[0])
    for i, w in enumerate(words):
        if Decision.count_of(w) != count:
            count = Decision.count_of(w)
            changes.append((first + 1 + i, w & 1, (w >> 1 & 3) if w & 1 else 0))
    return changes


def _golden_decisions(config, problem, rx, ry):
    """The golden loop's decisions for a robot standing at ``(rx, ry)`` (fixed point): per
    decision its precision, the counter value it is readable from, its valid bit and triangle;
    and the run's cycles."""
    made = []
    model = golden.GoldenModel(config, problem, on_pass=lambda m, b, pad, c: made.append(
        (m.precision, pass_decision(config, b, pad, c, m.precision, rx, ry))))
    r = model.run()
    decided = [(p, ready, int(d.valid), d.triangle if d.valid else 0)
               for p, made_p in made if made_p for ready, d in [made_p]]
    return decided, r.cycles


@pytest.mark.slow
def test_decisions_are_readable_when_the_golden_loop_says():
    """Every decision the design makes during a run comes at the counter value, and with the
    outputs, that :func:`sim.planning.robot.pass_decision` gives (the robot's timing)."""
    config = HarmonicConfig(array=(6, 6), cluster=(3, 6), blocks=(2, 2), pmax=16,
                            schedule=(8, 16), iters=3)
    free = generators.random_obstacles(12, 11, 0.15, seed=1).free
    ys, xs = np.nonzero(free)
    problem = golden.prepare(free, [(int(xs[len(xs) // 2]), int(ys[len(xs) // 2]))], config)
    rx, ry = cell_centre(int(xs[3])), cell_centre(int(ys[3]))
    decided, cycles = _golden_decisions(config, problem, rx, ry)
    gold = [d[1:] for d in decided]
    rtl = _rtl_decision_changes(config, problem, rx, ry, cycles)
    assert len(gold) > 10
    assert rtl == gold


def test_decisions_at_the_lowest_precision_are_readable():
    """The passes of the lowest precision (``p = MIN_PRECISION``) give their decisions too, at
    the counter values the golden loop says: the top reads whether a pass goes on in a cycle
    every precision sends in (a later one lost every decision of p = 5)."""
    config = HarmonicConfig(array=(6, 6), cluster=(3, 6), blocks=(1, 2), pmax=8,
                            schedule=(MIN_PRECISION, 8), iters=2)
    free = generators.random_obstacles(6, 12, 0.15, seed=2).free
    ys, xs = np.nonzero(free)
    problem = golden.prepare(free, [(int(xs[-1]), int(ys[-1]))], config)
    rx, ry = cell_centre(int(xs[0])), cell_centre(int(ys[0]))
    decided, cycles = _golden_decisions(config, problem, rx, ry)
    assert sum(d[0] == MIN_PRECISION for d in decided) >= 3
    rtl = _rtl_decision_changes(config, problem, rx, ry, cycles)
    assert rtl == [d[1:] for d in decided]


# -- the loop on the generated hardware (cocotb), bit for bit with the golden loop -------------
def _loops(config, cases, sim):
    """Golden loops and their hardware runs (one simulator process): per case, the golden
    run, its array run on to the end, and the hardware's answers."""
    golds, jobs = [], []
    for world, known, goal, start, speed, sensor in cases:
        problem = golden.prepare(known, [goal], config)
        loop = RobotLoop(config, problem, start, world=world, speed=speed, sensor=sensor)
        run = loop.run()
        golds.append((run, replay_to_end(config, problem, run.events)))
        jobs.append(dict(problem=problem, start=start, world=world, period=loop.period,
                         step=loop.robot.step, sensor=sensor, max_cycles=loop.max_cycles))
    return [(run, final, hw) for (run, final), hw in
            zip(golds, run_robot_hardware(config, jobs, sim=sim))]


def _assert_loop_equal(run, final, hw):
    gold_traj = np.array([[s.cycle, s.x_fixed, s.y_fixed, *(s.direction or (0, 0))]
                          for s in run.samples])
    hw_traj = np.array([[c, x, y, dx or 0, dy or 0] for c, x, y, dx, dy in hw["samples"]])
    assert np.array_equal(hw_traj, gold_traj)
    assert hw["events"] == [[e.time, e.cycle, e.kind, e.x, e.y] for e in run.events]
    assert (hw["reached"], hw["reason"], hw["time"]) == (run.reached, run.reason, run.time)
    counters = ("status", "precision", "cycles", "block_iterations", "sweeps", "events_applied")
    assert [hw[k] for k in counters] == [getattr(final, k) for k in counters]
    assert np.array_equal(hw["values"], bignum.to_ints(final.values))
    assert compare_loop(run, final, hw) == []


def test_golden_and_hardware_loops_equal_with_a_hidden_obstacle():
    """Two obstacles the robot's map lacks, seen while the array still computes: the design
    driven by the host's controller does what the golden loop does, cycle for cycle."""
    free = load_map(f"{MAPS}/two-rooms.txt").free
    world = free.copy()
    world[2, 9] = world[3, 4] = False
    config = HarmonicConfig(array=(6, 6), cluster=(3, 6), blocks=(2, 3), pmax=32)
    # Speed 2.8: the robot sees both obstacles while the array computes (the property below
    # depends on the design's timing: at 3.0 the second came at the convergence once the
    # host's reads took a cycle more; since the decision's and the sweep end's extra cycles
    # the array still runs when the robot arrives).
    [(run, final, hw)] = _loops(config, [(world, free, (13, 4), (1, 1), 2.8, 3.0)], "icarus")
    assert run.reached and len(run.events) == 2
    # The events came while the array ran (it may still run when the robot arrives: no first
    # convergence), the robot moved while it ran, and the design confirmed the events' cycles.
    running_until = run.first_convergence if run.first_convergence is not None else run.time
    assert all(e.cycle < running_until for e in run.events)
    assert hw["checked_event_cycles"] == 2
    assert any(s.cycle < running_until for s in run.samples[1:])
    _assert_loop_equal(run, final, hw)


def _random_case(seed, shape=(12, 18), hide=6):
    rng = np.random.default_rng(seed)
    world = generators.random_obstacles(*shape, 0.2, seed=seed).free
    ys, xs = np.nonzero(world)
    i, j = rng.choice(len(xs), 2, replace=False)
    goal, start = (int(xs[i]), int(ys[i])), (int(xs[j]), int(ys[j]))
    known = hide_obstacles(world, hide, rng)
    return world, known, goal, start, float(rng.choice([1.0, 2.5, 5.0])), 2.5


@pytest.mark.slow
def test_hardware_loops_equal_on_random_maps_and_a_bundled_map():
    """Random 12x18 maps with hidden obstacles (events while running and while stopped, time
    jumps, restarts), then lak105d with hidden obstacles on the demo's 12x18 array (Verilator)."""
    config = HarmonicConfig(array=(6, 6), cluster=(3, 6), blocks=(2, 3), pmax=32)
    cases = [c for c in map(_random_case, range(8))
             if reachable(c[1], [c[2]])[c[3][1], c[3][0]]]
    results = _loops(config, cases, "icarus")
    for run, final, hw in results:
        _assert_loop_equal(run, final, hw)
    assert sum(len(run.events) for run, _, _ in results) >= 8
    world = load_map(f"{MAPS}/movingai/lak105d.map").free
    big = HarmonicConfig(array=(12, 18), cluster=(3, 6), blocks=(3, 2), pmax=64)
    rng = np.random.default_rng(5)
    cases = []
    for _ in range(2):
        goal, start = _far_pair(world & reachable(world, [(24, 8)]), rng)
        cases.append((world, hide_obstacles(world, 10, rng), goal, start, 2.5, 3.0))
    for run, final, hw in _loops(big, cases, "verilator"):
        _assert_loop_equal(run, final, hw)
