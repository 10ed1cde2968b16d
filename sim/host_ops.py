"""Host software for the register map of ``hdl/host.py``: the bus words that load a map and
the words that hold every node's value (used by the cocotb bench and the Amaranth tests)."""

from __future__ import annotations

import numpy as np

from hdl.host import ram_address
from hdl.params import HarmonicConfig

__all__ = ["load_items", "value_addresses", "unpack_values"]


def load_items(config: HarmonicConfig, const, sat):
    """(address, data) writes loading a map: flag and Sat words of every cluster and block."""
    (R, C), (cr, cc), (gr, gc) = config.array, config.cluster, config.cluster_grid
    items = []
    for b in range(config.n_blocks):
        bi, bj = divmod(b, config.blocks[1])
        base = config.block_base(b)
        for i in range(gr):
            for j in range(gc):
                flag = satw = 0
                for r in range(cr):
                    for q in range(cc):
                        y, x = bi * R + i * cr + r, bj * C + j * cc + q
                        flag |= int(const[y][x]) << (r * cc + q)
                        satw |= int(sat[y][x]) << (r * cc + q)
                k = i * gc + j
                items.append((ram_address(config, k, base + config.flag_address), flag))
                items.append((ram_address(config, k, base + config.sat_address), satw))
    return items


def value_addresses(config: HarmonicConfig, precision: int):
    """For every (block, cluster): the bus addresses of its value words and flag word."""
    offsets = [config.value_address(precision, k) for k in range(precision)]
    out = []
    for b in range(config.n_blocks):
        base = config.block_base(b)
        for k in range(config.n_clusters):
            out.append((b, k, [ram_address(config, k, base + a)
                               for a in offsets + [config.flag_address]]))
    return out


def unpack_values(config: HarmonicConfig, words_by_cluster, env_shape):
    """Values and flags of the environment from the words read per (block, cluster)."""
    (R, C), (cr, cc), (gr, gc) = config.array, config.cluster, config.cluster_grid
    values = np.zeros(env_shape, dtype=object)
    flags = np.zeros(env_shape, dtype=bool)
    for (b, k), words in words_by_cluster.items():
        bi, bj = divmod(b, config.blocks[1])
        i, j = divmod(k, gc)
        for r in range(cr):
            for q in range(cc):
                bit = r * cc + q
                v = 0
                for n, w in enumerate(words[:-1]):
                    v |= ((w >> bit) & 1) << n
                y, x = bi * R + i * cr + r, bj * C + j * cc + q
                values[y, x] = v
                flags[y, x] = bool((words[-1] >> bit) & 1)
    return values, flags
