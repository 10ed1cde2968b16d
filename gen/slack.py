"""What nextpnr's timing says: its critical path, and every endpoint's slack from its SDF.

nextpnr reports one critical path per clock (:func:`critical_path` reads it from
``--report``). A design of thousands of nodes fails on hundreds of endpoints, and what to
restructure is the *kind* of path most of them are, not the worst one alone. ``nextpnr-ecp5
--sdf FILE`` writes the routed design's delays: every cell's ``IOPATH`` (an input to an
output, or a clock to a register's output), every net's ``INTERCONNECT`` (a driver pin to a
sink pin, routing included) and every register input's ``SETUPHOLD``. This module times the
design from them (the maximum delays, one clock, every register launching at its clock edge
and capturing at the next) and folds the failing endpoints and their paths' start points into
kinds (:func:`gen.congestion.net_kind`: numbers to ``#``, nextpnr's packing suffixes
dropped). On the 30x72 design its worst path was nextpnr's critical path, 8,407 ps to the
picosecond (December 2026).

Usage::

    python -m gen.slack FILE.sdf [--freq MHZ] [--top 20] [--paths 3]
"""

from __future__ import annotations

import argparse
import collections
import re
import sys
from pathlib import Path

from gen.congestion import net_kind
from hdl.params import CLOCK_MHZ

__all__ = ["critical_path", "read_sdf", "endpoint_slack", "failing_kinds", "format_slack",
           "main"]

_TRIPLE = r"\((-?[\d.]+):(-?[\d.]+):(-?[\d.]+)\)"
_INTERCONNECT = re.compile(r"\(INTERCONNECT (\S+) (\S+) " + _TRIPLE)
_IOPATH = re.compile(r"\(IOPATH (\S+) (\S+) " + _TRIPLE)
_SETUP = re.compile(r"\(SETUPHOLD \((?:posedge|negedge) (\S+)\) \(posedge \S+\) " + _TRIPLE)
_INSTANCE = re.compile(r"\(INSTANCE ([^)]*)\)")


def _endpoint(step: dict, side: str) -> str:
    cell = step[side]["cell"]
    port = step[side].get("port")
    return f"{cell}.{port}" if port else cell


def critical_path(report: dict) -> dict | None:
    """The slowest register-to-register path of a nextpnr ``--report`` JSON.

    Parameters
    ----------
    report : dict
        nextpnr's report (``critical_paths``, one per clock pair).

    Returns
    -------
    dict or None
        ``start`` and ``end`` (cell.port), ``delay_ns`` (sum of the steps), ``logic_ns`` and
        ``routing_ns``, ``logic_levels`` (logic steps outside carry chains) and ``sources``
        (Amaranth source lines of the path's nets, in path order, without repeats); None
        if the report has no path.
    """
    paths = report.get("critical_paths", [])
    # The clock's own register-to-register paths set fmax; paths from or to pins do not.
    internal = [pth for pth in paths if str(pth.get("from", "")).startswith("posedge")
                and pth.get("from") == pth.get("to")]
    best = None
    for path in internal or paths:
        steps = path.get("path", [])
        if steps:
            delay = sum(float(st.get("delay", 0.0)) for st in steps)
            if best is None or delay > best[0]:
                best = (delay, steps)
    if best is None:
        return None
    delay, steps = best
    logic = [st for st in steps if st.get("type") == "logic"]
    sources: list[str] = []
    for st in steps:
        for src in st.get("sources", []):
            # Keep the project's own lines: the design is what a reader can change.
            short = src.split("/hdl/", 1)[-1] if "/hdl/" in src else None
            if short and f"hdl/{short}" not in sources:
                sources.append(f"hdl/{short}")
    return {
        "start": _endpoint(steps[0], "from"),
        "end": _endpoint(steps[-1], "to"),
        "delay_ns": round(delay, 3),
        "logic_ns": round(sum(float(st.get("delay", 0.0)) for st in logic), 3),
        "routing_ns": round(sum(float(st.get("delay", 0.0)) for st in steps
                                if st.get("type") == "routing"), 3),
        "logic_levels": sum(1 for st in logic if float(st.get("delay", 0.0)) > 0.1),
        "sources": sources,
    }


def _unescape(name: str) -> str:
    return re.sub(r"\\(.)", r"\1", name)


def _pin(text: str) -> str:
    """``instance/port`` of an SDF pin, its escapes removed (the last unescaped ``/``
    separates the port)."""
    for i in range(len(text) - 1, -1, -1):
        if text[i] == "/" and (i == 0 or text[i - 1] != "\\"):
            return f"{_unescape(text[:i])}/{text[i + 1:]}"
    raise ValueError(f"not an SDF pin: {text!r}")


def read_sdf(path) -> dict:
    """The timing graph of an SDF file (delays in ps, the maximum of each triple).

    Returns
    -------
    dict
        ``edges`` (``{pin: [(pin, delay)]}``: nets and cells' combinational arcs),
        ``launch`` (``{pin: clock-to-output delay}``: a register's or a RAM's outputs) and
        ``setup`` (``{pin: setup time}``: the inputs a clock edge captures).

    Raises
    ------
    ValueError
        Not an SDF file with cells (nextpnr ``--sdf``).
    """
    text = Path(path).read_text()
    if "(DELAYFILE" not in text:
        raise ValueError(f"{path}: not an SDF file (nextpnr --sdf FILE writes one)")
    edges: dict[str, list] = collections.defaultdict(list)
    launch: dict[str, float] = {}
    setup: dict[str, float] = {}
    for m in _INTERCONNECT.finditer(text):
        edges[_pin(m[1])].append((_pin(m[2]), float(m[5])))
    for cell in text.split("(CELL")[1:]:
        inst = _INSTANCE.search(cell)
        if inst is None:
            continue
        name = _unescape(inst[1].strip())
        for m in _IOPATH.finditer(cell):
            src, dst, delay = m[1], m[2], float(m[5])
            if src.startswith("CLK"):       # a register's (or a RAM port's) clock-to-out
                key = f"{name}/{dst}"
                launch[key] = max(delay, launch.get(key, 0.0))
            else:
                edges[f"{name}/{src}"].append((f"{name}/{dst}", delay))
        for m in _SETUP.finditer(cell):
            key = f"{name}/{m[1]}"
            setup[key] = max(float(m[4]), setup.get(key, 0.0))
    if not launch and not setup:
        raise ValueError(f"{path}: no registers in the SDF file")
    return {"edges": dict(edges), "launch": launch, "setup": setup}


def endpoint_slack(graph: dict, period_ps: float) -> dict:
    """Setup slack of every register input of :func:`read_sdf`'s graph at ``period_ps``.

    Arrival times propagate from the launching pins (their clock-to-out) through the nets and
    cells, the latest arrival at every pin kept with the pin it came from; a launching pin
    starts a new path whatever reaches it. Pins on combinational loops are left out.

    Returns
    -------
    dict
        ``slack`` (``{endpoint: ps}``), ``start`` (``{endpoint: the start pin of its worst
        path}``), ``path`` (a function: endpoint -> ``[(pin, arrival)]``), ``loops`` (pins
        left out).
    """
    edges, launch, setup = graph["edges"], graph["launch"], graph["setup"]
    indegree: collections.Counter = collections.Counter()
    for outs in edges.values():
        for sink, _ in outs:
            indegree[sink] += 1
    pins = set(edges) | set(indegree) | set(launch) | set(setup)
    arrival = {p: launch.get(p, float("-inf")) for p in pins if indegree[p] == 0}
    came = {p: None for p in arrival}
    order = list(arrival)
    left = dict(indegree)
    for pin in order:                       # grows while walking: a topological order
        for sink, delay in edges.get(pin, ()):
            t = arrival[pin] + delay
            if sink not in arrival or t > arrival[sink]:
                arrival[sink], came[sink] = t, pin
            left[sink] -= 1
            if left[sink] == 0:
                if sink in launch:
                    arrival[sink], came[sink] = launch[sink], None
                order.append(sink)
    done = set(order)

    def start(pin):
        while came.get(pin) is not None:
            pin = came[pin]
        return pin

    def path(pin):
        chain = []
        while pin is not None:
            chain.append((pin, arrival[pin]))
            pin = came.get(pin)
        return chain[::-1]

    slack = {p: period_ps - arrival[p] - s for p, s in setup.items()
             if p in done and arrival.get(p, float("-inf")) > float("-inf")}
    return {"slack": slack, "start": {p: start(p) for p, v in slack.items() if v < 0},
            "path": path, "loops": len(pins) - len(done)}


def _cell_kind(pin: str) -> str:
    return net_kind(pin.rsplit("/", 1)[0])


def _failing_pairs(result: dict) -> collections.Counter:
    """(start kind, end kind) of every failing endpoint of :func:`endpoint_slack`."""
    return collections.Counter((_cell_kind(result["start"][p]), _cell_kind(p))
                               for p, v in result["slack"].items() if v < 0)


def failing_kinds(path, freq_mhz: float, top: int = 5) -> dict:
    """What ``make timing`` records of a seed's SDF: endpoint and failing counts, the worst
    slack and the ``top`` most frequent (start kind, end kind) pairs of the failing paths.

    Returns
    -------
    dict
        ``endpoints``, ``failing``, ``worst_slack_ps`` and ``kinds``: ``[[start kind, end
        kind, count]]``, most frequent first.
    """
    period = 1e6 / freq_mhz
    result = endpoint_slack(read_sdf(path), period)
    slack = result["slack"]
    pairs = _failing_pairs(result)
    return {"endpoints": len(slack), "failing": sum(pairs.values()),
            "worst_slack_ps": round(min(slack.values()), 1) if slack else None,
            "kinds": [[a, b, n] for (a, b), n in pairs.most_common(top)]}


def format_slack(result: dict, period_ps: float, top: int = 20, paths: int = 3) -> str:
    """Text summary of :func:`endpoint_slack`: counts, the failing endpoints by kind, by
    (start kind, end kind), and the worst ``paths`` paths pin by pin."""
    slack = result["slack"]
    failing = sorted((v, p) for p, v in slack.items() if v < 0)
    worst = min(slack.values()) if slack else 0.0
    lines = [f"{len(slack):,} endpoints at {1e6 / period_ps:.1f} MHz ({period_ps:.0f} ps): "
             f"{len(failing):,} failing, worst slack {worst:.0f} ps "
             f"(fmax {1e6 / (period_ps - worst):.1f} MHz)"]
    if result["loops"]:
        lines.append(f"({result['loops']:,} pins on combinational loops left out)")
    if not failing:
        return "\n".join(lines)
    ends = collections.Counter(_cell_kind(p) for _v, p in failing)
    pairs = _failing_pairs(result)
    lines.append(f"{'failing':>8}  kind of endpoint")
    lines += [f"{n:>8,}  {kind}" for kind, n in ends.most_common(top)]
    lines.append(f"{'failing':>8}  start kind -> end kind")
    lines += [f"{n:>8,}  {a} -> {b}" for (a, b), n in pairs.most_common(top)]
    for v, p in failing[:paths]:
        lines.append(f"path to {p} (slack {v:.0f} ps):")
        prev = 0.0
        for pin, t in result["path"](p):
            lines.append(f"  {t:>8.0f} ps  +{t - prev:>6.0f}  {pin}")
            prev = t
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m gen.slack",
        description="Setup slack of every endpoint from nextpnr's SDF (--sdf FILE), the "
                    "failing endpoints by kind.")
    parser.add_argument("sdf", help="SDF file written by nextpnr --sdf")
    parser.add_argument("--freq", type=float, default=CLOCK_MHZ,
                        help=f"clock in MHz (default {CLOCK_MHZ:g})")
    parser.add_argument("--top", type=int, default=20, help="kinds to list")
    parser.add_argument("--paths", type=int, default=3, help="worst paths to show pin by pin")
    args = parser.parse_args(argv)
    try:
        if not args.freq > 0:
            raise ValueError(f"--freq must be positive, not {args.freq:g}")
        period = 1e6 / args.freq
        result = endpoint_slack(read_sdf(args.sdf), period)
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(format_slack(result, period, args.top, args.paths))
    return 0


if __name__ == "__main__":
    sys.exit(main())
