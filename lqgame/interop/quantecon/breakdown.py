"""RBLQ's breakdown point: the smallest ``theta`` with a robust rule, as a bracket ``[theta_lo, theta_hi]``.

``theta* = inf {theta : the problem has a robust rule}`` (:func:`~lqgame.interop.quantecon.robust_rule`
certifies one: a stabilizing GARE solution at which ``theta I - C'PC`` and ``Q + beta B'D(P)B`` are
positive definite). It is RBLQ's counterpart of the optimal H-infinity level ``gamma*``
(:mod:`lqgame.hinf.optimal`): below it the shock can make the cost of every rule unbounded. With a fixed
rule ``u = -F x`` the same question has the answer ``theta_F`` (the shock's problem against ``F``,
:func:`~lqgame.interop.quantecon.F_to_K`), the counterpart of a controller's H-infinity norm; and
``theta* = inf_F theta_F``.

Notes
-----
*The test.* Without ``F``, :func:`~lqgame.interop.quantecon.rules.rule_test`: below the breakdown point
the GARE can still have a stabilizing solution at which (a2) holds, on another branch (``P`` not above
the cost ``P_0`` without a shock, ``F`` alone not stabilizing): the test refuses it, as
:func:`lqgame.hinf.level.level_test` refuses an indefinite ``X``. With ``F``,
:func:`~lqgame.interop.quantecon.F_to_K`, whose stabilizing best response is the shock's maximum.

*Monotone.* The worst case ``max_w sum_t beta^t (stage cost - beta theta w'w)`` of any rule decreases
as ``theta`` grows, and so does its minimum over rules, the robust cost ``P_theta``; so
``theta I - C'P_theta C`` increases with ``theta``, and a test that passes at ``theta`` passes above it.
:func:`breakdown_theta` returns a bracket with the test passing at ``theta_hi`` (the robust rule, or
the worst case against ``F``, certified there) and failing at ``theta_lo`` (the failed condition
named), ``theta_hi - theta_lo <= rtol theta_hi + atol``.

*A lower bound.* The shock can always play ``w = 0``, so ``P_theta >= P_0`` with ``P_0`` the cost
without a shock (the LQ problem's, or the rule's own); then ``theta I - C'P_theta C > 0`` requires
``theta > lambda_max(C'P_0 C)``, which is where the search first looks for a failing ``theta`` when it
is positive. Otherwise ``theta_hi`` is divided by 10 until the test fails or ``theta_hi <= atol``
(``theta_lo = 0`` then: no breakdown above ``atol``, as for a problem where some rule shuts the shock's
influence on the cost off).

*Start.* From the problem's own ``theta`` (or just above the lower bound, if that is larger),
multiplied by 10 until the test passes (without a shock, ``theta -> inf``, the problem is the LQ
problem, which must have a stabilizing solution, or the rule's own, which must be stabilizing).

*Steps.* Bisection in ``log theta``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ... import validation
from ...errors import AssumptionError, NotStabilizingError
from ...game import LQGame
from ...linalg import max_eig, symmetrize, try_value_lyapunov
from .game import gain_matrix, rblq_parts, with_theta
from .rules import AdversaryResponse, F_to_K, RobustRule, rule_test, shockless_cost

__all__ = ["ThetaTest", "BreakdownTheta", "breakdown_theta", "DEFAULT_RTOL", "ATOL_RATIO"]

DEFAULT_RTOL = 1e-6
#: the default ``atol`` is this fraction of the first passing ``theta``
ATOL_RATIO = 1e-12
#: the factor of the ascent to a passing ``theta`` and of the descent to a failing one
STEP = 10.0


@dataclass(frozen=True)
class ThetaTest:
    """The test at one ``theta``.

    Attributes
    ----------
    theta : float
    passes : bool
    failed : {"gare", "shock", "control", "cost", "rule"} or None
        As :class:`~lqgame.interop.quantecon.rules.RuleTest`'s (against a fixed rule: ``"gare"``, no
        stabilizing best response of the shock, or ``"shock"``, RBLQ's breakdown). None when the test
        passes.
    reason : str
    answer : RobustRule or AdversaryResponse or None
        The robust rule ``(F, K, P)``, or with a fixed rule the worst case ``(K, P)``; None on failure.
    """

    theta: float
    passes: bool
    failed: str | None
    reason: str
    answer: RobustRule | AdversaryResponse | None


@dataclass(frozen=True)
class BreakdownTheta:
    """A bracket of the breakdown point ``theta*`` (or ``theta_F`` against a fixed rule).

    Attributes
    ----------
    theta_lo, theta_hi : float
        The test fails at ``theta_lo`` (or ``theta_lo = 0``, which is no ``theta``) and passes at
        ``theta_hi``.
    hi_test, lo_test : ThetaTest, ThetaTest or None
        The tests at the two ends (``lo_test`` None when ``theta_lo = 0``).
    lo_reason : str
        Why ``theta_lo`` fails.
    fixed_rule : bool
        Whether the bracket is of ``theta_F`` for a given rule ``F``.
    converged : bool
        ``theta_hi - theta_lo <= rtol theta_hi + atol`` within ``max_iter`` tests.
    reason : str
    rtol, atol : float
    bracket_tests : int
    thetas_tested : tuple of (float, bool, str or None)
        Every ``theta`` tested, whether it passed, and the failed condition.
    lower_bound : float
        ``lambda_max(C'P_0 C)`` (module notes): ``theta*`` (``theta_F``) is above it.
    """

    theta_lo: float
    theta_hi: float
    hi_test: ThetaTest
    lo_test: ThetaTest | None
    lo_reason: str
    fixed_rule: bool
    converged: bool
    reason: str
    rtol: float
    atol: float
    bracket_tests: int
    thetas_tested: tuple[tuple[float, bool, str | None], ...]
    lower_bound: float

    @property
    def bracket(self) -> tuple[float, float]:
        """``(theta_lo, theta_hi)``."""
        return (self.theta_lo, self.theta_hi)


def _test(game: LQGame, theta: float, F: np.ndarray | None, P0: np.ndarray) -> ThetaTest:
    """The robust rule at ``theta`` (``F`` None; :func:`rule_test`), or the shock's best response to ``F``."""
    g = with_theta(game, theta)
    if F is None:
        t = rule_test(g, P0)
        return ThetaTest(theta, t.passes, t.failed, t.reason, t.answer)
    try:
        answer = F_to_K(g, F)
    except AssumptionError as exc:
        return ThetaTest(theta, False, "shock", str(exc), None)
    except NotStabilizingError as exc:
        return ThetaTest(theta, False, "gare", str(exc), None)
    return ThetaTest(theta, True, None, "the shock's best response to F is certified", answer)


def shockless(game: LQGame, F: np.ndarray | None) -> np.ndarray:
    """``P_0``, the cost without a shock: the LQ problem's (:func:`shockless_cost`), or the rule ``F``'s.

    Raises :class:`~lqgame.errors.AssumptionError` when there is none: the LQ problem has no
    stabilizing solution, or ``sqrt(beta) (A - B F)`` is not Schur.
    """
    if F is None:
        return shockless_cost(game)
    A_F = np.sqrt(game.discount) * (game.A + game.B1 @ F)  # A - B F with lqgame's B1 = -B
    P0, rho = try_value_lyapunov(A_F, symmetrize(game.Q + F.T @ game.R1 @ F))
    if P0 is None:
        raise AssumptionError(
            f"breakdown_theta: the rule F is not stabilizing (rho(sqrt(beta) (A - B F)) = {rho:.6g} "
            f">= 1), so its worst case is infinite at every theta"
        )
    return P0


class _Search:
    """The bracket's end tests and the record of every test."""

    def __init__(self, game: LQGame, F: np.ndarray | None, P0: np.ndarray, max_iter: int):
        self.game, self.F, self.P0, self.max_iter = game, F, P0, max_iter
        self.thetas: list[tuple[float, bool, str | None]] = []
        self.hi: ThetaTest | None = None
        self.lo: ThetaTest | None = None

    def test(self, theta: float) -> ThetaTest:
        """Test ``theta`` and move the end of the bracket it replaces."""
        if len(self.thetas) >= self.max_iter:
            raise _Budget
        t = _test(self.game, theta, self.F, self.P0)
        self.thetas.append((t.theta, t.passes, t.failed))
        if t.passes:
            self.hi = t
        else:
            self.lo = t
        return t


class _Budget(Exception):
    """The test budget ``max_iter`` is spent."""


def _first_upper(s: _Search, theta: float) -> None:
    """A passing ``theta``: the problem's own, or it multiplied by :data:`STEP` until the test passes."""
    while not s.test(theta).passes:
        theta *= STEP
        if not math.isfinite(theta * STEP):
            raise NotStabilizingError(f"breakdown_theta: no theta up to {theta:.3g} passes ({s.lo.reason})")


def _first_lower(s: _Search, bound: float, atol: float) -> None:
    """A failing ``theta`` below ``theta_hi``: the lower bound if positive, else a descent by :data:`STEP`."""
    if s.lo is not None and s.lo.theta < s.hi.theta:
        return
    s.lo = None  # a failure above theta_hi (the ascent's) is no lower end
    if 0 < bound < s.hi.theta and not s.test(bound).passes:
        return
    while s.hi.theta > atol:
        if not s.test(s.hi.theta / STEP).passes:
            return


def breakdown_theta(
    problem: Any, F: Any = None, *, rtol: float = DEFAULT_RTOL, atol: float | None = None, max_iter: int = 200
) -> BreakdownTheta:
    """Bracket RBLQ's breakdown point ``theta*``, or ``theta_F`` against a fixed rule ``F`` (module notes).

    ``theta* = inf {theta : a robust rule exists}``, the counterpart of ``gamma*``: for
    ``theta > theta*`` :func:`~lqgame.interop.quantecon.robust_rule` certifies a rule, below it the
    shock can make every rule's cost unbounded. With ``F``, ``theta_F = inf {theta : the shock's
    problem against u = -F x has a certified maximum}`` (:func:`~lqgame.interop.quantecon.F_to_K`).

    Parameters
    ----------
    problem : quantecon.RBLQ or LQGame
        The problem or its game (:func:`~lqgame.interop.quantecon.game_from_rblq`); its ``theta`` is
        where the search starts.
    F : (k, n) array_like, optional
        A fixed rule.
    rtol, atol : float
        Stop when ``theta_hi - theta_lo <= rtol theta_hi + atol``; ``atol`` by default ``1e-12`` times
        the first passing ``theta``.
    max_iter : int
        Most tests (one Riccati solve each).

    Returns
    -------
    BreakdownTheta

    Raises
    ------
    AssumptionError
        Without a shock the problem has no solution (the LQ problem has no stabilizing solution, or
        ``F`` is not stabilizing), so no ``theta`` passes.
    NotStabilizingError
        No ``theta`` tested passes although the shockless problem has a solution.
    InvalidOptionError
        An option out of range; ``F`` not a finite ``(k, n)`` matrix; a game that is not an RBLQ
        problem's.

    Examples
    --------
    >>> from lqgame.interop.quantecon import game_from_rblq
    >>> g = game_from_rblq(1.0, [[1.0]], [[0.9]], [[1.0]], [[0.5]], 0.95, 10.0)
    >>> b = breakdown_theta(g)
    >>> b.converged, b.hi_test.passes, b.lo_test.failed
    (True, True, 'shock')
    >>> b.theta_hi - b.theta_lo <= b.rtol * b.theta_hi + b.atol
    True
    """
    game, parts = rblq_parts(problem)
    rtol = validation.open_interval("rtol", rtol, 0.0, 1.0)
    atol = None if atol is None else validation.nonnegative_number("atol", atol)
    max_iter = validation.positive_integer("max_iter", max_iter)
    if F is not None:
        F = gain_matrix("F", F, (game.m1, game.n), "the control u = -F x")
    P0 = shockless(game, F)
    bound = max_eig(symmetrize(parts.C.T @ P0 @ parts.C))
    s = _Search(game, F, P0, max_iter)
    converged, reason = False, ""
    try:
        _first_upper(s, max(parts.theta, bound * (1 + rtol)))
        atol = ATOL_RATIO * s.hi.theta if atol is None else atol
        _first_lower(s, bound, atol)
        while s.lo is not None and s.hi.theta - s.lo.theta > rtol * s.hi.theta + atol:
            s.test(math.sqrt(s.lo.theta * s.hi.theta))
        converged, reason = True, "the bracket is within rtol * theta_hi + atol"
    except _Budget:
        reason = f"max_iter={max_iter} tests spent before the bracket closed"
    return _result(s, F is not None, rtol, atol, converged, reason, bound)


def _result(s: _Search, fixed: bool, rtol, atol, converged, reason, bound) -> BreakdownTheta:
    if s.hi is None:
        raise NotStabilizingError(
            f"breakdown_theta: no theta passed within max_iter={s.max_iter} tests ({reason})"
        )
    if s.lo is None:
        lo_reason = f"theta_lo = 0 is no theta; every theta tested, down to {s.hi.theta:.3g}, passes"
    else:
        lo_reason = s.lo.reason
    return BreakdownTheta(
        theta_lo=0.0 if s.lo is None else s.lo.theta,
        theta_hi=s.hi.theta,
        hi_test=s.hi,
        lo_test=s.lo,
        lo_reason=lo_reason,
        fixed_rule=fixed,
        converged=converged,
        reason=reason,
        rtol=rtol,
        atol=float("nan") if atol is None else atol,
        bracket_tests=len(s.thetas),
        thetas_tested=tuple(s.thetas),
        lower_bound=bound,
    )
