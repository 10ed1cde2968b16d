"""The golden model: exact arithmetic and the control unit's schedule replayed on it.

- :mod:`~sim.golden.bignum`: exact integers of any precision as arrays of 32-bit digits;
- :mod:`~sim.golden.update`: SPEC section 2 on whole grids (update, stuck test, plain Jacobi);
- :mod:`~sim.golden.kernel`: the update of a block visit and plain Jacobi, compiled (numba)
  or the numpy reference, bit for bit the same;
- :mod:`~sim.golden.model`: :class:`GoldenModel`, the block-synchronous run with precision
  levels, events and the cycle count of every step;
- :mod:`~sim.golden.decision`: the decision and position modules' arithmetic.

The names most callers need are importable from this package directly.
"""

from sim.golden.model import (EVENT_KINDS, RAISING, Event, GoldenModel, Problem, Result,
                              prepare)
from sim.golden.kernel import jacobi, stuck_mask
from sim.golden.update import block_iteration, block_run, const_value, padded, stuck, update

__all__ = ["Event", "EVENT_KINDS", "RAISING", "Problem", "prepare", "GoldenModel", "Result",
           "block_iteration", "block_run", "const_value", "jacobi", "padded", "stuck", "stuck_mask",
           "update"]
