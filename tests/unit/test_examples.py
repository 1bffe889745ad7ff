"""The bundled example games: each loads, has its provenance, and is what its README row says."""

from importlib import resources

import numpy as np
import pytest

import lqgame
from lqgame import AssumptionError, O_matrix, assumption_report, examples, solve
from lqgame.starts import admissibility

from ..conftest import rel


def test_every_bundled_game_loads_and_has_a_provenance_row():
    text = (resources.files("lqgame.examples") / "README.md").read_text(encoding="utf-8")
    assert set(examples.names()) >= {"zhang_case1", "zhang_case2", "scalar", "a2_only", "ill_conditioned"}
    for name in examples.names():
        game = examples.load(name)
        assert isinstance(game, lqgame.LQGame)
        assert f"| `{name}` |" in text, f"no provenance row for {name}"
        # the file round-trips through the library's own writer
        assert lqgame.LQGame.from_dict(game.to_dict()) == game


def test_unknown_example_is_invalid_option():
    with pytest.raises(lqgame.InvalidOptionError, match="no bundled game"):
        examples.load("no_such_game")


@pytest.fixture(scope="module")
def a2_only():
    return examples.load("a2_only")


@pytest.fixture(scope="module")
def ill():
    return examples.load("ill_conditioned")


def test_a2_only_is_the_upper_value_and_the_K_leader_reaches_it(a2_only):
    rep = assumption_report(a2_only)
    assert rep.point == "upper-value" and rep.leaders == ("K",)
    assert rep.E1_min < -0.5 and rep.a2_margin > 0.3  # the README's -0.710 and 0.377
    assert np.linalg.eigvalsh(rep.gare.X)[0] < 0 < np.linalg.eigvalsh(rep.gare.X)[-1]
    zero = np.zeros((a2_only.m1, a2_only.n))
    assert admissibility(a2_only, "K", zero, rep).admissible
    for update in ("quasi-newton", "natural-gradient"):
        r = solve(a2_only, leader="K", update=update)
        assert r.converged and r.iterations <= 6
        assert rel(r.X, rep.gare.X) < 1e-10 and r.value == pytest.approx(-2.26065, abs=5e-6)
        scale = np.linalg.norm(rep.gare.X)
        for a, b in zip(r.history, r.history[1:]):  # X_j non-increasing (ERRATA 9, K leads)
            assert np.linalg.eigvalsh(a.X - b.X)[0] > -1e-10 * scale
        assert all(np.linalg.eigvalsh(it.X - rep.gare.X)[0] > -1e-10 * scale for it in r.history)


def test_a2_only_has_no_L_leader(a2_only):
    with pytest.raises(AssumptionError, match="leader='K'"):
        solve(a2_only, leader="L")
    rep = assumption_report(a2_only)
    # not even L* is an admissible start: the follower's block R1 + B1'XB1 is indefinite there
    for L0 in (np.zeros((1, 3)), rep.gare.L):
        assert admissibility(a2_only, "L", L0).failed == "follower"


def test_ill_conditioned_game_is_what_its_row_says(ill):
    rep = assumption_report(ill)
    assert ill.m2 == 2 and ill.m1 == 1 and ill.n == 3
    assert rep.point == "nash" and rep.a1 and rep.a2
    assert np.linalg.eigvalsh(ill.Q)[0] < -0.5  # indefinite Q
    assert admissibility(ill, "L", np.zeros((2, 3)), rep).admissible
    w = np.linalg.eigvalsh(O_matrix(ill, rep.gare.X, leader="L"))
    assert 50 < w[-1] / w[0] < 200
    # undoing the change of units of player 2's second input gives a well-conditioned O*
    S_inv = np.diag([1.0, 10.0])
    w0 = np.linalg.eigvalsh(S_inv @ O_matrix(ill, rep.gare.X, leader="L") @ S_inv)
    assert w0[-1] / w0[0] < 3


def test_ill_conditioned_separates_natural_gradient_from_quasi_newton(ill):
    rep = assumption_report(ill)
    w = np.linalg.eigvalsh(O_matrix(ill, rep.gare.X, leader="L"))
    predicted = 1 - w[0] / w[-1]
    qn = solve(ill, update="quasi-newton")
    assert qn.converged and qn.iterations <= 6 and rel(qn.X, rep.gare.X) < 1e-10
    # the linear regime of the natural-gradient leader shows within a few hundred iterations
    ng = solve(ill, update="natural-gradient", max_iter=300)
    assert not ng.converged and "max_iter" in ng.reason
    d = np.array([np.linalg.norm(it.L - rep.gare.L) for it in ng.history])
    observed = (d[300] / d[200]) ** (1 / 100)
    assert observed == pytest.approx(predicted, abs=2e-4)
    assert all(it.spectral_radius < 1 for it in ng.history)


def test_c8_counterexample_gradient_leader_is_not_monotone_while_natural_gradient_is():
    """Regression test of C8: the gradient leader's value rises but X_j is not monotone (p.s.d. order)."""
    game = examples.load("c8_gradient_counterexample")
    rep = assumption_report(game)
    assert rep.point == "nash"
    scale = np.linalg.norm(rep.gare.X, 2)

    def increments(history):
        dX = [np.linalg.eigvalsh(b.X - a.X)[0] for a, b in zip(history, history[1:])]
        dg = [b.value - a.value for a, b in zip(history, history[1:])]
        return np.array(dX), np.array(dg)

    grad = solve(game, update="gradient")
    assert grad.converged and rel(grad.X, rep.gare.X) < 1e-8
    dX, dg = increments(grad.history)
    assert dX.min() < -1e-6 * scale  # broken monotonicity (-1.84e-3 ||X*|| at j = 1) ...
    assert dg.min() >= -1e-12 * abs(rep.gare.value)  # ... while every value increment is >= 0
    for update in ("natural-gradient", "quasi-newton"):
        r = solve(game, update=update)
        dX, dg = increments(r.history)
        assert r.converged and dX.min() >= -1e-12 * scale and dg.min() >= -1e-12 * abs(rep.gare.value)
