"""C3: the leader's value matrices increase monotonically and every iterate stabilizes, without projection.

The key lemmas of Section 5 (ERRATA 7-9) say that from an admissible start the
L-leader's iterates satisfy ``X_{j-1} <= X_j <= X*`` in the p.s.d. order, the closed
loop ``A - B1 K(L_j) - B2 L_j`` is Schur (so ``(A - B2 L_j, B1)`` is stabilizable: ``K(L_j)``
stabilizes it) and ``O_j`` is positive definite, for the natural-gradient leader with
``eta_j = 1/(2 lambda_max(O_j))`` and the quasi-Newton leader with ``eta = 1/2``.

Games: ``ill_conditioned`` (m2 = 2, indefinite Q, cond(O*) = 77) and ``zhang_case2``
(``Q - L*'R2L*`` indefinite, so Zhang et al.'s projection set cannot contain ``L*``),
both with ``L0 = 0``; and an ensemble of random games where (a1) holds (Nash or
lower-value points, ``Q`` of either sign) run from ``L0 = 0`` when that start is
admissible (the others are counted, not run). Every quantity is relative to
``||X*||_2``; p.s.d.-order quantities at rounding level (|.| <= 1e-12) are
reported as such.
"""

from __future__ import annotations

import numpy as np

from lqgame import AssumptionError, assumption_report, examples, palette, solve, solve_gare

from .. import plotting
from ..analysis import ALGORITHM, ROUNDING, TOL_X, fmt_rounding, iterations_to, monotonicity, relative_errors
from ..results import Tol

ID = "C3"
FIGURE = "C3-monotone-stabilizing.png"
TITLE = "Monotone value matrices, stabilizing iterates, O_j > 0, no projection (L leads)"
#: check-results (replication.results.Tol); keys not named (values, spectral radii, lambda_min(O_j)) are
#: headline numbers, to 1e-9, and counts exactly
TOLERANCES = {
    # the p.s.d.-order series over ||X*||: the absolute floor ROUNDING of the value matrices
    "runs.*.dX_min": Tol(atol=ROUNDING),
    "runs.*.gap_min": Tol(atol=ROUNDING),
    "runs.*.gap_max": Tol(atol=ROUNDING),
    "runs.*.error_X": Tol(atol=ROUNDING),
    # their extremes over a converged run are at the floor (the increments and gaps vanish): the claim
    # is that they are rounding, |x| <= ROUNDING, not their value
    "*.min_dX": Tol(bound=ROUNDING),
    "*.min_gap": Tol(bound=ROUNDING),
}
#: the figure's title
HEADLINE = (
    "C3: from L0 = 0 every leader iterate is stabilizing, O_j > 0, and X_{j-1} ⪯ X_j ⪯ X* (no projection)"
)

GAMES = ("ill_conditioned", "zhang_case2")
UPDATES = ("natural-gradient", "quasi-newton")
MAX_ITER = 20_000  # the same options as C1-C2 and C9, so the ill_conditioned NG run is shared
#: the ensemble: this many random (a1) games (--quick: the second)
ENSEMBLE = (40, 6)
#: the recording's line widths: m2 = 1 on zhang_case2, where the two leaders' runs coincide
RUN_WIDTH = {"natural-gradient": 4.0, "quasi-newton": 2.0}
#: the figure draws each game in its own hue and each leader in its own line style
GAME_COLORS = {"ill_conditioned": palette.HUES["blue"], "zhang_case2": palette.HUES["green"]}
DASHES = {"natural-gradient": "-", "quasi-newton": "--"}
#: series shorter than this carry markers
FEW_POINTS = 12
#: the figure's panels: (series, label of its axis, the ensemble's worst value, on the rounding band)
PANELS = (
    ("dX_min", "λmin(X_j − X_{j−1}) / ‖X*‖   (≥ 0: X_j increases)", "min_dX", True),
    ("gap_min", "λmin(X* − X_j) / ‖X*‖   (≥ 0: X_j ⪯ X*)", "min_gap", True),
    ("rho", "spectral radius ρ(A − B1K_j − B2L_j)   (< 1: stabilizing)", "max_rho", False),
    ("O_min", "λmin(O_j)   (> 0)", "min_O", False),
)


def _run_stats(history, gare) -> dict:
    """The p.s.d.-order series, spectral radii, ``lambda_min(O_j)`` and errors of one run's history."""
    X_star = gare.X
    mono = monotonicity(history, X_star)
    errors = relative_errors([it.X for it in history], X_star)
    return {
        "dX_min": mono["dX_min"],
        "gap_min": mono["gap_min"],
        "gap_max": mono["gap_max"],
        "rho": [it.spectral_radius for it in history],
        "O_min": [it.O_min for it in history],
        "error_X": errors,
    }


def _extremes(stats: dict) -> dict:
    """The worst value of each series of :func:`_run_stats` over the run."""
    return {
        "min_dX": min(stats["dX_min"]) if stats["dX_min"] else None,
        "min_gap": min(stats["gap_min"]),
        "max_rho": max(stats["rho"]),
        "min_O": min(stats["O_min"]),
    }


def member(item: tuple) -> dict:
    """One ensemble game: both leaders from L0 = 0 (runs in a worker process)."""
    from lqgame.generate import random_game

    seed, n, m1, m2 = item
    game = random_game(seed, n=n, m1=m1, m2=m2, assumption="a1")
    report = assumption_report(game)
    out = {"seed": seed, "n": n, "m1": m1, "m2": m2, "point": report.point, "runs": {}, "histories": {}}
    for update in UPDATES:
        try:
            res = solve(game, leader="L", update=update, max_iter=MAX_ITER)
        except AssumptionError as exc:  # L0 = 0 not admissible for this game: counted, not run
            out["runs"][update] = {"admissible": False, "reason": str(exc)}
            continue
        stats = _run_stats(res.history, report.gare)
        out["runs"][update] = {
            "admissible": True,
            "converged": res.converged,
            "iterations": res.iterations,
            **_extremes(stats),
        }
        out["histories"][update] = res.history
    out["gare"] = report.gare
    return out


def _benchmark(ctx) -> tuple[dict, list[dict]]:
    """Both leaders from ``L0 = 0`` on each bundled game, every iterate recorded.

    Returns
    -------
    runs : dict
        Per run ``<game>.<update>``: its series and their extremes.
    summary : list of dict
        One SUMMARY row per run.
    """
    runs, summary = {}, []
    for name in GAMES:
        gare = solve_gare(examples.load(name))
        for update in UPDATES:
            run = f"{name}.{update}"
            res = ctx.solve(
                name, run, gare=gare, width=RUN_WIDTH[update], leader="L", update=update, max_iter=MAX_ITER
            )
            stats = _run_stats(res.history, gare)
            ext = _extremes(stats)
            runs[run] = {
                "game": name,
                "update": update,
                "converged": res.converged,
                "iterations": res.iterations,
                "iterations_to_tol": iterations_to(stats["error_X"]),
                "value": res.value,
                "gare_value": gare.value,
                **ext,
                **{k: stats[k] for k in ("dX_min", "gap_min", "gap_max", "rho", "O_min")},
            }
            summary.append(
                {
                    "game": name,
                    "algorithm": ALGORITHM[update],
                    "iterations": runs[run]["iterations_to_tol"],
                    "cost": gare.value,
                    "note": (
                        f"min λmin(X_j − X_{{j−1}})/‖X*‖ = {fmt_rounding(ext['min_dX'])}, "
                        f"min λmin(X* − X_j)/‖X*‖ = {fmt_rounding(ext['min_gap'])}, "
                        f"max ρ = {ext['max_rho']:.4f}, min λmin(O_j) = {ext['min_O']:.3g}"
                    ),
                }
            )
            ctx.log(f"{run}: {res.iterations} iterations, converged={res.converged}")
    return runs, summary


def _worst(members: list[dict], update: str) -> dict:
    """The worst value of each quantity over every iterate of every admissible run of ``update``."""
    ran = [m["runs"][update] for m in members if m["runs"][update]["admissible"]]
    return {
        "games": len(members),
        "admissible_starts": len(ran),
        "converged": sum(r["converged"] for r in ran),
        "min_dX": min(r["min_dX"] for r in ran if r["min_dX"] is not None),
        "min_gap": min(r["min_gap"] for r in ran),
        "max_rho": max(r["max_rho"] for r in ran),
        "min_O": min(r["min_O"] for r in ran),
        "median_iterations": float(np.median([r["iterations"] for r in ran])),
    }


def _worst_row(update: str, w: dict) -> dict:
    """The SUMMARY row of the ensemble for one leader."""
    ran = w["admissible_starts"]
    done = f"all {ran} converged" if w["converged"] == ran else f"{w['converged']} of {ran} converged"
    return {
        "game": f"random (a1) ensemble ({ran} of {w['games']} with L0 = 0 admissible)",
        "algorithm": ALGORITHM[update],
        "note": (
            f"{done}; worst over all iterates: "
            f"λmin(X_j − X_{{j−1}})/‖X*‖ = {fmt_rounding(w['min_dX'])}, λmin(X* − X_j)/‖X*‖ = "
            f"{fmt_rounding(w['min_gap'])}, "
            f"ρ = {w['max_rho']:.4f}, λmin(O_j) = {w['min_O']:.3g}"
        ),
    }


def _ensemble(ctx) -> tuple[list[dict], dict]:
    """The random (a1) ensemble: both leaders per game where ``L0 = 0`` is admissible, runs recorded.

    Returns
    -------
    table : list of dict
        One row per game: its seed, shape, point and runs.
    worst : dict
        Per update, :func:`_worst`.
    """
    rng = ctx.rng("ensemble")
    items = [
        (ctx.seed(f"game-{i}"), int(rng.integers(2, 6)), int(rng.integers(1, 3)), int(rng.integers(1, 4)))
        for i in range(ctx.size(*ENSEMBLE))
    ]
    members = ctx.map(member, items, desc="random (a1) games, both leaders")
    table = []
    for i, m in enumerate(members):
        for update, h in m["histories"].items():
            ctx.record_history(
                f"ensemble-{i:02d}.{update}",
                h,
                m["gare"],
                policies=False,
                algorithm=update,
                label=f"game {i:02d}, {palette.NAMES[update]}",
                width=1.0,
            )
        table.append({k: m[k] for k in ("seed", "n", "m1", "m2", "point")} | {"runs": m["runs"]})
    return table, {update: _worst(members, update) for update in UPDATES}


def compute(ctx) -> dict:
    """Both leaders on the two bundled games and on the random (a1) ensemble.

    Returns the numbers of ``results/C3.json``: the benchmark runs' series, the ensemble's table and
    worst values.
    """
    ctx.set_blueprint(blueprint)
    runs, summary = _benchmark(ctx)
    table, worst = _ensemble(ctx)
    summary += [_worst_row(update, w) for update, w in worst.items()]
    return {
        "rounding": ROUNDING,
        "tol_X": TOL_X,
        "runs": runs,
        "ensemble": {"members": table, "worst": worst},
        "summary": summary,
    }


def blueprint(layout):
    """What ``recordings/C3.rrd`` shows on first open, beside the figure.

    Tab "benchmark" (in front): for 'ill_conditioned', the spectral radius of every
    iterate (< 1: stabilizing, panel (c)), λmin(O_j) (> 0, panel (d)) and
    λmin(X_j − X_{j−1}) (≥ 0: monotone, panel (a)), each over iterations 0–10
    (quasi-Newton's handful of iterations) and over all of natural gradient's, and the
    closed-loop eigenvalues of both runs inside the unit circle. Tab
    "zhang_case2": the same three quantities and eigenvalues for its two short
    runs. Tab "ensemble": the three quantities for every random (a1) game.
    """
    bench = [f"ill_conditioned.{u}" for u in UPDATES]
    zhang = [f"zhang_case2.{u}" for u in UPDATES]
    quantities = {
        "spectral_radius": "ρ(A − B1K_j − B2L_j) < 1 (the top)",
        "O_min": "λmin(O_j) > 0",
        "dX_min": "λmin(X_j − X_{j−1}) ≥ 0 (X_j increases)",
    }
    axes = {
        "spectral_radius": {"y_range": (None, 1.0), "legend": "RightTop"},
        "O_min": {"y_range": (0.0, None), "legend": "RightBottom"},
    }
    pairs = [
        v
        for q, t in quantities.items()
        for v in layout.series_pair(q, bench, first=10, title=t, **axes.get(q, {}))
    ]
    tabs = [
        layout.row(
            layout.grid(*pairs, columns=2),
            layout.eigenvalue_view(bench),
            shares=[3, 2],
            name="benchmark 'ill_conditioned' (natural gradient and quasi-Newton)",
        ),
        layout.row(
            layout.grid(
                *[layout.series_view(q, zhang, title=t, **axes.get(q, {})) for q, t in quantities.items()],
                columns=1,
            ),
            layout.eigenvalue_view(zhang),
            shares=[3, 2],
            name="'zhang_case2' (m2 = 1: NG and QN coincide)",
        ),
    ]
    count = len(layout.runs.select("ensemble-*.natural-gradient"))
    ensemble = [
        layout.series_view(
            q,
            [f"ensemble-*.{u}"],
            title=f"{palette.NAMES[u]}: {t}, every game",
            y_range=axes.get(q, {}).get("y_range"),
            legend=False,
        )
        for q, t in quantities.items()
        for u in UPDATES
    ]
    tabs.append(layout.grid(*ensemble, columns=2, name=f"ensemble: {count} random (a1) games"))
    return layout.tabs(*tabs)


def _ensemble_note(results: dict, key: str, symlog: bool) -> str:
    """The ensemble's worst value of the panel's quantity, per leader, for the panel's note."""
    rnd = results["rounding"]
    lines = ["random (a1) ensemble, worst over all iterates:"]
    for update, s in results["ensemble"]["worst"].items():
        name = "NG" if update == "natural-gradient" else "QN"
        flag = "  (rounding level)" if symlog and abs(s[key]) <= rnd else ""
        lines.append(
            f"{name}: {s[key]:.3g}{flag}  ({s['converged']}/{s['admissible_starts']} converged; "
            f"{s['games'] - s['admissible_starts']} games without an admissible L0 = 0 left out)"
        )
    return "\n".join(lines)


def _panel(ax, results: dict, key: str, ylabel: str, worst: str, symlog: bool) -> None:
    """One quantity of every benchmark run per iteration, with the ensemble's worst value noted."""
    for r in results["runs"].values():
        y = np.asarray(r[key], dtype=float)
        x = np.arange(1, len(y) + 1) if key == "dX_min" else np.arange(len(y))
        look = {"color": GAME_COLORS[r["game"]], "ls": DASHES[r["update"]], "marker": "o"}
        name = plotting.short(plotting.STYLE[r["update"]]["label"])
        plotting.series(
            ax, x, y, look, few=FEW_POINTS, lw=1.4, ms=3, label=f"{r['game']}, {name} ({r['iterations']} it.)"
        )
    plotting.iteration_axis(ax)
    ax.set_ylabel(ylabel)
    if symlog:  # the scale before the band: the band's data limits, which set this axis' range, on it
        ax.set_yscale("symlog", linthresh=results["rounding"])
        plotting.rounding_band(ax, results["rounding"])
    if key == "rho":
        ax.axhline(1.0, color=plotting.INK, lw=0.8, ls=":")
    if key == "O_min":
        ax.set_yscale("log")
    loc = "lower right" if key in ("dX_min", "gap_min") else "center right"
    plotting.note(ax, _ensemble_note(results, worst, symlog), loc=loc)


def plot(results: dict, path) -> None:
    """Draw ``C3-monotone-stabilizing.png`` at ``path`` from ``C3.json`` as read back (``results``)."""
    fig, axes = plotting.figure(2, 2, width=11.5, height=7.6, title=HEADLINE)
    for ax, panel in zip(axes.flat, PANELS):
        _panel(ax, results, *panel)
    axes[0, 0].legend(
        loc="upper right", fontsize=7, title="zhang_case2 has m2 = 1: NG and QN coincide", title_fontsize=7
    )
    axes[0, 0].set_title("(a) monotone increase of the value matrices")
    axes[0, 1].set_title("(b) the iterates stay below the GARE solution")
    axes[1, 0].set_title("(c) every iterate is stabilizing")
    axes[1, 1].set_title("(d) the leader's curvature stays positive definite")
    plotting.save(fig, path)
