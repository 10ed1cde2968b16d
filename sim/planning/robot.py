"""The robot in the loop: the decision module steers a robot while the array computes.

:class:`RobotLoop` replays, on the golden model, what ``harmonic run`` does on the hardware:
the array starts from the map it is given, and a robot controller (host software) acts at
regular *ticks* of the clock:

- it senses the cells within ``sensor`` cells of its position (cell centres): a cell that is
  an obstacle in the true world but not in the robot's map becomes a ``set_obstacle`` event,
  a cell free in the world but blocked in the map a ``clear_obstacle`` event, sent at once;
- it reads the latest decision of the decision module and, if that decision is fresh
  (computed by a pass that started after the last position write), moves
  ``step`` cells along it (the speed ``V`` cells per 1,000 cycles sets the tick period), or
  slides along the larger component where the step would enter a known obstacle (never into
  one, never cutting a corner); it then writes its new fixed-point position.

Timing (``docs/architecture.md``, Robot in the loop): the robot's clock is the cycle counter
plus the time jumped over while the array was stopped. A tick at counter ``t`` is the bus
schedule of the hardware's host (``sim/hardware/robot_bench.py``): reads of ``TICK_READS`` at
``t``, ``t + 1``, ``t + 2``, writes from ``t + writes_at(config)`` (the events, then the position).
A pass over the robot's block that starts at counter ``S`` uses the position written (its
``ROBOT_Y`` write) before ``S - position_use(config)``; its outputs are read from
``S + p + output_read(config)`` on, and they are *fresh* (the robot moves on them) if no position
write came since then. The loop runs each tick as a generator
of its actions' cycles, done once the golden model has passed them, so decisions, events and
position writes meet the model in the design's order. When the array is stopped, the
controller asks for a decision on request at each tick (the read-only pass), and time jumps
from tick to tick (no idle clock is simulated); its events restart the array at the cycle
count it stopped at. File events (``--events``) are given in the robot's clock.

The loop ends when the robot's node is a goal (``reached``), when it can no longer move while
the array is stopped (no direction, or every move blocked), or at ``max_cycles``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from hdl.control import EVENT_FIFO_DEPTH
from hdl.decision import DECISION_LATENCY
from hdl.params import (CLOCK_MHZ, EVENT_CYCLE_DELAY, EVENT_LATENCY, POSITION_FRACTION,
                        HarmonicConfig)
from sim import golden
from sim.golden import bignum
from sim.golden.decision import decide, position
from sim.planning.controller import DEFAULT_SENSOR, STEP, Robot
from sim.planning.trajectory import octile_distance

__all__ = ["STEP", "DEFAULT_SPEED", "DEFAULT_SENSOR", "decision_read", "output_read",
           "TICK_READS", "writes_at", "EVENT_PUSH", "position_use", "tick_period", "Sample",
           "SeenEvent", "Frame", "RobotRun", "RobotLoop", "stopped_event_cycle",
           "default_max_cycles", "replay_to_end", "run_summary", "hide_obstacles",
           "run_scenarios", "window_decision", "pass_decision"]

#: Default speed in cells per 1,000 clock cycles: a small wheeled robot at 0.5 m/s on 5 cm
#: cells is 10 cells/s, at 150 MHz 6.67e-5 cells per 1,000 cycles (a tick every 25 ms).
DEFAULT_SPEED = 10.0 / (CLOCK_MHZ * 1e6) * 1000


def decision_read(config: HarmonicConfig) -> int:
    """Cycles from a pass's first cycle (its FSM counter ``S``) to the first counter value at
    which a host read returns its decision, less the precision: the nodes send the first bit
    ``BUS_LATENCY`` cycles behind the FSM, the window's registers, the last bit ``p - 1``
    cycles after the first, ``done`` ``DECISION_LATENCY`` cycles after it, then one cycle for
    the top's result register, which holds the count, ``DECISION`` and ``DIRECTION`` alike
    (held against the design by ``tests/test_run.py``)."""
    return config.BUS_LATENCY + config.WINDOW_LATENCY + DECISION_LATENCY


def output_read(config: HarmonicConfig) -> int:
    """The same for the decision's outputs (``DECISION`` valid and fresh, ``DIRECTION``): the
    top registers them with the count, in the cycle it keeps the decision (``hdl/top.py``)."""
    return decision_read(config)


#: The host's reads at a tick while the array runs, one a cycle from the tick's cycle ``t`` on:
#: the counter (equal to ``t`` if the array still runs), the decision (valid, fresh), its
#: direction.
TICK_READS = ("CYCLES_LO", "DECISION", "DIRECTION")


def writes_at(config: HarmonicConfig) -> int:
    """The tick's writes start ``t + writes_at``: the host decides once the last read is
    answered (``config.HOST_READ_LATENCY`` after it, ``hdl/host.py``)."""
    return len(TICK_READS) + config.HOST_READ_LATENCY


#: An event written in cycle ``c`` has ``EVENT_CYCLE`` ``c + EVENT_PUSH`` (the counter as the
#: top's first input stage holds it).
EVENT_PUSH = EVENT_CYCLE_DELAY


def position_use(config: HarmonicConfig) -> int:
    """A position written (``ROBOT_Y``, the second write) in cycle ``c`` is used by the passes
    that start (FSM counter ``S``) after ``c + position_use``: their nodes send the first bit
    in ``S + BUS_LATENCY``, and the window sees the write from ``c + config.POSITION_LATENCY`` on."""
    return config.POSITION_LATENCY - config.BUS_LATENCY - 1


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
    return cycle + precision + decision_read(config), window_decision(padded, lx, ly)


class _Stop(Exception):
    """The robot is done (raised from the model's hooks to end its run there)."""


def stopped_event_cycle(stopped: int, index: int) -> int:
    """``EVENT_CYCLE`` of the ``index``-th event written after the array stopped at counter
    ``stopped`` (none waiting): the counter stands still until the control takes the first
    event, ``EVENT_LATENCY`` cycles after its ``EVENT_CYCLE`` (its later input stages, then
    the FIFO); it counts again from that take on."""
    return stopped + max(0, index - EVENT_LATENCY)


@dataclass
class _Pending:
    time: int
    kind: str
    x: int
    y: int


@dataclass
class _Read:
    """A decision the host can read: from counter ``ready`` on; ``seq`` is the number of
    position writes before its pass began (it is fresh while no write follows)."""

    ready: int
    seq: int
    decision: object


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
        File events, their ``cycle`` in the robot's clock (golden model only).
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
        self.problem = problem
        self.period = tick_period(speed)
        self.robot = Robot(problem, start, world=world, step=self.period * speed / 1000,
                           sensor=sensor)
        self.max_cycles = max_cycles if max_cycles is not None else \
            default_max_cycles(config, problem, self.period)
        self.file_events = [_Pending(e.cycle, e.kind, e.x, e.y) for e in events]
        self.model = golden.GoldenModel(config, problem, on_boundary=self._on_boundary,
                                        on_pass=self._on_pass, progress=self._on_sweep,
                                        max_sweeps=max_sweeps)
        self.idle = 0              # robot clock minus counter (time jumped while stopped)
        self.next_tick = self.period
        self.tick = None           # the tick in progress (a generator of its action cycles)
        self.tick_at = 0           # counter cycle of its next action
        self.reg = (self.robot.x, self.robot.y)   # ROBOT_X, ROBOT_Y as the design holds them
        self.writes = 0            # position writes so far
        self.reads: list[_Read] = []
        self.stopped = None        # counter value the array stopped at (None: running)
        self.taken_early = False   # an event waited when it stopped: the counter runs on
        self.first_push = None     # cycle of the first event written after the stop
        self.samples = [Sample(0, self.robot.x, self.robot.y, None)]
        self.seen: list[SeenEvent] = []
        self.frames: list[Frame] = []
        self.reason = ""
        self.reached = False
        self.goal = None
        self.end_time = 0

    # -- decisions the host can read --------------------------------------------------------
    def _latest(self, counter: int) -> _Read | None:
        """The decision a read of ``DECISION`` (or ``DIRECTION``) returns at ``counter``."""
        for r in reversed(self.reads):
            if r.ready <= counter:
                return r
        return None

    def _counter(self, cycle: int) -> int:
        """The design's counter in the cycle a running tick's schedule calls ``cycle``: the
        same while the array runs; after it stopped, as the control counts again
        (:func:`stopped_event_cycle`)."""
        s = self.stopped
        if s is None or cycle < s or self.taken_early:
            return cycle
        if self.first_push is None:
            self.first_push = cycle
        return stopped_event_cycle(s, cycle - self.first_push)

    def _send(self, time: int, cycle: int, kind: str, x: int, y: int, source: str):
        m = self.model
        if m.pending >= EVENT_FIFO_DEPTH:
            raise RuntimeError(f"the robot's events would overflow the design's event FIFO "
                               f"({EVENT_FIFO_DEPTH}) at cycle {cycle}")
        m.add_event(golden.Event(cycle, kind, x, y))
        self.seen.append(SeenEvent(time, cycle, kind, x, y, source))

    def _write_position(self):
        self.reg = (self.robot.x, self.robot.y)
        self.writes += 1

    def _check_end(self, time: int):
        if self.robot.at_goal():
            self._finish(time, "reached the goal", reached=True)
        if time > self.max_cycles:
            self._finish(time, f"cycle limit {self.max_cycles} reached")

    def _finish(self, time: int, reason: str, *, reached: bool = False):
        self.reason, self.reached, self.end_time = reason, reached, time
        if reached:
            self.goal = self.robot.node
        raise _Stop()

    # -- a tick while the array runs ------------------------------------------------------
    def _running_tick(self, t: int, time: int):
        """The host's tick at counter ``t`` (robot clock ``time``), as a generator: it yields
        the counter cycle of each of its bus actions and does the action when resumed, once
        the model has passed that cycle (``sim/hardware/robot_bench.py`` runs the same
        schedule on the design: reads of ``CYCLES_LO``, ``DECISION``, ``DIRECTION`` at
        ``t``, ``t + 1``, ``t + 2``; writes from ``t + writes_at(config)``: the events, then
        ``ROBOT_X`` and ``ROBOT_Y``)."""
        yield t + len(TICK_READS) - 1          # the reads are answered
        self._check_end(time)
        robot = self.robot
        sensed = robot.sense()
        head = self._latest(t + 1)             # DECISION: valid, fresh
        body = self._latest(t + 2)             # DIRECTION: dx, dy (possibly one newer)
        moved = False
        if head is not None and head.seq == self.writes and head.decision.valid:
            d = body.decision
            moved = robot.move(d.dx, d.dy)
            if moved:
                self.samples.append(Sample(time, robot.x, robot.y, (d.dx, d.dy)))
        w = t + writes_at(self.config)
        for i, (kind, x, y) in enumerate(sensed):
            yield w + i + EVENT_PUSH
            self._send(time, self._counter(w + i + EVENT_PUSH), kind, x, y, "sensor")
        if moved:
            # ROBOT_Y, the second of the two writes: the passes after position_use use it.
            yield w + len(sensed) + 1 + position_use(self.config)
            self._write_position()
            if robot.at_goal():
                self._finish(time, "reached the goal", reached=True)

    def _catch_up(self, now: int):
        """Every host action before counter cycle ``now`` (the array running)."""
        while True:
            if self.tick is None:
                t = self.next_tick - self.idle
                ev = self.file_events[0].time - self.idle if self.file_events else None
                if ev is not None and ev <= t and ev < now:
                    e = self.file_events.pop(0)
                    self.robot.known_event(e.kind, e.x, e.y)
                    self._send(e.time, self._counter(ev), e.kind, e.x, e.y, "file")
                    continue
                if t >= now:
                    return
                self.tick = self._running_tick(t, self.next_tick)
                self.next_tick += self.period
                self.tick_at = next(self.tick)
            if self.tick_at >= now:
                return
            try:
                self.tick_at = self.tick.send(None)
            except StopIteration:
                self.tick = None

    # -- hooks of the running model -------------------------------------------------------
    def _on_boundary(self, model):
        self._catch_up(model.cycles)
        # The design's held FIFOs keep EVENT_FIFO_DEPTH events each; one more would be lost.
        if max(len(model.held_raise), len(model.held_lower)) > EVENT_FIFO_DEPTH:
            raise RuntimeError(f"the robot's events would overflow a held event FIFO of the "
                               f"design ({EVENT_FIFO_DEPTH}) at cycle {model.cycles}")

    def _on_pass(self, model, block, padded, cycle):
        self._catch_up(cycle)
        made = pass_decision(self.config, block, padded, cycle, model.precision, *self.reg)
        if made is not None:
            # The host reads the outputs (valid, fresh, direction), not the count.
            ready = made[0] - decision_read(self.config) + output_read(self.config)
            self.reads.append(_Read(ready, self.writes, made[1]))
            del self.reads[:-4]

    def _on_sweep(self, model):
        self._frame(self.next_tick - self.period)

    def _frame(self, time: int):
        m = self.model
        self.frames.append(Frame(time, bignum.log2(m.values, m.precision), m.precision,
                                 self.robot.x / _ONE, self.robot.y / _ONE))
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
                self._stop(m)
                if m.pending:
                    self.stopped = None
                    status = "running"
                    status = m.resume()
                    continue
                if self._idle_tick():
                    self.stopped = None
                    status = "running"
                    status = m.resume()
        except _Stop:
            pass
        self._frame(self.end_time)
        result = m.result(status)
        return RobotRun(self.reached, self.reason, self.end_time, self.samples, self.seen,
                        result, m.const.copy(), m.sat.copy(), first, self.frames, self.period,
                        self.goal)

    def _stop(self, m):
        """The array stopped at ``m.cycles``: the ticks that began while its counter ran
        (tick cycle at most the stop's: the host read the counter there) run to their end."""
        self.stopped = m.cycles
        self.taken_early = m.pending > 0
        self.first_push = None
        self._catch_up(m.cycles + 1)
        if self.tick is not None:
            try:
                while True:
                    self.tick.send(None)
            except StopIteration:
                self.tick = None

    def _idle_tick(self) -> bool:
        """The array is stopped: the next tick or file event, time jumping to it; True if it
        sent events (the array restarts)."""
        m = self.model
        stopped = m.cycles
        if self.file_events and self.file_events[0].time <= self.next_tick:
            e = self.file_events.pop(0)
            self.idle = max(self.idle, e.time - stopped)
            self.robot.known_event(e.kind, e.x, e.y)
            self._send(e.time, stopped, e.kind, e.x, e.y, "file")
            return True
        time = self.next_tick
        self.next_tick += self.period
        self._check_end(time)
        robot = self.robot
        sensed = robot.sense()
        # On request: the read-only pass over the robot's block, at the position written.
        blk, lx, ly = position(*self.reg, self.config)
        d = window_decision(m.padded_block(blk), lx, ly)
        self.reads.append(_Read(-1, self.writes, d))
        moved = d.valid and robot.move(d.dx, d.dy)
        if moved:
            self.samples.append(Sample(time, robot.x, robot.y, (d.dx, d.dy)))
        for i, (kind, x, y) in enumerate(sensed):
            self._send(time, stopped_event_cycle(stopped, i), kind, x, y, "sensor")
        if moved:
            self._write_position()
        if len(self.samples) % 8 == 0:
            self._frame(time)
        if moved and robot.at_goal():
            self._finish(time, "reached the goal", reached=True)
        if not moved and not sensed:
            self._finish(time, robot.no_move_reason(d.valid))
        if not sensed:
            return False
        self.idle = time - stopped
        return True


def default_max_cycles(config: HarmonicConfig, problem: golden.Problem, period: int) -> int:
    """Robot clock limit: 16 ticks per cell of the grid, and 1,000 iterations at pmax per cell
    for the array."""
    rows, cols = problem.map_shape
    return 16 * rows * cols * period + 1000 * rows * cols * (config.pmax + 2)


def replay_to_end(config: HarmonicConfig, problem: golden.Problem, events) -> golden.Result:
    """The array after a loop, run on to its end with the loop's events at the cycles the
    design took them (what a host reads once the robot is done and the array has stopped)."""
    return golden.GoldenModel(config, problem, [golden.Event(e.cycle, e.kind, e.x, e.y)
                                                for e in events]).run()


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
