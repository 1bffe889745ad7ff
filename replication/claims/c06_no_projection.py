"""C6: no assumption ``Q - L*'R2L* > 0`` and no projection (contribution 1, Section 7).

Zhang, Yang and Başar's nested gradient methods project the leader's iterate onto
``Omega = {L : Q - L'R2L >= zeta I}`` and assume ``Q - L*'R2L* > 0``, so that the equilibrium
lies in ``Omega`` for a small ``zeta``. The paper drops both. On Zhang et al.'s two
simulation cases the figure runs, from ``L0 = 0``:

- the projection-free natural-gradient (Algorithm 1) and quasi-Newton (Algorithm 2)
  leaders at their default steps (``m2 = 1``: the two coincide, ERRATA 8);
- Zhang et al.'s projected nested gradient, ``L <- P_Omega(L + eta 2 V Y)`` with the exact
  follower and a backtracking step (``update="projected-gradient"``), with
  ``zeta = 1e-3 lambda_min(Q)`` (1e-3 on case 1, 1e-5 on case 2);
- the same gradient leader without the projection (``update="gradient"``).

With ``--quick`` the gradient baselines run only where they show something: the projected
one on case 2.

On case 1 ``Q - L*'R2L*`` is positive definite (smallest eigenvalue 0.874), the projection
is never active and every method reaches ``C* = Tr(X*Sigma)``. On case 2 it is indefinite
(-1.1e-3): ``L*`` lies outside every ``Omega``, the projected baseline stops on the boundary of
``Omega`` at a cost below ``C*`` (the library says so in ``Result.reason``), and the
projection-free leaders reach ``C*`` with ``lambda_min(Q - L_j'R2L_j)`` crossing zero.
Each case's equilibrium cost is computed in the run from lqgame's GARE solution and,
independently, from ``scipy.linalg.solve_discrete_are`` on the stacked GARE
(``B = [B1 B2]``, ``R = blkdiag(R1, -R2)``, ERRATA 4); the 7-digit values this project
reported before (1.2972297 and 0.3434659) are listed beside them as reference constants.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from lqgame import examples, solve_gare

from .. import plotting
from ..analysis import ALGORITHM, ROUNDING, TOL_X, fmt_rounding, iterations_to, relative_errors
from ..results import Tol

ID = "C6"
FIGURE = "C6-no-projection.png"
TITLE = "No projection and no Q − L*'R2L* ≻ 0: Zhang et al.'s two cases, projection-free vs projected leaders"
#: check-results (replication.results.Tol); keys not named (costs, scipy's cost, the per-iterate costs,
#: the line searches' steps, whose tests carry the rounding of f in their slack) are headline numbers,
#: to 1e-9, and counts exactly
TOLERANCES = {
    # errors and gaps relative to L*, X* and C*: the absolute floor ROUNDING of the matrices compared;
    # lambda_min(Q - L_j'R2L_j) of an O(1) matrix: the same floor
    "cases.*.runs.*.L_error": Tol(atol=ROUNDING),
    "cases.*.runs.*.X_error": Tol(atol=ROUNDING),
    "cases.*.runs.*.gap": Tol(atol=ROUNDING),
    "cases.*.runs.*.margin": Tol(atol=ROUNDING),
    "cases.*.runs.*.min_margin": Tol(atol=ROUNDING),
    # where the projected baseline stops short of C* its final gap is the finding (a value); the
    # projection-free leaders end at C* (their gap is rounding, |x| <= ROUNDING), as does scipy's cost
    "cases.*.runs.projected-gradient.final_gap": Tol(atol=ROUNDING),
    "cases.*.runs.*.final_gap": Tol(bound=ROUNDING),
    "cases.*.cost_difference_scipy": Tol(bound=ROUNDING),
}
#: the figure's title
HEADLINE = (
    "C6: Zhang, Yang and Başar's cases 1 and 2 from L0 = 0: the projection-free leaders reach "
    "the equilibrium cost C* also on case 2, where Q − L*'R2L* is indefinite\n"
    "and L* lies outside every projection set Ω = {L : Q − L'R2L ⪰ ζI}; "
    "there the projected nested gradient stops on the boundary of Ω, short of C*"
)
CASES = ("zhang_case1", "zhang_case2")
UPDATES = ("natural-gradient", "quasi-newton", "projected-gradient", "gradient")
#: Tr(X* Sigma) of the two cases as this project first reported them (7 digits), for comparison
REFERENCE_COST = {"zhang_case1": 1.2972297, "zhang_case2": 0.3434659}
ZETA_FRACTION = 1e-3  # zeta = ZETA_FRACTION * lambda_min(Q)
MAX_ITER = 10_000
#: line widths in the recording: the coinciding natural-gradient and quasi-Newton runs (m2 = 1) both visible
RUN_WIDTH = {"natural-gradient": 4.5, "quasi-newton": 2.0, "projected-gradient": 3.0, "gradient": 1.5}
#: relative errors below this are rounding: not drawn
FLOOR = 1e-16
GAP_FLOOR = 1e-14  # cost gaps below this are rounding: not drawn
#: line weights and drawing order (zorder): the projected baseline on top of the plain gradient it follows
LW = {"natural-gradient": 2.6, "quasi-newton": 1.4, "projected-gradient": 2.2, "gradient": 1.2}
Z = {"natural-gradient": 3, "quasi-newton": 4, "projected-gradient": 5, "gradient": 2}


def _scipy_cost(game) -> float:
    """``Tr(X Sigma)`` from scipy's direct solve of the stacked GARE (no lqgame code involved)."""
    B = np.hstack([game.B1, game.B2])
    R = sla.block_diag(game.R1, -game.R2)
    X = sla.solve_discrete_are(game.A, B, game.Q, R)
    return float(np.sum(X * game.Sigma))


def _run(ctx, name: str, game, gare, update: str, zeta: float) -> dict:
    """One leader from ``L0 = 0`` on one case, every iterate recorded: costs, errors, ``Q - L_j'R2L_j``.

    Parameters
    ----------
    ctx : replication.context.Context
    name : str
        The case (a bundled example).
    game : lqgame.LQGame
    gare : lqgame.GARESolution
    update : str
        One of :data:`UPDATES`.
    zeta : float
        The projection set's margin (used by ``"projected-gradient"`` only).

    Returns
    -------
    dict
    """
    opts = {"zeta": zeta} if update == "projected-gradient" else {}
    res = ctx.solve(
        name,
        f"{name}.{update}",
        gare=gare,
        width=RUN_WIDTH[update],
        leader="L",
        update=update,
        max_iter=MAX_ITER,
        **opts,
    )
    h = res.history
    X_err = relative_errors([it.X for it in h], gare.X)
    margin = [float(np.linalg.eigvalsh(game.Q - it.L.T @ game.R2 @ it.L)[0]) for it in h]
    ctx.log(
        f"{name}, {update}: {res.iterations} iterations, C(K, L) = {res.value:.9g} (C* = "
        f"{gare.value:.9g}); {res.reason[:90]}"
    )
    return {
        "converged": res.converged,
        "iterations": res.iterations,
        "reason": res.reason,
        "iterations_to_tol": iterations_to(X_err, TOL_X),
        "cost": [it.value for it in h],
        "gap": [(gare.value - it.value) / gare.value for it in h],
        "L_error": relative_errors([it.L for it in h], gare.L),
        "X_error": X_err,
        "margin": margin,
        "final_gap": (gare.value - res.value) / gare.value,
        "min_margin": min(margin),
        "steps": [it.step for it in h[1:]],
    }


def _rows(name: str, case: dict) -> list[dict]:
    """The SUMMARY rows of one case: each leader's final gap and smallest ``lambda_min(Q - L_j'R2L_j)``."""
    rows = []
    for update, r in case["runs"].items():
        what = ALGORITHM[update] + (f", ζ = {case['zeta']:.0e}" if update == "projected-gradient" else "")
        boundary = update == "projected-gradient" and "projection is active" in r["reason"]
        rows.append(
            {
                "game": name,
                "algorithm": what,
                "iterations": r["iterations_to_tol"],
                "cost": case["cost"],
                "note": (
                    f"{r['iterations']} iterations; (C* − C(K_j, L_j))/C* at the end "
                    f"{fmt_rounding(r['final_gap'], 1e-13)}; "
                    f"min λmin(Q − L_j'R2L_j) = {r['min_margin']:.3g} "
                    f"(at L*: {case['Lstar_margin']:.3g})"
                    + ("; stopped on the boundary of Ω" if boundary else "")
                ),
            }
        )
    return rows


def compute(ctx) -> dict:
    """The projection-free and the projected leaders on Zhang et al.'s two cases.

    Returns the numbers of ``results/C6.json``: per case its costs (lqgame, scipy, reported), ``zeta``
    and the runs.
    """
    ctx.set_blueprint(blueprint)
    cases, summary = {}, []
    for name in CASES:
        game = examples.load(name)
        gare = solve_gare(game)
        zeta = ZETA_FRACTION * float(np.linalg.eigvalsh(game.Q)[0])
        updates = ctx.size(UPDATES, UPDATES[:3] if name == "zhang_case2" else UPDATES[:2])
        runs = {update: _run(ctx, name, game, gare, update, zeta) for update in updates}
        scipy_cost = _scipy_cost(game)
        cases[name] = {
            "cost": gare.value,
            "cost_scipy": scipy_cost,
            "cost_reference": REFERENCE_COST[name],
            "cost_difference_scipy": abs(gare.value - scipy_cost) / gare.value,
            "Sigma_diagonal": np.diag(game.Sigma).tolist(),
            "zeta": zeta,
            "Lstar_margin": float(np.linalg.eigvalsh(game.Q - gare.L.T @ game.R2 @ gare.L)[0]),
            "runs": runs,
        }
        summary += _rows(name, cases[name])
    return {"cases": cases, "zeta_fraction": ZETA_FRACTION, "summary": summary}


def blueprint(layout):
    """What ``recordings/C6.rrd`` shows on first open, beside the figure.

    One row per case (as the figure's rows): log10 |C(K_j, L_j) − C*| of the four
    leaders over iterations 0–10 (the projection-free leaders' few iterations) and
    over all iterations (the projected baseline's hundreds: on case 2 it levels off
    above C*, panel (d)), and log10 ‖X_j − X*‖/‖X*‖ over all iterations (panels (c),
    (f)). Tab "eigenvalues": the closed-loop eigenvalues of each case's
    natural-gradient and projected runs.
    """
    rows = []
    for name in CASES:
        runs = [f"{name}.{u}" for u in UPDATES]
        gap = layout.series_pair("log10_gap", runs, first=10, title=f"'{name}': log10 |C(K_j, L_j) − C*|")
        err = layout.series_view(
            "log10_error_X", runs, title=f"'{name}': log10 ‖X_j − X*‖/‖X*‖, all iterations"
        )
        rows.append(layout.row(*gap, err))
    eig = layout.row(
        *[
            layout.eigenvalue_view(
                [f"{name}.natural-gradient", f"{name}.projected-gradient"],
                title=f"'{name}': closed-loop eigenvalues, natural gradient and projected gradient",
            )
            for name in CASES
        ],
        name="eigenvalues",
    )
    return layout.tabs(layout.column(*rows, name="cost gap and error: projection-free vs projected"), eig)


# ------------------------------------------------------------------ figure
def _label(update, zeta=None):
    """An update's legend entry; the projected baseline's names its ``zeta``."""
    if update == "gradient":
        return "plain gradient, no projection"
    if update == "projected-gradient":
        return f"projected nested gradient (Zhang et al.), ζ = {zeta:.0e}"
    return plotting.STYLE[update]["label"]


def _lines(ax, c: dict, series, label) -> None:
    """One series of every run of a case per leader iteration, in its weight and drawing order."""
    for update, r in c["runs"].items():
        y = series(r)
        plotting.series(
            ax,
            np.arange(len(y)),
            y,
            plotting.STYLE[update],
            ms=5,
            lw=LW[update],
            zorder=Z[update],
            label=label(update, r),
        )


def _cost_panel(ax, c: dict, name: str, letter: str) -> None:
    """(a), (d) The relative cost gap to ``C*``, and ``C*`` from lqgame, scipy and the earlier report."""
    _lines(
        ax,
        c,
        lambda r: plotting.above(np.abs(np.asarray(r["gap"], dtype=float)), GAP_FLOOR),
        lambda u, r: f"{_label(u, c['zeta'])}: {r['iterations']} it.",
    )
    plotting.error_axis(
        ax, GAP_FLOOR / 10, f"(C* − C(K(L_j), L_j)) / C*   (log scale; < {GAP_FLOOR:g} not drawn)"
    )
    plotting.iteration_axis(ax)
    ax.set_title(f"({letter}) '{name}': cost C(K(L_j), L_j) → C*", fontsize=9)
    ax.legend(fontsize=6.5, loc="lower left", title="m2 = 1: NG and QN coincide", title_fontsize=6.5)
    pg = c["runs"].get("projected-gradient")
    ends = "" if pg is None else f"\nprojected baseline ends at gap {fmt_rounding(pg['final_gap'], 1e-13, 3)}"
    plotting.note(
        ax,
        (
            f"C* = Tr(X*Σ), Σ = {c['Sigma_diagonal'][0]:g} I:\n"
            f"  {c['cost']:.10f} (lqgame GARE, this run)\n"
            f"  {c['cost_scipy']:.10f} (scipy solve_discrete_are)\n"
            f"  {c['cost_reference']:.7f} (reported before, 7 digits)" + ends
        ),
        loc="upper right",
        fontsize=7,
    )


def _margin_panel(ax, c: dict, letter: str) -> None:
    """(b), (e) ``lambda_min(Q - L_j'R2L_j)`` against ``zeta`` (the edge of ``Omega``) and its value at L*."""
    _lines(ax, c, lambda r: np.asarray(r["margin"], dtype=float), lambda u, r: _label(u, c["zeta"]))
    ax.axhline(
        c["Lstar_margin"], color=plotting.INK, ls="--", lw=0.8, label=f"at L*: {c['Lstar_margin']:.3g}"
    )
    ax.axhline(
        c["zeta"],
        color=plotting.STYLE["projected-gradient"]["color"],
        ls=":",
        lw=1.0,
        label=f"ζ (edge of Ω) = {c['zeta']:.0e}",
    )
    ax.axhline(0.0, color=plotting.GREY["marker"], lw=0.6)
    plotting.iteration_axis(ax)
    outside = c["Lstar_margin"] <= c["zeta"]
    if outside:  # symlog so that zeta, 0 and lambda_min at L* are told apart
        ax.set_yscale("symlog", linthresh=c["zeta"] / 10)
    ax.set_ylabel(
        "λmin(Q − L_j'R2L_j)" + (f"   (symlog scale, linear below {c['zeta'] / 10:g})" if outside else "")
    )
    ax.set_title(f"({letter}) smallest eigenvalue of the follower's state cost", fontsize=9)
    ax.legend(fontsize=6.5, loc="upper right")
    verdict = (
        "L* outside every Ω (λmin < 0): the projected\nbaseline is held at λmin = ζ, "
        "the projection-free\nleaders cross 0 to L*"
        if outside
        else "L* inside Ω: the projection never acts"
    )
    plotting.note(ax, verdict, loc="center right" if outside else "lower left", fontsize=7)


def _policy_panel(ax, c: dict, letter: str) -> None:
    """(c), (f) The leader's distance to ``L*``, and where the projected baseline stopped."""
    _lines(
        ax,
        c,
        lambda r: plotting.above(np.asarray(r["L_error"], dtype=float), FLOOR),
        lambda u, r: _label(u, c["zeta"]),
    )
    plotting.error_axis(ax, FLOOR, "‖L_j − L*‖_F / ‖L*‖_F (log scale)")
    plotting.iteration_axis(ax)
    ax.set_title(f"({letter}) distance of the leader's policy to L*", fontsize=9)
    pg = c["runs"].get("projected-gradient")
    if pg is not None:
        short = "projected baseline: " + (
            "stopped on the boundary of Ω, not a\nstationary point of g"
            if "projection is active" in pg["reason"]
            else "projection inactive, reaches L*"
        )
        plotting.note(
            ax, f"{short}\n(final ‖L − L*‖/‖L*‖ = {pg['L_error'][-1]:.2g})", loc="lower left", fontsize=7
        )


def plot(results: dict, path) -> None:
    """Draw ``C6-no-projection.png`` at ``path`` from ``C6.json`` as read back (``results``)."""
    fig, axes = plotting.figure(2, 3, width=16, height=9, title=HEADLINE)
    for row, (name, c) in enumerate(results["cases"].items()):
        _cost_panel(axes[row, 0], c, name, "ad"[row])
        _margin_panel(axes[row, 1], c, "be"[row])
        _policy_panel(axes[row, 2], c, "cf"[row])
        for a in axes[row]:
            a.set_xlim(-0.3, max(a.get_xlim()[1], 10.0))  # (--quick has only 3-iteration runs on case 1)
    plotting.save(fig, path)
