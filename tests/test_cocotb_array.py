"""The one-block array's Verilog under cocotb + Icarus, bit-exact with the golden model.

One build directory per parameter set, under pytest's temporary folder; waveforms only with
``WAVES=1`` (then written into that build directory).
"""

import json
import os
import shutil
from pathlib import Path

import pytest

from sim.hardware.runner import ICARUS_ARGS
from gen.verilog import write_unit
from hdl.params import HarmonicConfig
from sim.maps import generators

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.skipif(shutil.which("iverilog") is None,
                                reason="Icarus Verilog is missing: apt-get install iverilog")


def _case(name):
    if name == "maze":
        free = generators.perfect_maze(3, 6, seed=1).free[:6, :12].copy()
        goal = (5, 3)
    elif name == "random":
        free = generators.random_obstacles(6, 12, 0.25, seed=3).free.copy()
        goal = (11, 5)
    elif name == "room":
        free = generators.empty_room(6, 12).free.copy()
        goal = (1, 1)   # corner of the room inside its walls
    else:
        raise KeyError(name)
    free[goal[1], goal[0]] = True
    return free, [goal]


def run_bench(tmp_path, name, p, *, pmax=128, iters=6, per_iteration=True):
    from cocotb_tools.runner import get_runner
    from cocotb_tools.check_results import get_results

    config = HarmonicConfig(array=(6, 12), cluster=(3, 6), blocks=(1, 1), pmax=pmax,
                            schedule=(p,), iters=iters)
    build = tmp_path / f"{name}_p{p}_pmax{pmax}_i{iters}"
    build.mkdir(parents=True, exist_ok=True)
    src = write_unit(config, "array", build)
    free, goals = _case(name)
    params = build / "bench.json"
    params.write_text(json.dumps({
        "config": {"array": list(config.array), "cluster": list(config.cluster),
                   "pmax": pmax, "schedule": list(config.schedule), "iters": iters},
        "free": free.astype(int).tolist(), "goals": [list(g) for g in goals],
        "per_iteration": per_iteration,
    }))
    waves = os.environ.get("WAVES") == "1"
    runner = get_runner("icarus")
    # -g2005: see sim/hardware/runner.py (Icarus 11 leaves always @* blocks X at time 0 under
    # the -g2012 that cocotb passes).
    runner.build(sources=[src], hdl_toplevel="array", build_dir=build,
                 timescale=("1ns", "1ps"), waves=waves, build_args=ICARUS_ARGS)
    pythonpath = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    results = runner.test(hdl_toplevel="array", test_module="sim.hardware.testbench_array",
                          build_dir=build, test_dir=build, waves=waves,
                          extra_env={"HARMONIC_BENCH": str(params), "PYTHONPATH": pythonpath})
    tests, fails = get_results(Path(results))
    assert (tests, fails) == (1, 0), f"cocotb: {fails} of {tests} failed, see {build}"


CASES = [("maze", 8), ("random", 32)]  # p = 128 in the slow set


@pytest.mark.parametrize("name,p", CASES, ids=[f"{n}-p{p}" for n, p in CASES])
def test_cocotb_array(tmp_path, name, p):
    run_bench(tmp_path, name, p)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["room", "maze"])
def test_cocotb_array_p128(tmp_path, name):
    run_bench(tmp_path, name, 128)
