"""The python-control bridge (lqgame.interop.control) against python-control itself.

The references are python-control's own: its simulation of a ``StateSpace`` (``forced_response``,
``initial_response``), its LQR (``control.dlqr``) and its Riccati solver (``control.dare``, with the
SLICOT backend through slycot and with scipy's). Every entry of the python-control column of the
conventions table (docs/conventions.md) is checked here; the QuantEcon column is checked in
test_bridges_quantecon.py.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

import lqgame
from lqgame import AssumptionError, InvalidGameError, InvalidOptionError, random_game
from lqgame.game import unfolded

from .. import error_model as em
from .. import reference
from ..conftest import NEITHER, rel

control = pytest.importorskip("control")

from lqgame.interop.control import (  # noqa: E402  (after the skip: the bridge is tested only with python-control)
    certified_dare,
    dare_game,
    dare_residual,
    game_from_dare,
    game_from_statespace,
)

EPS = np.finfo(float).eps
ROOT = Path(__file__).resolve().parents[2]

#: the python-control column of the conventions table and the lqgame cells it maps to, as written on
#: docs/conventions.md; each is checked by the test named beside it
TABLE_CELLS = {
    "`x⁺ = Ax + Bu u + Bw w`": "test_dynamics_and_cost_of_a_statespace_are_the_games",
    "`x⁺ = Ax − B1u1 − B2u2`": "test_dynamics_and_cost_of_a_statespace_are_the_games",
    "`B1 = −Bu`, `B2 = −Bw`": "test_dynamics_and_cost_of_a_statespace_are_the_games",
    "`u1 = u`, `u2 = w`": "test_dynamics_and_cost_of_a_statespace_are_the_games",
    "`‖z‖² − γ²‖w‖²`, `z = Cx + D_u u`": "test_dynamics_and_cost_of_a_statespace_are_the_games",
    "`Q = C'C`": "test_dynamics_and_cost_of_a_statespace_are_the_games",
    "`R1 = D_u'D_u`": "test_dynamics_and_cost_of_a_statespace_are_the_games",
    "`S1 = C'D_u`": "test_dynamics_and_cost_of_a_statespace_are_the_games",
    "`R2 = γ²I`": "test_dynamics_and_cost_of_a_statespace_are_the_games",
    "`[u; w] = −G x`": "test_gain_and_value_in_pythoncontrols_own_simulation",
    "`u1 = K x`, `u2 = L x`": "test_gain_and_value_in_pythoncontrols_own_simulation",
    "`G = [G_u; G_w] = [−K; −L]`": "test_gain_and_value_in_pythoncontrols_own_simulation",
    "`x'Xx`": "test_gain_and_value_in_pythoncontrols_own_simulation",
    "`ρ(A − BG) < 1`": "test_gain_and_value_in_pythoncontrols_own_simulation",
    "not checked by `control.dare`": "test_certification_refuses_what_is_no_saddle_point",
}


def test_the_conventions_page_shows_the_cells_checked_here():
    page = (ROOT / "docs" / "conventions.md").read_text(encoding="utf-8")
    table = "\n".join(line for line in page.splitlines() if line.startswith("|"))
    missing = [cell for cell in TABLE_CELLS if cell not in table]
    assert not missing, f"cells of the conventions table not on docs/conventions.md: {missing}"
    names = set(globals())
    assert set(TABLE_CELLS.values()) <= names


# --------------------------------------------------------------------------------- the plant
def _plant(dt=0.1):
    """A discrete plant with inputs u1, d, u2 (the disturbance in the middle) and outputs z1, z2, z3, y.

    ``z`` (the first three outputs) does not see ``d``; the measurement ``y`` does, so the H-infinity
    convention is valid only on the ``z`` outputs.
    """
    rng = np.random.default_rng(11)
    n = 3
    A = 0.6 * rng.standard_normal((n, n))
    B = rng.standard_normal((n, 3))
    C = np.vstack([rng.standard_normal((3, n)), rng.standard_normal((1, n))])
    D = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 2.0], [0.3, 1.0, 0.0]])
    return control.ss(A, B, C, D, dt=dt, inputs=["u1", "d", "u2"], outputs=["z1", "z2", "z3", "y"])


GAMMA = 6.0


def _plant_game():
    return game_from_statespace(_plant(), u=["u1", "u2"], w=1, gamma=GAMMA, outputs=["z1", "z2", "z3"])


def test_dynamics_and_cost_of_a_statespace_are_the_games():
    """A trajectory python-control simulates is the game's; ``sum ||z||^2 - gamma^2 ||w||^2`` is its cost."""
    sys = _plant()
    game = _plant_game()
    rng = np.random.default_rng(3)
    N = 25
    U = rng.standard_normal((3, N))
    x0 = rng.standard_normal(3)
    resp = control.forced_response(
        sys, timepts=0.1 * np.arange(N), inputs=U, initial_state=x0, return_states=True
    )
    X_pc, Z = resp.states, resp.outputs[:3]
    u1, u2 = U[[0, 2]], U[[1]]
    x = x0.copy()
    cost_game = 0.0
    for k in range(N):
        assert rel(x, X_pc[:, k]) < 1e-12, k  # x+ = A x - B1 u1 - B2 u2 with B1 = -Bu, B2 = -Bw
        cost_game += (
            x @ game.Q @ x
            + u1[:, k] @ game.R1 @ u1[:, k]
            - u2[:, k] @ game.R2 @ u2[:, k]
            + 2 * x @ game.S1 @ u1[:, k]
            + 2 * x @ game.S2 @ u2[:, k]
        )
        x = game.A @ x - game.B1 @ u1[:, k] - game.B2 @ u2[:, k]
    cost_pc = float(np.sum(Z * Z) - GAMMA**2 * np.sum(u2 * u2))
    assert abs(cost_game - cost_pc) <= 1e-12 * (np.sum(Z * Z) + GAMMA**2 * np.sum(u2 * u2))
    # the matrices themselves, entry by entry of the table
    Cz, Du = sys.C[:3], sys.D[:3][:, [0, 2]]
    assert np.array_equal(game.B1, -sys.B[:, [0, 2]]) and np.array_equal(game.B2, -sys.B[:, [1]])
    assert rel(game.Q, Cz.T @ Cz) < 1e-15 and rel(game.S1, Cz.T @ Du) < 1e-15
    assert rel(game.R1, Du.T @ Du) < 1e-15 and np.array_equal(game.R2, GAMMA**2 * np.eye(1))
    assert not game.S2.any()


def test_gain_and_value_in_pythoncontrols_own_simulation():
    """``[u; w] = -G x``, ``G = [-K; -L]``, simulated by python-control, costs ``x0'X x0`` and is stable."""
    sys = _plant()
    game = _plant_game()
    sol = certified_dare(game)
    star = sol.report.gare
    assert np.array_equal(sol.G, np.vstack([-star.K, -star.L]))
    B_stacked = sys.B[:, [0, 2, 1]]  # the game's inputs in its order: [u1, u2; d]
    A_cl = sys.A - B_stacked @ sol.G
    assert rel(A_cl, lqgame.closed_loop(game, star.K, star.L)) < 1e-14
    assert rel(A_cl, sys.A - B_stacked @ np.vstack([star.K, star.L])) > 0.1  # the other sign is another loop
    assert max(abs(np.linalg.eigvals(A_cl))) < 1 and sol.spectral_radius < 1
    assert rel(np.sort_complex(np.linalg.eigvals(A_cl)), np.sort_complex(sol.closed_loop_eigenvalues)) < 1e-12
    # python-control simulates the closed loop; its cost ||z||^2 - gamma^2 ||w||^2 is the value x0'X x0
    N = 400
    x0 = np.array([1.0, -0.5, 0.25])
    closed = control.ss(A_cl, np.zeros((3, 1)), np.eye(3), np.zeros((3, 1)), dt=sys.dt)
    xs = control.initial_response(closed, timepts=0.1 * np.arange(N), initial_state=x0).outputs
    uw = -sol.G @ xs
    z = sys.C[:3] @ xs + sys.D[:3][:, [0, 2]] @ uw[:2]
    cost = float(np.sum(z * z) - GAMMA**2 * np.sum(uw[2:] ** 2))
    assert sol.spectral_radius**N < 1e-20
    assert abs(cost - x0 @ sol.X @ x0) < 1e-10 * (x0 @ abs(sol.X) @ abs(x0))


# ------------------------------------------------------------------------------ LQR and dare
@pytest.mark.parametrize("cross", [False, True])
def test_a_maximizer_that_cannot_act_leaves_dlqr(cross):
    rng = np.random.default_rng(5)
    n, m = 3, 2
    A = rng.standard_normal((n, n))  # unstable: LQR has work to do
    Bu = rng.standard_normal((n, m))
    Q, R = np.diag([1.0, 2.0, 0.5]), np.array([[1.0, 0.2], [0.2, 2.0]])
    N = 0.1 * rng.standard_normal((n, m)) if cross else np.zeros((n, m))
    sys = control.ss(A, np.hstack([Bu, np.zeros((n, 1))]), np.eye(n), np.zeros((n, 3)), dt=True)
    game = game_from_statespace(sys, u=[0, 1], w=2, Q=Q, R1=R, R2=[[1.0]], S1=N)
    sol = certified_dare(game)
    K, S, E = control.dlqr(A, Bu, Q, R, N)
    assert rel(sol.G[:m], K) < 1e-12 and not sol.G[m:].any()
    assert rel(sol.X, S) < 1e-12
    assert rel(np.sort_complex(sol.closed_loop_eigenvalues), np.sort_complex(E)) < 1e-12
    assert sol.point == "nash" and sol.residual < 1e-14


def _dare_arguments(game):
    """The game in control.dare's terms: ``B = -[B1 B2]``, ``R = blkdiag(R1, -R2)``, ``S = [S1 S2]``."""
    B = -np.hstack([game.B1, game.B2])
    return game.A, B, game.Q, sla.block_diag(game.R1, -game.R2), np.hstack([game.S1, game.S2])


def _cross_game(seed, kind):
    base = random_game(seed, 4, 2, 1, kind)
    rng = np.random.default_rng(seed)
    return unfolded(base, S1=0.3 * rng.standard_normal((4, 2)), S2=0.2 * rng.standard_normal((4, 1)))


@pytest.mark.parametrize("method", ["slycot", "scipy"])
@pytest.mark.parametrize("kind", ["nash", "a1-only", "a2-only"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_stacked_R_solution_of_control_dare_is_lqgames(seed, kind, method):
    game = _cross_game(seed, kind)
    A, B, Q, R, S = _dare_arguments(game)
    X, E, G = control.dare(A, B, Q, R, S, method=method)
    sol = dare_game(A, B, Q, R, S, m_u=2)
    assert sol.point == {"nash": "nash", "a1-only": "lower-value", "a2-only": "upper-value"}[kind]
    # the DARE's sensitivity grows with cond(R + B'XB) (R indefinite: up to 1e3 here); measured agreement
    # 4e-16 to 7e-13 in X and G, within eps cond(R + B'XB) times 3
    tol = 1e3 * EPS * np.linalg.cond(R + B.T @ sol.X @ B)
    assert rel(X, sol.X) < tol and rel(G, sol.G) < tol
    assert sol.residual < 1e-14 and dare_residual(X, A, B, Q, R, S) < 1e-13
    # python-control's eigenvalues are eigenvalues of lqgame's closed loop (backward error, not sorting)
    A_cl = A - B @ sol.G
    for lam in E:
        assert np.linalg.svd(A_cl - lam * np.eye(4), compute_uv=False)[-1] < 10 * tol * np.linalg.norm(A)


def test_where_slicot_and_lqgame_disagree_the_residual_in_50_digits_decides():
    """An upper-value game with ``R + B'XB`` of condition 3e4: every solver's residual rounds to 1e-15 in
    double precision, while SLICOT's X and lqgame's differ by more; in 50 digits each residual bounds its
    solver's distance from the solution, and lqgame's X lies within its error bound of it."""
    mp = pytest.importorskip("mpmath")
    game = _cross_game(3, "a2-only")
    A, B, Q, R, S = _dare_arguments(game)
    sol = dare_game(A, B, Q, R, S, m_u=2)
    X_slicot = control.dare(A, B, Q, R, S, method="slycot")[0]
    assert dare_residual(X_slicot, A, B, Q, R, S) < 1e-14 and sol.residual < 1e-14  # double cannot tell

    def residual_50_digits(X):
        with mp.workdps(50):
            A_, B_, Q_, R_, S_, X_ = (mp.matrix(M.tolist()) for M in (A, B, Q, R, S, X))
            N = B_.T * X_ * A_ + S_.T
            res = A_.T * X_ * A_ - X_ + Q_ - N.T * mp.inverse(R_ + B_.T * X_ * B_) * N
            return float(mp.mnorm(res, "f")) / float(np.linalg.norm(X))

    X_exact = reference.dare_newton(A, B, Q, R, S, sol.X)
    # a residual computed exactly bounds the error through the closed loop's conditioning (to first order):
    # each solver's distance from the solution is within ||Z|| times its 50-digit residual (twice, for the
    # first order)
    Z = em.value_conditioning(A - B @ sol.G)
    for X in (sol.X, X_slicot):
        assert np.linalg.norm(X - X_exact, 2) <= 2.0 * Z * residual_50_digits(X) * np.linalg.norm(X)
    assert np.linalg.norm(sol.X - X_exact, 2) <= em.gare_error(game, sol.X)


def test_certified_dare_of_a_discounted_game_is_dares_equation_scaled():
    """With a discount b the equation is control.dare's with sqrt(b) A and sqrt(b) B; the same gain."""
    game = unfolded(
        random_game(4, 3, 1, 1), S1=[[0.2], [0.0], [-0.1]], S2=[[0.1], [0.1], [0.0]], discount=0.8
    )
    sol = certified_dare(game)
    A, B, Q, R, S = _dare_arguments(game)
    root = np.sqrt(game.discount)
    X, E, G = control.dare(root * A, root * B, Q, R, S)
    assert rel(sol.X, X) < 1e-12 and rel(sol.G, G) < 1e-12
    assert rel(np.sort_complex(sol.closed_loop_eigenvalues), np.sort_complex(E)) < 1e-10
    assert sol.spectral_radius == pytest.approx(
        max(abs(np.linalg.eigvals(root * (A - B @ sol.G)))), rel=1e-12
    )
    # control.dare's gain formula, G = (R + B'XB)^{-1} (B'XA + S') with the scaled A and B
    assert rel(sol.G, np.linalg.solve(R + root**2 * B.T @ X @ B, root**2 * B.T @ X @ A + S.T)) < 1e-12


def test_certification_refuses_what_is_no_saddle_point():
    game = lqgame.LQGame(**NEITHER)
    with pytest.raises(AssumptionError, match=r"no saddle point: neither \(a1\) nor \(a2\)"):
        certified_dare(game)
    sol = certified_dare(game, require_assumption=False)
    assert sol.point == "none" and not sol.a1 and not sol.a2 and sol.residual < 1e-12
    # no stabilizing solution at all: an unstable mode that no input reaches
    hopeless = lqgame.LQGame(A=[[1.2]], B1=[[0.0]], B2=[[0.0]], Q=[[1.0]], R1=[[1.0]], R2=[[1.0]])
    with pytest.raises(AssumptionError, match="no stabilizing solution"):
        certified_dare(hopeless)


# ------------------------------------------------------------------------------- bad input
def _sys(dt=True, **kw):
    return control.ss(
        [[0.9, 0.1], [0.0, 0.8]], [[1.0, 0.5], [0.0, 1.0]], [[1.0, 0.0]], [[0.0, 0.0]], dt=dt, **kw
    )


@pytest.mark.parametrize(
    "sys_kwargs, needle",
    [
        (
            dict(dt=0),
            r"found dt = 0 \(a continuous-time system\); discretize it first, e.g. with "
            r"control.sample_system",
        ),
        (dict(dt=None), r"found dt = None \(an unspecified timebase\).*control.sample_system"),
    ],
)
def test_a_system_that_is_not_discrete_is_refused_naming_sample_system(sys_kwargs, needle):
    with pytest.raises(InvalidOptionError, match=r"sys: expected a discrete-time system.*" + needle):
        game_from_statespace(_sys(**sys_kwargs), u=0, w=1, Q=np.eye(2), R1=[[1.0]], R2=[[1.0]])


def test_a_transfer_function_is_refused_with_the_conversion():
    tf = control.tf([1.0], [1.0, -0.5], dt=True)
    with pytest.raises(InvalidOptionError, match=r"sys: expected a discrete-time control.StateSpace; found "):
        game_from_statespace(tf, u=0, w=0, Q=[[1.0]], R1=[[1.0]], R2=[[1.0]])
    with pytest.raises(InvalidOptionError, match=r"found ndarray"):
        game_from_statespace(np.eye(2), u=0, w=1, Q=np.eye(2), R1=[[1.0]], R2=[[1.0]])


@pytest.mark.parametrize(
    "u, w, needle",
    [
        ([0, 1], 1, r"u, w: expected each input in one of them; found 'u\[1\]' \(index 1\) in both"),
        (0, [], r"w: expected at least one input; found none"),
        ("u[0]", "e", r"w: expected input names among u\[0\], u\[1\], u\[2\]; found unknown name 'e'"),
        (0, 3, r"w: expected input indices from 0 to 2 \(the system has 3 inputs\); found 3"),
        ([0, 0], [1, 2], r"u: input 'u\[0\]' \(index 0\) is listed twice"),
        (
            0,
            2,
            r"u, w: expected every input of the system in u or in w; found 'u\[1\]' \(index 1\) in neither",
        ),
        (0, [1, True], r"w: expected an index, a name, or a list of indices and names; found \[1, True\]"),
        (0.0, [1, 2], r"u: expected an index, a name"),
        (0, {1, 2}, r"w: expected an index, a name, or a list of indices and names; found \{1, 2\}"),
    ],
)
def test_the_input_split_covers_every_input_exactly_once(u, w, needle):
    sys = control.ss(np.eye(2) * 0.5, np.ones((2, 3)), np.eye(2), np.zeros((2, 3)), dt=True)
    with pytest.raises(InvalidOptionError, match=needle):
        game_from_statespace(sys, u=u, w=w, Q=np.eye(2), R1=np.eye(1), R2=np.eye(2))


def test_the_split_by_name_is_the_split_by_index():
    sys = _plant()
    by_name = game_from_statespace(sys, u=["u1", "u2"], w="d", gamma=GAMMA, outputs=["z1", "z2", "z3"])
    by_index = game_from_statespace(sys, u=[0, 2], w=[1], gamma=GAMMA, outputs=np.arange(3))
    assert by_name == by_index
    swapped = game_from_statespace(sys, u=["u2", "u1"], w="d", gamma=GAMMA, outputs=["z1", "z2", "z3"])
    assert np.array_equal(swapped.B1, by_name.B1[:, ::-1])  # the order given is the game's order


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        (
            dict(outputs=None),
            r"sys: expected the columns of D for w to be zero on the outputs z1, z2, z3, y \(D11 = 0",
        ),
        (
            dict(outputs=["z1", "z3"]),
            r"expected the columns of D for u to have full column rank 2.*singular values",
        ),
        (dict(outputs=["z2"]), r"full column rank 2 .*found D_u of shape \(1, 2\)"),
        (dict(outputs=["z1", "z2", "z3"], Q=np.eye(3)), r"Q: expected no explicit weights with gamma"),
        (
            dict(outputs=["z1", "z2", "z3"], gamma=-1.0),
            r"gamma: expected a positive finite number; found -1.0",
        ),
        (
            dict(outputs=["z9"]),
            r"outputs: expected output names among z1, z2, z3, y; found unknown name 'z9'",
        ),
    ],
)
def test_the_hinf_convention_needs_d11_zero_and_d_u_of_full_rank(kwargs, needle):
    kwargs = {"gamma": GAMMA, **kwargs}
    with pytest.raises(InvalidOptionError, match=needle):
        game_from_statespace(_plant(), u=["u1", "u2"], w="d", **kwargs)


def test_explicit_weights_are_required_without_gamma():
    with pytest.raises(InvalidOptionError, match=r"R1, R2: expected the weights Q, R1, R2 \(or gamma"):
        game_from_statespace(_sys(), u=0, w=1, Q=np.eye(2))
    with pytest.raises(InvalidOptionError, match=r"outputs: expected it only with gamma"):
        game_from_statespace(_sys(), u=0, w=1, Q=np.eye(2), R1=[[1.0]], R2=[[1.0]], outputs=0)
    with pytest.raises(InvalidGameError, match=r"R1: expected shape \(1, 1\)"):
        game_from_statespace(_sys(), u=0, w=1, Q=np.eye(2), R1=np.eye(2), R2=[[1.0]])
    with pytest.raises(InvalidGameError, match=r"discount: expected a number in \(0, 1\]; found 2"):
        game_from_statespace(_sys(), u=0, w=1, Q=np.eye(2), R1=[[1.0]], R2=[[1.0]], discount=2)


@pytest.mark.parametrize(
    "kwargs, error, needle",
    [
        (dict(m_u=2), InvalidOptionError, r"m_u: expected an integer from 1 to 1 \(B has 2 columns"),
        (dict(m_u=0), InvalidOptionError, r"m_u: expected a positive integer; found 0"),
        (
            dict(R=[[1.0, 0.1], [0.1, -4.0]]),
            InvalidGameError,
            r"R: expected the block R\[:1, 1:\] between u and w",
        ),
        (
            dict(R=np.diag([1.0, 4.0])),
            InvalidGameError,
            r"maximizer's R\[1:, 1:\] block negative definite.*largest",
        ),
        (dict(R=np.diag([-1.0, -4.0])), InvalidGameError, r"minimizer's R\[:1, :1\] block positive definite"),
        (
            dict(S=[[0.1]]),
            InvalidGameError,
            r"S: expected shape \(1, 2\) \(the shape of B\); found shape \(1, 1\)",
        ),
        (dict(B=[[1.0]]), InvalidGameError, r"B: expected shape \(1, m\) with m >= 2"),
        (dict(Q=[[np.nan]]), InvalidGameError, r"Q: expected finite entries"),
    ],
)
def test_bad_dare_arguments_are_refused_naming_them(kwargs, error, needle):
    args = dict(A=[[0.9]], B=[[-1.0, -0.5]], Q=[[1.0]], R=np.diag([1.0, -4.0]), m_u=1)
    args.update(kwargs)
    with pytest.raises(error, match=needle):
        game_from_dare(**args)


def test_game_from_dare_is_the_game_whose_arguments_they_are():
    game = _cross_game(0, "nash")
    A, B, Q, R, S = _dare_arguments(game)
    assert game_from_dare(A, B, Q, R, S, m_u=2) == game


# -------------------------------------------------------------- the drop-in dare, dlqr and dlqe
CONTROL_TESTS = ("mateqn_test.py", "statefbk_test.py", "stochsys_test.py")
#: python-control 0.10.2's tests of those modules that reach dare, dlqr or dlqe (through lqgame's), by
#: outcome: 21 pass, the anti-stabilizing case is lqgame's refusal (an expected failure raising lqgame's
#: error), and testDLQR_warning is python-control's own expected failure ("warning not implemented")
CONTROL_0_10_2_REACHED = {"passed": 21, "refused": 1, "python-control's xfail": 1}


@pytest.mark.slow
def test_pythoncontrols_own_tests_pass_with_lqgames_dare_dlqr_dlqe(tmp_path):
    """python-control's test modules for dare, dlqr and dlqe, run with lqgame's functions in their place
    (the plugin tests/unit/control_substitution.py); only the anti-stabilizing case fails, as lqgame's
    expected refusal."""
    import os
    import subprocess
    import sys

    folder = Path(control.__file__).parent / "tests"
    modules = [folder / name for name in CONTROL_TESTS]
    if not all(m.is_file() for m in modules):
        pytest.skip("this python-control installation ships no tests")
    (tmp_path / "pytest.ini").write_text("[pytest]\n")
    report = tmp_path / "report.json"
    env = dict(os.environ, LQGAME_CONTROL_REPORT=str(report), PYTHONPATH=str(ROOT))
    command = [
        sys.executable,
        "-m",
        "pytest",
        "-q",
        "-p",
        "no:cacheprovider",
        "-c",
        str(tmp_path / "pytest.ini"),
    ]
    command += [
        "--rootdir",
        str(folder.parents[1]),
        "-p",
        "tests.unit.control_substitution",
        *map(str, modules),
    ]
    run = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-2000:]
    data = json.loads(report.read_text())
    tests = data["tests"]
    assert all(t["outcome"] in ("passed", "xfailed", "skipped") for t in tests.values())
    reached = {k: t for k, t in tests.items() if t["reached"]}
    refused = {k for k, t in reached.items() if t.get("xfail_reason", "").startswith("lqgame refuses")}
    assert refused == {"control/tests/statefbk_test.py::TestStatefbk::test_dare[False]"}
    counts = {
        "passed": sum(t["outcome"] == "passed" for t in reached.values()),
        "refused": len(refused),
        "python-control's xfail": sum(t["outcome"] == "xfailed" for t in reached.values()) - len(refused),
    }
    assert sum(counts.values()) == len(reached)
    if data["control"] == "0.10.2":
        assert counts == CONTROL_0_10_2_REACHED
    assert {name for t in reached.values() for name in t["reached"]} == {"dare", "dlqr", "dlqe"}


def _dropin_cases():
    """(label, A, B, Q, R, S, E): every kind of weight and a descriptor, seeded."""
    rng = np.random.default_rng(24)
    cases = [
        (f"{kind} {seed}", *_dare_arguments(_cross_game(seed, kind)), None)
        for seed in range(3)
        for kind in ("nash", "a1-only", "a2-only")
    ]
    n, m = 5, 3
    A, B = rng.standard_normal((n, n)), rng.standard_normal((n, m))
    H, W = rng.standard_normal((n, n)), rng.standard_normal((m, m))
    Q, R, S = H @ H.T, W @ W.T + np.eye(m), 0.1 * rng.standard_normal((n, m))
    E = np.eye(n) + 0.2 * rng.standard_normal((n, n))
    V = np.linalg.qr(rng.standard_normal((m, m)))[0]
    Rr = V @ np.diag([2.0, 1.0, -30.0]) @ V.T
    Rr = 0.5 * (Rr + Rr.T)  # exactly symmetric: python-control's test of symmetry is absolute
    cases += [
        ("lqr", A, B, Q, R, S, None),
        ("lqr with E", A, B, Q, R, S, E),
        ("rotated", A, B, Q, Rr, S, None),
        ("rotated with E", A, B, Q, Rr, S, E),
    ]
    return cases


def _dare_error(X, A, B, Q, R, S):
    """A bound on ``||X - X*||_2`` for a computed solution of ``control.dare``'s equation (no ``E``), from
    the error model: at its own gain ``G`` the residual is the closed-loop Stein equation's,
    ``X = A_cl'XA_cl + Q - SG - G'S' + G'RG`` with ``A_cl = A - BG`` (:func:`em.stein_error`)."""
    G = np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A + S.T)
    A_cl = A - B @ G
    M = Q - S @ G - G.T @ S.T + G.T @ R @ G
    M_terms = float(np.linalg.norm(Q)) + 2 * em.term_size(S, G) + em.term_size(G.T, R, G)
    A_terms = np.abs(A) + np.abs(B) @ np.abs(G)
    return em.stein_error(A_cl, 0.5 * (M + M.T), X, A_terms=A_terms, M_terms=M_terms)


@pytest.mark.parametrize("method", ["slycot", "scipy"])
@pytest.mark.parametrize("case", [c for c in _dropin_cases() if c[6] is None], ids=lambda c: c[0])
def test_dare_agrees_with_control_dare_within_both_error_bounds(case, method):
    """Where both answer, ``||X - X_control||_2`` is within the sum of the two answers' bounds of the error
    model (each its residual plus the rounding of its terms, times the closed loop's Stein conditioning)."""
    from lqgame.interop.control import solve_dare

    _, A, B, Q, R, S, _ = case
    sol = solve_dare(A, B, Q, R, S)
    assert sol.spectral_radius < 1 and sol.residual <= lqgame.riccati.RESIDUAL_RTOL and sol.E_condition == 1.0
    assert sol.stability_ratio < 0.5
    X_pc = control.dare(A, B, Q, R, S, method=method)[0]
    assert np.linalg.norm(sol.X - X_pc, 2) <= _dare_error(sol.X, A, B, Q, R, S) + _dare_error(
        X_pc, A, B, Q, R, S
    )


@pytest.mark.parametrize("case", _dropin_cases(), ids=lambda c: c[0])
def test_the_certificates_error_bound_holds_against_a_50_digit_solution(case):
    """Every answer's ``error_bound`` (lqgame's, and that of python-control's backends' answers, which
    lqgame's certificate also measures) bounds its distance from the solution computed in 50 digits
    (``tests/reference.py``; with ``E`` the reduction to ``E = I`` is done in 50 digits too), and it
    resolves the solution (below 1 % of its size)."""
    pytest.importorskip("mpmath")
    from lqgame.interop.control import solve_dare
    from lqgame.interop.control.riccati import certificate

    _, A, B, Q, R, S, E = case
    sol = solve_dare(A, B, Q, R, S, E)
    X_exact = reference.dare_newton(A, B, Q, R, S, sol.X, E=E)
    answers = [sol.X]
    for method in ("slycot", "scipy"):
        try:
            answers.append(control.dare(A, B, Q, R, S, E, method=method)[0])
        except np.linalg.LinAlgError:  # scipy's QZ on the descriptor cases: lqgame and SLICOT answer them
            assert method == "scipy" and E is not None
    for X in answers:
        bound = certificate(X, A, B, Q, R, S, E).error_bound
        assert np.linalg.norm(X - X_exact, 2) <= bound and em.resolvable(bound, np.linalg.norm(X_exact, 2))
    if E is not None:
        assert sol.E_condition == np.linalg.cond(E)


def test_the_weight_R_decides_the_game_dare_solves():
    from lqgame.interop.control import dare, solve_dare

    A, B, Q, R, S = _dare_arguments(_cross_game(0, "nash"))
    # the stacked structure as python-control users write it: the same game, the same bits as dare_game
    sol = solve_dare(A, B, Q, R, S)
    assert sol.inputs == "stacked" and sol.game.point == "nash"
    assert np.array_equal(sol.X, dare_game(A, B, Q, R, S, m_u=2).X)
    # w first: a permutation of the inputs, exact, and G's rows follow the columns of B
    order = [2, 0, 1]
    X_p, _, G_p = dare(A, B[:, order], Q, R[np.ix_(order, order)], S[:, order])
    assert np.array_equal(X_p, sol.X)
    # G = M^{-1} N solved with the rows and columns of M permuted: each within its rounding of the exact
    # gain of X
    gain_rounding = em.gain_error(R, B, sol.X, A, sol.G, 0.0, S=S)
    assert np.linalg.norm(G_p - sol.G[order], 2) <= 2 * gain_rounding
    # positive definite: LQR, the game whose maximizer has a zero input matrix; negative definite: the
    # game whose minimizer has
    lqr = solve_dare(A, B, np.eye(4), np.eye(3))
    assert lqr.inputs == "lqr" and lqr.game.point == "nash" and not lqr.game.G[3:].any()
    S_pc = control.dlqr(A, B, np.eye(4), np.eye(3))[1]
    zero = np.zeros((4, 3))
    bound = _dare_error(lqr.X, A, B, np.eye(4), np.eye(3), zero) + _dare_error(
        S_pc, A, B, np.eye(4), np.eye(3), zero
    )
    assert np.linalg.norm(lqr.X - S_pc, 2) <= bound
    assert solve_dare(0.5 * np.eye(2), np.eye(2), -np.eye(2), -4 * np.eye(2)).inputs == "minimizer-free"
    # singular R: refused, naming R
    with pytest.raises(control.ControlArgument, match=r"R: expected a nonsingular matrix"):
        dare(A, B, Q, np.diag([1.0, 0.0, -1.0]))


def test_the_descriptor_is_reduced_and_certified_on_the_original_equation():
    from lqgame.interop.control import ArgumentError, solve_dare

    _, A, B, Q, R, S, E = _dropin_cases()[-3]  # lqr with E
    sol = solve_dare(A, B, Q, R, S, E)
    # python-control's own check (mateqn_test.test_dare_g), in lqgame's residual: relative to the terms
    G = np.linalg.solve(B.T @ sol.X @ B + R, B.T @ sol.X @ A + S.T)
    res = A.T @ sol.X @ A - E.T @ sol.X @ E - (A.T @ sol.X @ B + S) @ G + Q
    terms = np.linalg.norm(Q) + np.linalg.norm(A.T @ sol.X @ A) + np.linalg.norm(E.T @ sol.X @ E)
    assert np.linalg.norm(res) / terms <= lqgame.riccati.RESIDUAL_RTOL  # lqgame's acceptance
    assert np.linalg.norm(G - sol.G, 2) <= 2 * em.gain_error(R, B, sol.X, A, sol.G, 0.0, S=S)
    # the closed loop's generalized eigenvalues, by QZ as the certificate computes them (E not inverted)
    assert max(abs(sla.eigvals(A - B @ sol.G, E))) == sol.spectral_radius
    with pytest.raises(ArgumentError, match=r"E: expected a nonsingular matrix .*condition number"):
        solve_dare(A, B, Q, R, S, np.diag([1.0, 1.0, 1.0, 1.0, 0.0]))


def test_no_stabilizing_solution_and_the_anti_stabilizing_one_are_refused():
    """``A = diag(0.5, 2)``, ``B = Q = I``, ``R = diag(1, -1)``: the maximizer's scalar equation is
    ``(X + 1)^2 = 0``, a double root whose closed loop has the eigenvalue 1. python-control returns it;
    lqgame refuses it, with every backend's answer (Kantorovich's h of SLICOT's is far above 1/2)."""
    from lqgame.interop.control import NoStabilizingSolutionError, dare, solve_dare

    A, B, Q, R = np.diag([0.5, 2.0]), np.eye(2), np.eye(2), np.diag([1.0, -1.0])
    X_pc, L_pc, _ = control.dare(A, B, Q, R, method="slycot")
    assert X_pc[1, 1] == pytest.approx(-1.0, abs=1e-6) and max(abs(L_pc)) == pytest.approx(1.0, abs=1e-6)
    for method in (None, "scipy", "slycot"):
        with pytest.raises(NoStabilizingSolutionError, match=r"dare: no stabilizing solution") as err:
            solve_dare(A, B, Q, R, method=method)
        assert isinstance(err.value, np.linalg.LinAlgError) and isinstance(err.value, AssumptionError)
    with pytest.raises(NoStabilizingSolutionError, match=r"slycot: its closed loop .*Kantorovich"):
        solve_dare(A, B, Q, R, method="slycot")
    with pytest.raises(control.ControlArgument, match=r"stabilizing: expected True .*found False"):
        dare(np.diag([0.5, 2.0]), B, Q, np.eye(2), stabilizing=False)


def test_between_two_certified_answers_the_smaller_residual_decides():
    from lqgame.interop.control import solve_dare
    from lqgame.interop.control.riccati import certificate

    for case in _dropin_cases()[:6]:
        _, A, B, Q, R, S, E = case
        mine = solve_dare(A, B, Q, R, S, E)
        both = solve_dare(A, B, Q, R, S, E, method="scipy")
        theirs = certificate(sla.solve_discrete_are(A, B, Q, R, s=S), A, B, Q, R, S, E)
        winner = "scipy" if theirs.residual < mine.residual else "lqgame"
        assert both.solver == winner and both.residual == min(mine.residual, theirs.residual)


@pytest.mark.parametrize(
    "call, kind, needle",
    [
        (
            lambda d: d.dare([[1, 0], [0, 1], [1, 1]], np.eye(2), np.eye(2), np.eye(2)),
            "ControlDimension",
            r"A must be a square matrix: expected shape \(3, 3\)",
        ),
        (
            lambda d: d.dare(np.eye(2), np.ones((3, 1)), np.eye(2), [[1.0]]),
            "ControlDimension",
            r"Incompatible dimensions of B matrix: expected shape \(2, 1\) \(A is 2x2\); found \(3, 1\)",
        ),
        (
            lambda d: d.dare(np.eye(2), np.eye(2), [[2, 1], [-1, 2]], np.eye(2)),
            "ControlArgument",
            r"Q must be a symmetric matrix",
        ),
        (
            lambda d: d.dare(np.eye(2), np.eye(2), np.eye(2), np.eye(2), method="qz"),
            "ControlArgument",
            r"method: Unknown method 'qz'; expected None, 'slycot' or 'scipy'",
        ),
        (
            lambda d: d.dare(np.eye(2), np.eye(2), [[np.nan, 0], [0, 1]], np.eye(2)),
            "ControlArgument",
            r"Q: expected finite entries",
        ),
        (
            lambda d: d.dlqr(np.eye(2), np.eye(2)),
            "ControlArgument",
            r"not enough input arguments: expected dlqr",
        ),
        (
            lambda d: d.dlqr(np.eye(2), np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2)), 1),
            "ControlArgument",
            r"dlqr: expected dlqr\(A, B, Q, R\[, N\]\) .*found 1 extra",
        ),
        (
            lambda d: d.dlqr(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]]), [[1.0]], [[1.0]]),
            "ControlArgument",
            r"dsys must be discrete time \(dt != 0\): .*found dt = 0; discretize it first",
        ),
        (
            lambda d: d.dlqr(control.tf([1.0], [1.0, -0.5], True), [[1.0]], [[1.0]]),
            "ControlArgument",
            r"LTI system must be in state space form: .*found TransferFunction",
        ),
        (
            lambda d: d.dlqr(np.eye(2), np.eye(2), np.eye(2), np.eye(2), integrator=1),
            "ControlArgument",
            r"unrecognized keywords: integrator \(dlqr takes method and integral_action\)",
        ),
        (
            lambda d: d.dlqe(np.eye(2), np.eye(2), np.eye(2), np.eye(2), np.eye(2), np.eye(2)),
            "ControlNotImplemented",
            r"NN: cross-covariance not yet implemented",
        ),
        (
            lambda d: d.dlqe(np.eye(2), np.ones((2, 1)), np.eye(2), np.eye(2), np.eye(2)),
            "ControlDimension",
            r"Incompatible dimensions of QN matrix: expected shape \(1, 1\) \(G has 1 column\); "
            r"found \(2, 2\)",
        ),
    ],
)
def test_the_dropins_errors_are_pythoncontrols_types_and_lqgames(call, kind, needle):
    from lqgame.interop import control as dropin

    with pytest.raises(getattr(control, kind), match=needle) as err:
        call(dropin)
    assert isinstance(err.value, lqgame.errors.LQGameError)
    assert isinstance(
        err.value, {"ControlDimension": ValueError, "ControlArgument": TypeError}.get(kind, Exception)
    )


def test_without_python_control_loaded_the_errors_are_lqgames_alone(monkeypatch):
    import sys

    from lqgame.interop.control import ArgumentError, DimensionError, dare

    monkeypatch.delitem(sys.modules, "control.exception")
    with pytest.raises(ArgumentError) as err:
        dare(np.eye(2), np.eye(2), [[2, 1], [-1, 2]], np.eye(2))
    assert type(err.value) is ArgumentError and isinstance(err.value, TypeError)
    with pytest.raises(DimensionError) as err:
        dare(np.eye(2), np.ones((3, 1)), np.eye(2), [[1.0]])
    assert type(err.value) is DimensionError and isinstance(err.value, ValueError)


def test_dlqr_and_dlqe_take_a_statespace_or_its_matrices():
    from lqgame.interop.control import dlqe, dlqr, solve_dare

    sys_ = control.ss([[1.1, 0.2], [0.0, 0.7]], [[1.0], [0.5]], [[1.0, 0.0]], [[0.0]], dt=0.1)
    Q, R = np.eye(2), [[2.0]]
    K, S, E = dlqr(sys_, Q, R)
    K2, S2, E2 = dlqr(sys_.A, sys_.B, Q, R)
    assert np.array_equal(K, K2) and np.array_equal(S, S2) and np.array_equal(E, E2)
    assert np.array_equal(S, solve_dare(sys_.A, sys_.B, Q, R).X)
    L, P, E = dlqe(sys_, [[1.0]], [[0.5]])
    L2, P2, _ = dlqe(sys_.A, sys_.B, sys_.C, [[1.0]], [[0.5]])
    assert np.array_equal(L, L2) and np.array_equal(P, P2)
    # the dual equation: L = A P C'(C P C' + RN)^{-1}, each way within its rounding of the exact gain of P,
    # and E the eigenvalues of A' - C'L', the transpose of A - L C (each computed within its rounding)
    L_formula = sys_.A @ P @ sys_.C.T / ((sys_.C @ P @ sys_.C.T)[0, 0] + 0.5)
    assert np.linalg.norm(L - L_formula, 2) <= 2 * em.gain_error(
        np.array([[0.5]]), sys_.C.T, P, sys_.A.T, L.T, 0.0
    )
    A_L = sys_.A - L @ sys_.C
    assert abs(max(abs(np.linalg.eigvals(A_L))) - max(abs(E))) <= 2 * em.eigenvalue_shift(A_L, 0.0)
    # integral action augments the state as python-control does
    C_int = np.array([[1.0, 0.0]])
    Ki, Si, _ = dlqr(sys_, np.eye(3), R, integral_action=C_int)
    Ki_pc, Si_pc, _ = control.dlqr(sys_, np.eye(3), R, integral_action=C_int)
    A_aug = np.block([[sys_.A, np.zeros((2, 1))], [C_int, np.eye(1)]])
    B_aug = np.vstack([sys_.B, np.zeros((1, 1))])
    mine = solve_dare(A_aug, B_aug, np.eye(3), R)
    zero, R_ = np.zeros((3, 1)), np.array(R)
    bound = _dare_error(Si, A_aug, B_aug, np.eye(3), R_, zero) + _dare_error(
        Si_pc, A_aug, B_aug, np.eye(3), R_, zero
    )
    assert Ki.shape == Ki_pc.shape == (1, 3) and np.array_equal(Si, mine.X)
    assert np.linalg.norm(Si - Si_pc, 2) <= bound
