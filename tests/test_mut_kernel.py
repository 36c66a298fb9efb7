"""kernel.integrate's dispatch (issue 17: its mutants): which compiled kernel a batch reaches,
as its docstring states, and the same metrics whichever it is (the reference rk4_batch alone)."""

from __future__ import annotations

import numpy as np

from ridelab import _kernel_pairs, damper, engine, kernel
from ridelab.road import RoadSpec
from ridelab.vehicle import BUS_TABLE1

ROAD = RoadSpec(band=(0.5, 50.0), n_waves=64, length=10.0)


def spy(monkeypatch):
    calls = []
    real_pairs, real_batch = _kernel_pairs.rk4_pairs, kernel.rk4_batch

    def pairs(*a):
        calls.append(("pairs", a[-1].shape))
        return real_pairs(*a)

    def batch(*a):
        calls.append(("batch", a[-2].shape[0]))      # lanes of this call (hist's first axis)
        return real_batch(*a)

    monkeypatch.setattr(_kernel_pairs, "rk4_pairs", pairs)
    monkeypatch.setattr(kernel, "rk4_batch", batch)
    return calls


def test_five_lanes_run_as_two_pairs_and_one_lane(monkeypatch):
    cases = [engine.Case(BUS_TABLE1, damper.linear(8e3 + 1e3 * i), ROAD, 10.0, 1) for i in range(5)]
    assert engine.plan(cases) == [list(range(5))]
    calls = spy(monkeypatch)
    m = engine.simulate(cases, workers=1)
    # MIN_PAIRED_LANES (4) <= 5 lanes < MIN_LANES (8): rk4_pairs on 2 pairs, rk4_batch on the odd one
    assert calls == [("pairs", (2, 2)), ("batch", 1)]
    calls.clear()
    monkeypatch.setattr(kernel, "PAIRED", False)      # the reference kernel for every lane
    alone = engine.simulate(cases, workers=1)
    assert calls == [("batch", 5)] and np.array_equal(m, alone)


def test_narrow_batches_and_histories_use_the_reference_kernel(monkeypatch):
    calls = spy(monkeypatch)
    three = [engine.Case(BUS_TABLE1, damper.linear(8e3 + 1e3 * i), ROAD, 10.0, 1) for i in range(3)]
    engine.simulate(three, workers=1)
    assert calls == [("batch", 3)]                    # fewer than MIN_PAIRED_LANES lanes
    calls.clear()
    four = three + [engine.Case(BUS_TABLE1, damper.linear(1.2e4), ROAD, 10.0, 1)]
    engine.run_batch(four, history_every=2)
    assert calls == [("batch", 4)]                    # a time history: rk4_batch only
    calls.clear()
    engine.simulate(four, workers=1)
    assert calls == [("pairs", (2, 2))]               # four lanes: two pairs, no odd one


def test_a_batch_partly_in_simd_lanes_and_partly_not(monkeypatch):
    from ridelab import lanes

    # MIN_LANES dampers on seed 1 (one SIMD group) and one lane on seed 2 (another road row,
    # alone: the rest path), in one batch; every lane as it is alone, bit for bit
    cases = [engine.Case(BUS_TABLE1, damper.linear(8e3 + 1e3 * i), ROAD, 10.0, 1)
             for i in range(lanes.MIN_LANES)] + [engine.Case(BUS_TABLE1, damper.linear(1e4), ROAD, 10.0, 2)]
    assert engine.plan(cases) == [list(range(lanes.MIN_LANES + 1))]
    ran = []
    real = lanes.run
    monkeypatch.setattr(lanes, "run", lambda *a: ran.append(len(a[-1])) or real(*a))
    calls = spy(monkeypatch)
    m = engine.simulate(cases, workers=1)
    assert ran == [lanes.MIN_LANES] and calls == [("batch", 1)]
    monkeypatch.setattr(kernel, "PAIRED", False)
    monkeypatch.setattr(lanes, "ENABLED", False)
    for i, c in enumerate(cases):
        assert np.array_equal(m[i], engine.simulate([c], workers=1)[0]), i
