"""Map readers and writers: MovingAI, ROS map_server, plain images and a text format.

Every reader returns a :class:`GridMap`: a boolean array of passable cells plus goals and starts
that the map itself defines. Coordinates follow MovingAI everywhere: a cell is ``(x, y)`` with
``x`` the column and ``y`` the row, ``(0, 0)`` the top-left cell, so ``free[y, x]``.

Formats
-------
MovingAI ``.map``
    Header ``type octile``, ``height H``, ``width W``, ``map``, then H rows of W characters.
    Passable: ``.`` (ground), ``G`` (ground), ``S`` (swamp). Not passable: ``@`` and ``O`` (out
    of bounds), ``T`` (trees), ``W`` (water). ``G`` and ``S`` are terrain here, not goals and
    starts, so a MovingAI map never defines goals or starts (they come from a ``.scen``).
MovingAI ``.scen``
    ``version 1`` then one tab-separated problem per line: ``bucket map width height start_x
    start_y goal_x goal_y optimal_length`` (see :func:`read_scen`).
ROS map_server ``.yaml``
    Keys ``image``, ``resolution``, ``origin``, ``negate``, ``occupied_thresh``, ``free_thresh``
    and optional ``mode`` (see :func:`read_ros_map`).
Plain images (``.png .pgm .ppm .pbm .jpg .jpeg .bmp .gif .tif .tiff``)
    Dark is an obstacle: luminance below ``threshold * 255`` (see :func:`read_image_map`).
Text ``.txt``
    ``#`` obstacle, ``.`` free, ``G`` goal (free), ``S`` start (free); one line per row.

Every problem with an input file raises :class:`MapError` with a one-line message that names the
file and the problem; no reader lets an ``OSError`` or a parser's own exception escape.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from sim.maps.grid import GridMap, MapError, Scenario, file_error

__all__ = [
    "load_map",
    "read_image_map",
    "read_movingai_map",
    "read_ros_map",
    "read_scen",
    "read_text_map",
    "write_text_map",
]

IMAGE_SUFFIXES = (".png", ".pgm", ".ppm", ".pbm", ".pnm", ".jpg", ".jpeg", ".bmp", ".gif",
                  ".tif", ".tiff")
MOVINGAI_PASSABLE = frozenset(".GS")
MOVINGAI_BLOCKED = frozenset("@OTW")
ROS_MODES = ("trinary", "scale", "raw")


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------


def _read_text(path: Path) -> str:
    try:
        with open(path, encoding="utf-8", newline=None) as fh:
            return fh.read()
    except FileNotFoundError:
        raise file_error(path, "file not found") from None
    except IsADirectoryError:
        raise file_error(path, "is a directory, not a file") from None
    except UnicodeDecodeError:
        raise file_error(path, "not a text file (cannot decode as UTF-8)") from None
    except OSError as exc:
        raise file_error(path, f"cannot read file: {exc.strerror or exc}") from None


def _strip_trailing_blank(lines: list[str]) -> list[str]:
    while lines and not lines[-1].strip():
        lines.pop()
    return lines


class _ImageProblem(Exception):
    """Internal: why an image could not be read (the caller names the file)."""


def _load_pixels(path: Path, *, gray: str) -> np.ndarray:
    """Read an image with Pillow and return float64 grey values in ``[0, 255]``.

    ``gray="luma"`` uses ITU-R 601 luminance and composites transparency over white (plain image
    maps); ``gray="mean"`` averages the colour channels and ignores alpha (as map_server does).
    16-bit greyscale images are scaled down to ``[0, 255]``.
    """
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover - pillow is a dependency
        raise _ImageProblem("reading images needs Pillow (pip install pillow)") from None
    if not path.exists():
        raise _ImageProblem("file not found")
    if path.is_dir():
        raise _ImageProblem("is a directory, not a file")
    try:
        with Image.open(path) as im:
            im.load()
            mode = im.mode
            if mode in ("I", "I;16", "I;16B", "I;16L", "I;16N"):
                return np.clip(np.asarray(im, dtype=np.float64) / 257.0, 0.0, 255.0)
            if mode == "F":
                return np.clip(np.asarray(im, dtype=np.float64), 0.0, 255.0)
            has_alpha = mode in ("RGBA", "LA", "PA", "La", "RGBa") or (
                mode == "P" and "transparency" in im.info)
            rgba = np.asarray(im.convert("RGBA" if has_alpha else "RGB"), dtype=np.float64)
    except Exception as exc:  # Pillow raises OSError, ValueError, SyntaxError, ...
        raise _ImageProblem(f"cannot read image: {exc}") from None
    rgb = rgba[..., :3]
    if gray == "mean":
        return rgb.mean(axis=2)
    lum = rgb @ np.array([0.299, 0.587, 0.114])
    if has_alpha:
        alpha = rgba[..., 3] / 255.0
        lum = lum * alpha + 255.0 * (1.0 - alpha)
    return lum


# --------------------------------------------------------------------------------------------
# Readers
# --------------------------------------------------------------------------------------------


def read_movingai_map(path: str | Path) -> GridMap:
    """Read a MovingAI ``.map`` file.

    Parameters
    ----------
    path : str or path-like
        The ``.map`` file.

    Returns
    -------
    GridMap
        Passable cells are ``.``, ``G`` and ``S``; ``@``, ``O``, ``T`` and ``W`` are obstacles.
        ``goals`` and ``starts`` are empty (MovingAI ``G``/``S`` are terrain types).

    Raises
    ------
    MapError
        Missing file, wrong header, wrong number of rows, wrong row length or unknown character.
    """
    path = Path(path)
    lines = _strip_trailing_blank(_read_text(path).split("\n"))
    if not lines:
        raise file_error(path, "empty file, expected a MovingAI header 'type octile'")
    first = lines[0].split()
    if len(first) != 2 or first[0] != "type":
        raise file_error(path, f"line 1: expected 'type octile', got {lines[0].strip()!r}")
    if first[1] != "octile":
        raise file_error(path, f"line 1: unsupported map type {first[1]!r}, expected 'type octile'")
    dims: dict[str, int] = {}
    i = 1
    while True:
        if i >= len(lines):
            raise file_error(path, "header ends without a 'map' line")
        words = lines[i].split()
        i += 1
        if words == ["map"]:
            break
        if len(words) == 2 and words[0] in ("height", "width") and words[0] not in dims:
            try:
                value = int(words[1])
            except ValueError:
                value = -1
            if value <= 0:
                raise file_error(path, f"line {i}: {words[0]} must be a positive integer, "
                                  f"got {words[1]!r}")
            dims[words[0]] = value
            continue
        raise file_error(path, f"line {i}: expected 'height H', 'width W' or 'map' in the header, "
                          f"got {lines[i - 1].strip()!r}")
    for key in ("height", "width"):
        if key not in dims:
            raise file_error(path, f"header has no '{key}' line")
    height, width = dims["height"], dims["width"]
    body = [line.rstrip() for line in lines[i:]]
    if len(body) != height:
        raise file_error(path, f"header says height {height} but the map has {len(body)} rows")
    free = np.zeros((height, width), dtype=bool)
    known = MOVINGAI_PASSABLE | MOVINGAI_BLOCKED
    for y, row in enumerate(body):
        lineno = i + y + 1
        if len(row) != width:
            raise file_error(path, f"line {lineno}: row {y} has {len(row)} characters, "
                              f"header says width {width}")
        bad = set(row) - known
        if bad:
            ch = min(bad)
            raise file_error(path, f"line {lineno}: unknown map character {ch!r} at column "
                              f"{row.index(ch)} (expected one of . G S @ O T W)")
        free[y] = [c in MOVINGAI_PASSABLE for c in row]
    return GridMap(free=free, goals=[], starts=[], name=_stem(path))


def _stem(path: Path) -> str:
    name = path.name
    for suffix in (".map.scen", ".map", ".scen"):
        if name.endswith(suffix) and len(name) > len(suffix):
            return name[: -len(suffix)]
    return path.stem


def read_scen(path: str | Path) -> list[Scenario]:
    """Read a MovingAI scenario file (``.scen``).

    Parameters
    ----------
    path : str or path-like
        The scenario file: first line ``version 1`` (``version 1.0`` accepted), then one problem
        per line, 9 tab-separated fields ``bucket map width height start_x start_y goal_x goal_y
        optimal_length``. Blank lines are ignored.

    Returns
    -------
    list of Scenario
        In file order.

    Raises
    ------
    MapError
        Missing file, missing or unsupported version line, wrong field count, a field that is
        not a number, negative length, or a start/goal outside the declared width x height.
    """
    path = Path(path)
    lines = _read_text(path).split("\n")
    if not lines or not lines[0].strip():
        raise file_error(path, "line 1: expected 'version 1', got an empty line")
    head = lines[0].split()
    if len(head) != 2 or head[0] != "version":
        raise file_error(path, f"line 1: expected 'version 1', got {lines[0].strip()!r}")
    try:
        version = float(head[1])
    except ValueError:
        version = math.nan
    if version != 1.0:
        raise file_error(path, f"line 1: unsupported scenario version {head[1]!r}, expected 1")
    out: list[Scenario] = []
    for lineno, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = line.rstrip("\r\n").split("\t")
        if len(fields) != 9:
            fields = line.split()
        if len(fields) != 9:
            raise file_error(path, f"line {lineno}: expected 9 tab-separated fields, got "
                              f"{len(fields)}")
        try:
            bucket, width, height, sx, sy, gx, gy = (
                int(fields[k]) for k in (0, 2, 3, 4, 5, 6, 7))
            length = float(fields[8])
        except ValueError:
            raise file_error(path, f"line {lineno}: bucket, width, height and coordinates must be "
                              "integers and the length a number") from None
        if width <= 0 or height <= 0:
            raise file_error(path, f"line {lineno}: width and height must be positive")
        for what, (x, y) in (("start", (sx, sy)), ("goal", (gx, gy))):
            if not (0 <= x < width and 0 <= y < height):
                raise file_error(path, f"line {lineno}: {what} ({x}, {y}) is outside the declared "
                                  f"{width}x{height} map")
        if not length >= 0 or math.isinf(length):
            raise file_error(path, f"line {lineno}: optimal length must be a finite number >= 0, "
                              f"got {fields[8]!r}")
        out.append(Scenario(bucket=bucket, map_name=fields[1].strip(), width=width,
                            height=height, start=(sx, sy), goal=(gx, gy),
                            optimal_length=length))
    return out


def _yaml_number(path: Path, doc: dict, key: str) -> float:
    value = doc[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise file_error(path, f"key {key!r} must be a number, got {value!r}")
    return float(value)


def read_ros_map(path_yaml: str | Path, *, unknown_as_obstacle: bool = True) -> GridMap:
    """Read a ROS map_server map (YAML description plus image).

    Parameters
    ----------
    path_yaml : str or path-like
        The YAML file, with keys ``image`` (path relative to the YAML file unless absolute),
        ``resolution`` (metres per pixel), ``origin`` (``[x, y, yaw]`` of the lower-left pixel),
        ``negate``, ``occupied_thresh``, ``free_thresh`` and optionally ``mode``.
    unknown_as_obstacle : bool
        Cells of unknown occupancy are obstacles if true (default), free otherwise.

    Returns
    -------
    GridMap
        With ``resolution``, ``origin`` and ``yaw`` set, and ``unknown`` when unknown cells
        are obstacles; no goals or starts.

    Notes
    -----
    Grey value ``v`` is the mean of the colour channels (alpha ignored); with ``negate: 1`` it
    is replaced by ``255 - v``. Modes ``trinary`` (default) and ``scale`` use occupancy
    ``p = (255 - v) / 255``: ``p > occupied_thresh`` is an obstacle, ``p < free_thresh`` free,
    anything between unknown. In mode ``raw`` the value is an occupancy percentage: ``v`` in
    0..100 gives ``p = v / 100`` with the same thresholds, any other value (255, i.e. -1) is
    unknown.

    Raises
    ------
    MapError
        Missing or unparsable YAML, a missing or invalid key, or an unreadable image.
    """
    import yaml

    path = Path(path_yaml)
    text = _read_text(path)
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise file_error(path, f"invalid YAML: {str(exc).splitlines()[0]}") from None
    if not isinstance(doc, dict):
        raise file_error(path, "not a ROS map YAML (expected a mapping with key 'image')")
    for key in ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"):
        if key not in doc:
            raise file_error(path, f"missing key {key!r}")
    if not isinstance(doc["image"], str) or not doc["image"].strip():
        raise file_error(path, f"key 'image' must be a file name, got {doc['image']!r}")
    resolution = _yaml_number(path, doc, "resolution")
    if not resolution > 0 or math.isinf(resolution):
        raise file_error(path, f"key 'resolution' must be > 0, got {doc['resolution']!r}")
    origin = doc["origin"]
    if (not isinstance(origin, (list, tuple)) or len(origin) not in (2, 3)
            or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in origin)):
        raise file_error(path, f"key 'origin' must be [x, y, yaw], got {origin!r}")
    negate = doc["negate"]
    if negate not in (0, 1) or not isinstance(negate, (int, bool)):
        raise file_error(path, f"key 'negate' must be 0 or 1, got {negate!r}")
    occ_th = _yaml_number(path, doc, "occupied_thresh")
    free_th = _yaml_number(path, doc, "free_thresh")
    for key, value in (("occupied_thresh", occ_th), ("free_thresh", free_th)):
        if not 0.0 <= value <= 1.0:
            raise file_error(path, f"key {key!r} must be between 0 and 1, got {value}")
    if free_th > occ_th:
        raise file_error(path, f"free_thresh {free_th} is above occupied_thresh {occ_th}")
    mode = doc.get("mode", "trinary")
    if mode not in ROS_MODES:
        raise file_error(path, f"key 'mode' must be one of trinary, scale, raw; got {mode!r}")

    image = Path(doc["image"])
    if not image.is_absolute():
        image = path.parent / image
    try:
        value = _load_pixels(image, gray="mean")
    except _ImageProblem as exc:
        raise file_error(path, f"image {str(image)!r}: {exc}") from None
    if negate:
        value = 255.0 - value
    if mode == "raw":
        percent = np.rint(value)
        known = percent <= 100
        occ = np.where(known, percent / 100.0, 0.0)
    else:
        known = np.ones(value.shape, dtype=bool)
        occ = (255.0 - value) / 255.0
    obstacle = known & (occ > occ_th)
    free = known & (occ < free_th)
    unknown = ~(obstacle | free)
    if not unknown_as_obstacle:
        free |= unknown
    return GridMap(free=free, goals=[], starts=[], name=path.stem, resolution=resolution,
                   origin=(float(origin[0]), float(origin[1])),
                   yaw=float(origin[2]) if len(origin) == 3 else 0.0,
                   unknown=unknown if unknown_as_obstacle else None)


def read_image_map(path: str | Path, *, threshold: float = 0.5) -> GridMap:
    """Read a plain image as a map: dark pixels are obstacles.

    Parameters
    ----------
    path : str or path-like
        Any image Pillow reads (PNG, PGM P2/P5, JPEG, BMP, GIF first frame, ...).
    threshold : float
        A pixel is an obstacle when its luminance (ITU-R 601, transparency composited over
        white) is below ``threshold * 255``. Must be in ``[0, 1]``.

    Returns
    -------
    GridMap
        One cell per pixel; no goals or starts.

    Raises
    ------
    MapError
        Missing or unreadable image, or a threshold outside ``[0, 1]``.
    """
    path = Path(path)
    if not 0.0 <= threshold <= 1.0:
        raise file_error(path, f"threshold must be between 0 and 1, got {threshold}")
    try:
        lum = _load_pixels(path, gray="luma")
    except _ImageProblem as exc:
        raise file_error(path, str(exc)) from None
    return GridMap(free=lum >= threshold * 255.0, goals=[], starts=[], name=path.stem)


def read_text_map(path: str | Path) -> GridMap:
    """Read the project's text map format.

    Parameters
    ----------
    path : str or path-like
        One line per row: ``#`` obstacle, ``.`` free, ``G`` goal, ``S`` start (both free).
        Trailing whitespace on a line and blank lines at the end of the file are ignored.

    Returns
    -------
    GridMap
        Goals and starts in row-major order.

    Raises
    ------
    MapError
        Missing file, no rows, rows of different lengths or an unknown character.
    """
    path = Path(path)
    lines = _strip_trailing_blank([line.rstrip() for line in _read_text(path).split("\n")])
    if not lines:
        raise file_error(path, "empty map: no rows")
    width = len(lines[0])
    if width == 0:
        raise file_error(path, "line 1: empty row")
    free = np.zeros((len(lines), width), dtype=bool)
    goals: list[tuple[int, int]] = []
    starts: list[tuple[int, int]] = []
    for y, row in enumerate(lines):
        if len(row) != width:
            raise file_error(path, f"line {y + 1}: ragged rows: row has {len(row)} characters, "
                              f"first row has {width}")
        for x, ch in enumerate(row):
            if ch == "#":
                continue
            if ch not in ".GS":
                raise file_error(path, f"line {y + 1}: unknown map character {ch!r} at column {x} "
                                  "(expected # . G S)")
            free[y, x] = True
            if ch == "G":
                goals.append((x, y))
            elif ch == "S":
                starts.append((x, y))
    return GridMap(free=free, goals=goals, starts=starts, name=path.stem)


def write_text_map(grid: GridMap, path: str | Path) -> None:
    """Write ``grid`` in the text format read by :func:`read_text_map`.

    Parameters
    ----------
    grid : GridMap
        The map; every goal and start must be a free cell inside it, and no cell may be both.
    path : str or path-like
        Output file (overwritten).

    Raises
    ------
    MapError
        A goal/start outside the map, on an obstacle or on the same cell, or an unwritable path.
    """
    path = Path(path)
    chars = np.where(grid.free, ".", "#").astype("<U1")
    for what, cells, ch in (("goal", grid.goals, "G"), ("start", grid.starts, "S")):
        for cell in cells:
            try:
                x, y = grid.check_cell(cell, what)
            except MapError as exc:
                raise file_error(path, f"cannot write: {exc}") from None
            if chars[y, x] in "GS" and chars[y, x] != ch:
                raise file_error(path, f"cannot write: cell ({x}, {y}) is both a goal and a start")
            chars[y, x] = ch
    text = "".join("".join(row) + "\n" for row in chars)
    try:
        with open(path, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
    except OSError as exc:
        raise file_error(path, f"cannot write file: {exc.strerror or exc}") from None


def load_map(path: str | Path, *, unknown_as_obstacle: bool = True,
             threshold: float = 0.5) -> GridMap:
    """Read a map in any supported format.

    Parameters
    ----------
    path : str or path-like
        ``.map`` MovingAI, ``.yaml``/``.yml`` ROS map_server, ``.txt`` text format, or an image
        (``.png .pgm .ppm .pbm .pnm .jpg .jpeg .bmp .gif .tif .tiff``). A ``.txt`` file that
        starts with ``type`` is read as MovingAI. Any other suffix is recognised by content.
    unknown_as_obstacle : bool
        Passed to :func:`read_ros_map`.
    threshold : float
        Passed to :func:`read_image_map`.

    Returns
    -------
    GridMap

    Raises
    ------
    MapError
        Whatever the chosen reader raises, or a file whose format is not recognised.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".map":
        return read_movingai_map(path)
    if suffix in (".yaml", ".yml"):
        return read_ros_map(path, unknown_as_obstacle=unknown_as_obstacle)
    if suffix in IMAGE_SUFFIXES:
        return read_image_map(path, threshold=threshold)
    if suffix == ".scen":
        raise file_error(path, "is a scenario file, not a map (use it with the map it names)")
    try:
        with open(path, "rb") as fh:
            head = fh.read(512)
    except FileNotFoundError:
        raise file_error(path, "file not found") from None
    except IsADirectoryError:
        raise file_error(path, "is a directory, not a file") from None
    except OSError as exc:
        raise file_error(path, f"cannot read file: {exc.strerror or exc}") from None
    if head.lstrip().startswith(b"type "):
        return read_movingai_map(path)
    if suffix == ".txt":
        return read_text_map(path)
    if re.search(rb"^\s*image\s*:", head, flags=re.MULTILINE):
        return read_ros_map(path, unknown_as_obstacle=unknown_as_obstacle)
    if _looks_like_image(head):
        return read_image_map(path, threshold=threshold)
    if head and all(c in b"#.GS \t\r\n" for c in head):
        return read_text_map(path)
    raise file_error(path, f"unknown map format (suffix {path.suffix or 'none'!r}); expected .map, "
                      ".yaml, .txt or an image")


def _looks_like_image(head: bytes) -> bool:
    magics = (b"\x89PNG", b"\xff\xd8\xff", b"GIF8", b"BM", b"II*\x00", b"MM\x00*")
    return head.startswith(magics) or bool(re.match(rb"P[1-6]\s", head))
