"""QuantEcon's robust LQ problem ``RBLQ(Q, R, A, B, C, beta, theta)`` as lqgame's discounted zero-sum game.

QuantEcon's ``RBLQ`` (Hansen and Sargent's multiplier problem) is

    min_u max_w  sum_t beta^t (x'Rx + u'Qu - beta theta w'w),   x+ = A x + B u + C w,

with the control ``u = -F x``, the worst-case shock ``w = K x`` and the cost ``x'Px`` (QuantEcon
calls ``-x'Px`` the value). That is lqgame's game with ``discount = beta``, ``B1 = -B``, ``B2 = -C``,
``Q = R``, ``R1 = Q``, ``R2 = beta theta I`` (the penalty of ``w`` carries the extra ``beta``
because ``w`` enters one period later), and then ``F = -K*``, ``K = L*``, ``P = X*``.

The pure-forecasting problem (``Q = 0`` and ``B = 0``: there is no control) becomes the game in
which the minimizer has no influence: ``B1 = 0`` and ``R1 = I`` (any positive definite ``R1`` gives
the same saddle point, ``K* = 0``), so ``F = 0`` as QuantEcon returns it.

QuantEcon itself is never imported: an ``RBLQ`` object is read through its seven attributes.
The documentation's conventions page has the whole table and the tests that check each entry.
"""

from __future__ import annotations

import numbers
from typing import Any, NamedTuple

import numpy as np

from ... import validation as check
from ...errors import InvalidGameError, InvalidOptionError
from ...game import SYMMETRY_RTOL, LQGame, as_matrix
from ...linalg import EPS, symmetrize

__all__ = [
    "RBLQ_ARGUMENTS",
    "RBLQParts",
    "game_from_rblq",
    "problem_game",
    "rblq_parts",
    "with_theta",
    "gain_matrix",
]

#: the arguments of ``quantecon.RBLQ``, in its order (and the attributes of an RBLQ object)
RBLQ_ARGUMENTS = ("Q", "R", "A", "B", "C", "beta", "theta")


# ------------------------------------------------------------------------------- the game
def _is_rblq(obj: Any) -> bool:
    return not isinstance(obj, (np.ndarray, numbers.Number, list, tuple)) and all(
        hasattr(obj, name) for name in RBLQ_ARGUMENTS
    )


def _matrix(name: str, value: Any) -> np.ndarray:
    """A finite real matrix; scalars and vectors are raised to 2-D as ``RBLQ`` does (``np.atleast_2d``)."""
    try:
        value = np.atleast_2d(np.asarray(value))
    except (ValueError, TypeError):
        pass  # as_matrix words the error
    return as_matrix(name, value)


def _check_shape(name: str, M: np.ndarray, shape: tuple[int, int], why: str) -> None:
    if M.shape != shape:
        raise InvalidGameError(f"{name}: expected shape {shape} ({why}); found shape {M.shape}")


def _symmetric(name: str, M: np.ndarray, role: str) -> np.ndarray:
    asym = np.linalg.norm(M - M.T)
    if asym > SYMMETRY_RTOL * np.linalg.norm(M):
        raise InvalidGameError(
            f"{name}: expected a symmetric matrix ({role}); found ||{name} - {name}'||_F = {asym:.3g}"
        )
    return symmetrize(M)


def _rblq_matrices(Q, R, A, B, C) -> tuple[np.ndarray, ...]:
    """RBLQ's matrices validated in RBLQ's names: ``R`` is ``n x n``, ``Q`` ``k x k``, ``C`` ``n x j``."""
    Q, R, A, B, C = (_matrix(name, M) for name, M in zip(RBLQ_ARGUMENTS, (Q, R, A, B, C)))
    n, k = R.shape[0], Q.shape[0]
    _check_shape("R", R, (n, n), "the state cost is square")
    _check_shape("A", A, (n, n), f"R is {n}x{n}")
    _check_shape("Q", Q, (k, k), "the control cost is square")
    _check_shape("B", B, (n, k), f"R is {n}x{n} and Q is {k}x{k}")
    if C.shape[0] != n or C.shape[1] == 0:
        raise InvalidGameError(
            f"C: expected shape ({n}, j) with j >= 1 (R is {n}x{n}); found shape {C.shape}"
        )
    return _symmetric("Q", Q, "RBLQ's control cost"), _symmetric("R", R, "RBLQ's state cost"), A, B, C


def _control_cost(Q: np.ndarray, B: np.ndarray) -> np.ndarray:
    """lqgame's ``R1``: RBLQ's ``Q`` if positive definite, the identity in the pure-forecasting case."""
    if not Q.any() and not B.any():
        return np.eye(Q.shape[0])  # no control: u has no effect, so its weight only has to be definite
    w = np.linalg.eigvalsh(Q)
    if w[0] <= 100 * Q.shape[0] * EPS * max(abs(w[0]), abs(w[-1])):
        raise InvalidGameError(
            f"Q: expected a positive definite control cost (lqgame's R1), or Q = 0 together with B = 0 "
            f"(pure forecasting); found smallest eigenvalue {w[0]:.6g}"
        )
    return Q


def game_from_rblq(
    Q: Any,
    R: Any = None,
    A: Any = None,
    B: Any = None,
    C: Any = None,
    beta: Any = None,
    theta: Any = None,
    *,
    Sigma: Any = None,
) -> LQGame:
    """lqgame's discounted game of a QuantEcon robust LQ problem.

    Call it as ``game_from_rblq(rblq)`` with a ``quantecon.RBLQ`` object, or with RBLQ's own seven
    arguments, ``game_from_rblq(Q, R, A, B, C, beta, theta)``. The game is
    ``LQGame(A, -B, -C, R, Q, beta * theta * I, Sigma, discount=beta)``: stage cost
    ``x'Rx + u'Qu - beta theta w'w`` under ``x+ = A x + B u + C w``, discounted by ``beta``. In
    the pure-forecasting case (``Q = 0`` and ``B = 0``) ``R1`` is the identity instead of ``Q``.

    Parameters
    ----------
    Q : quantecon.RBLQ or (k, k) array_like
        The problem, or its control cost (positive definite; zero only with ``B = 0``).
    R : (n, n) array_like
        The state cost (symmetric, possibly indefinite).
    A : (n, n) array_like
    B : (n, k) array_like
    C : (n, j) array_like
    beta : float
        The discount factor, in ``(0, 1]``.
    theta : float
        The robustness parameter, positive (the shock's penalty is ``beta theta``).
    Sigma : (n, n) array_like, optional
        Covariance of the initial state in lqgame's objective ``Tr(X Sigma)``; the identity by default.

    Returns
    -------
    LQGame

    Raises
    ------
    InvalidOptionError
        ``theta <= 0``, ``beta`` outside ``(0, 1]``, or an RBLQ object mixed with arguments, or
        arguments missing.
    InvalidGameError
        A matrix of the wrong shape, not finite, not symmetric (``Q``, ``R``), or ``Q`` not
        positive definite outside the pure-forecasting case; the message uses RBLQ's names.

    Examples
    --------
    >>> g = game_from_rblq(Q=1.0, R=[[1.0]], A=[[0.9]], B=[[1.0]], C=[[0.5]], beta=0.95, theta=10.0)
    >>> g.B1.tolist(), g.B2.tolist(), round(float(g.R2[0, 0]), 10), g.discount
    ([[-1.0]], [[-0.5]], 9.5, 0.95)
    """
    rest = (R, A, B, C, beta, theta)
    if _is_rblq(Q):
        extra = [name for name, v in zip(RBLQ_ARGUMENTS[1:], rest) if v is not None]
        if extra:
            raise InvalidOptionError(
                f"{', '.join(extra)}: expected either an RBLQ object or RBLQ's seven arguments; found an "
                f"RBLQ object and {', '.join(extra)}"
            )
        Q, R, A, B, C, beta, theta = (getattr(Q, name) for name in RBLQ_ARGUMENTS)
    else:
        missing = [name for name, v in zip(RBLQ_ARGUMENTS[1:], rest) if v is None]
        if missing:
            raise InvalidOptionError(
                f"{', '.join(missing)}: expected an RBLQ object or RBLQ's seven arguments Q, R, A, B, C, "
                f"beta, theta; found {', '.join(missing)} missing"
            )
    beta = check.open_interval("beta", beta, 0.0, 1.0, closed_high=True, why=", the discount factor")
    theta = check.positive_number("theta", theta)
    Q, R, A, B, C = _rblq_matrices(Q, R, A, B, C)
    R2 = beta * theta * np.eye(C.shape[1])
    return LQGame(A, -B, -C, R, _control_cost(Q, B), R2, Sigma, discount=beta)


def problem_game(problem: Any) -> LQGame:
    """The game of ``problem``: an :class:`lqgame.LQGame` itself, an RBLQ object by :func:`game_from_rblq`."""
    if isinstance(problem, LQGame):
        return problem
    if not _is_rblq(problem):
        raise InvalidOptionError(
            f"problem: expected a quantecon.RBLQ object or the LQGame of game_from_rblq; found "
            f"{type(problem).__name__}"
        )
    return game_from_rblq(problem)


class RBLQParts(NamedTuple):
    """RBLQ's ``A``, ``B``, ``C``, ``beta`` and ``theta`` of a problem (``B = 0`` in pure forecasting)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    beta: float
    theta: float


def rblq_parts(problem: Any) -> tuple[LQGame, RBLQParts]:
    """The game of ``problem`` (:func:`problem_game`) and RBLQ's parts of it.

    From an RBLQ object its own ``theta``; from a game, ``theta = R2[0, 0] / beta``, which requires the
    game of an RBLQ problem: ``R2 = beta theta I`` and no cross terms.

    Raises
    ------
    InvalidOptionError
        A game that is not an RBLQ problem's.
    """
    game = problem_game(problem)
    if not isinstance(problem, LQGame):
        theta = check.positive_number("theta", problem.theta)
        return game, RBLQParts(game.A, -game.B1, -game.B2, game.discount, theta)
    c = float(game.R2[0, 0])
    if game.S1.any() or game.S2.any() or not np.array_equal(game.R2, c * np.eye(game.m2)):
        raise InvalidOptionError(
            "problem: expected the game of an RBLQ problem (game_from_rblq: R2 = beta theta I, no cross "
            "terms); found a game with cross terms or with R2 not a multiple of the identity"
        )
    return game, RBLQParts(game.A, -game.B1, -game.B2, game.discount, c / game.discount)


def with_theta(game: LQGame, theta: float) -> LQGame:
    """The same RBLQ problem's game at another ``theta``: ``R2 = beta theta I`` (:func:`game_from_rblq`)."""
    R2 = game.discount * theta * np.eye(game.m2)
    return LQGame(game.A, game.B1, game.B2, game.Q, game.R1, R2, game.Sigma, discount=game.discount)


def gain_matrix(name: str, value: Any, shape: tuple[int, int], meaning: str) -> np.ndarray:
    """A finite gain matrix of the given shape, or :class:`InvalidOptionError` naming it."""
    return check.real_matrix(name, value, shape, f"a real matrix ({meaning})")
