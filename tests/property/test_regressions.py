"""Failures of the thorough profile whose examples the properties cannot carry (they draw with ``data``).

Each game was drawn by the property named in its test (seed and commit in the comment beside the property's
corrected tolerance) and saved with :func:`lqgame.save_game`; the start is the one the property drew.
"""

from pathlib import Path

import numpy as np
import pytest

import lqgame
from lqgame import solve

from .test_calculus import check_hessian
from .test_leaders import MAX_ITER, _check_run, _min_eig, _tol
from .test_metamorphic import check_scaling

DATA = Path(__file__).parent / "data"


def test_L_leader_on_an_ill_scaled_game_quasi_newton():
    """``||A|| = 250``: an iterate above X* by more than the Lyapunov allowance, within the GARE's."""
    game = lqgame.load_game(DATA / "leader_tol_game.json")
    start = np.array([[22.18092740191266, -15.1974875003651], [-249.46261036001638, 171.85468702157323]])
    result = solve(game, leader="L", update="quasi-newton", init=start, max_iter=MAX_ITER)
    star = result.report.gare
    assert min(_min_eig(star.X - it.X) for it in result.history) < -_tol(
        game, star
    )  # the old allowance fails
    _check_run(game, "L", result)


def test_L_leader_on_an_ill_scaled_game_natural_gradient():
    game = lqgame.load_game(DATA / "leader_tol_game.json")
    start = np.array([[22.18036411643852, -15.20031518635529], [-249.4613525047003, 171.85881065124207]])
    result = solve(game, leader="L", update="natural-gradient", init=start, max_iter=MAX_ITER)
    _check_run(game, "L", result)


def test_scaling_on_a_long_natural_gradient_run():
    """1693 iterations: the scaled and unscaled runs drift 2.2e-8 apart by rounding near the end."""
    game = lqgame.load_game(DATA / "scaling_long_run_game.json")
    check_scaling(game, "L", "natural-gradient", 1e-3, np.zeros((game.m2, game.n)))


def test_scaling_with_an_ill_conditioned_gain_equation():
    """cond(R + B'X*B) = 4.1e4: the gains of the scaled game 1.2e-8 apart where the X's are 7.8e-11."""
    game = lqgame.load_game(DATA / "scaling_gains_game.json")
    scaled = lqgame.LQGame(
        game.A, game.B1, game.B2, 1e-3 * game.Q, 1e-3 * game.R1, 1e-3 * game.R2, game.Sigma
    )
    L, Ls = lqgame.solve_gare(game).L, lqgame.solve_gare(scaled).L
    assert np.linalg.norm(Ls - L) > 1e-8 * np.linalg.norm(L)  # the old fixed bound fails
    check_scaling(game, "L", "natural-gradient", 1e-3, np.zeros((game.m2, game.n)))


@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="open: the difference quotients' error estimate (5e-8) is below their actual error (2.4e-6, "
    "against a formula whose inputs are accurate to 3e-11) on this 2-state K-leader game with ||A|| = 90 "
    "and Q entries to -2362 (docs/findings.md)",
)
def test_hessian_where_the_difference_quotients_underestimate_their_error():
    """Thorough profile, seed 3961549032: the second difference 0.8012461, the formula 0.8012485."""
    game = lqgame.load_game(DATA / "hessian_fd_game.json")
    check_hessian(game, "K", np.random.default_rng(28651), discard=lambda ok: None)
