"""The register tree of the control bus and of the array's host word port.

The control registers its bus once (:class:`hdl.control.Control`), but one register cannot
drive every node and RAM of the array at speed: with one net per strobe across the chip, the
``bit`` strobe's route alone was 7.8 ns of the 9.8 ns critical path at 12x18 (nextpnr-ecp5).
So every cluster takes the bus through a :class:`BusStage` of its own, ``BUS_TREE_STAGES``
registers deep, and the border nodes' RAMs and the decision window through trees of their
own as deep (``hdl/border.py``, ``hdl/window.py``): the control's register then drives a few
flip-flops, and each cluster's copy drives only that cluster's nodes and RAM. Every unit sees the same strobes, ``BUS_TREE_STAGES`` cycles later (``BUS_LATENCY = 1 +
BUS_TREE_STAGES`` from the FSM, which the cycle model counts). The array's host word port
(address, write data, write strobe: the event engine's and the host's accesses) goes through
a tree of the same depth (:func:`fan_out`): at 48 clusters its write data was one net from
the owner multiplexer to every RAM, 13 ns of routing.

With ``BUS_TREE_STAGES > 1`` the copies form a tree over the clusters along a Hilbert curve
(:func:`cluster_order`, :func:`tree_parents`): each register of a level feeds at most ``g``
of the next, and the last level has one copy per cluster. The depth follows how far the
copies lie apart, not only how many there are (``HarmonicConfig.BUS_TREE_STAGES``,
:data:`hdl.params.BUS_TREE_REACH`); the OR trees that bring the clusters' flags and the
window's taps back read the same wiring upwards.

The copies are equal, and synthesis tools merge equal flip-flops (Yosys ``opt_merge``, XST's
equivalent register removal), which would rebuild the one chip-wide net. They carry
:data:`REPLICA_ATTRS`: XST keeps registers so marked, and the Yosys scripts of ``gen/`` put
``keep`` on the flip-flops behind such wires first (:data:`gen.timing.KEEP_REPLICAS`).
"""

from __future__ import annotations

from functools import reduce
from operator import or_

from amaranth.hdl import Module, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from hdl.links import ControlBus
from hdl.params import HarmonicConfig

__all__ = ["REPLICA_ATTRS", "COUNTER_INPUTS", "delayed", "tree_fanout", "tree_levels", "tree_parents",
           "check_grid", "cluster_order", "fan_out", "fan_in",
           "BusStage"]

#: Attribute of the registers that must not be merged with their equal copies. XST honours
#: it on a Verilog ``reg``; gen's Yosys scripts select the flip-flops it marks.
REPLICA_ATTRS = {"equivalent_register_removal": "no"}

#: Members of the bus that only the address counters read, and they sit at the control
#: (:func:`hdl.counters.attach_counters`): staged like the rest, but not marked, so a tool
#: may share or drop their copies.
COUNTER_INPUTS = ("base", "precision", "restart")


def delayed(m: Module, value, stages: int, *, name: str, replica: bool = False, init=None):
    """``value`` delayed by ``stages`` registers of ``m``'s sync domain.

    Parameters
    ----------
    m : Module
        Gets the registers.
    value : Value
        What to delay.
    stages : int
        Number of registers (0 returns ``value``).
    name : str
        Registers are named ``{name}_q{i}``.
    replica : bool
        Mark the registers with :data:`REPLICA_ATTRS` (copies that must stay copies).
    init : int, optional
        Value of the registers after reset (default: ``value``'s if it is a signal, else 0).

    Returns
    -------
    Value
        The last register (or ``value``).
    """
    if not isinstance(stages, int) or stages < 0:
        raise ValueError(f"stages must be a non-negative integer, not {stages!r}")
    for i in range(stages):
        # Reset like the control's own registers: a copy must not hand on, after the reset,
        # what it took before (an X in simulation, a write to an unknown address).
        reg = Signal.like(value, name=f"{name}_q{i}",
                          attrs=dict(REPLICA_ATTRS) if replica else {},
                          **({} if init is None else {"init": init}))
        m.d.sync += reg.eq(value)
        value = reg
    return value


def tree_fanout(leaves: int, stages: int) -> int:
    """Copies one register of a ``stages``-level tree over ``leaves`` copies feeds: the
    smallest ``g`` with ``g ** stages >= leaves`` (1 for ``stages = 0``)."""
    if not isinstance(leaves, int) or leaves < 1:
        raise ValueError(f"leaves must be a positive integer, not {leaves!r}")
    if not isinstance(stages, int) or stages < 0:
        raise ValueError(f"stages must be a non-negative integer, not {stages!r}")
    if stages == 0:
        return 1
    g = max(1, round(leaves ** (1 / stages)))
    while g ** stages < leaves:
        g += 1
    while g > 1 and (g - 1) ** stages >= leaves:
        g -= 1
    return g


def tree_levels(leaves: int, stages: int) -> list[int]:
    """Copies at each level of the tree, root's children first, ``leaves`` last. Copy ``q``
    of a level is fed by copy ``q // tree_fanout(leaves, stages)`` of the level before."""
    g = tree_fanout(leaves, stages)
    return [-(-leaves // g ** (stages - j)) for j in range(1, stages + 1)]


def tree_parents(leaves: int, stages: int) -> list[list[int]]:
    """The tree's wiring: for each level (root's children first), the copy of the level
    before that feeds each of its copies (the root is copy 0 of level 0)."""
    g = tree_fanout(leaves, stages)
    return [[q // g for q in range(count)] for count in tree_levels(leaves, stages)]


def check_grid(rows: int, cols: int) -> None:
    """Raise ``ValueError`` unless ``rows`` x ``cols`` is a grid of clusters (two positive
    integers): the one check of :func:`cluster_order` and ``hdl.array.read_groups``."""
    if not all(isinstance(v, int) and v >= 1 for v in (rows, cols)):
        raise ValueError(f"the cluster grid must be positive integers, not {rows!r} x {cols!r}")


def cluster_order(rows: int, cols: int) -> list[int]:
    """The clusters of a ``rows`` x ``cols`` grid along a Hilbert curve (over the smallest
    power-of-two square that holds the grid), as raster indices ``i * cols + j``.

    The trees over the clusters (the bus's and the host port's copies, the Early/Cvg OR
    trees, the window's OR groups) take their clusters in runs of this order, so that a run
    is a compact patch of the grid: in raster order a run of 11 of the 30x72 design's 10x12
    clusters was a whole row of the chip, every copy of a level a net across it. Runs of 11
    there span 8.1 rows plus columns on average (9 at most) where raster runs span 13.5.
    """
    check_grid(rows, cols)
    side = 1 << (max(rows, cols) - 1).bit_length()

    def distance(k):
        """Position of cluster k on the curve (the classic xy -> d conversion)."""
        y, x = divmod(k, cols)
        d, s = 0, side // 2
        while s:
            rx, ry = int(x & s > 0), int(y & s > 0)
            d += s * s * ((3 * rx) ^ ry)
            if not ry:
                if rx:
                    x, y = side - 1 - x, side - 1 - y
                x, y = y, x
            s //= 2
        return d

    return sorted(range(rows * cols), key=distance)


def fan_out(m: Module, value, leaves: int, *, name: str, stages: int,
            leaf=None, replica: bool = True) -> list:
    """``leaves`` copies of ``value``, each ``stages`` registers of ``m`` later, through a tree.

    Parameters
    ----------
    m : Module
        Gets the registers, named ``{name}_l{level}_{copy}``.
    value : Value
        What to copy.
    leaves : int
        Number of copies at the last level (e.g. one per cluster, :func:`cluster_order`).
    stages : int
        Depth of the tree (:func:`tree_levels`); 0 returns ``value`` for every leaf.
    leaf : callable, optional
        ``leaf(k, parent)``: what leaf ``k``'s register takes from its parent copy (default
        the parent itself), e.g. a write strobe decoded for one cluster. Its shape is the
        leaf register's.
    replica : bool
        Mark the registers with :data:`REPLICA_ATTRS` (copies that must stay copies).

    Returns
    -------
    list of Value
        Leaf ``k``'s copy at index ``k``.
    """
    if stages == 0:
        return [value if leaf is None else leaf(k, value) for k in range(leaves)]
    level = [value]
    for j, parents in enumerate(tree_parents(leaves, stages), start=1):
        regs = []
        for q, up in enumerate(parents):
            parent = level[up]
            src = leaf(q, parent) if (leaf is not None and j == stages) else parent
            reg = Signal.like(src, name=f"{name}_l{j}_{q}",
                              attrs=dict(REPLICA_ATTRS) if replica else {})
            m.d.sync += reg.eq(src)
            regs.append(reg)
        level = regs
    return level


def fan_in(m: Module, values, *, name: str, stages: int):
    """The OR of ``values`` through a tree of registers: :func:`fan_out`'s wiring read upwards.

    Parameters
    ----------
    m : Module
        Gets the registers, named ``{name}_{level}_{i}`` (level 1 next to the values).
    values : list of Value
        The leaves, in the tree's order (e.g. one per cluster, :func:`cluster_order`), all of
        one shape.
    stages : int
        Depth of the tree (:func:`tree_levels`): the root is ``stages`` registers after the
        values; 0 for one value, which is then returned as it is.

    Returns
    -------
    Value
        The root register: a register of a level ORs the copies it would feed in
        :func:`fan_out`, so that each OR takes values that lie together.
    """
    if stages == 0:
        if len(values) != 1:
            raise ValueError(f"{len(values)} values need a tree of at least one stage")
        return values[0]
    level = list(values)
    for j, parents in enumerate(reversed(tree_parents(len(level), stages)), start=1):
        regs = [Signal.like(level[0], name=f"{name}_{j}_{i}") for i in range(max(parents) + 1)]
        for i, reg in enumerate(regs):
            m.d.sync += reg.eq(reduce(or_, [v for v, up in zip(level, parents) if up == i]))
        level = regs
    return level[0]


class BusStage(wiring.Component):
    """One unit's copy of the control bus, ``config.BUS_TREE_STAGES`` cycles later.

    Parameters
    ----------
    config : HarmonicConfig
    stages : int, optional
        Registers of this copy (default ``config.BUS_TREE_STAGES``: a unit that takes the
        whole tree's delay in one chain; 1 for one level of the array's tree).

    Members
    -------
    i : In(ControlBus)
        The bus as the control (or the tree's level before) drives it.
    o : Out(ControlBus)
        The same bus, every member delayed by ``stages`` cycles; all but
        :data:`COUNTER_INPUTS` through registers marked :data:`REPLICA_ATTRS`.
    """

    def __init__(self, config: HarmonicConfig, *, stages: int | None = None):
        if not isinstance(config, HarmonicConfig):
            raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
        if stages is None:
            stages = config.BUS_TREE_STAGES
        if not isinstance(stages, int) or stages < 0:
            raise ValueError(f"stages must be a non-negative integer, not {stages!r}")
        self.config = config
        self.stages = stages
        super().__init__({"i": In(ControlBus(config)), "o": Out(ControlBus(config))})

    def elaborate(self, platform):
        m = Module()
        bus = ControlBus(self.config)
        for (path, _, src), (_, _, dst) in zip(bus.flatten(self.i), bus.flatten(self.o)):
            name = "_".join(str(p) for p in path)
            m.d.comb += dst.eq(delayed(m, src, self.stages, name=name,
                                       replica=path[0] not in COUNTER_INPUTS))
        return m
