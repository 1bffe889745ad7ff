"""C7: larger admissible step sizes (contribution 2), and where stability is lost.

The key lemma of Algorithm 1 (ERRATA 7) admits any natural-gradient step
``eta_j <= 1/lambda_max(O_j)``, twice the step ``1/(2 lambda_max(O_j))`` of the convergence
theorem; Algorithm 2 admits ``0 < eta < 1`` (ERRATA 8). On ``ill_conditioned`` (``m2 = 2``,
``cond(O*) = 77``, where natural gradient and quasi-Newton differ) the figure sweeps a
fixed step (the library's ``step=``, an absolute ``eta``) and counts leader iterations from
``L0 = 0`` until ``||X_j - X*||_F/||X*||_F <= 1e-10`` (a run is stopped there by its callback):

- natural gradient with ``eta = c / lambda_max(O_0)``: along these runs ``lambda_max(O_j)``
  never exceeds ``lambda_max(O_0)``, so ``c <= 1`` is exactly the admissible range
  ``eta <= 1/lambda_max(O_j)`` at every iterate (checked per run from the history);
- quasi-Newton with ``eta`` itself (admissible: ``0 < eta < 1``).

A run that leaves the stabilizing set raises :class:`lqgame.NotStabilizingError`; it is
caught and marked with the iterate at which it failed. At ``eta = 1`` quasi-Newton's key
identity gives a zero Riccati increment (ERRATA 8): the run is given a budget and
reported as stalled if it makes no progress.

Local rates near ``L*`` (the prediction of C9's derivation, ERRATA 16): the error
``E_j = L_j - L*`` obeys ``E_{j+1} = (I - 2 eta O*) E_j + O(||E_j||^2)``, so its component along
the eigenvector ``u_i`` of ``O*``, ``u_i'E_j``, contracts by ``|1 - 2 eta lambda_i(O*)|``. With
``eta = c / lambda_max(O*)`` the top mode's factor is ``|1 - 2c|``: exactly 1 at the edge of the
admissible range, ``c = 1`` (no local linear contraction), above 1 beyond it; the best fixed
step is ``eta = 1/(lambda_min + lambda_max)`` (``c = 1/(1 + r)``, ``r = lambda_min/lambda_max``)
with factor ``(1 - r)/(1 + r)``. For each step, two runs start at ``L* + delta u_i w'``
(``delta = 1e-4 ||L*||``, ``w`` a random unit vector, ``u_i`` the bottom or the top eigenvector),
and the factor of ``||u_i'E_j||`` is fitted while it stays within three decades below and two
above its start (where the second-order terms, ``O(delta^2)``, are negligible). Zhang et al.'s
projected nested gradient cannot run on this game at all (its set ``Omega`` needs ``Q - zeta I``
positive definite; ``Q`` is indefinite): the figure records the library's refusal.
"""

from __future__ import annotations

import numpy as np

from lqgame import AssumptionError, NotStabilizingError, palette, solve

from .. import plotting
from ..analysis import ROUNDING, TOL_X, equilibrium, iterations_to, relative_errors
from ..results import Tol

ID = "C7"
FIGURE = "C7-step-sizes.png"
TITLE = "Larger admissible step sizes: iterations vs fixed step, where stability is lost, local factors"
GAME = "ill_conditioned"
#: natural gradient: eta = c / lambda_max(O_0)
NG_FRACTIONS = (0.3, 0.5, 0.7, 0.85, 0.95, 1.0, 1.01, 1.02, 1.05, 1.1, 1.25, 1.5, 2.0)
NG_FRACTIONS_QUICK = (1.0, 1.02, 1.5)
#: quasi-Newton: eta itself
QN_STEPS = (0.05, 0.1, 0.25, 0.4, 0.5, 0.6, 0.75, 0.9, 0.95, 0.99, 1.0, 1.01, 1.05, 1.25, 1.5)
QN_STEPS_QUICK = (0.25, 0.5, 1.0, 1.05)
#: near L*: eta = c / lambda_max(O*), plus c = 1/(1 + r) (the best fixed step)
LOCAL_FRACTIONS = (0.25, 0.5, 0.75, 0.9, 1.0, 1.005, 1.02)
LOCAL_FRACTIONS_QUICK = (0.5, 1.0)
#: SUMMARY.md lists the local factors from this c on (the edge of the range; the sweep is in the results)
EDGE = 0.9
START_OFFSET = 1e-4
MAX_ITER = 4_000
MAX_ITER_QUICK = 2_000
STALL_BUDGET = 300  # quasi-Newton at eta = 1
STALL_BUDGET_QUICK = 60
#: the default-step run's budget (as C1-C2's, so the run is shared)
DEFAULT_MAX_ITER = 20_000
#: the runs near L*: their budget, and the stop once a mode's component has decayed by DECAY
LOCAL_BUDGET = 150
LOCAL_BUDGET_QUICK = 80
DECAY = 1e-3
#: a mode's factor is fitted while its component stays within these multiples of its start
WINDOW = (1e-3, 1e2)
#: eta lambda_max(O_j) <= 1 up to this slack is admissible
SLACK = 1e-12
#: how a run of the sweeps ends
REACHED = "reached"
FAIL = "left the stabilizing set"
#: panel (c): each eigen-mode's colour and marker
MODE_COLORS = {"top": palette.HUES["red"], "bottom": palette.HUES["green"]}
MODE_MARKERS = {"top": "o", "bottom": "s"}
#: panel (a), (b): the mark of a run that made no progress
STALL_COLOR = palette.HUES["orange"]
#: panel (d): the natural-gradient steps c shown
RATIO_SHOWN = (1.0, 1.01, 1.02, 1.05, 1.1, 1.5)
#: check-results (replication.results.Tol); keys not named (steps, ratios eta lambda_max(O_j), spectral
#: radii, predicted factors) are headline numbers, to 1e-9; counts, failing iterates and outcomes
#: exactly (each is a threshold crossing with a margin far beyond its rounding)
TOLERANCES = {
    # ||X_j - X*||/||X*|| at a run's last iterate: the absolute floor ROUNDING of the value matrices
    "*.final_error": Tol(atol=ROUNDING),
    # |u_i'(L_j - L*)| over its start 1e-4 ||L*||: the floor ROUNDING ||L*|| of L_j over that start
    "local.modes.*.component": Tol(atol=ROUNDING / START_OFFSET),
    # a least-squares factor of those components over the window [1e-3, 1e2] x start, where each
    # carries at most ROUNDING / (1e-3 START_OFFSET) = 1e-5 relative; the slope of >= 20 points 1e-6
    "local.modes.*.observed": Tol(rtol=1e-6),
    "summary.observed_rate": Tol(rtol=1e-6),
    # the messages of the runs that left the stabilizing set quote spectral radii: their words
    "*.message": Tol(words=True),
}
#: the figure's title (a template: :meth:`str.format` fills in the numbers of the run)
HEADLINE = (
    "C7: fixed step sizes on '{game}' (m2 = 2, cond(O*) = {cond:.0f}), "
    "L leads from L0 = 0: every admissible step converges, the largest is the fastest,\n"
    "and stability is lost just beyond the admissible range; "
    "near L* the measured contraction factors follow |1 − 2ηλ_i(O*)|"
)


class _Reached(Exception):
    """Raised by the callback once ``||X_j - X*||/||X*|| <= TOL_X`` (stops the run there)."""


def _global_run(ctx, game, gare, update, eta, run, budget, **style) -> dict:
    """A fixed-step run from ``L0 = 0`` to ``TOL_X``, its failure or its budget, every iterate logged.

    Parameters
    ----------
    ctx : replication.context.Context
    game : lqgame.LQGame
    gare : lqgame.GARESolution
    update : str
        ``"natural-gradient"`` or ``"quasi-newton"``.
    eta : float
        The fixed step.
    run : str
        The run's name in the recording.
    budget : int
        The most leader iterations.
    **style
        How the recording draws the run.

    Returns
    -------
    dict
        How the run ended, where, and ``eta lambda_max(O_j)`` along it.
    """
    obs = ctx.observer(run, gare, policies=False, algorithm=update, **style)
    its = []
    scale = float(np.linalg.norm(gare.X))

    def callback(it):
        """Record the iterate; stop the run once it is within ``TOL_X`` of ``X*``."""
        its.append(it)
        obs(it)
        if np.linalg.norm(it.X - gare.X) / scale <= TOL_X:
            raise _Reached

    outcome, message = None, None
    try:
        res = solve(game, leader="L", update=update, step=eta, max_iter=budget, callback=callback)
        outcome, message = ("converged" if res.converged else "stalled"), res.reason
    except _Reached:
        outcome = REACHED
    except (NotStabilizingError, AssumptionError) as exc:
        outcome, message = FAIL, str(exc)
    finally:
        obs.close()
    ratio = [eta * it.O_max for it in its]  # eta * lambda_max(O_j): <= 1 is the admissible range
    errors = relative_errors([it.X for it in its], gare.X)
    return {
        "eta": eta,
        "outcome": outcome,
        "message": message,
        "iterates": len(its),
        "iterations_to_tol": iterations_to(errors, TOL_X),
        "failed_at": len(its) if outcome == FAIL else None,
        "admissible": bool(max(ratio) <= 1.0 + SLACK),
        "max_ratio": max(ratio),
        "ratio": ratio,
        "final_error": errors[-1],
        "max_rho": max(it.spectral_radius for it in its),
    }


def _modal_factor(series) -> float | None:
    """Least-squares factor of ``series[j]`` over its linear regime (at least 3 points, else None).

    The regime: from ``j = 1`` while the component stays within :data:`WINDOW` times its start
    (below, second-order terms of the error feed it; above, the run is no longer local).
    """
    e = np.asarray(series, dtype=float)
    inside = (e >= WINDOW[0] * e[0]) & (e <= WINDOW[1] * e[0])
    end = int(np.argmin(inside)) if not inside.all() else len(e)
    keep = np.arange(1, end)
    if keep.size < 3:
        return None
    return float(np.exp(np.polyfit(keep.astype(float), np.log(e[keep]), 1)[0]))


class _Decayed(Exception):
    """Raised by the callback once a modal component has decayed by :data:`DECAY` (stops the run)."""


def _local_run(ctx, game, gare, lam, U, w, c, budget, color=None) -> dict:
    """Fixed-``eta`` runs from ``L* + delta u_i w'``, ``u_i`` the bottom and the top eigenvector of ``O*``.

    Parameters
    ----------
    ctx : replication.context.Context
    game : lqgame.LQGame
    gare : lqgame.GARESolution
    lam, U : numpy.ndarray
        The eigenvalues (ascending) and eigenvectors of ``O*``.
    w : numpy.ndarray
        The unit vector of the start's offset.
    c : float
        The step as a multiple of ``1/lambda_max(O*)``.
    budget : int
        The most leader iterations per run.
    color : tuple of int, optional
        The recording's colour of the runs.

    Returns
    -------
    dict
        Per mode its predicted and observed factor, how the run ended and its component's decay.
    """
    eta = c / lam[-1]
    delta = START_OFFSET * float(np.linalg.norm(gare.L))
    out = {"c": c, "eta": eta, "predicted": float(np.max(np.abs(1.0 - 2.0 * eta * lam))), "modes": {}}
    for mode, i in (("bottom", 0), ("top", len(lam) - 1)):
        u = U[:, i]
        obs = ctx.observer(
            f"near-Lstar.{mode}-mode.c{c:.4f}",
            gare,
            policies=False,
            algorithm="natural-gradient",
            label=f"{mode} mode, η = {c:.4g}/λmax(O*)",
            color=color,
        )
        comp = []

        def callback(it, u=u, comp=comp, obs=obs):
            """Record the iterate and its component along ``u``; stop once that has decayed."""
            obs(it)
            comp.append(float(np.linalg.norm(u @ (np.asarray(it.L) - gare.L))))
            if comp[-1] < DECAY * comp[0]:
                raise _Decayed

        outcome = "ran"
        try:
            solve(
                game,
                leader="L",
                update="natural-gradient",
                step=eta,
                init=gare.L + delta * np.outer(u, w),
                max_iter=budget,
                callback=callback,
            )
        except _Decayed:
            outcome = "decayed"
        except (NotStabilizingError, AssumptionError):
            outcome = FAIL
        finally:
            obs.close()
        out["modes"][mode] = {
            "lambda": float(lam[i]),
            "predicted": float(abs(1.0 - 2.0 * eta * lam[i])),
            "observed": _modal_factor(comp),
            "outcome": outcome,
            "iterates": len(comp),
            "component": [x / comp[0] for x in comp],
        }
    return out


def _shade(algorithm: str, step: float, steps) -> tuple[int, int, int]:
    """The recording's colour of a run at ``step`` among ``steps``.

    The algorithm's hue, lighter for the smaller steps, the algorithm's own colour within the
    admissible range's largest ones.
    """
    inside = sorted(s for s in steps if s <= 1.0) or sorted(steps)
    outside = sorted(s for s in steps if s > 1.0)
    group = inside if step <= 1.0 else outside
    return palette.shades(algorithm, len(group))[group.index(step)]


def _last(run) -> int:
    """The iteration a sweep run ended at: the failing iterate, or the last one computed."""
    return run["iterates"] - 1 if run["failed_at"] is None else run["failed_at"]


def _ng_sweep(ctx, game, gare, O0_max: float) -> list[dict]:
    """Natural gradient at the fixed steps ``eta = c / lambda_max(O_0)``, from ``L0 = 0``."""
    budget = ctx.size(MAX_ITER, MAX_ITER_QUICK)
    fractions = ctx.size(NG_FRACTIONS, NG_FRACTIONS_QUICK)
    runs = []
    for c in fractions:
        run = _global_run(
            ctx,
            game,
            gare,
            "natural-gradient",
            c / O0_max,
            f"{GAME}.natural-gradient.c{c:.3f}",
            budget,
            label=f"η = {c:g}/λmax(O_0)",
            color=_shade("natural-gradient", c, fractions),
        )
        runs.append({"c": c, **run})
        ctx.log(f"natural gradient, eta = {c:g}/lmax(O_0): {run['outcome']} at iteration {_last(run)}")
    return runs


def _qn_sweep(ctx, game, gare) -> list[dict]:
    """Quasi-Newton at the fixed steps ``eta``, from ``L0 = 0`` (a short budget from ``eta = 1`` on)."""
    steps = ctx.size(QN_STEPS, QN_STEPS_QUICK)
    runs = []
    for eta in steps:
        run = _global_run(
            ctx,
            game,
            gare,
            "quasi-newton",
            eta,
            f"{GAME}.quasi-newton.eta{eta:.3f}",
            ctx.size(STALL_BUDGET, STALL_BUDGET_QUICK) if eta >= 1.0 else ctx.size(MAX_ITER, MAX_ITER_QUICK),
            label=f"η = {eta:g}",
            color=_shade("quasi-newton", eta, steps),
        )
        runs.append(run)
        ctx.log(f"quasi-Newton, eta = {eta:g}: {run['outcome']} at iteration {_last(run)}")
    return runs


def _local_sweep(ctx, game, gare, lam, U, best: float) -> list[dict]:
    """The runs near ``L*`` at ``eta = c / lambda_max(O*)``, ``c`` in the sweep and the best fixed step."""
    w = ctx.rng("local-start").standard_normal(game.n)
    w /= np.linalg.norm(w)
    budget = ctx.size(LOCAL_BUDGET, LOCAL_BUDGET_QUICK)
    fractions = sorted(set(ctx.size(LOCAL_FRACTIONS, LOCAL_FRACTIONS_QUICK)) | {best})
    local = [
        _local_run(ctx, game, gare, lam, U, w, c, budget, color=_shade("natural-gradient", c, fractions))
        for c in fractions
    ]
    for lr in local:
        ctx.log(
            f"near L*, eta = {lr['c']:.4f}/lmax(O*): "
            f"top mode predicted {lr['modes']['top']['predicted']:.5f}, "
            f"observed {lr['modes']['top']['observed']}"
        )
    return local


def _rows(
    gare, default_its: int, ng: list[dict], qn: list[dict], local: list[dict], best: float
) -> list[dict]:
    """The SUMMARY rows: the default step, the fastest fixed steps, and the local factors at the edge."""
    fast = min((x for x in ng if x["outcome"] == REACHED), key=lambda x: x["iterations_to_tol"])
    first_fail = min((x["c"] for x in ng if x["outcome"] == FAIL), default=None)
    rows = [
        {
            "game": GAME,
            "algorithm": "natural gradient (Alg. 1, L leads), default η_j = 1/(2λmax(O_j))",
            "iterations": default_its,
            "cost": gare.value,
            "note": "the convergence theorem's step",
        },
        {
            "game": GAME,
            "algorithm": f"natural gradient (Alg. 1, L leads), fixed η = {fast['c']:g}/λmax(O_0)",
            "iterations": fast["iterations_to_tol"],
            "cost": gare.value,
            "note": (
                f"fastest fixed step of the sweep; admissible at every iterate: {fast['admissible']}; "
                f"first c > 1 tried that leaves the stabilizing set: {first_fail}"
            ),
        },
        {
            "game": GAME,
            "algorithm": "quasi-Newton (Alg. 2, L leads), fixed η",
            "iterations": min(x["iterations_to_tol"] for x in qn if x["outcome"] == REACHED),
            "cost": gare.value,
            "note": (
                "η = 1/2 fastest; η = 1: "
                + next(x["outcome"] for x in qn if x["eta"] == 1.0)
                + "; every η > 1 tried leaves the stabilizing set: "
                + str(all(x["outcome"] == FAIL for x in qn if x["eta"] > 1.0))
            ),
        },
    ]
    for lr in (lr for lr in local if lr["c"] >= EDGE):
        rows.append(
            {
                "game": GAME + " (start near L*)",
                "algorithm": f"natural gradient (L leads), fixed η = {lr['c']:.4g}/λmax(O*)",
                "predicted_rate": lr["modes"]["top"]["predicted"],
                "observed_rate": lr["modes"]["top"]["observed"],
                "note": "factor of the top eigen-mode of O*, predicted |1 − 2ηλmax(O*)|"
                + ("; the best fixed step 1/(λmin + λmax)" if lr["c"] == best else ""),
            }
        )
    return rows


def compute(ctx) -> dict:
    """The fixed-step sweeps of both leaders from ``L0 = 0`` and the local factors near ``L*``.

    Returns the numbers of ``results/C7.json``.
    """
    ctx.set_blueprint(blueprint)
    game, gare, O_star = equilibrium(GAME)
    lam, U = np.linalg.eigh(O_star)
    r = float(lam[0] / lam[-1])
    default = ctx.solve(
        GAME,
        f"{GAME}.natural-gradient",
        gare=gare,
        label="default η_j = 1/(2λmax(O_j))",
        width=3.5,
        leader="L",
        update="natural-gradient",
        max_iter=DEFAULT_MAX_ITER,
    )
    O0_max = default.history[0].O_max
    default_its = iterations_to(relative_errors([it.X for it in default.history], gare.X), TOL_X)
    ng = _ng_sweep(ctx, game, gare, O0_max)
    qn = _qn_sweep(ctx, game, gare)
    try:  # Zhang et al.'s projected nested gradient on this game
        solve(game, leader="L", update="projected-gradient", max_iter=1)
        projected = "ran"
    except AssumptionError as exc:
        projected = str(exc)
    best = 1.0 / (1.0 + r)
    local = _local_sweep(ctx, game, gare, lam, U, best)
    return {
        "game": GAME,
        "cost": gare.value,
        "O_eigenvalues": lam.tolist(),
        "ratio_r": r,
        "O0_max": O0_max,
        "tol_X": TOL_X,
        "best_fraction": best,
        "best_factor": (1.0 - r) / (1.0 + r),
        "default": {"iterations_to_tol": default_its, "iterations": default.iterations},
        "ng_within_range_all_reached": all(x["outcome"] == REACHED for x in ng if x["c"] <= 1.0),
        "ng_beyond_range_all_failed": all(x["outcome"] == FAIL for x in ng if x["c"] > 1.0),
        "natural_gradient": ng,
        "quasi_newton": qn,
        "local": local,
        "start_offset": START_OFFSET,
        "projected_gradient": projected,
        "summary": _rows(gare, default_its, ng, qn, local, best),
    }


# ------------------------------------------------------------------ figure
def blueprint(layout):
    """What ``recordings/C7.rrd`` shows on first open, beside the figure.

    Tab "natural gradient" (in front, panels (a), (d)): log10 ‖X_j − X*‖/‖X*‖ of every
    fixed step η = c/λmax(O_0) with c ≤ 1 (lighter: smaller c; the larger the step,
    the fewer iterations) beside the default step's run, and of the steps c > 1 over
    iterations 0–10, each ending where the next iterate would leave the stabilizing
    set; the closed-loop eigenvalues of the default run and of c = 1 and c = 1.01.
    Tab "quasi-Newton" (panel (b)): the same error for η ≤ 1/2 and for η ≥ 1/2
    (fastest at 1/2; at η = 1 the run stalls). Tab "near L*" (panel (c)): runs started
    on the top and on the bottom eigen-mode of O*, each fixed step.
    """
    ng_in = [f"{GAME}.natural-gradient"] + layout.runs.select(
        f"{GAME}.natural-gradient.c0.*", f"{GAME}.natural-gradient.c1.000"
    )
    ng_out = [r for r in layout.runs.select(f"{GAME}.natural-gradient.c*") if r not in ng_in]
    ng = layout.row(
        layout.column(
            layout.series_view(
                "log10_error_X", ng_in, title="log10 ‖X_j − X*‖/‖X*‖, fixed steps c ≤ 1 and the default"
            ),
            layout.series_view(
                "log10_error_X",
                ng_out,
                first=10,
                title="c > 1: log10 ‖X_j − X*‖/‖X*‖ until the stabilizing set is left, iterations 0–10",
                legend="RightTop",
            ),
        ),
        layout.eigenvalue_view(
            [f"{GAME}.natural-gradient", f"{GAME}.natural-gradient.c1.000", f"{GAME}.natural-gradient.c1.010"]
        ),
        shares=[3, 2],
        name="natural gradient: fixed steps η = c/λmax(O_0)",
    )
    small = layout.runs.select(
        *[f"{GAME}.quasi-newton.eta0.{d}*" for d in "01234"], f"{GAME}.quasi-newton.eta0.5*"
    )
    large = layout.runs.select(
        f"{GAME}.quasi-newton.eta0.5*", *[f"{GAME}.quasi-newton.eta0.{d}*" for d in "6789"]
    )
    large += layout.runs.select(f"{GAME}.quasi-newton.eta1.000")
    qn = layout.row(
        layout.series_view("log10_error_X", small, title="quasi-Newton, η ≤ 1/2: log10 ‖X_j − X*‖/‖X*‖"),
        layout.series_view("log10_error_X", large, title="quasi-Newton, η ≥ 1/2: log10 ‖X_j − X*‖/‖X*‖"),
        name="quasi-Newton: fixed steps η",
    )
    local = layout.row(
        *[
            layout.series_view(
                "log10_error_X",
                [f"near-Lstar.{m}-mode.*"],
                title=f"start on the {m} mode of O*: log10 ‖X_j − X*‖/‖X*‖",
            )
            for m in ("top", "bottom")
        ],
        name="near L*: each eigen-mode of O*",
    )
    return layout.tabs(ng, qn, local)


def _sweep(ax, runs, xkey, color, marker, top):
    """Iterations to the tolerance against the step; marks (at ``top``) for the failed and stalled runs."""
    ok = [x for x in runs if x["outcome"] == REACHED]
    ax.plot(
        [x[xkey] for x in ok],
        [x["iterations_to_tol"] for x in ok],
        color=color,
        marker=marker,
        ms=6,
        label="reached ‖X_j − X*‖/‖X*‖ ≤ 1e-10",
    )
    bad = [x for x in runs if x["outcome"] == FAIL]
    if bad:
        ax.scatter(
            [x[xkey] for x in bad],
            [top] * len(bad),
            marker="x",
            s=70,
            color=plotting.INK,
            zorder=4,
            label="left the stabilizing set (NotStabilizingError)",
        )
    stall = [x for x in runs if x["outcome"] in ("stalled", "converged") and x["iterations_to_tol"] is None]
    if stall:
        ax.scatter(
            [x[xkey] for x in stall],
            [top] * len(stall),
            marker="^",
            s=70,
            color=STALL_COLOR,
            zorder=4,
            label=f"no progress: stopped after {stall[0]['iterates'] - 1} iterations",
        )


def _sweep_axes(ax, runs, xkey: str, title: str, bottom: float, top: float) -> None:
    """The axes of a sweep panel: iterations on a log scale from ``bottom``, the steps from 0."""
    ax.set_yscale("log")
    ax.set_xlim(0, max(x[xkey] for x in runs) * 1.03)
    ax.set_ylim(bottom, top * 1.4)
    ax.set_ylabel("leader iterations to ‖X_j − X*‖/‖X*‖ ≤ 1e-10 (log scale)")
    ax.set_title(title, fontsize=9)


def _fails(runs, key: str) -> str:
    """The first non-stabilizing iterate of each failed run, by its step."""
    return ", ".join(f"{x[key]:g}: {x['failed_at']}" for x in runs if x["outcome"] == FAIL)


def _ng_panel(ax, results: dict) -> None:
    """(a) Natural gradient: iterations against ``c``, the admissible range and the default step."""
    ng, lam, d = results["natural_gradient"], results["O_eigenvalues"], results["default"]
    col = plotting.STYLE["natural-gradient"]["color"]
    top = 1.6 * max(x["iterations_to_tol"] for x in ng if x["iterations_to_tol"] is not None)
    ax.axvspan(0, 1.0, color=col, alpha=0.08, lw=0, label="admissible: η ≤ 1/λmax(O_j) at every iterate")
    _sweep(ax, ng, "c", col, "o", top)
    ax.axhline(
        d["iterations_to_tol"],
        color=col,
        ls=":",
        lw=1.0,
        label=f"default η_j = 1/(2λmax(O_j)): {d['iterations_to_tol']} iterations",
    )
    c_star = results["O0_max"] / lam[-1]
    ax.axvline(c_star, color=plotting.GREY["marker"], ls="--", lw=0.8)
    ax.text(
        c_star,
        top / 2.2,
        " η = 1/λmax(O*)",
        fontsize=7,
        color=plotting.GREY["annotation"],
        rotation=90,
        va="top",
    )
    _sweep_axes(ax, ng, "c", "(a) natural gradient (Algorithm 1)", top / 30, top)
    ax.set_xlabel("fixed step η as a multiple c of 1/λmax(O_0):  η = c / λmax(O_0)")
    ax.legend(fontsize=6.8, loc="lower left")
    fast = min((x for x in ng if x["outcome"] == REACHED), key=lambda x: x["iterations_to_tol"])
    within = "every" if results["ng_within_range_all_reached"] else "NOT every"
    beyond = "every" if results["ng_beyond_range_all_failed"] else "NOT every"
    plotting.note(
        ax,
        (
            f"λmax(O_0) = {results['O0_max']:.4f}, λmax(O*) = {lam[-1]:.4f}\n"
            f"fastest: c = {fast['c']:g}, {fast['iterations_to_tol']} iterations\n"
            f"({d['iterations_to_tol'] / fast['iterations_to_tol']:.2f}× fewer than the default step)\n"
            f"{within} run with c ≤ 1 converged,\n{beyond} run with c > 1 left the stabilizing set;\n"
            f"first non-stabilizing iterate j, by c:\n{_fails(ng, 'c')}"
        ),
        loc="lower right",
        fontsize=7,
    )


def _qn_panel(ax, results: dict) -> None:
    """(b) Quasi-Newton: iterations against ``eta``, the admissible range ``0 < eta < 1``."""
    qn = results["quasi_newton"]
    colq = plotting.STYLE["quasi-newton"]["color"]
    topq = 1.6 * max(x["iterations_to_tol"] for x in qn if x["iterations_to_tol"] is not None)
    ax.axvspan(0, 1.0, color=colq, alpha=0.08, lw=0, label="admissible: 0 < η < 1")
    _sweep(ax, qn, "eta", colq, "s", topq)
    _sweep_axes(ax, qn, "eta", "(b) quasi-Newton (Algorithm 2)", 1, topq)
    ax.set_xlabel("fixed step η")
    ax.legend(fontsize=6.8, loc="upper left")
    plotting.note(
        ax,
        (
            "local factor |1 − 2η|: 0 at η = 1/2 (Newton, quadratic),\n1 at η = 1: the key identity's "
            "increment (4η − 4η²)V'O⁻¹V\nvanishes and X_j stops moving (ERRATA 8)\n"
            f"first non-stabilizing iterate j, by η: {_fails(qn, 'eta')}"
        ),
        loc="lower right",
        fontsize=7,
    )


def _local_panel(ax, results: dict) -> None:
    """(c) Near ``L*``: each eigen-mode's measured factor against ``|1 - 2 eta lambda_i(O*)|``."""
    cs = np.linspace(0.0, 1.08, 400)
    r = results["ratio_r"]
    ax.plot(cs, np.abs(1 - 2 * cs), color=MODE_COLORS["top"], lw=1.0, label="predicted, top mode |1 − 2c|")
    ax.plot(
        cs,
        np.abs(1 - 2 * cs * r),
        color=MODE_COLORS["bottom"],
        lw=1.0,
        label=f"predicted, bottom mode |1 − 2cr|, r = {r:.4f}",
    )
    ax.plot(
        cs,
        np.maximum(np.abs(1 - 2 * cs), np.abs(1 - 2 * cs * r)),
        color=plotting.INK,
        lw=2.0,
        alpha=0.35,
        label="predicted local factor max_i |1 − 2ηλ_i(O*)|",
    )
    mark = {
        m: dict(color=MODE_COLORS[m], marker=MODE_MARKERS[m], edgecolors=plotting.INK, linewidths=0.5)
        for m in MODE_COLORS
    }
    for lr in results["local"]:
        for mode in ("top", "bottom"):
            o = lr["modes"][mode]["observed"]
            if o is not None:
                ax.scatter([lr["c"]], [o], s=30, zorder=4, **mark[mode])
    for mode, u in (("top", "max"), ("bottom", "min")):
        ax.scatter([], [], label=f"measured, {mode} mode (start L* + δ u_{u} w')", **mark[mode])
    ax.axvline(
        results["best_fraction"],
        color=plotting.GREY["marker"],
        ls="--",
        lw=0.8,
        label="c = 1/(1 + r): the best fixed step",
    )
    ax.axvline(1.0, color=plotting.INK, ls=":", lw=0.9, label="c = 1: edge of the admissible range")
    ax.set_xlim(0, 1.08)
    ax.set_ylim(0, 1.2)
    ax.set_xlabel("fixed step η as a multiple c of 1/λmax(O*):  η = c / λmax(O*)")
    ax.set_ylabel("contraction factor per iteration of u_i'(L_j − L*)")
    ax.set_title(
        f"(c) near L* (δ = {results['start_offset']:g}‖L*‖): factor of each eigen-mode u_i of O*", fontsize=9
    )
    ax.legend(fontsize=6.5, loc="lower left")
    edge = next((lr for lr in results["local"] if lr["c"] == 1.0), None)
    lines = [
        f"best fixed step η = 1/(λmin + λmax): c = 1/(1 + r) = {results['best_fraction']:.4f},",
        f"factor (1 − r)/(1 + r) = {results['best_factor']:.5f} (default c = 1/2: {1 - r:.5f})",
    ]
    if edge is not None and edge["modes"]["top"]["observed"] is not None:
        lines.append(
            f"at the edge c = 1: top mode measured {edge['modes']['top']['observed']:.5f}, predicted 1"
        )
    lines.append("(a mode whose factor is ≈ 0 dies in one step: not measurable)")
    plotting.note(ax, "\n".join(lines), loc="lower right", fontsize=6.8)


def _ratio_panel(ax, results: dict) -> None:
    """(d) ``eta lambda_max(O_j)`` along the natural-gradient runs at the edge of the range and beyond."""
    shown = [x for x in results["natural_gradient"] if x["c"] in RATIO_SHOWN]
    cmap = plotting.plt.get_cmap(plotting.SEQUENTIAL)
    for k, x in enumerate(shown):
        y = np.asarray(x["ratio"])
        color = cmap(k / max(1, len(shown) - 1))
        ended = (
            f"reached the tolerance at j = {x['iterations_to_tol']}"
            if x["outcome"] == REACHED
            else f"left the stabilizing set at j = {x['failed_at']}"
        )
        ax.plot(np.arange(len(y)), y, color=color, lw=1.4, label=f"c = {x['c']:g}: {ended}")
        if x["outcome"] == FAIL:
            ax.scatter([len(y) - 1], [y[-1]], marker="x", s=60, color=color, zorder=4)
    ax.axhline(1.0, color=plotting.INK, ls=":", lw=0.9)
    plotting.iteration_axis(ax)
    ax.set_xlim(left=-0.3)
    ax.set_ylabel("η · λmax(O_j)   (≤ 1: admissible)")
    ax.set_ylim(0.8, 1.6)
    ax.set_title("(d) natural gradient: the step against the admissible bound along each run", fontsize=9)
    ax.legend(fontsize=6.5, loc="upper right")
    ran = results["projected_gradient"] == "ran"
    plotting.note(
        ax,
        (
            "× = last stabilizing iterate before NotStabilizingError\n"
            "Zhang et al.'s projected nested gradient cannot run here:\n"
            + ("it ran" if ran else "Ω = {L : Q − L'R2L ⪰ ζI} is empty (Q is indefinite)")
        ),
        loc="lower left",
        fontsize=7,
    )


def plot(results: dict, path) -> None:
    """Draw ``C7-step-sizes.png`` at ``path`` from ``C7.json`` as read back (``results``)."""
    lam = results["O_eigenvalues"]
    title = HEADLINE.format(game=results["game"], cond=lam[-1] / lam[0])
    fig, axes = plotting.figure(2, 2, width=13.5, height=9.6, title=title)
    _ng_panel(axes[0, 0], results)
    _qn_panel(axes[0, 1], results)
    _local_panel(axes[1, 0], results)
    _ratio_panel(axes[1, 1], results)
    plotting.save(fig, path)
