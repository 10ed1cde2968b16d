"""Robot maps on the command line: goals in metres, cropping, resampling, automatic
configuration, ``harmonic precision``, and one-line errors for what cannot work."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from gen.cli import main
from hdl.params import MIN_PRECISION
from sim.golden import bignum
from sim.maps import load_map
from sim.planning.precision import find_precision

MAPS = "examples/maps"


class Run:
    """What a command did: exit status, stdout, stderr."""

    def __init__(self, capsys, *args):
        # In the test's process: the command line's imports cost seconds a subprocess.
        try:
            self.returncode = main([str(a) for a in args])
        except SystemExit as exc:
            self.returncode = exc.code
        self.stdout, self.stderr = capsys.readouterr()


@pytest.fixture(scope="module")
def house(tmp_path_factory):
    """A ROS map as a robot makes it: unknown space (205) around a walled room split by a
    wall with a door, a free patch nobody reaches, origin off the map's corner."""
    folder = tmp_path_factory.mktemp("house")
    px = np.full((60, 80), 205, dtype=np.uint8)
    px[9:37, 14:57] = 0
    px[10:36, 15:56] = 254
    px[10:29, 35] = 0
    px[45:50, 60:70] = 254
    (folder / "house.pgm").write_bytes(b"P5\n80 60\n255\n" + px.tobytes())
    yml = folder / "house.yaml"
    yml.write_text("image: house.pgm\nresolution: 0.05\norigin: [-3.0, -2.5, 0.0]\n"
                   "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return yml


GOAL_M, START_M = "-2.0,-0.5", "-0.5,-1.0"  # cells (20, 19) and (50, 29) of the house


def _plan(capsys, out, *args):
    r = Run(capsys, "plan", *args, "--out", out)
    assert r.returncode == 0, r.stderr
    return r, json.loads((out / "summary.json").read_text()), np.load(out / "potential.npz")


def _ints(npz):
    return bignum.to_ints(bignum.from_limbs64(npz["limbs"], int(npz["precision"])))


def test_cropping_keeps_the_map_coordinates_and_every_path(house, tmp_path, capsys):
    flags = [house, "--goal-world", GOAL_M, "--start-world", START_M, "--start", "40,12",
             "--precision", "24", "-q"]
    r, crop, cnpz = _plan(capsys, tmp_path / "crop", *flags)
    _, whole, wnpz = _plan(capsys, tmp_path / "whole", *flags, "--no-crop")
    assert "cropped to 43x28 cells at 14,9" in r.stderr
    assert crop["frame"]["offset"] == [14, 9] and crop["frame"]["crop"] == [28, 43]
    assert whole["frame"]["offset"] == [0, 0] and crop["map_shape"] == whole["map_shape"]
    assert crop["config"]["blocks"] == [1, 1] and whole["config"]["blocks"] == [1, 2]
    assert crop["status"] == whole["status"] == "complete"
    assert crop["goals"] == whole["goals"] == [[20, 19]]
    assert crop["goals_world"] == [[-1.975, -0.475]]
    assert crop["paths"] == whole["paths"] and crop["reached"] == 2
    # Cells first, then points in metres.
    assert [p["start"] for p in crop["paths"]] == [[40, 12], [50, 29]]
    assert crop["paths"][1]["world"]["start"] == [-0.475, -0.975]
    assert crop["unreachable"] == whole["unreachable"] == 50  # the patch nobody reaches
    # potential.npz is map-sized, outside the crop obstacle, and equal to the whole map's.
    assert cnpz["limbs"].shape[:2] == (60, 80) and list(cnpz["offset"]) == [14, 9]
    assert np.array_equal(_ints(cnpz), _ints(wnpz))
    assert np.array_equal(cnpz["obstacle"], wnpz["obstacle"])
    assert cnpz["obstacle"][:9].all() and tuple(cnpz["origin"]) == (-3.0, -2.5)


def test_resampling_keeps_world_coordinates_and_stays_on_free_cells(house, tmp_path, capsys):
    r, s, npz = _plan(capsys, tmp_path / "coarse", house, "--goal-world", GOAL_M, "--start-world",
                      START_M, "--spread", "3", "--cell", "0.1", "-q")
    assert "resampled by 2" in r.stderr and s["frame"]["scale"] == 2
    assert s["frame"]["resolution"] == pytest.approx(0.1) and s["map_shape"] == [30, 40]
    assert s["status"] == "complete" and s["reached"] == len(s["paths"]) > 3
    goal, start = s["goals_world"][0], s["paths"][0]["world"]["start"]
    # The centre of the 0.1 m cell that holds each point given.
    for got, given in ((goal, GOAL_M), (start, START_M)):
        offset = np.subtract(got, [float(v) for v in given.split(",")])
        assert np.abs(offset).max() <= 0.05 + 1e-9
    assert s["paths"][0]["start"] == [25, 14]
    # Conservative: every point of every robot path lies in a free cell of the original map.
    source = load_map(house)
    for p in s["paths"]:
        for wx, wy in p["world"]["robot_path"]:
            x, y = source.world_to_cell(wx, wy)
            assert source.free[y, x], (p["start"], wx, wy)
    assert npz["limbs"].shape[:2] == (30, 40) and int(npz["scale"]) == 2


def test_automatic_configuration_and_the_precision_command(house, tmp_path, capsys):
    r = Run(capsys, "precision", house, "--goal-world", GOAL_M, "--json")
    assert r.returncode == 0, r.stderr
    answer = json.loads(r.stdout)
    assert answer["precision"] == 21 == find_precision(load_map(house).free,
                                                       [(20, 19)]).precision
    assert answer["runs"][0]["stuck_below"] > 0 and answer["runs"][0]["goals"] == [[20, 19]]
    text = Run(capsys, "precision", f"{MAPS}/room-3x3.txt")  # the goal of the map
    assert text.returncode == 0, text.stderr
    # 5 bits is the hardware's least precision (MIN_PRECISION): the search starts there.
    assert text.stdout == ("room-3x3: 5 bits (the least fixed point has no stuck node at 5 "
                           "bits, the hardware's least precision)\n")
    _, small, _ = _plan(capsys, tmp_path / "small", f"{MAPS}/room-3x3.txt", "--schedule", "auto")
    # The map needs 5 bits, but the default 66x72 array's passes are 12 + 2 cycles at
    # least (its pipeline decides in cycle 12: HarmonicConfig.lowest_precision).
    assert small["schedule"] == [12] and small["precision"] == 12
    assert small["config"]["pmax"] == 255
    assert small["config"]["auto"]["chosen"] == ["blocks", "schedule"]
    # A 12x18 array needs 3x3 blocks for the cropped room: no room for pmax 255.
    r, s, _ = _plan(capsys, tmp_path / "auto", house, "--goal-world", GOAL_M, "--start-world",
                    START_M, "--array", "12x18")
    auto = s["config"]["auto"]
    lines = [line for line in r.stderr.splitlines() if "automatic configuration" in line]
    assert len(lines) == 1 and "3x3 blocks of 12x18" in lines[0] and "21 bits" in lines[0]
    assert set(auto["chosen"]) == {"blocks", "pmax", "schedule"} and auto["reason"] in lines[0]
    assert auto["precision_needed"] == 21 and s["config"]["pmax"] == 112
    assert s["schedule"][-1] == 21 and s["status"] == "complete" and s["reached"] == 1


def _snake(tmp_path):
    """A 1-wide corridor folded 7 times (about 290 cells): it needs far more bits than the
    5x7 blocks of 3x6 its box takes leave room for (O(L) bits in a corridor of length L)."""
    grid = [["#"] * 42 for _ in range(15)]
    for i, y in enumerate(range(1, 14, 2)):
        grid[y][1:41] = ["."] * 40
        if y + 2 < 14:
            grid[y + 1][40 if i % 2 == 0 else 1] = "."
    grid[1][1] = "G"
    path = tmp_path / "snake.txt"
    path.write_text("".join("".join(row) + "\n" for row in grid))
    return path


BAD = {
    "goal in unknown space": (["{house}", "--goal-world", "-2.9,-2.4"], r"unknown space"),
    "world point off the map": (["{house}", "--goal-world", GOAL_M, "--start-world", "1.5,0"],
                                r"start 1.5,0 m is off the map"),
    "cell smaller than the map's": (["{house}", "--goal-world", GOAL_M, "--cell", "0.02"],
                                    r"--cell 0.02: .*smaller than the map's 0.05 m"),
    "cell not a whole number of cells": (["{house}", "--goal-world", GOAL_M, "--cell", "0.12"],
                                         r"0.1 or 0.15 m would be"),
    "world point on a map without origin": ([f"{MAPS}/two-rooms.txt", "--goal-world", "1,1"],
                                            r"no resolution and origin"),
    "coarse cell not free": (["{house}", "--goal", "15,10", "--scale", "2"],
                             r"goal 15,10 lies in the cell 7,5 .* not free"),
    "cannot be made to fit": (["{snake}", "--array", "3x6"],
                              r"5x7 blocks of 3x6, which leave room for pmax 28 .*at 28 bits "
                              r"still has stuck nodes: give a larger --array"),
    "not even at the least precision": (["{house}", "--goal-world", GOAL_M, "--array", "3x6",
                                         "--no-crop"],
                                        rf"280 x {MIN_PRECISION + 1} > 1024 words even at the "
                                        rf"array's lowest precision, {MIN_PRECISION} bits"),
}


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_bad_map_input_is_one_line_exit_2_nothing_written(house, tmp_path, capsys, case):
    args, match = BAD[case]
    args = [str(a).replace("{house}", str(house)).replace("{snake}", str(_snake(tmp_path)))
            for a in args]
    out = tmp_path / "out"
    r = Run(capsys, "plan", *args, "--out", out)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert re.search(match, lines[0]), lines[0]
    assert not out.exists()
