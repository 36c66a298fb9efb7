"""Independent references for the tests: written from the standards and the seed paper, not
from ridelab's modules, so that a wrong constant or formula in a module fails the tests that
use these (the engine's exact series, its closed forms, the solve_ivp baseline).

- the ISO 2631-1 Annex A weighting Wk, analog and bilinear (plain or pre-warped per stage);
- the ISO 8608 road of eq. (5) of the seed paper as its own sum of sines;
- the 3-DOF model of eq. (1)-(2) and the two-stage damper of eq. (3)-(6).
"""

from __future__ import annotations

import math

import numpy as np

#: ISO 2631-1:1997 Annex A / ISO 8041 parameters of Wk (shared/reference/
#: iso2631-1_weighting_parameters.csv, cross-checked there against Table 3: Wk(1 Hz) = 0.482,
#: Wk(8 Hz) = 1.036): f1 f2 f3 f4 in Hz, Q4, f5 Hz, Q5, f6 Hz, Q6, gain K.
WK = dict(f1=0.4, f2=100.0, f3=12.5, f4=12.5, Q4=0.63, f5=2.37, Q5=0.91, f6=3.35, Q6=0.91, K=1.0)

#: Standard gravity, m/s^2 (ISO 80000-3).
G = 9.80665
#: ISO 8608 Table 1: class C geometric mean Gd(n0), m^3, at n0 = 0.1 cycles/m, waviness 2.
GD_C, N0, WAVINESS = 256e-6, 0.1, 2.0


def wk_stage_factors(s, P=WK):
    """Annex A's four stages of Wk at complex ``s`` (rad/s) and the stage pole frequencies.

    Returns a list of (value, w0) with w0 the natural frequency of the stage's poles, rad/s.
    """
    s = np.asarray(s, dtype=complex)
    w1, w2, w3, w4 = (2 * math.pi * P[k] for k in ("f1", "f2", "f3", "f4"))
    w5, w6 = 2 * math.pi * P["f5"], 2 * math.pi * P["f6"]
    q = 1 / math.sqrt(2)
    high = P["K"] / (1 + w1 / (q * s) + (w1 / s) ** 2)                           # (A.1)
    low = 1 / (1 + s / (q * w2) + (s / w2) ** 2)                                 # (A.2)
    trans = (1 + s / w3) / (1 + s / (P["Q4"] * w4) + (s / w4) ** 2)              # (A.3)
    step = (w5 / w6) ** 2 * (1 + s / (P["Q5"] * w5) + (s / w5) ** 2) \
        / (1 + s / (P["Q6"] * w6) + (s / w6) ** 2)                               # (A.4)
    return [(high, w1), (low, w2), (trans, w4), (step, w6)]


def wk_analog(f):
    """Analog Wk at ``f`` Hz (complex)."""
    h = 1.0
    for v, _ in wk_stage_factors(2j * np.pi * np.asarray(f, dtype=float)):
        h = h * v
    return h


def wk_bilinear(f, fs, prewarp=False):
    """Wk by the bilinear transform of each stage at ``fs`` Hz, evaluated at ``f`` Hz.

    The bilinear map s = c (z - 1)/(z + 1) sends z = exp(i 2 pi f / fs) to
    s = i c tan(pi f / fs): the digital response at f is the analog stage at that s, with
    c = 2 fs, or pre-warped c = w0 / tan(w0 / (2 fs)) at the stage's pole frequency w0.
    """
    f = np.asarray(f, dtype=float)
    h = 1.0
    for k, (_, w0) in enumerate(wk_stage_factors(np.ones(1))):
        if prewarp:
            assert w0 < 0.95 * math.pi * fs   # every stage below Nyquist: pre-warp applies
        c = w0 / math.tan(w0 / (2 * fs)) if prewarp else 2 * fs
        s = 1j * c * np.tan(np.pi * f / fs)
        h = h * wk_stage_factors(s)[k][0]
    return h


def road_waves(lo, hi, N, seed, gd_n0=GD_C, n0=N0, w=WAVINESS):
    """Eq. (5): N waves at the midpoints of N equal sub-bands of [lo, hi] cycles/m.

    Amplitude A_i = sqrt(2 Gd(n_i) dn) with Gd(n) = Gd(n0) (n/n0)^-w (ISO 8608 eq. (8));
    phases uniform in [0, 2 pi) drawn from NumPy's default_rng(seed), as ridelab documents.
    Returns (n cycles/m, A m, phi rad).
    """
    dn = (hi - lo) / N
    n = lo + (np.arange(N) + 0.5) * dn
    A = np.sqrt(2 * gd_n0 * (n / n0) ** (-w) * dn)
    phi = np.random.default_rng(seed).uniform(0.0, 2 * np.pi, N)
    return n, A, phi


def matrices(veh, c_s):
    """M, C, K of eq. (2) for (x_u, x_s, x_d), written out from the vehicle's fields."""
    mu, ms, md, kt, ct, ks, kd, cd = (veh.m_u, veh.m_s, veh.m_d, veh.k_t, veh.c_t, veh.k_s,
                                      veh.k_d, veh.c_d)
    M = np.diag([mu, ms, md])
    C = np.array([[c_s + ct, -c_s, 0], [-c_s, c_s + cd, -cd], [0, -cd, cd]], dtype=float)
    K = np.array([[ks + kt, -ks, 0], [-ks, ks + kd, -kd], [0, -kd, kd]], dtype=float)
    return M, C, K


def receptance(veh, c_s, w):
    """Complex amplitudes of (x_u, x_s, x_d) per unit road amplitude at w rad/s, eq. (1)-(2)."""
    M, C, K = matrices(veh, c_s)
    w = np.atleast_1d(w)
    Z = -(w[:, None, None] ** 2) * M + 1j * w[:, None, None] * C + K
    F = np.zeros((w.size, 3, 1), dtype=complex)
    F[:, 0, 0] = veh.k_t + 1j * w * veh.c_t
    return np.linalg.solve(Z, F)[..., 0]


def two_stage_force(v, c_s0, beta, alpha_c, alpha_r, gamma_c, gamma_r):
    """Eq. (3)-(6), branch by branch: compression v < 0 (c- = 2 c_s0/(1 + beta)), rebound v > 0."""
    cm = 2 * c_s0 / (beta + 1)
    cp = beta * cm
    if v < alpha_c:
        return cm * (alpha_c + gamma_c * (v - alpha_c))
    if v < 0:
        return cm * v
    if v < alpha_r:
        return cp * v
    return cp * (alpha_r + gamma_r * (v - alpha_r))


def sum_of_sines(t, w, R):
    """Im(sum_i R_i exp(i w_i t)) at times t (s), in chunks; R complex amplitudes."""
    out = np.empty((t.size,) + R.shape[1:])
    for i in range(0, t.size, 4096):
        E = np.exp(1j * np.outer(t[i:i + 4096], w))
        out[i:i + 4096] = np.imag(E @ R)
    return out


def sum_of_sines_on_grid(h, count, w, R, block=2048):
    """:func:`sum_of_sines` at t_k = k h, k = 0 .. count - 1, with one table of exponentials.

    exp(i w (b + j) h) = exp(i w b h) exp(i w j h): the table exp(i w j h), j < ``block``, is
    computed once and each block of samples is one matrix product with the amplitudes turned
    to the block's start, exp(i w b h) R: the same sum with 1/``block`` of the exponentials per
    sample.  Its phases are rounded differently from the direct w t_k, by ~eps w t (1e-12 rad at
    w t ~ 1e4, 100 m of road at 100 km/h): the two agree to 5e-13 of the peak there, far inside
    the engine tests' 1e-10 floor.
    """
    j = np.arange(min(block, count))
    table = np.exp(1j * np.outer(j * h, w))
    out = np.empty((count,) + R.shape[1:])
    Rm = R.reshape(R.shape[0], -1)
    for b in range(0, count, block):
        turn = np.exp(1j * w * (b * h))[:, None] * Rm
        n = min(block, count - b)
        out[b:b + n] = np.imag(table[:n] @ turn).reshape((n,) + R.shape[1:])
    return out
