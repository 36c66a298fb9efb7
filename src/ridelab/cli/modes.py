"""``ridelab modes``: natural frequencies, damping ratios and mode shapes of a study's vehicle."""

from __future__ import annotations

import click
import numpy as np

from . import fail, main


@main.command("modes")
@click.argument("study", required=False, type=click.Path(dir_okay=False))
def modes_cmd(study):
    """Natural frequencies and mode shapes of STUDY's vehicle (default: the seed study).

    Undamped modes of eq. (1)-(2), then the damped frequencies and damping
    ratios with each damper's linear-equivalent coefficient c_s0.
    """
    from ..study import StudyError, load_study

    try:
        s = load_study(study)
    except StudyError as e:
        fail(str(e))
    f, shapes = s.vehicle.modes()
    click.echo("undamped modes (eq. (1)-(2), C = 0); shapes over (x_u, x_s, x_d), largest = 1:")
    m = np.array([s.vehicle.m_u, s.vehicle.m_s, s.vehicle.m_d])
    for i in range(3):
        ke = m * shapes[:, i] ** 2           # share of the modal kinetic energy per mass
        ke = 100 * ke / ke.sum()
        click.echo(f"  {f[i]:7.3f} Hz  shape ({shapes[0, i]:+.3f}, {shapes[1, i]:+.3f}, "
                   f"{shapes[2, i]:+.3f})  kinetic energy: unsprung {ke[0]:.0f}%, "
                   f"sprung {ke[1]:.0f}%, driver {ke[2]:.0f}%")
    for d in s.dampers:
        fd, z = s.vehicle.damped_modes(d.c_equivalent)
        # f_n = |lambda| / 2 pi (as MATLAB's damp reports it) and the frequency of the
        # decaying oscillation f_d = f_n sqrt(1 - zeta^2) (none for an overdamped mode)
        parts = ", ".join(f"f_n {a:.3f} Hz (zeta {b:.3f}, "
                          f"f_d {a * max(0.0, 1 - b * b) ** 0.5:.3f} Hz)" for a, b in zip(fd, z))
        click.echo(f"damped, {d.name} (c_s0 = {d.c_equivalent:g} N*s/m): {parts}")
