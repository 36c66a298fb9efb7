"""A study's report: one self-contained HTML page (``report.html``) per run.

The page is for readers who will not run Python: what was run (vehicle,
dampers, road, speeds, solver step, ridelab version, the study file), what
came out (the speed-sweep figures, every metric per damper and speed with the
ISO 2631-1 comfort class of DVA, the differences between dampers, the speeds
of the peaks) and the plain-language conclusions the numbers support.  Every
sentence of the conclusions is computed from the results; none is fixed text.

It is built with the standard library only (:mod:`html` escaping and string
formatting).  Figures are embedded as base64 PNG ``data:`` URIs; the style is
inline; a Content-Security-Policy forbids any fetch but inline images, so the
page opens offline in any browser and never reaches the network.

The figures are taken from the output folder when they are there and not
older than ``results.csv``; otherwise (``--no-figures``, or stale files from
an earlier run) they are drawn in memory.  A folder holding ``pareto.csv``
(and ``fig_pareto.png``) of a many-design study gets a Pareto section; any
other PNG of the folder is embedded under "Other figures".
"""

from __future__ import annotations

import base64
import csv
import datetime as _dt
import html
import io
import math
import pathlib
import warnings

import numpy as np

from . import __version__, iso2631
from .engine import METRICS
from .results import LABELS, atomic_path

REPORT_FILE = "report.html"
PARETO_CSV = "pareto.csv"
PARETO_FIG = "fig_pareto.png"
#: ISO 2631-1 Annex C: below 0.315 m/s^2 "not uncomfortable".
COMFORT_LIMIT = 0.315
#: Relative differences below this are reported as "equal".
EQUAL_TOL = 1e-3
#: Above this many dampers the large tables are folded and the pairwise
#: sentences replaced by a ranking.
MANY = 6

#: Column header (with unit) and display scale of every metric.
METRIC_HEAD = {
    "dva": ("DVA", "m/s²", 1.0),
    "bva": ("BVA", "m/s²", 1.0),
    "sdd": ("SDD", "mm", 1e3),
    "tdl": ("TDL", "-", 1.0),
    "driver_rms": ("driver r.m.s.", "m/s²", 1.0),
    "vdv": ("VDV", "m/s^1.75", 1.0),
    "crest_factor": ("crest factor", "-", 1.0),
    "sdd_peak": ("SDD peak", "mm", 1e3),
    "tdl_peak": ("TDL peak", "-", 1.0),
    "sdd_offset": ("SDD offset", "mm", 1e3),
}
METRIC_NOTE = {
    "dva": "Wk-weighted r.m.s. acceleration of the driver (ISO 2631-1), the comfort measure",
    "bva": "r.m.s. acceleration of the body (sprung mass)",
    "sdd": "r.m.s. suspension dynamic deflection (suspension working space)",
    "tdl": "r.m.s. dynamic tyre load over the static load (lower: better road holding)",
    "driver_rms": "unweighted r.m.s. acceleration of the driver",
    "vdv": "vibration dose value of the Wk-weighted driver acceleration (ISO 2631-1)",
    "crest_factor": "peak over r.m.s. of the Wk-weighted driver acceleration",
    "sdd_peak": "largest absolute suspension deflection",
    "tdl_peak": "largest absolute dynamic tyre load coefficient",
    "sdd_offset": "mean suspension deflection (offset of an asymmetric damper)",
}
#: What "lower" means for each metric of the seed paper, for the conclusions.
MEANING = {
    "dva": ("Ride comfort", "DVA", "is more comfortable", "more comfortable"),
    "bva": ("Body acceleration", "BVA", "has lower body acceleration", "lower body acceleration"),
    "sdd": ("Suspension travel", "SDD", "uses less suspension travel", "less suspension travel"),
    "tdl": ("Road holding", "TDL", "holds the road better", "better road holding"),
}
VEHICLE_ROWS = (
    ("m_u", "unsprung mass", "kg"), ("m_s", "sprung mass (body)", "kg"),
    ("m_d", "driver and seat mass", "kg"), ("k_t", "tyre stiffness", "N/m"),
    ("c_t", "tyre damping", "N·s/m"), ("k_s", "suspension spring stiffness", "N/m"),
    ("k_d", "seat spring stiffness", "N/m"), ("c_d", "seat damping", "N·s/m"),
)
DAMPER_UNITS = {"c_s0": "N·s/m", "beta": "-", "alpha_c": "m/s", "alpha_r": "m/s",
                "gamma_c": "-", "gamma_r": "-"}

CSS = """
:root{--ink:#1d2329;--mute:#5b6670;--line:#d5dbe0;--band:#f3f5f7;--good:#dff2e1;--bad:#fbe3e0}
*{box-sizing:border-box}
body{font:15px/1.45 system-ui,-apple-system,"Segoe UI",Roboto,"Helvetica Neue",Arial,sans-serif;
color:var(--ink);margin:0 auto;max-width:1180px;padding:1.2em 1.6em 4em;background:#fff}
h1{font-size:1.7em;margin:.2em 0 .1em}h2{font-size:1.3em;margin:1.8em 0 .5em;
border-bottom:2px solid var(--line);padding-bottom:.15em}h3{font-size:1.08em;margin:1.3em 0 .4em}
p.meta,figcaption,.note,caption{color:var(--mute);font-size:.9em}
nav{font-size:.92em;margin:.6em 0 1em}nav a{margin-right:1.1em}a{color:#1a4f8b}
ul.findings li{margin:.35em 0}
.wrap{overflow-x:auto;max-width:100%;margin:.4em 0 1em}
table{border-collapse:collapse;font-size:.86em;font-variant-numeric:tabular-nums}
caption{text-align:left;padding:.2em 0 .4em;caption-side:top}
th,td{border:1px solid var(--line);padding:.22em .55em;text-align:right;vertical-align:top}
th{background:var(--band);font-weight:600}td:first-child{white-space:nowrap}th.l,td.l{text-align:left}
tbody tr:nth-child(even) td{background:#fafbfc}
td.good{background:var(--good)!important}td.bad{background:var(--bad)!important}
td.c0{background:#e6f4e7!important}td.c1{background:#fff5d6!important}td.c2{background:#fde6d2!important}
td.c3{background:#f9d3cf!important}
.figs{display:flex;flex-wrap:wrap;gap:1em}
figure{margin:0 0 1em;flex:1 1 520px;max-width:100%}
figure img{max-width:100%;height:auto;border:1px solid var(--line)}
pre{background:var(--band);border:1px solid var(--line);padding:.8em;overflow-x:auto;font-size:.85em}
details{margin:.4em 0 1em}summary{cursor:pointer;color:#1a4f8b}
dl.legend{font-size:.85em;color:var(--mute);display:grid;grid-template-columns:max-content 1fr;
gap:.1em 1em}dl.legend dt{font-weight:600}dl.legend dd{margin:0}
@media print{nav{display:none}figure,table{break-inside:avoid}}
"""


# ------------------------------------------------------------------------ entry points
def write_report(results, folder) -> pathlib.Path:
    """Write ``report.html`` for ``results`` into ``folder`` (atomically); returns its path.

    Parameters
    ----------
    results : ridelab.results.Results
        The results (from a run or :func:`ridelab.results.read_results`).
    folder : path-like
        The output folder of the run; its figures, ``study.toml`` and (if any)
        ``pareto.csv`` / ``fig_pareto.png`` are embedded.
    """
    folder = pathlib.Path(folder)
    text = build_report(results, folder)
    target = folder / REPORT_FILE
    with atomic_path(target) as tmp:
        pathlib.Path(tmp).write_text(text, encoding="utf-8")
    return target


def build_report(results, folder=None) -> str:
    """The report page as a string (see :func:`write_report`).

    Parameters
    ----------
    results : ridelab.results.Results
        The results (from a run or :func:`ridelab.results.read_results`).
    folder : path-like, optional
        The run's output folder, whose figures, ``study.toml`` and Pareto files
        are embedded; None for a page without them (figures drawn here).

    Returns
    -------
    str
        A self-contained HTML page.
    """
    folder = pathlib.Path(folder) if folder is not None else None
    return _Report(results, folder).page()


# ------------------------------------------------------------------------ formatting
def _e(x) -> str:
    return html.escape(str(x), quote=True)


def _g(x, sig: int = 4) -> str:
    """A number to ``sig`` significant digits ("n/a" if not finite)."""
    try:
        x = float(x)
    except (TypeError, ValueError):
        return _e(x)
    if not math.isfinite(x):
        return "n/a"
    s = f"{x:.{sig}g}"
    if "e" in s:
        m, ex = s.split("e")
        s = f"{m}×10<sup>{int(ex)}</sup>"
    return s


def _unit(metric: str) -> str:
    """" unit" of a metric as displayed, empty for a dimensionless one."""
    u = METRIC_HEAD[metric][1]
    return "" if u == "-" else " " + u


def _count(k: int, n: int) -> str:
    return f"{k} of {n} speed{'s' if n != 1 else ''}"


def _speeds_word(k: int) -> str:
    return f"{k} speed{'s' if k != 1 else ''}"


def _kmh(v: float) -> str:
    return f"{v:g}"


def _pct(x: float, sign: bool = True) -> str:
    if not math.isfinite(x):
        return "n/a"
    return (f"{x:+.1f}" if sign else f"{abs(x):.1f}") + " %"


def _ranges(speeds: np.ndarray, mask: np.ndarray) -> str:
    """Speeds where ``mask`` holds, as runs of consecutive grid speeds: "5–55, 70 km/h"."""
    runs, start = [], None
    for i, m in enumerate(mask):
        if m and start is None:
            start = i
        if start is not None and (not m or i == len(mask) - 1):
            end = i if m else i - 1
            runs.append(_kmh(speeds[start]) if end == start
                        else f"{_kmh(speeds[start])}–{_kmh(speeds[end])}")
            start = None
    return (", ".join(runs) + " km/h") if runs else "no speed"


def _table(head: list[str], rows: list[list[str]], caption: str = "", left: int = 1,
           cls_rows: list[list[str]] | None = None) -> str:
    """An HTML table; ``head`` and ``rows`` are HTML already; the first ``left`` columns left-aligned."""
    out = ['<div class="wrap"><table>']
    if caption:
        out.append(f"<caption>{caption}</caption>")
    lcls = ' class="l"'
    out.append("<thead><tr>" + "".join(
        f'<th{lcls if i < left else ""} scope="col">{h}</th>'
        for i, h in enumerate(head)) + "</tr></thead><tbody>")
    for r, row in enumerate(rows):
        cells = []
        for i, c in enumerate(row):
            cls = ["l"] if i < left else []
            if cls_rows and cls_rows[r][i]:
                cls.append(cls_rows[r][i])
            attr = f' class="{" ".join(cls)}"' if cls else ""
            cells.append(f"<td{attr}>{c}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table></div>")
    return "".join(out)


def _fold(inner: str, n_rows: int, what: str, limit: int = 60) -> str:
    """Fold a long table into a <details> element."""
    if n_rows <= limit:
        return inner
    return f"<details><summary>{_e(what)} ({n_rows} rows): show</summary>{inner}</details>"


def _comfort_cls(a: float) -> str:
    if not math.isfinite(a):
        return ""
    return "c0" if a < 0.315 else "c1" if a < 0.63 else "c2" if a < 1.0 else "c3"


def _png_uri(data: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


def _figure(data: bytes, alt: str, caption: str) -> str:
    return (f'<figure><img src="{_png_uri(data)}" alt="{_e(alt)}">'
            f"<figcaption>{caption}</figcaption></figure>")


def _fig_bytes(fig) -> bytes:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, dpi=110, format="png")
    plt.close(fig)
    return buf.getvalue()


# ------------------------------------------------------------------------ the page
class _Report:
    def __init__(self, results, folder: pathlib.Path | None):
        self.r = results
        self.folder = folder
        self.study = results.study
        self.dampers = results.dampers
        self.ref = self.dampers[0]
        self.speeds = results.speeds_kmh
        self.seeds = sorted({c["seed"] for c in results.cases})
        self.vals = {m: {d: results.metric(m, d) for d in self.dampers} for m in METRICS}
        self.used_files: set[str] = set()
        csv_p = folder / "results.csv" if folder is not None else None
        self.csv_mtime = csv_p.stat().st_mtime_ns if csv_p is not None and csv_p.is_file() else None

    # -------------------------------------------------------------- figures
    def _folder_png(self, name: str, must_be_fresh: bool = True) -> bytes | None:
        """PNG bytes of ``name`` in the folder, or None if absent (or older than results.csv)."""
        if self.folder is None:
            return None
        p = self.folder / name
        if not p.is_file():
            return None
        if must_be_fresh and self.csv_mtime is not None and p.stat().st_mtime_ns < self.csv_mtime:
            return None  # left from an earlier run (e.g. a later run with --no-figures)
        data = p.read_bytes()
        if not data.startswith(b"\x89PNG\r\n\x1a\n"):
            return None
        self.used_files.add(name)
        return data

    def _std_figure(self, name: str, draw) -> bytes:
        data = self._folder_png(name)
        if data is None:
            data = _fig_bytes(draw())
        return data

    def sweep_png(self, metric: str) -> bytes:
        from . import plots

        return self._std_figure(plots.SWEEP_FILES[metric],
                                lambda: plots.sweep_figure(self.r, metric))

    def damper_png(self) -> bytes:
        from . import plots

        return self._std_figure(plots.DAMPER_FILE, lambda: plots.damper_figure(self.study.dampers))

    def road_png(self) -> bytes:
        from . import plots

        return self._std_figure(plots.ROAD_FILE,
                                lambda: plots.road_figure(self.study.road, self.study.seeds[0]))

    # -------------------------------------------------------------- numbers
    def diff(self, metric: str, d: str) -> np.ndarray:
        base = self.vals[metric][self.ref]
        with np.errstate(divide="ignore", invalid="ignore"):
            return 100.0 * (self.vals[metric][d] - base) / base

    def seed_agreement(self, metric: str, d: str) -> int | None:
        """Speeds at which every seed gives the same sign of difference as the mean (None: 1 seed)."""
        if len(self.seeds) < 2:
            return None
        mean_sign = np.sign(self.vals[metric][d] - self.vals[metric][self.ref])
        ok = np.ones(self.speeds.size, bool)
        for s in self.seeds:
            sg = np.sign(self.r.metric(metric, d, s) - self.r.metric(metric, self.ref, s))
            ok &= sg == mean_sign
        return int(ok.sum())

    # -------------------------------------------------------------- sections
    def page(self) -> str:
        s = self.study
        title = f"ridelab report: study {s.name}"
        n_sim = len(self.r.cases)
        when = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        body = [
            f"<header><h1>{_e(title)}</h1>",
            f"<p>{_e(s.description)}</p>" if s.description else "",
            f'<p class="meta">{len(self.dampers)} damper(s) × {self.speeds.size} speed(s) × '
            f"{len(self.seeds)} road seed(s) = {n_sim} simulations, "
            f"{_e(self._method_text())}. ridelab {_e(__version__)}; report written {when}.</p>",
            "</header>",
        ]
        sections = [("conclusions", "Conclusions", self._guard(self.sec_conclusions)),
                    ("run", "What was run", self._guard(self.sec_run)),
                    ("results", "What came out", self._guard(self.sec_results))]
        pareto = self._guard(self.sec_pareto)
        if pareto:
            sections.append(("pareto", "Many designs: the Pareto front", pareto))
        sections.append(("study", "The study file", self._guard(self.sec_study)))
        other = self._guard(self.sec_other_figures)
        if other:
            sections.append(("other", "Other figures", other))
        body.append("<nav>" + "".join(f'<a href="#{i}">{_e(t)}</a>' for i, t, _ in sections)
                    + "</nav><main>")
        for i, t, content in sections:
            body.append(f'<section id="{i}"><h2>{_e(t)}</h2>{content}</section>')
        body.append("</main>")
        return (
            "<!DOCTYPE html>\n"
            '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            '<meta http-equiv="Content-Security-Policy" content="default-src \'none\'; '
            "img-src data:; style-src 'unsafe-inline'\">\n"
            '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
            f'<meta name="generator" content="ridelab {_e(__version__)}">\n'
            f"<title>{_e(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n"
            + "\n".join(b for b in body if b) + "\n</body>\n</html>\n"
        )

    @staticmethod
    def _guard(build) -> str:
        """A section, or a note of why it is missing: a report never costs a run its results.

        ``ridelab run`` writes the report while its output is staged; an exception
        here would discard the results with it.  The failure is shown in the page
        and raised as a warning (an error under the test suite's filter).
        """
        try:
            return build()
        except Exception as e:  # noqa: BLE001
            msg = f"{type(e).__name__}: {e}".splitlines()[0]
            warnings.warn(f"report: section {build.__name__} failed: {msg}", RuntimeWarning,
                          stacklevel=2)
            return f'<p class="note">This section could not be built ({_e(msg)}).</p>'

    def _method_text(self) -> str:
        if self.r.method == "spectral":
            approx = [d for d in self.dampers if (self.r.approximate or {}).get(d)]
            t = "frequency domain (spectral method)"
            if approx:
                t += "; approximate (linearised) for " + ", ".join(approx)
            return t
        return "time domain (fixed-step RK4)"

    # ............................................................ conclusions
    def sec_conclusions(self) -> str:
        items = []
        many = len(self.dampers) > MANY
        if len(self.dampers) == 1:
            items.append(f"One damper only ({_e(self.ref)}): no comparison between dampers.")
        elif many:
            items.extend(self._ranking(m) for m in MEANING)
        else:
            for m in MEANING:
                for d in self.dampers[1:]:
                    items.append(self._pairwise(m, d))
        if many:
            items.append(self._comfort_limit_many())
        else:
            items.extend(self._comfort_limit(d) for d in self.dampers)
        items.extend(self._caveats())
        head = ('<p>Derived from the table of results below (mean over the road seeds at each '
                f'speed; the first damper, <b>{_e(self.ref)}</b>, is the reference). Lower is '
                "better for all four measures.</p>")
        return head + '<ul class="findings">' + "".join(f"<li>{i}</li>" for i in items) + "</ul>"

    def _pairwise(self, metric: str, d: str) -> str:
        topic, short, pred, _ = MEANING[metric]
        ref = self.ref
        diff = self.diff(metric, d)
        sp = self.speeds
        n = sp.size
        lower = diff < -100 * EQUAL_TOL
        higher = diff > 100 * EQUAL_TOL
        equal = ~(lower | higher) & np.isfinite(diff)
        parts = []
        than = f"{short} than {_e(ref)} "
        if lower.any():
            i = int(np.nanargmin(np.where(lower, diff, np.nan)))
            parts.append(f"lower {than}at {_count(int(lower.sum()), n)} "
                         f"({_ranges(sp, lower)}), by up to {_pct(diff[i], False)} "
                         f"(at {_kmh(sp[i])} km/h)")
            than = ""
        if higher.any():
            i = int(np.nanargmax(np.where(higher, diff, np.nan)))
            parts.append(f"higher {than}at {_count(int(higher.sum()), n)} "
                         f"({_ranges(sp, higher)}), by up to {_pct(diff[i], False)} "
                         f"(at {_kmh(sp[i])} km/h)")
            than = ""
        if equal.any():
            parts.append(f"equal {'' if not than else 'to ' + _e(ref) + ' '}within "
                         f"{100 * EQUAL_TOL:g} % at {_count(int(equal.sum()), n)}")
        nl, nh = int(lower.sum()), int(higher.sum())
        if nl == n:
            verdict = f"<b>{_e(d)}</b> {pred} than {_e(ref)} at every speed"
        elif nh == n:
            verdict = f"<b>{_e(ref)}</b> {pred} than {_e(d)} at every speed"
        elif nl > nh:
            verdict = f"<b>{_e(d)}</b> {pred} than {_e(ref)} at most speeds ({nl} of {n})"
        elif nh > nl:
            verdict = f"<b>{_e(ref)}</b> {pred} than {_e(d)} at most speeds ({nh} of {n})"
        else:
            verdict = (f"neither damper wins at most speeds: each has the lower {short} at "
                       f"{nl} of {n}")
        pk_d = float(np.nanmax(self.vals[metric][d]))
        pk_r = float(np.nanmax(self.vals[metric][ref]))
        unit = _unit(metric)
        sc = METRIC_HEAD[metric][2]
        peak = (f"Highest {short} over the sweep: {_g(pk_d * sc)}{unit} for {_e(d)} against "
                f"{_g(pk_r * sc)}{unit} for {_e(ref)} ({_pct(100 * (pk_d - pk_r) / pk_r)}).")
        agree = self.seed_agreement(metric, d)
        seeds = ("" if agree is None else
                 f" Every one of the {len(self.seeds)} road seeds gives the same sign of "
                 f"difference at {agree} of {n} speeds.")
        return (f"<b>{topic}</b> ({short}): {verdict}. {_e(d)} has "
                + "; ".join(parts) + ". " + peak + seeds)

    def _ranking(self, metric: str) -> str:
        topic, short, _, better = MEANING[metric]
        v = np.array([self.vals[metric][d] for d in self.dampers])       # (n_dampers, n_speeds)
        best = np.nanargmin(v, axis=0)
        counts = np.bincount(best, minlength=len(self.dampers))
        order = np.argsort(-counts)
        top = [f"{_e(self.dampers[k])} at {counts[k]}" for k in order[:3] if counts[k] > 0]
        peaks = np.nanmax(v, axis=1)
        kp = int(np.nanargmin(peaks))
        unit, sc = _unit(metric), METRIC_HEAD[metric][2]
        return (f"<b>{topic}</b> ({short}, {len(self.dampers)} designs): the lowest {short} "
                f"({better}) is given by " + ", ".join(top) + f" of {self.speeds.size} speeds. "
                f"Lowest peak {short} over the sweep: {_e(self.dampers[kp])}, "
                f"{_g(peaks[kp] * sc)}{unit}.")

    def _comfort_limit(self, d: str) -> str:
        a = self.vals["dva"][d]
        sp = self.speeds
        above = a >= COMFORT_LIMIT
        i = int(np.nanargmax(a))
        classes = list(dict.fromkeys(iso2631.comfort_class(float(x)) for x in a))
        cls = ("ISO 2631-1 Annex C classes met over the sweep: "
               + ", ".join(f"“{_e(c)}”" for c in classes))
        if not above.any():
            return (f"<b>Comfort limit</b>, {_e(d)}: DVA stays below {COMFORT_LIMIT} m/s² "
                    f"(“not uncomfortable”) at every speed from {_kmh(sp[0])} to "
                    f"{_kmh(sp[-1])} km/h; its highest, {_g(a[i])} m/s² at {_kmh(sp[i])} km/h, "
                    f"is {_pct(100 * (COMFORT_LIMIT - a[i]) / COMFORT_LIMIT, False)} below the "
                    "limit.")
        cross = []
        for k in range(sp.size - 1):
            if above[k] != above[k + 1]:
                f = (COMFORT_LIMIT - a[k]) / (a[k + 1] - a[k])
                vx = sp[k] + f * (sp[k + 1] - sp[k])
                way = "upward" if above[k + 1] else "downward"
                cross.append(f"{way} at about {vx:.0f} km/h (between {_kmh(sp[k])} and "
                             f"{_kmh(sp[k + 1])})")
        where = (f"crosses {COMFORT_LIMIT} m/s² " + "; ".join(cross)) if cross else \
            f"is at or above {COMFORT_LIMIT} m/s² at every speed"
        return (f"<b>Comfort limit</b>, {_e(d)}: DVA {where}; at or above the limit at "
                f"{_count(int(above.sum()), sp.size)} ({_ranges(sp, above)}), highest "
                f"{_g(a[i])} m/s² at {_kmh(sp[i])} km/h; {cls}.")

    def _comfort_limit_many(self) -> str:
        sp = self.speeds
        n = len(self.dampers)
        peaks = {d: float(np.nanmax(self.vals["dva"][d])) for d in self.dampers}
        worst = max(peaks, key=peaks.get)
        iw = int(np.nanargmax(self.vals["dva"][worst]))
        reach = {}
        for d in self.dampers:
            above = np.flatnonzero(self.vals["dva"][d] >= COMFORT_LIMIT)
            if above.size:
                reach[d] = above
        t = (f"<b>Comfort limit</b>: {n - len(reach)} of {n} designs keep DVA below "
             f"{COMFORT_LIMIT} m/s² (“not uncomfortable”) at every speed from {_kmh(sp[0])} to "
             f"{_kmh(sp[-1])} km/h")
        if reach:
            order = sorted(reach, key=lambda d: (reach[d][0], -reach[d].size))
            shown = [f"{_e(d)} at {_speeds_word(reach[d].size)} "
                     f"({_ranges(sp, self.vals['dva'][d] >= COMFORT_LIMIT)})" for d in order[:5]]
            more = f" and {len(order) - 5} more" if len(order) > 5 else ""
            t += "; at or above it: " + "; ".join(shown) + more
        return (t + f". Highest DVA of any design: {_g(peaks[worst])} m/s² ({_e(worst)} at "
                f"{_kmh(sp[iw])} km/h).")

    def _caveats(self) -> list[str]:
        out = []
        approx = [d for d in self.dampers if (self.r.approximate or {}).get(d)]
        if self.r.method == "spectral" and approx:
            out.append("<b>Caveat</b>: the values of " + ", ".join(_e(d) for d in approx)
                       + " come from the linearised frequency-domain method and are approximate; "
                       "run with method = \"time\" for the nonlinear result.")
        lift = self.r.lift_off_warning()
        if lift:
            out.append(f"<b>Caveat</b>: {_e(lift[0].upper() + lift[1:])}.")
        if len(self.seeds) == 1:
            out.append(f"<b>Caveat</b>: one road realisation (seed {self.seeds[0]}); small "
                       "differences between dampers may lie within the scatter between road "
                       "realisations. Add seeds in [run] to check.")
        if self.speeds.size > 1:
            out.append(f"Speeds are the grid {_kmh(self.speeds[0])}–{_kmh(self.speeds[-1])} km/h "
                       f"({self.speeds.size} speeds); crossing speeds are interpolated linearly "
                       "between grid speeds.")
        return out

    # ............................................................ what was run
    def sec_run(self) -> str:
        s = self.study
        v = s.vehicle
        out = ["<h3>Vehicle</h3>"]
        vd = v.as_dict()
        rows = [[_e(k), _e(desc), _g(vd[k], 8), unit] for k, desc, unit in VEHICLE_ROWS if k in vd]
        out.append(_table(["parameter", "meaning", "value", "unit"], rows, left=2,
                          caption="3-DOF vertical bus model (quarter vehicle with driver seat)"))
        try:
            fn = v.modes()[0]
            out.append('<p class="note">Undamped natural frequencies: '
                       + ", ".join(f"{f:.3g}" for f in fn) + " Hz.</p>")
        except Exception:  # noqa: BLE001  (a report must not fail on a derived extra)
            pass

        out.append("<h3>Dampers</h3>")
        rows = []
        run_in = self._run_in()
        for k, d in enumerate(s.dampers):
            if d.kind == "table":
                par = "curve file " + _e(d.params.get("source", ""))
            else:
                par = ", ".join(f"{_e(p)} = {_g(x, 8)} {DAMPER_UNITS.get(p, '-')}".removesuffix(" -")
                                for p, x in d.params.items() if isinstance(x, (int, float)))
            rows.append([_e(d.name) + (" (reference)" if k == 0 else ""), _e(d.kind), par,
                         _g(d.c_equivalent, 6), _g(d.min_slope, 6), _g(d.max_slope, 6),
                         run_in.get(d.name, "n/a")])
        out.append(_fold(_table(["damper", "type", "parameters",
                                 "c<sub>s0</sub> equivalent [N·s/m]", "smallest slope [N·s/m]",
                                 "largest slope [N·s/m]", "run-in [s]"], rows, left=3),
                         len(rows), "Dampers", limit=MANY))
        out.append('<div class="figs">' + _figure(
            self.damper_png(), "damper force against relative velocity",
            "Damping force against relative velocity (negative: compression); dots mark the "
            "breakpoints.") + "</div>")

        out.append("<h3>Road</h3>")
        out.append(self._road_table())
        out.append('<div class="figs">' + _figure(
            self.road_png(), "road profile sample and its PSD",
            f"A sample of the road (seed {s.seeds[0]}) and its PSD against the ISO 8608 "
            "class lines.") + "</div>")

        out.append("<h3>Speeds, temporal band and solver step</h3>")
        out.append(self._solver_table())
        out.append(f"<p class=\"note\">ridelab {_e(__version__)}; method: "
                   f"{_e(self._method_text())}.</p>")
        return "".join(out)

    def _case(self, damper, speed: float):
        """A case of the study at ``speed`` m/s (the grids are those of the run)."""
        from .engine import Case

        s = self.study
        return Case(s.vehicle, damper, s.road, float(speed), int(self.seeds[0]), s.step, s.run_in)

    def _run_in(self) -> dict:
        from .engine import auto_run_in

        out = {}
        for d in self.study.dampers:
            if self.r.method == "spectral":
                out[d.name] = "—"
                continue
            try:
                c = self._case(d, float(self.speeds[0]) / 3.6)
                t = auto_run_in(c) if self.study.run_in is None else self.study.run_in
                out[d.name] = _g(t) + (" (auto)" if self.study.run_in is None else "")
            except Exception:  # noqa: BLE001  (a derived extra must not stop the report)
                out[d.name] = "n/a"
        return out

    def _road_table(self) -> str:
        from .road import RoadSpec

        r = self.study.road
        seeds = ", ".join(str(x) for x in self.study.seeds)
        if isinstance(r, RoadSpec):
            unit = "cycles/m" if r.band_kind == "spatial" else "Hz"
            rows = [
                ["ISO 8608 class", _e(r.road_class) + ("" if r.gd_n0 is None else
                                                        " (level overridden)")],
                ["G<sub>d</sub>(n<sub>0</sub>) [m³]", _g(r.level)],
                ["n<sub>0</sub> [cycles/m]", _g(r.n0)],
                ["waviness w [-]", _g(r.waviness)],
                [f"band [{unit}]", f"{_g(r.band[0])} – {_g(r.band[1])} ({_e(r.band_kind)}: "
                 + ("the same wavelengths at every speed" if r.band_kind == "spatial"
                    else "the same frequencies in Hz at every speed") + ")"],
                ["number of waves N", str(r.n_waves)],
                ["length L [m]", _g(r.length)],
                ["wave spacing", _e(r.spacing)],
                ["road seeds", _e(seeds)],
                ["r.m.s. elevation over the band [mm]", _g(1e3 * math.sqrt(r.variance(1.0)))
                 if r.band_kind == "spatial" else "depends on speed"],
            ]
        else:
            dx = float(np.min(np.diff(r.distance)))
            rows = [["measured profile", _e(r.source)], ["length L [m]", _g(r.length)],
                    ["points", str(len(r.distance))], ["smallest spacing [m]", _g(dx)],
                    ["road seeds", _e(seeds) + " (a measured road has no random phase)"]]
        return _table(["road", "value"], rows, left=2)

    def _solver_table(self) -> str:
        from .engine import time_grid
        from .road import RoadSpec

        s = self.study
        r = s.road
        rows = []
        for v in self.speeds / 3.6:
            c = self._case(s.dampers[0], v)
            if isinstance(r, RoadSpec):
                lo, hi = r.temporal_band(v)
                nlo, nhi = r.spatial_band(v)
                waves = r.waves(c.seed, v)
                band = [f"{_g(lo)} – {_g(hi)}", f"{_g(nlo)} – {_g(nhi)}"]
            else:
                dx = float(np.min(np.diff(r.distance)))
                band = [f"{_g(v / r.length)} – {_g(0.5 * v / dx)}", f"{_g(1 / r.length)} – "
                        f"{_g(0.5 / dx)}"]
                waves = None
            if self.r.method == "spectral":
                step = ["—", "—", "—"]
            else:
                try:
                    g = time_grid(c, waves)
                    step = [_g(g.h * 1e3), f"{1.0 / g.h:.0f}", str(g.n_rec)]
                except Exception:  # noqa: BLE001
                    step = ["n/a", "n/a", "n/a"]
            T = r.length / v
            rows.append([_kmh(round(v * 3.6, 9)), _g(v), *band, _g(T), *step])
        auto = s.step is None
        note = ("RK4 step chosen automatically: 20 steps per period of the highest road frequency "
                "and natural frequency, at least 1000 Hz, adjusted to the road's repetition period"
                if auto else f"fixed RK4 step {_g(s.step)} s from the study")
        if self.r.method == "spectral":
            note = "frequency-domain method: no time step"
        return _table(["speed [km/h]", "speed [m/s]", "temporal band [Hz]",
                       "spatial band [cycles/m]", "duration L/v [s]", "RK4 step h [ms]",
                       "sampling rate 1/h [Hz]", "recorded steps"], rows, left=0,
                      caption=_e(note) + " (run-in per damper in the damper table)")

    # ............................................................ results
    def sec_results(self) -> str:
        from . import plots

        out = ["<h3>Speed sweeps</h3>", '<div class="figs">']
        for m in plots.SWEEP_FILES:
            label, unit = LABELS[m]
            extra = (f"; the dotted line is the {COMFORT_LIMIT} m/s² limit of ISO 2631-1 "
                     "Annex C" if m == "dva" else "")
            band = "; the band is the spread over the road seeds" if len(self.seeds) > 1 else ""
            out.append(_figure(self.sweep_png(m), f"{m.upper()} against speed",
                               f"{_e(label)} against speed, per damper{extra}{band}."))
        out.append("</div>")
        out.append(self._metric_table())
        if len(self.dampers) > 1:
            out.append(self._diff_table())
        out.append(self._peak_table())
        return "".join(out)

    def _metric_table(self) -> str:
        head = ["damper", "speed [km/h]"]
        for m in METRICS:
            h, unit, _ = METRIC_HEAD.get(m, (m, "", 1.0))
            head.append(f"{_e(h)} [{_e(unit)}]")
            if m == "dva":
                head.append("ISO 2631-1 comfort (DVA)")
        rows, cls = [], []
        for d in self.dampers:
            for i, v in enumerate(self.speeds):
                row, c = [_e(d), _kmh(v)], ["", ""]
                for m in METRICS:
                    sc = METRIC_HEAD.get(m, (m, "", 1.0))[2]
                    x = float(self.vals[m][d][i])
                    row.append(_g(x * sc))
                    c.append("")
                    if m == "dva":
                        row.append(_e(iso2631.comfort_class(x)))
                        c.append(_comfort_cls(x) + " l")
                rows.append(row)
                cls.append(c)
        mean = f", mean over {len(self.seeds)} road seeds" if len(self.seeds) > 1 else ""
        approx = [d for d in self.dampers if (self.r.approximate or {}).get(d)]
        ap = (" Approximate (linearised spectral) values: " + ", ".join(_e(d) for d in approx)
              + ".") if approx and self.r.method == "spectral" else ""
        t = _table(head, rows, left=2, cls_rows=cls,
                   caption=f"Every metric per damper and speed{mean} (results.csv has every "
                           f"simulation).{ap}")
        legend = '<dl class="legend">' + "".join(
            f"<dt>{_e(METRIC_HEAD[m][0])}</dt><dd>{_e(METRIC_NOTE[m])}</dd>"
            for m in METRICS if m in METRIC_NOTE) + (
            f"<dt>comfort</dt><dd>ISO 2631-1 Annex C reaction to the DVA (overlapping ranges "
            f"give two); below {COMFORT_LIMIT} m/s²: not uncomfortable</dd>") + "</dl>"
        return "<h3>All metrics</h3>" + _fold(t, len(rows), "Table of all metrics") + legend

    def _diff_table(self) -> str:
        head = ["damper", "speed [km/h]"] + [
            f"Δ{METRIC_HEAD[m][0]} [%]" for m in MEANING]
        rows, cls = [], []
        for d in self.dampers[1:]:
            diffs = {m: self.diff(m, d) for m in MEANING}
            for i, v in enumerate(self.speeds):
                row, c = [_e(d), _kmh(v)], ["", ""]
                for m in MEANING:
                    x = float(diffs[m][i])
                    row.append(_pct(x).replace(" %", ""))
                    c.append("good" if x < -100 * EQUAL_TOL else "bad" if x > 100 * EQUAL_TOL
                             else "")
                rows.append(row)
                cls.append(c)
        t = _table(head, rows, left=2, cls_rows=cls,
                   caption=f"Difference against the reference {_e(self.ref)}, "
                           f"100 (damper − {_e(self.ref)}) / {_e(self.ref)}; negative (green) is "
                           "lower, i.e. better, for all four.")
        return "<h3>Differences between dampers</h3>" + _fold(t, len(rows), "Differences")

    def _peak_table(self) -> str:
        head = ["metric", "damper", "peak", "unit", "at speed [km/h]", "lowest", "at speed [km/h]"]
        rows = []
        for m in METRICS:
            h, unit, sc = METRIC_HEAD[m]
            for d in self.dampers:
                x = self.vals[m][d]
                if not np.isfinite(x).any():
                    rows.append([_e(h), _e(d), "n/a", _e(unit), "", "n/a", ""])
                    continue
                i, j = int(np.nanargmax(x)), int(np.nanargmin(x))
                rows.append([_e(h), _e(d), _g(x[i] * sc), _e(unit), _kmh(self.speeds[i]),
                             _g(x[j] * sc), _kmh(self.speeds[j])])
        t = _table(head, rows, left=2, caption="Highest and lowest value of each metric over the "
                                               "speeds, and where they occur.")
        return "<h3>Peaks</h3>" + _fold(t, len(rows), "Peaks", limit=80)

    # ............................................................ pareto
    def sec_pareto(self) -> str:
        if self.folder is None:
            return ""
        p = self.folder / PARETO_CSV
        fig = self._folder_png(PARETO_FIG, must_be_fresh=False)
        if not p.is_file() and fig is None:
            return ""
        out = []
        if fig is not None:
            out.append('<div class="figs">' + _figure(
                fig, "Pareto front of the designs",
                "The designs and their non-dominated (Pareto) front.") + "</div>")
        if p.is_file():
            self.used_files.add(PARETO_CSV)
            try:
                with open(p, newline="", encoding="utf-8") as fh:
                    rows = [r for r in csv.reader(fh) if r]
                if not rows:
                    raise ValueError("empty file")
            except (OSError, ValueError, UnicodeDecodeError, csv.Error) as e:
                out.append(f'<p class="note">{PARETO_CSV} could not be read: '
                           f"{_e(str(e).splitlines()[0] if str(e) else type(e).__name__)}</p>")
            else:
                head, data = rows[0], rows[1:]
                body = [[_g(c, 5) if _is_float(c) else _e(c) for c in r] for r in data]
                t = _table([_e(h) for h in head], body, left=1,
                           caption=f"The {len(data)} non-dominated designs ({PARETO_CSV}): "
                                   "no other design is better in every objective.")
                out.append(_fold(t, len(body), "Non-dominated designs"))
            if self.csv_mtime is not None and p.stat().st_mtime_ns < self.csv_mtime - 60e9:
                out.append(f'<p class="note">{PARETO_CSV} is older than results.csv: it may come '
                           "from an earlier run.</p>")
        return "".join(out)

    # ............................................................ study file
    def sec_study(self) -> str:
        text = None
        if self.folder is not None and (self.folder / "study.toml").is_file():
            text = (self.folder / "study.toml").read_text(encoding="utf-8")
        if text is None:
            import tomli_w

            from .results import _clean

            text = tomli_w.dumps(_clean(self.study.source))
        note = ("<p>The resolved study of this run (study.toml in the output folder, every "
                "default written out): <code>ridelab run study.toml</code> reproduces it.")
        src_method = (self.study.source.get("run") or {}).get("method", self.study.method)
        if src_method != self.r.method:
            note += (f" The run overrode run.method = \"{_e(src_method)}\" with "
                     f"<code>--method {_e(self.r.method)}</code>.")
        return note + "</p><pre>" + _e(text) + "</pre>"

    def sec_other_figures(self) -> str:
        """Every other PNG of the folder, so that no figure of the run is left out."""
        if self.folder is None:
            return ""
        from . import plots

        known = set(plots.SWEEP_FILES.values()) | {plots.DAMPER_FILE, plots.ROAD_FILE, PARETO_FIG}
        out = []
        for p in sorted(self.folder.glob("*.png")):
            if p.name in known or p.name.startswith("."):
                continue
            data = self._folder_png(p.name, must_be_fresh=False)
            if data is not None:
                out.append(_figure(data, p.name, _e(p.name)))
        return ('<div class="figs">' + "".join(out) + "</div>") if out else ""


def _is_float(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


__all__ = ["write_report", "build_report", "REPORT_FILE"]
