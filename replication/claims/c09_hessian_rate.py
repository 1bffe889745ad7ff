"""C9: the Hessian of g at L* (Appendix A) and the natural-gradient leader's local linear rate.

Appendix A (corrected in ERRATA 16): ``d^2 g(L*)[E, E] = -2 <O* E, E Y*>``. Since
``grad g = 2 V Y`` vanishes at ``L*``, this says ``dV(L*)[E] = -O* E``: the natural
gradient ``2V`` is the gradient in the metric ``Y``, and in that metric the Hessian is
``-2 O*``. The natural-gradient update ``L + 2 eta V`` therefore maps the error
``E = L - L*`` to ``(I - 2 eta O*) E + O(||E||^2)``: the predicted asymptotic contraction
factor of ``||L_j - L*||`` is ``max_i |1 - 2 eta lambda_i(O*)|``, which at the default step
``eta = 1/(2 lambda_max(O*))`` is ``1 - lambda_min(O*)/lambda_max(O*)``. The paper states the
Hessian but not this rate; this figure derives it, checks the derivation's two steps
(the Hessian and the linearization of V) by finite differences, and compares the
predicted factor with the observed one: on ``ill_conditioned`` from ``L0 = 0`` (default
step), near ``L*`` for several fixed steps (the prediction must follow the step), and on
the random Nash ensemble shared with C1-C2.
"""

from __future__ import annotations

import numpy as np

from lqgame import palette, solve_follower_riccati
from lqgame.linalg import solve_state_lyapunov

from .. import plotting
from ..analysis import ALGORITHM, ROUNDING, contraction_factor, equilibrium, relative_errors
from ..ensembles import (
    g_value,
    hessian_check,
    leader_items,
    leader_runs,
    linearization_check,
    predicted_ng_factor,
)
from ..results import Tol

ID = "C9"
FIGURE = "C9-hessian-rate.png"
TITLE = "Hessian of g at L* (finite differences) and the natural-gradient leader's local rate"
#: check-results (replication.results.Tol); keys not named (the Hessian formula's values, O*'s
#: eigenvalues, predicted factors) are headline numbers, to 1e-9; counts exactly. The finite
#: differences' error model: g = Tr(X Sigma) carries a relative floor e_g ~ n u kappa = 1e-15 and is
#: |g| = 5.9 on the benchmark game
TOLERANCES = {
    # Hessian: the Richardson combination of second differences at h and h/2, h = 1e-3 (ensembles.
    # hessian_check), has rounding <= 22 e_g |g| / h^2 = 1.3e-7 and truncation O(h^4) ~ 1e-12; over
    # |formula| >= 0.36 that is < 1e-6 relative (the random games' ratios |g|/|formula| up to ~100: 1e-5)
    "checks.hessian.finite_difference": Tol(rtol=1e-6),
    "checks.hessian.relative_difference": Tol(bound=1e-6),
    "ensemble.members.hessian_max_relative_difference": Tol(bound=1e-5),
    # gradient: central first differences at h = 1e-6: rounding e_g |g| / h = 6e-9 absolute, over
    # |formula| >= 3e-3 below 1e-5 relative
    "checks.gradient.finite_difference": Tol(atol=1e-8),
    "checks.gradient.relative_difference": Tol(bound=1e-5),
    # dV[E] by central differences at h = 1e-5 where V ~ 0: rounding 1e-15 / h = 1e-10, truncation
    # h^2 |V'''| ~ 1e-10, over ||O* E|| >= 7e-3: below 1e-6
    "checks.linearization_residuals": Tol(bound=1e-6),
    # errors: the absolute floor ROUNDING of the gains
    "*.L_error": Tol(atol=ROUNDING),
    # fitted factors (as in C1-C2): the benchmark's long windows to 1e-6, an ensemble game's window of
    # as few as 3 points to 1e-4, and the largest difference from the prediction with it
    "default.observed": Tol(rtol=1e-6),
    "near.observed": Tol(rtol=1e-6),
    "summary.observed_rate": Tol(rtol=1e-6),
    "ensemble.members.observed": Tol(rtol=1e-4),
    "ensemble.max_abs_difference": Tol(atol=1e-4),
    "default.fit_*": Tol(int_slack=1),  # an error within its rounding of a window end
}
#: the figure's title (a template: :meth:`str.format` fills in the numbers of the run)
HEADLINE = (
    "C9: the Hessian of g at L* (Appendix A, corrected) predicts "
    "the natural-gradient leader's linear rate "
    "— game '{game}' (m2 = 2) and random Nash games (m2 ≥ 2)"
)
GAME = "ill_conditioned"
#: fixed steps eta = c / (2 lambda_max(O*)); the last is the optimal 2/(1 + r), r = lambda_min/lambda_max
STEP_FRACTIONS = (0.5, 1.0, 1.5)
START_OFFSET = 1e-3  # ||L_0 - L*|| / ||L*|| for the runs near L*
FIT_FROM = 50  # iterations discarded before fitting the factor (the fast modes die first)
#: the default-step run's budget (as C1-C2's, so the run is shared)
MAX_ITER = 20_000
#: the runs near L*: their budget (--quick: the second)
NEAR_BUDGET = (300, 120)
#: random directions per finite-difference check (--quick: the second)
CHECKS = {"hessian": (12, 4), "gradient": (6, 2), "linearization": (6, 2)}
#: the central differences' step of the gradient check, relative to max(1, ||L||)
GRADIENT_STEP = 1e-6
#: panel (b): the colour of each fixed step's run, in the order of the steps
NEAR_COLORS = tuple(palette.HUES[h] for h in ("blue", "red", "green", "purple"))


def _gradient_check(game, L, rng, count) -> list[dict]:
    """``d/dt g(L + tE)`` by central differences vs ``<2 V Y, E>`` at a non-stationary ``L``."""
    sol = solve_follower_riccati(game, L)
    A_cl = game.A - game.B1 @ sol.K - game.B2 @ L
    V = -game.R2 @ L - game.B2.T @ sol.X @ A_cl
    Y = solve_state_lyapunov(A_cl, game.Sigma)
    grad = 2.0 * V @ Y
    h = GRADIENT_STEP * max(1.0, float(np.linalg.norm(L)))
    out = []
    for _ in range(count):
        E = rng.standard_normal(L.shape)
        E /= np.linalg.norm(E)
        fd = (g_value(game, L + h * E) - g_value(game, L - h * E)) / (2 * h)
        formula = float(np.sum(grad * E))
        out.append(
            {
                "finite_difference": fd,
                "formula": formula,
                "relative_difference": abs(fd - formula) / max(abs(formula), 1e-300),
            }
        )
    return out


def _default(ctx, gare, O, lam) -> dict:
    """Natural gradient from ``L0 = 0`` at the default step: its fitted factor against the prediction."""
    res = ctx.solve(
        GAME,
        f"{GAME}.natural-gradient",
        gare=gare,
        label="from L0 = 0, default step",
        leader="L",
        update="natural-gradient",
        max_iter=MAX_ITER,
    )
    L_err = relative_errors([it.L for it in res.history], gare.L)
    fit = contraction_factor(L_err)
    default = {
        "iterations": res.iterations,
        "converged": res.converged,
        "predicted": predicted_ng_factor(O, 1.0 / (2.0 * lam[-1])),
        "observed": fit["factor"],
        "fit_first": fit["first"],
        "fit_last": fit["last"],
        "L_error": L_err,
    }
    ctx.log(f"default step from L0 = 0: predicted {default['predicted']:.6f}, observed {fit['factor']:.6f}")
    return default


def _near(ctx, game, gare, O, lam, rng) -> list[dict]:
    """Natural gradient at fixed steps from one start near ``L*``: each factor against the prediction.

    Parameters
    ----------
    ctx : replication.context.Context
    game : lqgame.LQGame
    gare : lqgame.GARESolution
    O, lam : numpy.ndarray
        ``O*`` and its eigenvalues (ascending).
    rng : numpy.random.Generator
        Draws the start's direction.

    Returns
    -------
    list of dict
        Per step ``eta = c / (2 lambda_max(O*))``: the predicted and the fitted factor, the errors.
    """
    E = rng.standard_normal(gare.L.shape)
    L0 = gare.L + START_OFFSET * np.linalg.norm(gare.L) * E / np.linalg.norm(E)
    budget = ctx.size(*NEAR_BUDGET)
    near = []
    fractions = STEP_FRACTIONS + (2.0 / (1.0 + float(lam[0] / lam[-1])),)
    shades = palette.shades("natural-gradient", len(fractions))  # lighter: smaller step
    for c, shade in zip(fractions, shades):
        eta = c / (2.0 * lam[-1])
        run = ctx.solve(
            game,
            f"near-Lstar.c{c:.4f}",
            gare=gare,
            label=f"η = {c:.4g}/(2λmax(O*))",
            color=shade,
            leader="L",
            update="natural-gradient",
            step=eta,
            init=L0,
            max_iter=budget,
            policies=False,
        )
        err = relative_errors([it.L for it in run.history], gare.L)
        j = np.arange(FIT_FROM, len(err))
        observed = float(np.exp(np.polyfit(j, np.log(np.asarray(err)[j]), 1)[0]))
        near.append(
            {
                "c": c,
                "eta": eta,
                "predicted": predicted_ng_factor(O, eta),
                "observed": observed,
                "iterations": run.iterations,
                "reason": run.reason,
                "L_error": err,
            }
        )
        ctx.log(
            f"near L*, eta = {c:.4f}/(2 lmax(O*)): predicted {near[-1]['predicted']:.6f}, "
            f"observed {observed:.6f}"
        )
    return near


def _ensemble(ctx) -> list[dict]:
    """The random Nash ensemble shared with C1-C2: each game's predicted and observed factor."""
    members = ctx.map(leader_runs, leader_items(ctx), desc="random Nash games (m2 >= 2), NG and QN leaders")
    ens = []
    for i, m in enumerate(members):
        ng = m["runs"]["natural-gradient"]
        if m["histories"].get("natural-gradient") is not None:
            ctx.record_history(
                f"ensemble-{i:02d}.natural-gradient",
                m["histories"]["natural-gradient"],
                m["gare"],
                policies=False,
                algorithm="natural-gradient",
                label=f"game {i:02d}",
                width=1.0,
            )
        ens.append(
            {
                "seed": m["seed"],
                "cond_O": m["cond_O"],
                "predicted": m["predicted_ng_factor"],
                "admissible": ng["admissible"],
                "observed": ng.get("observed_factor") if ng["admissible"] else None,
                "hessian_max_relative_difference": max(h["relative_difference"] for h in m["hessian"]),
            }
        )
    return ens


def _rows(gare, checks: dict, default: dict, near: list[dict], ens: list[dict], worst: float) -> list[dict]:
    """The SUMMARY rows: the default step's factor, each fixed step's near ``L*``, the ensemble's worst."""
    hess_worst = max(h["relative_difference"] for h in checks["hessian"])
    rows = [
        {
            "game": GAME,
            "algorithm": ALGORITHM["natural-gradient"] + ", default step",
            "iterations": None,
            "cost": gare.value,
            "predicted_rate": default["predicted"],
            "observed_rate": default["observed"],
            "note": f"‖L_j − L*‖ factor 1 − λmin(O*)/λmax(O*); Hessian formula vs finite differences: "
            f"max relative difference {hess_worst:.1e}",
        },
    ]
    for n in near:
        rows.append(
            {
                "game": GAME + " (start near L*)",
                "algorithm": f"natural gradient (L leads), fixed η = {n['c']:.3g}/(2λmax(O*))",
                "predicted_rate": n["predicted"],
                "observed_rate": n["observed"],
                "note": "max_i |1 − 2ηλ_i(O*)|",
            }
        )
    fitted = sum(e["observed"] is not None for e in ens)
    rows.append(
        {
            "game": f"random Nash ensemble, m2 ≥ 2 (n = {len(ens)})",
            "algorithm": ALGORITHM["natural-gradient"] + ", default step",
            "note": f"max |observed − predicted| = {worst:.1e} over the {fitted} games with an "
            f"admissible L0 = 0 and enough iterations for a fit",
        }
    )
    return rows


def compute(ctx) -> dict:
    """The Hessian's finite-difference checks, and the factors from ``L0 = 0``, near ``L*``, on the ensemble.

    Returns the numbers of ``results/C9.json``.
    """
    ctx.set_blueprint(blueprint)
    game, gare, O = equilibrium(GAME)
    lam = np.linalg.eigvalsh(O)
    rng = ctx.rng("directions")
    checks = {
        "hessian": hessian_check(game, gare, rng, count=ctx.size(*CHECKS["hessian"])),
        "gradient": _gradient_check(game, 0.5 * gare.L, rng, count=ctx.size(*CHECKS["gradient"])),
        "linearization_residuals": linearization_check(
            game, gare, rng, count=ctx.size(*CHECKS["linearization"])
        ),
    }
    default = _default(ctx, gare, O, lam)
    near = _near(ctx, game, gare, O, lam, rng)
    ens = _ensemble(ctx)
    worst = max(abs(e["observed"] - e["predicted"]) for e in ens if e["observed"] is not None)
    return {
        "game": GAME,
        "O_eigenvalues": lam.tolist(),
        "ratio": float(lam[0] / lam[-1]),
        "checks": checks,
        "default": default,
        "near": near,
        "start_offset": START_OFFSET,
        "fit_from": FIT_FROM,
        "ensemble": {"members": ens, "max_abs_difference": worst},
        "summary": _rows(gare, checks, default, near, ens, worst),
    }


def blueprint(layout):
    """What ``recordings/C9.rrd`` shows on first open, beside the figure.

    Tab "near L*" (in front, panel (b)): log10 ‖X_j − X*‖/‖X*‖ of the four fixed-step
    runs started 1e-3 from L* (lighter: smaller step; straight lines whose slopes are
    the factors the Hessian predicts, max_i |1 − 2ηλ_i(O*)|), and of the default run
    from L0 = 0 (linear at the predicted factor 1 − λmin/λmax after its first
    iterations). Tab "ensemble": the default run on every random Nash game (panel (c)'s
    observed factors are these slopes).
    """
    near = layout.row(
        layout.series_view(
            "log10_error_X", ["near-Lstar.*"], title="start 1e-3 from L*, fixed steps: log10 ‖X_j − X*‖/‖X*‖"
        ),
        layout.series_view(
            "log10_error_X",
            [f"{GAME}.natural-gradient"],
            title="from L0 = 0, default step: log10 ‖X_j − X*‖/‖X*‖",
        ),
        name=f"'{GAME}': natural gradient near L* and from L0 = 0",
    )
    count = len(layout.runs.select("ensemble-*"))
    ensemble = layout.series_view(
        "log10_error_X",
        ["ensemble-*"],
        title=f"natural gradient on {count} random Nash games: log10 ‖X_j − X*‖/‖X*‖",
        legend=False,
    )
    return layout.tabs(near, ensemble)


def _hessian_panel(ax, results: dict) -> None:
    """(a) The Hessian formula against its finite differences, and the other checks' worst differences."""
    h = results["checks"]["hessian"]
    x = np.array([c["formula"] for c in h])
    y = np.array([c["finite_difference"] for c in h])
    lim = [1.1 * min(x.min(), y.min()), 0]
    ax.plot(lim, lim, color=plotting.GREY["guide"], lw=0.8, label="y = x")
    ax.scatter(
        x,
        y,
        color=plotting.STYLE["natural-gradient"]["color"],
        zorder=3,
        label=f"{len(h)} random unit directions E",
    )
    ax.set_xlabel("formula  −2⟨O*E, E Y*⟩")
    ax.set_ylabel("finite difference  d²/dt² g(L* + tE) at t = 0")
    ax.set_title("(a) second derivative of g at L*: formula vs finite differences")
    ax.legend(loc="upper left", fontsize=7)
    lin = results["checks"]["linearization_residuals"]
    grad = results["checks"]["gradient"]
    plotting.note(
        ax,
        (
            f"max relative difference {max(c['relative_difference'] for c in h):.1e}\n"
            f"(Richardson-extrapolated central differences)\n"
            f"linearization ‖dV[E] + O*E‖/‖O*E‖ ≤ {max(lin):.1e}\n"
            f"gradient 2VY vs finite differences ≤ {max(c['relative_difference'] for c in grad):.1e}"
        ),
        loc="lower right",
    )


def _near_panel(ax, results: dict) -> None:
    """(b) The errors of the fixed-step runs near ``L*``, each beside its predicted slope."""
    for n, col in zip(results["near"], NEAR_COLORS):
        err = np.asarray(n["L_error"])
        ax.plot(
            np.arange(len(err)),
            err,
            color=col,
            lw=1.6,
            label=f"η = {n['c']:.3f}/(2λmax): predicted {n['predicted']:.5f}, observed {n['observed']:.5f}",
        )
        j0 = results["fit_from"]
        plotting.slope(ax, j0, err[j0], n["predicted"], len(err), ls=":", lw=0.9)
    plotting.proxy(ax, "predicted slope max_i |1 − 2ηλ_i(O*)|", color=plotting.INK, ls=":", lw=0.9)
    ax.set_yscale("log")
    ax.set_xlabel("leader iteration j")
    ax.set_ylabel("‖L_j − L*‖ / ‖L*‖ (log scale)")
    ax.set_title(f"(b) fixed steps η, start ‖L_0 − L*‖/‖L*‖ = {results['start_offset']:g}")
    ax.legend(fontsize=6.5, loc="lower left")
    lam = results["O_eigenvalues"]
    plotting.note(
        ax,
        (
            "derivation: ∇²g(L*)[E,E] = −2⟨O*E, EY*⟩  ⇒  V(L*+E) ≈ −O*E\n"
            "⇒ NG step L + 2ηV maps E ↦ (I − 2ηO*)E\n"
            "⇒ factor max_i |1 − 2η λ_i(O*)|;  at η = 1/(2λmax(O*)): 1 − λmin/λmax\n"
            f"here λ(O*) = {lam[0]:.4g}, {lam[-1]:.4g};  1 − λmin/λmax = {1 - results['ratio']:.5f}"
        ),
        loc="upper right",
        fontsize=6.8,
    )


def _ensemble_panel(ax, results: dict) -> None:
    """(c) Observed against predicted factors on the ensemble and on the benchmark game."""
    ens = [e for e in results["ensemble"]["members"] if e["observed"] is not None]
    ax.plot([0, 1], [0, 1], color=plotting.GREY["guide"], lw=0.8, label="observed = predicted")
    ax.scatter(
        np.array([e["predicted"] for e in ens]),
        np.array([e["observed"] for e in ens]),
        color=plotting.STYLE["natural-gradient"]["color"],
        s=18,
        zorder=3,
        label=f"random Nash games (n = {len(ens)}), default step, from L0 = 0",
    )
    d = results["default"]
    ax.scatter(
        [d["predicted"]],
        [d["observed"]],
        marker="*",
        s=160,
        color=plotting.STYLE["quasi-newton"]["color"],
        zorder=4,
        label=f"'{results['game']}', default step: {d['observed']:.5f}",
    )
    ax.set_xlim(0, 1.02)
    ax.set_ylim(0, 1.02)
    ax.set_aspect("equal")
    ax.set_xlabel("predicted factor 1 − λmin(O*)/λmax(O*)")
    ax.set_ylabel("observed factor of ‖L_j − L*‖ (fit, errors 1e-11 … 1e-4)")
    ax.set_title("(c) observed vs predicted contraction factor")
    ax.legend(fontsize=7, loc="upper left")
    members = results["ensemble"]["members"]
    inadmissible = sum(not e["admissible"] for e in members)
    fast = sum(e["admissible"] and e["observed"] is None for e in members)
    lines = [f"max |observed − predicted| = {results['ensemble']['max_abs_difference']:.1e}"]
    if inadmissible:
        lines.append(f"{inadmissible} of {len(members)} games left out: L0 = 0 not admissible")
    if fast:
        lines.append(f"{fast} left out: converged too fast for a fit (< 3 errors in 1e-11 … 1e-4)")
    plotting.note(ax, "\n".join(lines), loc="lower right")


def plot(results: dict, path) -> None:
    """Draw ``C9-hessian-rate.png`` at ``path`` from ``C9.json`` as read back (``results``)."""
    fig, axes = plotting.figure(1, 3, width=15, height=5.2, title=HEADLINE.format(game=results["game"]))
    _hessian_panel(axes[0, 0], results)
    _near_panel(axes[0, 1], results)
    _ensemble_panel(axes[0, 2], results)
    plotting.save(fig, path)
