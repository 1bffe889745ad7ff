"""C4: the follower oracles converge with an indefinite state cost ``Q - L'R2L`` (Section 6, Appendix B).

For a fixed leader policy ``L`` the follower solves an LQR problem on ``(A - B2 L, B1)``
whose state cost ``Q - L'R2L`` may be indefinite (ERRATA 6). Theorems 6.1-6.3 claim,
from a stabilizing ``M_0``: the gradient follower (``M - eta 2 U Y``, ERRATA 12) converges
linearly, the natural-gradient follower (``M - U / lambda_max(R1 + B1'XB1)``, ERRATA 10)
linearly, the quasi-Newton (Hewer) follower (ERRATA 11) quadratically, every iterate is
stabilizing and the limit is the maximal (stabilizing) solution ``X+`` of the follower's
Riccati equation. The proofs of the natural-gradient and quasi-Newton theorems rest on
``X_i`` decreasing in the p.s.d. order; for the gradient follower only ``f`` is claimed to
decrease (ERRATA 12), and the figure shows whether ``X_i`` does.

Games, both at ``L = L*`` (their GARE gain), where the follower's problem is solvable:

- ``zhang_case2``: ``Q - L*'R2L*`` indefinite (smallest eigenvalue -1.1e-3) and
  ``A - B2L*`` unstable; ``m1 = 1``, so the natural-gradient and quasi-Newton followers
  coincide (``R1 + B1'XB1`` is a scalar).
- a random Nash game, ``lqgame.random_game(seed, n=3, m1=2, m2=1, "nash", psd_q=False)``
  with the first ``seed = 0, 1, ...`` for which ``A - B2L*`` is unstable (the follower
  must first be stabilized) and ``cond(R1 + B1'X+B1) >= 3`` (so the natural-gradient
  follower is visibly linear); ``Q - L*'R2L*`` is strongly indefinite there.

Every follower starts from the same stabilizing gain (:func:`lqgame.best_response`'s
default: zero if ``A - B2L`` is Schur, else an LQR gain on its unstable modes) and runs to
the relative residual ``1e-12``. The gradient follower runs with both step rules: the
library's default backtracking line search (``step_rule="backtracking"``) and Appendix B's
rule as corrected in ERRATA 12 (``step_rule="theory"``). Predicted local factors of
``||M_i - K+||``, from linearizing ``U = (R1 + B1'XB1)(M - K+) + O(||M - K+||^2)``:
natural gradient ``1 - lambda_min(E+)/lambda_max(E+)`` (``E+ = R1 + B1'X+B1``), gradient
``max |1 - 2 eta lambda_i(E+) lambda_k(Y+)|`` over the eigenvalues of ``E+`` and of the
state covariance ``Y+`` of the optimal closed loop, with the steps ``eta`` the run took.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from lqgame import best_response, examples, solve_follower_riccati, solve_gare
from lqgame.generate import random_game
from lqgame.linalg import solve_state_lyapunov

from .. import plotting
from ..analysis import (
    ROUNDING,
    contraction_factor,
    fmt_rounding,
    iterations_to,
    orders_of_convergence,
    relative_errors,
)
from ..results import Tol

ID = "C4"
FIGURE = "C4-follower-oracles.png"
TITLE = "Follower oracles with an indefinite state cost: GD and NG linear, QN quadratic, all stabilizing"
#: check-results (replication.results.Tol); keys not named (eigenvalues, values, spectral radii, the
#: backtracking steps, whose line-search tests carry the rounding of f in their slack and so decide
#: far from their edges) are headline numbers, to 1e-9, and counts exactly
TOLERANCES = {
    # errors and p.s.d.-order series over ||X+||: the absolute floor ROUNDING of the matrices compared
    "games.*.runs.*.gain_error": Tol(atol=ROUNDING),
    "games.*.runs.*.X_error": Tol(atol=ROUNDING),
    "games.*.runs.*.dX_min": Tol(atol=ROUNDING),
    "games.*.runs.*.dvalue": Tol(atol=ROUNDING),
    # the gradient followers' smallest increment is the violation the figure shows (a value); the
    # others' increments, the value decreases and the distances to the Riccati and scipy solutions
    # are rounding (|x| <= ROUNDING is the claim)
    "games.*.runs.gradient.*.min_dX": Tol(),
    "games.*.runs.*.min_dX": Tol(bound=ROUNDING),
    "games.*.runs.*.min_dvalue": Tol(bound=ROUNDING),
    "games.*.runs.*.final_vs_*": Tol(bound=ROUNDING),
    "games.*.riccati_vs_scipy": Tol(bound=ROUNDING),
    # Appendix B's step depends on ||U||, which falls to the residual tolerance 1e-12 relative, where its
    # floor leaves it known to 1e-3; the prediction averages log|1 - 2 eta lambda| over the fit's steps
    "games.*.runs.gradient.theory.step": Tol(rtol=1e-2),
    "games.*.runs.gradient.theory.predicted": Tol(rtol=1e-4),
    # fitted factors: log e_j is off by <= 1e-15/1e-11 = 1e-4 at the fit window's low end, the slope of
    # >= 40 points by < 1e-5; orders q_j (quasi-Newton, and natural gradient with m1 = 1) from errors
    # down to 4e-14 with a floor of 1e-15: 6 (a/e) / |log(e_j/e_(j-1))| <= 0.05
    "games.*.runs.*.orders": Tol(atol=0.05),
    "games.*.runs.quasi-newton.observed": Tol(atol=0.05),
    "games.zhang_case2.runs.natural-gradient.observed": Tol(atol=0.05),  # an order: m1 = 1
    "games.*.runs.*.observed": Tol(rtol=1e-5),
    "games.*.runs.*.fit_*": Tol(int_slack=1),  # an error within its rounding of a window end
    # the rows repeat numbers compared above under their own keys: the loosest of those
    "summary.observed_rate": Tol(rtol=1e-5, atol=0.05),
    "summary.predicted_rate": Tol(rtol=1e-4),
}
#: the figure's title
HEADLINE = (
    "C4: the follower's policy iterations at a leader policy L where the state cost Q − L'R2L "
    "is indefinite (L = L*): every iterate stabilizing, limit = the maximal Riccati solution X+;\n"
    "gradient and natural gradient linear, quasi-Newton quadratic; X_i decreases in the p.s.d. "
    "order for natural gradient and quasi-Newton, only the value f decreases for gradient"
)

#: (run key, method, step rule) of the four followers
FOLLOWERS = (
    ("gradient.backtracking", "gradient", "backtracking"),
    ("gradient.theory", "gradient", "theory"),
    ("natural-gradient", "natural-gradient", "backtracking"),
    ("quasi-newton", "quasi-newton", "backtracking"),
)
TOL = 1e-12
TOL_QUICK = 1e-9  # --quick: shorter gradient runs (the fits need errors down to about 1e-9 only)
MAX_ITER = 20_000
SEARCH = range(50)  # seeds tried for the random game
#: the random game's criteria: ``A - B2L*`` not Schur, and ``cond(R1 + B1'X+B1)`` at least this
MIN_CONDITION = 3.0
#: the iterations to this gain error are counted
GAIN_TOL = 1e-10

#: how each follower is drawn in the recording (the figure's colours; with m1 = 1 natural gradient and
#: quasi-Newton coincide, so the wider natural-gradient line stays visible under quasi-Newton's)
RUN_STYLE = {
    "gradient.backtracking": {"algorithm": "gradient", "label": "gradient, backtracking step"},
    "gradient.theory": {"algorithm": "gradient-appendix-b", "label": "gradient, Appendix B step"},
    "natural-gradient": {
        "algorithm": "natural-gradient",
        "label": "natural gradient (Thm 6.1)",
        "width": 4.0,
    },
    "quasi-newton": {"algorithm": "quasi-newton", "label": "quasi-Newton / Hewer (Thm 6.2)"},
}
#: how SUMMARY.md names each follower
SUMMARY_NAMES = {
    "gradient.backtracking": "gradient follower, backtracking step (default)",
    "gradient.theory": "gradient follower, Appendix B step (ERRATA 12)",
    "natural-gradient": "natural-gradient follower (Thm 6.1)",
    "quasi-newton": "quasi-Newton follower (Thm 6.2, Hewer)",
}
#: how the figure draws each follower
LOOK = {
    "gradient.backtracking": dict(plotting.STYLE["gradient"], label="gradient, backtracking step (default)"),
    "gradient.theory": dict(
        plotting.STYLE["gradient-appendix-b"], label="gradient, Appendix B step (ERRATA 12)"
    ),
    "natural-gradient": dict(plotting.STYLE["natural-gradient"], label="natural gradient (Thm 6.1)"),
    "quasi-newton": dict(plotting.STYLE["quasi-newton"], ls=":", label="quasi-Newton / Hewer (Thm 6.2)"),
}
#: the rates' note names each follower so
NOTE_NAMES = {
    "gradient.backtracking": "GD backtracking",
    "gradient.theory": "GD Appendix B",
    "natural-gradient": "NG",
    "quasi-newton": "QN",
}
#: gain errors below this are rounding: not drawn
FLOOR = 1e-16
#: series with fewer points carry markers
FEW_POINTS = 25
#: the dotted line of a predicted slope
SLOPE = {"ls": (0, (1, 1)), "lw": 0.9}


def _pick_random_game():
    """The first seed of :data:`SEARCH` meeting the criteria of the module docstring."""
    for seed in SEARCH:
        game = random_game(seed, 3, 2, 1, "nash", psd_q=False)
        gare = solve_gare(game)
        sol = solve_follower_riccati(game, gare.L)
        E = np.linalg.eigvalsh(game.R1 + game.B1.T @ sol.X @ game.B1)
        unstable = float(np.max(np.abs(np.linalg.eigvals(game.A - game.B2 @ gare.L)))) >= 1.0
        if unstable and E[-1] / E[0] >= MIN_CONDITION:
            return seed, game
    raise RuntimeError(f"no seed in {SEARCH} meets the C4 criteria")  # pragma: no cover


def _predicted_gradient_factor(E_eig, Y_eig, steps) -> float:
    """Geometric mean over ``steps`` of ``max_{i,k} |1 - 2 eta lambda_i(E+) lambda_k(Y+)|``."""
    prod = np.outer(E_eig, Y_eig).ravel()
    logs = [np.log(np.max(np.abs(1.0 - 2.0 * eta * prod))) for eta in steps]
    return float(np.exp(np.mean(logs)))


def _follow(ctx, name, game, L, method, step, key, exact, X_plus, X_scipy, E_eig, Y_eig) -> dict:
    """One follower from the default stabilizing start at ``L``, every iterate recorded.

    Parameters
    ----------
    ctx : replication.context.Context
    name : str
        The game's name in the results and the recording.
    game : lqgame.LQGame
    L : numpy.ndarray
        The leader's policy (``L*``).
    method, step : str
        The follower's method and step rule (:func:`lqgame.best_response`).
    key : str
        The run's key in :data:`FOLLOWERS`.
    exact : lqgame.riccati.FollowerRiccatiSolution
        The follower's Riccati solution at ``L`` (its gain ``K(L)``).
    X_plus, X_scipy : numpy.ndarray
        The maximal solution ``X+`` from lqgame and from scipy's DARE.
    E_eig, Y_eig : numpy.ndarray
        The eigenvalues of ``E+ = R1 + B1'X+B1`` and of the state covariance ``Y+``.

    Returns
    -------
    dict
        The run's series, its extremes and its rate (order or factor), observed and predicted.
    """
    obs = ctx.follower_observer(f"{name}.{key}", target=exact.K, **RUN_STYLE[key])
    its = []

    def callback(it):
        """Keep the iterate and record it."""
        its.append(it)
        obs(it)

    try:
        res = best_response(
            game,
            L,
            player="K",
            method=method,
            step_rule=step,
            tol=ctx.size(TOL, TOL_QUICK),
            max_iter=MAX_ITER,
            callback=callback,
        )
    finally:
        obs.close()
    scale = float(np.linalg.norm(X_plus, 2))
    f_plus = float(np.sum(X_plus * game.Sigma))
    Xs = [it.X for it in its]
    gain_error = relative_errors([it.gain for it in its], exact.K)
    out = {
        "method": method,
        "step_rule": step if method == "gradient" else None,
        "start": res.start,
        "converged": res.converged,
        "iterations": res.iterations,
        "reason": res.reason,
        "gain_error": gain_error,
        "X_error": relative_errors(Xs, X_plus),
        # lambda_min(X_{i-1} - X_i) >= 0: X_i non-increasing in the p.s.d. order
        "dX_min": [
            float(np.linalg.eigvalsh(0.5 * ((a - b) + (a - b).T))[0]) / scale for a, b in zip(Xs, Xs[1:])
        ],
        # f(M_{i-1}) - f(M_i) >= 0: the value decreases
        "dvalue": [(a.value - b.value) / abs(f_plus) for a, b in zip(its, its[1:])],
        "rho": [it.spectral_radius for it in its],
        "step": [it.step for it in its[1:]],
        "iterations_to_1e-10": iterations_to(gain_error, GAIN_TOL),
        "final_vs_riccati": float(np.linalg.norm(res.X - X_plus) / np.linalg.norm(X_plus)),
        "final_vs_scipy": float(np.linalg.norm(res.X - X_scipy) / np.linalg.norm(X_scipy)),
    }
    out["min_dX"] = min(out["dX_min"])
    out["min_dvalue"] = min(out["dvalue"])
    out["max_rho"] = max(out["rho"])
    if method == "quasi-newton" or (method == "natural-gradient" and len(E_eig) == 1):
        out["orders"] = orders_of_convergence(gain_error)
        out["predicted"] = 2.0  # order (with m1 = 1 natural gradient is this same Newton step)
        out["observed"] = out["orders"][-1] if out["orders"] else None
        out["rate_kind"] = "order"
    else:
        fit = contraction_factor(gain_error)
        out |= {
            "observed": fit["factor"],
            "fit_first": fit["first"],
            "fit_last": fit["last"],
            "rate_kind": "factor",
        }
        if method == "natural-gradient":
            out["predicted"] = float(1.0 - E_eig[0] / E_eig[-1])
        elif fit["first"] is not None:
            out["predicted"] = _predicted_gradient_factor(
                E_eig, Y_eig, out["step"][fit["first"] : fit["last"]]
            )
        else:  # pragma: no cover - every gradient run here is long enough for a fit
            out["predicted"] = None
    ctx.log(
        f"{name}, {key}: {res.iterations} iterations, converged={res.converged}, "
        f"min λmin(X_(i-1) - X_i)/‖X+‖ = {out['min_dX']:.2e}, observed {out['rate_kind']} {out['observed']}"
    )
    return out


def _game(ctx, name: str, game, seed) -> dict:
    """The four followers at ``L = L*`` of the game ``name``, beside the exact and scipy's solution.

    Returns the game's shape (and ``seed``, for the random game), the spectrum of ``Q - L*'R2L*``,
    the distances between the follower's Riccati solutions and the runs (:func:`_follow`).
    """
    gare = solve_gare(game)
    L = gare.L
    exact = solve_follower_riccati(game, L)
    A_L = game.A - game.B2 @ L
    Qt = game.Q - L.T @ game.R2 @ L
    # an independent solve of the follower's DARE (scipy's QZ solver, R1 > 0 here)
    X_scipy = sla.solve_discrete_are(A_L, game.B1, 0.5 * (Qt + Qt.T), game.R1)
    E_eig = np.linalg.eigvalsh(game.R1 + game.B1.T @ exact.X @ game.B1)
    Y_eig = np.linalg.eigvalsh(solve_state_lyapunov(A_L - game.B1 @ exact.K, game.Sigma))
    runs = {
        key: _follow(ctx, name, game, L, method, step, key, exact, exact.X, X_scipy, E_eig, Y_eig)
        for key, method, step in FOLLOWERS
    }
    return {
        "n": game.n,
        "m1": game.m1,
        "m2": game.m2,
        "seed": seed if name == "random_game" else None,
        "Qt_eigenvalues": np.linalg.eigvalsh(0.5 * (Qt + Qt.T)).tolist(),
        "A_L_spectral_radius": float(np.max(np.abs(np.linalg.eigvals(A_L)))),
        "E_eigenvalues": E_eig.tolist(),
        "riccati_vs_scipy": float(np.linalg.norm(exact.X - X_scipy) / np.linalg.norm(X_scipy)),
        "value": float(np.sum(exact.X * game.Sigma)),
        "runs": runs,
    }


def _rows(label: str, runs: dict, tol: float) -> list[dict]:
    """The SUMMARY rows of one game: each follower's rate and its p.s.d.-order and value extremes."""
    rows = []
    for key, _, _ in FOLLOWERS:
        r = runs[key]
        kind = "order" if r["rate_kind"] == "order" else "factor of ‖M_i − K(L)‖"
        rows.append(
            {
                "game": f"{label} at L = L*",
                "algorithm": SUMMARY_NAMES[key],
                "iterations": None,
                "predicted_rate": r["predicted"],
                "observed_rate": r["observed"],
                "note": (
                    f"{r['iterations']} follower iterations to residual {tol:g} "
                    f"(rates per follower iteration, {kind}); min λmin(X_(i−1) − X_i)/‖X+‖ = "
                    f"{fmt_rounding(r['min_dX'])}, "
                    f"min (f_(i−1) − f_i)/|f+| = {fmt_rounding(r['min_dvalue'])}, "
                    f"max ρ = {r['max_rho']:.4f}; "
                    f"‖X − X+‖/‖X+‖ = {fmt_rounding(r['final_vs_riccati'], 1e-13)}"
                ),
            }
        )
    return rows


def compute(ctx) -> dict:
    """The four followers on ``zhang_case2`` and on the random game, each at its ``L*``.

    Returns the numbers of ``results/C4.json``: per game its spectra and the followers' series and rates.
    """
    ctx.set_blueprint(blueprint)
    seed, rgame = _pick_random_game()
    cases = {"zhang_case2": examples.load("zhang_case2"), "random_game": rgame}
    tol = ctx.size(TOL, TOL_QUICK)
    games, summary = {}, []
    for name, game in cases.items():
        games[name] = _game(ctx, name, game, seed)
        label = "zhang_case2" if name == "zhang_case2" else f"random_game({seed}, 3, 2, 1), psd_q=False"
        summary += _rows(label, games[name]["runs"], tol)
    return {"tol": tol, "rounding": ROUNDING, "games": games, "summary": summary}


def blueprint(layout):
    """What ``recordings/C4.rrd`` shows on first open, beside the figure (timeline ``follower_iteration``).

    One row per game (zhang_case2, then the random game), as the figure's rows: the
    follower's gain error log10 ‖M_i − K(L)‖/‖K(L)‖ over iterations 0–10 (natural
    gradient's and quasi-Newton's handful of iterations: quadratic or fast linear,
    panels (a), (e)) and over all of the gradient followers' hundreds (linear), and the
    spectral radius of every follower iterate (< 1: stabilizing, panels (d), (h)).
    """
    rows = []
    for name, corner in (("zhang_case2", "RightBottom"), ("random_game", "RightTop")):
        runs = [f"{name}.{key}" for key, _, _ in FOLLOWERS]
        gain = layout.series_pair(
            "follower/log10_gain_error", runs, first=10, title=f"{name}: log10 ‖M_i − K(L)‖/‖K(L)‖"
        )
        rho = layout.series_view(
            "follower/spectral_radius",
            runs,
            title=f"{name}: spectral radius of A − B2L − B1M_i (< 1, the top)",
            y_range=(None, 1.0),
            legend=corner,
        )
        rows.append(layout.row(*gain, rho))
    return layout.blueprint(layout.column(*rows), timeline="follower_iteration")


# ------------------------------------------------------------------ figure
def _line(ax, x, y, key: str, **kwargs):
    """One follower's series in its look (:data:`LOOK`), quasi-Newton's wider (it may hide another)."""
    return plotting.series(
        ax, x, y, LOOK[key], few=FEW_POINTS, ms=4, lw=2.0 if key == "quasi-newton" else 1.5, **kwargs
    )


def _rate_line(key: str, r: dict) -> str:
    """A follower's observed rate against the predicted one, for the note of panel (a)."""
    if r["rate_kind"] == "order":
        obs = "—" if r["observed"] is None else f"{r['observed']:.2f}"
        return f"{NOTE_NAMES[key]}: order {obs} (predicted 2)"
    return f"{NOTE_NAMES[key]}: factor {r['observed']:.4f} (predicted {r['predicted']:.4f})"


def _gain_panel(ax, g: dict, head: str, letter: str) -> None:
    """(a), (e) The followers' gain errors, the predicted linear slopes and the rates."""
    runs = g["runs"]
    for key, r in runs.items():
        y = np.asarray(r["gain_error"], dtype=float)
        _line(
            ax,
            np.arange(len(y)),
            plotting.above(y, FLOOR),
            key,
            label=f"{LOOK[key]['label']}: {r['iterations']} it.",
        )
        if r["rate_kind"] == "factor" and r.get("fit_first") is not None and r["predicted"] is not None:
            j0 = r["fit_first"]
            plotting.slope(ax, j0, y[j0], r["predicted"], len(y), **SLOPE)
    plotting.proxy(ax, "predicted linear slopes", color=plotting.INK, **SLOPE)
    plotting.error_axis(ax, FLOOR, "‖M_i − K(L)‖_F / ‖K(L)‖_F (log scale)")
    plotting.iteration_axis(ax, "follower iteration i")
    ax.set_title(f"{head}\n({letter}) gain error", fontsize=9, loc="left")
    ax.legend(fontsize=6.5, loc="lower left")
    lines = [_rate_line(key, r) for key, r in runs.items()]
    if g["m1"] == 1:
        lines.append("m1 = 1: NG step = QN step (curves coincide)")
    plotting.note(ax, "\n".join(lines), loc="upper right", fontsize=6.8)


def _increment_panel(ax, runs: dict, key: str, rounding: float, *, legend: bool) -> None:
    """(b), (c), (f), (g) A p.s.d.-order or value increment per follower iteration, on the rounding band."""
    for k, r in runs.items():
        y = np.asarray(r[key], dtype=float)
        _line(ax, np.arange(1, len(y) + 1), y, k, label=LOOK[k]["label"])
    plotting.rounding_band(ax, rounding, label=legend)
    plotting.iteration_axis(ax, "follower iteration i")
    worst = "min_dX" if key == "dX_min" else "min_dvalue"
    plotting.note(
        ax,
        "min over i:\n"
        + "\n".join(f"{plotting.short(LOOK[k]['label'])}: {fmt_rounding(r[worst])}" for k, r in runs.items()),
        loc="upper right",
        fontsize=6.8,
    )


def _radius_panel(ax, g: dict, letter: str) -> None:
    """(d), (h) The spectral radius of every follower iterate, and where the limit lies."""
    runs = g["runs"]
    for key, r in runs.items():
        y = np.asarray(r["rho"], dtype=float)
        _line(ax, np.arange(len(y)), y, key, label=LOOK[key]["label"])
    ax.axhline(1.0, color=plotting.INK, ls=":", lw=0.9)
    lo = min(min(r["rho"]) for r in runs.values())
    ax.set_ylim(
        max(0.0, 1.0 - 2.2 * (1.0 - lo)), 1.0 + 0.1 * (1.0 - lo)
    )  # curves in the upper part, note below
    plotting.iteration_axis(ax, "follower iteration i")
    ax.set_ylabel("ρ(A − B2L − B1M_i)   (< 1: stabilizing)")
    ax.set_title(f"({letter}) every follower iterate is stabilizing", fontsize=9)
    stable = "unstable" if g["A_L_spectral_radius"] >= 1 else "stable"
    rhos = ", ".join(f"{r['max_rho']:.4f}" for r in runs.values())
    plotting.note(
        ax,
        (
            f"start M_0: {next(iter(runs.values()))['start']} gain (A − B2L* {stable})\nmax ρ: {rhos}"
            f"\nlimit vs maximal Riccati solution X+:\n‖X − X+‖/‖X+‖ ≤ "
            f"{max(r['final_vs_riccati'] for r in runs.values()):.1e} (lqgame), "
            f"{max(r['final_vs_scipy'] for r in runs.values()):.1e} (scipy DARE)"
        ),
        loc="lower right",
        fontsize=6.8,
    )


def _row(axes, name: str, g: dict, rounding: float, row: int) -> None:
    """One game's row of four panels."""
    qt = g["Qt_eigenvalues"]
    title = "zhang_case2" if name == "zhang_case2" else f"random_game(seed {g['seed']}, n=3, m1=2, m2=1)"
    head = (
        f"{title} at L = L*: λ(Q − L*'R2L*) from {qt[0]:.3g} to {qt[-1]:.3g}, "
        f"ρ(A − B2L*) = {g['A_L_spectral_radius']:.3f}"
    )
    _gain_panel(axes[0], g, head, "ae"[row])
    _increment_panel(axes[1], g["runs"], "dX_min", rounding, legend=True)
    axes[1].set_ylabel("λmin(X_(i−1) − X_i) / ‖X+‖   (≥ 0: X_i decreases)")
    axes[1].set_title(f"({'bf'[row]}) p.s.d. order of the value matrices", fontsize=9)
    axes[1].legend(fontsize=6.5, loc="lower right")
    _increment_panel(axes[2], g["runs"], "dvalue", rounding, legend=False)
    axes[2].set_ylabel("(f(M_(i−1), L) − f(M_i, L)) / |f+|   (≥ 0: f decreases)")
    axes[2].set_title(f"({'cg'[row]}) decrease of the follower's value", fontsize=9)
    _radius_panel(axes[3], g, "dh"[row])
    for a in axes:
        a.set_xlim(left=-0.3)


def plot(results: dict, path) -> None:
    """Draw ``C4-follower-oracles.png`` at ``path`` from ``C4.json`` as read back (``results``)."""
    fig, axes = plotting.figure(2, 4, width=19, height=9, title=HEADLINE)
    for row, (name, g) in enumerate(results["games"].items()):
        _row(axes[row], name, g, results["rounding"], row)
    plotting.save(fig, path)
