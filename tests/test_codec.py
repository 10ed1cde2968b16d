"""The host-side codecs (sim/hardware/codec.py) against the register map and memory layout."""

import numpy as np
import pytest

from hdl.events import EVENT_CODES
from hdl.host import ram_address
from hdl.params import POSITION_FRACTION, HarmonicConfig
from sim.hardware.codec import (Decision, Status, block_values, block_words, cell_centre,
                                event_word, load_items, position_word, unpack_values,
                                value_addresses)

CONFIG = HarmonicConfig(array=(6, 12), cluster=(3, 6), blocks=(2, 2), pmax=24,
                        schedule=(8, 16, 24), iters=3)


def test_block_words_round_trip_through_block_values():
    rng = np.random.default_rng(1)
    p = 13
    values = rng.integers(0, 1 << p, size=CONFIG.array).astype(object)
    const = rng.random(CONFIG.array) < 0.3
    words = block_words(CONFIG, values, const, p)
    got = block_values(CONFIG, lambda k, a: words[k][a], p)
    assert np.array_equal(got, values)
    # Node (r, c) of cluster (i, j) owns bit r * 6 + c of its cluster's flag word.
    k, bit = 1 * 2 + 1, 2 * 6 + 5
    assert (words[k][CONFIG.flag_address] >> bit) & 1 == const[3 + 2, 6 + 5]


def test_load_items_and_unpack_values_cover_every_block():
    rng = np.random.default_rng(2)
    shape = CONFIG.env_shape
    const = rng.random(shape) < 0.4
    sat = const & (rng.random(shape) < 0.5)
    items = dict(load_items(CONFIG, const, sat))
    assert len(items) == 2 * CONFIG.n_blocks * CONFIG.n_clusters
    p = 8
    values = rng.integers(0, 1 << p, size=shape).astype(object)
    # Fake RAM: words of every block at its base address, as the bus reads them.
    ram = {}
    for b in range(CONFIG.n_blocks):
        bi, bj = divmod(b, CONFIG.blocks[1])
        rs, cs = slice(bi * 6, bi * 6 + 6), slice(bj * 12, bj * 12 + 12)
        for k, words in block_words(CONFIG, values[rs, cs], const[rs, cs], p).items():
            for a, w in words.items():
                ram[(b, k, a)] = w
    words_read = {}
    for b, k, addrs in value_addresses(CONFIG, p):
        offsets = [CONFIG.value_address(p, n) for n in range(p)] + [CONFIG.flag_address]
        assert len(addrs) == len(offsets)
        words_read[(b, k)] = [ram[(b, k, a)] for a in offsets]
    got, flags = unpack_values(CONFIG, words_read, shape)
    assert np.array_equal(got, values) and np.array_equal(flags, const)
    # The flag words load_items writes are the flag words of the same layout.
    for (b, k, a), w in ram.items():
        if a == CONFIG.flag_address:
            assert items[ram_address(CONFIG, k, CONFIG.block_base(b) + a)] == w


def test_event_word_fields():
    w = event_word("set_obstacle", 300, 17)
    assert w & 0xFFFF == 300 and (w >> 16) & 0x3FFF == 17
    assert w >> 30 == EVENT_CODES["set_obstacle"]
    # y is masked to its 14 bits (the field is [29:16]) and cannot reach the kind.
    assert event_word("set_goal", 0, 0x7FFF) >> 30 == EVENT_CODES["set_goal"]
    with pytest.raises(ValueError, match="unknown event kind 'move'"):
        event_word("move", 1, 1)


def test_position_words():
    assert cell_centre(5) == (5 << POSITION_FRACTION) + (1 << (POSITION_FRACTION - 1))
    assert position_word(5.5) == cell_centre(5)
    assert position_word(2.0) == 2 << POSITION_FRACTION


def test_status_and_decision_decode():
    s = Status.decode(3 | 1 << 2 | 1 << 5 | 7 << 8 | 200 << 16)
    assert (s.state, s.rising, s.stuck_seen, s.ram_free, s.level, s.precision) == (
        "incomplete", True, False, True, 7, 200)
    assert s.done and not Status.decode(1).done
    d = Decision.decode((0xFFFF & -3) | 5 << 16, 1 | 2 << 1 | 9 << 8, 4 | 6 << 8 | 1 << 16
                        | 1 << 24)
    assert (d.valid, d.triangle, d.dx, d.dy, d.count) == (True, 2, -3, 5, 9)
    assert (d.local_x, d.local_y, d.block, d.inside) == (4, 6, 1, True)
