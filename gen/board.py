"""``harmonic build --board NAME`` and ``harmonic board run``: the design on a real board.

``build`` elaborates :class:`hdl.board.BoardTop` with the board's ``amaranth-boards`` platform
(which writes the RTLIL, the Yosys script and the pin constraints), then runs the PyPI tools
itself in the output folder, so that nextpnr's JSON report can be kept: Yosys ``synth_ecp5``,
``nextpnr-ecp5`` (with ``--timing-allow-fail``, so that a missed clock is reported rather than
hidden) and ``ecppack``. It writes ``DIR/<name>.bit`` and ``.svf``, ``DIR/report.json`` and
``DIR/report.md`` (configuration, LUT4 / DP16KD use, fmax against the board clock, times,
bitstream size, how to program the board) and exits 1 when the clock is not met.

``board run`` is ``harmonic simulate`` with the board in place of the simulator: the same host
procedures (:mod:`sim.hardware.job`) over a serial port (:class:`sim.hardware.uart.SerialPort`),
the same comparison with the golden model and the same outputs.
"""

from __future__ import annotations

import asyncio
import json
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from gen import simulate
from gen.options import Staging, UsageError
from gen.timing import KEEP_REPLICAS, ROUTERS, ToolNotFoundError, find_tool
from hdl.board import BOARDS, BoardTop, clocks_per_bit, pll_dividers
from hdl.emit import CLUSTER_MODULE, cluster_verilog
from hdl.params import HarmonicConfig
from hdl.uart import MAX_BURST
from sim.hardware.host import HardwareError
from sim.hardware.job import run_job
from sim.hardware.uart import LinkError, SerialPort, UartLink, traffic

__all__ = ["NAME", "board_spec", "build_board", "write_reports", "uart_figures", "cmd_build",
           "cmd_board_run", "add_build_args", "add_run_args"]

#: Base name of the build's files.
NAME = "harmonic_board"
#: nextpnr-ecp5 device option of each part.
NEXTPNR_DEVICE = {"LFE5U-12F": "--12k", "LFE5U-25F": "--25k", "LFE5U-45F": "--45k",
                  "LFE5U-85F": "--85k"}


def _add_overrides(p) -> None:
    g = p.add_argument_group("overrides of the board's configuration (build and run alike)")
    g.add_argument("--array", metavar="RxC", help="nodes of the array (default: the board's)")
    g.add_argument("--blocks", metavar="RxC")
    g.add_argument("--pmax", type=int, metavar="P")
    g.add_argument("--iters", type=int, metavar="I")
    g.add_argument("--clock", type=float, metavar="MHZ", help="design clock (a PLL makes it)")
    g.add_argument("--baud", type=int)


def add_build_args(p) -> None:
    """Flags of ``harmonic build``: the board, and what may override its configuration."""
    p.add_argument("--board", required=True, help=f"one of {', '.join(BOARDS)}")
    _add_overrides(p)
    p.add_argument("--seed", type=int, default=1, help="nextpnr placement seed")
    p.add_argument("--router", choices=ROUTERS, default=ROUTERS[0],
                   help="nextpnr router (default %(default)s; try router2 for the large "
                        "arrays, where router1 stalls in congestion)")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("-q", "--quiet", action="store_true")


def add_run_args(p) -> None:
    """Flags of ``harmonic board run`` besides the map's and the configuration's."""
    p.add_argument("--board", default=next(iter(BOARDS)), help=f"one of {', '.join(BOARDS)}")
    p.add_argument("--port", required=True, metavar="DEV", help="serial port (/dev/ttyUSB0)")
    _add_overrides(p)
    p.add_argument("--schedule", metavar="P1,P2,...", help="precision levels (default "
                   "arithmetic up to the board's pmax)")
    p.add_argument("--precision", type=int, metavar="P", help="a single precision level")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("-q", "--quiet", action="store_true")


class BuildError(RuntimeError):
    """A tool of the build failed (one line, naming its log)."""


def _tool(cmd: list[str], cwd: Path, log: str, what: str) -> float:
    """Run one tool in the build folder (YoWASP tools see only their working folder);
    seconds taken."""
    start = time.monotonic()
    with open(cwd / log, "w") as f:
        code = subprocess.run(cmd, cwd=cwd, stdout=f, stderr=subprocess.STDOUT).returncode
    if code != 0:
        errors = [line.strip() for line in (cwd / log).read_text(errors="replace").splitlines()
                  if line.lstrip().startswith("ERROR")]
        raise BuildError(f"{what} failed: {errors[-1] if errors else f'exit status {code}'} "
                         f"(log: {log})")
    return time.monotonic() - start


def _shape(text: str | None, flag: str, default):
    if text is None:
        return default
    try:
        r, c = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise UsageError(f"{flag} {text!r}: expected ROWSxCOLS, e.g. 12x18") from None
    return r, c


def board_spec(args):
    """The board's :class:`hdl.board.BoardSpec` with the flags' overrides."""
    if args.board not in BOARDS:
        raise UsageError(f"--board {args.board!r}: unknown board; choose {', '.join(BOARDS)}")
    spec = BOARDS[args.board]
    c = spec.config
    try:
        config = HarmonicConfig(
            array=_shape(getattr(args, "array", None), "--array", c.array),
            cluster=c.cluster,
            blocks=_shape(getattr(args, "blocks", None), "--blocks", c.blocks),
            pmax=getattr(args, "pmax", None) or c.pmax,
            iters=getattr(args, "iters", None) or c.iters)
        spec = replace(spec, config=config,
                       clock_mhz=getattr(args, "clock", None) or spec.clock_mhz,
                       baud=args.baud or spec.baud)
        clocks_per_bit(spec.clock_mhz * 1e6, spec.baud)
        if spec.clock_mhz != spec.oscillator_mhz:
            pll_dividers(spec.oscillator_mhz, spec.clock_mhz)
    except (TypeError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    return spec


def build_board(spec, out: Path, *, seed: int = 1, router: str = ROUTERS[0],
                quiet: bool = True) -> dict:
    """Bitstream and reports of ``spec``'s design in ``out`` (see the module description).

    Returns
    -------
    dict
        What ``report.json`` holds.
    """
    out = Path(out)
    t_start = time.monotonic()
    platform = spec.platform()
    platform.add_file(f"{CLUSTER_MODULE}.v", cluster_verilog(spec.config))
    top = BoardTop(spec, cluster_module=CLUSTER_MODULE)
    # The bus tree's copies stay copies (KEEP_REPLICAS, hdl/bus_tree.py).
    plan = platform.build(top, name=NAME, build_dir=str(out), do_build=False,
                          script_after_read=KEEP_REPLICAS)
    plan.extract(str(out))
    elaborate_s = time.monotonic() - t_start
    yosys = find_tool("yosys")
    nextpnr = find_tool("nextpnr-ecp5")
    ecppack = find_tool("ecppack")
    say = (lambda *a: None) if quiet else (lambda m: print(f"  {m}", file=sys.stderr))
    say(f"elaborated {spec.config.describe()} in {elaborate_s:.0f} s; Yosys synth_ecp5 ...")
    synth_s = _tool([*yosys, "-q", "-l", f"{NAME}.rpt", f"{NAME}.ys"], out, "yosys.log",
                    "Yosys synth_ecp5")
    say(f"synthesised in {synth_s:.0f} s; nextpnr-ecp5 (seed {seed}, {router}) ...")
    pnr_s = _tool([*nextpnr, NEXTPNR_DEVICE[spec.part], "--package", spec.package,
                  "--speed", str(platform.speed), "--json", f"{NAME}.json", "--lpf",
                  f"{NAME}.lpf", "--textcfg", f"{NAME}.config", "--report", "nextpnr.json",
                   "--seed", str(seed), "--router", router, "--timing-allow-fail",
                   "--log", f"{NAME}.tim"],
                  out, "nextpnr.log", "nextpnr-ecp5")
    say(f"placed and routed in {pnr_s:.0f} s; ecppack ...")
    pack_s = _tool([*ecppack, "--compress", "--input", f"{NAME}.config", "--bit",
                    f"{NAME}.bit", "--svf", f"{NAME}.svf"], out, "ecppack.log", "ecppack")
    return write_reports(spec, out, seed, router=router, seconds={
        "elaborate": round(elaborate_s, 1), "yosys": round(synth_s, 1),
        "nextpnr": round(pnr_s, 1), "ecppack": round(pack_s, 1),
        "total": round(time.monotonic() - t_start, 1)})


def write_reports(spec, out: Path, seed: int, *, seconds: dict,
                  router: str = ROUTERS[0]) -> dict:
    """``report.json`` and ``report.md`` of a finished build in ``out`` (from nextpnr's
    report and the bitstream); returns the report."""
    out = Path(out)
    pnr = json.loads((out / "nextpnr.json").read_text())
    report = _report(spec, out, pnr, seed, seconds)
    report["router"] = router
    (out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    (out / "report.md").write_text(_table(report))
    return report


def uart_figures(spec) -> dict:
    """Line time of the host traffic at the board's baud rate and configuration (8N1: ten
    bits a byte; a command waits for its answer, so the two directions add up). The USB
    round trip of each command comes on top: ``commands`` says how many there are."""
    rate = spec.baud / 10
    out = {"line_bytes_per_s": rate}
    for name, t in traffic(spec.config, spec.config.pmax).items():
        total = t["bytes_sent"] + t["bytes_received"]
        out[name] = {**t, "seconds": round(total / rate, 3),
                     "payload_bytes_per_s": round(4 * t["words"] / (total / rate))}
    return out


def _report(spec, out: Path, pnr: dict, seed: int, seconds: dict) -> dict:
    util = {bel: {"used": v["used"], "available": v["available"]}
            for bel, v in pnr.get("utilization", {}).items() if v.get("used")}
    clocks = {net: {"achieved_mhz": round(float(v["achieved"]), 2),
                    "constraint_mhz": round(float(v["constraint"]), 2)}
              for net, v in pnr.get("fmax", {}).items()}
    worst = min((c["achieved_mhz"] for c in clocks.values()), default=0.0)
    design = min(clocks.values(), key=lambda c: -c["constraint_mhz"], default=None)
    meets = bool(clocks) and all(c["achieved_mhz"] >= c["constraint_mhz"]
                                 for c in clocks.values())
    c = spec.config
    bit = out / f"{NAME}.bit"
    return {
        "board": spec.name, "part": spec.part, "package": spec.package,
        "config": {**c.as_dict(), "schedule": list(c.schedule), "nodes": c.rows * c.cols,
                   "clusters": c.n_clusters, "environment": list(c.env_shape)},
        "clock_mhz": spec.clock_mhz, "oscillator_mhz": spec.oscillator_mhz,
        "pll": spec.clock_mhz != spec.oscillator_mhz,
        "baud": spec.baud, "clocks_per_bit": spec.clocks_per_bit,
        "uart_timeout_ms": spec.timeout_ms, "max_burst_words": MAX_BURST,
        "uart": uart_figures(spec),
        "seed": seed, "clocks": clocks, "fmax_mhz": worst,
        "design_clock": design, "meets_timing": meets,
        "utilization": util,
        "lut4": util.get("TRELLIS_COMB", {}).get("used"),
        "dp16kd": util.get("DP16KD", {}).get("used"),
        "seconds": seconds,
        "bitstream": {"bit": bit.name, "bit_bytes": bit.stat().st_size,
                      "svf": f"{NAME}.svf", "svf_bytes": (out / f"{NAME}.svf").stat().st_size},
        "program": spec.program.format(bit=bit.name),
        "program_sram_svf": f"openFPGALoader -b ulx3s {NAME}.svf (or any JTAG SVF player)",
    }


def _table(r: dict) -> str:
    c = r["config"]
    u = r["utilization"]
    rows = [("board / part", f"{r['board']} / {r['part']} ({r['package']})"),
            ("configuration", f"array {c['array'][0]}x{c['array'][1]} "
                              f"({c['clusters']} clusters of {c['cluster'][0]}x{c['cluster'][1]}"
                              f"), blocks {c['blocks'][0]}x{c['blocks'][1]}, pmax {c['pmax']}, "
                              f"I {c['iters']}")]
    for bel in ("TRELLIS_COMB", "TRELLIS_FF", "DP16KD", "MULT18X18D", "EHXPLLL"):
        if bel in u:
            rows.append((bel, f"{u[bel]['used']} / {u[bel]['available']} "
                              f"({100 * u[bel]['used'] / u[bel]['available']:.1f} %)"))
    for net, v in r["clocks"].items():
        rows.append((f"fmax {net}", f"{v['achieved_mhz']} MHz (constraint "
                                    f"{v['constraint_mhz']} MHz)"))
    rows.append(("meets timing", f"{r['meets_timing']} (seed {r['seed']}, "
                                 f"{r.get('router', ROUTERS[0])})"))
    rows.append(("UART", f"{r['baud']} baud, {r['clocks_per_bit']} clocks per bit, "
                         f"{r['uart']['line_bytes_per_s']:.0f} bytes/s on the line"))
    for name in ("load", "verify", "read_values"):
        t = r["uart"][name]
        rows.append((f"UART {name} (p = pmax)", f"{t['words']} words in {t['commands']} "
                     f"commands, {t['bytes_sent'] + t['bytes_received']} bytes, "
                     f"{t['seconds']} s, {t['payload_bytes_per_s']} payload bytes/s"))
    rows += [("build time", ", ".join(f"{k} {v} s" for k, v in r["seconds"].items())),
             ("bitstream", f"{r['bitstream']['bit']}: {r['bitstream']['bit_bytes']} bytes"),
             ("program", f"`{r['program']}`")]
    lines = ["| item | value |", "|---|---|"] + [f"| {a} | {b} |" for a, b in rows]
    return "\n".join(lines) + "\n"


def cmd_build(args) -> int:
    """``harmonic build``: check the flags, build into a staging folder, move it in."""
    spec = board_spec(args)
    staging = Staging(Path(args.out))
    try:
        with staging as tmp:
            report = build_board(spec, tmp, seed=args.seed, router=args.router,
                                 quiet=args.quiet)
    except (ToolNotFoundError, BuildError) as exc:
        raise UsageError(str(exc)) from None
    u = report["utilization"]
    print(f"wrote {args.out}/{NAME}.bit ({report['bitstream']['bit_bytes']} bytes): "
          f"{u.get('TRELLIS_COMB', {}).get('used')} LUT4, {report['dp16kd']} DP16KD, fmax "
          f"{report['fmax_mhz']} MHz for a {spec.clock_mhz:g} MHz clock "
          f"({'met' if report['meets_timing'] else 'NOT MET'}), {report['seconds']['total']:.0f} "
          f"s; program with: {report['program']}", file=sys.stderr)
    return 0 if report["meets_timing"] else 1


def cmd_board_run(args) -> int:
    """``harmonic board run``: the planning job against a board on a serial port."""
    spec = board_spec(args)
    # The board's hardware is fixed: the configuration flags of simulate are its own.
    c = spec.config
    args.array, args.cluster = f"{c.rows}x{c.cols}", f"{c.cluster[0]}x{c.cluster[1]}"
    args.blocks, args.pmax, args.iters = f"{c.blocks[0]}x{c.blocks[1]}", c.pmax, c.iters

    def on_board(config, const, sat, *, decide=(), quiet=True, events=()):
        if replace(config, schedule=c.schedule) != c:
            raise UsageError(f"the map needs configuration {config.describe()}, the board "
                             f"has {spec.config.describe()}: choose flags that match it")
        port = None
        try:
            port = SerialPort(args.port, spec.baud, spec.clock_mhz * 1e6)
            link = UartLink(port, answer_timeout_s=1.0,
                            recovery_cycles=2 * spec.timeout_clocks)
            t0 = time.perf_counter()
            result = asyncio.run(run_job(link, config, const, sat, events=events,
                                         decide=decide))
            result["wall_seconds"] = time.perf_counter() - t0
            result["sim_seconds"] = result["run_seconds"]
            result["sim_cpu_seconds"] = result["run_seconds"]
            result["sim_clocks"] = result["cycles"]
            result["cycles_per_second"] = round(result["cycles"]
                                                / max(result["run_seconds"], 1e-9))
            result["cycles_per_cpu_second"] = result["cycles_per_second"]
            result["build_seconds"], result["build_cached"] = 0.0, True
            result["link"] = link.stats.as_dict()
            result["values"] = np.array([[int(v) for v in row] for row in result["values"]],
                                        dtype=object)
            result["flags"] = np.array(result["flags"], dtype=bool)
            return result
        except (LinkError, HardwareError) as exc:
            raise UsageError(f"board on {args.port}: {exc}") from None
        finally:
            if port is not None:
                port.close()

    args.sim = f"board {spec.name} on {args.port}"
    return simulate.cmd_simulate(args, hardware=on_board)
