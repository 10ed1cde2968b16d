"""The planning job: goals and starts on a map, the golden model's run, the robots' paths.

:func:`plan` is what ``harmonic plan`` runs; ``harmonic simulate`` fills the same
:class:`PlanResult` from the simulated hardware's answers, and :func:`sim.planning.outputs.
write_outputs` writes either one. A result holds what SPEC section 7 asks of ``summary.json``,
the potential of the first goal set (for ``potential.npz`` and the picture) and the paths.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from hdl.params import CLOCK_MHZ, HarmonicConfig
from sim import golden
from sim.golden import bignum
from sim.maps import GridMap, Scenario, Window
from sim.planning.trajectory import Path, discrete_path, octile_distance, robot_path

__all__ = ["GoalRun", "PlanResult", "plan", "goal_runs", "spread_starts", "select_scenarios",
           "trace_paths", "path_records", "optimal_lengths", "final_problem"]


def spread_starts(free: np.ndarray, n: int,
                  reachable: np.ndarray | None = None) -> list[tuple[int, int]]:
    """About ``n`` x ``n`` starts spread evenly over the map (the paper's Fig. 1).

    The map is cut into ``n`` x ``n`` equal regions. Without ``reachable``, a region's start is
    its centre cell when that is free. With ``reachable`` (free cells a goal reaches), it is the
    reachable cell nearest the centre, and a region with none has no start: on a robot's map,
    mostly unknown space, the centres would seldom be usable.
    """
    rows, cols = free.shape
    out = []
    if reachable is None:
        for fy in (np.arange(n) + 0.5) / n:
            for fx in (np.arange(n) + 0.5) / n:
                x, y = int(fx * cols), int(fy * rows)
                if free[y, x]:
                    out.append((x, y))
        return out
    ys_edges = np.linspace(0, rows, n + 1).round().astype(int)
    xs_edges = np.linspace(0, cols, n + 1).round().astype(int)
    for i in range(n):
        for j in range(n):
            (y0, y1), (x0, x1) = ys_edges[i:i + 2], xs_edges[j:j + 2]
            ys, xs = np.nonzero(reachable[y0:y1, x0:x1])
            if xs.size:
                k = int(np.argmin((xs + 0.5 - (x1 - x0) / 2) ** 2
                                  + (ys + 0.5 - (y1 - y0) / 2) ** 2))
                out.append((int(xs[k]) + int(x0), int(ys[k]) + int(y0)))
    return out


def select_scenarios(scenarios: Sequence[Scenario], limit: int | None) -> list[Scenario]:
    """At most ``limit`` scenarios, spread evenly over the file so every bucket is sampled."""
    scenarios = list(scenarios)
    if limit is None or len(scenarios) <= limit:
        return scenarios
    picks = np.linspace(0, len(scenarios) - 1, limit).round().astype(int)
    return [scenarios[i] for i in picks]


@dataclass
class GoalRun:
    """One run of the array: a goal set, the starts climbed on its potential, and the optimal
    lengths of those starts that come from scenarios (by index into ``starts``)."""

    goals: list[tuple[int, int]]
    starts: list[tuple[int, int]]
    optimum: dict[int, float] = field(default_factory=dict)


def goal_runs(goals, starts, scenarios) -> list[GoalRun]:
    """One run per goal set: the given goals for every start and scenario start, or, with no
    goals given, one run per distinct scenario goal. Empty when there is no goal at all."""
    goals, starts, scenarios = list(goals), list(starts), list(scenarios)
    if goals:
        optimum = {len(starts) + i: s.optimal_length for i, s in enumerate(scenarios)}
        return [GoalRun(goals, starts + [s.start for s in scenarios], optimum)]
    by_goal: dict = {}
    for s in scenarios:
        by_goal.setdefault(s.goal, []).append(s)
    return [GoalRun([g], [s.start for s in ss], {i: s.optimal_length for i, s in enumerate(ss)})
            for g, ss in by_goal.items()]


def trace_paths(values: np.ndarray, problem: golden.Problem, starts, *,
                decider: Callable | None = None) -> list[tuple[Path, Path]]:
    """Discrete ascent and robot path from every start on map-sized integer ``values``.

    ``decider(x, y)`` gives the robot's decision at a node (default: the golden decision
    function on ``values``). A start in a part of the map that no goal reaches stays put.
    """
    rows, cols = problem.map_shape
    goal = problem.sat[:rows, :cols]
    free = ~problem.const[:rows, :cols] | goal
    out = []
    for s in starts:
        if problem.unreachable[s[1], s[0]]:
            out.append((Path(s), Path(s)))
            continue
        out.append((discrete_path(values, goal, s),
                    robot_path(values, free, goal, s, decider=decider)))
    return out


def path_records(paths, status: str, optimum: dict[int, float],
                 window: Window | None = None) -> list[dict]:
    """The ``paths`` entries of ``summary.json`` (SPEC section 7).

    Cells are the frame's (``window``: the original map's, with the crop's offset added);
    maps with a world frame add ``world``: start, goal, robot path and its length in metres.
    ``optimum`` gives the optimal length of a path by index (a scenario's, or
    :func:`optimal_lengths`).
    """
    place = window.to_frame if window is not None else (lambda c: c)

    def cell(c):
        return list(place(c)) if c else None

    records = []
    for i, (dp, rp) in enumerate(paths):
        robot = rp.as_dict()
        robot["start"], robot["goal"] = cell(rp.start), cell(rp.goal)
        rec = {"start": cell(dp.start), "reached": dp.reached, "goal": cell(dp.goal),
               "discrete_steps": len(dp.points) - 1, "robot": robot, "status": status}
        if i in optimum:
            rec["optimal_length"] = optimum[i]
            if rp.reached and optimum[i] > 0:
                rec["length_ratio"] = round(rp.length / optimum[i], 4)
        if window is not None and window.grid.has_world:
            rec["world"] = _world_record(window, dp, rp)
        records.append(rec)
    return records


def _world_record(window: Window, dp: Path, rp: Path) -> dict:
    def metres(px, py):
        return [round(v, 4) for v in window.world(px, py)]
    return {"start": metres(dp.start[0] + 0.5, dp.start[1] + 0.5),
            "goal": metres(dp.goal[0] + 0.5, dp.goal[1] + 0.5) if dp.goal else None,
            "robot_length_m": round(rp.length * window.grid.resolution, 4),
            "robot_path": [metres(px, py) for px, py in rp.points]}


def optimal_lengths(problem: golden.Problem, run: GoalRun) -> dict[int, float]:
    """``run.optimum`` completed with the octile distance to the nearest goal for the starts
    that have no scenario's optimum (MovingAI's rules, :func:`octile_distance`)."""
    optimum = dict(run.optimum)
    missing = [i for i in range(len(run.starts)) if i not in optimum]
    if missing:
        rows, cols = problem.map_shape
        dist = octile_distance(~problem.const[:rows, :cols] | problem.sat[:rows, :cols],
                               problem.goals)
        for i in missing:
            x, y = run.starts[i]
            if np.isfinite(dist[y, x]):
                optimum[i] = round(float(dist[y, x]), 4)
    return optimum


def final_problem(problem: golden.Problem, model: golden.GoldenModel) -> golden.Problem:
    """``problem`` with the constants and goals the model's run ended with (after its
    events; the same problem when there were none)."""
    rows, cols = problem.map_shape
    if np.array_equal(model.const, problem.const) and np.array_equal(model.sat, problem.sat):
        return problem
    goal = model.const & model.sat
    goals = [(int(x), int(y)) for y, x in zip(*np.nonzero(goal[:rows, :cols]))]
    return golden.Problem(model.const.copy(), model.sat.copy(), problem.map_shape,
                          problem.unreachable & model.const[:rows, :cols], goals)


@dataclass
class PlanResult:
    """What ``plan`` and ``simulate`` write (``summary.json``, ``potential.npz``, picture).

    Attributes
    ----------
    map : str
        The map as given on the command line.
    grid : GridMap
    config : HarmonicConfig
    problem : golden.Problem
        The problem of the first goal set (the potential written and drawn is its).
    status : str
        ``"complete"`` if every run completed, else ``"incomplete"``.
    precision, stuck : int
        Of the first run.
    sweeps, block_iterations, cycles : int
        Summed over the runs (``cycles`` are clock cycles of the hardware or its model).
    values : ndarray
        Digits of the first run's potential, map-sized, at ``precision``.
    records : list of dict
        The paths' entries of ``summary.json``, every run's.
    drawn : list of Path
        The robot paths of the first run, for the picture.
    runs : int
        Goal sets run.
    golden_seconds : float
        Wall time of the golden model.
    extra : dict
        Keys a command adds to ``summary.json`` (``simulate``: simulator, match, ...).
    window : Window, optional
        Where ``grid`` sits in the map given (resampled, cropped); default the whole of it.
    auto : dict, optional
        How the configuration was chosen (:meth:`sim.planning.autoconfig.Choice.as_dict`),
        recorded as ``config["auto"]``.
    events_applied, events_held : int
        Goal/obstacle events applied and held (``--events``), summed over the runs.
    """

    map: str
    grid: GridMap
    config: HarmonicConfig
    problem: golden.Problem
    status: str
    precision: int
    sweeps: int
    block_iterations: int
    cycles: int
    stuck: int
    values: np.ndarray
    records: list
    drawn: list
    runs: int = 1
    golden_seconds: float = 0.0
    extra: dict = field(default_factory=dict)
    window: Window | None = None
    auto: dict | None = None
    events_applied: int = 0
    events_held: int = 0

    @property
    def reached(self) -> int:
        return sum(r["reached"] for r in self.records)

    @property
    def frame(self) -> Window:
        """:attr:`window`, or the whole grid when there is none."""
        return self.window if self.window is not None else Window.of(self.grid)

    def summary(self) -> dict:
        """``summary.json``: the keys of SPEC section 7, then :attr:`extra`."""
        ratios = [r["length_ratio"] for r in self.records if "length_ratio" in r]
        frame = self.frame
        config = self.config.as_dict()
        config["auto"] = self.auto
        out = {
            "map": self.map,
            "map_shape": [frame.frame.rows, frame.frame.cols],
            "frame": frame.as_dict(),
            "status": self.status,
            "precision": self.precision,
            "schedule": list(self.config.schedule),
            "sweeps": self.sweeps,
            "block_iterations": self.block_iterations,
            "cycles": self.cycles,
            f"hardware_seconds_at_{CLOCK_MHZ}MHz": self.cycles / (CLOCK_MHZ * 1e6),
            "golden_seconds": round(self.golden_seconds, 3),
            "free": self.problem.n_free,
            "unreachable": int(self.problem.unreachable.sum()) + frame.free_outside,
            "stuck": self.stuck,
            "goals": [list(frame.to_frame(g)) for g in self.problem.goals],
            "runs": self.runs,
            "paths": self.records,
            "reached": self.reached,
            "robot_reached": sum(r["robot"]["reached"] for r in self.records),
            "path_length_ratio": round(float(np.mean(ratios)), 4) if ratios else None,
            "events_applied": self.events_applied,
            "events_held": self.events_held,
            "config": config,
        }
        if frame.grid.has_world:
            out["goals_world"] = [[round(v, 4) for v in frame.world(x + 0.5, y + 0.5)]
                                  for x, y in self.problem.goals]
        out.update(self.extra)
        return out


def plan(config: HarmonicConfig, grid: GridMap, runs: Sequence[GoalRun], *, map_name: str,
         progress: Callable | None = None,
         on_run: Callable[[GoalRun, golden.Result, float], None] | None = None,
         window: Window | None = None, auto: dict | None = None,
         events: Sequence[golden.Event] = ()) -> PlanResult:
    """Run the golden model for every goal set and climb its potential from the starts.

    Parameters
    ----------
    grid : GridMap
        The grid computed (``window.grid`` when there is a window).
    runs : sequence of GoalRun
        At least one (:func:`goal_runs`), in ``grid``'s cells.
    progress : callable, optional
        Passed to :class:`sim.golden.GoldenModel` (called after every sweep).
    on_run : callable, optional
        Called after each run with the run, its result and its wall time.
    window, auto : optional
        Kept in the result (:class:`PlanResult`).
    events : sequence of golden.Event, optional
        Goal/obstacle changes in ``grid``'s cells, replayed in every run; the potential the
        paths climb is the one the run ends with.

    Raises
    ------
    ValueError
        If the map does not fit the configuration or a goal is unusable (one line).
    """
    if not runs:
        raise ValueError("no goal: give --goal X,Y (or G cells in the map, or --scen FILE)")
    rows, cols = grid.free.shape
    first = None
    records: list = []
    totals = {"sweeps": 0, "block_iterations": 0, "cycles": 0, "events_applied": 0,
              "events_held": 0}
    seconds = 0.0
    statuses = set()
    for run in runs:
        problem = golden.prepare(grid.free, run.goals, config)
        t0 = time.perf_counter()
        model = golden.GoldenModel(config, problem, events, progress=progress)
        result = model.run()
        dt = time.perf_counter() - t0
        problem = final_problem(problem, model)
        seconds += dt
        for k in totals:
            totals[k] += getattr(result, k)
        values = result.values[:, :rows, :cols]
        paths = trace_paths(bignum.to_ints(values), problem, run.starts)
        records += path_records(paths, result.status, optimal_lengths(problem, run), window)
        statuses.add(result.status)
        if first is None:
            first = (problem, result, values, [rp for _, rp in paths])
        if on_run is not None:
            on_run(run, result, dt)
    problem, result, values, drawn = first
    return PlanResult(
        map=map_name, grid=grid, config=config, problem=problem,
        status="complete" if statuses == {"complete"} else "incomplete",
        precision=result.precision, stuck=result.stuck, values=values, records=records,
        drawn=drawn, runs=len(runs), golden_seconds=seconds, window=window, auto=auto, **totals)
