"""Event files: goal/obstacle changes at given cycles (``--events FILE``).

A CSV file with the header ``cycle,kind,x,y`` and one event a row: ``cycle`` is the value of
the hardware's cycle counter at which the host hands the event to the design (a whole number,
not negative, rows in non-decreasing order), ``kind`` one of ``set_goal``, ``clear_goal``,
``set_obstacle``, ``clear_obstacle``, and ``x, y`` a cell of the map (x the column, y the row).
The design applies or holds it by the rising/falling rule of SPEC section 2
(``docs/architecture.md``, Events). Blank lines and lines starting with ``#`` are skipped.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Iterable

from sim.golden import EVENT_KINDS, Event

__all__ = ["HEADER", "EventFileError", "read_events", "write_events"]

#: The header line of an event file.
HEADER = ("cycle", "kind", "x", "y")


class EventFileError(ValueError):
    """An event file that cannot be used (one line naming the file and the row)."""


def _int(text: str, what: str, where: str) -> int:
    try:
        return int(text.strip())
    except ValueError:
        raise EventFileError(f"{where}: {what} {text.strip()!r} is not a whole number") from None


def read_events(path, shape: tuple[int, int]) -> list[Event]:
    """The events of the file ``path``, checked against a map of ``shape`` (rows, cols).

    Raises
    ------
    EventFileError
        Unreadable file, wrong header, a row with the wrong number of fields, an unknown
        kind, a cell outside the map, a negative cycle, or a cycle smaller than the row
        before (the message names the file and the row's line number).
    """
    path = Path(path)
    rows, cols = shape
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise EventFileError(f"events file {path}: cannot read it "
                             f"({getattr(exc, 'strerror', None) or exc})") from None
    lines = [(n, line) for n, line in enumerate(text.splitlines(), 1)
             if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise EventFileError(f"events file {path}: empty (expected the header "
                             f"{','.join(HEADER)})")
    n, header = lines[0]
    if tuple(h.strip().lower() for h in header.split(",")) != HEADER:
        raise EventFileError(f"events file {path} line {n}: header {header.strip()!r}, "
                             f"expected {','.join(HEADER)}")
    events: list[Event] = []
    for (n, line), fields in zip(lines[1:], csv.reader(line for _, line in lines[1:])):
        where = f"events file {path} line {n}"
        if len(fields) != len(HEADER):
            raise EventFileError(f"{where}: {line.strip()!r} has {len(fields)} fields, "
                                 f"expected {len(HEADER)} ({','.join(HEADER)})")
        cycle = _int(fields[0], "cycle", where)
        kind = fields[1].strip()
        x, y = _int(fields[2], "x", where), _int(fields[3], "y", where)
        if kind not in EVENT_KINDS:
            raise EventFileError(f"{where}: unknown kind {kind!r}; expected one of "
                                 f"{', '.join(EVENT_KINDS)}")
        if cycle < 0:
            raise EventFileError(f"{where}: cycle {cycle} is negative")
        if events and cycle < events[-1].cycle:
            raise EventFileError(f"{where}: cycle {cycle} comes after cycle "
                                 f"{events[-1].cycle} (rows must be in cycle order)")
        if not (0 <= x < cols and 0 <= y < rows):
            raise EventFileError(f"{where}: cell {x},{y} is outside the {cols}x{rows} map")
        events.append(Event(cycle, kind, x, y))
    return events


def write_events(path, events: Iterable[Event]) -> None:
    """Write ``events`` (in their order) as an event file that :func:`read_events` reads."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(HEADER)
        for e in events:
            w.writerow([e.cycle, e.kind, e.x, e.y])
