"""solve(): every leader/update pair against the GARE; checks, safety, results."""

import subprocess
import sys

import numpy as np
import pytest

import lqgame
from lqgame import AssumptionError, InvalidOptionError, NotStabilizingError, solve, solve_gare
from lqgame.leaders import in_omega

from ..conftest import rel

PAIRS = [
    ("L", "natural-gradient"),
    ("L", "quasi-newton"),
    ("L", "gradient"),
    ("K", "natural-gradient"),
    ("K", "quasi-newton"),
    ("K", "gradient"),
]


def _start(game, leader, s):
    # zero for the L-leader on these games; the K-leader's zero start is not admissible on
    # Zhang's cases (the maximizer's problem is unbounded), so start beside K* (X_0 >= X*)
    return "zero" if leader == "L" else 1.05 * s.K


@pytest.mark.parametrize("name", ["case1", "case2", "scalar"])
@pytest.mark.parametrize("leader, update", PAIRS)
def test_pairs_reach_the_gare_solution(name, leader, update, request):
    g = request.getfixturevalue(name)
    s = solve_gare(g)
    r = solve(g, leader=leader, update=update, init=_start(g, leader, s))
    assert r.converged, r.reason
    assert rel(r.X, s.X) < 1e-8 and rel(r.K, s.K) < 1e-7 and rel(r.L, s.L) < 1e-7
    assert r.value == pytest.approx(s.value, rel=1e-9)
    assert all(it.spectral_radius < 1 for it in r.history)
    assert r.iterations == len(r.history) - 1 and r.history[-1].X is r.X
    if update != "gradient":  # ERRATA 9: monotone in the p.s.d. order
        sign = 1 if leader == "L" else -1
        for a, b in zip(r.history, r.history[1:]):
            assert np.linalg.eigvalsh(sign * (b.X - a.X))[0] > -1e-10 * np.linalg.norm(s.X)
        for it in r.history:
            assert np.linalg.eigvalsh(sign * (s.X - it.X))[0] > -1e-10 * np.linalg.norm(s.X)


def test_equilibrium_costs_of_zhangs_cases(case1, case2):
    # Tr(X* Sigma0); the same numbers come from an independent GARE solve in tests/replication
    assert solve(case1).value == pytest.approx(1.29723, abs=5e-6)
    assert solve(case2).value == pytest.approx(0.34347, abs=5e-6)


@pytest.mark.parametrize(
    "leader, update",
    [("L", "natural-gradient"), ("L", "quasi-newton"), ("K", "natural-gradient"), ("K", "quasi-newton")],
)
def test_matrix_game_with_indefinite_Q(nash2, leader, update):
    s = solve_gare(nash2)
    init = 0.5 * s.L if leader == "L" else 1.2 * s.K
    r = solve(nash2, leader=leader, update=update, init=init)
    assert r.converged and rel(r.X, s.X) < 1e-8


def test_projected_baseline_case1_reaches_L_star(case1):
    s = solve_gare(case1)
    r = solve(case1, update="projected-gradient", zeta=1e-3)
    assert r.converged and "distance to the equilibrium" in r.reason  # the projection inactive at L*
    assert rel(r.L, s.L) < 1e-7


def test_projected_baseline_case2_stops_at_a_projected_point(case2):
    s = solve_gare(case2)
    zeta = 1e-4
    assert not in_omega(case2, s.L, zeta)  # L* is outside Omega
    r = solve(case2, update="projected-gradient", zeta=zeta)
    # a stationary point of the projected problem, not the equilibrium: the run says so, not converged
    assert not r.converged and "projected stationary point" in r.reason and "active" in r.reason
    assert rel(r.L, s.L) > 1e-3
    assert all(in_omega(case2, it.L, zeta) for it in r.history)
    assert r.value < s.value  # the projected leader stays below the saddle value


def test_projected_K_leader_is_invalid(case1):
    with pytest.raises(InvalidOptionError, match="projected"):
        solve(case1, leader="K", update="projected-gradient")


def test_quasi_newton_converges_quadratically(nash2):
    s = solve_gare(nash2)
    r = solve(nash2, update="quasi-newton", init=0.5 * s.L, tol=1e-13)
    err = [rel(it.L, s.L) for it in r.history]
    big = [e for e in err if e > 1e-9]
    assert len(big) >= 3
    assert big[-1] < 10 * big[-2] ** 2 / big[-3] * big[-3] or big[-1] < big[-2] ** 1.5


def test_assumption_refusals(upper_value, lower_value, neither, nash2):
    with pytest.raises(AssumptionError, match="leader='K'"):
        solve(upper_value, leader="L")
    with pytest.raises(AssumptionError, match="leader='L'"):
        solve(lower_value, leader="K")
    with pytest.raises(AssumptionError, match="neither"):
        solve(neither)
    with pytest.raises(AssumptionError, match="not admissible"):
        solve(nash2, leader="L", init="zero")  # no stabilizing follower solution at L = 0


def test_start_on_the_wrong_side_is_refused():
    # On a Nash game X(L) <= X(K*, L) <= X* whenever (K*, L) is stabilizing, so the condition
    # fails only on one-sided games or far from K*. This (a1)-only scalar game and start were
    # found by a seeded search: the follower answers and O_0 > 0, but X_0 = 1.31 > X* = 0.87,
    # and without the check the natural-gradient leader leaves the admissible set at once.
    g = lqgame.LQGame(A=[[0.33]], B1=[[-0.79, -0.69]], B2=[[-1.4]], Q=[[0.61]], R1=np.eye(2), R2=[[1.07]])
    L0 = np.array([[1.364]])
    with pytest.raises(AssumptionError, match="X_0 <= X\\*"):
        solve(g, update="natural-gradient", init=L0)
    with pytest.raises(NotStabilizingError, match="O_1 is not positive definite"):
        solve(g, update="natural-gradient", init=L0, check=False)


def test_check_false_runs_policy_iterations_only(case1):
    s = solve_gare(case1)
    r = solve(case1, check=False, follower="quasi-newton")
    assert r.report is None and r.converged and rel(r.X, s.X) < 1e-8


def test_one_sided_games(upper_value, lower_value):
    s = solve_gare(upper_value)
    r = solve(upper_value, leader="K", update="quasi-newton", init=s.K + 0.05)
    assert r.converged and rel(r.X, s.X) < 1e-8 and r.report.point == "upper-value"
    s = solve_gare(lower_value)
    r = solve(lower_value, leader="L", update="natural-gradient", init=s.L + 0.02)
    assert r.converged and rel(r.X, s.X) < 1e-8 and r.report.point == "lower-value"


def test_step_beyond_the_admissible_range_is_caught(case1):
    with pytest.raises(NotStabilizingError) as info:
        solve(case1, update="natural-gradient", step=1e3)
    assert "left the stabilizing set" in str(info.value)
    assert len(info.value.history) >= 1


def test_max_iter_gives_converged_false(case1):
    r = solve(case1, update="gradient", max_iter=3)
    assert not r.converged and "max_iter=3" in r.reason and r.iterations == 3


def test_callback_sees_every_iterate(case1):
    seen = []
    r = solve(case1, update="natural-gradient", callback=seen.append)
    assert tuple(seen) == r.history
    assert seen[0].step is None and all(it.step > 0 for it in seen[1:])


def test_history_is_immutable(case1):
    r = solve(case1)
    with pytest.raises(ValueError):
        r.X[0, 0] = 1.0
    with pytest.raises(Exception):
        r.converged = False


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        (dict(leader="M"), "leader"),
        (dict(update="newton"), "update"),
        (dict(follower="x"), "follower"),
        (dict(step=-1.0), "step"),
        (dict(step=float("nan")), "step"),
        (dict(tol=0), "tol"),
        (dict(max_iter=0), "max_iter"),
        (dict(init="random"), "init"),
        (dict(init=np.zeros((2, 3))), "init"),
        (dict(zeta=0.1), "zeta"),
        (dict(follower_step_rule="x"), "follower_step_rule"),
    ],
)
def test_bad_options(case1, kwargs, needle):
    with pytest.raises(InvalidOptionError, match=needle):
        solve(case1, **kwargs)


def test_core_imports_only_numpy_and_scipy():
    code = (
        "import sys, lqgame, lqgame.examples; "
        "bad = [m for m in ('rerun', 'matplotlib', 'hypothesis', 'control', 'tqdm') if m in sys.modules]; "
        "print(','.join(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_zero_start_can_fail_under_the_standard_assumptions():
    """The paper (and ERRATA's initialization note) say L0 = 0 is admissible when Q >= 0, (A, B1) is
    stabilizable and (Q, A) detectable. Counter-example (seeded search): Q = I, a Nash game by the
    report, X* confirmed by SLICOT, yet at L0 = 0 the follower's value g(0) = 124.3 exceeds the
    saddle value g(L*) = -1.11 (A - B1 K* is unstable, so the saddle inequality does not cover L = 0)
    and O_0 is indefinite: the start is not admissible."""
    g = lqgame.LQGame(
        A=[[-1.51, 1.76], [0.82, -0.88]],
        B1=[[0.91], [1.34]],
        B2=[[-2.39], [-0.55]],
        Q=np.eye(2),
        R1=[[1.0]],
        R2=[[2.0]],
    )
    s = solve_gare(g)
    assert lqgame.assumption_report(g).point == "nash"
    assert np.max(np.abs(np.linalg.eigvals(g.A - g.B1 @ s.K))) > 1
    X0 = lqgame.solve_follower_riccati(g, np.zeros((1, 2))).X
    assert np.trace(X0) > np.trace(s.X) + 100
    with pytest.raises(AssumptionError, match="O_0 is not positive definite"):
        solve(g, update="natural-gradient")


def test_silent_scipy_failure_is_caught():
    """scipy's DARE returns X = -0.78 (residual 1.77) here without raising; the pencil has unimodular
    eigenvalues, so there is no stabilizing saddle point."""
    g = lqgame.LQGame(A=[[0.17]], B1=[[-0.02]], B2=[[0.61]], Q=[[1.0]], R1=[[1.0]], R2=[[0.5]])
    report = lqgame.assumption_report(g)
    assert not report.has_stabilizing_solution and "unit circle" in report.reason
    with pytest.raises(AssumptionError):
        solve(g)
