"""The robot in the loop: the decision module steers a robot while the array computes.

:class:`RobotLoop` replays, on the golden model, what ``harmonic run`` does on the hardware:
the array starts from the map it is given, and a robot controller (host software) acts at
regular *ticks* of the clock:

- it senses the cells within ``sensor`` cells of its position (cell centres): a cell that is
  an obstacle in the true world but not in the robot's map becomes a ``set_obstacle`` event,
  a cell free in the world but blocked in the map a ``clear_obstacle`` event, sent at once;
- it reads the latest decision of the decision module and, if that decision was computed
  after its last move (from a pass that started after the position was written), moves
  ``step`` cells along it (the speed ``V`` cells per 1,000 cycles sets the tick period), or
  slides along the larger component where the step would enter a known obstacle (never into
  one, never cutting a corner); it then writes its new fixed-point position.

Timing (``docs/architecture.md``): while the array runs, the robot's clock is the cycle
counter (plus the time the array spent stopped before); a decision of a pass that starts at
counter ``S`` can be read from ``S + p + DECISION_READ`` on; an event sent at counter ``t``
enters the event FIFO with cycle ``t``; a position written at ``t`` is used by the passes
that start after ``t``. When the array is stopped, the controller asks for a decision on
request at each tick (the read-only pass), and time jumps from tick to tick (no idle clock is
simulated); an event then restarts the array at the cycle count it stopped at. File events
(``--events``) are given in the robot's clock.

The loop ends when the robot's node is a goal (``reached``), when it can no longer move while
the array is stopped (no direction, or every move blocked), or at ``max_cycles``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from hdl.decision import DECISION_LATENCY
from hdl.params import CLOCK_MHZ, POSITION_FRACTION, HarmonicConfig
from hdl.top import WINDOW_LATENCY
from sim import golden
from sim.golden import bignum
from sim.golden.decision import decide, position
from sim.planning.trajectory import octile_distance

__all__ = ["STEP", "DEFAULT_SPEED", "DEFAULT_SENSOR", "DECISION_READ", "tick_period",
           "Sample", "SeenEvent", "Frame", "RobotRun", "RobotLoop", "run_summary",
           "hide_obstacles", "run_scenarios", "window_decision", "pass_decision"]

#: Cells the robot moves per tick (the tick period follows from the speed).
STEP = 0.25
#: Default speed in cells per 1,000 clock cycles: a small wheeled robot at 0.5 m/s on 5 cm
#: cells is 10 cells/s, at 150 MHz 6.67e-5 cells per 1,000 cycles (a tick every 25 ms).
DEFAULT_SPEED = 10.0 / (CLOCK_MHZ * 1e6) * 1000
#: Default sensor range in cells.
DEFAULT_SENSOR = 3.0
#: Cycles from a pass's first cycle to the first one in which its decision can be read,
#: less the precision: the control bus's register stage (the nodes run behind the FSM), the
#: window's registers, the decision module's latency after the last bit, one cycle for the
#: result register.
DECISION_READ = HarmonicConfig.BUS_LATENCY + WINDOW_LATENCY + DECISION_LATENCY + 1
#: Most animation frames kept.
MAX_FRAMES = 60

_ONE = 1 << POSITION_FRACTION


def tick_period(speed: float, step: float = STEP) -> int:
    """Cycles between two ticks of the robot controller at ``speed`` cells per 1,000 cycles.

    Raises
    ------
    ValueError
        If ``speed`` is not positive.
    """
    if not speed > 0:
        raise ValueError(f"speed {speed!r}: must be positive (cells per 1000 cycles)")
    return max(1, round(1000 * step / speed))


@dataclass(frozen=True)
class Sample:
    """One row of ``trajectory.csv``: the robot's clock, its fixed-point position, the
    decision it moved along (``None`` at the start and where it did not use one)."""

    cycle: int
    x_fixed: int
    y_fixed: int
    direction: tuple[int, int] | None

    @property
    def x(self) -> float:
        return self.x_fixed / _ONE

    @property
    def y(self) -> float:
        return self.y_fixed / _ONE

    @property
    def degrees(self) -> float | None:
        """Direction counter-clockwise from east (north is 90: rows grow downwards)."""
        if self.direction is None:
            return None
        return math.degrees(math.atan2(-self.direction[1], self.direction[0]))


@dataclass(frozen=True)
class SeenEvent:
    """An event the host sent: the robot's clock, the counter cycle the design got it at,
    what and where (grid cells), and where it came from (``sensor`` or ``file``)."""

    time: int
    cycle: int
    kind: str
    x: int
    y: int
    source: str

    def as_dict(self, offset=(0, 0)) -> dict:
        return {"time": self.time, "cycle": self.cycle, "kind": self.kind,
                "x": self.x + offset[0], "y": self.y + offset[1], "source": self.source}


@dataclass
class Frame:
    """A picture of the loop for the animation: log2 potential, robot position, clock."""

    time: int
    log2: np.ndarray
    precision: int
    x: float
    y: float


@dataclass
class RobotRun:
    """What a loop ends with.

    Attributes
    ----------
    reached : bool
    reason : str
        Why the loop ended, one line.
    time : int
        The robot's clock at the end (cycles; idle time included).
    samples : list of Sample
    events : list of SeenEvent
    result : golden.Result
        Counters and values of the array at the end (``status`` ``"running"`` if the robot
        arrived while the array was still computing).
    const, sat : ndarray of bool
        The array's map at the end (environment-sized).
    first_convergence : int or None
        Counter cycles when the array first stopped (the plan alone, for comparison).
    frames : list of Frame
    period : int
        Cycles between ticks.
    """

    reached: bool
    reason: str
    time: int
    samples: list
    events: list
    result: golden.Result
    const: np.ndarray
    sat: np.ndarray
    first_convergence: int | None
    frames: list
    period: int
    goal: tuple[int, int] | None = None

    @property
    def length(self) -> float:
        """Path length in cells."""
        pts = np.array([(s.x, s.y) for s in self.samples], dtype=float)
        if len(pts) < 2:
            return 0.0
        return float(np.hypot(*np.diff(pts, axis=0).T).sum())

    @property
    def seconds(self) -> float:
        return self.time / (CLOCK_MHZ * 1e6)


def window_decision(padded: np.ndarray, lx: int, ly: int):
    """The decision module on the window of local node ``(lx, ly)`` of a padded block."""
    v = bignum.to_ints(padded[:, ly:ly + 3, lx:lx + 3])
    return decide(v[1, 1], v[1, 2], v[0, 1], v[1, 0], v[2, 1])


def pass_decision(config: HarmonicConfig, block: int, padded: np.ndarray, cycle: int,
                  precision: int, x_fixed: int, y_fixed: int):
    """The decision a pass over ``block`` starting at counter ``cycle`` makes for a robot at
    ``(x_fixed, y_fixed)``: ``(ready, decision)``, ``ready`` the first counter value at which
    a host read of ``DECISION`` returns it; ``None`` when the robot is in another block."""
    blk, lx, ly = position(x_fixed, y_fixed, config)
    if blk != block:
        return None
    return cycle + precision + DECISION_READ, window_decision(padded, lx, ly)


class _Stop(Exception):
    """The robot is done (raised from the model's hooks to end its run there)."""


@dataclass
class _Pending:
    time: int
    kind: str
    x: int
    y: int


class RobotLoop:
    """The robot controller on the golden model (see the module's description).

    Parameters
    ----------
    config : HarmonicConfig
    problem : golden.Problem
        The map the array starts from (grid cells).
    start : (int, int)
        The robot's start cell (it starts at the cell's centre).
    world : ndarray of bool, optional
        Free cells of the true world (grid-sized); default the map itself.
    speed : float
        Cells per 1,000 cycles.
    sensor : float
        Range of the sensor in cells.
    events : sequence of golden.Event, optional
        File events, their ``cycle`` in the robot's clock.
    max_cycles : int, optional
        Robot clock limit (default: 16 ticks per cell of the grid plus 1,000 iterations at
        pmax per cell).
    """

    def __init__(self, config: HarmonicConfig, problem: golden.Problem, start, *,
                 world: np.ndarray | None = None, speed: float = DEFAULT_SPEED,
                 sensor: float = DEFAULT_SENSOR, events: Sequence[golden.Event] = (),
                 max_cycles: int | None = None, max_sweeps: int = 10_000_000):
        rows, cols = problem.map_shape
        self.config = config
        self.period = tick_period(speed)
        self.step = self.period * speed / 1000
        self.sensor = float(sensor)
        env = config.env_shape
        # The robot's map: what the array holds (outside the grid: obstacle), then what it saw.
        self.blocked = problem.const & ~problem.sat
        self.world = ~self.blocked
        if world is not None:
            self.world = np.zeros(env, dtype=bool)
            self.world[:rows, :cols] = world
        self.map_shape = (rows, cols)
        self.x = start[0] * _ONE + _ONE // 2
        self.y = start[1] * _ONE + _ONE // 2
        # Default: 16 ticks per cell of driving, and room for the array to compute.
        self.max_cycles = max_cycles if max_cycles is not None else \
            16 * rows * cols * self.period + 1000 * rows * cols * (config.pmax + 2)
        self.file_events = [_Pending(e.cycle, e.kind, e.x, e.y) for e in events]
        self.model = golden.GoldenModel(config, problem, on_boundary=self._on_boundary,
                                        on_pass=self._on_pass, progress=self._on_sweep,
                                        max_sweeps=max_sweeps)
        self.idle = 0              # robot clock minus counter
        self.next_tick = self.period
        self.last_move = -1        # counter cycle of the last position write
        self.decisions: list = []  # (readable from cycle, pass start, decision)
        self.samples = [Sample(0, self.x, self.y, None)]
        self.seen: list[SeenEvent] = []
        self.frames: list[Frame] = []
        self.reason = ""
        self.reached = False
        self.goal = None
        self.end_time = 0

    # -- the robot's node and moves ---------------------------------------------------------
    @property
    def node(self) -> tuple[int, int]:
        return self.x >> POSITION_FRACTION, self.y >> POSITION_FRACTION

    def _free(self, x_fixed: int, y_fixed: int) -> bool:
        rows, cols = self.map_shape
        cx, cy = x_fixed >> POSITION_FRACTION, y_fixed >> POSITION_FRACTION
        if not (0 <= cx < cols and 0 <= cy < rows) or x_fixed < 0 or y_fixed < 0:
            return False
        if self.blocked[cy, cx]:
            return False
        x, y = self.node
        # No corner cutting through a diagonal obstacle.
        return (cx, cy) == (x, y) or cx == x or cy == y or not (
            self.blocked[y, cx] and self.blocked[cy, x])

    def _move(self, d) -> bool:
        """One step along the decision ``d`` (or a slide along its larger component)."""
        norm = math.hypot(d.dx, d.dy)
        sx = round(self.step * d.dx / norm * _ONE)
        sy = round(self.step * d.dy / norm * _ONE)
        size = round(self.step * _ONE)
        slides = sorted([(abs(sx), (int(math.copysign(size, sx)), 0)),
                         (abs(sy), (0, int(math.copysign(size, sy))))], key=lambda c: -c[0])
        tries = [(sx, sy)] + [mv for magnitude, mv in slides if magnitude > 0]
        for mx, my in tries:
            if (mx or my) and self._free(self.x + mx, self.y + my):
                self.x, self.y = self.x + mx, self.y + my
                return True
        return False

    def _sense(self) -> list[tuple[str, int, int]]:
        """Cells within the sensor's range that differ between the world and the map."""
        rows, cols = self.map_shape
        px, py = self.x / _ONE, self.y / _ONE
        r = self.sensor
        out = []
        for cy in range(max(0, int(py - r) - 1), min(rows, int(py + r) + 2)):
            for cx in range(max(0, int(px - r) - 1), min(cols, int(px + r) + 2)):
                if (cx + 0.5 - px) ** 2 + (cy + 0.5 - py) ** 2 > r * r:
                    continue
                if self.world[cy, cx] and self.blocked[cy, cx]:
                    self.blocked[cy, cx] = False
                    out.append(("clear_obstacle", cx, cy))
                elif not self.world[cy, cx] and not self.blocked[cy, cx] \
                        and not self.model.sat[cy, cx]:
                    self.blocked[cy, cx] = True
                    out.append(("set_obstacle", cx, cy))
        return out

    # -- one tick of the controller -----------------------------------------------------------
    def _at_goal(self) -> bool:
        x, y = self.node
        return bool(self.model.const[y, x] and self.model.sat[y, x])

    def _tick(self, time: int, counter: int | None, d) -> list[tuple[str, int, int]]:
        """The tick at robot clock ``time`` (``counter`` while the array runs, else
        ``None``) with the decision ``d`` (``None``: no fresh one). Returns the events to
        send."""
        if self._at_goal():
            self._finish(time, "reached the goal", reached=True)
        if time > self.max_cycles:
            self._finish(time, f"cycle limit {self.max_cycles} reached")
        sensed = self._sense()
        moved = False
        if d is not None and d.valid:
            moved = self._move(d)
            if moved:
                self.samples.append(Sample(time, self.x, self.y, (d.dx, d.dy)))
                self.last_move = counter if counter is not None else -1
        if counter is None and not moved and not sensed:
            x, y = self.node
            if d is None or not d.valid:
                self._finish(time, f"cannot move: no direction at {x},{y} (no ascent of the "
                                   "potential: no path to a goal in the map as known)")
            self._finish(time, f"cannot move: every step from {x},{y} enters a known obstacle")
        if moved and self._at_goal():
            self._finish(time, "reached the goal", reached=True)
        return sensed

    def _finish(self, time: int, reason: str, *, reached: bool = False):
        self.reason, self.reached, self.end_time = reason, reached, time
        if reached:
            self.goal = self.node
        raise _Stop()

    # -- hooks of the running model -------------------------------------------------------
    def _latest(self, counter: int):
        """The latest decision readable at ``counter``, if computed after the last move."""
        best = None
        for ready, start, d in reversed(self.decisions):
            if ready <= counter:
                best = (start, d)
                break
        if best is None or best[0] <= self.last_move:
            return None
        return best[1]

    def _send(self, time: int, cycle: int, kind: str, x: int, y: int, source: str):
        self.model.add_event(golden.Event(cycle, kind, x, y))
        self.seen.append(SeenEvent(time, cycle, kind, x, y, source))

    def _catch_up(self, now: int):
        """Every tick and file event before counter cycle ``now`` (the array running)."""
        while True:
            tick = self.next_tick - self.idle
            ev = self.file_events[0].time - self.idle if self.file_events else None
            if ev is not None and ev <= tick and ev < now:
                e = self.file_events.pop(0)
                self._send(e.time, ev, e.kind, e.x, e.y, "file")
                continue
            if tick >= now:
                return
            self.next_tick += self.period
            for kind, x, y in self._tick(tick + self.idle, tick, self._latest(tick)):
                self._send(tick + self.idle, tick, kind, x, y, "sensor")

    def _on_boundary(self, model):
        self._catch_up(model.cycles)

    def _on_pass(self, model, block, padded, cycle):
        self._catch_up(cycle)
        made = pass_decision(self.config, block, padded, cycle, model.precision, self.x,
                             self.y)
        if made is not None:
            self.decisions.append((made[0], cycle, made[1]))
            del self.decisions[:-4]

    def _on_sweep(self, model):
        self._frame(self.next_tick - self.period)

    @staticmethod
    def _decide(padded, lx, ly):
        return window_decision(padded, lx, ly)

    def _frame(self, time: int):
        m = self.model
        self.frames.append(Frame(time, bignum.log2(m.values, m.precision), m.precision,
                                 self.x / _ONE, self.y / _ONE))
        if len(self.frames) > 2 * MAX_FRAMES:
            self.frames = self.frames[::2]

    # -- the loop -------------------------------------------------------------------------
    def run(self) -> RobotRun:
        """Run the loop to its end."""
        m = self.model
        status, first = "running", None
        try:
            status = m.start()
            while True:
                first = m.cycles if first is None else first
                self._catch_up(m.cycles)   # ticks between the last pass and the stop
                if m.pending:
                    status = "running"
                    status = m.resume()
                    continue
                if self._idle_tick():
                    status = "running"
                    status = m.resume()
        except _Stop:
            pass
        self._frame(self.end_time)
        result = m.result(status)
        return RobotRun(self.reached, self.reason, self.end_time, self.samples, self.seen,
                        result, m.const.copy(), m.sat.copy(), first, self.frames, self.period,
                        self.goal)

    def _idle_tick(self) -> bool:
        """The array is stopped: the next tick or file event; True if it sent events (the
        array restarts)."""
        m = self.model
        stopped = m.cycles
        if self.file_events and self.file_events[0].time <= self.next_tick:
            e = self.file_events.pop(0)
            self.idle = max(self.idle, e.time - stopped)
            self._send(e.time, stopped, e.kind, e.x, e.y, "file")
            return True
        time = self.next_tick
        self.next_tick += self.period
        blk, lx, ly = position(self.x, self.y, self.config)
        d = self._decide(m.padded_block(blk), lx, ly)    # on request: read-only pass
        sensed = self._tick(time, None, d)
        if len(self.samples) % 8 == 0:
            self._frame(time)
        if not sensed:
            return False
        self.idle = time - stopped
        for kind, x, y in sensed:
            self._send(time, stopped, kind, x, y, "sensor")
        return True


def run_summary(run: RobotRun, *, map_name: str, world_name: str | None, window,
                config: HarmonicConfig, start, world_free: np.ndarray, speed: float,
                sensor: float, auto: dict | None = None) -> dict:
    """``summary.json`` of ``harmonic run``: the end, the drive, the array, the events.

    Cells are the frame's (the map's, or the coarse grid's); ``path_length_ratio`` is the
    driven length over the shortest 8-connected path (MovingAI rules) from the start to the
    goals of the end in the true world (``None`` when the world does not connect them).
    """
    rows, cols = window.grid.free.shape
    ox, oy = window.offset
    goal = run.const[:rows, :cols] & run.sat[:rows, :cols]
    goals = [(int(x), int(y)) for y, x in zip(*np.nonzero(goal))]
    optimum = None
    if goals:
        dist = octile_distance(world_free | goal, goals)[start[1], start[0]]
        optimum = round(float(dist), 4) if np.isfinite(dist) else None
    length = run.length
    res = window.grid.resolution if window.grid.has_world else None
    cfg = config.as_dict()
    cfg["auto"] = auto
    r = run.result
    return {
        "map": map_name, "world": world_name, "frame": window.as_dict(),
        "reached": run.reached, "reason": run.reason,
        "cycles": run.time, f"seconds_at_{CLOCK_MHZ}MHz": run.seconds,
        "start": [start[0] + ox, start[1] + oy],
        "goal": [run.goal[0] + ox, run.goal[1] + oy] if run.goal else None,
        "goals": [[x + ox, y + oy] for x, y in goals],
        "path_length": round(length, 4),
        "path_length_m": round(length * res, 4) if res else None,
        "optimal_length": optimum,
        "path_length_ratio": round(length / optimum, 4) if run.reached and optimum else None,
        "moves": len(run.samples) - 1,
        "speed_cells_per_1000_cycles": speed, "sensor_cells": sensor,
        "tick_cycles": run.period,
        "events_seen": len(run.events),
        "events": [e.as_dict((ox, oy)) for e in run.events],
        "events_applied": r.events_applied, "events_held": r.events_held,
        "status": r.status, "precision": r.precision, "stuck": r.stuck,
        "hardware_cycles": r.cycles, "sweeps": r.sweeps,
        "block_iterations": r.block_iterations,
        "first_convergence_cycles": run.first_convergence,
        "config": cfg,
    }


def hide_obstacles(world_free: np.ndarray, k: int, rng: np.random.Generator,
                   keep=()) -> np.ndarray:
    """The robot's map: the true world with ``k`` random obstacle cells that touch free space
    shown as free (the obstacles the robot does not know about); ``keep`` cells stay free."""
    free = np.asarray(world_free, dtype=bool)
    near = np.zeros_like(free)
    near[1:] |= free[:-1]
    near[:-1] |= free[1:]
    near[:, 1:] |= free[:, :-1]
    near[:, :-1] |= free[:, 1:]
    ys, xs = np.nonzero(~free & near)
    out = free.copy()
    if len(xs):
        for i in rng.choice(len(xs), size=min(k, len(xs)), replace=False):
            out[ys[i], xs[i]] = True
    return out


def run_scenarios(config: HarmonicConfig, world_free: np.ndarray, scenarios, hide: int, *,
                  seed: int = 0, speed: float = DEFAULT_SPEED, sensor: float = DEFAULT_SENSOR,
                  max_cycles: int | None = None, on_run=None) -> list[tuple[RobotRun, dict]]:
    """One loop per scenario on ``world_free`` with ``hide`` obstacle cells hidden from the
    robot's map (drawn anew per scenario from ``seed``).

    Returns every run with its record: ``start``, ``goal``, ``hidden`` (cells), ``reached``,
    ``reason``, ``cycles`` (robot clock at the end), ``first_convergence_cycles``,
    ``plan_cycles`` (the array alone on the robot's map, run to its end),
    ``path_length``, ``optimal_length`` (the scenario's, in the true world) and
    ``path_length_ratio``; ``on_run(i, run, record)`` is called after each.
    """
    rng = np.random.default_rng(seed)
    out = []
    for i, s in enumerate(scenarios):
        known = hide_obstacles(world_free, hide, rng)
        hidden = [(int(x), int(y)) for y, x in zip(*np.nonzero(known & ~world_free))]
        problem = golden.prepare(known, [s.goal], config)
        plan_cycles = golden.GoldenModel(config, problem).run().cycles
        run = RobotLoop(config, problem, s.start, world=world_free, speed=speed,
                        sensor=sensor, max_cycles=max_cycles).run()
        opt = s.optimal_length
        rec = {"start": list(s.start), "goal": list(s.goal), "hidden": hidden,
               "reached": run.reached, "reason": run.reason, "cycles": run.time,
               "first_convergence_cycles": run.first_convergence,
               "plan_cycles": plan_cycles, "hardware_cycles": run.result.cycles,
               "status": run.result.status,
               "events_seen": len(run.events), "path_length": round(run.length, 4),
               "optimal_length": opt,
               "path_length_ratio": round(run.length / opt, 4) if run.reached and opt else None}
        out.append((run, rec))
        if on_run is not None:
            on_run(i, run, rec)
    return out
