"""Link types shared between the units of the array (``wiring.Signature`` subclasses).

Directions are given from the point of view of the *driver* side (the one that holds the
signature unflipped):

==================  ===================================  =====================================
signature           driver                               receiver (``In(...)``)
==================  ===================================  =====================================
:class:`SerialLink` a node (its bit, LSB first)           each of its four neighbours
:class:`NodeRamLink` a node (``Out``)                     the cluster RAM glue
:class:`NodeControl` the controller (phase strobes)       every node
:class:`ControlBus`  the controller                       every cluster (and the array)
:class:`HostWordLink` the host interface                  a cluster RAM (word access)
:class:`ArrayHostLink` the host interface                 the array (word access + stuck map)
:class:`EdgeLink`    a cluster (its edge bits, ``tx``)    --- symmetric, see :func:`join_edges`
==================  ===================================  =====================================

Timing of the phase strobes, for one iteration at precision ``p`` (cycles ``k = 0 .. p+1``)
and one block entry (cycles ``E0 .. E4``), is in ``docs/architecture.md`` and in
:class:`ControlBus`.
"""

from __future__ import annotations

from amaranth.hdl import Module
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.params import RAM_WIDTH, HarmonicConfig

__all__ = [
    "SerialLink",
    "NodeRamLink",
    "NodeControl",
    "ControlBus",
    "HostWordLink",
    "ArrayHostLink",
    "EdgeLink",
    "join_edges",
]


def _check_config(config) -> HarmonicConfig:
    if not isinstance(config, HarmonicConfig):
        raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
    return config


class SerialLink(wiring.Signature):
    """Node-to-node serial link: one bit per cycle, LSB first, 0 outside a word.

    Members
    -------
    bit : Out(1)
        The sender's value bit of the current cycle.
    """

    def __init__(self):
        super().__init__({"bit": Out(1)})


class NodeRamLink(wiring.Signature):
    """A node's column of its cluster RAM (one bit of every word).

    Members
    -------
    rdata : In(1)
        Bit read on the "R" port (the LSB-first pass of the iteration).
    ldata : In(1)
        Bit read on the "W" port (block entry: the Sat word, then the flag word).
    wdata : Out(1)
        Bit to write on the "W" port (the node's output, 2 words behind the read).
    """

    def __init__(self):
        super().__init__({
            "rdata": In(1),
            "ldata": In(1),
            "wdata": Out(1),
        })


class NodeControl(wiring.Signature):
    """Phase strobes that the controller sends to every node (same for the whole array).

    Members
    -------
    bit : Out(1)
        A cycle ahead of cycles ``0 .. p-1`` of an iteration (cycles ``-1 .. p-2``: the last
        entry cycle or the previous pass's last cycle, then ``k + 1 < p``): the RAM bit is a
        value bit, which the node's send register sends next cycle (otherwise it sends 0,
        which flushes the adder's carry).
    first : Out(1)
        Cycle 0 of an iteration: restart the comparators and the changed flag.
    write : Out(1)
        Cycles ``2 .. p+1``: the sum bit is written (bit ``k - 2``) and compared.
    latch : Out(1)
        The cycle after an iteration's last cycle: the node latches its stuck flag (its
        changed flag is valid in this cycle).
    load_sat : Out(1)
        Entry cycle ``E2``: ``ldata`` is the Sat word; the node loads its Sat register.
    load_flag : Out(1)
        Entry cycle ``E3``: ``ldata`` is the flag word; the node loads its constant flag.
    """

    def __init__(self):
        super().__init__({
            "bit": Out(1),
            "first": Out(1),
            "write": Out(1),
            "latch": Out(1),
            "load_sat": Out(1),
            "load_flag": Out(1),
        })


class ControlBus(wiring.Signature):
    """Control bus from the controller to every cluster.

    Parameters
    ----------
    config : HarmonicConfig
        Gives the address and precision widths.

    Members
    -------
    base : Out(address_width)
        First RAM word of the block being entered or computed (``block * (pmax + 1)``).
    precision : Out(precision_width)
        Precision ``p`` of the pass (run time, ``MIN_PRECISION <= p <= pmax``).
    enter : Out(1)
        Entry cycle ``E0``: the W port reads the Sat word ``base + pmax - 1``.
    restart : Out(1)
        The read address goes to bit 0 (``base + pmax - p``) instead of counting up,
        ``READ_LATENCY`` = 3 cycles before a pass's cycle 0: in ``E2`` and in cycle ``p - 1``
        of every iteration.
    raddr : Out(address_width)
        Port A (read) address of every RAM: the R counter (:class:`hdl.counters.Counters`,
        one for the whole array).
    waddr : Out(address_width)
        Port B address while the controller owns it (``node.write``, ``enter`` and the
        cycle after): the W counter, the Sat word, the flag word.
    node : Out(NodeControl)
        The strobes every node receives.
    """

    def __init__(self, config: HarmonicConfig):
        config = _check_config(config)
        self.config = config
        super().__init__({
            "base": Out(config.address_width),
            "precision": Out(config.precision_width),
            "enter": Out(1),
            "restart": Out(1),
            "raddr": Out(config.address_width),
            "waddr": Out(config.address_width),
            "node": Out(NodeControl()),
        })

    def __eq__(self, other):
        return type(other) is ControlBus and other.config == self.config

    def __hash__(self):
        return hash((ControlBus, self.config))


class HostWordLink(wiring.Signature):
    """Host access to whole words of one cluster RAM (through its W port).

    Used only while the controller is idle. A write is done in the cycle ``we`` is high; a
    read returns the word at ``addr`` ``HOST_PORT_LATENCY`` (2) cycles later.

    Members
    -------
    addr : Out(address_width)
        Absolute RAM word address (``config.block_base(b) + offset``).
    wdata : Out(18)
        Word to write (bit ``r * cluster_cols + c`` belongs to node ``(r, c)``).
    we : Out(1)
        Write strobe.
    rdata : In(18)
        Word read at the ``addr`` of ``HOST_PORT_LATENCY`` cycles before.
    """

    def __init__(self, config: HarmonicConfig):
        config = _check_config(config)
        self.config = config
        super().__init__({
            "addr": Out(config.address_width),
            "wdata": Out(RAM_WIDTH),
            "we": Out(1),
            "rdata": In(RAM_WIDTH),
        })

    def __eq__(self, other):
        return type(other) is HostWordLink and other.config == self.config

    def __hash__(self):
        return hash((HostWordLink, self.config))


class ArrayHostLink(wiring.Signature):
    """Host access to the array: a word of one cluster's RAM, and its nodes' stuck flags.

    Members
    -------
    cluster : Out(range(n_clusters))
        Cluster index in raster order (``i * grid_cols + j``).
    addr : Out(address_width)
        Absolute RAM word address.
    wdata : Out(18)
        Word to write.
    we : Out(1)
        Write strobe (ignored while the array is busy). Address, data and strobe reach the
        clusters through the port's tree, ``BUS_TREE_STAGES`` cycles later.
    rdata : In(18)
        Word read at the ``cluster``/``addr`` of ``config.ARRAY_PORT_LATENCY`` cycles before (4
        with one level of the tree).
    stuck : In(18)
        Stuck flags latched by the nodes of ``cluster`` after the last iteration
        (combinational from ``cluster``).
    """

    def __init__(self, config: HarmonicConfig):
        config = _check_config(config)
        self.config = config
        super().__init__({
            "cluster": Out(range(max(2, config.n_clusters))),
            "addr": Out(config.address_width),
            "wdata": Out(RAM_WIDTH),
            "we": Out(1),
            "rdata": In(RAM_WIDTH),
            "stuck": In(RAM_WIDTH),
        })

    def __eq__(self, other):
        return type(other) is ArrayHostLink and other.config == self.config

    def __hash__(self):
        return hash((ArrayHostLink, self.config))


class EdgeLink(wiring.Signature):
    """One side of a cluster: its edge nodes' bits out, the facing nodes' bits in.

    Parameters
    ----------
    width : int
        Nodes along that side.

    Members
    -------
    tx : Out(width)
        Bits of this cluster's nodes on that side (index along the side: west to east or
        north to south).
    rx : In(width)
        Bits of the nodes just outside that side (0 when nothing drives them: obstacle).
    """

    def __init__(self, width: int):
        if not isinstance(width, int) or width < 1:
            raise ValueError(f"edge width must be a positive integer, not {width!r}")
        self.width = width
        super().__init__({"tx": Out(width), "rx": In(width)})

    def __eq__(self, other):
        return type(other) is EdgeLink and other.width == self.width

    def __hash__(self):
        return hash((EdgeLink, self.width))


def join_edges(m: Module, a, b) -> None:
    """Connect two facing sides (e.g. ``upper.south`` and ``lower.north``) both ways.

    Both sides hold an unflipped :class:`EdgeLink` of the same width, so
    :func:`amaranth.lib.wiring.connect` (which joins members of equal names) does not apply.
    """
    if a.tx.shape() != b.tx.shape():
        raise ValueError(f"edge widths differ: {a.tx.shape().width} and {b.tx.shape().width}")
    m.d.comb += [b.rx.eq(a.tx), a.rx.eq(b.tx)]
