"""The one writer of a planning result: ``summary.json``, ``potential.npz``, ``potential.png``.

File contents (SPEC section 7): ``summary.json`` is :meth:`PlanResult.summary`;
``potential.npz`` holds ``limbs`` (uint64, rows x cols x ceil(p/64), least significant limb
first), ``precision``, ``obstacle`` and ``goal``; the picture is the potential in log scale
with the robots' paths (the paper's Fig. 1).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from sim.golden import bignum
from sim.planning.planner import PlanResult
from sim.planning.plot import plot_potential

__all__ = ["OUTPUT_FILES", "write_outputs"]

#: The files :func:`write_outputs` writes.
OUTPUT_FILES = ("summary.json", "potential.npz", "potential.png")


def write_outputs(result: PlanResult, out_dir) -> list[str]:
    """Write ``result`` into the folder ``out_dir`` (which must exist); returns the names."""
    out = Path(out_dir)
    rows, cols = result.grid.free.shape
    problem, p = result.problem, result.precision
    goal = problem.sat[:rows, :cols]
    obstacle = problem.const[:rows, :cols] & ~goal
    (out / "summary.json").write_text(json.dumps(result.summary(), indent=2) + "\n")
    np.savez_compressed(out / "potential.npz",
                        limbs=bignum.to_limbs64(result.values, p).astype(np.uint64),
                        precision=np.int64(p), obstacle=obstacle, goal=goal)
    plot_potential(bignum.log2(result.values, p), obstacle, goal, result.drawn,
                   out / "potential.png",
                   title=f"{result.grid.name}: {result.status}, p = {p}, "
                         f"{result.block_iterations} block iterations",
                   precision=p)
    return list(OUTPUT_FILES)
