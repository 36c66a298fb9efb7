"""Exact steady-state RMS responses of a lumped model to several correlated wheel inputs.

For a linear model of :mod:`ridelab.models`, ``M q'' + C q' + K q = B_k w + B_c w'``
with one road input ``w_j`` per wheel station, the complex response to
harmonic inputs ``w = W e^{i omega t}`` is ``Q = H(omega) W`` with the
transfer matrix

    H(omega) = (K - omega^2 M + i omega C)^{-1} (B_k + i omega B_c).

For stationary Gaussian inputs of one-sided cross-spectral density matrix
``S(f)`` (m^2/Hz), a linear response ``r = g(omega)^T W`` (a row of ``H``, times
``(i omega)^2`` for an acceleration, plus a direct input term for a tyre force)
has the variance

    sigma_r^2 = int g^T S g^* df,

evaluated by the quadrature of :func:`ridelab.spectral.road_excitation`: the
elevation variance ``q_k`` a single track carries at ``f_k`` times the
normalised cross-spectral matrix ``R_jl(f_k)`` of the inputs:

    S_jl(f) = G(f) rho_jl(f) exp(-i omega (tau_j - tau_l)).

* **Wheelbase delay**: a station ``(a - x_j)`` metres behind the front axle meets
  the road of its track ``tau_j = (x_front - x_j) / v`` seconds later.
* **Cross-track coherence** ``rho_jl`` between stations at lateral positions
  ``y_j, y_l`` (:data:`COHERENCES`): ``"identical"`` (one track under both
  sides, ``rho = 1``), ``"independent"`` (``rho = 0`` between distinct tracks)
  or ``"isotropic"``: the homogeneous isotropic road surface of Dodds and
  Robson [1]_, whose profile PSD ``G(n) ~ n^-w`` along every line fixes the
  cross-spectrum of two parallel tracks ``B`` apart,

      rho(n, B) = 2 / Gamma(w/2) (pi n B)^(w/2) K_{w/2}(2 pi n B),

  (``K_nu`` the modified Bessel function of the second kind, ``n = f / v`` in
  cycles/m), ``z K_1(z)`` with ``z = 2 pi n B`` for the ISO 8608 waviness
  ``w = 2``.  It follows from the 2-D spectrum ``Phi(kappa) ~ kappa^-(w+1)``
  integrated across the track, ``rho = int Phi(sqrt(n^2 + m^2)) cos(2 pi m B) dm
  / int Phi(sqrt(n^2 + m^2)) dm`` (checked against that integral in the tests).
  The power law is taken as unbounded across the track (the model's
  assumption; the road's band limits the along-track frequencies only).

Stations at the same lateral position share a track (``rho = 1``).  The
outputs (:func:`response_variances`): at every seat the acceleration and its
ISO 2631-1 Wk-weighted value (:func:`ridelab.spectral.wk_weighting`), the body
acceleration under every seat (and at any extra points), and at every station
the suspension deflection, relative velocity and tyre dynamic load (force over
the station's static load, :meth:`ridelab.models.LumpedModel.static_tyre_loads`).
Exact for linear dampers.  A damper law with breakpoints is replaced, at every
station at once, by its statistical (equivalent) linearisation as in
:func:`ridelab.spectral.linearise` (Roberts and Spanos): ``c_i = s_i E[F'(v_i)]``
for the Gaussian relative velocity ``v_i`` of station ``i`` (``s_i`` the share of the
axle's law it carries), iterated to a common fixed point (:func:`linearise`); the
mean forces of asymmetric laws give static offsets of the suspensions, from
``K dq = -sum_i E[F_i] e_i``.  Such results are approximate
(:data:`ridelab.spectral.APPROXIMATE`).

References
----------
.. [1] C. J. Dodds and J. D. Robson, "The description of road surface
   roughness", *Journal of Sound and Vibration* 31(2), 175-183, 1973: roads as
   homogeneous isotropic Gaussian surfaces; cross-spectra of parallel tracks
   from one profile spectrum.
.. [2] ISO 8608:2016, road profile PSD ``Gd(n) = Gd(n0) (n / n0)^-w``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import special

from .models import LumpedModel
from .road import RoadSpec
from .spectral import (APPROXIMATE, EXACT, POINTS_PER_DECADE, Excitation, equivalent_damping,
                       mean_force, road_excitation, wk_weighting)

#: Cross-track coherence models of :func:`input_csd`.
COHERENCES = ("identical", "independent", "isotropic")


def isotropic_coherence(n, separation: float, waviness: float = 2.0) -> np.ndarray:
    """Coherence of two parallel tracks of a homogeneous isotropic road (Dodds and Robson [1]_).

    ``rho(n, B) = 2 / Gamma(w/2) (pi n B)^(w/2) K_{w/2}(2 pi n B)`` for a
    profile PSD ``~ n^-w``: 1 at ``B = 0`` or ``n -> 0``, falling to 0 for
    wavelengths much shorter than ``B``.  Real: an isotropic surface has no
    phase shift between parallel tracks.

    Parameters
    ----------
    n : array_like
        Spatial frequencies, cycles/m, >= 0.
    separation : float
        Lateral distance ``B`` between the tracks, m, >= 0.
    waviness : float
        Exponent ``w > 0`` of the profile PSD (ISO 8608: 2).

    Returns
    -------
    ndarray
        ``rho`` at each ``n``, in [0, 1].
    """
    n = np.abs(np.asarray(n, dtype=float))
    if not (math.isfinite(waviness) and waviness > 0):
        raise ValueError(f"isotropic coherence: waviness = {waviness!r}: must be > 0")
    if separation == 0:
        return np.ones_like(n)
    nu = waviness / 2
    z = 2 * np.pi * n * abs(separation)
    with np.errstate(invalid="ignore", over="ignore"):
        # kve(nu, z) = K_nu(z) e^z keeps the product finite for large z
        r = 2.0 / special.gamma(nu) * (z / 2) ** nu * special.kve(nu, z) * np.exp(-z)
    return np.where(z == 0, 1.0, np.nan_to_num(r, nan=0.0))


def input_delays(model: LumpedModel, speed: float) -> np.ndarray:
    """Delay of each wheel input behind the frontmost station, s: ``(x_front - x_j) / v``.

    Parameters
    ----------
    model : LumpedModel
        The model.
    speed : float
        Forward speed, m/s, > 0.
    """
    x = np.array([s.x_m for s in model.stations])
    return (x.max() - x) / float(speed)


def input_csd(model: LumpedModel, f, speed: float, coherence: str = "isotropic",
              waviness: float = 2.0) -> np.ndarray:
    """Normalised cross-spectral matrix ``R_jl(f) = rho_jl(f) exp(-i omega (tau_j - tau_l))``.

    The inputs' cross-spectral density is ``G(f) R(f)`` with ``G`` the one-track
    PSD (module notes).

    Parameters
    ----------
    model : LumpedModel
        The model (its stations' positions).
    f : array_like, shape (nf,)
        Frequencies, Hz.
    speed : float
        Forward speed, m/s.
    coherence : str
        One of :data:`COHERENCES`.
    waviness : float
        PSD exponent for ``"isotropic"``.

    Returns
    -------
    ndarray, shape (nf, n_inputs, n_inputs), complex
        Hermitian at each frequency, ones on the diagonal.
    """
    if coherence not in COHERENCES:
        raise ValueError(f"coherence = {coherence!r}: must be one of {', '.join(COHERENCES)}")
    f = np.atleast_1d(np.asarray(f, dtype=float))
    tau = input_delays(model, speed)
    y = np.array([s.y_m for s in model.stations])
    m = len(tau)
    R = np.exp(-2j * np.pi * f[:, None, None] * (tau[:, None] - tau[None, :])[None])
    for j in range(m):
        for k in range(m):
            B = abs(y[j] - y[k])
            if B == 0 or coherence == "identical":
                continue
            rho = (0.0 if coherence == "independent"
                   else isotropic_coherence(f / speed, B, waviness))
            R[:, j, k] = R[:, j, k] * rho
    return R


def transfer_matrix(model: LumpedModel, f, c_s=None) -> np.ndarray:
    """``H(omega) = (K - omega^2 M + i omega C)^{-1} (B_k + i omega B_c)``, per wheel input.

    Parameters
    ----------
    model : LumpedModel
        The model.
    f : array_like, shape (nf,)
        Frequencies, Hz.
    c_s : float or array_like, optional
        Suspension damping coefficients, N*s/m (default: the stations' linear laws).

    Returns
    -------
    ndarray, shape (nf, n_dof, n_inputs), complex
        Displacement of each coordinate per unit road elevation at each input (m/m,
        rad/m for angles).
    """
    M, C, K = model.matrices(c_s)
    Bk, Bc = model.input_matrices()
    w = 2 * np.pi * np.atleast_1d(np.asarray(f, dtype=float))
    Z = K[None] - (w ** 2)[:, None, None] * M[None] + 1j * w[:, None, None] * C[None]
    rhs = Bk[None] + 1j * w[:, None, None] * Bc[None]
    return np.linalg.solve(Z, rhs)


def single_track_transfer(model: LumpedModel, f, speed: float, c_s=None) -> np.ndarray:
    """Displacements per unit road elevation when every wheel runs on one track (with delays).

    ``sum_j H_j(omega) exp(-i omega tau_j)``: the pitch-plane's transfer from the
    road under the front axle (wheelbase filtering: for a symmetric body the
    bounce vanishes where ``omega (a + b) / v`` is an odd multiple of pi).

    Parameters
    ----------
    model : LumpedModel
        The model.
    f : array_like, shape (nf,)
        Frequencies, Hz.
    speed : float
        Forward speed, m/s.
    c_s : float or array_like, optional
        Suspension damping coefficients, N*s/m.

    Returns
    -------
    ndarray, shape (nf, n_dof), complex
    """
    f = np.atleast_1d(np.asarray(f, dtype=float))
    H = transfer_matrix(model, f, c_s)
    e = np.exp(-2j * np.pi * f[:, None] * input_delays(model, speed)[None, :])
    return np.einsum("fdj,fj->fd", H, e)


def output_rows(model: LumpedModel, f, c_s=None, points=(), fs: float | None = None
                ) -> dict[str, np.ndarray]:
    """Transfer rows ``g_r(f)`` (per wheel input) of every response of :func:`response_variances`.

    Parameters
    ----------
    model : LumpedModel
        The model.
    f : array_like, shape (nf,)
        Frequencies, Hz.
    c_s : float or array_like, optional
        Suspension damping coefficients, N*s/m.
    points : sequence of (str, float, float)
        Extra body points ``(name, x_m, y_m)`` whose acceleration ``bva_<name>`` is wanted.
    fs : float, optional
        Sampling rate of the digital Wk weighting; ``None``: analog Wk.

    Returns
    -------
    dict of str to ndarray, each (nf, n_inputs), complex
        ``a_<seat>`` (m/s^2 per m), ``aw_<seat>`` (Wk-weighted), ``bva_<seat>``
        (body under the seat) and ``bva_<point>``; ``sdd_<station>`` (m/m),
        ``rv_<station>`` (m/s per m), ``tyre_<station>`` (N/m) and ``tdl_<station>``
        (1/m); ``a_z``, ``a_pitch``, ``a_roll`` (body accelerations at the CG).
    """
    f = np.atleast_1d(np.asarray(f, dtype=float))
    iw = 2j * np.pi * f
    H = transfer_matrix(model, f, c_s)
    wk = wk_weighting(f, fs)
    out = {}

    def row(r):
        return np.einsum("d,fdj->fj", r, H)

    acc = (iw ** 2)[:, None]
    for s, seat in enumerate(model.seats):
        out[f"a_{seat.name}"] = acc * row(model.seat_row(s))
        out[f"aw_{seat.name}"] = out[f"a_{seat.name}"] * wk[:, None]
        out[f"bva_{seat.name}"] = acc * row(model.body_row(seat.x_m, seat.y_m))
    for name, x, y in points:
        out[f"bva_{name}"] = acc * row(model.body_row(x, y))
    loads = model.static_tyre_loads()
    for i, st in enumerate(model.stations):
        d = row(model.deflection_row(i))
        out[f"sdd_{st.name}"] = d
        out[f"rv_{st.name}"] = iw[:, None] * d
        # tyre force (k_t + i w c_t)(x_u - w_i): the direct term -1 at input i
        xu = row(model.unsprung_row(i))
        xu[:, i] -= 1.0
        tyre = (st.k_t + iw * st.c_t)[:, None] * xu
        out[f"tyre_{st.name}"] = tyre
        out[f"tdl_{st.name}"] = tyre / loads[i]
    sl = model._body_slice()
    for k, dof in enumerate(model.body.dofs):
        r = np.zeros(model.n_dof)
        r[sl.start + k] = 1.0
        out[f"a_{dof}"] = acc * row(r)
    return out


def response_variances(model: LumpedModel, excitation: Excitation, speed: float, *,
                       coherence: str = "isotropic", waviness: float = 2.0, c_s=None,
                       points=(), fs: float | None = None) -> dict[str, float]:
    """Variances ``sum_k q_k g_r^T R g_r^*`` of every response to correlated wheel inputs.

    Parameters
    ----------
    model : LumpedModel
        The model.
    excitation : Excitation
        The one-track road (:func:`ridelab.spectral.road_excitation`): frequencies
        and the elevation variance at each.
    speed : float
        Forward speed, m/s (for the delays and the coherence's spatial frequency).
    coherence : str
        One of :data:`COHERENCES`.
    waviness : float
        PSD exponent for ``"isotropic"``.
    c_s : float or array_like, optional
        Suspension damping coefficients, N*s/m.
    points : sequence of (str, float, float)
        Extra body points (see :func:`output_rows`).
    fs : float, optional
        Sampling rate of the digital Wk weighting; ``None``: analog Wk.

    Returns
    -------
    dict of str to float
        The variances, keyed as :func:`output_rows` (units squared).
    """
    rows = output_rows(model, excitation.f, c_s, points, fs)
    R = input_csd(model, excitation.f, speed, coherence, waviness)
    q = np.asarray(excitation.q, dtype=float)
    return {k: float(np.sum(q * np.real(np.einsum("fj,fjl,fl->f", g, R, np.conj(g)))))
            for k, g in rows.items()}


def wave_variances(model: LumpedModel, f, phasors, *, c_s=None, points=(),
                   fs: float | None = None) -> dict[str, float]:
    """Mean squares of every response to deterministic waves at the wheels (one realisation).

    For inputs ``w_j(t) = sum_k Re(P_kj e^{i omega_k t})`` (distinct frequencies,
    each input with its own complex amplitude: delays and a second track's own
    waves included), the steady-state mean square of a response over whole periods
    of every wave and of every difference of two is ``sum_k |g_r(f_k) . P_k|^2 / 2``.
    This is what the time-domain kernel will be compared with on the same waves.

    Parameters
    ----------
    model : LumpedModel
        The model.
    f : array_like, shape (nf,)
        Distinct wave frequencies, Hz.
    phasors : array_like, shape (nf, n_inputs), complex
        ``P_kj``, m: e.g. ``A_k e^{i (phi_k - pi/2)} e^{-i omega_k tau_j}`` for
        ``A_k sin(omega_k (t - tau_j) + phi_k)`` on one track.
    c_s : float or array_like, optional
        Suspension damping coefficients, N*s/m.
    points : sequence of (str, float, float)
        Extra body points (see :func:`output_rows`).
    fs : float, optional
        Sampling rate of the digital Wk weighting; ``None``: analog Wk.

    Returns
    -------
    dict of str to float
        Mean squares, keyed as :func:`output_rows`.
    """
    P = np.asarray(phasors, dtype=complex)
    rows = output_rows(model, f, c_s, points, fs)
    return {k: float(0.5 * np.sum(np.abs(np.einsum("fj,fj->f", g, P)) ** 2))
            for k, g in rows.items()}


@dataclass(frozen=True)
class MultiLinearisation:
    """Result of :func:`linearise`: one equivalent linear damper per station.

    Attributes
    ----------
    c_eq : ndarray
        Equivalent damping coefficient of each station, N*s/m.
    sigma_v : ndarray
        RMS relative velocity of each station's suspension, m/s.
    mean_force : ndarray
        Mean damper force of each station, N.
    sdd_mean : ndarray
        Static offset of each suspension deflection from the mean forces, m.
    iterations : int
        Fixed-point iterations.
    converged : bool
        Whether every ``c_eq`` moved by at most ``rtol`` in the last iteration.
    label : str
        :data:`ridelab.spectral.EXACT` (every law linear) or ``APPROXIMATE``.
    """

    c_eq: np.ndarray
    sigma_v: np.ndarray
    mean_force: np.ndarray
    sdd_mean: np.ndarray
    iterations: int
    converged: bool
    label: str


def _rv_sigmas(model, excitation, R, c) -> np.ndarray:
    H = transfer_matrix(model, excitation.f, c)
    iw = 2j * np.pi * np.asarray(excitation.f, dtype=float)
    out = []
    for i in range(model.n_inputs):
        g = iw[:, None] * np.einsum("d,fdj->fj", model.deflection_row(i), H)
        out.append(np.sum(excitation.q * np.real(np.einsum("fj,fjl,fl->f", g, R, np.conj(g)))))
    return np.sqrt(np.asarray(out))


def linearise(model: LumpedModel, excitation: Excitation, speed: float, *,
              coherence: str = "isotropic", waviness: float = 2.0, rtol: float = 1e-10,
              max_iter: int = 200) -> MultiLinearisation:
    """Statistical linearisation of every station's damper law, iterated to a common fixed point.

    Iterates ``c_i <- s_i c_eq(law_i, sigma_i(c))`` from ``c_i = s_i c_equivalent``,
    where ``sigma_i(c)`` is the spectral RMS relative velocity of station ``i`` of
    the linear model with coefficients ``c`` and ``c_eq`` is
    :func:`ridelab.spectral.equivalent_damping` (the same map as
    :func:`ridelab.spectral.linearise` for one station).

    Parameters
    ----------
    model : LumpedModel
        The model; its stations' damper laws.
    excitation : Excitation
        The one-track road.
    speed : float
        Forward speed, m/s.
    coherence : str
        One of :data:`COHERENCES`.
    waviness : float
        PSD exponent for ``"isotropic"``.
    rtol : float
        Relative tolerance on each ``c_eq``.
    max_iter : int
        Most iterations (the result says whether it converged).

    Returns
    -------
    MultiLinearisation
    """
    R = input_csd(model, excitation.f, speed, coherence, waviness)
    st = model.stations
    linear_all = not any(s.damper.breakpoints for s in st)
    if linear_all:
        c = np.array([s.c_s for s in st])
        it, converged = 0, True
    else:
        c = np.array([s.share * s.damper.c_equivalent for s in st])
        converged = False
        it = 0
        for it in range(1, max_iter + 1):
            sig = _rv_sigmas(model, excitation, R, c)
            c_new = np.array([s.share * equivalent_damping(s.damper, g) for s, g in zip(st, sig)])
            done = bool(np.all(np.abs(c_new - c) <= rtol * c))
            c = c_new
            if done:
                converged = True
                break
    sig = _rv_sigmas(model, excitation, R, c)
    fbar = np.array([0.0 if not s.damper.breakpoints else s.share * mean_force(s.damper, g)
                     for s, g in zip(st, sig)])
    _, _, K = model.matrices(c)
    E = np.array([model.deflection_row(i) for i in range(len(st))])      # (n_st, n_dof)
    dq = np.linalg.solve(K, -E.T @ fbar)
    return MultiLinearisation(c, sig, fbar, E @ dq, it, converged,
                              EXACT if linear_all else APPROXIMATE)


def expected_metrics(model: LumpedModel, road: RoadSpec, speed: float, *,
                     coherence: str = "isotropic", c_s=None, fs: float | None = None,
                     points_per_decade: int = POINTS_PER_DECADE) -> dict[str, float]:
    """Expected RMS metrics per location on an ISO 8608 road (the result columns of issue 13).

    Damper laws with breakpoints are linearised (:func:`linearise`, approximate)
    unless ``c_s`` is given.

    Parameters
    ----------
    model : LumpedModel
        The model.
    road : RoadSpec
        The road of every track (ISO 8608 PSD, its band at this speed).
    speed : float
        Forward speed, m/s.
    coherence : str
        Cross-track coherence, one of :data:`COHERENCES` (the road's waviness
        for ``"isotropic"``).
    c_s : float or array_like, optional
        Suspension damping coefficients, N*s/m.
    fs : float, optional
        Sampling rate of the digital Wk weighting; ``None``: analog Wk.
    points_per_decade : int
        Quadrature density.

    Returns
    -------
    dict of str to float
        ``dva_<seat>_m_s2`` (Wk-weighted seat RMS, ISO 2631-1), ``bva_<seat>_m_s2``
        (body under the seat), ``sdd_<station>_m`` (RMS about zero: with the static
        offset of an asymmetric law, as eq. (9) of the seed paper), ``tdl_<station>``;
        and the seed's columns for the first seat, ``dva``, ``bva``, ``driver_rms``
        (unweighted).
    """
    exc = road_excitation(road, speed, points_per_decade=points_per_decade)
    offset = np.zeros(model.n_inputs)
    if c_s is None:
        lin = linearise(model, exc, speed, coherence=coherence, waviness=road.waviness)
        c_s, offset = lin.c_eq, lin.sdd_mean
    var = response_variances(model, exc, speed, coherence=coherence, waviness=road.waviness,
                             c_s=c_s, fs=fs)
    out = {}
    for s in model.seats:
        out[f"dva_{s.name}_m_s2"] = math.sqrt(var[f"aw_{s.name}"])
        out[f"bva_{s.name}_m_s2"] = math.sqrt(var[f"bva_{s.name}"])
    for i, st in enumerate(model.stations):
        out[f"sdd_{st.name}_m"] = math.sqrt(var[f"sdd_{st.name}"] + offset[i] ** 2)
        out[f"tdl_{st.name}"] = math.sqrt(var[f"tdl_{st.name}"])
    if model.seats:
        first = model.seats[0].name
        out["dva"] = out[f"dva_{first}_m_s2"]
        out["bva"] = out[f"bva_{first}_m_s2"]
        out["driver_rms"] = math.sqrt(var[f"a_{first}"])
    return out


def case_metrics(cases, *, points_per_decade: int = POINTS_PER_DECADE):
    """Spectral metrics of model cases (``run.method = "spectral"``): seed columns and per location.

    The counterpart of :func:`ridelab.spectral.spectral_metrics` for the cases of a
    model study (:attr:`ridelab.cases.Case.model`): each case's model with its
    damper law per axle, the wheel inputs' cross-spectral density (wheelbase
    delay, the case's cross-track coherence ``tracks``), the road's band at the
    case's speed, analog Wk.  Exact for linear dampers; damper laws with
    breakpoints are linearised at every station at once (:func:`linearise`,
    approximate).

    Parameters
    ----------
    cases : sequence of ridelab.cases.Case
        Cases of one model layout on synthetic roads.
    points_per_decade : int
        Quadrature density.

    Returns
    -------
    metrics : ndarray, shape (len(cases), len(ridelab.metrics.METRICS))
        The seed's columns (see :mod:`ridelab.located`); ``crest_factor`` and the
        peaks NaN (no spectral expectation), ``vdv`` ``(3 E[a_w^2]^2 T)^(1/4)``
        for Gaussian responses, ``sdd_offset`` the static offset of the front
        station's linearised law.
    located : ridelab.located.Located
        DVA and BVA per seat, SDD and TDL per station.
    """
    from .located import Located
    from .metrics import LOCATED, METRICS
    from .spectral import _check_road

    cases = list(cases)
    models = [c.lumped() for c in cases]
    loc = Located.empty(models[0], len(cases))
    out = np.full((len(cases), len(METRICS)), np.nan)
    col = {k: i for i, k in enumerate(METRICS)}
    cache: dict = {}
    for i, (c, model) in enumerate(zip(cases, models)):
        _check_road(c.road)
        key = (c.road, c.speed)
        if key not in cache:
            cache[key] = road_excitation(c.road, c.speed, points_per_decade=points_per_decade)
        exc = cache[key]
        lin = linearise(model, exc, c.speed, coherence=c.tracks, waviness=c.road.waviness)
        var = response_variances(model, exc, c.speed, coherence=c.tracks,
                                 waviness=c.road.waviness, c_s=lin.c_eq)
        for j, s in enumerate(model.seats):
            loc.seat[i, j, LOCATED["seat"].index("dva")] = math.sqrt(var[f"aw_{s.name}"])
            loc.seat[i, j, LOCATED["seat"].index("bva")] = math.sqrt(var[f"bva_{s.name}"])
        for j, st in enumerate(model.stations):
            loc.axle[i, j, LOCATED["axle"].index("sdd")] = math.sqrt(var[f"sdd_{st.name}"]
                                                                     + lin.sdd_mean[j] ** 2)
            loc.axle[i, j, LOCATED["axle"].index("tdl")] = math.sqrt(var[f"tdl_{st.name}"])
        if model.seats:
            first = model.seats[0].name
            aw2 = var[f"aw_{first}"]
            out[i, col["dva"]] = math.sqrt(aw2)
            out[i, col["bva"]] = math.sqrt(var[f"bva_{first}"])
            out[i, col["driver_rms"]] = math.sqrt(var[f"a_{first}"])
            if exc.duration is not None:      # E[a^4] = 3 sigma^4 for a Gaussian response
                out[i, col["vdv"]] = (3.0 * aw2 ** 2 * exc.duration) ** 0.25
        else:
            out[i, col["bva"]] = math.sqrt(var["a_z"])
        out[i, col["sdd"]] = loc.axle[i, 0, LOCATED["axle"].index("sdd")]
        out[i, col["tdl"]] = loc.axle[i, 0, LOCATED["axle"].index("tdl")]
        out[i, col["sdd_offset"]] = lin.sdd_mean[0]
    return out, loc


def seat_map(model: LumpedModel, excitation: Excitation, speed: float, xs, *, y: float = 0.0,
             seat=None, coherence: str = "isotropic", waviness: float = 2.0, c_s=None,
             fs: float | None = None) -> np.ndarray:
    """DVA of a virtual seat at each body position ``xs``: the comfort map along the body.

    The virtual seat has the parameters of ``seat`` (default the model's first) and
    sits at ``(x, y)``; its reaction on the body is neglected (a seat of 100 kg on a
    body of several tonnes), so its acceleration is the body point's times the seat
    transmissibility ``(k_d + i w c_d) / (k_d - w^2 m_d + i w c_d)``, Wk-weighted
    (ISO 2631-1), and its variance the sum over the inputs' cross-spectral density as
    in :func:`response_variances`.  The body motion is the model's, its real seats'
    reactions included: at a real seat's position, with its parameters, the map is
    that seat's DVA exactly.

    Parameters
    ----------
    model : LumpedModel
        The model.
    excitation : Excitation
        The one-track road.
    speed : float
        Forward speed, m/s.
    xs : array_like
        Positions ahead of the centre of gravity, m.
    y : float
        Lateral position, m (``"full"``).
    seat : ridelab.models.Seat, optional
        The seat's parameters (default: the model's first seat).
    coherence : str
        One of :data:`COHERENCES`.
    waviness : float
        PSD exponent for ``"isotropic"``.
    c_s : float or array_like, optional
        Suspension damping coefficients, N*s/m.
    fs : float, optional
        Sampling rate of the digital Wk weighting; ``None``: analog Wk.

    Returns
    -------
    ndarray, shape (len(xs),)
        Wk-weighted r.m.s. seat acceleration, m/s^2.
    """
    seat = seat if seat is not None else model.seats[0]
    f = np.asarray(excitation.f, dtype=float)
    w = 2 * np.pi * f
    H = transfer_matrix(model, f, c_s)
    R = input_csd(model, f, speed, coherence, waviness)
    T = (seat.k_d + 1j * w * seat.c_d) / (seat.k_d - w ** 2 * seat.m_d + 1j * w * seat.c_d)
    g0 = -(w ** 2) * T * wk_weighting(f, fs)
    out = []
    for x in np.atleast_1d(np.asarray(xs, dtype=float)):
        g = g0[:, None] * np.einsum("d,fdj->fj", model.body_row(x, y), H)
        out.append(math.sqrt(np.sum(excitation.q * np.real(
            np.einsum("fj,fjl,fl->f", g, R, np.conj(g))))))
    return np.asarray(out)
