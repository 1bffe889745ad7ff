"""Discounted games and cross terms: the exact change of variables and every algorithm through it.

A game with discount ``b`` and cross terms ``S1``, ``S2`` has the objective
``sum_t b^t (x'Qx + u1'R1u1 - u2'R2u2 + 2x'S1u1 + 2x'S2u2)`` under ``x+ = A x - B1 u1 - B2 u2``. The
references here are computed without lqgame's folding: scipy's DARE with its own cross-term
argument ``s``, and the value of a pair of policies from the discounted Lyapunov equation of the
original stage cost.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

import lqgame
from lqgame import InvalidGameError, LQGame, random_game
from lqgame.game import unfolded

from ..conftest import rel


def _cross_game(seed: int, n: int = 4, m1: int = 2, m2: int = 1, beta: float = 0.9, kind: str = "nash"):
    """A game with a discount and cross terms whose folded form is a certified random game."""
    base = random_game(seed, n, m1, m2, kind)
    rng = np.random.default_rng(seed + 1000)
    S1 = 0.3 * rng.standard_normal((n, m1))
    S2 = 0.2 * rng.standard_normal((n, m2))
    return unfolded(base, S1=S1, S2=S2, discount=beta), base


def _scipy_gare(game: LQGame) -> np.ndarray:
    """The GARE of the original game, by scipy with its cross-term argument (no folding)."""
    root = np.sqrt(game.discount)
    B = -root * np.hstack([game.B1, game.B2])  # x+ = A x - B1 u1 - B2 u2, scaled by the discount
    R = sla.block_diag(game.R1, -game.R2)
    S = np.hstack([game.S1, game.S2])
    return sla.solve_discrete_are(root * game.A, B, game.Q, R, s=S)


def _original_value(game: LQGame, K, L) -> np.ndarray:
    """``X = b A_cl' X A_cl + M`` with the original stage cost ``M`` (cross terms unfolded by hand)."""
    A_cl = game.A - game.B1 @ K - game.B2 @ L
    M = game.Q + K.T @ game.R1 @ K - L.T @ game.R2 @ L
    M = M + game.S1 @ K + K.T @ game.S1.T + game.S2 @ L + L.T @ game.S2.T
    return sla.solve_discrete_lyapunov(np.sqrt(game.discount) * A_cl.T, M)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gare_with_cross_terms_and_discount_matches_scipy(seed):
    game, _ = _cross_game(seed)
    star = lqgame.solve_gare(game)
    X = _scipy_gare(game)
    # both are accurate to rounding here: measured 0.9e-15 to 2.1e-15 relative on seeds 0-5
    assert rel(star.X, X) < 1e-14
    # the gains: u = -(R + B'XB)^{-1}(B'XA + S') x in scipy's convention, with u1 = K x, u2 = L x here
    root = np.sqrt(game.discount)
    B = -root * np.hstack([game.B1, game.B2])
    R = sla.block_diag(game.R1, -game.R2)
    S = np.hstack([game.S1, game.S2])
    KL = -np.linalg.solve(R + B.T @ X @ B, B.T @ X @ (root * game.A) + S.T)
    assert rel(star.K, KL[: game.m1]) < 1e-10 and rel(star.L, KL[game.m1 :]) < 1e-10
    # X* is the value of (K*, L*) for the original cost
    assert rel(_original_value(game, star.K, star.L), star.X) < 1e-10


def test_folding_of_a_game_without_discount_or_cross_terms_is_the_identity():
    g = random_game(3, 3, 1, 1)
    assert g.is_standard and g.folded() is g
    P = np.ones((1, 3))
    assert g.folded_policy("K", P) is P and g.user_policy("L", P) is P


def test_the_folded_game_is_the_change_of_variables():
    game, base = _cross_game(4)
    f = game.folded()
    for name in ("A", "B1", "B2", "Q", "R1", "R2", "Sigma"):
        assert rel(getattr(f, name), getattr(base, name)) < 1e-12, name
    K, L = np.ones((game.m1, game.n)), np.ones((game.m2, game.n))
    assert rel(game.user_policy("K", game.folded_policy("K", K)), K) < 1e-15
    assert rel(game.user_policy("L", game.folded_policy("L", L)), L) < 1e-15


@pytest.mark.parametrize("seed", [5, 6])
def test_value_and_gradients_of_the_original_cost(seed):
    game, _ = _cross_game(seed)
    star = lqgame.solve_gare(game)
    rng = np.random.default_rng(seed)
    K = star.K + 0.02 * rng.standard_normal(star.K.shape)
    L = star.L + 0.02 * rng.standard_normal(star.L.shape)
    X = lqgame.value_matrix(game, K, L)
    assert rel(X, _original_value(game, K, L)) < 1e-10
    gK, gL = lqgame.gradients(game, K, L)

    def f(K_, L_):
        return float(np.sum(_original_value(game, K_, L_) * game.Sigma))

    h = 1e-6
    for G, which in ((gK, "K"), (gL, "L")):
        fd = np.zeros_like(G)
        for idx in np.ndindex(*G.shape):
            E = np.zeros_like(G)
            E[idx] = h
            plus = f(K + E, L) if which == "K" else f(K, L + E)
            minus = f(K - E, L) if which == "K" else f(K, L - E)
            fd[idx] = (plus - minus) / (2 * h)
        assert rel(G, fd) < 1e-6, which


@pytest.mark.parametrize(
    "leader, update, follower",
    [
        ("L", "quasi-newton", "exact"),
        ("L", "natural-gradient", "quasi-newton"),
        ("K", "quasi-newton", "exact"),
        ("K", "natural-gradient", "natural-gradient"),
        ("L", "gradient", "exact"),
    ],
)
def test_every_algorithm_reaches_the_saddle_point_in_the_users_coordinates(leader, update, follower):
    game, base = _cross_game(7, n=3, m1=1, m2=2, beta=0.8)
    star = lqgame.solve_gare(game)
    r = lqgame.solve(game, leader=leader, update=update, follower=follower, init="auto")
    assert r.converged, r.reason
    assert rel(r.X, star.X) < 1e-7 and rel(r.K, star.K) < 1e-6 and rel(r.L, star.L) < 1e-6
    # the same run on the folded game, mapped back, gives the same policies
    rb = lqgame.solve(base, leader=leader, update=update, follower=follower, init="auto")
    assert rel(game.folded_policy("K", r.K), rb.K) < 1e-6
    for it in r.history:  # every iterate in the user's coordinates and stabilizing for the discounted loop
        assert rel(lqgame.value_matrix(game, it.K, it.L), it.X) < 1e-8
        root = np.sqrt(game.discount)
        assert np.max(np.abs(np.linalg.eigvals(root * (game.A - game.B1 @ it.K - game.B2 @ it.L)))) < 1


def test_zero_start_is_zero_in_the_users_inputs():
    game, _ = _cross_game(8, n=3, m1=1, m2=1, beta=0.95)
    r = lqgame.solve(game, leader="L", update="quasi-newton", init="zero", check=False)
    assert np.array_equal(r.history[0].L, np.zeros((1, 3)))


def test_best_response_and_follower_riccati_in_the_users_coordinates():
    game, _ = _cross_game(9)
    star = lqgame.solve_gare(game)
    br = lqgame.best_response(game, star.L, method="quasi-newton")
    assert rel(br.gain, star.K) < 1e-8
    ex = lqgame.solve_follower_riccati(game, star.L)
    assert rel(ex.K, star.K) < 1e-8
    brL = lqgame.best_response(game, star.K, player="L", method="exact")
    assert rel(brL.gain, star.L) < 1e-8 and rel(brL.X, star.X) < 1e-8


def test_report_and_auto_start_with_a_discount():
    # the homotopy of init="auto" composes with the game's own discount
    game, base = _cross_game(10, n=3, m1=1, m2=1, beta=0.7, kind="a2-only")
    rep = lqgame.assumption_report(game)
    assert rep.point == lqgame.assumption_report(base).point == "upper-value"
    K0 = lqgame.auto_start(game, "K", rep)
    start = lqgame.admissibility(game, "K", K0, rep)
    assert start.admissible, start.reason
    r = lqgame.solve(game, leader="K", init=K0)
    assert r.converged and rel(r.X, rep.gare.X) < 1e-8


@pytest.mark.parametrize("seed, leader", [(8, "K"), (15, "L")])
def test_auto_start_from_the_other_leader_in_the_users_coordinates(seed, leader):
    """The other leader's best responses are the user's policies: the start is one of its run's iterates."""
    game, _ = _cross_game(seed, n=3, m1=1, m2=2, beta=0.8)
    rep = lqgame.assumption_report(game)
    shape = (game.m2 if leader == "L" else game.m1, game.n)
    assert not lqgame.admissibility(game, leader, np.zeros(shape), rep).admissible
    trace = []
    P = lqgame.auto_start(game, leader, rep, trace=trace)
    assert {p for p, _, _ in trace} == {"other-leader"} and len(trace) >= 2  # not the first iterate's
    it = lqgame.solve(game, leader="K" if leader == "L" else "L").history[int(trace[-1][1])]
    assert rel(P, it.L if leader == "L" else it.K) < 1e-12
    r = lqgame.solve(game, leader=leader, init=P)
    assert r.converged and rel(r.X, rep.gare.X) < 1e-8


@pytest.mark.parametrize("beta", [0.0, -0.5, 1.5, float("nan"), True, "0.9"])
def test_a_discount_outside_the_unit_interval_is_refused(beta):
    with pytest.raises(InvalidGameError, match=r"discount: expected a number in \(0, 1\]"):
        LQGame(A=[[0.9]], B1=[[1.0]], B2=[[0.5]], Q=[[1.0]], R1=[[1.0]], R2=[[4.0]], discount=beta)


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        (dict(S1=[[0.1, 0.2]]), r"S1: expected shape \(1, 1\)"),
        (dict(S2=[[np.inf]]), "S2: expected finite entries"),
        (dict(S1=[0.1]), "S1: expected a 2-D array"),
    ],
)
def test_bad_cross_terms_are_refused_naming_the_argument(kwargs, needle):
    with pytest.raises(InvalidGameError, match=needle):
        LQGame(A=[[0.9]], B1=[[1.0]], B2=[[0.5]], Q=[[1.0]], R1=[[1.0]], R2=[[4.0]], **kwargs)


def test_game_files_round_trip_the_new_keys(tmp_path):
    game, _ = _cross_game(11)
    path = tmp_path / "g.json"
    lqgame.save_game(game, path)
    back = lqgame.load_game(path)
    assert back == game and back.discount == game.discount
    plain = random_game(0, 2, 1, 1)
    assert set(plain.to_dict()) == {"A", "B1", "B2", "Q", "R1", "R2", "Sigma"}


def test_mirrored_game_swaps_the_cross_terms():
    game, _ = _cross_game(12)
    m = game.mirrored()
    assert np.array_equal(m.S1, -game.S2) and np.array_equal(m.S2, -game.S1) and m.discount == game.discount
    # the mirrored game's GARE is -X*
    assert rel(lqgame.solve_gare(m).X, -lqgame.solve_gare(game).X) < 1e-10
