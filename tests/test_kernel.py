"""The compiled update kernel against the numpy reference, bit for bit.

Every test here runs both kernels of :mod:`sim.golden.kernel` on the same problem and asserts
that they agree: one iteration, the stuck test, plain Jacobi, a block visit with its border
writes, and whole golden-model runs (values, status, counters, cycles and the visit trace) on
many maps, block shapes, precisions (2..4096) and event mixes. The large cases are ``slow``.
"""

import numpy as np
import pytest

from hdl.params import HarmonicConfig
from sim import golden
from sim.golden import bignum, kernel
from sim.maps import generators

NUMBA, NUMPY = kernel.get("numba"), kernel.get("numpy")

#: Precisions around every digit boundary, and the largest the model takes.
PRECISIONS = [2, 3, 31, 32, 33, 63, 64, 65, 100, 255, 256, 1024, 4096]


def _random_digits(rng, precision, shape, *, high=False):
    """Random values of ``precision`` bits (all ones with ``high``: every carry ripples)."""
    L = bignum.n_digits(precision)
    if high:
        return bignum.ones(precision, shape)
    d = rng.integers(0, 2**32, size=(L, *shape), dtype=np.uint64)
    d[-1] &= np.uint64((1 << (precision - 32 * (L - 1))) - 1)
    # Leading zero digits are the common case far from a goal: zero some nodes' top part.
    cut = rng.integers(0, L + 1, size=shape)
    d[np.arange(L).reshape((L,) + (1,) * len(shape)) >= cut[None]] = 0
    return d


def _grid(rng, shape, density=0.3):
    const = rng.random(shape) < density
    sat = const & (rng.random(shape) < 0.3)
    return const, sat


# -- one iteration, stuck test, plain Jacobi --------------------------------------------------
@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("shape", [(1, 1), (3, 6), (7, 13), (20, 9)], ids=lambda s: f"{s[0]}x{s[1]}")
def test_update_and_stuck_agree(precision, shape):
    rng = np.random.default_rng(precision * 1000 + shape[0])
    const, sat = _grid(rng, shape)
    for high in (False, True):
        grid = _random_digits(rng, precision, (shape[0] + 2, shape[1] + 2), high=high)
        new = NUMBA.update(grid, const, sat, precision)
        assert np.array_equal(new, NUMPY.update(grid, const, sat, precision))
        assert np.array_equal(NUMBA.stuck(grid, const), NUMPY.stuck(grid, const))


def test_update_carries_into_bit_p_plus_one():
    # Four neighbours at 2**p - 1: the sum needs p + 2 bits, the quotient is 2**p - 1 again.
    p = 96
    grid = bignum.ones(p, (3, 3))
    const = np.zeros((1, 1), bool)
    new = NUMBA.update(grid, const, const, p)
    assert np.array_equal(new, NUMPY.update(grid, const, const, p))
    assert int(bignum.to_ints(new)[0, 0]) == 2**p - 1


@pytest.mark.parametrize("precision", PRECISIONS)
def test_plain_jacobi_agrees(precision):
    rng = np.random.default_rng(precision)
    free = generators.random_obstacles(9, 14, 0.2, seed=precision).free
    const, sat = _problem(free, precision)
    limits = [0, 1, 7] + ([None] if precision <= 255 else [300])
    for limit in limits:
        a = NUMBA.jacobi(const, sat, precision, max_iterations=limit)
        b = NUMPY.jacobi(const, sat, precision, max_iterations=limit)
        assert a[1] == b[1] and np.array_equal(a[0], b[0])
    start = _random_digits(rng, precision, const.shape)
    start[:, const] = golden.const_value(sat, precision)[:, const]
    a = NUMBA.jacobi(const, sat, precision, start=start, max_iterations=40)
    b = NUMPY.jacobi(const, sat, precision, start=start, max_iterations=40)
    assert a[1] == b[1] and np.array_equal(a[0], b[0])
    assert np.array_equal(NUMBA.stuck_mask(a[0], const, precision),
                          NUMPY.stuck_mask(b[0], const, precision))


def _goal(free, k=0):
    ys, xs = np.nonzero(free)
    i = [0, len(xs) // 2, len(xs) - 1][k]
    return (int(xs[i]), int(ys[i]))


def _problem(free, precision):
    cfg = _cfg(free.shape, (1, 1), 64)
    p = golden.prepare(free, [_goal(free), _goal(free, 2)], cfg)
    return p.const, p.sat


def _cfg(array, blocks, pmax, schedule=None, iters=6, cluster=(1, 1)):
    return HarmonicConfig(array=array, cluster=cluster, blocks=blocks, pmax=pmax,
                          schedule=schedule, iters=iters, hardware=False)


def test_unknown_kernel_is_refused():
    with pytest.raises(ValueError, match="unknown kernel 'gpu'"):
        kernel.get("gpu")


# -- a block visit ---------------------------------------------------------------------------
@pytest.mark.parametrize("precision", [2, 33, 64, 255, 1024, 4096])
@pytest.mark.parametrize("blocks,block", [((1, 1), (0, 0)), ((3, 3), (1, 1)), ((2, 3), (1, 2)),
                                          ((3, 2), (0, 1))], ids=["1x1", "3x3-mid", "2x3-corner",
                                                                  "3x2-top"])
@pytest.mark.parametrize("iters", [1, 6])
def test_visit_agrees_with_borders(precision, blocks, block, iters):
    rng = np.random.default_rng(precision + 7 * iters + 31 * blocks[0] + block[1])
    rows, cols = 5, 7
    env = (rows * blocks[0], cols * blocks[1])
    const, sat = _grid(rng, env, 0.2)
    values = _random_digits(rng, precision, env)
    values[:, const] = golden.const_value(sat, precision)[:, const]
    borders = [_random_digits(rng, precision, (*blocks, n)) for n in (cols, cols, rows, rows)]
    for always in (True, False):
        outs = []
        for k in (NUMBA, NUMPY):
            state = [values.copy()] + [b.copy() for b in borders]
            ret = k.visit(*state, const, sat, *block, (rows, cols), iters, precision,
                          stuck_when_changed=always)
            outs.append((ret, state))
        (ra, sa), (rb, sb) = outs
        assert ra == rb and (ra[2] is None) == (not always and ra[1])
        for x, y in zip(sa, sb):
            assert np.array_equal(x, y)


def test_visit_that_changes_nothing_counts_stuck_nodes():
    # A fixed point: the first iteration changes nothing, the stuck test runs either way.
    p = 64
    free = generators.rooms(10, 12, 4, seed=1).free
    const, sat = _problem(free, p)
    v, _ = NUMPY.jacobi(const, sat, p)
    want = int(NUMPY.stuck_mask(v, const, p).sum())
    for k in (NUMBA, NUMPY):
        borders = [np.zeros((2, 1, 1, n), np.uint64) for n in (12, 12, 10, 10)]
        assert k.visit(v.copy(), *borders, const, sat, 0, 0, (10, 12), 6, p,
                       stuck_when_changed=False) == (1, False, want)


def test_visit_of_a_non_contiguous_state_writes_back():
    rng = np.random.default_rng(3)
    p, (rows, cols) = 40, (4, 4)
    const, sat = _grid(rng, (8, 8), 0.2)
    base = _random_digits(rng, p, (8, 16))
    borders = [np.zeros((2, 2, 2, 4), np.uint64) for _ in range(4)]
    strided, ref = base[:, :, ::2], np.ascontiguousarray(base[:, :, ::2])
    ra = NUMBA.visit(strided, *[b.copy() for b in borders], const, sat, 1, 0, (rows, cols), 3, p)
    rb = NUMPY.visit(ref, *[b.copy() for b in borders], const, sat, 1, 0, (rows, cols), 3, p)
    assert ra == rb and np.array_equal(strided, ref)


# -- whole runs of the golden model ----------------------------------------------------------
def _maps():
    return {
        "maze": generators.perfect_maze(4, 5, seed=3).free,
        "rooms": generators.rooms(14, 17, 4, seed=2).free,
        "random": generators.random_obstacles(13, 16, 0.15, seed=5).free,
        "corridor": generators.corridor(30).free,
        "empty": generators.empty_room(11, 12).free,
        "small": generators.empty_room(5, 5).free,
        "tiny": generators.empty_room(5, 6).free,
    }


def _trace_run(config, problem, events=(), name=None):
    trace = []
    model = golden.GoldenModel(config, problem, events, kernel=name, max_sweeps=20000,
                               on_visit=lambda m, b, it, ch: trace.append((b, it, ch)))
    return model.run(), trace


def _assert_same_run(config, free, goals, events=()):
    problem = golden.prepare(free, goals, config)
    (ra, ta), (rb, tb) = (_trace_run(config, problem, events, n) for n in ("numba", "numpy"))
    assert ta == tb
    assert (ra.status, ra.precision, ra.sweeps, ra.block_iterations, ra.cycles, ra.stuck,
            ra.events_applied) == (rb.status, rb.precision, rb.sweeps, rb.block_iterations,
                                   rb.cycles, rb.stuck, rb.events_applied)
    assert np.array_equal(ra.values, rb.values)
    return ra


RUNS = [
    # map, array, blocks, iters, schedule (pmax = last)
    ("maze", (9, 11), (1, 1), 6, (40,)),
    ("maze", (3, 4), (3, 3), 1, (8, 16, 24, 32)),
    ("rooms", (7, 9), (2, 2), 6, (20, 60)),
    ("rooms", (5, 6), (3, 3), 3, (5, 6, 8, 10, 12, 14, 16)),
    ("random", (7, 8), (2, 2), 6, (33, 65, 100)),
    ("random", (13, 4), (1, 4), 2, (65,)),
    ("corridor", (3, 16), (1, 2), 6, (16, 32, 48, 64)),
    ("corridor", (3, 32), (1, 1), 6, (5,)),
    ("small", (5, 5), (1, 1), 6, (1024,)),
    ("empty", (11, 12), (1, 1), 4, (64, 4096)),
]


SLOW_RUNS = [
    ("random", (13, 4), (1, 4), 2, (255,)),
    ("tiny", (5, 3), (1, 2), 6, (4096,)),
    ("rooms", (14, 17), (1, 1), 6, (1024,)),
]


def _run_id(r):
    return f"{r[0]}-{r[1][0]}x{r[1][1]}-b{r[2][0]}x{r[2][1]}-I{r[3]}-p{r[4][-1]}"


@pytest.mark.parametrize("name,array,blocks,iters,schedule",
                         RUNS + [pytest.param(*r, marks=pytest.mark.slow) for r in SLOW_RUNS],
                         ids=[_run_id(r) for r in RUNS + SLOW_RUNS])
def test_runs_agree(name, array, blocks, iters, schedule):
    free = _maps()[name]
    cfg = _cfg(array, blocks, schedule[-1], schedule, iters)
    r = _assert_same_run(cfg, free, [_goal(free), _goal(free, 1)])
    assert r.block_iterations > 0


def _events(rng, free, goal, n, horizon):
    ys, xs = np.nonzero(free)
    kinds = ["set_goal", "clear_goal", "set_obstacle", "clear_obstacle"]
    events = []
    for _ in range(n):
        i = int(rng.integers(1, len(xs)))
        kind = kinds[int(rng.integers(0, 4))]
        cell = goal if kind == "clear_goal" else (int(xs[i]), int(ys[i]))
        events.append(golden.Event(int(rng.integers(0, horizon)), kind, *cell))
    return sorted(events, key=lambda e: e.cycle)


@pytest.mark.parametrize("seed", range(8))
def test_event_mixes_agree(seed):
    rng = np.random.default_rng(100 + seed)
    free = generators.random_obstacles(12, 18, 0.12, seed=seed).free
    goal = _goal(free)
    cfg = _cfg((6, 6), (2, 3), 48, (16, 32, 48), int(rng.integers(1, 7)))
    _assert_same_run(cfg, free, [goal], _events(rng, free, goal, int(rng.integers(1, 6)),
                                                40000))


# -- slow: larger maps, the paper's array, more mixes -----------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("seed", range(8, 40))
def test_event_mixes_agree_many(seed):
    rng = np.random.default_rng(100 + seed)
    free = generators.rooms(18, 24, 6, seed=seed).free
    goal = _goal(free)
    cfg = _cfg((6, 12), (3, 2), 64, (16, 32, 48, 64), int(rng.integers(1, 7)))
    _assert_same_run(cfg, free, [goal], _events(rng, free, goal, int(rng.integers(1, 8)),
                                                80000))


@pytest.mark.slow
@pytest.mark.parametrize("precision", [255, 1024, 4096])
def test_paper_array_agrees(precision):
    free = generators.random_obstacles(66, 72, 0.2, seed=precision).free
    cfg = _cfg((66, 72), (1, 1), precision, (precision,), 6, cluster=(3, 6))
    problem = golden.prepare(free, [_goal(free)], cfg)
    runs = []
    for name in ("numba", "numpy"):
        model = golden.GoldenModel(cfg, problem, kernel=name, max_sweeps=60)
        model._clear()
        model._visit_stuck = 0
        for _ in range(60):  # a few sweeps of the real run: enough to reach every digit
            model._visit(0)
        runs.append((model.values, model.block_iterations, model.cycles))
    assert runs[0][1:] == runs[1][1:] and np.array_equal(runs[0][0], runs[1][0])


@pytest.mark.slow
@pytest.mark.parametrize("name", ["maze", "rooms", "random", "corridor"])
@pytest.mark.parametrize("iters", [1, 2, 6])
def test_runs_agree_more_shapes(name, iters):
    free = _maps()[name]
    for array, blocks in (((3, 6), (5, 3)), ((6, 6), (3, 3)), ((9, 6), (2, 3))):
        if array[0] * blocks[0] < free.shape[0] or array[1] * blocks[1] < free.shape[1]:
            continue
        cfg = _cfg(array, blocks, 60, (8, 16, 24, 32, 40, 48, 56, 60), iters)
        _assert_same_run(cfg, free, [_goal(free), _goal(free, 2)])
