"""The one configuration object of the design.

Every unit of ``hdl/``, the golden model of ``sim/`` and the generators of ``gen/`` read their
parameters from a :class:`HarmonicConfig`; nothing else decides an array size, a precision,
a memory layout or a cycle count.

Memory layout (see ``docs/architecture.md``)
-------------------------------------------
Block ``b`` of the environment owns the words ``b * (pmax + 1) .. b * (pmax + 1) + pmax`` of
every cluster RAM. Bit ``a`` (``0 <= a < pmax``) of a node's *stored word* ``W`` sits at word
``base + a``; the constant flag sits at word ``base + pmax``. Values are stored MSB-aligned: a
value ``v`` at precision ``p`` is ``W = v << (pmax - p)``, so raising the precision needs no
data movement. A constant node's value is its *Sat* bit repeated, and its Sat bit is the top
value bit (word ``base + pmax - 1``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = [
    "HarmonicConfig",
    "RAM_DEPTH",
    "RAM_WIDTH",
    "MIN_PRECISION",
    "DEFAULT_LEVELS",
    "CLOCK_MHZ",
    "EVENT_LATENCY",
    "EVENT_INPUT_STAGES",
    "EVENT_CYCLE_READ",
    "FLAG_OR_FANIN",
    "HOST_PORT_LATENCY",
    "ARRAY_READ_STAGES",
    "BUS_TREE_FANOUT",
    "BUS_TREE_REACH",
    "WINDOW_TREE_MIN_STAGES",
    "EVENT_CYCLE_DELAY",
    "arithmetic_schedule",
]

#: Depth of one block RAM (Virtex-4 RAMB16 as 1024 x 18).
RAM_DEPTH = 1024
#: Width of one block RAM word: one bit per node of a cluster.
RAM_WIDTH = 18
#: Smallest precision the bit-serial pipeline handles (the next iteration reads bit 0 while
#: the last bits of the current one are still being written; it reads each bit ``p - 4``
#: cycles after its write with the nodes' send and write registers: ``READ_LATENCY``,
#: ``WRITE_STAGES``). 4 before the send register.
MIN_PRECISION = 5
#: Number of levels T of the default arithmetic precision schedule (paper, 3.2.3).
DEFAULT_LEVELS = 8
#: Bits the decision module keeps of each neighbour difference after normalisation.
DECISION_BITS = 15
#: Fractional bits of the robot's fixed-point (x, y) cell coordinates.
POSITION_FRACTION = 8
#: Target clock of the design in MHz (paper: 150 MHz on the XC4VLX160-12); the UCF PERIOD
#: constraint of ``gen/ise.py`` and the fmax target of ``gen/timing.py`` come from it.
CLOCK_MHZ = 150
#: Fan-in of one stage of the pipelined Early (changed) and Cvg (stuck) OR trees of the array
#: (``hdl/array.py``): at most three LUT4 levels between two registers.
FLAG_OR_FANIN = 16
#: Register stages between the host's ``EVENT`` write and the control's event FIFO
#: (``hdl/top.py``): the host's (x, y) registered, the position module's (block, local x,
#: local y) registered, then (block, cluster, bit, flag address) registered.
EVENT_INPUT_STAGES = 3
#: An event accepted by the host interface when the cycle counter reads c (its first
#: register stage, ``EVENT_CYCLE``) is seen by the control from cycle c + EVENT_LATENCY on:
#: the later stages, then the event FIFO.
EVENT_LATENCY = EVENT_INPUT_STAGES
#: An ``EVENT`` or ``ROBOT_OBSTACLE`` write in bus cycle w is in ``EVENT_CYCLE`` and in
#: ``STATUS[6]`` (dropped) for the reads issued from cycle w + EVENT_CYCLE_READ on (the
#: host interface latches them when the last input stage pushes the event, or drops it).
EVENT_CYCLE_READ = EVENT_INPUT_STAGES + 1
#: An ``EVENT`` or ``ROBOT_OBSTACLE`` write in bus cycle w gets the counter of cycle
#: w + EVENT_CYCLE_DELAY as its ``EVENT_CYCLE`` (the cycle of its first input stage).
EVENT_CYCLE_DELAY = 1
#: Cycles from an address on a cluster's port B (``hdl/links.py``, ``HostWordLink``) to its
#: word: the RAM's address register, then a register on the port's output, so that the
#: RAM's clock-to-out (5.8 ns on the ECP5) does not start the path through the array's read
#: multiplexer (the register can be the RAM's own output register).
HOST_PORT_LATENCY = 2
#: Register stages of the array's read multiplexer over the clusters' port B registers
#: (``hdl/array.py``): a first level over groups of clusters, registered, then a level over
#: the groups. The route from every RAM to one multiplexer was the critical path once the
#: RAMs' output registers were packed (9.9 ns, 8 ns of it routing). The multiplexer is built
#: for exactly 1.
ARRAY_READ_STAGES = 1
#: Copies one register of the trees over the clusters (``hdl/bus_tree.py``) feeds at most:
#: the trees have at least the fewest levels that keep every level's fan-out within it (one
#: up to 16 clusters, two up to 256, ...).
BUS_TREE_FANOUT = 16
#: Clusters of the cluster grid's half-perimeter one level of a tree over the clusters may
#: span: the trees have at least ``ceil((rows + cols) / BUS_TREE_REACH)`` levels for a grid of
#: rows x cols clusters (``HarmonicConfig.BUS_TREE_STAGES``). The depth the chip asks for
#: goes with how far a copy's net runs, not with how many copies there are (nextpnr-ecp5,
#: LFE5U-85F, 150 MHz): one level over 4x3 clusters (12x18 nodes) met timing; at 8x6
#: (24x36) one level was a chip-wide net (14-16 ns of routing) and two were off the critical
#: path; at 10x12 (30x72) two levels gave 70.6 MHz, with 9.1-12.3 ns on one net from the
#: port tree's root to a first-level copy up to 94 tiles away; three levels of every tree
#: over the clusters took them all off the critical paths (93.5 to 111.7 MHz, the paths then
#: inside a cluster, the decision and a read group), but left roots' first hops of 60 tiles
#: and more (the host port's, the window's selects); 7 clusters a level gives 30x72 four
#: levels (118.2 / 114.4 / 115.4 MHz on seeds 1-3 against 93.5 / 98.5 / 105.1 at three;
#: ``docs/architecture.md``) and keeps one level at 4x3, two at 8x6 and five at 22x12.
BUS_TREE_REACH = 7
#: Levels the decision window's trees (its selects' copies, its OR over the taps,
#: ``hdl/window.py``) keep at least, however small the array: two, a row of clusters' copy
#: and a cluster's, and two levels of OR, as at every size before the trees followed
#: :data:`BUS_TREE_REACH`.
WINDOW_TREE_MIN_STAGES = 2


def _levels(leaves: int, fanout: int) -> int:
    """The fewest levels of a tree with fan-out ``fanout`` over ``leaves`` leaves."""
    levels = 0
    while fanout ** levels < leaves:
        levels += 1
    return levels


def arithmetic_schedule(pmax: int, levels: int = DEFAULT_LEVELS,
                        minimum: int = MIN_PRECISION) -> tuple[int, ...]:
    """The paper's arithmetic schedule ``p_i = i * pmax / T``, rounded up.

    Parameters
    ----------
    pmax : int
        Final precision in bits.
    levels : int
        Number of levels ``T``.
    minimum : int
        Precisions below this are raised to it; duplicate levels are dropped.

    Returns
    -------
    tuple of int
        Strictly increasing precisions ending at ``pmax``.
    """
    if pmax < minimum:
        raise ValueError(f"pmax {pmax} is below the minimum precision {minimum}")
    if levels < 1:
        raise ValueError(f"levels must be at least 1, not {levels}")
    out: list[int] = []
    for i in range(1, levels + 1):
        p = max(minimum, math.ceil(i * pmax / levels))
        if not out or p > out[-1]:
            out.append(p)
    return tuple(out)


def _shape(value, what: str) -> tuple[int, int]:
    try:
        rows, cols = (int(v) for v in value)
    except (TypeError, ValueError):
        raise TypeError(f"{what} must be a (rows, cols) pair of integers, not {value!r}") from None
    if rows < 1 or cols < 1:
        raise ValueError(f"{what} must be positive, not {rows}x{cols}")
    return rows, cols


@dataclass(frozen=True)
class HarmonicConfig:
    """Parameters of one harmonic-control design.

    Parameters
    ----------
    array : (int, int)
        Rows and columns of node modules in the physical array; this is the block shape.
    cluster : (int, int)
        Rows and columns of the nodes that share one block RAM (at most 18 nodes).
    blocks : (int, int)
        Rows and columns of blocks the environment is split into.
    pmax : int
        Largest precision in bits; every block takes ``pmax + 1`` words of each RAM.
    schedule : tuple of int, optional
        Increasing precisions of the run; default :func:`arithmetic_schedule` of ``pmax``
        from :attr:`lowest_precision`.
    iters : int
        Iterations ``I`` per block visit at most (fewer when the block is stable).
    hardware : bool
        Check that the configuration fits the block RAMs. ``False`` allows golden-model
        studies beyond the hardware (e.g. 4096-bit precision).
    """

    array: tuple[int, int] = (66, 72)
    cluster: tuple[int, int] = (3, 6)
    blocks: tuple[int, int] = (2, 2)
    pmax: int = 255
    schedule: tuple[int, ...] = field(default=None)  # type: ignore[assignment]
    iters: int = 6
    hardware: bool = True

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "array", _shape(self.array, "array"))
        set_(self, "cluster", _shape(self.cluster, "cluster"))
        set_(self, "blocks", _shape(self.blocks, "blocks"))
        if not isinstance(self.pmax, int) or isinstance(self.pmax, bool):
            raise TypeError(f"pmax must be an integer, not {self.pmax!r}")
        if not isinstance(self.iters, int) or self.iters < 1:
            raise ValueError(f"iters must be a positive integer, not {self.iters!r}")
        if self.pmax < MIN_PRECISION:
            raise ValueError(f"pmax {self.pmax} is below the minimum precision {MIN_PRECISION}")
        (ar, ac), (cr, cc) = self.array, self.cluster
        if ar % cr or ac % cc:
            raise ValueError(f"array {ar}x{ac} is not a multiple of the cluster {cr}x{cc}")
        if self.pmax < self.lowest_precision:
            raise ValueError(f"pmax {self.pmax} is below the lowest precision "
                             f"{self.lowest_precision} of this array (its pipeline decides in "
                             f"cycle {self.decide_cycle} of a pass)")
        if self.schedule is None:
            set_(self, "schedule", arithmetic_schedule(self.pmax, minimum=self.lowest_precision))
        else:
            set_(self, "schedule", tuple(int(p) for p in self.schedule))
        sched = self.schedule
        if not sched:
            raise ValueError("schedule is empty")
        if any(b <= a for a, b in zip(sched, sched[1:])):
            raise ValueError(f"schedule {','.join(map(str, sched))} is not strictly increasing")
        if sched[0] < MIN_PRECISION:
            raise ValueError(f"schedule starts at {sched[0]} bits, below the minimum "
                             f"precision {MIN_PRECISION}")
        if sched[-1] > self.pmax:
            raise ValueError(f"schedule reaches {sched[-1]} bits, above pmax {self.pmax}")
        if self.hardware:
            if cr * cc > RAM_WIDTH:
                raise ValueError(f"cluster {cr}x{cc} has {cr * cc} nodes, more than the "
                                 f"{RAM_WIDTH} bits of a block RAM word")
            if self.n_blocks * self.words_per_block > RAM_DEPTH:
                raise ValueError(
                    f"blocks*(pmax+1) = {self.n_blocks}*{self.words_per_block} = "
                    f"{self.n_blocks * self.words_per_block} > {RAM_DEPTH} words of a block RAM")
            if sched[0] < self.lowest_precision:
                # A shorter pass would end before the decision cycle: the visit never ends.
                raise ValueError(
                    f"schedule starts at {sched[0]} bits, but the array's pipeline decides in "
                    f"cycle {self.decide_cycle} of a pass (p + 2 cycles): start at "
                    f"{self.lowest_precision} bits or more")

    # -- shapes ---------------------------------------------------------------------------
    @property
    def rows(self) -> int:
        """Rows of nodes in the array (block height)."""
        return self.array[0]

    @property
    def cols(self) -> int:
        """Columns of nodes in the array (block width)."""
        return self.array[1]

    @property
    def cluster_grid(self) -> tuple[int, int]:
        """Rows and columns of clusters in the array."""
        return self.array[0] // self.cluster[0], self.array[1] // self.cluster[1]

    @property
    def n_clusters(self) -> int:
        return self.cluster_grid[0] * self.cluster_grid[1]

    @property
    def cluster_nodes(self) -> int:
        """Nodes per cluster, i.e. used bits of each RAM word."""
        return self.cluster[0] * self.cluster[1]

    @property
    def n_blocks(self) -> int:
        return self.blocks[0] * self.blocks[1]

    @property
    def env_shape(self) -> tuple[int, int]:
        """Rows and columns of the whole environment (blocks times array)."""
        return self.blocks[0] * self.array[0], self.blocks[1] * self.array[1]

    @property
    def border_nodes(self) -> int:
        """Border node modules around the array: ``2 * (rows + cols)``."""
        return 2 * (self.rows + self.cols)

    # -- memory layout --------------------------------------------------------------------
    @property
    def words_per_block(self) -> int:
        return self.pmax + 1

    def block_base(self, block: int) -> int:
        """First RAM word of ``block``."""
        if not 0 <= block < self.n_blocks:
            raise ValueError(f"block {block} out of range 0..{self.n_blocks - 1}")
        return block * self.words_per_block

    def value_address(self, precision: int, bit: int) -> int:
        """Offset in a block of bit ``bit`` (LSB = 0) of a value at ``precision``."""
        return self.pmax - precision + bit

    @property
    def flag_address(self) -> int:
        """Offset in a block of the constant-flag word."""
        return self.pmax

    @property
    def sat_address(self) -> int:
        """Offset in a block of the word that holds a constant node's Sat bit."""
        return self.pmax - 1

    @property
    def address_width(self) -> int:
        return (RAM_DEPTH - 1).bit_length()

    @property
    def precision_width(self) -> int:
        return self.pmax.bit_length()

    # -- cycle model ----------------------------------------------------------------------
    # The control unit of hdl/ spends exactly these cycles; the golden model adds them up.
    def iteration_cycles(self, precision: int) -> int:
        """Cycles of one iteration: p + 2 (serial sum, divide by 4 = write 2 cycles late)."""
        return precision + 2

    #: Cycles to enter a block (E0 .. E4): the Sat word's and the flag word's addresses on
    #: port B (E0, E1), each word loaded into the nodes HOST_PORT_LATENCY cycles later from
    #: the register behind the RAM (E2, E3; the same register as the host's reads: no path
    #: from the RAM's output into the nodes, and the register can be the RAM's own output
    #: register), then the nodes' send registers take bit 0 (E4) from the loaded flags. The
    #: first read address leaves meanwhile (READ_LATENCY before the pass).
    BLOCK_ENTER_CYCLES = 3 + HOST_PORT_LATENCY
    #: Cycles from a read address on the control bus to the nodes sending that word's bits:
    #: the RAM's registered address, a register on its output (the RAM's clock-to-out would
    #: otherwise start the node's longest path; a vendor tool packs it into the RAM), then
    #: the node's send register (``hdl/node.py``: the path into the neighbours' adders starts
    #: at a flip-flop). The read counter restarts this many cycles before a pass's cycle 0
    #: and the ``bit`` strobe leads by a cycle, so this costs no cycle (``hdl/counters.py``);
    #: the next iteration reads a bit ``p - 4`` cycles after its write (``MIN_PRECISION``).
    READ_LATENCY = 3
    #: Register stages between the nodes' sum bits and the RAMs' write ports (cluster and
    #: border): each cluster registers its write data with the write strobe and address, so
    #: no path runs from a node through the neighbour's adder in the next cluster into that
    #: cluster's RAM in one cycle. A bit is written a cycle later; the next iteration reads it
    #: ``p - 4`` cycles after that (``p >= MIN_PRECISION = 5``, with ``READ_LATENCY``). The
    #: clear pass is one cycle longer (its last write would meet the next block's entry read
    #: on port B), and the
    #: control drops the write of a cut pass's decision cycle (a stable block's write, which
    #: changes nothing) for the same reason, so visits cost nothing. 0 or 1.
    WRITE_STAGES = 1
    @property
    def BUS_TREE_STAGES(self) -> int:
        """Register stages of the trees over the clusters (``hdl/bus_tree.py``): the control
        bus and the array's host word port (address, write data, write strobe) reach every
        cluster, the border nodes' RAMs and the decision window through copies of their own,
        this many registers after the control's, so no net runs from one register to every
        node or RAM; the Early/Cvg OR trees have as many levels above the clusters' registers
        and the window's trees at least as many. The fewest levels whose fan-out is at most
        :data:`BUS_TREE_FANOUT`, and at least ``ceil((rows + cols) / BUS_TREE_REACH)`` for
        the rows x cols cluster grid: 1 at 4x3 clusters, 2 at 8x6, 4 at 10x12, 5 at the
        paper's 22x12."""
        reach = -(-sum(self.cluster_grid) // BUS_TREE_REACH)
        return max(1, _levels(self.n_clusters, BUS_TREE_FANOUT), reach)

    @property
    def WINDOW_TREE_STAGES(self) -> int:
        """Levels of the decision window's trees (``hdl/window.py``): the copies of its
        selects, from the decoded robot position to one copy per cluster's tap, and the OR
        over the taps. As many as the bus's tree, at least :data:`WINDOW_TREE_MIN_STAGES`."""
        return max(WINDOW_TREE_MIN_STAGES, self.BUS_TREE_STAGES)

    @property
    def SELECT_LATENCY(self) -> int:
        """Register stages between the robot's ``x``, ``y`` and the selects of the decision
        window's stage 1 (``hdl/window.py``): the decoded selects, then the select tree's
        :attr:`WINDOW_TREE_STAGES` levels (its leaf, a cluster's copy, decodes the cluster's
        band match)."""
        return 1 + self.WINDOW_TREE_STAGES

    @property
    def POSITION_LATENCY(self) -> int:
        """A ``ROBOT_X``/``ROBOT_Y`` write in bus cycle c reaches the decision window's
        selects and the top's robot-block compare in cycle c + POSITION_LATENCY
        (``hdl/top.py``): the host's register, the register after the position module, then
        the window's :attr:`SELECT_LATENCY` (the compare is delayed as much). A pass whose
        first bit the nodes send in cycle D uses it if c + POSITION_LATENCY <= D."""
        return 2 + self.SELECT_LATENCY

    @property
    def WINDOW_LATENCY(self) -> int:
        """Register stages between the nodes' bits and the decision window's outputs
        (``hdl/window.py``): the taps' two stages, the OR tree's
        :attr:`WINDOW_TREE_STAGES` levels, then the five streams once more, by the
        decision."""
        return 3 + self.WINDOW_TREE_STAGES

    @property
    def BUS_LATENCY(self) -> int:
        """Register stages between the control's FSM and the nodes and RAMs: the control's
        own register, then the tree's. The datapath runs this many cycles behind the FSM, its
        flags come back as much later, and the event engine's RAM port is staged as much (it
        meets the passes at the same RAMs, in the order the control issues them)."""
        return 1 + self.BUS_TREE_STAGES

    @property
    def ARRAY_PORT_LATENCY(self) -> int:
        """Cycles from an address on the array's host word port (``hdl/links.py``,
        ``ArrayHostLink``) to its word: the port's tree (``BUS_TREE_STAGES``; a write lands
        as late), the cluster's port (:data:`HOST_PORT_LATENCY`), then the read
        multiplexer's stages (:data:`ARRAY_READ_STAGES`). The event engine and the host read
        through it."""
        return self.BUS_TREE_STAGES + HOST_PORT_LATENCY + ARRAY_READ_STAGES

    @property
    def HOST_READ_LATENCY(self) -> int:
        """Cycles from a host bus read to its answer (``hdl/host.py``), every register and
        RAM word alike: the array port's latency (a register's value is staged as often),
        then the output stage."""
        return self.ARRAY_PORT_LATENCY + 1

    @property
    def flag_latency(self) -> int:
        """Register stages of the array's Early and Cvg OR trees (``hdl/array.py``): one
        register per cluster, then the levels of an OR tree over them
        (:attr:`flag_tree_stages`)."""
        return 1 + self.flag_tree_stages

    @property
    def flag_tree_stages(self) -> int:
        """Levels of the Early and Cvg OR trees above the clusters' registers: the fewest
        whose fan-in is at most :data:`FLAG_OR_FANIN` (at most three LUT4 levels between two
        registers), and as many as the bus's tree (:attr:`BUS_TREE_STAGES`), whose reach
        holds for them too (a group's clusters lie together along the trees' Hilbert curve;
        its register lies by them). None for one cluster."""
        if self.n_clusters == 1:
            return 0
        return max(_levels(self.n_clusters, FLAG_OR_FANIN), self.BUS_TREE_STAGES)

    @property
    def decide_cycle(self) -> int:
        """Cycle of a pass in which the control decides on the iteration before it (early
        stop, or I iterations done): the nodes' changed flags of that iteration are complete
        in its cycle 0 and reach the control through the OR tree ``flag_latency`` cycles
        later, the bus's register stages (``BUS_LATENCY``) included. Every pass must be
        longer: ``p + 1 > decide_cycle`` for the schedule's lowest precision (checked; a
        pass that ended at or before it would count a cut pass as an iteration, or never
        end the visit)."""
        return self.BUS_LATENCY + self.flag_latency

    @property
    def lowest_precision(self) -> int:
        """The lowest precision of a schedule: :data:`MIN_PRECISION`, and, for the hardware,
        :attr:`decide_cycle` (a pass of ``p + 2`` cycles must run past its decision cycle;
        the default schedule starts there)."""
        return max(MIN_PRECISION, self.decide_cycle) if self.hardware else MIN_PRECISION

    @property
    def block_decide_cycles(self) -> int:
        """Cycles after a visit's last iteration, up to its decision (:attr:`decide_cycle`,
        the decision cycle included). The next iteration runs meanwhile (it is only cut short
        when the visit ends), so only a visit's last iteration pays for the pipeline."""
        return 1 + self.decide_cycle
    #: Cycles at the end of a sweep (converged? stuck? next level?): the last visit's stuck
    #: flags reach the control's register in the first, the second decides (``hdl/control.py``).
    SWEEP_END_CYCLES = 2
    #: Cycles to change precision level.
    LEVEL_CYCLES = 1
    #: Cycles to move one incoming event to a held-event FIFO.
    HOLD_CYCLES = 1

    def visit_cycles(self, precision: int, iterations: int) -> int:
        """Cycles of one block visit of ``iterations`` iterations."""
        return (self.BLOCK_ENTER_CYCLES + iterations * self.iteration_cycles(precision)
                + self.block_decide_cycles)

    def clear_cycles(self) -> int:
        """Cycles of the clear pass: every block is entered and all its value words written
        (free nodes 0, constants Sat); the border slots are zeroed in the same pass. The pass
        runs ``WRITE_STAGES`` cycles past its last write strobe."""
        return self.n_blocks * (self.BLOCK_ENTER_CYCLES + self.pmax + 2 + self.WRITE_STAGES)

    def event_cycles(self) -> int:
        """Cycles to apply one goal/obstacle event: take it, read the node's flag and Sat
        words, then read-modify-write its ``pmax + 1`` words, two cycles each. A word read is
        back ``3 + r`` cycles after the engine sets its address (``r = BUS_LATENCY -
        BUS_TREE_STAGES + ARRAY_PORT_LATENCY - 1``: the engine's port register like the
        control's, then the array port with its tree) and written at the next odd cycle; the
        last write reaches the RAM ``1 + BUS_LATENCY`` cycles after it is set
        (``hdl/events.py``)."""
        d = self.BUS_LATENCY
        r = d - self.BUS_TREE_STAGES + self.ARRAY_PORT_LATENCY - 1
        return 5 + d + 2 * (-(-r // 2)) + 2 * self.words_per_block

    # -- reporting ------------------------------------------------------------------------
    def as_dict(self) -> dict:
        """JSON-serialisable view, as written to ``report.json`` and ``summary.json``."""
        return {
            "array": list(self.array),
            "cluster": list(self.cluster),
            "blocks": list(self.blocks),
            "pmax": self.pmax,
            "schedule": list(self.schedule),
            "iters": self.iters,
            "cluster_grid": list(self.cluster_grid),
            "clusters": self.n_clusters,
            "border_nodes": self.border_nodes,
            "environment": list(self.env_shape),
            "nodes": self.env_shape[0] * self.env_shape[1],
            "words_per_block": self.words_per_block,
        }

    def describe(self) -> str:
        return (f"array {self.rows}x{self.cols} ({self.cluster_grid[0]}x{self.cluster_grid[1]} "
                f"clusters of {self.cluster[0]}x{self.cluster[1]}), blocks "
                f"{self.blocks[0]}x{self.blocks[1]}, pmax {self.pmax}, schedule "
                f"{','.join(map(str, self.schedule))}, I={self.iters}")
