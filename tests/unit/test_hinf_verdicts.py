"""The H-infinity level tests judged against the rounding of their own computation (issue 23, item 6).

Each condition of a level's test (the curvature conditions, ``X >= 0``, the closed loops, the output
coupling) gets a :class:`lqgame.linalg.Margin`: a test holds, certainly fails, or is not resolved at this
scale. The searches take ``gamma_lo`` only from a level that certainly fails and ``gamma_hi`` only from one
that holds; an unresolved level is kept aside, never a bound, and named where it stays inside the bracket.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from lqgame import systems
from lqgame.hinf import level_test, optimal_level, output_level_test
from lqgame.hinf import optimal as optimal_module
from lqgame.hinf.level import spectral_margin
from lqgame.linalg import FAILS, HOLDS, UNRESOLVED


def test_ac5_coupling_within_its_rounding_is_not_a_lower_bound():
    """On main the bracket's lower end was this level, 'failing' by a coupling margin of 3.47e-10 beside a
    rounding of 5.7e-10; it is unresolved, kept aside, and the bracket's ends are certain."""
    plant = systems.load("ac5")
    t = output_level_test(plant, 1.6500441042830594)
    assert t.verdict == UNRESOLVED and t.failed == "coupling" and not t.passes
    assert 0 < t.coupling_margin < t.rounding and "not resolved at this scale" in t.reason
    opt = optimal_level(plant, information="output")
    assert opt.lo_test.verdict == FAILS and opt.hi_test.verdict == HOLDS
    assert opt.lo_test.coupling_margin < -opt.lo_test.rounding
    assert opt.gamma_lo < 1.6500441042830594 < opt.gamma_hi
    # which levels the search tries, and so which of them land in the unresolved band, follows the
    # machine's rounding in the last digits; that every one lies inside the bracket, unresolved, does not
    assert opt.converged
    for u in opt.unresolved:
        assert opt.gamma_lo < u.gamma < opt.gamma_hi and u.verdict == UNRESOLVED and u.failed == "coupling"
    if opt.unresolved:
        assert "not resolved at this scale inside it: gamma = 1.6500" in opt.reason


def test_spectral_margin_three_ways():
    inside, outside = np.diag([0.5, 0.9]), np.diag([0.5, 1.1])
    assert spectral_margin(inside, 1.0)[1].verdict == HOLDS
    assert spectral_margin(outside, 1.0)[1].verdict == FAILS
    # a Jordan block at 1 - 1e-9: its eigenvalue is ill-conditioned, the margin within its rounding
    jordan = np.array([[1 - 1e-9, 1.0], [0.0, 1 - 1e-9 - 1e-12]])
    rho, margin = spectral_margin(jordan, 2.0)
    assert margin.verdict == UNRESOLVED and 1 - rho == pytest.approx(1e-9, rel=1e-3)
    assert margin.value < margin.rounding  # its stability radius, about 1e-18, below the rounding
    # near-defective but far from the circle: the stability radius resolves what first order cannot
    assert spectral_margin(np.array([[0.5, 1.0], [0.0, 0.5 + 1e-13]]), 2.0)[1].verdict == HOLDS
    # the same radius, well-conditioned: resolved
    assert spectral_margin(np.diag([1 - 1e-9, 0.5]), 1.0)[1].verdict == HOLDS


def test_every_level_test_carries_a_verdict():
    toy = systems.load("toy")
    assert level_test(toy, 2.0).verdict == HOLDS and level_test(toy, 2.0).rounding is None
    low = level_test(toy, 1.0)
    assert low.verdict == FAILS and not low.passes
    he4 = systems.load("he4")
    assert [output_level_test(he4, g).verdict for g in (3.0, 1.7)] == [HOLDS, FAILS]


@dataclass(frozen=True)
class _Fake:
    """A level test whose verdict is given: fails below the band, holds above, unresolved inside."""

    gamma: float
    verdict: str

    @property
    def passes(self):
        return self.verdict == HOLDS

    @property
    def failed(self):
        return None if self.passes else "a2"

    @property
    def reason(self):
        return f"fake {self.verdict}"

    margin = None


def _banded(monkeypatch, centre: float, half_width: float):
    def tester(plant, information, tol):
        def run(g):
            if g > centre * (1 + half_width):
                return _Fake(g, HOLDS)
            return _Fake(g, FAILS if g < centre * (1 - half_width) else UNRESOLVED)

        return run

    monkeypatch.setattr(optimal_module, "_tester", tester)


def test_a_narrow_unresolved_band_is_bracketed_by_certain_ends(monkeypatch):
    centre = 1.3
    _banded(monkeypatch, centre, 3e-7)
    opt = optimal_level(systems.load("toy"))
    assert opt.converged and opt.lo_test.verdict == FAILS and opt.hi_test.verdict == HOLDS
    assert opt.gamma_lo < centre < opt.gamma_hi and opt.unresolved
    assert all(u.verdict == UNRESOLVED for u in opt.unresolved)


def test_a_band_wider_than_rtol_ends_the_bracket_unconverged(monkeypatch):
    centre = 1.3
    _banded(monkeypatch, centre, 1e-4)
    opt = optimal_level(systems.load("toy"), rtol=1e-6)
    assert not opt.converged and "the bracket ends where rounding stops resolving" in opt.reason
    assert opt.lo_test.verdict == FAILS and opt.hi_test.verdict == HOLDS
    assert opt.gamma_lo <= centre * (1 - 1e-4) and opt.gamma_hi >= centre * (1 + 1e-4)
    assert opt.gamma_hi - opt.gamma_lo <= 2.1e-4 * centre  # the band, and no wider than it needs
