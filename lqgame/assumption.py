"""Assumption 1 of the paper, and the start conditions of its theorems (ERRATA 5, ERRATA's last section).

Assumption 1 asks for a stabilizing solution ``X*`` of the game's GARE at which

- (a1): ``R1 + B1'X*B1 > 0`` and ``O* = R2 - B2'X*B2 + B2'X*B1 (R1 + B1'X*B1)^{-1} B1'X*B2 > 0``
  (the L-leader's side), or
- (a2): ``R2 - B2'X*B2 > 0`` and ``O^K* = R1 + B1'X*B1 + B1'X*B2 (R2 - B2'X*B2)^{-1} B2'X*B1 > 0``
  (the K-leader's side).

Both together make the GARE point a stabilizing Nash equilibrium; one alone makes it the
lower value ``max_L min_K`` ((a1) only) or the upper value ``min_K max_L`` ((a2) only).
:func:`assumption_report` computes all of it from one GARE solve.

The start conditions compare the value matrix of the start with ``X*`` in the p.s.d.
order: ``X_0 <= X*`` when L leads, ``X_0 >= X*`` when K leads. In the leader's frame (the
K-leader works on the mirrored game, ``W = -X``) both read ``max eig(X_0 - X*) <= tol``;
:func:`side_gap` and :func:`side_tolerance` are the one implementation of that test.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import AssumptionError, UnresolvedError
from .game import LQGame
from .linalg import (
    EPS,
    FAILS,
    HOLDS,
    UNRESOLVED,
    Margin,
    combined_verdict,
    congruence_majorant,
    gamma,
    is_stabilizable,
    max_eig,
    norm2_of,
    solve_general,
    symmetric_eig_extremes,
    symmetric_extremes,
    symmetrize,
)
from .riccati import GARESolution, gare_and_majorant, value_residual_bound
from .threads import blas_threads

__all__ = [
    "AssumptionReport",
    "assumption_report",
    "curvature_conditions",
    "CurvatureRounding",
    "error_majorant",
    "START_RTOL",
    "side_gap",
    "side_tolerance",
]

#: relative tolerance of the start condition X_0 <= X* (L leads) / X_0 >= X* (K leads)
START_RTOL = 1e-8


def side_gap(X0: np.ndarray, X_star: np.ndarray) -> float:
    """``lambda_max(X_0 - X*)`` in the leader's frame: at most :func:`side_tolerance` when ``X_0 <= X*``."""
    return max_eig(X0 - X_star)


def side_tolerance(
    X_star: np.ndarray,
    Y_star: np.ndarray | None = None,
    Sigma: np.ndarray | None = None,
    floors: tuple[float | None, ...] = (),
) -> float:
    """The start condition's tolerance, ``max(START_RTOL, 100 eps ||Y*||/lmin(Sigma), sum(floors)) ||X*||``.

    ``X*`` and the start's ``X_0`` carry rounding errors of about ``eps`` times the conditioning
    of the closed loop's Stein operator, ``||Y||`` for ``Y = A_cl Y A_cl' + I`` (at most
    ``||Y*|| / lambda_min(Sigma)`` with the GARE's state matrix ``Y*``): on a game where that exceeds
    ``START_RTOL`` the comparison can resolve no more. Where a Riccati solve ended at its rounding floor,
    its own estimate of its relative error (``floor`` of :class:`lqgame.riccati.GARESolution` and of
    :class:`lqgame.riccati.FollowerRiccatiSolution`) enters too: ``floors`` are those of ``X_0`` and
    ``X*`` (None where a solve settled quadratically), and their errors add. The norms are 2-norms of
    symmetric matrices, read from their extreme eigenvalues.
    """
    rtol = START_RTOL
    if Y_star is not None and Sigma is not None:
        X_ext, Y_ext, Sigma_ext = symmetric_extremes([X_star, Y_star, Sigma])  # all n x n: one call
        rtol = max(rtol, 100 * EPS * norm2_of(Y_ext) / Sigma_ext[0])
    else:
        X_ext = symmetric_eig_extremes(X_star)
    rtol = max(rtol, sum(f for f in floors if f is not None))
    return rtol * max(norm2_of(X_ext), 1.0)


@dataclass(frozen=True)
class AssumptionReport:
    """What Assumption 1 says about a game (ERRATA 5).

    Attributes
    ----------
    stabilizable : bool
        ``(A, [B1 B2])`` is stabilizable (necessary for any stabilizing pair): True when the GARE
        has a stabilizing solution (its closed loop is a stabilizing pair), otherwise decided by
        the PBH test (:func:`lqgame.linalg.is_stabilizable`).
    has_stabilizing_solution : bool
        The GARE has a stabilizing solution.
    gare : GARESolution or None
    E1_min : float or None
        Smallest eigenvalue of ``R1 + B1'X*B1``.
    E2_min : float or None
        Smallest eigenvalue of ``R2 - B2'X*B2``.
    O_min : float or None
        Smallest eigenvalue of ``O* = R2 - B2'X*B2 + B2'X*B1 (R1 + B1'X*B1)^{-1} B1'X*B2``
        (defined when ``R1 + B1'X*B1`` is nonsingular).
    OK_min : float or None
        Smallest eigenvalue of ``O^K* = R1 + B1'X*B1 + B1'X*B2 (R2 - B2'X*B2)^{-1} B2'X*B1``.
    a1, a2 : bool
        Whether conditions (a1) (``R1 + B1'X*B1 > 0`` and ``O* > 0``) and (a2)
        (``R2 - B2'X*B2 > 0`` and ``O^K* > 0``) hold: each smallest eigenvalue above the
        rounding of its computation (``a1_verdict == "holds"``).
    a1_margin, a2_margin : float or None
        The smaller of the two relative margins of each condition
        (eigenvalue / scale); positive when the condition holds.
    point : {"nash", "lower-value", "upper-value", "none", "unresolved"}
        ``"nash"``: (a1) and (a2) hold, the GARE point is a stabilizing Nash
        equilibrium. ``"lower-value"``: only (a1) holds; the point is
        ``max_L min_K`` and ``L*`` does not maximize ``f(K*, .)``.
        ``"upper-value"``: only (a2) holds; the point is ``min_K max_L`` and
        ``K*`` does not minimize ``f(., L*)``. ``"none"``: neither holds. ``"unresolved"``: a
        condition that does not hold is not resolved at this scale either, so the kind of the
        point is not decided.
    leaders : tuple of str
        The leaders the paper's theory admits: ``"L"`` under (a1), ``"K"`` under (a2).
    reason : str
        A one-line summary.
    a1_verdict, a2_verdict : str
        ``"holds"``, ``"fails"`` or ``"not resolved at this scale"`` (:class:`lqgame.linalg.Margin`):
        a margin within the rounding of its own computation decides neither way. Unresolved as well
        where the GARE's solution itself is (:class:`lqgame.UnresolvedError` from
        :func:`lqgame.solve_gare`).
    a1_rounding, a2_rounding : float or None
        The rounding of the margin that decides each condition, relative to the same scale as
        ``a1_margin`` and ``a2_margin``.
    """

    stabilizable: bool
    has_stabilizing_solution: bool
    gare: GARESolution | None
    E1_min: float | None
    E2_min: float | None
    O_min: float | None
    OK_min: float | None
    a1: bool
    a2: bool
    a1_margin: float | None
    a2_margin: float | None
    point: str
    leaders: tuple[str, ...]
    reason: str
    a1_verdict: str = FAILS
    a2_verdict: str = FAILS
    a1_rounding: float | None = None
    a2_rounding: float | None = None

    @property
    def holds(self) -> bool:
        """Assumption 1 holds: a stabilizing GARE solution satisfying (a1) or (a2)."""
        return self.has_stabilizing_solution and (self.a1 or self.a2)

    @property
    def verdict(self) -> str:
        """``"holds"`` (:attr:`holds`), ``"not resolved at this scale"`` when neither condition holds and
        one is unresolved, otherwise ``"fails"``."""
        if self.holds:
            return HOLDS
        return UNRESOLVED if UNRESOLVED in (self.a1_verdict, self.a2_verdict) else FAILS

    def require(self, leader: str) -> None:
        """Raise :class:`AssumptionError` unless the theory admits ``leader``
        (:class:`lqgame.UnresolvedError` where its condition is not resolved at this scale)."""
        if leader in self.leaders:
            return
        cond = "(a1)" if leader == "L" else "(a2)"
        verdict = self.a1_verdict if leader == "L" else self.a2_verdict
        if verdict == UNRESOLVED:
            rounding = self.a1_rounding if leader == "L" else self.a2_rounding
            margin = self.a1_margin if leader == "L" else self.a2_margin
            numbers = (
                ""
                if margin is None or rounding is None
                else (f" (relative margin {margin:.3g}, its rounding {rounding:.2g})")
            )
            raise UnresolvedError(
                f"Assumption 1 {cond}, which the {leader}-leader needs, is not resolved at this scale"
                f"{numbers}: {self.reason}"
            )
        if not self.has_stabilizing_solution:
            raise AssumptionError(f"Assumption 1 fails: {self.reason}")
        other = "K" if leader == "L" else "L"
        hint = ""
        if other in self.leaders:
            hint = (
                f"; only the other side holds, so let {other} lead (leader={other!r}; --leader {other} on "
                f"the command line)"
            )
        raise AssumptionError(
            f"Assumption 1 {cond}, which the {leader}-leader needs, fails at the GARE solution "
            f"({self.reason}){hint}"
        )


def _failed(stabilizable: bool, gare: GARESolution | None, reason: str, verdict: str) -> AssumptionReport:
    """The report of a game where neither condition could be evaluated (``verdict`` on both)."""
    return AssumptionReport(
        stabilizable=stabilizable,
        has_stabilizing_solution=gare is not None,
        gare=gare,
        E1_min=None,
        E2_min=None,
        O_min=None,
        OK_min=None,
        a1=False,
        a2=False,
        a1_margin=None,
        a2_margin=None,
        point="unresolved" if verdict == UNRESOLVED else "none",
        leaders=(),
        reason=reason,
        a1_verdict=verdict,
        a2_verdict=verdict,
    )


def _relative(lam: float, scale: float) -> float:
    return lam / max(scale, np.finfo(float).tiny)


class CurvatureRounding:
    """The rounding of the curvatures of Assumption 1 computed from a computed ``X*`` (folded game).

    Each curvature is ``C = +-N'GN`` for ``G = R + B'X*B`` (``B = [B1 B2]``, ``R = blkdiag(R1, -R2)``) and
    a block column ``N``: ``E1 = [I; 0]'G[I; 0]``, ``-E2 = [0; I]'G[0; I]``, ``-O* = G/E1`` with
    ``N = [-E1^{-1}T; I]`` and ``O^K* = G/(-E2)`` with ``N = [I; E2^{-1}T']`` (``T = B1'X*B2``). An error
    ``dG`` moves a Schur complement by ``N' dG N`` to first order, so ``lambda_min(C)`` errs by at most

    - ``gamma_{n+m+2} || |N|' (|R| + |B|'|X*||B|) |N| ||_2``: forming ``G`` and the complement from ``X*``;
    - the error of ``X*`` itself read in the directions ``W = BN``: ``||W' Z W||_2``, ``Z`` the
      :func:`lqgame.linalg.congruence_majorant` of the GARE's closed loop and an entrywise bound on its
      residual at the gains of ``X*``
      (:func:`lqgame.linalg.stein_residual_bound`; the Riccati residual is that Stein residual, and the
      GARE's derivative at ``X*`` that Stein operator);
    - ``gamma_k ||C||_2``: the eigenvalue solve's backward error.

    Beside terms of ``4.6e10`` (``A = diag(1e5, 0.5)``) a margin ``O* = 1.87`` has rounding about ``1e-5``:
    resolved, although it is ``2e-11`` of those terms. ``majorant`` is that ``Z`` (:func:`error_majorant`;
    None where the closed loop is not stable, and then no margin is resolved).
    """

    def __init__(self, user: LQGame, X: np.ndarray, majorant: np.ndarray | None):
        game = user.folded()
        B = np.hstack([game.B1, game.B2])
        absR = np.zeros((B.shape[1],) * 2)
        absR[: game.m1, : game.m1], absR[game.m1 :, game.m1 :] = np.abs(game.R1), np.abs(game.R2)
        self.B, self.n = B, game.n
        self.G_terms = absR + np.abs(B.T) @ np.abs(X) @ np.abs(B)
        # one majorant for the four margins: they read the same error of X* in different directions
        self.majorant = majorant

    def parts(self, C: np.ndarray, N: np.ndarray) -> list[np.ndarray]:
        """The k x k matrices whose extremes give ``lambda_min(C)`` and its rounding, ``C = +-N'GN``.

        ``C``, ``|N|'(|R| + |B|'|X*||B|)|N|`` and, where the closed loop is stable, ``W'ZW`` with ``W = BN``.
        """
        W = self.B @ N
        parts = [C, np.abs(N.T) @ self.G_terms @ np.abs(N)]
        if self.majorant is not None:
            parts.append(W.T @ self.majorant @ W)
        return parts

    def input_parts(self, C: np.ndarray, inputs: slice) -> list[np.ndarray]:
        """:meth:`parts` of ``E1`` or ``-E2``, whose ``N`` selects one player's ``inputs`` of ``[B1 B2]``.

        A block of the terms and ``B_i'ZB_i``: what the products with that ``N`` return, without them.
        """
        parts = [C, self.G_terms[inputs, inputs]]
        if self.majorant is not None:
            B_i = np.ascontiguousarray(self.B[:, inputs])  # laid out as B N is: the same product, bit for bit
            parts.append(B_i.T @ self.majorant @ B_i)
        return parts

    def margin(self, spectra: list[tuple[float, float]], k: int) -> Margin:
        """``lambda_min(C)`` of a k x k ``C`` with its rounding, from the extremes of :meth:`parts`."""
        lo, formation = spectra[0][0], gamma(self.n + self.B.shape[1] + 2) * norm2_of(spectra[1])
        carried = norm2_of(spectra[2]) if self.majorant is not None else np.inf
        return Margin(lo, formation + carried + gamma(k) * norm2_of(spectra[0]))


def _extremes_by_size(groups: list[list[np.ndarray]]) -> list[list[tuple[float, float]]]:
    """:func:`lqgame.linalg.symmetric_extremes` of each group of matrices, in one eigenvalue call for all the
    matrices of one size (LAPACK solves each alone: the values do not depend on the batch)."""
    out: list = [None] * len(groups)
    sizes: dict[int, list[int]] = {}
    for i, group in enumerate(groups):
        sizes.setdefault(group[0].shape[0], []).append(i)
    for members in sizes.values():
        spectra = symmetric_extremes([M for i in members for M in groups[i]])
        for i in members:
            out[i], spectra = spectra[: len(groups[i])], spectra[len(groups[i]) :]
    return out


def _block(top: np.ndarray, bottom: np.ndarray) -> np.ndarray:
    return np.vstack([top, bottom])


def _schur_parts(r: CurvatureRounding, base, E, T, N_of) -> list[np.ndarray] | None:
    """:meth:`CurvatureRounding.parts` of the Schur complement ``C = base + S`` and then ``S = T' E^{-1} T``.

    None where ``E`` is numerically singular or ``S`` overflows, so the curvature is undefined; ``N_of(Z)``
    is the complement's block column for ``Z = E^{-1} T``.
    """
    try:
        Z = solve_general(E, T)
    except np.linalg.LinAlgError:
        return None
    S = T.T @ Z
    if not np.all(np.isfinite(S)):
        return None
    return [*r.parts(symmetrize(base + S), N_of(Z)), S]


def _resolved(margin: Margin) -> bool:
    return margin.verdict != UNRESOLVED


def _margins(r: CurvatureRounding, f: LQGame, products) -> dict:
    """The four curvatures of Assumption 1 as :class:`lqgame.linalg.Margin` (None where undefined).

    Also the scales ``s1 = ||R1|| + ||B1'X*B1||``, ``s2 = ||R2|| + ||B2'X*B2||`` and the norms of the Schur
    complements' added terms ``S_O = T'E1^{-1}T``, ``S_OK = T E2^{-1} T'``. The eigenvalue problems run in
    two rounds of batched calls: ``O`` and ``O^K`` are formed only where ``E1`` and ``E2`` are resolved.
    """
    m1, m2 = f.m1, f.m2
    B1XB1, B2XB2, T = products
    E1, E2 = symmetrize(f.R1 + B1XB1), symmetrize(f.R2 - B2XB2)
    one, two = _extremes_by_size(
        [[f.R1, B1XB1, *r.input_parts(E1, slice(0, m1))], [f.R2, B2XB2, *r.input_parts(E2, slice(m1, None))]]
    )
    out = {"s1": norm2_of(one[0]) + norm2_of(one[1]), "s2": norm2_of(two[0]) + norm2_of(two[1])}
    out["E1"], out["E2"] = r.margin(one[2:], m1), r.margin(two[2:], m2)
    O = _schur_parts(r, E2, E1, T, lambda Z: _block(-Z, np.eye(m2))) if _resolved(out["E1"]) else None
    OK = _schur_parts(r, E1, E2, T.T, lambda Z: _block(np.eye(m1), Z)) if _resolved(out["E2"]) else None
    defined = [p for p in (O, OK) if p is not None]
    spectra = iter(_extremes_by_size(defined))
    for name, parts, k in (("O", O, m2), ("OK", OK, m1)):
        if parts is None:
            out[name], out["S_" + name] = None, None
            continue
        s = next(spectra)
        out[name], out["S_" + name] = r.margin(s[:-1], k), norm2_of(s[-1])
    return out


def _curvature(margin: Margin | None, S_norm: float | None, scale: float) -> tuple[float | None, float]:
    """Smallest eigenvalue and relative margin of a Schur complement ``base + S`` on ``scale + ||S||_2``
    (``(None, -inf)`` where it is undefined)."""
    if margin is None:
        return None, -np.inf
    return margin.value, _relative(margin.value, scale + S_norm)


def _condition(E: Margin, O: Margin | None, e: float, o: float, s_E: float, s_O: float):
    """``(verdict, relative margin, relative rounding)`` of one condition, ``E > 0`` and ``O > 0``.

    The margin is the smaller of the two relative margins (``e``, ``o``; scales ``s_E``, ``s_O``) and the
    rounding is that part's, on the same scale.
    """
    verdict = combined_verdict(E, O) if O is not None else (FAILS if E.verdict == FAILS else UNRESOLVED)
    if O is None or e <= o:
        return verdict, float(e), E.rounding / max(s_E, np.finfo(float).tiny)
    return verdict, float(o), O.rounding / max(s_O, np.finfo(float).tiny)


def _classify(
    v1: str, v2: str, E1_min: float, E2_min: float, a1_margin: float, a2_margin: float
) -> tuple[str, str]:
    """The kind of the GARE point and a one-line reason (``v1``, ``v2``: the verdicts on (a1), (a2))."""
    a1, a2 = v1 == HOLDS, v2 == HOLDS
    if a1 and a2:
        return "nash", "(a1) and (a2) hold: the GARE point is a stabilizing Nash equilibrium"
    if UNRESOLVED in (v1, v2):
        unresolved = " and ".join(c for c, v in (("(a1)", v1), ("(a2)", v2)) if v == UNRESOLVED)
        held = " ".join(f"{c} {v};" for c, v in (("(a1)", v1), ("(a2)", v2)) if v != UNRESOLVED)
        return "unresolved", (
            f"{held + ' ' if held else ''}{unresolved} not resolved at this scale: a margin is within the "
            f"rounding of its computation (relative margins {a1_margin:.3g}, {a2_margin:.3g})"
        )
    if a1:
        return "lower-value", (
            f"only (a1) holds (R2 - B2'X*B2 has eigenvalue {E2_min:.3g}): the GARE point is the "
            f"lower value max_L min_K, not a Nash equilibrium"
        )
    if a2:
        return "upper-value", (
            f"only (a2) holds (R1 + B1'X*B1 has eigenvalue {E1_min:.3g}): the GARE point is the "
            f"upper value min_K max_L, not a Nash equilibrium"
        )
    return "none", (
        f"neither (a1) nor (a2) holds at the GARE solution (relative margins {a1_margin:.3g}, "
        f"{a2_margin:.3g})"
    )


def assumption_report(game: LQGame) -> AssumptionReport:
    """Check Assumption 1 on a game (ERRATA 5): one GARE solve and a few eigenvalues.

    Never raises for a valid game: a game without a stabilizing GARE solution
    gets a report with ``holds == False`` and the reason. A game with a discount or cross
    terms is judged on its folded form (:meth:`lqgame.LQGame.folded`), the discounted problem;
    the report's ``gare`` gives ``K*`` and ``L*`` in the user's coordinates.

    Examples
    --------
    >>> from lqgame import examples
    >>> rep = assumption_report(examples.load("zhang_case1"))
    >>> rep.point, rep.leaders
    ('nash', ('L', 'K'))
    """
    with blas_threads(game.n):
        return _report(game)


def _report(game: LQGame) -> AssumptionReport:
    """:func:`assumption_report` under the BLAS thread limit."""
    user, game = game, game.folded()
    try:
        gare, majorant = gare_and_majorant(user)
    except AssumptionError as exc:
        stabilizable = is_stabilizable(game.A, np.hstack([game.B1, game.B2]))
        why = str(exc) if stabilizable else "(A, [B1 B2]) is not stabilizable; " + str(exc)
        return _failed(stabilizable, None, why, UNRESOLVED if isinstance(exc, UnresolvedError) else FAILS)
    # the GARE's closed loop A - B1K* - B2L* is Schur (certified by its solve): a stabilizing pair exists
    conditions = _curvature_conditions(user, gare.X, majorant)
    if conditions is None:
        return _failed(
            True,
            gare,
            "the matrices of Assumption 1 overflow double precision at X* (rescale the game)",
            UNRESOLVED,
        )
    return AssumptionReport(stabilizable=True, has_stabilizing_solution=True, gare=gare, **conditions)


def error_majorant(game: LQGame, X: np.ndarray, K: np.ndarray, L: np.ndarray) -> np.ndarray | None:
    """The :func:`lqgame.linalg.congruence_majorant` of the error of a value matrix ``X`` with GARE gains
    ``K``, ``L`` (user coordinates), from the bound :func:`lqgame.riccati.value_residual_bound` on its
    residual (folded game); None where the closed loop is not stable."""
    f = game.folded()
    KL = np.vstack([game.folded_policy("K", K), game.folded_policy("L", L)])
    A_cl, E = value_residual_bound(f, X, KL)
    return congruence_majorant(A_cl, E)


def curvature_conditions(game: LQGame, X: np.ndarray, K: np.ndarray, L: np.ndarray) -> dict | None:
    """Conditions (a1) and (a2) at a value matrix ``X`` whose GARE gains are ``K``, ``L`` (user coordinates).

    The fields of :class:`AssumptionReport` from ``E1_min`` on (margins, verdicts against their rounding,
    point, leaders, reason), on the folded game; None where the products ``B'XB`` overflow. Used by
    :func:`assumption_report` at the GARE's solution (with the majorant its solve summed) and by
    :func:`lqgame.random_game` at a designed one.
    """
    return _curvature_conditions(game, X, error_majorant(game, X, K, L))


def _curvature_conditions(game: LQGame, X: np.ndarray, majorant: np.ndarray | None) -> dict | None:
    """:func:`curvature_conditions` with the :func:`error_majorant` of ``X`` given."""
    f = game.folded()
    with np.errstate(over="ignore", invalid="ignore"):
        products = (f.B1.T @ X @ f.B1, f.B2.T @ X @ f.B2, f.B1.T @ X @ f.B2)
    if not all(np.all(np.isfinite(P)) for P in products):
        return None
    m = _margins(CurvatureRounding(game, X, majorant), f, products)
    s1, s2 = m["s1"], m["s2"]
    E1_min, E2_min = m["E1"].value, m["E2"].value
    e1, e2 = _relative(E1_min, s1), _relative(E2_min, s2)
    O_min, o = _curvature(m["O"], m["S_O"], s2)
    OK_min, ok = _curvature(m["OK"], m["S_OK"], s1)
    v1, a1_margin, a1_rounding = _condition(m["E1"], m["O"], e1, o, s1, _scale(O_min, o))
    v2, a2_margin, a2_rounding = _condition(m["E2"], m["OK"], e2, ok, s2, _scale(OK_min, ok))
    point, reason = _classify(v1, v2, E1_min, E2_min, a1_margin, a2_margin)
    return dict(
        E1_min=E1_min,
        E2_min=E2_min,
        O_min=O_min,
        OK_min=OK_min,
        a1=v1 == HOLDS,
        a2=v2 == HOLDS,
        a1_margin=a1_margin if np.isfinite(a1_margin) else None,
        a2_margin=a2_margin if np.isfinite(a2_margin) else None,
        point=point,
        leaders=tuple(p for p, v in (("L", v1), ("K", v2)) if v == HOLDS),
        reason=reason,
        a1_verdict=v1,
        a2_verdict=v2,
        a1_rounding=a1_rounding,
        a2_rounding=a2_rounding,
    )


def _scale(lam: float | None, rel: float) -> float:
    """The scale a relative margin ``rel = lam / scale`` was measured on (1 where undefined)."""
    if lam is None or rel == 0 or not np.isfinite(rel):
        return 1.0
    return lam / rel
