"""Metamorphic properties: what a change of coordinates, of cost units, or a powerless maximizer must do.

- State coordinates ``x -> T x``: ``(A, B1, B2, Q, Sigma) -> (T A T^-1, T B1, T B2, T^-T Q T^-1, T Sigma T')``
  (cross terms ``S -> T^-T S``, the discount unchanged) maps the equilibrium to ``(K* T^-1, L* T^-1)``
  and ``X*`` to ``T^-T X* T^-1``, leaves the value, the Assumption 1 report and the closed-loop spectrum
  unchanged, and maps every leader iterate the same way (both paper updates are covariant:
  ``V -> V T^-1``, ``O`` unchanged).
- Cost units ``(Q, R1, R2, S1, S2) -> c (Q, R1, R2, S1, S2)``, ``c > 0``: ``X* -> c X*``, the policies and
  every leader iterate unchanged (NG: ``V``, ``O`` scale by ``c``, the default step by ``1/c``).
- A maximizer without influence (``B2 = 0``, ``S2 = 0``) leaves player 1's LQR problem: the GARE solution
  is the DARE solution of ``(A, B1, Q, R1)`` (``scipy.linalg.solve_discrete_are``, with the cross term
  ``S1`` and the discount ``b`` as ``(sqrt(b) A, -sqrt(b) B1, Q, R1, s=S1)``), ``L* = 0``.
"""

from pathlib import Path

import numpy as np
import scipy.linalg as sla
from hypothesis import event, example, given
from hypothesis import strategies as st

from lqgame import (
    LQGame,
    assumption_report,
    load_game,
    random_game,
    solve,
    solve_gare,
)
from lqgame.linalg import is_stabilizable
from lqgame.strategies import admissible_starts, games

from .. import error_model as em
from .conftest import MAX_ITER, MAX_N, budget, dims


def _rel(a, b):
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(np.linalg.norm(b), 1e-300))


def _moved(game, T, Ti):
    """The game in the state coordinates ``x -> T x`` (the cross terms ``S -> T^-T S``, the discount kept)."""
    return LQGame(
        T @ game.A @ Ti,
        T @ game.B1,
        T @ game.B2,
        Ti.T @ game.Q @ Ti,
        game.R1,
        game.R2,
        T @ game.Sigma @ T.T,
        S1=Ti.T @ game.S1,
        S2=Ti.T @ game.S2,
        discount=game.discount,
    )


def _transform(rng, n):
    """A random well-conditioned T (singular values in [0.5, 2])."""
    U = np.linalg.qr(rng.standard_normal((n, n)))[0]
    W = np.linalg.qr(rng.standard_normal((n, n)))[0]
    return (U * np.exp(rng.uniform(np.log(0.5), np.log(2.0), n))) @ W


def _transform_error(game, moved, T, Ti, X_moved) -> tuple[float, float]:
    """Bounds on how far the computed ``moved`` game's closed loop and exact ``X*`` lie from the transforms
    of ``game``'s (``T A_cl Ti``, ``Ti' X* Ti``): ``(dA_cl, dX)``.

    The moved game's matrices are products rounded at ``gamma`` of their terms, and ``Ti`` inverts ``T`` only
    to ``||T Ti - I||``: the moved game is the exact transform of a game perturbed by that much, whose closed
    loop moves by ``dA_cl <= dA + dB1 ||K*|| + dB2 ||L*||`` and state cost by ``dQ``; the value equation's
    conditioning carries ``2 ||dA_cl|| ||X|| ||A_cl|| + dQ`` into ``X`` (first order).
    """
    n = game.n
    defect = float(np.linalg.norm(T @ Ti - np.eye(n), 2))
    size = lambda *F: em.term_size(*F) + defect * float(np.prod([np.linalg.norm(M, 2) for M in F]))  # noqa: E731
    g = em.gamma(2 * n)
    f = moved.folded()
    K, L = em.gare_gains(moved, X_moved)
    Kf, Lf = moved.folded_policy("K", K), moved.folded_policy("L", L)
    dA_cl = g * (
        size(T, game.A, Ti)
        + size(T, game.B1) * float(np.linalg.norm(Kf, 2))
        + size(T, game.B2) * float(np.linalg.norm(Lf, 2))
        + size(Ti.T, game.S1)
        + size(Ti.T, game.S2)  # the cross terms fold into A~ and Q~
    )
    dQ = g * (size(Ti.T, game.Q, Ti) + size(Ti.T, game.S1) ** 2 + size(Ti.T, game.S2) ** 2)
    A_cl = f.A - f.B1 @ Kf - f.B2 @ Lf
    X_terms = 2.0 * dA_cl * float(np.linalg.norm(X_moved, 2)) * float(np.linalg.norm(A_cl, 2)) + dQ
    return dA_cl, em.value_conditioning(A_cl) * X_terms


# thorough profile, seed 407811898: cross terms folded into ||Q|| = 1.3e7 (X's 1.26e-8 apart), and a closed
# loop with cond(V) = 950 (the radii 6.3e-7 apart)
FOLDING_ROUNDS_X = load_game(Path(__file__).parent / "data" / "coordinates_folding_game.json")
GAINS_MOVE_RADIUS = load_game(Path(__file__).parent / "data" / "coordinates_radius_game.json")


@budget(80)
@given(game=games("a1", max_n=MAX_N), seed=st.integers(0, 2**32 - 1))
@example(game=FOLDING_ROUNDS_X, seed=0)
@example(game=GAINS_MOVE_RADIUS, seed=0)
def test_change_of_state_coordinates(game, seed):
    T = _transform(np.random.default_rng(seed), game.n)
    Ti = np.linalg.inv(T)
    moved = _moved(game, T, Ti)
    r, rm = assumption_report(game), assumption_report(moved)
    s, sm = r.gare, rm.gare
    assert rm.point == r.point
    # each X* carries its rounding bound, and the moved game's rounding of the transformation
    e, em_ = em.gare_error(game, s.X), em.gare_error(moved, sm.X)
    dA_cl, dX_moved = _transform_error(game, moved, T, Ti, sm.X)
    dX = em_ + dX_moved + e * np.linalg.norm(Ti, 2) ** 2
    assert np.linalg.norm(sm.X - Ti.T @ s.X @ Ti, 2) <= dX
    # the gains: both solves' gain errors, with X*'s error as just bounded
    gains = em.gare_gain_error(moved, sm.X, dX) + em.gare_gain_error(game, s.X, e) * np.linalg.norm(Ti, 2)
    assert np.linalg.norm(sm.K - s.K @ Ti, 2) <= gains and np.linalg.norm(sm.L - s.L @ Ti, 2) <= gains
    # the values: Tr(X* Sigma) is invariant; both traces carry their X's bounds
    assert abs(sm.value - s.value) <= em.trace_error(sm.X, dX, moved.Sigma) + em.trace_error(
        s.X, e, game.Sigma
    )
    # the closed loops are similar up to the gains' difference and the transformation's rounding (Bauer-Fike),
    # taken back to game's coordinates
    f = game.folded()
    dKL = np.linalg.norm(
        f.B1 @ (game.folded_policy("K", sm.K @ T) - game.folded_policy("K", s.K))
        + f.B2 @ (game.folded_policy("L", sm.L @ T) - game.folded_policy("L", s.L)),
        2,
    )
    A_cl = f.A - f.B1 @ game.folded_policy("K", s.K) - f.B2 @ game.folded_policy("L", s.L)
    shift = em.eigenvalue_shift(A_cl, dKL + np.linalg.norm(T, 2) * np.linalg.norm(Ti, 2) * dA_cl)
    assert abs(sm.spectral_radius - s.spectral_radius) <= shift
    assert abs(rm.a1_margin - r.a1_margin) < 1e-7 * max(1.0, abs(r.a1_margin))


@budget(60)
@given(
    leader=st.sampled_from(["L", "K"]),
    update=st.sampled_from(["natural-gradient", "quasi-newton"]),
    seed=st.integers(0, 2**32 - 1),
    data=st.data(),
)
def test_leader_iterates_are_covariant(leader, update, seed, data):
    game = data.draw(games("a1" if leader == "L" else "a2", max_n=dims(5)), label="game")
    P0 = data.draw(admissible_starts(game, leader), label="start")
    T = _transform(np.random.default_rng(seed), game.n)
    Ti = np.linalg.inv(T)
    moved = _moved(game, T, Ti)
    a = solve(game, leader=leader, update=update, init=P0, max_iter=MAX_ITER)
    b = solve(moved, leader=leader, update=update, init=P0 @ Ti, max_iter=MAX_ITER)
    # the stopping test measures V in the Frobenius norm, which the change of coordinates does not keep,
    # so the runs may stop at different iterations (by many on slow natural-gradient runs); the iterates
    # they share must agree
    for r in (a, b):
        assert r.converged or r.reason.startswith("max_iter"), r.reason
    # (to 1e-6: a follower's Riccati equation near a double root is solved only to ~1e-8 in either
    # coordinates, and a slow natural-gradient run carries such differences over many steps)
    for ia, ib in zip(a.history, b.history):
        P, Pm = (ia.L, ib.L) if leader == "L" else (ia.K, ib.K)
        assert np.linalg.norm(Pm - P @ Ti) <= 1e-6 * max(np.linalg.norm(P @ Ti), 1.0)
        assert abs(ia.value - ib.value) <= 1e-6 * max(abs(ia.value), np.linalg.norm(ia.X), 1.0)


def _reached(result, level: float) -> int:
    """The first iteration whose distance to the equilibrium is at most ``level`` (the count if none is)."""
    return next((it.index for it in result.history if it.residual <= level), result.iterations)


def _same_outcome(a, b, tol: float = 1e-10) -> bool:
    """Both runs converged or neither did, unless ``tol`` lies inside the band their distances jitter over
    at the end: then a run converges where a dip of that noise reaches tol, and which run dips is rounding
    (two natural-gradient runs jittering between 1e-10 and 3e-8 from iteration 1800 on: one dipped to
    9.99e-11 at iteration 2874, the lowest of the other in 3000 was 3.5e-10), so the one that did not
    converge must have come within ten times tol."""
    if a.converged == b.converged:
        return True
    other = b if a.converged else a
    return min(it.residual for it in other.history) <= 10.0 * tol


@budget(60)
@given(
    leader=st.sampled_from(["L", "K"]),
    update=st.sampled_from(["natural-gradient", "quasi-newton"]),
    c=st.sampled_from([1e-3, 0.1, 7.0, 1e3]),
    data=st.data(),
)
def test_scaling_all_costs(leader, update, c, data):
    game = data.draw(games("a1" if leader == "L" else "a2", max_n=dims(5)), label="game")
    P0 = data.draw(admissible_starts(game, leader), label="start")
    check_scaling(game, leader, update, c, P0)


def _sensitivity(game: LQGame, leader: str, update: str, P0: np.ndarray, run) -> np.ndarray:
    """How much the leader's run amplifies a perturbation: the largest ratio, up to each iteration, of the
    distance between ``run`` and a run from ``P0`` moved by ``1e-10 max(||P0||, 1)`` to that move (at
    least 1; iterations beyond the second run's end keep its last value), times ``sqrt(P0.size)``: a
    random move has about ``1 / sqrt(P0.size)`` of its length along the direction amplified most."""
    move = 1e-10 * max(float(np.linalg.norm(P0)), 1.0)
    E = np.random.default_rng(0).standard_normal(P0.shape)
    other = solve(
        game, leader=leader, update=update, init=P0 + move * E / np.linalg.norm(E), max_iter=MAX_ITER
    )
    ratios = [1.0]
    for ia, ib in zip(run.history, other.history):
        P, Pm = (ia.L, ib.L) if leader == "L" else (ia.K, ib.K)
        ratios.append(max(ratios[-1], float(np.linalg.norm(Pm - P)) / move))
    ratios = ratios[1:]
    return np.sqrt(P0.size) * np.array(ratios + [ratios[-1]] * (len(run.history) - len(ratios)))


def check_scaling(game: LQGame, leader: str, update: str, c: float, P0: np.ndarray) -> None:
    """:func:`test_scaling_all_costs` on one game and start (the regression tests call it too)."""
    scaled = LQGame(
        game.A,
        game.B1,
        game.B2,
        c * game.Q,
        c * game.R1,
        c * game.R2,
        game.Sigma,
        S1=c * game.S1,
        S2=c * game.S2,
        discount=game.discount,
    )
    s, ss = solve_gare(game), solve_gare(scaled)
    # both solutions carry their rounding bounds (tests.error_model), the scaled one in units of c: on the
    # thorough profile's draws the GARE's conditioning (||A|| = 30, R1 = 0.06 I) and the folding of the cross
    # terms (Q = -1.3e7 with S2 = 2947 folding to X* = 0.54) moved them by more than fixed 1e-9 of ||X*||
    e, es = em.gare_error(game, s.X), em.gare_error(scaled, ss.X)
    assert np.linalg.norm(ss.X - c * s.X, 2) <= es + c * e
    # the gains solve with G = R + B'X*B, which amplifies an error in X* by up to its condition number
    gains = em.gare_gain_error(game, s.X, e) + em.gare_gain_error(scaled, ss.X, es)
    assert np.linalg.norm(ss.K - s.K, 2) <= gains and np.linalg.norm(ss.L - s.L, 2) <= gains
    assert assumption_report(scaled).point == assumption_report(game).point
    a = solve(game, leader=leader, update=update, init=P0, max_iter=MAX_ITER)
    b = solve(scaled, leader=leader, update=update, init=P0, max_iter=MAX_ITER)
    # Iterations to 100 tol, not to tol: where the residual's rounding floor lies near tol, the run ends
    # when the noise dips below it (same seed: both runs reach 2.5e-8 at iteration 6, then one 2.7e-11,
    # the other 1.3e-10, 1.8e-10, 1.5e-10, 4.1e-11: 7 and 10 iterations)
    assert _same_outcome(a, b) and abs(_reached(a, 1e-8) - _reached(b, 1e-8)) <= 2 + a.iterations // 50
    check_same_run(game, scaled, leader, update, a, b, c, _sensitivity(game, leader, update, P0, a))


def check_same_run(game, scaled, leader, update, a, b, c, growth) -> None:
    """Two runs that differ only by rounding (``b`` on ``scaled``, whose values are ``c`` times ``a``'s):
    their policies within :func:`tests.error_model.run_drift` of each other, each step's rounding
    (:func:`tests.error_model.leader_step_error`, of both runs) carried by ``growth``; their value matrices
    within both rounding bounds and what the policies' difference moves them by, ``||Z|| 2 ||V|| dP``
    (the value is stationary in the follower's policy, ERRATA 16)."""
    k = min(len(a.history), len(b.history))

    def policy(it):
        return it.L if leader == "L" else it.K

    def folding(it):  # both runs take the policy to the folded coordinates and back (cross terms)
        return 2.0 * (
            em.coordinate_rounding(game, leader, policy(it))
            + em.coordinate_rounding(scaled, leader, policy(it))
        )

    steps = [folding(a.history[0])] + [
        em.leader_step_error(game, leader, update, p, q) + em.leader_step_error(scaled, leader, update, r, t)
        for p, q, r, t in zip(a.history[: k - 1], a.history[1:k], b.history[: k - 1], b.history[1:k])
    ]
    drift = em.run_drift(steps, growth[:k])
    for ia, ib, d in zip(a.history, b.history, drift):
        P, Ps = policy(ia), policy(ib)
        d = d + folding(ia)
        assert np.linalg.norm(Ps - P, 2) <= d, (ia.index, np.linalg.norm(Ps - P, 2), d)
        moved = em.value_conditioning(ia.closed_loop) * ia.natural_gradient_norm * d
        rounding = c * em.follower_error(game, leader, P, ia.X) + em.follower_error(scaled, leader, Ps, ib.X)
        assert np.linalg.norm(ib.X - c * ia.X, 2) <= rounding + c * moved


# found by this property: with B2 = 0 the scalar DARE x = a^2 x + q - (abx)^2 / (r + b^2 x) has no real root,
# and scipy.linalg.solve_discrete_are returns x = 1.1697 (residual 0.86) without an error; lqgame rejects it
SCIPY_NO_ROOT = LQGame(
    A=[[-0.9962476754507676]],
    B1=[[1.2883565904084038]],
    B2=[[0.7099080383287304, -0.4369262614556837]],
    Q=[[-0.616694487727136]],
    R1=[[7.597165307485166]],
    R2=[[0.7515979045376557, 0.015784138811437077], [0.015784138811437077, 0.7627100982728563]],
)


# found by this property (thorough profile): with B2 = 0 this n = 9 game's DARE has a stabilizing solution
# (scipy: residual 9e-12) with R1 + B1'XB1 very indefinite (smallest eigenvalue -3390); lqgame's GARE solver
# returns a candidate with relative residual 1.2e-7 and reports "no stabilizing solution" (reported)
LQR_NOT_A_MINIMUM = random_game(
    843718923, 9, 2, 2, "nash", psd_q=False, near_boundary=False, indefinite_x=True
)

# found by the thorough profile (seed 2228411234): scipy's residual on this near-boundary game is above a
# fixed 1e-8 although a stabilizing solution exists (||Y|| = 2.4e9); the acceptance now scales with ||Y||
SCIPY_ILL_CONDITIONED = random_game(
    6384, 7, 1, 1, "a1-only", psd_q=False, near_boundary=True, indefinite_x=True, sigma="random"
)

# found by the thorough profile (seed 99858011): ||A_cl|| = 1.4e4 with a Schur closed loop; Newton's steps
# wandered at 1e-5 and the game was called unsolvable (tests/unit/test_fast_kernels.py)
NEWTON_WANDERS = load_game(Path(__file__).parents[1] / "unit" / "data" / "lqr_newton_wanders.json")

# found by the thorough profile (seed 3227502965): ||A|| = 329, ||A_K|| = 319 (Schur); scipy's
# residual was 1.9e-8 of ||X|| + ||Q||, above 1e-8, where its X is 1.9e-8 from a 60-digit solution (lqgame's
# 7e-11): a residual is judged against the terms it sums, |A_K|'|X||A_K| (8.5e4 times ||X|| + ||Q|| here,
# and scipy's residual 2.2e-13 of them)
SCIPY_LARGE_TERMS = load_game(Path(__file__).parent / "data" / "lqr_scipy_residual_game.json")


@budget(80)
@example(game=SCIPY_LARGE_TERMS)
@example(game=NEWTON_WANDERS)
@example(game=SCIPY_NO_ROOT)
@example(game=LQR_NOT_A_MINIMUM)
@example(game=SCIPY_ILL_CONDITIONED)
@given(game=games("a1", max_n=MAX_N))
def test_a_maximizer_without_influence_leaves_an_LQR_problem(game):
    """B2 = 0: the GARE is player 1's DARE; either both have a stabilizing solution or neither.

    (With S2 = 0 too: the maximizer's cross term alone would still pay it x'S2 R2^-1 S2'x. A discount b and
    the cross term S1 go to scipy as they are: the DARE of (sqrt(b) A, -sqrt(b) B1, Q, R1) with s = S1.)"""
    lqr_game = LQGame(
        game.A,
        game.B1,
        np.zeros_like(game.B2),
        game.Q,
        game.R1,
        game.R2,
        game.Sigma,
        S1=game.S1,
        discount=game.discount,
    )
    b, root = game.discount, np.sqrt(game.discount)
    assert is_stabilizable(root * game.A, root * game.B1) == assumption_report(lqr_game).stabilizable
    scipy = _scipy_lqr(game, lqr_game)
    rep = assumption_report(lqr_game)
    if scipy is None:  # scipy certifies nothing: lqgame's answer, if any, must certify itself
        if rep.has_stabilizing_solution:
            bound = em.gare_error(lqr_game, rep.gare.X)
            if not em.resolvable(bound, np.linalg.norm(rep.gare.X, 2)):
                event("LQR: neither solution resolvable in double precision")
                return
            assert rep.gare.spectral_radius < 1
        return
    X, K, X_error = scipy
    if not np.linalg.eigvalsh(game.R1 + b * game.B1.T @ X @ game.B1)[0] > 0:
        # a stabilizing DARE solution that is no minimum (R1 + B1'XB1 indefinite): neither (a1) nor (a2)
        # holds, however it is reported (see LQR_NOT_A_MINIMUM)
        assert not rep.holds, rep.reason
        return
    assert rep.has_stabilizing_solution, rep.reason  # lqgame finds the solution scipy's certifies
    s = rep.gare
    e = em.gare_error(lqr_game, s.X)
    assert np.linalg.norm(s.X - X, 2) <= e + X_error
    f = lqr_game.folded()
    gains = em.gain_error(f.R1, f.B1, X, f.A, lqr_game.folded_policy("K", K), X_error)
    gains += em.gare_gain_error(lqr_game, s.X, e)
    assert np.linalg.norm(s.K - K, 2) <= gains
    assert np.linalg.norm(s.L) == 0.0 or np.linalg.norm(s.L) < 1e-12 * (1.0 + np.linalg.norm(s.K))
    # R1 + B1'XB1 > 0 and R2 - B2'X B2 = R2 > 0: a Nash equilibrium; an L-leader at L0 = 0 is already there
    assert rep.point == "nash"
    r = solve(lqr_game, leader="L", init="zero")
    # its K is the follower's at L = 0, the same DARE
    e_r = em.follower_error(lqr_game, "L", r.L, r.X)
    gains_r = em.gain_error(f.R1, f.B1, r.X, f.A, lqr_game.folded_policy("K", r.K), e_r)
    assert r.converged and r.iterations == 0 and np.linalg.norm(r.K - K, 2) <= gains_r + gains


def _scipy_lqr(game, lqr_game):
    """scipy's DARE solution of the maximizer-free game, ``(X, K, bound on X's error)``, where its answer
    certifies a stabilizing solution: a Schur closed loop and an error bound (:func:`tests.error_model.
    value_error` at its gain) below 1 % of ``||X||``; otherwise None. (scipy can return a matrix that
    solves nothing without an error: a scalar DARE with no real root, found by this property.)"""
    b, root = game.discount, np.sqrt(game.discount)
    try:
        X = sla.solve_discrete_are(root * game.A, -root * game.B1, game.Q, game.R1, s=game.S1)
        # u1 = K x with x+ = A x - B1 u1: K = (R1 + b B1'XB1)^-1 (b B1'XA - S1')
        K = np.linalg.solve(game.R1 + b * game.B1.T @ X @ game.B1, b * game.B1.T @ X @ game.A - game.S1.T)
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not (np.all(np.isfinite(X)) and np.max(np.abs(np.linalg.eigvals(root * (game.A - game.B1 @ K)))) < 1):
        return None
    L = np.zeros((game.m2, game.n))
    bound = em.value_error(lqr_game, K, L, X)
    return (X, K, bound) if em.resolvable(bound, np.linalg.norm(X, 2)) else None
