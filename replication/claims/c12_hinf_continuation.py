"""C12: H-infinity state feedback by policy gradient, through gamma-continuation (beyond the paper).

The paper's game is the discrete-time H-infinity state-feedback problem: the disturbance ``w`` is
the maximizer and ``R2 = gamma^2 I`` (``lqgame.hinf``). Under (a2) the controller can lead
(Section 8's K-leader), but its start must be admissible: the disturbance has a best response to
``K0`` only when ``||T_zw(K0)||_inf < gamma``. So the K-leader reaches a level near the optimal
``gamma*`` by gamma-continuation: a sweep of levels from ``2 ||T_zw(K_LQR)||_inf`` down to
``1.1 gamma*``, each level started from the previous level's controller, the next level halving
the gap between the current level and the norm its controller achieves
(:func:`lqgame.hinf.continuation`).

On two COMPleib systems sampled at 0.1 s (controlgym's ``he1``: helicopter, ``n = 4``, two controls;
``ac10``: aircraft, ``n = 10``, two controls; both in the issue's lists of systems where a weaker test
than the level test goes wrong), for the quasi-Newton and the natural-gradient K-leader: per level,
the level ``gamma_k`` against the H-infinity norm the leader's controller achieves (computed by the
level-set method, independently of any Riccati equation) and the exact design's; the leader's
iterations per level; the distance of the leader's controller to the exact design. ``gamma*`` is
bracketed by :func:`lqgame.hinf.optimal_level` (rtol 1e-6).
"""

from __future__ import annotations

import numpy as np

from lqgame import palette, solve_gare, systems
from lqgame.hinf import as_plant, continuation, optimal_level
from lqgame.hinf.plant import closed_loop_norm

from .. import plotting
from ..analysis import ROUNDING, fmt_power
from ..results import Tol

ID = "C12"
FIGURE = "C12-hinf-continuation.png"
TITLE = "H-infinity state feedback by the K-leader through gamma-continuation, beside the exact design"
CLAIMS = ("C12",)
#: check-results (replication.results.Tol); keys not named (the bracket of gamma*, its bisection deciding
#: with margins far above rounding; the H-infinity norms, to the width 1e-10 of their level-set bracket,
#: and the levels made from them) are headline numbers, to 1e-9; counts per level exactly
TOLERANCES = {
    # distances to the exact design's X and K: the absolute floor ROUNDING of the matrices compared
    "systems.*.runs.*.X_error": Tol(atol=ROUNDING),
    "systems.*.runs.*.K_error": Tol(atol=ROUNDING),
    # why the level below gamma* fails quotes an eigenvalue to six digits: its words
    "systems.*.lo_reason": Tol(words=True),
}
#: the figure's title
HEADLINE = (
    "C12 (beyond the paper): discrete-time H∞ state feedback by the K-leader through γ-continuation. "
    "Each level starts from the previous level's controller; the next level halves the gap\nbetween "
    "the level and the norm its controller achieves, down to 1.1 γ*. The achieved norms (level-set "
    "method, no Riccati equation) stay below the levels and equal the exact design's"
)
SYSTEMS = ("he1", "ac10")
METHODS = ("quasi-newton", "natural-gradient")
#: the level designed for, in units of gamma_hi
LEVEL = 1.1
TOL = 1e-10
#: the claim: the leader's controller within this of the exact design's at every level
DESIGN_TOL = 1e-8
#: distances below this are drawn at it (rounding)
FLOOR = 1e-17
#: how SUMMARY.md, the recording and the figure name each K-leader update
SUMMARY_NAMES = {
    "quasi-newton": "quasi-Newton, K leads, γ-continuation",
    "natural-gradient": "natural gradient (Alg. 3), K leads, γ-continuation",
}
UPDATE_NAMES = {"quasi-newton": "quasi-Newton", "natural-gradient": "natural gradient (Alg. 3)"}
LEGEND_NAMES = {
    "quasi-newton": "quasi-Newton (K leads)",
    "natural-gradient": "natural gradient (Alg. 3, K leads)",
}
#: how the figure draws each update: the K-leader's style
LOOK = {
    "quasi-newton": plotting.STYLE["K-quasi-newton"],
    "natural-gradient": plotting.STYLE["K-natural-gradient"],
}
#: panel (a): the colours of the bracket of gamma* and of the last level
BRACKET_COLOR = palette.HUES["green"]
TARGET_COLOR = palette.HUES["purple"]


class _LevelObserver:
    """``callback(k, gamma_k, iterate)`` of a sweep: one recorded run per level,
    ``<system>.levelNN.K.<method>``, with that level's GARE solution (for the error series) and the
    method's palette colour."""

    def __init__(self, ctx, plant, name: str, method: str):
        """Record the runs of ``method``'s sweep on ``plant`` (the system ``name``) in ``ctx``."""
        self.ctx, self.plant, self.name, self.method = ctx, plant, name, method
        self.current: tuple[int, object] | None = None

    def __call__(self, k: int, gamma: float, it) -> None:
        """Record ``it``, the leader's iterate at level ``k`` (``gamma``), opening that level's run."""
        if self.current is None or self.current[0] != k:
            self.close()
            gare = solve_gare(self.plant.game(gamma))
            run = f"{self.name}.level{k:02d}.K.{self.method}"
            obs = self.ctx.observer(run, gare, policies=False, algorithm=f"K-{self.method}")
            self.current = (k, obs)
        self.current[1](it)

    def close(self) -> None:
        """Close the last level's run."""
        if self.current is not None:
            self.current[1].close()


def _sweep(ctx, name: str, plant, gamma: float, opt, method: str) -> dict:
    """One K-leader's gamma-continuation down to ``gamma``: per level its norm, iterations and errors.

    Parameters
    ----------
    ctx : replication.context.Context
    name : str
        The system's name.
    plant : lqgame.hinf.Plant
    gamma : float
        The last level.
    opt : lqgame.hinf.OptimalLevel
        The bracket of ``gamma*``.
    method : str
        ``"quasi-newton"`` or ``"natural-gradient"``.

    Returns
    -------
    dict
    """
    obs = _LevelObserver(ctx, plant, name, method)
    try:
        sweep = continuation(plant, gamma, method=method, tol=TOL, bracket=opt, callback=obs)
    finally:
        obs.close()
    levels = sweep.levels
    return {
        "converged": sweep.converged,
        "reason": sweep.reason,
        "gamma": [d.gamma for d in levels],
        "norm": [d.hinf_norm for d in levels],
        "exact_norm": [closed_loop_norm(plant, d.test.K).norm for d in levels],
        "iterations": [d.iterations for d in levels],
        "K_error": [d.K_error for d in levels],
        "X_error": [d.X_error for d in levels],
        "all_certified": all(d.norm.upper < d.gamma for d in levels),
    }


def _system(ctx, name: str) -> dict:
    """Both K-leaders' sweeps on one system, with its bracket of ``gamma*`` and the LQR norm."""
    plant = as_plant(systems.load(name))
    opt = optimal_level(plant)
    gamma = LEVEL * opt.gamma_hi
    runs = {m: _sweep(ctx, name, plant, gamma, opt, m) for m in METHODS}
    for m, r in runs.items():
        ctx.log(
            f"{name}, {m}: {len(r['gamma'])} levels, {sum(r['iterations'])} leader iterations, "
            f"final ||K - K*||/||K*|| = {r['K_error'][-1]:.1e}, converged={r['converged']}"
        )
    return {
        "n": plant.n,
        "m_u": plant.m_u,
        "gamma_lo": opt.gamma_lo,
        "gamma_hi": opt.gamma_hi,
        "lo_reason": opt.lo_reason,
        "lqr_norm": opt.lqr_norm,
        "target": gamma,
        "runs": runs,
    }


def _span(values) -> str:
    """``"a"`` if every value is ``a``, else ``"min–max"``."""
    return f"{min(values)}" if min(values) == max(values) else f"{min(values)}–{max(values)}"


def compute(ctx) -> dict:
    """Both K-leaders' gamma-continuations on each system.

    Returns the numbers of ``results/C12.json``.
    """
    ctx.set_blueprint(blueprint)
    out = {name: _system(ctx, name) for name in ctx.size(SYSTEMS, SYSTEMS[1:])}
    summary = []
    for name, s in out.items():
        for m, r in s["runs"].items():
            its = r["iterations"]
            summary.append(
                {
                    "game": f"{name} (H∞ at {LEVEL:g} γ*, γ* ∈ [{s['gamma_lo']:.7g}, {s['gamma_hi']:.7g}])",
                    "algorithm": SUMMARY_NAMES[m],
                    "iterations": None,
                    "note": (
                        f"{len(its)} levels from γ = {r['gamma'][0]:.4g} to {r['gamma'][-1]:.4g}, "
                        f"{_span(its)} leader iterations per level ({sum(its)} in all); "
                        f"‖T_zw‖∞ = {r['norm'][-1]:.6g} at the last level "
                        f"(exact design {r['exact_norm'][-1]:.6g}); "
                        f"‖K − K*‖/‖K*‖ ≤ {fmt_power(DESIGN_TOL)} at every level: "
                        f"{max(r['K_error']) <= DESIGN_TOL}"
                    ),
                }
            )
    return {"systems": out, "level": LEVEL, "tol": TOL, "summary": summary}


def blueprint(layout):
    """What ``recordings/C12.rrd`` shows on first open, beside the figure.

    Per system (rows) and K-leader update (columns): log10 ‖X_j − X*_k‖/‖X*_k‖ of the leader at
    every level k of the sweep, one series per level (``<system>.levelNN.K.<update>``, X*_k the
    level's GARE solution), in the update's colour; at the right the closed-loop eigenvalues of every
    iterate of the first and the last level of the first system's quasi-Newton sweep.
    """
    systems_ = sorted({run.split(".")[0] for run in layout.runs.leaders}, key=SYSTEMS.index)
    views = [
        layout.series_view(
            "log10_error_X",
            [f"{name}.level*.K.{m}"],
            title=f"{name}, K leads, {UPDATE_NAMES[m]}: log10 ‖X_j − X*‖/‖X*‖, every level",
        )
        for name in systems_
        for m in METHODS
    ]
    qn = layout.runs.select(f"{systems_[0]}.level*.K.quasi-newton")
    eig = layout.eigenvalue_view(
        [qn[0], qn[-1]], title=f"{systems_[0]}: closed-loop eigenvalues, first and last level (quasi-Newton)"
    )
    return layout.row(
        layout.grid(*[v for v in views if v is not None], columns=len(METHODS)), eig, shares=[3, 2]
    )


# ------------------------------------------------------------------ figure
def _levels_panel(ax, name: str, s: dict) -> None:
    """The achieved norm against the level: below the diagonal (certified), down to gamma*."""
    qn = s["runs"]["quasi-newton"]
    g = np.asarray(qn["gamma"])
    line = np.geomspace(0.97 * s["gamma_lo"], 1.03 * g.max(), 50)
    ax.plot(
        line, line, color=plotting.GREY["guide"], ls="--", lw=0.9, label="‖T_zw‖∞ = γ (above: not admissible)"
    )
    for m, r in s["runs"].items():
        st = LOOK[m]
        ax.plot(r["gamma"], r["norm"], color=st["color"], marker=st["marker"], ms=4, ls="-",
                label=f"{LEGEND_NAMES[m]}: ‖T_zw(K_k)‖∞, {len(r['gamma'])} levels")  # fmt: skip
    ax.plot(
        g,
        qn["exact_norm"],
        color=plotting.INK,
        ls="",
        marker="o",
        mfc="none",
        ms=8,
        label="exact design: ‖T_zw(K*_k)‖∞",
    )
    ax.axhline(
        s["gamma_hi"], color=BRACKET_COLOR, lw=1.2, label=f"γ* ∈ [{s['gamma_lo']:.6g}, {s['gamma_hi']:.6g}]"
    )
    ax.axvline(
        s["target"],
        color=TARGET_COLOR,
        lw=0.9,
        ls=":",
        label=f"last level {LEVEL:g} γ_hi = {s['target']:.5g}",
    )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("level γ_k of the sweep (log scale; the sweep runs right to left)")
    ax.set_ylabel("H∞ norm achieved by the level's controller (log scale)")
    ax.set_title(f"(a) {name} (n = {s['n']}, m_u = {s['m_u']}): achieved norm against the level", fontsize=9)
    ax.legend(fontsize=6.5, loc="upper left")


def _iterations_panel(ax, name: str, s: dict) -> None:
    """The leader's iterations at each level of the sweep (warm-started from the level before)."""
    for m, r in s["runs"].items():
        st = LOOK[m]
        its = r["iterations"]
        label = f"{LEGEND_NAMES[m]}: {sum(its)} in all"
        ax.plot(np.arange(len(its)), its, color=st["color"], marker=st["marker"], ms=4, label=label)
    ax.set_xlabel("level k of the sweep")
    ax.set_ylabel(f"leader iterations at level k (tol {TOL:g})")
    ax.set_ylim(bottom=0)
    ax.set_title(f"(b) {name}: the leader's iterations per level, warm-started", fontsize=9)
    ax.legend(fontsize=7, loc="center right")


def _error_panel(ax, name: str, s: dict) -> None:
    """The distance of the leader's controller to the exact design at each level."""
    for m, r in s["runs"].items():
        st = LOOK[m]
        y = np.maximum(np.asarray(r["K_error"], dtype=float), FLOOR)
        ax.semilogy(np.arange(len(y)), y, color=st["color"], marker=st["marker"], ms=4, label=LEGEND_NAMES[m])
    ax.axhline(DESIGN_TOL, color=plotting.INK, ls=":", lw=0.9, label=fmt_power(DESIGN_TOL))
    ax.set_ylim(FLOOR, 1e-6)
    ax.set_xlabel("level k of the sweep")
    ax.set_ylabel("‖K_k − K*_k‖_F / ‖K*_k‖_F (log scale)")
    ax.set_title(f"(c) {name}: distance to the exact design at each level", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    plotting.note(
        ax,
        f"every level's norm certified below γ_k: {all(r['all_certified'] for r in s['runs'].values())}\n"
        f"LQR controller's norm {s['lqr_norm']:.5g}; first level 2× that",
        loc="lower right",
        fontsize=6.5,
    )


def plot(results: dict, path) -> None:
    """Draw ``C12-hinf-continuation.png`` at ``path`` from ``C12.json`` as read back (``results``)."""
    systems_ = results["systems"]
    fig, axes = plotting.figure(len(systems_), 3, width=16, height=4.6 * len(systems_), title=HEADLINE)
    for row, (name, s) in enumerate(systems_.items()):
        _levels_panel(axes[row, 0], name, s)
        _iterations_panel(axes[row, 1], name, s)
        _error_panel(axes[row, 2], name, s)
    plotting.save(fig, path)
