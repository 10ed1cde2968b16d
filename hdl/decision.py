"""Decision module: direction of steepest ascent at the robot's node, bit-serially.

Semantics: section "Decision" of ``docs/architecture.md``; golden model
:func:`sim.golden.decision.decide`. The module listens to the robot node's serial streams during an
update pass (own bit ``h`` and the four neighbour bits, LSB first, one bit of each per cycle)
and stores no full copy of any value.

How it works
------------
Stream (``p`` cycles, ``k = 0 .. p-1``)
    Four LSB-first serial subtractors compute ``dX = vX - v`` (1 borrow flip-flop each).
    Each difference bit enters a ``bits``-wide window: during the first ``bits`` cycles the
    window fills from the bottom (it holds ``d mod 2^(k+1)``), afterwards it shifts down (it
    holds bits ``k-bits+1 .. k``). The normalised value ``d' = d >> max(0, L - bits)`` is the
    window of every difference at cycle ``max(L - 1, bits - 1)``, ``L`` the bit length of the
    largest positive difference. Which difference that is, is known only at the end (the
    signs come with the last borrow), so every difference ``X`` keeps a snapshot ``S_X`` of
    all four windows, taken at every cycle ``k < bits`` and at every later cycle in which
    ``dX`` has a 1 bit; a 12-bit relation ``later[X][Y]`` (snapshot ``S_X`` is at least as
    recent as ``S_Y``) tells which snapshot is the latest. A snapshot is written a cycle
    after it is taken, from the windows' registers and a register of its enable. Storage:
    ``4 * bits`` window bits and ``16 * bits`` snapshot bits, independent of ``p`` (the
    paper's module grows as 3p).
Stage 1 (cycle ``p``)
    ``dX`` is positive when its final borrow is 0 and some bit was 1. The winning snapshot
    is the latest one among the positive differences (registered, one flag per snapshot).
Stage 2 (cycle ``p + 1``)
    The winner's windows, masked to 0 where the difference is not positive, are the four
    ``d'`` (registered).
Stage 3 (cycle ``p + 2``)
    The largest ``m = a'^2 + b'^2`` is always ``max(E', W')^2 + max(N', S')^2``, reached by
    the triangle that pairs the larger horizontal and the larger vertical difference, so two
    comparators replace the four squares and their comparisons, ties included. The three
    comparisons ``E' >= W'``, ``E' > W'``, ``N' >= S'`` and the negations ``-W'``, ``-N'``
    are registered.
Stage 4 (cycle ``p + 3``)
    ``triangle = N' >= S' ? (E' >= W' ? 0 : 1) : (E' > W' ? 3 : 2)``; ``dx`` is ``E'`` or
    ``-W'``, ``dy`` is ``-N'`` or ``S'`` (registered, with ``done``; ``E'``, ``S'`` and
    "some difference positive" straight from stage 2's registers, which hold until then).

Latency: ``done`` is high in cycle ``start + p + 4`` (:data:`DECISION_LATENCY` = 5 cycles
after the cycle carrying the last bit), i.e. in the third cycle of the next ``p + 2``-cycle
iteration. A new stream may start ``p + 2`` cycles after the last one started (the array's
iteration), not sooner: stage 2 reads the snapshots in cycle ``p + 1``.
"""

from __future__ import annotations

from amaranth.hdl import Cat, Const, Module, Mux, Signal, signed
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from .bus_tree import REPLICA_ATTRS
from .params import DECISION_BITS, HarmonicConfig

__all__ = ["Decision", "DECISION_LATENCY"]

#: Cycles from the cycle carrying the last bit (``p - 1``) to the cycle in which ``done`` is
#: high: ``done`` is high in cycle ``start + p + 4``.
DECISION_LATENCY = 5

#: Neighbours in the order of the triangles (E,N), (N,W), (W,S), (S,E).
_NEIGHBOURS = "ENWS"


class Decision(wiring.Component):
    """Direction of steepest ascent from the serial streams of a node and its neighbours.

    Parameters
    ----------
    config : HarmonicConfig
        Gives ``pmax`` (longest stream) and the width of the ``precision`` port.
    bits : int
        Bits kept of each difference after normalisation (``DECISION_BITS``).

    Members
    -------
    arm : In(1)
        High in the cycle before the one that carries bit 0 of the streams (the *start*);
        ``precision`` is sampled in this cycle, ``start_fresh`` in the start's. A start while a
        stream is running restarts the module. The module registers ``arm`` into a copy of
        the start for the bit counter and one for each neighbour's stage (``start`` selects
        in every serial stage: one register driving all was a critical path, 8.4 ns with
        7.4 ns of routing at 12x18).
    precision : In(config.precision_width)
        Bits ``p`` per stream, ``1 .. pmax`` (0 behaves as 1), sampled with ``arm``: the
        start's count works on registers (``p <= 1``, ``p == 2``, ``p - 2``), not on the
        port (the control's precision register -> one net across the chip -> ``p <= 1`` ->
        ``busy`` was the critical path of the 24x36 array, 9.8 ns with a 4.6 ns net).
    h, e, n, w, s : In(1)
        Bit ``k`` of the node's own value and of its east, north, west and south neighbours
        in cycle ``start + k`` (the start is the cycle after ``arm``), LSB first.
    valid : Out(1)
        Some difference is positive (the node is not a local maximum).
    triangle : Out(2)
        Winning triangle: 0 (E,N), 1 (N,W), 2 (W,S), 3 (S,E); 0 when not valid.
    dx, dy : Out(signed(bits + 1))
        Direction ``a' * u_a + b' * u_b`` (y grows downwards); each component is one
        normalised difference ``< 2^bits`` or its negation, so ``bits + 1`` signed bits hold
        it. ``(0, 0)`` when not valid.
    done : Out(1)
        High for one cycle, ``DECISION_LATENCY`` cycles after the last bit, when ``valid``,
        ``triangle``, ``dx``, ``dy`` and ``fresh`` are new; they hold until the next ``done``.
    start_fresh : In(1)
        With ``start``: no robot position write came since the pass that carries the streams
        began (the top delays the flag with the streams).
    moved : In(1)
        The robot's position is written in this cycle: the decision in flight and the last
        one no longer belong to where the robot is.
    fresh : Out(1)
        The last decision comes from a pass that began after the last position write (the
        host's freshness rule, ``sim/planning/robot.py``); cleared by ``moved``.
    """

    def __init__(self, config: HarmonicConfig, *, bits: int = DECISION_BITS):
        if not isinstance(config, HarmonicConfig):
            raise TypeError(f"config must be a HarmonicConfig, not {config!r}")
        if not isinstance(bits, int) or isinstance(bits, bool):
            raise TypeError(f"bits must be an integer, not {bits!r}")
        if bits < 1:
            raise ValueError(f"bits must be at least 1, not {bits}")
        self.config = config
        self.bits = bits
        super().__init__({
            "arm":       In(1),
            "precision": In(config.precision_width),
            "h":         In(1),
            "e":         In(1),
            "n":         In(1),
            "w":         In(1),
            "s":         In(1),
            "valid":     Out(1),
            "triangle":  Out(2),
            "dx":        Out(signed(bits + 1)),
            "dy":        Out(signed(bits + 1)),
            "done":      Out(1),
            "start_fresh": In(1),
            "moved":     In(1),
            "fresh":     Out(1),
        })

    def elaborate(self, platform):
        m = Module()
        bits = self.bits
        stream = {"E": self.e, "N": self.n, "W": self.w, "S": self.s}

        # -- bit counter ------------------------------------------------------------------
        # The start carries bit 0, so cycle 0 works on the inputs directly (k = 0, no borrow,
        # empty windows) instead of on registers cleared one cycle earlier. The count is kept
        # as what the streams need of it, each a register: the bits still to come after this
        # one (`rem` = p - 1 - k), "the next cycle is the last" (`rem == 1`, a cycle ahead),
        # "the windows fill up" (k < bits) and k's position in the window, one-hot. A
        # comparison or an adder of a counter in front of `busy`, the windows and the
        # snapshot enables were the critical paths (7.3 ns).
        # The start and `busy` as copies, and what they select: one for the counter, one for
        # each neighbour's stage (equal copies, kept apart in synthesis: hdl.bus_tree).
        start = {key: Signal(name=f"start_{key}", attrs=dict(REPLICA_ATTRS))
                 for key in ("count", *_NEIGHBOURS)}
        m.d.sync += [copy.eq(self.arm) for copy in start.values()]
        busy = {key: Signal(name=f"busy_{key}", attrs=dict(REPLICA_ATTRS))
                for key in ("count", *_NEIGHBOURS)}
        pw = self.config.precision_width
        rem_reg = Signal(pw)
        fill_reg = Signal()
        at_reg = Signal(bits)
        active = {key: Signal(name=f"active_{key}") for key in start}
        # k < bits: windows fill up, every snapshot is taken
        filling = {key: Signal(name=f"filling_{key}") for key in start}
        # one-hot: bit k of the window, while filling
        at = {key: Signal(bits, name=f"at_{key}") for key in start}
        last = Signal()
        next_is_last = Signal()
        go = start["count"]
        for key in start:
            m.d.comb += [active[key].eq(start[key] | busy[key]),
                         filling[key].eq(Mux(start[key], 1, fill_reg)),
                         at[key].eq(Mux(start[key], 1, at_reg))]
        # What the start's cycle needs of the precision, registered with `arm`.
        p_single, p_double, p_rem = Signal(), Signal(), Signal(pw)
        with m.If(self.arm):
            m.d.sync += [p_single.eq(self.precision <= 1), p_double.eq(self.precision == 2),
                         p_rem.eq(self.precision - 2)]
        m.d.comb += last.eq(active["count"] & Mux(go, p_single, next_is_last))
        # `rem - 1` and `rem == 1` by the start's two cases, so that no subtraction of the
        # precision lies in front of another (a critical path at 6.8 ns).
        with m.If(active["count"]):
            m.d.sync += [copy.eq(~last) for copy in busy.values()]
            m.d.sync += [rem_reg.eq(Mux(go, p_rem, rem_reg - 1)),
                         next_is_last.eq(Mux(go, p_double, rem_reg == 1)),
                         fill_reg.eq(filling["count"] & ~at["count"][bits - 1]),
                         at_reg.eq(at["count"] << 1)]

        # -- serial subtractors, windows, snapshots -------------------------------------------
        borrow = {X: Signal(name=f"borrow_{X}") for X in _NEIGHBOURS}
        nonzero = {X: Signal(name=f"nonzero_{X}") for X in _NEIGHBOURS}
        positive = {X: Signal(name=f"positive_{X}") for X in _NEIGHBOURS}  # ~borrow & nonzero
        window = {X: Signal(bits, name=f"window_{X}") for X in _NEIGHBOURS}
        window_next = {X: Signal(bits, name=f"window_next_{X}") for X in _NEIGHBOURS}
        diff = {X: Signal(name=f"diff_{X}") for X in _NEIGHBOURS}
        snap = {X: Signal(name=f"snap_{X}") for X in _NEIGHBOURS}
        # snapshot[X][Y]: window of dY when snapshot S_X was last taken.
        snapshot = {X: {Y: Signal(bits, name=f"snapshot_{X}_{Y}") for Y in _NEIGHBOURS}
                    for X in _NEIGHBOURS}
        later = {(X, Y): Signal(name=f"later_{X}_{Y}")
                 for X in _NEIGHBOURS for Y in _NEIGHBOURS if X != Y}

        h = self.h
        for X in _NEIGHBOURS:
            x = stream[X]
            b_in = Mux(start[X], 0, borrow[X])
            w_in = Mux(start[X], 0, window[X])
            m.d.comb += [
                diff[X].eq(x ^ h ^ b_in),
                snap[X].eq(active[X] & (filling[X] | diff[X])),
            ]
            with m.If(filling[X]):
                m.d.comb += window_next[X].eq(
                    Cat(*(Mux(at[X][i], diff[X], w_in[i]) for i in range(bits))))
            with m.Else():
                m.d.comb += window_next[X].eq(Cat(w_in[1:], diff[X]))
            borrow_next = (~x & h) | (~(x ^ h) & b_in)
            nonzero_next = Mux(start[X], 0, nonzero[X]) | diff[X]
            with m.If(active[X]):
                m.d.sync += [
                    borrow[X].eq(borrow_next),
                    nonzero[X].eq(nonzero_next),
                    # "h - x > 0" kept as a register of its own, from the same next values:
                    # stage 1 starts at a flip-flop, not at two (a LUT level off its path).
                    positive[X].eq(~borrow_next & nonzero_next),
                    window[X].eq(window_next[X]),
                ]
            # The snapshot a cycle late, from the windows' registers (which hold what
            # `window_next` was) and a register of the enable: `snap` drives only `later`
            # and this register, not 60 flip-flop enables (30x72: the stream -> `diff` ->
            # `snap_S` -> a snapshot's enable, 8.95 ns with 4.99 ns on that one net). The
            # last one lands at the end of cycle p, before stage 2 reads them in p + 1.
            snap_q = Signal(name=f"snap_q_{X}")
            m.d.sync += snap_q.eq(snap[X])
            with m.If(snap_q):
                m.d.sync += [snapshot[X][Y].eq(window[Y]) for Y in _NEIGHBOURS]

        for (X, Y), rel in later.items():
            with m.If(snap[X]):
                m.d.sync += rel.eq(1)
            with m.Elif(snap[Y]):
                m.d.sync += rel.eq(0)

        # -- stage 1: the latest snapshot among the positive differences --------------------
        # Which snapshot wins, registered apart from taking it (stage 2): the winner's logic
        # and the snapshot multiplexer behind it were a critical path at 6.5 ns. The
        # snapshots and `positive` hold through stage 2 (the next stream starts at p + 2).
        fire1, fire2, fire3, fire4 = Signal(), Signal(), Signal(), Signal()
        m.d.sync += [fire1.eq(last), fire2.eq(fire1), fire3.eq(fire2), fire4.eq(fire3),
                     self.done.eq(fire4)]
        winner = {X: Signal(name=f"winner_{X}") for X in _NEIGHBOURS}
        for X in _NEIGHBOURS:
            latest = Const(1)
            for Y in _NEIGHBOURS:
                if Y != X:
                    latest = latest & (later[X, Y] | ~positive[Y])
            with m.If(fire1):
                m.d.sync += winner[X].eq(positive[X] & latest)

        # -- stage 2: the winner's snapshot, masked to the positive differences --------------
        # Equally recent snapshots are equal, so when several win, their OR is any of them;
        # no winner (no positive difference) gives 0.
        norm = {X: Signal(bits, name=f"norm_{X}") for X in _NEIGHBOURS}
        any_positive = Signal()
        with m.If(fire2):
            for Y in _NEIGHBOURS:
                chosen = Const(0, bits)
                for X in _NEIGHBOURS:
                    chosen = chosen | Mux(winner[X], snapshot[X][Y], 0)
                m.d.sync += norm[Y].eq(Mux(positive[Y], chosen, 0))
            m.d.sync += any_positive.eq(Cat(*positive.values()).any())

        # -- stage 3: the comparisons, and the negated differences ---------------------------
        # Registered apart from the choice (stage 4): the comparators' carry chains and the
        # multiplexers behind them were a critical path at 7.0 ns.
        # E' and S' themselves, and `any_positive`, are read from stage 2's registers: they
        # hold until the next stream's stage 2 (cycle p + 1 of a stream that starts at p + 2
        # at the earliest), after stage 4.
        E, N, W, S = (norm[X] for X in _NEIGHBOURS)
        ge_ew, gt_ew, ge_ns = Signal(), Signal(), Signal()
        dx_w, dy_n = Signal.like(self.dx), Signal.like(self.dy)
        with m.If(fire3):
            m.d.sync += [ge_ew.eq(E >= W), gt_ew.eq(E > W), ge_ns.eq(N >= S),
                         dx_w.eq(-W), dy_n.eq(-N)]

        # -- stage 4: triangle and direction ------------------------------------------------
        # The triangle that pairs the larger of E', W' with the larger of N', S' has the
        # largest m; among equal ones the first in (E,N), (N,W), (W,S), (S,E) order.
        use_e = Mux(ge_ns, ge_ew, gt_ew)
        triangle = Mux(ge_ns, Mux(ge_ew, 0, 1), Mux(gt_ew, 3, 2))
        with m.If(fire4):
            m.d.sync += [
                self.valid.eq(any_positive),
                self.triangle.eq(triangle),
                self.dx.eq(Mux(use_e, E, dx_w)),
                self.dy.eq(Mux(ge_ns, dy_n, S)),
            ]

        # -- freshness: a position write makes the decision in flight and the last one stale
        # The next stream may start in stage 3's cycle (p + 2) and take `in_flight`: stage 3
        # hands the flag on to stage 4 (`fresh_next`), which a position write clears too.
        in_flight = Signal()
        with m.If(go):
            m.d.sync += in_flight.eq(self.start_fresh & ~self.moved)
        with m.Elif(self.moved):
            m.d.sync += in_flight.eq(0)
        fresh_next = Signal()
        with m.If(fire3):
            m.d.sync += fresh_next.eq(in_flight & ~self.moved)
        with m.If(fire4):
            m.d.sync += self.fresh.eq(fresh_next & ~self.moved)
        with m.Elif(self.moved):
            m.d.sync += self.fresh.eq(0)
        return m
