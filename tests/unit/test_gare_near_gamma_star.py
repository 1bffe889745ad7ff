"""The GARE near an H-infinity level's ``gamma*``, where its solution grows and doubles resolve it poorly.

``ac3``'s full-information game just above its ``gamma*`` (about 0.92493 to 0.9255) has a stabilizing GARE
solution of norm ``~6e5`` whose equation is so ill-conditioned that Newton's refinement ends at a rounding
floor of ``~1e-3`` relative. There a solve once missed the fixed acceptance residual ``1e-8`` by rounding
alone (``1.6e-8`` at ``0.9249632285581032``, ``7.8e-9`` one float lower), and the failure was reported as
a certified "no stabilizing solution", although the symplectic pencil was ``0.22`` clear of the unit
circle. These tests hold the three parts of the fix: the acceptance takes the rounding of the residual's
own evaluation, a failed solve with a clear pencil and an invertible ``U1`` is unresolved, and the solve's
error estimate is honest against a 60-digit reference.
"""

from __future__ import annotations

import numpy as np
import pytest

from lqgame import UnresolvedError, riccati, solve_gare, systems
from lqgame.errors import AssumptionError
from lqgame.hinf.level import _level_game, level_test
from lqgame.linalg import FAILS, HOLDS

from ..reference import dare_newton

#: levels in the band just above ac3's full-information gamma*: the first two are one float apart
BAND = (0.9249632285581032, 0.924963228558103, 0.92496, 0.92497)


def _game(gamma: float):
    return _level_game(systems.load("ac3"), gamma, "full")[0]


@pytest.mark.parametrize("gamma", BAND)
def test_a_clear_pencil_is_never_reported_as_no_solution(gamma):
    """Each level either solves, or says the solution exists and was not reached: never "no solution"."""
    try:
        sol = solve_gare(_game(gamma))
    except AssumptionError as exc:
        assert isinstance(exc, UnresolvedError) and "has a stabilizing solution" in str(exc)
    else:
        assert sol.spectral_radius < 1


@pytest.mark.parametrize("gamma", BAND[1:])
def test_the_floor_estimate_is_the_size_of_the_true_error(gamma):
    """Where the solve ends at its floor, the error it reports is within a factor 4 of the distance to the
    stabilizing solution computed in 60 digits (the level test widens its margins by the estimate)."""
    game = _game(gamma).folded()
    sol = solve_gare(game)
    B, R = riccati._stacked(game)
    X = dare_newton(game.A, B, game.Q, R, X0=sol.X, digits=60, steps=10)
    error = np.linalg.norm(sol.X - X) / np.linalg.norm(X)
    assert sol.floor is not None and error <= 4.0 * sol.floor


def test_a_failed_refinement_with_an_invertible_U1_is_unresolved(monkeypatch):
    """With every refinement made to fail, a game whose pencil is clear and whose ``U1`` is well
    conditioned raises UnresolvedError saying the solution exists (no certified AssumptionError)."""

    def fail(*_):
        raise riccati._RefinementFailed("made to fail")

    monkeypatch.setattr(riccati, "_refine_gare", fail)
    with pytest.raises(UnresolvedError, match=r"has a stabilizing solution.*made to fail"):
        solve_gare(_game(1.5))


def test_the_widened_acceptance_needs_a_floor_and_a_clear_pencil():
    """A residual above ``RESIDUAL_RTOL`` is accepted only at a refinement's floor and within the rounding
    of its evaluation: a settled refinement (no floor) with the same residual is rejected."""
    game = _game(0.92497).folded()
    sol = solve_gare(game)
    B, R = riccati._stacked(game)
    KL = np.vstack([sol.K, sol.L])
    rounding = riccati._gare_residual_rounding(game, B, R, sol.X, KL)
    assert rounding > 10 * riccati.RESIDUAL_RTOL  # near gamma*, the fixed 1e-8 is below the rounding
    residual = 0.5 * rounding
    assert riccati._accepted(game, B, R, sol.X, KL, residual, floor=1e-3)
    assert not riccati._accepted(game, B, R, sol.X, KL, residual, floor=None)
    assert not riccati._accepted(game, B, R, sol.X, KL, 2.0 * rounding, floor=1e-3)


def test_the_level_test_does_not_decide_what_the_error_of_X_hides():
    """In the band the O^L margin is ``~1e-8`` relative while ``X`` is known to ``~1e-3``: the test is
    unresolved there, and decided on both sides of the band."""
    plant = systems.load("ac3")
    for gamma in BAND[1:]:
        t = level_test(plant, gamma, information="full")
        assert t.verdict not in (HOLDS, FAILS), (gamma, t.reason)
    assert level_test(plant, 0.9249, information="full").verdict == FAILS
    assert level_test(plant, 0.93, information="full").verdict == HOLDS
