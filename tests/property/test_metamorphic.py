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
    NotStabilizingError,
    assumption_report,
    load_game,
    random_game,
    solve,
    solve_gare,
    state_matrix,
)
from lqgame.linalg import EPS, is_stabilizable, solve_state_lyapunov, term_magnitude
from lqgame.strategies import admissible_starts, games

from .conftest import MAX_N, budget, dims
from .test_leaders import MAX_ITER, _gare_accuracy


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


def _folding_scale(game) -> float:
    """The size of the terms the folded state cost sums: ``||Q|| + ||S1 R1^-1 S1'|| + ||S2 R2^-1 S2'||``."""
    return float(
        np.linalg.norm(game.Q)
        + np.linalg.norm(game.S1 @ np.linalg.solve(game.R1, game.S1.T))
        + np.linalg.norm(game.S2 @ np.linalg.solve(game.R2, game.S2.T))
    )


def _folding_accuracy(game, X: np.ndarray, Y: np.ndarray) -> float:
    """The relative accuracy of a value matrix ``X`` (state matrix ``Y``) that the folded state cost allows:
    ``Q~`` is rounded at eps times :func:`_folding_scale`, and ``X`` moves by up to ``||Y||`` times that (ten
    times it here). Found by the thorough profile (seed 407811898): ``||Q|| = 1.3e7`` with ``S1 = 4.5e3``,
    two games' ``X*`` 1.26e-8 apart where each was 3e-11 from its own folded game's 60-digit solution; this
    is 5.8e-6 there."""
    return 10 * EPS * _folding_scale(game) * float(np.linalg.norm(Y)) / max(float(np.linalg.norm(X)), 1e-300)


def _eigenvalue_shift(game, s, sm, T) -> float:
    """Bauer-Fike's bound ``cond(V) ||B1 dK + B2 dL||_2`` on how far the eigenvalues of the GARE point's
    closed loop (eigenvectors ``V``) move when its gains change from ``s``'s to ``sm``'s, taken back to
    ``game``'s coordinates (``K_moved T``); in the folded form, whose closed loop the radius is of."""
    f = game.folded()
    K, L = game.folded_policy("K", s.K), game.folded_policy("L", s.L)
    dK, dL = game.folded_policy("K", sm.K @ T) - K, game.folded_policy("L", sm.L @ T) - L
    V = np.linalg.eig(f.A - f.B1 @ K - f.B2 @ L)[1]
    return float(np.linalg.cond(V) * np.linalg.norm(f.B1 @ dK + f.B2 @ dL, 2))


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
    # folding the cross terms rounds Q~, which X* carries (:func:`_folding_accuracy`)
    assert _rel(sm.X, Ti.T @ s.X @ Ti) < max(1e-8, _folding_accuracy(game, s.X, s.Y))
    assert _rel(sm.K, s.K @ Ti) < 1e-7 and _rel(sm.L, s.L @ Ti) < 1e-7
    # which Tr(dQ~ Y*) carries into the value (thorough profile, seed 993832118: n = 1, L* = 1796 from S2,
    # values 5e-9 apart, both residuals at eps); the fixed bound or that
    folding = 1e2 * EPS * _folding_scale(game) * np.linalg.norm(s.Y) * np.trace(game.Sigma)
    assert abs(sm.value - s.value) <= max(
        1e-9 * (abs(s.value) + np.linalg.norm(s.X) * np.trace(game.Sigma)), folding
    )
    # eigenvalues of a non-normal closed loop move by up to ~sqrt(eps) under rounding, and by what the gains'
    # difference moves them, at most cond(V) ||B dKL|| (Bauer-Fike; the same seed: cond(V) = 950, the radii
    # 6.3e-7 apart)
    assert abs(sm.spectral_radius - s.spectral_radius) < max(1e-7, _eigenvalue_shift(game, s, sm, T))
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
    """The first iteration whose relative natural gradient is at most ``level`` (the count if none is)."""
    return next((it.index for it in result.history if it.residual <= level), result.iterations)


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
    # both solutions carry the rounding the GARE's conditioning allows (thorough profile, seed 2532713296:
    # ||A|| = 30, R1 = 0.06 I, both residuals 2e-16, the L's 1.2e-8 apart): fixed bounds or that accuracy
    # and the folded state cost's rounding (thorough profile, seed 2855029305: Q = -1.3e7 with S2 = 2947 fold
    # to a game with X* = 0.54, the X's 8.7e-9 apart; :func:`_folding_accuracy` 4e-7)
    acc = max(_gare_accuracy(game, s), _folding_accuracy(game, s.X, s.Y))
    assert _rel(ss.X, c * s.X) < max(1e-9, acc)
    # the gains solve with G = R + B'X*B, which amplifies an error in X* by up to its condition number
    # (thorough profile, seed 8984683: cond(G) = 4.1e4, the X's 7.8e-11 apart, the L's 1.2e-8)
    f = game.folded()
    G = sla.block_diag(f.R1, -f.R2) + np.hstack([f.B1, f.B2]).T @ s.X @ np.hstack([f.B1, f.B2])
    gains = max(1e-8, 10 * acc * np.linalg.cond(G))
    assert _rel(ss.K, s.K) < gains and _rel(ss.L, s.L) < gains
    assert assumption_report(scaled).point == assumption_report(game).point
    a = solve(game, leader=leader, update=update, init=P0, max_iter=MAX_ITER)
    b = solve(scaled, leader=leader, update=update, init=P0, max_iter=MAX_ITER)
    # Iterations to 100 tol, not to tol: where the residual's rounding floor lies near tol, the run ends
    # when the noise dips below it (same seed: both runs reach 2.5e-8 at iteration 6, then one 2.7e-11,
    # the other 1.3e-10, 1.8e-10, 1.5e-10, 4.1e-11: 7 and 10 iterations)
    assert a.converged == b.converged and abs(_reached(a, 1e-8) - _reached(b, 1e-8)) <= 2 + a.iterations // 50
    growth = _sensitivity(game, leader, update, P0, a)
    for ia, ib in zip(a.history, b.history):
        # the two runs' rounding differences add up, by a step's rounding per iteration of a non-expanding
        # update (thorough profile, seed 8984683: over 1693 natural-gradient iterations with lambda_min(O*)
        # = 3e-4, the L's 2.2e-8 apart near the end, each 3e-7 from L*, the residuals the same to two
        # digits), and more where the update expands perturbations on the way (seed 407811898: 2e-11 apart at
        # iteration 5, 3.2e-8 at 36, where a start moved by 1e-10 has grown 28 and 326 times): per iteration a
        # rounding of 1e4 eps (the best responses' and the step's; about 3e3 eps there), times that growth
        drift = max(1e-8 * (1.0 + ia.index / 100.0), 1e4 * EPS * (1.0 + ia.index) * growth[ia.index])
        P, Ps = (ia.L, ib.L) if leader == "L" else (ia.K, ib.K)
        assert np.linalg.norm(Ps - P) <= drift * max(np.linalg.norm(P), 1.0)
        if not _rel(ib.X, c * ia.X) < drift:  # the folding's rounding, as for X* above (seed 2855029305)
            folding = _folding_accuracy(game, ia.X, state_matrix(game, ia.K, ia.L))
            assert _rel(ib.X, c * ia.X) < max(drift, folding)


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
    try:
        X = sla.solve_discrete_are(root * game.A, -root * game.B1, game.Q, game.R1, s=game.S1)
        # u1 = K x with x+ = A x - B1 u1: K = (R1 + b B1'XB1)^-1 (b B1'XA - S1')
        K = np.linalg.solve(game.R1 + b * game.B1.T @ X @ game.B1, b * game.B1.T @ X @ game.A - game.S1.T)
        # scipy can return a matrix that solves nothing (e.g. a scalar DARE with no real root, found
        # by this property): accept its answer only with a small residual and a Schur closed loop
        A_K = root * (game.A - game.B1 @ K)
        stage = game.Q + K.T @ game.R1 @ K + game.S1 @ K + K.T @ game.S1.T
        residual = np.linalg.norm(A_K.T @ X @ A_K + stage - X)
        schur = bool(np.all(np.isfinite(X)) and np.max(np.abs(np.linalg.eigvals(A_K))) < 1)
        # a backward-stable solver's residual is about eps times the conditioning of the closed loop's
        # Stein operator, ||Y|| with Y = A_K Y A_K' + I (found by the thorough profile: scipy's residual
        # was 4.4e-8 of the scale on a near-boundary n = 7 game with ||Y|| = 2.4e9, where a stabilizing
        # solution exists and lqgame's residual is 2e-15); a fixed 1e-8 would call that "no solution"
        try:
            conditioning = np.linalg.norm(solve_state_lyapunov(A_K, np.eye(game.n)), 2) if schur else 1.0
        except (
            NotStabilizingError
        ):  # scipy's closed loop too near the circle for a Stein solve (seed 3467837891)
            conditioning = np.inf
        allowed = max(1e-8, EPS * conditioning)
        terms = term_magnitude(A_K.T, X, A_K) if schur else np.linalg.norm(X)  # what the residual sums
        ok = schur and residual <= allowed * (terms + np.linalg.norm(stage) + np.linalg.norm(X) + 1.0)
    except (np.linalg.LinAlgError, ValueError):
        ok = False
    rep = assumption_report(lqr_game)
    if ok and EPS * conditioning > 1e-4 and not rep.has_stabilizing_solution:
        # undecidable in double precision: scipy's closed loop is as near the circle as its rounding (thorough
        # profile, seed 993832118: spectral radius 1 - 1e-14, ||Y|| = 1.9e14, the pencil's eigenvalues within
        # 2e-15 of the circle), where lqgame's refusal is the answer the brief asks for; either is accepted
        event("LQR: a closed loop on the unit circle to rounding; no stabilizing solution decidable")
        return
    if ok and not np.isfinite(conditioning):  # both found one, scipy's too near the circle to compare with
        event("LQR: scipy's closed loop too near the circle for a Stein solve")
        return
    if ok and not np.linalg.eigvalsh(game.R1 + b * game.B1.T @ X @ game.B1)[0] > 0:
        # a stabilizing DARE solution that is no minimum (R1 + B1'XB1 indefinite): neither (a1) nor (a2)
        # holds, however it is reported (see LQR_NOT_A_MINIMUM)
        assert not rep.holds, rep.reason
        return
    assert rep.has_stabilizing_solution == ok, rep.reason
    if not ok:
        return
    s = rep.gare
    # both solutions carry errors of about eps ||Y|| (Y = A_K Y A_K' + I: the conditioning of the closed
    # loop's Stein operator, 1.7e7 on a non-normal n = 11 draw of the thorough profile, where lqgame's Newton
    # refinement and scipy's QZ differ by 1.9e-8 and scipy and SLICOT by 2.7e-9)
    Y = solve_state_lyapunov(A_K, np.eye(game.n))
    tol = max(1e-8, 1e2 * EPS * np.linalg.norm(Y, 2))
    assert _rel(s.X, X) < tol and _rel(s.K, K) < 10 * tol
    assert np.linalg.norm(s.L) == 0.0 or np.linalg.norm(s.L) < 1e-12 * (1.0 + np.linalg.norm(s.K))
    # R1 + B1'XB1 > 0 and R2 - B2'X B2 = R2 > 0: a Nash equilibrium; an L-leader at L0 = 0 is already there
    assert rep.point == "nash"
    r = solve(lqr_game, leader="L", init="zero")
    # its K is the follower's at L = 0, the same DARE, known as well as the conditioning allows (a fixed 1e-7
    # failed on NEWTON_WANDERS, 5.8e-6 off scipy's K where tol = 1.5e-4)
    assert r.converged and r.iterations == 0 and _rel(r.K, K) < 10 * tol
