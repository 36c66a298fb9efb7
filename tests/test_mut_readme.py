"""The README's mutation scores are those of benchmarks/mutation.md (issue 17: README claims
backed by the benchmark beside its raw output)."""

from __future__ import annotations

import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[1]
HEADER = "| module | before | after |"


def score_table(path):
    lines = path.read_text(encoding="utf-8").splitlines()
    i = lines.index(HEADER)
    rows = []
    for ln in lines[i + 2:]:
        if not ln.startswith("|"):
            break
        rows.append([c.strip() for c in ln.strip("|").split("|")])
    return rows


def test_readme_scores_are_those_of_mutation_md():
    readme = score_table(ROOT / "README.md")
    bench = score_table(ROOT / "benchmarks" / "mutation.md")
    assert readme == bench and len(readme) >= 8
    modules = {r[0].split()[0].strip("`") for r in readme}
    assert {"damper", "vehicle", "road", "iso2631", "engine", "kernel", "pareto",
            "spectral"} <= modules
    for row in readme:                      # every "after" is a percentage
        assert re.search(r"\d+(\.\d+)? %", row[2]), row
