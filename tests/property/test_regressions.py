"""Failures of the thorough profile whose examples the properties cannot carry (they draw with ``data``).

Each game was drawn by the property named in its test (seed and commit in the comment beside the property's
corrected tolerance) and saved with :func:`lqgame.save_game`; the start is the one the property drew.
"""

from pathlib import Path

import numpy as np

import lqgame
from lqgame import solve

from .. import error_model as em
from .test_calculus import _derivative, _unit, _value_noise, check_hessian, check_one_sided_saddle
from .test_leaders import MAX_ITER, _check_run
from .test_metamorphic import check_scaling
from .test_modelfree import check_loop_on_a_discounted_game

DATA = Path(__file__).parent / "data"


def test_L_leader_on_an_ill_scaled_game_quasi_newton():
    """``||A|| = 250``: rounding moves X* and the iterates by more than a fixed ``1e-8`` of ``||X*||``, and
    the p.s.d. comparisons allow what the error model says."""
    game = lqgame.load_game(DATA / "leader_tol_game.json")
    start = np.array([[22.18092740191266, -15.1974875003651], [-249.46261036001638, 171.85468702157323]])
    result = solve(game, leader="L", update="quasi-newton", init=start, max_iter=MAX_ITER)
    star = result.report.gare
    assert em.gare_error(game, star.X) > 1e-8 * np.linalg.norm(star.X, 2)  # beyond a fixed 1e-8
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
    """cond(R + B'X*B) = 4.1e4: an error in X* moves the gains by that factor more."""
    game = lqgame.load_game(DATA / "scaling_gains_game.json")
    star = lqgame.solve_gare(game)
    # the gains' rounding bound exceeds a fixed 1e-8 of their size (cond(R + B'X*B) = 4.1e4)
    assert em.gare_gain_error(game, star.X, em.gare_error(game, star.X)) > 1e-8 * np.linalg.norm(star.L, 2)
    check_scaling(game, "L", "natural-gradient", 1e-3, np.zeros((game.m2, game.n)))


def test_scaling_where_the_update_amplifies_rounding():
    """Thorough profile, seed 407811898: the runs 2e-11 apart at iteration 5 and 3.2e-8 at 36, beyond the
    fixed drift of 1.4e-8; a start moved by 1e-10 grows 326 times over those iterations."""
    game = lqgame.load_game(DATA / "scaling_growth_game.json")
    start = np.array(
        [
            [0.2159879068722032, -0.5362990701725167],
            [5.025149995410446, -16.127072553176866],
            [-1.445453702183284, 4.378247834848704],
        ]
    )
    check_scaling(game, "L", "natural-gradient", 1e-3, start)


def test_scaling_where_folding_rounds_the_state_cost():
    """Thorough profile, seed 2855029305: Q = -1.3e7 and S2 = 2947 fold to a game with X* = 0.54; the scaled
    and unscaled X* 8.7e-9 apart, beyond the fixed 1e-9, within the folding's rounding (4e-7)."""
    game = lqgame.load_game(DATA / "scaling_folding_game.json")
    check_scaling(game, "L", "natural-gradient", 1e-3, np.array([[4544.072525042373]]))


def test_hessian_where_two_difference_quotients_agree_by_chance():
    """Thorough profile, seed 3961549032: the second difference 0.8012461, the formula 0.8012485.

    The Richardson estimates at steps 3.9e-3 and 9.8e-4 agreed to 4e-11 while both were 2.4e-6 off, the
    first by truncation, the second by rounding (noise 2e-13 in g, amplified 12.5/h^2 by the stencil); the
    old bound, their disagreement plus a tenth of the noise over h^2, said 5e-8. The bound now adds the
    stencil's amplification and the step before's disagreement, and must cover the actual error.
    """
    game = lqgame.load_game(DATA / "hessian_fd_game.json")
    check_hessian(game, "K", np.random.default_rng(28651), discard=lambda ok, why: ok)
    star = lqgame.assumption_report(game).gare
    H = lqgame.hessian_value_function(game, star.X, star.Y, leader="K")
    mirrored = game.mirrored()

    def h(K):  # the K-leader's value, as check_hessian evaluates it
        return -float(np.sum(lqgame.solve_follower_riccati(mirrored, K).X * game.Sigma))

    rng = np.random.default_rng(28651)
    noise = _value_noise(game, star.K, star.L, star.X)
    for _ in range(2):
        E = _unit(rng, star.K.shape)
        fd, err = _derivative(h, star.K, E, 2, 0.01575780138295454, noise)
        formula = float(E.ravel() @ H @ E.ravel())
        assert abs(fd - formula) <= err <= 1e-4 * abs(formula), (fd, err, formula)


def test_one_sided_saddle_on_a_game_whose_open_loop_terms_dwarf_X_star():
    """Thorough profile, seed 3971551536: an (a2)-only game with ``||A|| = 2.5e5``, ``||K*|| = 3e5``.

    The identity ``X - X* = A'(X - X*)A + dP'E dP`` missed by 4.2e-4 against a rounding allowance of 6.7e-9:
    ``solve_gare``'s ``X*`` was 9e-4 from the 60-digit solution, its Newton refinement stopped early by a
    floor test that the open-loop terms (``||A'X*A|| = 9.4e10``) fooled
    (``tests/unit/test_fast_kernels.py::test_gare_refinement_is_not_stopped_by_the_open_loop_scale``). With
    the library fixed the property holds unchanged, and the example is resolved, not discarded.
    """
    game = lqgame.load_game(DATA / "one_sided_saddle_game.json")
    resolved = []
    check_one_sided_saddle(
        game, "a2-only", np.random.default_rng(0), discard=lambda ok, why: resolved.append(ok) or ok
    )
    assert resolved == [True]


def test_model_free_follower_whose_best_response_decays_too_slowly_for_max_horizon():
    """Thorough profile, seed 2672434672: at the admissible L0 the follower's best response has closed loop
    0.99930, its energy reaching tail_tol = 1e-8 after 12745 steps (``||A^8192||_2^2 = 1.2e-5``). The
    follower's iterates stalled at 0.99895, where rollouts of max_horizon = 8192 steps stop certifying (the
    stalled iterate's energy after 8192 steps 2.1e-8), and the run said the follower's problem "appears to
    have no stabilizing solution"; it now stops naming the horizon, which the model confirms. (With
    max_horizon = 16384 and no sample budget it converged, 6.7e7 transitions.)"""
    game = lqgame.load_game(DATA / "modelfree_horizon_game.json")
    start = np.array([[-0.32971536005522295, 0.2223712592138256], [-0.2458009762460014, 0.07924446818504306]])
    assert lqgame.solve_follower_riccati(game, start).spectral_radius < 1  # the start is admissible
    assert check_loop_on_a_discounted_game(game, start, 0, "natural-gradient") in ("max_horizon", "sample")
