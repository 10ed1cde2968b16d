"""Choosing blocks, pmax and the precision schedule for a map (SPEC section 8).

A map larger than the array is split into blocks, and every block takes ``pmax + 1`` words of
each 1024-word block RAM, so ``blocks * (pmax + 1) <= 1024``. A map that needs more than 4
blocks of the default array does not fit the default ``pmax`` of 255: :func:`choose_config`
then takes the largest ``pmax`` the blocks leave room for and asks the precision finder
(:mod:`sim.planning.precision`) whether the run can complete there and at how many bits; the
schedule ends at that precision, so the run completes. What the flags give is kept; a map that
cannot be made to fit raises :class:`FitError`, one line saying what would.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

from hdl.params import RAM_DEPTH, HarmonicConfig, arithmetic_schedule

__all__ = ["AUTO", "Choice", "FitError", "blocks_for", "choose_config"]

#: The value of ``schedule`` that asks for the precision finder's schedule.
AUTO = "auto"
DEFAULT = HarmonicConfig()


class FitError(ValueError):
    """A map that cannot be made to fit the block RAMs; the message says what would."""


def blocks_for(shape: tuple[int, int], array: tuple[int, int]) -> tuple[int, int]:
    """Rows and columns of blocks of ``array`` that cover a map of ``shape``."""
    return math.ceil(shape[0] / array[0]), math.ceil(shape[1] / array[1])


def _text(shape) -> str:
    return f"{shape[0]}x{shape[1]}"


def _capacity(n_blocks: int) -> int:
    """The largest pmax that ``n_blocks`` blocks leave room for."""
    return RAM_DEPTH // n_blocks - 1


def _lowest_precision(array, cluster) -> int:
    """The lowest precision of a schedule on this array (its pipeline's decision cycle:
    :attr:`hdl.params.HarmonicConfig.lowest_precision`)."""
    return HarmonicConfig(array=array, cluster=cluster, blocks=(1, 1),
                          pmax=RAM_DEPTH - 1).lowest_precision


def _what_would(shape, array, cluster) -> str:
    """The ways out, in flags: an array that takes the map in 2x2 blocks (room for 255 bits)
    or in one (1023 bits), and the coarsening that fits the given array in 2x2 blocks."""
    def array_for(parts):
        return tuple(math.ceil(math.ceil(n / parts) / m) * m for n, m in zip(shape, cluster))
    k = 2
    while math.prod(blocks_for((math.ceil(shape[0] / k), math.ceil(shape[1] / k)), array)) > 4:
        k += 1
    return (f"give a larger --array ({_text(array_for(2))} takes it in 2x2 blocks with room "
            f"for {_capacity(4)} bits, {_text(array_for(1))} in one block with "
            f"{_capacity(1)}) or coarser cells (--scale {k}: {math.ceil(shape[0] / k)}x"
            f"{math.ceil(shape[1] / k)} cells in at most 2x2 blocks)")


@dataclass(frozen=True)
class Choice:
    """A configuration and how it was chosen.

    Attributes
    ----------
    config : HarmonicConfig
    chosen : tuple of str
        Fields chosen here rather than given or left at their defaults.
    reason : str
        One line: what was chosen and why.
    needed : int or None
        The precision finder's answer, when it was asked.
    """

    config: HarmonicConfig
    chosen: tuple[str, ...] = ()
    reason: str = ""
    needed: int | None = None

    def as_dict(self) -> dict:
        """What ``summary.json`` records under ``config["auto"]``."""
        c = self.config
        return {"chosen": list(self.chosen), "reason": self.reason,
                "precision_needed": self.needed,
                "ram_words": c.n_blocks * c.words_per_block}


def choose_config(shape: tuple[int, int], *, array=DEFAULT.array, cluster=DEFAULT.cluster,
                  iters: int = DEFAULT.iters, blocks=None, pmax: int | None = None,
                  schedule: Sequence[int] | str | None = None,
                  needed: Callable[[int], int | None] | None = None,
                  name: str = "map") -> Choice:
    """The configuration for a map of ``shape`` (rows, cols), given what the flags say.

    Parameters
    ----------
    shape : (int, int)
        Rows and columns of the grid to plan (after resampling and cropping).
    array, cluster, iters
        As given (the defaults are :class:`HarmonicConfig`'s).
    blocks, pmax : optional
        As given; chosen when ``None``.
    schedule : sequence of int, ``"auto"`` or None
        Given levels; ``"auto"`` for levels that end at the precision finder's answer; ``None``
        for the default (arithmetic up to pmax), or the finder's levels when the map does not
        fit the default pmax.
    needed : callable, optional
        ``needed(limit)`` is the least precision with no stuck node, or ``None`` if there is
        none up to ``limit`` (:func:`sim.planning.precision.find_precision_for_runs`).
        Without it the automatic choice cannot check completion and takes the largest pmax
        with the default schedule.
    name : str
        What the grid is called in the messages (e.g. ``"cropped map"``).

    Raises
    ------
    FitError
        The map cannot be made to fit: one line saying what would.
    ValueError, TypeError
        A configuration the flags make invalid (as :class:`HarmonicConfig` says).
    """
    array, cluster = tuple(array), tuple(cluster)
    chosen = [] if blocks is not None else ["blocks"]
    blocks = tuple(blocks) if blocks is not None else blocks_for(shape, array)
    n = blocks[0] * blocks[1]
    capacity = _capacity(n)
    where = (f"the {_text(shape)} {name} needs {_text(blocks)} blocks of {_text(array)}"
             if "blocks" in chosen else f"{_text(blocks)} blocks")

    def make(pmax_, schedule_=None) -> HarmonicConfig:
        try:
            return HarmonicConfig(array=array, cluster=cluster, blocks=blocks, pmax=pmax_,
                                  schedule=schedule_, iters=iters)
        except ValueError as exc:
            if "blocks" in chosen and f"> {RAM_DEPTH}" in str(exc):
                raise FitError(f"{exc} ({where}: give a larger --array or a smaller "
                               "--pmax)") from None
            raise

    auto_schedule = schedule == AUTO
    if not auto_schedule and (pmax is not None or schedule is not None):
        # Given levels or a given pmax: the flags decide; only a missing pmax is filled in.
        if pmax is None:
            top = schedule[-1]
            pmax = max(top, min(DEFAULT.pmax, capacity))
            if pmax != max(top, DEFAULT.pmax):
                chosen.append("pmax")
        config = make(pmax, tuple(schedule) if schedule is not None else None)
        reason = (f"{where}, which leave room for pmax {capacity}: pmax {pmax}"
                  if "pmax" in chosen else f"{where}; pmax {pmax} and the schedule as given")
        return Choice(config, tuple(chosen), reason)
    if not auto_schedule and capacity >= DEFAULT.pmax:
        return Choice(make(DEFAULT.pmax), tuple(chosen),
                      f"{where}: the default pmax {DEFAULT.pmax} fits "
                      f"({n} x {DEFAULT.pmax + 1} <= {RAM_DEPTH} words)")

    limit = capacity if pmax is None else pmax
    low = _lowest_precision(array, cluster)
    if limit < low:
        raise FitError(f"{where}, and {n} x {low + 1} > {RAM_DEPTH} words even at "
                       f"the array's lowest precision, {low} bits: "
                       f"{_what_would(shape, array, cluster)}")
    room = f"{where}, which leave room for pmax {capacity} ({n} x {capacity + 1} <= " \
           f"{RAM_DEPTH} words)" if pmax is None else f"pmax {pmax} as given"
    if needed is None:
        chosen.append("pmax")
        return Choice(make(capacity), tuple(chosen),
                      f"{room}; completion not checked (no goal to check it with)")
    p = needed(limit)
    if p is None:
        raise FitError(f"{room}, and the least fixed point at {limit} bits still has stuck "
                       f"nodes: {_what_would(shape, array, cluster)}; `harmonic precision` "
                       "says how many bits it needs")
    if pmax is None:
        pmax = capacity if not auto_schedule else max(p, min(DEFAULT.pmax, capacity))
        if pmax != DEFAULT.pmax:
            chosen.append("pmax")
    # The levels start at the array's lowest precision (a shorter pass would end before its
    # decision cycle), however few bits the map needs.
    levels = arithmetic_schedule(max(p, low), minimum=low)
    chosen.append("schedule")
    config = make(pmax, levels)
    return Choice(config, tuple(chosen),
                  f"{room}; the least fixed point has no stuck node from {p} bits (precision "
                  f"finder), so pmax {pmax} and the schedule {','.join(map(str, levels))}",
                  needed=p)
