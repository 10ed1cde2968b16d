"""Where nextpnr's router2 finds the design congested: its heatmaps by kind of net and region.

``nextpnr-ecp5 --router router2 --router2-heatmap PREFIX`` writes, after every routing
iteration ``N``, ``PREFIX_congestion_by_net_N.csv`` (each overused net and its count) and
``PREFIX_congestion_by_coordinate_N.csv`` (overuse per tile, a line per tile column). On a
design of thousands of nodes the nets are many copies of a few kinds, so this module folds the
names into kinds (indices and nextpnr's packing suffixes dropped: ``datapath.cluster_3_4.bits
[7]`` and ``datapath.cluster_0_1.bits[2]`` are both ``datapath.cluster_#_#.bits[#]``) and the
tiles into square regions: the kinds at the top are what to restructure.

Usage::

    python -m gen.congestion PREFIX [--iteration N] [--top 25] [--region 16]

(the last iteration written when ``--iteration`` is not given).
"""

from __future__ import annotations

import argparse
import collections
import csv
import re
import sys
from pathlib import Path

__all__ = ["net_kind", "read_congestion", "format_congestion", "main"]

#: What nextpnr appends to a net's name when it packs cells (LUT inputs, carry chains, muxes).
_PACKING = re.compile(r"_(LUT4|TRELLIS|L6MUX21|PFUMX|CCU2C)(?=[_\[]|$).*")


def net_kind(name: str) -> str:
    """A net's name with its numbers replaced by ``#`` and the packing suffixes dropped."""
    return re.sub(r"\d+", "#", _PACKING.sub("", name))


def _iterations(prefix: Path) -> list[int]:
    pattern = re.compile(re.escape(prefix.name) + r"_congestion_by_net_(\d+)\.csv$")
    return sorted(int(m[1]) for p in prefix.parent.glob(f"{prefix.name}_congestion_by_net_*.csv")
                  if (m := pattern.match(p.name)))


def read_congestion(prefix, iteration: int | None = None, region: int = 16) -> dict:
    """Overuse of one router2 iteration by kind of net and by region of tiles.

    Parameters
    ----------
    prefix : path-like
        The ``--router2-heatmap`` prefix (folder included).
    iteration : int, optional
        Routing iteration; default the last one written.
    region : int
        Side of the square regions, in tiles.

    Returns
    -------
    dict
        ``iteration``, ``overuse`` (the sum over nets), ``kinds`` (``[(kind, overuse, nets)]``,
        most overused first), ``regions`` (rows of region sums, north to south; a row is west
        to east) and ``region`` (the side).

    Raises
    ------
    ValueError
        No heatmap at ``prefix`` (or not of that iteration), or a file nextpnr did not write.
    """
    prefix = Path(prefix)
    if not isinstance(region, int) or region < 1:
        raise ValueError(f"region must be a positive number of tiles, not {region!r}")
    found = _iterations(prefix)
    if not found:
        raise ValueError(f"no router2 heatmap at {prefix} (nextpnr --router router2 "
                         f"--router2-heatmap {prefix.name})")
    if iteration is None:
        iteration = found[-1]
    elif iteration not in found:
        raise ValueError(f"no heatmap of iteration {iteration} at {prefix} (iterations "
                         f"{found[0]} to {found[-1]})")
    kinds: dict[str, list[int]] = collections.defaultdict(lambda: [0, 0])
    by_net = prefix.parent / f"{prefix.name}_congestion_by_net_{iteration}.csv"
    for row in csv.reader(by_net.open()):
        if not row:
            continue
        try:
            count = int(row[-1])
        except (ValueError, IndexError):
            raise ValueError(f"{by_net}: not a heatmap line: {','.join(row)!r}") from None
        entry = kinds[net_kind(",".join(row[:-1]))]
        entry[0] += count
        entry[1] += 1
    by_tile = prefix.parent / f"{prefix.name}_congestion_by_coordinate_{iteration}.csv"
    sums: dict[tuple[int, int], int] = collections.Counter()
    width = height = 0
    if by_tile.is_file():
        for x, row in enumerate(csv.reader(by_tile.open())):
            for y, value in enumerate(v for v in row if v.strip()):
                sums[x // region, y // region] += int(value)
                height = max(height, y + 1)
            width = x + 1
    regions = [[sums[rx, ry] for rx in range(-(-width // region))]
               for ry in range(-(-height // region))]
    ranked = sorted(((k, v[0], v[1]) for k, v in kinds.items()), key=lambda t: (-t[1], t[0]))
    return {"iteration": iteration, "overuse": sum(v[0] for v in kinds.values()),
            "kinds": ranked, "regions": regions, "region": region}


def format_congestion(result: dict, top: int = 25) -> str:
    """Text table of :func:`read_congestion`."""
    lines = [f"router2 iteration {result['iteration']}: overuse {result['overuse']:,} "
             f"(sum over nets)", f"{'overuse':>8}  {'nets':>6}  kind of net"]
    for kind, overuse, nets in result["kinds"][:top]:
        lines.append(f"{overuse:>8,}  {nets:>6,}  {kind}")
    if len(result["kinds"]) > top:
        rest = sum(o for _k, o, _n in result["kinds"][top:])
        lines.append(f"{rest:>8,}  {'':>6}  ({len(result['kinds']) - top} more kinds)")
    if result["regions"]:
        side = result["region"]
        lines.append(f"overuse by region of {side}x{side} tiles (rows north to south, "
                     f"columns west to east):")
        lines += [" ".join(f"{v:>7,}" for v in row) for row in result["regions"]]
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m gen.congestion",
        description="nextpnr router2 heatmaps (--router2-heatmap PREFIX) by kind of net and "
                    "by region of tiles.")
    parser.add_argument("prefix", help="the heatmap prefix given to nextpnr, folder included")
    parser.add_argument("--iteration", type=int, help="routing iteration (default: the last)")
    parser.add_argument("--top", type=int, default=25, help="kinds of net to list")
    parser.add_argument("--region", type=int, default=16, help="region side in tiles")
    args = parser.parse_args(argv)
    try:
        result = read_congestion(args.prefix, args.iteration, args.region)
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(format_congestion(result, args.top))
    return 0


if __name__ == "__main__":
    sys.exit(main())
