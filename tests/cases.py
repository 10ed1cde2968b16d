"""Random cases shared by the tests: small maps, goals and goal/obstacle event mixes; the
command line run in the test's own process (``cli_run``).

``event_case(seed)`` is the one generator of random event mixes: the golden-model property
tests (``test_event_mixes.py``) and the cocotb replays draw the same cases from it, so a
failing seed can be rerun in either (``from cases import event_case``).
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from gen.cli import main

from hdl.params import HarmonicConfig
from sim import golden
from sim.maps import generators

__all__ = ["KINDS", "EventCase", "event_case", "cli_run"]

KINDS = ("set_goal", "clear_goal", "set_obstacle", "clear_obstacle")


@dataclass
class EventCase:
    """A map, its goal, a configuration and events (grid cells, cycles of the counter)."""

    seed: int
    config: HarmonicConfig
    free: np.ndarray
    goals: list
    events: list

    def problem(self) -> golden.Problem:
        return golden.prepare(self.free, self.goals, self.config)


def event_case(seed: int, *, shape=(10, 16), array=(6, 6), blocks=(2, 3),
               schedule=(12, 24, 36), max_events: int = 6, horizon: int = 30000) -> EventCase:
    """A random map of ``shape`` with obstacles, one goal, and 1..``max_events`` events.

    The events are drawn over the whole map: goals set and cleared (a cleared goal is the
    last one set, so goals move), obstacles set on free cells (the robot's unknown obstacle)
    and cleared anywhere, at random cycles in ``[0, horizon)``; ``I`` is random too.
    """
    rng = np.random.default_rng(seed)
    free = generators.random_obstacles(*shape, float(rng.uniform(0.05, 0.2)), seed=seed).free
    ys, xs = np.nonzero(free)
    g = int(rng.integers(0, len(xs)))
    goals = [(int(xs[g]), int(ys[g]))]
    config = HarmonicConfig(array=array, cluster=(3, 6), blocks=blocks, pmax=schedule[-1],
                            schedule=schedule, iters=int(rng.integers(1, 7)))
    events, goals_now = [], list(goals)
    rows, cols = shape
    for _ in range(int(rng.integers(1, max_events + 1))):
        kind = KINDS[int(rng.integers(0, 4))]
        cell = (int(rng.integers(0, cols)), int(rng.integers(0, rows)))
        if kind in ("set_goal", "set_obstacle"):
            i = int(rng.integers(0, len(xs)))
            cell = (int(xs[i]), int(ys[i]))
        if kind == "set_goal":
            goals_now.append(cell)
        elif kind == "clear_goal":
            cell = goals_now.pop() if goals_now else cell
        events.append((int(rng.integers(0, horizon)), kind, *cell))
    events.sort(key=lambda e: e[0])
    return EventCase(seed, config, free, goals,
                     [golden.Event(c, k, x, y) for c, k, x, y in events])


def cli_run(*args) -> SimpleNamespace:
    """``harmonic ARGS`` in this process (no interpreter start per call): ``returncode`` and
    ``stderr`` as :func:`subprocess.run` gives them."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:
            code = exc.code
    return SimpleNamespace(returncode=code, stderr=err.getvalue())
