"""The robot's decision window (:mod:`hdl.window`) against a plain numpy pick.

(``tests/test_window.py`` holds the map window of ``sim/maps/window.py``.)
"""

import numpy as np
import pytest
from amaranth.sim import Simulator

from hdl.params import HarmonicConfig
from hdl.window import Window

CONFIGS = [
    HarmonicConfig(array=(6, 12), cluster=(3, 6), blocks=(1, 2), pmax=12),
    HarmonicConfig(array=(9, 12), cluster=(3, 4), blocks=(1, 1), pmax=8),
    # One cluster (one tap, the OR trees of one input), and 5x4 = 20 clusters (taps ORed in
    # groups of 5, the last group short of none; 4 groups).
    HarmonicConfig(array=(3, 6), cluster=(3, 6), blocks=(1, 1), pmax=8),
    HarmonicConfig(array=(15, 24), cluster=(3, 6), blocks=(1, 1), pmax=8),
    # A row of 16 clusters: half-perimeter 17, so three levels of trees (BUS_TREE_REACH),
    # a select latency of 4 and a window latency of 6.
    HarmonicConfig(array=(3, 96), cluster=(3, 6), blocks=(1, 1), pmax=8),
]


def golden(padded, y, x):
    """Streams (h, n, e, s, w) of node (y, x): a pick from the padded matrix."""
    Y, X = y + 1, x + 1
    return [padded[Y, X], padded[Y - 1, X], padded[Y, X + 1], padded[Y + 1, X], padded[Y, X - 1]]


def rtl_run(config, frames, positions):
    """Present ``frames[t]`` (padded bit matrices) at cycle t; read the outputs
    ``config.WINDOW_LATENCY`` cycles later. The selects are set ``config.SELECT_LATENCY``
    cycles before the first frame (the registers between ``x``, ``y`` and stage 1)."""
    dut = Window(config)
    R, C = config.array
    got = []

    async def bench(ctx):
        for (y, x), frames_here in zip(positions, frames):
            ctx.set(dut.x, x)
            ctx.set(dut.y, y)
            await ctx.tick().repeat(config.SELECT_LATENCY)
            outs = []
            for t in range(len(frames_here) + config.WINDOW_LATENCY):
                if t < len(frames_here):
                    f = frames_here[t]
                    ctx.set(dut.bits, int("".join(str(b) for b in f[1:-1, 1:-1].ravel()[::-1]), 2))
                    ctx.set(dut.north, int("".join(str(b) for b in f[0, 1:-1][::-1]), 2))
                    ctx.set(dut.south, int("".join(str(b) for b in f[-1, 1:-1][::-1]), 2))
                    ctx.set(dut.west, int("".join(str(b) for b in f[1:-1, 0][::-1]), 2))
                    ctx.set(dut.east, int("".join(str(b) for b in f[1:-1, -1][::-1]), 2))
                if t >= config.WINDOW_LATENCY:
                    outs.append([ctx.get(getattr(dut, d)) for d in "hnesw"])
                await ctx.tick()
            got.append(outs)

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    return got


@pytest.mark.parametrize("config", CONFIGS, ids=["6x12", "9x12_clusters_3x4", "3x6_one_cluster",
                                                  "15x24_20_clusters", "3x96_three_levels"])
def test_window_picks_the_robots_streams(config):
    R, C = config.array
    rng = np.random.default_rng(7)
    # Every node as the robot's, corners and edges included (border neighbours), 3 frames each.
    positions = [(y, x) for y in range(R) for x in range(C)]
    frames = []
    for _ in positions:
        here = []
        for _ in range(3):
            f = rng.integers(0, 2, size=(R + 2, C + 2))
            f[0, 0] = f[0, -1] = f[-1, 0] = f[-1, -1] = 0
            here.append(f)
        frames.append(here)
    ref = [[golden(f, y, x) for f in fr] for (y, x), fr in zip(positions, frames)]
    got = rtl_run(config, frames, positions)
    assert np.array_equal(np.array(got), np.array(ref))


def test_window_checks_its_config():
    with pytest.raises(TypeError, match="HarmonicConfig"):
        Window("6x12")
