"""Exact expected responses of the linear 3-DOF model in the frequency domain.

For the linear model of eq. (1)-(2) of the seed paper [1]_ driven by a
stationary Gaussian road elevation ``y(t)`` of one-sided temporal PSD
``G_y(f)`` (m^2/Hz), every response ``r`` is Gaussian with variance

    sigma_r^2 = int |H_r(f)|^2 |W(f)|^2 G_y(f) df

over the road's band, where ``H_r`` is the transfer function from road
elevation to ``r`` and ``W`` the ISO 2631-1 weighting (``W = 1`` for an
unweighted metric).  The RMS metrics of eq. (6)-(9) are then exact and cost
one 3x3 complex solve per frequency: DVA (Wk-weighted driver acceleration),
BVA (body acceleration), SDD (suspension deflection) and TDL (tyre force over
the static load).  This is the ensemble expectation; for one realisation of
the sine-wave road of eq. (5) (the ``N`` waves of :mod:`ridelab.road`) the
same quadratic form is a sum, ``sum_i |H_r(f_i)|^2 A_i^2 / 2``, and over a
finite record it gains cross terms between waves, which
:func:`record_spread` quantifies.

Everything here reduces a road to an :class:`Excitation`: frequencies ``f_j``
(Hz) and the variance ``q_j`` (m^2) of road elevation each one carries, so
that ``E[r^2] = sum_j q_j |H_r(f_j)|^2``.  For a PSD ``q_j`` are quadrature
weights times ``G_y(f_j)`` (composite Simpson rule in ``ln f``); for a
realisation they are ``A_i^2 / 2`` at the waves' frequencies.

Nonlinear (piecewise-linear) dampers
------------------------------------
For the two-stage asymmetric damper of eq. (3)-(6) of [1]_ (or any
piecewise-linear law) the estimate is *approximate*: statistical (equivalent)
linearisation, in the sense of Roberts and Spanos [2]_, replaces ``F(v)`` by
``c_eq v`` with the coefficient that minimises the mean-square error for a
zero-mean Gaussian relative velocity ``v`` of standard deviation ``sigma``,

    c_eq(sigma) = E[v F(v)] / sigma^2 = E[F'(v)],

which for a ramp form ``F = s0 v + off + sum_k d_k max(v - b_k, 0)`` is
``s0 + sum_k d_k Q(b_k / sigma)`` (``Q`` the standard normal survival
function).  ``sigma`` is itself the spectral RMS relative velocity of the
model with ``c_s = c_eq``; the two are iterated to a fixed point
(:func:`linearise`).  An asymmetric law also has a mean force
``E[F(v)] != 0``, balanced by a static offset of the suspension,
``E[x_s - x_u] = -E[F] / k_s`` (the relative velocity has zero mean, being
the derivative of a stationary process); the SDD of eq. (9), an RMS about
zero, includes it.

Linearisation leaves out the residual force ``r = F - E[F] - c_eq v``
(a fraction :func:`linearisation_residual` of the force variance, ~5% for the
seed study's damper).  :func:`residual_correction` adds its response under the
same Gaussian closure: by Mehler's formula for the Hermite expansion of a
memoryless function of a Gaussian process [3]_, its spectrum is a sum of
self-convolutions of the relative-velocity spectrum, holding *difference*
frequencies, so a road band above the body and seat modes still drives them.
This matters for the driver's acceleration at high speed (the plain
linearisation then underestimates the time-domain DVA by up to 50%, see
``benchmarks/spectral_table.py``).  Both are approximate and labelled so
(:data:`APPROXIMATE`, :data:`APPROXIMATE_RESIDUAL`).

References
----------
.. [1] L. D. Duy, "An investigation of a two-stage asymmetric damper' effect
   on the ride comfort of an inner-city bus by using 3-DOFs vehicle model
   subjected to random road profiles": model eq. (1)-(2), damper eq. (3)-(6),
   road eq. (5), metrics eq. (6)-(9).
.. [2] J. B. Roberts and P. D. Spanos, *Random Vibration and Statistical
   Linearization*, Wiley, 1990 (Dover reprint 2003): equivalent linearisation
   of a nonlinear element under Gaussian response.
.. [3] Mehler's formula, ``E[He_j(u_1) He_k(u_2)] = delta_jk k! rho^k`` for unit
   jointly Gaussian ``u_1, u_2`` of correlation ``rho`` (e.g. Papoulis,
   *Probability, Random Variables and Stochastic Processes*, on memoryless
   transformations of Gaussian processes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy import special

from . import iso2631
from .damper import PiecewiseLinearDamper
from .road import MeasuredRoad, RoadSpec
from .vehicle import G, Vehicle

#: Columns of :func:`spectral_metrics`, the same as :data:`ridelab.engine.METRICS`.
METRICS = ("dva", "bva", "sdd", "tdl", "driver_rms", "vdv", "crest_factor",
           "sdd_peak", "tdl_peak", "sdd_offset")

#: Responses given by :func:`transfer_functions`, per unit road elevation.
RESPONSES = ("x_u", "x_s", "x_d", "a_u", "a_s", "a_d", "deflection", "rel_velocity",
             "tyre_force", "tdl")

#: Label of a result obtained by statistical linearisation.
APPROXIMATE = "approximate (statistical linearisation)"
#: Label of a result by statistical linearisation plus the residual-force spectrum.
APPROXIMATE_RESIDUAL = ("approximate (statistical linearisation + Gaussian residual-force "
                        "spectrum)")
#: Label of an exact result (linear damper).
EXACT = "exact (linear model)"

#: Default quadrature density of a continuous PSD, points per decade of frequency.
#: The narrowest resonance of the bus (damping ratio >= 0.1 for any damping
#: coefficient between the two-stage law's smallest and largest slopes) spans
#: about 0.1 in ln f, i.e. over 40 Simpson points: the quadrature error is
#: below 1e-9 relative (checked against the closed-form road variance and the
#: 1-DOF closed form in tests/test_spectral.py).
POINTS_PER_DECADE = 1000


# --------------------------------------------------------------------------- transfer functions
def linear_response(M, C, K, b_k, b_c, f) -> np.ndarray:
    """Complex steady-state response of ``M x'' + C x' + K x = b_k y + b_c y'``.

    Parameters
    ----------
    M, C, K : array_like, shape (n, n)
        Mass, damping and stiffness matrices.
    b_k, b_c : array_like, shape (n,)
        Input vectors multiplying the input ``y`` and its derivative.
    f : array_like, shape (nf,)
        Frequencies, Hz.

    Returns
    -------
    X : ndarray, shape (nf, n), complex
        ``X(f)`` with ``x = Re(X Y e^{i 2 pi f t})`` for ``y = Re(Y e^{i 2 pi f t})``:
        the solution of ``(K - w^2 M + i w C) X = b_k + i w b_c``, ``w = 2 pi f``.
    """
    M, C, K = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (M, C, K))
    b_k = np.atleast_1d(np.asarray(b_k, dtype=float))
    b_c = np.atleast_1d(np.asarray(b_c, dtype=float))
    w = 2 * np.pi * np.atleast_1d(np.asarray(f, dtype=float))
    Z = K[None] - (w ** 2)[:, None, None] * M[None] + 1j * w[:, None, None] * C[None]
    rhs = b_k[None, :] + 1j * w[:, None] * b_c[None, :]
    return np.linalg.solve(Z, rhs[..., None])[..., 0]


def receptance(vehicle: Vehicle, c_s: float, f) -> np.ndarray:
    """Displacements ``(x_u, x_s, x_d)`` per unit road elevation, eq. (1)-(2).

    Parameters
    ----------
    vehicle : Vehicle
        The 3-DOF model.
    c_s : float
        Suspension damping coefficient, N*s/m.
    f : array_like
        Frequencies, Hz.

    Returns
    -------
    ndarray, shape (nf, 3), complex
        ``X_u/Y, X_s/Y, X_d/Y`` (dimensionless); the force vector of eq. (2)
        is ``(k_t y + c_t dy/dt, 0, 0)``.
    """
    # Z = K - w^2 M + i w C is symmetric tridiagonal [[a, b, 0], [b, d, e], [0, e, g]]
    # and the force acts on x_u only: eliminate x_d, then x_s (same result as
    # linear_response with the matrices of eq. (2), checked in the tests, ~50x faster).
    v = vehicle
    iw = 2j * np.pi * np.atleast_1d(np.asarray(f, dtype=float))
    w2 = iw * iw                                   # = -w^2
    ks = v.k_s + iw * c_s
    kd = v.k_d + iw * v.c_d
    kt = v.k_t + iw * v.c_t
    a = kt + ks + w2 * v.m_u
    d = ks + kd + w2 * v.m_s
    g = kd + w2 * v.m_d
    d_eff = d - kd * kd / g                        # sprung mass with the seat condensed
    xu = kt / (a - ks * ks / d_eff)
    xs = ks * xu / d_eff                           # b = e = -ks, -kd off the diagonal
    xd = kd * xs / g
    return np.stack([xu, xs, xd], axis=1)


def transfer_functions(vehicle: Vehicle, c_s: float, f) -> dict[str, np.ndarray]:
    """Transfer functions from road elevation ``y`` to every response of the linear model.

    Parameters
    ----------
    vehicle : Vehicle
        The 3-DOF model of eq. (1)-(2).
    c_s : float
        Suspension damping coefficient, N*s/m (``c_s0`` or an equivalent ``c_eq``).
    f : array_like
        Frequencies, Hz.

    Returns
    -------
    dict of str to complex ndarray, each of shape (nf,)
        Keyed by :data:`RESPONSES`: ``x_u, x_s, x_d`` (m/m), accelerations
        ``a_u, a_s, a_d`` (m/s^2 per m), suspension deflection ``x_s - x_u``
        of eq. (9) (m/m), relative velocity ``dx_s/dt - dx_u/dt`` (m/s per m),
        dynamic tyre force ``k_t (x_u - y) + c_t (dx_u/dt - dy/dt)`` (N/m) and
        its ratio to the static load ``(m_s + m_u + m_d) g`` of eq. (8) (1/m).
    """
    f = np.atleast_1d(np.asarray(f, dtype=float))
    iw = 2j * np.pi * f
    X = receptance(vehicle, c_s, f)
    tyre = (vehicle.k_t + iw * vehicle.c_t) * (X[:, 0] - 1.0)
    return {
        "x_u": X[:, 0], "x_s": X[:, 1], "x_d": X[:, 2],
        "a_u": iw ** 2 * X[:, 0], "a_s": iw ** 2 * X[:, 1], "a_d": iw ** 2 * X[:, 2],
        "deflection": X[:, 1] - X[:, 0],
        "rel_velocity": iw * (X[:, 1] - X[:, 0]),
        "tyre_force": tyre,
        "tdl": tyre / (vehicle.total_mass * G),
    }


def wk_weighting(f, fs: float | None = None) -> np.ndarray:
    """ISO 2631-1 Wk weighting at ``f`` (Hz): analog, or the engine's digital filter.

    Parameters
    ----------
    f : array_like
        Frequencies, Hz.
    fs : float, optional
        ``None``: the analog weighting of ISO 2631-1 Annex A.  A sampling rate
        in Hz: the bilinear-transform filter :func:`ridelab.iso2631.digital_sos`
        the time-domain engine applies, evaluated on the unit circle.
    """
    f = np.asarray(f, dtype=float)
    if fs is None:
        return iso2631.analog_response("Wk", f)
    sos = iso2631.digital_sos("Wk", fs)
    e = np.exp(-2j * np.pi * f / fs)
    h = np.ones(f.shape, dtype=complex)
    for b0, b1, b2, _, a1, a2 in sos:
        h = h * (b0 + b1 * e + b2 * e * e) / (1 + a1 * e + a2 * e * e)
    return h


# --------------------------------------------------------------------------- excitations
@dataclass(frozen=True)
class Excitation:
    """A road as frequencies and the elevation variance each one carries.

    Attributes
    ----------
    f : ndarray
        Frequencies, Hz.
    q : ndarray
        Variance of road elevation at each frequency, m^2: ``E[r^2] =
        sum_j q_j |H_r(f_j)|^2`` for any linear response ``r``.
    kind : str
        ``"psd"`` (quadrature of a continuous PSD, the ensemble expectation) or
        ``"waves"`` (the discrete waves of one realisation, eq. (5)).
    duration : float or None
        Record duration ``T = L / v`` in s, if known (used by the VDV estimate).
    phase : ndarray or None
        Wave phases, rad (``"waves"`` only): ``y = sum_j sqrt(2 q_j) sin(2 pi f_j t + phase_j)``.
    psd : callable or None
        The one-sided PSD ``G_y(f)`` (``"psd"`` only), m^2/Hz.
    band : (float, float) or None
        Its band, Hz (``"psd"`` only).
    """

    f: np.ndarray
    q: np.ndarray
    kind: str
    duration: float | None = None
    phase: np.ndarray | None = field(default=None, repr=False)
    psd: Callable | None = field(default=None, repr=False, compare=False)
    band: tuple[float, float] | None = None

    @property
    def variance(self) -> float:
        """Variance of road elevation, m^2."""
        return float(np.sum(self.q))


def psd_excitation(psd: Callable, band: tuple[float, float], *, duration: float | None = None,
                   points_per_decade: int = POINTS_PER_DECADE) -> Excitation:
    """Excitation of a continuous one-sided temporal PSD over a band.

    Parameters
    ----------
    psd : callable
        ``psd(f)`` -> one-sided PSD of road elevation in m^2/Hz, vectorised over
        ``f`` in Hz (e.g. ``lambda f: road.temporal_psd(f, speed)``).
    band : (float, float)
        ``(f_lo, f_hi)`` in Hz, ``0 < f_lo < f_hi``; the integral runs over it.
    duration : float, optional
        Record duration, s (for the VDV estimate).
    points_per_decade : int
        Quadrature density (composite Simpson rule in ``ln f``, an odd number
        of points, at least 65, with the band's edges as end points).
    """
    lo, hi = float(band[0]), float(band[1])
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise ValueError(f"spectral: band = ({lo}, {hi}) Hz: must be 0 < f_lo < f_hi")
    n = max(64, int(math.ceil(points_per_decade * math.log10(hi / lo))))
    n += n % 2                      # even number of intervals for Simpson's rule
    u = np.linspace(math.log(lo), math.log(hi), n + 1)
    du = u[1] - u[0]
    w = np.ones(n + 1)
    w[1:-1:2] = 4.0
    w[2:-1:2] = 2.0
    f = np.exp(u)
    f[0], f[-1] = lo, hi
    g = np.asarray(psd(f), dtype=float)
    if g.shape != f.shape or np.any(~np.isfinite(g)) or np.any(g < 0):
        raise ValueError("spectral: psd(f) must return finite values >= 0 of the shape of f")
    # int G(f) df = int G(f) f d(ln f)
    return Excitation(f, w * du / 3.0 * f * g, "psd", duration, None, psd, (lo, hi))


def road_excitation(road: RoadSpec, speed: float, *, expectation: str = "psd",
                    seed: int | None = None,
                    points_per_decade: int = POINTS_PER_DECADE) -> Excitation:
    """Excitation of an ISO 8608 road (:class:`ridelab.road.RoadSpec`) at a speed.

    Parameters
    ----------
    road : RoadSpec
        The road; its band (``road.temporal_band(speed)``) is the band of the
        time-domain run.
    speed : float
        Forward speed, m/s.
    expectation : str
        ``"psd"``: the continuous PSD ``Gd(f/v)/v`` (the ensemble expectation);
        ``"waves"``: the ``N`` waves of the realisation ``seed`` (eq. (5)).
    seed : int, optional
        Road seed, for ``"waves"``.
    points_per_decade : int
        Quadrature density for ``"psd"``.
    """
    _check_road(road)
    try:
        ok = math.isfinite(float(speed)) and float(speed) > 0
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(f"spectral: speed = {speed!r} m/s: must be a number > 0")
    speed = float(speed)
    T = road.length / speed
    if expectation == "psd":
        return psd_excitation(lambda f: road.temporal_psd(f, speed), road.temporal_band(speed),
                              duration=T, points_per_decade=points_per_decade)
    if expectation == "waves":
        if seed is None:
            raise ValueError("spectral: expectation 'waves' needs the road seed")
        w = road.waves(seed, speed)
        return Excitation(w.n * speed, w.amplitude ** 2 / 2, "waves", T, w.phase)
    raise ValueError(f"spectral: expectation = {expectation!r}: must be 'psd' or 'waves'")


def _check_road(road):
    if isinstance(road, MeasuredRoad):
        raise ValueError(
            f"spectral: road profile {road.source or '(measured)'} is a measured road with no "
            "PSD; the spectral method needs a random road of known PSD (RoadSpec): use the "
            "time-domain method for it")
    if not isinstance(road, RoadSpec):
        raise ValueError(f"spectral: road must be a RoadSpec, got {type(road).__name__}")


# --------------------------------------------------------------------------- linear metrics
def response_variances(vehicle: Vehicle, c_s: float, excitation: Excitation,
                       fs: float | None = None) -> dict[str, float]:
    """Variances of the responses of the linear model for an excitation.

    Parameters
    ----------
    vehicle : Vehicle
        The 3-DOF model.
    c_s : float
        Suspension damping coefficient, N*s/m.
    excitation : Excitation
        Road (see :func:`road_excitation`, :func:`psd_excitation`).
    fs : float, optional
        Sampling rate for the digital Wk weighting; ``None``: analog Wk.

    Returns
    -------
    dict
        ``sigma^2`` of each of :data:`RESPONSES`, plus ``"a_w"``, the
        Wk-weighted driver acceleration (m^2/s^4), all about the mean.
    """
    H = transfer_functions(vehicle, c_s, excitation.f)
    H["a_w"] = H["a_d"] * wk_weighting(excitation.f, fs)
    return {k: float(np.sum(excitation.q * np.abs(h) ** 2)) for k, h in H.items()}


def _metrics_from_variances(var: dict, excitation: Excitation, sdd_mean: float = 0.0,
                            kurtosis_aw: float | None = None) -> np.ndarray:
    out = np.full(len(METRICS), np.nan)
    out[0] = math.sqrt(var["a_w"])                          # eq. (6), Wk-weighted
    out[1] = math.sqrt(var["a_s"])                          # eq. (7)
    out[2] = math.sqrt(var["deflection"] + sdd_mean ** 2)   # eq. (9), RMS about zero
    out[3] = math.sqrt(var["tdl"])                          # eq. (8)
    out[4] = math.sqrt(var["a_d"])                          # eq. (6) unweighted
    if excitation.duration is not None:
        # VDV = (int a_w^4 dt)^(1/4); E[a_w^4] = kurtosis * sigma^4
        k4 = 3.0 if kurtosis_aw is None else kurtosis_aw
        out[5] = (k4 * var["a_w"] ** 2 * excitation.duration) ** 0.25
    out[9] = sdd_mean
    return out


def _kurtosis_waves(vehicle, c_s, excitation, fs) -> float:
    """Kurtosis of the weighted acceleration for independent uniform phases.

    For ``r = sum a_i sin(theta_i)``, ``E[r^4] = 3 (sum a_i^2/2)^2 - (3/8) sum a_i^4``.
    """
    H = transfer_functions(vehicle, c_s, excitation.f)["a_d"] * wk_weighting(excitation.f, fs)
    a2 = 2 * excitation.q * np.abs(H) ** 2
    m2 = a2.sum() / 2
    return float((3 * m2 ** 2 - 3.0 / 8.0 * np.sum(a2 ** 2)) / m2 ** 2)


# --------------------------------------------------------------------------- linearisation
def equivalent_damping(damper: PiecewiseLinearDamper, sigma: float) -> float:
    """Statistically linearised coefficient ``c_eq = E[v F(v)] / sigma^2``, N*s/m.

    For a zero-mean Gaussian relative velocity ``v`` of standard deviation
    ``sigma`` (m/s) and the ramp form of :mod:`ridelab.damper`,
    ``E[v max(v - b, 0)] = sigma^2 Q(b / sigma)``, so
    ``c_eq = s0 + sum_k d_k Q(b_k / sigma)`` (Roberts and Spanos; equal to
    ``E[F'(v)]``, a probability-weighted mean of the segments' slopes).

    Parameters
    ----------
    damper : PiecewiseLinearDamper
        The force law of eq. (3)-(6) (or any piecewise-linear law).
    sigma : float
        RMS relative velocity, m/s, > 0.
    """
    s0, b, d, _ = damper.ramps()
    if not sigma > 0:
        raise ValueError(f"spectral: sigma = {sigma!r} m/s: must be > 0")
    return float(s0 + np.sum(d * special.ndtr(-b / sigma)))


def mean_force(damper: PiecewiseLinearDamper, sigma: float) -> float:
    """Mean damper force ``E[F(v)]`` in N for a zero-mean Gaussian ``v`` of std ``sigma``.

    ``E[max(v - b, 0)] = sigma phi(b/sigma) - b Q(b/sigma)`` for each ramp.
    Positive (rebound) for the seed study's two-stage damper, whose rebound
    coefficient is the larger.

    Parameters
    ----------
    damper : PiecewiseLinearDamper
        The force law of eq. (3)-(6) (or any piecewise-linear law).
    sigma : float
        RMS relative velocity ``v = dx_s/dt - dx_u/dt``, m/s, > 0 (``v``
        zero-mean Gaussian).

    Returns
    -------
    float
        ``E[F(v)]``, N.
    """
    s0, b, d, off = damper.ramps()
    beta = b / sigma
    phi = np.exp(-0.5 * beta ** 2) / math.sqrt(2 * math.pi)
    return float(off + np.sum(d * (sigma * phi - b * special.ndtr(-beta))))


def force_variance(damper: PiecewiseLinearDamper, sigma: float) -> float:
    """Variance of the damper force ``var F(v)`` in N^2 for a zero-mean Gaussian ``v``.

    Closed form from the truncated moments of the normal law on each segment
    ``[l, u]`` where ``F = alpha + s v``.

    Parameters
    ----------
    damper : PiecewiseLinearDamper
        The force law of eq. (3)-(6) (or any piecewise-linear law).
    sigma : float
        RMS relative velocity ``v = dx_s/dt - dx_u/dt``, m/s, > 0 (``v``
        zero-mean Gaussian).

    Returns
    -------
    float
        ``var F(v)``, N^2.
    """
    if not sigma > 0:
        raise ValueError(f"spectral: sigma = {sigma!r} m/s: must be > 0")
    edges = np.concatenate([[-np.inf], np.asarray(damper.breakpoints, float), [np.inf]])
    slopes = np.asarray(damper.slopes, float)
    e2 = 0.0
    for l, u, s in zip(edges[:-1], edges[1:], slopes):
        # alpha from the force at a finite point of the segment
        x = l if np.isfinite(l) else (u if np.isfinite(u) else 0.0)
        alpha = float(damper.force(x)) - s * x
        a, b = l / sigma, u / sigma
        P = special.ndtr(b) - special.ndtr(a)
        pa = 0.0 if not np.isfinite(a) else math.exp(-0.5 * a * a) / math.sqrt(2 * math.pi)
        pb = 0.0 if not np.isfinite(b) else math.exp(-0.5 * b * b) / math.sqrt(2 * math.pi)
        apa = 0.0 if not np.isfinite(a) else a * pa
        bpb = 0.0 if not np.isfinite(b) else b * pb
        m1 = sigma * (pa - pb)                       # int v phi_sigma over [l, u]
        m2 = sigma ** 2 * (P + apa - bpb)            # int v^2 phi_sigma over [l, u]
        e2 += alpha * alpha * P + 2 * alpha * s * m1 + s * s * m2
    return float(e2 - mean_force(damper, sigma) ** 2)


def linearisation_residual(damper: PiecewiseLinearDamper, sigma: float) -> float:
    """Fraction ``rho^2`` of the damper-force variance the linearisation leaves out.

    ``rho^2 = 1 - (c_eq sigma)^2 / var F``: the variance of ``F - E[F] - c_eq v``
    over that of ``F`` for a zero-mean Gaussian ``v`` of std ``sigma`` (0 for a
    linear law).  A measure of how far from linear the damper works at that
    amplitude, and of the size of the error of the statistical linearisation.

    Parameters
    ----------
    damper : PiecewiseLinearDamper
        The force law of eq. (3)-(6) (or any piecewise-linear law).
    sigma : float
        RMS relative velocity ``v = dx_s/dt - dx_u/dt``, m/s, > 0 (``v``
        zero-mean Gaussian).

    Returns
    -------
    float
        ``rho^2``, dimensionless, in [0, 1].
    """
    c = equivalent_damping(damper, sigma)
    var = force_variance(damper, sigma)
    return float(max(0.0, 1.0 - (c * sigma) ** 2 / var))


@dataclass(frozen=True)
class Linearisation:
    """Result of :func:`linearise`.

    Attributes
    ----------
    c_eq : float
        Equivalent damping coefficient at the fixed point, N*s/m.
    sigma_v : float
        RMS relative velocity of the linearised model, m/s.
    mean_force : float
        ``E[F(v)]``, N.
    sdd_mean : float
        Static suspension offset ``-E[F] / k_s``, m.
    iterations : int
        Fixed-point iterations (or function evaluations of the fallback root finder).
    converged : bool
        Whether ``|c_eq(sigma(c)) - c| <= rtol c`` at the result.
    residual : float
        ``|c_eq(sigma(c)) - c| / c`` at the result.
    method : str
        ``"fixed-point"`` or ``"brentq"`` (the fallback) or ``"exact"`` (linear law).
    """

    c_eq: float
    sigma_v: float
    mean_force: float
    sdd_mean: float
    iterations: int
    converged: bool
    residual: float
    method: str


def linearise(vehicle: Vehicle, damper: PiecewiseLinearDamper, excitation: Excitation, *,
              rtol: float = 1e-10, max_iter: int = 200) -> Linearisation:
    """Statistical linearisation of a piecewise-linear damper, iterated to consistency.

    Iterates ``c <- c_eq(sigma_v(c))`` from ``c = damper.c_equivalent``, where
    ``sigma_v(c)`` is the spectral RMS relative velocity of the linear model
    with ``c_s = c`` (:func:`response_variances`) and ``c_eq`` the Gaussian
    equivalent coefficient (:func:`equivalent_damping`).  ``c_eq`` is a
    weighted mean of the slopes, so a fixed point lies between the smallest and
    largest slope; if the iteration has not converged after ``max_iter`` steps
    the root is bracketed there and found by Brent's method.

    Parameters
    ----------
    vehicle : Vehicle
        The 3-DOF model.
    damper : PiecewiseLinearDamper
        Damper law.
    excitation : Excitation
        Road.
    rtol : float
        Relative tolerance on ``c_eq``.
    max_iter : int
        Fixed-point iterations before the fallback.
    """
    if not damper.breakpoints:
        c = float(damper.slopes[0])
        sv = math.sqrt(response_variances(vehicle, c, excitation)["rel_velocity"])
        return Linearisation(c, sv, 0.0, 0.0, 0, True, 0.0, "exact")

    iw = 2j * np.pi * excitation.f

    def sigma_of(c):
        X = receptance(vehicle, c, excitation.f)
        return math.sqrt(np.sum(excitation.q * np.abs(iw * (X[:, 1] - X[:, 0])) ** 2))

    def g(c):
        return equivalent_damping(damper, sigma_of(c)) - c

    c = damper.c_equivalent
    method = "fixed-point"
    it = 0
    converged = False
    for it in range(1, max_iter + 1):
        c_new = equivalent_damping(damper, sigma_of(c))
        done = abs(c_new - c) <= rtol * c
        c = c_new
        if done:
            converged = True
            break
    if not converged:
        from scipy import optimize   # only here: scipy.optimize costs 0.1 s to import

        lo, hi = damper.min_slope, damper.max_slope
        c, info = optimize.brentq(g, lo, hi, xtol=1e-12 * hi, rtol=4 * np.finfo(float).eps,
                                  full_output=True)
        it += info.function_calls
        method = "brentq"
    sv = sigma_of(c)
    resid = abs(equivalent_damping(damper, sv) - c) / c
    converged = resid <= max(rtol, 1e-12) * 10
    mf = mean_force(damper, sv)
    return Linearisation(float(c), sv, mf, -mf / vehicle.k_s, it, bool(converged), resid, method)


# --------------------------------------------------------------------------- residual force
def hermite_coefficients(damper: PiecewiseLinearDamper, sigma: float, order: int) -> np.ndarray:
    """Normalised Hermite coefficients ``a_k = E[F(sigma u) He_k(u)] / sqrt(k!)``, ``k <= order``.

    ``F(sigma u) = sum_k a_k He_k(u) / sqrt(k!)`` (``u`` standard normal,
    probabilists' Hermite polynomials), so ``a_k^2`` is the variance the
    ``k``-th term carries and ``var F = sum_{k >= 1} a_k^2``.  ``a_0 = E[F]``,
    ``a_1 = sigma c_eq`` and, as ``d^2 F / dv^2 = sum_r d_r delta(v - b_r)`` for
    the ramp form, ``E[F He_k] = sigma sum_r d_r phi(b_r/sigma) He_{k-2}(b_r/sigma)``
    for ``k >= 2`` (Gaussian integration by parts), evaluated with the
    normalised recurrence to avoid overflow.

    Parameters
    ----------
    damper : PiecewiseLinearDamper
        The force law of eq. (3)-(6) (or any piecewise-linear law).
    sigma : float
        RMS relative velocity ``v = dx_s/dt - dx_u/dt``, m/s, > 0 (``v``
        zero-mean Gaussian).
    order : int
        Highest Hermite order ``k`` computed (>= 1).

    Returns
    -------
    ndarray, shape (order + 1,)
        ``a_0 .. a_order``, N.
    """
    _, b, d, _ = damper.ramps()
    beta = b / sigma
    phi = np.exp(-0.5 * beta ** 2) / math.sqrt(2 * math.pi)
    a = np.zeros(order + 1)
    a[0] = mean_force(damper, sigma)
    a[1] = sigma * equivalent_damping(damper, sigma)
    h_prev, h = np.zeros_like(beta), np.ones_like(beta)    # He_{-1}, He_0 normalised
    for k in range(2, order + 1):
        # h = He_{k-2}(beta) / sqrt((k-2)!)
        a[k] = sigma * np.sum(d * phi * h) / math.sqrt(k * (k - 1))
        j = k - 2
        h_prev, h = h, (beta * h - math.sqrt(j) * h_prev) / math.sqrt(j + 1)
    return a


def _force_pair_receptance(vehicle: Vehicle, c_s: float, f) -> np.ndarray:
    """Displacements per unit damper force: +1 N on ``m_u``, -1 N on ``m_s`` (as ``F`` acts)."""
    v = vehicle
    iw = 2j * np.pi * np.asarray(f, dtype=float)
    w2 = iw * iw
    ks = v.k_s + iw * c_s
    kd = v.k_d + iw * v.c_d
    kt = v.k_t + iw * v.c_t
    a = kt + ks + w2 * v.m_u
    g = kd + w2 * v.m_d
    d_eff = ks + kd + w2 * v.m_s - kd * kd / g
    det = a * d_eff - ks * ks
    xu = (d_eff - ks) / det
    xs = (ks - a) / det
    return np.stack([xu, xs, kd * xs / g], axis=1)


@dataclass(frozen=True)
class ResidualCorrection:
    """Result of :func:`residual_correction`.

    Attributes
    ----------
    variances : dict
        Variance added to each response (keys of :func:`response_variances`).
    force_variance : float
        Variance of the residual force ``F - E[F] - c_eq v``, N^2 (Hermite terms
        ``k >= 2`` plus the remainder of the series).
    remainder : float
        Fraction of that variance beyond the Hermite order computed (given the
        spectral shape of the last term).
    df : float
        Frequency step of the convolution grid, Hz.
    """

    variances: dict
    force_variance: float
    remainder: float
    df: float


def residual_correction(vehicle: Vehicle, damper: PiecewiseLinearDamper, excitation: Excitation,
                        lin: Linearisation | None = None, *, order: int = 10,
                        df: float = 0.05) -> ResidualCorrection:
    """Response variance added by the force the linearisation leaves out (Gaussian closure).

    The residual ``r = F(v) - E[F] - c_eq v`` is, for a Gaussian relative
    velocity, the sum of the Hermite terms ``k >= 2`` of
    :func:`hermite_coefficients`, whose autocovariance is ``sum_k c_k^2
    rho(tau)^k / k!`` (Mehler's formula): its spectrum is ``sum_k c_k^2 / k!``
    times the k-fold self-convolution of the normalised spectrum of ``v``.  It
    therefore holds sum and *difference* frequencies of the road's: a road band
    lying above the body and seat modes still puts residual force at 1-3 Hz.
    It is uncorrelated with every response of the linearised model (jointly
    Gaussian with ``v``, ``E[x He_k(v/sigma)] = 0`` for ``k >= 2``), so its
    response, computed through the linearised model (``c_s = c_eq``) as a force
    pair on ``m_u`` and ``m_s``, adds variance.  First order: the residual's own
    effect on ``sigma_v`` and ``c_eq`` is not iterated.  Approximate.

    Parameters
    ----------
    vehicle : Vehicle
    damper : PiecewiseLinearDamper
    excitation : Excitation
        Road; a ``"psd"`` excitation is resampled on a uniform grid, the lines
        of a ``"waves"`` one are binned onto it.
    lin : Linearisation, optional
        The linearisation (computed if omitted).
    order : int
        Highest Hermite term convolved (>= 2); the rest of the series, known in
        total from :func:`force_variance`, takes the spectral shape of the last.
    df : float
        Frequency step of the convolution grid, Hz (resolves the body mode,
        half-power width ~0.6 Hz, with 12 steps at the default).  On the seed
        study, order 10 and 0.05 Hz agree with order 20 and 0.02 Hz to 0.3% of
        every metric.
    """
    if lin is None:
        lin = linearise(vehicle, damper, excitation)
    keys = ("x_u", "x_s", "x_d", "a_u", "a_s", "a_d", "deflection", "rel_velocity",
            "tyre_force", "tdl", "a_w")
    if not damper.breakpoints:
        return ResidualCorrection({k: 0.0 for k in keys}, 0.0, 0.0, df)
    sigma = lin.sigma_v
    # one-sided power of v per bin of width df, bins centred on m df, m = 0..K
    if excitation.kind == "psd" and excitation.psd is not None:
        lo, hi = excitation.band
        K = int(math.ceil(hi / df)) + 1
        fm = df * np.arange(K + 1)
        X = receptance(vehicle, lin.c_eq, np.maximum(fm, 1e-12))
        hv = np.abs(2j * np.pi * fm * (X[:, 1] - X[:, 0])) ** 2
        width = np.clip(np.minimum(fm + df / 2, hi) - np.maximum(fm - df / 2, lo), 0.0, None)
        P = hv * np.asarray(excitation.psd(np.clip(fm, lo, hi)), float) * width
    else:
        fj = excitation.f
        X = receptance(vehicle, lin.c_eq, fj)
        pj = excitation.q * np.abs(2j * np.pi * fj * (X[:, 1] - X[:, 0])) ** 2
        K = int(math.ceil(fj.max() / df)) + 1
        P = np.zeros(K + 1)
        x = fj / df
        i0 = np.floor(x).astype(int)
        t = x - i0
        np.add.at(P, i0, pj * (1 - t))
        np.add.at(P, np.minimum(i0 + 1, K), pj * t)
    # drop the tail beyond 1 - 1e-5 of the power of v: it adds residual force only far
    # above the modes, where every transmissibility of a force pair falls as 1/f^2
    cum = np.cumsum(P)
    K = int(min(K, np.searchsorted(cum, cum[-1] * (1 - 1e-5)) + 1))
    P = P[:K + 1]
    P *= sigma ** 2 / P.sum()     # the grid keeps the variance of v exactly
    terms = hermite_coefficients(damper, sigma, order) ** 2
    var_r = force_variance(damper, sigma) - terms[1]
    remainder = max(var_r - terms[2:].sum(), 0.0)
    # two-sided normalised spectrum of v on a circular grid long enough for order-fold sums
    n = 1 << int(math.ceil(math.log2(order * (2 * K + 1) + 1)))
    s = np.zeros(n)
    s[:K + 1] = P / (2 * sigma ** 2)
    s[n - K:] = P[1:][::-1] / (2 * sigma ** 2)
    s[0] = P[0] / sigma ** 2
    S = np.fft.rfft(s)
    R = np.zeros(n // 2 + 1)          # two-sided residual power per bin, m >= 0
    Sk = S.copy()
    for k in range(2, order + 1):
        Sk = Sk * S
        conv = np.fft.irfft(Sk, n)[: n // 2 + 1]
        w = terms[k] + (remainder if k == order else 0.0)
        R += w * np.clip(conv, 0.0, None)
    R1 = 2.0 * R
    R1[0] = R[0]                      # one-sided
    fr = df * np.arange(R1.size)
    keep = R1 > R1.max() * 1e-16
    fr, R1 = fr[keep], R1[keep]
    Xr = _force_pair_receptance(vehicle, lin.c_eq, fr)
    iw = 2j * np.pi * fr
    tyre = (vehicle.k_t + iw * vehicle.c_t) * Xr[:, 0]
    H = {"x_u": Xr[:, 0], "x_s": Xr[:, 1], "x_d": Xr[:, 2],
         "a_u": iw ** 2 * Xr[:, 0], "a_s": iw ** 2 * Xr[:, 1], "a_d": iw ** 2 * Xr[:, 2],
         "deflection": Xr[:, 1] - Xr[:, 0], "rel_velocity": iw * (Xr[:, 1] - Xr[:, 0]),
         "tyre_force": tyre, "tdl": tyre / (vehicle.total_mass * G)}
    H["a_w"] = H["a_d"] * wk_weighting(fr)
    var = {k: float(np.sum(R1 * np.abs(h) ** 2)) for k, h in H.items()}
    return ResidualCorrection(var, float(var_r), float(remainder / var_r) if var_r > 0 else 0.0, df)


# --------------------------------------------------------------------------- cases
@dataclass(frozen=True)
class SpectralInfo:
    """How one row of :func:`spectral_metrics` was obtained.

    Attributes
    ----------
    label : str
        :data:`EXACT` or :data:`APPROXIMATE`.
    linearisation : Linearisation
        The (trivial, for a linear law) linearisation.
    fs : float or None
        Sampling rate of the digital Wk weighting, or None (analog).
    """

    label: str
    linearisation: Linearisation
    fs: float | None


def expected_metrics(vehicle: Vehicle, damper: PiecewiseLinearDamper, excitation: Excitation,
                     fs: float | None = None, residual: bool = False
                     ) -> tuple[np.ndarray, SpectralInfo]:
    """Expected metrics of eq. (6)-(9) for one vehicle, damper and excitation.

    Parameters
    ----------
    vehicle : Vehicle
        The 3-DOF model.
    damper : PiecewiseLinearDamper
        Damper; a law with breakpoints is linearised (approximate result).
    excitation : Excitation
        Road.
    fs : float, optional
        Sampling rate of the digital Wk weighting (``None``: analog).
    residual : bool
        For a law with breakpoints, add the response to the force the
        linearisation leaves out (:func:`residual_correction`, analog Wk).

    Returns
    -------
    metrics : ndarray, shape (len(METRICS),)
        Columns of :data:`METRICS`; ``crest_factor``, ``sdd_peak`` and
        ``tdl_peak`` are NaN (no spectral expectation); ``vdv`` is
        ``(k E[a_w^2]^2 T)^(1/4)`` with kurtosis ``k = 3`` (Gaussian, for a
        PSD) or the random-phase kurtosis of the waves (for a realisation);
        ``sdd_mean`` is 0 for a linear law and ``-E[F]/k_s`` otherwise.
    info : SpectralInfo
    """
    lin = linearise(vehicle, damper, excitation)
    var = response_variances(vehicle, lin.c_eq, excitation, fs)
    kurt = _kurtosis_waves(vehicle, lin.c_eq, excitation, fs) if excitation.kind == "waves" else None
    label = EXACT if not damper.breakpoints else APPROXIMATE
    if residual and damper.breakpoints:
        rc = residual_correction(vehicle, damper, excitation, lin)
        var = {k: v + rc.variances[k] for k, v in var.items()}
        kurt = None
        label = APPROXIMATE_RESIDUAL
    m = _metrics_from_variances(var, excitation, lin.sdd_mean, kurt)
    return m, SpectralInfo(label, lin, fs)


def _case_fs(case, weighting: str) -> float | None:
    if weighting == "analog":
        return None
    if weighting == "digital":
        from . import engine

        waves = case.road.waves(case.seed, case.speed)
        return 1.0 / engine.time_grid(case, waves).h
    raise ValueError(f"spectral: weighting = {weighting!r}: must be 'analog' or 'digital'")


def spectral_metrics(cases, *, expectation: str = "psd", weighting: str = "analog",
                     residual: bool = False, return_info: bool = False,
                     points_per_decade: int = POINTS_PER_DECADE):
    """Spectral metrics of engine cases, in the columns of :data:`ridelab.engine.METRICS`.

    The drop-in frequency-domain counterpart of :func:`ridelab.engine.simulate`
    (``ridelab run --method spectral``): same cases, same columns, the same band
    as the time-domain run (``case.road.temporal_band(case.speed)``).  Exact
    for a linear damper; for a damper with breakpoints (two-stage, table) an
    approximate estimate by statistical linearisation (``return_info`` gives
    the label and the convergence of each row).

    Parameters
    ----------
    cases : sequence of ridelab.engine.Case
        Cases on synthetic roads (:class:`ridelab.road.RoadSpec`).
    expectation : str
        ``"psd"`` (default): the ensemble expectation over the road's PSD
        (independent of the seed).  ``"waves"``: the discrete sum over the
        realisation's waves (depends on the seed; equal to the time-domain RMS
        of a linear case up to the finite record's cross terms, see
        :func:`record_spread`).
    weighting : str
        ``"analog"`` (default): ISO 2631-1 Wk; ``"digital"``: the bilinear
        filter of the engine at the case's time step.
    residual : bool
        For dampers with breakpoints, add the response to the residual force
        of the linearisation (:func:`residual_correction`; ~0.1 s a case).
        Much closer to the time domain where the road band lies above the
        modes (DVA of the seed study's two-stage damper at 80-120 km/h).
    return_info : bool
        Also return a list of :class:`SpectralInfo`, one per case.
    points_per_decade : int
        Quadrature density for ``"psd"``.

    Returns
    -------
    metrics : ndarray, shape (len(cases), len(METRICS))
    infos : list of SpectralInfo
        Only if ``return_info``.

    Raises
    ------
    ValueError
        For a measured road (:class:`ridelab.road.MeasuredRoad`, no PSD), a
        non-positive speed, or an unknown option.
    """
    cases = list(cases)
    if expectation not in ("psd", "waves"):
        raise ValueError(f"spectral: expectation = {expectation!r}: must be 'psd' or 'waves'")
    if weighting not in ("analog", "digital"):
        raise ValueError(f"spectral: weighting = {weighting!r}: must be 'analog' or 'digital'")
    out = np.empty((len(cases), len(METRICS)))
    infos = []
    cache: dict = {}
    for i, c in enumerate(cases):
        _check_road(c.road)
        key = (c.road, c.speed, c.seed if expectation == "waves" else None)
        if key not in cache:
            cache[key] = road_excitation(c.road, c.speed, expectation=expectation, seed=c.seed,
                                         points_per_decade=points_per_decade)
        out[i], info = expected_metrics(c.vehicle, c.damper, cache[key], _case_fs(c, weighting),
                                        residual)
        infos.append(info)
    return (out, infos) if return_info else out


def spectral_sweep(vehicle: Vehicle, damper: PiecewiseLinearDamper, road: RoadSpec, speeds,
                   **kwargs) -> np.ndarray:
    """Spectral metrics over a (dense) list of speeds in m/s, shape ``(len(speeds), len(METRICS))``.

    A convenience over :func:`spectral_metrics` (keyword arguments passed on)
    for drawing smooth curves under time-domain points
    (:func:`ridelab.spectral_plot.overlay_spectral`).

    Parameters
    ----------
    vehicle : Vehicle
        The 3-DOF model of eq. (1)-(2).
    damper : PiecewiseLinearDamper
        Suspension damper (linearised if it has breakpoints).
    road : RoadSpec
        ISO 8608 random road.
    speeds : array_like
        Forward speeds, m/s.
    **kwargs
        Passed on to :func:`spectral_metrics` (``expectation``, ``weighting``,
        ``residual``, ``points_per_decade``; not ``return_info``).

    Returns
    -------
    ndarray, shape (len(speeds), len(METRICS))
        Expected metrics in SI units, columns as :data:`ridelab.engine.METRICS`.
    """
    from .engine import Case

    return spectral_metrics([Case(vehicle, damper, road, float(s)) for s in speeds], **kwargs)


# --------------------------------------------------------------------------- finite record
def _record_D(omega: np.ndarray, h: float, n: int) -> np.ndarray:
    """``D(omega) = (1/n) sum_{k<n} exp(i omega k h)``, exact geometric sum."""
    x = np.asarray(omega, dtype=float) * h
    num = np.expm1(1j * n * x)
    den = np.expm1(1j * x)
    small = np.abs(np.sin(0.5 * x)) < 1e-12
    out = np.where(small, 1.0 + 0j, num / np.where(small, 1.0, den) / n)
    return out


def _record_D2(omega: np.ndarray, h: float, n: int) -> np.ndarray:
    """``|D(omega)|^2 = sin^2(n omega h / 2) / (n sin(omega h / 2))^2`` (1 where the sine vanishes)."""
    x = 0.5 * np.asarray(omega, dtype=float) * h
    s = np.sin(x)
    small = np.abs(s) < 1e-12
    r = np.sin(n * x) / (n * np.where(small, 1.0, s))
    return np.where(small, 1.0, r * r)


def _record_amplitudes(case, fs_weighting: bool):
    from . import engine

    _check_road(case.road)
    waves = case.road.waves(case.seed, case.speed)
    grid = engine.time_grid(case, waves)
    lin = linearise(case.vehicle, case.damper,
                    road_excitation(case.road, case.speed, expectation="waves", seed=case.seed))
    f = waves.n * case.speed
    H = transfer_functions(case.vehicle, lin.c_eq, f)
    H["a_w"] = H["a_d"] * wk_weighting(f, 1.0 / grid.h if fs_weighting else None)
    return waves, grid, f, H, lin


_RECORD_KEYS = {"dva": "a_w", "bva": "a_s", "sdd": "deflection", "tdl": "tdl", "driver_rms": "a_d"}


def record_metrics(case, weighting: str = "digital") -> dict[str, float]:
    """RMS over the engine's exact record of the steady-state response to the case's waves.

    Evaluates ``(1/n) sum_k r(t_k)^2`` on the engine's samples ``t_k = k h``,
    ``k < n`` (:func:`ridelab.engine.time_grid`) for ``r(t) = Im sum_i H_r(f_i)
    A_i e^{i (2 pi f_i t + phi_i)}``, in closed form as a quadratic form over
    pairs of waves (``O(N^2)``, no time stepping).  For a linear damper this
    is what the time-domain engine computes, up to the RK4 error only: the
    sharpest check of the engine.  For a damper with breakpoints it is the
    record RMS of the linearised model (approximate).

    Parameters
    ----------
    case : ridelab.engine.Case
    weighting : str
        ``"digital"`` (the engine's filter) or ``"analog"``.

    Returns
    -------
    dict
        ``dva, bva, sdd, tdl, driver_rms``: RMS values.
    """
    waves, grid, f, H, lin = _record_amplitudes(case, weighting == "digital")
    w = 2 * np.pi * f
    Dm = _record_D(w[:, None] - w[None, :], grid.h, grid.n_rec)
    Dp = _record_D(w[:, None] + w[None, :], grid.h, grid.n_rec)
    out = {}
    for name, key in _RECORD_KEYS.items():
        c = H[key] * waves.amplitude * np.exp(1j * waves.phase)
        ms = 0.5 * np.real(c @ Dm @ np.conj(c)) - 0.5 * np.real(c @ Dp @ c)
        if name == "sdd":
            ms += lin.sdd_mean ** 2
        out[name] = math.sqrt(max(ms, 0.0))
    return out


def record_spread(case, weighting: str = "digital") -> dict[str, float]:
    """Relative standard deviation of a time-domain RMS over the road's random phases.

    The waves of eq. (5) have fixed amplitudes and independent uniform phases;
    the mean square of a linear response over the engine's record
    ``t_k = k h``, ``k < n``, is the discrete sum ``m = sum_i |a_i|^2 / 2``
    plus cross terms of zero mean and variance

        sum_{i<j} |a_i a_j|^2 (|D(w_i - w_j)|^2 + |D(w_i + w_j)|^2) / 2
        + sum_i |a_i|^4 |D(2 w_i)|^2 / 8,

    ``D(w) = (1/n) sum_k e^{i w t_k}``, ``a_i = H_r(f_i) A_i``.  When the record
    is a whole number of the profile's periods every ``D`` vanishes and the
    record RMS is exactly the discrete sum.  This gives the honest tolerance
    of a comparison between one time-domain run and :func:`spectral_metrics`
    with ``expectation="waves"`` (the relative std of the RMS is half that of
    the mean square).

    Parameters
    ----------
    case : ridelab.engine.Case
    weighting : str
        ``"digital"`` or ``"analog"`` Wk for DVA.

    Returns
    -------
    dict
        ``dva, bva, sdd, tdl, driver_rms``: relative std of the RMS.
    """
    waves, grid, f, H, _ = _record_amplitudes(case, weighting == "digital")
    w = 2 * np.pi * f
    # S_ij = |D(w_i - w_j)|^2 + |D(w_i + w_j)|^2 (symmetric, S_ii = 1 + |D(2 w_i)|^2)
    S = _record_D2(w[:, None] - w[None, :], grid.h, grid.n_rec)
    S += _record_D2(w[:, None] + w[None, :], grid.h, grid.n_rec)
    D2 = _record_D2(2 * w, grid.h, grid.n_rec)
    Sd = np.diag(S).copy()
    out = {}
    for name, key in _RECORD_KEYS.items():
        p = np.abs(H[key]) ** 2 * waves.amplitude ** 2      # |a_i|^2
        m = p.sum() / 2
        pairs = 0.5 * (p @ S @ p - np.sum(p * p * Sd))   # sum over i < j of p_i p_j S_ij
        var = 0.5 * pairs + np.sum(p ** 2 * D2) / 8
        out[name] = float(0.5 * math.sqrt(var) / m)
    return out
