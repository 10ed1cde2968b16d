"""Random goal/obstacle event mixes in the golden model: the properties that must hold
whatever the order and timing of the events (issue 10, item 4; SPEC section 2); mixes of the
same kind on the generated hardware, equal to the golden replay bit for bit, counters
included; ``--events`` on the command line.

For every seed: the run stops; its values are a fixed point of the map it ends with; they are
not below that map's least fixed point (at the final precision); the stuck count is the stuck
count of the values, and the status agrees with it.
"""

import json
import os
import shutil

import numpy as np
import pytest

from cases import cli_run, event_case
from hdl.params import EVENT_CYCLE_READ, HarmonicConfig
from sim import golden
from sim.golden import bignum
from sim.hardware import runner as S
from sim.hardware.host import event_lead
from sim.maps import load_map
from sim.planning.events import read_events, write_events

SEEDS = range(100)
#: Two small shapes, alternating by seed: four blocks (border storage between them) and two.
SHAPES = (dict(shape=(8, 12), blocks=(2, 2), schedule=(8, 16, 24), horizon=15000),
          dict(shape=(6, 12), blocks=(1, 2), schedule=(8, 16, 24), horizon=8000))


def _fixed_point(const, sat, values, p) -> bool:
    new = golden.update(golden.padded(values), const, golden.const_value(sat, p), p)
    return np.array_equal(new, values)


@pytest.mark.parametrize("seed", SEEDS)
def test_random_event_mix(seed):
    case = event_case(seed, **SHAPES[seed % 2])
    model = golden.GoldenModel(case.config, case.problem(), case.events, max_sweeps=20000)
    r = model.run()  # raises RuntimeError if it does not stop
    p = r.precision
    assert r.events_applied == len(case.events)
    assert r.events_held <= len(case.events)
    assert _fixed_point(model.const, model.sat, r.values, p)
    least, _ = golden.jacobi(model.const, model.sat, p)
    assert (bignum.to_ints(r.values) >= bignum.to_ints(least)).all()
    stuck = int(golden.stuck_mask(r.values, model.const, p).sum())
    assert r.stuck == stuck
    assert r.status == ("complete" if stuck == 0 else "incomplete")
    if r.status == "incomplete":
        assert p == case.config.schedule[-1]


# -- the same kind of mixes on the generated hardware (cocotb), bit for bit ---------------------
#: Seeds run in cocotb by default, and further ones behind the slow marker.
HW_SEEDS = range(10)
HW_SLOW_SEEDS = range(10, 40)
#: One configuration for every hardware seed, so one build serves them all.
HW_CONFIG = HarmonicConfig(array=(6, 6), cluster=(3, 6), blocks=(1, 2), pmax=16,
                           schedule=(8, 16), iters=3)
SIM = os.environ.get("HARMONIC_SIM") or S.default_simulator()
#: The earliest EVENT_CYCLE a host's event can get after the start (see _check).
FIRST_EVENT = 2 + event_lead(HW_CONFIG)
#: Cycles from one event's EVENT_CYCLE to the earliest next one on the bench's bus
#: (``sim/hardware/testbench_top.py``): the clock read (three reads), the write, the wait for
#: EVENT_CYCLE, its two reads; each batch of reads answered HOST_READ_LATENCY cycles later.
EVENT_SPACING = 3 + 1 + (EVENT_CYCLE_READ - 1) + 2 + 2 * HW_CONFIG.HOST_READ_LATENCY


def _hw_case(seed):
    case = event_case(seed, shape=(6, 12), array=HW_CONFIG.array, blocks=HW_CONFIG.blocks,
                      schedule=HW_CONFIG.schedule, horizon=3000)
    case.config = HW_CONFIG
    return case


def hardware_vs_golden(seeds) -> dict:
    """Every seed's mix in one simulator process, each with its golden replay and the
    differences between the two."""
    if SIM == "icarus" and shutil.which("iverilog") is None:
        pytest.skip("Icarus Verilog is missing: apt-get install iverilog")
    cases = [_hw_case(s) for s in seeds]
    problems = [c.problem() for c in cases]
    hws = S.run_problems(HW_CONFIG, [
        S.Problem(p.const, p.sat, tuple((e.cycle, e.kind, e.x, e.y) for e in c.events))
        for c, p in zip(cases, problems)], sim=SIM)
    out = {}
    for seed, case, problem, hw in zip(seeds, cases, problems, hws):
        model, ref = S.golden_replay(HW_CONFIG, problem, hw["events"])
        out[seed] = (case, hw, ref, S.compare(HW_CONFIG, model, ref, hw))
    return out


@pytest.fixture(scope="module")
def hardware_runs():
    return hardware_vs_golden(list(HW_SEEDS))


def _check(case, hw, ref, diffs):
    assert diffs == []
    assert hw["events_applied"] == len(case.events) == ref.events_applied
    # The events reached the design in the file's order, cycles non-decreasing.
    assert [(k, x, y) for _, k, x, y in hw["events"]] == [(e.kind, e.x, e.y)
                                                          for e in case.events]
    accepted = [c for c, *_ in hw["events"]]
    assert accepted == sorted(accepted)
    # Taken at its cycle, or before it when the run had already ended (the counter stops at
    # the end); later only behind the event written just before it (then exactly
    # EVENT_SPACING after it), or when it is due before the host can first write one: its
    # clock read after the start sees the counter at 2, and the write lands event_lead
    # cycles later.
    for i, (event, cycle) in enumerate(zip(case.events, accepted)):
        if i == 0 or event.cycle >= accepted[i - 1] + EVENT_SPACING:
            assert cycle <= max(event.cycle, FIRST_EVENT)
        else:
            assert cycle <= max(event.cycle, accepted[i - 1] + EVENT_SPACING)


@pytest.mark.parametrize("seed", HW_SEEDS)
def test_random_event_mix_on_hardware(hardware_runs, seed):
    _check(*hardware_runs[seed])


@pytest.mark.slow
def test_more_random_event_mixes_on_hardware():
    for run in hardware_vs_golden(list(HW_SLOW_SEEDS)).values():
        _check(*run)


# -- --events FILE on the command line -------------------------------------------------------
def _harmonic(*args):
    return cli_run(*args)


def test_event_file_round_trip(tmp_path):
    events = [golden.Event(10, "set_goal", 1, 2), golden.Event(10, "clear_obstacle", 0, 0),
              golden.Event(500, "set_obstacle", 3, 1)]
    write_events(tmp_path / "e.csv", events)
    assert read_events(tmp_path / "e.csv", (4, 5)) == events


def test_plan_with_events_matches_the_golden_model(tmp_path):
    path = tmp_path / "events.csv"
    path.write_text("cycle,kind,x,y\n# the goal moves, a wall opens\n"
                    "2000,clear_goal,13,4\n2000,set_goal,2,2\n6000,clear_obstacle,6,1\n")
    out = tmp_path / "out"
    r = _harmonic("plan", "examples/maps/two-rooms.txt", "--goal", "13,4", "--start", "12,5",
                  "--array", "6x6", "--pmax", "64", "--events", path, "--out", out, "-q")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    free = load_map("examples/maps/two-rooms.txt").free
    config = HarmonicConfig(array=(6, 6), cluster=(3, 6), blocks=(2, 3), pmax=64)
    model = golden.GoldenModel(config, golden.prepare(free, [(13, 4)], config),
                               read_events(path, free.shape))
    ref = model.run()
    assert (s["events_applied"], s["events_held"], s["cycles"]) == (
        ref.events_applied, ref.events_held, ref.cycles)
    assert ref.events_applied == 3
    assert s["goals"] == [[2, 2]] and s["paths"][0]["goal"] == [2, 2]
    npz = np.load(out / "potential.npz")
    assert np.array_equal(bignum.to_ints(bignum.from_limbs64(npz["limbs"], ref.precision)),
                          bignum.to_ints(ref.values)[:7, :15])


@pytest.mark.parametrize("rows, message", [
    ("10,jump,1,1", "line 2: unknown kind 'jump'"),
    ("10,set_goal,15,1", "line 2: cell 15,1 is outside the 15x7 map"),
    ("-5,set_goal,1,1", "line 2: cycle -5 is negative"),
    ("10,set_goal,1,1\n5,set_goal,2,1", "line 3: cycle 5 comes after cycle 10"),
    ("1,set_goal,1", "line 2: '1,set_goal,1' has 3 fields"),
    ("x,set_goal,1,1", "line 2: cycle 'x' is not a whole number"),
])
def test_bad_event_rows_exit_2_and_write_nothing(tmp_path, rows, message):
    path = tmp_path / "events.csv"
    path.write_text("cycle,kind,x,y\n" + rows + "\n")
    out = tmp_path / "out"
    r = _harmonic("plan", "examples/maps/two-rooms.txt", "--array", "6x6", "--pmax", "64",
                  "--events", path, "--out", out)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and message in r.stderr, r.stderr
    assert not out.exists()


def test_events_refused_with_resampling(tmp_path):
    path = tmp_path / "events.csv"
    write_events(path, [golden.Event(10, "set_obstacle", 3, 3)])
    r = _harmonic("plan", "examples/maps/two-rooms.txt", "--scale", "2", "--events", path,
                  "--out", tmp_path / "out")
    assert r.returncode == 2 and "cannot be used with --scale/--cell" in r.stderr
