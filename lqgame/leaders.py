"""The leader's update rules, their registry, and the state they read.

The loop (:mod:`lqgame.loop`) always lets player 2 (``L``) lead on a working game; a
K-leader runs on the mirrored game (ERRATA 13), where ascent in the mirrored ``L`` is
descent in the original ``K``. At the current iterate the follower has answered with
``K(L)``, ``X`` is their value matrix, ``V = -R2 L - B2' X A_KL`` and
``O = R2 - B2'XB2 + B2'XB1 (R1 + B1'XB1)^{-1} B1'XB2``: a :class:`LeaderState`.

========================  ==================================  ===================  =====================
update                    new policy                          default step         admissible steps
========================  ==================================  ===================  =====================
``natural-gradient``      ``L + 2 eta V`` (Alg. 1 / Alg. 3)   ``1/(2 lmax(O))``    ``eta <= 1/lmax(O)``
``quasi-newton``          ``L + 2 eta O^{-1} V`` (Alg. 2)     ``1/2``              ``0 < eta < 1``
``gradient``              ``L + eta 2 V Y`` (baseline, C8)    backtracking         none guaranteed
``projected-gradient``    ``P_Omega(L + eta 2 V Y)`` (Zhang)  backtracking         none guaranteed
========================  ==================================  ===================  =====================

``Omega = {L : Q - L'R2L >= zeta I}`` is Zhang et al.'s projection set; the projection is in
the Frobenius norm.

Adding an update rule is one function ``propose(state, eta) -> L_new`` and one entry of
:data:`LEADER_UPDATES`; the loop, the option checks and the command line's choices all read
their names from it.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.optimize as sopt

from .errors import AssumptionError
from .followers import BestResponse
from .game import LQGame
from .linalg import (
    frobenius,
    gamma,
    max_eig,
    min_eig,
    ratio,
    solve_general,
    solve_positive,
    solve_state_lyapunov,
    symmetric_eig_extremes,
    symmetrize,
    term_magnitude,
)
from .policy import curvature

__all__ = [
    "DISTANCE_WORDS",
    "PLAYER_SCALE_FLOOR",
    "saddle_newton_step",
    "equilibrium_distance",
    "distance_rounding",
    "LEADERS",
    "UPDATES",
    "LeaderState",
    "LeaderUpdate",
    "LEADER_UPDATES",
    "project_onto_omega",
    "in_omega",
    "omega_matrix",
]

#: who can lead: player 2 (``L``, the maximizer) or player 1 (``K``, the minimizer)
LEADERS = ("L", "K")


class LeaderState:
    """Leader-frame quantities at one leader policy (player 2 leads on ``game``).

    Parameters
    ----------
    game : LQGame
        The working game (the mirrored one when K leads).
    L : (m2, n) ndarray
        The leader's policy.
    response : BestResponse
        The follower's answer ``K(L)`` (its ``X`` is the pair's value matrix).
    zeta : float or None
        Zhang et al.'s ``zeta`` (projected-gradient runs only).
    follower_tol : float or None
        The tolerance the response was solved to.

    Attributes
    ----------
    K, X, value : the follower's gain, the value matrix and ``f(K, L)``.
    A_cl : ``A - B1 K - B2 L``.
    V : ``-R2 L - B2' X A_cl``; ``scale`` is ``|| |R2| |L| ||_F + || |B2'| |X| |A_cl| ||_F``, the size
        of the terms ``V`` sums (:func:`lqgame.linalg.term_magnitude`), computed on first use.
    O, O_min, O_max : ``O`` at ``X`` and its extreme eigenvalues.
    eigenvalues : the closed loop's eigenvalues when the follower computed them, else None.
    """

    def __init__(
        self,
        game: LQGame,
        L: np.ndarray,
        response: BestResponse,
        zeta: float | None = None,
        follower_tol: float | None = None,
    ):
        self.game, self.L, self.response, self.zeta = game, L, response, zeta
        self.follower_tol = follower_tol
        self.K, self.X, self.value = response.gain, response.X, response.value
        self.A_cl = game.A - game.B1 @ self.K - game.B2 @ L
        B1X, B2X = game.B1.T @ self.X, game.B2.T @ self.X
        self.V = -(game.R2 @ L) - B2X @ self.A_cl
        # the action Hessian's blocks: the follower's curvature E = R1 + B1'XB1 and the coupling T = B1'XB2;
        # the follower's own residual U = R1 K - B1'X A_cl (zero to rounding for the exact follower)
        self.E, self.T = symmetrize(game.R1 + B1X @ game.B1), B1X @ game.B2
        self.U = game.R1 @ self.K - B1X @ self.A_cl
        self.O = curvature(game, B2X, self.E, self.T)
        self.O_min, self.O_max = symmetric_eig_extremes(self.O)
        self._Y = None
        self.eigenvalues = response.closed_loop_eigenvalues

    def saddle_step(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The saddle point's Newton step ``(dK, dL)`` from this pair (:func:`saddle_newton_step`)."""
        return saddle_newton_step(self.E, self.T, self.T.T, self.O, self.U, self.V)

    @property
    def follower_closed_loop(self) -> np.ndarray:
        """The closed loop formed as the follower forms it, ``(A - B2 L) - B1 K`` (bitwise eigenvalues)."""
        return (self.game.A - self.game.B2 @ self.L) - self.game.B1 @ self.K

    @functools.cached_property
    def scale(self) -> float:
        """``|| |R2| |L| ||_F + || |B2'| |X| |A_cl| ||_F``: the size of the terms ``V`` sums.

        Not the size of ``V``'s two parts: where they cancel (a heavy ``R2`` against a small ``L``, as on
        COMPleib's H-infinity games) the parts' norms would put ``V``'s rounding above tol.
        """
        g = self.game
        return term_magnitude(g.R2, self.L) + term_magnitude(g.B2.T, self.X, self.A_cl)

    @property
    def Y(self) -> np.ndarray:
        """``Y = A_cl Y A_cl' + Sigma``, solved on first use."""
        if self._Y is None:
            self._Y = solve_state_lyapunov(self.A_cl, self.game.Sigma)
        return self._Y

    @property
    def Y_max(self) -> float:
        return max_eig(self.Y)

    @property
    def gradient(self) -> np.ndarray:
        """Euclidean gradient of the leader's value function: ``2 V Y``."""
        return 2.0 * self.V @ self.Y

    @staticmethod
    def relative(M: np.ndarray, scale: float) -> float:
        """``||M||_F / scale`` (0 for a zero ``M`` at zero scale, inf otherwise)."""
        return ratio(frobenius(M), scale)

    @property
    def natural_residual(self) -> float:
        """The stopping quantity ``||V||_F / (||R2 L||_F + ||B2' X A_cl||_F)``."""
        return self.relative(self.V, self.scale)


# ----------------------------------------------------------------- the distance to the equilibrium
#: the leader's distance to the equilibrium is relative to its own gain, or to this fraction of the pair's
#: where its gain is smaller (:func:`equilibrium_distance`)
PLAYER_SCALE_FLOOR = 1e-3
#: how the stopping quantity of every leader is named in a run's reasons
DISTANCE_WORDS = "estimated relative distance to the equilibrium"


def saddle_newton_step(
    G11: np.ndarray, G12: np.ndarray, G21: np.ndarray, O: np.ndarray, U: np.ndarray, V: np.ndarray
) -> tuple[np.ndarray, np.ndarray] | None:
    """The Newton step ``(dK, dL)`` of the saddle point from a pair, or None where a block is singular.

        G [dK; dL] = -[U; V],  so  dL = O^{-1} (V - G21 G11^{-1} U),  dK = -G11^{-1} (U + G12 dL),

    with the action Hessian ``G = [[G11, G12], [G21, G22]]`` (``G11 = E = R1 + B1'XB1``,
    ``G12 = G21' = B1'XB2``, ``G22 = -(R2 - B2'XB2)``), the leader's curvature
    ``O = G21 G11^{-1} G12 - G22`` and the players' residuals ``U = R1 K - B1'X A_cl``,
    ``V = -R2 L - B2'X A_cl`` (half their natural gradients). Near the saddle point ``U`` and ``V`` are
    linear in the pair with the action Hessian (``X`` moves only to second order where they are small),
    so ``(K + dK, L + dL)`` is ``(K*, L*)`` to first order whatever ``cond(O*)`` and ``cond(E*)``. With the
    follower at its best response (``U = 0``), ``dL = O^{-1} V`` is Algorithm 2's step (``V = -O (L - L*)``
    to first order, ERRATA 16); the term ``G21 G11^{-1} U`` takes out what the follower's own error adds to
    ``V``, which ``O^{-1}`` would otherwise amplify by up to ``1/lambda_min(O)``. The model-free loop passes
    its estimates of the same blocks (``G21`` need not be ``G12'`` there).
    """
    try:  # one factorization of G11 for both of its solves: G11^{-1} [U, G12]
        own_coupling = solve_general(G11, np.concatenate((U, G12), axis=1))
        own, coupling = own_coupling[:, : U.shape[1]], own_coupling[:, U.shape[1] :]
        dL = solve_general(O, V - G21 @ own)
    except np.linalg.LinAlgError:
        return None
    return -own - coupling @ dL, dL


def equilibrium_distance(dK: np.ndarray, dL: np.ndarray, K_star: np.ndarray, L_star: np.ndarray) -> float:
    """The estimated distance of a pair to the equilibrium, relative to the equilibrium.

        max(||(dK, dL)||_F / ||(K*, L*)||_F, ||dL||_F / s),   s = max(||L*||_F, f ||(K*, L*)||_F),

    from the saddle's Newton step ``(dK, dL)`` (:func:`saddle_newton_step`) and the estimate
    ``(K*, L*) = (K + dK, L + dL)`` in the user's coordinates (the leader's policy is ``L``, in the
    leader's frame); ``f`` is :data:`PLAYER_SCALE_FLOOR`. The leader's own error is measured against its
    own gain as well, so that a large follower gain does not hide it, and a nearly zero ``L*`` (as with
    ``B2 = 0``) against a fraction of the pair's.
    """
    return _relative_step(frobenius(dK), frobenius(dL), K_star, L_star)


def _relative_step(dK: float, dL: float, K_star: np.ndarray, L_star: np.ndarray) -> float:
    """:func:`equilibrium_distance` from the norms ``dK = ||dK||_F``, ``dL = ||dL||_F`` of a step."""
    L_norm = frobenius(L_star)
    pair = math.hypot(frobenius(K_star), L_norm)
    own = max(L_norm, PLAYER_SCALE_FLOOR * pair)
    return max(ratio(math.hypot(dK, dL), pair), ratio(dL, own))


def distance_rounding(state: LeaderState, K_star: np.ndarray, L_star: np.ndarray) -> float:
    """The rounding of :func:`equilibrium_distance` at ``state``: the distance it cannot resolve.

    The Newton step solves with ``U = R1 K - B1'X A_cl`` and ``V = -R2 L - B2'X A_cl``, and ``A_cl`` is
    formed as ``A - B1 K - B2 L``: the products sum terms of sizes ``|R1||K| + |B1'||X| A_t`` and
    ``|R2||L| + |B2'||X| A_t`` with ``A_t = |A| + |B1||K| + |B2||L|``, which ``A_cl`` can cancel far below
    (``A = diag(1e5, 0.5)``: gains of ``2e5`` leave ``A_cl`` of ``0.2``), so ``U`` and ``V`` err by
    ``gamma_{n+m+2}`` times those (``rho_U``, ``rho_V``, Frobenius norms). Through the step's solves
    (:func:`saddle_newton_step`), ``||dL||`` errs by ``(rho_V + ||T|| rho_U / e) / o`` and ``||dK||`` by
    ``(rho_U + ||T|| err_dL) / e``, ``e`` and ``o`` the smallest eigenvalue magnitudes of ``E`` and ``O``;
    the result is those errors as :func:`equilibrium_distance` measures a step (``inf`` where ``E`` or
    ``O`` is singular).
    """
    g, K, L, X = state.game, state.K, state.L, np.abs(state.X)
    A_t = np.abs(g.A) + np.abs(g.B1) @ np.abs(K) + np.abs(g.B2) @ np.abs(L)
    k = g.n + g.m1 + g.m2 + 2
    rho_U = gamma(k) * frobenius(np.abs(g.R1) @ np.abs(K) + np.abs(g.B1.T) @ X @ A_t)
    rho_V = gamma(k) * frobenius(np.abs(g.R2) @ np.abs(L) + np.abs(g.B2.T) @ X @ A_t)
    e = float(np.min(np.abs(np.linalg.eigvalsh(state.E)))) if state.E.size else np.inf
    o = min(abs(state.O_min), abs(state.O_max))
    if not (e > 0 and o > 0):
        return np.inf
    T = float(np.linalg.norm(state.T, 2)) if state.T.size else 0.0
    err_L = (rho_V + T * rho_U / e) / o
    return _relative_step((rho_U + T * err_L) / e, err_L, K_star, L_star)


# ----------------------------------------------------------------- the rules
def _natural_gradient(state, eta):
    return state.L + 2.0 * eta * state.V


def _quasi_newton(state, eta):
    return state.L + 2.0 * eta * solve_positive(state.O, state.V)


def _gradient(state, eta):
    return state.L + eta * state.gradient


def _projected_gradient(state, eta):
    return project_onto_omega(state.game, state.L + eta * state.gradient, state.zeta)


def _metric_step(state):
    # the NG step measured in the metric Y: the Hessian of g scales like O (x) Y
    return 1.0 / (2.0 * state.O_max * state.Y_max)


def _gradient_mapping_residual(state, step):
    """The projected baseline's stationarity, ``||(P(L + eta G) - L) / eta|| / (2 scale lmax(Y))``."""
    eta = float(step) if step is not None else _metric_step(state)
    L_trial = _projected_gradient(state, eta)
    return state.relative((L_trial - state.L) / eta, 2.0 * state.scale * state.Y_max)


def _gradient_progress(state, L_new, eta):
    return float(np.sum(state.gradient**2))


def _mapping_progress(state, L_new, eta):
    return float(np.sum(((L_new - state.L) / eta) ** 2))


def _projected_stop(state, step, tol):
    """Where the projected baseline stops short of the equilibrium: its gradient mapping at most ``tol`` with
    the projection active (``L`` on the boundary of ``Omega``), a stationary point of the projected problem
    that is not one of ``g``; None otherwise (the distance to the equilibrium decides)."""
    residual = _gradient_mapping_residual(state, step)
    zeta = state.zeta
    if residual > tol or in_omega(state.game, state.L, zeta * (1 + 1e-6) + 1e-12):
        return None
    return (
        f"stopped at a projected stationary point: relative gradient mapping {residual:.3g} <= tol "
        f"{tol:.3g}, where the projection is active (L on the boundary of Omega, zeta={zeta:.3g}), so this "
        f"is not a stationary point of g (relative natural gradient {state.natural_residual:.3g})"
    )


def _inside_omega(game, L0, zeta):
    """Zhang et al.'s set needs ``Q - zeta I > 0`` and a start inside it (default ``zeta = 1e-3 lmin(Q)``)."""
    if zeta is None:
        zeta = max(1e-3 * min_eig(game.Q), 0.0)
    omega_matrix(game, zeta)  # AssumptionError unless Q - zeta I is positive definite
    if not in_omega(game, L0, zeta):
        raise AssumptionError(
            f"the start is outside Zhang et al.'s set Omega = {{L : Q - L'R2L >= zeta I}} (zeta={zeta:.3g})"
        )
    return zeta


@dataclass(frozen=True)
class LeaderUpdate:
    """One leader update rule.

    Attributes
    ----------
    name : str
    propose : callable
        ``propose(state, eta) -> new policy`` (``state`` a :class:`LeaderState`).
    default_step : callable
        ``default_step(state) -> eta``: the paper's default (or the first trial of the line search).
    admissible : callable
        ``admissible(state, eta) -> bool``: whether the theory covers ``eta``.
    step_rule : str
        How the default step is chosen, as a run's ``step_rule`` reports it.
    line_search : bool
        With the default step, halve ``eta`` until the follower's problem at the new policy is
        solvable, ``O`` stays positive definite and the leader's value rises (for rules
        without an admissible range).
    k_leader : str
        Empty when the rule has a K-leader form; otherwise why not (the error message).
    inexact_follower : bool
        Whether ``follower_tol="adaptive"`` may be used (steps that need no line search on
        the follower's values).
    quadratic : bool
        The rule converges quadratically, so an inexact follower must be solved to the
        square of the leader's residual.
    takes_zeta : bool
        The rule uses Zhang et al.'s ``zeta`` (and ``prepare`` checks the start).
    model_free : bool
        The rule needs only ``L``, ``V`` and ``O``, which rollouts estimate, so the model-free
        loop (:func:`lqgame.modelfree.solve`) offers it.
    progress : callable
        ``progress(state, L_new, eta) -> float``: the squared ascent the line search's
        Armijo test asks a fraction of.
    stationary : callable or None
        ``stationary(state, step, tol) -> str | None``: why the rule stops at a stationary point of its
        own that is not the equilibrium (the projected baseline's), or None; the loop's stopping
        quantity is the distance to the equilibrium for every rule.
    prepare : callable or None
        ``prepare(game, L0, zeta) -> zeta``: checks of the start specific to the rule.
    """

    name: str
    propose: Callable
    default_step: Callable
    admissible: Callable
    step_rule: str
    line_search: bool = False
    k_leader: str = ""
    inexact_follower: bool = False
    quadratic: bool = False
    takes_zeta: bool = False
    model_free: bool = False
    progress: Callable = _gradient_progress
    stationary: Callable | None = None
    prepare: Callable | None = None


_BACKTRACKING = "backtracking from eta_j = 1/(2 lambda_max(O_j) lambda_max(Y_j))"

LEADER_UPDATES: dict[str, LeaderUpdate] = {
    "natural-gradient": LeaderUpdate(
        "natural-gradient",
        _natural_gradient,
        default_step=lambda s: 1.0 / (2.0 * s.O_max),
        admissible=lambda s, eta: 0.0 < eta <= 1.0 / s.O_max,
        step_rule="default eta_j = 1/(2 lambda_max(O_j))",
        inexact_follower=True,
        model_free=True,
    ),
    "quasi-newton": LeaderUpdate(
        "quasi-newton",
        _quasi_newton,
        default_step=lambda s: 0.5,
        admissible=lambda s, eta: 0.0 < eta < 1.0,
        step_rule="default eta = 1/2",
        inexact_follower=True,
        quadratic=True,
        model_free=True,
    ),
    "gradient": LeaderUpdate(
        "gradient",
        _gradient,
        default_step=_metric_step,
        admissible=lambda s, eta: False,
        step_rule=_BACKTRACKING,
        line_search=True,
    ),
    "projected-gradient": LeaderUpdate(
        "projected-gradient",
        _projected_gradient,
        default_step=_metric_step,
        admissible=lambda s, eta: False,
        step_rule=_BACKTRACKING,
        line_search=True,
        takes_zeta=True,
        k_leader=(
            "update='projected-gradient' is Zhang et al.'s projected nested gradient for the maximizer "
            "L; it has no K-leader form (use leader='L')"
        ),
        progress=_mapping_progress,
        stationary=_projected_stop,
        prepare=_inside_omega,
    ),
}
#: the names of the update rules, in the registry's order
UPDATES = tuple(LEADER_UPDATES)


# ------------------------------------------------------------- projection
def omega_matrix(game, zeta: float) -> np.ndarray:
    """``M = Q - zeta I`` of Zhang et al.'s set ``Omega``; :class:`AssumptionError` unless ``M > 0``."""
    M = symmetrize(game.Q - zeta * np.eye(game.n))
    lam = min_eig(M)
    if not lam > 0:
        raise AssumptionError(
            f"projected-gradient: Zhang et al.'s set Omega = {{L : Q - L'R2L >= zeta I}} needs Q - zeta I "
            f"positive definite; found smallest eigenvalue {lam:.6g} (zeta={zeta:.6g})"
        )
    return M


def in_omega(game, L: np.ndarray, zeta: float, rtol: float = 1e-12) -> bool:
    """Whether ``Q - L'R2L - zeta I`` is positive semidefinite (up to ``rtol`` of ``||Q||``)."""
    M = symmetrize(game.Q - zeta * np.eye(game.n) - L.T @ game.R2 @ L)
    return min_eig(M) >= -rtol * max(np.linalg.norm(game.Q, 2), 1.0)


def project_onto_omega(
    game, L0: np.ndarray, zeta: float, *, tol: float = 1e-12, max_iter: int = 10_000
) -> np.ndarray:
    """Frobenius-norm projection onto ``Omega = {L : Q - L'R2L >= zeta I}`` (Zhang et al.).

    ``Omega`` is convex and compact when ``M = Q - zeta I`` is positive
    definite. For ``m2 = 1`` (``R2 = r``) it is the ellipsoid
    ``{l : r l M^{-1} l' <= 1}`` and the projection ``(I + mu r M^{-1})^{-1} l0'``
    is exact, with ``mu >= 0`` the root of a monotone secular equation. For
    ``m2 > 1`` it is computed from the dual problem
    ``max_{Lam >= 0} min_L 1/2 ||L - L0||^2 + <Lam, L'R2L - M>`` by projected
    gradient ascent on ``Lam`` (the inner minimizer solves
    ``L + 2 R2 L Lam = L0``), stopped when the dual step is below ``tol``; the
    result is then scaled toward 0 if needed so that it is feasible.

    Raises
    ------
    AssumptionError
        If ``Q - zeta I`` is not positive definite (``Omega`` is empty or has
        empty interior).
    """
    M = omega_matrix(game, zeta)
    if in_omega(game, L0, zeta, rtol=0.0):
        return L0.copy()
    if game.m2 == 1:
        r = float(game.R2[0, 0])
        d, W = np.linalg.eigh(r * np.linalg.inv(M))
        y = W.T @ L0[0]

        def excess(mu):
            return float(np.sum(d * (y / (1.0 + mu * d)) ** 2)) - 1.0

        hi = 1.0
        for _ in range(1100):  # excess(hi) falls below 0 by hi ~ 1e308 at the latest (or is NaN)
            if not excess(hi) > 0:
                break
            hi *= 2.0
        mu = sopt.brentq(excess, 0.0, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
        L = (W @ (y / (1.0 + mu * d)))[None, :]
    else:
        r, Wr = np.linalg.eigh(game.R2)
        L0t = Wr.T @ L0

        def inner(Lam):
            lam, Wl = np.linalg.eigh(Lam)
            Lt = (L0t @ Wl) / (1.0 + 2.0 * np.outer(r, np.maximum(lam, 0.0)))
            return Wr @ Lt @ Wl.T

        Lam = np.zeros((game.n, game.n))
        t = 1.0 / (4.0 * max(r) ** 2 * max(np.linalg.norm(L0, 2) ** 2, 1e-300) + 1.0)
        for _ in range(max_iter):
            L = inner(Lam)
            G = symmetrize(L.T @ game.R2 @ L - M)
            lam, Wl = np.linalg.eigh(Lam + t * G)
            Lam_new = (Wl * np.maximum(lam, 0.0)) @ Wl.T
            if frobenius(Lam_new - Lam) <= tol * max(frobenius(Lam_new), 1.0):
                Lam = Lam_new
                break
            Lam = Lam_new
        L = inner(Lam)
    if not in_omega(game, L, zeta, rtol=0.0):
        # rounding (or the dual tolerance) left L a hair outside: shrink toward 0, an interior point
        lo, hi = 0.0, 1.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if in_omega(game, mid * L, zeta, rtol=0.0) else (lo, mid)
        L = lo * L
    return L
