"""The body mode-shape figure of a full vehicle scales and draws a roll mode truthfully.

Found by the new-user trial: the roll mode was scaled by the centre line (which hardly
moves in roll), so the panel read "roll +6.316 rad" and the sides of the body, where the
title's "largest displacement over the span = 1" lies, were not drawn.
"""
import numpy as np

from ridelab import damper, model_plots
from ridelab.models import bus_preset


def _figure(model):
    lm = bus_preset(model).build(damper.linear(20000.0, "linear"))
    return lm, model_plots.modes_figure(lm)


def _body_lines(ax):
    return [ln for ln in ax.get_lines() if str(ln.get_label()).startswith("body")]


def test_every_full_vehicle_mode_panel_has_its_largest_body_displacement_one():
    lm, fig = _figure("full")
    titles = [ax.get_title() for ax in fig.axes]
    assert any(t.startswith("roll") for t in titles), titles
    y_side = max(abs(st.y_m) for st in lm.stations)
    for ax in fig.axes:
        lines = _body_lines(ax)
        assert len(lines) == 3, ax.get_title()       # centre line, left and right sides
        peak = max(np.max(np.abs(ln.get_ydata())) for ln in lines)
        assert abs(peak - 1.0) < 1e-12, ax.get_title()
        roll = float(ax.get_title().split("roll ")[1].split(" rad")[0])
        # the side moves by at least |roll| * y_side about the centre line, and at most 1
        # (round-off of the title's 3 decimals: 5e-4 rad times y_side)
        assert abs(roll) * y_side <= 1.0 + 5e-4 * y_side, ax.get_title()


def test_pitch_plane_panels_keep_the_centre_line_only():
    _, fig = _figure("pitch-plane")
    for ax in fig.axes:
        lines = _body_lines(ax)
        assert len(lines) == 1
        assert abs(np.max(np.abs(lines[0].get_ydata())) - 1.0) < 1e-12
