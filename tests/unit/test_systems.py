"""The benchmark systems (lqgame.systems) and the H-infinity standing assumptions (lqgame.hinf.standing).

Every system loads with consistent shapes; the zero-order hold is checked against scipy's
``cont2discrete`` (controlgym's own call) and, on ``toy``, against the closed form; the
classification by the standing assumptions, of state feedback and of output feedback, is checked
against independent computations (numpy's matrix_rank, lqgame.linalg.is_stabilizable, a
left-eigenvector PBH test on the continuous-time data, SLICOT's AB08ND zeros, and the structure that
explains each failure).
"""

from __future__ import annotations

import doctest
import hashlib
import importlib.util
import io
import json
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from scipy.signal import cont2discrete

from lqgame import AssumptionError, InvalidGameError, InvalidOptionError, systems
from lqgame.hinf import Plant, standing
from lqgame.hinf.standing import (
    D12_RANK,
    D21_RANK,
    DETECTABLE,
    NO_CIRCLE_ZERO,
    NO_CIRCLE_ZERO_FILTER,
    STABILIZABLE,
    require_standing_assumptions,
    standing_assumptions,
)
from lqgame.linalg import is_stabilizable

NAMES = systems.names()
REPO = Path(__file__).resolve().parents[2]

#: what the classification must find. D12 and rea are the issue's list (checked below by
#: independent computations); the unit-circle zero of ac2 is this module's finding (z = 1: the
#: integrator x1 is not seen by z, see test_ac2_has_its_zero_at_one_by_structure). D11 != 0 (ac3,
#: he5, he6, je2) is no longer an assumption: the games absorb it (lqgame.hinf.plant).
EXPECTED_FAILURES = {
    "ac1": {D12_RANK},
    "ac6": {D12_RANK},
    "ac8": {D12_RANK},
    "pas": {D12_RANK},
    "umv": {D12_RANK},
    "rea": {STABILIZABLE},
    "ac2": {NO_CIRCLE_ZERO},
}


#: the systems that meet the output-feedback assumptions as well (D21 of full row rank, (C2, A)
#: detectable, no unit-circle zero of (A, Bw, C2, D21)); checked below by independent computations
OUTPUT_FEEDBACK = ("ac3", "ac5", "ac9", "cbm", "cdp", "dis2", "he4", "he5", "he6", "je2", "lah")


def _std(A, Bw, Bu, C1, D12, D11=None, **kw):
    return standing_assumptions(Plant(A, Bw, Bu, C1, D12, D11), **kw)


@pytest.fixture(scope="module")
def reports():
    return {name: standing_assumptions(systems.load(name)) for name in NAMES}


@pytest.fixture(scope="module")
def output_reports():
    return {name: standing_assumptions(systems.load(name), information="output") for name in NAMES}


# ------------------------------------------------------------------------------------- loading
def test_names_are_controlgyms_37_in_its_order():
    assert len(NAMES) == 37 and len(set(NAMES)) == 37
    assert NAMES[:3] == ("toy", "ac1", "ac2") and NAMES[-1] == "umv"
    assert {"cm5", "cbm", "iss", "rea"} <= set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_every_system_loads_with_consistent_shapes(name):
    entry = json.loads((resources.files("lqgame.systems") / "data" / "manifest.json").read_text())["systems"][
        name
    ]
    for s, dt in ((systems.load(name), 0.1), (systems.load_continuous(name), 0.0)):
        n, m_w, m_u, p, p_y = s.n, s.m_w, s.m_u, s.p, s.p_y
        assert (n, m_w, m_u, p, p_y) == (entry["n"], entry["m_w"], entry["m_u"], entry["p"], entry["p_y"])
        shapes = {"A": (n, n), "Bw": (n, m_w), "Bu": (n, m_u), "C1": (p, n), "D11": (p, m_w), "D12": (p, m_u),
                  "C2": (p_y, n), "D21": (p_y, m_w), "D22": (p_y, m_u)}  # fmt: skip
        for key, shape in shapes.items():
            M = getattr(s, key)
            assert M.shape == shape and M.dtype == np.float64 and np.all(np.isfinite(M))
            assert not M.flags.writeable
        assert s.dt == dt and s.name == name and not s.D22.any()
        assert f"COMPleib {entry['compleib']}" in s.source and entry["source_file"] in s.source
    assert systems.load(name) is systems.load(name, dt=0.1)  # cached, shared read-only


def test_stored_arrays_are_those_the_manifest_hashes():
    manifest = json.loads((resources.files("lqgame.systems") / "data" / "manifest.json").read_text())
    for name in NAMES:
        s = systems.load_continuous(name)
        for key, digest in manifest["systems"][name]["array_sha256"].items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.asarray(getattr(s, key)), allow_pickle=False)
            assert hashlib.sha256(buf.getvalue()).hexdigest() == digest, (name, key)


@pytest.mark.parametrize("name", NAMES)
def test_zero_order_hold_is_controlgyms_cont2discrete(name):
    """controlgym: cont2discrete((A, [B1, B2], C1, [D11, D12]), 0.1, method="zoh"), split back."""
    c, d = systems.load_continuous(name), systems.load(name)
    Ad, Bd, Cd, Dd, _ = cont2discrete(
        (c.A, np.hstack([c.Bw, c.Bu]), c.C1, np.hstack([c.D11, c.D12])), 0.1, method="zoh"
    )
    for mine, ref in ((d.A, Ad), (d.Bw, Bd[:, : c.m_w]), (d.Bu, Bd[:, c.m_w :])):
        assert np.linalg.norm(mine - ref) <= 1e-13 * max(np.linalg.norm(ref), 1e-300)
    assert (
        np.array_equal(d.C1, Cd)
        and np.array_equal(d.D11, Dd[:, : c.m_w])
        and np.array_equal(d.D12, Dd[:, c.m_w :])
    )
    assert np.array_equal(d.C2, c.C2) and np.array_equal(d.D21, c.D21)  # the measurement is not held


@pytest.mark.parametrize("dt", [0.1, 0.37])
def test_zero_order_hold_of_toy_is_the_closed_form(dt):
    """toy is the harmonic oscillator A = [[0, 1], [-1, 0]]: e^(As) is a rotation, integrated by hand."""
    s = systems.load("toy", dt=dt)
    c, sn = np.cos(dt), np.sin(dt)
    integral = np.array([[sn, 1.0 - c], [c - 1.0, sn]])  # int_0^dt e^(As) ds
    assert np.allclose(s.A, [[c, sn], [-sn, c]], rtol=0, atol=1e-15)
    assert np.allclose(s.Bw, integral, rtol=0, atol=1e-15)  # Bw = I
    assert np.allclose(s.Bu, integral @ [[0.0], [1.0]], rtol=0, atol=1e-15)


def test_unknown_name_lists_the_names():
    with pytest.raises(InvalidOptionError, match=r"no system 'ac99'.*toy, ac1, ac2") as info:
        systems.load("ac99")
    assert "umv" in str(info.value)
    with pytest.raises(InvalidOptionError, match="no system"):
        systems.load_continuous(3)


@pytest.mark.parametrize("dt", [0.0, -0.1, float("nan"), float("inf"), True, "0.1", None])
def test_bad_dt_is_an_invalid_option(dt):
    with pytest.raises(InvalidOptionError, match="dt: expected a finite sampling period > 0"):
        systems.load("toy", dt=dt)


def test_a_dt_that_overflows_the_hold_is_an_invalid_option():
    with pytest.raises(InvalidOptionError, match="overflows"):
        systems.load("ac3", dt=1e3)  # ac3 has a mode at s = 2.58: e^(2580) overflows


# ------------------------------------------------------------------------------ classification
def test_classification_is_the_expected_one(reports):
    found = {name: {f[0] for f in rep.failures} for name, rep in reports.items() if rep.failures}
    assert found == EXPECTED_FAILURES
    for name, rep in reports.items():
        assert rep.holds == (name not in EXPECTED_FAILURES)


def test_every_decision_is_far_from_its_tolerance(reports):
    """The classification does not hinge on the tolerances: each deciding number is >= 1000x away."""
    for name, r in reports.items():
        assert r.d12_rank_margin <= r.d12_tol / 1e3 or r.d12_rank_margin >= 1e3 * r.d12_tol, name
        assert r.stabilizability_margin <= r.pbh_tol / 1e3 or r.stabilizability_margin >= 1e3 * r.pbh_tol, (
            name
        )
        if r.no_unit_circle_zero is not None:
            m = r.unit_circle_zero_margin
            assert m <= r.pbh_tol / 1e3 or m >= 1e3 * r.pbh_tol, name


def test_d12_decisions_agree_with_numpy_rank(reports):
    for name, rep in reports.items():
        s = systems.load(name)
        assert rep.d12_full_rank == (np.linalg.matrix_rank(s.D12) == s.m_u), name
        assert (rep.no_unit_circle_zero is None) == (not rep.d12_full_rank)


def _continuous_uncontrollable_unstable_modes(name: str) -> int:
    """Left-eigenvector PBH on the continuous-time data: modes with Re >= 0 and |y^H Bu| ~ 0."""
    import scipy.linalg as sla

    c = systems.load_continuous(name)
    w, vl = sla.eig(c.A, left=True, right=False)
    scale = np.linalg.norm(c.Bu, 2)
    unstable = w.real >= -1e-9 * max(1.0, np.linalg.norm(c.A, 2))
    hidden = np.linalg.norm(vl.conj().T @ c.Bu, axis=1) <= 1e-10 * scale
    return int(np.sum(unstable & hidden))


def test_stabilizability_agrees_with_two_other_tests(reports):
    for name, rep in reports.items():
        s = systems.load(name)
        assert rep.stabilizable == is_stabilizable(s.A, s.Bu), name  # lqgame's unscaled PBH, discrete
        assert rep.stabilizable == (_continuous_uncontrollable_unstable_modes(name) == 0), name


def test_rea_is_unstabilizable_by_structure(reports):
    """rea's last state evolves alone (x8' = 0.6065 x8) and Bu does not reach it."""
    c = systems.load_continuous("rea")
    assert np.all(c.A[-1, :-1] == 0.0) and c.A[-1, -1] > 0.0 and c.Bu[-1, 0] == 0.0
    rep = reports["rea"]
    assert rep.weakest_mode == pytest.approx(np.exp(0.1 * c.A[-1, -1]), rel=1e-12)
    with pytest.raises(AssumptionError, match=r"'\(A, Bu\) stabilizable' fails: the mode 1.06253"):
        require_standing_assumptions(systems.load("rea"))


def test_ac2_has_its_zero_at_one_by_structure(reports):
    """x1 of ac2 is an integrator (first column of A zero) that C1 does not see: the Rosenbrock
    matrix at z = 1 annihilates (e1, 0) exactly."""
    c, s = systems.load_continuous("ac2"), systems.load("ac2")
    assert np.all(c.A[:, 0] == 0.0) and np.all(c.C1[:, 0] == 0.0)
    n = s.n
    P = np.block([[s.A - np.eye(n), s.Bu], [s.C1, s.D12]])
    assert np.all(P @ np.eye(n + s.m_u)[:, 0] == 0.0)
    assert reports["ac2"].unit_circle_candidate == pytest.approx(1.0, abs=1e-14)
    assert reports["ac2"].nearest_zero_distance == 0.0


def test_unit_circle_zeros_agree_with_slicot_ab08nd(reports):
    slycot = pytest.importorskip("slycot")
    import scipy.linalg as sla

    for name, rep in reports.items():
        if not rep.d12_full_rank:
            continue
        s = systems.load(name)
        out = slycot.ab08nd(s.n, s.m_u, s.p, s.A, s.Bu, s.C1, s.D12)
        nu = out[0]
        zeros = sla.eigvals(out[8][:nu, :nu], out[9][:nu, :nu]) if nu else np.array([])
        on_circle = np.any(np.abs(np.abs(zeros[np.isfinite(zeros)]) - 1.0) <= 1e-8)
        assert on_circle == (not rep.no_unit_circle_zero), name


def test_the_output_feedback_classification_agrees_with_independent_tests(reports, output_reports):
    """The filter side: D21's rank by numpy, (C2, A) detectable by lqgame's unscaled PBH on the transpose,
    the zeros of (A, Bw, C2, D21) by SLICOT's AB08ND; the control side is the state-feedback report."""
    slycot = pytest.importorskip("slycot")
    import scipy.linalg as sla

    assert tuple(n for n, r in output_reports.items() if r.holds) == OUTPUT_FEEDBACK
    names = {D21_RANK, DETECTABLE, NO_CIRCLE_ZERO_FILTER}
    for name, rep in output_reports.items():
        s, f = systems.load(name), rep.filter
        assert rep.failures[: len(reports[name].failures)] == reports[name].failures, name
        assert {k for k, _ in rep.failures[len(reports[name].failures) :]} <= names
        assert f.d12_full_rank == (np.linalg.matrix_rank(s.D21) == s.p_y), name
        assert f.stabilizable == is_stabilizable(s.A.T, s.C2.T), name
        if f.d12_full_rank:
            out = slycot.ab08nd(s.n, s.m_w, s.p_y, s.A, s.Bw, s.C2, s.D21)
            nu = out[0]
            zeros = sla.eigvals(out[8][:nu, :nu], out[9][:nu, :nu]) if nu else np.array([])
            on_circle = np.any(np.abs(np.abs(zeros[np.isfinite(zeros)]) - 1.0) <= 1e-8)
            assert on_circle == (not f.no_unit_circle_zero), name


def test_output_feedback_needs_a_measurement():
    s = systems.load("he1").without_measurement()
    with pytest.raises(InvalidOptionError, match="information: 'output' needs a plant with a measurement"):
        standing_assumptions(s, information="output")
    with pytest.raises(InvalidOptionError, match="information: expected one of state, full, output"):
        standing_assumptions(s, information="partial")


def test_require_names_the_first_failure_with_its_number():
    with pytest.raises(
        AssumptionError,
        match=r"state-feedback standing assumption 'D12 full column rank' fails: D12 \(2x3\) is rank defi",
    ):
        require_standing_assumptions(systems.load("ac1"))
    with pytest.raises(
        AssumptionError,
        match=r"'no unit-circle zero of \(A, Bu, C1, D12\)' fails: invariant zero of \(A, Bu, C1, D12\) at 1",
    ):
        require_standing_assumptions(systems.load("ac2"))
    assert require_standing_assumptions(systems.load("he1")).holds
    with pytest.raises(
        AssumptionError,
        match=r"output-feedback standing assumption 'D21 full row rank' fails: D21 \(1x2\) is rank deficient",
    ):
        require_standing_assumptions(systems.load("he1"), information="output")
    assert require_standing_assumptions(systems.load("ac3"), information="output").holds


# --------------------------------------------------------------------------- synthetic systems
def _rotation(n: int, seed: int) -> np.ndarray:
    return np.linalg.qr(np.random.default_rng(seed).standard_normal((n, n)))[0]


def _state_weight(n: int) -> tuple[np.ndarray, np.ndarray]:
    """C1 = [I; 0], D12 = [0; 1]: every state seen, one control weighted."""
    return np.vstack([np.eye(n), np.zeros((1, n))]), np.vstack([np.zeros((n, 1)), [[1.0]]])


def test_a_defective_uncontrollable_mode_on_the_circle_is_found():
    """A rotated Jordan block at 1 whose second state the input misses: the computed eigenvalue is
    off by ~sqrt(eps), so the PBH measure at it is ~1e-9; the Newton steps find the rank drop."""
    Q = _rotation(4, 7)
    J = np.array([[1.0, 1.0, 0, 0], [0, 1.0, 0, 0], [0, 0, 0.5, 0.2], [0, 0, 0, -0.3]])
    A, C1, D12 = Q @ J @ Q.T, *_state_weight(4)
    Bu = Q @ np.array([[1.0], [0.0], [1.0], [1.0]])
    lam = np.linalg.eigvals(A)
    lam = lam[np.argmin(np.abs(lam - 1.0))]
    a, b = np.linalg.norm(A, 2), np.linalg.norm(Bu, 2)
    at_eigenvalue = np.linalg.svd(np.hstack([(A - lam * np.eye(4)) / a, Bu / b]), compute_uv=False)[-1]
    rep = _std(A, Bu, Bu, C1, D12)
    assert at_eigenvalue > 1e3 * rep.pbh_tol  # the plain test at the computed eigenvalue would miss it
    assert not rep.stabilizable and rep.stabilizability_margin <= rep.pbh_tol
    assert abs(rep.weakest_mode - 1.0) < 1e-7
    # the same block reached through its second state is controllable
    rep = _std(A, Bu, Q @ np.array([[0.0], [1.0], [1.0], [1.0]]), C1, D12)
    assert rep.stabilizable and rep.stabilizability_margin > 0.1


def test_an_uncontrollable_stable_mode_does_not_matter():
    A, C1, D12 = np.diag([0.5, 1.2]), *_state_weight(2)
    rep = _std(A, [[1.0], [1.0]], [[0.0], [1.0]], C1, D12)
    assert rep.holds and rep.spectral_radius == pytest.approx(1.2)


def _plant_with_zero_pair(theta: float, seed: int, leak: float = 0.0):
    """(A, Bu, C1, D12), p = 4 > m = 2, with A_hat = A - Bu D12^+ C1 having e^(+-i theta)
    unobservable through U2'C1 (an invariant-zero pair on the circle) unless ``leak`` > 0."""
    rng = np.random.default_rng(seed)
    n, m, p = 5, 2, 4
    T = rng.standard_normal((n, n))
    modal = np.zeros((n, n))
    modal[:2, :2] = [[np.cos(theta), np.sin(theta)], [-np.sin(theta), np.cos(theta)]]
    modal[2:, 2:] = np.diag([0.5, -0.4, 0.9])
    A_hat = T @ modal @ np.linalg.inv(T)
    C_hat = np.hstack(
        [leak * rng.standard_normal((p - m, 2)), rng.standard_normal((p - m, 3))]
    ) @ np.linalg.inv(T)
    Bu, D12 = rng.standard_normal((n, m)), rng.standard_normal((p, m))
    U = np.linalg.qr(D12, mode="complete")[0]
    C1 = U[:, :m] @ rng.standard_normal((m, n)) + U[:, m:] @ C_hat
    return A_hat + Bu @ np.linalg.pinv(D12) @ C1, Bu, C1, D12


def test_a_zero_pair_on_the_circle_is_found_and_a_perturbed_one_is_not():
    A, Bu, C1, D12 = _plant_with_zero_pair(0.3, seed=3)
    rep = _std(A, Bu, Bu, C1, D12)
    assert rep.no_unit_circle_zero is False and rep.failures[-1][0] == NO_CIRCLE_ZERO
    assert rep.unit_circle_candidate == pytest.approx(np.exp(0.3j), abs=1e-10)
    A, Bu, C1, D12 = _plant_with_zero_pair(0.3, seed=3, leak=1e-3)
    rep = _std(A, Bu, Bu, C1, D12)
    assert rep.no_unit_circle_zero is True and 1e-6 < rep.unit_circle_zero_margin < 1e-2


def test_square_d12_makes_every_eigenvalue_of_a_hat_a_zero():
    """p = m: the zeros are the eigenvalues of A - Bu D12^-1 C1; put one at -1."""
    rng = np.random.default_rng(11)
    Bu, D12, C1 = rng.standard_normal((3, 2)), rng.standard_normal((2, 2)), rng.standard_normal((2, 3))
    A_hat = _rotation(3, 5) @ np.diag([-1.0, 0.3, 0.6]) @ _rotation(3, 5).T
    rep = _std(A_hat + Bu @ np.linalg.solve(D12, C1), Bu, Bu, C1, D12)
    assert rep.no_unit_circle_zero is False
    assert rep.unit_circle_candidate == pytest.approx(-1.0, abs=1e-12) and rep.nearest_zero_distance < 1e-12
    A_hat = _rotation(3, 5) @ np.diag([-0.9, 0.3, 0.6]) @ _rotation(3, 5).T
    rep = _std(A_hat + Bu @ np.linalg.solve(D12, C1), Bu, Bu, C1, D12)
    assert rep.no_unit_circle_zero is True and rep.nearest_zero_distance == pytest.approx(0.1, abs=1e-12)


# ---------------------------------------------------------------------------------- bad input
GOOD = {
    "A": np.eye(2),
    "Bw": np.ones((2, 1)),
    "Bu": np.ones((2, 1)),
    "C1": np.ones((3, 2)),
    "D12": np.ones((3, 1)),
}


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("A", np.ones((2, 3)), r"A: expected a non-empty square matrix; found shape \(2, 3\)"),
        (
            "Bw",
            np.ones((3, 1)),
            r"Bw: expected shape \(2, m\) with m >= 1 \(A is 2x2\); found shape \(3, 1\)",
        ),
        ("Bu", np.ones((2, 0)), r"Bu: expected shape \(2, m\) with m >= 1"),
        (
            "C1",
            np.ones((3, 3)),
            r"C1: expected shape \(p, 2\) with p >= 1 \(A is 2x2\); found shape \(3, 3\)",
        ),
        (
            "D12",
            np.ones((2, 1)),
            r"D12: expected shape \(3, 1\) \(C1 has 3 rows, Bu 1 column\); found shape \(2, 1\)",
        ),
        (
            "D11",
            np.ones((3, 2)),
            r"D11: expected shape \(3, 1\) \(C1 has 3 rows, Bw 1 column\); found shape \(3, 2\)",
        ),
        ("A", [[1.0, np.nan], [0.0, 1.0]], r"A: expected finite entries; found nan at index \(0, 1\)"),
        ("C2", np.ones((1, 2)), r"D21: expected with C2"),
        ("D22", np.ones((1, 1)), r"D22: given without the measurement matrices"),
        ("Bu", [[1.0], ["x"]], r"Bu: expected a 2-D array of real numbers"),
    ],
)
def test_bad_matrices_are_invalid_game_errors_naming_the_argument(key, value, message):
    with pytest.raises(InvalidGameError, match=message):
        Plant(**{**GOOD, key: value})


@pytest.mark.parametrize("rtol", [0.0, 1.0, -1e-9, float("nan"), True])
def test_bad_rtol_is_an_invalid_option(rtol):
    with pytest.raises(InvalidOptionError, match=r"rtol: expected a number in \(0, 1\)"):
        standing_assumptions(Plant(**GOOD), rtol=rtol)


# ---------------------------------------------------------------------------- docs and examples
def test_docstring_examples_run():
    for module in (systems, standing):
        assert doctest.testmod(module, optionflags=doctest.ELLIPSIS).failed == 0


def test_docs_table_is_the_computed_one(output_reports):
    """docs/systems.md holds exactly the table tools/systems_table.py renders from these reports."""
    script, page = REPO / "tools" / "systems_table.py", REPO / "docs" / "systems.md"
    if not (script.exists() and page.exists()):
        pytest.skip("not a source checkout")
    spec = importlib.util.spec_from_file_location("systems_table", script)
    table = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(table)
    assert table.current_table(page.read_text(encoding="utf-8")) == table.render(output_reports)
