"""The optimal level ``gamma*``: a bracket ``[gamma_lo, gamma_hi]`` by bisection on the level test.

``gamma* = inf {gamma : the level's test passes}`` for the information pattern asked for: state
feedback and full information (:func:`lqgame.hinf.level.level_test`), output feedback
(:func:`lqgame.hinf.output.output_level_test`). Under the standing assumptions the test passes at
every ``gamma > gamma*`` and fails at every ``gamma < gamma*`` (``gamma*`` is also the smallest
H-infinity norm a stabilizing controller of that kind achieves). :func:`optimal_level` returns a
bracket with the test passing at ``gamma_hi`` and failing at ``gamma_lo``,
``gamma_hi - gamma_lo <= rtol gamma_hi + atol``. A full-information controller sees more than a
state feedback and an output feedback less, so ``gamma*_full <= gamma*_state`` and
``gamma*_full <= gamma*_output``; in discrete time ``gamma*_output`` can lie below ``gamma*_state``,
because ``D_K y`` sees ``D21 w`` at once.

Notes
-----
*Starting bracket.* The LQR controller (:func:`lqgame.hinf.plant.lqr_gain`) achieves the norm
``n0``, so ``gamma*_state <= n0`` and ``gamma*_full <= n0``: the search starts with ``gamma_hi = (1
+ 1e-3) n0``, where the test passes in exact arithmetic (if it fails there, the GARE route failed:
:class:`NotStabilizingError`). For output feedback no controller is known in advance: the first
upper level is ``(1 + 1e-3) max(n0, n0')`` (``n0'`` the LQR norm of the transposed plant: upper
bounds of the full-information levels of the plant and of its transpose, and so a scale of
``gamma*_output``, which is at least both), multiplied by 4 until the test passes. The first Markov
parameters of any closed loop bound its norm from below: for state feedback ``T_zw(inf) = D11`` and
the next one is ``(C1 - D12 K) Bw``, so ``gamma*_state >= ||[D11; P C1 Bw]||_2`` with ``P = I - D12
(D12'D12)^{-1} D12'`` the projector onto the complement of the range of ``D12``; for full
information and output feedback ``T_zw(inf) = D11 + D12 (...)`` and (output) ``D11 + D12 D_K D21``,
so ``||P D11||`` and (output) ``||D11 P'||`` (``P'`` the projector onto the complement of the row
space of ``D21``) bound them. The bound is the first ``gamma_lo`` tried when it is positive.
Otherwise ``gamma_hi`` is divided by 10 until the test fails or ``gamma_hi <= atol`` (then
``gamma_lo = 0``, which is not a level).

*Steps.* Bisection is on ``log gamma`` (the bracket can span decades). Where the test fails and
passes by the sign of the same smooth quantity, the relative margin ``mu(gamma)`` of the test
(:attr:`LevelTest.margin`, :attr:`OutputLevelTest.margin`: ``gamma^2 I - Bw'XBw``'s for state
feedback, which crosses zero at ``gamma*`` on most benchmark systems, where the GARE solution stays
finite), the step is the secant root of ``mu`` in ``log gamma`` instead, kept at least a quarter of
the final tolerance inside the bracket so that the bracket closes, with the Illinois correction
when one end is kept twice, and replaced by a bisection whenever two steps have not halved the
bracket: never more than twice the tests of bisection, usually far fewer.

*Unresolved levels.* A test whose verdict is "not resolved at this scale" (a margin within the rounding
of its computation, :attr:`LevelTest.verdict`) is neither end: it is kept aside
(:attr:`OptimalLevel.unresolved`) and the search splits the gaps between the ends and the unresolved
levels next to them, so that ``gamma_lo`` certainly fails and ``gamma_hi`` holds. Where those gaps
close below the tolerance, the bracket converges around the unresolved band and ``reason`` names it;
where the band is wider than the tolerance, the search stops with ``converged=False``: the bracket ends
where rounding stops resolving.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import validation
from ..errors import NotStabilizingError
from ..linalg import FAILS, UNRESOLVED
from ..monitor import ProgressCallback, notify
from .level import PSD_RTOL, LevelTest, level_test
from .output import OutputLevelTest, output_level_test
from .plant import HINF_CONVENTION, Plant, as_plant, closed_loop_norm, default_information, lqr_gain
from .standing import INFORMATION, require_standing_assumptions

__all__ = ["OptimalLevel", "optimal_level", "ATOL_RATIO", "DEFAULT_RTOL", "markov_lower_bound"]

DEFAULT_RTOL = 1e-6
#: the default ``atol`` is this fraction of the starting upper level ``(1 + 1e-3) n0``
ATOL_RATIO = 1e-12
#: the first upper level, relative to the LQR controller's norm
START_MARGIN = 1e-3
#: the factor of the descent when no positive lower bound is known
DESCENT = 10.0
#: the factor of the ascent of the output-feedback search until its test passes
ASCENT = 4.0
#: ... up to this factor above its first level (a plant that meets the assumptions passes far below it)
ASCENT_LIMIT = 1e12


@dataclass(frozen=True)
class OptimalLevel:
    """A bracket of the optimal level ``gamma*``.

    Attributes
    ----------
    gamma_lo, gamma_hi : float
        ``gamma_lo <= gamma* <= gamma_hi`` as far as the test decides: it holds at ``gamma_hi``
        and certainly fails at ``gamma_lo`` (or ``gamma_lo = 0``, which is not a level), each beyond the
        rounding of its margins.
    hi_test : LevelTest or OutputLevelTest
        The test at ``gamma_hi`` (it holds the Riccati solutions of that level).
    lo_test : LevelTest or OutputLevelTest or None
        The test at ``gamma_lo``; None when ``gamma_lo = 0``.
    lo_reason : str
        Why ``gamma_lo`` fails (the condition named).
    converged : bool
        Whether ``gamma_hi - gamma_lo <= rtol gamma_hi + atol`` was reached within ``max_iter`` tests.
    reason : str
    rtol, atol : float
        The tolerances used (``atol`` resolved from its default).
    bracket_tests : int
        Number of level tests (one GARE solve each; two for output feedback).
    levels_tested : tuple of (float, bool, str or None)
        Every level tested, whether the test passed, and the failed condition.
    lqr_norm : float
        The certified upper bound of the norm the LQR controller achieves (the starting scale; for
        output feedback the larger of the plant's and its transpose's).
    lower_bound : float
        The a priori lower bound of ``gamma*`` (module notes).
    information : {"state", "full", "output"}
    unresolved : tuple of LevelTest or OutputLevelTest
        The tests whose verdict was "not resolved at this scale" (a margin within the rounding of its
        computation): in ``levels`` with ``passes`` False, but never taken as ``gamma_lo`` or ``gamma_hi``;
        ``reason`` names those left inside the bracket.
    """

    gamma_lo: float
    gamma_hi: float
    hi_test: LevelTest | OutputLevelTest
    lo_test: LevelTest | OutputLevelTest | None
    lo_reason: str
    converged: bool
    reason: str
    rtol: float
    atol: float
    bracket_tests: int
    levels_tested: tuple[tuple[float, bool, str | None], ...]
    lqr_norm: float
    lower_bound: float
    information: str = "state"
    unresolved: tuple = ()

    #: the sign convention of the gains of the end tests (the conventions page)
    convention = HINF_CONVENTION

    @property
    def bracket(self) -> tuple[float, float]:
        """``(gamma_lo, gamma_hi)``."""
        return (self.gamma_lo, self.gamma_hi)

    def __repr__(self) -> str:
        return (
            f"OptimalLevel(gamma* in [{self.gamma_lo:.10g}, {self.gamma_hi:.10g}], {self.information}, "
            f"{self.bracket_tests} level tests, converged={self.converged}; {self.convention})"
        )


def _complement(D: np.ndarray) -> np.ndarray:
    """An orthonormal basis of the complement of the range of ``D`` (full column rank)."""
    Q, _ = np.linalg.qr(D, mode="complete")
    return Q[:, D.shape[1] :]


def markov_lower_bound(plant: Plant, information: str = "state") -> float:
    """A lower bound of ``gamma*`` from the first Markov parameters (module notes).

    ``||[D11; U2' C1 Bw]||_2`` for state feedback, ``||U2' D11||_2`` for full information and
    ``max(||U2' D11||, ||D11 V2||)`` for output feedback (``U2``, ``V2`` orthonormal bases of the
    complements of the range of ``D12`` and of the row space of ``D21``).
    """
    U2 = _complement(plant.D12)
    if information == "state":
        M = np.vstack([plant.D11, U2.T @ (plant.C1 @ plant.Bw)]) if U2.size else plant.D11
        return float(np.linalg.norm(M, 2)) if M.size else 0.0
    bound = float(np.linalg.norm(U2.T @ plant.D11, 2)) if U2.size else 0.0
    if information == "output":
        V2 = _complement(plant.D21.T)
        bound = max(bound, float(np.linalg.norm(plant.D11 @ V2, 2)) if V2.size else 0.0)
    return bound


class _Search:
    """The state of the search: the bracket's end tests, the Illinois weights, the record of the tests."""

    def __init__(
        self,
        test: Callable[[float], LevelTest | OutputLevelTest],
        max_iter: int,
        progress: ProgressCallback | None = None,
    ):
        self.run, self.max_iter, self.progress = test, max_iter, progress
        self.levels: list[tuple[float, bool, str | None]] = []
        self.hi = None
        self.lo = None
        self.widths: list[float] = []
        self.kept: str | None = None  # the end the last secant step kept
        self.weight = {"lo": 1.0, "hi": 1.0}  # Illinois weights of the ends' margins
        self.unresolved: list = []  # the tests not resolved at this scale, in the order tested

    def inside(self) -> list:
        """The unresolved tests strictly inside the bracket, by level."""
        if self.lo is None or self.hi is None:
            return []
        return sorted((t for t in self.unresolved if self.lo.gamma < t.gamma < self.hi.gamma), key=_level)

    def test(self, gamma: float, secant: bool = False):
        """Test ``gamma`` and move the end of the bracket it replaces."""
        if len(self.levels) >= self.max_iter:
            raise _Budget
        t = self.run(gamma)
        self.levels.append((t.gamma, t.passes, t.failed))
        if t.verdict == UNRESOLVED:  # neither end: kept aside, and the search works around it
            self.unresolved.append(t)
            self.kept = None
        else:
            replaced, kept = ("hi", "lo") if t.passes else ("lo", "hi")
            setattr(self, replaced, t)
            self.weight[replaced] = 1.0
            if secant and self.kept == kept:  # the same end kept twice: halve its margin (Illinois)
                self.weight[kept] *= 0.5
            self.kept = kept if secant else None
        notify(self.progress, "gamma* search", len(self.levels), self.max_iter, self.where())
        return t

    def where(self) -> str:
        """The bracket so far, as the progress status: ``gamma* in [lo, hi]`` (an end not found: ``?``)."""
        lo = "?" if self.lo is None else f"{self.lo.gamma:.6g}"
        hi = "?" if self.hi is None else f"{self.hi.gamma:.6g}"
        return f"gamma* in [{lo}, {hi}]"


class _Budget(Exception):
    """The test budget ``max_iter`` is spent."""


class _Unresolved(Exception):
    """The bracket cannot close: the levels left inside it are not resolved at this scale."""


def _level(t) -> float:
    return t.gamma


def _around_unresolved(s: _Search, width_tol: float) -> float:
    """The next level where unresolved tests lie inside the bracket: the middle (in ``log gamma``) of the
    wider of the gaps between the ends and the unresolved levels next to them (the levels between two
    unresolved ones are left: the band rounding leaves undecided); :class:`_Unresolved` when neither gap is
    wider than a quarter of the final tolerance (the band is wider than the tolerance)."""
    inside = s.inside()
    lo, hi = math.log(s.lo.gamma), math.log(s.hi.gamma)
    first, last = math.log(inside[0].gamma), math.log(inside[-1].gamma)
    width, a, b = max((first - lo, lo, first), (hi - last, last, hi))
    if width <= 0.25 * math.log1p(width_tol / s.hi.gamma):
        raise _Unresolved
    return math.exp(0.5 * (a + b))


def _next_level(s: _Search, width_tol: float) -> tuple[float, bool]:
    """The next level inside ``(gamma_lo, gamma_hi)`` and whether it is a secant step (module notes)."""
    if s.inside():
        return _around_unresolved(s, width_tol), False
    u_lo, u_hi = math.log(s.lo.gamma), math.log(s.hi.gamma)
    s.widths.append(u_hi - u_lo)
    f_lo, f_hi = s.lo.margin, s.hi.margin
    stalled = len(s.widths) >= 3 and s.widths[-1] > 0.5 * s.widths[-3]
    if f_lo is None or f_hi is None or not f_lo < 0 < f_hi or stalled:
        return math.exp(0.5 * (u_lo + u_hi)), False
    f_lo, f_hi = f_lo * s.weight["lo"], f_hi * s.weight["hi"]
    u = u_hi - f_hi * (u_hi - u_lo) / (f_hi - f_lo)
    inset = min(0.25 * math.log1p(width_tol / s.hi.gamma), 0.5 * (u_hi - u_lo))
    return math.exp(min(max(u, u_lo + inset), u_hi - inset)), True


def _start(s: _Search, n0: float) -> float:
    """The first upper level ``(1 + 1e-3) n0``; the test must pass there (LQR achieves ``n0``)."""
    gamma = (1.0 + START_MARGIN) * n0 if n0 > 0 else 1.0
    t = s.test(gamma)
    if not t.passes:
        raise NotStabilizingError(
            f"the level test fails at gamma = {gamma:.10g} although the LQR controller achieves "
            f"||T_zw||_inf <= {n0:.10g} there: the GARE route failed ({t.reason})"
        )
    return gamma


def _start_output(s: _Search, scale: float) -> float:
    """The first passing output-feedback level: ``(1 + 1e-3) scale`` times 4 until the test passes."""
    gamma = first = (1.0 + START_MARGIN) * scale if scale > 0 else 1.0
    while not (t := s.test(gamma)).passes:
        if gamma > ASCENT_LIMIT * first:
            raise NotStabilizingError(
                f"the output-feedback test fails at every level tested from {first:.6g} to {gamma:.6g} "
                f"({t.reason})"
            )
        gamma *= ASCENT
    return s.hi.gamma


def _first_lower(s: _Search, bound: float, atol: float) -> None:
    """A failing level below ``gamma_hi``: the lower bound if it fails, else a descent by factors of 10."""
    if s.lo is not None or (0 < bound < s.hi.gamma and s.test(bound).verdict == FAILS):
        return
    gamma = s.hi.gamma
    while gamma > atol:  # an unresolved level is passed over: neither end
        gamma /= DESCENT
        if s.test(gamma).verdict == FAILS:
            return


def _check_options(rtol, atol, tol, max_iter) -> tuple[float, float | None, float, int]:
    rtol = validation.open_interval("rtol", rtol, 0.0, 1.0)
    atol = None if atol is None else validation.nonnegative_number("atol", atol)
    tol = validation.open_interval("tol", tol, 0.0, 1.0)
    return rtol, atol, tol, validation.positive_integer("max_iter", max_iter)


def _tester(plant: Plant, information: str, tol: float) -> Callable:
    if information == "output":
        return lambda g: output_level_test(plant, g, tol=tol)
    return lambda g: level_test(plant, g, tol=tol, information=information)


def _start_scale(plant: Plant, information: str) -> float:
    """``n0``: the LQR controller's certified norm (output feedback: the plant's or its dual's, larger)."""
    n0 = closed_loop_norm(plant, lqr_gain(plant)).upper
    if information != "output":
        return n0
    dual = plant.dual()
    return max(n0, closed_loop_norm(dual, lqr_gain(dual)).upper)


def optimal_level(
    plant,
    *,
    information: str | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float | None = None,
    tol: float = PSD_RTOL,
    max_iter: int = 200,
    nmeas: int | None = None,
    ncon: int | None = None,
    progress: ProgressCallback | None = None,
) -> OptimalLevel:
    """Bracket ``gamma*``, the infimum of the levels whose test passes (module notes).

    Parameters
    ----------
    plant : Plant or system
        A :class:`~lqgame.hinf.plant.Plant` (e.g. :func:`lqgame.systems.load`), an object with
        attributes ``A, Bw, Bu, C1, D12``, or a discrete-time ``control.StateSpace`` with ``nmeas``
        and ``ncon`` (:func:`~lqgame.hinf.plant.as_plant`).
    information : {"state", "full", "output"}, optional
        State feedback ``u = -K x``, full information (``u`` from ``x`` and ``w``), or output
        feedback (a dynamic controller from ``y``; needs ``C2``, ``D21``). By default ``"output"``
        for a StateSpace given with ``nmeas`` and ``ncon`` (python-control's ``hinfsyn`` problem),
        ``"state"`` otherwise.
    rtol, atol : float
        Stop when ``gamma_hi - gamma_lo <= rtol gamma_hi + atol``; ``rtol`` in ``(0, 1)``, ``atol >= 0``,
        by default ``1e-12`` times the starting level: it matters only when ``gamma*`` is that small
        relative to the start.
    tol : float
        The p.s.d. tolerance of the tests.
    max_iter : int
        Most level tests.
    nmeas, ncon : int, optional
        The partition of a StateSpace plant (python-control's ``hinfsyn``).
    progress : callable, optional
        Called with a :class:`lqgame.monitor.Progress` at each stage (the standing assumptions, the
        LQR controller's norm that starts the search) and after every level test, with the bracket
        so far as its status; off (``None``) by default.

    Returns
    -------
    OptimalLevel

    Raises
    ------
    AssumptionError
        A standing assumption of the information pattern fails (named;
        :func:`~lqgame.hinf.standing.require_standing_assumptions`).
    InvalidOptionError
        An option out of range, or ``plant`` not a discrete-time plant.
    NotStabilizingError
        The test fails above the norm of the LQR controller, where a controller is known to exist
        (the GARE route failed there).

    Examples
    --------
    >>> from lqgame import systems
    >>> opt = optimal_level(systems.load("toy"))
    >>> opt.converged, opt.hi_test.passes, opt.lo_test.passes, opt.lo_test.failed
    (True, True, False, 'a2')
    >>> opt.gamma_hi - opt.gamma_lo <= opt.rtol * opt.gamma_hi + opt.atol
    True
    """
    plant = as_plant(plant, nmeas=nmeas, ncon=ncon)
    information = default_information(plant, information, INFORMATION)
    rtol, atol, tol, max_iter = _check_options(rtol, atol, tol, max_iter)
    progress = validation.callback("progress", progress)
    notify(progress, "standing assumptions")
    require_standing_assumptions(plant, information=information)
    notify(progress, "the LQR controller's norm")
    n0 = _start_scale(plant, information)
    bound = markov_lower_bound(plant, information)
    s = _Search(_tester(plant, information, tol), max_iter, progress)
    converged, reason = False, ""
    try:
        hi0 = _start_output(s, n0) if information == "output" else _start(s, n0)
        atol = ATOL_RATIO * hi0 if atol is None else atol
        _first_lower(s, bound, atol)
        while s.lo is not None and s.hi.gamma - s.lo.gamma > rtol * s.hi.gamma + atol:
            s.test(*_next_level(s, rtol * s.hi.gamma + atol))
        converged, reason = True, "the bracket is within rtol * gamma_hi + atol" + _unresolved_words(s)
    except _Budget:
        reason = f"max_iter={max_iter} level tests spent before the bracket closed" + _unresolved_words(s)
    except _Unresolved:
        reason = (
            f"the bracket ends where rounding stops resolving: the level test is not resolved at this scale "
            f"at every level tested inside it{_unresolved_words(s)}"
        )
    return _result(s, rtol, atol, converged, reason, (n0, bound, information))


def _unresolved_words(s: _Search) -> str:
    """The unresolved tests inside the bracket, in words ("" when there are none)."""
    inside = s.inside()
    if not inside:
        return ""
    t = inside[0]
    more = f" and {len(inside) - 1} more" if len(inside) > 1 else ""
    return f"; not resolved at this scale inside it: gamma = {t.gamma:.10g}{more} ({t.reason})"


def _result(s: _Search, rtol, atol, converged, reason, start: tuple[float, float, str]) -> OptimalLevel:
    if s.hi is None:
        raise NotStabilizingError(f"no level passed the test within max_iter={s.max_iter} tests ({reason})")
    if s.lo is None:
        lo_reason = (
            f"gamma_lo = 0 is not a level (R2 = gamma^2 I must be positive definite); every level "
            f"tested, down to {s.hi.gamma:.3g}, passes"
        )
    else:
        lo_reason = s.lo.reason
    n0, bound, information = start
    return OptimalLevel(
        gamma_lo=0.0 if s.lo is None else s.lo.gamma, gamma_hi=s.hi.gamma, hi_test=s.hi, lo_test=s.lo,
        lo_reason=lo_reason, converged=converged, reason=reason, rtol=rtol,
        atol=float("nan") if atol is None else atol,
        bracket_tests=len(s.levels), levels_tested=tuple(s.levels),
        lqr_norm=n0, lower_bound=bound, information=information, unresolved=tuple(s.unresolved),
    )  # fmt: skip
