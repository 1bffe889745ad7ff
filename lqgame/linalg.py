"""Small dense linear-algebra kernels shared by every algorithm.

All functions are pure and work on NumPy arrays. The two Lyapunov (Stein)
equations of the paper are solved here:

- value equation (ERRATA 1):  ``X = A_cl' X A_cl + M``
- state equation (ERRATA 2):  ``Y = A_cl Y A_cl' + Sigma``

Both require a Schur-stable closed loop ``A_cl``; the caller checks that first
(:func:`spectral_radius`), because the equations are then uniquely solvable, or
lets :func:`try_value_lyapunov` check it as a by-product of the solve. They are
summed by the squared Smith iteration (three matrix products per squaring, a few
dozen in all; its convergence proves ``A_cl`` Schur), with scipy's Bartels-Stewart
solver as the fallback.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .errors import NotStabilizingError

__all__ = [
    "relative_error",
    "symmetrize",
    "spectral_radius",
    "eigenvalues",
    "solve_value_lyapunov",
    "solve_state_lyapunov",
    "try_value_lyapunov",
    "schur_bound",
    "solve_symmetric",
    "solve_general",
    "frobenius",
    "ratio",
    "solve_positive",
    "closed_loop_certificate",
    "symmetric_eig_extremes",
    "symmetric_norm2",
    "symmetric_extremes",
    "norm2_of",
    "min_eig",
    "max_eig",
    "is_stabilizable",
    "stabilizability_margin",
    "gamma",
    "Margin",
    "HOLDS",
    "FAILS",
    "UNRESOLVED",
    "combined_verdict",
    "stein_residual_bound",
    "congruence_majorant",
    "state_matrix_and_majorant",
    "squared_state_matrix",
    "trace_rounding",
    "term_magnitude",
    "EPS",
]

EPS = float(np.finfo(float).eps)


def readonly(a) -> np.ndarray:
    """A read-only copy of ``a`` (what games, plants and records hold)."""
    out = np.array(a, copy=True)
    out.setflags(write=False)
    return out


def frobenius(M) -> float:
    """``||M||_F`` of a real array: what ``numpy.linalg.norm(M)`` computes (the same dot of the same entries
    in the same order, so the same bits), without its dispatch, which costs as much as the dot on the small
    matrices the leader loop measures at every step."""
    x = np.asarray(M, dtype=float).ravel(order="K")
    return math.sqrt(float(x.dot(x)))


def ratio(size: float, scale: float) -> float:
    """``size / scale`` for a nonnegative ``size``: 0 for nothing measured against nothing, inf for something
    measured against a zero scale."""
    return size / scale if scale > 0 else (0.0 if size == 0 else np.inf)


def relative_error(a, b) -> float:
    """``||a - b||_F / ||b||_F``, or ``||a - b||_F`` where ``b`` is zero (no scale to measure against)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale, diff = frobenius(b), frobenius(a - b)
    return diff / scale if scale > 0 else diff


def symmetrize(M: np.ndarray) -> np.ndarray:
    """Return ``(M + M') / 2``, the symmetric part of a square matrix."""
    return 0.5 * (M + M.T)


def eigenvalues(M: np.ndarray) -> np.ndarray:
    """Eigenvalues of a square matrix; all ``inf`` when ``M`` has non-finite entries."""
    if not np.all(np.isfinite(M)):
        return np.full(M.shape[0], np.inf, dtype=complex)
    return np.linalg.eigvals(M).astype(complex)


def spectral_radius(M: np.ndarray) -> float:
    """Largest modulus of the eigenvalues of a square matrix.

    Returns ``inf`` when ``M`` has non-finite entries, so that a caller's
    ``rho < 1`` test fails instead of raising.
    """
    if M.size == 0:
        return 0.0
    if not np.all(np.isfinite(M)):
        return float("inf")
    return float(np.max(np.abs(np.linalg.eigvals(M))))


#: squared Smith stops once ``||a^(2^j)||_F^4 <= DOUBLING_TAIL``: the neglected tail is then below eps ||X||
DOUBLING_TAIL = EPS
#: at most this many squarings (enough for a spectral radius up to about 1 - 2e-8), then Bartels-Stewart
MAX_DOUBLINGS = 30
#: a power this large means instability or a transient too large to sum accurately: hand over
DOUBLING_GROWTH = 1e20


#: the residual of a doubling solution is checked when some power ``a^(2^j)`` reached this Frobenius norm
#: (the sum's rounding grows like its square; the benchmark games' GARE closed loops stay below 7 up to n =
#: 400) ...
STEIN_CHECK_GROWTH = 10.0
#: ... and it is refined while its residual exceeds this many eps of the equation's terms ...
STEIN_RESIDUAL_EPS = 100.0
#: ... at most this many times (each refinement is one more doubling solve, for the residual)
STEIN_MAX_REFINEMENTS = 2


def _stein_doubling(a: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, float] | None:
    """:func:`_stein_sum` with its residual checked and, where needed, refined.

    On a non-normal ``a`` the partial sums carry terms up to ``max_j ||P_j||^2 ||X||``
    and the computed sum loses accuracy accordingly (a near-boundary ``n = 2`` closed
    loop with ``||a^k|| <= 45`` left a residual of 9e-11 and an error of 1e-8 in
    ``Tr X``). So when a power reached :data:`STEIN_CHECK_GROWTH`, ``R = a X a' + q - X``
    is computed (two products) and the correction ``D = a D a' + R`` added, until
    ``||R||_F <= 100 eps (||q||_F + ||X||_F + ||a X a'||_F)`` or
    :data:`STEIN_MAX_REFINEMENTS` corrections (residual 4e-15 there after one). The
    forward error is then the equation's conditioning times that: about
    ``eps ||Y||`` relative, with ``Y = a' Y a + I``.
    """
    out = _stein_sum(a, q)
    if out is None:
        return None
    X, rho, growth, _ = out
    return _checked_sum(a, q, X, growth), rho


def _checked_sum(a: np.ndarray, q: np.ndarray, X: np.ndarray, growth: float) -> np.ndarray:
    """The doubling's sum ``X`` of ``X = a X a' + q`` with the residual check of :func:`_stein_doubling`."""
    if growth < STEIN_CHECK_GROWTH:
        return X
    for _ in range(STEIN_MAX_REFINEMENTS + 1):
        aXa = a @ (X @ a.T)
        R = symmetrize(aXa + q - X)
        if frobenius(R) <= STEIN_RESIDUAL_EPS * EPS * (frobenius(q) + frobenius(X) + frobenius(aXa)):
            break
        correction = _stein_sum(a, R)
        if correction is None:  # pragma: no cover - the same a was just certified
            break
        X = symmetrize(X + correction[0])
    return X


def _stein_sum(
    a: np.ndarray, q: np.ndarray, dual: np.ndarray | None = None
) -> tuple[np.ndarray, float, float, np.ndarray | None] | None:
    """Squared Smith iteration for ``X = a X a' + q``, with a certificate that ``a`` is Schur.

    With ``P_j = a^(2^j)`` the partial sums ``X_{j+1} = X_j + P_j X_j P_j'`` hold the
    first ``2^(j+1)`` terms of ``X = sum_k a^k q (a')^k``, and the rest is
    ``P_{j+1} X P_{j+1}'``, of norm at most ``||P_j||_F^4 ||X||`` (and at most
    ``||P_{j+1}||_F^2 ||X||``, whichever is known first to be negligible). Three matrix
    products a step (against one Schur factorization for Bartels-Stewart), about
    ``log2(36 / -log rho)`` steps. ``||P_j||_F < 1`` proves ``rho(a) < 1``
    (``rho(a)^(2^j) = rho(P_j) <= ||P_j||``), so a converged sum certifies that the
    series, i.e. the solution, exists. With ``dual``, the same powers also sum the transposed
    equation ``Z = a' Z a + dual`` (``Z_{j+1} = Z_j + P_j' Z_j P_j``, the same tail bound): two
    products a step more instead of three for a second solve; ``X`` is computed as without it.

    Returns
    -------
    (X, rho_bound, growth, Z) or None
        The symmetric solution, the bound ``||P_j||_F^(1/2^j) >= rho(a)`` (below 1),
        ``max_j ||P_j||_F`` and the dual's symmetric solution (None without ``dual``), or None when no
        certificate came within :data:`MAX_DOUBLINGS` squarings or a power grew beyond
        :data:`DOUBLING_GROWTH` (``a`` unstable, on the edge, or with a huge transient); the caller then
        decides with the eigenvalues.
    """
    X = np.array(q, dtype=float)  # a copy: updated in place
    Z = None if dual is None else np.array(dual, dtype=float)
    P = a
    peak = 0.0  # max_j ||P_j||_F^2
    # squared norms (vdot) throughout: a Frobenius norm call costs as much as a product on small matrices
    with np.errstate(over="ignore", invalid="ignore"):  # overflow means instability: reported as None
        for j in range(MAX_DOUBLINGS):  # noqa: B007 - j gives the bound after the loop
            nrm2 = float(np.vdot(P, P))
            if not nrm2 < DOUBLING_GROWTH * DOUBLING_GROWTH:  # also catches NaN
                return None
            peak = max(peak, nrm2)
            if nrm2 <= DOUBLING_TAIL:  # the tail P X P' is already negligible
                break
            X += P @ X @ P.T
            if Z is not None:
                Z += P.T @ Z @ P
            if nrm2 * nrm2 <= DOUBLING_TAIL:
                break
            P = P @ P
        else:
            return None
        if not (np.isfinite(X).all() and (Z is None or np.isfinite(Z).all())):
            return None
    return symmetrize(X), nrm2 ** (0.5 ** (j + 1)), peak**0.5, None if Z is None else symmetrize(Z)


def _solve_stein_bartels_stewart(a: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``X = a X a' + q`` by scipy's ``solve_discrete_lyapunov``; :class:`NotStabilizingError` on failure."""
    try:
        with warnings.catch_warnings():
            # scipy warns (and returns noise, or a solution of a perturbed equation) when the equation is
            # singular to working precision: a LinAlgWarning, or from its bilinear transform's continuous
            # Lyapunov solve a RuntimeWarning ("an eigenvalue pair whose sum is very close to zero")
            warnings.simplefilter("error", sla.LinAlgWarning)
            warnings.simplefilter("error", RuntimeWarning)
            x = sla.solve_discrete_lyapunov(a, q)
    except (np.linalg.LinAlgError, ValueError, sla.LinAlgWarning, RuntimeWarning) as exc:
        raise NotStabilizingError(f"the Lyapunov equation could not be solved accurately ({exc})") from None
    if not np.all(np.isfinite(x)):
        raise NotStabilizingError("the Lyapunov equation returned non-finite values (closed loop not Schur?)")
    return symmetrize(x)


def _solve_stein(a: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Solve ``X = a X a' + q`` for symmetric ``q`` and Schur ``a``; symmetric result.

    Squared Smith (:func:`_stein_doubling`) when it certifies ``a`` within
    :data:`MAX_DOUBLINGS` squarings, else ``scipy.linalg.solve_discrete_lyapunov``.
    On the closed loops of :func:`lqgame.random_game` games (near-boundary ones
    included) the doubling's residual and error were at most those of scipy's
    bilinear Bartels-Stewart, which lost up to 1e-9 where the doubling kept 3e-12;
    on strongly non-normal ones the doubling's residual is checked and refined
    (:func:`_stein_doubling`).

    Raises
    ------
    NotStabilizingError
        If the solve fails or returns non-finite values (``a`` not Schur, or
        eigenvalues so close to the unit circle that the equation is singular).
    """
    out = _stein_doubling(a, q)
    if out is not None:
        return out[0]
    return _solve_stein_bartels_stewart(a, q)


def _solve_stein_if_schur(a: np.ndarray, q: np.ndarray) -> tuple[np.ndarray | None, float]:
    """``(X, rho_bound)`` if ``a`` is Schur (``rho(a) <= rho_bound < 1``), else ``(None, rho(a))``."""
    out = _stein_doubling(a, q)
    if out is not None:
        return out
    rho = spectral_radius(a)
    if not rho < 1.0:
        return None, rho
    return _solve_stein_bartels_stewart(a, q), rho


def try_value_lyapunov(A_cl: np.ndarray, M: np.ndarray) -> tuple[np.ndarray | None, float]:
    """Solve the value equation ``X = A_cl' X A_cl + M`` if and only if ``A_cl`` is Schur.

    The stability test costs nothing extra: the squared Smith iteration that
    solves the equation proves ``rho(A_cl) < 1`` on the way (see
    :func:`_stein_doubling`); only when it cannot (spectral radius within about
    ``2e-8`` of 1, or a huge transient) are the eigenvalues computed, and then
    Bartels-Stewart solves the equation.

    Returns
    -------
    X : (n, n) ndarray or None
        The symmetric solution, or None when ``A_cl`` is not Schur.
    rho : float
        An upper bound (below 1) on the spectral radius when ``X`` is returned,
        otherwise the spectral radius itself (``>= 1``, ``inf`` for non-finite input).

    Raises
    ------
    NotStabilizingError
        If ``A_cl`` is Schur but the equation is too close to singular to solve.
    """
    return _solve_stein_if_schur(A_cl.T, M)


def solve_value_lyapunov(A_cl: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Solve the value equation ``X = A_cl' X A_cl + M`` (ERRATA 1).

    Parameters
    ----------
    A_cl : (n, n) ndarray
        Schur-stable closed-loop matrix.
    M : (n, n) ndarray
        Symmetric stage-cost matrix, e.g. ``Q + K'R1K - L'R2L``.

    Returns
    -------
    X : (n, n) ndarray
        The unique symmetric solution, ``sum_k (A_cl')^k M A_cl^k``.

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[0.5, 0.1], [0.0, -0.3]]); M = np.eye(2)
    >>> X = solve_value_lyapunov(A, M)
    >>> bool(np.allclose(A.T @ X @ A + M, X))
    True
    """
    return _solve_stein(A_cl.T, M)


def solve_state_lyapunov(A_cl: np.ndarray, Sigma: np.ndarray) -> np.ndarray:
    """Solve the state equation ``Y = A_cl Y A_cl' + Sigma`` (ERRATA 2).

    ``Y = sum_k A_cl^k Sigma (A_cl')^k`` is the aggregate state covariance; it is
    positive definite when ``Sigma`` is.
    """
    return _solve_stein(A_cl, Sigma)


#: up to this dimension an eigenvalue decomposition costs no more than the squarings of :func:`schur_bound`
#: (``docs/performance.md``)
EIG_CERTIFICATE_MAX_N = 4


def schur_bound(a: np.ndarray) -> float | None:
    """An upper bound below 1 on the spectral radius of ``a`` by repeated squaring, or None.

    ``rho(a)^(2^j) = rho(a^(2^j)) <= ||a^(2^j)||_F``, so the first ``j`` with ``||a^(2^j)||_F < 1``
    proves ``rho(a) <= ||a^(2^j)||_F^(1/2^j) < 1``: one matrix product a step, about
    ``log2(log ||a^k||_max / -log rho)`` steps. None when no power fell below 1 within
    :data:`MAX_DOUBLINGS` squarings or a power grew beyond :data:`DOUBLING_GROWTH` (the caller then
    decides with the eigenvalues).
    """
    P = a
    with np.errstate(over="ignore", invalid="ignore"):
        for j in range(MAX_DOUBLINGS):
            nrm = frobenius(P)
            if nrm < 1.0:
                return nrm ** (0.5**j)
            if not nrm < DOUBLING_GROWTH:  # also catches NaN
                return None
            P = P @ P
    return None


def closed_loop_certificate(A_cl: np.ndarray, spectrum: bool = True) -> tuple[np.ndarray | None, float]:
    """``(eigenvalues, rho)`` of a closed loop, or ``(None, bound)`` when a cheaper certificate suffices.

    With ``spectrum=False`` and ``n`` above :data:`EIG_CERTIFICATE_MAX_N`, stability is decided by
    :func:`schur_bound` (``bound < 1``), and by the eigenvalues only where it is inconclusive; otherwise
    the eigenvalues are computed and ``rho`` is their largest modulus. ``rho >= 1`` means not Schur.
    """
    if not spectrum and A_cl.shape[0] > EIG_CERTIFICATE_MAX_N:
        bound = schur_bound(A_cl)
        if bound is not None:
            return None, bound
    eig = eigenvalues(A_cl)
    return eig, float(np.max(np.abs(eig)))


def solve_symmetric(E: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Solve ``E Z = F`` for a symmetric nonsingular ``E`` (symmetric indefinite factorization, LAPACK ?sysv).

    What ``scipy.linalg.solve(E, F, assume_a="sym")`` computes, without its argument checks and
    condition estimate (a few microseconds instead of about twenty on the small ``m x m`` systems of the
    gains); a 1 x 1 ``E`` divides. Only the upper triangle of ``E`` is read.

    Raises
    ------
    numpy.linalg.LinAlgError
        If ``E`` is exactly singular.
    """
    return _solve_by(sla.lapack.dsysv, "dsysv", E, F)


def solve_general(G: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Solve ``G Z = F`` for a square nonsingular ``G`` (LU with partial pivoting, LAPACK ?gesv).

    The LU solve ``numpy.linalg.solve(G, F)`` makes (here by scipy's LAPACK), without its wrapper's type
    dispatch (the loop's saddle step solves two of these small systems at every iterate); a 1 x 1 ``G``
    divides.

    Raises
    ------
    numpy.linalg.LinAlgError
        If ``G`` is exactly singular.
    """
    return _solve_by(sla.lapack.dgesv, "dgesv", G, F)


def _solve_by(driver, name: str, G: np.ndarray, F: np.ndarray) -> np.ndarray:
    """``G Z = F`` by the LAPACK ``driver`` (``dsysv`` or ``dgesv``, which return ``(factor, pivots, Z,
    info)``); a 1 x 1 ``G`` divides. :class:`numpy.linalg.LinAlgError` where ``G`` is exactly singular."""
    if G.shape == (1, 1):
        if G[0, 0] == 0:
            raise np.linalg.LinAlgError("A singular matrix detected.")
        return F / G
    _, _, Z, info = driver(G, F)
    if info != 0:
        raise np.linalg.LinAlgError(f"the system is singular or invalid (LAPACK {name} info {info})")
    return Z


def solve_positive(O: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Solve ``O Z = V`` for a symmetric positive definite ``O`` (Cholesky, LAPACK ?posv).

    What ``scipy.linalg.solve(O, V, assume_a="pos")`` computes, without its argument checks; a 1 x 1
    ``O`` divides.

    Raises
    ------
    numpy.linalg.LinAlgError
        If ``O`` is not positive definite.
    """
    if O.shape == (1, 1):
        if not O[0, 0] > 0:
            raise np.linalg.LinAlgError("the matrix is not positive definite")
        return V / O
    _, Z, info = sla.lapack.dposv(O, V)
    if info != 0:
        raise np.linalg.LinAlgError(f"the matrix is not positive definite (LAPACK dposv info {info})")
    return Z


def symmetric_eig_extremes(M: np.ndarray) -> tuple[float, float]:
    """Smallest and largest eigenvalue of the symmetric part of ``M``."""
    if M.size == 0:
        return float("inf"), float("-inf")
    if M.shape == (1, 1):  # a single input: the entry itself, without eigvalsh's overhead
        v = float(M[0, 0])
        return v, v
    w = np.linalg.eigvalsh(symmetrize(M))
    return float(w[0]), float(w[-1])


def symmetric_extremes(Ms: list[np.ndarray]) -> list[tuple[float, float]]:
    """:func:`symmetric_eig_extremes` of each of the matrices ``Ms`` (all of one shape) in one batched
    eigenvalue call: the same values, bit for bit (LAPACK runs on each matrix alone), with the call's
    overhead paid once."""
    if Ms[0].size == 0 or Ms[0].shape == (1, 1):
        return [symmetric_eig_extremes(M) for M in Ms]
    S = np.stack(Ms)
    w = np.linalg.eigvalsh(0.5 * (S + S.transpose(0, 2, 1)))  # :func:`symmetrize` of each, in two operations
    return [(float(v[0]), float(v[-1])) for v in w]


def norm2_of(extremes: tuple[float, float]) -> float:
    """``||M||_2`` of a symmetric ``M`` from its extreme eigenvalues ``(lo, hi)``: ``max(-lo, hi, 0)``."""
    lo, hi = extremes
    return float(max(-lo, hi, 0.0))


def symmetric_norm2(M: np.ndarray) -> float:
    """``||M||_2`` of a symmetric matrix, as the largest eigenvalue modulus of its symmetric part.

    Equal to the largest singular value up to rounding (an eigenvalue decomposition of a symmetric
    matrix instead of an SVD; the entry itself for a 1 x 1 matrix).
    """
    return norm2_of(symmetric_eig_extremes(M))


def min_eig(M: np.ndarray) -> float:
    """Smallest eigenvalue of the symmetric part of ``M``."""
    return symmetric_eig_extremes(M)[0]


def max_eig(M: np.ndarray) -> float:
    """Largest eigenvalue of the symmetric part of ``M``."""
    return symmetric_eig_extremes(M)[1]


def stabilizability_margin(A: np.ndarray, B: np.ndarray) -> tuple[float, float]:
    """The Popov-Belevitch-Hautus margin of ``(A, B)`` and its rounding, on the balanced pencil.

    ``(A, B)`` is stabilizable when ``rank [A - lambda I, B] = n`` for every eigenvalue ``lambda`` of ``A``
    with ``|lambda| >= 1``. Scaling a column of ``B`` changes no rank, so each nonzero column is first
    scaled by a power of two (exactly) to the size of ``||A||_2``: otherwise a ``B`` small beside a large
    ``A`` (``A = diag(1e20, 0.5)``, ``B = [1 1; 1 0]``) would look rank deficient against a tolerance
    relative to ``||A||`` although every mode is controllable. The margin is the smallest
    ``sigma_min([A - lambda I, B_balanced])`` over those eigenvalues (``inf`` when there is none); its
    rounding is ``gamma_{n+m}`` times the pencil's norm, the backward error of the SVD and of forming
    ``A - lambda I``, which moves ``sigma_min`` by at most its size. The error of the computed ``lambda``
    is not in it (a defective eigenvalue's, ``eps^(1/k)`` for a Jordan block of size ``k``, has no
    first-order bound): :func:`is_stabilizable` adds a floor of ``1000 n eps ||A||`` for it.
    """
    n = A.shape[0]
    a = float(np.linalg.norm(A, 2)) if n else 0.0
    B = np.array(B, dtype=float).reshape(n, -1)
    for j in range(B.shape[1]):
        b = frobenius(B[:, j])
        if b > 0 and a > 0:
            B[:, j] *= 2.0 ** round(np.log2(a / b))
    if n == 0:
        return float("inf"), 0.0
    w = np.linalg.eigvals(A)
    unstable = np.abs(w) >= 1.0
    if not unstable.any():
        return float("inf"), 0.0
    scale = max(a, float(np.linalg.norm(B, 2)) if B.size else 0.0, np.finfo(float).tiny)
    sigma = min(
        float(np.linalg.svd(np.hstack([A - lam * np.eye(n), B.astype(complex)]), compute_uv=False)[-1])
        for lam in w[unstable]
    )
    rounding = gamma(n + B.shape[1]) * scale
    return sigma, rounding


def is_stabilizable(A: np.ndarray, B: np.ndarray, *, rtol: float | None = None) -> bool:
    """Popov-Belevitch-Hautus test: is ``(A, B)`` stabilizable?

    The margin of :func:`stabilizability_margin` (``B``'s columns balanced to ``||A||``) against
    ``rtol`` times the scale of the balanced pencil (default ``1000 n eps``), or against its rounding
    where that is larger, so that an uncontrollable mode perturbed by rounding (of the matrices'
    entries, not only of the test) still counts as uncontrollable.
    """
    n = A.shape[0]
    if n == 0:
        return True
    sigma, rounding = stabilizability_margin(A, B)
    if not np.isfinite(sigma):
        return True
    scale = max(float(np.linalg.norm(A, 2)), np.finfo(float).tiny)
    tol = (1e3 * n * EPS if rtol is None else rtol) * scale
    return bool(sigma > max(tol, rounding))


def gamma(k: int) -> float:
    """``gamma_k = k eps / (1 - k eps)``: the relative rounding of an inner product of length ``k``
    (Higham, *Accuracy and Stability of Numerical Algorithms*, eq. 3.5)."""
    return k * EPS / (1.0 - k * EPS)


#: the three verdicts on a margin computed in floating point
HOLDS, FAILS, UNRESOLVED = "holds", "fails", "not resolved at this scale"


@dataclass(frozen=True)
class Margin:
    """A computed margin (an eigenvalue that must be positive) and a bound on its rounding.

    ``verdict`` is :data:`HOLDS` when ``value > rounding`` (the exact margin is positive, to first order
    in ``eps``), :data:`FAILS` when ``value < -rounding`` and :data:`UNRESOLVED` otherwise: the sign is
    within what the computation can resolve at this scale.
    """

    value: float
    rounding: float

    @property
    def verdict(self) -> str:
        """:data:`HOLDS`, :data:`FAILS` or :data:`UNRESOLVED`."""
        if not np.isfinite(self.rounding):
            return UNRESOLVED
        if self.value > self.rounding:
            return HOLDS
        return FAILS if self.value < -self.rounding else UNRESOLVED

    def __str__(self) -> str:
        return f"{self.value:.6g} (rounding {self.rounding:.2g})"


def combined_verdict(*margins: Margin) -> str:
    """The verdict on "every margin is positive": fails if one fails, holds if all hold, else unresolved."""
    verdicts = [m.verdict for m in margins]
    if FAILS in verdicts:
        return FAILS
    return HOLDS if all(v == HOLDS for v in verdicts) else UNRESOLVED


def stein_residual_bound(
    A_cl: np.ndarray, A_terms: np.ndarray, M: np.ndarray, M_terms: np.ndarray, X: np.ndarray
) -> np.ndarray:
    """An entrywise bound on the true residual of ``X = A_cl' X A_cl + M`` at a computed ``X``.

    ``|A_cl' X A_cl + M - X| + gamma_{2n+2} (A_terms' |X| |A_cl| + M_terms + |X|)``: the residual computed
    in double plus that computation's rounding, ``A_terms`` and ``M_terms`` the entrywise sizes of the
    terms ``A_cl`` and ``M`` were formed from. At the gains of a Riccati solution this bounds the Riccati
    residual, whose image under the inverse Stein operator is the solution's error (first order).
    """
    n = X.shape[0]
    residual = np.abs(A_cl.T @ X @ A_cl + M - X)
    terms = A_terms.T @ np.abs(X) @ np.abs(A_cl) + M_terms + np.abs(X)
    return symmetrize(residual + gamma(2 * n + 2) * terms)


def congruence_majorant(A_cl: np.ndarray, E: np.ndarray) -> np.ndarray | None:
    """``Z = A_cl' Z A_cl + diag(d)``, with ``|v' W' dX W v| <= v' W' Z W v`` for every ``W`` and ``v``.

    Here ``dX = sum_k A_cl'^k D A_cl^k`` and ``|D| <= E`` entrywise. For a positive ``s``, ``|u' D u| <=
    u' diag(d) u`` with ``d_i = (E s)_i / s_i`` (``2|u_i u_j| <= (s_j/s_i) u_i^2 + (s_i/s_j) u_j^2``): the
    error of a solution in the directions ``W`` that a margin reads, which is far below ``||W||^2 ||dX||``
    when ``X`` is badly scaled. ``s_i = E_ii^{-1/2}`` makes ``d`` about ``n diag(E)`` where ``E`` is
    dominated by its diagonal's geometric means. None where ``A_cl`` is not stable.
    """
    D = _majorant_weights(E)
    # the doubling without the residual check of :func:`_stein_doubling`: its rounding, about ``growth^2 eps``
    # of ``Z``, is immaterial to a bound on a first-order error
    out = _stein_sum(A_cl.T, D)
    if out is not None:
        return out[0]
    return _majorant_by_bartels_stewart(A_cl, D)


def _majorant_weights(E: np.ndarray) -> np.ndarray:
    """``diag(d)``, ``d_i = (E s)_i / s_i`` with ``s_i = E_ii^{-1/2}``: the right side of
    :func:`congruence_majorant`'s equation."""
    diag = np.diag(E)
    s = 1.0 / np.sqrt(np.maximum(diag, np.finfo(float).tiny * max(float(diag.max()), 1.0)))
    return np.diag((E @ s) / s)


def _majorant_by_bartels_stewart(A_cl: np.ndarray, D: np.ndarray) -> np.ndarray | None:
    try:
        return _solve_stein_bartels_stewart(A_cl.T, D)
    except NotStabilizingError:
        return None


def state_matrix_and_majorant(
    A_cl: np.ndarray, Sigma: np.ndarray, E: np.ndarray
) -> tuple[np.ndarray, np.ndarray | None]:
    """``Y = A_cl Y A_cl' + Sigma`` and :func:`congruence_majorant` ``(A_cl, E)`` from one set of squarings.

    ``Y`` is :func:`solve_state_lyapunov`'s, bit for bit (its residual checked as there); the majorant
    ``Z = A_cl' Z A_cl + diag(d)`` is summed from the same powers of ``A_cl`` (:func:`_stein_sum`'s
    ``dual``), a third fewer products than its own solve. Where the doubling gives no certificate, each
    is solved as alone.
    """
    out = squared_state_matrix(A_cl, Sigma, E)
    if out is None:
        return solve_state_lyapunov(A_cl, Sigma), _majorant_by_bartels_stewart(A_cl, _majorant_weights(E))
    return out


def squared_state_matrix(
    A_cl: np.ndarray, Sigma: np.ndarray, E: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray | None] | None:
    """``Y = A_cl Y A_cl' + Sigma`` and, with ``E``, :func:`congruence_majorant` ``(A_cl, E)``, by squarings
    alone (:func:`_stein_sum`, ``Y`` residual-checked as in :func:`solve_state_lyapunov`); None where they
    give no certificate that ``A_cl`` is Schur. A returned pair certifies it: ``||A_cl^(2^j)||_F < 1``.
    """
    out = _stein_sum(A_cl, Sigma, dual=None if E is None else _majorant_weights(E))
    if out is None:
        return None
    Y, _, growth, Z = out
    return _checked_sum(A_cl, Sigma, Y, growth), Z


def trace_rounding(X: np.ndarray, Sigma: np.ndarray) -> float:
    """What rounding can change in ``Tr(X Sigma)``: ``64 eps sum_ij |X_ij| |Sigma_ij|``.

    Line searches on the value ``f = Tr(X Sigma)`` tolerate this much: a decrease (or
    increase) smaller than it is below what the computed ``X`` resolves.
    """
    return 64 * EPS * float(np.sum(np.abs(X) * np.abs(Sigma)))


def term_magnitude(*factors: np.ndarray) -> float:
    """The size of the terms that a product of matrices sums.

    ``term_magnitude(F1, F2, F3) = || |F1| |F2| |F3| ||_F`` with ``|F|`` the entrywise absolute values.
    The rounding error of a computed product is at most a small multiple of ``eps`` times this
    (entry by entry, ``|fl(F1 F2) - F1 F2| <= n eps |F1| |F2|``), whatever cancels in the sum. Scaled
    by it, a residual's rounding floor is a few ``eps`` on every game, however its matrices are
    scaled: the stopping rules of the loop and the followers use it.
    """
    out = np.abs(factors[0])
    for F in factors[1:]:
        out = out @ np.abs(F)
    return frobenius(out)
