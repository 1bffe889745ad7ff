"""Value, gradients, natural gradients and curvature of ``f(K, L) = Tr(X Sigma)``.

Every kernel takes the game, then the policies ``K, L``, then the value and state matrices ``X, Y`` it
reuses, in that order, and its options (``leader=``) by keyword. Its arguments are checked against the
game (shapes, finite real entries): a wrong one raises :class:`~lqgame.errors.InvalidOptionError`
naming it.

Formulas (ERRATA 1-3, 7, 13, 16), with ``A_KL = A - B1 K - B2 L``:

- value matrix    ``X = A_KL' X A_KL + Q + K'R1K - L'R2L``
- state matrix    ``Y = A_KL Y A_KL' + Sigma``
- ``U = R1 K - B1' X A_KL``,  ``V = -R2 L - B2' X A_KL``
- gradients       ``grad_K f = 2 U Y``,  ``grad_L f = 2 V Y``
- natural grads   ``N_K = 2 U``,  ``N_L = 2 V``
- L-leader curvature ``O = R2 - B2'XB2 + B2'XB1 (R1 + B1'XB1)^{-1} B1'XB2``
- K-leader curvature ``O^K = R1 + B1'XB1 + B1'XB2 (R2 - B2'XB2)^{-1} B2'XB1``
"""

from __future__ import annotations

import numpy as np

from . import validation
from .errors import InvalidOptionError, NotStabilizingError
from .game import LQGame, game_policy, game_square
from .linalg import solve_state_lyapunov, solve_symmetric, solve_value_lyapunov, spectral_radius, symmetrize

__all__ = [
    "as_policy",
    "closed_loop",
    "stage_cost_matrix",
    "value_matrix",
    "state_matrix",
    "cost",
    "U_matrix",
    "V_matrix",
    "gradients",
    "natural_gradients",
    "O_matrix",
    "curvature",
    "hessian_value_function",
    "HESSIAN_MAX_ENTRIES",
]


def as_policy(value, shape: tuple[int, int], name: str, who: str) -> np.ndarray:
    """``value`` as a finite float policy matrix of ``shape``, or :class:`InvalidOptionError`.

    ``name`` is the argument's name and ``who`` the player it belongs to, e.g.
    ``as_policy(init, (m2, n), "init", "L-leader")``.
    """
    return validation.real_matrix(name, value, shape, f"the {who}'s policy")


def _pair(game: LQGame, K, L) -> tuple[np.ndarray, np.ndarray]:
    """``K`` and ``L`` checked against ``game`` (a kernel's arguments; messages name them)."""
    return game_policy(game, "K", K, "K"), game_policy(game, "L", L, "L")


def _folded(game: LQGame, K: np.ndarray, L: np.ndarray) -> tuple[LQGame, np.ndarray, np.ndarray]:
    """The folded game and the pair in its coordinates (the game and the pair themselves when standard)."""
    if game.is_standard:
        return game, K, L
    return game.folded(), game.folded_policy("K", K), game.folded_policy("L", L)


def closed_loop(game: LQGame, K: np.ndarray, L: np.ndarray) -> np.ndarray:
    """Closed-loop matrix ``A_KL = A - B1 K - B2 L``.

    With a discount ``b`` (or cross terms) it is the folded game's, ``sqrt(b) (A - B1 K - B2 L)``:
    the matrix whose spectral radius decides stability.
    """
    K, L = _pair(game, K, L)
    game, K, L = _folded(game, K, L)
    return game.A - game.B1 @ K - game.B2 @ L


def stage_cost_matrix(game: LQGame, K: np.ndarray, L: np.ndarray) -> np.ndarray:
    """Stage-cost matrix ``Q + K'R1K - L'R2L`` (plus ``S1 K + K'S1' + S2 L + L'S2'``; possibly indefinite)."""
    K, L = _pair(game, K, L)
    game, K, L = _folded(game, K, L)
    return symmetrize(game.Q + K.T @ game.R1 @ K - L.T @ game.R2 @ L)


def _require_stable(A_cl: np.ndarray, what: str) -> float:
    rho = spectral_radius(A_cl)
    if not rho < 1.0:
        raise NotStabilizingError(
            f"{what}: the closed loop A - B1 K - B2 L is not Schur stable (spectral radius {rho:.6g} >= 1)"
        )
    return rho


def value_matrix(game: LQGame, K: np.ndarray, L: np.ndarray) -> np.ndarray:
    """Value matrix ``X(K, L)``: solves ``X = A_KL' X A_KL + Q + K'R1K - L'R2L``.

    Raises
    ------
    NotStabilizingError
        If ``A_KL`` is not Schur (then ``f`` is not defined by the series).

    Examples
    --------
    >>> from lqgame import LQGame
    >>> g = LQGame(A=[[0.9]], B1=[[1.0]], B2=[[0.5]], Q=[[1.0]], R1=[[1.0]], R2=[[4.0]])
    >>> import numpy as np
    >>> K, L = np.array([[0.3]]), np.array([[0.1]])
    >>> X = value_matrix(g, K, L); A = closed_loop(g, K, L)
    >>> bool(np.allclose(A.T @ X @ A + stage_cost_matrix(g, K, L), X))
    True
    """
    K, L = _pair(game, K, L)
    game, K, L = _folded(game, K, L)
    A_cl = closed_loop(game, K, L)
    _require_stable(A_cl, "value_matrix")
    return solve_value_lyapunov(A_cl, stage_cost_matrix(game, K, L))


def state_matrix(game: LQGame, K: np.ndarray, L: np.ndarray) -> np.ndarray:
    """State matrix ``Y(K, L)``: solves ``Y = A_KL Y A_KL' + Sigma``.

    Raises
    ------
    NotStabilizingError
        If ``A_KL`` is not Schur.
    """
    K, L = _pair(game, K, L)
    game, K, L = _folded(game, K, L)
    A_cl = closed_loop(game, K, L)
    _require_stable(A_cl, "state_matrix")
    return solve_state_lyapunov(A_cl, game.Sigma)


def cost(game: LQGame, K: np.ndarray, L: np.ndarray) -> float:
    """Objective ``f(K, L) = Tr(X(K, L) Sigma)`` on the stabilizing set."""
    K, L = _pair(game, K, L)
    return float(np.sum(value_matrix(game, K, L) * game.Sigma))


def U_matrix(game: LQGame, K: np.ndarray, L: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``U = R1 K - B1' X A_KL``: half the natural gradient of ``f`` in ``K``.

    With a discount or cross terms it is the folded game's ``U`` (``R1 K + S1' - B1~'X A_KL``), which
    is the natural gradient in the user's coordinates too: the change of variables is a shift.
    """
    K, L = _pair(game, K, L)
    X = game_square(game, X, "X", "the value matrix X(K, L)")
    game, K, L = _folded(game, K, L)
    return game.R1 @ K - game.B1.T @ X @ closed_loop(game, K, L)


def V_matrix(game: LQGame, K: np.ndarray, L: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``V = -R2 L - B2' X A_KL``: half the natural gradient of ``f`` in ``L`` (folded game's, see ``U``)."""
    K, L = _pair(game, K, L)
    X = game_square(game, X, "X", "the value matrix X(K, L)")
    game, K, L = _folded(game, K, L)
    return -game.R2 @ L - game.B2.T @ X @ closed_loop(game, K, L)


def gradients(game: LQGame, K: np.ndarray, L: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Euclidean gradients ``(grad_K f, grad_L f) = (2 U Y, 2 V Y)`` (ERRATA 3)."""
    K, L = _pair(game, K, L)
    X = value_matrix(game, K, L)
    Y = state_matrix(game, K, L)
    return 2 * U_matrix(game, K, L, X) @ Y, 2 * V_matrix(game, K, L, X) @ Y


def natural_gradients(game: LQGame, K: np.ndarray, L: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Natural gradients ``(N_K, N_L) = (2U, 2V)``: the gradients in the metric ``Y``."""
    K, L = _pair(game, K, L)
    X = value_matrix(game, K, L)
    return 2 * U_matrix(game, K, L, X), 2 * V_matrix(game, K, L, X)


def O_matrix(game: LQGame, X: np.ndarray, *, leader: str = "L") -> np.ndarray:
    """The leader's curvature matrix ``O`` evaluated at a value matrix ``X``.

    For ``leader="L"`` (ERRATA 7, 5):
    ``O = R2 - B2'XB2 + B2'XB1 (R1 + B1'XB1)^{-1} B1'XB2``; at ``X*`` this is the
    ``O*`` of condition (a1). For ``leader="K"`` (ERRATA 13):
    ``O^K = R1 + B1'XB1 + B1'XB2 (R2 - B2'XB2)^{-1} B2'XB1``, which is the L-leader
    formula on the mirrored game at ``-X``.

    Raises
    ------
    NotStabilizingError
        If the follower's block (``R1 + B1'XB1`` for the L-leader,
        ``R2 - B2'XB2`` for the K-leader) is singular.
    InvalidOptionError
        ``X`` not a finite real ``(n, n)`` matrix, or ``leader`` not ``"L"`` or ``"K"``.
    """
    leader = validation.choice("leader", leader, ("L", "K"))
    X = game_square(game, X, "X", "a value matrix")
    game = game.folded()
    if leader == "K":
        return O_matrix(game.mirrored(), -X, leader="L")
    B1X = game.B1.T @ X
    return curvature(game, game.B2.T @ X, symmetrize(game.R1 + B1X @ game.B1), B1X @ game.B2)


def curvature(game: LQGame, B2X: np.ndarray, E: np.ndarray, T: np.ndarray) -> np.ndarray:
    """:func:`O_matrix` for the L-leader on a game of the paper's form, from ``B2X = B2'X`` and the blocks
    ``E = R1 + B1'XB1`` and ``T = B1'XB2`` of the action Hessian.

    ``O = R2 - B2'XB2 + T' E^{-1} T``; :class:`NotStabilizingError` if ``E`` is singular.
    """
    try:
        ET = solve_symmetric(E, T)
    except np.linalg.LinAlgError as exc:
        raise NotStabilizingError(f"O_matrix: the follower block R1 + B1'XB1 is singular ({exc})") from None
    return symmetrize(game.R2 - B2X @ game.B2 + T.T @ ET)


#: the largest Hessian :func:`hessian_value_function` builds, in entries: ``(m n)^2 <= 2^24``, so
#: ``m n <= 4096`` and at most 128 MiB of float64 (``numpy.kron`` writes it without a second copy)
HESSIAN_MAX_ENTRIES = 2**24


def hessian_value_function(game: LQGame, X: np.ndarray, Y: np.ndarray, *, leader: str = "L") -> np.ndarray:
    """Hessian of the leader's value function at the equilibrium (ERRATA 16).

    For the L-leader, ``g(L) = min_K f(K, L)`` has at ``L*``
    ``d^2 g(L*)[E, E] = -2 <O* E, E Y*>``, i.e. the linear map
    ``E -> -2 O* E Y*``. For the K-leader, ``h(K) = max_L f(K, L)`` has
    ``d^2 h(K*)[E, E] = +2 <O^K* E, E Y*>``.

    Parameters
    ----------
    X, Y : (n, n) ndarray
        Value and state matrices at the equilibrium.
    leader : {"L", "K"}

    Returns
    -------
    H : (m n, m n) ndarray
        The Hessian acting on ``E.ravel()`` (row-major), ``H = -/+ 2 kron(O, Y)``, with ``m = m2``
        for the L-leader and ``m1`` for the K-leader.

    Raises
    ------
    InvalidOptionError
        If ``H`` would have more than :data:`HESSIAN_MAX_ENTRIES` entries (``m n > 4096``, e.g.
        ``n = 2048`` with two inputs): the dense matrix is ``(m n)^2`` by definition (at
        ``n = 200``, ``m = 200`` it would take 12.8 GB). Beyond the limit use the map itself,
        ``E -> -/+ 2 O E Y`` (``O`` from :func:`O_matrix`), which costs ``O(m n^2)`` a product;
        its eigenvalues are the products of those of ``O`` and ``Y``, times ``-/+ 2``.
    """
    X = game_square(game, X, "X", "the value matrix X*")
    Y = game_square(game, Y, "Y", "the state matrix Y*")
    leader = validation.choice("leader", leader, ("L", "K"))
    m = game.m2 if leader == "L" else game.m1
    size = m * game.n
    if size * size > HESSIAN_MAX_ENTRIES:
        raise InvalidOptionError(
            f"hessian_value_function: the dense Hessian would be {size}x{size} ((m n)^2 = {size * size:.3g} "
            f"entries, {8 * size * size / 2**30:.3g} GiB); the limit is {HESSIAN_MAX_ENTRIES:.3g} entries "
            "(m n <= 4096): use the map E -> -/+ 2 O E Y with O = O_matrix(game, X, leader=leader)"
        )
    O = O_matrix(game, X, leader=leader)
    sign = -2.0 if leader == "L" else 2.0
    # kron of two exactly symmetric matrices is exactly symmetric: no symmetrized copy of the big matrix
    return np.kron(sign * O, symmetrize(Y))
