"""Area of the design per unit: Yosys ``synth_xilinx -family xc4v`` with the hierarchy kept.

Amaranth writes one Verilog module per elaborated unit, named by its path (``top.control``,
``top.control.event_engine``, ``harmonic_cluster.node_0_0``); the whole design instantiates
one cluster module 264 times (:class:`hdl.cluster.ClusterInstance`). Yosys synthesises every
module on its own (:func:`gen.synth.synth_modules`), and this module multiplies every
module's own cells by the number of its instances in the hierarchy, so that every LUT4 of the
total belongs to exactly one row of the table:

- **nodes (in clusters)**: the node modules of the cluster module, times the clusters;
- **cluster glue**: the cluster module's own cells (RAM, port-B address and write-data
  multiplexers, the OR of the 18 changed and stuck flags);
- one row per other unit, by the first name below the top (``border``, ``control``,
  ``decision``, ``host``, ...), with the units the control holds as rows of their own
  (event engine, event FIFOs, address counters);
- **datapath glue**: the array's own cells (Early/Cvg OR trees over the clusters, host word
  access);
- **top glue**: the top's own cells (the robot's decision window, the event path, ...).

The rows add up to Yosys' own total of the hierarchy, which :func:`area_report` checks.

Command line: ``python -m gen.area --verilog top.v --top top --out DIR`` writes
``DIR/area.json`` and ``DIR/area.md`` (``make synth-top``; ``harmonic generate --area``).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections import defaultdict
from pathlib import Path

from gen.synth import SynthError, count_cells, synth_modules
from sim.paper import DEVICE, PAPER

__all__ = ["UNIT_NAMES", "attribute", "area_report", "write_area", "area_table", "main"]

#: Display names of the units (first path component below the top, or a finer path).
UNIT_NAMES = {
    "node": "nodes (in clusters)",
    "cluster": "cluster glue (RAM ports, flag ORs)",
    "datapath": "datapath glue (Early/Cvg OR trees, host word access)",
    "border": "border nodes (and their control's tree)",
    "bus_tree": "control bus tree (a copy per cluster)",
    "control": "control",
    "control.event_engine": "event engine",
    "control.fifo": "event FIFOs",
    "control.counters": "address counters",
    "window": "decision window",
    "decision": "decision",
    "robot_position": "position (robot)",
    "event_position": "position (events)",
    "host": "host interface",
    "top": "top glue (decision window, event path)",
}

#: Columns of the table: count key and heading.
COLUMNS = (("lut4", "LUT4"), ("ff", "FF"), ("ramb16", "RAMB16"), ("muxf", "MUXF5/6"),
           ("srl16e", "SRL16E"), ("carry", "MUXCY+XORCY"))

_FIFO = re.compile(r"^(incoming_events|held_\w+)(\.|$)")


def _unit_of(module: str, top: str, cluster_module: str) -> str:
    """The unit key of a module, from its Amaranth path name."""
    if top == "node":                      # a node on its own (harmonic generate --unit node)
        return "node"
    if module == cluster_module:
        return "cluster"
    if module.startswith(cluster_module + ".node_"):
        return "node"
    if module.startswith(cluster_module + "."):
        return "cluster"
    if module == top:
        return "top"
    rest = module[len(top) + 1:] if module.startswith(top + ".") else module
    parts = rest.split(".")
    if parts[-1].startswith("bus_stage"):   # hdl/bus_tree.py: datapath.bus_stage_i_j, ...
        return "bus_tree"
    if parts[0] == "control" and len(parts) > 1:
        if _FIFO.match(parts[1]):
            return "control.fifo"
        if parts[1] in ("event_engine", "counters"):
            return f"control.{parts[1]}"
    return parts[0]


def attribute(modules: dict, top: str, cluster_module: str | None = None) -> dict:
    """Every module's own cells multiplied by its instances, added up per unit.

    Parameters
    ----------
    modules : dict
        Module name to its own ``{cell type: number}`` (:func:`gen.synth.synth_modules`);
        cell types that are modules count instances.
    top : str
        Top module.
    cluster_module : str, optional
        Name of the cluster module (default: ``top`` itself when it is a cluster, else
        :data:`hdl.emit.CLUSTER_MODULE` if present).

    Returns
    -------
    dict
        ``units``: unit key to ``{"instances", "cells"}`` (cells of all instances added);
        ``instances``: module name to its instance count; ``total``: cells of the hierarchy.
    """
    if top not in modules:
        raise SynthError(f"no module {top!r} in the synthesised design")
    if cluster_module is None:
        cluster_module = next((m for m in ("harmonic_cluster", "cluster") if m in modules), "")
    instances: dict[str, int] = defaultdict(int)

    def walk(name: str, count: int) -> None:
        instances[name] += count
        for cell, n in modules[name].items():
            if cell in modules:
                walk(cell, count * n)

    walk(top, 1)
    units: dict[str, dict] = {}
    total: dict[str, int] = defaultdict(int)
    for name, count in instances.items():
        key = _unit_of(name, top, cluster_module)
        row = units.setdefault(key, {"instances": 0, "modules": [], "cells": defaultdict(int)})
        row["modules"].append(name)
        # Instances of a unit: those of its outermost modules (a node module's parent is
        # the cluster, an event FIFO's is the control), not of the modules inside them.
        parent = name.rsplit(".", 1)[0]
        if parent == name or parent not in instances or \
                _unit_of(parent, top, cluster_module) != key:
            row["instances"] += count
        for cell, n in modules[name].items():
            if cell not in modules:
                row["cells"][cell] += n * count
                total[cell] += n * count
    for row in units.values():
        row["cells"] = dict(row["cells"])
    return {"units": units, "instances": dict(instances), "total": dict(total)}


def area_report(verilog_path, top: str = "top", *, config=None, timeout=None) -> dict:
    """Synthesise a design and attribute its area to the units (see the module docstring).

    Returns
    -------
    dict
        ``rows`` (one per unit: ``unit``, ``name``, ``instances``, the counts of
        :func:`gen.synth.count_cells` and ``per_instance`` LUT4/FF), ``total``, ``device``
        (LUT4 and RAMB16 of the XC4VLX160 and the shares used), ``per_node`` and
        ``per_cluster`` (LUT4/FF of one node inside a cluster and of one whole cluster,
        nodes included), ``seconds``, ``tool``.
    """
    res = synth_modules(verilog_path, top, timeout=timeout)
    att = attribute(res["modules"], top)
    total = count_cells(att["total"])
    design = count_cells(res["design"])
    if res["design_from_yosys"] and (total["lut4"] != design["lut4"]
                                     or total["ff"] != design["ff"]):
        raise SynthError(f"the units add up to {total['lut4']} LUT4 / {total['ff']} FF, Yosys "
                         f"counts {design['lut4']} / {design['ff']}: a module is not attributed")
    rows = []
    for key, unit in att["units"].items():
        counts = count_cells(unit["cells"])
        n = max(1, unit["instances"])
        rows.append({"unit": key, "name": UNIT_NAMES.get(key, key), "instances": unit["instances"],
                     **{k: counts[k] for k, _ in COLUMNS},
                     "per_instance": {"lut4": round(counts["lut4"] / n, 2),
                                      "ff": round(counts["ff"] / n, 2)}})
    order = list(UNIT_NAMES)
    rows.sort(key=lambda r: (order.index(r["unit"]) if r["unit"] in order else len(order),
                             r["unit"]))
    by_key = {r["unit"]: r for r in rows}
    out = {"top": top, "rows": rows, "total": {k: total[k] for k, _ in COLUMNS},
           "seconds": res["seconds"],
           "tool": "Yosys synth_xilinx -family xc4v, hierarchy kept, xilinx_srl -fixed -minlen 3"}
    if "node" in by_key:
        out["per_node"] = dict(by_key["node"]["per_instance"])
    if "cluster" in by_key:
        clusters = by_key["cluster"]["instances"]
        nodes = by_key.get("node", {"lut4": 0, "ff": 0})
        out["per_cluster"] = {
            k: round((by_key["cluster"][k] + nodes[k]) / max(1, clusters), 2)
            for k in ("lut4", "ff", "ramb16")}
        out["clusters"] = clusters
    out["device"] = {"name": DEVICE["name"], "lut4": DEVICE["logic_cells"],
                     "ramb16": DEVICE["ramb16"],
                     "lut4_share": round(total["lut4"] / DEVICE["logic_cells"], 4),
                     "ramb16_share": round(total["ramb16"] / DEVICE["ramb16"], 4)}
    out["paper"] = {"node_logic_cells": PAPER["node_logic_cells"],
                    "cluster_logic_cells": PAPER["cluster_logic_cells"],
                    "device_share": PAPER["device_share"]}
    if config is not None:
        out["config"] = config.as_dict()
    return out


def area_table(report: dict) -> str:
    """The report as a Markdown table (one row per unit, then the total)."""
    head = ["unit", "instances"] + [h for _, h in COLUMNS] + ["LUT4 each", "share"]
    lines = [f"# Area per unit ({report['tool']})", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lut = max(1, report["total"]["lut4"])
    for r in report["rows"]:
        cells = [r["name"], str(r["instances"])] + [f"{r[k]:,}" for k, _ in COLUMNS] + [
            f"{r['per_instance']['lut4']:g}", f"{100 * r['lut4'] / lut:.1f} %"]
        lines.append("| " + " | ".join(cells) + " |")
    t = report["total"]
    lines.append("| **total** | | " + " | ".join(f"**{t[k]:,}**" for k, _ in COLUMNS)
                 + " | | 100 % |")
    d = report["device"]
    lines += ["", f"{d['name']}: {t['lut4']:,} of {d['lut4']:,} LUT4 "
              f"({100 * d['lut4_share']:.1f} %), {t['ramb16']} of {d['ramb16']} RAMB16 "
              f"({100 * d['ramb16_share']:.1f} %); paper: "
              f"{100 * report['paper']['device_share']:.0f} % of the slices (ISE 9.2i)."]
    if "per_node" in report:
        lines.append(f"One node inside a cluster: {report['per_node']['lut4']:g} LUT4, "
                     f"{report['per_node']['ff']:g} FF (paper: "
                     f"{report['paper']['node_logic_cells']} logic cells).")
    if "per_cluster" in report:
        c = report["per_cluster"]
        lines.append(f"One cluster, nodes included: {c['lut4']:g} LUT4, {c['ff']:g} FF, "
                     f"{c['ramb16']:g} RAMB16 (paper: {report['paper']['cluster_logic_cells']}"
                     f" logic cells, counters included; here the counters are one pair for "
                     f"the array, in the control).")
    lines.append(f"Yosys time: {report['seconds']} s.")
    return "\n".join(lines) + "\n"


def write_area(report: dict, out_dir) -> list[Path]:
    """Write ``area.json`` and ``area.md`` into ``out_dir``; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in (("area.json", json.dumps(report, indent=2) + "\n"),
                       ("area.md", area_table(report))):
        path = out / name
        tmp = path.with_name(name + ".tmp")
        tmp.write_text(text)
        tmp.replace(path)
        paths.append(path)
    return paths


def main(argv=None) -> int:
    """``python -m gen.area``: per-unit area of a Verilog file; returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m gen.area",
                                     description="Yosys xc4v area per unit of a design")
    parser.add_argument("--verilog", required=True, metavar="FILE", help="e.g. a generated top.v")
    parser.add_argument("--top", default="top", help="top module (default top)")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="write DIR/area.json and DIR/area.md")
    args = parser.parse_args(argv)
    try:
        report = area_report(args.verilog, args.top)
    except SynthError as exc:
        print(f"gen.area: {exc}", file=sys.stderr)
        return 2
    write_area(report, args.out)
    print(area_table(report), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
