"""Verilog of one unit of the array (node, cluster or one-block array).

:func:`write_unit` is what ``harmonic generate --unit`` calls; the whole design (``top``) is
written by the top-level generator.
"""

from __future__ import annotations

from pathlib import Path

from amaranth.back import verilog

from hdl.params import HarmonicConfig

__all__ = ["UNITS", "build_unit", "write_unit"]

#: Units that :func:`write_unit` can write.
UNITS = ("node", "cluster", "array")


def build_unit(config: HarmonicConfig, unit: str):
    """The Amaranth component of ``unit`` for ``config``.

    Parameters
    ----------
    config : HarmonicConfig
        Configuration of the design.
    unit : str
        One of :data:`UNITS`.

    Returns
    -------
    amaranth.lib.wiring.Component
    """
    if not isinstance(config, HarmonicConfig):
        raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
    if unit == "node":
        from hdl.node import Node
        return Node(config)
    if unit == "cluster":
        from hdl.cluster import Cluster
        return Cluster(config)
    if unit == "array":
        from hdl.array import Array
        return Array(config)
    raise ValueError(f"unknown unit {unit!r}; expected one of {', '.join(UNITS)}")


def write_unit(config: HarmonicConfig, unit: str, out_dir) -> Path:
    """Write ``out_dir/<unit>.v``, a standalone synthesizable Verilog file.

    Parameters
    ----------
    config : HarmonicConfig
        Configuration of the design.
    unit : str
        ``"node"``, ``"cluster"`` or ``"array"``; also the name of the top module.
    out_dir : path-like
        Directory (created if missing).

    Returns
    -------
    Path
        The written file. Its top module is ``unit``, with ports named as the component's
        members (``ctrl__node__bit``, ``host__addr``, ...) plus ``clk`` and ``rst``.
    """
    component = build_unit(config, unit)
    text = verilog.convert(component, name=unit, emit_src=False)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{unit}.v"
    tmp = path.with_suffix(".v.tmp")
    tmp.write_text(text)
    tmp.replace(path)
    return path
