"""Verilog text of the design and of its units: the one place Amaranth's back end is called.

The whole design instantiates one separately converted cluster module (``CLUSTER_MODULE``)
264 times instead of letting Amaranth write a copy per instance (:class:`hdl.cluster.
ClusterInstance`), which keeps the paper's design at a few MB of Verilog.
"""

from __future__ import annotations

from amaranth.back import verilog

from hdl.array import Array
from hdl.board import SIM_CLOCKS_PER_BIT, SIM_TIMEOUT, LinkedTop
from hdl.cluster import Cluster
from hdl.node import Node
from hdl.params import HarmonicConfig
from hdl.top import HarmonicTop

__all__ = ["UNITS", "CLUSTER_MODULE", "build_unit", "unit_verilog", "build_top",
           "cluster_verilog", "design_verilog", "linked_verilog"]

#: Units that can be written on their own (top module named as the unit).
UNITS = ("node", "cluster", "array")
#: Verilog module name of the cluster that the whole design instantiates.
CLUSTER_MODULE = "harmonic_cluster"


def _check_config(config) -> HarmonicConfig:
    if not isinstance(config, HarmonicConfig):
        raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
    return config


def build_unit(config: HarmonicConfig, unit: str):
    """The Amaranth component of ``unit`` (one of :data:`UNITS`) for ``config``."""
    _check_config(config)
    if unit == "node":
        return Node(config)
    if unit == "cluster":
        return Cluster(config)
    if unit == "array":
        return Array(config)
    raise ValueError(f"unknown unit {unit!r}; expected one of {', '.join(UNITS)}")


def unit_verilog(config: HarmonicConfig, unit: str) -> str:
    """Standalone Verilog of ``unit``: top module ``unit``, ports named as the component's
    members (``ctrl__node__bit``, ``host__addr``, ...) plus ``clk`` and ``rst``."""
    return verilog.convert(build_unit(config, unit), name=unit, emit_src=False)


def build_top(config: HarmonicConfig):
    """The whole design as an Amaranth component (clusters as instances of CLUSTER_MODULE)."""
    return HarmonicTop(_check_config(config), cluster_module=CLUSTER_MODULE)


def cluster_verilog(config: HarmonicConfig) -> str:
    """Verilog of the one cluster module the design instantiates."""
    return verilog.convert(Cluster(_check_config(config)), name=CLUSTER_MODULE)


def design_verilog(config: HarmonicConfig, name: str = "top") -> str:
    """Verilog of the whole design in one text: the cluster module, then the top ``name``."""
    return cluster_verilog(config) + "\n" + verilog.convert(build_top(config), name=name)


def linked_verilog(config: HarmonicConfig, name: str = "uart_top", *,
                   clocks_per_bit: int = SIM_CLOCKS_PER_BIT, timeout: int = SIM_TIMEOUT) -> str:
    """Verilog of the design behind the UART bridge (:class:`hdl.board.LinkedTop`): the
    cluster module, then the top ``name`` with ports ``rx``, ``tx``, ``clk``, ``rst``."""
    top = LinkedTop(_check_config(config), clocks_per_bit, timeout,
                    cluster_module=CLUSTER_MODULE)
    return cluster_verilog(config) + "\n" + verilog.convert(top, name=name)
