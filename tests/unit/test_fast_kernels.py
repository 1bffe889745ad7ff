"""The fast kernels of issue 6: squared Smith Lyapunov solves that certify stability, doubling
for Riccati equations, the modal stabilizing gain, and ``solve(..., follower_tol="adaptive")``.

Correctness only (the speed is measured by ``make bench``); every test runs in well under a second.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

import lqgame
import lqgame.linalg as la
import lqgame.riccati as ric
from lqgame.followers import stabilizing_gain
from lqgame.generate import random_game

from .. import error_model as em
from ..conftest import rel

DATA = Path(__file__).parent / "data"


def _stable(rng, n, rho, nonnormal=1.0):
    T = np.triu(rng.standard_normal((n, n)), 1) * nonnormal + np.diag(rng.uniform(-rho, rho, n))
    T[0, 0] = rho
    Z, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return Z @ T @ Z.T


@pytest.mark.parametrize("rho", [0.3, 0.9, 0.999])
def test_doubling_solves_the_value_equation_and_certifies_stability(rho):
    rng = np.random.default_rng(7)
    A = _stable(rng, 12, rho, nonnormal=0.3)
    M = rng.standard_normal((12, 12))
    M = M + M.T  # indefinite, as the follower's stage cost can be
    X, bound = la.try_value_lyapunov(A, M)
    assert X is not None and np.array_equal(X, X.T)
    assert rho - 1e-12 <= bound < 1.0  # an upper bound on the spectral radius, below 1
    scale = np.linalg.norm(A.T @ X @ A) + np.linalg.norm(M) + np.linalg.norm(X)
    assert np.linalg.norm(A.T @ X @ A + M - X) <= 1e-13 * scale
    assert rel(X, sla.solve_discrete_lyapunov(A.T, M)) < 1e-10
    assert np.array_equal(la.solve_value_lyapunov(A, M), X)


def test_not_schur_gives_no_solution_and_the_spectral_radius():
    A = np.diag([1.5, 0.2])
    X, rho = la.try_value_lyapunov(A, np.eye(2))
    assert X is None and rho == pytest.approx(1.5)
    X, rho = la.try_value_lyapunov(np.full((2, 2), np.nan), np.eye(2))
    assert X is None and rho == np.inf
    # the plain solver keeps solving the (uniquely solvable) equation, as scipy does
    assert np.allclose(la.solve_value_lyapunov(A, np.eye(2)), sla.solve_discrete_lyapunov(A.T, np.eye(2)))


def test_radius_too_close_to_one_falls_back_to_bartels_stewart():
    A = np.diag([1.0 - 1e-10, 0.5])
    assert la._stein_doubling(A.T, np.eye(2)) is None  # no certificate within MAX_DOUBLINGS squarings
    X, rho = la.try_value_lyapunov(A, np.eye(2))
    assert X is not None and rho == pytest.approx(1.0 - 1e-10, abs=1e-15)
    assert X[0, 0] == pytest.approx(1.0 / (1.0 - (1.0 - 1e-10) ** 2), rel=1e-4)


@pytest.mark.parametrize("nonnormal", [0.0, 3.0])  # the second checks and refines Y's sum
def test_state_matrix_and_majorant_share_the_squarings(nonnormal):
    """``Y`` is ``solve_state_lyapunov``'s bit for bit; ``Z`` sums the terms of ``congruence_majorant``'s
    own doubling with other roundings: each of at most ``J`` updates ``P'ZP`` errs by ``gamma_{2n}`` times
    its terms, at most ``peak^2 ||Z||`` with ``peak = max_j ||A^(2^j)||_F``."""
    rng = np.random.default_rng(8)
    A = _stable(rng, 10, 0.95, nonnormal=nonnormal)
    E = np.abs(rng.standard_normal((10, 10)))
    E = E + E.T
    Sigma = np.eye(10)
    Y, Z = la.state_matrix_and_majorant(A, Sigma, E)
    assert np.array_equal(Y, la.solve_state_lyapunov(A, Sigma))
    alone = la.congruence_majorant(A, E)
    _, _, peak, _ = la._stein_sum(A, Sigma)
    assert rel(Z, alone) <= la.MAX_DOUBLINGS * em.gamma(2 * 10) * peak**2
    assert np.linalg.eigvalsh(Z)[0] > 0  # a majorant of a positive diagonal right side


def test_state_matrix_and_majorant_without_a_certificate():
    A = np.diag([1.0 - 1e-10, 0.5])  # no doubling certificate: each solved by Bartels-Stewart, as alone
    E = np.ones((2, 2))
    Y, Z = la.state_matrix_and_majorant(A, np.eye(2), E)
    assert np.array_equal(Y, la.solve_state_lyapunov(A, np.eye(2)))
    assert np.array_equal(Z, la.congruence_majorant(A, E))


@pytest.mark.parametrize("category", [RuntimeWarning, sla.LinAlgWarning])
def test_bartels_stewart_warnings_become_not_stabilizing(monkeypatch, category):
    """Where scipy solves a perturbed equation and warns (found by the thorough property profile: "an
    eigenvalue pair whose sum is very close to zero", a RuntimeWarning), the kernel raises instead."""
    import warnings

    def warns(a, q):
        warnings.warn(
            'Input "a" has an eigenvalue pair whose sum is very close to or exactly zero.',
            category,
            stacklevel=2,
        )
        return np.zeros_like(q)

    monkeypatch.setattr(sla, "solve_discrete_lyapunov", warns)
    a = np.diag(
        [1.0 - 1e-10, 0.5]
    )  # within the doubling's margin of the unit circle: Bartels-Stewart decides
    with pytest.raises(lqgame.NotStabilizingError, match="could not be solved accurately"):
        la.try_value_lyapunov(a, np.eye(2))


def test_doubling_refines_its_solution_on_a_non_normal_closed_loop():
    """The GARE closed loop of a near-boundary (a1)-only game (spectral radius 0.987, ||a^k|| up to 45) with
    its value equation's indefinite cost: the plain doubling sum leaves a residual of 282 eps of the terms
    (an error of 8e-9 in Tr X = 1.62); the checked kernel refines it to below 100 eps."""
    A = np.array([[7.121009160752797, 4.359508666278382], [-8.97173175170745, -5.389300968182697]])
    M = np.array([[-107.5275429094248, -65.45236931767433], [-65.45236931767433, -38.6898034972167]])

    def residual_in_eps(X):
        AXA = A.T @ X @ A
        return (
            np.linalg.norm(AXA + M - X)
            / (np.linalg.norm(M) + np.linalg.norm(X) + np.linalg.norm(AXA))
            / la.EPS
        )

    plain, _, growth, _ = la._stein_sum(A.T, M)
    assert growth > la.STEIN_CHECK_GROWTH and residual_in_eps(plain) > 2 * la.STEIN_RESIDUAL_EPS
    X = la.solve_value_lyapunov(A, M)
    assert residual_in_eps(X) <= la.STEIN_RESIDUAL_EPS
    reference = sla.solve_discrete_lyapunov(A.T, M)  # Bartels-Stewart: residual of a few eps here
    assert abs(np.trace(X) - np.trace(reference)) < 1e-9 < abs(np.trace(plain) - np.trace(reference))


def test_state_equation_uses_the_same_kernel():
    rng = np.random.default_rng(3)
    A = _stable(rng, 9, 0.8)
    Y = la.solve_state_lyapunov(A, np.eye(9))
    assert rel(A @ Y @ A.T + np.eye(9), Y) < 1e-13


@pytest.mark.parametrize("n", [1, 2, 5, 10, 30])
def test_the_direct_lu_solve_is_numpys_to_its_backward_error(n):
    """``solve_general`` (LAPACK's ``?gesv``, a 1 x 1 system divided) against ``numpy.linalg.solve`` and
    ``inv``: two LU solves with partial pivoting differ by at most their backward errors, about
    ``gamma_n |L||U|``, magnified by ``||G^{-1}||``: ``gamma_{4n} cond(G)`` times the pivot growth
    ``|| |L||U| || / ||G||`` of the factorization."""
    rng = np.random.default_rng(11 + n)
    G, F = rng.standard_normal((n, n)), rng.standard_normal((n, 3))
    reference = np.linalg.solve(G, F)
    _, L, U = sla.lu(G)
    growth = np.linalg.norm(np.abs(L) @ np.abs(U), 2) / np.linalg.norm(G, 2)
    bound = em.gamma(4 * n) * np.linalg.cond(G) * growth
    assert rel(la.solve_general(G, F), reference) <= bound
    assert rel(la.solve_general(G, np.eye(n)), np.linalg.inv(G)) <= bound
    with pytest.raises(np.linalg.LinAlgError):
        la.solve_general(np.zeros((n, n)), F)


def test_closed_loop_certificate_squares_above_the_eigenvalue_size():
    rng = np.random.default_rng(4)
    n = la.EIG_CERTIFICATE_MAX_N + 3
    A = _stable(rng, n, 0.95, nonnormal=0.3)
    rho = float(np.max(np.abs(np.linalg.eigvals(A))))
    eig, bound = la.closed_loop_certificate(A, spectrum=False)
    assert eig is None and rho <= bound < 1.0  # a certificate, not the spectrum
    eig, r = la.closed_loop_certificate(A, spectrum=True)
    assert eig.shape == (n,) and r == pytest.approx(rho, rel=1e-12)
    small = _stable(rng, la.EIG_CERTIFICATE_MAX_N, 0.95)
    assert la.closed_loop_certificate(small, spectrum=False)[0] is not None  # cheaper by eigenvalues
    unstable = np.diag(np.r_[1.2, np.full(n - 1, 0.5)])
    eig, r = la.closed_loop_certificate(unstable, spectrum=False)
    assert eig is not None and r == pytest.approx(1.2)  # no certificate: the eigenvalues decide


def test_a_run_certified_by_squaring_still_reports_its_spectra():
    game = random_game(n=la.EIG_CERTIFICATE_MAX_N + 2, m1=2, m2=1, seed=3)
    result = lqgame.solve(game)
    assert result.converged
    for it in result.history:  # computed when read, from the closed loop the follower certified
        assert it.closed_loop_eigenvalues.shape == (game.n,) and it.spectral_radius < 1.0


def test_squared_state_matrix_is_the_certified_branch():
    rng = np.random.default_rng(9)
    A = _stable(rng, 8, 0.9, nonnormal=0.3)
    E = np.abs(rng.standard_normal((8, 8)))
    E = E + E.T
    Y, Z = la.squared_state_matrix(A, np.eye(8), E)
    assert np.array_equal(Y, la.solve_state_lyapunov(A, np.eye(8)))
    assert all(np.array_equal(a, b) for a, b in zip((Y, Z), la.state_matrix_and_majorant(A, np.eye(8), E)))
    assert la.squared_state_matrix(A, np.eye(8))[1] is None
    assert la.squared_state_matrix(np.diag([1.0 - 1e-10, 0.5]), np.eye(2)) is None  # no certificate
    assert la.squared_state_matrix(np.diag([1.5, 0.5]), np.eye(2)) is None  # not Schur


def test_gare_spectrum_is_computed_when_read():
    """The solve certifies the closed loop Schur by the squarings that sum ``Y``; its eigenvalues are those
    of ``closed_loop``, computed on first access and kept."""
    g = random_game(5, 9, 2, 2)
    sol = lqgame.solve_gare(g)
    assert "closed_loop_eigenvalues" not in sol.__dict__  # no eigenvalue decomposition in the solve
    B = np.hstack([g.B1, g.B2])
    assert np.array_equal(sol.closed_loop, g.A - B @ np.vstack([sol.K, sol.L]))
    assert np.array_equal(sol.closed_loop_eigenvalues, la.eigenvalues(sol.closed_loop))
    assert sol.closed_loop_eigenvalues is sol.closed_loop_eigenvalues
    assert sol.spectral_radius == float(np.max(np.abs(sol.closed_loop_eigenvalues))) < 1.0


def test_gare_without_a_squaring_certificate_decides_by_the_eigenvalues(monkeypatch):
    """Where the squarings give no certificate the eigenvalues decide, and ``Y`` and the majorant are
    solved as without the shared squarings: the same matrices."""
    g = random_game(6, 7, 2, 1)
    direct, Z_direct = ric.gare_and_majorant(g)
    monkeypatch.setattr(ric, "squared_state_matrix", lambda *args: None)
    alone, Z_alone = ric.gare_and_majorant(g)
    assert np.array_equal(alone.X, direct.X) and np.array_equal(alone.Y, direct.Y)
    assert np.array_equal(Z_alone, Z_direct) and alone.spectral_radius == direct.spectral_radius
    assert np.array_equal(lqgame.solve_gare(g).Y, direct.Y)
    calls = []
    monkeypatch.setattr(ric, "spectral_radius", lambda A: calls.append(A) or 1.0)  # "not Schur"
    with pytest.raises(lqgame.AssumptionError):
        ric.gare_and_majorant(g)
    assert calls  # every candidate was judged by its eigenvalues, and rejected


@pytest.mark.parametrize("kind", ["nash", "a1-only", "a2-only"])
def test_doubling_dare_matches_scipy_on_the_gare(kind):
    g = random_game(2, 15, 3, 2, assumption=kind)
    B = np.hstack([g.B1, g.B2])
    R = sla.block_diag(g.R1, -g.R2)
    X = ric._sda_dare(g.A, B, g.Q, R)
    assert X is not None
    assert rel(X, sla.solve_discrete_are(g.A, B, g.Q, R)) < 1e-10
    assert ric.gare_residual(g, X) < 1e-12


def test_doubling_dare_reports_failure_and_solve_gare_falls_back(monkeypatch):
    A, B = np.diag([1.2, 0.5]), np.array([[0.0, 0.0], [1.0, 1.0]])  # the mode 1.2 is uncontrollable
    assert ric._sda_dare(A, B, np.eye(2), np.diag([1.0, -1.0])) is None
    g = random_game(4, 8, 2, 1)
    direct = lqgame.solve_gare(g)
    monkeypatch.setattr(ric, "_sda_dare", lambda *args: None)  # force scipy's solver
    fallback = lqgame.solve_gare(g)
    assert rel(fallback.X, direct.X) < 1e-12 and fallback.residual < 1e-12
    monkeypatch.setattr(ric, "_sda_dare", lambda A, B, Q, R: -10.0 * np.eye(A.shape[0]))  # a wrong candidate
    assert rel(lqgame.solve_gare(g).X, direct.X) < 1e-12


def test_follower_riccati_falls_back_when_doubling_is_rejected(case1, monkeypatch):
    L = np.zeros((case1.m2, case1.n))
    direct = lqgame.solve_follower_riccati(case1, L)
    monkeypatch.setattr(ric, "_sda_dare", lambda A, B, Q, R: np.full_like(A, np.nan))
    fallback = lqgame.solve_follower_riccati(case1, L)
    assert rel(fallback.X, direct.X) < 1e-12


def test_hewer_refinement_stops_at_the_rounding_floor_of_an_ill_conditioned_closed_loop():
    """The metamorphic suite's SCIPY_ILL_CONDITIONED game with B2 = 0: ||Y|| = 2.4e9, where Newton's steps
    wander at the rounding floor and a fixed step rule is met only by chance.

    The a priori error bound cannot resolve X (:func:`tests.error_model.follower_error` exceeds ``||X||``);
    the refinement either stops at its floor, and then its own estimate (``floor``) covers its distance
    from a 60-digit solution, or its steps met the fixed rule by chance; either way the answer is certified
    (Schur, residual at the floor).
    """
    g = random_game(
        6384, 7, 1, 1, "a1-only", psd_q=False, near_boundary=True, indefinite_x=True, sigma="random"
    )
    lqr = lqgame.LQGame(
        g.A, g.B1, np.zeros_like(g.B2), g.Q, g.R1, g.R2, g.Sigma, S1=g.S1, discount=g.discount
    )
    L = np.zeros((g.m2, g.n))
    sol = lqgame.solve_follower_riccati(lqr, L)
    f = lqr.folded()
    Y = la.solve_state_lyapunov(f.A - f.B1 @ lqr.folded_policy("K", sol.K), np.eye(g.n))
    assert np.linalg.norm(Y, 2) > 1e9 and sol.spectral_radius < 1
    assert not em.resolvable(em.follower_error(lqr, "L", L, sol.X), np.linalg.norm(sol.X, 2))
    assert ric._follower_residual(ric._FollowerProblem(f, L), sol.X) < ric.STALLED_RESIDUAL_RTOL
    X_exact = np.array(json.loads((DATA / "ill_conditioned_lqr_X.json").read_text())["X"])
    if sol.floor is not None:
        assert rel(sol.X, X_exact) <= sol.floor
    # the stall test itself: a small step that did not halve the last one
    assert ric._stalled(8.6e-8, 9.1e-8) and not ric._stalled(1e-9, 1e-4) and not ric._stalled(1e-5, 2e-5)


def test_gare_refinement_ends_where_its_steps_stall_at_a_working_precision_residual(monkeypatch):
    """Regression (the thorough profile's strategies draw 2561 of 3000 (a1) games): n = 11 with cross
    terms, ||Y*|| = 9e5, cond(E) = 5e4; Newton's steps wander between 4e-9 and 7e-7 at a residual near
    eps and may never meet the fixed rule (1e-9), and the game was reported to have no stabilizing GARE
    solution. With the stall rule it is solved to within its error bound; with the fixed rule alone the
    refinement either does not settle or settles within the same bound (whether the wandering steps meet
    it is a rounding event)."""
    g = lqgame.load_game(DATA / "stalled_newton_game.json")
    sol = lqgame.solve_gare(g)
    assert sol.residual < ric.STALLED_RESIDUAL_RTOL and sol.spectral_radius < 1
    assert lqgame.assumption_report(g).a1
    bound = em.gare_error(g, sol.X)
    assert em.resolvable(bound, np.linalg.norm(sol.X, 2))
    monkeypatch.setattr(ric, "_stalled", lambda step, previous: False)  # the fixed rule alone
    try:
        fixed = lqgame.solve_gare(g)
    except lqgame.AssumptionError as exc:
        assert "did not settle" in str(exc)
    else:
        assert np.linalg.norm(fixed.X - sol.X, 2) <= bound + em.gare_error(g, fixed.X)


def test_modal_stabilizing_gain_moves_only_the_unstable_modes():
    rng = np.random.default_rng(11)
    n = 10
    A = _stable(rng, n, 0.7) + 0.0
    A = A + 1.3 * np.outer(np.ones(n), np.ones(n)) / n  # one eigenvalue pushed outside
    B = rng.standard_normal((n, 2))
    assert la.spectral_radius(A) > 1
    M = stabilizing_gain(A, B)
    assert la.spectral_radius(A - B @ M) < 1
    stable = np.sort_complex(np.linalg.eigvals(A)[np.abs(np.linalg.eigvals(A)) < 1])
    after = np.linalg.eigvals(A - B @ M)
    # the stable eigenvalues are still there
    assert all(np.min(np.abs(after - lam)) < 1e-8 for lam in stable)
    assert not np.any(stabilizing_gain(0.5 * np.eye(3), np.ones((3, 1))))


@pytest.mark.parametrize("leader", ["L", "K"])
@pytest.mark.parametrize("update", ["quasi-newton", "natural-gradient"])
def test_adaptive_follower_tolerance_reaches_the_same_point(leader, update):
    g = random_game(5, 12, 3, 2, assumption="nash")
    star = lqgame.solve_gare(g)
    init = "zero" if leader == "L" else star.K + 1e-2
    kw = dict(leader=leader, update=update, follower="quasi-newton", init=init, check=False)
    plain = lqgame.solve(g, **kw)
    fast = lqgame.solve(g, follower_tol="adaptive", **kw)
    assert plain.converged and fast.converged
    assert rel(fast.X, star.X) < 1e-10 and rel(fast.X, plain.X) < 1e-10
    assert sum(it.follower_iterations for it in fast.history) < sum(
        it.follower_iterations for it in plain.history
    )
    # the last iterate is a best response to the default tolerance max(tol/100, 1e-13)
    last = fast.history[-1]
    frame, M, other = (g, last.K, last.L) if leader == "L" else (g.mirrored(), last.L, last.K)
    A_cl = frame.A - frame.B1 @ M - frame.B2 @ other
    Xf = last.X if leader == "L" else -last.X
    U = frame.R1 @ M - frame.B1.T @ Xf @ A_cl
    # the followers' stopping scale is the size of the terms U sums (lqgame.linalg.term_magnitude)
    scale = la.term_magnitude(frame.R1, M) + la.term_magnitude(frame.B1.T, Xf, A_cl)
    assert np.linalg.norm(U) <= 1e-12 * scale
    assert np.allclose(last.closed_loop_eigenvalues, np.linalg.eigvals(A_cl))
    again = lqgame.solve(g, follower_tol="adaptive", **kw)
    assert np.array_equal(again.X, fast.X)  # bit for bit


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        (dict(follower_tol="fast"), "follower_tol"),
        (dict(follower_tol="adaptive", update="gradient"), "adaptive"),
    ],
)
def test_adaptive_bad_options(nash2, kwargs, needle):
    with pytest.raises(lqgame.InvalidOptionError, match=needle):
        lqgame.solve(nash2, follower="quasi-newton", **kwargs)


def test_adaptive_is_ignored_by_the_exact_follower(case1):
    a = lqgame.solve(case1, follower="exact", follower_tol="adaptive")
    b = lqgame.solve(case1, follower="exact")
    assert np.array_equal(a.X, b.X)


def test_gare_of_an_extremely_ill_conditioned_lqr_game():
    """Found by the thorough profile (seed 99858011): a 7-state LQR game (B2 = 0) with ||A|| = 92.

    The closed loop is Schur with ||A_cl|| = 1.4e4, so the Stein equations of Newton's refinement sum
    terms 2e5 times the GARE residual's scale; their steps wandered at residuals of 1e-12 to 2e-10, and the
    game was called unsolvable. The stall rule's floor test measures the residual against those terms
    (``_solved_to_floor``). The equation is so ill-conditioned (||Y|| = 7e9) that the a priori bound says
    nothing (:func:`tests.error_model.gare_error` exceeds ``||X||``): the solves' own floor estimates judge
    them, and each covers its distance from a 60-digit solution (the GARE's and the follower's equation at
    L = 0, the same equation here).
    """
    g = lqgame.load_game(DATA / "lqr_newton_wanders.json")
    sol = lqgame.solve_gare(g)
    assert sol.spectral_radius < 1 and sol.residual <= ric.RESIDUAL_RTOL
    assert not em.resolvable(em.gare_error(g, sol.X), np.linalg.norm(sol.X, 2))
    X_exact = np.array(json.loads((DATA / "lqr_newton_wanders_X.json").read_text())["X"])
    follower = ric.solve_follower_riccati(g, np.zeros((g.m2, g.n)))  # the same equation, B2 = 0
    for s in (sol, follower):
        if s.floor is not None:
            assert rel(s.X, X_exact) <= s.floor
    A_cl = g.A - g.B1 @ sol.K
    terms = la.term_magnitude(A_cl.T, sol.X, A_cl)
    scale = np.linalg.norm(g.Q) + np.linalg.norm(g.A.T @ sol.X @ g.A) + np.linalg.norm(sol.X)
    assert terms / scale > 1e5  # why the fixed bound of 1e3 eps could not be met


def test_floor_test_on_a_normal_closed_loop():
    """An exact Stein solution is at its floor; one moved by 1e-8 of its size is not."""
    A_cl = 0.5 * np.eye(3)
    X = np.diag([1.0, 2.0, 3.0])
    M = X - A_cl.T @ X @ A_cl
    assert ric._solved_to_floor(A_cl, np.abs(A_cl), M, float(np.linalg.norm(M)), X)
    assert not ric._solved_to_floor(A_cl, np.abs(A_cl), M, float(np.linalg.norm(M)), X + 1e-8 * np.eye(3))


def test_gare_refinement_is_not_stopped_by_the_open_loop_scale():
    """Found by the thorough profile (seed 3971551536): an (a2)-only game with ||A|| = 2.5e5, ||K*|| = 3e5.

    The GARE residual's scale ||A'X*A|| = 9.4e10 dwarfs ||X*|| = 2.7, so an X 1e-3 off has a relative
    residual below 1e3 eps; Newton's steps (6.5e-4, 7.3e-5, 3.7e-5, ...: slow at first, the m1 block of
    R + B'XB has cond 1e5) failed to halve once, the stall rule found that residual at its floor, and
    solve_gare returned an X 9e-4 from the 60-digit solution (scipy's: 5.6e-6). The floor is now judged
    in the next Newton step's closed-loop form, whose terms are 6e6, not 9e10.
    """
    data = Path(__file__).parent / "data"
    g = lqgame.load_game(Path(__file__).parents[1] / "property" / "data" / "one_sided_saddle_game.json")
    X_exact = np.array(json.loads((data / "open_loop_terms_X.json").read_text())["X"])
    sol = lqgame.solve_gare(g)
    assert np.linalg.norm(sol.X - X_exact) <= 1e-8 * np.linalg.norm(X_exact)
    # why the open-loop residual could not tell: X* moved by 1e-3 is "at the floor" by it, not by the new test
    f = g.folded()
    B, R = ric._stacked(f)
    X_off = X_exact + 1e-3 * np.eye(g.n)
    assert ric._gare_residual(f, B, R, X_off) < ric.STALLED_RESIDUAL_RTOL
    KL = np.linalg.solve(R + B.T @ X_off @ B, B.T @ X_off @ f.A)
    assert not ric._gare_stalled_at_floor(f, B, KL, X_off)
    KL = np.linalg.solve(R + B.T @ sol.X @ B, B.T @ sol.X @ f.A)
    assert ric._gare_stalled_at_floor(f, B, KL, sol.X)
