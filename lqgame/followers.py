"""The follower's best response: exact (Riccati) or by policy iteration.

For a fixed leader policy the follower solves an LQR problem whose state cost may be
indefinite (ERRATA 6). Player 1's best response to ``L`` minimizes ``psi(M) = f(M, L)``;
each policy iteration from a stabilizing ``M_0`` solves the value equation
``X_i = A_i' X_i A_i + Q - L'R2L + M_i'R1M_i`` with ``A_i = A_L - B1 M_i``, ``A_L = A - B2 L``,
forms ``U_i = R1 M_i - B1' X_i A_i`` and updates

- ``"natural-gradient"`` (Theorem 6.1, ERRATA 10):
  ``M_{i+1} = M_i - (1 / (2 lambda_max(R1 + B1'X_iB1))) 2 U_i``;
- ``"quasi-newton"`` (Theorem 6.2, Hewer, ERRATA 11):
  ``M_{i+1} = (R1 + B1'X_iB1)^{-1} B1'X_i A_L``;
- ``"gradient"`` (Theorem 6.3, ERRATA 12): ``M_{i+1} = M_i - eta_i 2 U_i Y_i``, ``eta_i`` from a
  backtracking line search (``step_rule="backtracking"``) or from Appendix B's rule as corrected in
  ERRATA 12 (``step_rule="theory"``).

The best response of player 2 to a fixed ``K`` is the same computation on the mirrored
game (ERRATA 13). Two entry points:

- :func:`best_response` -- either player, validated options, the user's signs;
- :func:`respond` -- player 1 on a game already in the follower's frame, options taken as
  given: the interface the leader loop and the starts use.

Every method stops when ``||U_i||_F <= tol (||R1 M_i||_F + ||B1'X_iA_i||_F)``, checks that
every iterate is stabilizing (a by-product of the value equation's solve,
:func:`lqgame.linalg.try_value_lyapunov`), accepts a warm start, and says why it stopped.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.linalg as sla

from . import validation as check
from .errors import InvalidOptionError, NotStabilizingError
from .frame import OTHER, Frame
from .game import GAME_CONVENTION, LQGame
from .linalg import (
    eigenvalues,
    frobenius,
    max_eig,
    min_eig,
    ratio,
    solve_general,
    solve_state_lyapunov,
    spectral_radius,
    symmetric_eig_extremes,
    symmetrize,
    trace_rounding,
    try_value_lyapunov,
)
from .progress import FloorDetector
from .riccati import follower_riccati, scipy_dare

__all__ = [
    "FOLLOWERS",
    "GRADIENT_STEP_RULES",
    "BestResponse",
    "FollowerIterate",
    "Evaluation",
    "best_response",
    "respond",
    "evaluate_gain",
    "stabilizing_gain",
]

FOLLOWERS = ("exact", "gradient", "natural-gradient", "quasi-newton")
GRADIENT_STEP_RULES = ("backtracking", "theory")

#: Armijo constant of the gradient follower's line search
ARMIJO = 1e-4
#: halvings before the line search gives up
MAX_HALVINGS = 60


@dataclass(frozen=True)
class FollowerIterate:
    """One policy iterate of an iterative follower (in the caller's player frame).

    Attributes
    ----------
    index : int
    gain : ndarray
        The follower's policy ``M_i``.
    X : (n, n) ndarray
        Value matrix ``X(M_i, leader policy)``.
    value : float
        ``f`` at this pair.
    spectral_radius : float
    residual : float
        ``||U_i||_F / (||R M_i||_F + ||B'X_iA_i||_F)``, the stopping quantity.
    step : float or None
        The step that produced this iterate (``None`` for the start).
    """

    index: int
    gain: np.ndarray
    X: np.ndarray
    value: float
    spectral_radius: float
    residual: float
    step: float | None


@dataclass(frozen=True)
class BestResponse:
    """A follower's best response to a fixed leader policy.

    Attributes
    ----------
    gain : ndarray
        The follower's policy (``K`` when player 1 follows, ``L`` when player 2 does).
    X : (n, n) ndarray
        Value matrix of the pair, in the original game's sign convention.
    value : float
        ``f`` at the pair.
    closed_loop_eigenvalues : (n,) complex ndarray or None
        Of the closed loop ``A - B1 K - B2 L`` (None when :func:`respond` was asked not to
        compute them).
    iterations : int
        Policy iterations performed (0 for ``"exact"``).
    converged : bool
    reason : str
    method : str
    start : str
        How the first iterate was chosen: ``"warm"`` (the given warm start), ``"zero"``,
        ``"lqr"`` (an LQR gain with identity weights on the unstable modes of ``A - B2 L``,
        see :func:`stabilizing_gain`; used when the warm start is missing or not
        stabilizing and ``A - B2 L`` is not Schur), or ``"riccati"`` (exact).
    step_rule : str or None
        ``"backtracking"`` or ``"theory"`` for the gradient follower.
    floor : float or None
        For ``"exact"``: the Riccati solve's estimate of ``X``'s relative error where its refinement
        ended at the rounding floor (:attr:`lqgame.riccati.FollowerRiccatiSolution.floor`), else None.
    """

    gain: np.ndarray
    X: np.ndarray
    value: float
    closed_loop_eigenvalues: np.ndarray | None
    iterations: int
    converged: bool
    reason: str
    method: str
    start: str
    step_rule: str | None = None
    floor: float | None = None

    #: the sign convention of ``gain`` (the conventions page)
    convention = GAME_CONVENTION

    @property
    def spectral_radius(self) -> float:
        """Spectral radius of the closed loop."""
        return float(np.max(np.abs(self.closed_loop_eigenvalues)))

    def __repr__(self) -> str:
        state = "converged" if self.converged else "NOT converged"
        return (
            f"BestResponse({self.method}, {state} after {self.iterations} iterations, "
            f"value={self.value:.10g}; {self.convention})"
        )


class Evaluation(NamedTuple):
    """A follower gain ``M`` evaluated at a fixed leader policy (see :func:`evaluate_gain`).

    ``U = R1 M - B1'X A_cl`` is the follower's own residual, half its natural gradient (zero at the best
    response). ``X`` and ``U`` are None when ``M`` is not stabilizing; ``rho`` is then the spectral radius
    (``>= 1``), otherwise an upper bound below 1 on it.
    """

    A_cl: np.ndarray
    X: np.ndarray | None
    U: np.ndarray | None
    rho: float

    @property
    def stabilizing(self) -> bool:
        """Whether the closed loop is Schur (the value equation was solved)."""
        return self.X is not None


class _Problem(NamedTuple):
    """Player 1's problem at a fixed ``L``: ``A_L = A - B2 L`` and the state cost ``Q - L'R2L``."""

    game: LQGame
    A_L: np.ndarray
    Qt: np.ndarray
    L: np.ndarray


def _problem(game: LQGame, L: np.ndarray) -> _Problem:
    return _Problem(game, game.A - game.B2 @ L, symmetrize(game.Q - L.T @ game.R2 @ L), L)


#: how the followers' stopping quantity is named in their reasons
DISTANCE_WORDS = "estimated relative distance to the best response"


def best_response_distance(E: np.ndarray, U: np.ndarray, M: np.ndarray, L: np.ndarray) -> float:
    """The follower's estimated distance to its best response, relative to the pair.

        ||E^{-1} U||_F / ||(M - E^{-1} U, L)||_F,   E = R1 + B1'XB1,  U = R1 M - B1'X A_cl

    ``M - E^{-1} U`` is Hewer's next iterate, the best response ``M*(L)`` up to second order (Hewer's
    iteration converges quadratically), so the numerator is ``||M - M*(L)||`` whatever ``cond(E)``; the
    pair ``(M*(L), L)`` is what it is measured against. ``inf`` where ``E`` is singular. The model-free
    follower computes the same from its estimates of ``E`` and ``U``.
    """
    return _correction_distance(_newton_correction(E, U), M, L)


def _newton_correction(E: np.ndarray, U: np.ndarray) -> np.ndarray | None:
    """``E^{-1} U``, Hewer's step as a correction (``M - E^{-1} U`` is the next iterate), or None where ``E``
    is singular."""
    try:
        return solve_general(E, U)
    except np.linalg.LinAlgError:
        return None


def _correction_distance(step: np.ndarray | None, M: np.ndarray, L: np.ndarray) -> float:
    """:func:`best_response_distance` from the correction ``step = E^{-1} U``."""
    if step is None:
        return np.inf
    return ratio(frobenius(step), math.hypot(frobenius(M - step), frobenius(L)))


#: :func:`stabilizing_gain` moves the eigenvalues of modulus at least this and leaves the others
MOVE_RADIUS = 1.0 - 1e-6


def _modal_stabilizing_gain(A: np.ndarray, B: np.ndarray) -> np.ndarray | None:
    """LQR gain (``Q = I``, ``R = I``) on the unstable invariant subspace of ``A``, or None if that fails.

    With the real Schur form ``A = Z T Z'`` ordered so that the eigenvalues of modulus
    below :data:`MOVE_RADIUS` come first, ``T = [[T11, T12], [0, T22]]``, ``Z = [Z1 Z2]``,
    the gain ``M = F Z2'`` gives ``Z'(A - BM)Z = [[T11, T12 - Z1'BF], [0, T22 - Z2'BF]]``:
    the stable eigenvalues stay where they are and ``F``, the LQR gain of the small
    system ``(T22, Z2'B)``, moves the others inside the unit circle. Cost: one
    ordered Schur factorization and a Riccati equation of the size of the
    unstable subspace, instead of an ``n``-dimensional one. Zero when ``A`` has no
    eigenvalue to move. The caller checks that ``A - BM`` is Schur.
    """
    n, m = B.shape
    try:
        T, Z, sdim = sla.schur(A, output="real", sort=lambda re, im: re * re + im * im < MOVE_RADIUS**2)
        if sdim == n:
            return np.zeros((m, n))
        k = n - sdim
        Z2 = Z[:, sdim:]
        T22 = T[sdim:, sdim:]
        B_u = Z2.T @ B
        P = scipy_dare(T22, B_u, np.eye(k), np.eye(m))
        F = np.linalg.solve(np.eye(m) + B_u.T @ P @ B_u, B_u.T @ P @ T22)
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not (np.all(np.isfinite(F)) and spectral_radius(T22 - B_u @ F) < 1.0):
        return None
    return F @ Z2.T


def _lqr_gain(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """The LQR gain of ``(A, B)`` for ``Q = I, R = I`` (a full ``n``-dimensional DARE)."""
    m = B.shape[1]
    try:
        P = scipy_dare(A, B, np.eye(A.shape[0]), np.eye(m))
        return np.linalg.solve(np.eye(m) + B.T @ P @ B, B.T @ P @ A)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise NotStabilizingError(f"the follower's system is not stabilizable ({exc})") from None


def stabilizing_gain(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A gain ``M`` with ``A - B M`` Schur: zero if ``A`` is Schur, else an LQR gain on its unstable modes.

    The gain moves only the eigenvalues of modulus at least ``1 - 1e-6`` (so it is
    zero when ``rho(A) < 1 - 1e-6``, and nonzero but harmless just below that): it is
    the LQR gain (``Q = I``, ``R = I``) of the restriction of ``(A, B)`` to the unstable
    invariant subspace of ``A`` (see :func:`_modal_stabilizing_gain`), which costs
    one ordered Schur factorization. If that does not stabilize (rounding), the
    LQR gain of the whole system.

    Raises
    ------
    NotStabilizingError
        If ``(A, B)`` is not stabilizable (the LQR equation has no stabilizing solution).
    """
    M = _modal_stabilizing_gain(A, B)
    if M is not None and spectral_radius(A - B @ M) < 1.0:
        return M
    M = _lqr_gain(A, B)
    if not spectral_radius(A - B @ M) < 1.0:
        raise NotStabilizingError("the follower's system is not stabilizable")
    return M


def _own_residual(game: LQGame, A_cl: np.ndarray, X: np.ndarray, M: np.ndarray) -> np.ndarray:
    """``U = R1 M - B1'X A_cl``, the follower's residual at the gain ``M`` with value matrix ``X``."""
    return game.R1 @ M - game.B1.T @ X @ A_cl


def _evaluate(problem: _Problem, M: np.ndarray) -> Evaluation:
    """Value matrix and residual terms at a follower gain ``M``, if it is stabilizing.

    The solve of the value equation also decides stability, so no eigenvalues are
    computed here (:class:`Evaluation`).
    """
    game = problem.game
    A_cl = problem.A_L - game.B1 @ M
    X, rho = try_value_lyapunov(A_cl, symmetrize(problem.Qt + M.T @ game.R1 @ M))
    if X is None:
        return Evaluation(A_cl, None, None, rho)
    return Evaluation(A_cl, X, _own_residual(game, A_cl, X, M), rho)


def evaluate_gain(game: LQGame, L: np.ndarray, M: np.ndarray) -> Evaluation:
    """Player 1's gain ``M`` against ``L``: its value equation and its residual.

    ``X = A_cl' X A_cl + Q - L'R2L + M'R1M`` with ``A_cl = A - B2 L - B1 M``.

    Returns the closed loop, ``X``, ``U = R1 M - B1'X A_cl`` and a bound on the spectral radius
    (:class:`Evaluation`; ``X`` None when ``A_cl`` is not Schur). The policy iterations stop on the
    distance ``||E^{-1}U||`` of :func:`best_response_distance`, not on ``U`` itself.
    """
    std = game.folded()
    return _evaluate(_problem(std, game.folded_policy("L", L)), game.folded_policy("K", M))


def _theory_step(game: LQGame, A_L: np.ndarray, X: np.ndarray, U: np.ndarray, Y: np.ndarray) -> float:
    """Appendix B's step for the gradient follower, as corrected in ERRATA 12.

    ``mu1 = ||Y|| ||B1 U Y||^2 / lambda_min(Sigma)``, ``mu2 = ||Y|| ||B1 U Y|| ||A_L|| / lambda_min(Sigma)``,
    ``eta0`` the positive root of ``4 mu1 eta^2 + 4 mu2 eta = 1``; with ``eta <= eta0 / 2`` the
    perturbation bound holds with ``beta = 2``. With ``a = lambda_max(R1 + B1'XB1)``,
    ``a1 = a beta lambda_max(Y) + 4 ||U|| beta lambda_max(Y)^2``, ``a2 = 4 a ||U|| beta lambda_max(Y)^2``
    and ``c0`` the positive root of ``a2 c^2 + a1 c = 1``, the step is
    ``min(eta0 / 2, 0.99 c0)`` (the lemma asks ``c0`` strictly below the root).
    """
    lam_sigma = min_eig(game.Sigma)
    Ynorm = np.linalg.norm(Y, 2)
    BUY = np.linalg.norm(game.B1 @ U @ Y, 2)
    mu1 = Ynorm * BUY**2 / lam_sigma
    mu2 = Ynorm * BUY * np.linalg.norm(A_L, 2) / lam_sigma
    eta0 = (np.sqrt(mu2**2 + mu1) - mu2) / (2 * mu1) if mu1 > 0 else np.inf
    beta = 2.0
    a = max_eig(game.R1 + game.B1.T @ X @ game.B1)
    unorm = np.linalg.norm(U, 2)
    a1 = a * beta * Ynorm + 4 * unorm * beta * Ynorm**2
    a2 = 4 * a * unorm * beta * Ynorm**2
    c0 = (np.sqrt(a1**2 + 4 * a2) - a1) / (2 * a2) if a2 > 0 else 1.0 / a1
    return float(min(eta0 / 2, 0.99 * c0))


# ------------------------------------------------------------ one policy iteration per method
@dataclass
class _Iteration:
    """Where a policy iteration stands: the gain, its evaluation and the memory of the line search."""

    M: np.ndarray
    ev: Evaluation
    value: float = 0.0
    E: np.ndarray | None = None  # R1 + B1'X B1 at the current iterate
    E_max: float = 0.0
    correction: np.ndarray | None = None  # E^{-1} U at the current iterate (the stopping test's)
    lam_sigma: float = 0.0  # lambda_min(Sigma), for the gradient follower's slope test
    eta_try: float | None = None  # the gradient follower's next first trial step
    Y_next: np.ndarray | None = None  # the state matrix of an accepted trial, when the line search formed it


def _quasi_newton_update(problem: _Problem, it: _Iteration, step_rule: str):
    """Hewer's step ``M_new = (R1 + B1'XB1)^{-1} B1'X A_L = M - E^{-1} U``: ``(M_new, None, 0.5)``.

    In the correction form, from the ``E^{-1} U`` the stopping test solved for (one solve an iteration).
    """
    if it.correction is None:
        raise np.linalg.LinAlgError("R1 + B1'XB1 is singular")
    return it.M - it.correction, None, 0.5


def _natural_gradient_update(problem: _Problem, it: _Iteration, step_rule: str):
    """Theorem 6.1's step ``M - (1/(2 lambda_max(E))) 2U``: ``(M_new, None, eta)``."""
    eta = 1.0 / (2.0 * it.E_max)
    return it.M - eta * 2 * it.ev.U, None, eta


def _gradient_update(problem: _Problem, it: _Iteration, step_rule: str):
    """``M - eta 2 U Y`` with Appendix B's step or a backtracking line search.

    Returns ``(M_new, evaluation or None, eta)``, or None when the line search found no
    stabilizing decrease.
    """
    game = problem.game
    Y = solve_state_lyapunov(it.ev.A_cl, game.Sigma) if it.Y_next is None else it.Y_next
    it.Y_next = None
    G = 2 * it.ev.U @ Y
    if step_rule == "theory":
        eta = _theory_step(game, problem.A_L, it.ev.X, it.ev.U, Y)
        return it.M - eta * G, None, eta
    return _backtracking(problem, it, Y, G)


def _backtracking(problem: _Problem, it: _Iteration, Y: np.ndarray, G: np.ndarray):
    """The largest of ``eta, eta/2, ...`` that stays stabilizing and decreases ``psi`` enough.

    The first trial is ``min(2 eta_prev, 1/(2 lambda_max(E) lambda_max(Y)))``: the cap is
    1/lambda_max of the Hessian ``2 E (x) Y`` at the optimum, so that near the optimum
    (where rounding hides the decrease) every accepted step still contracts. Decrease means
    Armijo's ``psi(M - eta G) <= psi(M) - 1e-4 eta ||G||^2`` up to the rounding of ``f``; once
    that decrease is below the rounding, Hager and Zhang's approximate Armijo condition on
    the slope, ``<grad psi(M_new), G> >= -(1 - 2e-4) ||G||^2``, replaces it (on a quadratic the
    same test), while ``f`` may rise by what the value equation's conditioning
    (``||Y|| / lambda_min(Sigma)``) lets rounding do to it.
    """
    game = problem.game
    Y_max = max_eig(Y)
    eta_cap = 1.0 / (2.0 * it.E_max * Y_max)
    eta = eta_cap if it.eta_try is None else min(it.eta_try, eta_cap)
    GG = float(np.sum(G * G))
    wanted = ARMIJO * GG
    slack = trace_rounding(it.ev.X, game.Sigma)
    for _ in range(MAX_HALVINGS):
        M_new = it.M - eta * G
        trial = _evaluate(problem, M_new)
        if trial.X is not None:
            f_new = float(np.sum(trial.X * game.Sigma))
            if eta * wanted > slack:
                accepted = f_new <= it.value - eta * wanted + slack
            else:
                Y_trial = solve_state_lyapunov(trial.A_cl, game.Sigma)
                slope = 2.0 * float(np.sum((trial.U @ Y_trial) * G))
                accepted = (
                    f_new <= it.value + slack * 16.0 * max(1.0, Y_max / it.lam_sigma)
                    and slope >= -(1.0 - 2.0 * ARMIJO) * GG
                )
                if accepted:
                    it.Y_next = Y_trial
            if accepted:
                it.eta_try = 2.0 * eta
                return M_new, trial, eta
        eta *= 0.5
    return None


_UPDATES = {
    "quasi-newton": _quasi_newton_update,
    "natural-gradient": _natural_gradient_update,
    "gradient": _gradient_update,
}


def _curvature(game: LQGame, X: np.ndarray, method: str, i: int) -> tuple[np.ndarray, float]:
    """``E = R1 + B1'X_iB1`` and ``lambda_max(E)``, after checking that ``E`` is positive definite."""
    E = symmetrize(game.R1 + game.B1.T @ X @ game.B1)
    E_min, E_max = symmetric_eig_extremes(E)
    if not E_min > 0:
        # X_i >= X+ along these iterations, so R1 + B1'X_iB1 >= R1 + B1'X+B1: if it is not positive
        # definite here, there is no maximal solution with R1 + B1'X+B1 > 0 (f(., L) has no minimizer)
        raise NotStabilizingError(
            "{method} follower: {R} {sign} {B}'X_i{B} is not positive definite at iteration {i} (smallest "
            "eigenvalue {E_min:.6g}), so {objective} has no {optimum} with a stabilizing maximal solution",
            player=1,
            method=method,
            i=i,
            E_min=E_min,
        )
    return E, E_max


def _policy_iteration(
    problem: _Problem,
    M: np.ndarray,
    first: Evaluation,
    *,
    method: str,
    start: str,
    tol: float,
    max_iter: int,
    step_rule: str,
    callback,
    spectrum: bool,
) -> BestResponse:
    """Policy iterations from a stabilizing ``M`` whose evaluation ``first`` is done.

    Eigenvalues are computed only for the returned pair (and for the callback), and not at
    all with ``spectrum=False`` (``closed_loop_eigenvalues`` is then None).
    """
    game = problem.game
    it = _Iteration(M, first, lam_sigma=min_eig(game.Sigma) if method == "gradient" else 0.0)
    rule = step_rule if method == "gradient" else None
    last_step: float | None = None
    update = _UPDATES[method]
    floor = FloorDetector()
    i = 0
    while True:
        it.value = float(np.sum(it.ev.X * game.Sigma))
        it.E, it.E_max = _curvature(game, it.ev.X, method, i)
        it.correction = _newton_correction(it.E, it.ev.U)
        residual = _correction_distance(it.correction, it.M, problem.L)
        if callback is not None:
            callback(
                FollowerIterate(
                    index=i,
                    gain=it.M,
                    X=it.ev.X,
                    value=it.value,
                    spectral_radius=spectral_radius(it.ev.A_cl),
                    residual=residual,
                    step=last_step,
                )
            )
        if residual <= tol:
            why = f"converged: {DISTANCE_WORDS} {residual:.3g} <= tol {tol:.3g} after {i} iterations"
            return _answer(it, i, True, why, method, start, rule, spectrum)
        if floor.update(residual, it.M, it.value, trace_rounding(it.ev.X, game.Sigma)):
            return _answer(it, i, False, floor.reason(DISTANCE_WORDS, tol), method, start, rule, spectrum)
        if i == max_iter:
            why = f"max_iter={max_iter} reached with {DISTANCE_WORDS} {residual:.3g} > tol {tol:.3g}"
            return _answer(it, i, False, why, method, start, rule, spectrum)
        moved = update(problem, it, step_rule)
        if moved is None:
            why = (
                f"line search found no stabilizing decrease at iteration {i} "
                f"({DISTANCE_WORDS} {residual:.3g} > tol {tol:.3g})"
            )
            return _answer(it, i, False, why, method, start, rule, spectrum)
        M_new, new, last_step = moved
        if new is None:
            new = _evaluate(problem, M_new)  # non-finite M_new gives X None, rho inf
        if new.X is None:
            what = (
                f"Appendix B's step eta={last_step:.3g}"
                if rule == "theory"
                else "the follower's Riccati equation has no stabilizing maximal solution here"
            )
            raise NotStabilizingError(
                f"{method} follower: iterate {i + 1} is not stabilizing (spectral radius {new.rho:.6g}); "
                f"{what}"
            )
        it.M, it.ev = M_new, new
        i += 1


def _answer(
    it: _Iteration,
    i: int,
    converged: bool,
    reason: str,
    method: str,
    start: str,
    step_rule: str | None,
    spectrum: bool,
) -> BestResponse:
    return BestResponse(
        gain=it.M,
        X=it.ev.X,
        value=it.value,
        closed_loop_eigenvalues=eigenvalues(it.ev.A_cl) if spectrum else None,
        iterations=i,
        converged=converged,
        reason=reason,
        method=method,
        start=start,
        step_rule=step_rule,
    )


def _first_iterate(
    problem: _Problem, warm_start, warm_X, fallback_start
) -> tuple[str, np.ndarray, Evaluation]:
    """The first stabilizing gain: the warm start, the fallback, zero, or an LQR gain on the unstable modes.

    Each candidate's value equation doubles as its stability test.
    """
    game = problem.game
    first = None
    if warm_start is not None:
        start, M0 = "warm", np.asarray(warm_start, dtype=float)
        if M0.shape != (game.m1, game.n):
            raise InvalidOptionError(f"warm_start: expected shape {(game.m1, game.n)}; found {M0.shape}")
        if warm_X is not None:
            A_cl = problem.A_L - game.B1 @ M0
            first = Evaluation(A_cl, warm_X, _own_residual(game, A_cl, warm_X, M0), None)
        else:
            first = _evaluate(problem, M0)
        if first.X is None and fallback_start is not None:
            M0 = np.asarray(fallback_start, dtype=float)
            first = _evaluate(problem, M0)
    if first is None or first.X is None:
        start, M0 = "zero", np.zeros((game.m1, game.n))
        first = _evaluate(problem, M0)
    if first.X is None:
        start, M0 = "lqr", _modal_stabilizing_gain(problem.A_L, game.B1)
        first = _evaluate(problem, M0) if M0 is not None else None
    if first is None or first.X is None:
        M0 = _lqr_gain(problem.A_L, game.B1)
        first = _evaluate(problem, M0)
        if first.X is None:
            raise NotStabilizingError("the follower's system is not stabilizable")
    return start, M0, first


def _exact_response(game: LQGame, L: np.ndarray, callback, warm_start, spectrum: bool) -> BestResponse:
    sol = follower_riccati(game, L, tuple(warm_start), spectrum)
    value = float(np.sum(sol.X * game.Sigma))
    if callback is not None:
        callback(
            FollowerIterate(
                index=0,
                gain=sol.K,
                X=sol.X,
                value=value,
                spectral_radius=sol.spectral_radius,
                residual=0.0,
                step=None,
            )
        )
    return BestResponse(
        gain=sol.K,
        X=sol.X,
        value=value,
        closed_loop_eigenvalues=sol.closed_loop_eigenvalues,
        iterations=0,
        converged=True,
        reason="exact: solved the follower's Riccati equation",
        method="exact",
        start="riccati",
        floor=sol.floor,
    )


def respond(
    game: LQGame,
    L: np.ndarray,
    *,
    method: str = "exact",
    warm_start: np.ndarray | None = None,
    tol: float = 1e-12,
    max_iter: int = 10_000,
    step_rule: str = "backtracking",
    callback: Callable[[FollowerIterate], None] | None = None,
    warm_X: np.ndarray | None = None,
    fallback_start: np.ndarray | None = None,
    spectrum: bool = True,
) -> BestResponse:
    """Player 1's best response to ``L`` on ``game`` (the game already in the follower's frame).

    The follower interface the leader loop uses; options are taken as given (validate
    them first, as :func:`best_response` does). For the maximizer's response to ``K``,
    call it on ``game.mirrored()`` with ``L = K``.

    Parameters
    ----------
    game : LQGame
    L : (m2, n) ndarray
        The leader's fixed policy.
    method, tol, max_iter, step_rule, callback
        As in :func:`best_response`.
    warm_start : (m1, n) ndarray, optional
        First iterate of a policy iteration, used when it is stabilizing; for ``"exact"``, the gain
        Hewer's iteration starts from (:func:`lqgame.solve_follower_riccati`).
    warm_X : (n, n) ndarray, optional
        The value matrix ``X(warm_start, L)``, when the caller already knows it (and so
        knows the warm start is stabilizing); it saves the first solve.
    fallback_start : (m1, n) ndarray, optional
        Tried when ``warm_start`` is not stabilizing, before zero.
    spectrum : bool
        Compute the closed-loop eigenvalues of the answer (False leaves ``closed_loop_eigenvalues``
        None, or whatever the exact follower's stability check computed anyway, for a caller that
        computes them only where needed).

    Returns
    -------
    BestResponse
    """
    if method == "exact":
        starts = []
        for name, K0 in (("warm_start", warm_start), ("fallback_start", fallback_start)):
            if K0 is not None:
                K0 = np.asarray(K0, dtype=float)
                if K0.shape != (game.m1, game.n):
                    raise InvalidOptionError(f"{name}: expected shape {(game.m1, game.n)}; found {K0.shape}")
                starts.append(K0)
        return _exact_response(game, L, callback, starts, spectrum)
    problem = _problem(game, L)
    start, M0, first = _first_iterate(problem, warm_start, warm_X, fallback_start)
    return _policy_iteration(
        problem,
        M0,
        first,
        method=method,
        start=start,
        tol=tol,
        max_iter=max_iter,
        step_rule=step_rule,
        callback=callback,
        spectrum=spectrum,
    )


def best_response(
    game: LQGame,
    policy: np.ndarray,
    *,
    player: str = "K",
    method: str = "exact",
    warm_start: np.ndarray | None = None,
    tol: float = 1e-12,
    max_iter: int = 10_000,
    step_rule: str = "backtracking",
    callback: Callable[[FollowerIterate], None] | None = None,
) -> BestResponse:
    """Best response of one player to the other's fixed policy.

    Player 1 minimizes ``f(., L)`` by solving ``X = A_L'XA_L + Q - L'R2L - A_L'XB1 (R1 + B1'XB1)^{-1}
    B1'XA_L`` (``A_L = A - B2 L``) for its maximal stabilizing solution, or by the policy
    iterations of the module docstring; player 2 maximizes ``f(K, .)`` by the same on the
    mirrored game.

    Parameters
    ----------
    game : LQGame
    policy : ndarray
        The fixed policy of the other player: ``L`` (shape ``(m2, n)``) when
        ``player="K"``, ``K`` (shape ``(m1, n)``) when ``player="L"``.
    player : {"K", "L"}
        Who responds: ``"K"`` minimizes ``f(., L)``; ``"L"`` maximizes ``f(K, .)``.
    method : {"exact", "gradient", "natural-gradient", "quasi-newton"}
        ``"exact"`` solves the follower's Riccati equation directly; the others
        run the policy iterations described in the module docstring.
    warm_start : ndarray, optional
        First iterate of a policy iteration. Used when it is stabilizing for
        the follower's system; otherwise an LQR gain is used (reported in ``start``).
        For ``"exact"``, where Hewer's iteration starts (the direct solve when it is not
        stabilizing); the answer is the same.
    tol : float
        Relative stopping tolerance on ``U`` (see the module docstring).
    max_iter : int
        Maximum number of policy iterations (at least 1).
    step_rule : {"backtracking", "theory"}
        Step rule of the gradient follower (``step`` is always a step size ``eta`` in lqgame).
    callback : callable, optional
        Called with every :class:`FollowerIterate` (gains in the responding
        player's frame, ``X`` in the original sign convention).

    Returns
    -------
    BestResponse

    Raises
    ------
    NotStabilizingError
        If the follower's system is not stabilizable, the exact Riccati
        equation has no admissible solution, or an iterate is not stabilizing.
    InvalidOptionError
        For an unknown ``player``, ``method`` or ``step_rule``, a non-positive ``tol``
        or ``max_iter``, or a policy of the wrong shape.

    Examples
    --------
    >>> from lqgame import examples, solve_gare
    >>> game = examples.load("scalar")
    >>> star = solve_gare(game)
    >>> r = best_response(game, star.L, method="quasi-newton")
    >>> r.converged, bool(abs(r.gain - star.K).max() < 1e-10)
    (True, True)
    """
    player = check.choice("player", player, ("K", "L"))
    method = check.choice("method", method, FOLLOWERS)
    step_rule = check.choice("step_rule", step_rule, GRADIENT_STEP_RULES)
    tol = check.positive_number("tol", tol)
    max_iter = check.positive_integer("max_iter", max_iter)
    callback = check.callback("callback", callback)
    frame = Frame(game, OTHER[player])  # the responder is the frame's follower, the working game's player 1
    work = frame.work
    policy = check.real_matrix(
        "policy", policy, (work.m2, work.n), f"the other player's policy {frame.leader}"
    )
    policy = frame.leader_in(policy)
    if warm_start is not None:
        shape, follower = (work.m1, work.n), OTHER[frame.leader]
        warm_start = frame.follower_in(
            check.real_matrix("warm_start", warm_start, shape, f"a policy {follower}")
        )
    observe = callback
    if callback is not None:

        def observe(it: FollowerIterate) -> None:
            gain, X, value = frame.out(player, it.gain), frame.value_out(it.X), frame.value_sign * it.value
            callback(dataclasses.replace(it, gain=gain, X=X, value=value))

    try:
        response = respond(
            work,
            policy,
            method=method,
            warm_start=warm_start,
            tol=tol,
            max_iter=max_iter,
            step_rule=step_rule,
            callback=observe,
        )
    except NotStabilizingError as exc:
        raise frame.reword(exc) from None
    X = frame.value_out(response.X)
    return dataclasses.replace(
        response, gain=frame.out(player, response.gain), X=X, value=frame.value_sign * response.value
    )
