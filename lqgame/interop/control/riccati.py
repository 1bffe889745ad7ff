"""A drop-in for ``control.dare``: the same signature and return values, every answer certified.

``dare(A, B, Q, R, S, E)`` solves python-control's discrete-time algebraic Riccati equation

    A'XA - E'XE - (A'XB + S)(B'XB + R)^{-1}(B'XA + S') + Q = 0

for its stabilizing solution ``X`` (the generalized eigenvalues of ``(A - BG, E)`` inside the unit
circle) and returns ``X``, those eigenvalues and ``G = (B'XB + R)^{-1}(B'XA + S')`` as
``control.dare`` does. lqgame solves it as a zero-sum game:

- ``R`` positive definite is LQR, the game whose maximizer cannot act (its input matrix is zero);
  ``R`` negative definite is the game whose minimizer cannot act;
- ``R`` indefinite is a game after a change of the input coordinates ``v = T [u; w]``: ``T`` a
  permutation when ``R`` is block diagonal with a positive and a negative definite block up to the
  order of the inputs (the stacked game structure ``blkdiag(Ru, -Rw)``; exact), otherwise the
  eigenvectors of ``R`` (the game of ``R``'s positive and negative eigenvalues);
- ``E`` nonsingular is reduced to ``E = I``: with ``A~ = E^{-1} A``, ``B~ = E^{-1} B`` and
  ``Y = E'XE`` the equation is the standard one in ``Y``, with the same gain and closed-loop
  eigenvalues; ``cond(E)`` is reported, and the answer is certified on the original equation.

The answer is certified whatever solved it (:func:`certificate`): its relative residual in the
original equation is at most lqgame's acceptance ``RESIDUAL_RTOL``, the closed loop is Schur stable,
and Kantorovich's ``h`` for Newton's method from it is below 1/2, so that the exact solution nearby
is the stabilizing one. With ``method="scipy"`` or ``method="slycot"`` python-control's backend
solves the equation too; where both answers are certified, the smaller residual decides which is
returned.
:func:`solve_dare` returns the certificate with the answer; ``dare`` returns python-control's three
values. Only the stabilizing solution is computed: ``stabilizing=False`` is refused, and so is an
equation without a stabilizing solution.
"""

from __future__ import annotations

import functools
import warnings
from typing import Any, NamedTuple

import numpy as np
import scipy.linalg as sla

from ...errors import AssumptionError, InvalidGameError, NotStabilizingError, count_of
from ...game import SYMMETRY_RTOL, LQGame, as_matrix
from ...linalg import EPS, solve_value_lyapunov, symmetrize, term_magnitude
from ...riccati import RESIDUAL_RTOL
from .errors import ArgumentError, BackendError, DimensionError, NoStabilizingSolutionError, control_error
from .games import ZERO_EPS, CertifiedDARE, certified_dare

__all__ = [
    "DARESolution",
    "InputSplit",
    "dare",
    "solve_dare",
    "riccati_solution",
    "certificate",
    "Certificate",
    "input_split",
    "checked_shape",
    "as_control_matrix",
    "METHODS",
    "DARE_NAMES",
]

#: ``method`` -> the solvers whose answers are certified and compared (lqgame's always)
METHODS = {None: ("lqgame",), "scipy": ("lqgame", "scipy"), "slycot": ("lqgame", "slycot")}
#: a matrix's eigenvalue counts as zero when at most this many eps times the dimension times its
#: largest eigenvalue in modulus (the floor :class:`lqgame.LQGame` applies to ``R1`` and ``R2``)
SINGULAR_EPS = 100.0
#: the rounding of the residual's terms is at most this many eps times their number (``n + m``) times
#: their size (:func:`certificate`)
ROUNDING_EPS = 4.0
#: a candidate is certified stabilizing when its stability ratio (:func:`certificate`), Kantorovich's ``h``,
#: is below this: the condition of Kantorovich's theorem for Newton's method
STABILITY_RATIO_MAX = 0.5


class DARESolution(NamedTuple):
    """The stabilizing solution of ``control.dare``'s equation and its certificate.

    The first three fields are ``X, L, G`` of ``control.dare`` (the eigenvalues renamed, as in
    :class:`~lqgame.interop.control.CertifiedDARE`).

    Attributes
    ----------
    X : (n, n) ndarray
        The stabilizing solution.
    closed_loop_eigenvalues : (n,) complex ndarray
        The (generalized, with ``E``) eigenvalues of ``(A - B G, E)``.
    G : (m, n) ndarray
        ``(B'XB + R)^{-1} (B'XA + S')``; ``u = -G x``.
    spectral_radius : float
        The largest modulus of those eigenvalues, below 1.
    residual : float
        ``||Res(X)||_F / (||Q||_F + ||A'XA||_F + ||E'XE||_F)``, at most ``RESIDUAL_RTOL``.
    error_bound : float
        A first-order bound on ``||X - X*||_2``, ``X*`` the exact solution: the residual plus the
        rounding of its terms, times the norm of the closed loop's inverse Stein operator
        (:func:`certificate`).
    stability_ratio : float
        Kantorovich's ``h`` for Newton's method from ``X``, below :data:`STABILITY_RATIO_MAX`: an
        exact solution is near and its closed loop is Schur (:func:`certificate`).
    E_condition : float
        ``cond_2(E)`` (1 without ``E``).
    inputs : {"lqr", "minimizer-free", "stacked", "rotated"}
        How the inputs became a game's (:func:`input_split`).
    solver : {"lqgame", "scipy", "slycot"}
        Whose answer this is.
    game : CertifiedDARE or None
        lqgame's certificate of the game it solved (``E^{-1}``-reduced, in the game's input
        coordinates): its saddle-point kind and Assumption 1 report; None if lqgame's solver
        failed and another's answer was certified.
    """

    X: np.ndarray
    closed_loop_eigenvalues: np.ndarray
    G: np.ndarray
    spectral_radius: float
    residual: float
    error_bound: float
    stability_ratio: float
    E_condition: float
    inputs: str
    solver: str
    game: CertifiedDARE | None


class InputSplit(NamedTuple):
    """The inputs ``v = T [u; w]`` of the game of a weight ``R``: ``T'RT = blkdiag(R1, -R2)``.

    ``R1`` (``m_u x m_u``) or ``R2`` is None where the player has no input (``R`` definite).
    """

    T: np.ndarray
    m_u: int
    R1: np.ndarray | None
    R2: np.ndarray | None
    kind: str


# ------------------------------------------------------------------------------ the arguments
def as_control_matrix(name: str, value: Any) -> np.ndarray:
    """``value`` as a finite real matrix, raised to 2-D as python-control does (``np.array(ndmin=2)``)."""
    try:
        value = np.array(value, ndmin=2)
    except (ValueError, TypeError):
        pass  # as_matrix words the error
    try:
        return as_matrix(name, value)
    except InvalidGameError as exc:
        raise control_error(ArgumentError, str(exc)) from None


def checked_shape(
    M: np.ndarray, name: str, shape: tuple[int, int], why: str, square=False, symmetric=False
) -> np.ndarray:
    """``M`` if it has ``shape`` (and is square, symmetric), else python-control's error, worded by lqgame.

    The checks and error types come in python-control's order (``_check_shape``): square
    (:class:`DimensionError`), symmetric (:class:`ArgumentError`, relative to ``||M||_F`` as
    :class:`lqgame.LQGame` tests it), then the shape (:class:`DimensionError`). Returns ``M``
    symmetrized when ``symmetric``.
    """
    if (square or symmetric) and M.shape[0] != M.shape[1]:
        raise control_error(
            DimensionError, f"{name} must be a square matrix: expected shape {shape} ({why}); found {M.shape}"
        )
    if symmetric:
        asym = float(np.linalg.norm(M - M.T))
        if asym > SYMMETRY_RTOL * float(np.linalg.norm(M)):
            raise control_error(
                ArgumentError,
                f"{name} must be a symmetric matrix: expected ||{name} - {name}'||_F <= {SYMMETRY_RTOL:g} "
                f"||{name}||_F; found ||{name} - {name}'||_F = {asym:.3g}",
            )
    if M.shape != shape:
        raise control_error(
            DimensionError,
            f"Incompatible dimensions of {name} matrix: expected shape {shape} ({why}); found {M.shape}",
        )
    return symmetrize(M) if symmetric else M


def _arguments(A, B, Q, R, S, E, names) -> tuple[np.ndarray, ...]:
    """The equation's matrices validated; ``names`` are the caller's names of ``A, B, Q, R, S, E``."""
    nA, nB, nQ, nR, nS, nE = names
    A, B, Q = as_control_matrix(nA, A), as_control_matrix(nB, B), as_control_matrix(nQ, Q)
    n, m = A.shape[0], B.shape[1]
    R = np.eye(m) if R is None else as_control_matrix(nR, R)
    A = checked_shape(A, nA, (n, n), "the state matrix", square=True)
    B = checked_shape(B, nB, (n, m), f"{nA} is {n}x{n}")
    Q = checked_shape(Q, nQ, (n, n), f"{nA} is {n}x{n}", symmetric=True)
    R = checked_shape(R, nR, (m, m), f"{nB} has {count_of(m, 'column')}", symmetric=True)
    if E is not None:
        E = checked_shape(as_control_matrix(nE, E), nE, (n, n), f"{nA} is {n}x{n}", square=True)
    S = (
        np.zeros((n, m))
        if S is None
        else checked_shape(as_control_matrix(nS, S), nS, (n, m), f"the shape of {nB}")
    )
    return A, B, Q, R, S, E


def _method(method: Any, stabilizing: Any) -> tuple[str, ...]:
    """The solvers of ``method``; ``stabilizing`` must be True."""
    if not (isinstance(stabilizing, (bool, np.bool_)) and stabilizing):
        raise control_error(
            ArgumentError,
            f"stabilizing: expected True (lqgame computes and certifies the stabilizing solution only; the "
            f"anti-stabilizing one, whose closed loop has every eigenvalue outside the unit circle, is not "
            f"offered); found {stabilizing!r}",
        )
    if not (method is None or isinstance(method, str)) or method not in METHODS:
        raise control_error(
            ArgumentError, f"method: Unknown method {method!r}; expected None, 'slycot' or 'scipy'"
        )
    if method == "slycot":
        try:
            import slycot  # noqa: F401  (python-control's SLICOT backend, only when asked for)
        except ImportError as exc:
            raise control_error(
                BackendError, f"method: 'slycot' needs slycot; Can't find slycot module sg02ad ({exc})"
            ) from None
    return METHODS[method]


# ------------------------------------------------------------------------------- the game
def _definite(M: np.ndarray, sign: float) -> bool:
    """Whether ``sign * M`` is positive definite beyond :data:`SINGULAR_EPS` rounding."""
    w = np.linalg.eigvalsh(sign * M)
    return bool(w[0] > SINGULAR_EPS * M.shape[0] * EPS * max(abs(w[0]), abs(w[-1])))


def input_split(R: np.ndarray, name: str = "R") -> InputSplit:
    """The game's inputs of a nonsingular symmetric weight ``R`` (module notes).

    ``kind`` is ``"lqr"`` (``R`` positive definite: ``u`` is every input), ``"minimizer-free"``
    (negative definite: ``w`` is), ``"stacked"`` (``T`` a permutation: ``R`` is ``blkdiag(R1, -R2)``
    with the inputs reordered, its ``u``-``w`` block zero up to rounding) or ``"rotated"`` (``T`` the
    eigenvectors of ``R``, ``R1`` and ``-R2`` the diagonal matrices of its positive and negative
    eigenvalues).

    Raises
    ------
    ArgumentError
        ``R`` singular: lqgame's game needs definite weights.
    """
    m = R.shape[0]
    w, V = np.linalg.eigh(R)
    floor = SINGULAR_EPS * m * EPS * max(abs(w[0]), abs(w[-1]))
    if np.min(np.abs(w)) <= floor:
        raise control_error(
            ArgumentError,
            f"{name}: expected a nonsingular matrix (lqgame solves the equation as a game, whose weights are "
            f"definite); found eigenvalues {np.array2string(w, precision=3)}",
        )
    m_u = int(np.sum(w > 0))
    if m_u in (0, m):
        return InputSplit(
            np.eye(m), m_u, R if m_u else None, None if m_u else -R, "lqr" if m_u else "minimizer-free"
        )
    d = np.diag(R)
    P, N = np.flatnonzero(d > 0), np.flatnonzero(d < 0)
    if len(P) == m_u and len(N) == m - m_u:
        R1, R2 = R[np.ix_(P, P)], -R[np.ix_(N, N)]
        coupling = np.linalg.norm(R[np.ix_(P, N)], 2)
        if (
            coupling <= ZERO_EPS * m * EPS * np.linalg.norm(R, 2)
            and _definite(R1, 1.0)
            and _definite(R2, 1.0)
        ):
            return InputSplit(np.eye(m)[:, np.concatenate([P, N])], m_u, R1, R2, "stacked")
    order = np.concatenate([np.flatnonzero(w > 0), np.flatnonzero(w < 0)])
    return InputSplit(V[:, order], m_u, np.diag(w[w > 0]), -np.diag(w[w < 0]), "rotated")


def _player(Bt: np.ndarray, St: np.ndarray, cols: slice, weight: np.ndarray | None, n: int):
    """``(B_i, R_i, S_i)`` of one player in lqgame's signs; a player without inputs gets a zero column."""
    if weight is None:
        return np.zeros((n, 1)), np.eye(1), np.zeros((n, 1))
    return -Bt[:, cols], weight, St[:, cols]


def _lqgame_answer(A, B, Q, S, E, split: InputSplit) -> tuple[np.ndarray, CertifiedDARE]:
    """``X`` of the equation by lqgame's certified game solution (:func:`certified_dare`) and its certificate.

    Raises :class:`~lqgame.errors.AssumptionError` (no stabilizing solution) or ``LinAlgError``.
    """
    n = A.shape[0]
    if E is not None:  # A~ = E^{-1} A, B~ = E^{-1} B; Y = E'XE
        lu = sla.lu_factor(E)
        A, B = sla.lu_solve(lu, A), sla.lu_solve(lu, B)
    Bt, St = B @ split.T, S @ split.T
    u, w = slice(0, split.m_u), slice(split.m_u, None)
    B1, R1, S1 = _player(Bt, St, u, split.R1, n)
    B2, R2, S2 = _player(Bt, St, w, split.R2, n)
    sol = certified_dare(LQGame(A, B1, B2, Q, R1, R2, S1=S1, S2=S2), require_assumption=False)
    X = sol.X
    if E is not None:  # X = E^{-T} Y E^{-1}
        X = symmetrize(sla.lu_solve(lu, sla.lu_solve(lu, X, trans=1).T, trans=1))
    return X, sol


def _scipy_answer(A, B, Q, R, S, E) -> np.ndarray:
    """``scipy.linalg.solve_discrete_are`` (python-control's ``method="scipy"``); its warnings silenced."""
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        return sla.solve_discrete_are(A, B, Q, R, e=E, s=S)


def _slycot_answer(A, B, Q, R, S, E) -> np.ndarray:
    """SLICOT's SG02AD as python-control's ``method="slycot"`` calls it; a SLICOT warning is a failure."""
    from slycot import sg02ad  # checked importable by _method
    from slycot.exceptions import SlycotResultWarning

    n, m = B.shape
    E = np.eye(n) if E is None else E
    with warnings.catch_warnings():
        warnings.simplefilter("error", category=SlycotResultWarning)
        X = sg02ad("D", "B", "N", "U", "N", "N", "S", "R", n, m, 0, A, E, B, Q, R, S)[1]
    return np.array(X, dtype=float)


# ------------------------------------------------------------------------------ the certificate
class Certificate(NamedTuple):
    """What :func:`certificate` finds at a candidate ``X`` (module notes)."""

    G: np.ndarray
    eigenvalues: np.ndarray
    spectral_radius: float
    residual: float
    error_bound: float
    stability_ratio: float


def _residual_rounding(X, A, B, Q, R, S, E, M, N, G) -> float:
    """A bound on the rounding of the computed residual ``A'XA - E'XE - N'G + Q`` (:func:`certificate`)."""
    n, m = B.shape
    gnorm = float(np.linalg.norm(G, 2))
    terms = (
        term_magnitude(A.T, X, A)
        + (float(np.linalg.norm(X)) if E is None else term_magnitude(E.T, X, E))
        + float(np.linalg.norm(Q))
        + 2 * (term_magnitude(B.T, X, A) + float(np.linalg.norm(S))) * gnorm
        + (term_magnitude(B.T, X, B) + float(np.linalg.norm(R)) + float(np.linalg.norm(M, 2))) * gnorm**2
        + term_magnitude(N.T, G)
    )
    return ROUNDING_EPS * (n + m) * EPS * terms


def _closed_loop_bounds(X, A, B, E, M, G, A_cl, res_norm, floor) -> tuple[float, float]:
    """``(error_bound, stability_ratio)`` of a candidate whose closed loop is Schur (:func:`certificate`)."""
    n, m = B.shape
    gamma = ROUNDING_EPS * (n + m) * EPS
    if E is None:
        F, EB, inv_E, solve_E = A_cl, B, 1.0, 0.0
    else:
        F, EB = np.linalg.solve(E, A_cl), np.linalg.solve(E, B)
        inv_E, solve_E = float(np.linalg.norm(np.linalg.inv(E), 2)), gamma * float(np.linalg.cond(E))
    try:
        Y = float(np.linalg.norm(solve_value_lyapunov(F, np.eye(n)), 2))
    except (NotStabilizingError, np.linalg.LinAlgError):
        return float("inf"), float("inf")
    correction = inv_E**2 * Y * res_norm  # Newton's first-order correction of X, from the computed residual
    norm = functools.partial(np.linalg.norm, ord=2)
    M_inv, Fn = float(norm(np.linalg.inv(M))), float(norm(F))
    sensitivity = float(norm(EB @ np.linalg.solve(M, B.T))) * float(norm(A_cl))  # ||dF|| per ||dX||
    rounding = gamma * (
        float(norm(EB)) * M_inv * (float(norm(M)) * float(norm(G)) + float(norm(B)) * float(norm(X @ A)))
        + inv_E * (float(norm(A)) + float(norm(B)) * float(norm(G)))
    )
    dF = sensitivity * correction + rounding + solve_E * Fn
    return inv_E**2 * Y * (res_norm + floor), Y * (2 * Fn * dF + dF**2)


def certificate(X, A, B, Q, R, S=None, E=None) -> Certificate:
    """The gain, closed loop, residual, forward error bound and stability margin of a candidate ``X``.

    With ``M = B'XB + R``, ``N = B'XA + S'`` and ``G = M^{-1} N``:

    - the residual ``Res = A'XA - E'XE - N'G + Q`` (``E'XE = X`` without ``E``), relative to
      ``||Q||_F + ||A'XA||_F + ||E'XE||_F``;
    - the generalized eigenvalues of ``(A - BG, E)`` (by QZ, without inverting ``E``);
    - ``error_bound``, a first-order bound on ``||X - X*||_2`` (``X*`` the exact solution). The
      residual's derivative at the solution is ``D -> A_cl'DA_cl - E'DE`` (``A_cl = A - BG``), so
      ``||X - X*||_2 <= ||E^{-1}||_2^2 ||Y||_2 (||Res||_F + f)`` where ``Y = F'YF + I``,
      ``F = E^{-1} A_cl`` (``||Y||_2`` bounds the inverse Stein operator on symmetric matrices) and
      ``f`` bounds the rounding of the computed residual: ``ROUNDING_EPS (n + m) eps`` times the
      terms it sums (``|A'||X||A| + |E'||X||E| + |Q|``, the terms of ``N`` times ``2 ||G||``, those
      of ``M`` and of its backward-stable solve, ``||M||``, times ``||G||^2``, and ``|N'||G|``);
    - ``stability_ratio``, ``||Y||_2 (2 ||F||_2 dF + dF^2)``, where ``dF`` bounds how far ``F`` moves
      when ``X`` moves by Newton's first-order correction ``eta = ||E^{-1}||_2^2 ||Y||_2 ||Res||_F``:
      ``||E^{-1} B M^{-1} B'||_2 ||A_cl||_2 eta``, plus the rounding of ``G``, ``A_cl`` and ``E^{-1}``.
      It is Kantorovich's ``h = beta eta L`` for Newton's method on this equation (``beta = ||Y||``
      bounds the inverse derivative, ``L = 2 ||E^{-1} B M^{-1} B'|| ||A_cl||^2`` the derivative's
      Lipschitz constant): below 1/2 an exact solution lies within ``2 eta`` of ``X``, and every
      closed loop within that distance is Schur (``Y - F~'YF~ = I - (F~'YF~ - F'YF)`` stays positive
      definite), so the exact solution is the stabilizing one. That tells the stabilizing solution
      from one whose closed loop only rounds to inside the unit circle (a double root on the circle:
      there ``h`` is of order 1 whatever the precision). ``eta`` comes from the residual as computed;
      where that is below its rounding (``error_bound`` far above ``eta``) ``h`` is an estimate.

    Both bounds are ``inf`` when ``A_cl`` is not Schur. ``S`` is zero and ``E`` the identity when None;
    the matrices are those :func:`solve_dare` validated (2-D float arrays).

    Raises
    ------
    numpy.linalg.LinAlgError
        ``B'XB + R`` singular, or ``X`` not finite.
    """
    S = np.zeros(B.shape) if S is None else S
    X = symmetrize(X)
    XA = X @ A
    AXA, EXE = A.T @ XA, X if E is None else E.T @ X @ E
    M, N = symmetrize(B.T @ X @ B + R), B.T @ XA + S.T
    G = np.linalg.solve(M, N)
    res = symmetrize(AXA - EXE - N.T @ G + Q)
    res_norm = float(np.linalg.norm(res))
    scale = float(np.linalg.norm(Q) + np.linalg.norm(AXA) + np.linalg.norm(EXE))
    residual = res_norm / max(scale, np.finfo(float).tiny)
    A_cl = A - B @ G
    eig = np.linalg.eigvals(A_cl) if E is None else sla.eig(A_cl, E, right=False)
    rho = float(np.max(np.abs(eig)))
    if not (np.all(np.isfinite(eig)) and np.all(np.isfinite(G)) and rho < 1.0):
        return Certificate(G, eig, rho, residual, float("inf"), float("inf"))
    floor = _residual_rounding(X, A, B, Q, R, S, E, M, N, G)
    bound, ratio = _closed_loop_bounds(X, A, B, E, M, G, A_cl, res_norm, floor)
    return Certificate(G, eig, rho, residual, bound, ratio)


def _accepted(c: Certificate) -> str | None:
    """Why a candidate's certificate is refused, or None when it is certified."""
    if not (np.all(np.isfinite(c.G)) and np.isfinite(c.residual)):
        return "its gain or residual is not finite"
    if not c.spectral_radius < 1.0:
        return f"its closed loop is not Schur stable (spectral radius {c.spectral_radius:.6g})"
    if not c.residual <= RESIDUAL_RTOL:
        return f"its relative residual {c.residual:.3g} exceeds lqgame's acceptance {RESIDUAL_RTOL:g}"
    if not c.stability_ratio < STABILITY_RATIO_MAX:
        return (
            f"its closed loop (spectral radius {c.spectral_radius:.6g}) is not certified Schur stable beyond "
            f"its error: stability ratio (Kantorovich's h) {c.stability_ratio:.3g}, at least "
            f"{STABILITY_RATIO_MAX:g}; it cannot be told from a solution whose closed loop is on the unit "
            f"circle"
        )
    return None


# ----------------------------------------------------------------------------------- solving
def _condition(E: np.ndarray | None, name: str) -> float:
    """``cond_2(E)`` (1 without ``E``); a numerically singular ``E`` is refused."""
    if E is None:
        return 1.0
    cond = float(np.linalg.cond(E))
    if not cond * EPS * E.shape[0] < 1.0:
        raise control_error(
            ArgumentError,
            f"{name}: expected a nonsingular matrix (the descriptor equation is reduced by {name}^(-1)); "
            f"found condition number {cond:.3g}",
        )
    return cond


def _answers(solvers, A, B, Q, R, S, E, split: InputSplit):
    """Each solver's candidate ``X`` (or why it has none) and lqgame's game certificate."""
    game, out = None, []
    for solver in solvers:
        try:
            if solver == "lqgame":
                X, game = _lqgame_answer(A, B, Q, S, E, split)
            else:
                X = (_scipy_answer if solver == "scipy" else _slycot_answer)(A, B, Q, R, S, E)
        except (AssumptionError, np.linalg.LinAlgError, ValueError, ArithmeticError, Warning) as exc:
            out.append((solver, None, str(exc).removeprefix("certified_dare: ")))
            continue
        out.append((solver, X, None))
    return out, game


def _solve(A, B, Q, R, S, E, solvers, names) -> DARESolution:
    """:func:`solve_dare` on validated matrices."""
    cond = _condition(E, names[5])
    split = input_split(R, names[3])
    answers, game = _answers(solvers, A, B, Q, R, S, E, split)
    certified, refused = [], []
    for solver, X, why in answers:
        if X is not None:
            try:
                c = certificate(X, A, B, Q, R, S, E)
            except (np.linalg.LinAlgError, ValueError) as exc:  # B'XB + R singular, X not finite
                refused.append(f"{solver}: its certificate cannot be computed ({exc})")
                continue
            why = _accepted(c)
            if why is None:
                certified.append((c.residual, len(certified), solver, symmetrize(X), c))
                continue
        refused.append(f"{solver}: {why}")
    if not certified:
        hint = f" (E has condition number {cond:.3g})" if E is not None else ""
        raise NoStabilizingSolutionError(
            f"dare: no stabilizing solution of the Riccati equation could be certified{hint}; "
            + "; ".join(refused)
        )
    _, _, solver, X, c = min(certified)
    return DARESolution(
        X=X,
        closed_loop_eigenvalues=c.eigenvalues,
        G=c.G,
        spectral_radius=c.spectral_radius,
        residual=c.residual,
        error_bound=c.error_bound,
        stability_ratio=c.stability_ratio,
        E_condition=cond,
        inputs=split.kind,
        solver=solver,
        game=game,
    )


#: python-control's names of ``dare``'s matrices, in its order
DARE_NAMES = ("A", "B", "Q", "R", "S", "E")


def riccati_solution(A, B, Q, R, S, E, *, method=None, stabilizing=True, names=DARE_NAMES) -> DARESolution:
    """:func:`solve_dare` with the arguments named by the caller (``dlqr``, ``dlqe``) and ``stabilizing``.

    ``names`` are the caller's names of ``A, B, Q, R, S, E``, used in error messages; ``stabilizing``
    must be True (:func:`dare`).
    """
    solvers = _method(method, stabilizing)
    return _solve(*_arguments(A, B, Q, R, S, E, names), solvers, names)


def solve_dare(A, B, Q, R=None, S=None, E=None, *, method=None) -> DARESolution:
    """The stabilizing solution of ``control.dare``'s equation, certified (module notes).

    ``A'XA - E'XE - (A'XB + S)(B'XB + R)^{-1}(B'XA + S') + Q = 0`` with the eigenvalues of
    ``(A - BG, E)`` inside the unit circle, ``G = (B'XB + R)^{-1}(B'XA + S')``.

    Parameters
    ----------
    A, B, Q, R, S, E : array_like
        As for ``control.dare`` (``R`` the identity when None, ``S`` zero, ``E`` the identity);
        scalars and vectors are raised to 2-D as python-control does. ``Q`` and ``R`` symmetric,
        ``R`` nonsingular (any inertia), ``E`` nonsingular.
    method : {None, "scipy", "slycot"}
        None: lqgame's solver alone. Otherwise python-control's backend solves the equation too,
        and of the certified answers the one with the smaller residual is returned.

    Returns
    -------
    DARESolution
        ``X, closed_loop_eigenvalues, G`` first, as ``control.dare`` returns ``X, L, G``.

    Raises
    ------
    DimensionError
        A matrix of the wrong shape (python-control's ``ControlDimension``).
    ArgumentError
        ``Q`` or ``R`` not symmetric, ``R`` or ``E`` singular, entries not finite and real, an
        unknown ``method`` (python-control's ``ControlArgument``).
    BackendError
        ``method="slycot"`` without slycot (python-control's ``ControlSlycot``).
    NoStabilizingSolutionError
        No solver's answer is certified: the equation has no stabilizing solution, or none that
        could be computed to lqgame's acceptance; the message gives each solver's reason.

    Examples
    --------
    >>> sol = solve_dare([[1.2]], [[1.0]], [[1.0]], [[1.0]])  # scalar LQR: X^2 = 1.44 X + 1
    >>> sol.inputs, sol.spectral_radius < 1, sol.residual < 1e-15
    ('lqr', True, True)
    """
    return riccati_solution(A, B, Q, R, S, E, method=method)


def dare(A, B, Q, R, S=None, E=None, stabilizing=True, method=None):
    """``X, L, G = control.dare(A, B, Q, R, S, E)``, solved and certified by lqgame.

    The drop-in for python-control 0.10.2's ``dare``: the same arguments, the same three return
    values (the solution ``X``, the closed-loop eigenvalues ``L`` of ``(A - BG, E)``, the gain
    ``G = (B'XB + R)^{-1}(B'XA + S')``), and python-control's exception types. The equation is
    ``A'XA - E'XE - (A'XB + S)(B'XB + R)^{-1}(B'XA + S') + Q = 0``; :func:`solve_dare` returns the
    same answer with its certificate.

    Parameters
    ----------
    A, B, Q, R, S, E : array_like
        As for :func:`solve_dare`.
    stabilizing : bool
        Must be True: only the stabilizing solution is computed (python-control's SLICOT backend
        returns the anti-stabilizing one with False; lqgame refuses it).
    method : {None, "scipy", "slycot"}
        As for :func:`solve_dare`.

    Returns
    -------
    X : (n, n) ndarray
    L : (n,) complex ndarray
    G : (m, n) ndarray

    Raises
    ------
    ArgumentError
        Also for ``stabilizing=False``; the others as :func:`solve_dare`.

    Examples
    --------
    >>> import numpy as np
    >>> X, L, G = dare([[0.9]], [[1.0, 0.5]], [[1.0]], np.diag([1.0, -4.0]))  # a game: R indefinite
    >>> bool(abs(L[0]) < 1), G.shape
    (True, (2, 1))
    """
    sol = riccati_solution(A, B, Q, R, S, E, method=method, stabilizing=stabilizing)
    return sol.X, sol.closed_loop_eigenvalues, sol.G
