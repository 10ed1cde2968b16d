"""Position module: hardware against the golden model on block corners, edges, random points."""

import itertools
import random

import numpy as np
import pytest
from amaranth.sim import Simulator

from hdl.params import POSITION_FRACTION, HarmonicConfig
from hdl.position import Position
from sim.golden.decision import position

F = POSITION_FRACTION
CONFIGS = {
    "default_66x72_2x2": HarmonicConfig(),
    "small_6x12_3x2": HarmonicConfig(array=(6, 12), blocks=(3, 2), pmax=31),
    "single_block": HarmonicConfig(array=(6, 12), blocks=(1, 1), pmax=31),
}


def rtl_run(config, points):
    """``[(inside, block, X, Y)]`` of the combinational hardware for fixed-point ``points``."""
    dut = Position(config)
    out = []

    async def testbench(ctx):
        for x, y in points:
            ctx.set(dut.x, x)
            ctx.set(dut.y, y)
            out.append((ctx.get(dut.inside), ctx.get(dut.block), ctx.get(dut.local_x),
                        ctx.get(dut.local_y)))

    sim = Simulator(dut)
    sim.add_testbench(testbench)
    sim.run()
    return np.array(out, dtype=np.int64)


def golden(config, points):
    """The same from :func:`sim.golden.decision.position`; outside the environment: ``(0, 0, 0, 0)``."""
    out = []
    for x, y in points:
        try:
            out.append((1, *position(x, y, config)))
        except ValueError:
            out.append((0, 0, 0, 0))
    return np.array(out, dtype=np.int64)


def edge_points(config):
    """Every combination of the first, second, second-last and last node of every block, in
    both axes, with the smallest and largest fraction, and the nodes just outside."""
    def axis(size, count, width):
        nodes = {b * size + o for b in range(count) for o in (0, 1, size - 2, size - 1)}
        nodes |= {size * count, (1 << (width - F)) - 1}          # outside
        return sorted(n for n in nodes if 0 <= n < 1 << (width - F))
    dut = Position(config)
    xs = axis(config.cols, config.blocks[1], dut.x_width)
    ys = axis(config.rows, config.blocks[0], dut.y_width)
    fracs = (0, (1 << F) - 1)
    return [((X << F) | fx, (Y << F) | fy)
            for X, Y, fx, fy in itertools.product(xs, ys, fracs, fracs)]


def random_points(config, count, seed):
    dut = Position(config)
    rng = random.Random(seed)
    return [(rng.getrandbits(dut.x_width), rng.getrandbits(dut.y_width)) for _ in range(count)]


@pytest.mark.parametrize("config", CONFIGS.values(), ids=CONFIGS.keys())
def test_block_corners_and_edges(config):
    points = edge_points(config)
    assert np.array_equal(rtl_run(config, points), golden(config, points))


@pytest.mark.parametrize("config", CONFIGS.values(), ids=CONFIGS.keys())
def test_random_points(config):
    points = random_points(config, 1000, seed=config.cols * config.n_blocks)
    ref = golden(config, points)
    assert ref[:, 0].any() and not ref[:, 0].all()      # both inside and outside points
    assert np.array_equal(rtl_run(config, points), ref)


def test_small_config_every_cell():
    config = CONFIGS["small_6x12_3x2"]
    dut = Position(config)
    points = [((X << F) | fx, (Y << F) | fy)
              for X in range(1 << (dut.x_width - F)) for Y in range(1 << (dut.y_width - F))
              for fx, fy in ((0, 0), ((1 << F) - 1, 128))]
    ref = golden(config, points)
    assert np.array_equal(rtl_run(config, points), ref)
    assert sorted(set(ref[ref[:, 0] == 1, 1])) == list(range(6))


# -- golden model, by hand --------------------------------------------------------------------
@pytest.mark.parametrize("x,y,want", [
    (0, 0, (0, 0, 0)),
    (71.99, 65.99, (0, 71, 65)),
    (72.0, 0.5, (1, 0, 0)),
    (0.0, 66.0, (2, 0, 0)),
    (143.99, 131.99, (3, 71, 65)),
    (100.5, 70.25, (3, 28, 4)),
])
def test_golden_by_hand(x, y, want):
    assert position(int(x * 2**F), int(y * 2**F), CONFIGS["default_66x72_2x2"]) == want


@pytest.mark.parametrize("x,y,match", [
    (144 << F, 0, r"\(x, y\) = \(36864, 0\)"),
    (0, 132 << F, r"\(0, 33792\)"),
    (-1, 0, r"\(-1, 0\)"),
])
def test_golden_outside(x, y, match):
    with pytest.raises(ValueError, match=match):
        position(x, y, CONFIGS["default_66x72_2x2"])


def test_golden_rejects_types():
    with pytest.raises(TypeError, match="x must be a fixed-point integer, not 1.5"):
        position(1.5, 0, CONFIGS["default_66x72_2x2"])
    with pytest.raises(TypeError, match="config must be a HarmonicConfig, not None"):
        position(0, 0, None)


# -- construction -----------------------------------------------------------------------------
def test_ports():
    dut = Position(CONFIGS["default_66x72_2x2"])       # 132 x 144 nodes
    assert (len(dut.x), len(dut.y)) == (8 + F, 8 + F)
    assert (len(dut.block), len(dut.local_x), len(dut.local_y)) == (2, 7, 7)
    dut = Position(CONFIGS["single_block"], fraction=0)
    assert (len(dut.x), len(dut.y), len(dut.block)) == (4, 3, 1)


@pytest.mark.parametrize("args,kwargs,error,match", [
    ((None,), {}, TypeError, "config must be a HarmonicConfig, not None"),
    ((CONFIGS["single_block"],), {"fraction": -1}, ValueError,
     "fraction must be non-negative, not -1"),
    ((CONFIGS["single_block"],), {"fraction": "8"}, TypeError,
     "fraction must be an integer, not '8'"),
], ids=["config", "fraction_negative", "fraction_str"])
def test_constructor_checks(args, kwargs, error, match):
    with pytest.raises(error, match=match):
        Position(*args, **kwargs)
