"""C8: the plain gradient leader has no p.s.d. monotonicity (Section 7).

Section 7 says the proof technique of Algorithms 1-2, the monotonicity ``X_{j-1} <= X_j`` of
the value matrices in the p.s.d. order (ERRATA 9), does not carry over to the plain
gradient leader ``L + eta 2 V Y``: a gradient step raises the value ``g(L) = Tr(X Sigma)`` but
need not raise ``X`` in every direction. The paper states it without an example; this
figure gives one.

The game is the bundled example ``c8_gradient_counterexample``: the first seed of the
seeded search :func:`first_counterexample` over ``lqgame.random_game(seed, n=3, m1=1, m2=2,
"nash")``, ``seed = 0, 1, ...`` (provenance in ``lqgame/examples/README.md``). From
``L0 = 0``, the gradient leader (``update="gradient"``, the library's backtracking line
search, which enforces a rising value) has ``lambda_min(X_1 - X_0) = -1.8e-3 ||X*||`` while
``g(L_1) > g(L_0)``; the natural-gradient and quasi-Newton leaders from the same start stay
monotone. The same gradient leader on the search's first 20 games shows how common this is.
"""

from __future__ import annotations

import numpy as np

from lqgame import AssumptionError, NotStabilizingError, assumption_report, examples, solve

from .. import plotting
from ..analysis import ALGORITHM, ROUNDING, TOL_X, fmt_power, fmt_rounding, iterations_to, relative_errors
from ..results import Tol

ID = "C8"
FIGURE = "C8-gradient-not-monotone.png"
TITLE = "The plain gradient leader breaks p.s.d. monotonicity while its value rises; NG and QN do not"
#: check-results (replication.results.Tol); keys not named (values, steps, the violation
#: min_j lambda_min(X_j - X_(j-1)) of the gradient leader) are headline numbers, to 1e-9; counts exactly
TOLERANCES = {
    # the p.s.d.-order and value-increment series over ||X*|| and |g*|, their smallest values, the gaps
    # and the spectrum of the worst step's increment: the absolute floor ROUNDING of the value matrices
    # (at the floor for the monotone leaders; the gradient leader's violation is far above it)
    "*.dX_min": Tol(atol=ROUNDING),
    "*.dvalue": Tol(atol=ROUNDING),
    "*.min_dX": Tol(atol=ROUNDING),
    "*.min_dvalue": Tol(atol=ROUNDING),
    "*.gap_min": Tol(atol=ROUNDING),
    "*.step_j_*": Tol(atol=ROUNDING),
}
#: the figure's title (a template: :meth:`str.format` fills in the numbers of the run)
HEADLINE = (
    "C8: on '{game}' (Nash, n = 3, m1 = 1, m2 = 2, from L0 = 0) "
    "the plain gradient leader's value rises at every step,\n"
    "but its value matrix X_j does not increase in the p.s.d. order; "
    "the natural-gradient and quasi-Newton leaders' does (the key lemma of Algorithms 1-2)"
)
GAME = "c8_gradient_counterexample"
UPDATES = ("gradient", "natural-gradient", "quasi-newton")
SHAPE = (3, 1, 2)
#: the search's acceptance: a violation of this size (relative to ||X*||_2), values rising to rounding
VIOLATION = 1e-3
MAX_ITER = 20_000
#: the search family's first games, run with the gradient leader (--quick: the second)
SEARCH_SIZE = (20, 4)
#: a game whose worst increment is below -BROKEN ||X*|| breaks monotonicity (the regression test's threshold)
BROKEN = 1e-6
#: a series carries about this many markers at most
MARKERS = 30


def monotone_stats(history, X_star, value_star) -> dict:
    """``lambda_min(X_j - X_{j-1}) / ||X*||_2`` and ``(g(L_j) - g(L_{j-1})) / |g*|`` along a history."""
    scale = float(np.linalg.norm(X_star, 2))
    Xs = [np.asarray(it.X) for it in history]
    dX = [float(np.linalg.eigvalsh(0.5 * ((b - a) + (b - a).T))[0]) / scale for a, b in zip(Xs, Xs[1:])]
    dg = [(b.value - a.value) / abs(value_star) for a, b in zip(history, history[1:])]
    return {
        "dX_min": dX,
        "dvalue": dg,
        "min_dX": min(dX) if dX else None,
        "min_dvalue": min(dg) if dg else None,
        # where monotonicity breaks; None where no increment is below rounding (the minimum of a
        # monotone run's increments is at the floor, and where it falls is decided by rounding)
        "argmin_dX": int(np.argmin(dX)) + 1 if dX and min(dX) < -ROUNDING else None,
    }


def gradient_member(seed: int) -> dict:
    """One game of the search: the gradient leader from ``L0 = 0`` (runs in a worker)."""
    from lqgame.generate import random_game

    game = random_game(seed, *SHAPE, "nash")
    report = assumption_report(game)
    try:
        res = solve(game, leader="L", update="gradient", max_iter=MAX_ITER)
    except (AssumptionError, NotStabilizingError) as exc:
        return {"seed": seed, "admissible": False, "reason": type(exc).__name__}
    stats = monotone_stats(res.history, report.gare.X, report.gare.value)
    return {
        "seed": seed,
        "admissible": True,
        "converged": res.converged,
        "iterations": res.iterations,
        "min_dX": stats["min_dX"],
        "min_dvalue": stats["min_dvalue"],
        "argmin_dX": stats["argmin_dX"],
    }


def first_counterexample(seeds=range(100)):
    """The documented search: the first seed whose game meets the acceptance of the module docstring.

    Accepted: ``L0 = 0`` admissible; the gradient leader from it converges with
    ``min_j lambda_min(X_j - X_{j-1}) < -VIOLATION ||X*||_2`` and every value increment
    ``>= -ROUNDING |g*|``; the natural-gradient and quasi-Newton leaders from it converge with
    every ``lambda_min(X_j - X_{j-1}) >= -ROUNDING ||X*||_2``. Returns ``(seed, game)``.
    """
    from lqgame.generate import random_game

    for seed in seeds:
        game = random_game(seed, *SHAPE, "nash")
        gare = assumption_report(game).gare
        try:
            runs = {u: solve(game, leader="L", update=u, max_iter=MAX_ITER) for u in UPDATES}
        except (AssumptionError, NotStabilizingError):
            continue
        st = {u: monotone_stats(r.history, gare.X, gare.value) for u, r in runs.items()}
        if (
            all(r.converged for r in runs.values())
            and st["gradient"]["min_dX"] < -VIOLATION
            and st["gradient"]["min_dvalue"] >= -ROUNDING
            and all(st[u]["min_dX"] >= -ROUNDING for u in ("natural-gradient", "quasi-newton"))
        ):
            return seed, game
    raise LookupError(f"no counterexample among the seeds {seeds}")


def _runs(ctx, gare) -> tuple[dict, dict, list[dict]]:
    """The three leaders from ``L0 = 0`` on the bundled game, every iterate recorded.

    Returns
    -------
    runs : dict
        Per update its values, p.s.d.-order increments (:func:`monotone_stats`) and steps.
    histories : dict
        Per update its ``Result.history``.
    summary : list of dict
        One SUMMARY row per leader.
    """
    runs, histories, summary = {}, {}, []
    for update in UPDATES:
        res = ctx.solve(GAME, f"{GAME}.{update}", gare=gare, leader="L", update=update, max_iter=MAX_ITER)
        h = histories[update] = res.history
        X_err = relative_errors([it.X for it in h], gare.X)
        r = runs[update] = {
            "converged": res.converged,
            "iterations": res.iterations,
            "iterations_to_tol": iterations_to(X_err, TOL_X),
            "value": [it.value for it in h],
            **monotone_stats(h, gare.X, gare.value),
            "gap_min": min(float(np.linalg.eigvalsh(gare.X - it.X)[0]) for it in h)
            / float(np.linalg.norm(gare.X, 2)),
            "steps": [it.step for it in h[1:]],
        }
        ctx.log(
            f"{update}: {res.iterations} iterations, min λmin(X_j − X_(j−1))/‖X*‖ = {r['min_dX']:.3e} "
            f"(j = {r['argmin_dX']}), min value increment {r['min_dvalue']:.2e}"
        )
        summary.append(
            {
                "game": GAME,
                "algorithm": ALGORITHM[update],
                "iterations": r["iterations_to_tol"],
                "cost": gare.value,
                "note": (
                    f"min_j λmin(X_j − X_(j−1))/‖X*‖ = {fmt_rounding(r['min_dX'])}"
                    + (f" (at j = {r['argmin_dX']})" if r["min_dX"] < -ROUNDING else "")
                    + f"; min_j (g(L_j) − g(L_(j−1)))/|g*| = {fmt_rounding(r['min_dvalue'])}"
                ),
            }
        )
    return runs, histories, summary


def _search(ctx) -> tuple[list[dict], dict]:
    """The gradient leader on the search family's first games: how often monotonicity breaks.

    Returns
    -------
    members : list of dict
        One :func:`gradient_member` per seed.
    row : dict
        The SUMMARY row.
    """
    seeds = list(range(ctx.size(*SEARCH_SIZE)))
    members = ctx.map(gradient_member, seeds, desc="search family, gradient leader")
    ran = [m for m in members if m["admissible"]]
    broken = [m for m in ran if m["min_dX"] < -BROKEN]
    rising = [m for m in ran if m["min_dvalue"] >= -ROUNDING]
    row = {
        "game": f"random_game(seed, {SHAPE[0]}, {SHAPE[1]}, {SHAPE[2]}), seeds 0–{seeds[-1]}",
        "algorithm": ALGORITHM["gradient"],
        "note": (
            f"{len(ran)} of {len(members)} with L0 = 0 admissible; {len(broken)} of them break "
            f"p.s.d. monotonicity (λmin(X_j − X_(j−1)) < −{fmt_power(BROKEN)}‖X*‖), values rise in "
            f"{len(rising)}"
        ),
    }
    return members, row


def compute(ctx) -> dict:
    """The three leaders on the counterexample, the spectrum of its worst step, and the search family.

    Returns the numbers of ``results/C8.json``.
    """
    ctx.set_blueprint(blueprint)
    report = assumption_report(examples.load(GAME))
    gare = report.gare
    runs, histories, summary = _runs(ctx, gare)
    # the spectrum of X_j - X_{j-1} at the gradient leader's worst step, for every leader
    j = runs["gradient"]["argmin_dX"]
    scale = float(np.linalg.norm(gare.X, 2))
    for update, r in runs.items():
        h = histories[update]
        if j is not None and j < len(h):
            D = h[j].X - h[j - 1].X
            r["step_j_eigenvalues"] = (np.linalg.eigvalsh(0.5 * (D + D.T)) / scale).tolist()
            r["step_j_value"] = (h[j].value - h[j - 1].value) / abs(gare.value)
    members, row = _search(ctx)
    ran = [m for m in members if m["admissible"]]
    return {
        "game": GAME,
        "cost": gare.value,
        "point": report.point,
        "rounding": ROUNDING,
        "violation": VIOLATION,
        "worst_gradient_step": j,
        "runs": runs,
        "summary": summary + [row],
        "ensemble": {
            "shape": list(SHAPE),
            "members": members,
            "admissible": len(ran),
            "broken": sum(m["min_dX"] < -BROKEN for m in ran),
            "rising": sum(m["min_dvalue"] >= -ROUNDING for m in ran),
        },
    }


def blueprint(layout):
    """What ``recordings/C8.rrd`` shows on first open, beside the figure.

    λmin(X_j − X_{j−1}) of the three leaders over iterations 0–10 (the plain
    gradient's dips below 0 at j = 1: its X_j does not increase, panel (a)) and over
    all of its iterations; the value g(L_j) = f(K_j, L_j), which rises for all
    three (panel (b)), over the same ranges; the closed-loop eigenvalues of the
    three runs at the right.
    """
    runs = [f"{GAME}.{u}" for u in UPDATES]
    grid = layout.grid(
        *layout.series_pair("dX_min", runs, first=10, title="λmin(X_j − X_{j−1}) (< 0: X_j not increasing)"),
        *layout.series_pair("value", runs, first=10, title="value g(L_j) = f(K_j, L_j) (rises)"),
        columns=2,
    )
    return layout.row(grid, layout.eigenvalue_view(runs), shares=[3, 2])


# ------------------------------------------------------------------ figure
def _lines(ax, runs: dict, key: str, label, offset: int = 0) -> None:
    """One series of each leader per iteration from ``offset``, with at most about :data:`MARKERS` markers."""
    for update, r in runs.items():
        y = np.asarray(r[key])
        st = plotting.STYLE[update]
        ax.plot(
            np.arange(offset, offset + len(y)),
            y,
            ms=4,
            markevery=1 if len(y) < MARKERS else max(1, len(y) // MARKERS),
            label=label(update, r),
            color=st["color"],
            ls=st["ls"],
            marker=st["marker"],
        )


def _monotone_panel(ax, results: dict) -> None:
    """(a) ``lambda_min(X_j - X_{j-1})`` of the three leaders, on the rounding band."""
    _lines(
        ax,
        results["runs"],
        "dX_min",
        lambda u, r: f"{plotting.STYLE[u]['label']}: min {fmt_rounding(r['min_dX'])}",
        offset=1,
    )
    plotting.rounding_band(ax, results["rounding"])
    plotting.iteration_axis(ax)
    ax.set_xlim(left=0.7)
    ax.set_ylabel("λmin(X_j − X_(j−1)) / ‖X*‖   (≥ 0: X_j increases)")
    ax.set_title("(a) p.s.d. monotonicity of the value matrices", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")


def _value_panel(ax, results: dict) -> None:
    """(b) The leader's value ``g(L_j)``, rising for all three, and its smallest increment."""
    runs = results["runs"]
    _lines(ax, runs, "value", lambda u, r: f"{plotting.STYLE[u]['label']}: {r['iterations']} it.")
    ax.axhline(
        results["cost"], color=plotting.INK, ls="--", lw=0.9, label=f"g(L*) = Tr(X*Σ) = {results['cost']:.6g}"
    )
    plotting.iteration_axis(ax)
    ax.set_xlim(left=-0.3)
    ax.set_ylabel("g(L_j) = min_K f(K, L_j) = Tr(X_j Σ)")
    ax.set_title("(b) the leader's value rises for all three", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    plotting.note(
        ax,
        "min over j of (g(L_j) − g(L_(j−1)))/|g*|:\n"
        + "\n".join(
            f"{plotting.short(plotting.STYLE[u]['label'])}: {fmt_rounding(r['min_dvalue'])}"
            for u, r in runs.items()
        ),
        loc="center right",
        fontsize=7,
    )


def _step_panel(ax, results: dict) -> None:
    """(c) The spectrum of ``X_j - X_{j-1}`` at the gradient leader's worst step, for every leader."""
    runs = results["runs"]
    width = 0.25
    j = results["worst_gradient_step"]
    for k, (update, r) in enumerate(runs.items()):
        if "step_j_eigenvalues" not in r:
            continue
        ev = np.asarray(r["step_j_eigenvalues"])
        ax.bar(
            np.arange(len(ev)) + (k - 1) * width,
            ev,
            width=width,
            color=plotting.STYLE[update]["color"],
            label=f"{plotting.STYLE[update]['label']}: (g(L_j) − g(L_(j−1)))/|g*| = {r['step_j_value']:.3g}",
        )
    ax.axhline(0, color=plotting.INK, lw=0.8)
    ax.set_yscale("symlog", linthresh=1e-4)
    ax.set_xticks(np.arange(3))
    ax.set_xticklabels(["λ1 (smallest)", "λ2", "λ3 (largest)"])
    ax.set_ylabel("eigenvalues of X_j − X_(j−1), / ‖X*‖   (symlog scale)")
    ax.set_title(
        f"(c) the spectrum of X_j − X_(j−1) at j = {j}, the gradient leader's worst step", fontsize=9
    )
    ax.legend(fontsize=7, loc="upper left")
    g = runs["gradient"]
    shown = min(g["step_j_eigenvalues"]) < 0 < max(g["step_j_eigenvalues"]) and g["step_j_value"] > 0
    plotting.note(
        ax,
        (
            f"gradient step j = {j}: X_j − X_(j−1) is indefinite,\n"
            f"yet Tr((X_j − X_(j−1))Σ) > 0: the value rises\nwhile X falls along one direction"
        )
        if shown  # the sentence is what the numbers of this run show, or the figure says they do not
        else f"gradient step j = {j}: this run does NOT show the claim (see the results file)",
        loc="lower right",
        fontsize=7,
    )


def _search_panel(ax, results: dict) -> None:
    """(d) The gradient leader's worst increment on each game of the search family."""
    ens = results["ensemble"]
    ran = [m for m in ens["members"] if m["admissible"]]
    y = np.array([m["min_dX"] for m in ran])
    ax.scatter(
        np.arange(len(y)),
        y,
        color=plotting.STYLE["gradient"]["color"],
        marker="^",
        zorder=3,
        label="min_j λmin(X_j − X_(j−1))/‖X*‖, gradient leader",
    )
    first = next((k for k, m in enumerate(ran) if m["min_dX"] < -results["violation"]), None)
    if first is not None:
        ax.scatter(
            [first],
            [y[first]],
            marker="*",
            s=220,
            facecolors="none",
            edgecolors=plotting.INK,
            zorder=4,
            label=f"seed {ran[first]['seed']}: first violation < −{results['violation']:g}‖X*‖ (bundled)",
        )
    plotting.rounding_band(ax, results["rounding"], scale=False)
    ax.axhline(
        -BROKEN,
        color=plotting.INK,
        ls=":",
        lw=0.8,
        label=f"−{fmt_power(BROKEN)} (the regression test's threshold)",
    )
    ax.set_xticks(np.arange(len(ran)))
    ax.set_xticklabels([str(m["seed"]) for m in ran], fontsize=7)
    ax.set_yscale("symlog", linthresh=results["rounding"])
    shape = ", ".join(str(d) for d in ens["shape"])
    ax.set_xlabel(f"seed of random_game(seed, {shape}, 'nash') (games with an admissible L0 = 0)")
    ax.set_ylabel("worst p.s.d. increment over the run, / ‖X*‖")
    ax.set_title("(d) how common: the gradient leader on the search's first games", fontsize=9)
    ax.legend(fontsize=6.5, loc="upper left")
    plotting.note(
        ax,
        (
            f"{ens['broken']} of {ens['admissible']} games: monotonicity broken\n"
            f"values rising (to rounding) in {ens['rising']} of {ens['admissible']}\n"
            f"({len(ens['members']) - ens['admissible']} seeds without an admissible L0 = 0 left out)"
        ),
        loc="upper right",
        fontsize=7,
    )
    ax.set_ylim(top=1.0)


def plot(results: dict, path) -> None:
    """Draw ``C8-gradient-not-monotone.png`` at ``path`` from ``C8.json`` as read back (``results``)."""
    fig, axes = plotting.figure(2, 2, width=13, height=9, title=HEADLINE.format(game=results["game"]))
    _monotone_panel(axes[0, 0], results)
    _value_panel(axes[0, 1], results)
    _step_panel(axes[1, 0], results)
    _search_panel(axes[1, 1], results)
    plotting.save(fig, path)
