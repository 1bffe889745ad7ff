"""Followers: each against the exact best response; stabilizing, monotone, warm starts."""

import numpy as np
import pytest

import lqgame
from lqgame import best_response, solve_follower_riccati, solve_gare
from lqgame.followers import stabilizing_gain

from ..conftest import rel


def _indefinite_point(game):
    """The L* of Zhang's case 2: Q - L'R2L is indefinite there."""
    L = solve_gare(game).L
    assert np.linalg.eigvalsh(game.Q - L.T @ game.R2 @ L)[0] < 0
    return L


@pytest.mark.parametrize("method", ["quasi-newton", "natural-gradient"])
def test_policy_iterations_reach_the_maximal_solution(case2, method):
    L = _indefinite_point(case2)
    exact = solve_follower_riccati(case2, L)
    seen = []
    br = best_response(case2, L, method=method, tol=1e-12, max_iter=5000, callback=seen.append)
    assert br.converged and br.method == method
    assert rel(br.X, exact.X) < 1e-10 and rel(br.gain, exact.K) < 1e-9
    assert all(it.spectral_radius < 1 for it in seen)
    # NG and QN iterates decrease in the p.s.d. order (Theorems 6.1, 6.2)
    for a, b in zip(seen, seen[1:]):
        assert np.linalg.eigvalsh(a.X - b.X)[0] > -1e-12 * np.linalg.norm(a.X)


def test_quasi_newton_is_quadratic(case2):
    L = _indefinite_point(case2)
    exact = solve_follower_riccati(case2, L)
    seen = []
    best_response(case2, L, method="quasi-newton", tol=1e-14, callback=seen.append)
    err = [rel(it.gain, exact.K) for it in seen]
    big = [e for e in err if e > 1e-11]
    assert len(seen) < 15
    # quadratic: e_{k+1} <= C e_k^2 on the last steps
    for a, b in zip(big[-3:], big[-2:]):
        assert b < 10 * a**2 / max(big[-3], 1e-300) or b < 1e-6


@pytest.mark.parametrize("step", ["backtracking", "theory"])
def test_gradient_follower_small_game(scalar, step):
    L = np.array([[0.2]])
    exact = solve_follower_riccati(scalar, L)
    seen = []
    br = best_response(
        scalar, L, method="gradient", step_rule=step, tol=1e-9, max_iter=200_000, callback=seen.append
    )
    assert br.converged, br.reason
    assert br.step_rule == step
    assert rel(br.gain, exact.K) < 1e-7
    values = [it.value for it in seen]
    assert all(b <= a + 1e-14 * abs(a) for a, b in zip(values, values[1:]))  # f decreases
    assert all(it.spectral_radius < 1 for it in seen)


def test_gradient_follower_indefinite_cost(nash2):
    """A 2x2 game whose Q is indefinite: GD still reaches the maximal solution (Thm 6.3)."""
    L = 0.9 * solve_gare(nash2).L
    exact = solve_follower_riccati(nash2, L)
    br = best_response(nash2, L, method="gradient", tol=1e-9, max_iter=50_000)
    assert br.converged, br.reason
    assert rel(br.X, exact.X) < 1e-8


def test_warm_start_is_used_and_bad_warm_start_falls_back(case1):
    L = solve_gare(case1).L
    exact = solve_follower_riccati(case1, L)
    warm = best_response(case1, L, method="quasi-newton", warm_start=exact.K + 1e-6)
    assert warm.start == "warm" and warm.iterations <= 3
    bad = best_response(case1, L, method="quasi-newton", warm_start=np.full_like(exact.K, 1e3))
    assert bad.start in ("zero", "lqr") and bad.converged


def test_best_response_of_the_maximizer(nash2):
    s = solve_gare(nash2)
    for method in ("exact", "quasi-newton", "natural-gradient"):
        br = best_response(nash2, s.K, player="L", method=method, tol=1e-12)
        assert br.converged
        assert rel(br.gain, s.L) < 1e-9 and rel(br.X, s.X) < 1e-9


def test_max_iter_reports_not_converged(case2):
    br = best_response(case2, _indefinite_point(case2), method="natural-gradient", max_iter=2)
    assert not br.converged and "max_iter=2" in br.reason and br.iterations == 2


def test_unsolvable_follower_raises(nash2):
    # at L = 0 this game's follower Riccati equation has no stabilizing solution
    with pytest.raises(lqgame.NotStabilizingError):
        best_response(nash2, np.zeros((2, 2)), method="exact")


def test_not_stabilizable_follower_raises():
    A = np.diag([1.5, 0.2])
    with pytest.raises(lqgame.NotStabilizingError, match="stabilizable"):
        stabilizing_gain(A, np.array([[0.0], [1.0]]))


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        (dict(player="X"), "player"),
        (dict(method="newton"), "method"),
        (dict(step_rule="fast"), "step_rule"),
        (dict(tol=0.0), "tol"),
        (dict(max_iter=-1), "max_iter"),
    ],
)
def test_bad_options(scalar, kwargs, needle):
    with pytest.raises(lqgame.InvalidOptionError, match=needle):
        best_response(scalar, np.zeros((1, 1)), **kwargs)


def test_bad_policy_shape(scalar):
    with pytest.raises(lqgame.InvalidOptionError, match="shape"):
        best_response(scalar, np.zeros((2, 1)))


@pytest.mark.parametrize("method", ["gradient", "natural-gradient", "quasi-newton"])
def test_follower_without_a_minimizer_raises(method):
    # at L* of the (a2)-only example R1 + B1'XB1 < 0: f(., L*) has no minimizer; the iterative
    # followers must say so instead of stepping uphill until max_iter (seen once with the gradient one)
    g = lqgame.examples.load("a2_only")
    L = solve_gare(g).L
    with pytest.raises(lqgame.NotStabilizingError):
        best_response(g, L, method=method, max_iter=2000)


def test_the_maximizers_failure_is_worded_for_the_maximizer():
    # the maximizer's problem at K = 0: x = 0.25 x + 1 + x^2 / (0.5 - x) - ... has no real solution; the
    # follower runs on the mirrored game, but the message must name player 2's block and a maximizer
    g = lqgame.LQGame(A=[[0.5]], B1=[[1.0]], B2=[[1.0]], Q=[[1.0]], R1=[[1.0]], R2=[[0.5]])
    with pytest.raises(lqgame.NotStabilizingError) as info:
        best_response(g, np.zeros((1, 1)), player="L")
    message = str(info.value)
    assert "R2 - B2'XB2" in message and "no maximizer" in message
    assert "R1 + B1'XB1" not in message and "minimizer" not in message
