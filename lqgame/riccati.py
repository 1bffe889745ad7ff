"""Riccati kernels: the follower's Riccati equation and the game's GARE.

The follower's problem for a fixed leader policy ``L`` is an LQR problem on
``(A_L, B1)`` with ``A_L = A - B2 L`` and the possibly *indefinite* state cost
``Q - L'R2L`` (ERRATA 6):

    X = A_L' X A_L + Q - L'R2L - A_L' X B1 (R1 + B1'XB1)^{-1} B1' X A_L,

whose maximal solution with ``R1 + B1'XB1`` positive definite and
``A_L - B1 K(L)`` Schur gives the best response ``K(L) = (R1 + B1'XB1)^{-1} B1'XA_L``.
The maximizer's problem for a fixed ``K`` is the same equation on the mirrored
game (``W = -X``, ERRATA 13); see :meth:`lqgame.LQGame.mirrored`.

The game's GARE (ERRATA 4) is the DARE with ``B = [B1 B2]`` and the indefinite
``R = blkdiag(R1, -R2)``.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg as sla

from .errors import AssumptionError, NotStabilizingError, UnresolvedError
from .game import GAME_CONVENTION, LQGame, game_policy, game_square
from .linalg import (
    EPS,
    closed_loop_certificate,
    eigenvalues,
    frobenius,
    is_stabilizable,
    solve_general,
    solve_state_lyapunov,
    solve_symmetric,
    spectral_radius,
    squared_state_matrix,
    state_matrix_and_majorant,
    stein_residual_bound,
    symmetrize,
    term_magnitude,
    try_value_lyapunov,
)
from .linalg import gamma as gamma_k
from .threads import blas_threads

__all__ = [
    "follower_riccati_map",
    "best_response_gain",
    "solve_follower_riccati",
    "GARESolution",
    "solve_gare",
    "gare_and_majorant",
    "value_residual_bound",
    "gare_residual",
    "scipy_dare",
]


def _follower_terms(game: LQGame, L: np.ndarray, X: np.ndarray):
    A_L = game.A - game.B2 @ L
    E = symmetrize(game.R1 + game.B1.T @ X @ game.B1)
    F = game.B1.T @ X @ A_L
    return A_L, E, F


def _follower_map_terms(game: LQGame, A_L: np.ndarray, Qt: np.ndarray, X: np.ndarray, AXA: np.ndarray):
    """``AXA + Qt - F'E^{-1}F - X``, ``E = R1 + B1'XB1``, ``F = B1'XA_L``, given ``AXA = A_L'XA_L``."""
    B1X = game.B1.T @ X
    F = B1X @ A_L
    return symmetrize(AXA + Qt - F.T @ solve_symmetric(symmetrize(game.R1 + B1X @ game.B1), F) - X)


def follower_riccati_map(game: LQGame, L: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Riccati map of player 1's problem at a fixed ``L`` (ERRATA 6).

    ``R_L(X) = A_L' X A_L + Q - L'R2L - A_L' X B1 (R1 + B1'XB1)^{-1} B1' X A_L - X``
    with ``A_L = A - B2 L``. Its zeros are the solutions of the follower's
    Riccati equation; Lemma (key) uses its sign at the previous iterate.

    For the maximizer's map at a fixed ``K`` use the mirrored game:
    ``-follower_riccati_map(game.mirrored(), K, -X)``. A game with a discount or cross terms
    is evaluated on its folded form (:meth:`lqgame.LQGame.folded`), ``L`` in the user's coordinates.
    """
    X = game_square(game, X, "X", "a value matrix")
    L = game.folded_policy("L", game_policy(game, "L", L, "L"))
    game = game.folded()
    A_L = game.A - game.B2 @ L
    Qt = game.Q - L.T @ game.R2 @ L
    return _follower_map_terms(game, A_L, Qt, X, A_L.T @ X @ A_L)


def best_response_gain(game: LQGame, L: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Gain ``K = (R1 + B1'XB1)^{-1} B1' X (A - B2 L)`` defined by a value matrix ``X`` (user coordinates)."""
    return response_gain(game, game_policy(game, "L", L, "L"), game_square(game, X, "X", "a value matrix"))


def response_gain(game: LQGame, L: np.ndarray, X: np.ndarray) -> np.ndarray:
    """:func:`best_response_gain` of arguments already checked (the leader loop's, every iteration)."""
    std = game.folded()
    _, E, F = _follower_terms(std, game.folded_policy("L", L), X)
    return game.user_policy("K", solve_symmetric(E, F))


@dataclass(frozen=True)
class FollowerRiccatiSolution:
    """Maximal stabilizing solution of the follower's Riccati equation.

    Attributes
    ----------
    K : (m1, n) ndarray
        Best response ``K(L)``.
    X : (n, n) ndarray
        Value matrix ``X(K(L), L)`` (the maximal solution).
    closed_loop_eigenvalues : (n,) complex ndarray or None
        Of ``A - B1 K - B2 L``; None when solved with ``spectrum=False`` and the stability of the
        closed loop was certified without them (:attr:`spectral_radius` computes them then).
    E_min : float
        Smallest eigenvalue of ``R1 + B1'XB1`` (positive).
    closed_loop : (n, n) ndarray or None
        ``A - B1 K - B2 L`` (of the folded game when the game has a discount or cross terms).
    floor : float or None
        Where Newton's refinement ended at its rounding floor (the stall rule): twice the largest
        relative change of ``X`` over its last two steps, an estimate of ``X``'s relative error (the
        iterates wander about the solution by as much as the steps they take there). None where the
        refinement ended by its step rule.
    """

    K: np.ndarray
    X: np.ndarray
    closed_loop_eigenvalues: np.ndarray | None
    E_min: float
    closed_loop: np.ndarray | None = None
    floor: float | None = None

    #: the sign convention of ``K`` (the conventions page)
    convention = GAME_CONVENTION

    @property
    def spectral_radius(self) -> float:
        """Spectral radius of the closed loop."""
        eig = self.closed_loop_eigenvalues
        if eig is None:
            eig = eigenvalues(self.closed_loop)
        return float(np.max(np.abs(eig)))

    def __repr__(self) -> str:
        rho = self.spectral_radius
        return f"FollowerRiccatiSolution(E_min={self.E_min:.6g}, rho={rho:.6g}; {self.convention})"


#: Newton (Hewer) refinement steps after a direct solve, and their stopping rule: from an accurate
#: direct solution one or two steps settle; the cap leaves room for linear convergence near a double
#: root, and a refinement that has not settled by then is rejected (where the follower's Riccati
#: equation has no real solution the iterates wander with a deceptively small residual)
REFINE_MAX_STEPS = 60
REFINE_RTOL = 1e-9  # Newton is quadratic: a step this small leaves an error near eps
#: ... or, in the quadratic phase (a relative step below ``NEWTON_QUADRATIC``), when the next step that the
#: last two predict, ``r_k^3 / r_{k-1}^2``, is below ``NEWTON_PREDICTED``: the Lyapunov solve that would only
#: confirm it is skipped (:func:`_settled`)
NEWTON_QUADRATIC = 1e-6
NEWTON_PREDICTED = 1e-15
#: a Riccati solution is accepted when its relative residual is below this
RESIDUAL_RTOL = 1e-8
#: ... and Newton's refinement ends where its steps stall (:func:`_stalled`) at a residual below this times
#: the size of the terms of its next Stein equation (:func:`_solved_to_floor`): the equation is solved to
#: working precision, the steps' size is its conditioning
STALLED_RESIDUAL_RTOL = 1e3 * EPS
#: structure-preserving doubling: at most this many steps (each squares the error) ...
SDA_MAX_STEPS = 30
#: ... stopping when a step changes the solution by less than this, relatively (Newton refines after)
SDA_RTOL = 1e-13
#: ... and giving up when the iterate grows beyond this (no stabilizing solution)
SDA_GROWTH = 1e100
#: ... and, when its solution is rejected, retried once on the state cost ``Q + delta I`` with ``delta`` this
#: fraction of the equation's scale (:func:`_doubling_candidates`)
SDA_SHIFT = 1e-6
#: a warm-started follower solve (Hewer's iteration from the previous leader iterate's best response) that has
#: not settled in this many steps hands over to the direct solve
WARM_MAX_STEPS = 12


def _settled(step: float, previous: float | None) -> bool:
    """Whether Newton's refinement has settled after a relative step ``r_k = step`` (``r_{k-1} = previous``).

    ``r_k <= REFINE_RTOL``; or ``r_k <= NEWTON_QUADRATIC`` and ``r_k^3 / r_{k-1}^2 <= NEWTON_PREDICTED``: with
    quadratic convergence ``r_{k+1} ~ C r_k^2`` and ``C ~ r_k / r_{k-1}^2``, so the next step would be below
    that (a linearly converging sequence, ``r_k = q r_{k-1}``, predicts ``q^3 r_{k-1}`` and is not stopped
    early).
    """
    if step <= REFINE_RTOL:
        return True
    return previous is not None and step <= NEWTON_QUADRATIC and step**3 <= NEWTON_PREDICTED * previous**2


def scipy_dare(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``scipy.linalg.solve_discrete_are`` with its floating-point warnings silenced.

    On extreme inputs scipy's balancing warns (overflow, invalid casts) before it
    fails or returns garbage; every caller here validates the result (residual,
    stability, finiteness) and raises a typed error, so the warnings add nothing.
    """
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        return sla.solve_discrete_are(A, B, Q, R)


def _sda_dare(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> np.ndarray | None:
    """Stabilizing solution of ``X = A'XA + Q - A'XB (R + B'XB)^{-1} B'XA`` by doubling, or None.

    The structure-preserving doubling algorithm (SDA; Chu, Fan and Lin, 2005) for
    ``X = A'X (I + GX)^{-1} A + Q``, ``G = B R^{-1} B'``: from ``A_0 = A``, ``G_0 = G``,
    ``H_0 = Q`` and with ``W_k = I + G_k H_k``,

        A_{k+1} = A_k W_k^{-1} A_k,   G_{k+1} = G_k + A_k W_k^{-1} G_k A_k',
        H_{k+1} = H_k + A_k' H_k W_k^{-1} A_k,

    ``H_k`` converges quadratically (the error falls like ``rho^(2^k)``, ``rho`` the
    closed loop's spectral radius) to the stabilizing solution when it exists and
    the symplectic pencil has no eigenvalue on the unit circle. Neither ``R`` nor
    ``Q`` needs to be definite. Each step is one LU factorization and about six
    matrix products, against the QZ factorization of a ``2n + m`` pencil in
    ``scipy.linalg.solve_discrete_are`` (ten to twenty times slower at ``n = 200``).
    Returns None if the doubling breaks down (``W_k`` singular, non-finite
    values) or does not settle within :data:`SDA_MAX_STEPS` steps; the caller
    refines and checks whatever it returns.
    """
    n = A.shape[0]
    try:
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            G = symmetrize(B @ np.linalg.solve(R, B.T))
            H = symmetrize(Q)
            Ak = np.array(A, dtype=float)
            eye = np.eye(n)
            for _ in range(SDA_MAX_STEPS):
                # the inverse (numpy.linalg.inv's LU solve with the identity, without its wrapper) and two
                # products: LAPACK's triangular solves with 2n right-hand sides run at a fraction of the speed
                # of a product (getrs with 120 columns: 89 us at n = 60, a product 7 us)
                W_inv = solve_general(eye + G @ H, eye)
                WA, WG = W_inv @ Ak, W_inv @ G
                H_new = symmetrize(H + Ak.T @ (H @ WA))
                G = symmetrize(G + Ak @ (WG @ Ak.T))
                Ak = Ak @ WA
                change = frobenius(H_new - H)
                H = H_new
                size = frobenius(H)
                if not (np.isfinite(change) and size < SDA_GROWTH):
                    return None
                if change <= SDA_RTOL * size:
                    return H
    except (np.linalg.LinAlgError, ValueError):
        return None
    return None


def _doubling_candidates(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray):
    """Candidate solutions of the DARE for the caller to refine: the doubling's, then the shifted doubling's.

    The second is the doubling's solution for the state cost ``Q + delta I``, ``delta = SDA_SHIFT *
    max(||Q||_F, 1 / ||B R^{-1} B'||_F)``: where ``Q`` is singular on modes that the stabilizing
    solution must move (COMPleib's H-infinity games with a square ``D12``, whose folded ``Q`` is zero),
    the doubling from ``H_0 = Q`` stays at a non-stabilizing solution, while the shifted equation's
    solution is within ``O(delta)`` of the stabilizing one and Newton's refinement on the true equation
    takes it there. Generated lazily: the shifted solve runs only when the caller rejected the first.
    """
    yield _sda_dare(A, B, Q, R)
    try:
        with np.errstate(over="ignore", invalid="ignore"):
            G = frobenius(B @ np.linalg.solve(R, B.T))
            delta = SDA_SHIFT * max(frobenius(Q), 1.0 / G if G > 0 else 0.0)
    except np.linalg.LinAlgError:
        return
    if np.isfinite(delta) and delta > 0:
        yield _sda_dare(A, B, Q + delta * np.eye(A.shape[0]), R)


class _RefinementFailed(Exception):
    """A Riccati candidate did not survive Newton refinement and the acceptance checks (the message: why)."""


def solve_follower_riccati(
    game: LQGame, L: np.ndarray, *, warm_start=None, spectrum: bool = True, direct: bool = True
) -> FollowerRiccatiSolution:
    """Best response of player 1 to ``L`` through its Riccati equation (ERRATA 6).

    Solves the follower DARE on ``(A - B2 L, B1)`` with state cost
    ``Q - L'R2L`` (indefinite allowed) for its stabilizing solution (which is the maximal
    one). With a ``warm_start`` gain ``K_0`` that is stabilizing, by Hewer's iteration from it:
    ``X_k = X(K_k, L)`` from the value Lyapunov equation,
    ``K_{k+1} = (R1 + B1'X_kB1)^{-1} B1'X_k A_L``, ``A_L = A - B2 L``, quadratically convergent near
    the answer (the leader loop's previous best response is a few steps away), at most
    :data:`WARM_MAX_STEPS` steps. Otherwise, or if that is not accepted, directly: by
    structure-preserving doubling (:func:`_sda_dare`, on the shifted state cost if needed, see
    :func:`_doubling_candidates`), and if that fails or its result is rejected below, by
    ``scipy.linalg.solve_discrete_are``; the direct solution is then refined by the same Hewer
    iteration from its gain. Either way the iteration runs until the gain stops changing (relative
    ``1e-9``, which Newton turns into rounding level, or steps that stop shrinking at a relative residual
    at its rounding floor on an ill-conditioned equation, :func:`_stalled` and
    :func:`_solved_to_floor`; at most 60 steps).
    Hewer's iteration converges to the maximal solution from any stabilizing gain, so it also repairs
    an inaccurate direct solve; the result is accepted only if the refinement settled, the returned
    gain is stabilizing and the relative residual is below ``1e-8``. ``X`` is exactly the value of the
    returned stabilizing pair up to that last step.

    Parameters
    ----------
    game : LQGame
    L : (m2, n) ndarray
        The leader's policy (user coordinates).
    warm_start : (m1, n) ndarray or sequence of them, optional
        A gain to start Hewer's iteration from (user coordinates), or several, tried in order: the
        first that is stabilizing is used.
    spectrum : bool
        Compute the closed loop's eigenvalues (``closed_loop_eigenvalues``); with False the returned
        gain's stability is certified by squaring the closed loop instead, which is cheaper at large
        ``n``, and ``closed_loop_eigenvalues`` may be None.
    direct : bool
        With False, only Hewer's iteration from ``warm_start`` is tried (no direct solve): a cheap
        probe, which raises :class:`NotStabilizingError` where no warm start is stabilizing or the
        iteration does not settle, even if the equation has a stabilizing solution.

    Raises
    ------
    NotStabilizingError
        If there is no stabilizing solution, if ``R1 + B1'XB1`` is not positive
        definite (then ``f(., L)`` has no minimizer), or if the solve fails or
        does not reach a small residual.

    Notes
    -----
    A game with a discount or cross terms is solved on its folded form
    (:meth:`lqgame.LQGame.folded`); ``L`` and the returned ``K`` are in the user's coordinates.
    """
    L = game_policy(game, "L", L, "L")
    if warm_start is None:
        warm = ()
    elif isinstance(warm_start, np.ndarray):
        warm = (game_policy(game, "K", warm_start, "warm_start"),)
    else:
        warm = tuple(game_policy(game, "K", K0, "warm_start") for K0 in warm_start)
    return follower_riccati(game, L, warm, spectrum, direct)


def follower_riccati(
    game: LQGame, L: np.ndarray, warm: tuple[np.ndarray, ...] = (), spectrum: bool = True, direct: bool = True
) -> FollowerRiccatiSolution:
    """:func:`solve_follower_riccati` of arguments already checked (``warm``: the starts, in order; user
    coordinates), for the leader loop, which calls it every iteration."""
    std = game.folded()
    warm = tuple(game.folded_policy("K", K0) for K0 in warm)
    sol = _follower_riccati(std, game.folded_policy("L", L), warm, spectrum, direct)
    return sol if std is game else dataclasses.replace(sol, K=game.user_policy("K", sol.K))


def _follower_riccati(
    game: LQGame, L: np.ndarray, warm: tuple[np.ndarray, ...] = (), spectrum: bool = True, direct: bool = True
) -> FollowerRiccatiSolution:
    """:func:`solve_follower_riccati` on a game of the paper's form (``warm``: the starts, in order)."""
    problem = _FollowerProblem(game, L)
    for K0 in warm:
        try:
            first = _hewer_step(problem, K0)
        except NotStabilizingError:
            continue  # not stabilizing: the next start, then the direct solve
        try:
            return _refine_follower(problem, K0, WARM_MAX_STEPS, spectrum, first)
        except NotStabilizingError:
            break  # not settled, or rejected: the direct solve decides (and words any error)
    if not direct:
        raise NotStabilizingError("no warm start of the follower's Riccati solve was stabilizing and settled")
    for X0 in _doubling_candidates(problem.A_L, game.B1, problem.Qt, game.R1):
        if X0 is None:
            continue
        try:
            return _refine_follower(problem, _gain_of(problem, X0), REFINE_MAX_STEPS, spectrum)
        except NotStabilizingError:
            pass  # the next candidate, then scipy's direct solver decides (and words the error)
    try:
        X0 = scipy_dare(problem.A_L, game.B1, problem.Qt, game.R1)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise NotStabilizingError(
            f"the follower's Riccati equation at this leader policy has no stabilizing solution ({exc})"
        ) from None
    return _refine_follower(problem, _gain_of(problem, X0), REFINE_MAX_STEPS, spectrum)


class _FollowerProblem:
    """Player 1's problem at a fixed ``L``: ``A_L = A - B2 L`` and the state cost ``Q - L'R2L``."""

    def __init__(self, game: LQGame, L: np.ndarray):
        self.game, self.L = game, L
        self.A_L = game.A - game.B2 @ L
        self.Qt = symmetrize(game.Q - L.T @ game.R2 @ L)


def _gain_of(problem: _FollowerProblem, X0: np.ndarray) -> np.ndarray:
    """The gain ``(R1 + B1'X0B1)^{-1} B1'X0 A_L`` of a direct solution ``X0``, or NotStabilizingError."""
    game = problem.game
    try:
        if not np.all(np.isfinite(X0)):
            raise np.linalg.LinAlgError("non-finite solution")
        X0 = symmetrize(X0)
        return solve_symmetric(symmetrize(game.R1 + game.B1.T @ X0 @ game.B1), game.B1.T @ X0 @ problem.A_L)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise NotStabilizingError(
            f"the follower's Riccati equation at this leader policy has no stabilizing solution ({exc})"
        ) from None


def _hewer_step(problem: _FollowerProblem, K: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """``X = X(K, L)`` and the next gain ``(R1 + B1'XB1)^{-1} B1'X A_L``, with ``lambda_min(R1 + B1'XB1)``.

    Raises :class:`NotStabilizingError` when ``A_L - B1 K`` is not Schur (the value equation's solve
    decides) or ``R1 + B1'XB1`` is not positive definite.
    """
    game = problem.game
    X, rho = try_value_lyapunov(problem.A_L - game.B1 @ K, symmetrize(problem.Qt + K.T @ game.R1 @ K))
    if X is None:
        raise NotStabilizingError(
            f"the follower's Riccati equation at this leader policy has no stabilizing solution "
            f"(a gain of its refinement has spectral radius {rho:.6g})"
        )
    B1X = game.B1.T @ X
    BXB = symmetrize(B1X @ game.B1)
    E = game.R1 + BXB  # symmetric: R1 is
    if E.shape[0] == 1:  # one input: no eigenvalue decomposition needed
        E_min, BXB_norm = float(E[0, 0]), abs(float(BXB[0, 0]))
    else:  # and ||B1'XB1||_2 of the symmetric m1 x m1 matrix, both spectra from one LAPACK call
        pair = np.empty((2, *E.shape))  # the stack np.stack builds, without its checks
        pair[0], pair[1] = E, BXB
        spectra = np.linalg.eigvalsh(pair)
        E_min, BXB_norm = float(spectra[0, 0]), float(np.max(np.abs(spectra[1])))
    if not E_min > 1e3 * EPS * (game._R1_norm + BXB_norm):
        raise NotStabilizingError(
            "{curvature} is not positive definite at an iterate of the refinement, so neither at the "
            "maximal solution (the iterates decrease to it) (smallest eigenvalue {E_min:.6g}): {objective} "
            "has no {optimum}",
            player=1,
            E_min=E_min,
        )
    return X, solve_symmetric(E, B1X @ problem.A_L), E_min


def _stalled(step: float, previous: float | None) -> bool:
    """Whether a Newton step failed to halve the last one (quadratic convergence would have).

    Newton's steps stall where rounding, magnified by the equation's conditioning, is as large as the
    step; the refinements then stop if the residual is at its rounding floor (:func:`_solved_to_floor`).
    A fixed :data:`REFINE_RTOL` alone is met there only by chance, while an equation with no real
    solution, whose iterates also wander, keeps a residual far above the floor (the cases:
    ``docs/findings.md``). Steps that fail to halve far from the solution (linear convergence) are not
    at the floor either, so the size of the step is not part of the test.
    """
    return previous is not None and 2.0 * step > previous


def _solved_to_floor(
    A_cl: np.ndarray, A_cl_terms: np.ndarray, M: np.ndarray, M_terms: float, X: np.ndarray
) -> bool:
    """Whether ``X`` solves the Riccati equation to its rounding floor, judged in closed-loop form.

    ``A_cl`` and ``M`` are the next Newton step's Stein equation ``X = A_cl' X A_cl + M``, built from the
    gains of ``X`` itself; at those gains the Riccati residual equals that equation's residual, and an
    error of the gains changes it only to second order (the gains are the stationary point of the
    quadratic it minimaxes). Its rounding floor is a few ``eps`` times the terms that compute it:
    ``A_cl' X A_cl`` with ``A_cl = A - B [K; L]`` formed from terms ``A_cl_terms = |A| + |B||[K; L]|``
    (entrywise), hence ``|A_cl_terms|'|X||A_cl|`` (:func:`lqgame.linalg.term_magnitude`); ``M_terms``,
    the size of the terms that built ``M``; and ``X``. That holds whatever the scale of the open-loop
    ``A'XA``: a residual relative to it reaches its floor far from the solution where
    ``||A|| >> ||A_cl||``, this one does not (``docs/findings.md``). At the floor when below
    :data:`STALLED_RESIDUAL_RTOL`.
    """
    residual = frobenius(A_cl.T @ X @ A_cl + M - X)
    terms = term_magnitude(A_cl_terms.T, X, A_cl) + M_terms + frobenius(X)
    return residual <= STALLED_RESIDUAL_RTOL * terms


def _follower_residual(problem: _FollowerProblem, X: np.ndarray) -> float:
    """The follower equation's relative residual ``||Res(X)||_F / (||A_L'XA_L|| + ||Q - L'R2L|| + ||X||)``."""
    AXA = problem.A_L.T @ X @ problem.A_L
    residual = frobenius(_follower_map_terms(problem.game, problem.A_L, problem.Qt, X, AXA))
    scale = frobenius(AXA) + frobenius(problem.Qt) + frobenius(X)
    return residual / max(scale, np.finfo(float).tiny)


def _follower_stalled_at_floor(problem: _FollowerProblem, K: np.ndarray, X: np.ndarray) -> bool:
    """Whether ``X`` solves the follower's equation to its rounding floor, ``K`` the gain of ``X``
    (:func:`_solved_to_floor`; ``A_cl = A - B2 L - B1 K``)."""
    game = problem.game
    A_cl = problem.A_L - game.B1 @ K
    A_cl_terms = np.abs(game.A) + np.abs(game.B2) @ np.abs(problem.L) + np.abs(game.B1) @ np.abs(K)
    M_terms = frobenius(problem.Qt) + term_magnitude(K.T, game.R1, K)
    return _solved_to_floor(A_cl, A_cl_terms, symmetrize(problem.Qt + K.T @ game.R1 @ K), M_terms, X)


def _refine_follower(
    problem: _FollowerProblem, K: np.ndarray, max_steps: int, spectrum: bool, first=None
) -> FollowerRiccatiSolution:
    """Hewer's iteration from the gain ``K`` until it settles, and the acceptance checks.

    ``first`` is the first step's :func:`_hewer_step` when the caller has made it already.
    """
    game = problem.game
    previous, Xs, floor = None, [], None
    for _ in range(max_steps):
        X, K_new, E_min = _hewer_step(problem, K) if first is None else first
        first = None
        step = frobenius(K_new - K) / max(frobenius(K_new), 1.0)
        K = K_new  # X is the value of the previous gain; K_new is the gain of X
        Xs = Xs[-2:] + [X]
        if _settled(step, previous):
            break
        if _stalled(step, previous) and _follower_stalled_at_floor(problem, K, X):
            floor = _floor_estimate(Xs)
            break  # the steps stopped shrinking at a solution to working precision
        previous = step
    else:
        raise NotStabilizingError(
            "the follower's Riccati equation at this leader policy has no stabilizing solution: Hewer's "
            "iteration did not settle in {max_steps} steps (last relative gain change {step:.3g}); "
            "{objective} may be unbounded {bound} or have no {optimum}",
            player=1,
            max_steps=max_steps,
            step=step,
        )
    A_cl = problem.A_L - game.B1 @ K
    eig, rho = closed_loop_certificate(A_cl, spectrum)
    residual = _follower_residual(problem, X)
    if not (rho < 1.0 and residual <= RESIDUAL_RTOL):
        raise NotStabilizingError(
            f"the follower's Riccati equation has no stabilizing solution that could be computed accurately "
            f"(relative residual {residual:.3g}, spectral radius {rho:.6g})"
        )
    return FollowerRiccatiSolution(
        K=K, X=X, closed_loop_eigenvalues=eig, E_min=E_min, closed_loop=A_cl, floor=floor
    )


def _floor_estimate(Xs: list[np.ndarray]) -> float:
    """Twice the largest relative change of ``X`` over a refinement's last two steps at its floor.

    At the rounding floor each Newton step lands within the radius ``r`` of the solution that rounding,
    magnified by the equation's conditioning, allows, and the steps there are of that size: the last
    iterates ``Xs`` (two or three) give ``r`` by the largest of their changes, twice it for the iterate's
    error.
    """
    X = Xs[-1]
    change = max(frobenius(b - a) for a, b in zip(Xs, Xs[1:]))
    return 2.0 * change / max(frobenius(X), np.finfo(float).tiny)


# --------------------------------------------------------------------- GARE
@dataclass(frozen=True)
class GARESolution:
    """Stabilizing solution of the game's GARE (ERRATA 4).

    Attributes
    ----------
    X : (n, n) ndarray
        ``X*``, the value matrix of the GARE point.
    K : (m1, n) ndarray
        ``K*``, player 1's gain.
    L : (m2, n) ndarray
        ``L*``, player 2's gain.
    Y : (n, n) ndarray
        ``Y*``, state matrix of the closed loop.
    value : float
        ``Tr(X* Sigma)``.
    closed_loop : (n, n) ndarray
        ``A - B1 K* - B2 L*`` (with a discount ``b``: ``sqrt(b) (A - B1 K* - B2 L*)``, the folded game's),
        certified Schur by the solve.
    closed_loop_eigenvalues : (n,) complex ndarray
        Eigenvalues of ``closed_loop``.
    spectral_radius : float
        Their largest modulus (below 1). This and ``closed_loop_eigenvalues`` are computed on first
        access and cached: the solve certifies stability by the squarings that sum ``Y`` and needs no
        eigenvalue decomposition.
    residual : float
        Relative GARE residual ``||Res(X*)||_F / (||Q|| + ||A'X*A|| + ||X*||)``.
    floor : float or None
        Where Newton's refinement ended at its rounding floor, the estimate of ``X*``'s relative error
        that its last step gives (as :attr:`FollowerRiccatiSolution.floor`); None where it settled
        quadratically.
    convention : str
        The sign convention of ``K`` and ``L``, ``u1 = K x``, ``u2 = L x``, ``x+ = A x - B1 u1 - B2 u2``.
    K_hinf : (m1, n) ndarray
        ``K*`` in the H-infinity convention ``u = -K_hinf x``.
    """

    X: np.ndarray
    K: np.ndarray
    L: np.ndarray
    Y: np.ndarray
    value: float
    closed_loop: np.ndarray
    residual: float
    floor: float | None = None

    #: the sign convention of ``K`` and ``L`` (the conventions page)
    convention = GAME_CONVENTION

    @cached_property
    def closed_loop_eigenvalues(self) -> np.ndarray:
        return eigenvalues(self.closed_loop)

    @cached_property
    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.closed_loop_eigenvalues)))

    @property
    def K_hinf(self) -> np.ndarray:
        """``K*`` in the H-infinity convention ``u = -K_hinf x`` (``Bu = -B1``): ``-K``; ``L`` is the same."""
        return -self.K

    def __repr__(self) -> str:
        return (
            f"GARESolution(value={self.value:.10g}, rho={self.spectral_radius:.6g}, "
            f"residual={self.residual:.3g}; {self.convention})"
        )


def _stacked(game: LQGame) -> tuple[np.ndarray, np.ndarray]:
    """``B = [B1 B2]`` and ``R = blkdiag(R1, -R2)``."""
    m1 = game.m1
    R = np.zeros((m1 + game.m2, m1 + game.m2))  # scipy's block_diag costs 50 us on these small blocks
    R[:m1, :m1] = game.R1
    R[m1:, m1:] = -game.R2
    return np.hstack([game.B1, game.B2]), R


def gare_residual(game: LQGame, X: np.ndarray) -> float:
    """Relative residual of the GARE ``A'XA - X + Q - A'XB (R + B'XB)^{-1} B'XA`` at ``X`` (folded game)."""
    X = game_square(game, X, "X", "a value matrix")
    game = game.folded()
    return _gare_residual(game, *_stacked(game), X)


def _gare_residual(game: LQGame, B: np.ndarray, R: np.ndarray, X: np.ndarray) -> float:
    """:func:`gare_residual` on a game of the paper's form, with ``B`` and ``R`` of :func:`_stacked`."""
    G = R + B.T @ X @ B
    BXA = B.T @ X @ game.A
    AXA = game.A.T @ X @ game.A
    res = AXA - X + game.Q - BXA.T @ solve_general(G, BXA)
    scale = frobenius(game.Q) + frobenius(AXA) + frobenius(X)
    return frobenius(res) / max(scale, np.finfo(float).tiny)


def _gare_residual_rounding(
    game: LQGame, B: np.ndarray, R: np.ndarray, X: np.ndarray, KL: np.ndarray
) -> float:
    """A first-order bound on the rounding of :func:`_gare_residual` at ``X``, relative to its scale.

    The residual ``A'XA - X + Q - F'G^{-1}F`` (``F = B'XA``, ``G = R + B'XB``, ``KL = G^{-1}F``) sums terms of
    size ``|A'||X||A|``, ``X`` and ``Q``; forming ``F`` and ``G`` errs by ``dF <= gamma |B'||X||A|`` and
    ``dG <= gamma (|R| + |B'||X||B|)``, and the solve by a backward error ``gamma ||G||``. Since
    ``F'G^{-1} = KL'``, these move ``F'G^{-1}F`` by at most ``2 ||KL|| ||dF|| + ||KL||^2 ||dG||``, whatever
    the conditioning of ``G``. So

        ``gamma_k (T_0 + 2 ||KL||_2 ||B'||X||A|| + ||KL||_2^2 (|| |R| + |B'||X||B| || + ||G||)) / scale``

    with ``T_0 = || |A'||X||A| || + ||X|| + ||Q||``, ``k = n + m + 2``, and ``scale`` the residual's
    (:func:`_gare_residual`). Near ``gamma*``, where ``X`` and the gains grow, this is far above the fixed
    :data:`RESIDUAL_RTOL`: a residual below it is then rounding, not evidence against ``X``.
    """
    A, aB = game.A, np.abs(B)
    nrm = np.linalg.norm
    kl = float(nrm(KL, 2))
    t0 = term_magnitude(A.T, X, A) + float(nrm(X) + nrm(game.Q))
    t1 = 2.0 * kl * term_magnitude(B.T, X, A)
    t2 = kl**2 * float(nrm(np.abs(R) + aB.T @ np.abs(X) @ aB) + nrm(R + B.T @ X @ B))
    scale = float(nrm(game.Q) + nrm(A.T @ X @ A) + nrm(X))
    return gamma_k(game.n + B.shape[1] + 2) * (t0 + t1 + t2) / max(scale, np.finfo(float).tiny)


def _accepted(
    game: LQGame, B: np.ndarray, R: np.ndarray, X: np.ndarray, KL: np.ndarray, residual: float, floor
) -> bool:
    """Whether a refined, stabilizing ``X`` passes the residual check of :func:`solve_gare`.

    Its residual is below :data:`RESIDUAL_RTOL`, or, where Newton's refinement ended at its rounding floor
    (``floor`` not None) and the pencil is clear of the unit circle (:data:`PENCIL_GAP`, so the stabilizing
    solution exists and is unique), below the rounding of the residual itself
    (:func:`_gare_residual_rounding`): ``X`` is then the solution to working precision, with the error
    ``floor`` reports.
    """
    if residual <= RESIDUAL_RTOL:
        return True
    if floor is None or not residual <= _gare_residual_rounding(game, B, R, X, KL):
        return False
    return _pencil_distance_to_unit_circle(game) > PENCIL_GAP


def _gare_stalled_at_floor(game: LQGame, B: np.ndarray, KL: np.ndarray, X: np.ndarray) -> bool:
    """Whether ``X`` solves the GARE to its rounding floor, ``KL = [K; L]`` the gains of ``X``
    (:func:`_solved_to_floor`)."""
    K, L = KL[: game.m1], KL[game.m1 :]
    M = symmetrize(game.Q + K.T @ game.R1 @ K - L.T @ game.R2 @ L)
    M_terms = frobenius(game.Q) + term_magnitude(K.T, game.R1, K) + term_magnitude(L.T, game.R2, L)
    A_cl_terms = np.abs(game.A) + np.abs(B) @ np.abs(KL)
    return _solved_to_floor(game.A - B @ KL, A_cl_terms, M, M_terms, X)


def _pencil(game: LQGame) -> tuple[np.ndarray, np.ndarray]:
    """The GARE's symplectic pencil ``M - lambda L``: ``M = [A 0; -Q I]``, ``L = [I G; 0 A']``,
    ``G = B R^{-1} B'``."""
    n = game.n
    B, R = _stacked(game)
    G = B @ np.linalg.solve(R, B.T)
    Z, I = np.zeros((n, n)), np.eye(n)
    return np.block([[game.A, Z], [-game.Q, I]]), np.block([[I, G], [Z, game.A.T]])


def _pencil_distance_to_unit_circle(game: LQGame) -> float:
    """Smallest ``| |lambda| - 1 |`` over the finite eigenvalues of the GARE's symplectic pencil."""
    lam = sla.eigvals(*_pencil(game))
    lam = lam[np.isfinite(lam)]
    return float(np.min(np.abs(np.abs(lam) - 1.0))) if lam.size else float("inf")


def _stable_basis_condition(game: LQGame) -> float:
    """``cond(U1)`` of an orthonormal basis ``[U1; U2]`` of the pencil's stable deflating subspace.

    The stabilizing solution is ``X = U2 U1^{-1}`` and exists exactly when ``U1`` is invertible (the pencil
    clear of the unit circle); ``eps cond(U1)`` is the relative rounding with which double precision can
    tell an invertible ``U1`` from a singular one.
    """
    with np.errstate(all="ignore"):
        *_, Z = sla.ordqz(*_pencil(game), sort="iuc", output="real")
    return float(np.linalg.cond(Z[: game.n, : game.n]))


#: the pencil's eigenvalues count as clear of the unit circle beyond this distance: eigenvalues on the circle
#: come in pairs ``(lambda, 1/conj(lambda))`` that coalesce, which a perturbation of ``eps`` moves by about
#: ``sqrt(eps)`` (times their conditioning, here taken as 1e3)
PENCIL_GAP = 1e3 * float(np.sqrt(EPS))


def _no_solution(game: LQGame, why: str) -> AssumptionError:
    """The error of a game whose GARE's stabilizing solution was not found, with the pencil's gap.

    Where ``(A, [B1 B2])`` is stabilizable, the pencil is clear of the unit circle
    (:data:`PENCIL_GAP`) and its stable subspace's ``U1`` is singular to within the rounding of
    the basis (``eps cond(U1) >= 1e-2``, the error model's resolvability), double precision cannot
    decide whether a stabilizing solution exists: an :class:`UnresolvedError` says so, instead of
    claiming there is none (``A = diag(1e8, 0.5)`` has one, of size ``4.6e16``, that no
    double-precision solve reaches). Where ``U1`` is resolvably invertible the solution exists, and a
    solve that did not reach it is unresolved too (an :class:`UnresolvedError` that says the solution
    exists). Only a pencil within :data:`PENCIL_GAP` of the circle, or an unstabilizable game, gives the
    certified :class:`AssumptionError`.
    """
    try:
        distance = _pencil_distance_to_unit_circle(game)
        gap = (
            "; the symplectic pencil has eigenvalues on the unit circle to working precision"
            if distance == 0
            else f"; the symplectic pencil's eigenvalues come within {distance:.3g} of the unit circle"
        )
        clear = distance > PENCIL_GAP and is_stabilizable(game.A, np.hstack([game.B1, game.B2]))
        cond = _stable_basis_condition(game) if clear else 0.0
    except (np.linalg.LinAlgError, ValueError):
        gap, cond, clear = "", 0.0, False
    if clear and cond * EPS < 1e-2:
        return UnresolvedError(
            f"the game's GARE has a stabilizing solution, but no solve reached it accurately: the symplectic "
            f"pencil is clear of the unit circle (by {distance:.3g}) and the basis [U1; U2] of its stable "
            f"subspace has an invertible U1 (cond(U1) = {cond:.3g}), so X = U2 U1^-1 exists; the best "
            f"candidate was rejected ({why}); whether the saddle point's other conditions hold is not "
            f"resolved at this scale"
        )
    if not cond * EPS < 1e-2:
        return UnresolvedError(
            f"whether the game's GARE has a stabilizing solution is not resolved at this scale: the "
            f"symplectic pencil is clear of the unit circle (by {distance:.3g}), but the basis [U1; U2] "
            f"of its stable subspace, whose U1 must be invertible, has cond(U1) = {cond:.3g}, "
            f"{cond * EPS:.2g} times 1/eps; no solve reached a certified solution ({why}); "
            f"rescaling the game's state or inputs can resolve it"
        )
    return AssumptionError(
        f"the game's GARE has no stabilizing solution, so there is no stabilizing saddle point ({why}{gap})"
    )


def solve_gare(game: LQGame) -> GARESolution:
    """Stabilizing solution of the game's generalized algebraic Riccati equation.

    Solves (ERRATA 4)

        X = A'XA + Q - A'XB (R + B'XB)^{-1} B'XA,  B = [B1 B2],  R = blkdiag(R1, -R2),

    with ``[K*; L*] = (R + B'XB)^{-1} B'XA`` and ``A - B1K* - B2L*`` Schur, by
    structure-preserving doubling (:func:`_sda_dare`; if its result is rejected below, on the
    shifted state cost of :func:`_doubling_candidates`; if that fails too, by
    ``scipy.linalg.solve_discrete_are``) followed by Newton
    refinement (the joint Hewer step: ``X_k`` from the value Lyapunov equation at
    the gains, then the gains from ``X_k``; at most 60 steps, until they stop changing).
    The solution is accepted only if every refined closed loop is Schur and
    the relative GARE residual is below ``1e-8`` (:data:`RESIDUAL_RTOL`), or, where
    Newton's refinement ended at its rounding floor and the pencil is clear of the unit
    circle, below the rounding of the residual's own evaluation (near ``gamma*`` of an
    H-infinity game, where ``X`` grows, that rounding is far above ``1e-8``): with an
    indefinite ``R``, ``scipy.linalg.solve_discrete_are`` can return a wrong matrix
    without an error when the symplectic pencil has eigenvalues on the unit circle.
    A game with a discount or cross terms is solved on its folded form
    (:meth:`lqgame.LQGame.folded`): ``X`` and ``Y`` are the same, ``K*`` and ``L*`` are
    returned in the user's coordinates, and the closed-loop eigenvalues are those of the
    discounted closed loop ``sqrt(b) (A - B1 K* - B2 L*)``.

    Raises
    ------
    AssumptionError
        If the GARE has no stabilizing solution (the game has no stabilizing
        saddle point of the kind Assumption 1 needs); the message gives the
        distance of the pencil's eigenvalues to the unit circle.
    UnresolvedError
        If no solve reached a certified solution but the pencil is clear of the unit circle:
        where its stable subspace's ``U1`` is resolvably invertible a solution exists that double
        precision did not reach accurately, elsewhere its existence is not resolved at this scale.

    Examples
    --------
    >>> from lqgame import LQGame
    >>> g = LQGame(A=[[0.9]], B1=[[1.0]], B2=[[0.5]], Q=[[1.0]], R1=[[1.0]], R2=[[4.0]])
    >>> s = solve_gare(g)
    >>> s.residual < 1e-12, s.spectral_radius < 1
    (True, True)
    """
    return gare_and_majorant(game, majorant=False)[0]


def gare_and_majorant(game: LQGame, majorant: bool = True) -> tuple[GARESolution, np.ndarray | None]:
    """:func:`solve_gare` and, with ``majorant``, the :func:`lqgame.linalg.congruence_majorant` ``Z`` of the
    error of ``X`` (folded game; None without ``majorant``, or where its equation could not be solved: the
    closed loop itself is certified Schur by the solve).

    ``|v' dX v| <= v' Z v`` to first order for the error ``dX`` that the rounding of the GARE's residual
    at ``X`` carries (:func:`value_residual_bound`): what :class:`lqgame.assumption.CurvatureRounding` reads.
    ``Z`` and the state matrix ``Y`` are summed from the same powers of the closed loop
    (:func:`lqgame.linalg.state_matrix_and_majorant`; ``Y`` is the same as without it).
    """
    std = game.folded()
    with blas_threads(game.n):
        sol, Z = _gare(std, majorant)
    if std is game:
        return sol, Z
    return dataclasses.replace(sol, K=game.user_policy("K", sol.K), L=game.user_policy("L", sol.L)), Z


def value_residual_bound(game: LQGame, X: np.ndarray, KL: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(A_cl, E)``: the closed loop ``A - B1K - B2L`` of the gains ``KL = [K; L]`` and the entrywise bound
    :func:`lqgame.linalg.stein_residual_bound` on the residual of ``X = A_cl' X A_cl + M`` at ``X``,
    ``M = Q + K'R1K - L'R2L`` (a game of the paper's form). At the GARE's gains of ``X`` that residual is
    the Riccati residual."""
    B = np.hstack([game.B1, game.B2])
    K, L = KL[: game.m1], KL[game.m1 :]
    A_cl = game.A - B @ KL
    M = symmetrize(game.Q + K.T @ game.R1 @ K - L.T @ game.R2 @ L)
    M_terms = (
        np.abs(game.Q) + np.abs(K.T) @ np.abs(game.R1) @ np.abs(K) + np.abs(L.T) @ np.abs(game.R2) @ np.abs(L)
    )
    A_terms = np.abs(game.A) + np.abs(B) @ np.abs(KL)
    return A_cl, stein_residual_bound(A_cl, A_terms, M, M_terms, X)


def _gare(game: LQGame, majorant: bool) -> tuple[GARESolution, np.ndarray | None]:
    """:func:`gare_and_majorant` on a game of the paper's form."""
    B, R = _stacked(game)
    out = None
    for X0 in _doubling_candidates(game.A, B, game.Q, R):
        if X0 is None:
            continue
        try:
            out = _refine_gare(game, B, R, X0, majorant)
            break
        except _RefinementFailed:
            out = None  # the next candidate, then scipy's direct solver decides (and words the error)
    if out is None:
        try:
            out = _refine_gare(game, B, R, scipy_dare(game.A, B, game.Q, R), majorant)
        except (np.linalg.LinAlgError, ValueError, _RefinementFailed) as exc:
            raise _no_solution(game, str(exc)) from None
    X, KL, A_cl, Y, Z, residual, floor = out
    m1 = game.m1
    sol = GARESolution(
        X=X,
        K=KL[:m1],
        L=KL[m1:],
        Y=Y,
        value=float(np.sum(X * game.Sigma)),
        closed_loop=A_cl,
        residual=residual,
        floor=floor,
    )
    return sol, Z


def _refine_gare(game: LQGame, B: np.ndarray, R: np.ndarray, X0: np.ndarray, majorant: bool):
    """Newton refinement of a direct GARE solution ``X0`` and the acceptance checks of :func:`solve_gare`.

    Returns ``(X, KL, A_cl, Y, Z, residual, floor)`` (:func:`_state_and_majorant`'s ``Y`` and ``Z``);
    raises :class:`_RefinementFailed`.
    """
    m1 = game.m1

    def gains(X):
        return solve_general(symmetrize(R + B.T @ X @ B), B.T @ X @ game.A)

    try:
        if not np.all(np.isfinite(X0)):
            raise np.linalg.LinAlgError("non-finite solution")
        KL = gains(symmetrize(X0))
        settled, previous, Xs, floor = False, None, [], None
        for _ in range(REFINE_MAX_STEPS):
            K, L = KL[:m1], KL[m1:]
            # the value equation's solve decides stability too (X is None unless the closed loop is Schur)
            A_cl, M = game.A - B @ KL, symmetrize(game.Q + K.T @ game.R1 @ K - L.T @ game.R2 @ L)
            X, rho = try_value_lyapunov(A_cl, M)
            if X is None:
                raise _RefinementFailed(f"a refined closed loop has spectral radius {rho:.6g}")
            KL_new = gains(X)
            step = frobenius(KL_new - KL) / max(frobenius(KL_new), 1.0)
            KL, Xs = KL_new, Xs[-2:] + [X]
            if _settled(step, previous):
                settled = True
                break
            if _stalled(step, previous) and _gare_stalled_at_floor(game, B, KL, X):
                settled, floor = True, _floor_estimate(Xs)  # stopped shrinking at working precision
                break
            previous = step
        if not settled:
            raise _RefinementFailed(f"Newton's refinement did not settle in {REFINE_MAX_STEPS} steps")
    except (np.linalg.LinAlgError, ValueError, NotStabilizingError) as exc:
        raise _RefinementFailed(str(exc)) from None
    A_cl = game.A - B @ KL
    residual = _gare_residual(game, B, R, X)
    if not (np.all(np.isfinite(KL)) and _accepted(game, B, R, X, KL, residual, floor)):
        raise _rejected(residual, A_cl)
    Y, Z = _state_and_majorant(game, X, KL, A_cl, residual, majorant)
    return X, KL, A_cl, Y, Z, residual, floor


def _rejected(residual: float, A_cl: np.ndarray) -> _RefinementFailed:
    """Why a refined GARE candidate with closed loop ``A_cl`` was rejected."""
    rho = spectral_radius(A_cl)
    why = f"the best candidate has relative residual {residual:.3g} and spectral radius {rho:.6g}"
    return _RefinementFailed(why)


def _state_and_majorant(
    game: LQGame, X: np.ndarray, KL: np.ndarray, A_cl: np.ndarray, residual: float, majorant: bool
) -> tuple[np.ndarray, np.ndarray | None]:
    """``Y = A_cl Y A_cl' + Sigma`` and, with ``majorant``, the error majorant of :func:`gare_and_majorant`,
    once ``A_cl`` is certified Schur: by the squarings that sum ``Y``
    (:func:`lqgame.linalg.squared_state_matrix`), or by its eigenvalues where they give no certificate;
    :class:`_RefinementFailed` where it is not Schur."""
    E = value_residual_bound(game, X, KL)[1] if majorant else None
    out = squared_state_matrix(A_cl, game.Sigma, E)
    if out is not None:
        return out
    if not spectral_radius(A_cl) < 1.0:
        raise _rejected(residual, A_cl)
    if majorant:
        return state_matrix_and_majorant(A_cl, game.Sigma, E)
    return solve_state_lyapunov(A_cl, game.Sigma), None
