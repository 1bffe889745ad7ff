"""C1 and C2: the natural-gradient leader converges globally, sublinearly then linearly; the
quasi-Newton leader converges quadratically.

C1 (Algorithm 1, Section 5): from an admissible start, ``g(L*) - g(L_j)`` and
``||L_j - L*||`` go to zero; the key lemma gives the summability bound
``sum_j ||N_g(L_j)||^2 <= 4 sup_j lambda_max(O_j) (g(L*) - g(L_0)) / lambda_min(Sigma)``
(the theorem leaves its constant unnamed; derivation in :func:`replication.analysis.summability`).
C2 (Algorithm 2, Section 5.2): quasi-Newton converges quadratically (estimated
order of convergence ~2 on the last steps, a handful of iterations to 1e-10).

With ``m2 = 1`` the two leaders coincide at their default steps (ERRATA 8), so the
benchmark is ``ill_conditioned`` (``m2 = 2``, ``cond(O*) = 77``); the ensemble is 30
random Nash games with ``m2 >= 2`` (every other one with player 2's last input
rescaled, which leaves QN unchanged and spreads ``cond(O*)``), all from ``L0 = 0``.
"""

from __future__ import annotations

import numpy as np

from .. import plotting
from ..analysis import (
    ALGORITHM,
    ROUNDING,
    TOL_X,
    contraction_factor,
    equilibrium,
    iterations_to,
    orders_of_convergence,
    percentiles,
    relative_errors,
    summability,
)
from ..ensembles import leader_items, leader_runs, predicted_ng_factor
from ..results import Tol

ID = "C1-C2"
FIGURE = "C1-C2-ng-qn-convergence.png"
TITLE = "Natural-gradient (global, asymptotically linear) and quasi-Newton (quadratic) leaders"
CLAIMS = ("C1", "C2")
#: check-results (replication.results.Tol); every key not named is a headline number (the cost, the
#: predicted factor, the summability bound: to 1e-9) or an exact count
TOLERANCES = {
    # relative errors and gaps carry the absolute floor ROUNDING of the matrices they compare; above it
    # the runs' rounding accumulates relatively, j u kappa <= 2e-10 over 1445 steps (the default rtol)
    "benchmark.*.L_error": Tol(atol=ROUNDING),
    "benchmark.*.X_error": Tol(atol=ROUNDING),
    "benchmark.*.gap": Tol(atol=ROUNDING),
    "ensemble.bands.*": Tol(atol=ROUNDING),
    # q_j = log(e_(j+1)/e_j) / log(e_j/e_(j-1)) from errors e >= 1e-13 (orders_of_convergence): with an
    # absolute floor a of e, each log is off by a/e and q by about 6 (a/e) / |log(e_j/e_(j-1))|. The
    # benchmark's gains have a ~ n u kappa = 1e-15 (kappa ~ 1.3 at rho(A - BK*) = 0.48): natural
    # gradient (e >= 7e-9, log ratio 0.013) 1e-4, quasi-Newton (e >= 6e-13, log ratio >= 10) 1e-3;
    # the ensemble's games (kappa <= 10, e down to 1e-13, log ratios >= 1) up to 0.1, which still
    # tells the quadratic order 2 from 1 and 3
    "benchmark.natural-gradient.orders": Tol(atol=1e-4),
    "benchmark.quasi-newton.orders": Tol(atol=1e-3),
    "ensemble.members.qn_orders": Tol(atol=0.1),
    # a least-squares slope of log e_j over the window 1e-11 <= e_j <= 1e-4 (contraction_factor): log e_j
    # is off by at most 1e-15/1e-11 = 1e-4 at the window's low end, the slope of 700 points by < 1e-7;
    # an ensemble game's window may hold 3 points (5e-5)
    "benchmark.natural-gradient.observed_factor": Tol(rtol=1e-6),
    "ensemble.members.ng_observed_factor": Tol(rtol=1e-4),
    # the window's ends are where e_j crosses 1e-11 and 1e-4: an e_j within its rounding (1e-4 relative
    # at 1e-11) of an end moves that end by one iterate
    "benchmark.*.fit_*": Tol(int_slack=1),
    # the rows repeat numbers compared above under their own keys; the rates: the loosest of those
    "summary.observed_rate": Tol(rtol=1e-6, atol=1e-3),
}
#: the figure's title (a template: :meth:`str.format` fills in the numbers of the run)
HEADLINE = (
    "C1–C2: the natural-gradient leader converges globally (sublinear, then linear), "
    "the quasi-Newton leader quadratically\n"
    "game '{game}' (m2 = 2, cond(O*) = {cond:.0f}) and "
    "{size} random Nash games "
    "({admissible} with L0 = 0 admissible); L leads, exact follower, L0 = 0"
)
GAME = "ill_conditioned"
UPDATES = ("natural-gradient", "quasi-newton")
#: the key of each update in the ensemble's table
SHORT = {"natural-gradient": "ng", "quasi-newton": "qn"}
MAX_ITER = 20_000
#: relative errors below this are rounding: not drawn
FLOOR = 1e-15


def _benchmark_run(ctx, game, gare, update: str) -> dict:
    """One leader on the benchmark game from ``L0 = 0``: errors, gaps, orders, the summability bound.

    Parameters
    ----------
    ctx : replication.context.Context
    game : lqgame.LQGame
    gare : lqgame.GARESolution
        The game's GARE solution (``X*``, ``L*``, ``g(L*)``).
    update : str
        ``"natural-gradient"`` or ``"quasi-newton"``.

    Returns
    -------
    dict
        The run's series and, for natural gradient, its fitted linear factor.
    """
    res = ctx.solve(GAME, f"{GAME}.{update}", gare=gare, leader="L", update=update, max_iter=MAX_ITER)
    h = res.history
    L_err = relative_errors([it.L for it in h], gare.L)
    X_err = relative_errors([it.X for it in h], gare.X)
    run = {
        "converged": res.converged,
        "iterations": res.iterations,
        "iterations_to_tol": iterations_to(X_err, TOL_X),
        "L_error": L_err,
        "X_error": X_err,
        "gap": [(gare.value - it.value) / abs(gare.value) for it in h],
        "orders": orders_of_convergence(L_err),
    }
    lam_sigma = float(np.linalg.eigvalsh(game.Sigma)[0])
    s = summability(
        [it.natural_gradient_norm for it in h], [it.O_max for it in h], gare.value - h[0].value, lam_sigma
    )
    run |= {"cumulative": s["cumulative"], "bound": s["bound"], "bound_ratio": s["ratio"]}
    if update == "natural-gradient":
        fit = contraction_factor(L_err)
        run |= {"observed_factor": fit["factor"], "fit_first": fit["first"], "fit_last": fit["last"]}
    ctx.log(f"{GAME}.{update}: {res.iterations} iterations, converged={res.converged}")
    return run


def _benchmark_rows(bench: dict, gare, predicted: float) -> list[dict]:
    """The SUMMARY rows of the benchmark game: natural gradient's factor, quasi-Newton's order."""
    ng, qn = bench["natural-gradient"], bench["quasi-newton"]
    return [
        {
            "game": GAME,
            "algorithm": ALGORITHM["natural-gradient"],
            "iterations": ng["iterations_to_tol"],
            "cost": gare.value,
            "predicted_rate": predicted,
            "observed_rate": ng["observed_factor"],
            "note": "linear factor of ‖L_j − L*‖: predicted 1 − λmin(O*)/λmax(O*)",
        },
        {
            "game": GAME,
            "algorithm": ALGORITHM["quasi-newton"],
            "iterations": qn["iterations_to_tol"],
            "cost": gare.value,
            "predicted_rate": 2.0,
            "observed_rate": qn["orders"][-1] if qn["orders"] else None,
            "note": "order of convergence of ‖L_j − L*‖ (last estimate)",
        },
    ]


def _member_row(m: dict) -> dict:
    """One ensemble game's row: its shape, and per leader whether ``L0 = 0`` was admissible and how it ran.

    Parameters
    ----------
    m : dict
        What :func:`replication.ensembles.leader_runs` returned for the game.

    Returns
    -------
    dict
    """
    row = {k: m[k] for k in ("seed", "n", "m1", "m2", "scale", "cond_O", "cost", "predicted_ng_factor")}
    for update, key in SHORT.items():
        r = m["runs"][update]
        row[f"{key}_admissible"] = r["admissible"]
        if not r["admissible"]:
            continue
        s = summability(r["natural_gradient_norm"], r["O_max"], r["gap"][0], r["lambda_min_Sigma"])
        row |= {
            f"{key}_converged": r["converged"],
            f"{key}_iterations": r["iterations"],
            f"{key}_iterations_to_tol": r["iterations_to_tol"],
            f"{key}_bound_ratio": s["ratio"],
        }
        if key == "ng":
            row["ng_observed_factor"] = r["observed_factor"]
        else:
            row["qn_orders"] = r["orders"]
    return row


def _ensemble(ctx) -> tuple[list[dict], dict]:
    """The random Nash ensemble shared with C9: both leaders per game, each run recorded.

    Returns
    -------
    table : list of dict
        One row per game (:func:`_member_row`).
    bands : dict
        Per update, the 10th, 50th and 90th percentiles of ``||L_j - L*||/||L*||`` over the games.
    """
    members = ctx.map(leader_runs, leader_items(ctx), desc="random Nash games (m2 >= 2), NG and QN leaders")
    table, curves = [], {u: [] for u in UPDATES}
    for i, m in enumerate(members):
        for update, hist in m["histories"].items():
            ctx.record_history(
                f"ensemble-{i:02d}.{update}",
                hist,
                m["gare"],
                policies=False,
                algorithm=update,
                label=f"game {i:02d}",
                width=1.0,
            )
        for update in UPDATES:
            if m["runs"][update]["admissible"]:
                curves[update].append(m["runs"][update]["L_error"])
        table.append(_member_row(m))
    return table, {u: percentiles(curves[u]) for u in UPDATES if curves[u]}


def _ensemble_rows(table: list[dict]) -> list[dict]:
    """The SUMMARY rows of the ensemble: median iterations per leader, how many games ran and converged."""
    rows = []
    for update, key in SHORT.items():
        its = [r[f"{key}_iterations_to_tol"] for r in table if r.get(f"{key}_iterations_to_tol") is not None]
        ran = [r for r in table if r[f"{key}_admissible"]]
        note = (
            f"{len(ran)} of {len(table)} with L0 = 0 admissible, {sum(r[f'{key}_converged'] for r in ran)} "
            f"of them converged; iterations min–max {min(its)}–{max(its)}"
        )
        if key == "ng":
            note += f"; max Σ‖N_g‖²/bound = {max(r[f'{key}_bound_ratio'] for r in ran):.3f}"
        rows.append(
            {
                "game": f"random Nash ensemble, m2 ≥ 2 ({len(ran)} games, median)",
                "algorithm": ALGORITHM[update],
                "iterations": float(np.median(its)),
                "cost": None,
                "note": note,
            }
        )
    return rows


def compute(ctx) -> dict:
    """Both leaders on the benchmark game and on the random Nash ensemble, from ``L0 = 0``.

    Returns the numbers of ``results/C1-C2.json``: the benchmark's runs, the ensemble's table and
    bands, the summary.
    """
    ctx.set_blueprint(blueprint)
    game, gare, O_star = equilibrium(GAME)
    lam = np.linalg.eigvalsh(O_star)
    predicted = predicted_ng_factor(O_star, 1.0 / (2.0 * lam[-1]))
    bench = {update: _benchmark_run(ctx, game, gare, update) for update in UPDATES}
    table, bands = _ensemble(ctx)
    return {
        "game": GAME,
        "cost": gare.value,
        "O_eigenvalues": lam.tolist(),
        "predicted_ng_factor": predicted,
        "tol_X": TOL_X,
        "benchmark": bench,
        "ensemble": {"members": table, "bands": bands, "size": len(table)},
        "summary": _benchmark_rows(bench, gare, predicted) + _ensemble_rows(table),
    }


def blueprint(layout):
    """What ``recordings/C1-C2.rrd`` shows on first open, beside the figure.

    Tab "benchmark" (in front): log10 ‖X_j − X*‖/‖X*‖ and log10 |f_j − f*| of the
    benchmark game's natural-gradient and quasi-Newton runs, over iterations 0–10
    (quasi-Newton's few iterations span a part of the panel: panel (a)'s quadratic
    drop) and over all of natural gradient's iterations (its linear tail), with the
    closed-loop eigenvalues of both runs' iterates at the right. Tab "ensemble":
    the same error for every random Nash game, one panel per algorithm (panel (b)).
    """
    head = [f"{GAME}.{u}" for u in UPDATES]
    count = len(layout.runs.select("ensemble-*.natural-gradient"))
    bench = layout.row(
        layout.grid(
            *layout.series_pair("log10_error_X", head, first=10),
            *layout.series_pair("log10_gap", head, first=10),
            columns=2,
        ),
        layout.eigenvalue_view(head),
        shares=[3, 2],
        name=f"benchmark '{GAME}': natural gradient vs quasi-Newton",
    )
    ensemble = layout.row(
        layout.series_view(
            "log10_error_X",
            ["ensemble-*.natural-gradient"],
            title="natural gradient: log10 ‖X_j − X*‖/‖X*‖, every game",
            legend=False,
        ),
        layout.series_view(
            "log10_error_X",
            ["ensemble-*.quasi-newton"],
            first=10,
            title="quasi-Newton: log10 ‖X_j − X*‖/‖X*‖, iterations 0–10",
            legend=False,
        ),
        name=f"ensemble: {count} random Nash games (m2 ≥ 2)",
    )
    return layout.tabs(bench, ensemble)


def _admissible(results) -> int:
    """How many ensemble games admit ``L0 = 0`` for the natural-gradient leader."""
    return sum(bool(m["ng_admissible"]) for m in results["ensemble"]["members"])


def _benchmark_panel(ax, results: dict) -> None:
    """(a) The benchmark's errors and gaps per iteration, with natural gradient's predicted slope."""
    bench = results["benchmark"]
    for update, r in bench.items():
        st = plotting.STYLE[update]
        x = np.arange(len(r["L_error"]))
        plotting.series(
            ax, x, plotting.above(r["L_error"], FLOOR), st, ms=4, label=f"{st['label']}: ‖L_j − L*‖/‖L*‖"
        )
        plotting.series(
            ax,
            x,
            plotting.above(r["gap"], FLOOR),
            st,
            ls=":",
            ms=3,
            label=f"{st['label']}: (g(L*) − g(L_j))/|g(L*)|",
        )
    ng = bench["natural-gradient"]
    if ng["observed_factor"] is not None:
        j0 = ng["fit_first"]
        factor = results["predicted_ng_factor"]
        plotting.slope(
            ax,
            j0,
            ng["L_error"][j0],
            factor,
            len(ng["L_error"]),
            ls="--",
            lw=0.9,
            label=f"predicted slope {factor:.5f}^j",
        )
    plotting.error_axis(ax, FLOOR, f"relative error (log scale; < {FLOOR:g} not drawn)")
    plotting.iteration_axis(ax)
    ax.set_title(
        f"(a) benchmark game: NG stops after {ng['iterations']} iterations, "
        f"QN after {bench['quasi-newton']['iterations']}"
    )
    ax.legend(fontsize=6.5, loc="lower left")


def _ensemble_panel(ax, results: dict) -> None:
    """(b) The ensemble's median error and its 10-90 % band per leader (clipped at the floor)."""
    for update, band in results["ensemble"]["bands"].items():
        st = plotting.STYLE[update]
        lo, mid, hi = (np.maximum(band[p], FLOOR) for p in ("p10", "p50", "p90"))
        plotting.band(
            ax,
            np.arange(len(band["p50"])),
            lo,
            mid,
            hi,
            color=st["color"],
            label=f"{st['label']}: median, 10–90 %",
        )
    plotting.error_axis(ax, FLOOR, "‖L_j − L*‖/‖L*‖ (log scale)")
    plotting.iteration_axis(ax)
    ax.set_title(f"(b) {_admissible(results)} random Nash games (m2 ≥ 2), from L0 = 0")
    ax.legend(fontsize=7, loc="upper right")
    plotting.note(
        ax, "a run that stopped keeps its last error\nin the band (it has converged)", loc="lower left"
    )


def _orders_panel(ax, results: dict) -> None:
    """(c) Estimated orders of convergence: about 2 for quasi-Newton, 1 for natural gradient."""
    qn_color = plotting.STYLE["quasi-newton"]["color"]
    for m in results["ensemble"]["members"]:
        q = m.get("qn_orders") or []
        ax.plot(np.arange(1, len(q) + 1), q, color=qn_color, alpha=0.25, lw=0.8)
    bench = results["benchmark"]
    q = bench["quasi-newton"]["orders"]
    ax.plot(
        np.arange(1, len(q) + 1), q, color=qn_color, marker="s", lw=2, label="quasi-Newton, benchmark game"
    )
    plotting.proxy(ax, "quasi-Newton, each ensemble game", color=qn_color, alpha=0.4)
    q = bench["natural-gradient"]["orders"]
    ng_color = plotting.STYLE["natural-gradient"]["color"]
    ax.plot(np.arange(1, len(q) + 1), q, color=ng_color, lw=1, label="natural gradient, benchmark game")
    ax.axhline(2.0, color=plotting.INK, ls="--", lw=0.8)
    ax.axhline(1.0, color=plotting.INK, ls=":", lw=0.8)
    plotting.iteration_axis(ax)
    ax.set_ylim(0, 3)
    ax.set_ylabel("estimated order q_j = log(e(j+1)/e(j)) / log(e(j)/e(j−1))")
    ax.set_title("(c) order of convergence: 2 for quasi-Newton (C2), 1 for natural gradient")
    ax.legend(fontsize=7, loc="upper right")
    plotting.note(ax, "e_j = ‖L_j − L*‖/‖L*‖; estimates use e_j > 1e-13 only", loc="lower right")


def _summability_panel(ax, results: dict) -> None:
    """(d) The cumulative sum of ``||N_g(L_j)||^2`` against C1's bound, and the ensemble's worst ratio."""
    r = results["benchmark"]["natural-gradient"]
    st = plotting.STYLE["natural-gradient"]
    ax.plot(
        np.arange(len(r["cumulative"])), r["cumulative"], color=st["color"], label=f"{st['label']}, benchmark"
    )
    ax.axhline(
        r["bound"],
        color=plotting.INK,
        ls="--",
        lw=0.9,
        label="bound 4·sup λmax(O_j)·(g(L*) − g(L_0))/λmin(Σ)",
    )
    plotting.iteration_axis(ax)
    ax.set_ylabel("Σ_{i ≤ j} ‖N_g(L_i)‖²")
    ax.set_ylim(bottom=0)
    ax.set_title("(d) C1's summability bound, NG step 1/(2λmax(O_j))")
    ax.legend(fontsize=7, loc="lower left")
    ratios = [
        m["ng_bound_ratio"] for m in results["ensemble"]["members"] if m.get("ng_bound_ratio") is not None
    ]
    plotting.note(
        ax,
        f"benchmark: sum/bound = {r['bound_ratio']:.3f}\nensemble (NG): max sum/bound = {max(ratios):.3f}",
        loc="lower right",
    )


def plot(results: dict, path) -> None:
    """Draw ``C1-C2-ng-qn-convergence.png`` at ``path`` from ``C1-C2.json`` as read back (``results``)."""
    lam = results["O_eigenvalues"]
    title = HEADLINE.format(
        game=results["game"],
        cond=lam[-1] / lam[0],
        size=results["ensemble"]["size"],
        admissible=_admissible(results),
    )
    fig, axes = plotting.figure(2, 2, width=12, height=8.2, title=title)
    _benchmark_panel(axes[0, 0], results)
    _ensemble_panel(axes[0, 1], results)
    _orders_panel(axes[1, 0], results)
    _summability_panel(axes[1, 1], results)
    for a in axes.flat:
        a.set_xlim(left=-0.3)
    plotting.save(fig, path)
