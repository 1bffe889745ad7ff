"""Model-free simulator, oracles and loop (lqgame.modelfree): deterministic checks.

Budget: about 15 s on the 2-core reference machine. The property tests (random
games, hypothesis) are in tests/property/test_modelfree.py.
"""

from __future__ import annotations

import dataclasses
import inspect
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import lqgame
from lqgame import examples, modelfree
from lqgame.game import unfolded
from lqgame.leaders import LEADER_UPDATES
from lqgame.loop import MODEL_BASED, MODEL_FREE, loop_options
from lqgame.modelfree import (
    EstimationConfig,
    Oracle,
    PolicyNotCertified,
    SampleBudgetExhausted,
    Simulator,
    tail_ratio,
)
from lqgame.modelfree.oracles import DEFAULT_TAIL_TOL
from lqgame.modelfree.solve import FIRST_START_MAX_HORIZON, LEADER_STEPS, RolloutOracle
from lqgame.policy import O_matrix, U_matrix, V_matrix, closed_loop, state_matrix, value_matrix

from ..conftest import rel


def _pair(game, scale=0.5):
    """A pair off the equilibrium: ``L = scale L*`` and the follower's exact best response."""
    L = scale * lqgame.solve_gare(game).L
    return lqgame.solve_follower_riccati(game, L).K, L


class RecordingSimulator(Simulator):
    """A simulator that remembers the initial states it drew (for exact finite-sample references)."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.drawn = []

    def initial_states(self, count):
        x0 = super().initial_states(count)
        self.drawn.append(x0)
        return x0


# ------------------------------------------------------------------ simulator
def test_rollout_cost_and_gram_equal_the_finite_horizon_sums(case1):
    K, L = _pair(case1)
    sim = Simulator(case1, seed=1)
    x0 = sim.initial_states(5)
    T = 40
    out = sim.rollout(K[None], L[None], x0, T)
    A = closed_loop(case1, K, L)
    M = case1.Q + K.T @ case1.R1 @ K - L.T @ case1.R2 @ L
    x, J, G = x0.copy(), np.zeros(5), np.zeros((3, 3))
    for _ in range(T):
        J += np.einsum("ja,ab,jb->j", x, M, x)
        G += x.T @ x / 5
        x = x @ A.T
    assert np.allclose(out.cost[0], J, rtol=1e-12, atol=0)
    assert np.allclose(out.gram[0], G, rtol=1e-12, atol=0)
    assert np.isclose(out.energy[0, -1], np.mean(np.sum(x * x, axis=1)), rtol=1e-12)
    assert out.transitions == 5 * T and sim.transitions == 5 * T


def test_first_action_offsets_enter_the_dynamics_and_the_cost(case1):
    K, L = _pair(case1)
    sim = Simulator(case1, seed=2)
    x0 = sim.initial_states(3)
    d1 = np.array([[0.3]]).repeat(3, 0)[None]
    d2 = np.array([[-0.2]]).repeat(3, 0)[None]
    out = sim.rollout(K[None], L[None], x0, 1, offset1=d1, offset2=d2)
    u1 = x0 @ K.T + 0.3
    u2 = x0 @ L.T - 0.2
    J = (
        np.einsum("ja,ab,jb->j", x0, case1.Q, x0)
        + np.einsum("ja,ab,jb->j", u1, case1.R1, u1)
        - np.einsum("ja,ab,jb->j", u2, case1.R2, u2)
    )
    x1 = x0 @ case1.A.T - u1 @ case1.B1.T - u2 @ case1.B2.T
    assert np.allclose(out.cost[0], J, rtol=1e-13)
    assert np.isclose(out.energy[0, 1], np.mean(np.sum(x1 * x1, axis=1)), rtol=1e-13)


def test_divergent_pairs_are_flagged_without_overflow(scalar):
    sim = Simulator(scalar, seed=0)
    x0 = sim.initial_states(4)
    K = np.array([[[0.0]], [[-2.0]]])  # closed loops 0.9 and 2.9
    L = np.zeros((2, 1, 1))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = sim.rollout(K, L, x0, 2000)
    assert out.diverged.tolist() == [False, True]
    assert np.all(np.isfinite(out.cost[0])) and np.all(np.isnan(out.cost[1]))
    assert tail_ratio(out)[1] == np.inf and tail_ratio(out)[0] < 1e-100
    assert out.transitions < 2 * 4 * 2000  # the divergent pair stopped early


def test_mirrored_simulator_negates_the_cost_and_swaps_the_players(case1):
    K, L = _pair(case1)
    sim = Simulator(case1, seed=3)
    x0 = sim.initial_states(6)
    a = sim.rollout(K[None], L[None], x0, 50)
    b = sim.mirrored().rollout(L[None], K[None], x0, 50)
    assert np.allclose(b.cost, -a.cost, rtol=1e-12)
    assert np.allclose(b.gram, a.gram, rtol=1e-12)
    assert sim.mirrored().m1 == case1.m2 and sim.transitions == 600


# ------------------------------------------------------------------ discount and cross terms
def _cross_game(seed: int, n: int = 3, m1: int = 1, m2: int = 2, beta: float = 0.8) -> lqgame.LQGame:
    """A game with a discount and cross terms, unfolded from a certified random Nash game."""
    base = lqgame.random_game(seed, n, m1, m2, "nash")
    rng = np.random.default_rng(seed + 1000)
    S1, S2 = 0.3 * rng.standard_normal((n, m1)), 0.2 * rng.standard_normal((n, m2))
    return unfolded(base, S1=S1, S2=S2, discount=beta)


def _pair_error(res, star) -> float:
    """``||(K, L) - (K*, L*)||_F / ||(K*, L*)||_F``."""
    return rel(
        np.concatenate([res.K.ravel(), res.L.ravel()]), np.concatenate([star.K.ravel(), star.L.ravel()])
    )


def test_nature_simulates_the_undiscounted_game_as_given_and_observes_its_cross_terms():
    """The trajectories follow the user's ``A, B1, B2``; the cost has the cross terms; the weights are b^t."""
    g = _cross_game(7)
    star = lqgame.solve_gare(g)
    K, L = star.K, star.L
    sim = Simulator(g, seed=1)
    x0 = sim.initial_states(4)
    T, b = 30, g.discount
    out = sim.rollout(K[None], L[None], x0, T, discount=b)
    A = g.A - g.B1 @ K - g.B2 @ L  # undiscounted, unfolded
    x, J, G, E = x0.copy(), np.zeros(4), np.zeros((3, 3)), []
    for t in range(T):
        u1, u2 = x @ K.T, x @ L.T
        c = np.einsum("ja,ab,jb->j", x, g.Q, x) + np.einsum("ja,ab,jb->j", u1, g.R1, u1)
        c = c - np.einsum("ja,ab,jb->j", u2, g.R2, u2)
        c = c + 2 * np.einsum("ja,ab,jb->j", x, g.S1, u1) + 2 * np.einsum("ja,ab,jb->j", x, g.S2, u2)
        J += b**t * c
        G += b**t * x.T @ x / 4
        E.append(b**t * np.mean(np.sum(x * x, axis=1)))
        x = x @ A.T
    assert np.allclose(out.cost[0], J, rtol=1e-12, atol=0)
    assert np.allclose(out.gram[0], G, rtol=1e-12, atol=0)
    assert np.allclose(out.energy[0, :T], E, rtol=1e-12)
    # the mirrored view observes minus the same cost, the cross terms included
    m = sim.mirrored().rollout(L[None], K[None], x0, T, discount=b)
    assert np.allclose(m.cost, -out.cost, rtol=1e-12)


@pytest.mark.parametrize("estimator", ["zeroth-order", "q-function"])
def test_estimates_on_a_discounted_game_with_cross_terms_are_the_users_gradients(estimator):
    """Large budget (2000 states). Stated tolerances: natural gradients 1e-6 relative (measured at most
    3.5e-8), E and O 1e-10 (measured 4e-13), the Euclidean gradient 10 sqrt(2/N) and the cost 5 sqrt(2/N)
    (the error of ``Y_hat``, as in the undiscounted test above)."""
    g = _cross_game(7)
    star = lqgame.solve_gare(g)
    L = 0.9 * star.L
    K = lqgame.solve_follower_riccati(g, L).K + 0.05 * star.K  # off the best response: U != 0
    N = 2000
    oracle = Oracle(
        Simulator(g, seed=3), np.random.default_rng(4), estimator=estimator, states=N, discount=0.8
    )
    eK, eL = oracle.estimate(K, L, "K"), oracle.estimate(K, L, "L")
    NK, NL = lqgame.natural_gradients(g, K, L)
    GK, GL = lqgame.gradients(g, K, L)
    X, f = value_matrix(g, K, L), g.folded()
    assert rel(eK.natural_gradient, NK) < 1e-6 and rel(eL.natural_gradient, NL) < 1e-6
    assert rel(eK.E, f.R1 + f.B1.T @ X @ f.B1) < 1e-10 and rel(eL.O, O_matrix(g, X, leader="L")) < 1e-10
    assert rel(eK.gradient, GK) < 10 * np.sqrt(2 / N) and rel(eL.gradient, GL) < 10 * np.sqrt(2 / N)
    assert abs(eK.cost / lqgame.cost(g, K, L) - 1) < 5 * np.sqrt(2 / N)
    # the certificate is on the discounted energy: (b rho^2)^T with rho that of A - B1 K - B2 L
    assert eK.discount == 0.8 and eK.tail <= oracle.tail_tol


@pytest.mark.parametrize(
    "leader, update, estimator",
    [
        ("L", "natural-gradient", "zeroth-order"),
        ("L", "quasi-newton", "q-function"),
        ("K", "natural-gradient", "q-function"),
    ],
)
def test_model_free_solve_reaches_the_saddle_point_of_a_discounted_game_in_the_users_coordinates(
    leader, update, estimator
):
    g = _cross_game(9)  # L0 = 0 and K0 = 0 both admissible
    star = lqgame.solve_gare(g)
    res = modelfree.solve(
        g, seed=2, leader=leader, update=update, estimation=modelfree.EstimationConfig(estimator=estimator)
    )
    assert res.converged, res.reason
    assert rel(res.X, star.X) < 1e-2 and _pair_error(res, star) < 1e-2
    leader_policy = res.history[0].L if leader == "L" else res.history[0].K
    assert not leader_policy.any()  # init="zero": zero in the user's inputs
    root = np.sqrt(g.discount)
    for it in res.history:  # the model's report: the discounted closed loop, the user's pair, the true X
        assert np.allclose(it.closed_loop, root * (g.A - g.B1 @ it.K - g.B2 @ it.L), rtol=1e-13, atol=1e-15)
        assert it.spectral_radius < 1 and rel(it.X, value_matrix(g, it.K, it.L)) < 1e-10


def test_a_game_unstable_undiscounted_but_stable_discounted_is_learned():
    """Discount 0.567: at the equilibrium the undiscounted closed loop has spectral radius 1.15, the
    discounted one 0.866."""
    base = lqgame.random_game(4, 3, 1, 1, "nash", psd_q=True)
    beta = (lqgame.solve_gare(base).spectral_radius / 1.15) ** 2
    g = unfolded(base, S1=0.2 * np.random.default_rng(4).standard_normal((3, 1)), discount=beta)
    star = lqgame.solve_gare(g)
    assert np.max(np.abs(np.linalg.eigvals(g.A - g.B1 @ star.K - g.B2 @ star.L))) > 1.1
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the weighted states never overflow
        res = modelfree.solve(g, seed=0)
    assert res.converged, res.reason
    assert _pair_error(res, star) < 1e-2
    assert all(it.spectral_radius < 1 for it in res.history)
    last = res.history[-1]
    assert (
        np.max(np.abs(np.linalg.eigvals(g.A - g.B1 @ last.K - g.B2 @ last.L))) > 1
    )  # undiscounted: unstable


def test_discount_annealing_composes_with_the_games_discount(case1):
    """Case 1 re-expressed with discount 0.9: the folded game is case 1, so K = 0 is not stabilizing for the
    discounted loop either, and the annealing (discounts gamma on top of 0.9) must find a start."""
    g = unfolded(case1, discount=0.9)
    assert np.max(np.abs(np.linalg.eigvals(np.sqrt(0.9) * g.A))) > 1
    res = modelfree.solve(g, seed=0)
    star = lqgame.solve_gare(case1)  # the same K*, L* and X*
    assert res.converged, res.reason
    assert res.discounts and res.discounts[0] < 1
    assert _pair_error(res, star) < 1e-2 and rel(res.X, star.X) < 1e-2


def test_the_loop_refuses_an_oracle_that_weights_by_another_discount():
    g = _cross_game(7)
    oracle = Oracle(Simulator(g, seed=0), np.random.default_rng(0))  # discount 1: another objective
    with pytest.raises(lqgame.InvalidOptionError, match=r"oracle: expected the game's discount 0\.8"):
        RolloutOracle(g, oracle, loop_options(MODEL_FREE))


def test_simulator_rejects_bad_input(case1):
    sim = Simulator(case1)
    with pytest.raises(lqgame.InvalidOptionError, match="K: expected a stack"):
        sim.rollout(np.zeros((1, 3)), np.zeros((1, 1, 3)), np.zeros((2, 3)), 5)
    with pytest.raises(lqgame.InvalidOptionError, match="horizon"):
        sim.rollout(np.zeros((1, 1, 3)), np.zeros((1, 1, 3)), np.zeros((2, 3)), 0)
    with pytest.raises(lqgame.InvalidOptionError, match="discount"):
        sim.rollout(np.zeros((1, 1, 3)), np.zeros((1, 1, 3)), np.zeros((2, 3)), 5, discount=1.5)


# ------------------------------------------------------------------ oracles
@pytest.mark.parametrize("estimator", ["zeroth-order", "q-function"])
def test_natural_gradients_and_curvatures_match_the_model(case1, estimator):
    """Stated tolerance: 1e-4 relative for the natural gradients, 1e-8 for E and O (defaults)."""
    K, L = _pair(case1)
    Kp = K + 0.1 * lqgame.solve_gare(case1).K  # off the best response, so that U != 0
    X = value_matrix(case1, Kp, L)
    oracle = Oracle(Simulator(case1, seed=4), np.random.default_rng(5), estimator=estimator)
    eK = oracle.estimate(Kp, L, "K")
    eL = oracle.estimate(Kp, L, "L")
    assert rel(eK.natural_gradient, 2 * U_matrix(case1, Kp, L, X)) < 1e-4
    assert rel(eL.natural_gradient, 2 * V_matrix(case1, Kp, L, X)) < 1e-4
    assert rel(eK.E, case1.R1 + case1.B1.T @ X @ case1.B1) < 1e-8
    assert rel(eL.O, O_matrix(case1, X, leader="L")) < 1e-8
    assert eK.tail <= oracle.tail_tol and eK.discarded == 0


def test_zeroth_order_gradient_is_the_gradient_of_the_sampled_objective(case1):
    """With common states the estimate is grad Tr(X S) for the sample covariance S of those states.

    ``grad_K Tr(X S) = 2 U Y_S`` with ``Y_S = A Y_S A' + S``: checked to 1e-4 with only 12 states.
    """
    K, L = _pair(case1)
    Kp = K + 0.1 * lqgame.solve_gare(case1).K
    sim = RecordingSimulator(case1, seed=6)
    est = Oracle(sim, np.random.default_rng(7)).estimate(Kp, L, "K")
    x0 = sim.drawn[-1]
    S = x0.T @ x0 / len(x0)
    A = closed_loop(case1, Kp, L)
    Y_S = lqgame.linalg.solve_state_lyapunov(A, S)
    exact = 2 * U_matrix(case1, Kp, L, value_matrix(case1, Kp, L)) @ Y_S
    assert rel(est.gradient, exact) < 1e-4
    assert rel(est.Y, Y_S) < 1e-6


def test_cost_and_state_matrix_estimates_converge_with_the_number_of_states(case1):
    """Large budget: 20000 states. Stated tolerance 5 sqrt(2/N) for f (x0'Xx0 has relative standard
    deviation at most sqrt(2) when X >= 0), and 10 sqrt(2/N) for Y (its error is amplified along the slow
    modes)."""
    K, L = _pair(case1)
    N = 20_000
    sim = Simulator(case1, seed=8)
    out = sim.rollout(K[None], L[None], sim.initial_states(N), 400)
    assert abs(out.cost.mean() / lqgame.cost(case1, K, L) - 1) < 5 * np.sqrt(2 / N)
    assert rel(out.gram[0], state_matrix(case1, K, L)) < 10 * np.sqrt(2 / N)


def test_horizon_bias_is_of_the_order_of_the_energy_left(case1):
    """Finite-horizon bias: the relative error of the natural gradient is at most 10 x the tail ratio."""
    K, L = _pair(case1)
    V = V_matrix(case1, K, L, value_matrix(case1, K, L))
    for T in (64, 128):
        oracle = Oracle(
            Simulator(case1, seed=9),
            np.random.default_rng(9),
            estimator="q-function",
            horizon=T,
            tail_tol=0.5,
        )
        est = oracle.estimate(K, L, "L")
        err = rel(est.natural_gradient, 2 * V)
        assert 0.05 * est.tail < err < 10 * est.tail + 1e-12


def test_destabilizing_perturbations_are_detected_and_never_averaged(scalar):
    """Closed loop 0.99: perturbations of radius 0.05 make it 1.04; the oracle must shrink the radius."""
    K = np.array([[-0.09]])  # A - B1 K = 0.99 with L = 0
    L = np.zeros((1, 1))
    oracle = Oracle(Simulator(scalar, seed=10), np.random.default_rng(11), radius=0.05)
    est = oracle.estimate(K, L, "K")
    assert abs(0.99 + 0.05) > 1  # the first radius did destabilize
    assert est.discarded >= 1 and est.radius < 0.05 * 1e-1
    assert oracle.discarded == est.discarded
    X = value_matrix(scalar, K, L)
    # what remains is the smoothing bias, of order (r / (1 - rho))^2 this close to the boundary
    assert rel(est.natural_gradient, 2 * U_matrix(scalar, K, L, X)) < 10 * (est.radius / (1 - 0.99)) ** 2


def test_unstable_pairs_are_not_certified(scalar):
    oracle = Oracle(Simulator(scalar, seed=12), np.random.default_rng(12))
    with pytest.raises(PolicyNotCertified, match=r"diverged|does not decay"):
        oracle.certify(np.array([[-0.2]]), np.zeros((1, 1)))  # closed loop 1.1
    with pytest.raises(PolicyNotCertified, match="max_horizon"):
        Oracle(Simulator(scalar), np.random.default_rng(0), max_horizon=256).certify(
            np.array([[-0.0995]]), np.zeros((1, 1))
        )  # 0.9995: too slow to certify


def test_the_budget_is_never_exceeded(case1):
    oracle = Oracle(Simulator(case1, seed=13), np.random.default_rng(13), max_transitions=20_000)
    K, L = _pair(case1)
    with pytest.raises(SampleBudgetExhausted, match="budget"):
        for _ in range(100):
            oracle.estimate(K, L, "K")
    assert oracle.transitions <= 20_000


# ------------------------------------------------------------------ the loop
def test_model_free_loop_reaches_the_gare_solution_on_zhang_case1(case1):
    star = lqgame.solve_gare(case1)
    res = modelfree.solve(case1, seed=0)
    assert isinstance(res, lqgame.Result) and all(isinstance(it, lqgame.Iterate) for it in res.history)
    assert res.converged, res.reason
    assert rel(res.X, star.X) < 1e-2 and rel(np.hstack([res.K, res.L]), np.hstack([star.K, star.L])) < 1e-2
    assert all(it.spectral_radius < 1 for it in res.history)
    assert res.discounts and res.discounts[0] < 1  # K = 0 is not stabilizing: found by annealing
    assert res.samples == res.history[-1].samples <= modelfree.DEFAULT_MAX_SAMPLES


# ------------------------------------------------------------------ what tol bounds
def _in_units(game: lqgame.LQGame, D1=None, D2=None) -> lqgame.LQGame:
    """The same game with the inputs re-expressed, ``u1 = D1 u1'``, ``u2 = D2 u2'`` (``K' = D1^{-1} K``)."""
    D1 = np.eye(game.m1) if D1 is None else np.asarray(D1)
    D2 = np.eye(game.m2) if D2 is None else np.asarray(D2)
    return lqgame.LQGame(
        game.A, game.B1 @ D1, game.B2 @ D2, game.Q, D1 @ game.R1 @ D1, D2 @ game.R2 @ D2, game.Sigma
    )


def test_tol_bounds_the_distance_to_the_equilibrium_whatever_cond_O():
    """``ill_conditioned`` (cond(O*) = 77) and the same game in its original units (cond(O*) = 2.5).

    The natural-gradient leader contracts by 1 - 1/cond(O*) per iteration: it needs many more
    iterations and samples on the first, and stops within tol on both (measured: the pair's distance
    9.87e-4 after 499 iterations and 6.4e6 transitions, against 1.9e-2 after 309 iterations under the
    former rule on the relative natural gradient; the estimate of the distance was within 1 %).
    Stated tolerance: the distance at most 2 tol (the estimate is first order).
    """
    ill = examples.load("ill_conditioned")
    well = _in_units(ill, D2=np.diag([1.0, 10.0]))  # B2[:, 1] * 10, R2[1, 1] = 1: the units undone
    runs = {}
    for name, g in (("ill", ill), ("well", well)):
        star = lqgame.solve_gare(g)
        cond = np.linalg.cond(O_matrix(g, star.X, leader="L"))
        res = modelfree.solve(
            g, seed=0, max_iter=1000, estimation=modelfree.EstimationConfig(estimator="q-function")
        )
        assert res.converged, res.reason
        assert _pair_error(res, star) <= 2 * 1e-3, (name, cond)
        runs[name] = (cond, res)
    assert runs["ill"][0] > 50 > 5 > runs["well"][0]
    assert runs["ill"][1].iterations > 10 * runs["well"][1].iterations
    assert runs["ill"][1].samples > 5 * runs["well"][1].samples


def test_a_budget_that_cond_O_exhausts_first_is_reported():
    g = examples.load("ill_conditioned")
    res = modelfree.solve(
        g, seed=0, estimation=modelfree.EstimationConfig(estimator="q-function", max_samples=2_000_000)
    )
    assert not res.converged and res.reason.startswith("sample budget exhausted")
    assert res.history[-1].residual > 1e-3  # the distance it had reached, above tol
    short = modelfree.solve(
        g, seed=0, max_iter=50, estimation=modelfree.EstimationConfig(estimator="q-function")
    )
    assert not short.converged and short.reason.startswith(
        "max_iter=50 reached with estimated relative distance"
    )


@pytest.mark.parametrize("seed, follower", [(3, "natural-gradient"), (2, "quasi-newton")])
def test_the_followers_tolerance_bounds_its_distance_to_the_best_response(seed, follower):
    """A follower's problem with cond(E) = 58 (seed 3) and 566 (seed 2): player 1's first input in units 20
    times smaller. Measured, with follower_tol 1e-4: the natural-gradient follower at 9.9e-5 after 423
    iterations, the quasi-Newton one at 3.4e-8 after 3 (the former rule on the relative natural gradient
    stopped them at 7.7e-4 and 6.2e-4). Stated tolerance: 2 follower_tol."""
    g = _in_units(lqgame.random_game(seed, 2, 2, 1, "nash", psd_q=True), D1=np.diag([0.05, 1.0]))
    L = lqgame.solve_gare(g).L
    best = lqgame.solve_follower_riccati(g, L).K
    rng = np.random.default_rng(seed)
    M0 = best + 0.05 * np.linalg.norm(best) * rng.standard_normal(best.shape)
    oracle = Oracle(Simulator(g, seed=1), np.random.default_rng(2))
    answer = RolloutOracle(g, oracle, loop_options(MODEL_FREE, follower=follower)).respond(L, M0, 1e-4)
    assert answer.converged
    assert np.linalg.norm(answer.gain - best) <= 2e-4 * np.hypot(np.linalg.norm(best), np.linalg.norm(L))


def test_same_seed_same_result_bit_for_bit(scalar):
    a = modelfree.solve(scalar, seed=5)
    b = modelfree.solve(scalar, seed=5)
    c = modelfree.solve(scalar, seed=6)
    fields = ("K", "L", "X", "value", "residual", "O_min", "O_max", "samples", "value_estimate")
    assert len(a.history) == len(b.history)
    assert all(
        np.array_equal(getattr(x, f), getattr(y, f)) for x, y in zip(a.history, b.history) for f in fields
    )
    assert not np.array_equal(a.L, c.L) and c.converged


def test_k_leader_on_an_upper_value_game():
    game = examples.load("a2_only")
    star = lqgame.solve_gare(game)
    res = modelfree.solve(game, seed=1, leader="K")
    assert res.converged, res.reason
    assert rel(res.X, star.X) < 1e-2 and rel(res.K, star.K) < 1e-2


def test_sample_budget_stops_the_run(case1):
    full = modelfree.solve(case1, seed=0)
    budget = (full.history[0].samples + full.samples) // 2  # after the first iterate, before the end
    res = modelfree.solve(case1, seed=0, estimation=modelfree.EstimationConfig(max_samples=budget))
    assert not res.converged and "budget" in res.reason
    assert 1 <= len(res.history) < len(full.history) and res.samples <= budget
    with pytest.raises(SampleBudgetExhausted):
        modelfree.solve(
            case1, seed=0, estimation=modelfree.EstimationConfig(max_samples=full.history[0].samples // 2)
        )


def test_inadmissible_start_is_an_assumption_error(case1):
    # K0 = 0 is not admissible for the K-leader on Zhang's case: O^K_0 is indefinite (-0.9929 from the model)
    with pytest.raises(lqgame.AssumptionError, match="O_0 is not positive definite"):
        lqgame.solve(case1, leader="K", update="natural-gradient")
    with pytest.raises(
        lqgame.AssumptionError, match=r"O_0 is not positive definite \(smallest eigenvalue -0.99"
    ):
        modelfree.solve(case1, leader="K")


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(update="gradient"), "update"),
        (dict(follower="exact"), "follower"),
        (dict(tol=0), "tol"),
        (dict(max_iter=0), "max_iter"),
        (dict(seed=-1), "seed"),
        (dict(init=np.zeros((2, 3))), "init"),
    ],
)
def test_invalid_options_name_the_argument(case1, kw, match):
    with pytest.raises(lqgame.InvalidOptionError, match=match):
        modelfree.solve(case1, **kw)


def test_invalid_callback_is_refused_before_the_run(case1):
    with pytest.raises(lqgame.InvalidOptionError, match="callback: expected a callable"):
        modelfree.solve(case1, callback=3)


# ------------------------------------------------------------------ options (registry, shared rules, config)
def test_updates_are_the_registry_entries_marked_model_free_and_each_has_a_step():
    assert modelfree.UPDATES == tuple(n for n, r in LEADER_UPDATES.items() if r.model_free)
    assert modelfree.UPDATES == ("natural-gradient", "quasi-newton")
    assert set(LEADER_STEPS) == set(modelfree.UPDATES)


SHARED_OPTION_VALUES = (
    [
        ("tol", v)
        for v in (1e-8, np.float64(1e-8), 1, np.int64(1), 0, -1e-3, True, np.inf, np.nan, "1e-3", None)
    ]
    + [("step", v) for v in (None, 0.5, np.float32(0.5), 2, 0, -0.1, True, np.inf)]
    + [("max_iter", v) for v in (None, 10, np.int64(10), 0, -1, 2.0, True)]
    + [("follower_max_iter", v) for v in (5, np.int32(5), 0, 1.5, False)]
    + [("follower_tol", v) for v in (None, 1e-6, np.float64(1e-6), 0, -1e-6, True, np.inf)]
    + [("leader", v) for v in ("L", "K", "M", None, 1)]
)


@pytest.mark.parametrize("name, value", SHARED_OPTION_VALUES)
def test_shared_options_are_accepted_or_refused_as_by_lqgame_solve(name, value):
    def refused(mode):
        try:
            loop_options(mode, **{name: value})
        except lqgame.InvalidOptionError:
            return True
        return False

    assert refused(MODEL_FREE) == refused(MODEL_BASED), (name, value)


def test_the_two_solves_share_their_options_and_defaults_but_where_documented():
    """One options type and validator for both modes; the defaults that differ are the mode's (the
    docstrings say why: estimates meet a tolerance of 1e-3, and each iteration costs rollouts)."""
    mf, mb = inspect.signature(modelfree.solve).parameters, inspect.signature(lqgame.solve).parameters
    shared = set(mf) & set(mb)
    assert {"leader", "update", "follower", "step", "tol", "max_iter", "init", "check", "callback"} <= shared
    for name in shared - {"game"}:
        assert (
            mf[name].kind is inspect.Parameter.KEYWORD_ONLY
            and mb[name].kind is inspect.Parameter.KEYWORD_ONLY
        )
        if name in MODEL_FREE.defaults:
            assert (
                mf[name].default == MODEL_FREE.defaults[name]
                and mb[name].default == MODEL_BASED.defaults[name]
            )
        else:
            assert mf[name].default == mb[name].default, name
    assert loop_options(MODEL_FREE, max_iter=None).max_iter == 500


def test_estimation_options_are_one_object():
    params = inspect.signature(modelfree.solve).parameters
    assert "estimation" in params
    assert not {field.name for field in dataclasses.fields(EstimationConfig)} & set(params)


def test_an_estimation_config_gives_its_run_bit_for_bit(scalar):
    config = EstimationConfig(estimator="q-function", states=16, tail_tol=1e-9, max_samples=10**7)
    a = modelfree.solve(scalar, seed=3, estimation=config)
    b = modelfree.solve(scalar, seed=3, estimation=EstimationConfig(**dataclasses.asdict(config)))
    assert a.converged and a.estimator == "q-function"
    assert len(a.history) == len(b.history) and a.samples == b.samples
    assert all(np.array_equal(p.L, q.L) and p.residual == q.residual for p, q in zip(a.history, b.history))


def test_a_model_option_given_to_the_model_free_loop_is_refused_by_name(case1):
    with pytest.raises(lqgame.InvalidOptionError, match=r"estimation: expected an EstimationConfig"):
        modelfree.solve(case1, estimation=dict(radius=1e-4))
    with pytest.raises(lqgame.InvalidOptionError, match="update"):
        modelfree.solve(case1, update="gradient")
    with pytest.raises(lqgame.InvalidOptionError, match="zeta: the model-free loop takes no zeta"):
        loop_options(MODEL_FREE, zeta=0.1)


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(estimator="x"), "estimator"),
        (dict(tail_tol=1.0), "tail_tol"),
        (dict(tail_tol=0), "tail_tol"),
        (dict(radius=-1), "radius"),
        (dict(horizon=0), "horizon"),
        (dict(max_horizon=2.5), "max_horizon"),
        (dict(states=True), "states"),
        (dict(directions=0), "directions"),
        (dict(exploration=np.inf), "exploration"),
        (dict(max_samples=0), "max_samples"),
    ],
)
def test_estimation_config_is_validated_when_built(kw, match):
    with pytest.raises(lqgame.InvalidOptionError, match=match):
        EstimationConfig(**kw)


def test_estimation_config_normalizes_numbers_and_documents_its_defaults():
    c = EstimationConfig(radius=np.float64(1e-4), states=np.int64(12))
    assert type(c.radius) is float and type(c.states) is int
    d = EstimationConfig()
    assert (d.estimator, d.horizon, d.max_horizon, d.radius, d.states, d.directions) == (
        "zeroth-order",
        None,
        8192,
        1e-5,
        None,
        None,
    )
    assert (d.exploration, d.tail_tol, d.max_samples, d.common_states, d.orthogonal) == (
        1.0,
        1e-8,
        modelfree.DEFAULT_MAX_SAMPLES,
        True,
        True,
    )


def test_capped_horizon_is_restored(case1):
    oracle = Oracle(Simulator(case1, seed=0), np.random.default_rng(0))
    with oracle.capped_horizon(128):
        assert oracle.max_horizon == 128
    assert oracle.max_horizon == 8192
    fixed = Oracle(Simulator(case1, seed=0), np.random.default_rng(0), horizon=256)
    with fixed.capped_horizon(128):
        assert fixed.max_horizon == 256  # a fixed horizon is never capped


def test_import_lqgame_does_not_import_modelfree_and_modelfree_is_light():
    code = (
        "import sys, lqgame; assert 'lqgame.modelfree' not in sys.modules; import lqgame.modelfree; "
        "bad = [m for m in ('matplotlib', 'rerun', 'hypothesis', 'tqdm', 'control') if m in sys.modules]; "
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


# Found by the thorough property profile: A - B2 L0 is stable but barely (spectral radius 0.9986), so the zero
# follower start was certified with horizon 8192 and its first best response spent the whole 5e7 budget
# (converged=False after 0 leader iterations). The first warm start is now used only if certified within
# FIRST_START_MAX_HORIZON steps; otherwise discount annealing finds a well-damped one.
SLOW_START_GAME = lqgame.LQGame(
    A=[
        [0.4391908737675184, 0.05737010451617448, -0.17963227301231277],
        [0.19680288294647047, 0.22484693284727345, 0.5999749361263781],
        [-0.4242451661391585, 0.528090003256858, -0.6377633667392344],
    ],
    B1=[
        [-0.030360248094143682, -0.3181236896075963],
        [0.03748666505096948, 1.1908274173966629],
        [-0.9705707665830746, -0.8918984731845656],
    ],
    B2=[[-0.3933311283815615], [0.6531660404334232], [0.1536358097128555]],
    Q=[
        [0.6386191441053487, 0.13475436722231116, -0.026856739155111605],
        [0.13475436722231116, 0.8341130906047682, -0.07786723574884027],
        [-0.026856739155111605, -0.07786723574884027, 0.5083298873244373],
    ],
    R1=[[1.614412244757607, 0.1537734589322186], [0.1537734589322186, 1.7746016142508245]],
    R2=[[0.768177768972087]],
)
SLOW_START_L0 = [[1.0326863819624124, 0.12221650857218758, -0.2105513693828877]]


def test_a_barely_stable_zero_follower_start_is_annealed_not_run_to_the_budget():
    g, L0 = SLOW_START_GAME, np.array(SLOW_START_L0)
    assert 0.998 < np.max(np.abs(np.linalg.eigvals(g.A - g.B2 @ L0))) < 1.0
    res = modelfree.solve(g, seed=0, init=L0)
    star = lqgame.solve_gare(g)
    assert res.converged, res.reason
    assert res.discounts, "the barely stable start should have gone through discount annealing"
    assert res.samples < 5e6
    assert rel(res.X, star.X) < 1e-2 and rel(res.L, star.L) < 1e-2
    assert max(it.horizon for it in res.history) <= FIRST_START_MAX_HORIZON


# Found by the thorough property profile: at this admissible L0 the follower's state cost Q - L0'R2L0 has
# eigenvalue -4 and its best response has closed-loop spectral radius 0.9969, so rollouts must be thousands of
# steps long; with the default budget the run returns converged=False ("sample budget exhausted") after 0
# leader iterations (the model-based solve needs 6). It must fail that way, never claim success.
SLOW_RESPONSE_GAME = lqgame.LQGame(
    A=[
        [-1.2511813786241417, 0.784428527297401, -0.36007724535112917],
        [0.2051548782890562, 0.16558518364888777, -0.40482590873361096],
        [-0.3818960786492538, 0.4194279572150379, -0.025866192501036167],
    ],
    B1=[
        [1.1908274173966629, -0.9705707665830746],
        [-0.8918984731845656, -0.3933311283815615],
        [0.6531660404334232, 0.1536358097128555],
    ],
    B2=[[-0.49847583831206677], [0.03264924596524263], [-0.8216773712390163]],
    Q=[
        [0.18842421677807397, -1.1710642969315919, 0.6644070714488477],
        [-1.1710642969315919, -0.07187822979434044, 0.6632113711595493],
        [0.6644070714488477, 0.6632113711595493, 1.2485898998627243],
    ],
    R1=[[5.882958079848345, 2.317188838051983], [2.317188838051983, 10.354147572436213]],
    R2=[[0.7316070930731587]],
)
SLOW_RESPONSE_L0 = [[2.295648111680532, -0.37589840003123043, -0.24650186754284625]]


def test_a_barely_stable_best_response_exhausts_the_budget_and_says_so():
    g, L0 = SLOW_RESPONSE_GAME, np.array(SLOW_RESPONSE_L0)
    assert lqgame.solve_follower_riccati(g, L0).spectral_radius > 0.995
    with pytest.raises(SampleBudgetExhausted, match="sample budget exhausted"):
        modelfree.solve(g, seed=0, init=L0, estimation=modelfree.EstimationConfig(max_samples=5_000_000))


def test_a_best_response_too_slow_for_max_horizon_is_named_not_called_unstable():
    """At L0 the follower's state cost ``Q - L0'R2L0 = c < 0`` keeps the state alive: its best response has
    closed loop ``a_b = 0.995`` (slower than the open loop 0.9; ``p = a/a_b - 1``, ``c = p (1 - a a_b)``), and
    in one state every sampled tail is ``a_b^(2T)`` exactly, so the best response is certified from
    ``T = 1838`` steps on: never within ``max_horizon = 1024``, always within 4096. The first run stops at the
    start naming the horizon (it said the follower's problem "appears to have no stabilizing solution")."""
    a, closed = 0.9, 0.995
    c = (a / closed - 1.0) * (1.0 - a * closed)
    g = lqgame.LQGame(A=[[a]], B1=[[1.0]], B2=[[0.0]], Q=[[1.0]], R1=[[1.0]], R2=[[1.0]])
    L0 = np.array([[np.sqrt(1.0 - c)]])
    rho = lqgame.solve_follower_riccati(g, L0).spectral_radius
    assert rho ** (2 * 1024) > DEFAULT_TAIL_TOL > rho ** (2 * 2048)
    with pytest.raises(
        lqgame.AssumptionError,
        match=r"not certified as stabilizing within max_horizon=1024\).*may have no stabilizing solution, "
        r"or a best response whose closed loop decays too slowly to be certified within max_horizon=1024",
    ):
        modelfree.solve(g, seed=3, init=L0, estimation=EstimationConfig(max_horizon=1024))
    assert modelfree.solve(g, seed=3, init=L0, estimation=EstimationConfig(max_horizon=4096)).converged


def test_a_large_follower_gain_does_not_hide_the_leaders_error():
    """Regression (thorough profile, seed 2532713296): with K* = 60 and L* = 0.17 the start's L, 21 % from
    L*, was 8e-4 of the pair's norm, and the run reported convergence at iteration 0 (tol 1e-3); the
    leader's own distance is now bounded too. Here the zeroth-order estimators' bias holds the leader
    1 % from L*, and the run says so."""
    g = lqgame.LQGame(
        A=[[92.91437161]],
        B1=[[1.52243636]],
        B2=[[-0.35820616, 1.57619423]],
        Q=[[-140.61972605]],
        R1=[[0.03847168]],
        R2=[[10.94066672, -0.90108181], [-0.90108181, 14.40156175]],
        Sigma=[[1.0]],
    )
    L0 = np.array([[0.06173346], [-0.19186685]])
    star = lqgame.solve_gare(g)
    res = modelfree.solve(
        g,
        seed=0,
        init=L0,
        update="natural-gradient",
        estimation=modelfree.EstimationConfig(estimator="zeroth-order"),
    )
    true = np.linalg.norm(res.L - star.L) / np.linalg.norm(star.L)
    assert not res.converged and res.reason.startswith("max_iter")
    assert res.history[-1].residual > 1e-3 and 0.5 < true / res.history[-1].residual < 2
    assert np.linalg.norm(L0 - star.L) / np.linalg.norm(star.L) > 0.2 > 10 * true


def test_zeroth_order_estimate_on_a_slowly_decaying_game():
    """Found by the thorough profile (seed 993832118): n = 3, spectral radius 0.963, ||X|| = 48.

    The two-point estimate missed the model's natural gradient by 5e-4 to 2e-3 relative over seeds 0-4.
    The cause is the smoothing bias, ``O(r^2)`` with the cost's third derivative as its constant: a tenth
    of the radius leaves a hundredth of the error, and Richardson's combination of ``r`` and ``r/2``
    on the same states and directions cancels it (docs/findings.md).
    """
    g = lqgame.load_game(Path(__file__).parent / "data" / "zeroth_order_inaccurate_game.json")
    K = np.array([[0.500668778692085, -1.0704911102390033, -0.6404051174775651],
                  [0.45646259044289905, -1.8217689405908088, -1.9156752051546606]])  # fmt: skip
    L = np.array([[-0.11930691796869806, -0.10393022921009717, 0.8649748768961698],
                  [-0.05765354263392284, 0.4979166392984715, 0.4224108048101946]])  # fmt: skip
    NK, _ = lqgame.natural_gradients(g, K, L)

    def estimate(radius):
        oracle = Oracle(
            Simulator(g, seed=0), np.random.default_rng(0), estimator="zeroth-order", radius=radius
        )
        return oracle.estimate(K, L, "K").natural_gradient

    def error(N):
        return np.linalg.norm(N - NK) / np.linalg.norm(NK)

    full, half, tenth = estimate(1e-5), estimate(5e-6), estimate(1e-6)
    assert 0.005 < error(tenth) / error(full) < 0.02  # the bias falls like r^2
    assert error((4 * half - full) / 3) <= 1e-5
