"""H-infinity state-feedback synthesis at a level ``gamma > gamma*``: exactly, or by the paper's leaders.

At a level whose test passes (:func:`lqgame.hinf.level.level_test`), the game's GARE solution
``X`` gives the central controller ``K`` (``u = -K x``) and the worst-case disturbance ``L``
(``w = L x``): ``method="exact"``. The paper's leaders reach the same pair by policy iteration on
the controller: under (a2) the K-leader (Section 8; the minimizer ``u`` leads, the disturbance
best-responds through its Riccati equation), with the natural-gradient (Algorithm 3) or the
quasi-Newton update. Its start must be admissible: the disturbance needs a best response to the
start ``K0``, which exists exactly when ``A - Bu K0`` is Schur and ``||T_zw(K0)||_inf < gamma``
(the strict bounded real lemma), and then ``X(K0) = max_L f(K0, L) >= min_K max_L f = X*``, the
side condition of the K-leader, holds for every initial state. So the leaders reach a low level
by **gamma-continuation**: a sweep of levels from a large ``gamma`` down, each level's leader
started from the previous level's controller (:func:`continuation`).

Every design is checked independently of the Riccati route: the closed loop's H-infinity norm
by :func:`lqgame.hinf.norm.hinf_norm` must come out below ``gamma`` (its certified upper bound),
and ``A - Bu K`` must be Schur; a design is ``converged`` only then.

Notes
-----
*The schedule of the sweep.* The controller ``K_k`` of the level ``gamma_k`` achieves the norm
``n_k < gamma_k``; it is an admissible start exactly at the levels above ``n_k``. The next level is

    ``gamma_{k+1} = max(gamma, n_k + approach (gamma_k - n_k))``,

``n_k`` the certified upper bound of the norm and ``approach`` in ``(0, 1)``: each level closes the
fraction ``1 - approach`` of the gap between the level and the norm its controller achieves. Every
level is then above ``n_k >= gamma*``, so its test passes in exact arithmetic; the test is still
made at every level (it gives the exact design the leader is compared with). The sweep starts
from the LQR controller (the central controller of ``gamma = inf``, :func:`~lqgame.hinf.plant.lqr_gain`)
at ``gamma_0 = 2 n_0`` (``n_0`` its norm), or at ``gamma`` itself when ``n_0 < gamma``. Near
``gamma*`` the norm of the central controller follows the level closely
(``(n(gamma) - gamma*) / (gamma - gamma*)`` is 0.9 to 1 on most benchmark systems), so each level
gains little there: the sweep is for levels such as ``1.1 gamma*``, not for ``gamma*`` itself.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import validation
from ..errors import AssumptionError, InvalidOptionError, LQGameError, NotStabilizingError
from ..linalg import relative_error
from ..monitor import ProgressCallback, notify
from ..results import Iterate, Result
from ..solve import solve
from .level import PSD_RTOL, LevelTest, hinf_gains, level_test
from .norm import HinfNorm
from .optimal import OptimalLevel, optimal_level
from .output import OutputDesign, OutputLevelTest, design_output, output_level_test
from .plant import (
    HINF_CONVENTION,
    Plant,
    as_gain,
    as_plant,
    check_level,
    closed_loop,
    closed_loop_norm,
    default_information,
    lqr_gain,
    realization,
)
from .standing import require_standing_assumptions

__all__ = [
    "HinfDesign",
    "Continuation",
    "synthesize",
    "continuation",
    "METHODS",
    "LEADER_METHODS",
    "DEFAULT_APPROACH",
    "START_FACTOR",
]

#: the leaders' updates (the K-leader's, Algorithm 3 and its quasi-Newton form)
LEADER_METHODS = ("quasi-newton", "natural-gradient")
METHODS = ("exact",) + LEADER_METHODS
#: the fraction of the gap ``gamma_k - n_k`` the next level keeps (module notes)
DEFAULT_APPROACH = 0.5
#: the first level of a sweep, in units of the start controller's norm
START_FACTOR = 2.0


@dataclass(frozen=True)
class HinfDesign:
    """A state-feedback design at one level ``gamma``.

    Attributes
    ----------
    gamma : float
        The level designed for.
    method : {"exact", "quasi-newton", "natural-gradient"}
    K : (m_u, n) ndarray
        The controller, ``u = -K x``.
    L : (m_w, n) ndarray
        The worst-case disturbance, ``w = L x``.
    X : (n, n) ndarray
        The value matrix: ``x0'X x0 = max_w sum_k ||z_k||^2 - gamma^2 ||w_k||^2`` under ``u = -K x``.
    norm : HinfNorm
        ``||T_zw||_inf`` of the closed loop, by :func:`lqgame.hinf.norm.hinf_norm`.
    spectral_radius : float
        ``rho(A - Bu K)``.
    converged : bool
        The method converged, ``A - Bu K`` is Schur and ``norm.upper < gamma``.
    reason : str
    test : LevelTest
        The level's test (it holds the exact design ``test.K``, ``test.L``, ``test.X``).
    result : Result or None
        The leader's run (None for ``"exact"``); its ``history`` holds every iterate.
    K_error, X_error : float or None
        ``||K - K*||_F / ||K*||_F`` and ``||X - X*||_F / ||X*||_F`` against the exact design (None for
        ``"exact"``).
    sweep : Continuation or None
        For the leaders: the level sweep that reached ``gamma`` (its last level is this design).
    """

    gamma: float
    method: str
    K: np.ndarray
    L: np.ndarray
    X: np.ndarray
    norm: HinfNorm
    spectral_radius: float
    converged: bool
    reason: str
    test: LevelTest
    result: Result | None = None
    K_error: float | None = None
    X_error: float | None = None
    sweep: Continuation | None = None
    plant: Plant | None = field(default=None, repr=False)
    convention: str = HINF_CONVENTION

    @property
    def hinf_norm(self) -> float:
        """``norm.norm``, the closed loop's H-infinity norm."""
        return self.norm.norm

    @property
    def K_game(self) -> np.ndarray:
        """The controller in the game's convention ``u1 = K_game x`` (``x+ = A x - B1 u1 - B2 u2``): -K."""
        return -self.K

    @property
    def controller(self) -> Any:
        """The state feedback ``u = -K x`` as a realization (no state, ``D = -K``) with the plant's ``dt``."""
        n, m = self.plant.n, self.plant.m_u
        return realization(self.plant, np.zeros((0, 0)), np.zeros((0, n)), np.zeros((m, 0)), -self.K)

    @property
    def closed_loop(self) -> Any:
        """``T_zw`` as a realization ``(A - Bu K, Bw, C1 - D12 K, D11)`` with the plant's ``dt``."""
        return realization(self.plant, *closed_loop(self.plant, self.K))

    def __repr__(self) -> str:
        return (
            f"HinfDesign(gamma={self.gamma:.10g}, method={self.method!r}, "
            f"||T_zw||_inf={self.hinf_norm:.10g}, converged={self.converged}; {self.convention})"
        )

    @property
    def iterations(self) -> int:
        """The leader's iterations at this level (0 for ``"exact"``)."""
        return 0 if self.result is None else self.result.iterations


@dataclass(frozen=True)
class Continuation:
    """A level sweep of a leader (:func:`continuation`).

    Attributes
    ----------
    gamma : float
        The requested level.
    levels : tuple of HinfDesign
        The designs of the levels reached, in the order of the sweep (decreasing ``gamma``).
    converged : bool
        Whether the sweep reached ``gamma`` with every level converged.
    reason : str
        Why the sweep stopped.
    failed_level : float or None
        A level whose test failed or whose leader raised (the sweep stopped there).
    bracket : tuple of float or None
        When a level's test failed: ``(that level, the previous level)``, a bracket of ``gamma*``.
    """

    gamma: float
    levels: tuple[HinfDesign, ...]
    converged: bool
    reason: str
    failed_level: float | None = None
    bracket: tuple[float, float] | None = None

    #: the sign convention of the designs' gains (the conventions page)
    convention = HINF_CONVENTION

    @property
    def design(self) -> HinfDesign | None:
        """The design of the last level reached."""
        return self.levels[-1] if self.levels else None

    def __repr__(self) -> str:
        return (
            f"Continuation(gamma={self.gamma:.10g}, {len(self.levels)} levels, converged={self.converged}; "
            f"{self.convention})"
        )


def _design(plant: Plant, method: str, K, L, X, test: LevelTest, result: Result | None) -> HinfDesign:
    """The design ``(K, L, X)`` at ``test.gamma`` with its independent certificate (module docstring)."""
    gamma = test.gamma
    norm = closed_loop_norm(plant, K)  # NotStabilizingError when A - Bu K is not Schur
    rho = float(np.max(np.abs(np.linalg.eigvals(plant.A - plant.Bu @ K))))
    if result is not None and not result.converged:
        converged, reason = False, f"the {method} leader did not converge: {result.reason}"
    elif not (norm.converged and norm.upper < gamma):
        converged, reason = (
            False,
            (
                f"the closed loop's norm is not certified below gamma = {gamma:.10g}: ||T_zw||_inf in "
                f"[{norm.lower:.10g}, {norm.upper:.10g}] ({norm.reason})"
            ),
        )
    else:
        converged, reason = True, f"||T_zw||_inf = {norm.norm:.10g} < gamma = {gamma:.10g} (certified)"
    errors = {}
    if result is not None:
        errors = {"K_error": relative_error(K, test.K), "X_error": relative_error(X, test.X)}
    return HinfDesign(
        gamma=gamma, method=method, K=K, L=L, X=X, norm=norm, spectral_radius=rho, converged=converged,
        reason=reason, test=test, result=result, plant=plant, **errors,
    )  # fmt: skip


def _below_optimum(
    plant: Plant, test: LevelTest | OutputLevelTest, bracket: OptimalLevel | None, tol: float
) -> AssumptionError:
    """The error of a level whose test fails, with the bracket of ``gamma*`` (computed if not given)."""
    if bracket is None:
        bracket = optimal_level(plant, tol=tol, information=test.information)
    exc = AssumptionError(
        f"gamma = {test.gamma:.10g} is not above the optimal level: the level test fails there "
        f"({test.reason}); gamma* is in [{bracket.gamma_lo:.10g}, {bracket.gamma_hi:.10g}]"
    )
    exc.bracket = bracket.bracket
    return exc


def _target_test(
    plant: Plant, gamma: float, bracket: OptimalLevel | None, tol: float, information: str = "state"
) -> LevelTest | OutputLevelTest:
    """The test at the requested level, or the :class:`AssumptionError` of a level at or below ``gamma*``."""
    if bracket is not None and bracket.information != information:
        raise InvalidOptionError(
            f"bracket: expected a bracket of the {information} level; found one of the "
            f"{bracket.information} level"
        )
    if bracket is not None and gamma <= bracket.gamma_lo:
        exc = AssumptionError(
            f"gamma = {gamma:.10g} is not above gamma_lo = {bracket.gamma_lo:.10g}: gamma* is in "
            f"[{bracket.gamma_lo:.10g}, {bracket.gamma_hi:.10g}] ({bracket.lo_reason})"
        )
        exc.bracket = bracket.bracket
        raise exc
    if information == "output":
        test = output_level_test(plant, gamma, tol=tol)
    else:
        test = level_test(plant, gamma, tol=tol)
    if not test.passes and bracket is not None and gamma > bracket.gamma_hi:
        raise NotStabilizingError(
            f"the level test fails at gamma = {gamma:.10g} ({test.reason}) although it passes at gamma_hi = "
            f"{bracket.gamma_hi:.10g} below it: the Riccati equation is not resolved this close to gamma* "
            "for the rounding of the data; design at a higher level"
        )
    if not test.passes:
        raise _below_optimum(plant, test, bracket, tol)
    return test


def _leader_options(method, tol, max_iter, callback) -> tuple[str, float, int, Callable | None]:
    method = validation.choice("method", method, LEADER_METHODS)
    tol = validation.positive_number("tol", tol)
    max_iter = validation.positive_integer("max_iter", max_iter)
    return method, tol, max_iter, validation.callback("callback", callback)


def _leader_level(plant: Plant, test: LevelTest, K0: np.ndarray, options: tuple, k: int) -> HinfDesign:
    """The K-leader's design at ``test.gamma`` from the controller ``K0`` (lqgame's ``K_game = -K0``).

    ``check=False``: the level's test replaces the Assumption 1 report, and the start's side
    condition holds for an admissible ``K0`` (module docstring); the loop still checks that the
    disturbance has a best response and ``O^K_0 > 0`` at the start and that every iterate stabilizes.
    """
    method, tol, max_iter, callback = options
    gamma = test.gamma
    observe = None if callback is None else (lambda it: callback(k, gamma, it))
    result = solve(
        plant.game(gamma), leader="K", update=method, init=-K0, check=False, tol=tol, max_iter=max_iter,
        callback=observe,
    )  # fmt: skip
    K, L = hinf_gains(plant, gamma, "state", result.K, result.L)
    return _design(plant, method, K, L, result.X, test, result)


def _first_level(gamma: float, gamma_start, n0: float) -> float:
    """The first level of a sweep from a start controller of norm ``n0`` (module notes)."""
    if gamma_start is None:
        return gamma if n0 < gamma else max(gamma, START_FACTOR * n0)
    gamma_start = check_level(gamma_start)
    if not (gamma_start >= gamma and gamma_start > n0):
        raise InvalidOptionError(
            f"gamma_start: expected a level >= gamma = {gamma:.10g} above the start controller's norm "
            f"{n0:.10g} (where it is an admissible start); found {gamma_start!r}"
        )
    return gamma_start


def _start_norm(plant: Plant, K0: np.ndarray, given: bool) -> float:
    try:
        return closed_loop_norm(plant, K0).upper
    except NotStabilizingError as exc:
        if not given:
            raise
        raise InvalidOptionError(f"init: the start controller does not stabilize the plant ({exc})") from None


def _sweep(plant: Plant, gamma: float, target: LevelTest, first: float, K0, options, spec) -> Continuation:
    """The levels from ``first`` down to ``gamma`` ``spec``: approach, max_levels, tol, progress."""
    approach, max_levels, tol, progress = spec
    levels: list[HinfDesign] = []
    level, K = first, K0
    for k in range(max_levels):
        notify(progress, "gamma-continuation", k, max_levels, f"level {level:.6g}, target {gamma:.6g}")
        test = target if level == gamma else level_test(plant, level, tol=tol)
        if not test.passes:
            prev = levels[-1].gamma if levels else None
            why = f"the test fails at the level {level:.10g} ({test.reason})"
            return Continuation(
                gamma, tuple(levels), False, why, level, None if prev is None else (level, prev)
            )
        try:
            design = _leader_level(plant, test, K, options, k)
        except LQGameError as exc:
            why = f"the {options[0]} leader failed at the level {level:.10g}: {exc}"
            return Continuation(gamma, tuple(levels), False, why, level)
        levels.append(design)
        if not design.converged:
            return Continuation(gamma, tuple(levels), False, f"level {level:.10g}: {design.reason}")
        if level <= gamma:
            return Continuation(gamma, tuple(levels), True, f"reached gamma = {gamma:.10g} in {k + 1} levels")
        K, n_k = design.K, design.norm.upper
        level = max(gamma, n_k + approach * (level - n_k))
    return Continuation(
        gamma, tuple(levels), False, f"max_levels={max_levels} levels did not reach gamma = {gamma:.10g}"
    )


def continuation(
    plant,
    gamma: float,
    *,
    method: str = "quasi-newton",
    init=None,
    gamma_start: float | None = None,
    approach: float = DEFAULT_APPROACH,
    tol: float = 1e-10,
    max_iter: int = 10_000,
    max_levels: int = 200,
    psd_tol: float = PSD_RTOL,
    bracket: OptimalLevel | None = None,
    callback: Callable[[int, float, Iterate], None] | None = None,
    progress: ProgressCallback | None = None,
) -> Continuation:
    """Gamma-continuation: the K-leader's designs on a sweep of levels from a large one down to ``gamma``.

    Level ``k`` runs ``lqgame.solve(game(gamma_k), leader="K", update=method, init=K_game)`` from the
    controller of level ``k - 1`` (from ``init``, default the LQR controller, at level 0); the levels
    follow the schedule of the module notes, so that every start is admissible.

    Parameters
    ----------
    plant : Plant or system
    gamma : float
        The requested level, above ``gamma*``.
    method : {"quasi-newton", "natural-gradient"}
        The K-leader's update.
    init : (m_u, n) array_like, optional
        The first level's start controller (``u = -K x``); it must stabilize the plant.
    gamma_start : float, optional
        The first level (``>= gamma``, above the start controller's norm); default in the module notes.
    approach : float
        In ``(0, 1)``: the fraction of the gap between a level and its controller's norm that the next
        level keeps.
    tol, max_iter : float, int
        The leader's tolerance and iteration budget at every level (:func:`lqgame.solve`).
    max_levels : int
        Most levels.
    psd_tol : float
        The p.s.d. tolerance of the level tests.
    bracket : OptimalLevel, optional
        A known bracket of ``gamma*`` (saves its computation when ``gamma`` is too low).
    callback : callable, optional
        ``callback(k, gamma_k, iterate)`` with every leader iterate of every level.
    progress : callable, optional
        Called with a :class:`lqgame.monitor.Progress` when each level starts (its number and level as
        the status); off (``None``) by default.

    Returns
    -------
    Continuation
        ``converged`` only if the sweep reached ``gamma`` and every level converged with a certified norm.

    Raises
    ------
    AssumptionError
        A standing assumption fails, or the test fails at ``gamma`` (the message gives the bracket
        of ``gamma*``; the exception's ``bracket`` attribute holds it).
    InvalidOptionError
        An option out of range.

    Examples
    --------
    >>> from lqgame import systems
    >>> sweep = continuation(systems.load("toy"), 1.7)
    >>> sweep.converged, [round(d.gamma, 4) for d in sweep.levels][:3], sweep.levels[-1].gamma
    (True, [4.4664, 3.3101, 2.6991], 1.7)
    >>> all(d.norm.upper < d.gamma and d.K_error < 1e-8 for d in sweep.levels)
    True
    """
    plant = as_plant(plant)
    gamma = check_level(gamma)
    options = _leader_options(method, tol, max_iter, callback)
    approach = validation.open_interval("approach", approach, 0.0, 1.0)
    spec = (approach, validation.positive_integer("max_levels", max_levels), _psd_tol(psd_tol))
    progress = validation.callback("progress", progress)
    notify(progress, "standing assumptions")
    require_standing_assumptions(plant)
    target = _target_test(plant, gamma, bracket, spec[2])
    K0 = lqr_gain(plant) if init is None else as_gain(plant, init)
    first = _first_level(gamma, gamma_start, _start_norm(plant, K0, init is not None))
    return _sweep(plant, gamma, target, first, K0, options, (*spec, progress))


def _psd_tol(tol) -> float:
    return validation.open_interval("psd_tol", tol, 0.0, 1.0)


def synthesize(
    plant,
    gamma: float,
    *,
    information: str | None = None,
    method: str = "exact",
    bracket: OptimalLevel | None = None,
    psd_tol: float = PSD_RTOL,
    nmeas: int | None = None,
    ncon: int | None = None,
    progress: ProgressCallback | None = None,
    **leader_options,
) -> HinfDesign | OutputDesign:
    """A controller with ``||T_zw||_inf < gamma``, for a level ``gamma > gamma*``.

    Parameters
    ----------
    plant : Plant or system
        A :class:`~lqgame.hinf.plant.Plant`, an object with attributes ``A, Bw, Bu, C1, D12``, or a
        discrete-time ``control.StateSpace`` with ``nmeas`` and ``ncon``
        (:func:`~lqgame.hinf.plant.as_plant`).
    gamma : float
        The level, ``> 0``.
    information : {"state", "output"}, optional
        By default ``"output"`` for a StateSpace given with ``nmeas`` and ``ncon``, ``"state"``
        otherwise. State feedback ``u = -K x`` (an :class:`HinfDesign`) or output feedback
        ``x_K+ = A_K x_K + B_K y``, ``u = C_K x_K + D_K y`` (an
        :class:`~lqgame.hinf.output.OutputDesign`: the central controller, returned only when its
        closed loop is certified, :mod:`lqgame.hinf.output`).
    method : {"exact", "quasi-newton", "natural-gradient"}
        ``"exact"``: the central controller of the certified GARE solution. A leader's update: the
        K-leader by :func:`continuation` down to ``gamma`` (the design of its last level; state
        feedback only).
    bracket : OptimalLevel, optional
        A known bracket of ``gamma*``: ``gamma <= gamma_lo`` is then refused without a test.
    psd_tol : float
        The p.s.d. tolerance of the level tests.
    nmeas, ncon : int, optional
        The partition of a StateSpace plant (python-control's ``hinfsyn``).
    progress : callable, optional
        Called with a :class:`lqgame.monitor.Progress` at each stage (the standing assumptions, the
        level's test, the certificate of the closed loop's norm; the levels of a sweep); off
        (``None``) by default.
    **leader_options
        For the leaders, the options of :func:`continuation` (``tol``, ``max_iter`` per level,
        ``init``, ``gamma_start``, ``approach``, ``max_levels``, ``callback``).

    Returns
    -------
    HinfDesign or OutputDesign
        ``converged`` only when the method converged and the independent norm is certified below
        ``gamma``. When a sweep stops early, the design of its last level (with that level as
        ``gamma``) and ``converged=False``. Its ``controller`` and ``closed_loop`` are realizations
        with the plant's ``dt`` (``control.StateSpace`` for such a plant).

    Raises
    ------
    AssumptionError
        A standing assumption fails (named), or ``gamma`` is not above ``gamma*``: the message gives
        the bracket ``[gamma_lo, gamma_hi]`` (also the exception's ``bracket`` attribute).
    InvalidOptionError
        An option out of range, an unknown method, or leader options with ``method="exact"``.
    NotStabilizingError
        A leader's sweep failed before its first level was designed; for output feedback, the
        central controller's closed loop is not certified below ``gamma`` (the level is too close
        to ``gamma*`` for the rounding of its formulas; the message gives their conditioning).

    Examples
    --------
    >>> from lqgame import systems
    >>> from lqgame.hinf import synthesize
    >>> d = synthesize(systems.load("toy"), 2.0)
    >>> d.converged, d.hinf_norm < 2.0, d.spectral_radius < 1.0
    (True, True, True)
    >>> o = synthesize(systems.load("he4"), 3.0, information="output")
    >>> o.hinf_norm < 3.0, o.spectral_radius < 1.0, o.controller.A.shape
    (True, True, (8, 8))
    """
    plant = as_plant(plant, nmeas=nmeas, ncon=ncon)
    gamma = check_level(gamma)
    information = default_information(plant, information, ("state", "output"))
    method = validation.choice("method", method, METHODS if information == "state" else ("exact",))
    tol = _psd_tol(psd_tol)
    progress = validation.callback("progress", progress)
    if method == "exact":
        if leader_options:
            raise InvalidOptionError(
                f"{', '.join(sorted(leader_options))}: options of the leaders; method='exact' takes none"
            )
        notify(progress, "standing assumptions")
        require_standing_assumptions(plant, information=information)
        notify(progress, f"the level test at gamma = {gamma:.6g}")
        test = _target_test(plant, gamma, bracket, tol, information)
        notify(progress, "certifying the closed loop's norm")
        if information == "output":
            return design_output(plant, test)
        return _design(plant, "exact", test.K, test.L, test.X, test, None)
    sweep = continuation(
        plant, gamma, method=method, bracket=bracket, psd_tol=tol, progress=progress, **leader_options
    )
    if sweep.design is None:
        raise NotStabilizingError(f"no level of the sweep was designed: {sweep.reason}")
    last = sweep.design
    if sweep.converged:
        return _replace(last, sweep=sweep)
    return _replace(
        last,
        sweep=sweep,
        converged=False,
        reason=f"the sweep did not reach gamma = {gamma:.10g}: {sweep.reason}",
    )


def _replace(design: HinfDesign, **changes) -> HinfDesign:
    return dataclasses.replace(design, **changes)
