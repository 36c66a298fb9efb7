"""Time-domain simulation: from cases to metrics, through the compiled RK4 kernel.

A :class:`Case` is one simulation: vehicle, damper, road, seed and speed.
:func:`simulate` groups cases that share a time grid (same speed, road and
step) into batches, synthesises each road once, sets the initial state, runs
the kernel of :mod:`ridelab.kernel` on the batches in parallel threads (the
kernel releases the GIL) and returns the metrics of eq. (6)-(9).

Step selection (the seed paper's Myrungekutta.m is a fixed-step RK4)
---------------------------------------------------------------------
``h`` is the largest step that puts ``points_per_cycle`` (20) steps in one
period of the highest road frequency at that speed and of the highest natural
frequency, with a sampling rate of at least ``MIN_FS`` (1000 Hz, so that the
bilinear-transform Wk filter matches its analog curve to the ISO 8041 tolerance
up to 100 Hz), then shortened so that the road's repetition period is a whole
number of half steps: the road then comes from one FFT (see :mod:`ridelab.road`).

Initial state
-------------
For a synthetic road the simulation starts in the steady state of the linear
model (the damper replaced by its equivalent ``c_s0``) driven by the road's
sine waves, and the Wk filter in its matching steady state.  A linear model
then has no start-up transient at all; a nonlinear one only the difference
between its own and the linearised steady state, which ``run_in`` seconds of
discarded simulation let decay.
"""

from __future__ import annotations

import functools
import math
import os
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext
from dataclasses import dataclass

import numpy as np

from . import iso2631, semiactive
from .cases import Case  # noqa: F401  (re-exported: Case lives on the input side)
from .damper import PiecewiseLinearDamper
from .metrics import METRICS as _METRIC_KEYS
from .events import EventRoad, step_for
from .road import RoadSpec, Waves, fft_length
from .vehicle import G, Vehicle

#: Steps per period of the highest frequency to resolve.  RK4's relative amplitude
#: error is (w h)^4 / 120 (8e-5 at 20 steps per cycle); the r.m.s. responses, dominated
#: by the modes far below the road's top frequency, agree with the exact steady state to
#: about 1e-9 (tests/test_engine.py).
POINTS_PER_CYCLE = 20
#: Lowest sampling rate for the Wk filter, Hz.
MIN_FS = 1000.0

#: The engine's output columns, in order (defined with units and labels in ridelab.metrics).
METRICS = _METRIC_KEYS


class SimulationDiverged(RuntimeError):
    """Raised when a simulation's state grows without bound (step too large)."""


@dataclass(frozen=True)
class Grid:
    """The time grid of a batch: step ``h`` (s), run-in and recorded step counts.

    Parameters
    ----------
    h : float
        Fixed RK4 step, s.
    n_run_in : int
        Steps simulated before recording (the run-in).
    n_rec : int
        Steps recorded (the metrics are taken over these).
    x_start : float
        Distance travelled at ``t = 0`` of the run, m (negative: the run-in
        starts before the road's origin).
    fft : bool
        True when the road's repetition period is a whole number of half steps,
        so that its samples come from one FFT (see :mod:`ridelab.road`).
    """

    h: float
    n_run_in: int
    n_rec: int
    x_start: float  # distance at t = 0 of the run, m (negative: run-in before the road's origin)
    fft: bool

    @property
    def n_steps(self) -> int:
        return self.n_run_in + self.n_rec


def auto_run_in(case: Case) -> float:
    """Default run-in, s: 0 for a linear damper on a synthetic road (exact steady start; a
    semi-active one with ``c_min = c_max`` is one), else three time constants of the slowest mode of the linearised model.

    Parameters
    ----------
    case : Case
        The simulation; its vehicle and the damper's equivalent coefficient
        ``c_s0`` (N*s/m) give the linearised model.

    Returns
    -------
    float
        Run-in time, s.
    """
    if case.model is not None or case.nonlinear is not None:   # cases.is_multibody
        from .multi_engine import auto_run_in as multi_run_in

        return multi_run_in(case)
    road = _base(case.road)
    # the exact steady start holds on the waves themselves: not under the tandem cam
    enveloped = isinstance(case.road, EventRoad) and case.road.cam is not None
    if isinstance(road, RoadSpec) and not enveloped and (
            case.damper.kind == "linear" or getattr(case.damper, "is_linear", False)):
        return 0.0
    if isinstance(road, EventRoad):
        return 0.0          # a crossing starts at rest in static equilibrium (ridelab.events)
    return _settle_time(case.vehicle, case.damper.c_equivalent)


@functools.lru_cache(maxsize=65536)
def _settle_time(vehicle: Vehicle, c_s: float) -> float:
    """Three time constants of the slowest mode of the linearised model, s (cached:
    large design studies ask for it once per case)."""
    fn, zeta = vehicle.damped_modes(c_s)
    sigma = float(np.min(2 * np.pi * fn * zeta))
    return 3.0 / sigma


@functools.lru_cache(maxsize=65536)
def _top_mode(vehicle: Vehicle) -> float:
    """Highest undamped natural frequency, Hz (cached: a design study asks once per case)."""
    return float(np.max(vehicle.modes()[0]))


def time_grid(case: Case, waves: Waves | None) -> Grid:
    """The RK4 step and step counts for a case (see the module notes).

    Parameters
    ----------
    case : Case
        The simulation (its speed, road, vehicle, step and run-in).
    waves : Waves or None
        The synthetic road's sine waves, whose repetition period (m) the step is
        fitted to for an FFT road; None for a measured road, or to size the grid
        without fitting it (an explicit ``case.step`` is then used as is).

    Returns
    -------
    Grid
        Step ``h`` (s), run-in and recorded step counts and start distance.
    """
    if case.model is not None or case.nonlinear is not None:   # cases.is_multibody
        from .multi_engine import time_grid as multi_grid

        return multi_grid(case, waves)
    v = case.speed
    run_in = auto_run_in(case) if case.run_in is None else case.run_in
    road = _base(case.road)
    if isinstance(road, RoadSpec):
        T = road.length / v
        f_road = road.temporal_band(v)[1]
        if road is not case.road:     # events on the random road: resolve them too
            f_road = max(f_road, 1.0 / (POINTS_PER_CYCLE * step_for(case.road, v)))
    elif isinstance(case.road, EventRoad):
        # the step resolves the shortest event feature as well as the modes (ridelab.events)
        f_road = 1.0 / (POINTS_PER_CYCLE * step_for(case.road, v))
    else:
        f_road = 0.5 * v / float(np.min(np.diff(case.road.distance)))  # Nyquist of the samples
    if case.step is not None:
        h = float(case.step)
        fft = False
        if waves is not None:
            K = waves.period / (v * h / 2)
            fft = abs(K - round(K)) <= 1e-9 * K
    else:
        f_nat = _top_mode(case.vehicle)
        h_max = min(1.0 / (POINTS_PER_CYCLE * max(f_road, f_nat)), 1.0 / MIN_FS)
        fft = waves is not None
        if fft:
            _, dx = fft_length(waves.period, v * h_max / 2)
            h = 2 * dx / v
        else:
            h = h_max
    n_run_in = int(math.ceil(run_in / h - 1e-9))
    if isinstance(road, RoadSpec):
        n_rec = int(math.ceil(T / h - 1e-9))
        x_start = -n_run_in * h * v
    elif isinstance(case.road, EventRoad):
        n_rec = int(math.ceil(case.road.duration(v) / h - 1e-9)) - n_run_in
        x_start = 0.0
    else:
        # a measured profile ends: the last stage (at (n_run_in + n_rec) h) must stay on it
        n_rec = int(math.floor(case.road.length / (v * h) + 1e-9)) - n_run_in
        if n_rec < 1:
            raise ValueError(f"road profile: {case.road.length:g} m is too short for the run-in "
                             f"({run_in:g} s = {run_in * v:g} m at {v * 3.6:g} km/h)")
        x_start = 0.0
    return Grid(h, n_run_in, n_rec, x_start, fft)


def _base(road):
    """The random road under an event road's events (the road itself otherwise: also an event
    road on a measured profile, which EventRoad.input samples with its events)."""
    if isinstance(road, EventRoad) and isinstance(road.base, RoadSpec):
        return road.base
    return road


def _group_key(c: Case):
    # Lanes of different run-ins share a batch (and its road): a road sample's value
    # depends on its absolute grid index only (road.Waves.sample_into), so a lane's
    # result is bit-identical whatever other lanes share its batch.  On a measured profile the
    # run must end on the profile, so the recorded steps depend on the run-in: one batch each.
    key = (c.speed, c.road, c.step, c.vehicle)
    if isinstance(_base(c.road), RoadSpec):
        return key
    return key + (auto_run_in(c) if c.run_in is None else c.run_in,)


#: Most cases in one batch: a larger batch is cut (consecutive pieces), so that the
#: threads of :func:`simulate` share a big design study; 256 is 8 chunks of the SIMD
#: kernel (:mod:`ridelab.lanes`).  A lane's result does not depend on its batch.
MAX_BATCH = 256


def plan(cases: list[Case]) -> list[list[int]]:
    """Group case indices into batches that share a speed, road and step.

    A batch is the cases of one speed, road, step and vehicle; and where at least
    :data:`ridelab.lanes.MIN_LANES` cases of one speed, road, step and seed but of
    several vehicles have the same time grid (step and recorded step count: a design
    grid over vehicle parameters, an optimiser's population), those cases form one batch
    of their own, whose lanes run on one road in SIMD (:mod:`ridelab.lanes`).  Batches of
    more than :data:`MAX_BATCH` cases are cut.  Small studies (the seed study: 2 cases per
    speed) keep one batch per speed and vehicle.

    Parameters
    ----------
    cases : list of Case
        The simulations.

    Returns
    -------
    list of list of int
        Indices into ``cases``, one list per batch, in order of first appearance.
    """
    from .lanes import MIN_LANES  # numpy only

    groups: dict = {}
    roads: dict = {}
    for i, c in enumerate(cases):
        groups.setdefault(_group_key(c), []).append(i)
        roads.setdefault((c.speed, c.road, c.step, c.seed), []).append(i)
    batches = list(groups.values())
    merged: list[list[int]] = []
    for (v, rd, _, seed), idx in roads.items():
        if len(idx) < MIN_LANES or len({cases[i].vehicle for i in idx}) < 2:
            continue
        waves = _base(rd).waves(seed, v) if isinstance(_base(rd), RoadSpec) else None
        by_grid: dict = {}
        for i in idx:
            g = time_grid(cases[i], waves)
            by_grid.setdefault((g.h, g.n_rec, g.fft), []).append(i)
        merged += [sub for sub in by_grid.values() if len(sub) >= MIN_LANES]
    if merged:
        taken = {i for sub in merged for i in sub}
        batches = [b for b in ([i for i in b if i not in taken] for b in batches) if b] + merged
        batches.sort(key=lambda b: b[0])
    return [b[k:k + MAX_BATCH] for b in batches for k in range(0, len(b), MAX_BATCH)]


def _steady_state(vehicle: Vehicle, c_s: float, waves: Waves, speed: float, x0: float,
                  sos: np.ndarray, h: float):
    """Steady state of the linear model and of the weighting filter at distance ``x0``."""
    w = 2 * np.pi * waves.n * speed                       # rad/s
    Y = waves.amplitude * np.exp(1j * (2 * np.pi * waves.n * x0 + waves.phase))  # y = Im(Y e^{iwt})
    M, C, K = vehicle.matrices(c_s)
    Z = -(w[:, None, None] ** 2) * M + 1j * w[:, None, None] * C + K
    F = np.zeros((w.size, 3), dtype=complex)
    F[:, 0] = vehicle.k_t + 1j * w * vehicle.c_t
    X = np.linalg.solve(Z, F[..., None])[..., 0] * Y[:, None]   # complex amplitudes of x
    u = np.concatenate([np.imag(X).sum(0), np.imag(1j * w[:, None] * X).sum(0)])
    # filter: DF2T states of each section for the sampled sine input a_d
    zs = np.zeros((sos.shape[0], 2))
    xin = -(w ** 2) * X[:, 2]
    e = np.exp(-1j * w * h)     # z^-1 on the unit circle
    for m, (b0, b1, b2, _, a1, a2) in enumerate(sos):
        Hm = (b0 + b1 * e + b2 * e * e) / (1 + a1 * e + a2 * e * e)
        zs[m, 0] = np.imag((Hm - b0) * xin).sum()
        zs[m, 1] = np.imag((b2 - a2 * Hm) * xin * e).sum()
        xin = Hm * xin
    return u, zs


def _steady_states(vehicles: list[Vehicle], c_s: np.ndarray, waves: Waves, speed: float,
                   x0: np.ndarray, sos: np.ndarray, h: float):
    """:func:`_steady_state` of many lanes at once, element for element the same arithmetic
    (bit-identical results, ``tests/test_kernel_lanes.py``): shapes (L, 6) and (L, S, 2)."""
    L = len(vehicles)
    w = 2 * np.pi * waves.n * speed                       # rad/s
    Y = waves.amplitude * np.exp(1j * (2 * np.pi * waves.n * x0[:, None] + waves.phase))
    mats = [v.matrices(c) for v, c in zip(vehicles, c_s)]
    M = np.stack([m[0] for m in mats])[:, None]
    C = np.stack([m[1] for m in mats])[:, None]
    K = np.stack([m[2] for m in mats])[:, None]
    w4 = w[None, :, None, None]
    Z = -(w4 ** 2) * M + 1j * w4 * C + K
    F = np.zeros((L, w.size, 3), dtype=complex)
    k_t = np.array([v.k_t for v in vehicles])[:, None]
    c_t = np.array([v.c_t for v in vehicles])[:, None]
    F[:, :, 0] = k_t + 1j * w * c_t
    X = np.linalg.solve(Z, F[..., None])[..., 0] * Y[:, :, None]
    u = np.concatenate([np.imag(X).sum(1), np.imag(1j * w[None, :, None] * X).sum(1)], axis=1)
    zs = np.zeros((L, sos.shape[0], 2))
    xin = -(w ** 2) * X[:, :, 2]
    e = np.exp(-1j * w * h)
    for m, (b0, b1, b2, _, a1, a2) in enumerate(sos):
        Hm = (b0 + b1 * e + b2 * e * e) / (1 + a1 * e + a2 * e * e)
        zs[:, m, 0] = np.imag((Hm - b0) * xin).sum(1)
        zs[:, m, 1] = np.imag((b2 - a2 * Hm) * xin * e).sum(1)
        xin = Hm * xin
    return u, zs


def _damper_arrays(dampers: list[PiecewiseLinearDamper]):
    R = max(1, max(len(d.breakpoints) for d in dampers))
    W = len(dampers)
    s0 = np.empty(W)
    off = np.empty(W)
    rb = np.zeros((W, R))
    rd = np.zeros((W, R))
    for l, d in enumerate(dampers):
        a, b, dd, o = d.ramps()
        s0[l], off[l] = a, o
        rb[l, :b.size] = b
        rd[l, :b.size] = dd
    return s0, off, rb, rd


def _vehicle_array(vehicles: list[Vehicle]) -> np.ndarray:
    from . import kernel  # imported here: importing numba costs 0.3 s

    p = np.empty((len(vehicles), kernel.N_PARAMS))
    for l, v in enumerate(vehicles):
        p[l] = (v.m_u, v.m_s, v.m_d, v.k_t, v.c_t, v.k_s, v.k_d, v.c_d, v.total_mass * G)
    return p


def run_batch(cases: list[Case], history_every: int = 0):
    """Run one batch of cases sharing a speed, road and time step.

    Lanes with a semi-active damper (:mod:`ridelab.semiactive`) run in their own compiled
    RK4, the others in :func:`ridelab.kernel.integrate` (:func:`ridelab.semiactive.integrate`).
    Cases with a model or nonlinear options (:func:`ridelab.cases.is_multibody`) run in
    :func:`ridelab.multi_engine.run_batch` (the seed columns; their history has the
    columns of :func:`ridelab.multibody.hist_columns`).

    Parameters
    ----------
    cases : list of Case
        Cases with the same speed, road and step ``h`` and recorded step count
        (the same vehicle, or a batch of :func:`plan`); damper, vehicle, seed and
        run-in may differ.
    history_every : int
        0 for metrics only; else store the time history every this many steps.

    Returns
    -------
    metrics : ndarray, shape (len(cases), len(METRICS))
    grids : list of Grid
        The time grid of each case.
    history : ndarray or None
        Shape ``(W, n, N_HIST)``, from the first recorded step; see
        :data:`ridelab.kernel.N_HIST`.
    """
    from . import kernel  # imported here: importing numba costs 0.3 s
    from .cases import is_multibody

    if is_multibody(cases[0]):      # ridelab.multi_engine (its history has its own columns)
        from .multi_engine import run_batch as multi_batch

        m, _, grids, out = multi_batch(cases, history_every)
        return m, grids, out.hist
    c0 = cases[0]
    v = c0.speed
    base = _base(c0.road)
    synthetic = isinstance(base, RoadSpec)
    seeds = list(dict.fromkeys(c.seed for c in cases))
    waves = {s: base.waves(s, v) for s in seeds} if synthetic else {}
    grids = [time_grid(c, waves.get(c.seed)) for c in cases]
    h, n_rec = grids[0].h, grids[0].n_rec
    if any(g.h != h or g.n_rec != n_rec for g in grids):
        raise ValueError("run_batch: the cases of a batch must share the time step and the recorded "
                         "step count (see engine.plan)")
    n_ri = np.array([g.n_run_in for g in grids], dtype=np.int64)
    R = int(n_ri.max())
    x_start = -R * h * v if synthetic else 0.0
    count = 2 * (R + n_rec) + 1
    dx = v * h / 2
    W = len(cases)
    ys = np.empty((len(seeds), count))
    yds = np.empty((len(seeds), count))
    for i, s in enumerate(seeds):
        if isinstance(c0.road, EventRoad):  # events, on a random road or none, through the contact
            ys[i], yds[i] = c0.road.input(x_start, dx, count, v, waves.get(s))
        elif synthetic:
            waves[s].sample_into(x_start, dx, v, ys[i], yds[i])
        else:
            yy, dydx = c0.road.sample(0.0, dx, count)
            ys[i], yds[i] = yy, dydx * v
    road_of = np.array([seeds.index(c.seed) for c in cases], dtype=np.int64)
    offset = 2 * (R - n_ri)
    sos = iso2631.digital_sos("Wk", 1.0 / h)
    u = np.zeros((W, 6))
    z = np.zeros((W, sos.shape[0], 2))
    if synthetic:
        # one steady state per seed, vehicle, damper coefficient and start, all of a seed at once
        keys = [(c.seed, c.vehicle, c.damper.c_equivalent, grids[l].x_start) for l, c in enumerate(cases)]
        steady = {}
        for s in seeds:
            todo = list(dict.fromkeys(k for k in keys if k[0] == s))
            us, zs = _steady_states([k[1] for k in todo], np.array([k[2] for k in todo]), waves[s], v,
                                    np.array([k[3] for k in todo]), sos, h)
            steady.update({k: (us[i], zs[i]) for i, k in enumerate(todo)})
        for l in range(W):
            u[l], z[l] = steady[keys[l]]
    else:
        for l in range(W):
            u[l, 0:3] = ys[road_of[l], offset[l]]
    p = _vehicle_array([c.vehicle for c in cases])
    s0, off, rb, rd = _damper_arrays([c.damper for c in cases])
    acc = np.zeros((W, kernel.N_ACC))
    if history_every:
        hist = np.full((W, n_rec // history_every + 1, kernel.N_HIST), np.nan)
    else:
        hist = np.zeros((W, 0, kernel.N_HIST))
    n_steps = n_ri + n_rec
    semiactive.integrate([c.damper for c in cases], h, n_ri, n_steps, offset, road_of, ys, yds, p,
                         s0, off, rb, rd, sos, u, z, acc, hist, max(1, history_every))
    if np.any(acc[:, kernel.A_FAIL] != 0):
        bad = cases[int(np.argmax(acc[:, kernel.A_FAIL] != 0))]
        raise SimulationDiverged(
            f"simulation diverged ({bad.damper.name} at {bad.speed * 3.6:g} km/h, step "
            f"{h:.3g} s): set a smaller solver.step_s in the study, e.g. {h / 4:.3g}")
    return _metrics(acc, h), grids, (hist if history_every else None)


def _metrics(acc: np.ndarray, h: float) -> np.ndarray:
    from . import kernel  # imported here: importing numba costs 0.3 s

    nrec = acc[:, kernel.A_STEPS]
    with np.errstate(invalid="ignore", divide="ignore"):
        dva = np.sqrt(acc[:, kernel.A_AW2] / nrec)
        out = np.stack([
            dva,                                            # eq. (6), Wk-weighted
            np.sqrt(acc[:, kernel.A_AS2] / nrec),              # eq. (7)
            np.sqrt(acc[:, kernel.A_SDD2] / nrec),             # eq. (9)
            np.sqrt(acc[:, kernel.A_TDL2] / nrec),             # eq. (8)
            np.sqrt(acc[:, kernel.A_AD2] / nrec),              # eq. (6) unweighted
            (acc[:, kernel.A_AW4] * h) ** 0.25,           # VDV, ISO 2631-1 eq. (8)
            acc[:, kernel.A_AWMAX] / dva,                      # crest factor, ISO 2631-1 6.2.1
            acc[:, kernel.A_SDDMAX],
            acc[:, kernel.A_TDLMAX],
            acc[:, kernel.A_SDDMEAN] / nrec,
        ], axis=1)
    return out


def simulate(cases: list[Case], workers: int | None = None, progress=None) -> np.ndarray:
    """Metrics of every case, shape ``(len(cases), len(METRICS))``, in case order.

    Parameters
    ----------
    cases : list of Case
        The simulations.
    workers : int, optional
        Threads (default: the CPU count).  Results do not depend on it.
    progress : callable, optional
        Called with the number of cases finished after each batch.
    """
    from .cases import is_multibody

    multi = [i for i, c in enumerate(cases) if is_multibody(c)]
    if multi:      # the vertical models and nonlinear options (ridelab.multi_engine)
        from .multi_engine import simulate_located

        out = np.empty((len(cases), len(METRICS)))
        seed = [i for i in range(len(cases)) if i not in set(multi)]
        if seed:
            out[seed] = simulate([cases[i] for i in seed], workers, progress)
        for idx in _layouts(cases, multi):
            out[idx] = simulate_located([cases[i] for i in idx], workers, progress)[0]
        return out
    batches = plan(cases)
    out = np.empty((len(cases), len(METRICS)))
    workers = workers or os.cpu_count() or 1
    # longest batches first keeps both cores busy to the end
    batches.sort(key=lambda b: -_cost(cases[b[0]]) * len(b))

    def work(idx):
        m, _, _ = run_batch([cases[i] for i in idx])
        return idx, m

    with ThreadPoolExecutor(workers) if workers > 1 and len(batches) > 1 else nullcontext() as ex:
        for idx, m in (ex.map if ex is not None else map)(work, batches):
            out[idx] = m
            if progress:
                progress(len(idx))
    return out


def _layouts(cases, idx) -> list[list[int]]:
    """``idx`` grouped by model layout (kind, stations, seats): one multibody topology each."""
    groups: dict = {}
    for i in idx:
        m = cases[i].spec
        groups.setdefault((m.model, len(m.seats)), []).append(i)
    return list(groups.values())


def _cost(c: Case) -> float:
    if isinstance(c.road, RoadSpec):
        return c.road.length * c.road.temporal_band(c.speed)[1] / c.speed + 1.0
    return 1.0
