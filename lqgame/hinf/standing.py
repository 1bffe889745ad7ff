"""The standing assumptions of discrete-time H-infinity synthesis.

For the plant ``x(k+1) = A x + Bw w + Bu u``, ``z = C1 x + D11 w + D12 u``,
``y = C2 x + D21 w + D22 u`` (:class:`~lqgame.hinf.plant.Plant`), state feedback ``u = -K x`` and
full information (``u`` from ``x`` and ``w``) rest on three assumptions:

1. ``D12`` has full column rank, so that ``D12'D12`` is positive definite;
2. ``(A, Bu)`` is stabilizable;
3. no invariant zero of ``(A, Bu, C1, D12)`` lies on the unit circle.

Output feedback (``u`` from the measurement ``y`` through a dynamic controller) adds their duals,
the same tests on the transposed plant (:meth:`~lqgame.hinf.plant.Plant.dual`):

4. ``D21`` has full row rank;
5. ``(C2, A)`` is detectable;
6. no invariant zero of ``(A, Bw, C2, D21)`` lies on the unit circle.

``D11`` may be nonzero (the games of :mod:`lqgame.hinf.plant` absorb it); ``D22`` does not enter.
:func:`standing_assumptions` measures each and returns a :class:`StandingReport`;
:func:`require_standing_assumptions` raises :class:`~lqgame.errors.AssumptionError` naming the
first that fails.

Notes
-----
*Zeros.* With ``D12`` of full column rank and ``D12 = [U1 U2] [R; 0]``, the Rosenbrock
pencil ``[[A - zI, Bu], [C1, D12]]`` loses column rank exactly where
``(A_hat, C_hat) = (A - Bu D12^+ C1, U2' C1)`` has an unobservable mode
(``u = -D12^+ C1 x`` is forced), so the invariant zeros are those eigenvalues of ``A_hat``;
when ``D12`` is square they are all of them. Without full column rank the zeros are not
decided here (``no_unit_circle_zero`` is None).

*PBH measures.* A mode ``lam`` of ``A`` is uncontrollable when
``[A - lam I, Bu]`` loses rank, and a zero is an eigenvalue of ``A_hat`` where
``[A_hat - lam I; C_hat]`` does. Both are measured as the smallest singular value ``mu`` of
the pencil with each block scaled to unit 2-norm, ``[(A - lam I)/||A||, Bu/||Bu||]``: the
rank is invariant under the two scalings, and the measure no longer depends on the size of
``Bu`` relative to ``A`` (which can differ by orders of magnitude in a sampled plant). A
diagonal balancing of ``A`` is deliberately not applied: on sampled plants its scalings span
up to 1e13 and, applied to ``Bu`` as well, made clearly controllable modes look uncontrollable
(ac3, ac9). ``mu`` is evaluated at the computed eigenvalue and, when the eigenvalue's possible
error ``delta`` could hide a rank drop (``mu <= delta/||A|| + tol``: ``mu`` is
``1/||A||``-Lipschitz in ``lam``), minimized by a few Newton steps on the linearized singular
value within ``delta``. A rank drop is declared when ``mu <= tol``, by default
``100 (n + m) eps``: rounding in the scaled pencil and in the data is of order ``eps``.

*Which eigenvalues are on the circle.* A computed eigenvalue may be off by
``delta = 100 eps ||A|| kappa`` (``kappa`` its condition number, first-order perturbation
theory), but at least ``sqrt(eps)`` (the accuracy of a defective double eigenvalue, e.g. a
sampled double integrator) and at most ``eps^(1/3)`` (a triple one): stabilizability is
tested on every mode with ``|lam| >= 1 - delta``, zeros on the circle on every eigenvalue
of ``A_hat`` with ``||lam| - 1| <= delta``.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..errors import AssumptionError, InvalidOptionError
from ..linalg import EPS
from .plant import Plant, as_plant

__all__ = [
    "StandingReport",
    "require_standing_assumptions",
    "standing_assumptions",
    "INFORMATION",
    "ASSUMPTIONS",
]

#: the information patterns: state feedback, full information (``x`` and ``w``), output feedback
INFORMATION = ("state", "full", "output")
#: default rank tolerances are this many eps times the dimension of the matrix decided on
RTOL_EPS = 100.0
#: a computed eigenvalue is trusted to within this many eps times ||A|| times its condition number ...
EIG_ERROR_EPS = 100.0
#: ... but never to better than sqrt(eps) (defective double eigenvalue) ...
CIRCLE_FLOOR = float(np.sqrt(EPS))
#: ... nor worse than eps^(1/3) (defective triple eigenvalue)
CIRCLE_CAP = float(EPS ** (1.0 / 3.0))
#: Newton steps that move a PBH measure from a computed eigenvalue to its local minimum
PBH_NEWTON_STEPS = 3

D12_RANK = "D12 full column rank"
STABILIZABLE = "(A, Bu) stabilizable"
NO_CIRCLE_ZERO = "no unit-circle zero of (A, Bu, C1, D12)"
D21_RANK = "D21 full row rank"
DETECTABLE = "(C2, A) detectable"
NO_CIRCLE_ZERO_FILTER = "no unit-circle zero of (A, Bw, C2, D21)"
#: the assumptions in the order they are decided (the last three for output feedback only)
ASSUMPTIONS = (D12_RANK, STABILIZABLE, NO_CIRCLE_ZERO, D21_RANK, DETECTABLE, NO_CIRCLE_ZERO_FILTER)


@dataclass(frozen=True)
class StandingReport:
    """Which standing assumptions hold, and by how much.

    The fields are those of the control side (assumptions 1-3); for output feedback ``filter``
    holds the same fields for the transposed plant (assumptions 4-6: there ``d12`` is ``D21'``,
    stabilizability is the detectability of ``(C2, A)``, and the zeros are those of
    ``(A, Bw, C2, D21)``).

    Attributes
    ----------
    information : {"state", "full", "output"}
        The information pattern the assumptions were checked for.
    d12_full_rank, stabilizable : bool
        Assumptions 1 and 2.
    no_unit_circle_zero : bool or None
        Assumption 3; None when ``D12`` lacks full column rank (not decided).
    d12_rank_margin, d12_tol : float
        ``sigma_min(D12) / sigma_max(D12)`` (0 when ``D12`` has fewer rows than columns or is
        zero; ``cond(D12'D12)`` is its inverse square) and the threshold.
    spectral_radius : float
        ``rho(A)``.
    stabilizability_margin : float
        Smallest PBH measure over the modes on or outside the circle (``inf`` if there are none).
    weakest_mode : complex or None
        Where it was attained: the computed eigenvalue, or the point within that eigenvalue's
        error bound that the Newton steps reached (see the module notes).
    unit_circle_zero_margin : float
        Smallest PBH measure of ``(A_hat, C_hat)`` over the eigenvalues of ``A_hat`` on the
        circle (``inf`` if there are none, NaN if not decided).
    unit_circle_candidate : complex or None
        Where it was attained (an eigenvalue of ``A_hat``, or refined as for ``weakest_mode``).
    nearest_zero : complex or None
        The invariant zero nearest to the circle among those the eigenvector test finds
        (``||C_hat x|| <= tol`` for the unit eigenvector ``x``) or the circle test confirms.
    nearest_zero_distance : float
        ``||nearest_zero| - 1|`` (``inf`` if no zero was found, NaN if not decided).
    pbh_tol : float
        The rank threshold of the PBH measures.
    filter : StandingReport or None
        For ``information="output"``: the report of the transposed plant (assumptions 4-6).
    failures : tuple of (str, str)
        ``(assumption, one-line reason)`` for each assumption that fails, in the order of
        :data:`ASSUMPTIONS` (the filter's included).
    """

    information: str
    d12_full_rank: bool
    stabilizable: bool
    no_unit_circle_zero: bool | None
    d12_rank_margin: float
    d12_tol: float
    spectral_radius: float
    stabilizability_margin: float
    weakest_mode: complex | None
    unit_circle_zero_margin: float
    unit_circle_candidate: complex | None
    nearest_zero: complex | None
    nearest_zero_distance: float
    pbh_tol: float
    filter: StandingReport | None
    failures: tuple[tuple[str, str], ...]

    @property
    def holds(self) -> bool:
        """Whether every assumption of the information pattern holds."""
        return not self.failures


# ----------------------------------------------------------------------------- PBH machinery
def _norm2(M: np.ndarray) -> float:
    """Spectral norm, 1.0 for a zero or empty matrix (a neutral scale)."""
    nrm = float(np.linalg.norm(M, 2)) if M.size else 0.0
    return nrm if nrm > 0.0 else 1.0


def _eigen_windows(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eigenvalues, unit right eigenvectors and each eigenvalue's error bound ``delta``.

    ``delta_i = EIG_ERROR_EPS eps ||A|| kappa_i`` with ``kappa_i = 1/|y_i^H x_i|`` (unit left and
    right eigenvectors), clipped to ``[CIRCLE_FLOOR, CIRCLE_CAP]``.
    """
    w, vl, vr = sla.eig(A, left=True, right=True)
    kappa = 1.0 / np.maximum(np.abs(np.sum(vl.conj() * vr, axis=0)), np.finfo(float).tiny)
    with np.errstate(over="ignore"):  # a huge bound is clipped anyway
        delta = np.clip(EIG_ERROR_EPS * EPS * _norm2(A) * kappa, CIRCLE_FLOOR, CIRCLE_CAP)
    return w, vr, delta


def _smallest_singular_triplet(M: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    U, s, Vh = np.linalg.svd(M, full_matrices=False)
    return float(s[-1]), U[:, -1], Vh[-1].conj()


def _pbh_measure(
    M0: np.ndarray, E: np.ndarray, lam: complex, delta: float, tol: float, lipschitz: float
) -> tuple[float, complex]:
    """``min sigma_min(M0 - z E)`` over ``|z - lam| <= delta``, estimated from ``z = lam``.

    At ``z`` with smallest singular triplet ``(sigma, u, v)``, the linearization
    ``u^H (M0 - z' E) v = sigma - (z' - z) u^H E v`` vanishes at ``z' = z + sigma / (u^H E v)``:
    the Newton step towards the point where a rank drop hidden by the eigenvalue's error would
    be. Steps are taken only while ``sigma`` could still reach ``tol`` within ``delta``
    (``sigma_min`` is ``lipschitz = ||E||``-Lipschitz in ``z``) and while they decrease ``sigma``.

    Returns
    -------
    (mu, z) : the smallest ``sigma`` met and where.
    """
    z = lam
    sigma, u, v = _smallest_singular_triplet(M0 - z * E)
    best = (sigma, z)
    for _ in range(PBH_NEWTON_STEPS):
        if best[0] <= tol or best[0] > tol + lipschitz * delta:
            break
        g = complex(u.conj() @ (E @ v))
        if g == 0.0:
            break
        z = z + sigma / g
        if abs(z - lam) > delta:
            break
        sigma, u, v = _smallest_singular_triplet(M0 - z * E)
        if sigma >= best[0]:
            break
        best = (sigma, z)
    return best


def _min_over(
    candidates, M0: np.ndarray, E: np.ndarray, tol: float, a: float
) -> tuple[float, complex | None]:
    """The smallest PBH measure over the ``(lam, delta)`` candidates, and where (``||E|| = 1/a``)."""
    best: tuple[float, complex | None] = (float("inf"), None)
    for lam, delta in candidates:
        mu, z = _pbh_measure(M0, E, complex(lam), float(delta), tol, 1.0 / a)
        if mu < best[0]:
            best = (mu, z)
    return best


# ----------------------------------------------------------------------------------- the tests
def _stabilizability(A: np.ndarray, Bu: np.ndarray, tol: float) -> tuple[float, complex | None, float]:
    """(margin, weakest mode, rho(A)): PBH on the modes with ``|lam| >= 1 - delta`` (upper half plane)."""
    n = A.shape[0]
    w, _, delta = _eigen_windows(A)
    a, b = _norm2(A), _norm2(Bu)
    M0 = np.hstack([A / a, Bu / b]).astype(complex)
    E = np.hstack([np.eye(n) / a, np.zeros_like(Bu)])
    pick = (np.abs(w) >= 1.0 - delta) & (w.imag >= 0.0)
    margin, mode = _min_over(zip(w[pick], delta[pick]), M0, E, tol, a)
    return margin, mode, float(np.max(np.abs(w)))


def _zero_pair(
    A: np.ndarray, Bu: np.ndarray, C1: np.ndarray, D12: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``(A - Bu D12^+ C1, U2' C1)``, whose unobservable modes are the invariant zeros (D12 of full rank)."""
    m = D12.shape[1]
    Q, R = np.linalg.qr(D12, mode="complete")
    A_hat = A - Bu @ np.linalg.solve(R[:m], Q[:, :m].T @ C1)
    return A_hat, Q[:, m:].T @ C1


def _circle_zeros(A, Bu, C1, D12, tol) -> tuple[float, complex | None, complex | None, float]:
    """(margin, candidate, nearest zero, its distance to the circle) for the zeros of ``(A, Bu, C1, D12)``."""
    A_hat, C_hat = _zero_pair(A, Bu, C1, D12)
    n = A.shape[0]
    w, vr, delta = _eigen_windows(A_hat)
    a, c = _norm2(A_hat), _norm2(C_hat)
    M0 = np.vstack([A_hat / a, C_hat / c]).astype(complex)
    E = np.vstack([np.eye(n) / a, np.zeros_like(C_hat)])
    pick = (np.abs(np.abs(w) - 1.0) <= delta) & (w.imag >= 0.0)
    margin, candidate = _min_over(zip(w[pick], delta[pick]), M0, E, tol, a)
    # eigenvector test for every eigenvalue: ||C_hat x|| small for a unit eigenvector x
    is_zero = np.linalg.norm(C_hat @ vr, axis=0) / c <= tol
    zeros = list(w[is_zero]) + ([candidate] if margin <= tol else [])
    if not zeros:
        return margin, candidate, None, float("inf")
    dist = [abs(abs(z) - 1.0) for z in zeros]
    k = int(np.argmin(dist))
    return margin, candidate, complex(zeros[k]), float(dist[k])


def _fmt(z: complex | None) -> str:
    if z is None:
        return "none"
    return f"{z.real:.6g}" if z.imag == 0.0 else f"{z.real:.6g}{z.imag:+.6g}j"


def _tolerances(rtol: float | None, n: int, m_u: int, p: int) -> dict[str, float]:
    """The relative rank tolerances of the D12 and PBH tests (module notes)."""
    if rtol is not None:
        if isinstance(rtol, bool) or not isinstance(rtol, numbers.Real) or not 0.0 < rtol < 1.0:
            raise InvalidOptionError(f"rtol: expected a number in (0, 1) or None; found {rtol!r}")
        return dict.fromkeys(("d12", "pbh"), float(rtol))
    return {"d12": RTOL_EPS * EPS * max(p, m_u), "pbh": RTOL_EPS * EPS * (n + m_u)}


#: the wording of the three tests on the control side and on the filter side (the transposed plant)
_WORDS = {
    "control": (D12_RANK, "D12", STABILIZABLE, "uncontrollable from u", NO_CIRCLE_ZERO, "(A, Bu, C1, D12)"),
    "filter": (D21_RANK, "D21", DETECTABLE, "unobservable from y", NO_CIRCLE_ZERO_FILTER, "(A, Bw, C2, D21)"),
}


def _failures(f: dict, shape: tuple[int, int], side: str) -> list[tuple[str, str]]:
    """``(assumption, one-line reason)`` for each failed test of the report fields ``f``."""
    rank, d, stab, lost, zero, system = _WORDS[side]
    shape = shape if side == "control" else shape[::-1]  # the filter side is decided on D21'
    out = []
    if not f["d12_full_rank"]:
        out.append((rank, f"{d} ({shape[0]}x{shape[1]}) is rank deficient: sigma_min/sigma_max = "
                          f"{f['d12_rank_margin']:.3g} <= {f['d12_tol']:.3g}"))  # fmt: skip
    if not f["stabilizable"]:
        mode = f["weakest_mode"]
        out.append((stab, f"the mode {_fmt(mode)} (|lambda| = {abs(mode):.6g}) is {lost}: PBH measure "
                          f"{f['stabilizability_margin']:.3g} <= {f['pbh_tol']:.3g}"))  # fmt: skip
    if f["no_unit_circle_zero"] is False:
        z = f["unit_circle_candidate"]
        where = f"{_fmt(z)} (||z| - 1| = {abs(abs(z) - 1.0):.3g})"
        out.append((zero, f"invariant zero of {system} at {where}: PBH measure "
                          f"{f['unit_circle_zero_margin']:.3g} <= {f['pbh_tol']:.3g}"))  # fmt: skip
    return out


def _control_side(A, Bu, C1, D12, rtol, side: str = "control") -> tuple[dict, list]:
    """The report fields of assumptions 1-3 for ``(A, Bu, C1, D12)``, and the failures worded for ``side``."""
    (n, m_u), p = Bu.shape, C1.shape[0]
    tol = _tolerances(rtol, n, m_u, p)
    f: dict = {"d12_tol": tol["d12"], "pbh_tol": tol["pbh"]}
    s = np.linalg.svd(D12, compute_uv=False)
    f["d12_rank_margin"] = float(s[-1] / s[0]) if p >= m_u and s[0] > 0.0 else 0.0
    f["d12_full_rank"] = f["d12_rank_margin"] > tol["d12"]
    f["stabilizability_margin"], f["weakest_mode"], f["spectral_radius"] = _stabilizability(A, Bu, tol["pbh"])
    f["stabilizable"] = not f["stabilizability_margin"] <= tol["pbh"]
    zero_keys = ("unit_circle_zero_margin", "unit_circle_candidate", "nearest_zero", "nearest_zero_distance")
    if f["d12_full_rank"]:
        f.update(zip(zero_keys, _circle_zeros(A, Bu, C1, D12, tol["pbh"])))
        f["no_unit_circle_zero"] = not f["unit_circle_zero_margin"] <= tol["pbh"]
    else:  # the zeros are not isolated by this test: undecided
        f.update(zip(zero_keys, (float("nan"), None, None, float("nan"))))
        f["no_unit_circle_zero"] = None
    return f, _failures(f, D12.shape, side)


def standing_assumptions(plant, *, information: str = "state", rtol: float | None = None) -> StandingReport:
    """Check the standing assumptions of discrete-time H-infinity synthesis (module docstring).

    State feedback and full information: ``D12`` of full column rank, ``(A, Bu)`` stabilizable
    (``rank [A - lam I, Bu] = n`` for every ``|lam| >= 1``), and
    ``rank [[A - zI, Bu], [C1, D12]] = n + m_u`` for every ``|z| = 1``. Output feedback adds the
    same on the transposed plant: ``D21`` of full row rank, ``(C2, A)`` detectable and
    ``rank [[A - zI, Bw], [C2, D21]] = n + p_y`` for every ``|z| = 1``. The module notes explain the
    measures and their tolerances.

    Parameters
    ----------
    plant : Plant or system
        Anything :func:`~lqgame.hinf.plant.as_plant` reads.
    information : {"state", "full", "output"}
        The information pattern; ``"output"`` needs a plant with a measurement (``C2``, ``D21``).
    rtol : float, optional
        One relative rank tolerance in (0, 1) for all the tests; by default ``100 eps`` times
        the dimension of the matrix decided on (``max(p, m_u)``, ``n + m_u``, and their duals).

    Returns
    -------
    StandingReport

    Raises
    ------
    InvalidGameError
        A matrix is not finite and real or its shape does not match (named, with the shape
        expected and found).
    InvalidOptionError
        ``rtol`` is not in (0, 1), ``information`` is unknown, or ``"output"`` for a plant without
        a measurement.

    Examples
    --------
    >>> from lqgame.hinf import Plant
    >>> plant = Plant(A=[[1.1]], Bw=[[1.0]], Bu=[[1.0]], C1=[[1.0], [0.0]], D12=[[0.0], [1.0]])
    >>> rep = standing_assumptions(plant)
    >>> rep.holds, rep.stabilizability_margin > 0.1
    (True, True)
    """
    plant = _checked(plant, information)
    f, failures = _control_side(plant.A, plant.Bu, plant.C1, plant.D12, rtol)
    dual = None
    if information == "output":
        d = plant.dual()
        g, filter_failures = _control_side(d.A, d.Bu, d.C1, d.D12, rtol, "filter")
        dual = StandingReport(information="output", **g, filter=None, failures=tuple(filter_failures))
        failures += filter_failures
    return StandingReport(information=information, **f, filter=dual, failures=tuple(failures))


def _checked(plant, information: str) -> Plant:
    if information not in INFORMATION:
        raise InvalidOptionError(
            f"information: expected one of {', '.join(INFORMATION)}; found {information!r}"
        )
    plant = as_plant(plant)
    if information == "output" and not plant.measured:
        raise InvalidOptionError(
            f"information: 'output' needs a plant with a measurement y = C2 x + D21 w + D22 u; {plant!r} has "
            "no C2 and D21"
        )
    return plant


def require_standing_assumptions(
    plant, *, information: str = "state", rtol: float | None = None
) -> StandingReport:
    """:func:`standing_assumptions`, raising if one fails.

    Raises
    ------
    AssumptionError
        Naming the first assumption that fails (in the order of :data:`ASSUMPTIONS`) and the number
        that decided it.
    InvalidGameError, InvalidOptionError
        As :func:`standing_assumptions`.
    """
    report = standing_assumptions(plant, information=information, rtol=rtol)
    if report.failures:
        name, reason = report.failures[0]
        kind = {"state": "state-feedback", "full": "full-information", "output": "output-feedback"}[
            information
        ]
        raise AssumptionError(f"{kind} standing assumption '{name}' fails: {reason}")
    return report
