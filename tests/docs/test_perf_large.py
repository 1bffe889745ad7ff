"""The performance page's large-systems include is what `benchmarks/large.py report` makes of the run.

``make bench-large`` writes ``benchmarks/large.json`` and then ``docs/includes/perf-large.md`` from it;
nothing in the include is typed by hand. This test renders the committed JSON again and compares, and
checks that the run is whole and measured the sizes the page speaks of.
"""

from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
RUN = ROOT / "benchmarks" / "large.json"
INCLUDE = ROOT / "docs" / "includes" / "perf-large.md"


def test_the_include_is_rendered_from_the_committed_run():
    from benchmarks import large

    data = json.loads(RUN.read_text())
    assert INCLUDE.read_text(encoding="utf-8") == large.render(data), (
        "docs/includes/perf-large.md differs from benchmarks/large.json: run "
        "`.venv/bin/python benchmarks/large.py report benchmarks/large.json`"
    )


def test_the_committed_run_is_complete_and_reaches_n_2000():
    data = json.loads(RUN.read_text())
    assert data["complete"]
    measured = {
        (m["method"], m["n"]) for m in data["measurements"] if "median_s" in m and "scenario" not in m
    }
    for n in (1000, 2000):
        assert {("scipy", n), ("gare", n), ("solve", n)} <= measured
    assert {("gamma", 1000), ("gamma", 2000), ("gamma-scipy", 2000)} <= measured
