"""Verilog of one unit of the array (node, cluster or one-block array) as a file.

:func:`write_unit` is what ``harmonic generate --unit`` calls; the whole design (``top``) is
written by :mod:`gen.generate`. The text comes from :mod:`hdl.emit`.
"""

from __future__ import annotations

from pathlib import Path

from hdl.emit import UNITS, unit_verilog
from hdl.params import HarmonicConfig

__all__ = ["UNITS", "write_unit"]


def write_unit(config: HarmonicConfig, unit: str, out_dir) -> Path:
    """Write ``out_dir/<unit>.v``, a standalone synthesizable Verilog file.

    Parameters
    ----------
    config : HarmonicConfig
        Configuration of the design.
    unit : str
        One of :data:`hdl.emit.UNITS`; also the name of the top module.
    out_dir : path-like
        Directory (created if missing).

    Returns
    -------
    Path
        The written file (see :func:`hdl.emit.unit_verilog` for its ports).
    """
    text = unit_verilog(config, unit)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{unit}.v"
    tmp = path.with_suffix(".v.tmp")
    tmp.write_text(text)
    tmp.replace(path)
    return path
