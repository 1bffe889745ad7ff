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

import math

import numpy as np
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
from lqgame.linalg import EPS
from lqgame.strategies import admissible_starts, games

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
    # what rounding in f (about 1e-14 of its terms) lets a difference quotient miss by, with a margin
    floor = (
        1e-8
        * (abs(cost(game, K, L)) + np.linalg.norm(value_matrix(game, K, L)) * np.trace(game.Sigma))
        / size_P
    )
    scale_g = np.linalg.norm(gK) + np.linalg.norm(gL) + floor
    # f is a Lyapunov solve, accurate to about eps ||Y|| relative, not to a fixed 1e3 eps (thorough profile,
    # seed 3467837891: n = 2, spectral radius 0.9994, ||Y|| = 1.7e5, the difference quotient 1e-5 off)
    noise = EPS * max(1e3, 10.0 * float(np.linalg.norm(Y, 2)) / np.linalg.eigvalsh(game.Sigma)[0])
    assert np.linalg.norm(nK @ Y - gK) <= 1e-10 * scale_g and np.linalg.norm(nL @ Y - gL) <= 1e-10 * scale_g
    for _ in range(2):
        DK, DL = _unit(rng, K.shape), _unit(rng, L.shape)
        fdK = _derivative(lambda P: cost(game, P, L), K, DK, 1, 1e-2 * size_P, noise=noise)
        fdL = _derivative(lambda P: cost(game, K, P), L, DL, 1, 1e-2 * size_P, noise=noise)
        for (fd, err), exact in ((fdK, float(np.sum(gK * DK))), (fdL, float(np.sum(gL * DL)))):
            # no margin on err: _derivative's bound covered the miss on each of 300 draws with n <= 12 (the
            # largest miss 0.15 of it); the older bound, used with a margin of 10, fell 1.7 times short there
            assert abs(fd - exact) <= 1e-6 * max(abs(fd), abs(exact)) + err + floor, (fd, err, exact)
            # sharp: the difference quotients resolve the gradient, to 1e-4, or to what f's accuracy allows (a
            # difference quotient's best error grows like the noise to the power 2/3)
            resolution = 1e-4 if noise <= 1e3 * EPS else 1e-4 * np.cbrt(noise / (1e3 * EPS)) ** 2
            if resolution > 1e-2:  # f too inaccurate for a difference quotient to say much (seed 1510828153)
                event("finite differences: f's accuracy below what resolves the gradient")
                continue
            assert err <= resolution * abs(exact) + 100 * floor, (err, exact, resolution)


def _richardson(fun, P, E, h, order, f0):
    """Richardson-extrapolated central difference of ``t -> fun(P + t E)`` at 0 (error O(h^4))."""

    def diff(t):
        if order == 1:
            return (fun(P + t * E) - fun(P - t * E)) / (2.0 * t)
        return (fun(P + t * E) - 2.0 * f0 + fun(P - t * E)) / t**2

    return (4.0 * diff(h / 2) - diff(h)) / 3.0


# How much the Richardson combination at outer step h amplifies independent errors of size sigma in the
# values it combines, times h^order: the 2-norm of its stencil's weights (first order: f(+-h/2) weigh
# 4/3, f(+-h) 1/6; second order: f(+-h/2) 16/3, f(+-h) -1/3, f(0) -10)
_AMPLIFICATION = {
    1: float(np.sqrt(2 * (4 / 3) ** 2 + 2 * (1 / 6) ** 2)),
    2: float(np.sqrt(2 * (16 / 3) ** 2 + 2 / 9 + 100)),
}


def _measured_noise(fun, P, E, f0, spacing):
    """The rounding noise of ``t -> fun(P + t E)`` near 0, measured (absolute).

    On nine points ``spacing`` apart a smooth function's sixth differences vanish, while
    independent errors of size sigma give sixth differences of size ``sqrt(924) sigma``
    (924 = the sum of the squared binomial weights); the largest of the three windows over
    ``sqrt(924)`` is the estimate. Returns 0 when a point leaves the function's domain.
    """
    from lqgame import NotStabilizingError

    try:
        v = np.array([f0 if i == 0 else fun(P + i * spacing * E) for i in range(-4, 5)])
    except NotStabilizingError:
        return 0.0
    weights = np.array([(-1.0) ** k * math.comb(6, k) for k in range(7)])
    return max(abs(weights @ v[j : j + 7]) for j in range(3)) / np.sqrt(924.0)


def _derivative(fun, P, E, order, h0, noise=None):
    """First or second directional derivative by Richardson extrapolation with an adaptive step.

    Returns ``(estimate, error)``. Estimates ``e_j`` at the steps ``h_j = h0 / 4^j`` (a step
    whose points leave the function's domain, ``NotStabilizingError``, is skipped), down to
    the step where rounding, about ``1e3 eps |f| / h^order``, would exceed 1e-4 of
    ``|f| / h0^order``. The error bound of ``e_j`` (j >= 1) is

        |e_j - e_{j-1}| + |e_{j-1} - e_{j-2}| / 16 + 3 a sigma / h_j^order,

    the first term its truncation (bounded by its predecessor's), the second what that
    predecessor's own truncation can hide when the two agree by chance (the third step; the
    truncation falls by 256 per step once the steps are small), the third its rounding: the
    noise ``sigma`` of ``fun`` (the larger of ``noise |f|``, ``noise`` its relative accuracy,
    ``1e3 eps`` unless given, and the noise measured by :func:`_measured_noise`), amplified by
    the stencil (``a``, :data:`_AMPLIFICATION`), three standard deviations. Returned: the
    estimate with the smallest bound, and that bound. The games differ in scale by orders of
    magnitude, so no fixed step fits them all.
    """
    from lqgame import NotStabilizingError

    f0 = fun(P)
    eps = np.finfo(float).eps
    noise = 1e3 * eps if noise is None else noise
    sigma = max(noise * abs(f0), _measured_noise(fun, P, E, f0, 1e-6 * h0))
    h, estimates = h0, []
    # the steps as for a function accurate to 1e3 eps (a larger noise would stop the steps before the
    # truncation error is small); the noise enters the error bounds below
    while 1e3 * eps * abs(f0) / h**order <= 1e-4 * max(abs(f0), 1e-300) / h0**order:
        try:
            estimates.append((_richardson(fun, P, E, h, order, f0), h))
        except NotStabilizingError:
            estimates.clear()  # only contiguous estimates inside the domain are compared
        h /= 4.0
    assert len(estimates) >= 2, "the finite differences never stayed inside the stabilizing set"
    e = [est for est, _ in estimates]
    bounds = [
        abs(e[j] - e[j - 1])
        + (abs(e[j - 1] - e[j - 2]) / 16.0 if j >= 2 else 0.0)
        + 3.0 * _AMPLIFICATION[order] * sigma / estimates[j][1] ** order
        for j in range(1, len(e))
    ]
    k = int(np.argmin(bounds))
    return e[k + 1], bounds[k]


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
    H = hessian_value_function(game, star.X, star.Y, leader)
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
        # g is a Riccati solve, accurate to about eps ||Y*|| relative (Y* = A_cl Y* A_cl' + Sigma), not to
        # a fixed 1e3 eps: on a 9-state draw of the thorough profile (seed 993832118, ||Y*|| = 1.5e5) two
        # solver versions' values differed by 6e-12 relative and the second difference missed by 6e-4
        noise = EPS * max(1e3, 10.0 * float(np.linalg.norm(star.Y, 2)) / np.linalg.eigvalsh(game.Sigma)[0])
        fd, err = _derivative(value, P_star, E, 2, h0, noise=noise)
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
    tol = 1e-9 * max(np.linalg.norm(star.X, 2), 1.0)
    # each perturbation separately (the pair's stabilizing size may not stabilize it alone: halve)
    for which in ("K", "L"):
        Kp, Lp = (K, star.L) if which == "K" else (star.K, L)
        for _ in range(60):
            if np.max(np.abs(np.linalg.eigvals(closed_loop(game, Kp, Lp)))) < 1.0:
                break
            Kp, Lp = (0.5 * (Kp + star.K), Lp) if which == "K" else (Kp, 0.5 * (Lp + star.L))
        X = value_matrix(game, Kp, Lp)
        if which == "K":
            assert np.linalg.eigvalsh(X - star.X)[0] >= -tol
            assert cost(game, Kp, Lp) >= star.value - tol * np.trace(game.Sigma)
        else:
            assert np.linalg.eigvalsh(star.X - X)[0] >= -tol
            assert cost(game, Kp, Lp) <= star.value + tol * np.trace(game.Sigma)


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
    # the terms carry the rounding errors of X and X* magnified by A'(.)A (||A|| reached 14 on a thorough
    # draw)
    identity_tol = 1e-9 * max(np.linalg.norm(X), 1.0) * (1.0 + np.linalg.norm(A, 2) ** 2)
    assert np.linalg.norm(gap - A.T @ gap @ A - sgn * dP.T @ E @ dP) <= identity_tol
    excess = float(np.sum(gap * game.Sigma))
    expected = -lam[0] * t**2 * (z @ state_matrix(game, K, L) @ z.T).item()  # > 0
    # the computed X and X* carry rounding errors of about 1e-10 of ||X*|| (the excess is a difference of
    # them)
    floor = 1e-9 * np.linalg.norm(star.X) * np.trace(game.Sigma)
    # the predicted excess must stand out of the rounding for the test to conclude anything; where the
    # stabilizing perturbation had to be tiny (8.7 floors on an n = 9 draw of the thorough profile) the
    # example is discarded, not failed: with expected > 3 floors the checks below prove excess > 0 (or < 0)
    if not discard(
        expected > 3 * floor, "one-sided saddle: the stabilizing perturbation too small to resolve"
    ):
        return
    if side == "a1-only":
        assert abs(excess - expected) <= 1e-6 * expected + floor  # f(K*, L) > f*: the maximizer gains
    else:
        assert abs(excess + expected) <= 1e-6 * expected + floor  # f(K, L*) < f*: the minimizer gains
    # the other side holds: random stabilizing perturbations of the other player's policy
    tol = 1e-9 * max(np.linalg.norm(star.X, 2), 1.0)
    other = _unit(rng, (star.K if side == "a1-only" else star.L).shape)
    s = 0.3 * (1.0 + np.linalg.norm(star.K) + np.linalg.norm(star.L))
    for _ in range(60):
        K, L = (star.K + s * other, star.L) if side == "a1-only" else (star.K, star.L + s * other)
        if np.max(np.abs(np.linalg.eigvals(closed_loop(game, K, L)))) < 1.0:
            break
        s *= 0.5
    X = value_matrix(game, K, L)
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
    scale = np.linalg.norm(X) + np.linalg.norm(Xh) + 1.0
    assert np.linalg.norm(a - (X - Xh)) <= 1e-9 * scale
    assert np.linalg.norm(b - (X - Xh)) <= 1e-9 * scale


@budget(80)
@given(game=games("a1", max_n=MAX_N), data=st.data())
def test_comparison_lemma_2_is_an_identity(game, data):
    """Comparison Lemma 2 at two admissible leader policies L, L~ (X = X(L), X~ = X(L~)):
    X - X~ = A'(X - X~)A + R_L(X~) + (E K - F)'E^{-1}(E K - F), with E = R1 + B1'X~B1, F = B1'X~(A - B2 L),
    A the closed loop at (K(L), L); and R_L(X~) = dL'V~ + V~'dL - dL'O~ dL with dL = L - L~."""
    L = data.draw(admissible_starts(game, "L"), label="L")
    Lt = data.draw(admissible_starts(game, "L"), label="L~")
    lemma, riccati_map = comparison_lemma_2_residuals(game, L, Lt)
    assert lemma <= 1e-9 and riccati_map <= 1e-9
