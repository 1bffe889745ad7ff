"""Seeded random games that satisfy a requested side of Assumption 1, by construction.

:func:`random_game` does not draw games at random and filter them: it designs the
saddle point first and reads the game off it. Every game it returns solves its GARE
with the designed stabilizing solution ``X*`` (ERRATA 4), so the kind of point
(ERRATA 5), the closed-loop spectral radius and the sign of ``Q`` are what was asked.

The construction rests on one identity of the GARE. For ``B = [B1 B2]``,
``R = blkdiag(R1, -R2)`` and ``D = B R^{-1} B' = B1 R1^{-1} B1' - B2 R2^{-1} B2'``, pick a
symmetric ``X`` and a Schur matrix ``A_cl``, and set

    A = (I + D X) A_cl,        Q = X - A_cl' (X + X D X) A_cl.

Then ``[K; L] = (R + B'XB)^{-1} B'XA = R^{-1} B' X A_cl``, so ``A - B1 K - B2 L = A_cl`` is
Schur, and ``X = A_cl' X A_cl + Q + K'R1K - L'R2L``: ``X`` is the stabilizing solution
of the GARE (unique when it exists). Which of (a1), (a2) holds depends on ``X``, ``B``
and ``R`` only, through ``E1 = R1 + B1'XB1``, ``E2 = R2 - B2'XB2``, ``T = B1'XB2`` and the
curvatures ``O* = E2 + T'E1^{-1}T``, ``O^K* = E1 + T E2^{-1}T'``. With ``R1`` chosen so that
``E1 > 0``, write ``S = T'E1^{-1}T >= 0`` and ``C = B2'XB2 - S = C+ - C-`` (its positive and
negative spectral parts), and set player 2's weight to ``R2 = C+ + theta P2`` (``P2`` a random
positive definite matrix). Then ``O* = C- + theta P2`` and ``R2`` are positive definite for every
``theta > 0`` -- (a1) holds -- and ``E2 = O* - S`` is positive definite, making the point a Nash
equilibrium, exactly when ``theta > mu``, the largest generalized eigenvalue of
``(S - C-, P2)``; ``0 < theta < mu`` gives an (a1)-only point (the lower value), and ``theta``
plays the role of the maximizer's weight. An (a2)-only game is the mirror image (roles
swapped, ``Q -> -Q``, ``X -> -X``, ERRATA 13) of an (a1)-only
one. No Riccati equation is solved in the construction; one GARE solve
(:func:`lqgame.assumption_report`) checks the result.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from . import validation
from .assumption import assumption_report, curvature_conditions
from .errors import InvalidOptionError, LQGameError
from .game import LQGame
from .linalg import relative_error, symmetrize
from .linalg import spectral_radius as _spectral_radius
from .riccati import gare_residual

__all__ = ["random_game", "GenerationError", "ASSUMPTIONS", "EXPECTED_POINT"]

#: the requests :func:`random_game` understands
ASSUMPTIONS = ("nash", "a1", "a2", "a1-only", "a2-only")
#: the ``AssumptionReport.point`` each specific request must produce
EXPECTED_POINT = {"nash": "nash", "a1-only": "lower-value", "a2-only": "upper-value"}

#: a "near-boundary" game has its closed-loop spectral radius in this range ...
NEAR_BOUNDARY_RHO = (0.95, 0.99)
#: ... and the relative margin of the requested condition roughly in this range
NEAR_BOUNDARY_MARGIN = (0.005, 0.05)
#: an indefinite Q has lambda_min(Q) below -Q_MARGIN ||Q||_2
Q_MARGIN = 1e-3
#: the checks of the result: design X vs. the GARE solution, spectral radius, margins
X_RTOL = 1e-7
RHO_ATOL = 1e-8
MIN_MARGIN = 1e-6


class GenerationError(LQGameError, RuntimeError):
    """:func:`random_game` could not construct the requested game within its attempts."""

    kind = "generation"


# ------------------------------------------------------------------ helpers
def _spd(rng: np.random.Generator, m: int, lo: float = 0.5, hi: float = 2.0) -> np.ndarray:
    """Random symmetric positive definite matrix with eigenvalues log-uniform in [lo, hi]."""
    Z = _orthogonal(rng, m)
    w = np.exp(rng.uniform(np.log(lo), np.log(hi), m))
    return symmetrize((Z * w) @ Z.T)


def _orthogonal(rng: np.random.Generator, m: int) -> np.ndarray:
    """Haar-random orthogonal matrix (QR of a Gaussian matrix with the sign fix)."""
    G = rng.standard_normal((m, m))
    Zq, Rq = np.linalg.qr(G)
    return Zq * np.sign(np.where(np.diag(Rq) == 0, 1.0, np.diag(Rq)))


def _gen_max_eig(M: np.ndarray, P: np.ndarray) -> float:
    """Largest ``mu`` with ``M - mu P`` singular (``P`` positive definite): ``max v'Mv / v'Pv``."""
    return float(sla.eigh(symmetrize(M), P, eigvals_only=True)[-1])


def _schur_factor(rng: np.random.Generator, n: int, rho: float) -> tuple[np.ndarray, np.ndarray]:
    """A real quasi-triangular ``T`` with spectral radius exactly ``rho``: (diagonal part, upper part).

    Eigenvalues: a random mix of real ones and complex pairs with moduli in
    ``[0, rho]``, the largest exactly ``rho``; a 2x2 block ``[[a, b], [-c, a]]``
    (``b, c > 0``) has eigenvalues ``a +- i sqrt(bc)``. The strictly upper part,
    returned separately, does not change the spectrum.
    """
    D = np.zeros((n, n))
    i = 0
    mods = []
    while i < n:
        mod = rho * rng.uniform(0.0, 1.0) ** 0.5
        if i + 1 < n and rng.uniform() < 0.4:
            ang = rng.uniform(0.1, np.pi - 0.1)
            a, w = mod * np.cos(ang), mod * np.sin(ang)
            skew = np.exp(rng.uniform(-0.7, 0.7))
            D[i : i + 2, i : i + 2] = [[a, w * skew], [-w / skew, a]]
            mods.append((mod, i, 2))
            i += 2
        else:
            D[i, i] = mod * rng.choice([-1.0, 1.0])
            mods.append((mod, i, 1))
            i += 1
    # rescale the block of largest modulus so that the radius is exactly rho
    mod, j, size = max(mods)
    if mod > 0:
        D[j : j + size, j : j + size] *= rho / mod
    else:
        D[0, 0] = rho
    U = np.triu(rng.standard_normal((n, n)), 1)
    for _, j, size in mods:  # the upper entry of a 2x2 block belongs to the block (it sets its eigenvalues)
        if size == 2:
            U[j, j + 1] = 0.0
    return D, U / np.sqrt(max(n, 1))


def _check_options(
    seed,
    n,
    m1,
    m2,
    assumption,
    psd_q,
    spectral_radius,
    near_boundary,
    indefinite_x,
    sigma,
    check,
    max_attempts,
) -> None:
    validation.seed("seed", seed, generator=True)
    for name, val in (("n", n), ("m1", m1), ("m2", m2), ("max_attempts", max_attempts)):
        validation.positive_integer(name, val)
    validation.choice("assumption", assumption, ASSUMPTIONS)
    validation.optional_boolean("psd_q", psd_q)
    validation.optional_boolean("indefinite_x", indefinite_x)
    validation.boolean("near_boundary", near_boundary)
    if spectral_radius is not None:
        validation.open_interval(
            "spectral_radius", spectral_radius, 0.0, 1.0, why=" (the closed loop must be Schur)"
        )
        if near_boundary and not spectral_radius >= NEAR_BOUNDARY_RHO[0]:
            raise InvalidOptionError(
                f"spectral_radius: near_boundary=True asks for a radius >= {NEAR_BOUNDARY_RHO[0]}; "
                f"found {spectral_radius!r}"
            )
    validation.choice("sigma", sigma, ("identity", "random"))
    validation.choice("check", check, ("report", "certificate"))
    _check_combinations(n, assumption, psd_q, indefinite_x)


def _check_combinations(n, assumption, psd_q, indefinite_x) -> None:
    """Requests this construction cannot meet."""
    if psd_q is True and indefinite_x is True:
        raise InvalidOptionError(
            "psd_q=True with indefinite_x=True is not supported: this generator builds Q >= 0 only around a "
            "positive definite X* (use psd_q=False or indefinite_x=None)"
        )
    if psd_q is True and assumption == "a2-only":
        raise InvalidOptionError(
            "psd_q=True with assumption='a2-only' is not supported: with Q >= 0 an (a2)-only point "
            "needs A - B1 K* unstable (otherwise X* >= X(K*, 0) >= 0 and (a1) holds too, ERRATA 5), "
            "which this construction does not produce; use psd_q=None or False"
        )
    if indefinite_x is True and n < 2:
        raise InvalidOptionError("indefinite_x=True needs n >= 2 (a 1x1 X* is definite)")


# ------------------------------------------------------------- the design
class _Attempt(Exception):
    """One attempt of the construction failed; the next one draws afresh.

    ``r1_factor`` tells the next attempt how to rescale the minimizer's weight
    (halved or doubled, kept within [1/16, 16]): a cheaper minimizer makes
    ``X + XDX`` larger and an indefinite ``Q`` easier, a dearer one makes ``Q >= 0``
    with a large spectral radius easier.
    """

    def __init__(self, message: str, r1_factor: float = 1.0):
        super().__init__(message)
        self.r1_factor = r1_factor


def _design_a1(rng, n, m1, m2, one_sided, psd_q, rho, near_boundary, indefinite_x, q_sign, r1_scale):
    """Design an (a1) game (Nash or (a1)-only) around a drawn ``X``.

    ``q_sign`` is -1 when the result will be mirrored (then the Q-request applies to ``-Q``).
    Returns the matrices ``A, B1, B2, Q, R1, R2`` and the designed ``X``.
    """
    # X: definite or indefinite, eigenvalues log-uniform in [0.3, 3]
    lam = np.exp(rng.uniform(np.log(0.3), np.log(3.0), n))
    if indefinite_x:
        k = int(rng.integers(1, n))  # 1 .. n-1 negative eigenvalues
        lam[rng.permutation(n)[:k]] *= -1.0
    Zx = _orthogonal(rng, n)
    X = symmetrize((Zx * lam) @ Zx.T)

    scale_b = 1.0 / np.sqrt(max(n, m1, m2))
    B1 = rng.standard_normal((n, m1)) * scale_b
    B2 = rng.standard_normal((n, m2)) * scale_b

    # R1: a random SPD matrix, lifted when X is indefinite so that E1 = R1 + B1'XB1 > 0
    P1 = _spd(rng, m1)
    B1XB1 = symmetrize(B1.T @ X @ B1)
    nu1 = _gen_max_eig(-B1XB1, P1)
    theta1 = max(
        r1_scale * np.exp(rng.uniform(np.log(0.5), np.log(2.0))), (1.0 + rng.uniform(0.2, 2.0)) * nu1
    )
    R1 = theta1 * P1
    E1 = symmetrize(R1 + B1XB1)
    T = B1.T @ X @ B2
    S = symmetrize(T.T @ np.linalg.solve(E1, T))  # T'E1^{-1}T >= 0
    B2XB2 = symmetrize(B2.T @ X @ B2)
    C = B2XB2 - S

    # Split C = C+ - C- (spectral parts) and set O* = C- + theta P2, so that R2 = O* + C = C+ + theta P2
    # and O* are positive definite for every theta > 0 (that is (a1)), and E2 = R2 - B2'XB2 = O* - S.
    # E2 > 0 (a Nash point) exactly when theta > mu = lambda_max(S - C-, P2); 0 < theta < mu is (a1)-only.
    wc, Vc = np.linalg.eigh(C)
    C_plus = symmetrize((Vc * np.maximum(wc, 0.0)) @ Vc.T)
    C_minus = C_plus - C
    P2 = _spd(rng, m2)
    mu = _gen_max_eig(S - C_minus, P2)
    scale = np.linalg.norm(S, 2) + np.linalg.norm(B2XB2, 2) + 1e-300
    if one_sided:
        if not mu > 1e-6 * scale:
            raise _Attempt(
                "no room for an (a1)-only point (T'E1^{-1}T does not exceed the negative part of C)"
            )
        u = rng.uniform(0.15, 0.85)
        if near_boundary and not np.any(wc < -1e-12 * scale):
            # small O* = theta P2: close to losing (a1) (with C- != 0, R2 = C+ + theta P2 would be nearly
            # singular)
            u = rng.uniform(*NEAR_BOUNDARY_MARGIN)
        theta = u * mu
    elif near_boundary and mu > 0:
        # E2 = theta P2 - (S - C-) nearly singular: close to losing (a2), hence the Nash property
        theta = mu + rng.uniform(*NEAR_BOUNDARY_MARGIN) * scale
    else:
        theta = max(mu, 0.0) + np.exp(rng.uniform(np.log(0.2), np.log(3.0))) * max(scale, 1.0) * 0.5
    O_star = symmetrize(C_minus + theta * P2)
    R2 = symmetrize(O_star + C)
    if not np.linalg.eigvalsh(R2)[0] > 1e-8 * np.linalg.norm(R2, 2):
        raise _Attempt("R2 is not positive definite")

    Dm = B1 @ np.linalg.solve(R1, B1.T) - B2 @ np.linalg.solve(R2, B2.T)
    M = symmetrize(X + X @ Dm @ X)
    A_cl = _design_closed_loop(rng, n, X, lam, Zx, M, rho, psd_q, q_sign)
    A = A_cl + Dm @ (X @ A_cl)
    Q = symmetrize(X - A_cl.T @ M @ A_cl)
    return A, B1, B2, Q, R1, R2, X


def _design_closed_loop(rng, n, X, lam, Zx, M, rho, psd_q, q_sign):
    """A Schur ``A_cl`` with spectral radius ``rho`` and ``Q = X - A_cl'MA_cl`` of the requested sign."""
    if psd_q:
        # X > 0; whiten: A~ = X^{1/2} A_cl X^{-1/2}, N = X^{-1/2} M X^{-1/2}, Q~ = I - A~'N A~.
        # A~ = N^{-1/2} c W with ||W||_2 = 1 gives Q~ = I - c^2 W'W >= (1 - c^2) I.
        root = np.sqrt(lam)
        Xh = (Zx * root) @ Zx.T
        Xih = (Zx / root) @ Zx.T
        N = symmetrize(Xih @ M @ Xih)
        wN, PN = np.linalg.eigh(N)
        if not wN[0] > 0:
            raise _Attempt("X^{-1/2} M X^{-1/2} is not positive definite")
        Nih = (PN / np.sqrt(wN)) @ PN.T
        c_max = np.sqrt(1.0 - rng.uniform(0.02, 0.5))
        sv = np.exp(rng.uniform(np.log(0.2), 0.0, n))
        sv[0] = 1.0
        W = (_orthogonal(rng, n) * sv) @ _orthogonal(rng, n).T
        r0 = _spectral_radius(Nih @ W)
        if not rho / r0 <= c_max:
            # align W with N's weakest direction: then N^{-1/2} W has the eigenvalue lambda_min(N)^{-1/2}
            p = PN[:, :1]
            Rot = _orthogonal(rng, n)
            Comp = np.eye(n) - p @ p.T
            W = p @ p.T + Comp @ Rot @ Comp
            r0 = _spectral_radius(Nih @ W)
            if not rho / r0 <= c_max:
                raise _Attempt("Q >= 0 and this spectral radius are incompatible for these B, R, X", 2.0)
        At = (rho / r0) * (Nih @ W)
        return Xih @ At @ Xh
    # indefinite Q (or, mirrored, -Q with a negative eigenvalue): A_cl = Z (D + s U) Z'
    Dg, U = _schur_factor(rng, n, rho)
    Z = _orthogonal(rng, n)
    s0 = rng.uniform(0.0, 1.5)
    qscale = max(np.linalg.norm(X, 2), 1e-300)
    for s in (s0, 0.0, *(s0 + 0.5) * 2.0 ** np.arange(1, 12)):
        A_cl = Z @ (Dg + s * U) @ Z.T
        Q = symmetrize(X - A_cl.T @ M @ A_cl)
        wq = np.linalg.eigvalsh(q_sign * Q)
        if wq[0] < -Q_MARGIN * max(abs(wq[0]), abs(wq[-1]), 1e-3 * qscale):
            return A_cl
    raise _Attempt("could not make Q indefinite", 0.5 if q_sign > 0 else 2.0)


def random_game(
    seed,
    n: int,
    m1: int,
    m2: int,
    assumption: str = "nash",
    *,
    psd_q: bool | None = None,
    spectral_radius: float | None = None,
    near_boundary: bool = False,
    indefinite_x: bool | None = None,
    sigma: str = "identity",
    check: str = "report",
    max_attempts: int = 50,
) -> LQGame:
    """A seeded random zero-sum LQ game whose GARE point is of the requested kind.

    The game is constructed, not filtered (module docstring): a value matrix ``X*``, input matrices and
    weights are drawn so that the requested side of Assumption 1 (ERRATA 5) holds at ``X*``, a Schur closed
    loop ``A_cl`` with the requested spectral radius is drawn, and ``A = (I + D X*) A_cl``, ``Q = X* -
    A_cl'(X* + X* D X*)A_cl`` (``D = B1 R1^{-1} B1' - B2 R2^{-1} B2'``) make ``X*`` the stabilizing solution
    of the GARE ``X = A'XA + Q - A'XB (R + B'XB)^{-1} B'XA``. The result is then checked with
    :func:`lqgame.assumption_report`; an attempt that fails a check is redrawn.

    Parameters
    ----------
    seed : int or numpy.random.Generator
        Seed of ``numpy.random.default_rng``; the same seed and options give the
        same game bit for bit (on one machine).
    n, m1, m2 : int
        State dimension and the players' input dimensions (all >= 1).
    assumption : {"nash", "a1", "a2", "a1-only", "a2-only"}
        ``"nash"``: (a1) and (a2) hold, the GARE point is a stabilizing Nash
        equilibrium. ``"a1-only"``: only (a1) holds (the lower value
        ``max_L min_K``; ``R2 - B2'X*B2`` has a negative eigenvalue).
        ``"a2-only"``: only (a2) holds (the upper value; ``R1 + B1'X*B1`` has a
        negative eigenvalue, so ``X*`` is not positive semidefinite). ``"a1"``
        and ``"a2"``: that condition holds; Nash or one-sided with probability 1/2.
    psd_q : bool or None
        ``True``: ``Q`` positive definite; ``False``: ``Q`` has a negative
        eigenvalue (below ``-1e-3 ||Q||``); ``None``: either, with probability 1/2
        (always ``False`` for ``"a2-only"``, which does not support ``True``).
    spectral_radius : float in (0, 1), optional
        The closed-loop spectral radius ``rho(A - B1K* - B2L*)``, met to rounding.
        Default: uniform in ``[0.3, 0.9]``, or in ``[0.95, 0.99]`` when ``near_boundary``.
    near_boundary : bool
        Put the game near the edge of the requested condition: spectral radius
        in ``[0.95, 0.99]`` and, where the construction allows, a small relative
        margin (about 0.005 to 0.05) of the condition that makes the kind
        (``lambda_min(R2 - B2'X*B2)`` for Nash, ``lambda_min(O*)`` for (a1)-only,
        ``lambda_min(O^K*)`` for (a2)-only).
    indefinite_x : bool or None
        ``True``: ``X*`` has eigenvalues of both signs (needs ``n >= 2``);
        ``False``: ``X*`` is definite (positive definite for ``"a1-only"`` and when
        ``Q`` is positive definite, negative definite for ``"a2-only"``; a Nash game
        with an indefinite ``Q`` is built as the mirror image of one in a quarter of
        the draws, with ``X*`` negative definite);
        ``None``: indefinite with probability 1/3 when ``n >= 2`` and ``Q`` may be indefinite.
    sigma : {"identity", "random"}
        ``Sigma = I``, or a random positive definite ``Sigma`` (eigenvalues in [0.5, 2]).
    check : {"report", "certificate"}
        How the result is checked. ``"report"`` (default): independently, by
        :func:`lqgame.assumption_report` (one GARE solve, the dominant cost for
        large ``n``). ``"certificate"``: without a Riccati solve, at the designed
        ``X*``: GARE residual below ``1e-10``, Schur closed loop (the stabilizing
        solution is unique, so this identifies it) and the report's conditions
        evaluated at ``X*``; about three times faster at n = 200 to 400.
    max_attempts : int
        Attempts before giving up (each draws afresh from the same generator, so
        the outcome is still a function of the seed).

    Returns
    -------
    LQGame

    Raises
    ------
    InvalidOptionError
        For an invalid or unsupported option.
    GenerationError
        If no attempt produced a game that passes the checks (the message gives
        the last reason).

    Examples
    --------
    >>> from lqgame import random_game, assumption_report
    >>> g = random_game(0, n=4, m1=2, m2=1, assumption="a1-only")
    >>> assumption_report(g).point
    'lower-value'
    >>> random_game(0, 4, 2, 1, "a1-only") == g
    True
    """
    _check_options(
        seed,
        n,
        m1,
        m2,
        assumption,
        psd_q,
        spectral_radius,
        near_boundary,
        indefinite_x,
        sigma,
        check,
        max_attempts,
    )
    rng = np.random.default_rng(seed)
    reasons = []
    r1_scale = 1.0
    for _ in range(int(max_attempts)):
        try:
            return _attempt(
                rng,
                n,
                m1,
                m2,
                assumption,
                psd_q,
                spectral_radius,
                near_boundary,
                indefinite_x,
                sigma,
                check,
                r1_scale,
            )
        except (_Attempt, LQGameError, np.linalg.LinAlgError, ValueError) as exc:
            reasons.append(str(exc))
            r1_scale = float(np.clip(r1_scale * getattr(exc, "r1_factor", 1.0), 1 / 16, 16.0))
    raise GenerationError(
        f"random_game(seed={seed!r}, n={n}, m1={m1}, m2={m2}, assumption={assumption!r}) found no game "
        f"passing its checks in {max_attempts} attempts; last reason: {reasons[-1] if reasons else 'none'}"
    )


def _attempt(
    rng, n, m1, m2, assumption, psd_q, spectral_radius, near_boundary, indefinite_x, sigma, check, r1_scale
) -> LQGame:
    """One attempt of :func:`random_game`: draw the request's free choices, design, verify."""
    kind = assumption
    if kind in ("a1", "a2"):
        kind = "nash" if rng.uniform() < 0.5 else kind + "-only"
    q_psd = psd_q
    if q_psd is None:
        q_psd = False if (kind == "a2-only" or indefinite_x) else bool(rng.uniform() < 0.5)
    x_indef = indefinite_x
    if x_indef is None:
        x_indef = (not q_psd) and n >= 2 and bool(rng.uniform() < 1 / 3)
    if spectral_radius is not None:
        rho = float(spectral_radius)
    elif near_boundary:
        rho = rng.uniform(*NEAR_BOUNDARY_RHO)
    else:
        rho = rng.uniform(0.3, 0.9)
    # (a2)-only is the mirror of (a1)-only; a Nash game with Q not >= 0 is mirrored at random
    mirror = kind == "a2-only" or (kind == "nash" and not q_psd and rng.uniform() < 0.25)
    if mirror:
        A, B1m, B2m, Qm, R1m, R2m, Xm = _design_a1(
            rng, n, m2, m1, kind != "nash", q_psd, rho, near_boundary, x_indef, -1.0, r1_scale
        )
        A, B1, B2, Q, R1, R2, X = A, B2m, B1m, -Qm, R2m, R1m, -Xm
    else:
        A, B1, B2, Q, R1, R2, X = _design_a1(
            rng, n, m1, m2, kind != "nash", q_psd, rho, near_boundary, x_indef, 1.0, r1_scale
        )
    Sigma = None if sigma == "identity" else _spd(rng, n)
    game = LQGame(A, B1, B2, Q, R1, R2, Sigma)
    _verify(game, X, kind, q_psd, rho, x_indef, check)
    return game


def _certificate(game: LQGame, X: np.ndarray) -> dict:
    """What ``assumption_report`` would say, evaluated at the designed ``X`` without a Riccati solve.

    The GARE has at most one stabilizing solution, so a tiny residual of the
    GARE at ``X`` and a Schur closed loop certify that ``X`` is it; the
    conditions (a1), (a2) are then the report's own (:func:`lqgame.assumption.curvature_conditions`:
    each margin judged against the rounding of its computation) at ``X``.
    """
    B = np.hstack([game.B1, game.B2])
    R = sla.block_diag(game.R1, -game.R2)
    KL = np.linalg.solve(symmetrize(R + B.T @ X @ B), B.T @ X @ game.A)
    rho = _spectral_radius(game.A - B @ KL)
    residual = gare_residual(game, X)
    facts = curvature_conditions(game, X, KL[: game.m1], KL[game.m1 :])
    ok_solution = bool(rho < 1.0 and residual <= 1e-10 and facts is not None)
    facts = facts or dict(point="none", a1_margin=None, a2_margin=None, E1_min=None, E2_min=None)
    return dict(
        ok=ok_solution,
        why=f"GARE residual {residual:.2e} at the design, spectral radius {rho:.6g}",
        point=facts["point"],
        X=X,
        spectral_radius=rho,
        a1_margin=facts["a1_margin"],
        a2_margin=facts["a2_margin"],
        E1_min=facts["E1_min"],
        E2_min=facts["E2_min"],
    )


def _verify(
    game: LQGame, X: np.ndarray, kind: str, psd_q: bool, rho: float, indefinite_x: bool, check: str
) -> None:
    """Check a constructed game; raise ``_Attempt`` if it fails.

    ``check="report"``: independently, through :func:`lqgame.assumption_report`
    (one GARE solve); ``"certificate"``: at the designed ``X`` (:func:`_certificate`).
    """
    if check == "report":
        rep = assumption_report(game)
        if not rep.has_stabilizing_solution:
            raise _Attempt(f"the GARE solve failed: {rep.reason}")
        facts = dict(
            point=rep.point,
            X=rep.gare.X,
            spectral_radius=rep.gare.spectral_radius,
            a1_margin=rep.a1_margin,
            a2_margin=rep.a2_margin,
            E1_min=rep.E1_min,
            E2_min=rep.E2_min,
        )
    else:
        facts = _certificate(game, X)
        if not facts["ok"]:
            raise _Attempt(f"the design is not certified: {facts['why']}")
    if facts["point"] != EXPECTED_POINT[kind]:
        raise _Attempt(f"expected a {EXPECTED_POINT[kind]} point; found {facts['point']}")
    err = relative_error(facts["X"], X)
    if not err <= X_RTOL:
        raise _Attempt(f"the GARE solution differs from the design (relative error {err:.2e})")
    if not abs(facts["spectral_radius"] - rho) <= RHO_ATOL + 1e-6 * rho:
        raise _Attempt(f"spectral radius {facts['spectral_radius']:.12g} instead of {rho:.12g}")
    margins = {
        "nash": (facts["a1_margin"], facts["a2_margin"]),
        "a1-only": (facts["a1_margin"],),
        "a2-only": (facts["a2_margin"],),
    }[kind]
    if not all(m is not None and m > MIN_MARGIN for m in margins):
        raise _Attempt(f"margin too small for a robust check: {margins}")
    if kind == "a1-only" and not facts["E2_min"] < -MIN_MARGIN * np.linalg.norm(game.R2, 2):
        raise _Attempt("R2 - B2'X*B2 is too close to positive semidefinite")
    if kind == "a2-only" and not facts["E1_min"] < -MIN_MARGIN * np.linalg.norm(game.R1, 2):
        raise _Attempt("R1 + B1'X*B1 is too close to positive semidefinite")
    wq = np.linalg.eigvalsh(game.Q)
    qnorm = max(abs(wq[0]), abs(wq[-1]))
    if psd_q and not wq[0] > 0:
        raise _Attempt("Q is not positive definite")
    if not psd_q and not wq[0] < -Q_MARGIN * qnorm:
        raise _Attempt("Q is not indefinite")
    wx = np.linalg.eigvalsh(facts["X"])
    xnorm = max(abs(wx[0]), abs(wx[-1]))
    both = wx[0] < -1e-6 * xnorm and wx[-1] > 1e-6 * xnorm
    if indefinite_x != both:
        raise _Attempt(f"X* {'is not' if indefinite_x else 'is'} indefinite")
