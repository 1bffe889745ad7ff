"""C9, C10: derivatives, the Hessian of the leader's value function, saddle inequalities, comparison lemmas.

- gradients (ERRATA 3) equal central finite differences along random directions, and
  the natural gradients are the gradients in the metric ``Y``;
- the Hessian of ``g(L) = min_K f(K, L)`` at ``L*`` (ERRATA 16) equals a
  Richardson-extrapolated second difference, and is negative definite under (a1)
  (the K-leader's ``h(K) = max_L f(K, L)``: positive definite under (a2));
- on Nash games the saddle inequalities ``X(K*, L) <= X* <= X(K, L*)`` (hence
  ``f(K*, L) <= f* <= f(K, L*)``) hold for every stabilizing perturbation; on one-sided
  games the inequality of the failing side fails (ERRATA 5) along the direction of the
  negative eigenvalue, while the other one holds;
- Comparison Lemmas 1 and 2 hold as identities.
"""

import numpy as np
import scipy.linalg as sla
from hypothesis import assume, event, given
from hypothesis import strategies as st

from lqgame import (
    U_matrix,
    V_matrix,
    assumption_report,
    closed_loop,
    cost,
    gradients,
    hessian_value_function,
    natural_gradients,
    solve_follower_riccati,
    state_matrix,
    value_matrix,
)
from lqgame.strategies import admissible_starts, games

from .. import error_model as em
from ..conftest import comparison_lemma_2_residuals
from .conftest import MAX_N, budget, dims


def _rng(data, label="seed"):
    return np.random.default_rng(data.draw(st.integers(0, 2**32 - 1), label=label))


def _unit(rng, shape):
    D = rng.standard_normal(shape)
    return D / np.linalg.norm(D)


def _stabilizing_pair(game, star, rng, size):
    """(K, L) = (K*, L*) + a random perturbation of relative size ``size``, halved until stabilizing."""
    dK, dL = _unit(rng, star.K.shape), _unit(rng, star.L.shape)
    s = size * (1.0 + np.linalg.norm(star.K) + np.linalg.norm(star.L))
    for _ in range(60):
        K, L = star.K + s * dK, star.L + s * dL
        if np.max(np.abs(np.linalg.eigvals(closed_loop(game, K, L)))) < 1.0:
            return K, L
        s *= 0.5
    raise AssertionError("no stabilizing perturbation")  # pragma: no cover


def _rel_close(a, b, rtol, scale=0.0):
    return abs(a - b) <= rtol * max(abs(a), abs(b), scale)


@budget(100)
@given(game=games("a1", max_n=MAX_N), size=st.sampled_from([0.01, 0.05, 0.3]), data=st.data())
def test_gradients_equal_finite_differences(game, size, data):
    """(At the equilibrium itself the gradients vanish to rounding, where difference quotients of f
    cannot tell them apart from noise; test_gare_is_the_stationary_stabilizing_point covers it.)"""
    rng = _rng(data)
    star = assumption_report(game).gare
    K, L = _stabilizing_pair(game, star, rng, size)
    gK, gL = gradients(game, K, L)
    nK, nL = natural_gradients(game, K, L)
    Y = state_matrix(game, K, L)
    size_P = 1.0 + np.linalg.norm(K) + np.linalg.norm(L)
    X = value_matrix(game, K, L)
    # the gradient formulas' own rounding, and the noise of f that the difference quotients see
    g_error = _gradient_error(game, K, L, X, Y)
    noise = _value_noise(game, K, L, X)
    scale_g = np.linalg.norm(gK) + np.linalg.norm(gL)
    assert np.linalg.norm(nK @ Y - gK) <= g_error + em.gamma(game.n) * scale_g
    assert np.linalg.norm(nL @ Y - gL) <= g_error + em.gamma(game.n) * scale_g
    f0 = abs(cost(game, K, L))
    for _ in range(2):
        DK, DL = _unit(rng, K.shape), _unit(rng, L.shape)
        fdK = _derivative(lambda P: cost(game, P, L), K, DK, 1, 1e-2 * size_P, noise)
        fdL = _derivative(lambda P: cost(game, K, P), L, DL, 1, 1e-2 * size_P, noise)
        pairs = ((fdK, float(np.sum(gK * DK)), gK), (fdL, float(np.sum(gL * DL)), gL))
        for (fd, err), exact, g in pairs:
            # the difference quotient's bound (truncation and rounding) and the formula's rounding
            assert abs(fd - exact) <= err + g_error, (fd, err, exact)
            # sharp: the difference quotients resolve the gradient, to 1e-4 of its norm (a unit direction's
            # derivative can be far smaller, and the quotient's truncation error scales with f's higher
            # derivatives, not with it), or to what f's accuracy allows (a difference quotient's best error
            # grows like the noise to the power 2/3)
            relative_noise = noise / max(f0, 1e-300)
            resolution = 1e-4 * max(1.0, np.cbrt(relative_noise / (1e3 * em.EPS)) ** 2)
            if resolution > 1e-2:  # f too inaccurate for a difference quotient to say much (seed 1510828153)
                event("finite differences: f's accuracy below what resolves the gradient")
                continue
            scale = max(abs(exact), float(np.linalg.norm(g)))
            assert err <= resolution * scale + 100 * (g_error + noise / size_P), (err, exact, resolution)


def _derivative(fun, P, E, order, h0, noise):
    """:func:`tests.error_model.derivative` (the regression tests call it by this name)."""
    return em.derivative(fun, P, E, order, h0, noise)


def _value_noise(game, K, L, X) -> float:
    """The noise of ``f(K, L) = Tr(X Sigma)`` near ``(K, L)`` (:func:`tests.error_model.value_noise`)."""
    A_cl = closed_loop(game, K, L)
    return em.value_noise(float(np.sum(X * game.Sigma)), X, game.Sigma, em.value_conditioning(A_cl))


def _gradient_error(game, K, L, X, Y) -> float:
    """A bound on the rounding of the gradients ``(2 U Y, 2 V Y)`` at ``(K, L)`` (folded coordinates, the same
    gradients): ``U = R1 K - B1'X A_cl`` and ``V = -R2 L - B2'X A_cl`` carry ``X``'s error through
    ``B'(.)A_cl`` and ``gamma`` of their terms, ``Y`` its own (:func:`tests.error_model.state_error`)."""
    f = game.folded()
    Kf, Lf = game.folded_policy("K", K), game.folded_policy("L", L)
    A_cl = f.A - f.B1 @ Kf - f.B2 @ Lf
    e_X, e_Y = em.value_error(game, K, L, X), em.state_error(A_cl, f.Sigma, Y)
    g = em.gamma(2 * f.n + f.m1 + f.m2)
    total = 0.0
    for B, R, P in ((f.B1, f.R1, Kf), (f.B2, f.R2, Lf)):
        W = R @ P - B.T @ X @ A_cl
        dW = np.linalg.norm(B, 2) * e_X * np.linalg.norm(A_cl, 2) + g * (
            em.term_size(R, P) + em.term_size(B.T, X, A_cl)
        )
        total += 2.0 * (dW * np.linalg.norm(Y, 2) + np.linalg.norm(W, 2) * e_Y) + g * em.term_size(W, Y)
    return float(total)


@budget(80)
@given(leader=st.sampled_from(["L", "K"]), data=st.data())
def test_hessian_of_the_leader_value_function(leader, data):
    """ERRATA 16: d^2 g(L*)[E, E] = -2 <O* E, E Y*> (L leads); d^2 h(K*)[E, E] = 2 <O^K* E, E Y*> (K)."""
    game = data.draw(games("a1" if leader == "L" else "a2", max_n=dims(6)), label="game")
    check_hessian(game, leader, _rng(data))


def _assume(ok: bool, why: str) -> bool:
    """Discard the example unless ``ok``, with ``why`` as a hypothesis event (the checks' default)."""
    if not ok:
        event(why)
    return assume(ok)


def check_hessian(game, leader: str, rng, discard=_assume) -> None:
    """:func:`test_hessian_of_the_leader_value_function` on one game (the regression tests call it too, with
    their own ``discard(ok, why)``, since hypothesis' ``assume`` and ``event`` belong inside a property)."""
    star = assumption_report(game).gare
    H = hessian_value_function(game, star.X, star.Y, leader=leader)
    w = np.linalg.eigvalsh(H)
    if leader == "L":
        assert w[-1] < 0  # negative definite under (a1)
        P_star, work, sign = star.L, game, 1.0
    else:
        assert w[0] > 0  # positive definite under (a2)
        P_star, work, sign = star.K, game.mirrored(), -1.0

    def value(P):  # g(L) = f(K(L), L); h(K) = f(K, L(K)) = -(the mirrored game's g)
        return sign * float(np.sum(solve_follower_riccati(work, P).X * game.Sigma))

    # the first step: small against the policy and against the length over which the curvature changes g
    f_scale = abs(star.value) + np.linalg.norm(star.X) * np.trace(game.Sigma)
    h0 = min(1e-2 * (1.0 + np.linalg.norm(P_star)), 0.1 * np.sqrt(f_scale / np.abs(w).max()))
    for _ in range(2):
        E = _unit(rng, P_star.shape)
        # g is a Riccati solve, carrying X*'s rounding bound (tests.error_model), not a fixed 1e3 eps: on a
        # 9-state draw of the thorough profile (seed 993832118, ||Y*|| = 1.5e5) two solver versions' values
        # differed by 6e-12 relative and the second difference missed by 6e-4
        noise = _value_noise(game, star.K, star.L, star.X)
        fd, err = _derivative(value, P_star, E, 2, h0, noise)
        formula = float(E.ravel() @ H @ E.ravel())
        # no margin on err (as for the gradients: the largest miss 0.14 of the bound over 300 draws with
        # n <= 12); the older bound, used with a margin of 10, fell 3 times short there, 48 on seed 3961549032
        assert abs(fd - formula) <= 1e-6 * abs(formula) + err, (fd, err, formula)
        # sharp: the difference quotients resolve the curvature (to 1.4e-3 of its largest eigenvalue on a draw
        # of the thorough profile with cond(H) = 2e4). Where they cannot, the example proves little and is
        # discarded: on an (a1)-only draw with L* within 0.01 of the stabilizing set's edge and ||Y*|| = 1e5,
        # g is strongly non-quadratic beyond h = 1e-3 and its computed values carry 1e-9 of conditioning
        # noise below h = 1e-4 (the formula still agreed to 0.1 %, within the bound)
        discard(
            err <= 1e-2 * np.abs(w).max(), "Hessian: finite differences cannot resolve the curvature here"
        )


@budget(100)
@given(game=games("nash", max_n=MAX_N), size=st.sampled_from([0.01, 0.1, 1.0]), data=st.data())
def test_saddle_inequalities_on_nash_games(game, size, data):
    """C10: X(K*, L) <= X* <= X(K, L*) for stabilizing perturbations (so f(K*, L) <= f* <= f(K, L*))."""
    rng = _rng(data)
    star = assumption_report(game).gare
    K, L = _stabilizing_pair(game, star, rng, size)
    e_star = em.gare_error(game, star.X)
    # each perturbation separately (the pair's stabilizing size may not stabilize it alone: halve)
    for which in ("K", "L"):
        Kp, Lp = (K, star.L) if which == "K" else (star.K, L)
        for _ in range(60):
            if np.max(np.abs(np.linalg.eigvals(closed_loop(game, Kp, Lp)))) < 1.0:
                break
            Kp, Lp = (0.5 * (Kp + star.K), Lp) if which == "K" else (Kp, 0.5 * (Lp + star.L))
        X = value_matrix(game, Kp, Lp)
        tol = em.value_error(game, Kp, Lp, X) + e_star
        value_tol = em.trace_error(X, tol, game.Sigma)
        if which == "K":
            assert np.linalg.eigvalsh(X - star.X)[0] >= -tol
            assert cost(game, Kp, Lp) >= star.value - value_tol
        else:
            assert np.linalg.eigvalsh(star.X - X)[0] >= -tol
            assert cost(game, Kp, Lp) <= star.value + value_tol


@budget(100)
@given(side=st.sampled_from(["a1-only", "a2-only"]), data=st.data())
def test_on_one_sided_games_the_failing_saddle_inequality_fails(side, data):
    """ERRATA 5: on an (a1)-only game L* does not maximize f(K*, .).

    R2 - B2'X*B2 has a negative eigenvalue, direction w: X(K*, L* + t w z') - X* = sum_k A_k'(-t^2 z w'(R2 -
    B2'X*B2) w z') A_k >= 0 and is non-zero; K* still minimizes f(., L*). On an (a2)-only game the mirror: K*
    does not minimize f(., L*)."""
    game = data.draw(games(side, max_n=dims(6)), label="game")
    check_one_sided_saddle(game, side, _rng(data))


def check_one_sided_saddle(game, side: str, rng, discard=_assume) -> None:
    """:func:`test_on_one_sided_games_the_failing_saddle_inequality_fails` on one game (``discard`` as in
    :func:`check_hessian`)."""
    star = assumption_report(game).gare
    b = game.discount  # the blocks of the discounted problem (cross terms do not enter them)
    if side == "a1-only":
        E, P_star = game.R2 - b * game.B2.T @ star.X @ game.B2, star.L
    else:
        E, P_star = game.R1 + b * game.B1.T @ star.X @ game.B1, star.K
    lam, vecs = np.linalg.eigh(E)
    # the failing side: E (the blocks of ERRATA 5) has a negative eigenvalue lam[0] with eigenvector w
    assert lam[0] < 0
    w, z = vecs[:, :1], _unit(rng, (1, game.n))
    t = 0.1 * (1.0 + np.linalg.norm(P_star))
    for _ in range(60):
        P = P_star + t * w @ z
        K, L = (star.K, P) if side == "a1-only" else (P, star.L)
        A = closed_loop(game, K, L)
        if np.max(np.abs(np.linalg.eigvals(A))) < 1.0:
            break
        t *= 0.5
    X = value_matrix(game, K, L)
    gap = X - star.X
    # the identity behind it: X - X* = A'(X - X*)A - dP'E dP (a1-only, P = L) / + dP'E dP (a2-only, P = K)
    dP = P - P_star
    sgn = -1.0 if side == "a1-only" else 1.0
    e, e_star = em.value_error(game, K, L, X), em.gare_error(game, star.X)
    B = game.B2 if side == "a1-only" else game.B1
    R = game.R2 if side == "a1-only" else game.R1  # E is formed from X*: its error and rounding
    dE = b * np.linalg.norm(B, 2) ** 2 * e_star + em.gamma(2 * game.n) * (
        np.linalg.norm(R) + b * em.term_size(B.T, star.X, B)
    )
    identity_tol = (
        (1.0 + np.linalg.norm(A, 2) ** 2) * (e + e_star)
        + np.linalg.norm(dP, 2) ** 2 * dE
        + em.gamma(2 * game.n) * (em.term_size(A.T, gap, A) + em.term_size(dP.T, E, dP) + np.linalg.norm(gap))
    )
    assert np.linalg.norm(gap - A.T @ gap @ A - sgn * dP.T @ E @ dP, 2) <= identity_tol
    excess = float(np.sum(gap * game.Sigma))
    Y = state_matrix(game, K, L)
    zYz = (z @ Y @ z.T).item()
    expected = -lam[0] * t**2 * zYz  # > 0
    # both values carry their X's rounding (the excess is their difference), the prediction its factors'
    floor = em.trace_error(X, e, game.Sigma) + em.trace_error(star.X, e_star, game.Sigma)
    predicted = expected * ((dE + em.gamma(game.n) * np.abs(lam).max()) / abs(lam[0]))
    predicted += abs(lam[0]) * t**2 * em.state_error(A, game.Sigma, Y)
    # the predicted excess must stand out of the rounding for the test to conclude anything; where the
    # stabilizing perturbation had to be tiny the example is discarded, not failed: with expected > 3 floors
    # the checks below prove excess > 0 (or < 0)
    if not discard(
        expected > 3 * (floor + predicted),
        "one-sided saddle: the stabilizing perturbation too small to resolve",
    ):
        return
    if side == "a1-only":
        assert abs(excess - expected) <= floor + predicted  # f(K*, L) > f*: the maximizer gains
    else:
        assert abs(excess + expected) <= floor + predicted  # f(K, L*) < f*: the minimizer gains
    # the other side holds: random stabilizing perturbations of the other player's policy
    other = _unit(rng, (star.K if side == "a1-only" else star.L).shape)
    s = 0.3 * (1.0 + np.linalg.norm(star.K) + np.linalg.norm(star.L))
    for _ in range(60):
        K, L = (star.K + s * other, star.L) if side == "a1-only" else (star.K, star.L + s * other)
        if np.max(np.abs(np.linalg.eigvals(closed_loop(game, K, L)))) < 1.0:
            break
        s *= 0.5
    X = value_matrix(game, K, L)
    tol = em.value_error(game, K, L, X) + e_star
    if side == "a1-only":
        assert np.linalg.eigvalsh(X - star.X)[0] >= -tol  # K* minimizes f(., L*)
    else:
        assert np.linalg.eigvalsh(star.X - X)[0] >= -tol  # L* maximizes f(K*, .)


@budget(80)
@given(game=games("a1", max_n=MAX_N), data=st.data())
def test_comparison_lemma_1_is_an_identity(game, data):
    """NG Comparison Lemma (a) and (b), for two stabilizing pairs (K, L), (K^, L^)."""
    rng = _rng(data)
    star = assumption_report(game).gare
    K, L = _stabilizing_pair(game, star, rng, 0.2)
    Kh, Lh = _stabilizing_pair(game, star, rng, 0.2)
    X, Xh = value_matrix(game, K, L), value_matrix(game, Kh, Lh)
    A, Ah = closed_loop(game, K, L), closed_loop(game, Kh, Lh)
    dK, dL, dA = K - Kh, L - Lh, A - Ah
    U, V = U_matrix(game, K, L, X), V_matrix(game, K, L, X)
    Uh, Vh = U_matrix(game, Kh, Lh, Xh), V_matrix(game, Kh, Lh, Xh)
    R1, R2 = game.R1, game.R2
    a = (
        Ah.T @ (X - Xh) @ Ah
        + dK.T @ U
        + U.T @ dK
        - dK.T @ R1 @ dK
        + dL.T @ V
        + V.T @ dL
        + dL.T @ R2 @ dL
        - dA.T @ X @ dA
    )
    b = (
        A.T @ (X - Xh) @ A
        + dK.T @ Uh
        + Uh.T @ dK
        + dK.T @ R1 @ dK
        + dL.T @ Vh
        + Vh.T @ dL
        - dL.T @ R2 @ dL
        + dA.T @ Xh @ dA
    )
    # each term's rounding and what the value matrices' errors carry into it (tests.error_model.product_error;
    # U, V carry X's error through B'(.)A, as does their formula)
    e, eh = em.value_error(game, K, L, X), em.value_error(game, Kh, Lh, Xh)

    def dUV(X_, A_, e_):
        B = np.hstack([game.B1, game.B2])
        own = em.gamma(game.n) * em.term_size(sla.block_diag(R1, R2), np.vstack([K, L]))
        return em.product_error([B.T, X_, A_], [0.0, e_, 0.0]) + own

    D = np.vstack([dK, dL])

    def tolerance(A_, X_, e_, UV_error):
        return (
            em.product_error([A_.T, X - Xh, A_], [0.0, e + eh, 0.0])
            + 2.0 * np.linalg.norm(D, 2) * UV_error
            + em.product_error([D.T, sla.block_diag(R1, R2), D], [0.0, 0.0, 0.0])
            + em.product_error([dA.T, X_, dA], [0.0, e_, 0.0])
            + e
            + eh
        )

    assert np.linalg.norm(a - (X - Xh), 2) <= tolerance(Ah, X, e, dUV(X, A, e))
    assert np.linalg.norm(b - (X - Xh), 2) <= tolerance(A, Xh, eh, dUV(Xh, Ah, eh))


@budget(80)
@given(game=games("a1", max_n=MAX_N), data=st.data())
def test_comparison_lemma_2_is_an_identity(game, data):
    """Comparison Lemma 2 at two admissible leader policies L, L~ (X = X(L), X~ = X(L~)):
    X - X~ = A'(X - X~)A + R_L(X~) + (E K - F)'E^{-1}(E K - F), with E = R1 + B1'X~B1, F = B1'X~(A - B2 L),
    A the closed loop at (K(L), L); and R_L(X~) = dL'V~ + V~'dL - dL'O~ dL with dL = L - L~."""
    L = data.draw(admissible_starts(game, "L"), label="L")
    Lt = data.draw(admissible_starts(game, "L"), label="L~")
    lemma, riccati_map, tol = comparison_lemma_2_residuals(game, L, Lt)
    assert lemma <= tol and riccati_map <= tol
