"""``ridelab weigh`` on a run's crossings.csv: one crossing chosen with ``--select``.

Issue 14: "ridelab weigh already reports the same metrics for a measured signal, so a
measured bus crossing a hump and its simulation can be set side by side".  Found by the
new-user trial: crossings.csv (a text ``damper`` column, every crossing stacked) was
refused by weigh, with or without ``--column``, and nothing said how to pick a crossing.
"""
import csv
import json

import pytest
from click.testing import CliRunner

from ridelab.cli import main

STUDY = """
[road]
random = false
[[road.event]]
type = "round-top"
at_m = 20.0
length_m = 3.7
height_m = 0.075
[[damper]]
name = "linear"
type = "linear"
c_s0 = 6000.0
[speeds]
list_kmh = [10, 20]
"""


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("weigh_crossings")
    (d / "s.toml").write_text(STUDY, encoding="utf-8")
    r = CliRunner().invoke(main, ["run", str(d / "s.toml"), "--out", str(d / "out"), "-q",
                                  "--no-figures"])
    assert r.exit_code == 0, r.output
    return d / "out"


def _weigh(*args):
    return CliRunner().invoke(main, ["weigh", *map(str, args)])


def test_a_selected_crossing_weighs_to_the_runs_metrics(run_dir):
    text = (run_dir / "results.csv").read_text(encoding="utf-8").splitlines()
    rows = {r["speed_kmh"]: r for r in csv.DictReader(text)}
    for v in ("10", "20"):
        r = _weigh(run_dir / "crossings.csv", "--select", "damper=linear", "--select",
                   f"speed_kmh={v}", "--select", "seed=1", "--column", "seat_accel_m_s2",
                   "--json")
        assert r.exit_code == 0, r.output
        out = json.loads(r.output)
        # results.csv and crossings.csv both hold 9 significant digits: the history's
        # rounding (5e-9 relative per sample) moves the weighted metrics far less than 1e-7
        for key, col in (("a_w", "dva_m_s2"), ("vdv", "vdv_m_s1_75"), ("mtvv", "mtvv_m_s2")):
            assert out[key] == pytest.approx(float(rows[v][col]), rel=1e-7), (v, key)


@pytest.mark.parametrize("args,message", [
    ((), "weighed one at a time with --select COLUMN=VALUE"),
    (("--select", "damper=other"), "no row with damper = other"),
    (("--select", "dampr=linear"), "no column 'dampr' to select rows by"),
    (("--select", "damper"), "--select 'damper': must be COLUMN=VALUE"),
])
def test_bad_selections_are_one_line(run_dir, args, message):
    r = _weigh(run_dir / "crossings.csv", *args, "--column", "seat_accel_m_s2")
    assert r.exit_code == 2
    assert message in r.output and len(r.output.strip().splitlines()) == 1, r.output
