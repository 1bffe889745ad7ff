"""Verdicts judged against the rounding of their own computation (issue 23, item 6).

The family ``A = diag(a, 0.5)``, ``B1 = [1; 1]``, ``B2 = [1; 0]``, ``Q = I``, ``R1 = 1``, ``R2 = 4`` has, at
every scale ``a``, a stabilizable ``(A, [B1 B2])`` and a stabilizing GARE solution at which (a1) holds with
``O* -> 1.8672`` and (a2) fails (``R2 - B2'X*B2 = 4 - X*_11``, ``X*_11 ~ 4.57 a^2``): the high-precision
Newton solve of ``tests/reference.py`` shows it. Double precision resolves ``O*`` while its rounding,
about ``eps`` times terms of size ``a^2``, stays below it; beyond, a verdict is "not resolved at this scale",
never "fails" or "not stabilizable".
"""

from __future__ import annotations

import io
import json

import mpmath as mp
import numpy as np
import pytest

from lqgame import LQGame, UnresolvedError, assumption_report, cli, solve
from lqgame.assumption import curvature_conditions
from lqgame.errors import AssumptionError
from lqgame.linalg import FAILS, HOLDS, UNRESOLVED, Margin, is_stabilizable, stabilizability_margin
from lqgame.riccati import STALLED_RESIDUAL_RTOL

from ..error_model import term_size
from ..reference import dare_newton

SCALES = [10.0**e for e in range(1, 21)]


def scaled_game(a: float) -> LQGame:
    return LQGame(
        A=[[a, 0.0], [0.0, 0.5]], B1=[[1.0], [1.0]], B2=[[1.0], [0.0]], Q=np.eye(2), R1=[[1.0]], R2=[[4.0]]
    )


def exact_O(game: LQGame, X: np.ndarray) -> float:
    """``O* = R2 - B2'XB2 + B2'XB1 (R1 + B1'XB1)^{-1} B1'XB2`` in 60 digits from a double ``X``."""
    with mp.workdps(60):
        Xm = mp.matrix(X.tolist())
        b1, b2 = mp.matrix(game.B1.tolist()), mp.matrix(game.B2.tolist())
        E1 = game.R1[0, 0] + (b1.T * Xm * b1)[0]
        T = (b1.T * Xm * b2)[0]
        return float(game.R2[0, 0] - (b2.T * Xm * b2)[0] + T * T / E1)


def test_margin_three_verdicts():
    assert Margin(1.0, 1e-5).verdict == HOLDS
    assert Margin(-1.0, 1e-5).verdict == FAILS
    assert Margin(1e-6, 1e-5).verdict == UNRESOLVED
    assert Margin(-1e-6, 1e-5).verdict == UNRESOLVED
    assert Margin(1.0, np.inf).verdict == UNRESOLVED


@pytest.mark.parametrize("a", SCALES)
def test_stabilizability_is_scaled(a):
    """``B``'s columns balanced to ``||A||``: the mode ``a`` is controllable at every scale, with a margin far
    above its rounding; an unstable mode that ``B`` does not reach stays uncontrollable."""
    A, B = np.diag([a, 0.5]), np.array([[1.0, 1.0], [1.0, 0.0]])
    sigma, rounding = stabilizability_margin(A, B)
    assert sigma > 1e3 * rounding
    assert is_stabilizable(A, B)
    assert not is_stabilizable(np.diag([0.5, a]), np.array([[1.0], [0.0]]))


def test_issue_example_holds_and_O_is_resolved():
    """``A = diag(1e5, 0.5)``: (a1) holds, (a2) fails; the computed ``O*`` is within its reported rounding of
    the high-precision one, and that rounding is far below ``O*`` itself."""
    game = scaled_game(1e5)
    rep = assumption_report(game)
    assert (rep.a1_verdict, rep.a2_verdict, rep.point, rep.leaders) == (HOLDS, FAILS, "lower-value", ("L",))
    X_ref = dare_newton(game.A, np.hstack([game.B1, game.B2]), game.Q, np.diag([1.0, -4.0]), X0=rep.gare.X)
    scale = rep.O_min / rep.a1_margin  # the a1 margin is O*'s (E1's relative margin is 1)
    rounding = rep.a1_rounding * scale
    assert abs(rep.O_min - exact_O(game, X_ref)) <= rounding
    assert rounding < 1e-2 * rep.O_min
    rep.require("L")
    with pytest.raises(AssumptionError, match=r"\(a2\)") as info:
        rep.require("K")
    assert not isinstance(info.value, UnresolvedError)


@pytest.mark.parametrize("a", SCALES)
def test_family_sweep_no_false_verdict(a):
    """At no scale is (a1) said to fail or the game said not stabilizable; where (a1) holds, ``O*`` is within
    its rounding of the high-precision value and the GARE's residual is at the rounding of its terms; where it
    is not resolved, ``require`` raises :class:`UnresolvedError` with the reason."""
    game = scaled_game(a)
    rep = assumption_report(game)
    assert rep.stabilizable
    assert rep.a1_verdict in (HOLDS, UNRESOLVED)
    assert rep.a2_verdict in (FAILS, UNRESOLVED)
    if rep.a1_verdict == UNRESOLVED:
        with pytest.raises(UnresolvedError, match="not resolved at this scale"):
            rep.require("L")
        assert rep.verdict == UNRESOLVED and rep.point == "unresolved"
        return
    s = rep.gare
    K, L = s.K, s.L
    A_cl = game.A - game.B1 @ K - game.B2 @ L
    M = game.Q + K.T @ game.R1 @ K - L.T @ game.R2 @ L
    # the residual at X*'s gains is at its rounding floor: the solve's acceptance rule, relative to the terms
    A_terms = np.abs(game.A) + np.abs(game.B1) @ np.abs(K) + np.abs(game.B2) @ np.abs(L)
    T = term_size(A_terms.T, s.X, A_cl) + term_size(K.T, game.R1, K) + term_size(L.T, game.R2, L) + 2.0
    T += float(np.linalg.norm(s.X))
    assert np.linalg.norm(A_cl.T @ s.X @ A_cl + M - s.X) <= STALLED_RESIDUAL_RTOL * T
    X_ref = dare_newton(game.A, np.hstack([game.B1, game.B2]), game.Q, np.diag([1.0, -4.0]), X0=s.X)
    assert abs(rep.O_min - exact_O(game, X_ref)) <= rep.a1_rounding * rep.O_min / rep.a1_margin


def test_resolution_ends_where_the_model_says():
    """The scales double precision resolves are the first ones: once unresolved, never resolved again."""
    verdicts = [assumption_report(scaled_game(a)).a1_verdict for a in SCALES]
    assert verdicts[:5] == [HOLDS] * 5  # up to 1e5 (the issue's example), O* is ~1e4 times its rounding
    first = verdicts.index(UNRESOLVED)
    assert all(v == UNRESOLVED for v in verdicts[first:])


def test_unresolved_gare_is_not_called_missing():
    """At ``a = 1e10`` no double-precision solve reaches ``X*`` (``~4.6e20``): the error says so, with the
    pencil's gap and ``cond(U1)``, and does not claim there is no stabilizing solution."""
    rep = assumption_report(scaled_game(1e10))
    assert not rep.has_stabilizing_solution and rep.stabilizable
    assert "not resolved at this scale" in rep.reason and "no stabilizing solution" not in rep.reason
    with pytest.raises(UnresolvedError, match="cond"):
        rep.require("L")


def test_solve_follows_the_check():
    """``solve`` refuses exactly what the report does not resolve, and runs what it resolves."""
    with pytest.raises(UnresolvedError):
        solve(scaled_game(1e8))
    result = solve(scaled_game(1e5), tol=1e-5)
    assert result.converged
    X_star = assumption_report(scaled_game(1e5)).gare.X
    assert np.linalg.norm(result.X - X_star) <= 1e-8 * np.linalg.norm(X_star)


def run_cli(argv):
    out, err = io.StringIO(), io.StringIO()
    code = cli.main(list(argv), stdin=io.StringIO(""), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


@pytest.mark.parametrize(
    ("a", "code", "verdict"), [(1e5, 0, HOLDS), (1e7, 3, UNRESOLVED), (1e12, 3, UNRESOLVED)]
)
def test_check_command_reports_the_verdict(tmp_path, a, code, verdict):
    path = tmp_path / "game.json"
    game = scaled_game(a)
    path.write_text(json.dumps({k: getattr(game, k).tolist() for k in ("A", "B1", "B2", "Q", "R1", "R2")}))
    got, out, _ = run_cli(["check", str(path), "--json"])
    payload = json.loads(out)
    assert got == code
    assert payload["a1_verdict"] == verdict and payload["stabilizable"]
    if code:
        assert payload["error"]["kind"] == "unresolved"
        assert "not resolved at this scale" in payload["error"]["message"]
    got, out, _ = run_cli(["check", str(path)])
    assert ("FAILS" in out) is False and "not stabilizable" not in out


def test_certificate_and_report_agree():
    """:func:`lqgame.random_game`'s certificate and the report judge a GARE point by one function."""
    game = scaled_game(1e3)
    rep = assumption_report(game)
    facts = curvature_conditions(game, rep.gare.X, rep.gare.K, rep.gare.L)
    assert facts["point"] == rep.point and facts["a1_verdict"] == rep.a1_verdict


def test_the_scaled_game_stops_at_the_distance_floor():
    """At ``a = 1e5`` the gains (``2e5``) cancel in ``A_cl`` to ``0.2``: the distance's products sum terms
    whose rounding exceeds the default tol, and the run stops there, naming the floor, instead of running
    to max_iter (with or without the report)."""
    game = scaled_game(1e5)
    for check in (True, False):
        result = solve(game, check=check, max_iter=200)
        assert not result.converged and result.iterations < 50, result.reason
        assert "rounding floor" in result.reason and "within its rounding" in result.reason
        distances = [it.residual for it in result.history[-10:]]
        floor = float(result.reason.split("within its rounding ")[1].split(",")[0])
        assert min(distances) > 1e-10 and max(distances) <= floor
    X_star = assumption_report(game).gare.X
    assert np.linalg.norm(result.X - X_star) <= 1e-8 * np.linalg.norm(X_star)


def test_the_distance_rounding_is_small_where_nothing_cancels():
    """:func:`lqgame.leaders.distance_rounding` on a well-scaled game is a few hundred eps, below the default
    tol; at ``a = 1e5`` it is far above it."""
    from lqgame.followers import respond
    from lqgame.leaders import LeaderState, distance_rounding

    def rounding_at_solution(a):
        game = scaled_game(a)
        star = assumption_report(game).gare
        work = game.folded()
        state = LeaderState(work, star.L, respond(work, star.L))
        return distance_rounding(state, star.K, star.L)

    assert rounding_at_solution(2.0) < 1e-12
    assert rounding_at_solution(1e5) > 1e-7


def test_floor_detector_takes_the_residuals_own_rounding():
    """A value that moves beyond its eps allowance is no floor, unless every residual of the window is
    within the residual's own rounding (asked for only then)."""
    from lqgame.progress import FloorDetector

    rng = np.random.default_rng(3)
    n = 25
    flat = [1e-6 * (1 + 5 * rng.random()) for _ in range(n)]
    jitter = [1e-1 * rng.standard_normal((1, 2)) for _ in range(n)]
    moving = [4.6e10 + rng.standard_normal() for _ in range(n)]

    def feed(bound):
        d = FloorDetector()
        return any(d.update(r, P, v, 1e-4, lambda: bound) for r, P, v in zip(flat, jitter, moving))

    assert feed(1e-4) and not feed(1e-7)
    d = FloorDetector()
    assert not any(d.update(r, P, v, 1e-4) for r, P, v in zip(flat, jitter, moving))
