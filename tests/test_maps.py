"""Tests of sim.maps (readers/writers) and sim.mapgen (generators) on the bundled and tiny maps."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from scipy import ndimage

from sim.maps import generators
from sim.maps import (
    GridMap,
    MapError,
    Scenario,
    load_map,
    parse_point,
    read_image_map,
    read_movingai_map,
    read_ros_map,
    read_scen,
    read_text_map,
    write_text_map,
)

MAPS = Path(__file__).resolve().parents[1] / "examples" / "maps"
MOVINGAI = MAPS / "movingai"
ROS_YAML = MAPS / "ros" / "lse_arena.yaml"

# (rows, cols, passable cells), counted with shell tools from the files, not with sim.maps.
MOVINGAI_MAPS = {
    "empty-8-8": (8, 8, 64),
    "empty-32-32": (32, 32, 1024),
    "maze-32-32-2": (32, 32, 666),
    "random-32-32-10": (32, 32, 922),
    "room-32-32-4": (32, 32, 682),
    "lak105d": (25, 31, 443),
    "den009d": (34, 50, 1003),
    "arena": (49, 49, 2054),
    "AR0402SR": (59, 56, 1075),
}
# scenario file -> (map stem, number of problems)
SCENARIOS = {
    "empty-8-8-random-1.scen": ("empty-8-8", 32),
    "empty-32-32-random-1.scen": ("empty-32-32", 512),
    "maze-32-32-2-random-1.scen": ("maze-32-32-2", 333),
    "random-32-32-10-random-1.scen": ("random-32-32-10", 461),
    "room-32-32-4-random-1.scen": ("room-32-32-4", 341),
    "lak105d.map.scen": ("lak105d", 100),
    "den009d.map.scen": ("den009d", 200),
    "arena.map.scen": ("arena", 160),
}

ROS_KEYS = "image: {image}\nresolution: 0.1\norigin: [{ox}, {oy}, {yaw}]\nnegate: {negate}\n" \
           "occupied_thresh: 0.65\nfree_thresh: 0.196\n{extra}"


def _write_pgm(path: Path, pixels: np.ndarray, *, ascii_format: bool = False) -> Path:
    pixels = np.asarray(pixels, dtype=np.uint8)
    rows, cols = pixels.shape
    if ascii_format:
        body = "\n".join(" ".join(str(v) for v in row) for row in pixels)
        path.write_text(f"P2\n# test\n{cols} {rows}\n255\n{body}\n")
    else:
        path.write_bytes(f"P5\n{cols} {rows}\n255\n".encode() + pixels.tobytes())
    return path


def _ros(tmp_path: Path, pixels, *, negate=0, extra="", ox=0.0, oy=0.0, yaw=0.0,
         ascii_format=False, **kw) -> GridMap:
    _write_pgm(tmp_path / "tiny.pgm", pixels, ascii_format=ascii_format)
    yml = tmp_path / "tiny.yaml"
    yml.write_text(ROS_KEYS.format(image="tiny.pgm", negate=negate, extra=extra, ox=ox, oy=oy,
                                   yaw=yaw))
    return read_ros_map(yml, **kw)


def _count_passable_independently(path: Path) -> tuple[int, int, int]:
    lines = path.read_text().splitlines()
    height = int(lines[1].split()[1])
    width = int(lines[2].split()[1])
    assert lines[3] == "map"
    body = lines[4:4 + height]
    return height, width, sum(row.count(".") + row.count("G") + row.count("S") for row in body)


# --------------------------------------------------------------------------------------------
# MovingAI maps and scenarios
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("stem", sorted(MOVINGAI_MAPS))
def test_movingai_map_loads_with_header_size_and_passable_count(stem):
    path = MOVINGAI / f"{stem}.map"
    grid = read_movingai_map(path)
    rows, cols, passable = MOVINGAI_MAPS[stem]
    assert _count_passable_independently(path) == (rows, cols, passable)
    assert grid.free.dtype == bool
    assert grid.free.shape == (rows, cols)
    assert (grid.rows, grid.cols) == (rows, cols)
    assert int(grid.free.sum()) == passable
    assert grid.name == stem
    assert grid.goals == [] and grid.starts == []
    assert grid.resolution is None and grid.origin is None
    assert load_map(path) == grid


def test_movingai_cells_match_characters_row_major():
    grid = read_movingai_map(MOVINGAI / "empty-8-8.map")
    assert grid.free.all()
    text = (MOVINGAI / "lak105d.map").read_text().splitlines()[4:]
    lak = read_movingai_map(MOVINGAI / "lak105d.map")
    for y, row in enumerate(text):
        for x, ch in enumerate(row):
            assert lak.free[y, x] == (ch in ".GS"), (x, y, ch)
    # Top-left corner of lak105d is '.', the cell right of column 4 in row 0 is a tree.
    assert lak.free[0, 4] and not lak.free[0, 5]


def test_movingai_terrain_letters(tmp_path):
    p = tmp_path / "terrain.map"
    p.write_text("type octile\nheight 2\nwidth 4\nmap\n.GS@\nOTW.\n")
    grid = read_movingai_map(p)
    assert grid.free.tolist() == [[True, True, True, False], [False, False, False, True]]
    # In MovingAI, G and S are terrain (ground, swamp), not goals and starts.
    assert grid.goals == [] and grid.starts == []


def test_movingai_accepts_crlf_and_width_before_height(tmp_path):
    p = tmp_path / "crlf.map"
    p.write_bytes(b"type octile\r\nwidth 3\r\nheight 2\r\nmap\r\n..@\r\n@..\r\n\r\n")
    grid = read_movingai_map(p)
    assert grid.free.tolist() == [[True, True, False], [False, True, True]]


@pytest.mark.parametrize("scen", sorted(SCENARIOS))
def test_scenarios_load_and_endpoints_are_passable(scen):
    stem, count = SCENARIOS[scen]
    grid = read_movingai_map(MOVINGAI / f"{stem}.map")
    problems = read_scen(MOVINGAI / scen)
    assert len(problems) == count
    for sc in problems:
        assert isinstance(sc, Scenario)
        assert Path(sc.map_name).name == f"{stem}.map"
        assert (sc.width, sc.height) == (grid.cols, grid.rows)
        for x, y in (sc.start, sc.goal):
            assert grid.free[y, x], (scen, sc)
        # The optimum is never shorter than the octile distance.
        dx, dy = abs(sc.goal[0] - sc.start[0]), abs(sc.goal[1] - sc.start[1])
        assert sc.optimal_length >= max(dx, dy) + (math.sqrt(2) - 1) * min(dx, dy) - 1e-4


def test_scenario_fields_parsed_exactly():
    first = read_scen(MOVINGAI / "empty-8-8-random-1.scen")[0]
    assert first == Scenario(bucket=1, map_name="empty-8-8.map", width=8, height=8,
                             start=(1, 4), goal=(4, 7), optimal_length=4.24264069)
    den = read_scen(MOVINGAI / "den009d.map.scen")[0]
    assert (den.map_name, den.width, den.height) == ("maps/dao/den009d.map", 50, 34)
    assert den.start == (10, 10) and den.goal == (11, 13)


def test_scenario_optimum_on_empty_map_is_octile_distance():
    for sc in read_scen(MOVINGAI / "empty-32-32-random-1.scen"):
        dx, dy = abs(sc.goal[0] - sc.start[0]), abs(sc.goal[1] - sc.start[1])
        assert sc.optimal_length == pytest.approx(max(dx, dy) + (math.sqrt(2) - 1) * min(dx, dy),
                                                  abs=1e-6)


def test_scen_accepts_version_1_0_spaces_and_blank_lines(tmp_path):
    p = tmp_path / "x.scen"
    p.write_text("version 1.0\n\n0 m.map 4 3 0 0 3 2 3.41421\n\n")
    assert read_scen(p) == [Scenario(0, "m.map", 4, 3, (0, 0), (3, 2), 3.41421)]


# --------------------------------------------------------------------------------------------
# ROS map_server maps
# --------------------------------------------------------------------------------------------


def test_ros_map_loads_with_size_resolution_and_orientation():
    grid = read_ros_map(ROS_YAML)
    assert grid.free.shape == (60, 80)
    assert (grid.rows, grid.cols) == (60, 80)
    assert grid.resolution == pytest.approx(0.05)
    assert grid.origin == (0.0, 0.0)
    assert grid.name == "lse_arena"
    pixels = np.asarray(Image.open(ROS_YAML.with_name("lse_arena.pgm")))
    # Pixel values are 0, 239 and 255: only black (occupancy 1.0) is above 0.65; 239 is 0.063.
    assert np.array_equal(grid.free, pixels > 0)
    assert int((~grid.free).sum()) == int((pixels == 0).sum()) == 345
    assert load_map(ROS_YAML) == grid


def test_ros_world_cell_round_trip():
    grid = read_ros_map(ROS_YAML)
    # Row 0 is the top: the top-left cell's centre is one half-cell from the left edge, and
    # one half-cell below the top edge at 60 * 0.05 = 3 m.
    assert grid.cell_to_world(0, 0) == pytest.approx((0.025, 2.975))
    assert grid.cell_to_world(79, 59) == pytest.approx((3.975, 0.025))
    assert grid.world_to_cell(0.001, 0.001) == (0, 59)
    assert grid.world_to_cell(3.999, 2.999) == (79, 0)
    for x, y in [(0, 0), (79, 59), (13, 42), (40, 1), (0, 59)]:
        assert grid.world_to_cell(*grid.cell_to_world(x, y)) == (x, y)
    assert not grid.contains(*grid.world_to_cell(-0.01, 1.0))
    assert grid.contains(*grid.world_to_cell(0.01, 1.0))


def test_ros_origin_and_yaw(tmp_path):
    grid = _ros(tmp_path, np.full((3, 4), 255), ox=1.0, oy=-2.0)
    assert grid.origin == (1.0, -2.0) and grid.resolution == pytest.approx(0.1)
    assert grid.cell_to_world(0, 2) == pytest.approx((1.05, -1.95))
    assert grid.world_to_cell(1.39, -1.71) == (3, 0)
    turned = _ros(tmp_path, np.full((3, 4), 255), ox=1.0, oy=2.0, yaw=math.pi / 2)
    assert turned.yaw == pytest.approx(math.pi / 2)
    # Rotated a quarter turn: the map's +x axis points along world +y.
    assert turned.cell_to_world(0, 2) == pytest.approx((0.95, 2.05))
    for x in range(4):
        for y in range(3):
            assert turned.world_to_cell(*turned.cell_to_world(x, y)) == (x, y)


# Occupancies (255 - v) / 255 of these pixels: 1.0 obstacle, 0.686 obstacle, 0.529 unknown,
# 0.216 unknown, 0.176 free, 0.0 free (occupied_thresh 0.65, free_thresh 0.196).
TINY = np.array([[0, 80, 120], [200, 210, 255]])


@pytest.mark.parametrize("ascii_format", [False, True], ids=["P5", "P2"])
def test_ros_trinary_thresholds_and_unknown(tmp_path, ascii_format):
    grid = _ros(tmp_path, TINY, ascii_format=ascii_format)
    assert grid.free.tolist() == [[False, False, False], [False, True, True]]
    lenient = _ros(tmp_path, TINY, ascii_format=ascii_format, unknown_as_obstacle=False)
    assert lenient.free.tolist() == [[False, False, True], [True, True, True]]
    via_load = load_map(tmp_path / "tiny.yaml", unknown_as_obstacle=False)
    assert via_load == lenient


def test_ros_negate_inverts(tmp_path):
    # negate 1: occupancy = v / 255, so white is an obstacle and black is free. Occupancies:
    # 0.0 free, 0.314 and 0.471 unknown, 0.784, 0.824 and 1.0 obstacles.
    grid = _ros(tmp_path, TINY, negate=1, unknown_as_obstacle=False)
    assert grid.free.tolist() == [[True, True, True], [False, False, False]]
    strict = _ros(tmp_path, TINY, negate=1)
    assert strict.free.tolist() == [[True, False, False], [False, False, False]]


def test_ros_scale_mode_thresholds_like_trinary(tmp_path):
    trinary = _ros(tmp_path, TINY, extra="mode: trinary\n")
    scale = _ros(tmp_path, TINY, extra="mode: scale\n")
    assert np.array_equal(trinary.free, scale.free)
    assert trinary.free.tolist() == [[False, False, False], [False, True, True]]


def test_ros_raw_mode_percent_and_unknown(tmp_path):
    raw = np.array([[0, 19, 20, 50], [65, 66, 100, 255]])
    grid = _ros(tmp_path, raw, extra="mode: raw\n", unknown_as_obstacle=False)
    # 0 and 19 % free, 20..65 % unknown (free here), 66 and 100 % obstacle, 255 unknown.
    assert grid.free.tolist() == [[True, True, True, True], [True, False, False, True]]
    strict = _ros(tmp_path, raw, extra="mode: raw\n")
    assert strict.free.tolist() == [[True, True, False, False], [False, False, False, False]]


def test_ros_image_path_relative_to_yaml(tmp_path, monkeypatch):
    sub = tmp_path / "maps" / "img"
    sub.mkdir(parents=True)
    _write_pgm(sub / "a.pgm", TINY)
    yml = tmp_path / "maps" / "a.yaml"
    yml.write_text(ROS_KEYS.format(image="img/a.pgm", negate=0, extra="", ox=0, oy=0, yaw=0))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert read_ros_map(yml).free.tolist() == [[False, False, False], [False, True, True]]


def test_ros_colour_png_averages_channels(tmp_path):
    # Mean of (255, 255, 0) is 170, occupancy 0.333: unknown; grey (60,60,60) is an obstacle.
    rgb = np.array([[[255, 255, 0], [60, 60, 60], [255, 255, 255]]], dtype=np.uint8)
    Image.fromarray(rgb, "RGB").save(tmp_path / "c.png")
    yml = tmp_path / "c.yaml"
    yml.write_text(ROS_KEYS.format(image="c.png", negate=0, extra="", ox=0, oy=0, yaw=0))
    assert read_ros_map(yml).free.tolist() == [[False, False, True]]
    assert read_ros_map(yml, unknown_as_obstacle=False).free.tolist() == [[True, False, True]]


# --------------------------------------------------------------------------------------------
# Plain images
# --------------------------------------------------------------------------------------------


def test_image_reader_png_luminance_threshold(tmp_path):
    # Luminance: black 0, white 255, grey 100, grey 200, red 76.2, green 149.7.
    rgb = np.array([[[0, 0, 0], [255, 255, 255], [100, 100, 100]],
                    [[200, 200, 200], [255, 0, 0], [0, 255, 0]]], dtype=np.uint8)
    path = tmp_path / "tiny.png"
    Image.fromarray(rgb, "RGB").save(path)
    grid = read_image_map(path)
    assert grid.free.shape == (2, 3)
    assert grid.free.tolist() == [[False, True, False], [True, False, True]]
    assert grid.name == "tiny" and grid.goals == [] and grid.resolution is None
    assert read_image_map(path, threshold=0.25).free.tolist() == [[False, True, True],
                                                                   [True, True, True]]
    assert read_image_map(path, threshold=0.7).free.tolist() == [[False, True, False],
                                                                  [True, False, False]]
    assert load_map(path, threshold=0.25) == read_image_map(path, threshold=0.25)


def test_image_reader_transparent_is_free_and_formats(tmp_path):
    rgba = np.array([[[0, 0, 0, 0], [0, 0, 0, 255]]], dtype=np.uint8)
    Image.fromarray(rgba, "RGBA").save(tmp_path / "a.png")
    assert read_image_map(tmp_path / "a.png").free.tolist() == [[True, False]]
    grey = np.array([[0, 255], [255, 0]], dtype=np.uint8)
    for name in ("g.bmp", "g.gif"):
        Image.fromarray(grey, "L").save(tmp_path / name)
        assert load_map(tmp_path / name).free.tolist() == [[False, True], [True, False]]
    _write_pgm(tmp_path / "p2.pgm", grey, ascii_format=True)
    _write_pgm(tmp_path / "p5.pgm", grey)
    assert load_map(tmp_path / "p2.pgm") == GridMap(grey > 0, [], [], "p2")
    assert load_map(tmp_path / "p5.pgm").free.tolist() == [[False, True], [True, False]]


def test_image_reader_16bit_png(tmp_path):
    arr = np.array([[0, 65535, 20000]], dtype=np.uint16)
    Image.fromarray(arr).save(tmp_path / "deep.png")
    assert read_image_map(tmp_path / "deep.png").free.tolist() == [[False, True, False]]


# --------------------------------------------------------------------------------------------
# Text maps
# --------------------------------------------------------------------------------------------


def test_bundled_text_maps():
    corridor = read_text_map(MAPS / "corridor-1x20.txt")
    assert corridor.free.shape == (3, 22) and int(corridor.free.sum()) == 20
    assert corridor.starts == [(1, 1)] and corridor.goals == [(20, 1)]
    room = load_map(MAPS / "room-3x3.txt")
    assert room.free.shape == (5, 5) and int(room.free.sum()) == 9
    assert room.starts == [(1, 1)] and room.goals == [(3, 3)]
    two = load_map(MAPS / "two-rooms.txt")
    assert two.free.shape == (7, 15) and int(two.free.sum()) == 61
    labels, n = ndimage.label(two.free)
    assert n == 1
    assert two.goals == [(13, 4)] and two.starts == [(1, 1)]
    assert two.free[3, 6] and not two.free[2, 6]  # the door


def test_text_map_semantics_and_row_major_order(tmp_path):
    p = tmp_path / "m.txt"
    p.write_text("#G.S\n.S#G\n\n\n")
    grid = read_text_map(p)
    assert grid.free.tolist() == [[False, True, True, True], [True, True, False, True]]
    assert grid.goals == [(1, 0), (3, 1)]
    assert grid.starts == [(3, 0), (1, 1)]
    assert grid.name == "m"


def test_text_map_round_trip(tmp_path):
    original = read_text_map(MAPS / "two-rooms.txt")
    out = tmp_path / "two-rooms.txt"
    write_text_map(original, out)
    assert out.read_text() == (MAPS / "two-rooms.txt").read_text()
    assert read_text_map(out) == original
    maze = generators.perfect_maze(5, 7, seed=3)
    maze.goals, maze.starts = [(1, 1)], [(13, 9)]
    write_text_map(maze, tmp_path / "maze.txt")
    back = read_text_map(tmp_path / "maze.txt")
    assert np.array_equal(back.free, maze.free)
    assert back.goals == [(1, 1)] and back.starts == [(13, 9)]


def test_text_map_crlf_and_trailing_spaces(tmp_path):
    p = tmp_path / "w.txt"
    p.write_bytes(b"#.G  \r\nS.#\r\n\r\n")
    grid = read_text_map(p)
    assert grid.free.tolist() == [[False, True, True], [True, True, False]]


# --------------------------------------------------------------------------------------------
# Generators
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("rc,cc,corr,wall", [(1, 1, 1, 1), (5, 8, 1, 1), (6, 4, 2, 1),
                                            (4, 5, 3, 2), (12, 12, 1, 1)])
def test_perfect_maze_shape_connectivity_and_tree(rc, cc, corr, wall):
    grid = generators.perfect_maze(rc, cc, corridor=corr, wall=wall, seed=7)
    assert grid.free.shape == (rc * (corr + wall) + wall, cc * (corr + wall) + wall)
    labels, n = ndimage.label(grid.free)  # default structure is 4-connectivity
    assert n == 1
    # Outer wall of thickness `wall`.
    f = grid.free
    assert not f[:wall].any() and not f[-wall:].any()
    assert not f[:, :wall].any() and not f[:, -wall:].any()
    # A spanning tree: rc*cc cells of corr^2 plus rc*cc - 1 openings of corr*wall.
    assert int(f.sum()) == rc * cc * corr * corr + (rc * cc - 1) * corr * wall


def test_perfect_maze_deterministic_and_seed_dependent():
    a = generators.perfect_maze(8, 8, seed=1)
    assert np.array_equal(a.free, generators.perfect_maze(8, 8, seed=1).free)
    assert not np.array_equal(a.free, generators.perfect_maze(8, 8, seed=2).free)


@pytest.mark.parametrize("density", [0.0, 0.1, 0.25, 0.5])
def test_random_obstacles_density(density):
    grid = generators.random_obstacles(40, 50, density, seed=3)
    assert grid.free.shape == (40, 50)
    measured = 1.0 - grid.free.mean()
    assert abs(measured - density) <= 1.0 / 2000
    assert np.array_equal(grid.free, generators.random_obstacles(40, 50, density, seed=3).free)
    if 0 < density:
        assert not np.array_equal(grid.free,
                                  generators.random_obstacles(40, 50, density, seed=4).free)


@pytest.mark.parametrize("rows,cols,size,door", [(21, 31, 4, 1), (32, 32, 4, 2), (14, 20, 4, 2),
                                                 (10, 7, 1, 1), (9, 9, 3, 5)])
def test_rooms_connected_with_walls(rows, cols, size, door):
    grid = generators.rooms(rows, cols, size, door=door, seed=5)
    f = grid.free
    assert f.shape == (rows, cols)
    assert not f[0].any() and not f[-1].any() and not f[:, 0].any() and not f[:, -1].any()
    labels, n = ndimage.label(f)
    assert n == 1
    # Wall lines every size+1 cells are walls except for doors; their crossings stay walls.
    step = size + 1
    for y in range(step, rows - 2, step):
        for x in range(step, cols - 2, step):
            assert not f[y, x]
        assert 0 < int(f[y].sum()) < cols - 2
    # Interior of the first room is all free.
    assert f[1:1 + min(size, rows - 2), 1:1 + min(size, cols - 2)].all()


def test_corridor_shape_goal_start():
    grid = generators.corridor(20)
    assert grid.free.shape == (3, 22)
    assert grid.free[1, 1:21].all() and int(grid.free.sum()) == 20
    assert grid.starts == [(1, 1)] and grid.goals == [(20, 1)]
    wide = generators.corridor(5, width=3)
    assert wide.free.shape == (5, 7) and int(wide.free.sum()) == 15
    assert wide.starts == [(1, 2)] and wide.goals == [(5, 2)]
    for x, y in wide.starts + wide.goals:
        assert wide.free[y, x]
    assert read_text_map(MAPS / "corridor-1x20.txt") == GridMap(grid.free, grid.goals,
                                                               grid.starts, "corridor-1x20")


def test_empty_room():
    grid = generators.empty_room(6, 9)
    assert grid.free.shape == (6, 9)
    assert grid.free[1:-1, 1:-1].all() and int(grid.free.sum()) == 4 * 7
    assert grid.goals == [] and grid.starts == []


@pytest.mark.parametrize("call,match", [
    (lambda: generators.perfect_maze(0, 3), "rows_cells"),
    (lambda: generators.perfect_maze(3, 3, corridor=0), "corridor"),
    (lambda: generators.random_obstacles(5, 5, 1.5), "density"),
    (lambda: generators.rooms(2, 8, 3), "rows"),
    (lambda: generators.corridor(0), "length"),
    (lambda: generators.empty_room(5, 2), "cols"),
])
def test_generator_bad_arguments(call, match):
    with pytest.raises(ValueError, match=match):
        call()


# --------------------------------------------------------------------------------------------
# Points, grid helpers
# --------------------------------------------------------------------------------------------


def test_parse_point():
    assert parse_point("3,4") == (3, 4)
    assert parse_point(" 12 , 0 ") == (12, 0)
    for bad in ["3", "3,4,5", "a,b", "1.5,2", "", "3;4"]:
        with pytest.raises(MapError, match="expected X,Y"):
            parse_point(bad)
    with pytest.raises(MapError, match="non-negative"):
        parse_point("-1,2")


def test_check_cell_and_world_on_plain_map():
    grid = read_text_map(MAPS / "room-3x3.txt")
    assert grid.check_cell((2, 2), "goal") == (2, 2)
    with pytest.raises(MapError, match=r"goal \(5, 1\) is outside the map"):
        grid.check_cell((5, 1), "goal")
    with pytest.raises(MapError, match=r"start \(0, 0\) is on an obstacle"):
        grid.check_cell((0, 0), "start")
    with pytest.raises(MapError, match="not a ROS map"):
        grid.world_to_cell(0.0, 0.0)
    with pytest.raises(MapError, match="not a ROS map"):
        grid.cell_to_world(1, 1)


# --------------------------------------------------------------------------------------------
# Errors: one line, naming the file and the problem
# --------------------------------------------------------------------------------------------

HEADER = "type octile\nheight 2\nwidth 3\nmap\n"

MOVINGAI_ERRORS = [
    ("", "empty file"),
    ("type tile\nheight 2\nwidth 3\nmap\n...\n...\n", "unsupported map type 'tile'"),
    ("height 2\nwidth 3\nmap\n...\n...\n", "expected 'type octile'"),
    ("type octile\nwidth 3\nmap\n...\n...\n", "no 'height' line"),
    ("type octile\nheight two\nwidth 3\nmap\n...\n...\n", "height must be a positive integer"),
    ("type octile\nheight 2\nwidth 3\nfoo 1\nmap\n...\n...\n", "line 4: expected 'height H'"),
    ("type octile\nheight 2\nwidth 3\n", "without a 'map' line"),
    (HEADER + "...\n", "height 2 but the map has 1 rows"),
    (HEADER + "...\n...\n...\n", "height 2 but the map has 3 rows"),
    (HEADER + "...\n....\n", "line 6: row 1 has 4 characters, header says width 3"),
    (HEADER + "...\n.x.\n", "line 6: unknown map character 'x' at column 1"),
    (HEADER + "...\n.#.\n", "unknown map character '#'"),
]


@pytest.mark.parametrize("text,match", MOVINGAI_ERRORS)
def test_movingai_errors(tmp_path, text, match):
    p = tmp_path / "bad.map"
    p.write_text(text)
    with pytest.raises(MapError, match=match) as info:
        read_movingai_map(p)
    msg = str(info.value)
    assert "\n" not in msg and str(p) in msg
    with pytest.raises(MapError, match=match):
        load_map(p)


SCEN_ERRORS = [
    ("", "expected 'version 1'"),
    ("0\tm.map\t4\t4\t0\t0\t1\t1\t1\n", "line 1: expected 'version 1'"),
    ("version 2\n", "unsupported scenario version '2'"),
    ("version 1\n0\tm.map\t4\t4\t0\t0\t1\t1\n", "line 2: expected 9 tab-separated fields, got 8"),
    ("version 1\n0\tm.map\t4\t4\t0\tx\t1\t1\t1.0\n", "line 2: .*must be integers"),
    ("version 1\n0\tm.map\t4\t4\t0\t0\t1\t1\tabc\n", "line 2: .*length a number"),
    ("version 1\n\n0\tm.map\t4\t4\t0\t0\t4\t1\t3\n", r"line 3: goal \(4, 1\) is outside"),
    ("version 1\n0\tm.map\t4\t4\t0\t0\t1\t1\t-1\n", "optimal length must be"),
]


@pytest.mark.parametrize("text,match", SCEN_ERRORS)
def test_scen_errors(tmp_path, text, match):
    p = tmp_path / "bad.scen"
    p.write_text(text)
    with pytest.raises(MapError, match=match) as info:
        read_scen(p)
    assert "\n" not in str(info.value) and "bad.scen" in str(info.value)


GOOD_ROS = {"image": "tiny.pgm", "resolution": "0.1", "origin": "[0, 0, 0]", "negate": "0",
            "occupied_thresh": "0.65", "free_thresh": "0.196"}


@pytest.mark.parametrize("key", sorted(GOOD_ROS))
def test_ros_missing_key(tmp_path, key):
    _write_pgm(tmp_path / "tiny.pgm", TINY)
    yml = tmp_path / "m.yaml"
    yml.write_text("".join(f"{k}: {v}\n" for k, v in GOOD_ROS.items() if k != key))
    with pytest.raises(MapError, match=f"missing key '{key}'") as info:
        read_ros_map(yml)
    assert "m.yaml" in str(info.value)


@pytest.mark.parametrize("key,value,match", [
    ("resolution", "-1", "'resolution' must be > 0"),
    ("resolution", "fine", "'resolution' must be a number"),
    ("origin", "[0, 0, 0, 0]", r"'origin' must be \[x, y, yaw\]"),
    ("negate", "2", "'negate' must be 0 or 1"),
    ("occupied_thresh", "1.5", "'occupied_thresh' must be between 0 and 1"),
    ("free_thresh", "0.9", "free_thresh 0.9 is above occupied_thresh 0.65"),
    ("mode", "fuzzy", "'mode' must be one of trinary, scale, raw"),
])
def test_ros_bad_values(tmp_path, key, value, match):
    _write_pgm(tmp_path / "tiny.pgm", TINY)
    yml = tmp_path / "m.yaml"
    yml.write_text("".join(f"{k}: {value if k == key else v}\n" for k, v in GOOD_ROS.items())
                   + (f"mode: {value}\n" if key == "mode" else ""))
    with pytest.raises(MapError, match=match):
        read_ros_map(yml)


def test_ros_image_errors(tmp_path):
    yml = tmp_path / "m.yaml"
    yml.write_text("".join(f"{k}: {v}\n" for k, v in GOOD_ROS.items()))
    with pytest.raises(MapError, match=r"m\.yaml: image .*tiny\.pgm.*: file not found") as info:
        read_ros_map(yml)
    assert "\n" not in str(info.value)
    (tmp_path / "tiny.pgm").write_bytes(b"this is not an image")
    with pytest.raises(MapError, match=r"m\.yaml: image .*cannot read image"):
        read_ros_map(yml)


def test_ros_yaml_errors(tmp_path):
    p = tmp_path / "broken.yaml"
    p.write_text("image: [unclosed\nresolution: 0.1\n")
    with pytest.raises(MapError, match="broken.yaml: invalid YAML") as info:
        read_ros_map(p)
    assert "\n" not in str(info.value)
    p.write_text("- just\n- a list\n")
    with pytest.raises(MapError, match="not a ROS map YAML"):
        load_map(p)
    with pytest.raises(MapError, match="nothere.yaml: file not found"):
        read_ros_map(tmp_path / "nothere.yaml")


def test_image_errors(tmp_path):
    with pytest.raises(MapError, match="none.png: file not found"):
        read_image_map(tmp_path / "none.png")
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"\x89PNG garbage")
    with pytest.raises(MapError, match="junk.png: cannot read image") as info:
        load_map(junk)
    assert "\n" not in str(info.value)
    Image.fromarray(np.zeros((2, 2), dtype=np.uint8)).save(tmp_path / "ok.png")
    with pytest.raises(MapError, match="threshold must be between 0 and 1"):
        read_image_map(tmp_path / "ok.png", threshold=2)


@pytest.mark.parametrize("text,match", [
    ("", "empty map: no rows"),
    ("\n\n", "empty map: no rows"),
    ("###\n#.\n###\n", "line 2: ragged rows: row has 2 characters, first row has 3"),
    ("###\n\n###\n", "line 2: ragged rows"),
    ("#.#\n#x#\n", "line 2: unknown map character 'x' at column 1"),
    ("#.@\n", "unknown map character '@'"),
])
def test_text_map_errors(tmp_path, text, match):
    p = tmp_path / "bad.txt"
    p.write_text(text)
    with pytest.raises(MapError, match=match) as info:
        read_text_map(p)
    assert "\n" not in str(info.value) and "bad.txt" in str(info.value)


def test_write_text_map_errors(tmp_path):
    grid = generators.empty_room(4, 4)
    grid.goals = [(0, 0)]
    with pytest.raises(MapError, match=r"cannot write: goal \(0, 0\) is on an obstacle"):
        write_text_map(grid, tmp_path / "x.txt")
    grid.goals, grid.starts = [(1, 1)], [(1, 1)]
    with pytest.raises(MapError, match="both a goal and a start"):
        write_text_map(grid, tmp_path / "x.txt")
    grid.starts = []
    with pytest.raises(MapError, match="cannot write file"):
        write_text_map(grid, tmp_path / "no" / "such" / "dir.txt")


@pytest.mark.parametrize("reader", [read_movingai_map, read_scen, read_ros_map, read_image_map,
                                    read_text_map, load_map])
def test_missing_file_and_directory_raise_maperror(tmp_path, reader):
    with pytest.raises(MapError, match="missing.map: file not found") as info:
        reader(tmp_path / "missing.map")
    assert "\n" not in str(info.value)
    with pytest.raises(MapError, match="is a directory"):
        reader(tmp_path)


def test_load_map_dispatch_by_content(tmp_path):
    movingai_txt = tmp_path / "m.txt"
    movingai_txt.write_text(HEADER + "..@\n@..\n")
    assert load_map(movingai_txt).free.tolist() == [[True, True, False], [False, True, True]]
    text_noext = tmp_path / "plain"
    text_noext.write_text("#G\nS.\n")
    assert load_map(text_noext).goals == [(1, 0)]
    png_noext = tmp_path / "picture.dat"
    Image.fromarray(np.array([[0, 255]], dtype=np.uint8)).save(png_noext, format="PNG")
    assert load_map(png_noext).free.tolist() == [[False, True]]
    unknown = tmp_path / "x.bin"
    unknown.write_bytes(b"\x00\x01\x02")
    with pytest.raises(MapError, match="x.bin: unknown map format"):
        load_map(unknown)
    with pytest.raises(MapError, match="is a scenario file, not a map"):
        load_map(MOVINGAI / "arena.map.scen")


def test_maperror_is_valueerror_and_one_line():
    assert issubclass(MapError, ValueError)
    assert str(MapError("a\nb  c")) == "a b c"
