"""Decision module: golden model on hand-worked cases, hardware against the golden model."""

import random

import numpy as np
import pytest
from amaranth.back import verilog
from amaranth.sim import Simulator

from hdl.decision import DECISION_LATENCY, Decision
from hdl.params import DECISION_BITS, HarmonicConfig
from sim.golden.decision import decide, decide_grid

CONFIG = HarmonicConfig()                   # pmax = 255: streams of up to 255 bits


# -- golden model, by hand --------------------------------------------------------------------
#   (v, vE, vN, vW, vS) -> (valid, triangle, dx, dy, magnitude)
HAND = {
    "triangle_EN":    ((10, 13, 14, 5, 5), (True, 0, 3, -4, 25)),
    "triangle_NW":    ((10, 0, 14, 13, 9), (True, 1, -3, -4, 25)),
    "triangle_WS":    ((10, 2, 7, 13, 14), (True, 2, -3, 4, 25)),
    "triangle_SE":    ((10, 13, 10, 10, 14), (True, 3, 3, 4, 25)),
    "only_E":         ((5, 9, 3, 1, 0), (True, 0, 4, 0, 16)),     # (E,N) before (S,E)
    "only_N":         ((5, 3, 9, 1, 0), (True, 0, 0, -4, 16)),    # (E,N) before (N,W)
    "only_W":         ((5, 3, 1, 9, 0), (True, 1, -4, 0, 16)),    # (N,W) before (W,S)
    "only_S":         ((5, 3, 1, 0, 9), (True, 2, 0, 4, 16)),     # (W,S) before (S,E)
    "tie_all":        ((1, 3, 3, 3, 3), (True, 0, 2, -2, 8)),
    "tie_EW_S_max":   ((1, 3, 2, 3, 5), (True, 2, -2, 4, 20)),    # (W,S) before (S,E)
    "tie_NS_W_max":   ((1, 2, 4, 5, 4), (True, 1, -4, -3, 25)),   # (N,W) before (W,S)
    "local_maximum":  ((7, 7, 3, 0, 6), (False, -1, 0, 0, 0)),
    "all_zero":       ((0, 0, 0, 0, 0), (False, -1, 0, 0, 0)),
    "goal_like":      ((2**255 - 1, 2**255 - 1, 0, 5, 2**254), (False, -1, 0, 0, 0)),
    # 255-bit values: bitlen(dE) = 255, shift 240.
    "norm_255":       ((0, 2**254, 2**253 + 3 * 2**240 + 2**239, 0, 0),
                       (True, 0, 2**14, -(2**13 + 3), 2**28 + (2**13 + 3) ** 2)),
    "norm_max":       ((0, 2**255 - 1, 0, 0, 0), (True, 0, 2**15 - 1, 0, (2**15 - 1) ** 2)),
    # The low bits that normalisation drops make dE and dW equal: a tie, (E,N) wins.
    "norm_tie":       ((2**200, 2**200 + 2**20 + 5, 0, 2**200 + 2**20 + 3, 0),
                       (True, 0, 2**14, 0, 2**28)),
    # Large negative differences do not take part in normalisation.
    "negative_large": ((2**200, 2**200 + 1, 0, 0, 0), (True, 0, 1, 0, 1)),
    "bitlen_15":      ((0, 2**15 - 1, 2**14, 0, 0), (True, 0, 2**15 - 1, -(2**14),
                                                     (2**15 - 1) ** 2 + 2**28)),
    "bitlen_16":      ((0, 2**16 - 1, 2**14 + 1, 0, 0), (True, 0, 2**15 - 1, -(2**13),
                                                       (2**15 - 1) ** 2 + 2**26)),
}


@pytest.mark.parametrize("values,want", HAND.values(), ids=HAND.keys())
def test_golden_by_hand(values, want):
    got = decide(*values)
    assert (got.valid, got.triangle, got.dx, got.dy, got.magnitude) == want


def test_golden_bits_parameter():
    # bits = 4: dE = 100 (7 bits) and dN = 37 shift by 3 -> 12 and 4.
    assert decide(0, 100, 37, 0, 0, bits=4).outputs == (True, 0, 12, -4)


@pytest.mark.parametrize("args,error,match", [
    ((-1, 0, 0, 0, 0), ValueError, "v must be non-negative, not -1"),
    ((0, 0, -5, 0, 0), ValueError, "vN must be non-negative, not -5"),
    ((0, 1.5, 0, 0, 0), TypeError, "vE must be an integer, not 1.5"),
    ((0, 0, 0, True, 0), TypeError, "vW must be an integer, not True"),
], ids=["negative_v", "negative_n", "float", "bool"])
def test_golden_rejects(args, error, match):
    with pytest.raises(error, match=match):
        decide(*args)


def test_golden_rejects_bits():
    with pytest.raises(ValueError, match="bits must be at least 1, not 0"):
        decide(0, 0, 0, 0, 0, bits=0)


def _grid(rng, rows, cols, p):
    """A rough potential: random values plus a few plateaus and sharp peaks."""
    vals = np.empty((rows, cols), dtype=object)
    for y in range(rows):
        for x in range(cols):
            vals[y, x] = rng.getrandbits(rng.choice((p, p // 2, 3, 0)))
    vals[1, 1] = vals[1, 2] = vals[2, 1] = 2**p - 1
    return vals


@pytest.mark.parametrize("p", [8, 64, 255])
def test_decide_grid_matches_decide(p):
    rng = random.Random(p)
    vals = _grid(rng, 9, 11, p)
    free = np.array([[rng.random() < 0.8 for _ in range(11)] for _ in range(9)])
    dx, dy, valid = decide_grid(vals, free)
    want = np.zeros((3, 9, 11), dtype=np.int64)
    for y in range(9):
        for x in range(11):
            at = lambda yy, xx: vals[yy, xx] if 0 <= yy < 9 and 0 <= xx < 11 else 0  # noqa: E731
            d = decide(vals[y, x], at(y, x + 1), at(y - 1, x), at(y, x - 1), at(y + 1, x))
            if free[y, x] and d.valid:
                want[:, y, x] = (d.dx, d.dy, 1)
    assert np.array_equal(np.stack([dx, dy, valid.astype(np.int64)]), want)


def test_decide_grid_rejects():
    with pytest.raises(ValueError, match="2-D"):
        decide_grid(np.zeros(3, dtype=object))
    with pytest.raises(ValueError, match=r"free has shape \(2, 2\)"):
        decide_grid(np.zeros((2, 3), dtype=object), np.ones((2, 2), dtype=bool))


# -- hardware ---------------------------------------------------------------------------------
def rtl_run(cases, *, config=CONFIG, bits=DECISION_BITS, gaps=None, abort=()):
    """Stream ``cases`` = [(p, v, vE, vN, vW, vS)] back to back through one simulation.

    ``gaps[i]`` idle cycles follow case ``i`` (default 0), at least as many as make the next
    start an array iteration (``iteration_cycles(p)``) after this one, the module's contract.
    A case whose index is in ``abort`` is cut off after half of its bits by the next start (it
    must produce no ``done``).
    Returns ``[(valid, triangle, dx, dy)]`` (triangle -1 when not valid) of the completed
    cases and the latency of each (cycles from its start to its ``done``).
    """
    dut = Decision(config, bits=bits)
    gaps = gaps or [0] * len(cases)
    starts, dones = [], []

    # The inputs of every cycle: (start, precision, h, e, n, w, s); the module is armed a
    # cycle before each start. The first cycle is idle, so that the first start is armed.
    idle = (0, (1 << config.precision_width) - 1, 0, 0, 0, 0, 0)  # precision: with arm only
    inputs = [idle]
    for i, ((p, v, *neigh), gap) in enumerate(zip(cases, gaps)):
        if i not in abort:
            starts.append((len(inputs), p))
        for k in range(max(1, p // 2) if i in abort else p):
            inputs.append((int(k == 0), p, *((x >> k) & 1 for x in (v, *neigh))))
        if i not in abort:
            gap = max(gap, config.iteration_cycles(p) - p)
        inputs += [idle] * gap
    inputs += [idle] * (DECISION_LATENCY + 2)

    async def testbench(ctx):
        for cycle, (_, p, *stream) in enumerate(inputs):
            arm = cycle + 1 < len(inputs) and inputs[cycle + 1][0]
            ctx.set(dut.arm, arm)
            # The start's precision in the arm's cycle, the idle one in every other.
            ctx.set(dut.precision, inputs[cycle + 1][1] if arm else idle[1])
            for port, bit in zip((dut.h, dut.e, dut.n, dut.w, dut.s), stream):
                ctx.set(port, bit)
            if ctx.get(dut.done):
                valid = ctx.get(dut.valid)
                dones.append((cycle, (bool(valid), ctx.get(dut.triangle) if valid else -1,
                                      ctx.get(dut.dx), ctx.get(dut.dy))))
            await ctx.tick()

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(testbench)
    sim.run()
    assert len(dones) == len(starts)
    latencies = [done - start for (done, _), (start, _) in zip(dones, starts)]
    return [out for _, out in dones], latencies


def golden(cases, *, bits=DECISION_BITS):
    return [decide(*case[1:], bits=bits).outputs for case in cases]


def _random_case(rng, p):
    """Neighbours near the node (differences of every bit length, both signs), equal
    neighbours, saturated and zero values."""
    top = 2**p - 1
    v = rng.choice((rng.getrandbits(p), rng.getrandbits(p), 0, top, rng.getrandbits(p // 2 + 1)))
    neigh = []
    for _ in range(4):
        kind = rng.random()
        if kind < 0.15:
            x = rng.getrandbits(p)
        elif kind < 0.25 and neigh:
            x = rng.choice(neigh)                                   # ties
        elif kind < 0.3:
            x = rng.choice((0, top, v))
        else:
            d = rng.getrandbits(rng.randint(0, p))
            x = min(max(v + d if rng.random() < 0.6 else v - d, 0), top)
        neigh.append(x)
    return (p, v, *neigh)


NAMED = {name: values for name, (values, _) in HAND.items() if max(values) < 2**8}
NAMED_WIDE = {name: values for name, (values, _) in HAND.items() if max(values) >= 2**8}


@pytest.mark.parametrize("values", NAMED.values(), ids=NAMED.keys())
@pytest.mark.parametrize("p", [8, 255])
def test_rtl_named(p, values):
    cases = [(p, *values)]
    rtl, latency = rtl_run(cases)
    assert rtl == golden(cases)
    assert latency == [p + DECISION_LATENCY - 1]


@pytest.mark.parametrize("values", NAMED_WIDE.values(), ids=NAMED_WIDE.keys())
def test_rtl_named_wide(values):
    cases = [(255, *values)]
    rtl, latency = rtl_run(cases)
    assert rtl == golden(cases)
    assert latency == [255 + DECISION_LATENCY - 1]


@pytest.mark.parametrize("p,count", [(8, 400), (32, 300), (255, 200)])
def test_rtl_random(p, count):
    rng = random.Random(p)
    cases = [_random_case(rng, p) for _ in range(count)]
    gaps = [rng.choice((0, 0, 0, 1, 2, 5)) for _ in cases]
    rtl, latency = rtl_run(cases, gaps=gaps)
    assert rtl == golden(cases)
    assert latency == [p + DECISION_LATENCY - 1] * count


def test_rtl_mixed_precisions():
    # Precision changes from stream to stream, the shortest streams included.
    rng = random.Random(7)
    ps = [1, 2, 3, 4, 14, 15, 16, 17, 29, 30, 31, 100]
    cases = [_random_case(rng, rng.choice(ps)) for _ in range(250)]
    rtl, latency = rtl_run(cases)
    assert rtl == golden(cases)
    assert latency == [case[0] + DECISION_LATENCY - 1 for case in cases]


@pytest.mark.parametrize("bits", [1, 4, 7])
def test_rtl_narrow_normalisation(bits):
    # Few kept bits exercise the normalisation at short streams.
    rng = random.Random(bits)
    cases = [_random_case(rng, rng.choice((3, 8, 12))) for _ in range(150)]
    rtl, _ = rtl_run(cases, config=HarmonicConfig(pmax=16, array=(6, 6), blocks=(1, 1)),
                     bits=bits)
    assert rtl == golden(cases, bits=bits)


def test_rtl_restart():
    # A start in the middle of a stream abandons it: no done for it, the next one is right.
    rng = random.Random(3)
    cases = [_random_case(rng, 32) for _ in range(20)]
    abort = {2, 3, 9}
    rtl, _ = rtl_run(cases, abort=abort)
    assert rtl == golden([c for i, c in enumerate(cases) if i not in abort])


def test_rtl_every_node_of_a_grid():
    # The robot may stand on any node: the hardware against decide_grid at all of them.
    rng = random.Random(11)
    p = 40
    vals = _grid(rng, 7, 9, p)
    pad = np.zeros((9, 11), dtype=object)
    pad[1:-1, 1:-1] = vals
    cases = [(p, vals[y, x], pad[y + 1, x + 2], pad[y, x + 1], pad[y + 1, x], pad[y + 2, x + 1])
             for y in range(7) for x in range(9)]
    rtl, _ = rtl_run(cases)
    dx, dy, valid = decide_grid(vals)
    got = np.array([(out[2], out[3], out[0]) for out in rtl], dtype=np.int64).T.reshape(3, 7, 9)
    assert np.array_equal(got, np.stack([dx, dy, valid.astype(np.int64)]))


# -- construction -----------------------------------------------------------------------------
def test_ports():
    dut = Decision(CONFIG)
    assert len(dut.precision) == CONFIG.precision_width == 8
    assert dut.dx.shape().signed and len(dut.dx) == len(dut.dy) == DECISION_BITS + 1
    assert len(dut.triangle) == 2


@pytest.mark.parametrize("args,kwargs,error,match", [
    (("config",), {}, TypeError, "config must be a HarmonicConfig, not 'config'"),
    ((CONFIG,), {"bits": 0}, ValueError, "bits must be at least 1, not 0"),
    ((CONFIG,), {"bits": 2.5}, TypeError, "bits must be an integer, not 2.5"),
], ids=["config", "bits_zero", "bits_float"])
def test_constructor_checks(args, kwargs, error, match):
    with pytest.raises(error, match=match):
        Decision(*args, **kwargs)


def test_verilog():
    text = verilog.convert(Decision(CONFIG), name="decision")
    assert "module decision" in text


def _fresh_run(start_fresh, moved_at, p=8):
    """One stream with ``start_fresh``, ``moved`` high in cycle ``moved_at`` (from the
    start); ``fresh`` at ``done`` and two cycles after a write that follows it."""
    dut = Decision(CONFIG)
    out = {}

    async def testbench(ctx):
        ctx.set(dut.precision, p)
        for cycle in range(-1, p + DECISION_LATENCY + 6):
            ctx.set(dut.arm, cycle == -1)
            ctx.set(dut.start_fresh, start_fresh if cycle == 0 else 0)
            ctx.set(dut.h, 0)
            ctx.set(dut.e, 1)
            ctx.set(dut.moved, cycle == moved_at or cycle == p + DECISION_LATENCY + 3)
            if ctx.get(dut.done):
                out["done"] = (bool(ctx.get(dut.valid)), ctx.get(dut.fresh))
            await ctx.tick()
        out["after"] = ctx.get(dut.fresh)

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(testbench)
    sim.run()
    return out["done"], out["after"]


@pytest.mark.parametrize("start_fresh, moved_at, fresh", [
    (1, None, 1), (0, None, 0), (1, 0, 0), (1, 5, 0), (1, 8 + DECISION_LATENCY - 2, 0),
], ids=["no-write", "pass-began-before-a-write", "write-at-start", "write-in-stream",
        "write-before-done"])
def test_rtl_fresh_until_a_position_write(start_fresh, moved_at, fresh):
    """``fresh`` says no position write came since the pass began; a write clears it."""
    (valid, got), after = _fresh_run(start_fresh, moved_at)
    assert valid and (got, after) == (fresh, 0)
