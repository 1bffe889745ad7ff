"""Every formula of the core by residual or finite differences (ERRATA 1-8, 13, 16)."""

import numpy as np
import pytest

import lqgame
from lqgame import (
    O_matrix,
    U_matrix,
    V_matrix,
    assumption_report,
    closed_loop,
    cost,
    follower_riccati_map,
    gradients,
    hessian_value_function,
    natural_gradients,
    solve_follower_riccati,
    solve_gare,
    state_matrix,
    value_matrix,
)
from lqgame.linalg import is_stabilizable, solve_state_lyapunov, solve_value_lyapunov
from lqgame.policy import stage_cost_matrix

from ..conftest import comparison_lemma_2_residuals, rel


def test_lyapunov_residuals(case2):
    rng = np.random.default_rng(0)
    for n in (1, 3, 12, 40):
        A = rng.standard_normal((n, n))
        A *= 0.97 / max(abs(np.linalg.eigvals(A)))
        M = rng.standard_normal((n, n))
        M = M + M.T
        X = solve_value_lyapunov(A, M)
        assert rel(A.T @ X @ A + M, X) < 1e-12
        np.testing.assert_array_equal(X, X.T)
        Y = solve_state_lyapunov(A, np.eye(n))
        assert rel(A @ Y @ A.T + np.eye(n), Y) < 1e-12


def test_value_and_state_matrices(case1):
    s = solve_gare(case1)
    K, L = 1.1 * s.K, 0.9 * s.L
    X = value_matrix(case1, K, L)
    A = closed_loop(case1, K, L)
    assert rel(A.T @ X @ A + stage_cost_matrix(case1, K, L), X) < 1e-12
    Y = state_matrix(case1, K, L)
    assert rel(A @ Y @ A.T + case1.Sigma, Y) < 1e-12
    assert cost(case1, K, L) == pytest.approx(np.trace(X @ case1.Sigma), rel=1e-14)


def test_value_matrix_refuses_unstable_pairs(scalar):
    with pytest.raises(lqgame.NotStabilizingError, match="not Schur"):
        value_matrix(scalar, np.array([[-2.0]]), np.array([[0.0]]))


def _fd_gradient(f, P, h):
    G = np.zeros_like(P)
    for idx in np.ndindex(P.shape):
        E = np.zeros_like(P)
        E[idx] = h
        G[idx] = (f(P + E) - f(P - E)) / (2 * h)
    return G


@pytest.mark.parametrize("name", ["case1", "case2", "nash2", "lower_value"])
def test_gradients_match_finite_differences(name, request):
    g = request.getfixturevalue(name)
    s = solve_gare(g)
    rng = np.random.default_rng(1)
    K = s.K + 0.05 * rng.standard_normal(s.K.shape)
    L = s.L + 0.05 * rng.standard_normal(s.L.shape)
    gK, gL = gradients(g, K, L)
    fdK = _fd_gradient(lambda P: cost(g, P, L), K, 1e-6)
    fdL = _fd_gradient(lambda P: cost(g, K, P), L, 1e-6)
    assert rel(gK, fdK) < 1e-6
    assert rel(gL, fdL) < 1e-6
    nK, nL = natural_gradients(g, K, L)
    Y = state_matrix(g, K, L)
    assert rel(nK @ Y, gK) < 1e-12 and rel(nL @ Y, gL) < 1e-12


def test_scalar_gare_by_hand(scalar):
    s = solve_gare(scalar)
    # 3.75 X^2 - 2.99 X - 4 = 0 (README of the examples)
    x = (2.99 + np.sqrt(2.99**2 + 60.0)) / 7.5
    assert s.X[0, 0] == pytest.approx(x, rel=1e-14)
    assert s.residual < 1e-14 and s.spectral_radius < 1


@pytest.mark.parametrize("name", ["case1", "case2", "nash2", "lower_value", "upper_value"])
def test_gare_is_the_stationary_stabilizing_point(name, request):
    g = request.getfixturevalue(name)
    s = solve_gare(g)
    assert s.residual < 1e-12
    assert s.spectral_radius < 1
    assert rel(value_matrix(g, s.K, s.L), s.X) < 1e-12
    # both partial natural gradients vanish (ERRATA 3/4)
    scale = np.linalg.norm(s.X) * (1 + np.linalg.norm(g.A))
    assert np.linalg.norm(U_matrix(g, s.K, s.L, s.X)) < 1e-11 * scale
    assert np.linalg.norm(V_matrix(g, s.K, s.L, s.X)) < 1e-11 * scale


def test_sign_of_B_does_not_change_the_gare(case1):
    s = solve_gare(case1)
    flipped = lqgame.LQGame(case1.A, -case1.B1, -case1.B2, case1.Q, case1.R1, case1.R2, case1.Sigma)
    assert rel(solve_gare(flipped).X, s.X) < 1e-12


def test_follower_riccati_solution(case2):
    s = solve_gare(case2)
    L = s.L
    assert np.linalg.eigvalsh(case2.Q - L.T @ case2.R2 @ L)[0] < 0  # indefinite state cost
    sol = solve_follower_riccati(case2, L)
    res = follower_riccati_map(case2, L, sol.X)
    assert np.linalg.norm(res) < 1e-12 * np.linalg.norm(sol.X)
    assert sol.spectral_radius < 1 and sol.E_min > 0
    assert rel(sol.X, s.X) < 1e-10 and rel(sol.K, s.K) < 1e-10  # at L*, the follower answers K*


def test_follower_solution_is_maximal(case2):
    # any stabilizing K gives X(K, L) >= X+ (the maximal solution is the min over K)
    L = solve_gare(case2).L
    sol = solve_follower_riccati(case2, L)
    rng = np.random.default_rng(3)
    for _ in range(5):
        K = sol.K + 0.1 * rng.standard_normal(sol.K.shape)
        X = value_matrix(case2, K, L)
        assert np.linalg.eigvalsh(X - sol.X)[0] > -1e-12 * np.linalg.norm(X)


def test_mirrored_follower_is_the_maximizer(nash2):
    s = solve_gare(nash2)
    m = nash2.mirrored()
    sol = solve_follower_riccati(m, s.K)  # player 2's best response to K*
    assert rel(sol.K, s.L) < 1e-10 and rel(-sol.X, s.X) < 1e-10


def test_O_matrices(nash2):
    s = solve_gare(nash2)
    g, X = nash2, s.X
    E1 = g.R1 + g.B1.T @ X @ g.B1
    O = g.R2 - g.B2.T @ X @ g.B2 + g.B2.T @ X @ g.B1 @ np.linalg.solve(E1, g.B1.T @ X @ g.B2)
    assert rel(O_matrix(g, X, leader="L"), O) < 1e-13
    E2 = g.R2 - g.B2.T @ X @ g.B2
    OK = E1 + g.B1.T @ X @ g.B2 @ np.linalg.solve(E2, g.B2.T @ X @ g.B1)
    assert rel(O_matrix(g, X, leader="K"), OK) < 1e-13


def test_key_identity_natural_gradient(nash2):
    """ERRATA 7: R_{L_j}(X_{j-1}) = V'(4 eta I - 4 eta^2 O) V."""
    g = nash2
    L0 = 0.5 * solve_gare(g).L  # L = 0 is not admissible here: Q is indefinite
    sol = solve_follower_riccati(g, L0)
    V = V_matrix(g, sol.K, L0, sol.X)
    O = O_matrix(g, sol.X)
    for eta in (0.1, 1 / (2 * np.linalg.eigvalsh(O)[-1]), 0.7):
        L1 = L0 + 2 * eta * V
        lhs = follower_riccati_map(g, L1, sol.X)
        rhs = V.T @ (4 * eta * np.eye(g.m2) - 4 * eta**2 * O) @ V
        assert rel(lhs, rhs) < 1e-10


def test_key_identity_quasi_newton(nash2):
    """ERRATA 8: the map is (4 eta - 4 eta^2) V'O^{-1}V, zero at eta = 1."""
    g = nash2
    L0 = 0.5 * solve_gare(g).L
    sol = solve_follower_riccati(g, L0)
    V = V_matrix(g, sol.K, L0, sol.X)
    O = O_matrix(g, sol.X)
    for eta in (0.25, 0.5, 1.0):
        L1 = L0 + 2 * eta * np.linalg.solve(O, V)
        lhs = follower_riccati_map(g, L1, sol.X)
        rhs = (4 * eta - 4 * eta**2) * V.T @ np.linalg.solve(O, V)
        assert np.linalg.norm(lhs - rhs) < 1e-10 * max(np.linalg.norm(V.T @ np.linalg.solve(O, V)), 1)


def test_comparison_lemma_1(nash2):
    """NG Comparison Lemma (a) and (b) hold as identities."""
    g = nash2
    rng = np.random.default_rng(5)
    s = solve_gare(g)
    K, L = s.K + 0.1 * rng.standard_normal(s.K.shape), s.L + 0.1 * rng.standard_normal(s.L.shape)
    Kh, Lh = s.K + 0.1 * rng.standard_normal(s.K.shape), s.L + 0.1 * rng.standard_normal(s.L.shape)
    X, Xh = value_matrix(g, K, L), value_matrix(g, Kh, Lh)
    A, Ah = closed_loop(g, K, L), closed_loop(g, Kh, Lh)
    dK, dL, dA = K - Kh, L - Lh, A - Ah
    U, V = U_matrix(g, K, L, X), V_matrix(g, K, L, X)
    a = (
        Ah.T @ (X - Xh) @ Ah
        + dK.T @ U
        + U.T @ dK
        - dK.T @ g.R1 @ dK
        + dL.T @ V
        + V.T @ dL
        + dL.T @ g.R2 @ dL
        - dA.T @ X @ dA
    )
    assert rel(a, X - Xh) < 1e-10
    Uh, Vh = U_matrix(g, Kh, Lh, Xh), V_matrix(g, Kh, Lh, Xh)
    b = (
        A.T @ (X - Xh) @ A
        + dK.T @ Uh
        + Uh.T @ dK
        + dK.T @ g.R1 @ dK
        + dL.T @ Vh
        + Vh.T @ dL
        - dL.T @ g.R2 @ dL
        + dA.T @ Xh @ dA
    )
    assert rel(b, X - Xh) < 1e-10


def test_comparison_lemma_2(nash2):
    """Comparison Lemma 2: X - X~ = A'(X - X~)A + R_L(X~) + (EK - F)'E^{-1}(EK - F)."""
    s = solve_gare(nash2)
    lemma, riccati_map, tol = comparison_lemma_2_residuals(nash2, 0.9 * s.L, 0.6 * s.L)
    assert lemma <= tol and riccati_map <= tol


def _g_value(game, L):
    return float(np.sum(solve_follower_riccati(game, L).X * game.Sigma))


@pytest.mark.parametrize("name", ["nash2", "case1", "lower_value"])
def test_hessian_of_g_matches_finite_differences(name, request):
    """ERRATA 16: d^2 g(L*)[E, E] = -2 <O* E, E Y*>."""
    g = request.getfixturevalue(name)
    s = solve_gare(g)
    H = hessian_value_function(g, s.X, s.Y, leader="L")
    rng = np.random.default_rng(7)
    for _ in range(3):
        E = rng.standard_normal(s.L.shape)
        E /= np.linalg.norm(E)
        h = 1e-4 * max(1.0, np.linalg.norm(s.L))
        fd = (_g_value(g, s.L + h * E) - 2 * _g_value(g, s.L) + _g_value(g, s.L - h * E)) / h**2
        formula = E.ravel() @ H @ E.ravel()
        assert formula == pytest.approx(fd, rel=1e-4)
    assert np.linalg.eigvalsh(H)[-1] < 0  # negative definite under (a1)


def test_hessian_of_h_for_the_K_leader(upper_value):
    g = upper_value
    s = solve_gare(g)
    H = hessian_value_function(g, s.X, s.Y, leader="K")
    m = g.mirrored()

    def h(K):
        return -_g_value(m, K)

    E = np.ones_like(s.K) / np.sqrt(s.K.size)
    step = 1e-4
    fd = (h(s.K + step * E) - 2 * h(s.K) + h(s.K - step * E)) / step**2
    assert E.ravel() @ H @ E.ravel() == pytest.approx(fd, rel=1e-4)
    assert np.linalg.eigvalsh(H)[0] > 0


@pytest.mark.parametrize("leader", ["L", "K"])
def test_hessian_size_limit_both_sides(nash2, monkeypatch, leader):
    """The dense Hessian is (m n)^2: built up to HESSIAN_MAX_ENTRIES, refused beyond with a clear message."""
    from lqgame import policy

    s = solve_gare(nash2)
    m = nash2.m2 if leader == "L" else nash2.m1
    entries = (m * nash2.n) ** 2
    monkeypatch.setattr(policy, "HESSIAN_MAX_ENTRIES", entries)  # at the limit: built
    H = hessian_value_function(nash2, s.X, s.Y, leader=leader)
    assert H.shape == (m * nash2.n, m * nash2.n) and np.array_equal(H, H.T)
    # it is the map E -> -/+ 2 O E Y on E.ravel()
    E = np.random.default_rng(3).standard_normal((m, nash2.n))
    sign = -2.0 if leader == "L" else 2.0
    assert rel(H @ E.ravel(), (sign * O_matrix(nash2, s.X, leader=leader) @ E @ s.Y).ravel()) < 1e-12
    monkeypatch.setattr(policy, "HESSIAN_MAX_ENTRIES", entries - 1)  # one entry beyond: refused
    with pytest.raises(
        lqgame.InvalidOptionError, match=r"hessian_value_function: the dense Hessian would be"
    ):
        hessian_value_function(nash2, s.X, s.Y, leader=leader)


def test_hessian_beyond_the_real_limit_is_refused_before_anything_is_built():
    # m2 n = 17 * 241 = 4097 > 4096: refused at once (the matrix would take over 128 MiB; nothing is solved)
    n, m2 = 241, 17
    g = lqgame.LQGame(np.zeros((n, n)), np.ones((n, 1)), np.ones((n, m2)), np.eye(n), np.eye(1), np.eye(m2))
    with pytest.raises(
        lqgame.InvalidOptionError, match=r"4097x4097 .*the limit is 1.68e\+07 entries \(m n <= 4096\)"
    ):
        hessian_value_function(g, np.zeros((n, n)), np.eye(n), leader="L")
    assert lqgame.policy.HESSIAN_MAX_ENTRIES == 4096**2


def test_stabilizability():
    A = np.diag([1.2, 0.5])
    assert is_stabilizable(A, np.array([[1.0], [0.0]]))
    assert not is_stabilizable(A, np.array([[0.0], [1.0]]))  # unstable mode uncontrollable
    assert is_stabilizable(np.diag([0.3, 0.5]), np.zeros((2, 1)))


def test_report_kinds(case1, case2, nash2, lower_value, upper_value, neither):
    for g in (case1, case2, nash2):
        r = assumption_report(g)
        assert r.holds and r.point == "nash" and r.leaders == ("L", "K")
        assert r.a1_margin > 0 and r.a2_margin > 0
    r = assumption_report(lower_value)
    assert (r.point, r.leaders, r.a1, r.a2) == ("lower-value", ("L",), True, False) and r.E2_min < 0
    r = assumption_report(upper_value)
    assert (r.point, r.leaders, r.a1, r.a2) == ("upper-value", ("K",), False, True) and r.E1_min < 0
    r = assumption_report(neither)
    assert r.has_stabilizing_solution and not r.holds and r.point == "none" and r.leaders == ()
    with pytest.raises(lqgame.AssumptionError, match="neither"):
        r.require("L")


def test_report_without_a_stabilizing_solution():
    # the unstable mode 1.2 is controlled by nobody
    g = lqgame.LQGame(
        A=np.diag([1.2, 0.5]), B1=[[0.0], [1.0]], B2=[[0.0], [1.0]], Q=np.eye(2), R1=[[1.0]], R2=[[1.0]]
    )
    r = assumption_report(g)
    assert not r.stabilizable and not r.has_stabilizing_solution and not r.holds
    with pytest.raises(lqgame.AssumptionError):
        solve_gare(g)


def test_report_suggests_the_other_leader(upper_value):
    with pytest.raises(lqgame.AssumptionError, match="leader='K'"):
        assumption_report(upper_value).require("L")


@pytest.mark.parametrize("b2", [6e149, 1e-150])
def test_report_survives_extreme_scales(b2):
    # a fuzz run once found np.linalg.solve raising LinAlgError inside the report for B2 ~ 6e149
    g = lqgame.LQGame(
        A=[[0.5, 0.1], [0.0, 0.7]], B1=[[1.0], [0.0]], B2=[[b2], [b2]], Q=np.eye(2), R1=[[1.0]], R2=[[1.0]]
    )
    r = assumption_report(g)
    assert isinstance(r.reason, str) and r.point in ("nash", "lower-value", "upper-value", "none")
