"""The paper's own figures (SPEC section 5) and its chip: the one place they are typed in.

Torres-Huitzil, Girau, Boumaza, Scherrer, "Embedded harmonic control for trajectory planning
in large environments", ReConFig 2008. Everything the report, the benchmarks and the area and
timing tables compare against is read from here.
"""

from __future__ import annotations

import math

__all__ = ["PAPER", "DEVICE", "contraction_gamma"]

#: Figures of the paper.
PAPER = {
    # -- area (ISE 9.2i on the XC4VLX160) --
    "node_logic_cells": 26,
    "cluster_logic_cells": 458,                 # 3x6 nodes, counters included
    "cluster_rams": 264,
    "border_rams": 24,                          # for 276 border nodes
    "control_slices": 1934,
    "decision_slices": "3p + 1235",
    "device_share": 0.97,                       # whole design, 4 blocks, p = 255
    # -- clock and cycles --
    "clock_mhz": 150,
    "cycles_per_iteration": "p + 2",
    # -- speed --
    "software_us_per_iteration_72x66": 200.0,   # Pentium 4, 2 GHz
    "speed_factor_p128": 200.0,                 # "up to 200x"
    "speed_factor_precision": 128,              # the precision of speed_factor_p128
    "speed_factor_max": 800.0,                  # "up to 800x"
    "speed_factor_maze19008": 540.0,            # 19008 nodes, 4 blocks, p = 255, I = 6
    "iterations_maze19008": 20000,              # "about 20000 iterations"
    "software_seconds_maze19008": 4.0,          # "some 4 seconds on a PC"
    "blocks_increasing_gain": (2.0, 4.0),       # "divides the computation time by 2 to 4"
    "increasing_precision_gain": 2.0,           # "about 2x when very large precisions"
    # -- convergence --
    "contraction_gamma": "1 - (pi^2/4)(1/N^2 + 1/M^2)",  # N x M environment, see below
    # -- precision --
    "corridor_bits_per_cell": math.log2(1.0 / (2.0 - math.sqrt(3.0))),  # O(L); 1.9 per cell
}


def contraction_gamma(n: int, m: int) -> float:
    """The paper's contraction coefficient of an ``n`` x ``m`` environment.

    ``gamma ~ 1 - (pi^2/4)(1/N^2 + 1/M^2)``; the report compares it with the measured rate.
    """
    return 1 - (math.pi ** 2 / 4) * (1 / n ** 2 + 1 / m ** 2)


#: The paper's chip: Xilinx XC4VLX160-ff1513-12 (DS112).
DEVICE = {
    "name": "XC4VLX160",
    "device": "xc4vlx160",
    "package": "ff1513",
    "speed": "12",
    "part": "xc4vlx160ff1513-12",
    "logic_cells": 135_168,
    "slices": 67_584,
    "ramb16": 288,
}
