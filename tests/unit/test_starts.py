"""Admissible starts: `admissibility` agrees with `solve`, and `init="auto"` rescues games whose
zero start fails, landing on the equilibrium a run from a known admissible start reaches."""

import numpy as np
import pytest

import lqgame
from lqgame import AssumptionError, InvalidOptionError, assumption_report, solve, solve_gare
from lqgame.starts import PATHS, StartReport, admissibility, auto_start, discounted_game, fixed_value_game

from ..conftest import rel

# The counter-example of tests/unit/test_solve.py (Q = I, Nash, O_0 indefinite at L0 = 0): the
# discount path meets a stretch of t without a stabilizing saddle point; the fixed-value path crosses.
Q_IDENTITY = dict(
    A=[[-1.51, 1.76], [0.82, -0.88]],
    B1=[[0.91], [1.34]],
    B2=[[-2.39], [-0.55]],
    Q=np.eye(2),
    R1=[[1.0]],
    R2=[[2.0]],
)
# The start of test_solve.py's wrong-side test: follower fine, O_0 > 0, but X_0 = 1.31 > X* = 0.87.
WRONG_SIDE = dict(A=[[0.33]], B1=[[-0.79, -0.69]], B2=[[-1.4]], Q=[[0.61]], R1=np.eye(2), R2=[[1.07]])


def zeros(game, leader):
    return np.zeros(((game.m2 if leader == "L" else game.m1), game.n))


# ------------------------------------------------------------ admissibility
def test_each_condition_is_named(case1, nash2, upper_value):
    rep = assumption_report(case1)
    ok = admissibility(case1, "L", zeros(case1, "L"), rep)
    assert isinstance(ok, StartReport) and ok.admissible and ok.failed is None and ok.side_checked
    assert ok.E_min > 0 and ok.O_min > 0 and ok.side_gap <= ok.side_tol
    assert np.allclose(ok.X, lqgame.solve_follower_riccati(case1, zeros(case1, "L")).X, rtol=0, atol=0)
    bad = admissibility(case1, "K", zeros(case1, "K"), rep)  # Zhang case 1: O^K_0 is indefinite at K0 = 0
    assert not bad.admissible and bad.failed == "O" and bad.O_min < 0 and "O^K_0" in bad.reason
    none = admissibility(nash2, "L", zeros(nash2, "L"))
    assert none.failed == "follower" and none.X is None and not none.side_checked
    side = admissibility(upper_value, "K", zeros(upper_value, "K"), assumption_report(upper_value))
    assert side.failed == "side" and side.side_gap > side.side_tol and "X_0 >= X*" in side.reason
    g = lqgame.LQGame(**WRONG_SIDE)
    L0 = np.array([[1.364]])
    assert admissibility(g, "L", L0).admissible  # without a report the side is not checked ...
    wrong = admissibility(g, "L", L0, assumption_report(g))  # ... with one it is
    assert wrong.failed == "side" and wrong.side_gap == pytest.approx(1.31 - 0.87, abs=0.02)


def test_admissibility_agrees_with_solve(nash2, case2):
    """On random policies around the equilibrium, admissible <=> solve accepts the start."""
    rng = np.random.default_rng(7)
    verdicts = set()
    for game in (nash2, case2):
        rep = assumption_report(game)
        for leader in ("L", "K"):
            star = rep.gare.L if leader == "L" else rep.gare.K
            for scale in (0.1, 0.5, 2.0):
                P = star + scale * np.linalg.norm(star) * rng.normal(size=star.shape)
                start = admissibility(game, leader, P, rep)
                try:
                    solve(game, leader=leader, init=P, max_iter=1)
                    accepted = True
                except AssumptionError as exc:
                    accepted = False
                    assert "not admissible" in str(exc)
                except lqgame.NotStabilizingError:
                    accepted = True  # the start passed; the first step left the set
                assert start.admissible == accepted, (leader, scale, start.reason)
                verdicts.add(accepted)
    assert verdicts == {True, False}  # both outcomes were exercised


def test_admissibility_rejects_bad_arguments(case1):
    with pytest.raises(InvalidOptionError, match="shape \\(1, 3\\)"):
        admissibility(case1, "L", np.zeros((3, 1)))
    with pytest.raises(InvalidOptionError, match="finite"):
        admissibility(case1, "K", [[np.nan, 0, 0]])
    with pytest.raises(InvalidOptionError, match="leader"):
        admissibility(case1, "M", np.zeros((1, 3)))
    with pytest.raises(InvalidOptionError, match="paths"):
        auto_start(case1, "L", paths=("straight",))


# ----------------------------------------------------------- the paths
def test_path_families_end_at_the_game(case2):
    X = solve_gare(case2).X
    assert discounted_game(case2, 1.0) is case2 and fixed_value_game(case2, 1.0, X) is case2
    g = discounted_game(case2, 0.25)
    assert np.array_equal(g.A, 0.5 * case2.A) and np.array_equal(g.Q, case2.Q)
    # X* solves the GARE of every fixed-value stage, whose gains shrink to 0 with t
    for t in (0.1, 0.6, 1 - 1e-12):
        stage = solve_gare(fixed_value_game(case2, t, X))
        assert rel(stage.X, X) < 1e-9
    assert rel(fixed_value_game(case2, 1 - 1e-12, X).Q, case2.Q) < 1e-9
    with pytest.raises(InvalidOptionError, match="discount factor"):
        discounted_game(case2, 0.0)


# ------------------------------------------------------------ auto_start
def test_auto_returns_zero_when_zero_is_admissible(case1):
    trace = []
    assert not np.any(auto_start(case1, "L", trace=trace)) and trace == []


def _known_start_run(game, leader, rep):
    # a start beside the equilibrium (test_solve.py's choice for the K-leader), checked admissible
    P = 1.05 * (rep.gare.L if leader == "L" else rep.gare.K)
    assert admissibility(game, leader, P, rep).admissible
    return solve(game, leader=leader, init=P)


#: the homotopy paths alone (the other leader's run, tried first, is tested on its own)
HOMOTOPIES = ("discount", "fixed-value")


@pytest.mark.parametrize("name, leader", [("case1", "K"), ("case2", "K"), ("nash2", "L")])
def test_auto_takes_the_other_leaders_best_responses_first(name, leader, request):
    """The start is the best response computed at an iterate of the other leader's run from zero."""
    game = request.getfixturevalue(name)
    rep = assumption_report(game)
    other = "K" if leader == "L" else "L"
    assert not admissibility(game, leader, zeros(game, leader), rep).admissible and other in rep.leaders
    trace = []
    P = auto_start(game, leader, rep, trace=trace)
    assert [p for p, _, _ in trace] == ["other-leader"] * len(trace)
    j = int(trace[-1][1])
    assert [t for _, t, _ in trace] == list(range(j + 1))  # every iterate up to the first that passes
    run = solve(game, leader=other)
    it = run.history[j]
    assert (
        rel(P, it.L if leader == "L" else it.K) < 1e-12
    )  # that iterate's best response, not the equilibrium
    assert admissibility(game, leader, P, rep).admissible
    star = rep.gare.L if leader == "L" else rep.gare.K
    assert rel(P, star) > 1e-3
    auto = solve(game, leader=leader, init="auto")
    assert auto.converged and rel(auto.X, rep.gare.X) < 1e-10


def test_the_other_leader_path_needs_the_other_leader(upper_value):
    rep = assumption_report(upper_value)
    assert "L" not in rep.leaders
    with pytest.raises(AssumptionError, match=r"the 'other-leader' path needs the other leader \(L\)"):
        auto_start(upper_value, "K", rep, paths=("other-leader",))


@pytest.mark.parametrize(
    "name, leader, path",
    [
        ("case1", "K", "discount"),
        ("case2", "K", "discount"),
        ("nash2", "L", "discount"),
        ("lower_value", "L", "discount"),
        ("q_identity", "L", "fixed-value"),
    ],
)
def test_auto_rescues_and_lands_on_the_same_equilibrium(name, leader, path, request):
    game = lqgame.LQGame(**Q_IDENTITY) if name == "q_identity" else request.getfixturevalue(name)
    rep = assumption_report(game)
    assert not admissibility(game, leader, zeros(game, leader), rep).admissible
    trace = []
    P = auto_start(game, leader, rep, paths=HOMOTOPIES, trace=trace)
    assert trace and trace[-1][0] == path and all(0 < t < 1 for _, t, _ in trace)
    assert admissibility(game, leader, P, rep).admissible
    auto = solve(game, leader=leader, init=P)
    assert auto.converged and np.array_equal(auto.history[0].L if leader == "L" else auto.history[0].K, P)
    known = _known_start_run(game, leader, rep)
    assert known.converged
    assert rel(auto.X, known.X) < 1e-10 and rel(auto.K, known.K) < 1e-8 and rel(auto.L, known.L) < 1e-8
    assert rel(auto.X, rep.gare.X) < 1e-10
    sign = 1 if leader == "L" else -1  # the run from the auto start is monotone (ERRATA 9)
    for a, b in zip(auto.history, auto.history[1:]):
        assert np.linalg.eigvalsh(sign * (b.X - a.X))[0] > -1e-10 * np.linalg.norm(rep.gare.X)


def test_auto_without_check_and_on_random_games():
    """Seeded random games whose zero start fails: auto rescues them, with check on or off."""
    rng = np.random.default_rng(11)
    rescued = tried = 0
    for _ in range(200):
        if tried == 4:
            break
        n, m1, m2 = 3, 1, 2
        A = rng.normal(size=(n, n)) / np.sqrt(n) * rng.uniform(0.5, 1.5)
        S = rng.normal(size=(n, n))
        game = lqgame.LQGame(
            A,
            rng.normal(size=(n, m1)),
            rng.normal(size=(n, m2)),
            (S + S.T) / 2,
            np.eye(m1),
            rng.uniform(0.5, 2.0) * np.eye(m2),
        )
        rep = assumption_report(game)
        if "nash" != rep.point or admissibility(game, "L", zeros(game, "L"), rep).admissible:
            continue
        tried += 1
        r = solve(game, init="auto", check=False)
        assert r.report is None and r.converged and rel(r.X, rep.gare.X) < 1e-10
        rescued += 1
    assert rescued == tried == 4


def test_what_auto_cannot_rescue(upper_value, lower_value):
    # the game fails the leader's side of Assumption 1
    with pytest.raises(AssumptionError, match="init='auto' needs the leader's side of Assumption 1"):
        auto_start(lower_value, "K")
    with pytest.raises(AssumptionError, match="init='auto' needs"):
        solve(lower_value, leader="K", init="auto", check=False)
    # both paths stop where the maximizer's best response stops existing; a start beside K* works
    with pytest.raises(
        AssumptionError, match="found no admissible start: the 'other-leader' path needs the other leader"
    ) as exc:
        auto_start(upper_value, "K")
    assert "the 'discount' path stopped at t=" in str(exc.value)
    assert "the 'fixed-value' path stopped at t=" in str(exc.value)
    assert PATHS == ("other-leader", "discount", "fixed-value")
    assert _known_start_run(upper_value, "K", assumption_report(upper_value)).converged


def test_discount_alone_cannot_cross_a_gap():
    game = lqgame.LQGame(**Q_IDENTITY)
    with pytest.raises(AssumptionError, match="'discount' path stopped"):
        auto_start(game, "L", paths=("discount",))


# ------------------------------------------------------------- the survey
def survey_game(rng):
    """The random games of README's measurement of ``init="auto"`` (section Command line)."""
    n, m1, m2 = int(rng.integers(2, 5)), int(rng.integers(1, 3)), int(rng.integers(1, 3))
    A = rng.normal(size=(n, n)) / np.sqrt(n) * rng.uniform(0.5, 1.5)
    B1 = rng.normal(size=(n, m1))
    B2 = rng.normal(size=(n, m2)) * rng.uniform(0.3, 1.0)
    S = rng.normal(size=(n, n))
    return lqgame.LQGame(A, B1, B2, (S + S.T) / 2, np.eye(m1), rng.uniform(0.5, 2.0) * np.eye(m2))


def rescue_survey(seed: int, draws: int) -> dict:
    """Draw games; for each leader the theory admits whose zero start fails, run ``auto`` and
    compare its run with one from a start beside the equilibrium (and with the GARE solution).

    README's numbers: ``python -m tests.unit.test_starts 0 300`` and ``... 1 400``.
    """
    rng = np.random.default_rng(seed)
    out = {
        "pairs": 0,
        "zero_fails": 0,
        "rescued": 0,
        "same_point": 0,
        "nash_fails": 0,
        "nash_rescued": 0,
        "max_distance": 0.0,
    }
    for _ in range(draws):
        game = survey_game(rng)
        rep = assumption_report(game)
        for leader in rep.leaders:
            out["pairs"] += 1
            if admissibility(game, leader, zeros(game, leader), rep).admissible:
                continue
            out["zero_fails"] += 1
            out["nash_fails"] += rep.point == "nash"
            try:
                P = auto_start(game, leader, rep)
            except AssumptionError:
                continue
            out["rescued"] += 1
            out["nash_rescued"] += rep.point == "nash"
            auto = solve(game, leader=leader, init=P)
            star = rep.gare.L if leader == "L" else rep.gare.K
            for d in (1e-1, 3e-2, 1e-2, 1e-3, 1e-4):  # a perturbed equilibrium that is admissible
                near = star + d * np.linalg.norm(star) * rng.normal(size=star.shape)
                if admissibility(game, leader, near, rep).admissible:
                    break
            else:
                near = star
            known = solve(game, leader=leader, init=near)
            dist = max(rel(auto.X, known.X), rel(auto.X, rep.gare.X))
            out["max_distance"] = max(out["max_distance"], dist)
            out["same_point"] += auto.converged and known.converged and dist < 1e-8
    return out


def test_auto_rescues_most_random_games():
    s = rescue_survey(0, 40)
    assert s["zero_fails"] >= 10
    assert s["rescued"] >= 0.8 * s["zero_fails"] and s["nash_rescued"] == s["nash_fails"]
    assert s["same_point"] == s["rescued"] and s["max_distance"] < 1e-8


if __name__ == "__main__":
    import sys

    print(rescue_survey(int(sys.argv[1]), int(sys.argv[2])))
