"""C11 (beyond the paper): the leader-follower algorithms driven only by simulated rollouts.

On generated Nash games (n <= 3, m1, m2 <= 2, spectral radius of the equilibrium closed
loop at most 0.9):

- with the default budget, the estimates of :class:`lqgame.modelfree.Oracle` agree with the
  model's natural gradients within ``1e-4`` of the scale of their terms, and with the
  follower's and leader's curvatures ``E``, ``O`` within ``1e-6`` relative, for both estimators
  (measured worst case over 150 games: 3e-7 and 1e-11);
- the model-free loops (natural-gradient or quasi-Newton leader, natural-gradient
  follower, either estimator) from an admissible start end converged, every iterate
  stabilizing, within ``1e-2`` relative of the GARE solution ``X*`` and of ``(K*, L*)``, or
  stop saying which budget ran out; before the first iterate that budget is the horizon, where
  the follower's best response at ``L_0`` decays too slowly for rollouts of ``max_horizon``
  steps to certify it, which the model must confirm;
- whatever ``cond(O*)`` (player 2's inputs re-expressed in other units, which maps
  ``O* -> D O* D``), a run with the defaults (``tol = 1e-3``, ``max_iter = 500``, the sample
  budget ``max_samples = 5e7`` transitions) that reports convergence is within ``2 tol`` of
  ``(K*, L*)`` (so within the documented ``1e-2``), and one that does not says which budget ran
  out first;
- on discounted games with cross terms (unfolded from those games, so each keeps its Assumption 1
  kind), the same for the estimates (the user's natural gradients, ``lqgame.natural_gradients``) and
  for the loop, in the user's coordinates.

Each example fixes its seed (drawn with the game), so a failure replays exactly. Budget: about
30 s under the ``ci`` profile.
"""

import copy

import numpy as np
from hypothesis import assume, event, given
from hypothesis import strategies as st

import lqgame
from lqgame import modelfree
from lqgame.game import unfolded
from lqgame.modelfree import ESTIMATORS, EstimationConfig, Oracle, Simulator
from lqgame.policy import O_matrix, U_matrix, V_matrix, closed_loop, value_matrix
from lqgame.strategies import admissible_starts, game_specs, games

from .. import error_model as em
from .conftest import budget

# games of the paper's form: the base that _discounted_games unfolds (the properties on discounted games and
# games with cross terms draw theirs from it, so that each keeps its Assumption 1 kind exactly)
SMALL_GAMES = games("nash", max_n=3, max_m1=2, max_m2=2, near_boundary=False, discount=1.0, cross_terms=False)
#: the same with two maximizer inputs (with one, O* is a number and cond(O*) = 1)
TWO_INPUT_GAMES = game_specs("nash", max_n=3, max_m1=2, max_m2=2, near_boundary=False).map(
    lambda spec: lqgame.random_game(**{**spec, "m2": 2})
)


@st.composite
def _discounted_games(draw) -> lqgame.LQGame:
    """A game with a discount in ``[0.5, 1]`` and cross terms, folding to a game of ``SMALL_GAMES``."""
    base = draw(SMALL_GAMES)
    beta = draw(st.floats(0.5, 1.0), label="discount")
    scale = draw(st.sampled_from([0.0, 0.3]), label="cross terms")
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1), label="cross-term seed"))
    S1 = scale * rng.standard_normal((base.n, base.m1))
    S2 = 0.5 * scale * rng.standard_normal((base.n, base.m2))
    return unfolded(base, S1=S1, S2=S2, discount=beta)


def _rel(a, b) -> float:
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(np.linalg.norm(b), 1e-300))


def _pair_distance(res, star) -> float:
    """``||(K, L) - (K*, L*)||_F / ||(K*, L*)||_F``."""
    return _rel(np.hstack([res.K.ravel(), res.L.ravel()]), np.hstack([star.K.ravel(), star.L.ravel()]))


#: the ways a model-free run may stop short of tol, each saying so (``ModelFreeLoop.stop`` and ``run``)
_BUDGETS = ("max_iter=", "sample budget exhausted", "the follower did not reach follower_tol")
#: and the one before its first iterate: the oracle's refusal of a pair whose state energy still decays,
#: but not to tail_tol within max_horizon (:func:`solve_or_stop_at_the_horizon`)
HORIZON_LIMIT = "not certified as stabilizing within max_horizon"
_HORIZON_EVENT = "model-free: the follower's best response at L0 decays too slowly for max_horizon"


def _log_tail_bound(game, L, horizon: int) -> float:
    """``log`` of a bound on every sampled certificate, at ``horizon``, of the best response at ``L``.

    The oracle's ``tail = sum_j |A^T x_j|^2 / sum_j |x_j|^2`` (``A`` the discounted closed loop) is a
    Rayleigh quotient of ``(A^T)'A^T``, so at most ``||A^T||_2^2 <= kappa_2(V)^2 rho^(2T)`` for
    ``A = V Lambda V^-1``, whatever the states. ``rho`` is raised by its rounding (Bauer-Fike,
    :func:`tests.error_model.eigenvalue_shift`) with the best response's own: its value matrix's
    (:func:`~tests.error_model.follower_error`) carried into the gain (:func:`~tests.error_model.gain_error`)
    and back to the user's coordinates. A defective ``A`` has ``kappa_2(V) = inf``: no bound.
    """
    best = lqgame.solve_follower_riccati(game, L)
    f = game.folded()
    K_folded, L_folded = game.folded_policy("K", best.K), game.folded_policy("L", L)
    X_error = em.follower_error(game, "L", L, best.X)
    dK = em.gain_error(f.R1, f.B1, best.X, f.A - f.B2 @ L_folded, K_folded, X_error)
    dK += em.coordinate_rounding(game, "K", best.K)
    A = closed_loop(game, best.K, L)
    eigenvalues, V = np.linalg.eig(A)
    kappa = float(np.linalg.cond(V))
    if not np.isfinite(kappa):
        return np.inf
    rho = float(np.max(np.abs(eigenvalues))) + em.eigenvalue_shift(A, float(np.linalg.norm(f.B1, 2)) * dK)
    return 2.0 * np.log(kappa) + 2.0 * horizon * np.log(rho)


def solve_or_stop_at_the_horizon(game, L0, **options):
    """``modelfree.solve(game, init=L0, **options)``, or None where it stops at the horizon limit.

    From an admissible ``L0`` (the model says the follower's best response there is stabilizing) the
    rollouts cannot certify the follower's iterates as they approach a best response whose closed
    loop decays too slowly for the default ``max_horizon`` (a thorough draw: spectral radius 0.99930,
    ``||A^8192||_2^2 = 1.2e-5`` against ``tail_tol = 1e-8``; with ``max_horizon = 16384`` it converged):
    the run must then stop with :class:`lqgame.AssumptionError` naming the horizon, and may do so only
    where some rollouts could refuse the best response at the longest horizon
    (:func:`_log_tail_bound` above ``tail_tol``): a best response that every sample certifies is
    reachable.
    """
    try:
        return modelfree.solve(game, init=L0, **options)
    except lqgame.AssumptionError as exc:
        assert HORIZON_LIMIT in str(exc), str(exc)
    config = EstimationConfig()  # the defaults: max_horizon is the last doubling of the first horizon, 64
    bound = _log_tail_bound(game, L0, config.max_horizon)
    assert bound > np.log(config.tail_tol), (np.exp(bound), config.tail_tol)
    return None


def _replayable_oracle(game, rng, estimator, **options):
    """An oracle and a function that builds it again, same states and directions, at another radius."""
    sim_seed = rng.integers(2**32)
    state = copy.deepcopy(rng)

    def make(factor: float = 1.0) -> Oracle:
        oracle = Oracle(Simulator(game, seed=sim_seed), copy.deepcopy(state), estimator=estimator, **options)
        oracle.radius *= factor
        return oracle

    return make(), make


def _assert_natural_gradients(make, K, L, eK, eL, models, allowed) -> None:
    """The estimates ``eK``, ``eL`` within ``allowed`` of the model's, less the two-point smoothing bias.

    The zeroth-order estimator's bias is ``O(r^2)`` and its constant is the cost's third derivative, which
    grows without bound towards the stability boundary: on a 3-state draw with spectral radius 0.963 and
    ``||N_K|| = 146`` (thorough profile, seed 993832118) the default radius missed by 5e-4 to 2e-3
    relative, and by 5e-6 at a tenth of it. Where an estimate misses ``allowed``, the same rollouts' states
    and directions at half the radius measure the bias, and Richardson's combination
    ``(4 g(r/2) - g(r)) / 3``, which cancels it, must then be within ``allowed`` (truncation, sampling or a
    wrong identity would not cancel).
    """
    estimates = {"K": eK, "L": eL}
    for player in ("K", "L"):
        error = np.linalg.norm(estimates[player].natural_gradient - models[player])
        if error <= allowed[player]:
            continue
        assert estimates[player].radius > 0, (player, error)  # the q-function estimator has no bias
        event("zeroth-order: a smoothing bias above 1e-4, cancelled by halving the radius")
        full, half = make(1.0), make(0.5)
        g_full = [full.estimate(K, L, p) for p in ("K", "L")][("K", "L").index(player)].natural_gradient
        g_half = [half.estimate(K, L, p) for p in ("K", "L")][("K", "L").index(player)].natural_gradient
        assert np.array_equal(g_full, estimates[player].natural_gradient)  # the replay is exact
        assert np.linalg.norm((4 * g_half - g_full) / 3 - models[player]) <= allowed[player], (player, error)


@budget(100)
@given(game=SMALL_GAMES, estimator=st.sampled_from(ESTIMATORS), data=st.data())
def test_estimates_agree_with_the_model(game, estimator, data):
    star = lqgame.solve_gare(game)
    s = data.draw(st.floats(0.0, 1.0), label="L = s L*")
    L = s * star.L
    try:
        K = lqgame.solve_follower_riccati(game, L).K
    except lqgame.NotStabilizingError:
        assume(False)
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1), label="seed"))
    D = rng.standard_normal(K.shape)
    K = K + 0.05 * (1.0 + np.linalg.norm(K)) * D / np.linalg.norm(D)  # off the best response: U != 0
    A_cl = closed_loop(game, K, L)
    assume(max(abs(np.linalg.eigvals(A_cl))) < 0.97)
    X = value_matrix(game, K, L)
    oracle, make = _replayable_oracle(game, rng, estimator)
    eK = oracle.estimate(K, L, "K")
    eL = oracle.estimate(K, L, "L")
    scale_U = np.linalg.norm(game.R1 @ K) + np.linalg.norm(game.B1.T @ X @ A_cl)
    scale_V = np.linalg.norm(game.R2 @ L) + np.linalg.norm(game.B2.T @ X @ A_cl)
    models = {"K": 2 * U_matrix(game, K, L, X), "L": 2 * V_matrix(game, K, L, X)}
    _assert_natural_gradients(make, K, L, eK, eL, models, {"K": 2e-4 * scale_U, "L": 2e-4 * scale_V})
    assert _rel(eK.E, game.R1 + game.B1.T @ X @ game.B1) <= 1e-6
    assert _rel(eL.O, O_matrix(game, X, leader="L")) <= 1e-6
    # the gradient is the natural gradient in the metric Y_hat of the same rollouts
    assert np.linalg.eigvalsh(eK.Y)[0] > 0
    assert np.allclose(
        eK.gradient, eK.natural_gradient @ eK.Y, rtol=1e-8, atol=1e-12 * np.abs(eK.gradient).max()
    )
    assert eK.tail <= oracle.tail_tol and eL.tail <= oracle.tail_tol


@budget(20)
@given(
    game=SMALL_GAMES,
    update=st.sampled_from(modelfree.UPDATES),
    estimator=st.sampled_from(ESTIMATORS),
    data=st.data(),
)
def test_model_free_loop_reaches_the_gare_solution(game, update, estimator, data):
    L0 = data.draw(admissible_starts(game, "L", far=False), label="L0")
    seed = data.draw(st.integers(0, 2**31), label="seed")
    res = solve_or_stop_at_the_horizon(
        game, L0, seed=seed, update=update, estimation=modelfree.EstimationConfig(estimator=estimator)
    )
    if res is None:
        event(_HORIZON_EVENT)
        return
    star = lqgame.solve_gare(game)
    if not res.converged:
        # rollouts must be long where the follower's best response at L0 is barely stable (the thorough
        # profile drew an n = 3 game whose best response at L0 has spectral radius 0.9969, its state cost
        # Q - L0'R2L0 having eigenvalue -4: the first best response spent the 5e7 budget); the run must then
        # say so, never return a false success. (A barely stable *start* is annealed:
        # tests/unit/test_modelfree.py.)
        if res.reason.startswith("max_iter"):
            # the estimators' bias can hold the leader at a distance above tol (thorough profile, seed
            # 2532713296: n = 1, A = 93, K* = 60, the zeroth-order leader stays 1 % from L* for 480
            # iterations); the run must then say how far it is: its estimate within 3x of the truth
            L_scale = max(
                np.linalg.norm(star.L), 1e-3 * np.hypot(np.linalg.norm(star.K), np.linalg.norm(star.L))
            )
            true = np.linalg.norm(res.L - star.L) / L_scale
            last = res.history[-1].residual
            assert last > 1e-3 and true <= 3 * last, (res.reason, true)  # 1e-3: solve's default tol
            event("model-free: max_iter at the estimators' bias floor")
            return
        rho_response = lqgame.solve_follower_riccati(game, L0).spectral_radius
        assert res.reason.startswith("sample budget exhausted") and rho_response > 0.99, (
            res.reason,
            rho_response,
        )
        event("model-free: the follower's best response at L0 barely stable, budget exhausted")
        return
    assert res.converged, res.reason
    assert all(it.spectral_radius < 1 for it in res.history)
    assert _rel(res.X, star.X) <= 1e-2
    # the former stopping rule bounded the estimated relative natural gradient, not the distance: near L*
    # the natural gradient is -2 O*(L - L*) to first order (ERRATA 16), so
    # ||L - L*|| ~ ||N_hat|| / (2 lambda_min(O*)), which exceeded 1e-2 ||L*|| where O* is ill-conditioned
    # (a thorough draw with cond(O*) = 9.6 stopped at a distance of 1.45e-2, and this first-order estimate
    # gave 0.04643 for the observed 0.04638); this bound is kept, and the one below, on the distance itself,
    # now holds too
    O_min = np.linalg.eigvalsh(lqgame.O_matrix(game, star.X, leader="L"))[0]
    predicted = res.history[-1].natural_gradient_norm / (2.0 * O_min) / max(np.linalg.norm(star.L), 1e-300)
    allowed = max(1e-2, 2.0 * predicted)
    distance = _pair_distance(res, star)
    assert distance <= allowed
    # tol (1e-3) bounds the estimated distance of the pair to the equilibrium (the Newton step of the saddle
    # point from the estimated curvature), a first-order estimate: measured within 10 % of the distance on 120
    # draws like these; so a converged run is within 2 tol, and within the promised 1e-2
    assert distance <= 2e-3, (distance, res.history[-1].residual)
    assert res.samples <= modelfree.DEFAULT_MAX_SAMPLES


@budget(20)
@given(
    game=TWO_INPUT_GAMES,
    units=st.sampled_from([0.1, 0.3, 1.0]),
    update=st.sampled_from(modelfree.UPDATES),
    estimator=st.sampled_from(ESTIMATORS),
    data=st.data(),
)
def test_a_converged_run_is_within_tol_of_the_equilibrium_whatever_cond_O(
    game, units, update, estimator, data
):
    # player 2's first input in units 1/units times larger: the same game, O* -> D O* D (cond(O*) up to
    # about 100 times larger), L* -> D^{-1} L*; the natural-gradient leader needs up to cond(O*) times more
    # iterations
    D = np.eye(game.m2)
    D[0, 0] = units
    g = lqgame.LQGame(game.A, game.B1, game.B2 @ D, game.Q, game.R1, D @ game.R2 @ D, game.Sigma)
    star = lqgame.solve_gare(g)
    cond = float(np.linalg.cond(lqgame.O_matrix(g, star.X, leader="L")))
    event(f"cond(O*) {'< 10' if cond < 10 else '10 to 100' if cond < 100 else '>= 100'}")
    L0 = data.draw(admissible_starts(g, "L", far=False), label="L0")
    seed = data.draw(st.integers(0, 2**31), label="seed")
    res = solve_or_stop_at_the_horizon(
        g, L0, seed=seed, update=update, estimation=modelfree.EstimationConfig(estimator=estimator)
    )
    if res is None:
        event(_HORIZON_EVENT)
        return
    assert res.samples <= modelfree.DEFAULT_MAX_SAMPLES
    if not res.converged:
        # honest: a budget ran out first, and the reason says which (never a false success)
        assert res.reason.startswith(_BUDGETS), res.reason
        event(f"model-free: stopped by {res.reason.split(' ')[0]}")
        return
    assert all(it.spectral_radius < 1 for it in res.history)
    distance = _pair_distance(res, star)
    assert distance <= 2e-3, (distance, res.history[-1].residual, cond)  # 2 tol: see the property above


@budget(50)
@given(game=_discounted_games(), estimator=st.sampled_from(ESTIMATORS), data=st.data())
def test_estimates_on_discounted_games_with_cross_terms_are_the_users_gradients(game, estimator, data):
    # nature simulates the game as given (undiscounted, with its cross terms) and the oracle weights by b^t:
    # the estimates are the user's natural gradients (lqgame.natural_gradients folds), to the tolerances of
    # test_estimates_agree_with_the_model with the scales of the folded game's terms
    star = lqgame.solve_gare(game)
    L = data.draw(st.floats(0.0, 1.0), label="L = s L*") * star.L
    try:
        K = lqgame.solve_follower_riccati(game, L).K
    except lqgame.NotStabilizingError:
        assume(False)
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1), label="seed"))
    D = rng.standard_normal(K.shape)
    K = K + 0.05 * (1.0 + np.linalg.norm(K)) * D / np.linalg.norm(D)
    A_cl = closed_loop(game, K, L)  # the discounted closed loop sqrt(b) (A - B1 K - B2 L)
    assume(max(abs(np.linalg.eigvals(A_cl))) < 0.97)
    X, f = value_matrix(game, K, L), game.folded()
    oracle, make = _replayable_oracle(game, rng, estimator, discount=game.discount)
    eK, eL = oracle.estimate(K, L, "K"), oracle.estimate(K, L, "L")
    NK, NL = lqgame.natural_gradients(game, K, L)
    scale_U = np.linalg.norm(f.R1 @ game.folded_policy("K", K)) + np.linalg.norm(f.B1.T @ X @ A_cl)
    scale_V = np.linalg.norm(f.R2 @ game.folded_policy("L", L)) + np.linalg.norm(f.B2.T @ X @ A_cl)
    _assert_natural_gradients(
        make, K, L, eK, eL, {"K": NK, "L": NL}, {"K": 2e-4 * scale_U, "L": 2e-4 * scale_V}
    )
    assert _rel(eK.E, f.R1 + f.B1.T @ X @ f.B1) <= 1e-6
    assert _rel(eL.O, O_matrix(game, X, leader="L")) <= 1e-6
    assert eK.tail <= oracle.tail_tol and eK.discount == game.discount


def check_loop_on_a_discounted_game(game, L0, seed: int, update: str) -> str:
    """The model-free loop from the admissible ``L0``: converged within ``2 tol``, or stopped by a budget.

    Returns how it ended: ``"converged"``, ``"max_horizon"`` (:func:`solve_or_stop_at_the_horizon`) or
    the first word of the budget's reason.
    """
    res = solve_or_stop_at_the_horizon(game, L0, seed=seed, update=update)
    if res is None:
        return "max_horizon"
    if not res.converged:
        assert res.reason.startswith(_BUDGETS), res.reason
        return res.reason.split(" ")[0]
    star = lqgame.solve_gare(game)
    root = np.sqrt(game.discount)
    for it in res.history:  # the report: the user's policies, the discounted closed loop
        assert it.spectral_radius < 1
        assert np.allclose(it.closed_loop, root * (game.A - game.B1 @ it.K - game.B2 @ it.L), atol=1e-12)
    assert _rel(res.X, star.X) <= 1e-2
    assert _pair_distance(res, star) <= 2e-3  # 2 tol, as on the games without discount
    return "converged"


@budget(10)
@given(game=_discounted_games(), update=st.sampled_from(modelfree.UPDATES), data=st.data())
def test_model_free_loop_on_discounted_games_with_cross_terms(game, update, data):
    L0 = data.draw(admissible_starts(game, "L", far=False), label="L0")
    seed = data.draw(st.integers(0, 2**31), label="seed")
    outcome = check_loop_on_a_discounted_game(game, L0, seed, update)
    if outcome == "max_horizon":
        event(_HORIZON_EVENT)
    elif outcome != "converged":
        event(f"model-free: stopped by {outcome}")
