"""The terminal summary of ``ridelab run``: the findings as plain text."""

from __future__ import annotations

import numpy as np

from ..iso2631 import comfort_class
from ..metrics import COMFORT_LIMIT, METRIC, PAPER


def summary_text(f) -> str:
    """Per case: the peak of each of the paper's four metrics per damper, the differences
    against the case's first damper, and the maximum DVA against the comfort limit.

    Parameters
    ----------
    f : ridelab.report.findings.Findings
        The findings of a study.

    Returns
    -------
    str
        Lines without a trailing newline; with several cases each block starts
        with ``case NAME (key = value, ...)``.
    """
    lines = []
    speeds = f.speeds
    for cf in f.cases:
        if f.several:
            params = cf.params_text()
            lines.append(f"case {cf.name}" + (f" ({params})" if params else "") + ":")
        ref = cf.ref
        for key in PAPER:
            m = METRIC[key]
            lines.append(f"{m.label} [{m.si_display}]")
            for d in cf.dampers:
                pk = cf.peaks[key][d]
                if not np.isfinite(pk.high):     # no value at any speed (no seat: no DVA)
                    lines.append(f"  {d:>12}: none" + (" (the model has no seat)"
                                                        if key == "dva" else ""))
                    continue
                line = f"  {d:>12}: peak {pk.high:.4g} at {pk.at_high:g} km/h"
                if d != ref:
                    diff = cf.diff(key, d)
                    if np.isfinite(diff).any():
                        j = int(np.nanargmax(np.abs(diff)))
                        line += (f"; vs {ref}: {np.nanmin(diff):+.1f}% to "
                                 f"{np.nanmax(diff):+.1f}%, largest {diff[j]:+.1f}% at "
                                 f"{speeds[j]:g} km/h")
                lines.append(line)
        for d in cf.dampers:
            c = cf.comfort[d]
            if not np.isfinite(c.peak):
                lines.append(f"  {d}: no DVA (the model has no seat): comfort not judged")
                continue
            verdict = "below" if c.peak < COMFORT_LIMIT else "above"
            lines.append(f"  {d}: max DVA {c.peak:.3f} m/s² is {verdict} {COMFORT_LIMIT:g} m/s² "
                         f"(ISO 2631-1 Annex C: {comfort_class(c.peak)})")
    return "\n".join(lines)



def case_lines(cases) -> list[str]:
    """One line per case and damper: its highest DVA, where, and its comfort class.

    Parameters
    ----------
    cases : list of ridelab.report.findings.CaseFindings
        The cases to list.

    Returns
    -------
    list of str
        ``"  CASE (k = v): DAMPER: highest DVA 0.2304 m/s² at 30 km/h (not uncomfortable)"``.
    """
    out = []
    for cf in cases:
        params = cf.params_text()
        head = f"{cf.name}" + (f" ({params})" if params else "")
        for d in cf.dampers:
            c = cf.comfort[d]
            if not np.isfinite(c.peak):
                out.append(f"  {head}: {d}: no DVA (the model has no seat)")
                continue
            out.append(f"  {head}: {d}: highest DVA {c.peak:.4g} m/s² at {c.at:g} km/h "
                       f"({comfort_class(c.peak)})")
    return out
