"""C1-C3, C5: the leaders (Algorithms 1-3 and the K quasi-Newton mirror) on generated games.

From an admissible start (ERRATA, last section), for both leaders and both paper
updates with the exact follower (and, on small games, the iterative ones): every iterate
is stabilizing, keeps the follower's system stabilizable and ``O_j`` positive definite,
and is monotone in the p.s.d. order (ERRATA 9: ``X_{j-1} <= X_j <= X*`` when L leads,
``X* <= X_j <= X_{j-1}`` when K leads); the limit is the GARE solution (a natural-gradient
run may instead stop at ``max_iter`` when cond(O*) predicts that it needs more steps);
the quasi-Newton leader accelerates like a quadratic method; the natural-gradient leader
satisfies the key lemma's per-step ascent and C1's summability bound with its constant.
"""

import numpy as np
from hypothesis import event, given
from hypothesis import strategies as st
from hypothesis.errors import InvalidArgument

from lqgame import AssumptionError, LQGame, O_matrix, assumption_report, solve, solve_gare
from lqgame.linalg import is_stabilizable
from lqgame.policy import closed_loop
from lqgame.strategies import admissible_starts, games

from .. import error_model as em
from .conftest import MAX_ITER, budget, dims
from .test_metamorphic import _reached, _sensitivity, check_same_run

UPDATES = ("natural-gradient", "quasi-newton")
ASSUMPTION = {"L": "a1", "K": "a2"}


def _event(message: str) -> None:
    """Record a hypothesis event (shown by --hypothesis-show-statistics) when inside a property."""
    try:
        event(message)
    except InvalidArgument:  # called from a plain regression test
        pass


def _star_errors(game, star) -> tuple[float, float]:
    """``X*``'s rounding bound and that of the gains computed from it (:mod:`tests.error_model`)."""
    e = em.gare_error(game, star.X)
    return e, em.gare_gain_error(game, star.X, e)


def _iterate_errors(game, leader, result) -> list[float]:
    """Each iterate's rounding bound: its ``X`` against the exact value of its policy's best response."""
    return [em.follower_error(game, leader, _policy(it, leader), it.X) for it in result.history]


def _min_eig(M: np.ndarray) -> float:
    return float(np.linalg.eigvalsh(0.5 * (M + M.T))[0])


def _policy(it, leader):
    return it.L if leader == "L" else it.K


def _run(game, leader, update, data, **kw):
    P0 = data.draw(admissible_starts(game, leader), label="start")
    kw.setdefault("max_iter", MAX_ITER)
    return solve(game, leader=leader, update=update, init=P0, **kw)


#: how the reason of a floor stop begins (lqgame.progress.FloorDetector)
FLOOR_STOP = "the estimated relative distance to the equilibrium stopped decreasing"


def _at_its_floor(game, leader, result):
    """A floor stop hides no wrong answer: the policy is where its last distances say.

    The distance is the saddle's Newton step, the distance to the equilibrium to first order (second order
    is below 1e-19 at these distances); at its floor its computed values are rounding, so the policy lies
    within twice the smallest distance of the window of ``L*``, plus ``L*``'s own error from ``X*``'s
    (:func:`tests.error_model.gare_gain_error`). The floor must also be the one the contract allows
    (the default tol's runs end within 1e-8, issue 22).
    """
    star = result.report.gare
    floor = min(it.residual for it in result.history[-10:])
    assert floor <= 1e-8, result.reason
    K_star, L_star = em.gare_gains(game, star.X)
    P, P_star = (result.L, L_star) if leader == "L" else (result.K, K_star)
    allowed = 2.0 * floor * np.linalg.norm(P_star) + em.gare_gain_error(
        game, star.X, em.gare_error(game, star.X)
    )
    assert np.linalg.norm(P - P_star) <= allowed, (np.linalg.norm(P - P_star), allowed)
    _event("leader: stopped at its rounding floor, within it of the equilibrium")
    return False


#: how the reason of a run stopped by an iterative follower at its own rounding floor begins (lqgame.oracles)
FOLLOWER_FLOOR_STOP = "the follower did not converge at leader iteration"


def _follower_at_its_floor(result):
    """An iterative follower that stops at its rounding floor stops the run, unconverged and saying so.

    The follower's tolerance is ``tol / 100``; a floor just above it is a stop the run reports honestly
    (``converged`` False with the floor), not a wrong answer. The iterates up to it keep every per-iterate
    claim (:func:`_check_run`), and the floor must be one that leaves the leader's own accuracy: below
    ``tol``.
    """
    floor = float(result.reason.split("stopped decreasing at ")[1].split(" ")[0])
    assert "rounding floor" in result.reason and floor < 1e-10, result.reason
    _event("iterative follower: stopped at its rounding floor, below the leader's tol")
    return False


def _converged_or_slow(game, leader, result, tol=1e-10):
    """Whether ``result`` converged; if not, assert that the theory predicts more iterations than it had.

    Near L* the natural-gradient leader contracts by 1 - lambda_min(O*)/lambda_max(O*) per step
    (C9; observed on the bundled ``ill_conditioned`` game), so from an estimated distance to the
    equilibrium r_0 it needs about cond(O*) ln(r_0 / tol) steps: with cond(O*) ~ 1e3 (which random games
    reach) that is ~1e4 steps, beyond a test's budget. Only such a run may stop at max_iter.
    """
    if result.converged:
        return True
    if result.reason.startswith(FLOOR_STOP):
        return _at_its_floor(game, leader, result)
    if result.reason.startswith(FOLLOWER_FLOOR_STOP):
        return _follower_at_its_floor(result)
    assert result.update == "natural-gradient" and result.reason.startswith("max_iter"), result.reason
    star = result.report.gare
    O = np.linalg.eigvalsh(O_matrix(game, star.X, leader=leader))
    predicted = O[-1] / O[0] * np.log(result.history[0].residual / tol)
    assert predicted > 0.5 * result.iterations, (predicted, result.reason)
    _event("natural-gradient leader: cond(O*) predicts more iterations than max_iter")
    return False


def _check_run(game, leader, result):
    """The per-iterate claims C3 (and its K mirror for C5) and the limit.

    Each p.s.d. comparison allows the two sides' rounding bounds (:func:`tests.error_model.follower_error`
    for an iterate, :func:`tests.error_model.gare_error` for ``X*``).
    """
    star = result.report.gare
    converged = _converged_or_slow(game, leader, result)
    e_star, gain_star = _star_errors(game, star)
    errors = _iterate_errors(game, leader, result)
    sign = 1.0 if leader == "L" else -1.0  # L leads: X increases to X*; K leads: X decreases to X*
    root = np.sqrt(game.discount)  # the follower's discounted system (cross terms leave it alone)
    previous = None
    for it, e in zip(result.history, errors):
        assert it.spectral_radius < 1.0
        assert it.O_min > 0.0
        if leader == "L":
            assert is_stabilizable(root * (game.A - game.B2 @ it.L), root * game.B1)
        else:
            assert is_stabilizable(root * (game.A - game.B1 @ it.K), root * game.B2)
        assert _min_eig(sign * (star.X - it.X)) >= -(e + e_star)
        if previous is not None:
            assert _min_eig(sign * (it.X - previous[0].X)) >= -(e + previous[1])
        previous = (it, e)
    if not converged:
        return
    # the policy error the stopping rule allows: near P* the leader's natural gradient is -O*(P - P*) to
    # first order (ERRATA 16), so ||P - P*|| <~ ||N|| / lambda_min(O*); a factor of 5 for the first order
    last = result.history[-1]
    P, P_star = (result.L, star.L) if leader == "L" else (result.K, star.K)
    O = np.linalg.eigvalsh(O_matrix(game, star.X, leader=leader))
    allowed = 5.0 * last.natural_gradient_norm / O[0] + gain_star
    assert np.linalg.norm(P - P_star, 2) <= allowed, (np.linalg.norm(P - P_star, 2), allowed)
    # X is stationary at P*: X - X* = -sum_k A'^k dP'O* dP A^k to second order (ERRATA 16), at most
    # ||Z*|| lambda_max(O*) ||dP||^2 with Z* = A*' Z* A* + I, besides both sides' rounding
    A_star = closed_loop(game, star.K, star.L)
    X_gap = em.value_conditioning(A_star) * O[-1] * allowed**2 + errors[-1] + e_star
    assert np.linalg.norm(result.X - star.X, 2) <= X_gap
    value_gap = em.trace_error(star.X, X_gap, game.Sigma) + em.trace_error(result.X, 0.0, game.Sigma)
    assert abs(result.value - star.value) <= value_gap


@budget(100)
@given(game=games("a1", max_n=dims(5)), update=st.sampled_from(UPDATES), data=st.data())
def test_L_leader_is_monotone_stabilizing_and_reaches_the_gare_point(game, update, data):
    result = _run(game, "L", update, data)
    _check_run(game, "L", result)


def test_an_ill_conditioned_gare_limits_the_accuracy_of_the_limit():
    """Regression (thorough profile, seed 2532713296; the draw's printed values): the natural-gradient
    L-leader converges to an X that is as much a GARE solution as X* (both residuals at rounding); the GARE's
    conditioning (``||Z*|| = 4.7e5`` with ``||A|| = 50``) lets rounding move X* by more than a fixed 1e-8 of
    its norm, and the comparisons allow what the error model says."""
    game = LQGame(
        A=np.array([[-39.56382197, -20.13260391], [24.43868926, 12.38198131]]),
        B1=np.array([[-0.04635161, 0.91629163, -0.49120321], [-0.37368508, -0.20444149, -0.40142863]]),
        B2=np.array([[-1.28147714, 0.15918176], [-0.10261912, 0.43592364]]),
        Q=np.array([[-90.18039925, -43.95265061], [-43.95265061, -20.62086761]]),
        R1=np.array(
            [
                [1.60556436, -0.03770011, 0.02028299],
                [-0.03770011, 1.88575877, -0.18540786],
                [0.02028299, -0.18540786, 1.48246647],
            ]
        ),
        R2=np.array([[1.14803157, 0.32809301], [0.32809301, 1.360937]]),
        Sigma=np.eye(2),
    )
    L0 = np.array([[23.64105085, 12.03858174], [-16.26875935, -8.26941876]])
    result = solve(game, leader="L", update="natural-gradient", init=L0, max_iter=MAX_ITER)
    star = result.report.gare
    assert result.converged
    assert em.gare_error(game, star.X) > 1e-8 * np.linalg.norm(star.X, 2)  # beyond a fixed 1e-8
    _check_run(game, "L", result)


@budget(100)
@given(game=games("a2", max_n=dims(5)), update=st.sampled_from(UPDATES), data=st.data())
def test_K_leader_is_monotone_stabilizing_and_reaches_the_gare_point(game, update, data):
    """C5: the K-leader (Algorithm 3 and its quasi-Newton mirror) on (a2) games, one-sided ones included."""
    result = _run(game, "K", update, data)
    _check_run(game, "K", result)


@budget(40)
@given(side=st.sampled_from(["a1-only", "a2-only"]), data=st.data())
def test_only_the_leader_of_the_holding_side_is_admitted_on_one_sided_games(side, data):
    """C5: on an (a2)-only game the L-leader is refused (the GARE point is the upper value), and the
    error names the K-leader; on an (a1)-only game the mirror."""
    game = data.draw(games(side, max_n=dims(5)), label="game")
    refused, admitted = ("K", "L") if side == "a1-only" else ("L", "K")
    try:
        solve(game, leader=refused)
    except AssumptionError as exc:
        assert f"leader='{admitted}'" in str(exc)
    else:
        raise AssertionError(f"the {refused}-leader was run on an {side} game")


@budget(80)
@given(leader=st.sampled_from(["L", "K"]), data=st.data())
def test_natural_gradient_ascent_per_step_and_summability(leader, data):
    """C1: with eta_j = 1/(2 lmax(O_j)) each step gains at least lmin(Sigma) ||N_j||^2 / (4 lmax(O_j)).

    So sum_j ||N_g(L_j)||^2 <= 4 sup_j lmax(O_j) (g(L*) - g(L_0)) / lmin(Sigma) (K leads: the mirror)."""
    game = data.draw(games(ASSUMPTION[leader], max_n=dims(5)), label="game")
    result = _run(game, leader, "natural-gradient", data)
    _converged_or_slow(game, leader, result)  # the bound holds for every prefix of the run, too
    hist = result.history
    sign = 1.0 if leader == "L" else -1.0  # g increases (L leads), h decreases (K leads)
    lam_sigma = float(np.linalg.eigvalsh(game.Sigma)[0])
    # each value Tr(X_j Sigma) carries its X_j's rounding bound (tests.error_model)
    value_errors = [
        em.trace_error(it.X, e, game.Sigma) for it, e in zip(hist, _iterate_errors(game, leader, result))
    ]
    for j, (prev, it) in enumerate(zip(hist, hist[1:])):
        gain = sign * (it.value - prev.value)
        allowance = value_errors[j] + value_errors[j + 1]
        assert gain >= lam_sigma * prev.natural_gradient_norm**2 / (4.0 * prev.O_max) - allowance
    total = sum(it.natural_gradient_norm**2 for it in hist[:-1])
    sup_O = max(it.O_max for it in hist[:-1]) if len(hist) > 1 else hist[0].O_max
    star = result.report.gare
    star_value_error = em.trace_error(star.X, em.gare_error(game, star.X), game.Sigma)
    allowance = 4.0 * sup_O * (star_value_error + value_errors[0]) / lam_sigma
    bound = 4.0 * sup_O * sign * (star.value - hist[0].value) / lam_sigma
    assert total <= bound + allowance


def _errors(result, leader):
    star = result.report.gare
    P_star = star.L if leader == "L" else star.K
    return [float(np.linalg.norm(_policy(it, leader) - P_star)) for it in result.history], P_star


def _orders_of_convergence(err, floor):
    """Order estimates p_j = log(e_{j+1} / e_j) / log(e_j / e_{j-1}) along the errors e_j = ||P_j - P*||.

    Only the strictly decreasing start of the sequence is used (past it the iterates jitter at
    the accuracy the iteration can attain), only errors above ``floor``, and only triples whose
    first step at least halves the error (the estimate is meaningless for steps near 1). Linear
    convergence (e_{j+1} = r e_j) gives p_j = 1 throughout; quadratic convergence
    (e_{j+1} = C e_j^2) gives p_j -> 2 once C e_j is small.
    """
    k = 1
    while k < len(err) and err[k] < err[k - 1] and err[k] > floor:
        k += 1
    e = np.log(np.asarray(err[:k]))
    return [
        float((e[j + 1] - e[j]) / (e[j] - e[j - 1]))
        for j in range(1, len(e) - 1)
        if e[j] - e[j - 1] <= -np.log(2.0)
    ]


def _assert_quadratic_tail(game, result, leader):
    """C2: the quasi-Newton errors accelerate like a quadratic method's: some order estimate
    (``_orders_of_convergence``) on the way to the solution is at least 1.5 (on a tail of at most
    two estimates, or else a one-step contraction below 1e-3, see below).

    A linear method gives 1 at every step; the paper's quadratic bound (with an unnamed
    constant) only bites once the error is small, so the early steps may be slower (see the
    regression test below) and the estimates fluctuate there (observed 0.86 .. 6); the last
    estimates of every run seen are 1.6 .. 2.3. Errors at the accuracy of the computed P* are not
    used: below its rounding bound, the GARE point's conditioning times the rounding of its terms
    (on a near-boundary n = 2 draw of the thorough profile ||Y*|| = 5.6e4,
    lqgame's, scipy's and SLICOT's K* differ by 1e-11, and the iterates' errors stopped at 8.8e-12:
    :func:`tests.error_model.gare_gain_error` bounds them);
    rounding elsewhere only flattens the errors (the iterates stop approaching P*), which lowers
    the estimates it touches and cannot raise the maximum.
    """
    err, _ = _errors(result, leader)
    floor = _star_errors(game, result.report.gare)[1]  # the rounding bound of P* (tests.error_model)
    orders = _orders_of_convergence(err, floor)
    _event("quadratic tail: " + ("order measured" if orders else "too few steps to measure the order"))
    if len(orders) > 2:
        assert max(orders) >= 1.5, (orders, err)
    elif orders:
        # A tail that reaches the floor within two estimates may not show the asymptotic order yet, and a
        # long first step lowers the first estimate (thorough profile: errors 0.57, 1.0e-2, 3.0e-5, 9.7e-9
        # with orders 1.46, 1.37, seed 2532713296; 4.1, 4.9e-3, 2.2e-5, 1.0e-8 with 0.81, 1.41, seed
        # 1284978113; the next errors, 2.8e-15 and 5.3e-14, lie below the floor). Newton's step then
        # shows as a one-step contraction below 1e-3 (0.00032 and 0.00048 there); the natural gradient's
        # rate 1 - lmin(O*)/lmax(O*) is that small only where cond(O*) < 1.001. The errors are measured
        # against the computed P*, within `floor` of the true ones, so the true contraction of a step is
        # at most (e_(j+1) + floor) / (e_j - floor): a step that lands within the floor still bounds it
        # (thorough seed 1943639434: 1.9e-5 to 1.5e-11 with a floor of 8.7e-11, at most 5.5e-6, after one
        # order estimate of 1.46 from 0.55, 8.4e-3, 1.9e-5).
        ratios = [(b + floor) / (a - floor) for a, b in zip(err, err[1:]) if a > b and a > 2 * floor]
        assert max(orders) >= 1.5 or min(ratios) < 1e-3, (orders, err, floor)
    return err


@budget(80)
@given(leader=st.sampled_from(["L", "K"]), data=st.data())
def test_quasi_newton_converges_quadratically_on_its_last_steps(leader, data):
    """C2: quadratic on the last steps (see ``_assert_quadratic_tail``), at most 30 iterations to an
    estimated distance to the equilibrium of 1e-10 (the default tol).

    The run asks for tol = 1e-12 to see more of the tail; on ill-conditioned games the residual's
    rounding floor can lie above that (see ``test_quasi_newton_residual_floor``), and the run then
    stops at max_iter = 40 after reaching 1e-10 (or, on extremely ill-conditioned ones, with the
    policy at rounding accuracy).
    """
    game = data.draw(games(ASSUMPTION[leader], max_n=dims(5)), label="game")
    result = _run(game, leader, "quasi-newton", data, tol=1e-12, max_iter=40)
    if not result.converged:
        # max_iter, or the loop's floor detector: no progress for ten iterations, the policy only jittering
        # (thorough profile, seed 3961549032: a K-leader run stopped at 1.71e-12 > 1e-12 that way)
        event("quasi-newton: residual floor above 1e-12")
        assert result.reason.startswith("max_iter") or "stopped decreasing" in result.reason, result.reason
    reached = [it.index for it in result.history if it.residual <= 1e-10]
    if reached:
        assert reached[0] <= 30
    else:
        # the residual's rounding floor can lie above 1e-10 itself: on an n = 7 (a2)-only draw of the thorough
        # profile with gains of 1e5 against ||X*|| = 4 (||Y*|| = 1.2e4) it jittered between 6e-10 and 2e-8
        # from iteration 6 on, while ||K_j - K*|| / ||K*|| was 7e-12; the run must not claim convergence, and
        # the policy must have reached P* to rounding accuracy within 30 iterations
        event("quasi-newton: residual floor above 1e-10")
        assert not result.converged
        err, P_star = _errors(result, leader)
        rounding = _star_errors(game, result.report.gare)[1]  # P*'s own rounding bound
        assert min(err[:31]) <= max(1e-9 * max(float(np.linalg.norm(P_star)), 1.0), rounding), err
    _assert_quadratic_tail(game, result, leader)


def test_quasi_newton_is_quadratic_only_asymptotically():
    """Regression (found by the property above in its first form): a near-boundary (a2)-only game
    (random_game(12403, 1, 1, 2, "a2-only", psd_q=False, near_boundary=True, indefinite_x=False))
    on which the K-leader's quasi-Newton iteration from K0 = 0 first only halves the error for
    five steps (e_j = 1.02, 0.51, 0.25, 0.12, 0.05, 0.018) and then converges quadratically with
    e_{j+1} / e_j^2 ~ 30. The paper's theorem (g(L*) - g(L_j) <= q (g(L*) - g(L_{j-1}))^2 for some q)
    allows this: its constant is not small, and the bound bites only near the solution."""
    game = LQGame(
        A=[[0.05653821125350145]],
        B1=[[1.5956179050502468]],
        B2=[[-0.7446995948249747, 0.3095058187389004]],
        Q=[[-1.498581970719325]],
        R1=[[2.4288299888072844]],
        R2=[[1.4556511707303605, 0.010812802624189493], [0.010812802624189493, 1.3541925645742332]],
    )
    assert assumption_report(game).point == "upper-value"
    result = solve(game, leader="K", update="quasi-newton", init=[[0.0]], tol=1e-12)
    assert result.converged
    err = _assert_quadratic_tail(game, result, "K")
    early = [b / a for a, b in zip(err[:5], err[1:6])]
    assert all(0.3 < r < 0.6 for r in early)  # the linear phase
    late = [b / a**2 for a, b in zip(err[5:8], err[6:9])]
    assert max(late) / min(late) < 3 and 10 < late[-1] < 60  # the quadratic phase


@budget(60)
@given(leader=st.sampled_from(["L", "K"]), data=st.data())
def test_with_one_leader_input_natural_gradient_and_quasi_newton_coincide(leader, data):
    """ERRATA 8: with m2 = 1 (m1 = 1 when K leads) and the default steps both updates are L + V/O."""
    kw = dict(max_m2=1) if leader == "L" else dict(max_m1=1)
    game = data.draw(games(ASSUMPTION[leader], max_n=dims(5), **kw), label="game")
    P0 = data.draw(admissible_starts(game, leader), label="start")
    ng = solve(game, leader=leader, update="natural-gradient", init=P0, max_iter=MAX_ITER)
    qn = solve(game, leader=leader, update="quasi-newton", init=P0, max_iter=MAX_ITER)
    for run in (ng, qn):  # where the floor lies near tol, rounding decides whether a run ends below it
        assert run.converged or (run.reason.startswith(FLOOR_STOP) and not _at_its_floor(game, leader, run))
    # the same iterates, computed in two ways: their distances agree where they are far above their rounding,
    # and which iterate first dips below tol itself is decided by rounding where the floor lies near tol (a
    # thorough draw: both runs reached 1e-8 together, and tol at iterations 7 and 11)
    assert abs(_reached(ng, 1e-8) - _reached(qn, 1e-8)) <= 1
    growth = _sensitivity(game, leader, "quasi-newton", P0, qn)
    check_same_run(game, game, leader, "natural-gradient", ng, qn, 1.0, growth)


# Found by the quasi-Newton property (thorough profile): a near-boundary (a1)-only game with an indefinite X*
# (random_game(186, 2, 1, 3, "a1-only", psd_q=False, near_boundary=True, indefinite_x=True)), badly scaled
# (|A| ~ 47, L* ~ (77, -87)). From L0 near L*, ||L_j - L*|| reaches 1e-9 in a few iterations and then jitters
# there; the relative natural gradient hovers between 1e-12 and 4e-10, its rounding floor.
FLOOR_GAME = LQGame(
    A=[[31.107880050050063, -35.49096010156234], [4.411238429416418, -5.028336938216542]],
    B1=[[-1.125203411738101], [-0.005125799927156727]],
    B2=[
        [0.20958630320634636, 0.14640580030553926, -0.047251105042389115],
        [-0.7927212079482979, -0.5230688168306361, -0.4819379286709816],
    ],
    Q=[[65.0023894215877, -75.99268701359657], [-75.99268701359657, 88.41880271106778]],
    R1=[[2.8247694885859698]],
    R2=[
        [1.4842704784004002, 0.9678255079265227, 0.854138943972899],
        [0.9678255079265227, 0.7000013384081474, 0.5725380255023621],
        [0.854138943972899, 0.5725380255023621, 0.4970776382816212],
    ],
)
FLOOR_START = [
    [76.65692070620327, -87.20520922102556],
    [40.73303281327504, -46.45626445720009],
    [-178.62742977560058, 203.90648477486275],
]


def test_quasi_newton_residual_floor():
    star = solve_gare(FLOOR_GAME)
    result = solve(FLOOR_GAME, leader="L", update="quasi-newton", init=FLOOR_START)  # default tol = 1e-10
    assert result.converged and result.iterations <= 20
    assert np.linalg.norm(result.L - star.L) <= 1e-8 * np.linalg.norm(star.L)
    tight = solve(FLOOR_GAME, leader="L", update="quasi-newton", init=FLOOR_START, tol=1e-12, max_iter=40)
    errors = [np.linalg.norm(it.L - star.L) / np.linalg.norm(star.L) for it in tight.history]
    assert max(errors[8:]) < 1e-9  # the iterates sit at the solution ...
    assert min(it.residual for it in tight.history[8:]) < 1e-9  # ... and the residual at its floor


@budget(30)
@given(
    leader=st.sampled_from(["L", "K"]),
    update=st.sampled_from(UPDATES),
    follower=st.sampled_from(["quasi-newton", "natural-gradient"]),
    data=st.data(),
)
def test_leaders_with_iterative_followers(leader, update, follower, data):
    """C1-C3, C5 with the follower's warm-started policy iterations instead of its Riccati solve."""
    game = data.draw(games(ASSUMPTION[leader], max_n=dims(3)), label="game")
    result = _run(game, leader, update, data, follower=follower)
    _check_run(game, leader, result)
    assert result.follower == follower and sum(it.follower_iterations for it in result.history) > 0
