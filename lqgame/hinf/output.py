"""Discrete-time H-infinity output feedback: the test of a level and the central controller.

For the plant ``x+ = A x + Bw w + Bu u``, ``z = C1 x + D11 w + D12 u``, ``y = C2 x + D21 w + D22 u``
(:class:`~lqgame.hinf.plant.Plant`) and a controller ``x_K+ = A_K x_K + B_K y``,
``u = C_K x_K + D_K y``, under the standing assumptions for output feedback
(:mod:`lqgame.hinf.standing`) a controller with an internally stable closed loop and
``||T_zw||_inf < gamma`` exists exactly when (Green and Limebeer, *Linear Robust Control*, 1995,
chapter 8; SLICOT's SB10DD implements the same route):

1. the full-information game of the level has a stabilizing GARE solution ``X >= 0`` with (a1)
   (:func:`~lqgame.hinf.level.level_test` with ``information="full"``);
2. so does the transposed plant (:meth:`~lqgame.hinf.plant.Plant.dual`, the filtering problem,
   whose ``X`` is the filter's ``Y``);
3. the coupling condition ``rho(X Y) < gamma^2``.

:func:`output_level_test` decides the three and names the first that fails.

The central controller (:func:`central_controller`). At ``X``, with ``B = [Bw Bu]``,
``D1 = [D11 D12]``, let ``R = D1'D1 - blkdiag(gamma^2 I, 0) + B'XB`` (blocks ``R_ww, R_wu, R_uu``)
and ``N = B'XA + D1'C1`` (blocks ``N_w, N_u``); ``R_uu = V_u'V_u`` and ``-nabla = V_w'V_w`` are
Cholesky factorizations, ``nabla = R_ww - R_wu R_uu^{-1} R_uw``. Completing the square,

    ``||z||^2 - gamma^2 ||w||^2 + x+'X x+ - x'X x = ||q||^2 - ||r||^2``,
    ``r = V_w (w - F_w x)``, ``q = V_u u + V_u^{-T} (R_uw w + N_u x)``,

with the worst-case disturbance ``F_w = -nabla^{-1} (N_w - R_wu R_uu^{-1} N_u)``. So a controller
reaches ``||T_zw|| < gamma`` exactly when it reaches ``||T_qr|| < 1`` on the transformed plant

    ``At = A + Bw F_w``, ``B_r = Bw V_w^{-1}``; ``C_q = V_u^{-T} (N_u + R_uw F_w)``,
    ``D_qr = V_u^{-T} R_uw V_w^{-1}``, ``D_qu = V_u``; ``C_y = C2 + D21 F_w``, ``D_yr = D21 V_w^{-1}``,

where the control has to estimate ``-V_u^{-1} (C_q x + D_qr r)`` from ``y``: an H-infinity filtering
problem whose estimate may use the current ``y``. Its Riccati solution is
``Z = gamma^{-2} (I - gamma^{-2} Y X)^{-1} Y`` (positive semidefinite exactly when condition 3
holds); with ``S = [D_qr; D_yr][D_qr; D_yr]' - blkdiag(I, 0) + [C_q; C_y] Z [C_q; C_y]'`` (blocks
``S_qq, S_qy, S_yy``) and ``M_y = At Z C_y' + B_r D_yr'``, the filter's gains are
``J = S_qy S_yy^{-1}`` and ``H = M_y S_yy^{-1}``, and for ``D22 = 0`` the controller is

    ``D_K = -V_u^{-1} J``,  ``C_K = -V_u^{-1} (C_q - J C_y)``,
    ``A_K = At - H C_y + Bu C_K``,  ``B_K = H + Bu D_K``

(``S_yy > 0`` and ``S_qq - S_qy S_yy^{-1} S_yq < 0`` are the filter's own conditions, implied by 1-3
and checked). A ``D22 != 0`` is removed by the loop shift ``u = (I + D_K D22)^{-1} (C_K x_K + D_K y)``.

Notes
-----
*Near ``gamma*``.* ``I - gamma^{-2} Y X`` tends to a singular matrix as ``gamma`` falls to the
coupling level, and ``-nabla`` (or the filter's ``S_yy``) as it falls to the full-information one:
the controller's formulas then divide by nearly singular matrices. The design reports the
condition number of every matrix it inverts (:attr:`OutputDesign.conditioning`) and is returned only
when its closed loop is Schur and lqgame's independent H-infinity norm
(:func:`lqgame.hinf.norm.hinf_norm`, no Riccati equation) certifies ``||T_zw||_inf < gamma``;
otherwise :class:`~lqgame.errors.NotStabilizingError` says which and by how much.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InvalidOptionError, NotStabilizingError
from ..linalg import EPS, FAILS, HOLDS, UNRESOLVED, Margin, min_eig, symmetrize
from .level import PSD_RTOL, LevelTest, level_test
from .norm import HinfNorm, hinf_norm
from .plant import HINF_CONVENTION, NORM_RTOL, Plant, check_level, realization

__all__ = [
    "OutputLevelTest",
    "OutputDesign",
    "OUTPUT_CONDITIONS",
    "output_level_test",
    "central_controller",
    "output_closed_loop",
    "design_output",
    "coupling",
]

#: the conditions of the output-feedback test in the order they are decided (``x-``: the plant's
#: full-information test, ``y-``: the transposed plant's)
OUTPUT_CONDITIONS = (
    "x-gare", "x-a1", "x-psd", "x-closed-loop", "y-gare", "y-a1", "y-psd", "y-closed-loop", "coupling",
)  # fmt: skip
#: the coupling's rounding: this many eps times n times ||X|| ||Y|| / gamma^2 (a product and an eigenvalue)
COUPLING_EPS = 100.0


@dataclass(frozen=True)
class OutputLevelTest:
    """The output-feedback test at one level.

    Attributes
    ----------
    gamma : float
    passes : bool
    failed : str or None
        The first condition of :data:`OUTPUT_CONDITIONS` that fails; None when the test passes.
    reason : str
        One line: which Riccati equation or the coupling failed, and by how much.
    x, y : LevelTest
        The full-information tests of the plant (``X``) and of its transpose (``Y``, the filter).
    coupling : float or None
        ``rho(X Y) / gamma^2`` (None unless both tests pass).
    coupling_margin : float or None
        ``1 - rho(X Y) / gamma^2``.
    information : str
        ``"output"``.
    verdict : str
        ``"holds"``, ``"fails"`` (a condition of either test or the coupling certainly fails) or
        ``"not resolved at this scale"`` (none certainly fails and ``failed`` is within its rounding).
    rounding : float or None
        The rounding of the deciding margin (relative); None when it passes.
    """

    gamma: float
    passes: bool
    failed: str | None
    reason: str
    x: LevelTest
    y: LevelTest
    coupling: float | None = None
    coupling_margin: float | None = None
    information: str = "output"
    verdict: str = FAILS
    rounding: float | None = None

    #: the sign convention of the tests' gains (the conventions page)
    convention = HINF_CONVENTION

    @property
    def X(self) -> np.ndarray | None:
        """The full-information GARE solution."""
        return self.x.X

    def __repr__(self) -> str:
        return f"OutputLevelTest(gamma={self.gamma:.10g}, {self.reason}; {self.convention})"

    @property
    def Y(self) -> np.ndarray | None:
        """The filter's GARE solution (the transposed plant's ``X``)."""
        return self.y.X

    @property
    def margin(self) -> float | None:
        """The smallest of the deciding relative margins (``O^L`` of each test, the coupling's), for the
        level searches; None when a Riccati equation has no solution."""
        parts = [self.x.OL_margin, self.y.OL_margin]
        if any(p is None for p in parts) or self.x.failed == "gare" or self.y.failed == "gare":
            return None
        if self.coupling_margin is not None:
            parts.append(self.coupling_margin)
        low = min(parts)
        return low if self.passes or low <= 0 else None


def coupling(X: np.ndarray, Y: np.ndarray) -> float:
    """``rho(X Y)`` for symmetric positive semidefinite ``X, Y``: ``lambda_max(Y^{1/2} X Y^{1/2})``.

    The eigenvalues of ``X Y`` are those of the symmetric ``Y^{1/2} X Y^{1/2}``, real and
    nonnegative: the symmetric eigenvalue problem gives the largest to the rounding of its entries
    (``Y``'s eigenvalues below zero, within the p.s.d. tolerance, are taken as zero).
    """
    s, U = np.linalg.eigh(symmetrize(Y))
    root = U * np.sqrt(np.clip(s, 0.0, None))
    return float(max(np.linalg.eigvalsh(symmetrize(root.T @ X @ root))[-1], 0.0))


def _coupling_decision(x: LevelTest, y: LevelTest, gamma: float) -> tuple[float, Margin, str | None]:
    """``(rho(XY)/gamma^2, Margin(1 - that, its rounding), reason unless it holds)``."""
    ratio = coupling(x.X, y.X) / gamma**2
    # X's and Y's own errors, where a solve ended at its floor, move rho(XY) by their share of ||X|| ||Y||
    errors = (x.gare_floor or 0.0) + (y.gare_floor or 0.0)
    scale = np.linalg.norm(x.X, 2) * np.linalg.norm(y.X, 2) / gamma**2
    rounding = (COUPLING_EPS * EPS * x.X.shape[0] + errors) * scale
    margin = Margin(1.0 - ratio, float(rounding))
    if margin.verdict == HOLDS:
        return ratio, margin, None
    words = "fails" if margin.verdict == FAILS else "is not resolved at this scale"
    return (
        ratio,
        margin,
        (
            f"the coupling condition {words}: rho(X Y) = {ratio * gamma**2:.10g} is "
            f"{'not below' if margin.verdict == FAILS else 'within its rounding of'} "
            f"gamma^2 = {gamma**2:.10g} "
            f"(relative margin {margin.value:.3g}; rounding {margin.rounding:.2g})"
        ),
    )


def _side_failure(x: LevelTest, y: LevelTest, gamma: float, verdict: str) -> OutputLevelTest | None:
    """The test decided by the first of the two full-information tests whose verdict is ``verdict``."""
    for side, t, who in (
        ("x", x, "X (full information)"),
        ("y", y, "Y (the filter, on the transposed plant)"),
    ):
        if t.verdict == verdict:
            return OutputLevelTest(
                gamma,
                False,
                f"{side}-{t.failed}",
                f"{who}: {t.reason}",
                x,
                y,
                verdict=verdict,
                rounding=t.rounding,
            )
    return None


def output_level_test(plant: Plant, gamma: float, *, tol: float = PSD_RTOL) -> OutputLevelTest:
    """The output-feedback test of the level ``gamma`` (module docstring): two GARE solves and the coupling.

    Parameters
    ----------
    plant : Plant
        With a measurement (``C2``, ``D21``).
    gamma : float
    tol : float
        The p.s.d. tolerance of both full-information tests.

    Returns
    -------
    OutputLevelTest
        Never raises for a valid plant and level.

    Raises
    ------
    InvalidOptionError
        ``gamma`` or ``tol`` out of range, or a plant without a measurement.

    Examples
    --------
    >>> from lqgame import systems
    >>> he4 = systems.load("he4")
    >>> [output_level_test(he4, g).failed for g in (3.0, 1.7, 1.0)]
    [None, 'coupling', 'x-psd']
    """
    gamma = check_level(gamma)
    dual = plant.dual()
    x = level_test(plant, gamma, tol=tol, information="full")
    y = level_test(dual, gamma, tol=tol, information="full")
    failure = _side_failure(x, y, gamma, FAILS)
    if failure is not None:
        return failure
    if x.X is None or y.X is None:  # an unresolved GARE: no coupling to compute
        return _side_failure(x, y, gamma, UNRESOLVED)
    ratio, margin, why = _coupling_decision(x, y, gamma)
    fields = dict(coupling=ratio, coupling_margin=margin.value)
    if margin.verdict == FAILS:
        return OutputLevelTest(
            gamma, False, "coupling", why, x, y, **fields, verdict=FAILS, rounding=margin.rounding
        )
    unresolved = _side_failure(x, y, gamma, UNRESOLVED)
    if unresolved is not None:
        return dataclasses.replace(unresolved, **fields)
    if margin.verdict == UNRESOLVED:
        return OutputLevelTest(
            gamma, False, "coupling", why, x, y, **fields, verdict=UNRESOLVED, rounding=margin.rounding
        )
    reason = f"passes: X and Y certified, rho(X Y) / gamma^2 = {ratio:.6g} (margin {margin.value:.3g})"
    return OutputLevelTest(gamma, True, None, reason, x, y, **fields, verdict=HOLDS)


def _cond(M: np.ndarray) -> float:
    return float(np.linalg.cond(M)) if M.size else 1.0


def _full_information_split(plant: Plant, gamma: float, X: np.ndarray) -> dict:
    """The completed square at ``X``: ``V_u``, ``V_w``, ``F_w`` and the transformed plant (module notes)."""
    mw = plant.m_w
    B, D1 = np.hstack([plant.Bw, plant.Bu]), np.hstack([plant.D11, plant.D12])
    R = D1.T @ D1 + B.T @ X @ B
    R[:mw, :mw] -= gamma**2 * np.eye(mw)
    N = B.T @ X @ plant.A + D1.T @ plant.C1
    Rww, Rwu, Ruu = R[:mw, :mw], R[:mw, mw:], symmetrize(R[mw:, mw:])
    Vu = np.linalg.cholesky(Ruu).T
    neg_nabla = symmetrize(Rwu @ np.linalg.solve(Ruu, Rwu.T) - Rww)
    Vw = np.linalg.cholesky(neg_nabla).T
    Fw = np.linalg.solve(neg_nabla, N[:mw] - Rwu @ np.linalg.solve(Ruu, N[mw:]))
    Vw_inv = np.linalg.inv(Vw)
    return {
        "Vu": Vu, "At": plant.A + plant.Bw @ Fw, "Br": plant.Bw @ Vw_inv,
        "Cq": np.linalg.solve(Vu.T, N[mw:] + Rwu.T @ Fw), "Dqr": np.linalg.solve(Vu.T, Rwu.T @ Vw_inv),
        "Cy": plant.C2 + plant.D21 @ Fw, "Dyr": plant.D21 @ Vw_inv,
        "cond": {"R_uu": _cond(Ruu), "-nabla": _cond(neg_nabla)},
    }  # fmt: skip


def _filter_gains(t: dict, Z: np.ndarray, m_u: int) -> tuple[np.ndarray, np.ndarray, dict]:
    """``J``, ``H`` of the transformed plant's filter at ``Z``, and its two conditions (module docstring)."""
    C, D = np.vstack([t["Cq"], t["Cy"]]), np.vstack([t["Dqr"], t["Dyr"]])
    S = D @ D.T + C @ Z @ C.T
    S[:m_u, :m_u] -= np.eye(m_u)
    Sqq, Sqy, Syy = S[:m_u, :m_u], S[:m_u, m_u:], symmetrize(S[m_u:, m_u:])
    My = t["At"] @ Z @ t["Cy"].T + t["Br"] @ t["Dyr"].T
    checks = {
        "S_yy": min_eig(Syy),
        "S_qq - S_qy S_yy^-1 S_yq": -min_eig(-(Sqq - Sqy @ np.linalg.solve(Syy, Sqy.T))),
    }
    return (
        np.linalg.solve(Syy, Sqy.T).T,
        np.linalg.solve(Syy, My.T).T,
        {"conditions": checks, "S_yy": _cond(Syy)},
    )


def _loop_shift(plant: Plant, AK, BK, CK, DK) -> tuple[tuple[np.ndarray, ...], float]:
    """The controller of the plant with ``D22`` from the one of ``D22 = 0``, and ``cond(I + D_K D22)``."""
    if not plant.D22.any():
        return (AK, BK, CK, DK), 1.0
    W = np.eye(plant.m_u) + DK @ plant.D22
    Om = np.linalg.inv(W)
    return (
        AK - BK @ plant.D22 @ Om @ CK,
        BK @ (np.eye(plant.p_y) - plant.D22 @ Om @ DK),
        Om @ CK,
        Om @ DK,
    ), _cond(W)


def central_controller(
    plant: Plant, test: OutputLevelTest
) -> tuple[tuple[np.ndarray, ...], dict, np.ndarray]:
    """The central controller ``(A_K, B_K, C_K, D_K)`` of a passing output-feedback test (module docstring).

    Returns
    -------
    (A_K, B_K, C_K, D_K), conditioning, Z
        ``conditioning`` maps each matrix inverted to its condition number, and ``"filter"`` to the
        smallest eigenvalues of the filter's conditions (``S_yy > 0``, the Schur complement ``< 0``).

    Raises
    ------
    NotStabilizingError
        A matrix to factor is not definite (the level is too close to the optimum for the
        rounding of the data).
    """
    gamma, X, Y = test.gamma, test.X, test.Y
    try:
        t = _full_information_split(plant, gamma, X)
        W = np.eye(plant.n) - Y @ X / gamma**2
        Z = symmetrize(np.linalg.solve(W, Y)) / gamma**2
        J, H, f = _filter_gains(t, Z, plant.m_u)
        DK = -np.linalg.solve(t["Vu"], J)
        CK = -np.linalg.solve(t["Vu"], t["Cq"] - J @ t["Cy"])
        AK, BK = t["At"] - H @ t["Cy"] + plant.Bu @ CK, H + plant.Bu @ DK
        K, shift = _loop_shift(plant, AK, BK, CK, DK)
    except np.linalg.LinAlgError as exc:
        raise NotStabilizingError(
            f"the central controller at gamma = {gamma:.10g} cannot be formed ({exc}): the level is too "
            "close to the optimal one for the rounding of the data (or I + D_K D22 is singular, an ill-posed "
            "loop); design at a higher level"
        ) from None
    cond = {**t["cond"], "I - Y X / gamma^2": _cond(W), "S_yy": f["S_yy"], "I + D_K D22": shift}
    return K, {**cond, "filter": f["conditions"]}, Z


def output_closed_loop(plant: Plant, AK, BK, CK, DK) -> tuple[np.ndarray, ...]:
    """``(A_cl, B_cl, C_cl, D_cl)`` of ``T_zw`` under ``x_K+ = A_K x_K + B_K y``, ``u = C_K x_K + D_K y``.

    With ``Om = (I - D_K D22)^{-1}`` (the loop is well posed when it exists), state ``(x, x_K)``:
    ``u = Om (C_K x_K + D_K C2 x + D_K D21 w)`` and ``y = C2 x + D21 w + D22 u``.

    Raises
    ------
    InvalidOptionError
        ``I - D_K D22`` is singular (an ill-posed loop).
    """
    try:
        Om = np.linalg.inv(np.eye(plant.m_u) - DK @ plant.D22)
    except np.linalg.LinAlgError:
        raise InvalidOptionError("D_K: the loop is ill posed: I - D_K D22 is singular") from None
    Ot = np.eye(plant.p_y) + plant.D22 @ Om @ DK  # = (I - D22 D_K)^{-1}
    A = np.block([[plant.A + plant.Bu @ Om @ DK @ plant.C2, plant.Bu @ Om @ CK],
                  [BK @ Ot @ plant.C2, AK + BK @ plant.D22 @ Om @ CK]])  # fmt: skip
    B = np.vstack([plant.Bw + plant.Bu @ Om @ DK @ plant.D21, BK @ Ot @ plant.D21])
    C = np.hstack([plant.C1 + plant.D12 @ Om @ DK @ plant.C2, plant.D12 @ Om @ CK])
    return A, B, C, plant.D11 + plant.D12 @ Om @ DK @ plant.D21


@dataclass(frozen=True, eq=False)
class OutputDesign:
    """An output-feedback design at one level, certified: ``x_K+ = A_K x_K + B_K y``, ``u = C_K x_K + D_K y``.

    Attributes
    ----------
    gamma : float
        The level designed for.
    A_K, B_K, C_K, D_K : ndarray
        The central controller (``n`` states).
    norm : HinfNorm
        ``||T_zw||_inf`` of the closed loop by :func:`lqgame.hinf.norm.hinf_norm`: ``norm.upper < gamma``.
    spectral_radius : float
        Of the closed loop's state matrix (order ``2 n``), below 1.
    test : OutputLevelTest
        The level's test (``X``, ``Y`` and the coupling).
    Z : ndarray
        The transformed filter's Riccati solution.
    conditioning : dict
        The condition number of each matrix the formulas invert, and the filter's two conditions
        (module notes).
    reason : str
    plant : Plant
    """

    gamma: float
    A_K: np.ndarray
    B_K: np.ndarray
    C_K: np.ndarray
    D_K: np.ndarray
    norm: HinfNorm
    spectral_radius: float
    test: OutputLevelTest
    Z: np.ndarray
    conditioning: dict
    reason: str
    plant: Plant = field(repr=False)
    converged: bool = True
    method: str = "exact"
    convention: str = "x_K+ = A_K x_K + B_K y, u = C_K x_K + D_K y"

    @property
    def hinf_norm(self) -> float:
        """``norm.norm``, the closed loop's H-infinity norm."""
        return self.norm.norm

    @property
    def controller(self) -> Any:
        """The controller as a realization with the plant's ``dt`` (a ``control.StateSpace`` for one)."""
        return realization(self.plant, self.A_K, self.B_K, self.C_K, self.D_K)

    @property
    def closed_loop(self) -> Any:
        """``T_zw`` as a realization with the plant's ``dt`` (state ``(x, x_K)``)."""
        return realization(
            self.plant, *output_closed_loop(self.plant, self.A_K, self.B_K, self.C_K, self.D_K)
        )

    def __repr__(self) -> str:
        return (
            f"OutputDesign(gamma={self.gamma:.10g}, ||T_zw||_inf={self.hinf_norm:.10g}, "
            f"rho={self.spectral_radius:.6g}; {self.convention})"
        )


def design_output(plant: Plant, test: OutputLevelTest) -> OutputDesign:
    """The central controller of a passing test, certified by the independent norm (module notes).

    Raises
    ------
    NotStabilizingError
        The formulas cannot be evaluated, the closed loop is not Schur, or its norm is not certified
        below ``gamma``: the message gives the numbers and the conditioning.
    """
    gamma = test.gamma
    K, conditioning, Z = central_controller(plant, test)
    try:
        A, B, C, D = output_closed_loop(plant, *K)
    except InvalidOptionError as exc:
        raise NotStabilizingError(f"the central controller at gamma = {gamma:.10g}: {exc}") from None
    rho = float(np.max(np.abs(np.linalg.eigvals(A))))
    worst = max((v for k, v in conditioning.items() if k != "filter"), default=1.0)
    where = f"gamma = {gamma:.10g}, largest condition number of the formulas {worst:.3g}"
    if not rho < 1.0:
        raise NotStabilizingError(
            f"the central controller's closed loop is not Schur (spectral radius {rho:.9g}; {where}): the "
            "level is too close to the optimal one for the rounding of the formulas; design at a higher level"
        )
    norm = hinf_norm(A, B, C, D, rtol=NORM_RTOL)
    if not (norm.converged and norm.upper < gamma):
        raise NotStabilizingError(
            f"the central controller's closed loop is not certified below the level: ||T_zw||_inf in "
            f"[{norm.lower:.10g}, {norm.upper:.10g}] ({norm.reason}; {where}); design at a higher level"
        )
    reason = (
        f"||T_zw||_inf = {norm.norm:.10g} < gamma = {gamma:.10g} (certified), closed loop rho = {rho:.6g}"
    )
    return OutputDesign(gamma, *K, norm, rho, test, Z, conditioning, reason, plant)
