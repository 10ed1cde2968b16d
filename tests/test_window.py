"""World coordinates, conservative resampling and cropping (:mod:`sim.maps.window`)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from sim.maps import (GridMap, MapError, Window, coarsen, crop, load_map, read_ros_map,
                      read_scen, scale_for_cell)
from sim.planning.planner import spread_starts
from sim.planning.trajectory import octile_distance

MOVINGAI = "examples/maps/movingai"

# Grey values and what they are with occupied_thresh 0.65, free_thresh 0.196 and negate 0:
# 0 and 80 obstacles, 120 and 205 unknown (205 is what map_server writes for unknown), 210
# and 254 free.
GREYS = np.array([0, 80, 120, 205, 210, 254])
KIND = np.array(["obstacle", "obstacle", "unknown", "unknown", "free", "free"])


def _ros(tmp_path, pixels, *, origin=(0.0, 0.0, 0.0), negate=0, mode="trinary",
         resolution=0.05) -> GridMap:
    pixels = np.asarray(pixels, dtype=np.uint8)
    rows, cols = pixels.shape
    (tmp_path / "m.pgm").write_bytes(f"P5\n{cols} {rows}\n255\n".encode() + pixels.tobytes())
    yml = tmp_path / "m.yaml"
    yml.write_text(f"image: m.pgm\nresolution: {resolution}\norigin: {list(origin)}\n"
                   f"negate: {negate}\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
                   f"mode: {mode}\n")
    return read_ros_map(yml)


@pytest.mark.parametrize("origin", [(0.0, 0.0, 0.0), (-3.2, 1.7, 0.0), (1.0, -2.0, 0.6)],
                         ids=["corner", "offset", "yaw"])
@pytest.mark.parametrize("negate,mode", [(0, "trinary"), (1, "trinary"), (0, "scale"),
                                         (1, "scale")])
def test_ros_world_cell_round_trip(tmp_path, origin, negate, mode):
    rng = np.random.default_rng(7)
    kinds = rng.integers(0, len(GREYS), (7, 9))
    # With negate 1 map_server reads 255 - v, so the inverted image is the same map.
    pixels = GREYS[kinds] if not negate else 255 - GREYS[kinds]
    grid = _ros(tmp_path, pixels, origin=origin, negate=negate, mode=mode)
    assert np.array_equal(grid.free, KIND[kinds] == "free")
    assert np.array_equal(grid.unknown, KIND[kinds] == "unknown")
    res = grid.resolution
    # The origin is the lower-left corner of the lower-left cell, the map turned by yaw.
    assert grid.point_to_world(0, grid.rows) == pytest.approx(origin[:2])
    c, s = math.cos(origin[2]), math.sin(origin[2])
    assert grid.point_to_world(1, grid.rows) == pytest.approx(
        (origin[0] + res * c, origin[1] + res * s))
    assert grid.point_to_world(0, grid.rows - 1) == pytest.approx(
        (origin[0] - res * s, origin[1] + res * c))
    for y in range(grid.rows):
        for x in range(grid.cols):
            assert grid.world_to_cell(*grid.cell_to_world(x, y)) == (x, y)
            for fx, fy in ((0.02, 0.03), (0.97, 0.5), (0.5, 0.98)):
                assert grid.world_to_cell(*grid.point_to_world(x + fx, y + fy)) == (x, y)
    assert not grid.contains(*grid.world_to_cell(*grid.point_to_world(-0.1, 3.5)))
    assert not grid.contains(*grid.world_to_cell(*grid.point_to_world(4.5, grid.rows + 0.1)))


def _random_ros_grid(tmp_path, shape=(11, 14), origin=(-1.3, 0.4, 0.3)) -> GridMap:
    rng = np.random.default_rng(3)
    return _ros(tmp_path, GREYS[rng.choice(len(GREYS), shape, p=[.1, .05, .05, .1, .2, .5])],
                origin=origin)


@pytest.mark.parametrize("k", [2, 3, 5])
def test_coarsen_is_conservative_and_keeps_world(tmp_path, k):
    fine = _random_ros_grid(tmp_path)
    coarse = coarsen(fine, k)
    rows, cols = -(-fine.rows // k), -(-fine.cols // k)
    assert coarse.free.shape == (rows, cols) and coarse.resolution == pytest.approx(k * 0.05)
    for y in range(rows):
        for x in range(cols):
            cells = fine.free[y * k:(y + 1) * k, x * k:(x + 1) * k]
            whole = cells.shape == (k, k)  # beyond the edge counts as an obstacle
            assert coarse.free[y, x] == (whole and bool(cells.all()))
            unknown = fine.unknown[y * k:(y + 1) * k, x * k:(x + 1) * k].any()
            assert coarse.unknown[y, x] == (unknown and not coarse.free[y, x])
    for px, py in ((0, 0), (0.5, 0.5), (1.25, 2.75), (cols, rows), (cols - 0.5, 0.1)):
        assert coarse.point_to_world(px, py) == pytest.approx(fine.point_to_world(k * px,
                                                                                  k * py))
    for px, py in ((0.5, 0.5), (1.25, 2.75), (cols - 0.5, 0.1), (0.1, rows - 0.1)):
        # Inside a coarse cell (not on an edge, where rounding decides): the fine cell that
        # holds the same world point is one of the coarse cell's.
        x, y = coarse.world_to_cell(*coarse.point_to_world(px, py))
        fx, fy = fine.world_to_cell(*coarse.point_to_world(px, py))
        assert (x, y) == (int(px), int(py)) and (fx // k, fy // k) == (x, y)


def test_crop_keeps_world_goals_and_starts(tmp_path):
    grid = _random_ros_grid(tmp_path)
    grid.goals, grid.starts = [(3, 4), (0, 0)], [(9, 7)]
    part = crop(grid, (2, 3, 11, 9))
    assert part.free.shape == (6, 9) and np.array_equal(part.free, grid.free[3:9, 2:11])
    assert part.goals == [(1, 1)] and part.starts == [(7, 4)]
    for px, py in ((0, 0), (0.5, 0.5), (9, 6), (3.3, 2.2)):
        assert part.point_to_world(px, py) == pytest.approx(grid.point_to_world(px + 2, py + 3))
    with pytest.raises(ValueError, match="not inside"):
        crop(grid, (0, 0, 15, 3))


def test_window_crops_to_the_free_space_goals_reach_plus_one_cell():
    free = np.zeros((20, 30), dtype=bool)
    free[5:9, 4:12] = True       # the goal's room
    free[12:15, 20:26] = True    # a room nobody reaches
    free[0, 0] = True            # a start nobody reaches either
    window = Window.of(GridMap(free)).cropped([(6, 6)], keep=[(21, 13)])
    # x from 4 - 1 to the kept start's 21 + 1, y from 5 - 1 to its 13 + 1.
    assert window.offset == (3, 4) and window.grid.free.shape == (11, 20)
    assert window.to_frame((0, 0)) == (3, 4) and window.to_grid((21, 13)) == (18, 9)
    assert window.free_outside == free.sum() - free[4:15, 3:23].sum() == 10
    whole = window.embed(window.grid.free, False)
    inside = free[4:15, 3:23]
    assert np.array_equal(whole[4:15, 3:23], inside) and whole.sum() == inside.sum()
    # The goal's room touches the map's edge: no margin beyond it (outside is obstacle).
    edge = Window.of(GridMap(free)).cropped([(0, 0)])
    assert edge.offset == (0, 0) and edge.grid.free.shape == (2, 2)
    with pytest.raises(ValueError, match="outside the crop"):
        window.to_grid((0, 0))


def test_window_places_points_and_names_the_problem(tmp_path):
    grid = _random_ros_grid(tmp_path, origin=(0.0, 0.0, 0.0))
    window = Window.of(grid, 2)
    ys, xs = np.nonzero(window.frame.free)
    fx, fy = int(xs[0]), int(ys[0])
    assert window.place((2 * fx + 1, 2 * fy), "goal") == (fx, fy)
    world = grid.cell_to_world(2 * fx + 1, 2 * fy + 1)
    assert window.place_world(world, "goal") == (fx, fy)
    uy, ux = np.argwhere(grid.unknown)[0]
    with pytest.raises(MapError, match="unknown space"):
        window.place((int(ux), int(uy)), "goal")
    oy, ox = np.argwhere(grid.obstacle & ~grid.unknown)[0]
    with pytest.raises(MapError, match="on an obstacle"):
        window.place((int(ox), int(oy)), "goal")
    with pytest.raises(MapError, match="off the map"):
        window.place_world((-0.01, 0.2), "start")
    with pytest.raises(MapError, match="outside the 14x11 map"):
        window.place((14, 0), "goal")
    # A free cell whose coarse cell holds an obstacle.
    blocked = [(x, y) for y, x in np.argwhere(grid.free) if not window.frame.free[y // 2, x // 2]]
    with pytest.raises(MapError, match="resampled by 2, which is not free"):
        window.place(blocked[0], "goal")
    with pytest.raises(MapError, match="not a ROS map"):
        Window.of(GridMap(np.ones((3, 3), bool))).place_world((0.0, 0.0), "goal")


def test_scale_for_cell(tmp_path):
    grid = _random_ros_grid(tmp_path)
    assert scale_for_cell(grid, 0.05) == 1 and scale_for_cell(grid, 0.15) == 3
    with pytest.raises(MapError, match="smaller than the map's 0.05 m cells"):
        scale_for_cell(grid, 0.02)
    with pytest.raises(MapError, match=r"not a whole number .* \(0.1 or 0.15 m would be\)"):
        scale_for_cell(grid, 0.12)
    with pytest.raises(MapError, match="no resolution"):
        scale_for_cell(GridMap(np.ones((2, 2), bool)), 0.1)


def test_spread_starts_only_on_cells_a_goal_reaches():
    grid = load_map(f"{MOVINGAI}/den009d.map")
    goal = (12, 28)
    labels, _ = ndimage.label(grid.free)
    reach = labels == labels[goal[1], goal[0]]
    starts = spread_starts(grid.free, 6, reach)
    assert len(starts) == len(set(starts)) >= 20
    assert all(reach[y, x] for x, y in starts)
    # Without the mask, only free centres (the paper's Fig. 1 layout, as before).
    assert all(grid.free[y, x] for x, y in spread_starts(grid.free, 6))


def test_octile_distance_is_the_scenarios_optimum():
    grid = load_map(f"{MOVINGAI}/arena.map")
    for s in read_scen(f"{MOVINGAI}/arena.map.scen")[::16]:
        dist = octile_distance(grid.free, [s.goal])
        assert dist[s.start[1], s.start[0]] == pytest.approx(s.optimal_length, abs=1e-4)
