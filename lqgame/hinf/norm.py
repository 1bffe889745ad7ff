"""The H-infinity norm of a stable discrete-time system, by the level-set method.

For ``x(k+1) = A x(k) + B w(k)``, ``z(k) = C x(k) + D w(k)`` with ``A`` Schur, the
transfer matrix is ``G(z) = C (z I - A)^{-1} B + D`` and its H-infinity norm is

    ``||G||_inf = sup_{theta in [0, pi]} sigma_max(G(e^{i theta}))``

(the system is real, so ``[0, pi]`` covers the unit circle). It is computed here without
any Riccati equation, so that it can check controllers designed from the game's Riccati
equation: a level ``gamma`` is a singular value of ``G(e^{i theta})`` exactly when
``e^{i theta}`` is an eigenvalue of a symplectic pencil built from ``(A, B, C, D, gamma)``
(:func:`_level_pencil`), and the level-set iteration of Boyd-Balakrishnan and
Bruinsma-Steinbuch, in its discrete-time form, raises a lower bound through the midpoints
of the frequency intervals where ``sigma_max`` exceeds the level until a level just above
the lower bound has no unit-circle eigenvalue: then it is an upper bound.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.optimize import minimize_scalar

from ..errors import InvalidGameError, InvalidOptionError, NotStabilizingError
from ..game import as_matrix
from ..linalg import EPS, solve_value_lyapunov

__all__ = ["HinfNorm", "frequency_response_sigma_max", "hinf_norm"]

#: the smallest ``rtol`` accepted: below it the test level ``(1 + rtol/2) lower`` rounds to ``lower``
MIN_RTOL = 1e-14
#: a pencil eigenvalue whose modulus is within this of 1 always counts as on the unit circle: repeated
#: crossings (computed as close eigenvalues that can mimic a mirror pair) are never lost, and a pair this
#: close to the circle (a level within rounding of a sharp peak) is settled by evaluating sigma_max
CIRCLE_ATOL = math.sqrt(EPS)
#: eigenvalues with ``|log |lambda|| `` beyond this are never on the circle (the pairing test below)
CIRCLE_WINDOW = 0.1
#: the poles of ``A`` nearest the unit circle whose angles start the lower bound
START_POLES = 8
#: coarse grid for the fallback when no evaluated frequency reaches ``sigma_max(D)``
FALLBACK_GRID = 64


@dataclass(frozen=True)
class HinfNorm:
    """The H-infinity norm of a discrete-time system with its certificate.

    Attributes
    ----------
    norm : float
        The estimate of ``||G||_inf``: equal to ``lower``, a value that ``sigma_max`` attains.
    peak_frequency : float
        A frequency ``theta`` in ``[0, pi]`` (radians per sample) with
        ``sigma_max(G(e^{i theta})) = lower``.
    lower, upper : float
        The bracket ``lower <= ||G||_inf <= upper``: ``lower`` is attained at ``peak_frequency``,
        ``upper`` is a level above which ``sigma_max`` was shown never to rise (the pencil has no
        unit-circle eigenvalue there, or only crossings that a local search refuted), ``inf``
        when no level was certified within ``max_iter``.
    iterations : int
        Number of levels tested (one generalized eigenvalue problem each).
    converged : bool
        Whether ``upper - lower <= rtol * upper`` was reached; when False, the result is not a
        certified norm and ``reason`` says why.
    reason : str
        Why the iteration stopped.
    """

    norm: float
    peak_frequency: float
    lower: float
    upper: float
    iterations: int
    converged: bool
    reason: str


@dataclass(frozen=True)
class _FrequencyResponse:
    """``G(e^{i theta})`` through the complex Schur form ``A = U T U^H``.

    ``(z I - A)^{-1} B = U (z I - T)^{-1} U^H B``: a triangular solve, ``O(n^2 m)``, per
    frequency after one ``O(n^3)`` factorization, which also gives the poles ``diag(T)``.
    One step of iterative refinement against the original ``A`` (residual
    ``B - (z I - A) X``) makes the solve backward stable for ``A`` itself rather than for its
    Schur form, whose backward error is larger: near a pole close to the unit circle the
    response amplifies that error by ``||(z I - A)^{-1}||``.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    T: np.ndarray
    U: np.ndarray

    @classmethod
    def of(cls, A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray) -> _FrequencyResponse:
        T, U = sla.schur(A, output="complex")
        return cls(A=A, B=B, C=C, D=D, T=T, U=U)

    @property
    def poles(self) -> np.ndarray:
        return np.diag(self.T)

    def resolvent_times_B(self, theta: float) -> np.ndarray | None:
        """``(e^{i theta} I - A)^{-1} B``, or None when ``e^{i theta}`` is an eigenvalue of the Schur form."""
        z = np.exp(1j * theta)
        shifted = z * np.eye(self.T.shape[0]) - self.T
        if not np.all(np.diag(shifted) != 0):
            return None
        Uh = self.U.conj().T
        X = self.U @ sla.solve_triangular(shifted, Uh @ self.B, check_finite=False)
        residual = self.B - (z * X - self.A @ X)
        return X + self.U @ sla.solve_triangular(shifted, Uh @ residual, check_finite=False)

    def sigma_max(self, theta: float) -> float:
        """``sigma_max(G(e^{i theta}))``; ``inf`` when ``e^{i theta}`` is a pole."""
        X = self.resolvent_times_B(theta)
        if X is None:
            return math.inf
        return float(np.linalg.svd(self.C @ X + self.D, compute_uv=False)[0])


def _validated_system(A, B, C, D) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Finite real matrices of matching shapes; ``D = None`` is the zero matrix."""
    A = as_matrix("A", A)
    n = A.shape[0]
    if n == 0 or A.shape != (n, n):
        raise InvalidGameError(f"A: expected a non-empty square matrix; found shape {A.shape}")
    B = as_matrix("B", B)
    if B.shape[0] != n or B.shape[1] == 0:
        raise InvalidGameError(f"B: expected shape ({n}, m) with m >= 1 (rows of A); found shape {B.shape}")
    C = as_matrix("C", C)
    if C.shape[1] != n or C.shape[0] == 0:
        raise InvalidGameError(
            f"C: expected shape (p, {n}) with p >= 1 (columns of A); found shape {C.shape}"
        )
    expected = (C.shape[0], B.shape[1])
    D = np.zeros(expected) if D is None else as_matrix("D", D)
    if D.shape != expected:
        raise InvalidGameError(
            f"D: expected shape {expected} (rows of C, columns of B); found shape {D.shape}"
        )
    return A, B, C, D


def _balanced(A, B, C, D) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(S^{-1} A S, S^{-1} B, C S, D)`` with ``S`` the diagonal balancing of ``A``: the same ``G``.

    ``S`` has powers of 2 on its diagonal (``scipy.linalg.matrix_balance``), so the change of
    coordinates is exact in floating point; it makes the rows and columns of ``A`` comparable in
    norm. Without it, on states scaled over six orders of magnitude with poles ``1e-5`` from the
    circle, the Schur-form evaluation of the response lost four digits.
    """
    _, (scale, _) = sla.matrix_balance(A, permute=False, separate=True)
    return (A / scale[:, None]) * scale[None, :], B / scale[:, None], C * scale[None, :], D


def _check_options(rtol, max_iter) -> None:
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float, np.floating, np.integer)):
        raise InvalidOptionError(f"rtol: expected a number in [{MIN_RTOL:g}, 1); found {rtol!r}")
    if not MIN_RTOL <= rtol < 1:
        raise InvalidOptionError(f"rtol: expected a number in [{MIN_RTOL:g}, 1); found {rtol!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise InvalidOptionError(f"max_iter: expected a positive integer; found {max_iter!r}")


def _level_pencil(A, B, C, D, gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """The ``2n x 2n`` pencil ``z E - F``: its unit-circle eigenvalues are where some singular value is gamma.

    With ``G~(z) = G(1/z)'`` (``= G(z)^H`` on the unit circle), ``gamma`` is a singular value of
    ``G(z)`` exactly when ``G(z) w = gamma v`` and ``G~(z) v = gamma w`` for some ``(w, v) != 0``.
    Writing ``x = (z I - A)^{-1} B w`` and ``y = (I - z A')^{-1} C' v`` (so that
    ``G~(z) v = z B' y + D' v``), that is the extended pencil, in ``(x, y, w, v)``,

        ``z x = A x + B w``,   ``z A' y = y - C' v``,   ``0 = C x + D w - gamma v``,
        ``z B' y = gamma w - D' v``,

    whose ``w, v`` columns do not involve ``z``. When ``gamma`` is not a singular value of ``D``
    those columns ``F2`` have full rank, and the orthonormal basis ``N`` of their left null space
    (a QR factorization) deflates the extended pencil to ``z N'E1 - N'F1`` of order ``2n`` with the
    same finite eigenvalues. They come in pairs ``(z, 1/conj(z))``, and on the unit circle they are
    the frequencies where some singular value of ``G`` equals ``gamma``. The system is first
    scaled to level 1 and ``||B|| = ||C||`` (``G / gamma`` is unchanged) so that the blocks of the
    pencil are of comparable size.
    """
    n, m = B.shape
    p = C.shape[0]
    nb, nc = np.linalg.norm(B), np.linalg.norm(C)
    balance = math.sqrt(nc / nb) if nb > 0 and nc > 0 else 1.0
    Bs, Cs, Ds = B * (balance / math.sqrt(gamma)), C / (balance * math.sqrt(gamma)), D / gamma
    size = 2 * n + m + p
    E = np.zeros((size, 2 * n))
    F = np.zeros((size, size))
    E[:n, :n] = np.eye(n)
    E[n : 2 * n, n:] = A.T
    E[2 * n + p :, n:] = Bs.T
    F[:n, :n] = A
    F[:n, 2 * n : 2 * n + m] = Bs
    F[n : 2 * n, n : 2 * n] = np.eye(n)
    F[n : 2 * n, 2 * n + m :] = -Cs.T
    F[2 * n : 2 * n + p, :n] = -Cs
    F[2 * n : 2 * n + p, 2 * n : 2 * n + m] = -Ds
    F[2 * n : 2 * n + p, 2 * n + m :] = np.eye(p)
    F[2 * n + p :, 2 * n : 2 * n + m] = np.eye(m)
    F[2 * n + p :, 2 * n + m :] = -Ds.T
    Q, _ = sla.qr(F[:, 2 * n :], mode="full", check_finite=False)
    N = Q[:, m + p :]
    return N.T @ E, N.T @ F[:, : 2 * n]


def _on_unit_circle(eigenvalues: np.ndarray) -> np.ndarray:
    """Which eigenvalues of a symplectic pencil lie on the unit circle, by their pairing.

    Off the circle the exact eigenvalues come in distinct pairs ``(z, 1/conj(z))``; on it each is
    its own partner. Rounding moves a unit-circle eigenvalue off the circle by an amount that no
    fixed tolerance bounds (it grows with the eigenvalue's condition), but it creates no partner.
    So ``z`` counts as on the circle when it is nearer to its mirror image ``1/conj(z)`` than any
    other eigenvalue is, or when ``||z| - 1| <= CIRCLE_ATOL``. A pair close to the circle (a
    pole of ``A`` near it that is uncontrollable or unobservable, or a level just above a peak) is
    recognized by its partner. A false positive costs a frequency evaluation, never a wrong bound.
    """
    finite = np.isfinite(eigenvalues) & (eigenvalues != 0)
    lam = eigenvalues[finite]
    modulus = np.abs(lam)
    near = np.flatnonzero(np.abs(np.log(modulus)) <= CIRCLE_WINDOW)
    on = np.zeros(lam.shape, dtype=bool)
    if near.size:
        mirror = lam[near] / modulus[near] ** 2  # 1 / conj(z)
        distances = np.abs(lam[None, :] - mirror[:, None])
        own = distances[np.arange(near.size), near].copy()
        distances[np.arange(near.size), near] = np.inf
        other = distances.min(axis=1) if lam.size > 1 else np.full(near.size, np.inf)
        on[near] = (own <= other) | (np.abs(modulus[near] - 1) <= CIRCLE_ATOL)
    mask = np.zeros(eigenvalues.shape, dtype=bool)
    mask[np.flatnonzero(finite)[on]] = True
    return mask


def _level_crossings(A, B, C, D, gamma: float) -> np.ndarray:
    """Sorted frequencies in ``[0, pi]`` where some singular value of ``G`` equals ``gamma``."""
    E, F = _level_pencil(A, B, C, D, gamma)
    alpha, beta = sla.eigvals(F, E, homogeneous_eigvals=True, check_finite=False)
    # infinite eigenvalues (beta = 0, or so small that alpha / beta overflows) are not on the circle
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        lam = np.where(beta != 0, alpha / np.where(beta != 0, beta, 1), np.inf)
    lam = lam[_on_unit_circle(lam)]
    return np.sort(np.abs(np.angle(lam[lam.imag >= 0])))


def _best_of(response: _FrequencyResponse, thetas) -> tuple[float, float]:
    """The largest ``sigma_max`` over the frequencies ``thetas``, and where it is attained."""
    values = [response.sigma_max(float(t)) for t in thetas]
    k = int(np.argmax(values))
    return values[k], float(thetas[k])


def _bounded_max(response: _FrequencyResponse, lo: float, hi: float) -> tuple[float, float]:
    """A local maximum of ``sigma_max`` on ``[lo, hi]`` by a bounded scalar search, and where it is."""
    out = minimize_scalar(
        lambda t: -response.sigma_max(t), bounds=(lo, hi), method="bounded", options={"xatol": 1e-14}
    )
    return -float(out.fun), float(out.x)


def _local_peak(response: _FrequencyResponse, points: np.ndarray) -> tuple[float, float]:
    """The best local maximum of ``sigma_max`` on the intervals between ``0``, ``points`` and ``pi``.

    Used when the midpoints of the crossing intervals do not exceed the level: the crossings were
    then either spurious (pairs just off the circle) or located too coarsely to put a midpoint
    inside a narrow peak; a bounded scalar search on each interval settles which.
    """
    edges = np.unique(np.concatenate(([0.0], points, [math.pi])))
    return max(_bounded_max(response, lo, hi) for lo, hi in itertools.pairwise(edges))


def _starting_bound(response: _FrequencyResponse) -> tuple[float, float]:
    """``sigma_max`` at ``0``, ``pi`` and the angles of the poles nearest the unit circle."""
    poles = response.poles
    nearest = poles[np.argsort(-np.abs(poles))[:START_POLES]]
    thetas = np.concatenate(([0.0, math.pi], np.abs(np.angle(nearest))))
    return _best_of(response, thetas)


def _h2_floor(A, B, C) -> float:
    """``||G||_2 / sqrt(min(m, p))``, a lower bound on ``||G||_inf`` for strictly proper ``G``.

    ``||G||_2^2 = Tr(B' W B)`` with ``W = A' W A + C' C`` equals the mean over the circle of
    ``||G||_F^2 <= min(m, p) sigma_max^2``. Used only when ``sigma_max`` vanished at every
    starting frequency and ``D = 0``: it is then a positive level below the norm, or 0 when
    ``G = 0``.
    """
    W = solve_value_lyapunov(A, C.T @ C)
    return math.sqrt(max(float(np.trace(B.T @ W @ B)), 0.0) / min(B.shape[1], C.shape[0]))


def _result(lower, theta, upper, iterations, converged, reason) -> HinfNorm:
    return HinfNorm(
        norm=float(lower),
        peak_frequency=float(theta),
        lower=float(lower),
        upper=float(upper),
        iterations=int(iterations),
        converged=bool(converged),
        reason=reason,
    )


def _system_matrices(system) -> tuple:
    """``(A, B, C, D)`` of a discrete-time system object (``control.StateSpace``, a
    :class:`~lqgame.hinf.plant.Realization`); a continuous-time one is refused."""
    dt = getattr(system, "dt", None)
    if dt is False or (isinstance(dt, (int, float)) and not isinstance(dt, bool) and dt == 0):
        raise InvalidOptionError(
            "A: expected a discrete-time system; found dt = 0, a continuous-time system: sample it first "
            "(e.g. control.sample_system(sys, Ts)), or use control.linfnorm for the continuous-time norm"
        )
    return tuple(np.asarray(getattr(system, k), dtype=float) for k in ("A", "B", "C", "D"))


def hinf_norm(A, B=None, C=None, D=None, *, rtol: float = 1e-10, max_iter: int = 50) -> HinfNorm:
    """H-infinity norm ``sup_theta sigma_max(C (e^{i theta} I - A)^{-1} B + D)`` of a stable discrete system.

    Parameters
    ----------
    A : (n, n) array_like, or a system
        State matrix; must be Schur (spectral radius below 1). Or, with ``B``, ``C``, ``D`` omitted,
        a discrete-time system with attributes ``A, B, C, D`` and ``dt`` (a ``control.StateSpace``
        with ``dt > 0`` or ``True``, or a :class:`~lqgame.hinf.plant.Realization`): its matrices.
    B : (n, m) array_like
        Input matrix of ``x(k+1) = A x(k) + B w(k)``.
    C : (p, n) array_like
        Output matrix of ``z(k) = C x(k) + D w(k)``.
    D : (p, m) array_like, optional
        Feedthrough; zero by default.
    rtol : float
        Relative width of the returned bracket: ``upper - lower <= rtol * upper``; in ``[1e-14, 1)``.
    max_iter : int
        Most levels to test (each one generalized eigenvalue problem of order ``2n``).

    Returns
    -------
    HinfNorm
        ``norm`` (``= lower``, attained at ``peak_frequency``), the bracket ``[lower, upper]``,
        the number of levels tested, and whether it converged.

    Raises
    ------
    InvalidGameError
        A matrix of the wrong shape or with non-finite entries, naming it.
    InvalidOptionError
        ``rtol`` or ``max_iter`` out of range, or a continuous-time system (``dt = 0``).
    NotStabilizingError
        ``A`` is not Schur: the norm is infinite.

    Notes
    -----
    The level-set iteration: start from ``lower = max sigma_max`` over ``theta = 0, pi`` and the
    angles of the poles nearest the unit circle (and at least ``sigma_max(D)``, a lower bound by
    the maximum modulus principle since ``D = G(inf)``). Test the level
    ``gamma = (1 + rtol/2) lower`` (always above ``sigma_max(D)``): the unit-circle eigenvalues
    of the pencil of :func:`_level_pencil` are the frequencies where a singular value of ``G``
    crosses ``gamma``. If there are none, ``sigma_max < gamma`` everywhere (it is below
    ``gamma`` at ``theta = 0``) and ``[lower, gamma]`` is the bracket. Otherwise ``sigma_max``
    exceeds ``gamma`` on some intervals between consecutive crossings; the largest ``sigma_max``
    at their midpoints becomes the new ``lower`` (at least ``gamma``), and the convergence is
    quadratic. If no midpoint exceeds ``gamma``, a bounded local search on each interval
    decides between spurious crossings (then ``gamma`` is the upper bound) and a narrow peak.

    Examples
    --------
    ``G(z) = 1 / (z - 0.5)`` peaks at ``theta = 0`` with ``|G(1)| = 2``:

    >>> from lqgame.hinf.norm import hinf_norm
    >>> h = hinf_norm([[0.5]], [[1.0]], [[1.0]])
    >>> bool(abs(h.norm - 2.0) <= 1e-10 * 2.0), h.peak_frequency, h.upper - h.lower <= 1e-10 * h.upper
    (True, 0.0, True)
    """
    if B is None and C is None and D is None and hasattr(A, "A") and hasattr(A, "B"):
        A, B, C, D = _system_matrices(A)
    A, B, C, D = _balanced(*_validated_system(A, B, C, D))
    _check_options(rtol, max_iter)
    response = _FrequencyResponse.of(A, B, C, D)
    rho = float(np.max(np.abs(response.poles)))
    if not rho < 1:
        raise NotStabilizingError(
            f"A: expected a Schur matrix (spectral radius < 1; otherwise the H-infinity norm is "
            f"infinite); found spectral radius {rho:.6g}"
        )
    sigma_d = float(np.linalg.svd(D, compute_uv=False)[0])
    lower, theta = _starting_bound(response)
    floor = sigma_d
    if max(lower, floor) == 0:
        floor = _h2_floor(A, B, C)
        if floor == 0:
            return _result(0.0, 0.0, 0.0, 0, True, "G = 0: every Markov parameter vanishes (H2 norm 0)")
    for iteration in range(1, max_iter + 1):
        gamma = (1 + 0.5 * rtol) * max(lower, floor)
        points = _level_crossings(A, B, C, D, gamma)
        if points.size:
            value, at = _best_of(response, 0.5 * (points[:-1] + points[1:]) if points.size > 1 else points)
            if value < gamma:
                value, at = max((value, at), _local_peak(response, points))
            if value > lower:
                lower, theta = value, at
            if value >= gamma:
                continue
            reason = "the crossings at the level were spurious: sigma_max stays below it between them"
        else:
            reason = "no unit-circle eigenvalue at the level: sigma_max stays below it"
        return _finish(response, lower, theta, gamma, iteration, rtol, reason)
    return _result(
        lower, theta, math.inf, max_iter, False, f"max_iter={max_iter} levels tested without a bound"
    )


def _finish(response, lower, theta, gamma, iteration, rtol, reason) -> HinfNorm:
    """The bracket ``[lower, gamma]``; when ``gamma`` came from ``sigma_max(D)`` and no frequency
    reached it yet, a coarse grid and a local search find one (the response is then flat within ``rtol``)."""
    if gamma - lower > rtol * gamma:
        grid = np.linspace(0.0, math.pi, FALLBACK_GRID + 1)
        value, at = _best_of(response, grid)
        step = grid[1]
        value, at = max((value, at), _bounded_max(response, max(at - step, 0.0), min(at + step, math.pi)))
        if value > lower:
            lower, theta = value, at
    if gamma - lower > rtol * gamma:
        return _result(
            lower, theta, gamma, iteration, False, f"{reason}; no frequency found within rtol of it"
        )
    return _result(lower, theta, gamma, iteration, True, reason)


def frequency_response_sigma_max(A, B, C, D, theta) -> np.ndarray:
    """``sigma_max(C (e^{i theta} I - A)^{-1} B + D)`` at each frequency of ``theta``.

    Parameters
    ----------
    A, B, C : array_like
        ``(n, n)``, ``(n, m)``, ``(p, n)``; ``A`` need not be Schur.
    D : (p, m) array_like or None
        Feedthrough; ``None`` is zero.
    theta : float or array_like
        Frequencies in radians per sample.

    Returns
    -------
    ndarray
        ``sigma_max`` with the shape of ``theta``; ``inf`` where ``e^{i theta}`` is an eigenvalue of ``A``.
    """
    A, B, C, D = _validated_system(A, B, C, D)
    try:
        thetas = np.asarray(theta, dtype=float)
    except (TypeError, ValueError):
        raise InvalidOptionError(
            f"theta: expected real frequencies (radians per sample); found {theta!r}"
        ) from None
    if not np.all(np.isfinite(thetas)):
        raise InvalidOptionError(
            f"theta: expected finite frequencies; found {thetas[~np.isfinite(thetas)][:3]}"
        )
    response = _FrequencyResponse.of(*_balanced(A, B, C, D))
    return np.array([response.sigma_max(float(t)) for t in thetas.ravel()]).reshape(thetas.shape)
