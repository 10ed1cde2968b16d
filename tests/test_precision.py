"""The precision finder (exact, against a scan of every precision) and the automatic choice of
blocks, pmax and schedule."""

from __future__ import annotations

import numpy as np
import pytest

from hdl.params import MIN_PRECISION, HarmonicConfig, arithmetic_schedule
from sim import golden
from sim.maps import generators, load_map
from sim.planning.autoconfig import FitError, choose_config
from sim.planning.precision import find_precision, least_fixed_point, one_block_problem

MAPS = "examples/maps"


def _stuck_from_zero(problem, p: int) -> int:
    """Stuck nodes of plain Jacobi from zero at ``p``: the reference, no warm start."""
    values, _ = golden.jacobi(problem.const, problem.sat, p)
    return int(golden.stuck_mask(values, problem.const, p).sum())


def _text(name):
    grid = load_map(f"{MAPS}/{name}.txt")
    return grid.free, grid.goals


CASES = {
    "corridor-1x20": lambda: _text("corridor-1x20"),
    "two-rooms": lambda: _text("two-rooms"),
    "room-3x3": lambda: _text("room-3x3"),
    "maze": lambda: (generators.perfect_maze(3, 4, seed=2).free, [(1, 1)]),
    "rooms, two goals": lambda: (generators.rooms(13, 16, 4, seed=1).free, [(1, 1), (14, 11)]),
    "random": lambda: (generators.random_obstacles(10, 12, 0.2, seed=4).free, None),
}


@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_finder_agrees_with_a_scan_of_every_precision(case):
    free, goals = CASES[case]()
    if goals is None:
        ys, xs = np.nonzero(free)
        goals = [(int(xs[len(xs) // 2]), int(ys[len(ys) // 2]))]
    problem = one_block_problem(free, goals)
    scan = MIN_PRECISION
    while _stuck_from_zero(problem, scan):
        scan += 1
    found = find_precision(free, goals)
    assert found.precision == scan
    assert found.stuck[scan] == 0
    if scan > MIN_PRECISION:
        below = _stuck_from_zero(problem, scan - 1)
        assert found.stuck_below == found.stuck[scan - 1] == below > 0
    assert all(n > 0 for p, n in found.stuck.items() if p < scan)
    assert found.as_dict()["precision"] == scan


def test_finder_limit_and_warm_start():
    free, goals = _text("corridor-1x20")
    found = find_precision(free, goals, limit=12)
    assert found.precision is None and max(found.stuck) == 12 and found.stuck[12] > 0
    problem = one_block_problem(free, goals)
    low, _ = golden.jacobi(problem.const, problem.sat, 9)
    warm, _ = least_fixed_point(problem.const, problem.sat, 15, below=(low, 9))
    cold, _ = golden.jacobi(problem.const, problem.sat, 15)
    assert np.array_equal(warm, cold)
    with pytest.raises(ValueError, match="below the lowest"):
        find_precision(free, goals, limit=3)


# -- automatic configuration ------------------------------------------------------------------
def _never(limit):
    raise AssertionError("the precision finder should not run")


def test_a_map_that_fits_keeps_the_default():
    choice = choose_config((60, 80), needed=_never)
    assert choice.config == HarmonicConfig(blocks=(1, 2))
    assert choice.chosen == ("blocks",) and "default pmax 255 fits" in choice.reason
    assert choice.as_dict()["ram_words"] == 2 * 256


def test_a_map_that_does_not_fit_gets_pmax_and_a_schedule_that_ends_where_it_completes():
    asked = []

    def needed(limit):
        asked.append(limit)
        return 27

    choice = choose_config((384, 384), needed=needed)  # 6x6 blocks of 66x72
    c = choice.config
    assert asked == [27] and c.blocks == (6, 6) and c.pmax == 27
    assert c.n_blocks * (c.pmax + 1) <= 1024
    # The levels start at the array's lowest precision (its pipeline's decision cycle).
    assert c.schedule == arithmetic_schedule(27, minimum=c.lowest_precision)
    assert c.schedule == (12, 14, 17, 21, 24, 27)
    assert choice.needed == 27
    assert set(choice.chosen) == {"blocks", "pmax", "schedule"}
    assert "6x6 blocks" in choice.reason and "27 bits" in choice.reason
    # Room for more bits than needed: pmax takes the room, the schedule stops at the need.
    roomy = choose_config((200, 200), needed=lambda limit: 40).config
    assert roomy.blocks == (4, 3) and roomy.pmax == 1024 // 12 - 1
    assert roomy.schedule[-1] == 40


def test_flags_override_the_automatic_choice():
    given = choose_config((384, 384), pmax=20, needed=_never).config
    assert given.pmax == 20 and given.schedule == arithmetic_schedule(20, minimum=12)
    levels = choose_config((384, 384), schedule=(13, 16, 24), needed=_never)
    assert levels.config.pmax == 27 and levels.config.schedule == (13, 16, 24)
    big = choose_config((384, 384), array=(132, 144), needed=lambda limit: 50).config
    assert big.blocks == (3, 3) and big.pmax == 112 and big.schedule[-1] == 50
    blocks = choose_config((60, 80), blocks=(4, 4), needed=lambda limit: 30).config
    assert blocks.blocks == (4, 4) and blocks.pmax == 63 and blocks.schedule[-1] == 30
    auto = choose_config((60, 80), schedule="auto", needed=lambda limit: 24)
    assert auto.config.pmax == 255 and auto.config.schedule == arithmetic_schedule(24, minimum=12)
    with pytest.raises(ValueError, match="1024"):
        choose_config((60, 80), blocks=(2, 2), pmax=300, needed=_never)


def test_a_map_that_cannot_be_made_to_fit_says_what_would():
    with pytest.raises(FitError, match=r"still has stuck nodes: give a larger --array "
                                       r"\(192x192 takes it in 2x2 blocks"):
        choose_config((384, 384), needed=lambda limit: None)
    with pytest.raises(FitError,
                       match=r"even at the array's lowest precision, 12 bits: .*--scale 8"):
        choose_config((1000, 1000), needed=_never)
