"""Ensemble members and local checks shared by several figures.

:func:`leader_runs` is one random game run by both L-leaders (C1-C2 and C9 draw
the same ensemble, so it is computed once per driver run); :func:`hessian_check`
and :func:`linearization_check` compare Appendix A's formulas (ERRATA 16) with
finite differences at ``L*``.
"""

from __future__ import annotations

import numpy as np

from lqgame import AssumptionError, O_matrix, assumption_report, solve, solve_follower_riccati

from .analysis import TOL_X, contraction_factor, iterations_to, orders_of_convergence, relative_errors

__all__ = [
    "leader_runs",
    "leader_items",
    "rescale_player2",
    "g_value",
    "V_at",
    "hessian_check",
    "linearization_check",
    "predicted_ng_factor",
    "ENSEMBLE_SHAPES",
]

#: (n, m1, m2) of the C1-C2 / C9 ensemble, cycled over the members (m2 >= 2: NG and QN differ)
ENSEMBLE_SHAPES = ((3, 1, 2), (4, 2, 2), (4, 1, 3), (5, 2, 2))
UPDATES = ("natural-gradient", "quasi-newton")


def g_value(game, L) -> float:
    """``g(L) = min_K f(K, L) = Tr(X(L) Sigma)`` through the follower's Riccati equation."""
    return float(np.sum(solve_follower_riccati(game, L).X * game.Sigma))


def V_at(game, L) -> np.ndarray:
    """``V = -R2 L - B2' X A_KL`` at ``(K(L), L)`` (half the leader's natural gradient)."""
    sol = solve_follower_riccati(game, L)
    A_cl = game.A - game.B1 @ sol.K - game.B2 @ L
    return -game.R2 @ L - game.B2.T @ sol.X @ A_cl


def predicted_ng_factor(O_star: np.ndarray, eta: float) -> float:
    """Local contraction factor of ``L_j - L*`` under ``L + 2 eta V``: ``max_i |1 - 2 eta lambda_i(O*)|``.

    Linearizing ``V`` at ``L*`` with the Hessian of ERRATA 16 gives
    ``V(L* + E) = -O* E + O(||E||^2)``, so the error map is ``E -> (I - 2 eta O*) E``.
    """
    lam = np.linalg.eigvalsh(O_star)
    return float(np.max(np.abs(1.0 - 2.0 * eta * lam)))


def _directions(rng, shape, count):
    """``count`` random directions of the given ``shape``, each of unit Frobenius norm."""
    E = rng.standard_normal((count,) + shape)
    return E / np.linalg.norm(E.reshape(count, -1), axis=1)[:, None, None]


def _second_difference(game, L, E, g_L: float, t: float) -> float:
    """``(g(L + t E) - 2 g(L) + g(L - t E)) / t^2``, the central second difference of ``g`` along ``E``."""
    return (g_value(game, L + t * E) - 2.0 * g_L + g_value(game, L - t * E)) / t**2


def hessian_check(game, gare, rng, count: int = 3) -> list[dict]:
    """Second directional derivatives of ``g`` at ``L*``: finite differences vs ``-2 <O* E, E Y*>``.

    The finite difference is the central second difference with step ``h`` and
    ``h/2`` combined by Richardson extrapolation (error ``O(h^4)``), ``h = 1e-3 max(1, ||L*||)``,
    along ``count`` random unit directions ``E``.
    """
    O = O_matrix(game, gare.X, leader="L")
    g0 = gare.value
    h = 1e-3 * max(1.0, float(np.linalg.norm(gare.L)))
    out = []
    for E in _directions(rng, gare.L.shape, count):
        d2_half = _second_difference(game, gare.L, E, g0, h / 2)
        d2_h = _second_difference(game, gare.L, E, g0, h)
        fd = (4.0 * d2_half - d2_h) / 3.0
        formula = -2.0 * float(np.sum((O @ E) * (E @ gare.Y)))
        out.append(
            {
                "finite_difference": fd,
                "formula": formula,
                "relative_difference": abs(fd - formula) / max(abs(formula), np.finfo(float).tiny),
            }
        )
    return out


def linearization_check(game, gare, rng, count: int = 3) -> list[float]:
    """``||dV[E] + O* E|| / ||O* E||`` at ``L*`` along ``count`` random unit directions ``E``.

    ``dV[E]`` is the central difference of ``V`` with step ``h = 1e-5 max(1, ||L*||)``.
    """
    O = O_matrix(game, gare.X, leader="L")
    h = 1e-5 * max(1.0, float(np.linalg.norm(gare.L)))
    out = []
    for E in _directions(rng, gare.L.shape, count):
        dV = (V_at(game, gare.L + h * E) - V_at(game, gare.L - h * E)) / (2.0 * h)
        out.append(float(np.linalg.norm(dV + O @ E) / np.linalg.norm(O @ E)))
    return out


def rescale_player2(game, scale: float):
    """Player 2's last input in units ``1/scale`` times larger.

    ``B2 -> B2 S``, ``R2 -> S R2 S`` with ``S = diag(1, .., 1, scale)``.

    ``X*``, ``K*``, the value and every quasi-Newton iterate are unchanged (``L -> S^{-1} L``);
    ``O* -> S O* S``, so the natural-gradient leader's conditioning changes (how ``ill_conditioned``
    was made from a random game).
    """
    from lqgame import LQGame

    S = np.ones(game.m2)
    S[-1] = scale
    return LQGame(game.A, game.B1, game.B2 * S, game.Q, game.R1, game.R2 * np.outer(S, S), game.Sigma)


def leader_runs(item: tuple) -> dict:
    """One random Nash game, natural-gradient and quasi-Newton L-leaders from ``L0 = 0``.

    ``item = (seed, n, m1, m2, scale)``: ``random_game(seed, n, m1, m2, "nash")`` with player 2's
    last input rescaled by ``scale`` (:func:`rescale_player2`; 1 = unchanged). Returns the
    per-iteration errors, the rates, the Hessian check, and the histories (for the
    recording). Runs in a worker.
    """
    from lqgame.generate import random_game

    seed, n, m1, m2, scale = item
    game = random_game(seed, n=n, m1=m1, m2=m2, assumption="nash")
    if scale != 1.0:
        game = rescale_player2(game, scale)
    report = assumption_report(game)
    gare = report.gare
    O = O_matrix(game, gare.X, leader="L")
    lam = np.linalg.eigvalsh(O)
    out = {
        "seed": seed,
        "n": n,
        "m1": m1,
        "m2": m2,
        "scale": scale,
        "point": report.point,
        "cost": gare.value,
        "O_eigenvalues": lam.tolist(),
        "cond_O": float(lam[-1] / lam[0]),
        "predicted_ng_factor": predicted_ng_factor(O, 1.0 / (2.0 * lam[-1])),
        "runs": {},
        "histories": {},
    }
    rng = np.random.default_rng(seed)
    out["hessian"] = hessian_check(game, gare, rng)
    for update in UPDATES:
        try:
            res = solve(game, leader="L", update=update, max_iter=20_000)
        except AssumptionError as exc:
            out["runs"][update] = {"admissible": False, "reason": str(exc)}
            continue
        L_err = relative_errors([it.L for it in res.history], gare.L)
        X_err = relative_errors([it.X for it in res.history], gare.X)
        run = {
            "admissible": True,
            "converged": res.converged,
            "iterations": res.iterations,
            "iterations_to_tol": iterations_to(X_err, TOL_X),
            "L_error": L_err,
            "gap": [gare.value - it.value for it in res.history],
            "natural_gradient_norm": [it.natural_gradient_norm for it in res.history],
            "O_max": [it.O_max for it in res.history],
            "lambda_min_Sigma": float(np.linalg.eigvalsh(game.Sigma)[0]),
        }
        if update == "natural-gradient":
            run["observed_factor"] = contraction_factor(L_err)["factor"]
        else:
            run["orders"] = orders_of_convergence(L_err)
        out["runs"][update] = run
        out["histories"][update] = res.history
    out["gare"] = gare
    return out


def leader_items(ctx) -> list[tuple]:
    """The items of the shared C1-C2 / C9 ensemble: 30 games (4 with ``--quick``).

    Shapes cycle through :data:`ENSEMBLE_SHAPES`; every other game has player 2's
    last input rescaled by a factor log-uniform in ``[0.25, 1]``, which spreads ``cond(O*)``.
    """
    count = ctx.size(30, 4)
    rng = np.random.default_rng(ctx.seed("leader-ensemble", shared=True))
    scales = np.exp(rng.uniform(np.log(0.25), 0.0, count))
    items = []
    for i in range(count):
        n, m1, m2 = ENSEMBLE_SHAPES[i % len(ENSEMBLE_SHAPES)]
        scale = 1.0 if i % 2 == 0 else round(float(scales[i]), 6)
        items.append((ctx.seed(f"leader-ensemble-{i}", shared=True), n, m1, m2, scale))
    return items
