"""C10: the GARE solution is the game's saddle point (when (a1) and (a2) both hold), the
iterations converge to it, and it is the unique stabilizing solution.

Section 3 links the Nash equilibrium to the GARE. On a game where (a1) and (a2) both hold
the GARE point is a saddle: ``f(K*, L) <= f(K*, L*) <= f(K, L*)`` for every admissible
(closed loop stable) perturbation. On a one-sided game the inequality of the side
that fails fails (ERRATA 5): with only (a2) (``a2_only``: upper value ``min_K max_L``)
``R1 + B1'X*B1`` has a negative eigenvalue and ``K*`` does not minimize ``f(., L*)``;
with only (a1) (a seeded random lower-value game) ``R2 - B2'X*B2`` has one and ``L*``
does not maximize ``f(K*, .)``. Along a direction ``D = v w'`` (``v`` that eigenvector)
the change is exactly ``t^2 <(R1 + B1'X*B1) D, D Y(K* + tD, L*)>`` (comparison lemma), hence
negative for every admissible ``t``. Each direction is followed over 98 % of the interval
on which the closed loop stays stable ("admissible"). The closed-loop eigenvalues of every leader iterate
lie inside the unit circle and move to those of the GARE gain; among the GARE's real
symmetric solutions (from the invariant subspaces of its symplectic matrix) exactly one
is stabilizing, and it is the one the iterations reach.
"""

from __future__ import annotations

import itertools

import numpy as np

from lqgame import assumption_report, cost, examples, gare_residual, palette, solve_gare
from lqgame.generate import random_game

from .. import plotting
from ..analysis import ROUNDING, fmt_power, fmt_rounding
from ..results import Tol

ID = "C10"
FIGURE = "C10-saddle-gare.png"
TITLE = "Saddle inequalities at the GARE point, one-sided failures, eigenvalues of the iterates"
#: check-results (replication.results.Tol); keys not named (values, the directions' stability radii,
#: which bisection brackets to 1e-6 with margins far above rounding, the solutions' values and
#: spectral radii) are headline numbers, to 1e-9; counts and kinds exactly
TOLERANCES = {
    # (f - f*)/|f*| along the directions, and its extreme: the absolute floor ROUNDING of the values
    "saddle.*.curves.df": Tol(atol=ROUNDING),
    "saddle.*.extreme": Tol(atol=ROUNDING),
    # closed-loop eigenvalues: a simple one to kappa u, a nearly double pair (where a real pair turns
    # complex along a run) only to sqrt(u ||A_cl||) ~ 1e-8
    "eigen.*.eigenvalues": Tol(atol=1e-7),
    "eigen.*.gare": Tol(atol=1e-7),
    "eigen.*.final_distance": Tol(atol=1e-7),
    # a solution is accepted with a relative residual below 1e-8 (gare_solutions): that is the claim
    "gare_solutions.residual": Tol(bound=1e-8),
}
#: the figure's title
HEADLINE = (
    "C10: the GARE point is a saddle of f when (a1) and (a2) hold; "
    "on one-sided games the failing side fails;\n"
    "the closed-loop eigenvalues of the leader's iterates stay in the unit disc "
    "and converge to the GARE gain's"
)
POINTS = 41
#: each direction is followed over this fraction of its interval of stabilizing perturbations
FRACTION = 0.98
#: random directions per side (--quick: the second)
DIRECTIONS = (6, 3)
#: a sampled ``(f - f*)/|f*|`` within this of zero does not break a saddle inequality
SADDLE_TOL = 1e-12
#: the bisection of a stability radius: relative width, and the largest radius tried
BISECTION = (1e-6, 1e6)
#: the leaders' budget (as C1-C2's, so the ill_conditioned runs are shared)
MAX_ITER = 20_000
#: every iterate of the first THIN_FROM, then one about every THIN_STEP (relative) is shown
THIN_FROM = 50
THIN_STEP = 1.05
#: a GARE solution is accepted with a relative residual below this
RESIDUAL = 1e-8
#: the top row: the hue of each side's perturbations (K: f(K* + tD, L*), L: f(K*, L* + tE))
SIDE_HUES = {"K": "blue", "L": "red"}
#: the top row's note: what a saddle looks like in those hues
SADDLE_NOTE = (
    f"saddle: {SIDE_HUES['L']} ≤ 0 ≤ {SIDE_HUES['K']}\n"
    f"λmin of R1 + B1'X*B1 ({SIDE_HUES['K']}), R2 − B2'X*B2 ({SIDE_HUES['L']})"
)
#: the bars of the stabilizing GARE solution and of the others
STABLE_COLOR = palette.HUES["green"]
#: the top row's title for each kind of point
POINT_TITLES = {
    "nash": "Nash: both inequalities hold",
    "upper-value": "only (a2), upper value: right inequality fails",
    "lower-value": "only (a1), lower value: left inequality fails",
}


def _direction(v: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The unit (Frobenius) direction ``v w' / ||v w'||``."""
    D = np.outer(v, w)
    return D / np.linalg.norm(D)


def _stability_radius(game, gare, player: str, D: np.ndarray, sign: float) -> float:
    """Largest ``t > 0`` (bisection, relative 1e-6) with ``policy* + sign t D`` still stabilizing."""

    def stable(t):
        """Whether the closed loop at ``policy* + sign t D`` is Schur."""
        K, L = (gare.K + sign * t * D, gare.L) if player == "K" else (gare.K, gare.L + sign * t * D)
        A_cl = game.A - game.B1 @ K - game.B2 @ L
        return float(np.max(np.abs(np.linalg.eigvals(A_cl)))) < 1.0

    hi = 1.0
    while stable(hi) and hi < BISECTION[1]:
        hi *= 2.0
    lo = 0.0
    while hi - lo > BISECTION[0] * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


def _curves(game, gare, player: str, rng, count: int) -> dict:
    """``f`` along ``policy* + t D`` for random unit ``D`` and the worst eigen-direction.

    Each direction is sampled over 98 % of its own stability interval, so every
    sampled perturbation is admissible; ``s = t / t_max(direction, sign)`` in [-0.98, 0.98].
    """
    X, Y = gare.X, gare.Y
    if player == "K":
        E = game.R1 + game.B1.T @ X @ game.B1
    else:
        E = game.R2 - game.B2.T @ X @ game.B2
    lamE, vecE = np.linalg.eigh(0.5 * (E + E.T))
    _, vecY = np.linalg.eigh(Y)
    base = gare.K if player == "K" else gare.L
    dirs = [rng.standard_normal(base.shape) for _ in range(count)]
    dirs = [d / np.linalg.norm(d) for d in dirs] + [_direction(vecE[:, 0], vecY[:, -1])]
    s_grid = np.linspace(-FRACTION, FRACTION, POINTS)
    out = []
    for k, D in enumerate(dirs):
        t_minus = _stability_radius(game, gare, player, D, -1.0)
        t_plus = _stability_radius(game, gare, player, D, +1.0)
        ts = np.where(s_grid < 0, s_grid * t_minus, s_grid * t_plus)
        df = []
        for t in ts:
            K, L = (base + t * D, gare.L) if player == "K" else (gare.K, base + t * D)
            df.append((cost(game, K, L) - gare.value) / abs(gare.value))
        out.append(
            {
                "kind": "eigen" if k == len(dirs) - 1 else "random",
                "t": ts.tolist(),
                "df": df,
                "t_minus": t_minus,
                "t_plus": t_plus,
            }
        )
    vals = [x for c in out for x in c["df"]]
    return {
        "s": s_grid.tolist(),
        "curves": out,
        "lambda_min": float(lamE[0]),
        "extreme": float(max(vals)) if player == "L" else float(min(vals)),
    }


def _thin(n: int) -> list[int]:
    """Iterate indices shown: all of the first 50, then about every 5 %, and the last."""
    idx, j = [], 0
    while j < n:
        idx.append(j)
        j = j + 1 if j < THIN_FROM else int(np.ceil(j * THIN_STEP))
    if idx[-1] != n - 1:
        idx.append(n - 1)
    return idx


def _eigen_track(result, gare) -> dict:
    """The closed-loop eigenvalues of a run's iterates (thinned, :func:`_thin`) and of the GARE gain."""
    h = result.history
    idx = _thin(len(h))
    return {
        "iterations": idx,
        "eigenvalues": [
            [[float(z.real), float(z.imag)] for z in np.asarray(h[j].closed_loop_eigenvalues)] for j in idx
        ],
        "max_rho": max(it.spectral_radius for it in h),
        "gare": [[float(z.real), float(z.imag)] for z in np.asarray(gare.closed_loop_eigenvalues)],
        "final_distance": float(
            np.max(
                np.abs(
                    np.sort_complex(np.asarray(h[-1].closed_loop_eigenvalues))
                    - np.sort_complex(np.asarray(gare.closed_loop_eigenvalues))
                )
            )
        ),
    }


def gare_solutions(game) -> list[dict]:
    """Real symmetric GARE solutions from the n-dimensional invariant subspaces of its symplectic matrix.

    With ``G = B R^{-1} B'`` (``B = [B1 B2]``, ``R = blkdiag(R1, -R2)``) and ``A`` invertible,
    ``Z = [[A + G A^{-T} Q, -G A^{-T}], [-A^{-T} Q, A^{-T}]]``; for a choice of ``n`` of its
    eigenvalues (closed under conjugation) with eigenvectors ``[U1; U2]``, ``X = U2 U1^{-1}``
    solves the GARE when it is real, symmetric and has a small residual, and its closed
    loop has exactly the chosen eigenvalues.
    """
    n = game.n
    B = np.hstack([game.B1, game.B2])
    R = np.block([[game.R1, np.zeros((game.m1, game.m2))], [np.zeros((game.m2, game.m1)), -game.R2]])
    G = B @ np.linalg.solve(R, B.T)
    Ait = np.linalg.inv(game.A).T
    Z = np.block([[game.A + G @ Ait @ game.Q, -G @ Ait], [-Ait @ game.Q, Ait]])
    lam, W = np.linalg.eig(Z)
    out = []
    for S in itertools.combinations(range(2 * n), n):
        chosen = lam[list(S)]
        if not np.allclose(np.sort_complex(chosen), np.sort_complex(chosen.conj()), atol=1e-9):
            continue
        U1, U2 = W[:n, list(S)], W[n:, list(S)]
        if np.linalg.cond(U1) > 1e12:
            continue
        X = U2 @ np.linalg.inv(U1)
        if np.linalg.norm(X.imag) > 1e-8 * max(1.0, np.linalg.norm(X.real)):
            continue
        X = X.real
        if np.linalg.norm(X - X.T) > 1e-8 * max(1.0, np.linalg.norm(X)):
            continue
        X = 0.5 * (X + X.T)
        res = gare_residual(game, X)
        if res > RESIDUAL:
            continue
        KL = np.linalg.solve(R + B.T @ X @ B, B.T @ X @ game.A)
        rho = float(np.max(np.abs(np.linalg.eigvals(game.A - B @ KL))))
        out.append(
            {
                "spectral_radius": rho,
                "max_abs_chosen": float(np.max(np.abs(chosen))),
                "residual": res,
                "value": float(np.sum(X * game.Sigma)),
            }
        )
    # by value: solutions that share their largest chosen eigenvalue have spectral radii equal up to
    # rounding, which would order them differently on different machines
    out.sort(key=lambda d: d["value"])
    return out


def _saddles(ctx, games: dict) -> tuple[dict, list[dict]]:
    """Both sides' perturbation curves on each game, and whether each saddle inequality holds.

    Returns
    -------
    saddle : dict
        Per game its point, value and both sides' curves (:func:`_curves`).
    summary : list of dict
        One SUMMARY row per game.
    """
    rng = ctx.rng("directions")
    count = ctx.size(*DIRECTIONS)
    saddle, summary = {}, []
    for name, game in games.items():
        report = assumption_report(game)
        gare = report.gare
        k_side, l_side = _curves(game, gare, "K", rng, count), _curves(game, gare, "L", rng, count)
        saddle[name] = {"point": report.point, "value": gare.value, "K": k_side, "L": l_side}
        right = k_side["extreme"] >= -SADDLE_TOL
        left = l_side["extreme"] <= SADDLE_TOL
        scale = abs(gare.value)
        summary.append(
            {
                "game": name,
                "algorithm": f"saddle test ({report.point})",
                "cost": gare.value,
                "note": (
                    f"sampled max over L of f(K*,L) − f* = "
                    f"{fmt_rounding(l_side['extreme'] * scale, SADDLE_TOL * scale, 3)} "
                    f"({'holds' if left else 'FAILS'}); sampled min over K of f(K,L*) − f* = "
                    f"{fmt_rounding(k_side['extreme'] * scale, SADDLE_TOL * scale, 3)} "
                    f"({'holds' if right else 'FAILS'})"
                ),
            }
        )
        ctx.log(
            f"{name} ({report.point}): left inequality {'holds' if left else 'fails'}, right "
            f"{'holds' if right else 'fails'}"
        )
    return saddle, summary


def _eigen(ctx, games: dict) -> dict:
    """The closed-loop eigenvalues along the L-leaders on ``ill_conditioned``, the K-leader on ``a2_only``."""
    eig = {}
    gare = solve_gare(games["ill_conditioned"])
    for update in ("natural-gradient", "quasi-newton"):
        res = ctx.solve(
            "ill_conditioned",
            f"ill_conditioned.{update}",
            gare=gare,
            leader="L",
            update=update,
            max_iter=MAX_ITER,
        )
        eig[f"ill_conditioned.{update}"] = {
            "game": "ill_conditioned",
            "leader": "L",
            "update": update,
            "converged": res.converged,
            **_eigen_track(res, gare),
        }
    gare2 = solve_gare(games["a2_only"])
    res = ctx.solve("a2_only", "a2_only.K.quasi-newton", gare=gare2, leader="K", update="quasi-newton")
    eig["a2_only.K.quasi-newton"] = {
        "game": "a2_only",
        "leader": "K",
        "update": "quasi-newton",
        "converged": res.converged,
        **_eigen_track(res, gare2),
    }
    return eig


def compute(ctx) -> dict:
    """The saddle tests on three games, the iterates' eigenvalues, and every real GARE solution.

    Returns the numbers of ``results/C10.json``.
    """
    ctx.set_blueprint(blueprint)
    seed = ctx.seed("a1-only")
    games = {
        "ill_conditioned": examples.load("ill_conditioned"),
        "a2_only": examples.load("a2_only"),
        "random_a1_only": random_game(seed, n=3, m1=1, m2=1, assumption="a1-only"),
    }
    saddle, summary = _saddles(ctx, games)
    saddle["random_a1_only"]["seed"] = seed
    eig = _eigen(ctx, games)
    gare = solve_gare(games["ill_conditioned"])
    sols = gare_solutions(games["ill_conditioned"])
    stabilizing = [s for s in sols if s["spectral_radius"] < 1.0]
    summary.append(
        {
            "game": "ill_conditioned",
            "algorithm": "GARE solutions (symplectic subspaces)",
            "cost": gare.value,
            "note": (
                f"{len(sols)} real symmetric solutions, {len(stabilizing)} stabilizing "
                f"(value {stabilizing[0]['value']:.6g}); iterates end "
                f"{eig['ill_conditioned.natural-gradient']['final_distance']:.1e} from its eigenvalues"
            ),
        }
    )
    return {
        "saddle": saddle,
        "eigen": eig,
        "gare_solutions": sols,
        "gare_value": gare.value,
        "summary": summary,
    }


def blueprint(layout):
    """What ``recordings/C10.rrd`` shows on first open, beside the figure.

    The closed-loop eigenvalues of every iterate, as in the figure's lower panels:
    for 'ill_conditioned' the natural-gradient and quasi-Newton leaders' (they stay
    inside the unit circle and end on the GARE gain's eigenvalues, the white discs),
    for 'a2_only' the K-leader's quasi-Newton run. Below: the spectral radius of the
    same iterates (< 1 throughout, the panels' top).
    """
    ill = ["ill_conditioned.natural-gradient", "ill_conditioned.quasi-newton"]
    a2 = ["a2_only.K.quasi-newton"]
    eigen = layout.row(
        layout.eigenvalue_view(
            ill, title="'ill_conditioned', L leads: closed-loop eigenvalues of every iterate"
        ),
        layout.eigenvalue_view(a2, title="'a2_only', K leads: closed-loop eigenvalues of every iterate"),
    )
    radius = layout.row(
        *layout.series_pair(
            "spectral_radius", ill, first=10, title="'ill_conditioned': spectral radius", y_range=(None, 1.0)
        ),
        layout.series_view(
            "spectral_radius", a2, title="'a2_only': spectral radius", y_range=(None, 1.0), legend="RightTop"
        ),
    )
    return layout.column(eigen, radius, shares=[2, 1])


def _saddle_panel(ax, name: str, s: dict) -> None:
    """The top row: ``f - f*`` along both sides' perturbations; a saddle keeps L's below 0, K's above."""
    for side, lab in (("K", "f(K* + tD, L*) − f*"), ("L", "f(K*, L* + tE) − f*")):
        color = palette.HUES[SIDE_HUES[side]]
        t = np.asarray(s[side]["s"])
        for c in s[side]["curves"]:
            eigen = c["kind"] == "eigen"
            ax.plot(
                t, np.asarray(c["df"]), color=color, lw=2.2 if eigen else 0.8, alpha=1.0 if eigen else 0.6
            )
        plotting.proxy(ax, f"{lab}, random unit directions", color=color, lw=0.8)
        plotting.proxy(
            ax, f"{lab}, eigen-direction (λmin = {s[side]['lambda_min']:.3g})", color=color, lw=2.2
        )
    ax.axhline(0.0, color=plotting.INK, lw=0.8)
    ax.set_yscale("symlog", linthresh=1e-3)
    ax.set_xlabel(
        "t / t_max: perturbation along a unit direction, as a fraction\n"
        "of the distance to instability in that direction"
    )
    ax.set_ylabel("(f − f*) / |f*|  (symlog scale)")
    ax.set_title(f"'{name}': {POINT_TITLES[s['point']]}", fontsize=9)
    ax.legend(fontsize=6.3, loc="lower left")
    plotting.note(ax, SADDLE_NOTE, loc="upper right", fontsize=6.8)


def _eigen_panel(fig, ax, group: list) -> None:
    """The closed-loop eigenvalues of every (shown) iterate of the runs of one game, coloured by iteration."""
    plotting.unit_circle(ax)
    vmax = max(max(r["iterations"]) for _, r in group)
    colors = plotting.plt.matplotlib.colors
    norm = colors.SymLogNorm(linthresh=10, vmin=0, vmax=vmax) if vmax > 20 else colors.Normalize(0, vmax)
    for k, (_, r) in enumerate(group):
        ev = np.asarray(r["eigenvalues"])  # iterates x eigenvalues x (re, im)
        sc = ax.scatter(
            ev[:, :, 0].ravel(),
            ev[:, :, 1].ravel(),
            c=np.repeat(r["iterations"], ev.shape[1]),
            cmap=plotting.SEQUENTIAL,
            s=8 if len(r["iterations"]) > 20 else 30,
            marker="o" if k == 0 else "s",
            zorder=3,
            norm=norm,
            edgecolors="none",
        )
        ax.plot(
            [],
            [],
            color=plotting.GREY["annotation"],
            marker="o" if k == 0 else "s",
            ls="",
            label=f"{r['update']}, {r['leader']} leads: {r['iterations'][-1]} iterations, "
            f"max ρ = {r['max_rho']:.3f}",
        )
    gz = np.asarray(group[0][1]["gare"])
    ax.scatter(gz[:, 0], gz[:, 1], marker="x", s=90, color=plotting.INK, zorder=4, label="GARE gain (K*, L*)")
    fig.colorbar(
        sc,
        ax=ax,
        label="leader iteration j" + (" (symlog colour scale)" if vmax > 20 else ""),
        shrink=0.8,
    )
    ax.legend(fontsize=6.5, loc="lower left")
    ax.set_title(f"closed-loop eigenvalues of the iterates, '{group[0][1]['game']}'", fontsize=9)


def _solutions_panel(ax, results: dict) -> None:
    """Every real symmetric GARE solution's closed-loop spectral radius: one is stabilizing."""
    sols = results["gare_solutions"]
    rho = [s["spectral_radius"] for s in sols]
    ax.bar(
        np.arange(len(sols)),
        rho,
        color=[STABLE_COLOR if r < 1 else plotting.GREY["excluded"] for r in rho],
    )
    ax.axhline(1.0, color=plotting.INK, ls=":", lw=0.9)
    ax.set_yscale("log")
    ax.set_xticks(np.arange(len(sols)))
    ax.set_xticklabels([f"{s['value']:.3g}" for s in sols], rotation=60, fontsize=7)
    ax.set_xlabel("real symmetric GARE solutions X, labelled by Tr(XΣ)")
    ax.set_ylabel("spectral radius of the closed loop (log scale)")
    ax.set_title("all GARE solutions of 'ill_conditioned': one is stabilizing", fontsize=9)
    plotting.note(
        ax,
        f"{len(sols)} solutions (residual ≤ {fmt_power(RESIDUAL)}),\n{sum(r < 1 for r in rho)} with ρ < 1: "
        f"value {results['gare_value']:.6g},\nthe limit of the iterations",
        loc="upper left",
    )


def plot(results: dict, path) -> None:
    """Draw ``C10-saddle-gare.png`` at ``path`` from ``C10.json`` as read back (``results``)."""
    fig, axes = plotting.figure(2, 3, width=16, height=9, title=HEADLINE)
    for ax, (name, s) in zip(axes[0], results["saddle"].items()):
        _saddle_panel(ax, name, s)
    tracks = list(results["eigen"].items())
    for ax, group in zip(axes[1, :2], (tracks[:2], tracks[2:])):
        _eigen_panel(fig, ax, group)
    _solutions_panel(axes[1, 2], results)
    plotting.save(fig, path)
