"""A model without a seat (``quarter-2dof``) has no DVA: its outputs say so, not "nan".

Found by the new-user trial: ``ridelab run`` printed "peak nan at nan km/h" and "max DVA
nan m/s² is above 0.315 m/s²", the report concluded "DVA stays below 0.315 m/s² ... its
highest, n/a m/s² at nan km/h", and fig5_dva.png was an empty panel.
"""
import re

from click.testing import CliRunner

from ridelab.cli import main

STUDY = """
[vehicle]
model = "quarter-2dof"
m_s = 2000.0
[vehicle.front]
m_u = 250.0
k_s = 1e5
k_t = 1e6
c_t = 150.0
[[damper]]
name = "soft"
type = "linear"
c_s0 = 6000.0
[[damper]]
name = "firm"
type = "linear"
c_s0 = 12000.0
[speeds]
list_kmh = [20, 50]
"""


def test_quarter_2dof_run_has_no_dva_figure_and_no_nan_verdicts(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(STUDY, encoding="utf-8")
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["run", str(f), "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "nan" not in r.output, r.output
    assert "soft: no DVA (the model has no seat): comfort not judged" in r.output
    assert not (out / "fig5_dva.png").exists()
    for name in ("fig6_bva.png", "fig7_tdl.png", "fig8_sdd.png"):
        assert (out / name).exists(), name
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "not judged: the model has no seat" in html
    assert "nan km/h" not in html and "DVA stays below" not in html
    assert "DVA against speed" not in html


def test_quarter_2dof_conclusions_compare_only_the_metrics_it_has(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(STUDY, encoding="utf-8")
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["run", str(f), "--out", str(out), "-q", "--no-figures"])
    assert r.exit_code == 0, r.output
    html = (out / "report.html").read_text(encoding="utf-8")
    conclusions = re.sub(r"<[^>]+>", "", html[html.index('<section id="conclusions"'):
                                              html.index('<section id="run"')])
    assert "Ride comfort (DVA)" not in conclusions and "n/a m/s²" not in conclusions
    assert "Body acceleration (BVA)" in conclusions


def test_quarter_2dof_pareto_front_uses_the_body_acceleration(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(STUDY, encoding="utf-8")
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["run", str(f), "--out", str(out), "-q", "--no-figures"])
    assert r.exit_code == 0, r.output
    lines = (out / "pareto.csv").read_text(encoding="utf-8").splitlines()
    assert "bva_m_s2" in lines[0] and "dva_m_s2" not in lines[0], lines[0]
    # soft: lower BVA; firm: lower TDL and SDD (the report's conclusions of this study):
    # neither dominates, both are on the front (the front was empty with DVA all NaN)
    assert sorted(ln.split(",")[0] for ln in lines[1:]) == ["firm", "soft"]
