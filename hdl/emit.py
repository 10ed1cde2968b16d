"""Verilog text of the design and of its units: the one place Amaranth's back end is called.

The whole design instantiates one separately converted cluster module (``CLUSTER_MODULE``)
264 times instead of letting Amaranth write a copy per instance (:class:`hdl.cluster.
ClusterInstance`), which keeps the paper's design at a few MB of Verilog.

Plain Verilog for ISE 9.2's parser
----------------------------------
:func:`plain_verilog` writes Verilog-2001 with no attribute at all (``(* ... *)``, which
Yosys also puts inside expressions and case statements) and no escaped identifier: Amaranth's
RTLIL without source locations, Yosys' ``write_verilog -noattr`` (register initial values
stay, as declaration initialisers), then every escaped name (``\\harmonic_cluster.node_0_0``,
``\\$12``, ``\\b$31``) renamed to a plain identifier by :func:`plain_names`. The Verilog of
the simulators and of the Yosys area runs keeps Amaranth's default form.
"""

from __future__ import annotations

import re

from amaranth.back import rtlil, verilog

from hdl.array import Array
from hdl.board import SIM_CLOCKS_PER_BIT, SIM_TIMEOUT, LinkedTop
from hdl.cluster import Cluster
from hdl.node import Node
from hdl.params import HarmonicConfig
from hdl.top import HarmonicTop

__all__ = ["UNITS", "CLUSTER_MODULE", "build_unit", "unit_verilog", "build_top",
           "cluster_verilog", "design_verilog", "plain_names", "plain_verilog",
           "PLAIN_WRITE_VERILOG_OPTS", "linked_verilog"]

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


def cluster_verilog(config: HarmonicConfig, *, plain: bool = False) -> str:
    """Verilog of the one cluster module the design instantiates (``plain``: in the form of
    :func:`plain_verilog`, for ISE)."""
    cluster = Cluster(_check_config(config))
    if plain:
        return plain_verilog(cluster, CLUSTER_MODULE)
    return verilog.convert(cluster, name=CLUSTER_MODULE)


#: ``write_verilog`` options of the plain form: no attributes.
PLAIN_WRITE_VERILOG_OPTS = ("-noattr",)

_ESCAPED = re.compile(r"\\(\S+)")
_WORD = re.compile(r"\b[A-Za-z_][A-Za-z0-9_$]*")


def plain_names(text: str) -> str:
    """``text`` (Verilog from Yosys) with every escaped identifier made a plain one.

    An escaped identifier runs from ``\\`` to the next white space (Yosys always writes that
    space). Characters other than letters, digits and ``_`` become ``_``; a name that would
    start with a digit or ``_`` (Yosys' ``$``-names) gets the prefix ``n_``, a keyword that
    Yosys escaped (``\\const``) the suffix ``_v``; a name that is
    already taken, plain or by another escaped name, gets ``_2``, ``_3``, ... So the same
    escaped name is the same plain name everywhere in ``text`` and two names never meet.
    """
    taken = set(_WORD.findall(_ESCAPED.sub(" ", text)))
    renamed: dict[str, str] = {}

    def plain(match: re.Match) -> str:
        name = match.group(1)
        if name not in renamed:
            base = re.sub(r"[^A-Za-z0-9_]", "_", name)
            if base == name:
                base += "_v"          # escaped only because it is a (System)Verilog keyword
            if not re.match(r"[A-Za-z]", base):
                base = "n_" + base.lstrip("_")
            new, k = base, 1
            while new in taken:
                k += 1
                new = f"{base}_{k}"
            taken.add(new)
            renamed[name] = new
        return renamed[name]

    return _ESCAPED.sub(plain, text)


def plain_verilog(elaboratable, name: str) -> str:
    """Verilog-2001 of ``elaboratable`` (top module ``name``) without attributes or escaped
    identifiers (module docstring), for ISE 9.2."""
    text = rtlil.convert(elaboratable, name=name, emit_src=False)
    # Amaranth's own conversion step (its platforms call it the same way) with -noattr.
    return plain_names(verilog._convert_rtlil_text(
        text, strip_internal_attrs=True, write_verilog_opts=PLAIN_WRITE_VERILOG_OPTS))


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
