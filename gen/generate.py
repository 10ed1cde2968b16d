"""``harmonic generate``: Verilog of the design and its Virtex-4 ISE project.

- ``--unit node|cluster``: ``DIR/<unit>.v`` with top module ``<unit>`` (standalone).
- ``--unit top`` (default): ``DIR/top.v`` (top module ``top``, the bare design with the host
  bus as ports), ``DIR/ise/`` (the XC4VLX160-ff1513-12 project: ``harmonic.v`` with I/O
  buffers, ``.prj``, ``.xst``, ``.ucf`` at 150 MHz, build scripts) and a copy of the
  hand-maintained UCF of ``constraints/``.

Every variant writes ``DIR/report.json``: the configuration, what was written, sizes, and the
time each step took. With ``area=True`` (``--area``) it also synthesises what it wrote with
Yosys for Virtex-4 and writes the area per unit, ``DIR/area.json`` and ``DIR/area.md``
(:mod:`gen.area`; about 20 minutes for the paper's whole design, seconds for a unit).
"""

from __future__ import annotations

import json
import shutil
import sys
import time
from pathlib import Path

from gen.area import area_report, write_area
from gen.ise import write_ise_project
from gen.verilog import write_unit
from hdl.border import border_rams
from hdl.emit import CLUSTER_MODULE, build_top, cluster_verilog, design_verilog
from hdl.host import REGISTERS, address_width
from hdl.params import CLOCK_MHZ, HarmonicConfig
from sim.paper import PAPER

__all__ = ["generate"]

CONSTRAINTS = Path(__file__).resolve().parents[1] / "constraints"


def _say(quiet: bool, text: str) -> None:
    if not quiet:
        print(text, file=sys.stderr, flush=True)


def generate(config: HarmonicConfig, out_dir, *, unit: str = "top", quiet: bool = False,
             area: bool = False) -> dict:
    """Write the Verilog (and for ``top`` the ISE project) of ``config`` into ``out_dir``;
    with ``area``, also its area per unit (``area.json``, ``area.md``).

    Returns
    -------
    dict
        The report, also written to ``out_dir/report.json``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    report = {"unit": unit, "config": config.as_dict(), "clock_mhz": CLOCK_MHZ, "files": [],
              "seconds": {}}
    if unit in ("node", "cluster"):
        t0 = time.perf_counter()
        path = write_unit(config, unit, out)
        report["seconds"]["verilog"] = round(time.perf_counter() - t0, 2)
        report["files"].append(path.name)
        report["verilog_bytes"] = path.stat().st_size
    elif unit == "top":
        _say(quiet, f"generating the whole design: {config.describe()}")
        t0 = time.perf_counter()
        text = design_verilog(config, "top")
        (out / "top.v").write_text(text)
        report["seconds"]["verilog"] = round(time.perf_counter() - t0, 2)
        report["files"].append("top.v")
        report["verilog_bytes"] = len(text)
        _say(quiet, f"  top.v: {len(text) / 1e6:.1f} MB in {report['seconds']['verilog']} s")
        t0 = time.perf_counter()
        files = write_ise_project(build_top(config), config, out / "ise", name="harmonic",
                                  extra_files={f"{CLUSTER_MODULE}.v":
                                               cluster_verilog(config, plain=True)})
        report["seconds"]["ise_project"] = round(time.perf_counter() - t0, 2)
        report["files"] += [f"ise/{Path(p).name}" for p in files.values()]
        _say(quiet, f"  ise/: Virtex-4 project in {report['seconds']['ise_project']} s")
        for ucf in sorted(CONSTRAINTS.glob("*.ucf")):
            shutil.copy(ucf, out / ucf.name)
            report["files"].append(ucf.name)
        report["block_rams"] = {
            "clusters": config.n_clusters,
            "border": border_rams(config),
            "paper": {"clusters": PAPER["cluster_rams"], "border": PAPER["border_rams"]},
        }
        report["host_bus"] = {"address_width": address_width(config), "data_width": 32,
                              "registers": {k: hex(v) for k, v in REGISTERS.items()}}
    else:
        raise ValueError(f"unknown unit {unit!r}; expected node, cluster or top")
    if area:
        _say(quiet, f"  area: Yosys synth_xilinx -family xc4v on {unit}.v"
                    + (" (about 20 minutes for the default design)" if unit == "top" else ""))
        t0 = time.perf_counter()
        result = area_report(out / f"{unit}.v", unit, config=config)
        report["files"] += [p.name for p in write_area(result, out)]
        report["seconds"]["area"] = round(time.perf_counter() - t0, 2)
        report["area"] = {"total": result["total"], "device": result["device"],
                          **{k: result[k] for k in ("per_node", "per_cluster") if k in result}}
    (out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    report["files"].append("report.json")
    return report
