"""C5: either player can lead, and (a2) needs the K-leader (Section 8, Algorithm 3).

Section 8 mirrors Algorithms 1-2 with player 1 (``K``, the minimizer) leading: the
natural-gradient update ``K_j = K_{j-1} - 2 eta U_{j-1}`` (Algorithm 3, ERRATA 13) and its
quasi-Newton form ``K_j = K_{j-1} - (O^K_{j-1})^{-1} U_{j-1}`` (ERRATA 15), whose value
matrices decrease, ``X* <= X_j <= X_{j-1}`` (ERRATA 9), under (a2).

1. A game where (a1) and (a2) both hold (a Nash equilibrium): the first
   ``seed = 0, 1, ...`` of ``lqgame.random_game(seed, n=3, m1=2, m2=2, "nash")`` from which
   both zero starts, ``L0 = 0`` and ``K0 = 0``, are admissible (``lqgame.starts.admissibility``),
   so that all four leaders start from zero; with ``m1 = m2 = 2`` natural gradient and
   quasi-Newton differ on both sides. All four reach the same GARE point, the L-leaders
   from below (``X_j`` increasing) and the K-leaders from above (``X_j`` decreasing).
2. ``a2_only`` (only (a2) holds): its GARE point is the upper value ``min_K max_L``, not a
   Nash equilibrium (ERRATA 5; ``R1 + B1'X*B1 = -0.71``). The K-leader reaches it from
   ``K0 = 0`` with ``X_j`` non-increasing. The library refuses the L-leader (``check=True``);
   run with ``check=False`` it raises :class:`lqgame.AssumptionError` before its first
   update, because the follower (player 1) has no best response. The figure records that
   for ``L0 = 0``, ``L0 = L*`` and for random starts ``L0 = s E`` (``E`` a standard normal
   matrix, ``s`` in 0.1 ... 10), classifying why each fails.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from lqgame import (
    AssumptionError,
    NotStabilizingError,
    assumption_report,
    examples,
    palette,
    solve,
    solve_follower_riccati,
)
from lqgame.generate import random_game
from lqgame.starts import admissibility

from .. import plotting
from ..analysis import ROUNDING, TOL_X, fmt_rounding, iterations_to, relative_errors
from ..results import Tol

ID = "C5"
FIGURE = "C5-either-leader.png"
TITLE = "Either player can lead; on an (a2)-only game only the K-leader reaches the GARE point"
#: check-results (replication.results.Tol); keys not named (values, spectral radii, lambda_min(O_j), the
#: starts' norms) are headline numbers, to 1e-9, and counts and kinds exactly
TOLERANCES = {
    # errors, gaps and p.s.d.-order series over ||X*||: the absolute floor ROUNDING of the value matrices
    "*.X_error": Tol(atol=ROUNDING),
    "*.gap": Tol(atol=ROUNDING),
    "*.monotone": Tol(atol=ROUNDING),
    "*.side": Tol(atol=ROUNDING),
    # over a converged run their smallest values, and the final error, are at the floor: the claim
    # (X_j monotone, on the side of X* the theory says) is |x| <= ROUNDING
    "*.final_X_error": Tol(bound=ROUNDING),
    "*.min_monotone": Tol(bound=ROUNDING),
    "*.min_side": Tol(bound=ROUNDING),
    # the error messages quote eigenvalues to six digits: their words say what failed
    "a2_only.L_leader.*.message": Tol(words=True),
    # a start's kind is decided by the error model of _classify_L_start, which leaves a margin within
    # rounding "unresolved"; the counts follow from the kinds, compared one by one
    "a2_only.L_starts.kind": Tol(undecided="unresolved"),
    "a2_only.L_start_counts": Tol(skip=True),
}
#: the figure's title
HEADLINE = (
    "C5: either player can lead. Top: a Nash game ((a1) and (a2) hold): both leaders reach "
    "the same GARE point, L from below, K from above.\n"
    "Bottom: the (a2)-only game 'a2_only', whose GARE point is the upper value min_K max_L "
    "(not a Nash equilibrium): the K-leader reaches it, the L-leader cannot even start"
)
RUNS = (("L", "natural-gradient"), ("L", "quasi-newton"), ("K", "natural-gradient"), ("K", "quasi-newton"))
MAX_ITER = 20_000
SEARCH = range(50)
#: scales s of the random L-leader starts L0 = s E on the (a2)-only game, and how many per scale
START_SCALES = (0.1, 0.3, 1.0, 3.0, 10.0)
STARTS_PER_SCALE = (12, 3)
#: the ways an L-leader start can fail, in the order they are decided (``unresolved``: the error model
#: cannot decide whether the follower's equation has a stabilizing solution, see :func:`_unit_circle_margin`)
START_KINDS = ("no-solution", "unresolved", "indefinite", "O", "admissible")
#: a margin this many times its rounding bound (or less, down to one) is left unresolved: two machines'
#: margins differ by at most two bounds, so one decides "on the circle" only where no other decides "off"
UNRESOLVED_BAND = 4.0
#: how SUMMARY.md names each leader's update
ALGORITHMS = {
    ("L", "natural-gradient"): "natural gradient (Alg. 1, L leads)",
    ("L", "quasi-newton"): "quasi-Newton (Alg. 2, L leads)",
    ("K", "natural-gradient"): "natural gradient (Alg. 3, K leads)",
    ("K", "quasi-newton"): "quasi-Newton (K leads, ERRATA 15)",
}
#: how the figure draws each run
LOOK = {
    "L.natural-gradient": dict(
        plotting.STYLE["natural-gradient"], ls="-", label="L leads, natural gradient (Alg. 1)"
    ),
    "L.quasi-newton": dict(plotting.STYLE["quasi-newton"], ls="-", label="L leads, quasi-Newton (Alg. 2)"),
    "K.natural-gradient": dict(
        plotting.STYLE["K-natural-gradient"], ls="--", label="K leads, natural gradient (Alg. 3)"
    ),
    "K.quasi-newton": dict(plotting.STYLE["K-quasi-newton"], ls="--", label="K leads, quasi-Newton"),
}
#: errors below this are rounding: not drawn
FLOOR = 1e-16
#: series with fewer points carry markers
FEW_POINTS = 60
#: panel (f): each kind of start, as its bar's label, in words, and its bar's colour
START_LABELS = {
    "no-solution": "no stabilizing\nRiccati solution",
    "unresolved": "unresolved\n(within rounding)",
    "indefinite": "R1 + B1'XB1 ⊁ 0\n(f(·, L0) unbounded)",
    "O": "best response,\nbut O_0 ⊁ 0",
    "admissible": "admissible",
}
START_WORDS = {
    "no-solution": "no stabilizing Riccati solution",
    "unresolved": "unresolved (within rounding)",
    "indefinite": "R1 + B1'XB1 ⊁ 0",
    "O": "O_0 ⊁ 0",
    "admissible": "admissible",
}
START_COLORS = {
    "no-solution": plotting.GREY["failed"],
    "unresolved": plotting.GREY["undecided"],
    "indefinite": palette.HUES["red"],
    "O": palette.HUES["orange"],
    "admissible": palette.HUES["green"],
}


def _pick_nash_game():
    """The first seed of :data:`SEARCH` whose game admits both zero starts."""
    for seed in SEARCH:
        game = random_game(seed, 3, 2, 2, "nash")
        report = assumption_report(game)
        if (
            admissibility(game, "L", np.zeros((game.m2, game.n)), report).admissible
            and admissibility(game, "K", np.zeros((game.m1, game.n)), report).admissible
        ):
            return seed, game, report
    raise RuntimeError(f"no seed in {SEARCH} admits both zero starts")  # pragma: no cover


def _series(history, gare, leader) -> dict:
    """Errors, signed value gaps and the p.s.d.-order quantities the theory asserts for this leader.

    ``monotone[j-1] = lambda_min(X_j - X_{j-1})`` (L leads) or ``lambda_min(X_{j-1} - X_j)`` (K leads);
    ``side[j] = lambda_min(X* - X_j)`` (L) or ``lambda_min(X_j - X*)`` (K); all over ``||X*||_2``.
    """
    scale = float(np.linalg.norm(gare.X, 2))
    sign = 1.0 if leader == "L" else -1.0
    Xs = [np.asarray(it.X) for it in history]

    def lmin(M):
        """``lambda_min`` of the symmetric part of ``M``, over ``||X*||_2``."""
        return float(np.linalg.eigvalsh(0.5 * (M + M.T))[0]) / scale

    X_err = relative_errors(Xs, gare.X)
    return {
        "X_error": X_err,
        "iterations_to_tol": iterations_to(X_err, TOL_X),
        "gap": [(it.value - gare.value) / abs(gare.value) for it in history],
        "monotone": [lmin(sign * (b - a)) for a, b in zip(Xs, Xs[1:])],
        "side": [lmin(sign * (gare.X - X)) for X in Xs],
        "rho": [it.spectral_radius for it in history],
        "O_min": [it.O_min for it in history],
    }


def _run(ctx, game, name, gare, leader, update, width=None) -> dict:
    """One leader from zero, every iterate recorded: its series (:func:`_series`) and their extremes."""
    res = ctx.solve(
        game,
        f"{name}.{leader}.{update}",
        gare=gare,
        label=f"{leader} leads, {palette.NAMES[update]}",
        width=width,
        leader=leader,
        update=update,
        max_iter=MAX_ITER,
    )
    out = {
        "leader": leader,
        "update": update,
        "converged": res.converged,
        "iterations": res.iterations,
        "reason": res.reason,
        "value": res.value,
        "final_X_error": float(np.linalg.norm(res.X - gare.X) / np.linalg.norm(gare.X)),
        **_series(res.history, gare, leader),
    }
    out["min_monotone"] = min(out["monotone"]) if out["monotone"] else None
    out["min_side"] = min(out["side"])
    out["max_rho"] = max(out["rho"])
    ctx.log(f"{name}, {leader} leads, {update}: {res.iterations} iterations, converged={res.converged}")
    return out


def _unit_circle_margin(game, L0) -> float:
    """How far the follower's pencil at ``L0`` keeps its eigenvalues from the unit circle, in rounding units.

    The follower's DARE on ``(A_L, B1)``, ``A_L = A - B2 L0``, with state cost ``Qt = Q - L0'R2L0`` has
    a stabilizing solution only if the pencil ``H - lambda J``,
    ``H = [[A_L, 0, B1], [-Qt, I, 0], [0, 0, R1]]``, ``J = [[I, 0, 0], [0, A_L', 0], [0, -B1', 0]]``
    (scipy's extended pencil), has no eigenvalue on the unit circle. QZ computes each finite
    eigenvalue within ``r_i = kappa_i N u (||H||_F + |lambda_i| ||J||_F)`` (a backward error of
    ``N u`` of the pencil, ``N = 2n + m1`` its order, times the eigenvalue's condition number
    ``kappa_i = ||x|| ||y|| / |y^H J x|``). Returns ``min_i | |lambda_i| - 1 | / r_i``: at most 1 for an
    eigenvalue on the circle to working precision. On the (a2)-only game the indefinite ``Qt``
    puts simple eigenvalue pairs exactly on the circle for most starts (the symplectic structure
    keeps them there), at ``| |lambda| - 1 |`` of a few ``u``; the others stay ``O(0.1)`` away.
    """
    g = game.folded()
    L = g.folded_policy("L", np.asarray(L0, dtype=float))
    n, m = g.n, g.m1
    A_L, Qt = g.A - g.B2 @ L, g.Q - L.T @ g.R2 @ L
    Z, I, Zm = np.zeros((n, n)), np.eye(n), np.zeros((m, n))
    H = np.block([[A_L, Z, g.B1], [-Qt, I, Zm.T], [Zm, Zm, g.R1]])
    J = np.block([[I, Z, Zm.T], [Z, A_L.T, Zm.T], [Zm, -g.B1.T, np.zeros((m, m))]])
    lam, left, right = sla.eig(H, J, left=True, right=True)
    u = np.finfo(float).eps / 2
    margins = []
    for i in np.flatnonzero(np.isfinite(lam)):
        x, y = right[:, i], left[:, i]
        kappa = np.linalg.norm(x) * np.linalg.norm(y) / abs(np.vdot(y, J @ x))
        r = kappa * H.shape[0] * u * (np.linalg.norm(H) + abs(lam[i]) * np.linalg.norm(J))
        margins.append(abs(abs(lam[i]) - 1.0) / r)
    return float(min(margins))


def _classify_L_start(game, L0) -> dict:
    """Why an L-leader start fails on the (a2)-only game (or that it does not).

    The kinds are decided in the order of :data:`START_KINDS`. First whether the follower's Riccati
    equation at ``L0`` has a stabilizing solution, decided by the error model of
    :func:`_unit_circle_margin` (not by which check of the library's solver trips first, which
    rounding can change where the pencil has eigenvalues on the circle): a margin of at most 1 is
    ``no-solution``, up to :data:`UNRESOLVED_BAND` ``unresolved``. Beyond it, the library's follower
    solve and admissibility check decide: ``indefinite`` (``R1 + B1'XB1`` is not positive definite),
    ``O`` (``O_0`` is not), or ``admissible``.
    """
    margin = _unit_circle_margin(game, L0)
    if margin <= UNRESOLVED_BAND:
        kind = "no-solution" if margin <= 1.0 else "unresolved"
        return {"kind": kind, "message": "the follower's pencil has an eigenvalue on the unit circle"}
    try:
        solve_follower_riccati(game, L0)
    except NotStabilizingError as exc:
        kind = "indefinite" if "not positive definite" in str(exc) else "no-solution"
        return {"kind": kind, "message": str(exc)}
    s = admissibility(game, "L", L0)
    return {"kind": "admissible" if s.admissible else s.failed, "message": s.reason}


def _try_L_leader(game, L0, check: bool) -> dict:
    """The quasi-Newton L-leader from ``L0``: how it ends (converged, stopped, or the error it raises)."""
    try:
        res = solve(game, leader="L", update="quasi-newton", init=L0, check=check, max_iter=MAX_ITER)
    except (AssumptionError, NotStabilizingError) as exc:
        return {
            "outcome": type(exc).__name__,
            "message": str(exc),
            "iterates": len(getattr(exc, "history", None) or ()),
        }
    return {
        "outcome": "converged" if res.converged else "stopped",
        "message": res.reason,
        "iterates": len(res.history),
        "value": res.value,
    }


def _nash(ctx) -> tuple[dict, list[dict]]:
    """All four leaders from zero on the random Nash game.

    Returns
    -------
    nash : dict
        The game's seed, point, value and the runs.
    summary : list of dict
        One SUMMARY row per run.
    """
    seed, game, report = _pick_nash_game()
    gare = report.gare
    runs = {f"{leader}.{update}": _run(ctx, game, "nash", gare, leader, update) for leader, update in RUNS}
    summary = []
    for r in runs.values():
        way = "increasing" if r["leader"] == "L" else "decreasing"
        summary.append(
            {
                "game": f"random Nash game (random_game({seed}, 3, 2, 2))",
                "algorithm": ALGORITHMS[r["leader"], r["update"]],
                "iterations": r["iterations_to_tol"],
                "cost": gare.value,
                "note": (
                    f"from {r['leader']}0 = 0; X_j {way}: min λmin = {fmt_rounding(r['min_monotone'])} "
                    f"(of ‖X*‖), max ρ = {r['max_rho']:.4f}"
                ),
            }
        )
    return {"seed": seed, "point": report.point, "value": gare.value, "runs": runs}, summary


def _a2_K_leader(ctx, gare) -> tuple[dict, list[dict]]:
    """Both K-leader updates from ``K0 = 0`` on ``a2_only``, and their SUMMARY rows."""
    runs, summary = {}, []
    for update in ("natural-gradient", "quasi-newton"):
        # m1 = 1: the two K-leader updates coincide; the wider natural-gradient line stays visible
        width = 4.0 if update == "natural-gradient" else None
        r = runs[f"K.{update}"] = _run(ctx, "a2_only", "a2_only", gare, "K", update, width)
        summary.append(
            {
                "game": "a2_only (upper value)",
                "algorithm": ALGORITHMS["K", update],
                "iterations": r["iterations_to_tol"],
                "cost": gare.value,
                "note": (
                    f"from K0 = 0; X_j non-increasing (min λmin(X_(j−1) − X_j)/‖X*‖ = "
                    f"{fmt_rounding(r['min_monotone'])}), X_j ⪰ X* (min {fmt_rounding(r['min_side'])})"
                ),
            }
        )
    return runs, summary


def _a2_L_starts(ctx, game, gare) -> list[dict]:
    """Why each L-leader start on ``a2_only`` fails: random starts ``L0 = s E``, then ``0`` and ``L*``."""
    rng = ctx.rng("L-starts")
    starts = []
    for s in START_SCALES:
        for _ in range(ctx.size(*STARTS_PER_SCALE)):
            L0 = s * rng.standard_normal((game.m2, game.n))
            c = _classify_L_start(game, L0)
            if c["kind"] == "admissible":  # never seen; then run it and record the outcome
                c["run"] = _try_L_leader(game, L0, False)
            starts.append({"scale": s, "norm": float(np.linalg.norm(L0)), "kind": c["kind"]})
    for what, L0 in (("L0 = 0", np.zeros((game.m2, game.n))), ("L0 = L*", gare.L)):
        starts.append(
            {
                "scale": None,
                "norm": float(np.linalg.norm(L0)),
                "kind": _classify_L_start(game, L0)["kind"],
                "what": what,
            }
        )
    return starts


def _a2_only(ctx) -> tuple[dict, list[dict]]:
    """The (a2)-only game: the K-leaders converge, the L-leader is refused or cannot start.

    Returns
    -------
    a2_only : dict
        Its point and value, the K-leaders' runs, the L-leader's attempts and the starts' kinds.
    summary : list of dict
        The K-leaders' rows and the L-leader's.
    """
    a2 = examples.load("a2_only")
    report = assumption_report(a2)
    gare = report.gare
    runs, summary = _a2_K_leader(ctx, gare)
    # the L-leader: refused with check=True; with check=False from L0 = 0 and from L*
    zero = np.zeros((a2.m2, a2.n))
    L_leader = {
        "check=True, L0 = 0": _try_L_leader(a2, zero, True),
        "check=False, L0 = 0": _try_L_leader(a2, zero, False),
        "check=False, L0 = L*": _try_L_leader(a2, gare.L, False),
    }
    starts = _a2_L_starts(ctx, a2, gare)
    counts = {k: sum(s["kind"] == k for s in starts) for k in START_KINDS}
    outcome = L_leader["check=False, L0 = 0"]["outcome"]
    ctx.log(f"a2_only, L leads: {outcome} at L0 = 0; sampled starts {counts}")
    summary.append(
        {
            "game": "a2_only (upper value)",
            "algorithm": "L leads (check=False)",
            "iterations": None,
            "cost": gare.value,
            "note": (
                f"raises {outcome} before the first update at L0 = 0 and at L0 = L*: the follower has no "
                f"best response; {counts['admissible']} of {len(starts)} sampled starts admissible"
            ),
        }
    )
    return {
        "point": report.point,
        "value": gare.value,
        "E1_min": report.E1_min,
        "runs": runs,
        "L_leader": L_leader,
        "L_starts": starts,
        "L_start_counts": counts,
    }, summary


def compute(ctx) -> dict:
    """The four leaders on a Nash game, and the K- and L-leaders on ``a2_only``.

    Returns the numbers of ``results/C5.json``.
    """
    ctx.set_blueprint(blueprint)
    nash, summary = _nash(ctx)
    a2, a2_rows = _a2_only(ctx)
    return {"nash": nash, "a2_only": a2, "rounding": ROUNDING, "summary": summary + a2_rows}


def blueprint(layout):
    """What ``recordings/C5.rrd`` shows on first open, beside the figure.

    Top row, the random Nash game (panels (a), (b)): log10 ‖X_j − X*‖/‖X*‖ of the
    four runs (L or K leads, natural gradient or quasi-Newton) and their values
    f(K_j, L_j), which approach f* from below when L leads and from above when K
    leads. Bottom row, 'a2_only' (panel (d)): the K-leader's error and value (the
    L-leader cannot start there, so it has no run). Right: the closed-loop
    eigenvalues of the Nash game's four runs.
    """
    nash = [f"nash.{leader}.{update}" for leader, update in RUNS]
    a2 = ["a2_only.K.natural-gradient", "a2_only.K.quasi-newton"]
    grid = layout.grid(
        layout.series_view("log10_error_X", nash, title="random Nash game: log10 ‖X_j − X*‖/‖X*‖"),
        layout.series_view("value", nash, title="random Nash game: f(K_j, L_j) (L leads: up to f*, K: down)"),
        layout.series_view("log10_error_X", a2, title="'a2_only', K leads: log10 ‖X_j − X*‖/‖X*‖"),
        layout.series_view("value", a2, title="'a2_only', K leads: f(K_j, L_j) down to the upper value"),
        columns=2,
    )
    return layout.row(
        grid, layout.eigenvalue_view(nash, title="closed-loop eigenvalues, random Nash game"), shares=[3, 2]
    )


# ------------------------------------------------------------------ figure
def _draw(ax, runs, key_name, *, offset=0, positive=False, final=False):
    """One series of each run per leader iteration, markers while a run is short, from ``offset``."""
    for key, r in runs.items():
        st = LOOK[key]
        y = np.asarray(r[key_name], dtype=float)
        if positive:
            y = plotting.above(y, FLOOR)
        plotting.series(
            ax,
            np.arange(offset, offset + len(y)),
            y,
            st,
            few=FEW_POINTS,
            ms=4,
            label=f"{st['label']}: {r['iterations']} it."
            + (f", final ‖X − X*‖/‖X*‖ = {r['final_X_error']:.0e}" if final else ""),
        )


def _nash_panels(axes, nash: dict, rounding: float) -> None:
    """(a)-(c) The Nash game: errors, values approaching f* from either side, monotone value matrices."""
    ax = axes[0]
    _draw(ax, nash["runs"], "X_error", positive=True, final=True)
    plotting.error_axis(ax, FLOOR, "‖X_j − X*‖_F / ‖X*‖_F (log scale)")
    ax.set_title(f"(a) random_game({nash['seed']}, n=3, m1=2, m2=2), Nash, from L0 = 0 / K0 = 0", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    ax = axes[1]
    _draw(ax, nash["runs"], "gap")
    ax.axhline(0.0, color=plotting.INK, lw=0.8)
    ax.set_yscale("symlog", linthresh=1e-12)
    ax.set_ylabel("(f(K_j, L_j) − f*) / |f*|   (symlog scale)")
    ax.set_title("(b) the value approaches f* from below (L leads) and from above (K leads)", fontsize=9)
    plotting.note(
        ax,
        f"f* = Tr(X*Σ) = {nash['value']:.6g}\nL leads: f_j = g(L_j) = min_K f(K, L_j) ≤ f*\n"
        f"K leads: f_j = h(K_j) = max_L f(K_j, L) ≥ f*",
        loc="lower right",
        fontsize=7,
    )
    ax = axes[2]
    _draw(ax, nash["runs"], "monotone", offset=1)
    plotting.rounding_band(ax, rounding)
    ax.set_ylabel("λmin(±(X_j − X_(j−1))) / ‖X*‖   (symlog scale)")
    ax.set_title("(c) monotone value matrices: increasing for L, decreasing for K", fontsize=9)
    plotting.note(
        ax,
        "+ for L leads (X_j increasing), − for K leads (decreasing)\nmin over j:\n"
        + "\n".join(
            f"{plotting.short(LOOK[k]['label'])}: {fmt_rounding(r['min_monotone'])}"
            for k, r in nash["runs"].items()
        ),
        loc="upper right",
        fontsize=7,
    )


def _pair_panel(
    ax, runs: dict, keys: tuple[str, str], labels: tuple[str, str], *, ms, offsets=(0, 0)
) -> None:
    """Two series of each K-leader run: the first with open markers of size ``ms(key)``, the second dotted."""
    first, second = keys
    for key, r in runs.items():
        st = LOOK[key]
        ax.plot(
            np.arange(offsets[0], offsets[0] + len(r[first])),
            r[first],
            color=st["color"],
            ls=st["ls"],
            marker=st["marker"],
            ms=ms(key),
            mfc="none",
            label=f"{st['label']}: {labels[0]}",
        )
        ax.plot(
            np.arange(offsets[1], offsets[1] + len(r[second])),
            r[second],
            color=st["color"],
            ls=":",
            marker=st["marker"],
            ms=3,
            label=f"{st['label']}: {labels[1]}",
        )


def _a2_panels(axes, a2: dict, rounding: float) -> None:
    """(d), (e) The K-leader on ``a2_only``: errors and values, then the p.s.d. order and side."""
    ax = axes[0]
    masked = {
        k: {**r, **{q: plotting.above(r[q], FLOOR) for q in ("X_error", "gap")}}
        for k, r in a2["runs"].items()
    }
    _pair_panel(
        ax,
        masked,
        ("X_error", "gap"),
        ("‖X_j − X*‖/‖X*‖", "(f_j − f*)/|f*|"),
        ms=lambda key: 5 if key.endswith("natural-gradient") else 8,
    )
    plotting.error_axis(ax, FLOOR, "relative error (log scale)")
    ax.set_xlabel("leader iteration j")
    ax.set_title("(d) 'a2_only', K leads from K0 = 0: converges to the upper value", fontsize=9)
    ax.legend(fontsize=6.5, loc="lower left")
    plotting.note(
        ax,
        f"f* = {a2['value']:.6g} (GARE, upper value)\nλmin(R1 + B1'X*B1) = {a2['E1_min']:.3f} < 0:\n"
        f"K* does not minimize f(·, L*): no saddle\nm1 = 1: the two K-leader updates coincide",
        loc="upper right",
        fontsize=7,
    )
    ax = axes[1]
    _pair_panel(
        ax,
        a2["runs"],
        ("monotone", "side"),
        ("λmin(X_(j−1) − X_j)/‖X*‖", "λmin(X_j − X*)/‖X*‖"),
        ms=lambda key: 6,
        offsets=(1, 0),
    )
    plotting.rounding_band(ax, rounding)
    ax.set_xlabel("leader iteration j")
    ax.set_ylabel("p.s.d.-order quantity (≥ 0 as the theory says)")
    ax.set_title("(e) 'a2_only', K leads: X* ⪯ X_j ⪯ X_(j−1)", fontsize=9)
    ax.legend(fontsize=6.5, loc="lower left")


def _starts_panel(ax, a2: dict) -> None:
    """(f) Why each L-leader start on ``a2_only`` fails, as counts per kind."""
    counts = a2["L_start_counts"]
    keys = [k for k in START_LABELS if k != "unresolved" or counts.get(k)]  # the band shows only when used
    bars = ax.bar(np.arange(len(keys)), [counts[k] for k in keys], color=[START_COLORS[k] for k in keys])
    ax.bar_label(bars, fontsize=8)
    ax.set_xticks(np.arange(len(keys)))
    ax.set_xticklabels([START_LABELS[k] for k in keys], fontsize=7.5)
    ax.set_xlabel("why the L-leader cannot start from L0")
    ax.set_ylabel("number of L-leader starts L0")
    ax.set_title(f"(f) 'a2_only', L leads: none of {len(a2['L_starts'])} starts is admissible", fontsize=9)
    marks = {s["what"]: s["kind"] for s in a2["L_starts"] if s.get("what")}
    ll = a2["L_leader"]
    plotting.note(
        ax,
        (
            f"starts: L0 = 0, L0 = L* and L0 = sE, E ~ N(0, 1), s ∈ {{0.1, 0.3, 1, 3, 10}}\n"
            f"L0 = 0: {START_WORDS[marks['L0 = 0']]};  L0 = L*: {START_WORDS[marks['L0 = L*']]}\n"
            f"solve(leader='L'): {ll['check=True, L0 = 0']['outcome']} (refused: (a1) fails)\n"
            f"solve(leader='L', check=False) from L0 = 0 and from L*:\n"
            f"{ll['check=False, L0 = 0']['outcome']}, {ll['check=False, L0 = L*']['outcome']} before the "
            f"first update:\nthe follower (K) has no best response, so g(L) = min_K f(K, L)\n"
            f"does not exist and the L-leader has nothing to ascend"
        ),
        loc="upper right",
        fontsize=6.8,
    )
    ax.set_ylim(0, max(counts.values()) * 1.9 + 1)


def plot(results: dict, path) -> None:
    """Draw ``C5-either-leader.png`` at ``path`` from ``C5.json`` as read back (``results``)."""
    fig, axes = plotting.figure(2, 3, width=16, height=9.4, title=HEADLINE)
    _nash_panels(axes[0], results["nash"], results["rounding"])
    _a2_panels(axes[1], results["a2_only"], results["rounding"])
    _starts_panel(axes[1, 2], results["a2_only"])
    for a in axes[0]:
        plotting.iteration_axis(a)
        a.set_xlim(left=-0.3)
    plotting.save(fig, path)
