"""Speed and work benchmarks: ``python -m sim.benchmarks --out DIR`` (``make bench``).

Writes ``DIR/bench.json`` and ``DIR/bench.md``. Every speed is compared with a baseline
measured in the same run: the exact golden-model iteration against a numpy float64 Jacobi
iteration on the same grid, and the block-synchronous schedule with increasing precision
against plain Jacobi at pmax on the same map.

The timing functions are public because the report's speed experiment
(:mod:`sim.report.speed`) measures with them too: one way of timing, two readers.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hdl.params import CLOCK_MHZ, HarmonicConfig
from sim import golden
from sim.hardware import runner
from sim.maps import load_map

__all__ = ["median_time", "float64_step", "map_block", "goal_grid", "float64_iteration_time",
           "exact_iteration_time", "iteration_times", "timed_jacobi", "ScheduleTiming",
           "schedule_timing", "iteration_speed", "schedule_work", "SIMULATOR_RUNS",
           "simulator_speed", "main"]

MAPS = Path(__file__).resolve().parents[1] / "examples" / "maps" / "movingai"

#: The paper's configuration (the default): its array is the block of the per-iteration
#: benchmark, its cluster, pmax and I those of the schedule benchmark.
DEFAULT = HarmonicConfig()

#: Maps of the schedule benchmark and the block shape each is cut into.
SCHEDULE_MAPS = (("maze-32-32-2", (18, 18)), ("den009d", (18, 30)), ("arena", (30, 30)))


# -- timing -----------------------------------------------------------------------------------
def median_time(fn, repeat: int, min_time: float = 0.0) -> float:
    """Median seconds of ``fn()`` after one warm-up call.

    Parameters
    ----------
    fn : callable
    repeat : int
        Calls at least.
    min_time : float
        Seconds to keep calling at least, so that a fast ``fn`` is not timed on noise.
    """
    fn()
    times = []
    t_start = time.perf_counter()
    while len(times) < repeat or time.perf_counter() - t_start < min_time:
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def float64_step(const: np.ndarray, sat: np.ndarray):
    """A numpy float64 Jacobi iteration on the grid (outside = 0): the software baseline.

    Parameters
    ----------
    const, sat : ndarray of bool
        Constant nodes and goals.

    Returns
    -------
    callable
        Each call does one iteration from the last one's values (from the constants on the
        first call) and returns the new values.
    """
    cval = np.where(sat, 1.0, 0.0)
    free = ~const
    state = {"v": cval.copy()}
    pad = np.zeros((const.shape[0] + 2, const.shape[1] + 2))

    def step():
        pad[1:-1, 1:-1] = state["v"]
        new = 0.25 * (pad[:-2, 1:-1] + pad[2:, 1:-1] + pad[1:-1, 2:] + pad[1:-1, :-2])
        state["v"] = np.where(free, new, cval)
        return state["v"]
    return step


def map_block(name: str = "AR0402SR", shape=DEFAULT.array) -> np.ndarray:
    """Free cells of a bundled MovingAI map in a block of ``shape`` (outside = obstacle)."""
    grid = load_map(MAPS / f"{name}.map")
    free = np.zeros(tuple(shape), bool)
    rows, cols = min(grid.rows, shape[0]), min(grid.cols, shape[1])
    free[:rows, :cols] = grid.free[:rows, :cols]
    return free


def goal_grid(free: np.ndarray, goal) -> tuple[np.ndarray, np.ndarray]:
    """``const`` and ``sat`` of a map with one goal at ``goal = (x, y)``."""
    const, sat = ~free, np.zeros_like(free)
    const[goal[1], goal[0]] = sat[goal[1], goal[0]] = True
    return const, sat


def float64_iteration_time(const, sat, *, repeat: int, min_time: float = 0.0) -> float:
    """Median seconds of one numpy float64 Jacobi iteration (:func:`float64_step`)."""
    return median_time(float64_step(const, sat), repeat, min_time)


def exact_iteration_time(const, sat, precision: int, *, repeat: int,
                         min_time: float = 0.0) -> float:
    """Median seconds of one exact golden-model iteration at ``precision`` bits.

    Timed on the values after 50 iterations, so that the digits are not all zero (the
    arithmetic does the same work, but a realistic state costs nothing to reach).
    """
    v, _ = golden.jacobi(const, sat, precision, max_iterations=50)
    cv = golden.const_value(sat, precision)
    return median_time(lambda: golden.update(golden.padded(v), const, cv, precision), repeat,
                       min_time)


def iteration_times(const, sat, precisions, *, repeat: int, float_repeat: int,
                    float_min_time: float = 0.0) -> list[dict]:
    """One iteration of a grid: exact at each precision, float64 once, and the hardware.

    Parameters
    ----------
    const, sat : ndarray of bool
    precisions : sequence of int
    repeat : int
        Timed calls of each exact iteration at least.
    float_repeat : int
        Timed calls of the float64 iteration at least (it is much faster).
    float_min_time : float
        Seconds to time the float64 iteration at least.

    Returns
    -------
    list of dict
        Per precision: ``precision``, ``exact_s``, ``float64_s`` and ``hardware_s`` (cycles
        of one iteration at :data:`hdl.params.CLOCK_MHZ`).
    """
    t_float = float64_iteration_time(const, sat, repeat=float_repeat, min_time=float_min_time)
    return [{"precision": p,
             "exact_s": exact_iteration_time(const, sat, p, repeat=repeat),
             "float64_s": t_float,
             "hardware_s": DEFAULT.iteration_cycles(p) / (CLOCK_MHZ * 1e6)}
            for p in precisions]


def timed_jacobi(const, sat, precision: int) -> tuple[int, float]:
    """Plain exact Jacobi to its fixed point: ``(iterations, seconds)``."""
    t0 = time.perf_counter()
    _, iterations = golden.jacobi(const, sat, precision)
    return iterations, time.perf_counter() - t0


@dataclass
class ScheduleTiming:
    """A blocked run with increasing precision and plain Jacobi on the same problem, timed.

    Attributes
    ----------
    result : golden.Result
        The blocked run.
    golden_s : float
        Seconds of the blocked run.
    plain_iterations, plain_s : int, float
        Plain Jacobi at pmax to its fixed point, on the whole (padded) environment.
    final_iterations, final_s : int or None, float or None
        The same at the run's final precision (``None`` unless asked for).
    """

    result: golden.Result
    golden_s: float
    plain_iterations: int
    plain_s: float
    final_iterations: int | None = None
    final_s: float | None = None


def schedule_timing(config: HarmonicConfig, problem: golden.Problem, *,
                    final_precision: bool = False) -> ScheduleTiming:
    """Time the golden model's run of ``config`` against plain Jacobi at ``config.pmax``.

    Parameters
    ----------
    config : HarmonicConfig
    problem : golden.Problem
    final_precision : bool
        Also time plain Jacobi at the precision the run ended at (software that knew the
        precision needed in advance); the run at pmax is reused when they are the same.

    Returns
    -------
    ScheduleTiming
    """
    t0 = time.perf_counter()
    result = golden.GoldenModel(config, problem).run()
    golden_s = time.perf_counter() - t0
    plain_it, plain_s = timed_jacobi(problem.const, problem.sat, config.pmax)
    timing = ScheduleTiming(result, golden_s, plain_it, plain_s)
    if final_precision:
        timing.final_iterations, timing.final_s = (
            (plain_it, plain_s) if result.precision == config.pmax
            else timed_jacobi(problem.const, problem.sat, result.precision))
    return timing


# -- the two benchmarks -----------------------------------------------------------------------
def iteration_speed(repeat: int = 7) -> list[dict]:
    """One Jacobi iteration of a block of the default array: exact at p bits vs float64.

    The AR0402SR map in the block, one goal at its first free cell, p = pmax and 1024.
    """
    free = map_block()
    ys, xs = np.nonzero(free)
    const, sat = goal_grid(free, (xs[0], ys[0]))
    grid = f"{DEFAULT.rows}x{DEFAULT.cols}"
    return [{"grid": grid, "precision": t["precision"], "exact_ms": t["exact_s"] * 1e3,
             "float64_ms": t["float64_s"] * 1e3,
             "ratio_vs_float64": t["exact_s"] / t["float64_s"],
             f"hardware_us_{CLOCK_MHZ}MHz": t["hardware_s"] * 1e6}
            for t in iteration_times(const, sat, (DEFAULT.pmax, 1024), repeat=repeat,
                                     float_repeat=repeat * 10)]


def schedule_work() -> list[dict]:
    """Block iterations and node updates: blocks + increasing precision vs plain Jacobi."""
    out = []
    for name, array in SCHEDULE_MAPS:
        grid = load_map(MAPS / f"{name}.map")
        ys, xs = np.nonzero(grid.free)
        goal = (int(xs[len(xs) // 2]), int(ys[len(xs) // 2]))
        blocks = (-(-grid.rows // array[0]), -(-grid.cols // array[1]))
        fast = HarmonicConfig(array=array, cluster=DEFAULT.cluster, blocks=blocks,
                              pmax=DEFAULT.pmax, iters=DEFAULT.iters)
        problem = golden.prepare(grid.free, [goal], fast)
        t = schedule_timing(fast, problem)
        r = t.result
        er, ec = fast.env_shape
        fast_updates = r.block_iterations * array[0] * array[1]
        plain_updates = t.plain_iterations * er * ec
        plain_cycles_same_array = (t.plain_iterations * fast.n_blocks
                                   * fast.iteration_cycles(fast.pmax))
        out.append({
            "map": name, "array": list(array), "blocks": list(blocks),
            "status": r.status, "final_precision": r.precision,
            "block_iterations": r.block_iterations, "node_updates": fast_updates,
            "cycles": r.cycles, "golden_s": t.golden_s,
            "plain_iterations_at_pmax": t.plain_iterations, "plain_node_updates": plain_updates,
            "plain_cycles_same_array": plain_cycles_same_array, "plain_s": t.plain_s,
            "node_update_ratio": plain_updates / fast_updates,
            "cycle_ratio": plain_cycles_same_array / r.cycles,
        })
    return out


#: Simulator speed: (simulator, configuration, cycles run). The small array is the demo's
#: design, the large one the paper's; the cycles keep each measurement to a minute or two.
SIMULATOR_RUNS = (
    ("verilator", HarmonicConfig(array=(12, 18), blocks=(2, 2), pmax=96), 400_000),
    ("verilator", HarmonicConfig(blocks=(2, 2)), 40_000),
    ("icarus", HarmonicConfig(array=(12, 18), blocks=(2, 2), pmax=96), 4_000),
    ("icarus", HarmonicConfig(blocks=(2, 2)), 400),
)


def simulator_speed(runs=SIMULATOR_RUNS, sims=runner.SIMULATORS) -> list[dict]:
    """Cycles per second of each simulator on the generated design, the build apart.

    The map is ``den009d`` cut to the environment with its goal at 12,28, loaded through
    the host bus; the design then runs the given cycles with the bench waiting on one timer
    (no Python per clock), and the speed is those cycles over the wall and the CPU seconds
    of the simulator process. ``build_s`` is the build's own time as recorded when it was
    made (``build_cached`` says whether this run found it in the cache).
    """
    grid = load_map(MAPS / "den009d.map")
    out = []
    for sim, config, cycles in runs:
        if sim not in sims:
            continue
        er, ec = config.env_shape
        free = grid.free[:er, :ec]
        problem = golden.prepare(free, [(12, 28)], config)
        t0 = time.perf_counter()
        made = runner.build(config, sim)
        build_wall = time.perf_counter() - t0
        hw = runner.run_problems(config, [runner.Problem(problem.const, problem.sat,
                                                         run_cycles=cycles)], sim=sim)[0]
        out.append({
            "simulator": sim, "array": f"{config.rows}x{config.cols}",
            "blocks": f"{config.blocks[0]}x{config.blocks[1]}", "pmax": config.pmax,
            "nodes": config.rows * config.cols, "build_s": made.seconds,
            "build_cached": not made.made_now, "build_wall_s": round(build_wall, 1),
            "load_s": round(hw["load_seconds"], 2), "cycles": hw["sim_clocks"],
            "run_s": round(hw["sim_seconds"], 2), "cycles_per_s": hw["cycles_per_second"],
            "cycles_per_cpu_s": hw["cycles_per_cpu_second"],
        })
    return out


def _table(rows: list[dict], keys: list[str]) -> str:
    def fmt(v):
        return f"{v:.4g}" if isinstance(v, float) else str(v)
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(fmt(r[k]) for k in keys) + " |" for r in rows]
    return "\n".join(lines)


def main(argv=None) -> int:
    """``python -m sim.benchmarks [--out DIR] [--repeat N]``; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m sim.benchmarks",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="build/bench")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--sim", action="append", choices=runner.SIMULATORS,
                    help="simulators of the simulator-speed section (default: both)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    speed = iteration_speed(args.repeat)
    work = schedule_work()
    sims = simulator_speed(sims=args.sim or runner.SIMULATORS)
    (out / "bench.json").write_text(json.dumps({"iteration": speed, "schedule": work,
                                                "simulators": sims}, indent=2) + "\n")
    c = DEFAULT
    md = ["# Benchmarks", "", f"## One iteration of a {c.rows}x{c.cols} block (median)", "",
          _table(speed, ["grid", "precision", "exact_ms", "float64_ms", "ratio_vs_float64",
                         f"hardware_us_{CLOCK_MHZ}MHz"]),
          "", f"## Blocks + increasing precision (I = {c.iters}, arithmetic to {c.pmax}) vs "
          f"plain Jacobi at {c.pmax}",
          "", _table(work, ["map", "array", "blocks", "final_precision", "block_iterations",
                            "node_updates", "plain_iterations_at_pmax", "plain_node_updates",
                            "node_update_ratio", "cycles", "plain_cycles_same_array",
                            "cycle_ratio"]),
          "", "## Simulators on the generated design (run apart from build and bus load)", "",
          _table(sims, ["simulator", "array", "blocks", "pmax", "nodes", "build_s",
                        "build_cached", "load_s", "cycles", "run_s", "cycles_per_s",
                        "cycles_per_cpu_s"]), ""]
    (out / "bench.md").write_text("\n".join(md))
    print("\n".join(md))
    print(f"wrote {out}/bench.json and {out}/bench.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
