"""Helpers the claim modules share: series from a history, iterations to a
tolerance, estimated order of convergence, asymptotic contraction factor.

All but :func:`equilibrium` take plain sequences (a ``Result.history`` or lists of floats) and
return plain Python numbers or lists, ready for a results dict; :func:`equilibrium` sets up
the benchmark game several claims study.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lqgame import O_matrix, examples, solve_gare

__all__ = [
    "equilibrium",
    "TOL_X",
    "ROUNDING",
    "ALGORITHM",
    "relative_errors",
    "iterations_to",
    "eig_extremes",
    "monotonicity",
    "contraction_factor",
    "orders_of_convergence",
    "summability",
    "percentiles",
    "fmt_float",
    "fmt_rounding",
    "fmt_power",
]

#: the SUMMARY's convergence criterion: ||X_j - X*||_F / ||X*||_F <= TOL_X
TOL_X = 1e-10

#: the rounding floor of the claims' matrix quantities, relative to the norm of their target: every
#: value matrix and gain the claims compare comes from a Stein (Lyapunov) or Riccati solve whose
#: forward error is about ``n u kappa`` of its norm (``u = 2^-53``, ``kappa`` the solve's condition
#: number, ``1/(1 - rho^2)`` and more for a non-normal closed loop of spectral radius ``rho``); with
#: ``n <= 5`` and ``kappa <= 1e3`` on the games here (C12's COMPleib systems: ``n <= 55``,
#: ``kappa <= 1e2``) that is at most ``6e-13``. A relative error, a relative gap or a p.s.d.-order
#: eigenvalue over ``||X*||`` therefore carries this much absolute rounding, and the claims count
#: anything within it of zero as rounding (their monotonicity and sign statements, and the
#: tolerances of ``check-results``)
ROUNDING = 1e-12

#: how SUMMARY.md names the L-leader updates (one name per algorithm in every figure)
ALGORITHM = {
    "natural-gradient": "natural gradient (Alg. 1, L leads)",
    "quasi-newton": "quasi-Newton (Alg. 2, L leads)",
    "gradient": "plain gradient (L leads)",
    "projected-gradient": "projected nested gradient (Zhang et al.)",
}


def equilibrium(name: str):
    """A bundled game, its GARE solution and the L-leader's curvature ``O* = O(X*)`` there.

    Parameters
    ----------
    name : str
        A bundled example (:func:`lqgame.examples.load`).

    Returns
    -------
    game : lqgame.LQGame
    gare : lqgame.GARESolution
    O_star : numpy.ndarray
        The L-leader's curvature at ``X*`` (:func:`lqgame.O_matrix`), whose eigenvalues set the
        natural-gradient leader's rates.
    """
    game = examples.load(name)
    gare = solve_gare(game)
    return game, gare, O_matrix(game, gare.X, leader="L")


def relative_errors(mats: Sequence[np.ndarray], target: np.ndarray) -> list[float]:
    """``||M_j - target||_F / ||target||_F`` for each ``M_j``."""
    scale = max(float(np.linalg.norm(target)), np.finfo(float).tiny)
    return [float(np.linalg.norm(np.asarray(M) - target) / scale) for M in mats]


def iterations_to(errors: Sequence[float], tol: float = TOL_X) -> int | None:
    """First index ``j`` with ``errors[j] <= tol`` (``None`` if never)."""
    for j, e in enumerate(errors):
        if e <= tol:
            return j
    return None


def eig_extremes(M: np.ndarray) -> tuple[float, float]:
    """Smallest and largest eigenvalue of the symmetric part of ``M``."""
    M = np.asarray(M)
    lam = np.linalg.eigvalsh(0.5 * (M + M.T))
    return float(lam[0]), float(lam[-1])


def monotonicity(history, X_star: np.ndarray) -> dict[str, list[float]]:
    """The p.s.d.-order series of C3, relative to ``||X*||_2``.

    Returns ``dX_min[j-1] = lambda_min(X_j - X_{j-1}) / ||X*||`` (``j >= 1``),
    ``gap_min[j] = lambda_min(X* - X_j) / ||X*||`` and
    ``gap_max[j] = lambda_max(X* - X_j) / ||X*||``.
    """
    scale = max(float(np.linalg.norm(X_star, 2)), np.finfo(float).tiny)
    Xs = [np.asarray(it.X) for it in history]
    dX = [eig_extremes(b - a)[0] / scale for a, b in zip(Xs[:-1], Xs[1:])]
    gaps = [eig_extremes(X_star - X) for X in Xs]
    return {"dX_min": dX, "gap_min": [g[0] / scale for g in gaps], "gap_max": [g[1] / scale for g in gaps]}


def contraction_factor(errors: Sequence[float], lo: float = 1e-11, hi: float = 1e-4) -> dict:
    """Asymptotic linear rate: least-squares slope of ``log e_j`` over the iterates with ``lo <= e_j <= hi``.

    Returns ``{"factor": rho, "first": j0, "last": j1, "points": k}`` with
    ``e_{j+1} ~ rho e_j`` on ``j0..j1``; ``factor`` is ``None`` with fewer than 3 points.
    """
    e = np.asarray(errors, dtype=float)
    idx = np.flatnonzero((e >= lo) & (e <= hi))
    if idx.size >= 2:  # the last contiguous window (the asymptotic regime)
        breaks = np.flatnonzero(np.diff(idx) > 1)
        idx = idx[breaks[-1] + 1 :] if breaks.size else idx
    if idx.size < 3:
        return {"factor": None, "first": None, "last": None, "points": int(idx.size)}
    slope = np.polyfit(idx.astype(float), np.log(e[idx]), 1)[0]
    return {
        "factor": float(np.exp(slope)),
        "first": int(idx[0]),
        "last": int(idx[-1]),
        "points": int(idx.size),
    }


def orders_of_convergence(errors: Sequence[float], floor: float = 1e-13) -> list[float]:
    """Estimated orders ``q_j = log(e_{j+1}/e_j) / log(e_j/e_{j-1})`` while ``e_{j+1} > floor``.

    For ``e_{j+1} ~ C e_j^q`` the estimates tend to ``q`` (1 linear, 2 quadratic);
    errors at rounding level (``<= floor``) are left out.
    """
    e = [float(x) for x in errors]
    out = []
    for j in range(1, len(e) - 1):
        if min(e[j - 1], e[j], e[j + 1]) <= floor or e[j] >= e[j - 1]:
            continue
        out.append(float(np.log(e[j + 1] / e[j]) / np.log(e[j] / e[j - 1])))
    return out


def summability(ng_norms: Sequence[float], O_max: Sequence[float], gap0: float, lam_min_sigma: float) -> dict:
    """C1's bound: ``sum_j ||N_g(L_j)||^2 <= 4 sup_j lambda_max(O_j) (g(L*) - g(L_0)) / lambda_min(Sigma)``.

    From the key identity of ERRATA 7 with ``eta_j = 1/(2 lambda_max(O_j))``:
    ``X_{j+1} - X_j >= V_j'V_j / lambda_max(O_j)``, so
    ``g(L_{j+1}) - g(L_j) >= lambda_min(Sigma) ||N_g(L_j)||^2 / (4 lambda_max(O_j))``; sum over ``j``.
    Returns the cumulative sums and the bound.
    """
    sq = np.asarray(ng_norms, dtype=float) ** 2
    bound = 4.0 * float(np.max(O_max)) * float(gap0) / float(lam_min_sigma)
    cum = np.cumsum(sq)
    return {
        "cumulative": cum.tolist(),
        "bound": bound,
        "ratio": float(cum[-1] / bound) if bound > 0 else None,
    }


def percentiles(rows: Sequence[Sequence[float]], qs=(10, 50, 90)) -> dict[str, list[float]]:
    """Per-index percentiles of ragged series (each padded with its last value to the longest)."""
    n = max(len(r) for r in rows)
    M = np.array([list(r) + [r[-1]] * (n - len(r)) for r in rows], dtype=float)
    return {f"p{q}": np.percentile(M, q, axis=0).tolist() for q in qs}


def fmt_float(x: float | None, digits: int = 4) -> str:
    """``x`` to ``digits`` significant digits for a table, or ``"—"`` for ``None``."""
    return "—" if x is None else f"{x:.{digits}g}"


def fmt_rounding(x: float, level: float = 1e-12, digits: int = 2) -> str:
    """``x`` for a note, or ``"0 (rounding)"`` when ``|x| <= level`` (stable across machines)."""
    return "0 (rounding)" if abs(x) <= level else f"{x:.{digits}g}"


def fmt_power(x: float) -> str:
    """``x`` in the short form of a tolerance: ``1e-6`` rather than Python's ``1e-06``."""
    return f"{x:g}".replace("e-0", "e-").replace("e+0", "e")
