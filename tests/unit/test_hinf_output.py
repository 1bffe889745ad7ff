"""Discrete-time H-infinity with D11, full information and output feedback (lqgame.hinf), and hinfsyn.

References that do not share lqgame's route: the closed loops' norms by SLICOT's AB13DD
(``control.linfnorm``) beside lqgame's level-set norm; trajectories simulated step by step; the
full-information controller's closed loop built from the completed square; python-control's own
``lft`` for the interconnection of a StateSpace plant and controller; SLICOT's SB10DD (slycot) at
fixed levels, whose every closed loop is certified here independently (its success flag is not a
certificate). The systems are the bundled ones that meet the output-feedback assumptions with
``n <= 24``; ``benchmarks/hinf_output_table.py`` runs all eleven.
"""

from __future__ import annotations

import functools
import io
import json

import numpy as np
import pytest

from lqgame import AssumptionError, InvalidOptionError, NotStabilizingError, systems
from lqgame.cli import main
from lqgame.hinf import (
    OutputDesign,
    Plant,
    as_plant,
    hinf_norm,
    level_test,
    optimal_level,
    output_level_test,
    synthesize,
)
from lqgame.hinf import output as output_module
from lqgame.hinf.optimal import markov_lower_bound
from lqgame.hinf.output import OUTPUT_CONDITIONS, output_closed_loop
from lqgame.hinf.plant import closed_loop
from lqgame.interop.control import hinfsyn
from lqgame.linalg import EPS

from .. import error_model as em

control = pytest.importorskip("control")
slycot = pytest.importorskip("slycot")

#: bundled systems meeting the output-feedback assumptions, small enough for seconds
OUTPUT_SMALL = ("ac3", "ac5", "dis2", "he4", "he5", "je2")
#: bundled systems with D11 != 0 that meet the state-feedback assumptions
D11_SYSTEMS = ("ac3", "he5")


@functools.cache
def bracket(name: str, information: str):
    return optimal_level(systems.load(name), information=information)


def assert_certified_bracket(opt) -> None:
    """The bracket's ends are certain (the test fails at ``gamma_lo`` and holds at ``gamma_hi``), and it
    is either as narrow as asked or ends at a band of unresolved levels inside it: near ``gamma*`` the
    GARE's solution is known only to the error its solve reports, which no margin below it can resolve."""
    assert opt.lo_test is not None and opt.lo_test.verdict == "fails" and opt.hi_test.verdict == "holds"
    if opt.converged:
        assert opt.gamma_hi - opt.gamma_lo <= opt.rtol * opt.gamma_hi + opt.atol
        return
    inside = [u for u in opt.unresolved if opt.gamma_lo < u.gamma < opt.gamma_hi]
    assert inside and "the bracket ends where rounding stops resolving" in opt.reason, opt.reason


def ab13dd(A, B, C, D) -> float:
    return float(control.linfnorm(control.ss(A, B, C, D, 1.0))[0])


def sigma_max_lu(A, B, C, D, thetas) -> np.ndarray:
    n = A.shape[0]
    return np.array(
        [
            np.linalg.svd(C @ np.linalg.solve(np.exp(1j * t) * np.eye(n) - A, B) + D, compute_uv=False)[0]
            for t in thetas
        ]
    )


def certify(A, B, C, D, norm, gamma: float) -> None:
    """Schur, below ``gamma`` by AB13DD, AB13DD and lqgame's norm agree, a dense grid below the bound."""
    assert np.max(np.abs(np.linalg.eigvals(A))) < 1
    slicot = ab13dd(A, B, C, D)
    assert slicot < gamma and norm.upper < gamma
    assert abs(slicot - norm.norm) <= 1e-7 * norm.norm
    grid = np.concatenate([np.linspace(0, np.pi, 801), norm.peak_frequency + np.linspace(-1e-3, 1e-3, 41)])
    assert np.max(sigma_max_lu(A, B, C, D, grid)) <= norm.upper * (1 + 1e-9)


# ------------------------------------------------------------------------------------------- D11 != 0
@pytest.mark.parametrize("name", D11_SYSTEMS)
def test_state_feedback_with_d11_brackets_and_designs(name):
    plant = systems.load(name)
    opt = bracket(name, "state")
    assert opt.converged and level_test(plant, opt.gamma_hi).passes and not opt.lo_test.passes
    assert float(np.linalg.norm(plant.D11, 2)) <= markov_lower_bound(plant) <= opt.gamma_lo
    gamma = 1.1 * opt.gamma_hi
    d = synthesize(plant, gamma, bracket=opt)
    assert d.converged, d.reason
    certify(*closed_loop(plant, d.K), d.norm, gamma)


@pytest.mark.parametrize("name", D11_SYSTEMS)
def test_d11_signs_by_simulation(name):
    """u = -K x, w = L x: X is the sum of ||C1 x + D11 w + D12 u||^2 - gamma^2 ||w||^2 along a trajectory."""
    plant = systems.load(name)
    gamma = 1.5 * bracket(name, "state").gamma_hi
    d = synthesize(plant, gamma)
    x0 = np.random.default_rng(0).standard_normal(plant.n)
    x, total = x0.copy(), 0.0
    for _ in range(40_000):
        u, w = -d.K @ x, d.L @ x
        z = plant.C1 @ x + plant.D11 @ w + plant.D12 @ u
        total += z @ z - gamma**2 * (w @ w)
        x = plant.A @ x + plant.Bw @ w + plant.Bu @ u
        if np.linalg.norm(x) < 1e-13 * np.linalg.norm(x0):
            break
    assert abs(total - x0 @ d.X @ x0) <= 1e-8 * abs(x0 @ d.X @ x0)
    assert np.array_equal(d.K_game, -d.K) and "u = -K x" in repr(d)


def test_a_level_below_the_norm_of_d11_fails_without_a_riccati_equation():
    plant = systems.load("ac3")
    norm_d11 = float(np.linalg.norm(plant.D11, 2))
    t = level_test(plant, 0.9 * norm_d11)
    assert t.failed == "a2" and "gamma <= ||D11||_2" in t.reason and t.X is None
    t = level_test(plant, 0.5 * norm_d11, information="full")
    assert t.failed in ("a1", "gare")


# ------------------------------------------------------------------------------------ full information
def _full_information_loop(plant: Plant, gamma: float, X: np.ndarray):
    """The full-information controller ``u = -R_uu^{-1}(N_u x + R_uw w)`` and its closed loop (w to z)."""
    mw = plant.m_w
    B, D1 = np.hstack([plant.Bw, plant.Bu]), np.hstack([plant.D11, plant.D12])
    R = D1.T @ D1 + B.T @ X @ B
    R[:mw, :mw] -= gamma**2 * np.eye(mw)
    N = B.T @ X @ plant.A + D1.T @ plant.C1
    Fx = -np.linalg.solve(R[mw:, mw:], N[mw:])
    Fw = -np.linalg.solve(R[mw:, mw:], R[mw:, :mw])
    return (
        plant.A + plant.Bu @ Fx,
        plant.Bw + plant.Bu @ Fw,
        plant.C1 + plant.D12 @ Fx,
        plant.D11 + plant.D12 @ Fw,
    )


@pytest.mark.parametrize("name", ("he4", "ac3", "ac5"))
def test_the_full_information_level_is_certified_by_its_controller(name):
    """At 1.1 gamma_hi the full-information controller of X (it sees x and w) reaches the level, by AB13DD;
    the level is below the state-feedback and the output-feedback levels."""
    plant = systems.load(name)
    full = bracket(name, "full")
    assert_certified_bracket(full)
    assert full.lo_test.failed in ("gare", "a1", "psd")
    gamma = 1.1 * full.gamma_hi
    t = level_test(plant, gamma, information="full")
    A, B, C, D = _full_information_loop(plant, gamma, t.X)
    certify(A, B, C, D, hinf_norm(A, B, C, D), gamma)
    assert (
        full.gamma_lo <= bracket(name, "state").gamma_hi and full.gamma_lo <= bracket(name, "output").gamma_hi
    )


# ------------------------------------------------------------------------------------- output feedback
@pytest.mark.parametrize("name", OUTPUT_SMALL)
def test_output_feedback_bracket_and_design(name):
    plant = systems.load(name)
    opt = bracket(name, "output")
    assert_certified_bracket(opt)
    assert opt.information == "output" and output_level_test(plant, opt.gamma_hi).passes
    assert not opt.lo_test.passes and opt.lo_test.failed in OUTPUT_CONDITIONS
    gamma = 1.1 * opt.gamma_hi
    d = synthesize(plant, gamma, information="output", bracket=opt)
    assert isinstance(d, OutputDesign) and d.controller.A.shape == (plant.n, plant.n)
    certify(*output_closed_loop(plant, d.A_K, d.B_K, d.C_K, d.D_K), d.norm, gamma)
    assert d.spectral_radius < 1 and "u = C_K x_K + D_K y" in repr(d)


def test_output_feedback_is_never_below_full_information_and_can_be_below_state_feedback():
    """ac3 and je2 (D21 square and invertible) reach the full-information level; he5 (D11 != 0) is below the
    state-feedback level, because D_K y sees D21 w at once."""
    for name in OUTPUT_SMALL:
        assert bracket(name, "full").gamma_lo <= bracket(name, "output").gamma_hi, name
    for name in ("ac3", "je2", "he5"):
        assert bracket(name, "output").gamma_hi < bracket(name, "state").gamma_lo, name
    for name in ("ac3", "je2"):  # D21 square and invertible: the full-information level
        out, full = bracket(name, "output"), bracket(name, "full")
        assert out.gamma_lo <= full.gamma_hi and full.gamma_lo <= out.gamma_hi, name
        assert out.lo_test.failed.startswith("x-"), name


def _z_residual(plant: Plant, d: OutputDesign) -> tuple[float, float]:
    """The relative residual of the transformed filter's DARE at ``d.Z``, and the size of its terms."""
    t = output_module._full_information_split(plant, d.gamma, d.test.X)
    C, D = np.vstack([t["Cq"], t["Cy"]]), np.vstack([t["Dqr"], t["Dyr"]])
    S = D @ D.T + C @ d.Z @ C.T
    S[: plant.m_u, : plant.m_u] -= np.eye(plant.m_u)
    M = t["At"] @ d.Z @ C.T + t["Br"] @ D.T
    AZA = t["At"] @ d.Z @ t["At"].T
    res = AZA + t["Br"] @ t["Br"].T - M @ np.linalg.solve(S, M.T) - d.Z
    terms = np.linalg.norm(AZA) + np.linalg.norm(t["Br"]) ** 2 + np.linalg.norm(d.Z)
    return float(np.linalg.norm(res) / terms), float(np.linalg.cond(S))


@pytest.mark.parametrize("name", ("he4", "ac5", "dis2"))
def test_z_from_x_and_y_solves_the_filter_riccati_equation(name):
    """Z = (I - YX/gamma^2)^{-1} Y / gamma^2 is the transformed plant's filter solution: its residual is the
    rounding of X and Y (their GARE residuals) amplified by cond(I - YX/gamma^2) and cond(S)."""
    plant = systems.load(name)
    d = synthesize(plant, 1.1 * bracket(name, "output").gamma_hi, information="output")
    res, cond_S = _z_residual(plant, d)
    inputs = max(d.test.x.gare_residual, d.test.y.gare_residual, plant.n * EPS)
    assert res <= 100 * inputs * d.conditioning["I - Y X / gamma^2"] * cond_S


def test_near_gamma_star_a_design_is_certified_or_refused():
    """From 1e-2 to 1e-9 above gamma_hi: every controller returned has a closed loop below the level by
    AB13DD; a level where the formulas cannot be trusted is refused (NotStabilizingError)."""
    plant = systems.load("he4")
    opt = bracket("he4", "output")
    returned = 0
    for k in range(2, 10):
        gamma = opt.gamma_hi * (1 + 10.0**-k)
        try:
            d = synthesize(plant, gamma, information="output", bracket=opt)
        except NotStabilizingError:
            continue
        returned += 1
        assert d.norm.upper < gamma and ab13dd(*output_closed_loop(plant, d.A_K, d.B_K, d.C_K, d.D_K)) < gamma
    assert returned >= 1


def test_a_closed_loop_the_norm_says_misses_the_level_is_never_returned(monkeypatch):
    plant = systems.load("he4")
    real = output_module.hinf_norm

    def above(*args, **kw):
        h = real(*args, **kw)
        return output_module.HinfNorm(1e3, h.peak_frequency, 1e3, 1e3, h.iterations, True, "made to miss")

    monkeypatch.setattr(output_module, "hinf_norm", above)
    with pytest.raises(NotStabilizingError, match=r"not certified below the level.*made to miss"):
        synthesize(plant, 3.0, information="output")


def _random_plant(seed: int, with_d22: bool) -> Plant:
    rng = np.random.default_rng(seed)
    n, mu, py = 3, 1, 2
    A = rng.standard_normal((n, n))
    A *= 1.05 / np.max(np.abs(np.linalg.eigvals(A)))  # unstable, so the controller matters
    C1 = np.vstack([rng.standard_normal((1, n)), np.zeros((1, n))])
    D12 = np.array([[0.0], [1.0]])
    D21 = np.hstack([np.zeros((py, 1)), np.eye(py)])
    D22 = rng.standard_normal((py, mu)) if with_d22 else None
    Bw = np.hstack([rng.standard_normal((n, 1)), np.zeros((n, py))])
    return Plant(A, Bw, rng.standard_normal((n, mu)), C1, D12, None, rng.standard_normal((py, n)), D21, D22)


def test_the_closed_loop_with_d22_is_the_simulated_one_and_the_loop_shift_keeps_the_transfer():
    """With D22 != 0 the loop shift u = (I + D_K D22)^{-1}(C_K x_K + D_K y): a step-by-step simulation of
    plant and controller (the algebraic loop solved each step) gives output_closed_loop's response, and the
    closed loop's transfer is the one of the D22 = 0 plant with the unshifted controller."""
    plant = _random_plant(3, with_d22=True)
    opt = optimal_level(plant, information="output")
    gamma = 1.2 * opt.gamma_hi
    d = synthesize(plant, gamma, information="output", bracket=opt)
    A, B, C, D = output_closed_loop(plant, d.A_K, d.B_K, d.C_K, d.D_K)
    certify(A, B, C, D, d.norm, gamma)
    rng = np.random.default_rng(4)
    x, xk, xc = np.zeros(plant.n), np.zeros(plant.n), np.zeros(2 * plant.n)
    loop = np.eye(plant.m_u) - d.D_K @ plant.D22
    for _ in range(50):
        w = rng.standard_normal(plant.m_w)
        u = np.linalg.solve(loop, d.C_K @ xk + d.D_K @ (plant.C2 @ x + plant.D21 @ w))
        y = plant.C2 @ x + plant.D21 @ w + plant.D22 @ u
        z = plant.C1 @ x + plant.D11 @ w + plant.D12 @ u
        zc = C @ xc + D @ w
        assert np.linalg.norm(z - zc) <= 1e-9 * (1 + np.linalg.norm(z))
        x, xk, xc = plant.A @ x + plant.Bw @ w + plant.Bu @ u, d.A_K @ xk + d.B_K @ y, A @ xc + B @ w
    zero = Plant(plant.A, plant.Bw, plant.Bu, plant.C1, plant.D12, None, plant.C2, plant.D21)
    d0 = synthesize(zero, gamma, information="output")
    A0, B0, C0, D0 = output_closed_loop(zero, d0.A_K, d0.B_K, d0.C_K, d0.D_K)
    thetas = np.linspace(0.0, np.pi, 7)

    def response(A_, B_, C_, D_):
        return np.array(
            [C_ @ np.linalg.solve(np.exp(1j * t) * np.eye(len(A_)) - A_, B_) + D_ for t in thetas]
        )

    got, ref = response(A, B, C, D), response(A0, B0, C0, D0)
    assert np.max(np.abs(got - ref)) <= 1e-9 * np.max(np.abs(ref))


# ---------------------------------------------------------------------------------------------- SB10DD
def _sb10dd(plant: Plant, gamma: float):
    B, C = np.hstack([plant.Bw, plant.Bu]), np.vstack([plant.C1, plant.C2])
    D = np.block([[plant.D11, plant.D12], [plant.D21, plant.D22]])
    out = slycot.sb10dd(plant.n, B.shape[1], C.shape[0], plant.m_u, plant.p_y, gamma, plant.A, B, C, D)
    return out[1:5], out[5]


@pytest.mark.parametrize("name", ("he4", "ac5", "dis2"))
@pytest.mark.parametrize("factor", (1.1, 1.5, 2.0))
def test_sb10dd_at_fixed_levels_is_certified_here_and_agrees(name, factor):
    """SB10DD's controller at the level: its closed loop Schur, below the level by AB13DD and lqgame's norm;
    its X and lqgame's agree within the sum of their forward-error bounds (tests.error_model.gare_error: the
    closed loop's Stein conditioning times each solution's residual in the full-information game); the two
    controllers reach the level."""
    plant = systems.load(name)
    gamma = factor * bracket(name, "output").gamma_hi
    d = synthesize(plant, gamma, information="output")
    K, X_sb = _sb10dd(plant, gamma)
    A, B, C, D = output_closed_loop(plant, *K)
    certify(A, B, C, D, hinf_norm(A, B, C, D), gamma)
    game = plant.full_information_game(gamma)
    bound = em.gare_error(game, d.test.X) + em.gare_error(game, 0.5 * (X_sb + X_sb.T))
    assert em.resolvable(bound, np.linalg.norm(d.test.X, 2))
    assert np.linalg.norm(X_sb - d.test.X, 2) <= bound


def test_sb10dds_success_flag_is_not_a_certificate():
    """Below gamma*, SB10DD can return (INFO = 0) a controller whose closed loop is not even Schur: lqgame's
    test fails at those levels and synthesize refuses them."""
    unstable = []
    for name, factor in (("he4", 0.9), ("ac5", 0.5), ("ac5", 0.9), ("dis2", 0.5), ("ac3", 0.5)):
        plant = systems.load(name)
        gamma = factor * bracket(name, "output").gamma_lo
        assert not output_level_test(plant, gamma).passes
        with pytest.raises(AssumptionError, match="not above the optimal level"):
            synthesize(plant, gamma, information="output")
        try:
            K, _ = _sb10dd(plant, gamma)
        except slycot.exceptions.SlycotError:
            continue
        A = output_closed_loop(plant, *K)[0]
        if np.max(np.abs(np.linalg.eigvals(A))) >= 1:
            unstable.append((name, factor))
    assert unstable, "SB10DD refused every level below gamma*"


# ------------------------------------------------------------------------------ StateSpace and hinfsyn
def _statespace(name: str, dt=0.1):
    s = systems.load(name)
    B, C = np.hstack([s.Bw, s.Bu]), np.vstack([s.C1, s.C2])
    D = np.block([[s.D11, s.D12], [s.D21, s.D22]])
    return control.ss(s.A, B, C, D, dt), s.p_y, s.m_u


def test_a_statespace_plant_round_trips():
    P, nmeas, ncon = _statespace("he4")
    opt = optimal_level(P, nmeas=nmeas, ncon=ncon)  # output feedback by default for a StateSpace
    assert opt.information == "output" and opt.bracket == bracket("he4", "output").bracket
    gamma = 1.1 * opt.gamma_hi
    d = synthesize(P, gamma, nmeas=nmeas, ncon=ncon, bracket=opt)
    K, CL = d.controller, d.closed_loop
    assert isinstance(K, control.StateSpace) and isinstance(CL, control.StateSpace)
    assert K.dt == 0.1 and CL.dt == 0.1 and (K.ninputs, K.noutputs) == (nmeas, ncon)
    lft = P.lft(K, nu=ncon, ny=nmeas)  # python-control's own interconnection, u = K y
    assert abs(ab13dd(lft.A, lft.B, lft.C, lft.D) - d.hinf_norm) <= 1e-7 * d.hinf_norm
    assert hinf_norm(CL).upper == d.norm.upper
    sf = synthesize(P, 1.1 * bracket("he4", "state").gamma_hi, nmeas=nmeas, ncon=ncon, information="state")
    assert sf.controller.nstates == 0 and np.array_equal(sf.controller.D, -sf.K)
    assert isinstance(sf.closed_loop, control.StateSpace) and sf.closed_loop.dt == 0.1


def test_hinfsyn_returns_python_controls_four_values_certified():
    P, nmeas, ncon = _statespace("he4", dt=True)
    K, CL, gam, rcond = hinfsyn(P, nmeas, ncon)
    assert isinstance(K, control.StateSpace) and K.dt is True and CL.dt is True
    gamma_hi = bracket("he4", "output").gamma_hi
    assert np.max(np.abs(CL.poles())) < 1
    assert ab13dd(CL.A, CL.B, CL.C, CL.D) <= gam * (1 + 1e-9) and gam < 1.1 * gamma_hi
    assert rcond.shape == (4,) and np.all((rcond > 0) & (rcond <= 1))
    K2, _, gam2, _ = hinfsyn(P, nmeas, ncon, gamma=2.5)
    assert gam2 < 2.5 and np.allclose(K2.D, synthesize(systems.load("he4"), 2.5, information="output").D_K)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda P: hinfsyn(P, 2, 4), "plant: expected a discrete-time StateSpace .*control.sample_system"),
        (lambda P: optimal_level(P, nmeas=2, ncon=4), "found dt = 0, a continuous-time system"),
        (lambda P: hinf_norm(P), "expected a discrete-time system; found dt = 0"),
    ],
)
def test_a_continuous_statespace_is_refused_pointing_to_discretization(call, match):
    s = systems.load_continuous("he4")
    B, C = np.hstack([s.Bw, s.Bu]), np.vstack([s.C1, s.C2])
    P = control.ss(s.A, B, C, np.zeros((C.shape[0], B.shape[1])), 0)
    with pytest.raises(InvalidOptionError, match=match):
        call(P)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(nmeas=0, ncon=4), "nmeas: expected the number of measurements"),
        (dict(nmeas=2, ncon=7), "ncon: expected the number of control inputs"),
        (dict(nmeas=2), "nmeas, ncon: a StateSpace plant needs both"),
    ],
)
def test_bad_partitions_are_refused(kwargs, match):
    P, _, _ = _statespace("he4")
    with pytest.raises(InvalidOptionError, match=match):
        as_plant(P, **kwargs)
    with pytest.raises(InvalidOptionError, match="nmeas, ncon: options of a StateSpace plant"):
        as_plant(systems.load("he4"), nmeas=1, ncon=1)


# ------------------------------------------------------------------------------------- the command line
def _file(name: str, measured: bool = True) -> str:
    s = systems.load(name)
    keys = ("A", "Bw", "Bu", "C1", "D12", "D11") + (("C2", "D21") if measured else ())
    return json.dumps({k: getattr(s, k).tolist() for k in keys} | {"dt": 0.1})


def _run(argv, text):
    out, err = io.StringIO(), io.StringIO()
    code = main(argv, stdin=io.StringIO(text), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def test_cli_output_feedback_json():
    code, out, err = _run(["hinf", "-", "--json"], _file("he4"))
    assert code == 0, err
    data = json.loads(out)
    opt = bracket("he4", "output")
    assert (data["gamma_lo"], data["gamma_hi"]) == opt.bracket and data["lo_failed"] == opt.lo_test.failed
    assert data["gamma"] == 1.1 * opt.gamma_hi and data["information"] == "output"
    K = {k: np.array(v) for k, v in data["controller"].items()}
    A, B, C, D = output_closed_loop(systems.load("he4"), K["A"], K["B"], K["C"], K["D"])
    assert ab13dd(A, B, C, D) < data["gamma"] and data["hinf_norm"] < data["gamma"]
    assert data["spectral_radius"] == pytest.approx(np.max(np.abs(np.linalg.eigvals(A))), rel=1e-12)
    assert data["convention"] == "x_K+ = A_K x_K + B_K y, u = C_K x_K + D_K y"


def test_cli_output_feedback_names_the_failing_assumption_and_state_feedback_still_runs():
    code, out, err = _run(["hinf", "-", "--json"], _file("he1"))
    assert code == 0 and err == "", err
    because = json.loads(out)["state_feedback_because"]
    assert json.loads(out)["information"] == "state"
    assert "output-feedback standing assumption 'D21 full row rank' fails" in because
    code, out, err = _run(["hinf", "-", "--json", "--state-feedback"], _file("he1"))
    assert code == 0, err
    payload = json.loads(out)
    assert payload["information"] == "state"
    assert payload["convention"] == "u = -K x, w = L x, x+ = A x + Bw w + Bu u"
    code, _, err = _run(["hinf", "-", "--method", "quasi-newton"], _file("he4"))
    assert code == 2 and "--method quasi-newton: the leaders design state feedback" in err


def test_cli_output_feedback_insisted_on_is_refused_with_the_failing_assumption():
    code, out, err = _run(["hinf", "-", "--output-feedback"], _file("he1"))
    assert code == 3 and out == ""
    assert "--output-feedback: the output-feedback standing assumption 'D21 full row rank' fails" in err
    code, out, err = _run(["hinf", "-", "--output-feedback"], _file("ac3", measured=False))
    assert code == 3 and "--output-feedback: the plant has no measurement (C2 and D21)" in err
    code, _, err = _run(["hinf", "-", "--output-feedback", "--state-feedback"], _file("he4"))
    assert code == 2 and "not allowed with argument" in err


def test_cli_json_lists_the_levels_not_resolved_inside_the_bracket():
    """On ac5's output feedback one level's coupling margin lies within its rounding: the JSON gives it
    between the bracket's ends, with its reason, and the ends themselves are resolved."""
    code, out, err = _run(["hinf", "-", "--json"], _file("ac5"))
    assert code == 0, err
    payload = json.loads(out)
    assert payload["lo_failed"] is not None
    for t in payload["unresolved"]:
        assert payload["gamma_lo"] < t["gamma"] < payload["gamma_hi"]
        assert "not resolved at this scale" in t["reason"]


def test_cli_state_feedback_with_d11():
    code, out, err = _run(["hinf", "-", "--json"], _file("ac3", measured=False))
    assert code == 0, err
    data = json.loads(out)
    assert (data["gamma_lo"], data["gamma_hi"]) == bracket("ac3", "state").bracket
