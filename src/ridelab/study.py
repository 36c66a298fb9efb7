"""Study files (TOML): parse, validate, expand into simulation cases.

A study file is the whole input of a run (the seed paper's INPUT.m): vehicle,
dampers, road, speeds, seeds and solver settings.  Every value is checked here,
before anything is computed; a problem raises :class:`StudyError` (a
``ValueError``) with one line naming the field and what is allowed.  Units are
in the key names; speeds in km/h are converted to m/s on entry.
"""

from __future__ import annotations

import copy
import math
import pathlib
import tomllib
from dataclasses import dataclass, field
from importlib import resources

import numpy as np

from . import damper as damper_mod
from .engine import Case
from .road import MeasuredRoad, RoadSpec, read_profile
from .vehicle import PRESETS, Vehicle


class StudyError(ValueError):
    """An invalid study file or value; the message is one line for the user."""


SEED_STUDY = "seed_study.toml"

_TOP = {"name", "description", "vehicle", "damper", "road", "speeds", "run", "solver",
        "grid", "case", "pareto"}  # the last three: ridelab.grid
_VEHICLE = {"preset", "m_u", "m_s", "m_d", "k_t", "c_t", "k_s", "k_d", "c_d"}
_DAMPER = {
    "linear": {"name", "type", "c_s0"},
    "two-stage": {"name", "type", "c_s0", "beta", "alpha_c", "alpha_r", "gamma_c", "gamma_r"},
    "table": {"name", "type", "file"},
}
#: Largest ``road.n_waves``: the road repeats every ``1/dn = N / (band width)`` m and its FFT grid
#: holds one period, so memory grows with N (at the seed's band and 120 km/h, N = 65536 means
#: an FFT of about 2.6 M points, 40 MB per array; ten times more would need gigabytes).
MAX_WAVES = 65536
_ROAD = {"class", "gd_n0_m3", "n0_cycles_m", "waviness", "band", "band_kind", "n_waves",
         "length_m", "spacing", "profile"}
_SPEEDS = {"start_kmh", "stop_kmh", "step_kmh", "list_kmh"}
_RUN = {"seeds", "method"}
_SOLVER = {"step_s", "run_in_s"}


@dataclass(frozen=True)
class Study:
    """A validated study.

    Attributes
    ----------
    name : str
        Label of the study.
    vehicle : Vehicle
        The 3-DOF model.
    dampers : tuple of PiecewiseLinearDamper
        Dampers compared; the first is the reference.
    road : RoadSpec or MeasuredRoad
        Road.
    speeds : ndarray
        Speeds, m/s.
    seeds : tuple of int
        Road seeds.
    method : str
        ``"time"`` or ``"spectral"``.
    step : float or None
        RK4 step, s (None: automatic).
    run_in : float or None
        Discarded start, s (None: automatic).
    source : dict
        The resolved study as a TOML-ready dict (written beside the results).
    description : str, default ""
        Free text describing the study.
    base_dir : pathlib.Path or None
        Folder of the study file, against which relative damper-curve and road
        profile paths were resolved (None: the seed study, or a study parsed
        without a folder; relative paths are then taken as they are).
    variants : tuple of ridelab.grid.Variant
        Named cases of a grid study; empty for a plain study.
    pareto : dict
        Pareto settings of a grid study (``speeds_kmh``, ``objectives``,
        ``aggregate``, see :mod:`ridelab.pareto`); empty: the defaults.
    """

    name: str
    vehicle: Vehicle
    dampers: tuple
    road: RoadSpec | MeasuredRoad
    speeds: np.ndarray
    seeds: tuple
    method: str = "time"
    step: float | None = None
    run_in: float | None = None
    description: str = ""
    source: dict = field(default_factory=dict, compare=False, repr=False)
    base_dir: pathlib.Path | None = field(default=None, compare=False, repr=False)
    #: Named cases of a grid study (ridelab.grid.Variant); empty for a plain study.
    variants: tuple = field(default=(), compare=False, repr=False)
    #: Pareto settings of a grid study (ridelab.grid); empty: the defaults.
    pareto: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def speeds_kmh(self) -> np.ndarray:
        """Speeds in km/h."""
        return self.speeds * 3.6

    def cases(self) -> list[Case]:
        """Expand into simulations: (case x) damper x speed x seed, in that nesting order."""
        if self.variants:
            from .grid import variant_cases

            return variant_cases(self)
        return [
            Case(self.vehicle, d, self.road, float(v), int(s), self.step, self.run_in,
                 {"damper": d.name, "speed_kmh": float(round(v * 3.6, 9)), "seed": int(s)})
            for d in self.dampers for v in self.speeds for s in self.seeds
        ]

    def replace(self, **changes) -> "Study":
        """A copy with some attributes changed, its ``source`` record resolved anew.

        Parameters
        ----------
        **changes
            New values of the fields above, in their units: ``speeds`` in m/s
            (``np.array([30, 50]) / 3.6`` for 30 and 50 km/h), checked as the
            study file's speeds are; the other values are taken as given.

        Returns
        -------
        Study

        Raises
        ------
        StudyError
            ``speeds`` empty, not positive and finite, or repeated.
        """
        import dataclasses

        if "speeds" in changes:
            given = changes["speeds"]
            v = np.asarray(given, dtype=float).ravel()
            if v.size == 0 or not np.all(np.isfinite(v) & (v > 0)) or np.unique(v).size != v.size:
                raise StudyError(f"speeds = {given!r}: must be distinct speeds > 0, in m/s "
                                 "(km/h / 3.6)")
            changes["speeds"] = v
        new = dataclasses.replace(self, **changes)
        if "source" in changes:
            return new
        return dataclasses.replace(new, source=resolved(new))


def seed_study_text() -> str:
    """The annotated seed study file, as shipped in ``ridelab/data``."""
    return resources.files("ridelab").joinpath("data", SEED_STUDY).read_text(encoding="utf-8")


def load_study(path=None) -> Study:
    """Read and validate a study file.

    Parameters
    ----------
    path : str or path-like, optional
        TOML study file; ``None`` loads the seed study.

    Raises
    ------
    StudyError
        On a missing or malformed file or any invalid value.
    """
    if path is None:
        return parse_study(tomllib.loads(seed_study_text()), None)
    from .tables import read_text

    p = pathlib.Path(path)
    try:
        text = read_text(p, "study file")
    except ValueError as e:
        raise StudyError(str(e)) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise StudyError(f"{p}: malformed TOML: {e}") from None
    return parse_study(data, p.parent.resolve())


def parse_study(data: dict, base_dir: pathlib.Path | None) -> Study:
    """Validate a study given as a dict (the parsed TOML); see :func:`load_study`.

    Parameters
    ----------
    data : dict
        The study file's tables (``name``, ``vehicle``, ``damper``, ``road``,
        ``speeds``, ``run``, ``solver``; with ``grid``, ``case`` or ``pareto``
        it is handed to :func:`ridelab.grid.parse_grid_study`).
    base_dir : pathlib.Path or None
        Folder that relative paths (damper curves, road profiles) are relative
        to; None: they are used as they are (relative to the working directory).

    Returns
    -------
    Study

    Raises
    ------
    StudyError
        An invalid key or value (one line).
    """
    data = copy.deepcopy(data)
    _keys(data, _TOP, "study")
    if {"grid", "case", "pareto"} & set(data):
        from .grid import parse_grid_study

        return parse_grid_study(data, base_dir)
    name = _str(data, "name", "study", "study")
    veh = _vehicle(_table(data, "vehicle"))
    dampers = _dampers(data.get("damper"), base_dir)
    road = _road(_table(data, "road"), base_dir)
    speeds = _speeds(_table(data, "speeds"))
    if isinstance(road, RoadSpec):
        # the record must hold the longest wave of eq. (5) once, at every speed
        longest = max(1.0 / road.spatial_band(float(v))[0] for v in speeds)
        if road.length < longest * (1 - 1e-12):
            raise StudyError(f"road.length_m = {road.length:g}: must be at least the longest "
                             f"wavelength of the road band, {longest:.4g} m (1 / its lowest "
                             "spatial frequency), so that the record holds every wave")
    run = _table(data, "run")
    _keys(run, _RUN, "run")
    seeds = run.get("seeds", [1])
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        seeds = [seeds]
    if (not isinstance(seeds, list) or not seeds
            or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds)):
        raise StudyError(f"run.seeds = {seeds!r}: must be a non-empty list of integers >= 0")
    if len(set(seeds)) != len(seeds):
        raise StudyError(f"run.seeds = {seeds!r}: seeds must be distinct")
    method = run.get("method", "time")
    if method not in ("time", "spectral"):
        raise StudyError(f"run.method = {method!r}: must be 'time' or 'spectral'")
    solver = _table(data, "solver")
    _keys(solver, _SOLVER, "solver")
    step = _auto_positive(solver, "step_s", "solver")
    run_in = _auto_nonneg(solver, "run_in_s", "solver")
    if isinstance(road, MeasuredRoad) and method == "spectral":
        raise StudyError("run.method = 'spectral' needs a random road (road.class), not road.profile")
    study = Study(name, veh, tuple(dampers), road, speeds, tuple(seeds), method, step, run_in,
                  str(data.get("description", "")), {}, base_dir)
    if isinstance(road, MeasuredRoad):
        _check_profile_length(study)
    return study.replace(source=resolved(study))


def _check_profile_length(study: Study) -> None:
    """A measured profile must be longer than the run-in at every speed (one line if not)."""
    from .engine import time_grid

    for c in study.cases():
        try:
            time_grid(c, None)
        except ValueError as e:
            raise StudyError(f"road.profile: {e}".replace("road.profile: road profile: ",
                                                         "road.profile: ")) from None


def resolved(study: Study) -> dict:
    """The study as a complete TOML-ready dict (every default written out).

    Parameters
    ----------
    study : Study
        A validated plain study.

    Returns
    -------
    dict
        Tables ``vehicle``, ``damper``, ``road``, ``speeds`` (``list_kmh``, km/h),
        ``run`` and ``solver`` (``step_s``, ``run_in_s`` in s or ``"auto"``).
    """
    out: dict = {"name": study.name, "description": study.description}
    out["vehicle"] = study.vehicle.as_dict()
    dl = []
    for d in study.dampers:
        entry = {"name": d.name, "type": d.kind}
        if d.kind == "table":
            entry["file"] = d.params.get("source", "")
        else:
            entry.update({k: v for k, v in d.params.items()})
        dl.append(entry)
    out["damper"] = dl
    r = study.road
    if isinstance(r, MeasuredRoad):
        out["road"] = {"profile": r.source}
    else:
        road = {"class": r.road_class, "n0_cycles_m": r.n0, "waviness": r.waviness,
                "band": list(r.band), "band_kind": r.band_kind, "n_waves": r.n_waves,
                "length_m": r.length, "spacing": r.spacing}
        if r.gd_n0 is not None:
            road["gd_n0_m3"] = r.gd_n0
        out["road"] = road
    out["speeds"] = {"list_kmh": [float(round(v, 9)) for v in study.speeds_kmh]}
    out["run"] = {"seeds": list(study.seeds), "method": study.method}
    out["solver"] = {"step_s": "auto" if study.step is None else study.step,
                     "run_in_s": "auto" if study.run_in is None else study.run_in}
    return out


# ----------------------------------------------------------------------------- helpers
def _keys(table: dict, allowed: set, where: str) -> None:
    for k in table:
        if k not in allowed:
            raise StudyError(f"{where}: unknown key {k!r} (allowed: {', '.join(sorted(allowed))})")


def _table(data: dict, key: str) -> dict:
    t = data.get(key, {})
    if not isinstance(t, dict):
        raise StudyError(f"[{key}] must be a table")
    return t


def _str(t: dict, key: str, default: str, where: str) -> str:
    v = t.get(key, default)
    if not isinstance(v, str) or not v.strip():
        raise StudyError(f"{where}.{key} = {v!r}: must be a non-empty string")
    return v


def _num(t: dict, key: str, where: str, default=None) -> float:
    v = t.get(key, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise StudyError(f"{where}.{key} = {v!r}: must be a finite number")
    return float(v)


def _positive(t: dict, key: str, where: str, default=None) -> float:
    v = _num(t, key, where, default)
    if v <= 0:
        raise StudyError(f"{where}.{key} = {v!r}: must be > 0")
    return v


def _auto_positive(t: dict, key: str, where: str):
    v = t.get(key, "auto")
    if v == "auto":
        return None
    return _positive(t, key, where)


def _auto_nonneg(t: dict, key: str, where: str):
    v = t.get(key, "auto")
    if v == "auto":
        return None
    v = _num(t, key, where)
    if v < 0:
        raise StudyError(f"{where}.{key} = {v!r}: must be >= 0 or \"auto\"")
    return v


def _vehicle(t: dict) -> Vehicle:
    _keys(t, _VEHICLE, "vehicle")
    preset = t.get("preset", "bus-table1")
    if preset not in PRESETS:
        raise StudyError(f"vehicle.preset = {preset!r}: must be one of {', '.join(PRESETS)}")
    base = PRESETS[preset].as_dict()
    for k in base:
        if k in t:
            base[k] = _num(t, k, "vehicle")
    try:
        return Vehicle(**base)
    except ValueError as e:
        raise StudyError(str(e)) from None


def _dampers(lst, base_dir) -> list:
    if lst is None:
        raise StudyError("study: no [[damper]] given (need at least one)")
    if not isinstance(lst, list) or not lst or not all(isinstance(d, dict) for d in lst):
        raise StudyError("damper: must be one or more [[damper]] tables")
    out = []
    names = set()
    for i, d in enumerate(lst):
        where = f"damper[{i}]"
        kind = d.get("type")
        if kind not in _DAMPER:
            raise StudyError(f"{where}.type = {kind!r}: must be one of {', '.join(_DAMPER)}")
        _keys(d, _DAMPER[kind], where)
        name = _str(d, "name", kind, where)
        where = f"damper {name!r}"
        if name in names:
            raise StudyError(f"{where}: damper names must be distinct")
        names.add(name)
        if kind == "linear":
            out.append(damper_mod.linear(_positive(d, "c_s0", where), name))
        elif kind == "two-stage":
            vals = {k: _num(d, k, where) for k in
                    ("c_s0", "beta", "alpha_c", "alpha_r", "gamma_c", "gamma_r")}
            for k in ("c_s0", "beta"):
                if vals[k] <= 0:
                    raise StudyError(f"{where}.{k} = {vals[k]!r}: must be > 0")
            if vals["alpha_c"] >= 0:
                raise StudyError(f"{where}.alpha_c = {vals['alpha_c']!r}: must be < 0 m/s (compression)")
            if vals["alpha_r"] <= 0:
                raise StudyError(f"{where}.alpha_r = {vals['alpha_r']!r}: must be > 0 m/s (rebound)")
            for k in ("gamma_c", "gamma_r"):
                if vals[k] <= 0:
                    raise StudyError(f"{where}.{k} = {vals[k]!r}: must be > 0 "
                                     "(a negative or zero high-speed slope is not a damper)")
            out.append(damper_mod.two_stage(name=name, **vals))
        else:
            f = _str(d, "file", "", where)
            path = _resolve(f, base_dir)
            try:
                out.append(damper_mod.read_curve(path, name))
            except ValueError as e:
                raise StudyError(f"{where}.file: {str(e).removeprefix(f'damper {name}: ')}") from None
    return out


def _resolve(f: str, base_dir) -> pathlib.Path:
    p = pathlib.Path(f)
    if not p.is_absolute() and base_dir is not None:
        p = base_dir / p
    return p


def _road(t: dict, base_dir) -> RoadSpec | MeasuredRoad:
    _keys(t, _ROAD, "road")
    if "profile" in t:
        extra = set(t) - {"profile"}
        if extra:
            raise StudyError(f"road: {', '.join(sorted(extra))} cannot be combined with "
                             "road.profile (a measured profile has its own length and spectrum: "
                             "keep only profile in [road])")
        f = _str(t, "profile", "", "road")
        try:
            r = read_profile(_resolve(f, base_dir))
        except ValueError as e:
            raise StudyError(f"road.profile: {e}") from None
        return r
    cls = t.get("class", "C")
    if not isinstance(cls, str) or cls.upper() not in "ABCDEFGH" or len(cls) != 1:
        raise StudyError(f"road.class = {cls!r}: must be one of A, B, C, D, E, F, G, H")
    band = t.get("band", [0.011, 2.83])
    if (not isinstance(band, list) or len(band) != 2
            or not all(isinstance(b, (int, float)) and not isinstance(b, bool) for b in band)):
        raise StudyError(f"road.band = {band!r}: must be [lower, upper], two numbers")
    if not (0 < band[0] < band[1] and math.isfinite(band[1])):
        raise StudyError(f"road.band = {band!r}: must satisfy 0 < lower < upper")
    n_waves = t.get("n_waves", 512)
    if isinstance(n_waves, bool) or not isinstance(n_waves, int) or not 1 <= n_waves <= MAX_WAVES:
        raise StudyError(f"road.n_waves = {n_waves!r}: must be an integer from 1 to {MAX_WAVES} "
                         "(one road period, and its FFT, grows with it)")
    kind = t.get("band_kind", "spatial")
    if kind not in ("spatial", "temporal"):
        raise StudyError(f"road.band_kind = {kind!r}: must be 'spatial' or 'temporal'")
    spacing = t.get("spacing", "equal")
    if spacing not in ("equal", "offset"):
        raise StudyError(f"road.spacing = {spacing!r}: must be 'equal' or 'offset'")
    gd = _positive(t, "gd_n0_m3", "road") if "gd_n0_m3" in t else None
    try:
        return RoadSpec(
            road_class=cls.upper(), gd_n0=gd, n0=_positive(t, "n0_cycles_m", "road", 0.1),
            waviness=_num(t, "waviness", "road", 2.0), band=(float(band[0]), float(band[1])),
            band_kind=kind, n_waves=n_waves, length=_positive(t, "length_m", "road", 100.0),
            spacing=spacing)
    except ValueError as e:
        raise StudyError(str(e)) from None


def _speeds(t: dict) -> np.ndarray:
    _keys(t, _SPEEDS, "speeds")
    if "list_kmh" in t:
        if set(t) & {"start_kmh", "stop_kmh", "step_kmh"}:
            raise StudyError("speeds: give either list_kmh or start_kmh/stop_kmh/step_kmh, not both")
        lst = t["list_kmh"]
        if (not isinstance(lst, list) or not lst
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in lst)):
            raise StudyError(f"speeds.list_kmh = {lst!r}: must be a non-empty list of numbers")
        kmh = np.array(lst, dtype=float)
        if np.any(~np.isfinite(kmh)) or np.any(kmh <= 0):
            raise StudyError(f"speeds.list_kmh = {lst!r}: every speed must be > 0 km/h")
        if np.unique(kmh).size != kmh.size:
            raise StudyError(f"speeds.list_kmh = {lst!r}: speeds must be distinct")
        return kmh / 3.6
    start = _positive(t, "start_kmh", "speeds", 5.0)
    stop = _positive(t, "stop_kmh", "speeds", 120.0)
    step = _positive(t, "step_kmh", "speeds", 5.0)
    if stop < start:
        raise StudyError(f"speeds.stop_kmh = {stop!r}: must be >= start_kmh ({start!r})")
    n = int(math.floor((stop - start) / step + 1e-9)) + 1
    return (start + step * np.arange(n)) / 3.6
