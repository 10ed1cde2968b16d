"""Bit-exact golden model of the harmonic-control hardware.

The model replays exactly what the control unit of ``hdl/`` does (``docs/architecture.md``):
the environment split into blocks of the array's shape, up to ``I`` iterations per block
visit with early stop, sweeps until no block changes, the stuck-node check, the precision
schedule, border storage that holds the other blocks' edges *as last written*, dynamic
goal/obstacle events with the rising/falling rule, and the cycle count of every step.

Values are exact integers of any precision (:mod:`sim.golden.bignum`); a block visit is one
call of the update kernel (:mod:`sim.golden.kernel`: compiled, or the numpy reference).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from typing import Callable, Iterable

import numpy as np
from scipy import ndimage

from hdl.params import EVENT_LATENCY, HarmonicConfig
import sim.golden.bignum as bignum
import sim.golden.kernel as kernels
from sim.golden.update import const_value

__all__ = [
    "Event",
    "EVENT_KINDS",
    "RAISING",
    "Problem",
    "prepare",
    "GoldenModel",
    "Result",
]

#: Host commands that change a node while the array runs.
EVENT_KINDS = ("set_goal", "clear_goal", "set_obstacle", "clear_obstacle")
#: Commands that can only raise the update (the others can only lower it).
RAISING = frozenset({"set_goal", "clear_obstacle"})


@dataclass(frozen=True)
class Event:
    """A goal/obstacle change at node ``(x, y)`` accepted by the host interface at ``cycle``."""

    cycle: int
    kind: str
    x: int
    y: int

    def __post_init__(self):
        if self.kind not in EVENT_KINDS:
            raise ValueError(f"unknown event kind {self.kind!r}; expected one of "
                             f"{', '.join(EVENT_KINDS)}")

    @property
    def raising(self) -> bool:
        return self.kind in RAISING


# -- loading a problem -----------------------------------------------------------------------
@dataclass
class Problem:
    """A map prepared for the array: padded to the environment, constants set.

    Attributes
    ----------
    const, sat : ndarray of bool
        Shape of the environment (``config.env_shape``); cells beyond the map and
        unreachable free cells are obstacles.
    map_shape : (int, int)
        Rows and columns of the original map.
    unreachable : ndarray of bool
        Free map cells with no 4-connected path to a goal (loaded as obstacles).
    goals : list of (int, int)
    """

    const: np.ndarray
    sat: np.ndarray
    map_shape: tuple[int, int]
    unreachable: np.ndarray
    goals: list

    @property
    def free(self) -> np.ndarray:
        return ~self.const

    @property
    def n_free(self) -> int:
        return int((~self.const).sum())


def prepare(free: np.ndarray, goals: Iterable[tuple[int, int]], config: HarmonicConfig) -> Problem:
    """Pad ``free`` (map rows x cols) to the environment and mark constants.

    Raises
    ------
    ValueError
        If the map does not fit the environment, there is no goal, or a goal is outside the
        map or on an obstacle.
    """
    free = np.asarray(free, dtype=bool)
    goals = [(int(x), int(y)) for x, y in goals]
    rows, cols = free.shape
    er, ec = config.env_shape
    if rows > er or cols > ec:
        raise ValueError(f"map {rows}x{cols} does not fit the environment {er}x{ec} "
                         f"({config.blocks[0]}x{config.blocks[1]} blocks of "
                         f"{config.rows}x{config.cols})")
    if not goals:
        raise ValueError("no goal: give --goal X,Y (or G cells in the map, or a scenario)")
    for x, y in goals:
        if not (0 <= x < cols and 0 <= y < rows):
            raise ValueError(f"goal {x},{y} is outside the {cols}x{rows} map")
        if not free[y, x]:
            raise ValueError(f"goal {x},{y} is on an obstacle")
    labels, _ = ndimage.label(free)
    goal_labels = {labels[y, x] for x, y in goals}
    reachable = np.isin(labels, list(goal_labels))
    unreachable = free & ~reachable
    const = np.ones((er, ec), dtype=bool)
    const[:rows, :cols] = ~reachable
    sat = np.zeros((er, ec), dtype=bool)
    for x, y in goals:
        const[y, x] = True
        sat[y, x] = True
    return Problem(const, sat, (rows, cols), unreachable, goals)


# -- the scheduled run -------------------------------------------------------------------------
@dataclass
class Result:
    """What a run ends with, as the hardware reports it."""

    status: str
    precision: int
    sweeps: int
    block_iterations: int
    cycles: int
    stuck: int
    values: np.ndarray  # digits at `precision`, environment shape
    events_applied: int = 0
    events_held: int = 0  # events that waited in a held FIFO before being applied

    def ints(self) -> np.ndarray:
        return bignum.to_ints(self.values)


class GoldenModel:
    """The control unit's schedule replayed on exact values.

    Parameters
    ----------
    config : HarmonicConfig
    problem : Problem
    events : iterable of Event, optional
        In acceptance order (non-decreasing ``cycle``).
    on_visit : callable, optional
        Called after every block visit with ``(model, block, iterations, changed)``.
    on_boundary : callable, optional
        Called with the model before every look at the events at a block boundary (the first,
        and again after each event applied or held there), so that a robot controller adds
        the events it sends by then (:meth:`add_event`).
    on_pass : callable, optional
        Called at the start of every iteration of a block visit with ``(model, block,
        padded, cycle)``: the block's values with its border ring as that iteration reads
        them, and the cycle counter in the pass's first cycle (the decision module reads
        the robot's window from this pass).
    progress : callable, optional
        Called after every sweep with the model.
    max_sweeps : int, optional
        Safety limit; exceeding it raises ``RuntimeError``.
    kernel : str, optional
        The update kernel, ``"numba"`` or ``"numpy"`` (the reference); default
        :data:`sim.golden.kernel.DEFAULT_KERNEL`.
    """

    def __init__(self, config: HarmonicConfig, problem: Problem, events: Iterable[Event] = (),
                 *, on_visit: Callable | None = None, progress: Callable | None = None,
                 on_boundary: Callable | None = None, on_pass: Callable | None = None,
                 max_sweeps: int = 10_000_000, kernel: str | None = None):
        self.config = config
        self.kernel = kernels.get(kernel)
        self.const = problem.const.copy()
        self.sat = problem.sat.copy()
        self.events = sorted(events, key=lambda e: e.cycle)
        for e in self.events:
            if not (0 <= e.x < self.const.shape[1] and 0 <= e.y < self.const.shape[0]):
                raise ValueError(f"event {e.kind} at {e.x},{e.y} is outside the environment")
        self._next_event = 0
        self.on_visit = on_visit
        self.on_boundary = on_boundary
        self.on_pass = on_pass
        self.progress = progress
        self.max_sweeps = max_sweeps
        self.cycles = 0
        self.sweeps = 0
        self.block_iterations = 0
        self.events_applied = 0
        self.events_held = 0
        self.level = 0
        self.precision = config.schedule[0]
        self.rising = True
        self.tainted = False  # a lowering event since the last clear
        self.held_raise: list[Event] = []
        self.held_lower: list[Event] = []
        self.stuck = 0
        self.sweep_changed = False
        self.values = bignum.zeros(self.precision, self.const.shape)
        self._alloc_border()

    # -- storage --------------------------------------------------------------------------
    def _alloc_border(self):
        c = self.config
        L = bignum.n_digits(self.precision)
        (br, bc), (r, k) = c.blocks, c.array
        self.north = np.zeros((L, br, bc, k), dtype=np.uint64)
        self.south = np.zeros((L, br, bc, k), dtype=np.uint64)
        self.west = np.zeros((L, br, bc, r), dtype=np.uint64)
        self.east = np.zeros((L, br, bc, r), dtype=np.uint64)

    def _clear(self):
        """Clear pass: free nodes to 0, constants to their value, border storage to 0."""
        self.cycles += self.config.clear_cycles()
        self.values = np.where(self.const[None], const_value(self.sat, self.precision),
                               np.uint64(0)).astype(np.uint64)
        self._alloc_border()
        self.tainted = False

    def _raise_precision(self, new: int):
        d = new - self.precision
        self.values = bignum.shift_left(self.values, d, new)
        self.values = np.where(self.const[None], const_value(self.sat, new), self.values)
        for name in ("north", "south", "west", "east"):
            setattr(self, name, bignum.shift_left(getattr(self, name), d, new))
        self.precision = new

    # -- one block visit --------------------------------------------------------------------
    def _block_slices(self, block: int):
        c = self.config
        bi, bj = divmod(block, c.blocks[1])
        return bi, bj, slice(bi * c.rows, (bi + 1) * c.rows), slice(bj * c.cols, (bj + 1) * c.cols)

    def padded_block(self, block: int) -> np.ndarray:
        """Digits of ``block``'s values inside the ring of its border storage, as stored:
        what a pass over the block reads (corners 0)."""
        c = self.config
        bi, bj, rs, cs = self._block_slices(block)
        L = self.values.shape[0]
        padded = np.zeros((L, c.rows + 2, c.cols + 2), dtype=np.uint64)
        padded[:, 0, 1:-1] = self.north[:, bi, bj]
        padded[:, -1, 1:-1] = self.south[:, bi, bj]
        padded[:, 1:-1, 0] = self.west[:, bi, bj]
        padded[:, 1:-1, -1] = self.east[:, bi, bj]
        padded[:, 1:-1, 1:-1] = self.values[:, rs, cs]
        return padded

    def _visit(self, block: int) -> bool:
        c, p = self.config, self.precision
        bi, bj, _, _ = self._block_slices(block)
        if self.on_pass is not None:
            return self._visit_by_pass(block)
        # A sweep's stuck count is read only when no block changed in it (_converge), so a
        # visit that changes skips the stuck test (its count comes back as None).
        iterations, first_changed, n_stuck = self.kernel.visit(
            self.values, self.north, self.south, self.west, self.east, self.const, self.sat,
            bi, bj, c.array, c.iters, p, stuck_when_changed=False)
        self._visit_stuck += n_stuck or 0
        self.block_iterations += iterations
        self.cycles += c.visit_cycles(p, iterations)
        if self.on_visit is not None:
            self.on_visit(self, block, iterations, first_changed)
        return first_changed

    def _visit_by_pass(self, block: int) -> bool:
        """A visit one iteration at a time, ``on_pass`` told at each pass's first cycle.

        One-iteration kernel visits in a row are the same visit: each reads the block's own
        border ring (which only the other blocks write) and the values the last one left.
        """
        c, p = self.config, self.precision
        bi, bj, _, _ = self._block_slices(block)
        first_changed = False
        for it in range(c.iters):
            self.on_pass(self, block, self.padded_block(block),
                         self.cycles + c.BLOCK_ENTER_CYCLES + it * c.iteration_cycles(p))
            _, changed, n_stuck = self.kernel.visit(
                self.values, self.north, self.south, self.west, self.east, self.const,
                self.sat, bi, bj, c.array, 1, p, stuck_when_changed=False)
            if it == 0:
                first_changed = changed
                self._visit_stuck += n_stuck or 0
            if not changed:
                break
        self.block_iterations += it + 1
        self.cycles += c.visit_cycles(p, it + 1)
        if self.on_visit is not None:
            self.on_visit(self, block, it + 1, first_changed)
        return first_changed

    # -- events -------------------------------------------------------------------------------
    def _apply(self, e: Event):
        """Read-modify-write of one node (docs/architecture.md, Events)."""
        self.cycles += self.config.event_cycles()
        self.events_applied += 1
        self.sweep_changed = True
        y, x, p = e.y, e.x, self.precision
        is_goal = self.const[y, x] and self.sat[y, x]
        is_obst = self.const[y, x] and not self.sat[y, x]
        if e.kind == "set_goal":
            self.const[y, x], self.sat[y, x] = True, True
            self.values[:, y, x] = bignum.ones(p)
        elif e.kind == "set_obstacle":
            self.const[y, x], self.sat[y, x] = True, False
            self.values[:, y, x] = 0
        elif e.kind == "clear_goal" and is_goal:
            self.const[y, x], self.sat[y, x] = False, False
            self.values[:, y, x] = bignum.ones(p)
        elif e.kind == "clear_obstacle" and is_obst:
            self.const[y, x], self.sat[y, x] = False, False
            self.values[:, y, x] = 0
        if not e.raising:
            self.tainted = True

    def _due(self) -> Event | None:
        if self._next_event < len(self.events):
            e = self.events[self._next_event]
            if e.cycle + EVENT_LATENCY <= self.cycles:
                self._next_event += 1
                return e
        return None

    def _boundary(self):
        """Events looked at before a block visit; ``on_boundary`` is told before every look
        (the control looks again after each event it applies or holds, so a host that sends
        events meanwhile is heard there)."""
        while True:
            if self.on_boundary is not None:
                self.on_boundary(self)
            if (e := self._due()) is None:
                return
            if self.rising and e.raising:
                self._apply(e)
                continue
            self.cycles += self.config.HOLD_CYCLES
            self.events_held += 1
            if e.raising:
                self.held_raise.append(e)
            else:
                self.held_lower.append(e)

    # -- sweeps and levels -------------------------------------------------------------------
    def _converge(self):
        c = self.config
        while True:
            self.sweep_changed = False
            self._visit_stuck = 0
            for b in range(c.n_blocks):
                self._boundary()
                if self._visit(b):
                    self.sweep_changed = True
            self.sweeps += 1
            self.cycles += c.SWEEP_END_CYCLES
            if self.progress is not None:
                self.progress(self)
            if self.sweeps > self.max_sweeps:
                raise RuntimeError(f"no convergence after {self.max_sweeps} sweeps")
            if not self.sweep_changed:
                self.stuck = self._visit_stuck
                return

    def _settle(self) -> str:
        """Run from the current state to complete/incomplete (held events included)."""
        c = self.config
        while True:
            self._converge()
            if self.held_raise:
                for e in self.held_raise:
                    self._apply(e)
                self.held_raise = []
                self.rising = True
                continue
            if self.held_lower:
                for e in self.held_lower:
                    self._apply(e)
                self.held_lower = []
                self.rising = False
                continue
            if self.stuck == 0:
                return "complete"
            self.rising = True
            if self.level + 1 < len(c.schedule):
                self.level += 1
                self.cycles += c.LEVEL_CYCLES
                self._raise_precision(c.schedule[self.level])
                continue
            if self.tainted:
                # Values came down from above: restart from zero at the first level.
                self.level = 0
                self.precision = c.schedule[0]
                self._clear()
                self.cycles += c.LEVEL_CYCLES
                continue
            return "incomplete"

    def add_event(self, e: Event) -> None:
        """Queue an event the host sends while the model runs (a robot's discovery).

        ``e.cycle`` is the counter value at which the design accepts it; it must not be
        earlier than the events already looked at. Events with the same cycle keep the order
        they were added in (the design's FIFO order).
        """
        if not (0 <= e.x < self.const.shape[1] and 0 <= e.y < self.const.shape[0]):
            raise ValueError(f"event {e.kind} at {e.x},{e.y} is outside the environment")
        cycles = [q.cycle for q in self.events]
        self.events.insert(bisect.bisect_right(cycles, e.cycle, lo=self._next_event), e)

    @property
    def pending(self) -> int:
        """Events queued and not yet looked at."""
        return len(self.events) - self._next_event

    def start(self) -> str:
        """The start command: clear pass, then run until the run ends (complete or
        incomplete); events due on the way are applied or held."""
        self._clear()
        self.cycles += self.config.LEVEL_CYCLES
        return self._settle()

    def resume(self) -> str:
        """When the run has ended: the next queued event restarts it at the current
        precision, rising or falling by the event's kind (the counters went on from where
        they stopped); returns the new end status."""
        e = self.events[self._next_event]
        self._next_event += 1
        self.rising = e.raising
        self._apply(e)
        return self._settle()

    def result(self, status: str) -> Result:
        """The counters and values now, with the end ``status``."""
        return Result(status, self.precision, self.sweeps, self.block_iterations, self.cycles,
                      self.stuck, self.values, self.events_applied, self.events_held)

    def run(self) -> Result:
        """Run to the end, then replay the events that arrive after it ended."""
        status = self.start()
        while self.pending:
            # Idle: the counters stop; the next event restarts the run at this precision.
            status = self.resume()
        return self.result(status)
