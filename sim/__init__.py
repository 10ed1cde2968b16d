"""What the hardware is held against, and the software around it.

Sub-packages, by concern: :mod:`sim.golden` (the bit-exact model and its arithmetic),
:mod:`sim.maps` (map formats and generators), :mod:`sim.planning` (paths, the planning job,
its outputs), :mod:`sim.hardware` (host-side drivers, cocotb testbenches, the simulator
runner), :mod:`sim.report` (the paper's experiments); :mod:`sim.benchmarks` times the golden
model and :mod:`sim.paper` holds the paper's figures.
"""
