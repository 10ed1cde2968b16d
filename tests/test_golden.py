"""The golden model: exact arithmetic, the block-synchronous schedule, events, cycles."""

import math

import numpy as np
import pytest

from hdl.params import MIN_PRECISION, HarmonicConfig
from sim import golden
from sim.golden import bignum
from sim.maps import generators
from sim.maps import load_map


def _cfg(**kw):
    base = dict(array=(6, 6), cluster=(3, 6), blocks=(1, 1), pmax=64, schedule=(64,), iters=6)
    base.update(kw)
    return HarmonicConfig(**base)


def _run(free, goals, config, events=()):
    problem = golden.prepare(free, goals, config)
    return problem, golden.GoldenModel(config, problem, events).run()


# -- exact arithmetic -----------------------------------------------------------------------
@pytest.mark.parametrize("precision", [2, 31, 32, 33, 64, 255, 1024, 4096])
def test_sum4_shr2_matches_python_ints(precision):
    rng = np.random.default_rng(precision)
    top = (1 << precision) - 1
    ints = [np.array([[int(rng.integers(0, 2**62)) * (1 << max(0, precision - 62)) & top
                       for _ in range(7)] for _ in range(3)], dtype=object) for _ in range(4)]
    ints[0][0, 0] = ints[1][0, 0] = ints[2][0, 0] = ints[3][0, 0] = top  # carry into bit p+1
    digits = [bignum.from_ints(a, precision) for a in ints]
    got = bignum.to_ints(bignum.sum4_shr2(*digits, precision))
    want = (ints[0] + ints[1] + ints[2] + ints[3]) // 4
    assert np.array_equal(got, want)
    assert got[0, 0] == top


@pytest.mark.parametrize("precision", [5, 64, 100, 4096])
def test_compare_shift_and_limbs(precision):
    rng = np.random.default_rng(1)
    a = np.array([int(rng.integers(0, 2**60)) << (precision - 60 if precision > 60 else 0)
                  for _ in range(20)], dtype=object) % (1 << precision)
    b = a.copy()
    b[::3] += 1
    b %= 1 << precision
    da, db = bignum.from_ints(a, precision), bignum.from_ints(b, precision)
    assert np.array_equal(bignum.greater(da, db), a > b)
    assert np.array_equal(bignum.equal(da, db), a == b)
    wide = precision + 37
    assert np.array_equal(bignum.to_ints(bignum.shift_left(da, 37, wide)), a * 2**37)
    limbs = bignum.to_limbs64(da, precision)
    assert limbs.shape == (20, math.ceil(precision / 64)) and limbs.dtype == np.uint64
    assert np.array_equal(bignum.from_limbs64(limbs, precision), da)
    assert int(bignum.to_ints(bignum.ones(precision))) == 2**precision - 1


# -- worked by hand -------------------------------------------------------------------------
def test_corridor_by_hand():
    # obstacle | a b c | goal, walls above and below, p = 8, goal = 255.
    # Least fixed point of a = (b)//4, b = (a + c)//4, c = (b + 255)//4 from zero:
    # (0,0,63) (0,15,63) (3,15,67) (3,17,67) (4,17,68) (4,18,68) (4,18,68): a=4 b=18 c=68.
    free = np.zeros((3, 6), bool)
    free[1, 1:5] = True
    problem, r = _run(free, [(4, 1)], _cfg(array=(3, 6), cluster=(3, 6), pmax=8, schedule=(8,)))
    assert r.ints()[1].tolist() == [0, 4, 18, 68, 255, 0]
    assert r.status == "complete" and r.stuck == 0


def test_room_3x3_by_hand():
    # Goal in the middle of a 3x3 room: edge e = (255 + 2c)//4, corner c = (2e)//4.
    # Jacobi from zero: (e, c) = (63,0) (63,31) (79,31) (79,39) (83,39) (83,41) (84,41) (84,42)
    # then no change: 9 iterations. With I = 6: sweeps of 6, 3 and 1 iterations.
    cfg = _cfg(array=(3, 3), cluster=(3, 3), pmax=8, schedule=(8,))
    problem, r = _run(np.ones((3, 3), bool), [(1, 1)], cfg)
    assert r.ints().tolist() == [[42, 84, 42], [84, 255, 84], [42, 84, 42]]
    assert (r.sweeps, r.block_iterations) == (3, 10)
    assert r.cycles == (cfg.clear_cycles() + cfg.LEVEL_CYCLES + 3 * cfg.SWEEP_END_CYCLES
                        + 3 * (cfg.BLOCK_ENTER_CYCLES + cfg.block_decide_cycles)
                        + 10 * cfg.iteration_cycles(8))
    _, iterations = golden.jacobi(problem.const, problem.sat, 8)
    assert iterations == 9


# -- schedule independence ------------------------------------------------------------------
def _maps():
    maze = generators.perfect_maze(4, 5, seed=3).free
    rooms = generators.rooms(14, 17, 4, seed=2).free
    rand = generators.random_obstacles(13, 16, 0.15, seed=5).free
    return {"maze": (maze, None), "rooms": (rooms, None), "random": (rand, None)}


def _some_goal(free, k=0):
    ys, xs = np.nonzero(free)
    i = [0, len(xs) // 2, len(xs) - 1][k]
    return (int(xs[i]), int(ys[i]))


@pytest.mark.parametrize("name", ["maze", "rooms", "random"])
@pytest.mark.parametrize("array,blocks", [((6, 6), (3, 3)), ((9, 6), (2, 3)), ((3, 6), (5, 3))],
                         ids=["6x6-blocks3x3", "9x6-blocks2x3", "3x6-blocks5x3"])
@pytest.mark.parametrize("iters", [1, 3, 6])
@pytest.mark.parametrize("schedule", [(60,), (8, 16, 24, 32, 40, 48, 56, 60), (20, 60)],
                         ids=["single", "arith8", "two"])
def test_schedule_independence(name, array, blocks, iters, schedule):
    free, _ = _maps()[name]
    goals = [_some_goal(free, 0), _some_goal(free, 2)]
    cfg = HarmonicConfig(array=array, cluster=(3, 6), blocks=blocks, pmax=60, schedule=schedule,
                         iters=iters)
    problem, r = _run(free, goals, cfg)
    # The run (compiled kernel) against plain Jacobi of the numpy reference: two formulations.
    plain, _ = golden.jacobi(problem.const, problem.sat, r.precision, kernel="numpy")
    assert np.array_equal(r.values, plain)
    if r.precision < schedule[-1]:
        assert r.status == "complete"


def test_plain_jacobi_at_pmax_when_every_level_is_needed():
    # A 1-wide corridor of 30 cells needs about 57 bits: every level up to pmax = 60 runs.
    free = generators.corridor(30).free
    cfg = HarmonicConfig(array=(3, 12), cluster=(3, 6), blocks=(1, 3), pmax=60,
                         schedule=(10, 20, 30, 40, 50, 60), iters=6)
    grid = generators.corridor(30)
    problem, r = _run(free, grid.goals, cfg)
    plain, _ = golden.jacobi(problem.const, problem.sat, 60)
    assert r.precision == 60 and np.array_equal(r.values, plain)


def test_counters_and_cycle_model_add_up():
    grid = load_map("examples/maps/movingai/maze-32-32-2.map")
    goal = _some_goal(grid.free, 1)
    cfg = HarmonicConfig(array=(18, 18), cluster=(3, 6), blocks=(2, 2), pmax=160,
                         schedule=(40, 80, 120, 160), iters=6)
    visits = []
    problem = golden.prepare(grid.free, [goal], cfg)
    model = golden.GoldenModel(cfg, problem, on_visit=lambda m, b, n, ch: visits.append(
        (m.precision, b, n, ch)))
    r = model.run()
    assert r.status == "complete"
    assert [b for _, b, _, _ in visits] == [i % 4 for i in range(len(visits))]
    assert len(visits) == 4 * r.sweeps
    assert sum(n for _, _, n, _ in visits) == r.block_iterations
    assert all(1 <= n <= cfg.iters for _, _, n, _ in visits)
    levels = len({p for p, _, _, _ in visits})
    expected = (cfg.clear_cycles() + levels * cfg.LEVEL_CYCLES + r.sweeps * cfg.SWEEP_END_CYCLES
                + sum(cfg.visit_cycles(p, n) for p, _, n, _ in visits))
    assert r.cycles == expected
    # The last sweep of every level changed nothing.
    assert not any(ch for _, _, _, ch in visits[-4:])


# -- precision --------------------------------------------------------------------------------
def _min_bits(length):
    grid = generators.corridor(length)
    for p in range(MIN_PRECISION, 4 * length):
        cfg = HarmonicConfig(array=(3, length + 2), cluster=(3, 1), blocks=(1, 1), pmax=p,
                             schedule=(p,), iters=6, hardware=False)
        _, r = _run(grid.free, grid.goals, cfg)
        if r.status == "complete":
            return p
    raise AssertionError("never complete")


def test_corridor_needs_about_two_bits_per_cell():
    # Decay per cell 2 - sqrt(3), i.e. log2(1 / (2 - sqrt(3))) = 1.9 bits per cell.
    bits = {L: _min_bits(L) for L in (6, 12, 24)}
    for L, p in bits.items():
        assert L <= p <= 2.2 * L + 4, bits
    slope = (bits[24] - bits[6]) / 18
    assert 1.7 <= slope <= 2.1, bits


def test_corridor_too_long_is_incomplete_with_stuck_count():
    grid = generators.corridor(40)
    cfg = HarmonicConfig(array=(3, 42), cluster=(3, 6), blocks=(1, 1), pmax=32,
                         schedule=(16, 32), iters=6, hardware=False)
    problem, r = _run(grid.free, grid.goals, cfg)
    assert r.status == "incomplete" and r.precision == 32
    ints = r.ints()
    zero_free = int(((ints == 0) & ~problem.const).sum())
    assert r.stuck == int(golden.stuck_mask(r.values, problem.const, 32).sum())
    # The far end of the corridor underflows to 0: all but the first zero node are stuck.
    assert r.stuck >= zero_free - 1 > 0


def test_4096_bits_on_a_small_room():
    cfg = HarmonicConfig(array=(8, 8), cluster=(2, 2), blocks=(1, 1), pmax=4096,
                         schedule=(4096,), iters=6, hardware=False)
    free = generators.empty_room(8, 8).free
    problem, r = _run(free, [(1, 1)], cfg)
    assert r.status == "complete" and r.values.shape[0] == 128
    ints = r.ints()
    i, j = 3, 4  # a fixed point of the floor update, checked in Python ints
    assert ints[i, j] == (ints[i - 1, j] + ints[i + 1, j] + ints[i, j - 1] + ints[i, j + 1]) // 4


def test_against_scipy_sparse_solver():
    from scipy.sparse import lil_matrix
    from scipy.sparse.linalg import spsolve

    free = generators.empty_room(14, 18).free
    cfg = HarmonicConfig(array=(14, 18), cluster=(2, 6), blocks=(1, 1), pmax=64,
                         schedule=(64,), iters=6)
    problem, r = _run(free, [(12, 3)], cfg)
    const, sat = problem.const, problem.sat
    idx = -np.ones(const.shape, int)
    cells = list(zip(*np.nonzero(~const)))
    for k, (y, x) in enumerate(cells):
        idx[y, x] = k
    A = lil_matrix((len(cells), len(cells)))
    b = np.zeros(len(cells))
    for k, (y, x) in enumerate(cells):
        A[k, k] = 4.0
        for dy, dx in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            yy, xx = y + dy, x + dx
            if 0 <= yy < const.shape[0] and 0 <= xx < const.shape[1]:
                if idx[yy, xx] >= 0:
                    A[k, idx[yy, xx]] = -1.0
                elif sat[yy, xx]:
                    b[k] += 1.0
    u = spsolve(A.tocsr(), b)
    exact = np.array([float(v) for v in r.ints()[~const]]) / 2.0**64
    assert np.allclose(exact, u, rtol=0, atol=1e-12)


# -- loading ---------------------------------------------------------------------------------
def test_unreachable_cells_become_obstacles():
    free = np.ones((5, 9), bool)
    free[:, 4] = False
    cfg = _cfg(array=(6, 12), cluster=(3, 6), pmax=16, schedule=(16,))
    problem, r = _run(free, [(1, 1)], cfg)
    assert problem.unreachable.sum() == 20 and problem.unreachable[:, 5:].all()
    assert r.status == "complete"


@pytest.mark.parametrize("goals,match", [([], "no goal"), ([(9, 0)], "outside"),
                                         ([(4, 0)], "on an obstacle")])
def test_prepare_rejects_bad_goals(goals, match):
    free = np.ones((5, 9), bool)
    free[:, 4] = False
    with pytest.raises(ValueError, match=match):
        golden.prepare(free, goals, _cfg(array=(6, 12), cluster=(3, 6)))


# -- events -----------------------------------------------------------------------------------
def _is_fixed_point(problem_const, problem_sat, values, p):
    new = golden.update(golden.padded(values), problem_const,
                         golden.const_value(problem_sat, p), p)
    return np.array_equal(new, values)


def _final_problem(model):
    return model.const, model.sat


def test_raising_events_reach_the_least_fixed_point_of_the_new_map():
    grid = generators.rooms(13, 19, 5, seed=1)
    free = grid.free.copy()
    cfg = HarmonicConfig(array=(6, 6), cluster=(3, 6), blocks=(3, 4), pmax=40,
                         schedule=(10, 20, 40), iters=3)
    wall = [(x, y) for y, x in zip(*np.nonzero(~free)) if 0 < x < 18 and 0 < y < 12][:3]
    goal2 = _some_goal(free, 2)
    events = [golden.Event(3000, "clear_obstacle", *wall[0]),
              golden.Event(3000, "set_goal", *goal2),
              golden.Event(9000, "clear_obstacle", *wall[1])]
    problem = golden.prepare(free, [_some_goal(free, 0)], cfg)
    model = golden.GoldenModel(cfg, problem, events)
    r = model.run()
    assert r.events_applied == 3
    plain, _ = golden.jacobi(model.const, model.sat, r.precision)
    assert np.array_equal(r.values, plain)


@pytest.mark.parametrize("seed", range(12))
def test_random_event_mixes_terminate_at_a_fixed_point(seed):
    rng = np.random.default_rng(seed)
    grid = generators.random_obstacles(12, 18, 0.12, seed=seed)
    free = grid.free
    ys, xs = np.nonzero(free)
    goal = (int(xs[0]), int(ys[0]))
    cfg = HarmonicConfig(array=(6, 6), cluster=(3, 6), blocks=(2, 3), pmax=48,
                         schedule=(16, 32, 48), iters=int(rng.integers(1, 7)))
    problem = golden.prepare(free, [goal], cfg)
    kinds = ["set_goal", "clear_goal", "set_obstacle", "clear_obstacle"]
    events, goals_now = [], [goal]
    for k in range(int(rng.integers(1, 6))):
        i = int(rng.integers(1, len(xs)))
        kind = kinds[int(rng.integers(0, 4))]
        cell = (int(xs[i]), int(ys[i]))
        if kind == "clear_goal":
            cell = goals_now[-1]
        events.append(golden.Event(int(rng.integers(0, 40000)), kind, *cell))
    events.sort(key=lambda e: e.cycle)
    model = golden.GoldenModel(cfg, problem, events, max_sweeps=20000)
    r = model.run()
    assert _is_fixed_point(model.const, model.sat, r.values, r.precision)
    assert r.stuck == int(golden.stuck_mask(r.values, model.const, r.precision,
                                            kernel="numpy").sum())
    assert r.status in ("complete", "incomplete")


def test_event_counts_cycles_and_marks_the_sweep():
    free = generators.empty_room(6, 12).free
    cfg = HarmonicConfig(array=(6, 6), cluster=(3, 6), blocks=(1, 2), pmax=16,
                         schedule=(16,), iters=6)
    problem = golden.prepare(free, [(1, 1)], cfg)
    base = golden.GoldenModel(cfg, problem).run()
    # An event on a node that is already a goal changes nothing but its cycles... and it
    # forces one more sweep, since the sweep it lands in counts as changed.
    late = golden.GoldenModel(cfg, problem, [golden.Event(0, "set_goal", 1, 1)]).run()
    assert np.array_equal(late.values, base.values)
    assert late.cycles >= base.cycles + cfg.event_cycles()
    with pytest.raises(ValueError, match="unknown event kind"):
        golden.Event(0, "teleport", 1, 1)
