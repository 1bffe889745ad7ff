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
matrix sums (``||R2||`` counts ``gamma^2`` and ``||D11||^2`` separately). (a1) is measured the same way,
``O^L`` relative to ``||R2|| + ||B2'XB2|| + ||B2'XB1 E1^{-1} B1'XB2||``.

*Verdicts.* Every condition is a :class:`lqgame.linalg.Margin` judged against the rounding of its own
computation: the curvatures against ``gamma_{n+m+2}`` times the terms they are formed from
(:class:`_Curvatures`), ``X >= 0`` against the eigenvalue's rounding beyond the tolerance ``tol`` plus
``X``'s rounding (:func:`_psd_floor`: a singular ``X >= 0``, generic where modes are unobservable, has no
sign to resolve, so the tolerance defines the condition), the closed loops' ``1 - rho`` against their
eigenvalues' first-order perturbation (:func:`spectral_margin`). A test holds when every condition
holds, fails when one certainly fails, and is otherwise "not resolved at this scale"
(:attr:`LevelTest.verdict`, with the deciding margin's rounding). Near ``gamma*``, where ``X`` grows
and its GARE is ill-conditioned, the solve ends at its rounding floor and estimates ``X``'s relative
error (:attr:`LevelTest.gare_floor`); that error widens each margin's rounding by what it can move the
margin: the curvatures' rounding by ``gare_floor`` times their terms, and the tolerance of ``X >= 0`` by
``gare_floor`` (as by ``X``'s rounding), so that near ``gamma*`` a curvature within ``X``'s error of
zero comes out unresolved rather than decided by an inaccurate ``X``.

*A level below ``||D11||``.* The games need ``R2`` positive definite (``gamma > ||D11||`` for state
feedback, ``gamma > ||Pi D11||`` for full information, :mod:`lqgame.hinf.plant`); below, no
controller of that kind reaches the level, and the test fails by (a2) or (a1) without a GARE.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..assumption import START_RTOL
from ..errors import AssumptionError, InvalidOptionError, NotStabilizingError, UnresolvedError
from ..game import LQGame
from ..linalg import EPS, FAILS, HOLDS, UNRESOLVED, Margin, min_eig, symmetrize
from ..linalg import gamma as gamma_k
from ..riccati import solve_gare
from .norm import hinf_norm
from .plant import HINF_CONVENTION, Plant, check_level

__all__ = ["LevelTest", "level_test", "hinf_gains", "PSD_RTOL", "CONDITIONS", "FULL_INFORMATION_CONDITIONS"]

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
        Every condition holds beyond the rounding of its computation (``verdict == "holds"``).
    failed : str or None
        The condition of :data:`CONDITIONS` (state feedback) or
        :data:`FULL_INFORMATION_CONDITIONS` that decides a test that does not pass (``verdict``):
        ``"gare"`` (no stabilizing GARE solution),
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
        The rounding of ``X`` relative to ``||X||_2`` (:func:`_psd_floor`), plus ``gare_floor``.
    rho_controller, rho_closed_loop : float or None
        Spectral radii of ``A - Bu K`` and ``A - Bu K + Bw L``.
    gare_residual : float or None
        The GARE's relative residual at ``X``.
    gare_floor : float or None
        Where the GARE solve ended at its rounding floor, its estimate of ``X``'s relative error
        (:attr:`lqgame.riccati.GARESolution.floor`); it widens every margin's rounding by what it moves
        that margin (module notes). None where the solve settled quadratically.
    verdict : str
        ``"holds"`` (``passes``), ``"fails"`` (a condition certainly fails: ``failed`` names the first such)
        or ``"not resolved at this scale"`` (none certainly fails, and ``failed`` has its margin within
        the rounding of its computation): :class:`lqgame.linalg.Margin`.
    rounding : float or None
        The rounding of the deciding margin (relative, as the margin in ``reason``); None when it passes.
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
    gare_floor: float | None = None
    verdict: str = FAILS
    rounding: float | None = None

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


class _Curvatures:
    """``E1``, ``E2`` and the Schur complements ``O^K``, ``O^L`` at ``X``, each as a relative
    :class:`~lqgame.linalg.Margin` (module notes).

    A curvature ``C = +-N'(R + B'XB)N`` (``N`` a block column, ``B = [B1 B2]``, ``R = blkdiag(R1, -R2)``) is
    formed from terms of size ``|| |N|' (|R| + |B'||X||B|) |N| ||`` (``|R|`` counted as
    ``blkdiag(r1 I, r2 I)``, the sizes of the terms ``R1`` and ``R2`` sum), which forming it and its
    eigenvalue solve move by ``gamma_{n+m+2}`` of themselves: that, over the margin's scale, is the
    margin's rounding. ``X``'s own error, where the GARE solve reports one (``x_error``, relative: the solve
    ended at its rounding floor, as it does near ``gamma*``), counts like a relative error of ``X``'s
    entries and adds ``x_error`` times the same terms: near ``gamma*`` that error lies along the direction
    in which ``X`` grows, and so scales with ``|X|`` as the rounding does.
    """

    def __init__(self, game: LQGame, X: np.ndarray, r1: float, r2: float, x_error: float = 0.0):
        self.game = game
        self.x_error = x_error
        B1X, B2X = game.B1.T @ X, game.B2.T @ X
        BXB1, BXB2, self.T = B1X @ game.B1, B2X @ game.B2, B2X @ game.B1
        self.E1, self.E2 = game.R1 + BXB1, game.R2 - BXB2
        self.s1, self.s2 = r1 + _norm(BXB1), r2 + _norm(BXB2)
        B = np.hstack([game.B1, game.B2])
        self.terms = np.abs(B.T) @ np.abs(X) @ np.abs(B)
        self.terms[np.diag_indices(game.m1)] += r1
        self.terms[game.m1 :, game.m1 :][np.diag_indices(game.m2)] += r2
        self.k = game.n + B.shape[1] + 2

    def margin(self, C: np.ndarray, scale: float, N: np.ndarray) -> tuple[float, Margin]:
        """``(lambda_min(C), its relative Margin)`` on ``scale``."""
        lam, rel = _relative_min_eig(C, scale)
        rounding = (gamma_k(self.k) + self.x_error) * _norm(np.abs(N.T) @ self.terms @ np.abs(N))
        return lam, Margin(rel, rounding / max(scale, np.finfo(float).tiny))

    def _column(self, top: np.ndarray, bottom: np.ndarray) -> np.ndarray:
        return np.vstack([top, bottom])

    def E(self, which: int) -> tuple[float, Margin]:
        m1, m2 = self.game.m1, self.game.m2
        if which == 1:
            return self.margin(self.E1, self.s1, self._column(np.eye(m1), np.zeros((m2, m1))))
        return self.margin(self.E2, self.s2, self._column(np.zeros((m1, m2)), np.eye(m2)))

    def schur(self, which: str) -> tuple[float, Margin]:
        """``O^K = E1 + T'E2^{-1}T`` (``"K"``) or ``O^L = E2 + T E1^{-1}T'`` (``"L"``)."""
        if which == "K":
            Z = np.linalg.solve(symmetrize(self.E2), self.T)
            base, S, scale, N = self.E1, self.T.T @ Z, self.s1, self._column(np.eye(self.game.m1), Z)
        else:
            Z = np.linalg.solve(symmetrize(self.E1), self.T.T)
            base, S, scale, N = self.E2, self.T @ Z, self.s2, self._column(Z, np.eye(self.game.m2))
        return self.margin(base + S, scale + _norm(S), N)


def _curvature_fields(c: _Curvatures, information: str) -> tuple[dict, dict]:
    """The curvature fields of :class:`LevelTest` and their margins (``E1``, ``E2``, ``OK`` / ``OL``)."""
    out, margins = {}, {}
    for name, which in (("E1", 1), ("E2", 2)):
        out[f"{name}_min"], margins[name] = c.E(which)
        out[f"{name}_margin"] = margins[name].value
    key, first = ("OK", "E2") if information == "state" else ("OL", "E1")
    out[f"{key}_min"] = out[f"{key}_margin"] = None
    if margins[first].verdict == HOLDS:
        out[f"{key}_min"], margins[key] = c.schur(key[1])
        out[f"{key}_margin"] = margins[key].value
    return out, margins


def _e2_name(plant: Plant) -> str:
    return "gamma^2 I - D11'D11 - Bw'XBw" if plant.D11.any() else "gamma^2 I - Bw'XBw"


def _words(verdict: str) -> str:
    return "fails" if verdict == FAILS else "is not resolved at this scale"


def _not_positive(
    cond: str, margin: Margin, what: str, lam: float, tail: str = ""
) -> tuple[str, Margin, str]:
    """The verdict of a curvature ``what`` that does not hold, with its words."""
    return (
        margin.verdict,
        margin,
        (
            f"({cond}) {_words(margin.verdict)}: {what} is not positive definite (smallest eigenvalue "
            f"{lam:.6g}, "
            f"relative {margin.value:.3g}, its rounding {margin.rounding:.2g}){tail}"
        ),
    )


def _a2_verdict(m: dict, g: dict, e2: str) -> tuple[str, Margin, str]:
    """(a2): ``E2 > 0`` and (``E1 > 0`` or ``O^K > 0``); ``(verdict, deciding margin, words if not held)``."""
    if g["E2"].verdict != HOLDS:
        return _not_positive("a2", g["E2"], e2, m["E2_min"])
    side = g["E1"] if g["E1"].verdict == HOLDS or "OK" not in g else g["OK"]
    if g["E1"].verdict == HOLDS or side.verdict == HOLDS:
        return HOLDS, g["E2"], ""
    lam = m["OK_min"] if side is g.get("OK") else m["E1_min"]
    return _not_positive("a2", side, "O^K", lam, f"; R1 + B1'XB1 has {m['E1_min']:.6g}")


def _a1_verdict(m: dict, g: dict) -> tuple[str, Margin, str]:
    """(a1): ``E1 > 0`` and ``O^L > 0``."""
    if g["E1"].verdict != HOLDS:
        return _not_positive("a1", g["E1"], "D12'D12 + Bu'XBu", m["E1_min"])
    if g["OL"].verdict != HOLDS:
        tail = ": the disturbance gains from w once the control has seen it"
        return _not_positive("a1", g["OL"], "O^L = -nabla", m["OL_min"], tail)
    return HOLDS, g["OL"], ""


def _psd_verdict(m: dict, tol: float) -> tuple[str, Margin, str]:
    """``lambda_min(X) >= -(tol + psd_floor) ||X||`` against its eigenvalue's rounding (module notes)."""
    psd = Margin(m["psd_margin"] + tol + m["psd_floor"], gamma_k(m["n"]))
    if psd.verdict == HOLDS:
        return HOLDS, psd, ""
    floor = f" + {m['psd_floor']:.2g} (rounding of X)" if m["psd_floor"] > 0.01 * tol else ""
    return (
        psd.verdict,
        psd,
        (
            f"X is indefinite: lambda_min(X)/||X|| = {m['psd_margin']:.3g} < -{tol:g}{floor}"
            if psd.verdict == FAILS
            else f"whether X >= 0 is not resolved at this scale: lambda_min(X)/||X|| = {m['psd_margin']:.3g} "
            f"is within {psd.rounding:.2g} of -{tol:g}{floor}"
        ),
    )


def _schur_verdict(rho: float, margin: Margin, name: str, what: str) -> tuple[str, Margin, str]:
    """A closed loop of spectral radius ``rho`` is Schur, by ``margin`` (:func:`spectral_margin`)."""
    if margin.verdict == HOLDS:
        return HOLDS, margin, ""
    if margin.verdict == FAILS:
        return FAILS, margin, f"{what} (spectral radius {rho:.9g})"
    return (
        UNRESOLVED,
        margin,
        (
            f"whether {name} is Schur is not resolved at this scale: spectral radius {rho:.9g}, margin "
            f"{margin.value:.3g} within its rounding {margin.rounding:.2g}"
        ),
    )


def _decide(
    m: dict, g: dict, tol: float, information: str, e2: str
) -> tuple[str, str | None, Margin | None, str]:
    """``(verdict, the deciding condition, its margin, reason)``: the first condition that certainly fails
    decides ``"fails"``; else the first unresolved one ``"not resolved at this scale"``; else ``"holds"``."""
    checks = [
        ("a2", _a2_verdict(m, g, e2)) if information == "state" else ("a1", _a1_verdict(m, g)),
        ("psd", _psd_verdict(m, tol)),
        (
            "closed-loop",
            _schur_verdict(
                m["rho_closed_loop"], g["closed-loop"], "A - Bu K + Bw L", "A - Bu K + Bw L is not Schur"
            ),
        ),
    ]
    if information == "state":
        checks.append(("controller", _schur_verdict(m["rho_controller"], g["controller"], "A - Bu K", (
            "the controller alone does not stabilize the plant: A - Bu K has"
        ))))  # fmt: skip
    for verdict in (FAILS, UNRESOLVED):
        for name, (v, margin, reason) in checks:
            if v == verdict:
                return verdict, name, margin, reason
    return HOLDS, None, None, _passes(m, information, e2)


def _passes(m: dict, information: str, e2: str) -> str:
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
    return f"passes: {side}, X >= 0 (lambda_min(X)/||X|| = {m['psd_margin']:.3g}), {loop}"


def spectral_margin(A_cl: np.ndarray, terms: float) -> tuple[float, Margin]:
    """``(rho(A_cl), Margin)``: whether ``A_cl`` is Schur, against the rounding of its spectrum.

    ``A_cl`` is formed from terms of size ``terms``, so it and its eigenvalue solve carry an error ``E`` of
    norm at most ``delta = gamma_n terms``. To first order ``E`` moves a simple eigenvalue ``lambda_i`` by at
    most ``kappa_i delta``, ``kappa_i = ||y_i|| ||x_i|| / |y_i' x_i|`` (left and right eigenvectors): where
    every disc ``|lambda_i| + kappa_i delta`` lies inside the circle the margin is ``1 - rho`` with rounding
    ``max_i (|lambda_i| + kappa_i delta) - rho``, and where every unstable ``lambda_i`` keeps
    ``|lambda_i| - kappa_i delta > 1`` it certainly fails. Otherwise (near-defective eigenvalues, whose
    first-order bound means nothing) the margin is the stability radius ``r = 1 / ||(zI - A_cl)^{-1}||_inf``,
    the norm of the smallest complex ``E`` that puts an eigenvalue on the circle (a certified lower bound,
    :func:`lqgame.hinf.norm.hinf_norm`), against ``delta``.
    """
    if not A_cl.size:
        return 0.0, Margin(1.0, 0.0)
    w, vl, vr = sla.eig(A_cl, left=True, right=True)
    with np.errstate(all="ignore"):
        kappa = (
            np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0) / np.abs(np.sum(vl.conj() * vr, axis=0))
        )
    kappa = np.nan_to_num(kappa, nan=np.inf)
    delta = gamma_k(A_cl.shape[0]) * terms
    modulus = np.abs(w)
    rho = float(np.max(modulus))
    reach = float(np.max(modulus + kappa * delta))
    if reach < 1.0:
        return rho, Margin(1.0 - rho, reach - rho)
    if rho >= 1.0:
        low = float(np.max(modulus - kappa * delta))
        return rho, Margin(1.0 - rho, rho - low if low > 1.0 else abs(1.0 - rho))
    n = A_cl.shape[0]
    try:
        radius = 1.0 / hinf_norm(A_cl, np.eye(n), np.eye(n)).upper
    except (AssumptionError, NotStabilizingError, np.linalg.LinAlgError):
        radius = 0.0
    return rho, Margin(radius, delta)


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
    R2_margin = Margin(margin, gamma_k(plant.m_w + 2))
    if R2_margin.verdict != HOLDS:
        key, m, what = ("a2", "E2", "D11") if information == "state" else ("a1", "OL", "Pi D11")
        reason = (
            f"({key}) {_words(R2_margin.verdict)}: gamma^2 I - ({what})'({what}) is not positive definite "
            f"(smallest eigenvalue {lam:.6g}, relative {margin:.3g}, its rounding {R2_margin.rounding:.2g}): "
            f"gamma <= ||{what}||_2 = {_norm(D):.10g}"
            + ("" if key == "a2" else ", the part of D11 that no control cancels")
        )
        fields = {"failed": key, "reason": reason, f"{m}_min": lam, f"{m}_margin": margin}
        return None, {**fields, "verdict": R2_margin.verdict, "rounding": R2_margin.rounding}, 0.0, r2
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
        verdict = UNRESOLVED if isinstance(exc, UnresolvedError) else FAILS
        return LevelTest(
            gamma=gamma,
            passes=False,
            failed="gare",
            reason=str(exc),
            information=information,
            verdict=verdict,
        )
    X = sol.X
    K, L = hinf_gains(plant, gamma, information, sol.K, sol.L)
    m, g = _measure(plant, game, X, K, L, (r1, r2), information, sol.floor or 0.0)
    verdict, failed, margin, reason = _decide(m, g, tol, information, _e2_name(plant))
    return LevelTest(
        gamma=gamma, passes=verdict == HOLDS, failed=failed, reason=reason, information=information,
        K=K, L=L, X=X, gare_residual=sol.residual, gare_floor=sol.floor, verdict=verdict,
        rounding=None if margin is None else float(margin.rounding),
        **{k: float(v) if v is not None else None for k, v in m.items() if k != "n"},
    )  # fmt: skip


def _measure(plant: Plant, game: LQGame, X, K, L, r: tuple[float, float], information: str, x_error: float):
    """The quantities of the test at ``X`` (fields of :class:`LevelTest`) and the margins that decide it;
    ``x_error`` is the GARE solve's estimate of ``X``'s relative error (0 where it settled)."""
    size = float(np.linalg.norm(X, 2))
    A_K = plant.A - plant.Bu @ K
    terms_K = _norm(np.abs(plant.A) + np.abs(plant.Bu) @ np.abs(K))
    rho_K, controller = spectral_margin(A_K, terms_K)
    rho_cl, closed = spectral_margin(A_K + plant.Bw @ L, terms_K + _norm(np.abs(plant.Bw) @ np.abs(L)))
    m = {
        "psd_margin": min_eig(X) / size if size > 0 else 0.0,
        "rho_controller": rho_K,
        "rho_closed_loop": rho_cl,
    }
    m["psd_floor"] = _psd_floor(game, X, A_K + plant.Bw @ L, rho_cl) + x_error
    m["n"] = X.shape[0]
    curv, g = _curvature_fields(_Curvatures(game, X, *r, x_error), information)
    m.update(curv)
    g["closed-loop"], g["controller"] = closed, controller
    return m, g
