"""ridelab.multibody: the compiled force-form RK4 of every lumped model (issues 13 and 14)."""

import numpy as np
import pytest

from ridelab import damper, engine, iso2631, kernel, models
from ridelab import multibody as mb
from ridelab.road import RoadSpec
from ridelab.vehicle import BUS_TABLE1

TS = damper.two_stage(1e4, 70 / 30, -0.2, 0.1, 0.5, 0.25)


def _seed_kernel(y, yd, h, n, n_ri, dmp, u0=None, z0=None):
    """The seed kernel (kernel.rk4_batch) on one lane of road row 0."""
    p = engine._vehicle_array([BUS_TABLE1])
    s0, off, rb, rd = engine._damper_arrays([dmp])
    sos = iso2631.digital_sos("Wk", 1 / h)
    u = np.zeros((1, 6)) if u0 is None else u0.copy()
    z = np.zeros((1, sos.shape[0], 2)) if z0 is None else z0.copy()
    acc = np.zeros((1, kernel.N_ACC))
    kernel.rk4_batch(h, np.array([n_ri]), np.array([n]), np.array([0]), np.array([0]), y, yd, p,
                     s0, off, rb, rd, sos, u, z, acc, np.zeros((1, 0, kernel.N_HIST)), 1)
    return u, z, acc


@pytest.mark.parametrize("dmp", [damper.linear(1e4), TS], ids=["linear", "two-stage"])
def test_quarter_3dof_equals_the_seed_kernel_bit_for_bit(dmp):
    # the same operations in the same order (kernel_multi's notes): a 1.0 lever, a share of
    # 1.0 and a seat sum starting from 0.0 are exact, so every accumulator and the final state
    # are identical, not merely close; the static load is (m_s + m_u + m_d) g summed as the
    # seed's Vehicle.total_mass
    m = models.VehicleSpec.from_vehicle(BUS_TABLE1).build(dmp)
    road = RoadSpec(band=(0.5, 50.0), n_waves=64, length=20.0)
    v, h, n, n_ri = 10.0, 1e-3, 3000, 200
    w = road.waves(1, v)
    y, yd = mb.sample_inputs(m, w, -n_ri * h * v, h, n, v)
    x0, z0 = mb.steady_state(m, 1e4, [(w, -n_ri * h * v)], 0.0, speed=v, h=h)
    u, z, acc = _seed_kernel(y, yd, h, n, n_ri, dmp, x0[None], z0)
    out = mb.simulate([m], y, yd, h, n, n_ri, rows=[[0]], x0=x0[None], z0=z0[None])
    assert np.array_equal(out.state, u) and np.array_equal(out.filter_state[:, 0], z)
    for mine, seed in (("aw2", kernel.A_AW2), ("ad2", kernel.A_AD2), ("as2", kernel.A_AS2),
                       ("aw4", kernel.A_AW4), ("awmax", kernel.A_AWMAX)):
        assert out.seat[mine][0, 0] == acc[0, seed], mine
    for mine, seed in (("sdd2", kernel.A_SDD2), ("tdl2", kernel.A_TDL2),
                       ("tdlmax", kernel.A_TDLMAX), ("sddsum", kernel.A_SDDMEAN)):
        assert out.station[mine][0, 0] == acc[0, seed], mine
    # the seed's peak |x_s - x_u| is the larger of the peak compression and extension
    assert max(out.station["sddmax"][0, 0], -out.station["sddmin"][0, 0]) == acc[0, kernel.A_SDDMAX]
    assert out.steps[0] == acc[0, kernel.A_STEPS] == n - n_ri
