"""The node's stuck flag ("all four neighbours equal", ``hdl/node.py``) against the golden
stuck definition ("no strictly greater neighbour", :func:`sim.golden.update.stuck`).

The control reads the flags only in a converged sweep. The proof in ``hdl/node.py`` says that
the two agree for every node that did not change; here that is checked on whole runs of the
golden model's schedule (blocks, early stop, border storage, increasing precision), many
maps, precisions 8..255:

- in every visit whose first iteration changed nothing (every visit of a converged sweep is
  one), node by node on the block with its border values, as the hardware sees it;
- every visit of a converged sweep is such a visit, and at the last one the count of flagged
  nodes over all blocks is the model's stuck count (what decides completion).

The RTL side of the flag is checked node by node in ``tests/test_node.py``,
``tests/test_cluster.py`` and ``tests/test_array.py``.
"""

import numpy as np
import pytest

import sim.golden.bignum as bignum
from hdl.params import HarmonicConfig
from sim.golden import GoldenModel, Problem, prepare
from sim.golden.update import stuck as golden_stuck
from sim.maps import generators


def equal_flag(grid: np.ndarray, const: np.ndarray) -> np.ndarray:
    """The node's flag on a padded digit grid: free, and all four neighbours equal to it."""
    centre = grid[:, 1:-1, 1:-1]
    same = (bignum.equal(grid[:, :-2, 1:-1], centre) & bignum.equal(grid[:, 2:, 1:-1], centre)
            & bignum.equal(grid[:, 1:-1, :-2], centre) & bignum.equal(grid[:, 1:-1, 2:], centre))
    return ~const & same


def block_grid(model, block: int) -> tuple[np.ndarray, np.ndarray]:
    """A block's values with its border storage around them, and its constant flags."""
    c = model.config
    bi, bj = divmod(block, c.blocks[1])
    rs = slice(bi * c.rows, (bi + 1) * c.rows)
    cs = slice(bj * c.cols, (bj + 1) * c.cols)
    L = model.values.shape[0]
    grid = np.zeros((L, c.rows + 2, c.cols + 2), dtype=np.uint64)
    grid[:, 1:-1, 1:-1] = model.values[:, rs, cs]
    grid[:, 0, 1:-1] = model.north[:, bi, bj]
    grid[:, -1, 1:-1] = model.south[:, bi, bj]
    grid[:, 1:-1, 0] = model.west[:, bi, bj]
    grid[:, 1:-1, -1] = model.east[:, bi, bj]
    return grid, model.const[rs, cs]


def check_run(config, free, goals, *, keep_unreachable=False):
    """Run the golden model, checking the flag; return counts of what was checked.

    With ``keep_unreachable`` the free cells no goal reaches stay free (no :func:`prepare`),
    so they stay stuck at every precision.
    """
    if keep_unreachable:
        const = ~free
        sat = np.zeros(free.shape, dtype=bool)
        for x, y in goals:
            const[y, x] = sat[y, x] = True
        problem = Problem(const, sat, const.shape, np.zeros_like(const), list(goals))
    else:
        problem = prepare(free, goals, config)
    seen = {"visits": 0, "sweeps": 0, "flagged": 0, "stuck": 0}
    sweep_flags = []

    def on_visit(model, block, iterations, changed):
        if changed:
            sweep_flags.append(None)
            return
        # The first iteration changed nothing, so the block after the visit is its input.
        grid, const = block_grid(model, block)
        flag, ref = equal_flag(grid, const), golden_stuck(grid, const)
        assert np.array_equal(flag, ref), f"block {block} at p={model.precision}"
        seen["visits"] += 1
        sweep_flags.append(int(flag.sum()))

    def progress(model):
        flags = sweep_flags[-config.n_blocks:]
        sweep_flags.clear()
        if not model.sweep_changed:
            assert None not in flags
            seen["sweeps"] += 1
            seen["flagged"] += sum(flags)
            seen["last"] = sum(flags)

    r = GoldenModel(config, problem, on_visit=on_visit, progress=progress).run()
    # The run ended at a converged sweep: its flags are the model's stuck count.
    assert seen["last"] == r.stuck
    seen["stuck"] = r.stuck
    return seen


SHAPE = (12, 24)


def config_for(schedule):
    """2x2 blocks of 6x12 nodes (2x2 clusters each), one level per schedule entry."""
    return HarmonicConfig(array=(6, 12), cluster=(3, 6), blocks=(2, 2), pmax=max(schedule),
                          schedule=tuple(schedule), iters=6)


def _maps():
    """Named ``(free, goals)`` of 12x24 (2x2 blocks of 6x12), stuck nodes at low precision."""
    out = {}
    for seed in range(4):
        free = generators.perfect_maze(6, 12, seed=seed).free[:12, :24]
        ys, xs = np.nonzero(free)
        out[f"maze{seed}"] = (free, [(int(xs[0]), int(ys[0]))])
    for seed, density in ((1, 0.15), (2, 0.3), (3, 0.4)):
        free = generators.random_obstacles(*SHAPE, density, seed=seed).free
        ys, xs = np.nonzero(free)
        i = len(xs) // 3
        out[f"random{seed}"] = (free, [(int(xs[i]), int(ys[i]))])
    free = generators.rooms(*SHAPE, 4, seed=5).free
    ys, xs = np.nonzero(free)
    out["rooms"] = (free, [(int(xs[-1]), int(ys[-1]))])
    out["empty"] = (generators.empty_room(*SHAPE).free, [(22, 10)])
    return out


MAPS = _maps()
# (map, schedule): one level at 8 or 12 bits, a short increasing schedule, and up to 255.
CASES = [(name, sched) for name in MAPS for sched in ((8,), (12,), (8, 16, 24, 32))] + [
    ("maze1", (255,)), ("random2", (64, 128, 192, 255)), ("rooms", tuple(range(8, 256, 31)))]


@pytest.mark.parametrize("name,schedule", CASES,
                         ids=[f"{n}-{'-'.join(map(str, s)) if len(s) < 5 else 'arith'}"
                              for n, s in CASES])
def test_flag_is_golden_stuck_at_convergence(name, schedule):
    free, goals = MAPS[name]
    config = config_for(schedule)
    seen = check_run(config, free, goals)
    assert seen["visits"] >= config.n_blocks and seen["sweeps"] >= 1


@pytest.mark.parametrize("name", ["random2", "random3", "rooms"])
def test_flag_with_unreachable_cells(name):
    # Cells no goal reaches stay free: stuck (all-zero neighbourhoods) at every level.
    free, goals = MAPS[name]
    seen = check_run(config_for((8, 16)), free, goals, keep_unreachable=True)
    assert seen["flagged"] > 0 and seen["stuck"] > 0


def test_cases_cover_stuck_nodes():
    # A maze at 8 bits keeps stuck nodes (the flag is 1 somewhere) after the preparation.
    free, goals = MAPS["maze0"]
    low = check_run(config_for((8,)), free, goals)
    assert low["flagged"] > 0 and low["stuck"] > 0


def test_flag_differs_away_from_convergence():
    # A changing node can be a local maximum without equal neighbours: the flag is only the
    # paper's test where the node did not change (why the control reads it only then).
    grid = np.zeros((1, 3, 3), dtype=np.uint64)
    grid[0, 1, 1] = 5
    grid[0, 0, 1], grid[0, 2, 1], grid[0, 1, 0], grid[0, 1, 2] = 2, 3, 4, 4
    const = np.zeros((1, 1), dtype=bool)
    assert golden_stuck(grid, const)[0, 0] and not equal_flag(grid, const)[0, 0]
