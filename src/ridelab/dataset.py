"""Results as an xarray Dataset, saved as netCDF (results.nc).

Dimensions ``case``, ``damper``, ``speed`` (km/h) and ``seed``; one variable
per metric of :data:`ridelab.engine.METRICS`, with ``units`` (UDUNITS) and
``long_name`` attributes; combinations a study does not have are NaN.  Over
the seeds: ``mean_<metric>``, ``std_<metric>`` (sample standard deviation,
``ddof = 1``) and ``ci95_<metric>`` (half-width of the 95 % confidence
interval of the mean, Student t with ``n - 1`` degrees of freedom; NaN with
one seed).  The damper designs' parameters are variables ``damper_<param>``
and the parameters a grid varies over cases ``case_<table>_<key>``.

The file is netCDF-4 written by the netCDF4 library; text (case and damper
names) is stored as char arrays so that MATLAB's ``ncread`` returns char
matrices (``ncread('results.nc', 'dva')`` gives the case x damper x speed x
seed array, dimensions in reverse order as MATLAB shows them).  It is the
file ``xarray.Dataset.to_netcdf`` writes (same dimensions, encodings and
attributes; ``xarray.open_dataset`` reads it back equal), written from
:func:`layout`'s NumPy arrays so that ``ridelab run`` need not import xarray
and pandas (0.7 s) for it.
"""

from __future__ import annotations

import pathlib

import numpy as np

from .engine import METRICS

#: UDUNITS unit and long name of each metric.
UNITS = {
    "dva": ("m s-2", "DVA, Wk-weighted r.m.s. driver acceleration"),
    "bva": ("m s-2", "BVA, r.m.s. body acceleration"),
    "sdd": ("m", "SDD, r.m.s. suspension dynamic deflection"),
    "tdl": ("1", "TDL, r.m.s. tyre dynamic load coefficient"),
    "driver_rms": ("m s-2", "unweighted r.m.s. driver acceleration"),
    "vdv": ("m s-1.75", "vibration dose value, Wk-weighted (ISO 2631-1)"),
    "crest_factor": ("1", "crest factor of the Wk-weighted driver acceleration"),
    "sdd_peak": ("m", "peak suspension dynamic deflection"),
    "tdl_peak": ("1", "peak tyre dynamic load coefficient"),
    "sdd_offset": ("m", "mean (offset) suspension deflection"),
}
#: Damper parameters and their units.
DAMPER_PARAMS = {"c_s0": "N s m-1", "beta": "1", "alpha_c": "m s-1", "alpha_r": "m s-1",
                 "gamma_c": "1", "gamma_r": "1"}
#: Units of grid parameters that may vary over cases.
PARAM_UNITS = {"m_u": "kg", "m_s": "kg", "m_d": "kg", "k_t": "N m-1", "c_t": "N s m-1",
               "k_s": "N m-1", "k_d": "N m-1", "c_d": "N s m-1", "gd_n0_m3": "m3",
               "n0_cycles_m": "m-1", "length_m": "m", "n_waves": "1", "step_s": "s",
               "run_in_s": "s", "waviness": "1"}


def to_dataset(results):
    """The :class:`~ridelab.results.Results` of a study as an ``xarray.Dataset``.

    Parameters
    ----------
    results : ridelab.results.Results
        A finished study: its cases' tags, metrics and the study they came from.

    Returns
    -------
    xarray.Dataset
        Dimensions ``case``, ``damper``, ``speed`` (km/h), ``seed``; the layout is
        described in the module docstring.
    """
    import xarray as xr

    data, coords, attrs = layout(results)
    return xr.Dataset(data, coords=coords, attrs=attrs)


def layout(results) -> tuple[dict, dict, dict]:
    """The contents of :func:`to_dataset` as plain NumPy arrays.

    Parameters
    ----------
    results : ridelab.results.Results
        A finished study: its cases' tags, metrics and the study they came from.

    Returns
    -------
    data : dict
        ``{name: (dims, ndarray, attrs)}`` of the data variables (text as
        object arrays of ``str``).
    coords : dict
        The same for the coordinates ``case``, ``damper``, ``speed`` (km/h), ``seed``.
    attrs : dict
        Global attributes.

    Notes
    -----
    ``{**coords, **data}`` is what :mod:`ridelab.pareto` and :func:`seed_stats`
    accept in place of the Dataset.
    """
    from . import __version__
    from .grid import case_studies

    study = results.study
    cs = case_studies(study)
    tags = results.cases
    default_case = cs[0][0]
    case_of = [t.get("case", default_case) for t in tags]
    cases = list(dict.fromkeys([n for n, _ in cs] + case_of))
    dampers = list(dict.fromkeys(t["damper"] for t in tags))
    speeds = sorted({float(t["speed_kmh"]) for t in tags})
    seeds = sorted({int(t["seed"]) for t in tags})
    ci = np.array([cases.index(c) for c in case_of], dtype=np.int64)
    di_map = {d: i for i, d in enumerate(dampers)}
    vi_map = {v: i for i, v in enumerate(speeds)}
    ki_map = {s: i for i, s in enumerate(seeds)}
    di = np.array([di_map[t["damper"]] for t in tags], dtype=np.int64)
    vi = np.array([vi_map[float(t["speed_kmh"])] for t in tags], dtype=np.int64)
    ki = np.array([ki_map[int(t["seed"])] for t in tags], dtype=np.int64)
    M = np.asarray(results.metrics, dtype=float)
    full = np.full((len(cases), len(dampers), len(speeds), len(seeds), len(METRICS)), np.nan)
    full[ci, di, vi, ki] = M

    dims = ("case", "damper", "speed", "seed")
    data = {}
    n = np.sum(np.isfinite(full), axis=3)  # (case, damper, speed, metric)
    with np.errstate(invalid="ignore", divide="ignore"):
        total = np.where(np.isfinite(full), full, 0.0).sum(axis=3)
        mean = np.where(n > 0, total / np.maximum(n, 1), np.nan)
        dev2 = np.where(np.isfinite(full), (full - mean[:, :, :, None, :]) ** 2, 0.0).sum(axis=3)
        std = np.where(n > 1, np.sqrt(dev2 / np.maximum(n - 1, 1)), np.nan)
        # Student t quantile: scipy.special.stdtrit is what scipy.stats.t.ppf evaluates
        # (imported directly: scipy.stats takes over a second to import)
        from scipy.special import stdtrit

        tq = np.where(n > 1, stdtrit(np.maximum(n - 1, 1), 0.975), np.nan)
        ci95 = tq * std / np.sqrt(np.maximum(n, 1))
    for k, m in enumerate(METRICS):
        unit, long = UNITS[m]
        data[m] = (dims, full[..., k], {"units": unit, "long_name": long})
        data[f"mean_{m}"] = (dims[:3], mean[..., k],
                             {"units": unit, "long_name": f"{long}, mean over seeds"})
        data[f"std_{m}"] = (dims[:3], std[..., k],
                            {"units": unit, "long_name": f"{long}, standard deviation over seeds "
                                                         "(ddof=1)"})
        data[f"ci95_{m}"] = (dims[:3], ci95[..., k],
                             {"units": unit, "long_name": f"{long}, half-width of the 95% "
                                                          "confidence interval of the mean "
                                                          "(Student t)"})
    data["n_seeds"] = (dims[:3], n[..., 0].astype(np.int32),
                       {"units": "1", "long_name": "seeds with a result"})

    # damper designs
    studies = dict(cs)
    per_case = []
    for c in cases:
        st = studies.get(c, cs[0][1])
        by_name = {d.name: d for d in st.dampers}
        per_case.append([by_name.get(d) for d in dampers])
    kinds = [next((row[j].kind for row in per_case if row[j] is not None), "")
             for j in range(len(dampers))]
    data["damper_type"] = (("damper",), np.array(kinds, dtype=object),
                           {"long_name": "damper type"})
    for p, unit in DAMPER_PARAMS.items():
        vals = np.array([[float(d.params[p]) if d is not None and p in d.params else np.nan
                          for d in row] for row in per_case])
        if not np.any(np.isfinite(vals)):
            continue
        same = np.all((vals == vals[:1]) | (np.isnan(vals) & np.isnan(vals[:1])))
        attrs = {"units": unit, "long_name": f"damper parameter {p}"}
        data[f"damper_{p}"] = (("damper",), vals[0], attrs) if same else (("case", "damper"), vals, attrs)

    # parameters varied over cases
    paths = list(dict.fromkeys(p for v in study.variants for p in v.params))
    for p in paths:
        vals = [_lookup(studies[c].source, p) if c in studies else None for c in cases]
        key = p.split(".")[-1]
        name = "case_" + p.replace(".", "_").replace("-", "_")
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
            data[name] = (("case",), np.array(vals, dtype=float),
                          {"units": PARAM_UNITS.get(key, "1"), "long_name": p})
        else:
            data[name] = (("case",), np.array(["" if v is None else str(v) for v in vals],
                                              dtype=object), {"long_name": p})

    coords = {
        "case": ("case", np.array(cases, dtype=object), {"long_name": "case"}),
        "damper": ("damper", np.array(dampers, dtype=object), {"long_name": "damper design"}),
        "speed": ("speed", np.array(speeds), {"units": "km h-1", "long_name": "forward speed"}),
        "seed": ("seed", np.array(seeds, dtype=np.int64), {"long_name": "road phase seed"}),
    }
    attrs = {"title": f"ridelab study {study.name}", "study": study.name,
             "method": results.method, "source": f"ridelab {__version__}",
             "Conventions": "CF-1.8"}
    return data, coords, attrs


def _lookup(src: dict, path: str):
    parts = path.split(".")
    if parts[0] == "damper":
        return None
    cur = src
    for p in parts:
        if not isinstance(cur, dict) or p not in cur:
            return None
        cur = cur[p]
    return cur


def write_netcdf(ds, path) -> pathlib.Path:
    """Write ``ds`` as netCDF-4 with xarray (netCDF4 engine), atomically; text as char arrays.

    Any Dataset (a selection, other coordinates); ``ridelab run`` writes its
    results.nc from :func:`layout` without xarray, and a test checks the two
    files read back identical.

    Parameters
    ----------
    ds : xarray.Dataset
        The dataset to write, as :func:`to_dataset` makes it.
    path : str or path-like
        File to write (usually ``results.nc``); replaced only once complete.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    from .results import atomic_path

    path = pathlib.Path(path)
    enc = {}
    for name, var in {**ds.data_vars, **ds.coords}.items():
        if var.dtype == object:
            enc[name] = {"dtype": "S1"}
        elif var.dtype.kind == "f":
            enc[name] = {"zlib": True, "complevel": 4, "_FillValue": np.nan}
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=enc)
    return path


def _write(data: dict, coords: dict, attrs: dict, path) -> pathlib.Path:
    """results.nc from :func:`layout` (one-dimensional coordinates, one per dimension) as
    :func:`write_netcdf` encodes it: floats zlib level 4 (with shuffle) and ``_FillValue`` NaN;
    text UTF-8 in char arrays along a dimension ``string<N>`` with ``_Encoding = "utf-8"``;
    integers as they are."""
    import netCDF4

    from .results import atomic_path

    path = pathlib.Path(path)
    with atomic_path(path) as tmp:
        nc = netCDF4.Dataset(tmp, "w", format="NETCDF4")
        try:
            def dims_of(dims):
                return (dims,) if isinstance(dims, str) else tuple(dims)

            for name, (dims, values, _) in coords.items():
                nc.createDimension(dims_of(dims)[0], len(values))
            for name, (dims, values, var_attrs) in {**data, **coords}.items():
                dims, values = dims_of(dims), np.asarray(values)
                if values.dtype == object or values.dtype.kind == "U":
                    raw = np.array([str(v).encode("utf-8") for v in values.ravel()])
                    width = max(raw.dtype.itemsize, 1)
                    chars = np.frombuffer(raw.astype(f"S{width}").tobytes(), dtype="S1")
                    sdim = f"string{width}"
                    if sdim not in nc.dimensions:
                        nc.createDimension(sdim, width)
                    var = nc.createVariable(name, "S1", dims + (sdim,))
                    var.set_auto_chartostring(False)
                    var[:] = chars.reshape(values.shape + (width,))
                    var.setncatts({**var_attrs, "_Encoding": "utf-8"})
                else:   # floats compressed, NaN the fill value; integers as they are
                    floats = dict(zlib=True, complevel=4, shuffle=True, fill_value=np.nan)
                    var = nc.createVariable(name, values.dtype, dims,
                                            **(floats if values.dtype.kind == "f" else {}))
                    var.set_auto_maskandscale(False)
                    var[:] = values
                    var.setncatts(var_attrs)
            nc.setncatts(attrs)
        finally:
            nc.close()
    return path


def read_netcdf(path):
    """Read a results.nc into memory (the file is closed on return).

    Parameters
    ----------
    path : str or path-like
        The netCDF file, as :func:`write_netcdf` writes it.

    Returns
    -------
    xarray.Dataset
        Its contents, loaded.
    """
    import xarray as xr

    with xr.open_dataset(path, engine="netcdf4") as ds:
        return ds.load()


def write_pareto_figure(results, folder, ds=None) -> list[pathlib.Path]:
    """fig_pareto.png for a study of three or more damper designs (with two, the table
    says it all: each is better in something or one dominates).

    Parameters
    ----------
    results : ridelab.results.Results
        The study's results; its ``study.pareto`` settings pick the objectives.
    folder : str or path-like
        Run folder to write ``fig_pareto.png`` in.
    ds : xarray.Dataset or dict, optional
        The results as :func:`to_dataset` gives them (or ``{**coords, **data}``
        of :func:`layout`), if already made (default: made here).

    Returns
    -------
    list of pathlib.Path
        The figure written, or an empty list with two damper designs or fewer.
    """
    from . import pareto

    if len({c["damper"] for c in results.cases}) <= 2:
        return []
    if ds is None:
        data, coords, _ = layout(results)
        ds = {**coords, **data}
    settings = dict(results.study.pareto or {})
    return [pareto.write_figure(ds, pathlib.Path(folder) / "fig_pareto.png", **settings)]


def write_study_outputs(results, folder, figures: bool = True) -> list[pathlib.Path]:
    """The scale-study files of a run folder: results.nc; with more than one seed
    seed_stats.csv; with more than one damper design pareto.csv, and with more than
    two fig_pareto.png (the report of issue 7 picks them up).

    Parameters
    ----------
    results : ridelab.results.Results
        The finished study.
    folder : str or path-like
        Run folder to write the files in.
    figures : bool, default True
        Also draw fig_pareto.png (False leaves the figure to a later step).

    Returns
    -------
    list of pathlib.Path
        The files written, results.nc first.
    """
    from . import pareto
    from .results import atomic_path, write_csv

    folder = pathlib.Path(folder)
    data, coords, attrs = layout(results)
    ds = {**coords, **data}       # what pareto and seed_stats read, without xarray
    written = []
    if len(coords["damper"][1]) > 1:
        settings = dict(results.study.pareto or {})
        front = pareto.front_mask(ds, **settings)
        data["pareto_front"] = (("case", "damper"), front.astype(np.int8),
                                {"units": "1", "long_name": "1 if the design is non-dominated "
                                 f"in {', '.join(settings.get('objectives', pareto.DEFAULT))}"})
        with atomic_path(folder / "pareto.csv") as tmp:
            write_csv(tmp, pareto.front_columns(ds, **settings), missing="")
        written.append(folder / "pareto.csv")
        if figures:
            written += write_pareto_figure(results, folder, ds)
    if len(coords["seed"][1]) > 1:
        with atomic_path(folder / "seed_stats.csv") as tmp:
            write_csv(tmp, _seed_stats_columns(ds), missing="")
        written.append(folder / "seed_stats.csv")
    written.insert(0, _write(data, coords, attrs, folder / "results.nc"))
    return written


def seed_stats(ds):
    """Mean, standard deviation and 95 % CI half-width over seeds as a table (seed_stats.csv).

    One row per case, damper and speed; columns ``case`` (with more than one
    case), ``damper``, ``speed_kmh``, ``n_seeds`` and, per metric,
    ``<metric>_mean<unit>``, ``<metric>_std<unit>``, ``<metric>_ci95<unit>``
    with the unit suffix of results.csv (``dva_mean_m_s2``, ``tdl_ci95`` ...).

    Parameters
    ----------
    ds : xarray.Dataset or dict
        Results as :func:`to_dataset` gives them, or ``{**coords, **data}`` of
        :func:`layout`.

    Returns
    -------
    pandas.DataFrame
        The table; combinations without any seed are left out.
    """
    import pandas as pd

    return pd.DataFrame(_seed_stats_columns(ds))


def _seed_stats_columns(ds) -> dict:
    from .pareto import values
    from .results import COLUMNS

    C, D, V = (len(values(ds, k)) for k in ("case", "damper", "speed"))
    keep = values(ds, "n_seeds").ravel() > 0
    cols = {"case": np.repeat(values(ds, "case").astype(str), D * V),
            "damper": np.tile(np.repeat(values(ds, "damper").astype(str), V), C),
            "speed_kmh": np.tile(values(ds, "speed"), C * D),
            "n_seeds": values(ds, "n_seeds").ravel()}
    for m in METRICS:
        unit = COLUMNS[m][len(m):]
        for stat in ("mean", "std", "ci95"):
            cols[f"{m}_{stat}{unit}"] = values(ds, f"{stat}_{m}").ravel()
    if C == 1:
        del cols["case"]
    return {k: v[keep] for k, v in cols.items()}
