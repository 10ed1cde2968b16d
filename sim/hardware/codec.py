"""The host's view of the hardware's data, packed and unpacked in one place.

RAM image (``hdl/params.py``, memory layout)
    Node ``(r, c)`` of a cluster owns bit ``r * cluster_cols + c`` of every word of the
    cluster's RAM; block ``b`` owns the words ``block_base(b) ..``; a value at precision ``p``
    sits in the words ``value_address(p, 0 .. p-1)`` of its block, its constant flag in
    ``flag_address`` and a constant's Sat bit in ``sat_address``. :func:`block_words` and
    :func:`block_values` convert one block, :func:`block_flags` a word of one flag per node
    (a flag word, the stuck flags); :func:`load_items`, :func:`value_addresses` and
    :func:`unpack_values` do the whole environment through the host bus's RAM window.

Host registers (``hdl/host.py``, register map)
    :func:`event_word` packs an ``EVENT`` / ``ROBOT_OBSTACLE`` write, :func:`position_word` a
    ``ROBOT_X`` / ``ROBOT_Y`` write; :class:`Status` and :class:`Decision` unpack the
    ``STATUS`` and ``DIRECTION`` / ``DECISION`` / ``POSITION`` reads.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hdl.control import STATUS
from hdl.events import EVENT_CODES
from hdl.host import ram_address
from hdl.params import POSITION_FRACTION, HarmonicConfig

__all__ = ["node_bit", "block_words", "block_values", "block_flags", "load_items",
           "value_addresses", "unpack_values", "event_word", "position_word", "cell_centre",
           "Status", "Decision", "STATE_NAMES"]

#: STATUS[1:0] codes by name, and back.
STATE_NAMES = {code: name for name, code in STATUS.items()}


# -- RAM image -----------------------------------------------------------------------------------
def node_bit(config: HarmonicConfig, r: int, c: int) -> int:
    """Bit of the cluster RAM word that node ``(r, c)`` of its cluster owns."""
    return r * config.cluster[1] + c


def _cluster_cells(config: HarmonicConfig):
    """``(cluster index, bit, row, col)`` of every node of the array, in block coordinates."""
    (cr, cc), (gr, gc) = config.cluster, config.cluster_grid
    for i in range(gr):
        for j in range(gc):
            for r in range(cr):
                for c in range(cc):
                    yield i * gc + j, node_bit(config, r, c), i * cr + r, j * cc + c


def block_words(config: HarmonicConfig, values, const, precision: int, *,
                sat=None) -> dict[int, dict[int, int]]:
    """RAM words of one block: ``{cluster: {word offset: word}}``.

    Parameters
    ----------
    values : array of int, shape ``config.array``
        Values at ``precision`` (``None`` writes no value words).
    const : array of bool
        Constant flags (the flag word).
    sat : array of bool, optional
        Sat bits (the Sat word at ``sat_address``); omitted when ``None``.
    """
    out: dict[int, dict[int, int]] = {}
    offsets = ([config.value_address(precision, k) for k in range(precision)]
               if values is not None else [])
    for k, bit, y, x in _cluster_cells(config):
        words = out.setdefault(k, {})
        if values is not None:
            v = int(values[y][x])
            for n, a in enumerate(offsets):
                words[a] = words.get(a, 0) | ((v >> n) & 1) << bit
        words[config.flag_address] = words.get(config.flag_address, 0) | int(const[y][x]) << bit
        if sat is not None:
            words[config.sat_address] = words.get(config.sat_address, 0) | int(sat[y][x]) << bit
    return out


def block_values(config: HarmonicConfig, read_word, precision: int) -> np.ndarray:
    """Values of one block (object array, ``config.array``) from ``read_word(cluster,
    offset) -> word``, each word read once."""
    offsets = [config.value_address(precision, k) for k in range(precision)]
    words = {k: [read_word(k, a) for a in offsets] for k in range(config.n_clusters)}
    return _assemble(config, words)


def block_flags(config: HarmonicConfig, word_of) -> np.ndarray:
    """One flag per node of one block (bool array, ``config.array``) from ``word_of(cluster)
    -> word``, a word holding one bit per node (a flag word, the host port's stuck flags)."""
    flags = np.zeros(config.array, dtype=bool)
    words = {k: word_of(k) for k in range(config.n_clusters)}
    for k, bit, y, x in _cluster_cells(config):
        flags[y, x] = bool((words[k] >> bit) & 1)
    return flags


def _assemble(config: HarmonicConfig, words_of_cluster) -> np.ndarray:
    """Block values from ``{cluster: [value word of bit 0, bit 1, ...]}``."""
    v = np.zeros(config.array, dtype=object)
    for k, bit, y, x in _cluster_cells(config):
        v[y, x] = sum(((w >> bit) & 1) << n for n, w in enumerate(words_of_cluster[k]))
    return v


def _block_slices(config: HarmonicConfig, block: int):
    bi, bj = divmod(block, config.blocks[1])
    (R, C) = config.array
    return slice(bi * R, (bi + 1) * R), slice(bj * C, (bj + 1) * C)


def load_items(config: HarmonicConfig, const, sat):
    """(address, data) host-bus writes loading a map: Sat and flag words of every cluster of
    every block (the clear pass writes the value words), in rising address order so that
    each pair is one run of consecutive addresses (one burst on the UART link)."""
    const, sat = np.asarray(const, dtype=bool), np.asarray(sat, dtype=bool)
    items = []
    for b in range(config.n_blocks):
        rs, cs = _block_slices(config, b)
        base = config.block_base(b)
        words = block_words(config, None, const[rs, cs], 0, sat=sat[rs, cs])
        for k in range(config.n_clusters):
            for offset in sorted((config.sat_address, config.flag_address)):
                items.append((ram_address(config, k, base + offset), words[k][offset]))
    return items


def value_addresses(config: HarmonicConfig, precision: int):
    """For every (block, cluster): the bus addresses of its value words (bit 0 first) and,
    last, of its flag word."""
    offsets = [config.value_address(precision, k) for k in range(precision)]
    out = []
    for b in range(config.n_blocks):
        base = config.block_base(b)
        for k in range(config.n_clusters):
            out.append((b, k, [ram_address(config, k, base + a)
                               for a in offsets + [config.flag_address]]))
    return out


def unpack_values(config: HarmonicConfig, words_by_cluster, env_shape):
    """Values and flags of the environment from the words read per (block, cluster), in the
    order :func:`value_addresses` gives."""
    values = np.zeros(env_shape, dtype=object)
    flags = np.zeros(env_shape, dtype=bool)
    for b in range(config.n_blocks):
        rs, cs = _block_slices(config, b)
        words = {k: words_by_cluster[(b, k)] for k in range(config.n_clusters)}
        values[rs, cs] = _assemble(config, {k: w[:-1] for k, w in words.items()})
        flags[rs, cs] = block_flags(config, lambda k: words[k][-1])
    return values, flags


# -- host registers -------------------------------------------------------------------------
def event_word(kind: str, x: int, y: int) -> int:
    """``EVENT`` register word: x [15:0], y [29:16], kind [31:30] (``ROBOT_OBSTACLE`` takes
    the same word and ignores the kind)."""
    if kind not in EVENT_CODES:
        raise ValueError(f"unknown event kind {kind!r}; expected one of {', '.join(EVENT_CODES)}")
    return (x & 0xFFFF) | (y & 0x3FFF) << 16 | EVENT_CODES[kind] << 30


def position_word(cells: float) -> int:
    """``ROBOT_X`` / ``ROBOT_Y`` word of a coordinate in cells (``POSITION_FRACTION``
    fractional bits, truncated)."""
    return int(cells * (1 << POSITION_FRACTION)) & 0xFFFF


def cell_centre(x: int) -> int:
    """``ROBOT_X`` / ``ROBOT_Y`` word of the centre of cell ``x``."""
    return ((x << POSITION_FRACTION) + (1 << (POSITION_FRACTION - 1))) & 0xFFFF


def _signed16(v: int) -> int:
    return v - ((v >> 15) & 1) * (1 << 16)


@dataclass(frozen=True)
class Status:
    """The ``STATUS`` register."""

    state: str          # idle, running, complete, incomplete
    rising: bool
    stuck_seen: bool
    event_room: bool
    ram_free: bool
    dropped: bool
    level: int
    precision: int

    @classmethod
    def decode(cls, word: int) -> "Status":
        return cls(STATE_NAMES[word & 3], bool(word >> 2 & 1), bool(word >> 3 & 1),
                   bool(word >> 4 & 1), bool(word >> 5 & 1), bool(word >> 6 & 1),
                   word >> 8 & 0xFF, word >> 16 & 0xFFFF)

    @property
    def done(self) -> bool:
        return self.state in ("complete", "incomplete")


@dataclass(frozen=True)
class Decision:
    """The ``DIRECTION``, ``DECISION`` and ``POSITION`` registers after a decision."""

    valid: bool
    triangle: int
    dx: int
    dy: int
    count: int          # decisions made, mod 256
    local_x: int
    local_y: int
    block: int
    inside: bool

    @staticmethod
    def count_of(decision_word: int) -> int:
        """Decisions made (mod 256) in a ``DECISION`` word."""
        return decision_word >> 8 & 0xFF

    @classmethod
    def decode(cls, direction: int, decision: int, position: int) -> "Decision":
        return cls(bool(decision & 1), decision >> 1 & 3, _signed16(direction & 0xFFFF),
                   _signed16(direction >> 16 & 0xFFFF), cls.count_of(decision),
                   position & 0xFF, position >> 8 & 0xFF, position >> 16 & 0xFF,
                   bool(position >> 24 & 1))
