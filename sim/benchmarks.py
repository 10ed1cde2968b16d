"""Speed and work benchmarks: ``python -m sim.benchmarks --out DIR`` (``make bench``).

Writes ``DIR/bench.json`` and ``DIR/bench.md``. Every speed is compared with a baseline
measured in the same run: the exact golden-model iteration against a numpy float64 Jacobi
iteration on the same grid, and the block-synchronous schedule with increasing precision
against plain Jacobi at pmax on the same map.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from hdl.params import HarmonicConfig
from sim import golden
from sim.maps import load_map

MAPS = Path(__file__).resolve().parents[1] / "examples" / "maps" / "movingai"


def _median_time(fn, repeat: int) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def iteration_speed(repeat: int = 7) -> list[dict]:
    """One Jacobi iteration of a 66x72 block: exact at p bits vs float64."""
    grid = load_map(MAPS / "AR0402SR.map")
    free = np.zeros((66, 72), bool)
    free[: grid.rows, : grid.cols] = grid.free
    ys, xs = np.nonzero(free)
    const, sat = ~free, np.zeros_like(free)
    const[ys[0], xs[0]] = sat[ys[0], xs[0]] = True
    rows = []
    f = np.where(sat, 1.0, 0.0)

    def float_step():
        pad = np.pad(f, 1)
        new = 0.25 * (pad[:-2, 1:-1] + pad[2:, 1:-1] + pad[1:-1, 2:] + pad[1:-1, :-2])
        return np.where(const, f, new)

    t_float = _median_time(float_step, repeat * 10)
    for p in (255, 1024):
        v, _ = golden.jacobi(const, sat, p, max_iterations=50)
        cv = golden.const_value(sat, p)
        t = _median_time(lambda: golden.update(golden.padded(v), const, cv, p), repeat)
        rows.append({"grid": "66x72", "precision": p, "exact_ms": t * 1e3,
                     "float64_ms": t_float * 1e3, "ratio_vs_float64": t / t_float,
                     "hardware_us_150MHz": (p + 2) / 150.0})
    return rows


def schedule_work() -> list[dict]:
    """Block iterations and node updates: blocks + increasing precision vs plain Jacobi."""
    out = []
    for name, array in (("maze-32-32-2", (18, 18)), ("den009d", (18, 30)),
                        ("arena", (30, 30))):
        grid = load_map(MAPS / f"{name}.map")
        ys, xs = np.nonzero(grid.free)
        goal = (int(xs[len(xs) // 2]), int(ys[len(xs) // 2]))
        blocks = (-(-grid.rows // array[0]), -(-grid.cols // array[1]))
        fast = HarmonicConfig(array=array, cluster=(3, 6), blocks=blocks, pmax=255, iters=6)
        problem = golden.prepare(grid.free, [goal], fast)
        t0 = time.perf_counter()
        r = golden.GoldenModel(fast, problem).run()
        t_fast = time.perf_counter() - t0
        # Plain Jacobi at pmax on the whole environment (same padding).
        t0 = time.perf_counter()
        _, plain_iters = golden.jacobi(problem.const, problem.sat, 255)
        t_plain = time.perf_counter() - t0
        er, ec = fast.env_shape
        fast_updates = r.block_iterations * array[0] * array[1]
        plain_updates = plain_iters * er * ec
        plain_cycles_same_array = plain_iters * fast.n_blocks * fast.iteration_cycles(255)
        out.append({
            "map": name, "array": list(array), "blocks": list(blocks),
            "status": r.status, "final_precision": r.precision,
            "block_iterations": r.block_iterations, "node_updates": fast_updates,
            "cycles": r.cycles, "golden_s": t_fast,
            "plain_iterations_at_pmax": plain_iters, "plain_node_updates": plain_updates,
            "plain_cycles_same_array": plain_cycles_same_array, "plain_s": t_plain,
            "node_update_ratio": plain_updates / fast_updates,
            "cycle_ratio": plain_cycles_same_array / r.cycles,
        })
    return out


def _table(rows: list[dict], keys: list[str]) -> str:
    def fmt(v):
        return f"{v:.4g}" if isinstance(v, float) else str(v)
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(fmt(r[k]) for k in keys) + " |" for r in rows]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sim.benchmarks", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="build/bench")
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    speed = iteration_speed(args.repeat)
    work = schedule_work()
    (out / "bench.json").write_text(json.dumps({"iteration": speed, "schedule": work},
                                               indent=2) + "\n")
    md = ["# Benchmarks", "", "## One iteration of a 66x72 block (median)", "",
          _table(speed, ["grid", "precision", "exact_ms", "float64_ms", "ratio_vs_float64",
                         "hardware_us_150MHz"]),
          "", "## Blocks + increasing precision (I = 6, arithmetic to 255) vs plain Jacobi at 255",
          "", _table(work, ["map", "array", "blocks", "final_precision", "block_iterations",
                            "node_updates", "plain_iterations_at_pmax", "plain_node_updates",
                            "node_update_ratio", "cycles", "plain_cycles_same_array",
                            "cycle_ratio"]), ""]
    (out / "bench.md").write_text("\n".join(md))
    print("\n".join(md))
    print(f"wrote {out}/bench.json and {out}/bench.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
