"""H-infinity state-feedback synthesis on the game (lqgame.hinf): the level test, gamma*, the designs.

References that do not share lqgame's Riccati route: the closed-loop norm by the level-set method
(lqgame.hinf.norm) and by SLICOT's AB13DD through ``control.linfnorm`` (never ``control.norm(sys,
'inf')``, which is wrong near the unit circle), a dense frequency grid evaluated by LU solves, and the
issue's test computed with :func:`lqgame.assumption_report`. Systems small enough for seconds run here;
the larger ones are marked slow or left to ``benchmarks/hinf_table.py``.
"""

from __future__ import annotations

import functools
import io
import json
import re

import numpy as np
import pytest

from lqgame import (
    AssumptionError,
    InvalidGameError,
    InvalidOptionError,
    NotStabilizingError,
    assumption_report,
    cost,
    systems,
    value_matrix,
)
from lqgame.cli import main
from lqgame.hinf import (
    Plant,
    as_plant,
    continuation,
    level_test,
    optimal_level,
    standing_assumptions,
    synthesize,
)
from lqgame.hinf import synthesis as synthesis_module
from lqgame.hinf.level import PSD_RTOL
from lqgame.hinf.optimal import ATOL_RATIO, markov_lower_bound
from lqgame.hinf.plant import closed_loop, closed_loop_norm, lqr_gain

control = pytest.importorskip("control")
pytest.importorskip("slycot")


@functools.cache
def _standing(name: str):
    return standing_assumptions(systems.load(name))


#: the benchmark systems, split by the standing assumptions as computed (docs/systems.md)
MEETING = tuple(n for n in systems.names() if _standing(n).holds)
FAILING = tuple(n for n in systems.names() if not _standing(n).holds)
SMALL = tuple(n for n in MEETING if systems.load(n).n <= 20)
MEDIUM = tuple(n for n in MEETING if 20 < systems.load(n).n <= 60)

_OPTIMAL: dict[str, object] = {}


def optimal(name: str):
    """``optimal_level`` of a benchmark system, computed once per test session."""
    if name not in _OPTIMAL:
        _OPTIMAL[name] = optimal_level(systems.load(name))
    return _OPTIMAL[name]


def issue_test(plant: Plant, gamma: float, tol: float = PSD_RTOL) -> bool:
    """The issue's test, with the Assumption 1 report: (a2), X >= -tol ||X||, both loops Schur."""
    rep = assumption_report(plant.game(gamma))
    if not rep.has_stabilizing_solution:
        return False
    X, K, L = rep.gare.X, -rep.gare.K, rep.gare.L
    A_K = plant.A - plant.Bu @ K
    return bool(
        rep.a2
        and np.linalg.eigvalsh(X)[0] >= -tol * np.linalg.norm(X, 2)
        and np.max(np.abs(np.linalg.eigvals(A_K))) < 1
        and np.max(np.abs(np.linalg.eigvals(A_K + plant.Bw @ L))) < 1
    )


def sigma_max_lu(A, B, C, thetas, D=0.0) -> np.ndarray:
    """``sigma_max(C (e^{i theta} I - A)^{-1} B + D)`` by one dense LU solve per frequency."""
    n = A.shape[0]
    return np.array(
        [
            np.linalg.svd(C @ np.linalg.solve(np.exp(1j * t) * np.eye(n) - A, B) + D, compute_uv=False)[0]
            for t in thetas
        ]
    )


def check_norm_independently(plant: Plant, K: np.ndarray, norm, gamma: float) -> None:
    """The closed loop's norm: below ``gamma`` by AB13DD, a dense grid below it, sigma_max(peak) equal."""
    A, B, C, D = closed_loop(plant, K)
    slicot, _ = control.linfnorm(control.ss(A, B, C, D, 1.0))
    assert slicot < gamma
    assert abs(slicot - norm.norm) <= 1e-7 * norm.norm
    grid = np.concatenate([np.linspace(0, np.pi, 1001), norm.peak_frequency + np.linspace(-1e-3, 1e-3, 101)])
    assert np.max(sigma_max_lu(A, B, C, grid, D)) <= norm.upper * (1 + 1e-9)
    peak = sigma_max_lu(A, B, C, [norm.peak_frequency], D)[0]
    assert abs(peak - norm.norm) <= 1e-9 * norm.norm


# ------------------------------------------------------------------------------------ conventions
def test_signs_of_the_game_against_the_definitions():
    """x+ = A x + Bw w + Bu u, u = -K x, w = L x: X is the sum of ||z||^2 - gamma^2 ||w||^2; L maximizes,
    K minimizes."""
    plant = as_plant(systems.load("he1"))
    gamma = 1.5 * optimal("he1").gamma_hi
    d = synthesize(plant, gamma)
    x0 = np.random.default_rng(0).standard_normal(plant.n)
    x, total = x0.copy(), 0.0
    for _ in range(20_000):
        u, w = -d.K @ x, d.L @ x
        z = plant.C1 @ x + plant.D12 @ u
        total += z @ z - gamma**2 * (w @ w)
        x = plant.A @ x + plant.Bw @ w + plant.Bu @ u
    assert np.linalg.norm(x) < 1e-8 * np.linalg.norm(x0)
    assert abs(total - x0 @ d.X @ x0) <= 1e-9 * abs(x0 @ d.X @ x0)
    game, K_game = plant.game(gamma), -d.K  # lqgame's u1 = K_game x is u
    assert np.allclose(value_matrix(game, K_game, d.L), d.X, rtol=1e-10, atol=1e-12 * np.linalg.norm(d.X))
    rng = np.random.default_rng(1)
    f = cost(game, K_game, d.L)
    for _ in range(5):
        dK, dL = 1e-3 * rng.standard_normal(K_game.shape), 1e-3 * rng.standard_normal(d.L.shape)
        assert cost(game, K_game + dK, d.L) > f > cost(game, K_game, d.L + dL)


def test_the_lqr_gain_is_the_central_controller_at_a_large_level():
    plant = as_plant(systems.load("toy"))
    K_lqr = lqr_gain(plant)
    far = synthesize(plant, 1e6)
    assert np.linalg.norm(far.K - K_lqr) <= 1e-8 * np.linalg.norm(K_lqr)


def test_a_benchmark_system_is_read_as_a_plant_and_a_continuous_one_refused():
    p = as_plant(systems.load("toy"))
    assert p is systems.load("toy")  # one plant type: the bundled systems are Plants
    assert (p.n, p.m_w, p.m_u, p.dt, p.name) == (2, 2, 1, 0.1, "toy")
    with pytest.raises(
        InvalidOptionError, match=r"toy: expected a discrete-time system; found dt = 0, a continuous"
    ):
        as_plant(systems.load_continuous("toy"))
    with pytest.raises(InvalidOptionError, match=r"dt = 0, a continuous-time system: sample it first"):
        optimal_level(systems.load_continuous("toy"))


# ---------------------------------------------------------------------------------------- the test
@pytest.mark.parametrize("name", ("toy", "he1", "ac4", "dis2", "cm1", "ac10", "dis1", "bdt1", "he3"))
def test_the_level_test_is_the_issues(name):
    """Away from a 1e-4 neighbourhood of gamma*, the test agrees with the one built on the report."""
    plant = as_plant(systems.load(name))
    g = optimal(name).gamma_hi
    for f in (0.3, 0.7, 0.95, 0.999, 1.001, 1.05, 1.5, 4.0):
        assert level_test(plant, f * g).passes == issue_test(plant, f * g) == (f > 1), f


def test_the_test_decides_a2_on_E1_and_E2_where_the_report_margin_of_OK_is_too_small():
    """cdp: just above gamma_hi the report's relative margin of O^K is below 1e-10, (a2) holds and the
    controller's norm is certified below the level, by lqgame and by AB13DD."""
    plant = as_plant(systems.load("cdp"))
    opt = optimal("cdp")
    gamma = opt.gamma_hi * (1 + 2e-6)
    rep = assumption_report(plant.game(gamma))
    t = level_test(plant, gamma)
    assert not rep.a2 and 0 < rep.a2_margin < 1e-10
    assert t.passes and t.OK_min > 0 and t.E1_margin > 1e-10 and t.E2_margin > 1e-10
    d = synthesize(plant, gamma, bracket=opt)
    assert d.converged and d.norm.upper < gamma
    check_norm_independently(plant, d.K, d.norm, gamma)


@pytest.mark.parametrize("name", ("he1", "he4", "ac4", "dis2", "he2", "he3", "ac5"))
def test_a_saddle_point_below_gamma_star_is_not_a_pass(name):
    """Bisecting on 'the report says Nash' is wrong: below gamma_lo there are Nash levels whose X is
    indefinite or whose controller alone does not stabilize the plant."""
    plant = as_plant(systems.load(name))
    lo = optimal(name).gamma_lo
    found = []
    for f in np.geomspace(0.999, 0.05, 60):
        if assumption_report(plant.game(f * lo)).point == "nash":
            t = level_test(plant, f * lo)
            assert not t.passes and t.failed in ("psd", "controller", "a2")
            found.append(t.failed)
    assert any(k in ("psd", "controller") for k in found), found


@pytest.mark.parametrize("name", ("ac10", "cm1", "toy", "dis1"))
def test_an_admissible_L_leader_below_gamma_star_is_not_a_pass(name):
    """Bisecting on 'the L-leader is admissible' ((a1) at the GARE solution) stops too low."""
    plant = as_plant(systems.load(name))
    opt = optimal(name)
    rep = assumption_report(plant.game(opt.gamma_lo))
    assert "L" in rep.leaders and not opt.lo_test.passes


# ------------------------------------------------------------------------------------------ gamma*
def _check_bracket(name: str) -> None:
    plant = as_plant(systems.load(name))
    opt = optimal(name)
    assert opt.converged, opt.reason
    assert opt.gamma_hi - opt.gamma_lo <= opt.rtol * opt.gamma_hi + opt.atol
    assert level_test(plant, opt.gamma_hi).passes
    assert opt.gamma_lo == 0 or not level_test(plant, opt.gamma_lo).passes
    assert opt.lo_reason and opt.lower_bound <= opt.gamma_hi <= opt.lqr_norm * (1 + 1e-3)
    gamma = 1.1 * opt.gamma_hi
    d = synthesize(plant, gamma, bracket=opt)
    assert d.converged, d.reason
    assert d.spectral_radius < 1 and d.norm.upper < gamma
    check_norm_independently(plant, d.K, d.norm, gamma)


@pytest.mark.parametrize("name", SMALL)
def test_the_bracket_and_the_design_at_1_1_gamma_star_small_systems(name):
    _check_bracket(name)


@pytest.mark.slow
@pytest.mark.parametrize("name", MEDIUM)
def test_the_bracket_and_the_design_at_1_1_gamma_star_medium_systems(name):
    _check_bracket(name)


def test_the_split_by_standing_assumptions_covers_every_system():
    assert len(MEETING) == 30 and set(MEETING) | set(FAILING) == set(systems.names())


@pytest.mark.parametrize("name", FAILING)
def test_a_system_outside_the_standing_assumptions_gets_its_assumption_error(name):
    first = _standing(name).failures[0][0]
    s = systems.load(name)
    for call in (lambda: optimal_level(s), lambda: synthesize(s, 10.0), lambda: continuation(s, 10.0)):
        with pytest.raises(
            AssumptionError, match=f"standing assumption '{first.replace('(', '.').replace(')', '.')}'"
        ):
            call()


def test_the_secant_steps_save_tests_where_E2_decides():
    """toy and cdp fail below gamma* by gamma^2 I - Bw'XBw: far fewer tests than the 20+ of bisection."""
    assert optimal("toy").bracket_tests <= 15 and optimal("cdp").bracket_tests <= 5
    assert optimal("toy").lo_test.failed == "a2"


def test_lah_small_gamma_star_and_the_default_atol():
    opt = optimal("lah")
    assert opt.converged and opt.gamma_hi < 1e-4
    assert opt.atol == pytest.approx(ATOL_RATIO * 1.001 * opt.lqr_norm)
    assert opt.gamma_hi - opt.gamma_lo <= 1e-6 * opt.gamma_hi + opt.atol


def test_a_plant_without_disturbance_has_gamma_star_zero():
    plant = Plant(A=[[0.5]], Bw=[[0.0]], Bu=[[1.0]], C1=[[1.0], [0.0]], D12=[[0.0], [1.0]])
    opt = optimal_level(plant)
    assert opt.gamma_lo == 0 and opt.lo_test is None and "not a level" in opt.lo_reason
    assert opt.converged and opt.gamma_hi <= opt.atol


def test_the_markov_lower_bound_is_below_gamma_star():
    for name in SMALL:
        assert markov_lower_bound(as_plant(systems.load(name))) <= optimal(name).gamma_lo * (1 + 1e-12)


def test_optimal_level_repeats_bit_for_bit():
    a, b = optimal_level(systems.load("he2")), optimal_level(systems.load("he2"))
    assert a.bracket == b.bracket and a.levels_tested == b.levels_tested


def test_the_budget_of_tests_is_reported():
    opt = optimal_level(systems.load("bdt1"), max_iter=4)
    assert not opt.converged and "max_iter=4" in opt.reason and opt.bracket_tests == 4


# --------------------------------------------------------------------------------------- synthesis
@pytest.mark.parametrize("name", ("toy", "he1", "ac4", "dis2", "cm1", "ac10", "dis1", "he2"))
def test_quasi_newton_reaches_the_exact_design(name):
    plant = as_plant(systems.load(name))
    gamma = 1.1 * optimal(name).gamma_hi
    d = synthesize(plant, gamma, method="quasi-newton")
    assert d.converged, d.reason
    assert d.K_error <= 1e-8 and d.X_error <= 1e-8
    assert d.norm.upper < gamma and d.sweep.converged
    assert d.sweep.levels[-1].gamma == gamma


@pytest.mark.parametrize("name", ("he2", "dis1"))
def test_natural_gradient_reaches_the_exact_design(name):
    gamma = 1.1 * optimal(name).gamma_hi
    d = synthesize(systems.load(name), gamma, method="natural-gradient")
    assert d.converged and d.K_error <= 1e-8 and d.X_error <= 1e-8


def test_a_level_at_or_below_gamma_lo_is_an_assumption_error_with_the_bracket():
    opt = optimal("toy")
    with pytest.raises(AssumptionError, match=r"gamma\* is in \[1\.51906") as info:
        synthesize(systems.load("toy"), 0.9 * opt.gamma_lo)
    lo, hi = info.value.bracket
    assert lo <= opt.gamma_hi and hi >= opt.gamma_lo
    with pytest.raises(AssumptionError, match="not above gamma_lo") as info:
        synthesize(systems.load("toy"), opt.gamma_lo, bracket=opt)
    assert info.value.bracket == opt.bracket
    with pytest.raises(AssumptionError, match="not above the optimal level"):
        synthesize(systems.load("toy"), 0.5 * opt.gamma_lo, method="quasi-newton")


# ------------------------------------------------------------------------------------ continuation
def test_continuation_warm_starts_each_level_from_the_previous_controller():
    gamma = 1.1 * optimal("he2").gamma_hi
    seen = []
    sweep = continuation(systems.load("he2"), gamma, callback=lambda k, g, it: seen.append((k, g, it.index)))
    assert sweep.converged and sweep.design.gamma == gamma
    gammas = [d.gamma for d in sweep.levels]
    assert all(a > b for a, b in zip(gammas, gammas[1:]))
    for prev, d in zip(sweep.levels, sweep.levels[1:]):
        assert np.array_equal(d.result.history[0].K, -prev.K)  # lqgame's K_game = -K
        assert prev.norm.upper < d.gamma  # an admissible start
    assert {(k, g) for k, g, _ in seen} == {(k, d.gamma) for k, d in enumerate(sweep.levels)}
    assert len(seen) == sum(len(d.result.history) for d in sweep.levels)


def test_continuation_stops_when_a_level_fails_the_test(monkeypatch):
    """A level whose test fails (here made to fail below 2.0 on toy) stops the sweep with the bracket."""
    real = synthesis_module.level_test

    def failing(plant, gamma, *, tol):
        t = real(plant, gamma, tol=tol)
        return (
            t
            if gamma >= 2.0 or gamma == target
            else synthesis_module.dataclasses.replace(t, passes=False, reason="made to fail")
        )

    target = 1.1 * optimal("toy").gamma_hi
    monkeypatch.setattr(synthesis_module, "level_test", failing)
    sweep = continuation(systems.load("toy"), target)
    assert not sweep.converged and "made to fail" in sweep.reason
    assert sweep.bracket == (sweep.failed_level, sweep.levels[-1].gamma) and sweep.failed_level < 2.0


def test_a_leader_that_runs_out_of_iterations_is_not_a_success():
    gamma = 1.1 * optimal("ac10").gamma_hi
    d = synthesize(systems.load("ac10"), gamma, method="natural-gradient", max_iter=3)
    assert not d.converged and "did not converge" in d.reason and d.result.iterations == 3


def test_a_start_controller_must_stabilize_and_gamma_start_be_admissible():
    s = systems.load("toy")
    with pytest.raises(InvalidOptionError, match="init: the start controller does not stabilize"):
        continuation(s, 2.0, init=np.zeros((1, 2)))
    n0 = closed_loop_norm(as_plant(s), lqr_gain(as_plant(s))).upper
    with pytest.raises(InvalidOptionError, match="gamma_start"):
        continuation(s, 1.8, gamma_start=0.9 * n0)


# --------------------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(Bw=[[1.0, 0.0]]), InvalidGameError, r"Bw: expected shape \(2, m\)"),
        (dict(C1=[[1.0]]), InvalidGameError, r"C1: expected shape \(p, 2\)"),
        (dict(D12=[[1.0]]), InvalidGameError, r"D12: expected shape \(2, 1\)"),
        (dict(A=[[np.nan, 0.0], [0.0, 0.5]]), InvalidGameError, "A: expected finite entries"),
        (dict(dt=-1.0), InvalidOptionError, "dt: expected a sampling period"),
        (dict(dt="0.1"), InvalidOptionError, "dt: expected a sampling period"),
        (dict(name=5), InvalidOptionError, "name: expected a string; found int 5"),
        (dict(C2=[[1.0, 0.0]]), InvalidGameError, "D21: expected with C2"),
        (dict(C2=[[1.0, 0.0]], D21=[[1.0]]), InvalidGameError, r"D21: expected shape \(1, 2\)"),
    ],
)
def test_bad_plants_are_refused_naming_the_argument(kwargs, error, match):
    data = dict(
        A=np.diag([0.5, 0.9]),
        Bw=np.eye(2),
        Bu=[[1.0], [1.0]],
        C1=[[1.0, 0.0], [0.0, 0.0]],
        D12=[[0.0], [1.0]],
    )
    with pytest.raises(error, match=match):
        Plant(**{**data, **kwargs})


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda s: synthesize(s, 0.0), "gamma: expected a level gamma > 0"),
        (lambda s: synthesize(s, -1.0), "gamma: expected a level gamma > 0"),
        (lambda s: synthesize(s, float("nan")), "gamma: expected a level gamma > 0"),
        (lambda s: optimal_level(s, rtol=0.0), "rtol: expected a number in"),
        (lambda s: optimal_level(s, rtol=1.0), "rtol: expected a number in"),
        (lambda s: optimal_level(s, atol=-1.0), "atol"),
        (lambda s: synthesize(s, 2.0, method="newton"), "method: expected one of"),
        (lambda s: synthesize(s, 2.0, max_iter=5), "max_iter: options of the leaders"),
        (
            lambda s: synthesize(s, 2.0, method="quasi-newton", init=np.zeros((2, 2))),
            r"init: expected a gain K \(u = -K x\) of shape \(1, 2\); found shape \(2, 2\)",
        ),
        (lambda s: level_test(as_plant(s), 2.0, tol=2.0), "tol: expected a number in"),
        (lambda s: optimal_level(object()), "plant: expected a lqgame.hinf.Plant"),
        (lambda s: continuation(s, 2.0, approach=1.0), "approach: expected a number in"),
    ],
)
def test_bad_options_are_refused_naming_the_argument(call, match):
    with pytest.raises(InvalidOptionError, match=match):
        call(systems.load("toy"))


# -------------------------------------------------------------------------------------- the command
def _system_json(name: str, **extra) -> str:
    s = systems.load(name)
    data = {k: getattr(s, k).tolist() for k in ("A", "Bw", "Bu", "C1", "D12")}
    return json.dumps({**data, **extra})


def _tiny(**extra) -> str:
    """A one-state plant file with ``extra`` keys replaced or added."""
    data = {"A": [[0.5]], "Bw": [[1.0]], "Bu": [[1.0]], "C1": [[1.0], [0.0]], "D12": [[0.0], [1.0]]}
    return json.dumps({**data, **extra})


def _run(argv, stdin_text):
    out, err = io.StringIO(), io.StringIO()
    code = main(argv, stdin=io.StringIO(stdin_text), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def test_cli_hinf_json_output():
    code, out, err = _run(["hinf", "-", "--json"], _system_json("toy"))
    assert code == 0, err
    data = json.loads(out)
    opt = optimal("toy")
    assert data["gamma_lo"] == opt.gamma_lo and data["gamma_hi"] == opt.gamma_hi
    assert data["gamma"] == 1.1 * opt.gamma_hi and data["hinf_norm"] < data["gamma"]
    d = synthesize(systems.load("toy"), data["gamma"])
    for key in ("K", "L", "X"):
        assert np.array_equal(np.array(data[key]), getattr(d, key))


def test_cli_hinf_with_a_level_and_a_leader(tmp_path):
    path = tmp_path / "toy.json"
    path.write_text(_system_json("toy"))
    code, out, err = _run(["hinf", str(path), "--gamma", "2", "--method", "quasi-newton"], "")
    assert code == 0, err
    assert "gamma = 2" in out and "quasi-newton" in out


@pytest.mark.parametrize(
    "text, argv, code, match",
    [
        ('{"A": [[0.5]]}', [], 2, "missing required key"),
        (None, ["--gamma", "1.0"], 3, r"gamma\* is in"),
        (_system_json("ac1"), [], 3, "standing assumption 'D12 full column rank'"),
        (None, ["--gamma", "-1"], 2, "--gamma"),
        (None, ["--gamma", "2", "--rtol", "1e-3"], 2, "not allowed with"),
        (None, ["--rtol", "2"], 2, "--rtol"),
        (
            _tiny(dt=0),
            [],
            2,
            r"<stdin>: plant: expected a discrete-time system; found dt = 0, a continuous",
        ),
        (
            _tiny(B1=1),
            [],
            2,
            "unknown key",
        ),
        (
            _tiny(Bu=[[1.0, 2.0]]),
            [],
            2,
            "D12: expected shape",
        ),
    ],
)
def test_cli_hinf_errors_are_one_line_with_the_exit_code(text, argv, code, match):
    text = _system_json("toy") if text is None else text
    got, out, err = _run(["hinf", "-", *argv, "--json"], text)
    assert got == code
    assert len(err.strip().splitlines()) == 1
    assert re.search(match, err), err
    assert json.loads(out)["error"]["kind"] in ("invalid-input", "assumption")


def test_a_failing_test_above_the_lqr_norm_is_a_failure_of_the_gare_route(monkeypatch):
    """The LQR controller's certified norm proves that a controller exists above it: a test failing there
    is an error, not a bracket."""
    import lqgame.hinf.optimal as optimal_module

    real = optimal_module.level_test
    monkeypatch.setattr(
        optimal_module,
        "level_test",
        lambda plant, gamma, **kw: synthesis_module.dataclasses.replace(
            real(plant, gamma, **kw), passes=False, failed="gare", reason="made to fail"
        ),
    )
    with pytest.raises(NotStabilizingError, match=r"the GARE route failed \(made to fail\)"):
        optimal_level(systems.load("toy"))
