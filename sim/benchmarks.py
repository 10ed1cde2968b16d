"""Speed and work benchmarks: ``python -m sim.benchmarks --out DIR`` (``make bench``).

Writes ``DIR/bench.json`` and ``DIR/bench.md``. Every speed is compared with a baseline
measured in the same run: the exact golden-model iteration (the compiled kernel and the numpy
reference, :mod:`sim.golden.kernel`) against one numpy float64 Jacobi iteration on the same
grid, measured once for the whole run; whole ``harmonic plan`` runs; the peak memory of a
run at 4096 bits; the kernel's compile time (apart: it is paid once, then cached on disk); and
the block-synchronous schedule with increasing precision against plain Jacobi at pmax.

Short calls are timed in CPU seconds of this process (:func:`time.process_time`): on a shared
machine the wall clock also counts the other processes' turns. Whole plans report both.

The timing functions are public because the report's speed experiment
(:mod:`sim.report.speed`) measures with them too: one way of timing, two readers.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hdl.params import CLOCK_MHZ, HarmonicConfig
from sim import golden
from sim.golden import kernel as kernels
from sim.hardware import runner
from sim.maps import generators, load_map

__all__ = ["median_time", "float64_step", "map_block", "goal_grid", "float64_iteration_time",
           "exact_iteration_time", "reference_iteration_time", "iteration_times",
           "timed_jacobi", "ScheduleTiming", "schedule_timing", "iteration_speed",
           "compile_times", "plan_timing", "whole_plans", "peak_memory", "schedule_work",
           "SIMULATOR_RUNS", "simulator_speed", "main"]

ROOT = Path(__file__).resolve().parents[1]
MAPS = ROOT / "examples" / "maps" / "movingai"
#: Clock of the per-iteration timings: CPU seconds of this process.
CPU = time.process_time

#: The paper's configuration (the default): its array is the block of the per-iteration
#: benchmark, its cluster, pmax and I those of the schedule benchmark.
DEFAULT = HarmonicConfig()

#: Maps of the schedule benchmark and the block shape each is cut into.
SCHEDULE_MAPS = (("maze-32-32-2", (18, 18)), ("den009d", (18, 30)), ("arena", (30, 30)))


# -- timing -----------------------------------------------------------------------------------
def median_time(fn, repeat: int, min_time: float = 0.0, clock=time.perf_counter) -> float:
    """Median seconds of ``fn()`` after one warm-up call.

    Parameters
    ----------
    fn : callable
    repeat : int
        Calls at least.
    min_time : float
        Seconds (of ``clock``) to keep calling at least, so that a fast ``fn`` is not timed
        on noise.
    clock : callable
        :func:`time.perf_counter` (wall) or :data:`CPU`.
    """
    fn()
    times = []
    t_start = clock()
    while len(times) < repeat or clock() - t_start < min_time:
        t0 = clock()
        fn()
        times.append(clock() - t0)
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
    """Median CPU seconds of one numpy float64 Jacobi iteration (:func:`float64_step`)."""
    return median_time(float64_step(const, sat), repeat, min_time, CPU)


def exact_iteration_time(const, sat, precision: int, *, repeat: int, min_time: float = 0.0,
                         iters: int = DEFAULT.iters, kernel: str | None = None) -> float:
    """Median CPU seconds per iteration of an exact block visit at ``precision`` bits.

    The grid is one block; a visit of ``iters`` iterations is one call of the kernel
    (:meth:`sim.golden.kernel.Kernel.visit`, as the golden model calls it: border gathered,
    values and edges written back, stuck test only when nothing changed). Every timed call
    starts from the values after 50 iterations (restored before each, untimed): digits not
    all zero, far from the fixed point, so every visit runs all ``iters`` iterations.
    """
    k = kernels.get(kernel)
    start, _ = k.jacobi(const, sat, precision, max_iterations=50)
    L, (rows, cols) = start.shape[0], const.shape
    borders = [np.zeros((L, 1, 1, n), np.uint64) for n in (cols, cols, rows, rows)]
    v = start.copy()
    k.visit(v, *borders, const, sat, 0, 0, (rows, cols), iters, precision)  # warm-up
    times = []
    t_start = CPU()
    while len(times) < repeat or CPU() - t_start < min_time:
        v[...] = start
        t0 = CPU()
        it, _, _ = k.visit(v, *borders, const, sat, 0, 0, (rows, cols), iters, precision,
                           stuck_when_changed=False)
        times.append((CPU() - t0) / it)
        if it != iters:
            raise RuntimeError(f"visit stopped after {it} of {iters} iterations")
    return statistics.median(times)


def reference_iteration_time(const, sat, precision: int, *, repeat: int,
                             min_time: float = 0.0) -> float:
    """Median CPU seconds of one numpy reference update (:func:`sim.golden.update`) alone,
    the measurement of the golden model before the compiled kernel."""
    v, _ = golden.jacobi(const, sat, precision, max_iterations=50)
    cv = golden.const_value(sat, precision)
    return median_time(lambda: golden.update(golden.padded(v), const, cv, precision), repeat,
                       min_time, CPU)


def iteration_times(const, sat, precisions, *, repeat: int, float_repeat: int,
                    float_min_time: float = 0.0, reference: bool = False,
                    t_float: float | None = None) -> list[dict]:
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
    reference : bool
        Also time the numpy reference (``reference_s``: one update alone, ``numpy_visit_s``:
        per iteration of a reference visit) and a compiled visit of one iteration
        (``single_visit_s``: the whole call).
    t_float : float, optional
        The float64 time already measured in this run (then it is not measured again).

    Returns
    -------
    list of dict
        Per precision: ``precision``, ``exact_s`` (per iteration of a compiled visit of
        ``I`` iterations), ``float64_s`` and ``hardware_s`` (cycles of one iteration at
        :data:`hdl.params.CLOCK_MHZ`).
    """
    if t_float is None:
        t_float = float64_iteration_time(const, sat, repeat=float_repeat,
                                         min_time=float_min_time)
    out = []
    for p in precisions:
        row = {"precision": p,
               "exact_s": exact_iteration_time(const, sat, p, repeat=repeat * 10,
                                               min_time=0.5, kernel="numba"),
               "float64_s": t_float,
               "hardware_s": DEFAULT.iteration_cycles(p) / (CLOCK_MHZ * 1e6)}
        if reference:
            row["single_visit_s"] = exact_iteration_time(const, sat, p, repeat=repeat * 10,
                                                         min_time=0.5, iters=1,
                                                         kernel="numba")
            row["reference_s"] = reference_iteration_time(const, sat, p, repeat=repeat)
            row["numpy_visit_s"] = exact_iteration_time(const, sat, p, repeat=repeat,
                                                        kernel="numpy")
        out.append(row)
    return out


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


# -- the benchmarks ---------------------------------------------------------------------------
#: Precisions of the per-iteration benchmark (the issue's targets are at pmax and 1024).
ITERATION_PRECISIONS = (DEFAULT.pmax, 1024, 4096)


def iteration_block():
    """``const`` and ``sat`` of the per-iteration grid: the AR0402SR map in a block of the
    default array, one goal at its first free cell."""
    free = map_block()
    ys, xs = np.nonzero(free)
    return goal_grid(free, (xs[0], ys[0]))


def iteration_speed(repeat: int = 7, t_float: float | None = None) -> list[dict]:
    """One Jacobi iteration of a block of the default array: exact at p bits vs float64.

    Per precision: the compiled kernel per iteration of a visit of I iterations
    (``exact_ms``) and of a visit of one iteration, the whole call (``single_visit_ms``),
    the numpy reference's update alone (``numpy_ms``, what the golden model cost before the
    kernel) and per iteration of its visit, all against the one float64 time ``t_float``.
    """
    const, sat = iteration_block()
    grid = f"{DEFAULT.rows}x{DEFAULT.cols}"
    out = []
    for t in iteration_times(const, sat, ITERATION_PRECISIONS, repeat=repeat,
                             float_repeat=repeat * 10, reference=True, t_float=t_float):
        f = t["float64_s"]
        out.append({"grid": grid, "precision": t["precision"], "float64_ms": f * 1e3,
                    "numpy_ms": t["reference_s"] * 1e3,
                    "numpy_ratio": t["reference_s"] / f,
                    "numpy_visit_ms": t["numpy_visit_s"] * 1e3,
                    "exact_ms": t["exact_s"] * 1e3, "ratio_vs_float64": t["exact_s"] / f,
                    "single_visit_ms": t["single_visit_s"] * 1e3,
                    "single_visit_ratio": t["single_visit_s"] / f,
                    f"hardware_us_{CLOCK_MHZ}MHz": t["hardware_s"] * 1e6})
    return out


def _child(code: str, env: dict | None = None) -> dict:
    """Run ``code`` in a fresh interpreter on this checkout; the JSON it prints last."""
    full = dict(os.environ, PYTHONPATH=str(ROOT), **(env or {}))
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=full, check=True,
                         capture_output=True, text=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


_WARM = ("import json, time; w0, c0 = time.perf_counter(), time.process_time(); "
         "import sim.golden.kernel as k; w1, c1 = time.perf_counter(), time.process_time(); "
         "k.warm_up(); w2, c2 = time.perf_counter(), time.process_time(); "
         "print(json.dumps({'import_s': w1 - w0, 'warm_up_s': w2 - w1, "
         "'warm_up_cpu_s': c2 - c1}))")


def compile_times() -> dict:
    """The kernel's first call on a machine (compile) and a later one (loaded from the disk
    cache), each in a fresh interpreter, both on a numba cache folder of their own that
    starts empty; wall and CPU seconds of :func:`sim.golden.kernel.warm_up`."""
    with tempfile.TemporaryDirectory() as cache:
        cold = _child(_WARM, {"NUMBA_CACHE_DIR": cache})
        warm = _child(_WARM, {"NUMBA_CACHE_DIR": cache})
    return {"compile_s": cold["warm_up_s"], "compile_cpu_s": cold["warm_up_cpu_s"],
            "cached_s": warm["warm_up_s"], "cached_cpu_s": warm["warm_up_cpu_s"],
            "import_s": warm["import_s"]}


#: The 256 x 256 maps of the 16-block plans (no city map is bundled): rooms of 32 cells with
#: doors of 4 (streets and blocks), and an empty room, the slowest to converge.
PLAN_MAPS_256 = {
    "rooms-256": lambda: generators.rooms(256, 256, 32, door=4, seed=1),
    "empty-256": lambda: generators.empty_room(256, 256),
}


def _text_map(grid, path: Path) -> Path:
    path.write_text("\n".join("".join("." if f else "#" for f in row) for row in grid.free)
                    + "\n")
    return path


def plan_timing(args: list[str], kernel: str = "numba") -> dict:
    """``harmonic plan ARGS`` in a fresh interpreter: wall and CPU seconds, the summary.

    The command's progress lines go to stderr as usual; they are counted.
    """
    with tempfile.TemporaryDirectory() as tmp:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        res = subprocess.run([sys.executable, "-m", "gen.cli", "plan", *args, "--out",
                              f"{tmp}/out"], cwd=ROOT, capture_output=True, text=True,
                             env=dict(os.environ, PYTHONPATH=str(ROOT),
                                      HARMONIC_KERNEL=kernel))
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if res.returncode != 0:
            raise RuntimeError(f"harmonic plan {' '.join(args)} failed: {res.stderr.strip()}")
        summary = json.loads(Path(f"{tmp}/out/summary.json").read_text())
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"kernel": kernel, "wall_s": wall, "cpu_s": cpu,
            "progress_lines": sum(line.startswith("  level")
                                  for line in res.stderr.splitlines()),
            **{k: summary[k] for k in ("status", "precision", "sweeps", "block_iterations")}}


def whole_plans(reference: bool = False) -> list[dict]:
    """The issue's whole plans on the compiled kernel (and the numpy reference if asked).

    The bundled 512 x 512 map in 2 x 2 blocks of 258 x 258 (default pmax and schedule, the
    first scenario's goal), and 256 x 256 maps (:data:`PLAN_MAPS_256`, a goal at the middle
    free cell) at pmax 63 in 16 blocks of 66 x 72. The reference skips the empty room (its
    2.3 million block iterations take the numpy reference many minutes).
    """
    plans = [("random512-10-0 512x512, 2x2 blocks of 258x258",
              [str(MAPS / "random512-10-0.map"), "--scen",
               str(MAPS / "random512-10-0.map.scen"), "--limit", "1",
               "--array", "258x258", "--blocks", "2x2"], True)]
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, make in PLAN_MAPS_256.items():
            grid = make()
            ys, xs = np.nonzero(grid.free)
            plans.append((f"{name}, pmax 63, 4x4 blocks of 66x72",
                          [str(_text_map(grid, Path(tmp) / f"{name}.txt")), "--goal",
                           f"{xs[len(xs) // 2]},{ys[len(xs) // 2]}", "--pmax", "63",
                           "--blocks", "4x4"], name != "empty-256"))
        for name, args, with_reference in plans:
            for k in ("numba", "numpy") if reference and with_reference else ("numba",):
                out.append({"plan": name, **plan_timing(args, k)})
    return out


def _memory_probe() -> None:
    """Print the peak memory of the model on the 512 x 512 map at 4096 bits (JSON).

    Two levels (2048 then 4096 bits) in 2 x 2 blocks of 258 x 258: a sweep of visits at
    each and the precision raise between them, which is where the most arrays are alive.
    """
    grid = load_map(MAPS / "random512-10-0.map")
    ys, xs = np.nonzero(grid.free)
    cfg = HarmonicConfig(array=(258, 258), blocks=(2, 2), pmax=4096, schedule=(2048, 4096),
                         hardware=False)
    model = golden.GoldenModel(cfg, golden.prepare(grid.free, [(xs[0], ys[0])], cfg))
    t0 = time.perf_counter()
    model._clear()
    model._visit_stuck = 0
    for p in cfg.schedule:
        if p != model.precision:
            model._raise_precision(p)
        for b in range(cfg.n_blocks):
            model._visit(b)
    print(json.dumps({"precision": model.precision, "digits": int(model.values.shape[0]),
                      "seconds": time.perf_counter() - t0,
                      "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))


def peak_memory() -> dict:
    """Peak resident memory of :func:`_memory_probe` in a fresh interpreter."""
    return _child("from sim.benchmarks import _memory_probe; _memory_probe()")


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
#: design (same build as ``make demo``), the large one the paper's; the cycles keep each
#: measurement to a few minutes on a loaded 2-core machine (Icarus at 66x72: a short fixed
#: sample of 400 cycles, its whole runs would take days).
SIMULATOR_RUNS = (
    ("verilator", HarmonicConfig(array=(12, 18), blocks=(3, 2), pmax=96), 200_000),
    ("verilator", HarmonicConfig(blocks=(2, 2)), 100_000),
    ("icarus", HarmonicConfig(array=(12, 18), blocks=(3, 2), pmax=96), 4_000),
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
            "build": runner.verilator_mode(config.n_clusters) if sim == "verilator" else "-",
            "blocks": f"{config.blocks[0]}x{config.blocks[1]}", "pmax": config.pmax,
            "nodes": config.rows * config.cols, "build_s": made.seconds,
            "build_cached": not made.made_now, "build_wall_s": round(build_wall, 1),
            "load_s": round(hw["load_seconds"], 2), "cycles": hw["sim_clocks"],
            "run_s": round(hw["sim_seconds"], 2), "cycles_per_s": hw["cycles_per_second"],
            "cycles_per_cpu_s": hw["cycles_per_cpu_second"],
        })
    return out


#: Columns of the simulator table.
SIMULATOR_COLUMNS = ["simulator", "build", "array", "blocks", "pmax", "nodes", "build_s",
                     "build_cached", "load_s", "cycles", "run_s", "cycles_per_s",
                     "cycles_per_cpu_s"]


def _simulators_only(out: Path, sims) -> int:
    """``--simulators-only``: the simulator section alone (``make bench-sim``)."""
    rows = simulator_speed(sims=sims)
    (out / "simulators.json").write_text(json.dumps(rows, indent=2) + "\n")
    md = "\n".join(["# Simulators on the generated design (run apart from build and bus load)",
                    "", _table(rows, SIMULATOR_COLUMNS), ""])
    (out / "simulators.md").write_text(md)
    print(md)
    print(f"wrote {out}/simulators.json and {out}/simulators.md")
    return 0


def _table(rows: list[dict], keys: list[str]) -> str:
    def fmt(v):
        return f"{v:.4g}" if isinstance(v, float) else str(v)
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(fmt(r[k]) for k in keys) + " |" for r in rows]
    return "\n".join(lines)


def main(argv=None) -> int:
    """``python -m sim.benchmarks [--out DIR] [--repeat N] [--reference-plans]``."""
    ap = argparse.ArgumentParser(prog="python -m sim.benchmarks",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="build/bench")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--reference-plans", action="store_true",
                    help="also run the whole plans on the numpy reference (minutes)")
    ap.add_argument("--sim", action="append", choices=runner.SIMULATORS,
                    help="simulators of the simulator-speed section (default: both)")
    ap.add_argument("--simulators-only", action="store_true",
                    help="only the simulator section (simulators.json and simulators.md)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.simulators_only:
        return _simulators_only(out, args.sim or runner.SIMULATORS)
    compiled = compile_times()
    kernels.warm_up()
    const, sat = iteration_block()
    # The one float64 baseline of the whole run.
    t_float = float64_iteration_time(const, sat, repeat=args.repeat * 100, min_time=1.0)
    speed = iteration_speed(args.repeat, t_float)
    plans = whole_plans(args.reference_plans)
    memory = peak_memory()
    work = schedule_work()
    sims = simulator_speed(sims=args.sim or runner.SIMULATORS)
    (out / "bench.json").write_text(json.dumps(
        {"float64_iteration_s": t_float, "iteration": speed, "compile": compiled,
         "plans": plans, "memory": memory, "schedule": work, "simulators": sims},
        indent=2) + "\n")
    c = DEFAULT
    md = ["# Benchmarks", "",
          f"## One iteration of a {c.rows}x{c.cols} block (median CPU time)", "",
          f"float64 numpy Jacobi, the one baseline of this run: {t_float * 1e3:.4f} ms. "
          f"exact = compiled kernel per iteration of a visit of I = {c.iters}; single visit = "
          "a whole call of one iteration; numpy = the reference's update alone (the golden "
          "model before the kernel).", "",
          _table(speed, ["grid", "precision", "float64_ms", "numpy_ms", "numpy_ratio",
                         "exact_ms", "ratio_vs_float64", "single_visit_ms",
                         "single_visit_ratio", f"hardware_us_{CLOCK_MHZ}MHz"]),
          "", "## Compile time of the kernel (fresh interpreter, apart from the runs)", "",
          _table([compiled], ["compile_s", "compile_cpu_s", "cached_s", "cached_cpu_s",
                              "import_s"]),
          "", "## Whole `harmonic plan` runs", "",
          _table(plans, ["plan", "kernel", "wall_s", "cpu_s", "status", "precision", "sweeps",
                         "block_iterations", "progress_lines"]),
          "", "## Peak memory, 512x512 map at 4096 bits (2x2 blocks of 258x258)", "",
          _table([memory], ["precision", "digits", "seconds", "peak_mb"]),
          "", f"## Blocks + increasing precision (I = {c.iters}, arithmetic to {c.pmax}) vs "
          f"plain Jacobi at {c.pmax}",
          "", _table(work, ["map", "array", "blocks", "final_precision", "block_iterations",
                            "node_updates", "plain_iterations_at_pmax", "plain_node_updates",
                            "node_update_ratio", "cycles", "plain_cycles_same_array",
                            "cycle_ratio"]),
          "", "## Simulators on the generated design (run apart from build and bus load)", "",
          _table(sims, SIMULATOR_COLUMNS), ""]
    (out / "bench.md").write_text("\n".join(md))
    print("\n".join(md))
    print(f"wrote {out}/bench.json and {out}/bench.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
