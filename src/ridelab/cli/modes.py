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
    ratios with each damper's linear-equivalent coefficient c_s0.  For a model
    study (vehicle.model = "quarter-2dof", "pitch-plane", "full") the modes of
    that model, over its named coordinates.
    """
    from ..study import StudyError, load_study

    try:
        s = load_study(study)
    except StudyError as e:
        fail(str(e))
    if s.model is not None:
        _model_modes(s)
        return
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


def _model_modes(s) -> None:
    """Modes of a model study's vertical model (issue 13): every coordinate named."""
    rears = s.rear_dampers or (None,) * len(s.dampers)
    m = s.model.build(s.dampers[0], rears[0])
    names = m.dof_names
    f, shapes = m.modes()
    M = np.diag(m.matrices(np.zeros(len(m.stations)))[0])
    click.echo(f"{s.model.model} model, {m.n_dof} coordinates ({', '.join(names)}; m, rad "
               "for pitch and roll)")
    click.echo("undamped modes (C = 0); shapes over the coordinates, largest = 1:")
    for i in range(len(f)):
        ke = M * shapes[:, i] ** 2             # share of the modal kinetic energy per coordinate
        ke = 100 * ke / ke.sum()
        top = np.argsort(-ke)[:3]
        shape = ", ".join(f"{n} {shapes[j, i]:+.3f}" for j, n in enumerate(names))
        energy = ", ".join(f"{names[j]} {ke[j]:.0f}%" for j in top if ke[j] >= 0.5)
        click.echo(f"  {f[i]:7.3f} Hz  shape ({shape})  kinetic energy: {energy}")
    for d, r in zip(s.dampers, rears):
        lm = s.model.build(d, r)
        ceq = np.array([st.share * st.damper.c_equivalent for st in lm.stations])
        fd, z = lm.damped_modes(ceq)
        parts = ", ".join(f"f_n {a:.3f} Hz (zeta {b:.3f}, "
                          f"f_d {a * max(0.0, 1 - b * b) ** 0.5:.3f} Hz)" for a, b in zip(fd, z))
        per = ", ".join(f"{st.name} {c:g}" for st, c in zip(lm.stations, ceq))
        click.echo(f"damped, {d.name} (c_s0 per station: {per} N*s/m): {parts}")
