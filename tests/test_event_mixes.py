"""Random goal/obstacle event mixes in the golden model: the properties that must hold
whatever the order and timing of the events (issue 10, item 4; SPEC section 2).

For every seed: the run stops; its values are a fixed point of the map it ends with; they are
not below that map's least fixed point (at the final precision); the stuck count is the stuck
count of the values, and the status agrees with it.
"""

import numpy as np
import pytest

from cases import event_case
from sim import golden
from sim.golden import bignum

SEEDS = range(100)


def _fixed_point(const, sat, values, p) -> bool:
    new = golden.update(golden.padded(values), const, golden.const_value(sat, p), p)
    return np.array_equal(new, values)


@pytest.mark.parametrize("seed", SEEDS)
def test_random_event_mix(seed):
    case = event_case(seed)
    model = golden.GoldenModel(case.config, case.problem(), case.events, max_sweeps=20000)
    r = model.run()  # raises RuntimeError if it does not stop
    p = r.precision
    assert r.events_applied == len(case.events)
    assert r.events_held <= len(case.events)
    assert _fixed_point(model.const, model.sat, r.values, p)
    least, _ = golden.jacobi(model.const, model.sat, p)
    assert (bignum.to_ints(r.values) >= bignum.to_ints(least)).all()
    stuck = int(golden.stuck_mask(r.values, model.const, p).sum())
    assert r.stuck == stuck
    assert r.status == ("complete" if stuck == 0 else "incomplete")
    if r.status == "incomplete":
        assert p == case.config.schedule[-1]
