"""The whole design with a two-level bus tree (18 clusters) and a three-level one (a row of
16 clusters) under cocotb, against the golden model.

From 17 clusters on, the control bus and the array's host word port reach the clusters
through two levels of register copies (``HarmonicConfig.BUS_TREE_STAGES``,
``hdl/bus_tree.py``): the datapath runs a cycle further behind the FSM, the flags come back a
cycle later, the event engine's schedule and the host's read latency move. The cycle model
carries all of it; this run holds the design to it on a real map, with events (a goal moved,
an obstacle added and one removed) and decisions, bit for bit and cycle for cycle.

A row of 16 clusters is one level by the fan-out but 17 clusters of half-perimeter, so three by
the reach (``BUS_TREE_REACH``): the bus, the host port, the border's control and the Early/Cvg
trees three levels deep, the window's selects and OR tree too (``SELECT_LATENCY`` 4,
``WINDOW_LATENCY`` 6).
"""

import os
import shutil

import numpy as np
import pytest
from scipy import ndimage

from hdl.params import HarmonicConfig
from sim import golden
from sim.hardware import runner as S
from sim.maps import load_map

SIM = os.environ.get("HARMONIC_SIM") or S.default_simulator()
#: 2x9 clusters of 3x6: the smallest array shape with a two-level tree.
CONFIG = HarmonicConfig(array=(6, 54), cluster=(3, 6), blocks=(2, 1), pmax=32,
                        schedule=(16, 32), iters=4)
#: 1x16 clusters of 3x6: three levels by the trees' reach.
ROW = HarmonicConfig(array=(3, 96), cluster=(3, 6), blocks=(3, 1), pmax=32,
                     schedule=(16, 32), iters=4)

pytestmark = pytest.mark.xdist_group("cocotb_tree")


def _problem():
    """A 12x50 band of den009d (bundled), the goal in its largest connected part."""
    free = load_map("examples/maps/movingai/den009d.map").free[11:23, :50].copy()
    labels, _ = ndimage.label(free)
    biggest = np.bincount(labels.ravel())[1:].argmax() + 1
    ys, xs = np.nonzero(labels == biggest)
    goal = (int(xs[len(xs) // 2]), int(ys[len(xs) // 2]))
    new_goal = (int(xs[3]), int(ys[3]))
    cell = (int(xs[-5]), int(ys[-5]))
    wall = next((int(x), int(y)) for y, x in zip(*np.nonzero(~free)) if 0 < x < 49 and 0 < y < 11)
    events = ((3000, "clear_goal", *goal), (3000, "set_goal", *new_goal),
              (7000, "set_obstacle", *cell), (11000, "clear_obstacle", *wall))
    return free, goal, events, new_goal


@pytest.fixture(scope="module")
def run():
    if SIM == "icarus" and shutil.which("iverilog") is None:
        pytest.skip("Icarus Verilog is missing: apt-get install iverilog")
    free, goal, events, new_goal = _problem()
    problem = golden.prepare(free, [goal], CONFIG)
    ys, xs = np.nonzero(~problem.const[:12, :50])
    decide = tuple((int(x), int(y)) for x, y in list(zip(xs, ys))[::7])
    hw, = S.run_problems(CONFIG, [S.Problem(problem.const, problem.sat, events, decide)],
                         sim=SIM)
    model, ref = S.golden_replay(CONFIG, problem, hw["events"])
    return problem, hw, model, ref, new_goal, decide


def test_the_tree_has_two_levels():
    assert CONFIG.n_clusters == 18 and CONFIG.BUS_TREE_STAGES == 2
    assert CONFIG.BUS_LATENCY == 3 and CONFIG.HOST_READ_LATENCY == 6


def test_two_level_tree_matches_the_golden_model(run):
    problem, hw, model, ref, new_goal, _ = run
    assert ref.status == "complete"
    assert hw["events_applied"] == 4 == ref.events_applied
    assert model.sat[new_goal[1], new_goal[0]]
    assert S.compare(CONFIG, model, ref, hw) == []
    assert hw["cycles"] == ref.cycles and hw["block_iterations"] == ref.block_iterations


def test_two_level_tree_decisions(run):
    _, hw, _, _, _, decide = run
    assert len(hw["decisions"]) == len(decide) > 5
    assert S.compare_decisions(hw["values"][:12, :50], hw["decisions"]) == []


@pytest.fixture(scope="module")
def row_run():
    if SIM == "icarus" and shutil.which("iverilog") is None:
        pytest.skip("Icarus Verilog is missing: apt-get install iverilog")
    er, ec = ROW.env_shape
    free = load_map("examples/maps/movingai/random512-10-0.map").free[:er, :ec].copy()
    labels, _ = ndimage.label(free)
    biggest = np.bincount(labels.ravel())[1:].argmax() + 1
    ys, xs = np.nonzero(labels == biggest)
    goal = (int(xs[len(xs) // 2]), int(ys[len(xs) // 2]))
    cell = (int(xs[-5]), int(ys[-5]))
    events = ((2500, "set_obstacle", *cell), (6000, "set_goal", int(xs[3]), int(ys[3])))
    problem = golden.prepare(free, [goal], ROW)
    ys, xs = np.nonzero(~problem.const)
    decide = tuple((int(x), int(y)) for x, y in list(zip(xs, ys))[::23])
    hw, = S.run_problems(ROW, [S.Problem(problem.const, problem.sat, events, decide)], sim=SIM)
    model, ref = S.golden_replay(ROW, problem, hw["events"])
    return hw, model, ref, decide


def test_the_row_has_three_levels_by_its_reach():
    assert ROW.n_clusters == 16 and ROW.BUS_TREE_STAGES == 3 and ROW.flag_tree_stages == 3
    assert ROW.SELECT_LATENCY == 4 and ROW.WINDOW_LATENCY == 6


def test_three_level_trees_match_the_golden_model(row_run):
    hw, model, ref, _ = row_run
    assert hw["events_applied"] == 2 == ref.events_applied
    assert S.compare(ROW, model, ref, hw) == []
    assert hw["cycles"] == ref.cycles and hw["block_iterations"] == ref.block_iterations


def test_three_level_trees_decisions(row_run):
    hw, _, _, decide = row_run
    er, ec = ROW.env_shape
    assert len(hw["decisions"]) == len(decide) > 5
    assert S.compare_decisions(hw["values"][:er, :ec], hw["decisions"]) == []
