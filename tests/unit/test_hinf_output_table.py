"""The docs' output-feedback table renders its committed numbers, and those keep the theory's order.

``benchmarks/hinf_output_table.py`` computes ``benchmarks/hinf-output-table.json`` and renders
``docs/includes/hinf-output-table.md`` (included by ``docs/hinf.md``); rerunning it takes tens of
minutes, so this test reads the committed file: the page must be exactly its rendering, the file
must cover exactly the bundled systems that meet the output-feedback assumptions, and its numbers
must keep what the theory and the certificates require (the output-feedback level never below the
full-information one, every design's closed loop below its level by both norms, every SB10DD run
counted as certified only when both norms put its closed loop below the level).
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from lqgame import systems
from lqgame.hinf import standing_assumptions

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "benchmarks" / "hinf_output_table.py"
DATA = REPO / "benchmarks" / "hinf-output-table.json"
PAGE = REPO / "docs" / "includes" / "hinf-output-table.md"

pytestmark = pytest.mark.skipif(not SCRIPT.exists(), reason="not a source checkout")


@pytest.fixture(scope="module")
def data():
    return json.loads(DATA.read_text(encoding="utf-8"))


def _script():
    spec = importlib.util.spec_from_file_location("hinf_output_table", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_page_is_the_rendering_of_the_committed_numbers(data):
    assert PAGE.read_text(encoding="utf-8") == _script().markdown(data["rows"], data["meta"])
    assert "hinf-output-table.md" in (REPO / "docs" / "hinf.md").read_text(encoding="utf-8")


def test_the_table_covers_the_systems_that_meet_the_output_feedback_assumptions(data):
    expected = [
        n for n in systems.names() if standing_assumptions(systems.load(n), information="output").holds
    ]
    assert [r["name"] for r in data["rows"]] == expected


def test_the_numbers_keep_the_theorys_order_and_the_certificates(data):
    for r in data["rows"]:
        state, full, output, d = r["state"], r["full"], r["output"], r["design"]
        for b in (state, full, output):  # as narrow as asked, or ended at a band rounding cannot resolve
            assert b["converged"] or (b["unresolved_inside"] and "stops resolving" in b["reason"]), r["name"]
        assert full["gamma_lo"] <= output["gamma_hi"] and full["gamma_lo"] <= state["gamma_hi"], r["name"]
        assert d["gamma"] == pytest.approx(1.1 * output["gamma_hi"], rel=1e-15)
        assert d["norm_upper"] < d["gamma"] and d["ab13dd"] < d["gamma"] and d["rho"] < 1, r["name"]
        assert output["gamma_lo"] <= d["norm"], r["name"]  # no controller beats gamma*
        assert r["hinfsyn"]["norm_upper"] < r["hinfsyn"]["gamma"], r["name"]
        for factor, s in r["sb10dd"].items():
            gamma = float(factor) * output["gamma_hi"]
            if s.get("certified"):
                assert s["rho"] < 1 and s["norm_upper"] < gamma and s["ab13dd"] < gamma, (r["name"], factor)
            elif s["returned"] and "ab13dd" in s:
                assert max(s["norm_upper"], s["ab13dd"]) >= gamma, (r["name"], factor)
