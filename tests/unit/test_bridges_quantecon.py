"""The QuantEcon bridge (lqgame.interop.quantecon) against ``quantecon.RBLQ`` itself.

The reference problem is the robust monopolist of QuantEcon's own test suite
(quantecon/tests/test_robustlq.py: a_0 = 100, a_1 = 0.5, rho = 0.9, sigma_d = 0.05, beta = 0.95,
c = 2, gamma = 50, theta = 0.002, and its pure-forecasting variant); the others are seeded random
problems. Where RBLQ and lqgame disagree, residuals computed here decide: lqgame's GARE residual and
RBLQ's own Bellman equation ``P = B(D(P))`` written out below from its documented operators. The
QuantEcon column of the conventions table (docs/conventions.md) is checked entry by entry.
quantecon is imported once (it brings numba, whose first import is slow).
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

import lqgame
from lqgame import AssumptionError, InvalidGameError, InvalidOptionError

from ..conftest import rel

qe = pytest.importorskip("quantecon")

from lqgame.interop.quantecon import (  # noqa: E402  (after the skip: tested only with quantecon)
    F_to_K,
    K_to_F,
    breakdown_theta,
    compute_deterministic_entropy,
    evaluate_F,
    game_from_rblq,
    robust_rule,
    rule_test,
)
from lqgame.interop.quantecon.rules import shockless_cost  # noqa: E402
from lqgame.linalg import EPS  # noqa: E402

from .. import error_model as em  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]

#: the QuantEcon column of the conventions table and the lqgame cells it maps to, as written on
#: docs/conventions.md; each is checked by the test named beside it
TABLE_CELLS = {
    "`x⁺ = Ax + Bu + Cw`": "test_the_game_of_an_rblq_problem_is_its_dynamics_and_cost",
    "(`−B`, `−C`)": "test_the_game_of_an_rblq_problem_is_its_dynamics_and_cost",
    "`x'Rx + u'Qu − βθ w'w`, discounted by `β`": "test_the_game_of_an_rblq_problem_is_its_dynamics_and_cost",
    "`Q = C'C` (`R`)": "test_the_game_of_an_rblq_problem_is_its_dynamics_and_cost",
    "`R1 = D_u'D_u` (`Q`)": "test_the_game_of_an_rblq_problem_is_its_dynamics_and_cost",
    "`R2 = γ²I` (`βθ I`)": "test_the_game_of_an_rblq_problem_is_its_dynamics_and_cost",
    "`discount = β`": "test_the_game_of_an_rblq_problem_is_its_dynamics_and_cost",
    "`u = −F x`, `w = K x`": "test_robust_rule_is_rblqs_on_the_monopolist",
    "`F = −K`, `K_qe = L`": "test_robust_rule_is_rblqs_on_the_monopolist",
    "`−x'Px` (`P` is the cost matrix)": "test_P_is_the_discounted_cost_of_the_pair",
    "`P = X`": "test_robust_rule_is_rblqs_on_the_monopolist",
    "`ρ(√β (A − BF + CK)) < 1`": "test_robust_rule_is_rblqs_on_the_monopolist",
    "`ρ(√β (A − B1K − B2L)) < 1`": "test_robust_rule_is_rblqs_on_the_monopolist",
    "`θI − C'PC ≻ 0` and `Q + βB'D(P)B ≻ 0`": "test_a_breakdown_is_assumption_1_a2_failing",
    "(a2): `R2 − B̃2'XB̃2 = β(θI − C'PC)`, `O^K* = Q + βB'D(P)B`": (
        "test_a_breakdown_is_assumption_1_a2_failing"
    ),
}


def test_the_conventions_page_shows_the_cells_checked_here():
    page = (ROOT / "docs" / "conventions.md").read_text(encoding="utf-8")
    table = "\n".join(line for line in page.splitlines() if line.startswith("|"))
    missing = [cell for cell in TABLE_CELLS if cell not in table]
    assert not missing, f"cells of the conventions table not on docs/conventions.md: {missing}"
    assert set(TABLE_CELLS.values()) <= set(globals())


# --------------------------------------------------------------------------------- problems
def _monopolist(theta=0.002, pure_forecasting=False):
    """QuantEcon's test problem (quantecon/tests/test_robustlq.py), as RBLQ's seven arguments."""
    a_0, a_1, rho, sigma_d, beta, c, gamma = 100, 0.5, 0.9, 0.05, 0.95, 2, 50.0
    ac = (a_0 - c) / 2.0
    R = -np.array([[0, ac, 0], [ac, -a_1, 0.5], [0.0, 0.5, 0]])
    Q = 0.0 if pure_forecasting else gamma / 2
    A = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, rho]])
    B = np.zeros((3, 1)) if pure_forecasting else np.array([[0.0], [1.0], [0.0]])
    C = np.array([[0.0], [0.0], [sigma_d]])
    return Q, R, A, B, C, beta, theta


def _random_problem(seed, n=3, k=2, j=1, beta=0.95):
    """A seeded RBLQ problem: ``A`` of spectral radius 1 (the discount makes it stabilizable), ``R`` p.s.d."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A /= max(abs(np.linalg.eigvals(A)))
    B, C = rng.standard_normal((n, k)), rng.standard_normal((n, j))
    H, G = rng.standard_normal((n, n)), rng.standard_normal((k, k))
    return G @ G.T / k + np.eye(k), H @ H.T / n, A, B, C, beta


def _rblq_residual(args, P):
    """``||B(D(P)) - P|| / ||P||``: RBLQ's Bellman equation, from its documented D and B operators."""
    Q, R, A, B, C, beta, theta = (np.atleast_2d(a) if i < 5 else a for i, a in enumerate(args))
    PC = P @ C
    D = P + PC @ np.linalg.solve(theta * np.eye(C.shape[1]) - C.T @ PC, PC.T)
    new = R + beta * A.T @ D @ A
    if B.any():  # without a control (pure forecasting) B(P) has no minimization
        S2 = beta * B.T @ D @ A
        new -= S2.T @ np.linalg.solve(Q + beta * B.T @ D @ B, S2)
    return float(np.linalg.norm(new - P) / np.linalg.norm(P))


def _quantecon(args, what, *more, method="doubling"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # QuantEcon's doubling warns on the problems it then gets wrong
        return getattr(qe.RBLQ(*args), what)(*more, method=method)


# ---------------------------------------------------------------------------- the table
def test_the_game_of_an_rblq_problem_is_its_dynamics_and_cost():
    Q, R, A, B, C, beta, theta = args = _monopolist()
    game = game_from_rblq(*args)
    assert np.array_equal(game.B1, -B) and np.array_equal(game.B2, -C) and np.array_equal(game.A, A)
    assert np.array_equal(game.Q, R) and np.array_equal(game.R1, np.atleast_2d(Q))
    assert game.R2[0, 0] == beta * theta and game.discount == beta
    # one step, any inputs: x+ = A x + B u + C w and the stage cost x'Rx + u'Qu - beta theta w'w
    rng = np.random.default_rng(0)
    x, u, w = rng.standard_normal(3), rng.standard_normal(1), rng.standard_normal(1)
    assert rel(game.A @ x - game.B1 @ u - game.B2 @ w, A @ x + B @ u + C @ w) < 1e-15
    stage = x @ game.Q @ x + u @ game.R1 @ u - w @ game.R2 @ w
    assert stage == pytest.approx(x @ R @ x + Q * u @ u - beta * theta * w @ w, rel=1e-14)
    # an RBLQ object and its seven arguments give the same game
    assert game_from_rblq(qe.RBLQ(*args)) == game


def test_robust_rule_is_rblqs_on_the_monopolist():
    args = _monopolist()
    game = game_from_rblq(*args)
    F, K, P = robust_rule(qe.RBLQ(*args))
    star = lqgame.solve_gare(game)
    assert np.array_equal(F, -star.K) and np.array_equal(K, star.L) and np.array_equal(P, star.X)
    # R and P are indefinite here
    assert min(np.linalg.eigvalsh(args[1])) < 0 < max(np.linalg.eigvalsh(args[1]))
    assert min(np.linalg.eigvalsh(P)) < 0 < max(np.linalg.eigvalsh(P))
    for method in ("doubling", "qz"):
        Fq, Kq, Pq = _quantecon(args, "robust_rule", method=method)
        # measured: 3e-16 (doubling), 1.6e-13 (qz) relative
        assert rel(F, Fq) < 1e-8 and rel(K, Kq) < 1e-8 and rel(P, Pq) < 1e-8, method
    assert _rblq_residual(args, P) < 1e-14 and lqgame.gare_residual(game, P) < 1e-14
    # the undiscounted closed loop keeps the constant state (eigenvalue 1); the discounted one is Schur
    undiscounted = np.linalg.eigvals(args[2] - args[3] @ F + args[4] @ K)
    assert np.min(abs(undiscounted - 1.0)) < 1e-12
    assert star.spectral_radius == pytest.approx(np.sqrt(args[5]), rel=1e-12)


def test_P_is_the_discounted_cost_of_the_pair():
    """``x0'P x0 = sum_t beta^t (x'Rx + u'Qu - beta theta w'w)`` along ``u = -F x``, ``w = K x``."""
    Q, R, A, B, C, beta, theta = args = _random_problem(1) + (10.0,)
    F, K, P = robust_rule(game_from_rblq(*args))
    x = x0 = np.array([1.0, -2.0, 0.5])
    cost = 0.0
    for t in range(2000):
        u, w = -F @ x, K @ x
        cost += beta**t * (x @ R @ x + u @ Q @ u - beta * theta * w @ w)
        x = A @ x + B @ u + C @ w
    assert cost == pytest.approx(x0 @ P @ x0, rel=1e-12)


# ------------------------------------------------------------------------ best responses
def test_F_to_K_and_K_to_F_are_rblqs_at_and_off_the_equilibrium():
    args = _monopolist()
    F, K, _ = robust_rule(game_from_rblq(*args))
    rng = np.random.default_rng(2)
    for F0, K0 in (
        (F, K),
        (F * (1 + 0.05 * rng.standard_normal(F.shape)), K * (1 + 0.05 * rng.standard_normal(K.shape))),
    ):
        Kb, PK = F_to_K(qe.RBLQ(*args), F0)
        Kq, PKq = _quantecon(args, "F_to_K", F0)
        Fb, PF = K_to_F(game_from_rblq(*args), K0)
        Fq, PFq = _quantecon(args, "K_to_F", K0)
        # measured at most 1.4e-13 relative (K_to_F's P off the equilibrium; 4e-16 to 4e-14 otherwise)
        assert rel(Kb, Kq) < 1e-8 and rel(PK, PKq) < 1e-8 and rel(Fb, Fq) < 1e-8 and rel(PF, PFq) < 1e-8
    assert (
        rel(F_to_K(game_from_rblq(*args), F).K, K) < 1e-8
        and rel(K_to_F(game_from_rblq(*args), K).F, F) < 1e-8
    )


@pytest.mark.parametrize("seed, theta", [(0, 10.0), (1, 3.0), (2, 100.0), (3, 1.0)])
def test_robust_rule_is_rblqs_on_random_problems(seed, theta):
    args = _random_problem(seed) + (theta,)
    F, K, P = robust_rule(game_from_rblq(*args))
    Fq, Kq, Pq = _quantecon(args, "robust_rule")
    # measured: at most 6.9e-16 relative; both residuals below 4e-16
    assert rel(F, Fq) < 1e-8 and rel(K, Kq) < 1e-8 and rel(P, Pq) < 1e-8
    assert _rblq_residual(args, P) < 1e-13 and _rblq_residual(args, Pq) < 1e-13


def test_pure_forecasting_is_a_game_without_the_minimizers_influence():
    args = _monopolist(pure_forecasting=True)
    rb = qe.RBLQ(*args)
    assert rb.pure_forecasting
    game = game_from_rblq(rb)
    assert not game.B1.any() and np.array_equal(game.R1, np.eye(1))
    F, K, P = robust_rule(rb)
    Fq, Kq, Pq = _quantecon(args, "robust_rule")
    assert not F.any() and not Fq.any()
    assert rel(K, Kq) < 1e-8 and rel(P, Pq) < 1e-8  # measured 3.7e-14 and 8.5e-15
    assert _rblq_residual(args, P) < 1e-14
    # two shocks, one (absent) control: QuantEcon returns only K's first row (K = -f[:k] with k = 1)
    two = (0.0, np.eye(3), 0.8 * np.eye(3), np.zeros((3, 1)), np.arange(6.0).reshape(3, 2) / 10, 0.95, 50.0)
    K2, P2 = robust_rule(game_from_rblq(*two))[1:]
    K2q, P2q = _quantecon(two, "robust_rule")[1:]
    assert K2.shape == (2, 3) and K2q.shape == (1, 3)
    assert rel(K2[:1], K2q) < 1e-8 and rel(P2, P2q) < 1e-8


# ---------------------------------------------------------------------- where they disagree
def test_a_breakdown_is_assumption_1_a2_failing():
    """Below the breakdown point RBLQ returns the GARE's solution, with ``theta I - C'PC`` indefinite."""
    args = _random_problem(0) + (1.0,)
    game = game_from_rblq(*args)
    rep = lqgame.assumption_report(game)
    assert rep.point == "lower-value" and rep.a1 and not rep.a2
    Pq = _quantecon(args, "robust_rule")[2]
    C, beta, theta = args[4], args[5], args[6]
    lam = min(np.linalg.eigvalsh(theta * np.eye(1) - C.T @ Pq @ C))
    assert lam < 0 and rel(Pq, rep.gare.X) < 1e-12  # the same matrix: it solves the equation, not the problem
    assert rep.E2_min == pytest.approx(beta * lam, rel=1e-10)  # R2 - B2~'X B2~ = beta (theta I - C'PC)
    with pytest.raises(
        AssumptionError, match=r"theta I - C'PC is not positive definite .*breakdown.*\(a2\) fails"
    ):
        robust_rule(game)
    # O^K* of lqgame is RBLQ's Q + beta B'D(P)B (where the problem is well posed)
    args = _random_problem(0) + (10.0,)
    rep = lqgame.assumption_report(game_from_rblq(*args))
    Q, B, C, beta, theta = args[0], args[3], args[4], args[5], args[6]
    P = rep.gare.X
    D = P + P @ C @ np.linalg.solve(theta * np.eye(1) - C.T @ P @ C, C.T @ P)
    assert rep.OK_min == pytest.approx(min(np.linalg.eigvalsh(Q + beta * B.T @ D @ B)), rel=1e-10)
    # F_to_K at an F where the shock breaks down: QuantEcon returns a K, lqgame names the breakdown
    F3 = robust_rule(game_from_rblq(*_random_problem(0), 3.0)).F
    Pq = _quantecon(args[:6] + (1.0,), "F_to_K", F3)[1]
    lam = min(np.linalg.eigvalsh(np.eye(1) - C.T @ Pq @ C))
    assert lam < 0
    with pytest.raises(AssumptionError, match=r"F_to_K: theta I - C'PC is not positive definite") as err:
        F_to_K(game_from_rblq(*args[:6], 1.0), F3)
    reported = float(re.search(r"smallest eigenvalue (\S+)\)", str(err.value)).group(1))
    assert reported == pytest.approx(lam, rel=1e-5)  # the eigenvalue of QuantEcon's own P (6 digits printed)


def test_F_to_K_without_any_riccati_solution_is_not_stabilizing():
    """``sup_w sum x^2 - theta w^2`` under ``x+ = x/2 + w`` is finite only for ``theta > 4`` (the squared
    H-infinity norm of ``1/(z - 1/2)``); at ``theta = 2`` the shock's Riccati equation has no real root."""
    scalar = (1.0, [[1.0]], [[0.5]], [[1.0]], [[1.0]], 1.0)
    with pytest.raises(
        lqgame.NotStabilizingError, match=r"F_to_K: the shock has no stabilizing best response"
    ):
        F_to_K(game_from_rblq(*scalar, 2.0), [[0.0]])
    K, P = F_to_K(game_from_rblq(*scalar, 5.0), [[0.0]])
    # X = 1 + X/4 + X^2 / (4 (theta - X)), i.e. X^2 - (3 theta/4 + 1) X + theta = 0 (real roots for
    # theta >= 4): at theta = 5 the smaller root (the larger is not stabilizing), K = (theta - X)^{-1} X A
    X = (4.75 - np.sqrt(4.75**2 - 20.0)) / 2
    assert P[0, 0] == pytest.approx(X, rel=1e-12) and K[0, 0] == pytest.approx(0.5 * X / (5.0 - X), rel=1e-12)


@pytest.mark.parametrize("seed, theta", [(0, 0.3), (4, 3.0)])
def test_where_rblqs_doubling_returns_a_non_solution_lqgame_refuses(seed, theta):
    """No stabilizing solution (the pencil has eigenvalues on the unit circle): scipy's QZ, which RBLQ
    offers as ``method="qz"``, says so, lqgame raises, and RBLQ's doubling returns a matrix anyway. Its
    relative GARE residual is far above what lqgame accepts of a solution (``RESIDUAL_RTOL``): measured
    0.14 to 0.76 (seed 0) and 0.54 to 0.57 (seed 4) under the four BLAS kernels of other machines, so
    it is no solution, and which matrix the doubling stops at depends on the rounding."""
    args = _random_problem(seed) + (theta,)
    Pq = _quantecon(args, "robust_rule")[2]
    assert lqgame.gare_residual(game_from_rblq(*args), Pq) > lqgame.riccati.RESIDUAL_RTOL
    with pytest.raises(np.linalg.LinAlgError, match="unit circle"):
        _quantecon(args, "robust_rule", method="qz")
    with pytest.raises(
        AssumptionError, match=r"robust_rule: the problem's Riccati equation has no stabilizing"
    ):
        robust_rule(game_from_rblq(*args))


# ------------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "change, error, needle",
    [
        (dict(theta=0.0), InvalidOptionError, r"theta: expected a positive finite number; found 0.0"),
        (dict(theta=-1.0), InvalidOptionError, r"theta: expected a positive finite number; found -1.0"),
        (
            dict(beta=1.5),
            InvalidOptionError,
            r"beta: expected a number in \(0, 1\], the discount factor; found 1.5",
        ),
        (
            dict(Q=np.zeros((1, 1))),
            InvalidGameError,
            r"Q: expected a positive definite control cost.*pure forecasting",
        ),
        (dict(Q=-1.0), InvalidGameError, r"Q: expected a positive definite control cost"),
        (dict(B=np.ones((2, 1))), InvalidGameError, r"B: expected shape \(3, 1\) \(R is 3x3 and Q is 1x1\)"),
        (dict(C=np.ones((2, 1))), InvalidGameError, r"C: expected shape \(3, j\) with j >= 1"),
        (
            dict(R=np.triu(np.ones((3, 3)))),
            InvalidGameError,
            r"R: expected a symmetric matrix \(RBLQ's state cost\)",
        ),
        (dict(A=[[np.inf, 0, 0], [0, 1, 0], [0, 0, 1]]), InvalidGameError, r"A: expected finite entries"),
    ],
)
def test_bad_rblq_problems_are_refused_naming_the_argument(change, error, needle):
    names = ("Q", "R", "A", "B", "C", "beta", "theta")
    args = dict(zip(names, _monopolist()))
    args.update(change)
    with pytest.raises(error, match=needle):
        game_from_rblq(*(args[k] for k in names))


def test_an_rblq_object_or_seven_arguments_not_both_nor_fewer():
    args = _monopolist()
    with pytest.raises(
        InvalidOptionError, match=r"theta: expected either an RBLQ object or RBLQ's seven arguments"
    ):
        game_from_rblq(qe.RBLQ(*args), theta=1.0)
    with pytest.raises(
        InvalidOptionError, match=r"beta, theta: expected an RBLQ object or .*found beta, theta missing"
    ):
        game_from_rblq(*args[:5])
    with pytest.raises(InvalidOptionError, match=r"problem: expected a quantecon.RBLQ object or the LQGame"):
        robust_rule(args)
    with pytest.raises(
        InvalidOptionError,
        match=r"F: expected a real matrix \(the control u = -F x\) of shape \(1, 3\); found shape",
    ):
        F_to_K(game_from_rblq(*args), np.zeros(3))
    with pytest.raises(
        InvalidOptionError, match=r"K: expected finite entries in a real matrix \(the shock w = K x\); found"
    ):
        K_to_F(game_from_rblq(*args), np.full((1, 3), np.nan))


# ------------------------------------------------------------------ RBLQ's other methods
def test_robust_rule_takes_rblqs_seven_arguments_an_rblq_object_or_its_game():
    args = _monopolist()
    by_args = robust_rule(*args)
    for other in (robust_rule(qe.RBLQ(*args)), robust_rule(game_from_rblq(*args))):
        assert all(np.array_equal(a, b) for a, b in zip(by_args, other))
    with pytest.raises(InvalidOptionError, match=r"theta: expected a positive finite number"):
        robust_rule(*args[:6], -1.0)


def _rule_terms(args, F):
    """RBLQ's matrices and the rule's worst case, for the checks of evaluate_F."""
    _, _, A, B, C, beta, theta = (np.atleast_2d(a) if i < 5 else a for i, a in enumerate(args))
    K_F, P_F = F_to_K(game_from_rblq(*args), F)
    return A, B, C, beta, theta, K_F, P_F


@pytest.mark.parametrize("theta", [0.002, 0.02])
def test_evaluate_F_is_its_definition(theta):
    """``d_F = log det H``, ``H = (I - C'P_F C / theta)^{-1}``; ``O_F = A_F'O_F A_F + beta K_F'K_F``;
    ``o_F = (h + beta tr(O_F C H C')) / (1 - beta)``; and ``x0'O_F x0`` is ``beta`` times the deterministic
    entropy of ``(F, K_F)``. ``O_F`` is checked against scipy's Bartels-Stewart solution of its equation,
    each within its bound of the error model, and the formulas to the rounding of their terms."""
    args = _monopolist(theta)
    F = robust_rule(*args).F
    K_F, P_F, d_F, O_F, o_F = evaluate_F(qe.RBLQ(*args), F)
    A, B, C, beta, theta, K_ref, P_ref = _rule_terms(args, F)
    assert np.array_equal(K_F, K_ref) and np.array_equal(P_F, P_ref)
    H = np.linalg.inv(np.eye(1) - C.T @ P_F @ C / theta)
    assert abs(d_F - np.log(np.linalg.det(H))) <= em.gamma(4) * max(1.0, abs(d_F))  # log of the same H
    A_F = np.sqrt(beta) * (A - B @ F + C @ K_F)
    M = beta * K_F.T @ K_F
    O_scipy = sla.solve_discrete_lyapunov(A_F.T, M)
    assert np.linalg.norm(O_F - O_scipy, 2) <= em.stein_error(A_F, M, O_F) + em.stein_error(A_F, M, O_scipy)
    h = (np.trace(H) - 1 - d_F) / 2
    o_terms = (abs(h) + beta * em.term_size(O_F, C, H, C.T)) / (1 - beta)
    assert abs(o_F - (h + beta * np.trace(O_F @ C @ H @ C.T)) / (1 - beta)) <= 2 * em.gamma(9) * o_terms
    x0 = np.array([1.0, 0.0, 0.0])
    entropy = compute_deterministic_entropy(game_from_rblq(*args), F, K_F, x0)
    # sum_t beta^t x_t'K'K x_t solves the same equation as O_F / beta: each within its Stein bound
    Ent = lqgame.linalg.solve_value_lyapunov(A_F, K_F.T @ K_F)
    bound = beta * em.stein_error(A_F, K_F.T @ K_F, Ent) + em.stein_error(A_F, M, O_F)
    assert abs(beta * entropy - x0 @ O_F @ x0) <= bound + em.gamma(9) * em.term_size(
        x0[None], O_F, x0[:, None]
    )


def test_the_deterministic_entropy_is_its_discounted_sum():
    """``sum_t beta^t x_t'K'K x_t`` along ``x+ = (A - BF + CK) x``, summed until the tail is below rounding:
    the sum's rounding (``gamma_{2nN}`` of its terms over ``N`` steps) carried by the discounted loop's
    Stein conditioning, besides the entropy's own bound (:func:`em.stein_error`)."""
    args = _random_problem(1) + (10.0,)
    _, _, A, B, C, beta, theta = args
    F, K, _ = robust_rule(*args)
    x = x0 = np.array([1.0, -2.0, 0.5])
    A0 = A - B @ F + C @ K
    total, terms, steps = 0.0, 0.0, 3000
    for t in range(steps):
        term = beta**t * float(x @ K.T @ K @ x)
        total, terms = (
            total + term,
            terms + beta**t * em.term_size(np.abs(x)[None], K.T @ K, np.abs(x)[:, None]),
        )
        x = A0 @ x
    assert np.sqrt(beta) ** steps * np.linalg.norm(x) < EPS  # the tail is below rounding
    entropy = compute_deterministic_entropy(qe.RBLQ(*args), F, K, x0)
    E = lqgame.linalg.solve_value_lyapunov(np.sqrt(beta) * A0, K.T @ K)
    bound = em.stein_error(np.sqrt(beta) * A0, K.T @ K, E) * (x0 @ x0)
    bound += em.value_conditioning(np.sqrt(beta) * A0) * em.gamma(2 * 3 * steps) * terms
    assert abs(total - entropy) <= bound
    with pytest.raises(
        lqgame.NotStabilizingError, match=r"spectral radius .* >= 1, so the entropy sum diverges"
    ):
        compute_deterministic_entropy(qe.RBLQ(*args), np.zeros_like(F), 10 * K, x0)
    with pytest.raises(InvalidOptionError, match=r"beta: expected a discount below 1 for evaluate_F"):
        evaluate_F(game_from_rblq(*args[:5], 1.0, theta), F)


# ---------------------------------------------------------------------- the breakdown point
def _hinf_plant(args):
    """The H-infinity plant of an RBLQ problem with ``R >= 0``: ``z = [R^(1/2) x; Q^(1/2) u]``, discounted."""
    from types import SimpleNamespace

    Q, R, A, B, C, beta = args[:6]
    n, k = B.shape
    root = np.sqrt(beta)
    C1 = np.vstack([np.real(sla.sqrtm(R)), np.zeros((k, n))])
    D12 = np.vstack([np.zeros((n, k)), np.real(sla.sqrtm(Q))])
    return SimpleNamespace(A=root * A, Bw=root * C, Bu=root * B, C1=C1, D12=D12)


@pytest.mark.parametrize("seed", range(6))
def test_the_breakdown_point_is_the_optimal_hinf_level_squared_over_beta(seed):
    """With ``R = R^(1/2)' R^(1/2) >= 0`` the problem is H-infinity state feedback on the discounted plant
    with ``z = [R^(1/2) x; Q^(1/2) u]``: ``theta* = gamma*^2 / beta``. Each bracket holds its ``theta*``
    (the test passes at its upper end and fails at its lower one), so lqgame.hinf's and this one
    intersect, whatever their tolerances."""
    from lqgame.hinf import optimal_level

    args = _random_problem(seed) + (10.0,)
    b = breakdown_theta(game_from_rblq(*args))
    opt = optimal_level(_hinf_plant(args))
    beta = args[5]
    assert b.converged and b.hi_test.passes and not b.lo_test.passes
    assert max(b.theta_lo, opt.gamma_lo**2 / beta) <= min(b.theta_hi, opt.gamma_hi**2 / beta)
    assert b.lower_bound < b.theta_lo and b.theta_hi - b.theta_lo <= b.rtol * b.theta_hi + b.atol
    # monotone: the test passes above the bracket and fails below it
    for factor in (1.001, 1.1, 10.0, 1e3):
        assert robust_rule(*args[:6], b.theta_hi * factor).P.shape == (3, 3)
        with pytest.raises(AssumptionError):
            robust_rule(*args[:6], b.theta_lo / factor)


def test_below_the_breakdown_point_another_branch_is_refused():
    """Seed 4 at ``theta = 16`` (its breakdown point is 34.19): the GARE's stabilizing solution satisfies
    (a2), but it is another branch. ``R >= 0``, yet ``P`` is indefinite: no rule's cost can be. QuantEcon
    returns it; lqgame's test of a robust rule refuses it (``P`` not above the shockless cost, ``F`` alone
    unstable)."""
    args = _random_problem(4) + (16.0,)
    rep = lqgame.assumption_report(game_from_rblq(*args))
    assert rep.has_stabilizing_solution and rep.a2
    Pq = _quantecon(args, "robust_rule", method="qz")[2]
    assert min(np.linalg.eigvalsh(Pq)) < 0 <= min(np.linalg.eigvalsh(args[1]))
    with pytest.raises(AssumptionError, match=r"not above the cost P_0 without a shock .*another branch"):
        robust_rule(*args)
    test = rule_test(game_from_rblq(*args), shockless_cost(game_from_rblq(*args)))
    assert test.failed == "cost" and test.answer is None


def test_the_monopolists_breakdown_points():
    """QuantEcon's robust monopolist: no robust rule breaks down (``theta* = 0``: the rule ``u = -y``, which
    shuts production down, leaves the shock nothing to act on, at every ``theta``). Its ordinary LQ rule
    ``F0`` breaks down at ``theta_F0``, and the lectures' robust rule at ``theta = 0.02`` at a lower one."""
    args = _monopolist()
    rblq = qe.RBLQ(*args)
    b = breakdown_theta(rblq)
    assert b.converged and b.lo_test is None and b.theta_lo == 0.0 and b.theta_hi <= 1e-12 * args[6]
    assert b.lower_bound < 0 and "every theta tested" in b.lo_reason
    shutdown = np.array([[0.0, 1.0, 0.0]])  # u = -y: y_{t+1} = 0
    tiny = robust_rule(*args[:6], 1e-10)
    assert np.max(abs(tiny.F - shutdown)) < 1e-3  # the robust rule tends to it as theta -> 0
    assert breakdown_theta(rblq, shutdown).theta_lo == 0.0
    F0 = -lqgame.solve_gare(
        lqgame.LQGame(args[2], -args[3], np.zeros((3, 1)), args[1], [[args[0]]], [[1.0]], discount=args[5])
    ).K
    F_b = robust_rule(*args[:6], 0.02).F
    for F in (F0, F_b):
        b = breakdown_theta(rblq, F)
        assert b.converged and b.hi_test.passes and b.lo_test.failed in ("gare", "shock")
        K = F_to_K(game_from_rblq(*args[:6], b.theta_hi), F).K
        assert np.array_equal(K, b.hi_test.answer.K)
        with pytest.raises((AssumptionError, lqgame.NotStabilizingError)):
            F_to_K(game_from_rblq(*args[:6], b.theta_lo), F)
        # the entropy of the worst case grows without bound as theta falls to theta_F (the lectures'
        # value-entropy curves): tenfold between 1 % and 0.01 % above it (measured 10.8 and 10.2 times)
        x0 = np.array([1.0, 0.0, 0.0])
        entropy = [
            x0 @ O @ x0 + o
            for *_, O, o in (evaluate_F(game_from_rblq(*args[:6], b.theta_hi * f), F) for f in (1.01, 1.0001))
        ]
        assert entropy[1] > 5 * entropy[0]
    assert breakdown_theta(rblq, F_b).theta_hi < breakdown_theta(rblq, F0).theta_lo  # robustness pays
