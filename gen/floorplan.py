"""Floorplan for nextpnr-ecp5: every cluster's block RAM at a site in the array's order.

The array is a grid of clusters whose edge nodes feed their neighbours' adders, so the grid
must stay a grid on the chip. Left to itself, nextpnr's placer folded the 10x12 clusters of
the large size (``gen.timing.DESIGN_SIZES``) over the LFE5U-85F like a snake: clusters next to
each other in the array landed up to 50 tiles apart, and no router finished the result
(December 2026). A vendor flow would be given area groups; here the cluster RAMs are the
anchors: each cluster's one DP16KD gets a site (nextpnr's ``BEL`` attribute on the cell, a
user placement the placer keeps) so that the RAMs lie in the array's row and column order,
and the placer pulls every cluster's nodes to its RAM. The other cells, the border RAMs
included, are placed as before. Measured: with the static placer the grid stays a grid, but
the large size was still too congested to route, and the 12x18 design gained nothing; with
nextpnr's HeAP placer the anchors spread the cells from the first iteration, and the large
size placed in 150 to 275 s and routed on every seed (where HeAP alone took 8 to 9 minutes an
iteration and did not converge). So ``gen.timing`` floorplans the medium and large sizes
(``DESIGN_FLOWS``), and any size when asked, ``--floorplan``.

The 85F's 208 DP16KD sites lie in four rows of 52 (what nextpnr 0.11.1 placed a design of 208
DP16KD on): :data:`EBR_SITES`. The array gets a region of :data:`CLUSTER_TILES` tiles a side
per cluster, centred on the chip (at most the chip: spread over the whole chip, the 12x18
design's control lost 6.7 ns on the way to its far clusters). Cluster row ``i`` goes to the
site row nearest its share of the region's height, ``(i + 0.5) / rows``, as long as that row
has room for a row of clusters; in a site row, column ``j`` takes a run of neighbouring sites,
one per cluster row there, nearest its share of the region's width, in column order.
"""

from __future__ import annotations

import re

__all__ = ["EBR_SITES", "CLUSTER_TILES", "cluster_ram_sites", "constrain_cluster_rams"]

#: Tiles (each 8 LUT4 and 8 flip-flops) of the chip per cluster, in X and in Y: a cluster with
#: its share of the rest is about 350 LUT4 and 300 FF in nextpnr's count (the 30x72 design:
#: 42,276 and 36,014 for 120 clusters), 44 tiles full or 8x8 at the static placer's 70 %.
CLUSTER_TILES = 8

#: Per nextpnr-ecp5 device option: the chip's tile grid (columns, rows) and the DP16KD sites,
#: ``rows`` (tile Y) by ``columns`` (tile X, the site ``EBR0..3`` cycling along the row).
EBR_SITES = {
    "85k": {
        "grid": (127, 96),
        "rows": (22, 46, 70, 82),
        "columns": (4, 6, 8, 10, 13, 15, 17, 19, 22, 24, 26, 28, 31, 33, 35, 37, 40, 42, 44,
                    46, 49, 51, 53, 55, 58, 60, 62, 64, 69, 71, 73, 75, 78, 80, 82, 84, 87, 89,
                    91, 93, 96, 98, 100, 102, 105, 107, 109, 111, 114, 116, 118, 120),
    },
}

#: A cluster RAM cell of Yosys' flattened netlist: ``...cluster_<i>_<j>.cluster.ram...``.
_CLUSTER_RAM = re.compile(r"(?:^|\.)cluster_(\d+)_(\d+)\.cluster\.ram\.")


def cluster_ram_sites(grid, device: str = "85k") -> dict:
    """Site of every cluster's RAM: ``{(i, j): "X<x>/Y<y>/EBR<k>"}``.

    Parameters
    ----------
    grid : (int, int)
        Cluster rows and columns (``HarmonicConfig.cluster_grid``).
    device : str
        nextpnr-ecp5 device option, a key of :data:`EBR_SITES`.

    Raises
    ------
    ValueError
        No site table for ``device``, or more clusters than its rows can take in order
        (every site row holds whole rows of clusters: ``len(columns) // cols`` of them).
    """
    if device not in EBR_SITES:
        raise ValueError(f"no DP16KD site table for device {device!r} (known: "
                         f"{', '.join(EBR_SITES)})")
    rows, cols = (int(n) for n in grid)
    if rows < 1 or cols < 1:
        raise ValueError(f"cluster grid must be positive, not {rows}x{cols}")
    chip = EBR_SITES[device]
    site_xs, site_ys = chip["columns"], chip["rows"]
    room = {y: len(site_xs) // cols for y in site_ys}
    if sum(room.values()) < rows:
        raise ValueError(f"{rows}x{cols} clusters do not fit the {device} device's DP16KD rows "
                         f"in order ({len(site_ys)} rows of {len(site_xs)} sites)")
    width, height = chip["grid"]
    # The array's region: a footprint per cluster, centred on the chip, at most the chip.
    region_w = min(width, cols * CLUSTER_TILES)
    region_h = min(height, rows * CLUSTER_TILES)
    x0, y0 = (width - region_w) / 2, (height - region_h) / 2
    in_row: dict[int, list[int]] = {}
    for i in range(rows):
        share = y0 + (i + 0.5) * region_h / rows
        y = min((y for y in site_ys if room[y]), key=lambda y: abs(y - share))
        room[y] -= 1
        in_row.setdefault(y, []).append(i)
    sites = {}
    n = len(site_xs)
    for y, cluster_rows in in_row.items():
        k = len(cluster_rows)
        start = 0
        for j in range(cols):
            # Column j's run of k neighbouring sites, nearest its share of the region's width,
            # after column j - 1's run and leaving room for the columns after it.
            want = x0 + (j + 0.5) * region_w / cols
            last = n - k * (cols - j)
            start = min(range(start, last + 1),
                        key=lambda s: abs(sum(site_xs[s:s + k]) / k - want))
            for q, i in enumerate(cluster_rows):
                sites[(i, j)] = f"X{site_xs[start + q]}/Y{y}/EBR{(start + q) % 4}"
            start += k
    return sites


def constrain_cluster_rams(netlist: dict, grid, device: str = "85k") -> int:
    """Put a ``BEL`` attribute on every cluster RAM of a Yosys ECP5 netlist, in place.

    Parameters
    ----------
    netlist : dict
        Yosys' JSON netlist (``synth_ecp5 -json``), flattened.
    grid : (int, int)
        Cluster rows and columns of the design.
    device : str
        nextpnr-ecp5 device option.

    Returns
    -------
    int
        Cluster RAMs given a site (0 when the netlist has none, e.g. a single unit). A cluster
        with more than one DP16KD keeps them all free: its site holds one.
    """
    sites = cluster_ram_sites(grid, device)
    found: dict[tuple, list] = {}
    for module in netlist.get("modules", {}).values():
        for name, cell in module.get("cells", {}).items():
            match = _CLUSTER_RAM.search(name)
            if match and cell.get("type") == "DP16KD":
                found.setdefault((int(match[1]), int(match[2])), []).append(cell)
    placed = 0
    for key, cells in found.items():
        if len(cells) == 1 and key in sites:
            cells[0].setdefault("attributes", {})["BEL"] = sites[key]
            placed += 1
    return placed
