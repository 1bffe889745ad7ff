"""The test of a level ``gamma``: does the game's GARE certify a controller with ``||T_zw||_inf < gamma``?

*State feedback* (``information="state"``). Under the standing assumptions
(:mod:`lqgame.hinf.standing`), a stabilizing ``K`` with ``||T_zw||_inf < gamma`` exists exactly when
the game of the level (:meth:`Plant.game`) has a stabilizing GARE solution ``X >= 0`` with
``E2 = R2 - B2'XB2 > 0``; the central controller ``K`` and the worst-case disturbance ``L`` of that
solution then make both ``A - Bu K`` and ``A - Bu K + Bw L`` Schur. The test at ``gamma`` passes
when, at the GARE solution,

1. condition (a2) of Assumption 1 holds: ``E2 = R2 - B2'XB2 > 0`` and
   ``O^K = E1 + B1'XB2 E2^{-1} B2'XB1 > 0`` with ``E1 = R1 + B1'XB1`` (with ``D11 = 0``:
   ``E2 = gamma^2 I - Bw'XBw``, ``E1 = D12'D12 + Bu'XBu``);
2. ``lambda_min(X) >= -tol ||X||_2`` (besides the rounding of ``X``, :func:`_psd_floor`);
3. ``A - Bu K + Bw L`` (the game's closed loop) and ``A - Bu K`` (the controller alone) are Schur.

*Full information* (``information="full"``: the control sees ``x`` and the current ``w``). The
GARE is the same (its solution ``X`` too); the disturbance now moves first at each stage, so the
concavity condition is taken after the control's minimization: condition (a1) of the
full-information game (:meth:`Plant.full_information_game`),

1. ``E1 = R1 + B1'XB1 > 0`` and ``O^L = E2 + B2'XB1 E1^{-1} B1'XB2 > 0`` (``-O^L`` is the
   Schur complement ``nabla`` of the control block of ``[Bw Bu]'X[Bw Bu] + [D11 D12]'[D11 D12]
   - blkdiag(gamma^2 I, 0)``: Green and Limebeer's condition ``nabla < 0``);
2. ``lambda_min(X) >= -tol ||X||_2``;
3. the game's closed loop ``A - Bu K + Bw L`` is Schur.

State feedback needs more than full information (``R11 < 0`` besides the inertia), so the optimal
full-information level is never above the state-feedback one.

A saddle point alone is not the test: below ``gamma*`` the GARE can still have a stabilizing
solution that is a Nash equilibrium (then ``X`` is indefinite and ``A - Bu K`` is not Schur), or
one where only (a1) holds.

Notes
-----
*How (a2) is measured.* :func:`lqgame.assumption_report` decides ``O^K > 0`` by its smallest
eigenvalue relative to ``||E1|| + ||B1'XB2 E2^{-1} B2'XB1||``. Near ``gamma*``, ``E2`` tends to a
singular matrix and the second term grows without bound while ``lambda_min(O^K)`` does not
decrease (``O^K >= E1``): the relative margin then falls below its threshold although ``O^K`` is
far from singular (on ``cdp`` the report fails (a2) up to ``4.4e-6`` relative above the level
where ``E2`` becomes singular, and the controller designed there has a certified norm below the
level). Here (a2) is decided on ``E2`` and ``E1`` instead: since ``B1'XB2 E2^{-1} B2'XB1 >= 0``
when ``E2 > 0``, ``E1 > 0`` implies ``O^K >= E1 > 0``, and conversely ``X >= 0`` implies
``E1 >= R1 > 0``; so for ``X >= 0`` "``E2 > 0`` and ``E1 > 0``" is (a2). When ``E1`` is not
safely positive (possible only for an ``X`` that is indefinite within ``tol``), the report's
measure of ``O^K`` decides. Each margin is an eigenvalue relative to the size of the terms its
matrix sums (``||R2||`` counts ``gamma^2`` and ``||D11||^2`` separately) and must exceed
:data:`MARGIN_RTOL`. (a1) is measured the same way, ``O^L`` relative to
``||R2|| + ||B2'XB2|| + ||B2'XB1 E1^{-1} B1'XB2||``.

*A level below ``||D11||``.* The games need ``R2`` positive definite (``gamma > ||D11||`` for state
feedback, ``gamma > ||Pi D11||`` for full information, :mod:`lqgame.hinf.plant`); below, no
controller of that kind reaches the level, and the test fails by (a2) or (a1) without a GARE.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..assumption import START_RTOL
from ..errors import AssumptionError, InvalidOptionError
from ..game import LQGame
from ..linalg import EPS, min_eig, symmetrize
from ..riccati import solve_gare
from .plant import HINF_CONVENTION, Plant, check_level

__all__ = ["LevelTest", "level_test", "hinf_gains", "PSD_RTOL", "CONDITIONS", "FULL_INFORMATION_CONDITIONS"]

#: a margin of the level test counts as positive when it exceeds this fraction of its terms' sizes (the level
#: searches bracket ``gamma*`` by it; unlike :func:`lqgame.assumption_report`, not yet judged against the
#: rounding of its own computation)
MARGIN_RTOL = 1e-10
#: default ``tol`` of ``lambda_min(X) >= -tol ||X||``: the tolerance of lqgame's p.s.d.-order tests
PSD_RTOL = START_RTOL
#: the conditions of the state-feedback test in the order they are decided; ``LevelTest.failed`` is one
CONDITIONS = ("gare", "a2", "psd", "closed-loop", "controller")
#: the same for the full-information test
FULL_INFORMATION_CONDITIONS = ("gare", "a1", "psd", "closed-loop")


@dataclass(frozen=True)
class LevelTest:
    """The test at one level, with every number that decided it.

    Attributes
    ----------
    gamma : float
    passes : bool
    failed : str or None
        The first condition of :data:`CONDITIONS` (state feedback) or
        :data:`FULL_INFORMATION_CONDITIONS` that fails: ``"gare"`` (no stabilizing GARE solution),
        ``"a2"`` / ``"a1"``, ``"psd"`` (``X`` indefinite beyond ``tol``), ``"closed-loop"``
        (``A - Bu K + Bw L`` not Schur), ``"controller"`` (``A - Bu K`` not Schur); None when it passes.
    reason : str
        One line: what failed and by how much, or that all conditions hold.
    information : {"state", "full"}
    K, L, X : ndarray or None
        The central controller (``u = -K x``; for full information its part in ``x`` at the saddle
        point), the worst-case disturbance (``w = L x``) and the GARE solution; None when there is
        no stabilizing GARE solution.
    E1_min, E2_min, OK_min, OL_min : float or None
        Smallest eigenvalues of ``E1 = R1 + B1'XB1``, ``E2 = R2 - B2'XB2``, ``O^K`` and ``O^L`` of
        the test's game (``OK_min`` only for state feedback, ``OL_min`` only for full information;
        None when not computed).
    E1_margin, E2_margin, OK_margin, OL_margin : float or None
        The same relative to their terms' sizes (module notes).
    psd_margin : float or None
        ``lambda_min(X) / ||X||_2`` (``0`` for ``X = 0``); ``X`` counts as positive semidefinite when it
        is at least ``-(tol + psd_floor)``.
    psd_floor : float or None
        The rounding of ``X`` relative to ``||X||_2`` (:func:`_psd_floor`).
    rho_controller, rho_closed_loop : float or None
        Spectral radii of ``A - Bu K`` and ``A - Bu K + Bw L``.
    gare_residual : float or None
        The GARE's relative residual at ``X``.
    """

    gamma: float
    passes: bool
    failed: str | None
    reason: str
    information: str = "state"
    K: np.ndarray | None = None
    L: np.ndarray | None = None
    X: np.ndarray | None = None
    E1_min: float | None = None
    E2_min: float | None = None
    OK_min: float | None = None
    OL_min: float | None = None
    E1_margin: float | None = None
    E2_margin: float | None = None
    OK_margin: float | None = None
    OL_margin: float | None = None
    psd_margin: float | None = None
    psd_floor: float | None = None
    rho_controller: float | None = None
    rho_closed_loop: float | None = None
    gare_residual: float | None = None

    #: the sign convention of ``K`` and ``L`` (the conventions page)
    convention = HINF_CONVENTION

    @property
    def K_game(self) -> np.ndarray | None:
        """The controller in the game's convention, ``u1 = K_game x``: ``-K``."""
        return None if self.K is None else -self.K

    def __repr__(self) -> str:
        return f"LevelTest(gamma={self.gamma:.10g}, {self.information}, {self.reason}; {self.convention})"

    @property
    def margin(self) -> float | None:
        """The relative margin the level searches interpolate: ``E2``'s (state feedback) or ``O^L``'s
        (full information), when it decides the test (None otherwise)."""
        m = self.E2_margin if self.information == "state" else self.OL_margin
        if m is None:
            return None
        return m if self.passes or (self.failed in ("a1", "a2") and m <= 0) else None


def _relative_min_eig(M: np.ndarray, scale: float) -> tuple[float, float]:
    lam = min_eig(symmetrize(M))
    return lam, lam / max(scale, np.finfo(float).tiny)


def _norm(M: np.ndarray) -> float:
    return float(np.linalg.norm(M, 2)) if M.size else 0.0


def _curvatures(game: LQGame, X: np.ndarray, r1: float, r2: float) -> dict:
    """``E1``, ``E2`` at ``X`` and the pieces of ``O^K``, ``O^L`` (``r1``, ``r2``: sizes of the terms)."""
    B1X, B2X = game.B1.T @ X, game.B2.T @ X
    BXB1, BXB2, T = B1X @ game.B1, B2X @ game.B2, B2X @ game.B1
    E1, E2 = game.R1 + BXB1, game.R2 - BXB2
    out = dict(zip(("E1_min", "E1_margin"), _relative_min_eig(E1, r1 + _norm(BXB1))))
    out.update(zip(("E2_min", "E2_margin"), _relative_min_eig(E2, r2 + _norm(BXB2))))
    return {"values": out, "E1": E1, "E2": E2, "T": T, "s1": r1 + _norm(BXB1), "s2": r2 + _norm(BXB2)}


def _a2_margins(game: LQGame, X: np.ndarray, r1: float, r2: float) -> dict:
    """(a2) at ``X``: ``E1``, ``E2`` and ``O^K``, smallest eigenvalues and relative margins (module notes)."""
    c = _curvatures(game, X, r1, r2)
    out = c["values"]
    out["OK_min"] = out["OK_margin"] = None
    if out["E2_margin"] > MARGIN_RTOL:
        S = c["T"].T @ np.linalg.solve(symmetrize(c["E2"]), c["T"])
        out.update(zip(("OK_min", "OK_margin"), _relative_min_eig(c["E1"] + S, c["s1"] + _norm(S))))
    return out


def _a1_margins(game: LQGame, X: np.ndarray, r1: float, r2: float) -> dict:
    """(a1) at ``X``: ``E1``, ``E2`` and ``O^L = E2 + T E1^{-1} T'``, smallest eigenvalues and margins."""
    c = _curvatures(game, X, r1, r2)
    out = c["values"]
    out["OL_min"] = out["OL_margin"] = None
    if out["E1_margin"] > MARGIN_RTOL:
        S = c["T"] @ np.linalg.solve(symmetrize(c["E1"]), c["T"].T)
        out.update(zip(("OL_min", "OL_margin"), _relative_min_eig(c["E2"] + S, c["s2"] + _norm(S))))
    return out


def _e2_name(plant: Plant) -> str:
    return "gamma^2 I - D11'D11 - Bw'XBw" if plant.D11.any() else "gamma^2 I - Bw'XBw"


def _a2_failure(m: dict, e2: str) -> str | None:
    ok_side = m["E1_margin"] > MARGIN_RTOL or (m["OK_margin"] is not None and m["OK_margin"] > MARGIN_RTOL)
    if not m["E2_margin"] > MARGIN_RTOL:
        return (
            f"(a2) fails: {e2} is not positive definite (smallest eigenvalue {m['E2_min']:.6g}, "
            f"relative {m['E2_margin']:.3g})"
        )
    if not ok_side:
        return (
            f"(a2) fails: O^K is not positive definite (smallest eigenvalue {m['OK_min']:.6g}; "
            f"R1 + B1'XB1 has {m['E1_min']:.6g})"
        )
    return None


def _a1_failure(m: dict) -> str | None:
    if not m["E1_margin"] > MARGIN_RTOL:
        return (
            f"(a1) fails: D12'D12 + Bu'XBu is not positive definite (smallest eigenvalue {m['E1_min']:.6g})"
        )
    if not m["OL_margin"] > MARGIN_RTOL:
        return (
            f"(a1) fails: O^L = -nabla is not positive definite (smallest eigenvalue {m['OL_min']:.6g}, "
            f"relative {m['OL_margin']:.3g}): the disturbance gains from w once the control has seen it"
        )
    return None


def _first_failure(m: dict, tol: float, information: str, e2: str) -> tuple[str | None, str]:
    """The first condition that fails on the measured quantities ``m``, and why (``e2`` names ``E2``)."""
    curvature = _a2_failure(m, e2) if information == "state" else _a1_failure(m)
    if curvature is not None:
        return ("a2" if information == "state" else "a1"), curvature
    if not m["psd_margin"] >= -(tol + m["psd_floor"]):
        floor = f" + {m['psd_floor']:.2g} (rounding)" if m["psd_floor"] > 0.01 * tol else ""
        return "psd", f"X is indefinite: lambda_min(X)/||X|| = {m['psd_margin']:.3g} < -{tol:g}{floor}"
    if not m["rho_closed_loop"] < 1.0:
        return "closed-loop", f"A - Bu K + Bw L is not Schur (spectral radius {m['rho_closed_loop']:.9g})"
    if information == "state" and not m["rho_controller"] < 1.0:
        return "controller", (
            f"the controller alone does not stabilize the plant: A - Bu K has spectral radius "
            f"{m['rho_controller']:.9g}"
        )
    if information == "state":
        side, loop = (
            f"{e2} > 0 (relative margin {m['E2_margin']:.3g})",
            f"rho(A - Bu K) = {m['rho_controller']:.6g}",
        )
    else:
        side, loop = (
            f"O^L > 0 (relative margin {m['OL_margin']:.3g})",
            (f"rho(A - Bu K + Bw L) = {m['rho_closed_loop']:.6g}"),
        )
    return None, f"passes: {side}, X >= 0 (lambda_min(X)/||X|| = {m['psd_margin']:.3g}), {loop}"


def _level_game(plant: Plant, gamma: float, information: str) -> tuple[LQGame | None, dict, float, float]:
    """The test's game and the sizes of its ``R1``, ``R2`` terms (no game if ``R2`` is not positive definite).

    Returns ``(game, failure fields, r1, r2)``: the failure fields (``failed``, ``reason`` and
    ``E2``'s or ``O^L``'s margin, negative) are empty when there is a game.
    """
    D = plant.D11
    if information == "full" and D.any():
        Q, _ = np.linalg.qr(plant.D12, mode="complete")
        D = Q[:, plant.m_u :] @ (Q[:, plant.m_u :].T @ D)  # Pi D11
    R2 = gamma**2 * np.eye(plant.m_w) - D.T @ D
    r2 = gamma**2 + _norm(D) ** 2
    lam, margin = _relative_min_eig(R2, r2)
    if not margin > MARGIN_RTOL:
        key, m, what = ("a2", "E2", "D11") if information == "state" else ("a1", "OL", "Pi D11")
        reason = (
            f"({key}) fails: gamma^2 I - ({what})'({what}) is not positive definite (smallest eigenvalue "
            f"{lam:.6g}, relative {margin:.3g}): gamma <= ||{what}||_2 = {_norm(D):.10g}"
            + ("" if key == "a2" else ", the part of D11 that no control cancels")
        )
        return None, {"failed": key, "reason": reason, f"{m}_min": lam, f"{m}_margin": margin}, 0.0, r2
    game = plant.game(gamma) if information == "state" else plant.full_information_game(gamma)
    return game, {}, _norm(game.R1), r2


def _psd_floor(game: LQGame, X: np.ndarray, A_cl: np.ndarray, rho: float) -> float:
    """The rounding of ``X`` relative to ``||X||``: ``n eps T / (1 - rho)`` over ``||X||_2``.

    ``T = ||Q|| + ||Q_folded|| + (1 + ||A_cl||^2) ||X||`` sizes the terms the GARE sums and ``1 / (1 - rho)``
    estimates the conditioning of its derivative (the closed loop's Stein operator). It matters only
    where the solution is at the rounding of its own terms: on ``lah``'s transposed plant the filter's
    ``Y`` is zero in exact arithmetic (``D21`` square: the disturbance is read off ``y``), and the computed
    one, of order ``1e-26`` beside terms of ``1e-10``, has eigenvalues of both signs.
    """
    size = float(np.linalg.norm(X, 2))
    if size == 0.0:
        return 0.0
    terms = _norm(game.Q) + _norm(game.folded().Q) + (1.0 + _norm(A_cl) ** 2) * size
    return X.shape[0] * EPS * terms / max(1.0 - rho, EPS) / size


def _check_tol(tol) -> float:
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.floating)) or not 0 < tol < 1:
        raise InvalidOptionError(f"tol: expected a number in (0, 1); found {tol!r}")
    return float(tol)


def hinf_gains(plant: Plant, gamma: float, information: str, K_game, L_game) -> tuple[np.ndarray, np.ndarray]:
    """``(K, L)`` with ``u = -K x``, ``w = L x`` at the saddle point from the game's gains (module notes of
    :mod:`lqgame.hinf.plant`)."""
    if not plant.D11.any():
        return -K_game, L_game
    if information == "state":
        return -K_game, L_game + plant.disturbance_shift(gamma) @ K_game
    P = np.linalg.solve(plant.D12.T @ plant.D12, plant.D12.T @ plant.D11)
    return -(K_game - P @ L_game), L_game


def level_test(plant: Plant, gamma: float, *, tol: float = PSD_RTOL, information: str = "state") -> LevelTest:
    """The test of the level ``gamma`` (module docstring): one GARE solve and a few eigenvalues.

    Parameters
    ----------
    plant : Plant
    gamma : float
        The level, ``> 0``.
    tol : float
        ``X`` counts as positive semidefinite when ``lambda_min(X) >= -tol ||X||_2``.
    information : {"state", "full"}
        State feedback (condition (a2)) or full information (condition (a1)).

    Returns
    -------
    LevelTest
        Never raises for a valid plant and level: a failed test says which condition failed.

    Raises
    ------
    InvalidOptionError
        ``gamma`` is not a positive finite number, ``tol`` not in ``(0, 1)``, or ``information`` unknown.

    Examples
    --------
    >>> from lqgame import systems
    >>> toy = systems.load("toy")
    >>> level_test(toy, 2.0).passes, level_test(toy, 1.0).failed
    (True, 'gare')
    """
    gamma, tol = check_level(gamma), _check_tol(tol)
    if information not in ("state", "full"):
        raise InvalidOptionError(f"information: expected 'state' or 'full'; found {information!r}")
    game, failure, r1, r2 = _level_game(plant, gamma, information)
    if game is None:
        return LevelTest(gamma=gamma, passes=False, information=information, **failure)
    try:
        sol = solve_gare(game)
    except AssumptionError as exc:
        return LevelTest(gamma=gamma, passes=False, failed="gare", reason=str(exc), information=information)
    X = sol.X
    K, L = hinf_gains(plant, gamma, information, sol.K, sol.L)
    m = (_a2_margins if information == "state" else _a1_margins)(game, X, r1, r2)
    size = float(np.linalg.norm(X, 2))
    m["psd_margin"] = min_eig(X) / size if size > 0 else 0.0
    A_K = plant.A - plant.Bu @ K
    m["rho_controller"] = float(np.max(np.abs(np.linalg.eigvals(A_K))))
    m["rho_closed_loop"] = float(np.max(np.abs(np.linalg.eigvals(A_K + plant.Bw @ L))))
    m["psd_floor"] = _psd_floor(game, X, A_K + plant.Bw @ L, m["rho_closed_loop"])
    failed, reason = _first_failure(m, tol, information, _e2_name(plant))
    return LevelTest(
        gamma=gamma, passes=failed is None, failed=failed, reason=reason, information=information,
        K=K, L=L, X=X, gare_residual=sol.residual,
        **{k: float(v) if v is not None else None for k, v in m.items()},
    )  # fmt: skip
