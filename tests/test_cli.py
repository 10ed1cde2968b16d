"""The ``harmonic`` command line: outputs of ``plan`` and one-line errors on bad input."""

import json
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from sim.golden import bignum

MAPS = "examples/maps"


def harmonic(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "gen.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd)


def test_plan_writes_summary_potential_and_picture(tmp_path):
    out = tmp_path / "out"
    r = harmonic("plan", f"{MAPS}/two-rooms.txt", "--array", "6x6", "--pmax", "64",
                 "--out", out)
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    for key in ("status", "precision", "schedule", "sweeps", "block_iterations", "cycles",
                "free", "unreachable", "stuck", "paths", "reached", "path_length_ratio"):
        assert key in s
    assert s["status"] == "complete" and s["stuck"] == 0
    assert s["config"]["blocks"] == [2, 3]  # 7x15 map on a 6x6 array
    assert s["reached"] == len(s["paths"]) == 1  # the S of the map
    npz = np.load(out / "potential.npz")
    p = int(npz["precision"])
    assert p == s["precision"]
    assert npz["limbs"].dtype == np.uint64 and npz["limbs"].shape == (7, 15, -(-p // 64))
    values = bignum.to_ints(bignum.from_limbs64(npz["limbs"], p))
    goal = npz["goal"]
    assert goal.sum() == 1 and values[goal][0] == 2**p - 1
    assert (values[npz["obstacle"]] == 0).all()
    assert Image.open(out / "potential.png").format == "PNG"


@pytest.mark.parametrize("name", ["empty-32-32", "maze-32-32-2", "random-32-32-10",
                                  "room-32-32-4", "lak105d", "den009d", "arena"])
def test_scenario_paths_reach_their_goals(tmp_path, name):
    scen = f"{MAPS}/movingai/{name}-random-1.scen"
    import os
    if not os.path.exists(scen):
        scen = f"{MAPS}/movingai/{name}.map.scen"
    out = tmp_path / name
    r = harmonic("plan", f"{MAPS}/movingai/{name}.map", "--scen", scen, "--limit", "3",
                 "--out", out, "-q")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["runs"] == len({tuple(p["goal"]) for p in s["paths"] if p["goal"]})
    if s["status"] == "complete":
        assert s["reached"] == len(s["paths"]) == 3
        assert all(p["robot"]["reached"] for p in s["paths"])
        # The robot moves at any angle inside cells, the optimum is octile between cell
        # centres: it may beat it by a few percent (0.92 seen in a 2-wide maze), no more.
        assert s["path_length_ratio"] >= 0.85


def test_ros_map_plans_with_no_flags_goals_in_metres_starts_spread_on_reachable_cells(tmp_path):
    out = tmp_path / "ros"
    # 2.025, 1.475 m is the centre of the cell 40,30 (0.05 m cells, origin 0,0, 60 rows).
    r = harmonic("plan", f"{MAPS}/ros/lse_arena.yaml", "--goal-world", "2.025,1.475",
                 "--start-world", "0.3,2.8", "--spread", "4", "--out", out, "-q")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "complete" and s["reached"] == len(s["paths"]) == 17
    assert s["goals"] == [[40, 30]] and s["goals_world"] == [[2.025, 1.475]]
    first = s["paths"][0]
    assert first["start"] == [6, 3] and first["world"]["start"] == [0.325, 2.825]
    assert first["world"]["goal"] == [2.025, 1.475]
    assert s["config"]["auto"]["chosen"] == ["blocks"] and s["config"]["pmax"] == 255
    assert 0.9 < s["path_length_ratio"] < 1.5  # against the octile optimum of every start
    obstacle = np.load(out / "potential.npz")["obstacle"]
    assert not any(obstacle[p["start"][1], p["start"][0]] for p in s["paths"])


BAD = {
    "unreadable map": (["plan", "missing.map", "--goal", "1,1"], "missing.map"),
    "wrong header": (["plan", "{bad}", "--goal", "1,1"], "header|type|height"),
    "goal on obstacle": (["plan", f"{MAPS}/movingai/empty-8-8.map", "--goal", "1,1",
                          "--goal", "9,9"], "outside"),
    "goal outside": (["plan", f"{MAPS}/movingai/empty-8-8.map", "--goal", "8,0"], "outside"),
    "goal on a wall": (["plan", f"{MAPS}/two-rooms.txt", "--goal", "0,0"], "obstacle"),
    "no goal": (["plan", f"{MAPS}/movingai/empty-8-8.map"], "no goal"),
    "array vs cluster": (["plan", f"{MAPS}/two-rooms.txt", "--array", "7x12"],
                         "not a multiple of the cluster"),
    "ram capacity": (["plan", f"{MAPS}/two-rooms.txt", "--blocks", "2x2", "--pmax", "300"],
                     "1024"),
    "schedule not increasing": (["plan", f"{MAPS}/two-rooms.txt", "--schedule", "32,16"],
                                "not strictly increasing"),
    "bad pair": (["plan", f"{MAPS}/two-rooms.txt", "--array", "66by72"], "ROWSxCOLS"),
    "unknown simulator": (["simulate", f"{MAPS}/two-rooms.txt", "--sim", "modelsim"],
                          "unknown simulator"),
}


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_bad_input_is_one_line_exit_2_nothing_written(tmp_path, case):
    args, match = BAD[case]
    bad = tmp_path / "bad.map"
    bad.write_text("type octile\nwidth 4\nmap\n....\n")
    args = [a.replace("{bad}", str(bad)) for a in args]
    out = tmp_path / "out"
    r = harmonic(*args, "--out", out)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    import re
    assert re.search(match, lines[0]), lines[0]
    assert not out.exists() or not any(out.iterdir())
    assert not list(tmp_path.glob(".harmonic-*"))
