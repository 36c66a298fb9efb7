"""ridelab.spectral where test_spectral.py left mutants alive (issue 17), each against an
independent value: eq. (1)-(2) solved as written in tests/reference.py, a second
discretisation of the same spectrum, or the module's documented limits.
"""

from __future__ import annotations

import numpy as np
import pytest

import reference as ref
from ridelab import damper, spectral
from ridelab.road import RoadSpec
from ridelab.vehicle import BUS_TABLE1 as BUS

TWO = damper.two_stage(1e4, 70 / 30, -0.2, 0.1, 0.5, 0.25)
LIN = damper.linear(1e4)
ROAD = RoadSpec(band=(0.5, 50.0), n_waves=512, length=100.0)


def force_pair_solution(veh, c_s, f):
    """(x_u, x_s, x_d) per unit damper force (+1 N on m_u, -1 N on m_s): Z X = F, eq. (2)."""
    M, C, K = ref.matrices(veh, c_s)
    w = 2 * np.pi * np.atleast_1d(f)
    Z = -(w[:, None, None] ** 2) * M + 1j * w[:, None, None] * C + K
    F = np.zeros((w.size, 3, 1), dtype=complex)
    F[:, 0, 0], F[:, 1, 0] = 1.0, -1.0
    return np.linalg.solve(Z, F)[..., 0]


def test_force_pair_receptance_solves_eq_2():
    f = np.geomspace(0.05, 100.0, 60)
    for c_s in (3e3, 1e4, 4e4):
        # one linear system solved two ways (condensation in the module, LU here): rounding
        np.testing.assert_allclose(spectral._force_pair_receptance(BUS, c_s, f),
                                   force_pair_solution(BUS, c_s, f), rtol=1e-9, atol=0)


def test_linear_law_has_no_residual():
    ex = spectral.road_excitation(ROAD, 20.0)
    rc = spectral.residual_correction(BUS, LIN, ex)          # linearisation computed inside
    want = spectral.response_variances(BUS, 1e4, ex)
    assert set(rc.variances) == set(want)                    # every response, each 0
    assert all(v == 0.0 for v in rc.variances.values())
    assert (rc.force_variance, rc.remainder, rc.df) == (0.0, 0.0, 0.05)   # default step


def test_residual_correction_with_or_without_the_linearisation():
    ex = spectral.road_excitation(ROAD, 25.0)
    lin = spectral.linearise(BUS, TWO, ex)
    a = spectral.residual_correction(BUS, TWO, ex)
    b = spectral.residual_correction(BUS, TWO, ex, lin, df=0.05)
    assert a == b and a.df == 0.05
    assert set(a.variances) == set(spectral.response_variances(BUS, lin.c_eq, ex))
    assert all(v > 0 for v in a.variances.values()) and a.force_variance > 0


@pytest.mark.parametrize("kmh", [20.0, 90.0])
def test_residual_of_the_psd_equals_that_of_many_waves(kmh):
    # The same road spectrum discretised two ways: the continuous PSD resampled on the
    # 0.05 Hz grid, and 8192 lines of eq. (5) (amplitude^2 / 2 each) binned onto it.  They
    # agree to 4e-4 (measured, 20 and 90 km/h): the lines' midpoint sum of a smooth PSD;
    # 1e-3 is the bound.  The body-relative velocity spectrum, the wave path and the bin
    # widths all enter, so a wrong receptance column or a dropped path shows.
    v = kmh / 3.6
    ex = spectral.road_excitation(ROAD, v)
    a = spectral.residual_correction(BUS, TWO, ex, spectral.linearise(BUS, TWO, ex))
    dense = RoadSpec(band=(0.5, 50.0), n_waves=8192, length=100.0)
    exw = spectral.road_excitation(dense, v, expectation="waves", seed=1)
    b = spectral.residual_correction(BUS, TWO, exw, spectral.linearise(BUS, TWO, exw))
    for k in a.variances:
        assert b.variances[k] == pytest.approx(a.variances[k], rel=1e-3), k
    assert b.force_variance == pytest.approx(a.force_variance, rel=1e-3)
