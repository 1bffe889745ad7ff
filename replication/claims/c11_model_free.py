"""C11 (beyond the paper): the leader-follower algorithms driven only by simulated rollouts.

The paper says its algorithms "can be extended to model-free settings" and stops there.
:mod:`lqgame.modelfree` runs Algorithm 1 (natural-gradient leader, L leads) with Theorem 6.1's
natural-gradient follower on estimates from rollouts of ``x+ = A x - B1 u1 - B2 u2`` from
initial states with covariance ``Sigma``: zeroth-order two-point smoothing over policy
perturbations (Fazel et al. 2018) with common initial states and orthonormal directions, the
natural gradient ``grad_hat Y_hat^{-1}`` with ``Y_hat`` from the same rollouts; or a fit of the
quadratic Q-function from one-step action perturbations. Step sizes and ``O > 0`` come from
the estimated action Hessian; a first stabilizing follower policy from discount annealing.

The figure shows, on Zhang et al.'s case 1 (``m2 = 1``) and on a random Nash game
(``n = 3, m1 = m2 = 2``, from ``lqgame.random_game``): the distance to the equilibrium per
leader iteration beside the model-based run; the distance against the number of simulated
transitions; and the estimators' error budget: the finite-horizon bias against the energy
left at the horizon (``~ rho^(2T)``), the smoothing bias against the radius (``~ r^2``, then
rounding), and the variance of the textbook estimator (fresh states per perturbation,
i.i.d. directions) against the variance-reduced one and the Q-function fit.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from lqgame import examples, modelfree, palette, random_game, solve, solve_follower_riccati, solve_gare
from lqgame.linalg import relative_error, solve_state_lyapunov, solve_value_lyapunov
from lqgame.modelfree import Oracle, Simulator
from lqgame.policy import O_matrix, V_matrix, value_matrix

from .. import plotting
from ..analysis import ROUNDING, TOL_X, iterations_to, relative_errors
from ..results import Tol

ID = "C11"
FIGURE = "C11-model-free.png"
TITLE = "Model-free leader-follower: natural gradients estimated from simulated rollouts"
#: check-results (replication.results.Tol); keys not named (costs, spectral radii, the energies left at
#: the horizons, the bounds themselves) are headline numbers, to 1e-9; counts exactly. The estimates
#: are deterministic functions of the seeds, so on another machine they move by their rounding only:
#: at most the bound estimate_rounding records beside them (``rounding``)
TOLERANCES = {
    # the estimator studies: each error within its estimate's rounding bound, or as a value above it
    "horizon_bias.*.error": Tol(atol_key="rounding"),
    "radius_bias.error": Tol(atol_key="rounding"),
    "variance.*.median_error": Tol(atol_key="rounding"),
    "variance.*.max_error": Tol(atol_key="rounding"),
    # the runs: how far rounding can move the iterates (run_rounding: each step's estimate's rounding,
    # summed over the contracting loop), on top of the floor ROUNDING of the model-based runs; the
    # value matrices and the estimated distance move with the policies
    "games.*.runs.*.X_error": Tol(atol=ROUNDING, atol_key="rounding"),
    "games.*.runs.*.policy_error": Tol(atol=ROUNDING, atol_key="rounding"),
    "games.*.runs.*.residual": Tol(atol=ROUNDING, atol_key="rounding"),
    "games.*.runs.*.final_*": Tol(atol=ROUNDING, atol_key="rounding"),
    "games.*.runs.*.rounding": Tol(rtol=1e-3),  # a bound at the last pair, which moves with it
    # a follower's stop or a horizon's change is decided on estimates, which rounding moves: where one
    # sits within the rounding bound of its threshold, one batch of rollouts (at most 1/10 of a run's
    # transitions: the first, the largest, is 7 % of the tight runs') comes or goes
    "games.*.runs.*.samples*": Tol(int_rtol=0.1),
    "games.*.runs.*.trajectories": Tol(int_rtol=0.1),
}
#: the figure's title
HEADLINE = (
    "C11 (beyond the paper): "
    "the natural-gradient leader and follower driven only by simulated rollouts\n"
    "Algorithm 1 + Theorem 6.1 follower with estimated natural gradients, step sizes and O; L0 = 0, "
    "first stabilizing follower by discount annealing"
)
ESTIMATORS = ("zeroth-order", "q-function")
#: the distance the issue asks the defaults to reach
TARGET = 1e-2
#: default tolerance of modelfree.solve and the tight one the figure's runs use
DEFAULT_TOL = 1e-3
TIGHT_TOL = 1e-6
#: the library's default smoothing radius (relative)
RADIUS = modelfree.EstimationConfig().radius
#: draws tried for the random game
DRAWS = 50
#: the estimator studies (--quick: the second of each pair): the horizons of the bias study (and the
#: tail the oracle may leave there), the radii and horizon of the smoothing study, the (states,
#: frames) grid, repetitions and horizon of the variance study
HORIZONS = ([16, 32, 64, 128, 256, 512], [32, 128])
HORIZON_TAIL_TOL = 0.99
RADII = ([1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8], [1e-2, 1e-5])
RADIUS_HORIZON = 512
GRID = ([(8, 1), (32, 4), (128, 16), (256, 32)], [(8, 1), (32, 4)])
REPETITIONS = (3, 1)
VARIANCE_HORIZON = 256
#: the variance study's estimators
VARIANTS = {
    "textbook": dict(estimator="zeroth-order", common_states=False, orthogonal=False),
    "zeroth-order": dict(estimator="zeroth-order"),
    "q-function": dict(estimator="q-function"),
}
#: relative distances below this are rounding: not drawn
FLOOR = 1e-16
#: how the figure draws each estimator, and each variant of the variance study
MARKERS = {"zeroth-order": "x", "q-function": "+"}
COLORS = {
    "zeroth-order": plotting.STYLE["model-free"]["color"],
    "q-function": plotting.STYLE["model-free-q-function"]["color"],
    "textbook": plotting.GREY["annotation"],
}
VARIANT_LABELS = {
    "textbook": "textbook (fresh states per pair, i.i.d. directions)",
    "zeroth-order": "zeroth-order, common states + orthonormal frames",
    "q-function": "Q-function fit (one-step action perturbations)",
}
GAME_TITLES = {
    "zhang_case1": "Zhang et al.'s case 1 (n = 3, m1 = m2 = 1)",
    "random": "random Nash game (n = 3, m1 = m2 = 2)",
}


def natural_gradient_rounding(game, K, L, player: str, estimator: str, horizon: int, radius=RADIUS) -> float:
    """The error model's bound on the rounding of one estimate of ``player``'s natural gradient.

    The bound is absolute, in the Frobenius norm, at ``(K, L)``. A rollout's cost sums ``T``
    stage costs of states that carry up to ``t u`` of rounding each (``u = 2^-53``): it is off by
    at most ``3 T u F``, ``F = Tr(X_abs Sigma)`` the cost with every term counted positive (stage
    cost ``|Q| + K'R1K + L'R2L`` on the folded game). Zeroth order (``d = m n`` entries of the
    player's policy ``theta``, radius ``r = radius max(1, ||theta||_F)``):
    ``grad_hat = d/(2 r D) sum_i (f_+ - f_-) u_i`` is off by ``3 d T u F / r``, and the natural
    gradient ``grad_hat Y_hat^-1`` by that times ``||Y^-1||``. Q-function: ``W`` by least squares
    from ``(J_+ - J_-)/(4 s)`` over ``k`` polarization directions and states ``x0 ~ N(0, Sigma)``, off
    by ``1.5 sqrt(k) T u F_q / (s sqrt(lambda_min(Sigma)))``, the natural gradient ``2 W`` twice that;
    ``F_q`` adds the first action's perturbation ``s^2 ||B'X_abs B + blkdiag(R1, R2)||``. A worst
    case: the errors measured sit orders of magnitude below it.
    """
    g = game.folded()
    K, L = g.folded_policy("K", K), g.folded_policy("L", L)
    A_cl = g.A - g.B1 @ K - g.B2 @ L
    lam, vec = np.linalg.eigh(g.Q)
    X_abs = solve_value_lyapunov(A_cl, (vec * np.abs(lam)) @ vec.T + K.T @ g.R1 @ K + L.T @ g.R2 @ L)
    F = float(np.sum(X_abs * g.Sigma))
    u = np.finfo(float).eps / 2
    if estimator == "zeroth-order":
        theta = K if player == "K" else L
        r = radius * max(1.0, float(np.linalg.norm(theta)))
        Y = solve_state_lyapunov(A_cl, g.Sigma)
        return 3 * theta.size * horizon * u * F / (r * float(np.linalg.eigvalsh(Y)[0]))
    B = np.hstack([g.B1, g.B2])
    s = float(np.sqrt(np.trace(g.Sigma))) * max(1.0, float(np.linalg.norm(np.vstack([K, L]), 2)))
    m = g.m1 + g.m2
    F_q = F + s * s * float(np.linalg.norm(B.T @ X_abs @ B + sla.block_diag(g.R1, g.R2), 2))
    low = float(np.sqrt(np.linalg.eigvalsh(g.Sigma)[0]))
    return 3 * np.sqrt(m * (m + 1) / 2) * horizon * u * F_q / (s * low)


def estimate_rounding(game, K, L, estimator: str, horizon: int, radius: float = RADIUS) -> float:
    """:func:`natural_gradient_rounding` of the leader ``L`` relative to its natural gradient ``2V``."""
    N = 2 * V_matrix(game, K, L, value_matrix(game, K, L))
    return natural_gradient_rounding(game, K, L, "L", estimator, horizon, radius) / float(np.linalg.norm(N))


def run_rounding(game, gare, K, L, estimator: str, horizon: int) -> float:
    """How far rounding can move a model-free run's iterates, relative to ``||(K*, L*)||``.

    A leader step ``eta N_hat`` (``eta = 1/(2 lambda_max(O))``) moves by ``eta`` times its estimate's
    rounding; the loop contracts by ``1 - lambda_min(O)/lambda_max(O)`` per step, so the moves add
    up to at most ``||dN|| / (2 lambda_min(O*))``; likewise the follower's with ``E* = R1 + B1'X*B1``.
    Both estimates' bounds (:func:`natural_gradient_rounding`) at ``(K, L)`` and ``horizon``.
    """
    O = np.linalg.eigvalsh(O_matrix(game, gare.X, leader="L"))
    E = np.linalg.eigvalsh(game.R1 + game.B1.T @ gare.X @ game.B1)
    dL = natural_gradient_rounding(game, K, L, "L", estimator, horizon) / (2 * O[0])
    dK = natural_gradient_rounding(game, K, L, "K", estimator, horizon) / (2 * E[0])
    return float((dL + dK) / np.linalg.norm(_stacked(gare.K, gare.L)))


def _stacked(K, L) -> np.ndarray:
    """The pair ``(K, L)`` as one vector (its distance to ``(K*, L*)`` in the Frobenius norm)."""
    return np.hstack([np.ravel(K), np.ravel(L)])


def _random_game(ctx):
    """The first seeded Nash game (n = 3, m1 = m2 = 2, Q > 0) from which L0 = 0 is admissible."""
    for i in range(DRAWS):
        seed = ctx.seed(f"random-game-{i}")
        game = random_game(seed, 3, 2, 2, "nash", psd_q=True)
        try:
            solve(game, update="quasi-newton")
        except Exception:  # an inadmissible zero start: draw the next game
            continue
        return game, seed
    raise RuntimeError(f"no admissible random game in {DRAWS} draws")  # pragma: no cover


def _series(res, gare, game=None, estimator=None) -> dict:
    """A run's series; a model-free run (``estimator``) also records how far rounding can move them.

    That bound is :func:`run_rounding` at the run's last pair and horizon.
    """
    h = res.history
    X_err = relative_errors([it.X for it in h], gare.X)
    P_err = relative_errors([_stacked(it.K, it.L) for it in h], _stacked(gare.K, gare.L))
    out = {
        "converged": bool(res.converged),
        "iterations": res.iterations,
        "reason": res.reason,
        "X_error": X_err,
        "policy_error": P_err,
        "residual": [float(it.residual) for it in h],
        "iterations_to_tol": iterations_to(X_err, TOL_X),
    }
    if hasattr(res, "samples"):
        samples = [int(it.samples) for it in h]
        jX, jP = iterations_to(X_err, TARGET), iterations_to(P_err, TARGET)
        out |= {
            "samples": samples,
            "samples_total": int(res.samples),
            "trajectories": int(res.trajectories),
            "samples_to_X_target": None if jX is None else samples[jX],
            "samples_to_policy_target": None if jP is None else samples[jP],
            "horizon": int(res.horizon),
            "discounts": list(res.discounts),
            "discarded": int(res.discarded),
            "halvings": int(sum(it.halvings for it in h)),
            "final_X_error": X_err[-1],
            "final_policy_error": P_err[-1],
            "rounding": run_rounding(game, gare, res.K, res.L, estimator, int(res.horizon)),
        }
    return out


def _run_style(estimator: str, label: str, tol: float) -> dict:
    """How the recording draws a model-free run: the estimator's colour, translucent at the default tol.

    The default tolerance's run is also thinner: its first iterates are the tight run's (same seed).
    """
    algorithm = "model-free" if estimator == "zeroth-order" else "model-free-q-function"
    style = {"algorithm": algorithm, "label": f"{estimator}, tol {tol:g}"}
    if label == "default":
        return style | {"color": (*palette.rgb(algorithm), 150), "width": 1.5}
    return style | {"width": 4.0 if estimator == "q-function" else 2.5}


def _game_runs(ctx, name, game, seed) -> dict:
    """The model-based run and both estimators' model-free runs (default and tight tol) on one game.

    Parameters
    ----------
    ctx : replication.context.Context
    name : str
        ``"zhang_case1"`` or ``"random"``.
    game : lqgame.LQGame
    seed : int or None
        The random game's seed.

    Returns
    -------
    dict
        The game's shape, cost and spectral radius, and each run's series (:func:`_series`).
    """
    gare = solve_gare(game)
    mb = ctx.solve(
        game if name != "zhang_case1" else name,
        f"{name}.model-based",
        gare=gare,
        label="model-based (exact gradients)",
        width=5.0,
        leader="L",
        update="natural-gradient",
        follower="natural-gradient",
    )
    runs = {"model-based": _series(mb, gare)}
    tight = ctx.size(TIGHT_TOL, DEFAULT_TOL)
    for estimator in ESTIMATORS:
        for label, tol in (("default", DEFAULT_TOL), ("tight", tight)):
            if label == "tight" and tight == DEFAULT_TOL:
                runs[f"{estimator}.tight"] = runs[f"{estimator}.default"]
                continue
            res = modelfree.solve(
                game,
                seed=ctx.seed(f"{name}-{estimator}"),
                tol=tol,
                estimation=modelfree.EstimationConfig(estimator=estimator),
            )
            ctx.record_history(
                f"{name}.model-free.{estimator}.{label}",
                res.history,
                gare,
                **_run_style(estimator, label, tol),
            )
            runs[f"{estimator}.{label}"] = _series(res, gare, game, estimator)
            ctx.log(
                f"{name}, {estimator}, tol={tol:g}: converged={res.converged} in {res.iterations} "
                f"iterations, {res.samples} transitions, "
                f"||X - X*||/||X*|| = {runs[f'{estimator}.{label}']['final_X_error']:.2e}"
            )
    return {
        "seed": seed,
        "n": game.n,
        "m1": game.m1,
        "m2": game.m2,
        "cost": gare.value,
        "spectral_radius": gare.spectral_radius,
        "runs": runs,
    }


def _pair(game):
    """The pair where the estimators are examined: ``L = L*/2`` and the follower's best response."""
    L = 0.5 * solve_gare(game).L
    K = solve_follower_riccati(game, L).K
    X = value_matrix(game, K, L)
    rho = float(np.max(np.abs(np.linalg.eigvals(game.A - game.B1 @ K - game.B2 @ L))))
    return K, L, 2.0 * V_matrix(game, K, L, X), rho


def _horizon_bias(ctx, game) -> dict:
    """Each estimator's error at ``L = L*/2`` against the horizon, beside the energy left there."""
    K, L, N_L, rho = _pair(game)
    horizons = ctx.size(*HORIZONS)
    out = {"horizons": horizons, "rho": rho, "rho_2T": [rho ** (2 * T) for T in horizons]}
    for estimator in ESTIMATORS:
        errs, tails, rounding = [], [], []
        for T in horizons:
            oracle = Oracle(
                Simulator(game, seed=ctx.seed(f"horizon-{T}")),
                ctx.rng(f"horizon-dirs-{T}"),
                estimator=estimator,
                horizon=T,
                tail_tol=HORIZON_TAIL_TOL,
            )
            est = oracle.estimate(K, L, "L")
            errs.append(relative_error(est.natural_gradient, N_L))
            tails.append(est.tail)
            rounding.append(estimate_rounding(game, K, L, estimator, T))
        out[estimator] = {"error": errs, "tail": tails, "rounding": rounding}
    return out


def _radius_bias(ctx, game) -> dict:
    """The zeroth-order estimator's error at ``L = L*/2`` against the smoothing radius."""
    K, L, N_L, _ = _pair(game)
    radii = ctx.size(*RADII)
    errs = []
    for r in radii:
        oracle = Oracle(
            Simulator(game, seed=ctx.seed("radius")), ctx.rng("radius-dirs"), radius=r, horizon=RADIUS_HORIZON
        )
        errs.append(relative_error(oracle.estimate(K, L, "L").natural_gradient, N_L))
    rounding = [estimate_rounding(game, K, L, "zeroth-order", RADIUS_HORIZON, r) for r in radii]
    return {"radii": radii, "error": errs, "rounding": rounding, "default": RADIUS}


def _variance(ctx, game) -> dict:
    """Each variant's median and largest error at ``L = L*/2`` against the transitions per estimate."""
    K, L, N_L, _ = _pair(game)
    grid = ctx.size(*GRID)
    reps = ctx.size(*REPETITIONS)
    d = game.m2 * game.n
    out = {"grid": [list(g) for g in grid], "repetitions": reps}
    for name, options in VARIANTS.items():
        transitions, median, worst = [], [], []
        for states, frames in grid:
            errs = []
            for rep in range(reps):
                directions = frames * d if options["estimator"] == "zeroth-order" else None
                oracle = Oracle(
                    Simulator(game, seed=ctx.seed(f"var-{states}-{rep}")),
                    ctx.rng(f"var-dirs-{name}-{states}-{rep}"),
                    states=states,
                    directions=directions,
                    horizon=VARIANCE_HORIZON,
                    **options,
                )
                errs.append(relative_error(oracle.estimate(K, L, "L").natural_gradient, N_L))
            transitions.append(oracle.transitions)
            median.append(float(np.median(errs)))
            worst.append(float(np.max(errs)))
        bound = estimate_rounding(game, K, L, options["estimator"], VARIANCE_HORIZON)
        out[name] = {
            "transitions": transitions,
            "median_error": median,
            "max_error": worst,
            "rounding": [bound] * len(grid),
        }
    return out


def compute(ctx) -> dict:
    """Model-based and model-free runs on two games, and the estimators' bias and variance.

    Returns the numbers of ``results/C11.json``.
    """
    ctx.set_blueprint(blueprint)
    games = {"zhang_case1": (examples.load("zhang_case1"), None)}
    games["random"] = _random_game(ctx)
    results = {
        "games": {},
        "target": TARGET,
        "default_tol": DEFAULT_TOL,
        "tight_tol": ctx.size(TIGHT_TOL, DEFAULT_TOL),
        "tol_X": TOL_X,
    }
    summary = []
    for name, (game, seed) in games.items():
        g = _game_runs(ctx, name, game, seed)
        results["games"][name] = g
        label = name if name != "random" else f"random Nash game (n=3, m1=m2=2, seed {seed})"
        mb = g["runs"]["model-based"]
        summary.append(
            {
                "game": label,
                "algorithm": "natural gradient (Alg. 1, L leads), NG follower, model-based",
                "iterations": mb["iterations_to_tol"],
                "cost": g["cost"],
                "note": f"{mb['iterations']} leader iterations to tol 1e-10",
            }
        )
        for estimator in ESTIMATORS:
            r = g["runs"][f"{estimator}.default"]
            summary.append(
                {
                    "game": label,
                    "algorithm": f"same, model-free ({estimator} estimates)",
                    "iterations": g["runs"][f"{estimator}.tight"]["iterations_to_tol"],
                    "cost": g["cost"],
                    "note": (
                        f"iterations: run to tol {results['tight_tol']:g}; defaults (tol 1e-3): "
                        f"converged={r['converged']} after {r['iterations']} iterations and "
                        f"{r['samples_total']:.3g} transitions; ‖X − X*‖/‖X*‖ = {r['final_X_error']:.1e}, "
                        f"policies {r['final_policy_error']:.1e}; policies within 1e-2 of (K*, L*) after "
                        f"{r['samples_to_policy_target']} transitions"
                    ),
                }
            )
    case1 = games["zhang_case1"][0]
    results["horizon_bias"] = _horizon_bias(ctx, case1)
    results["radius_bias"] = _radius_bias(ctx, case1)
    results["variance"] = _variance(ctx, case1)
    ctx.log("estimator bias and variance on zhang_case1 computed")
    results["summary"] = summary
    return results


def blueprint(layout):
    """What ``recordings/C11.rrd`` shows on first open, beside the figure.

    For Zhang et al.'s case 1 (top) and the random Nash game (bottom), as panels (a)
    and (b): log10 ‖X_j − X*‖/‖X*‖ and log10 |f(K_j, L_j) − f*| of the model-based run
    (exact gradients) and of the model-free runs (zeroth-order and Q-function
    estimators, at the default tolerance and the tight one); at the right the
    closed-loop eigenvalues of the random game's model-based run and tight model-free runs.
    """
    rows = []
    for name, title in (("zhang_case1", "Zhang et al.'s case 1"), ("random", "random Nash game")):
        runs = layout.runs.select(f"{name}.model-based", f"{name}.model-free.*")
        rows.append(
            layout.row(
                layout.series_view("log10_error_X", runs, title=f"{title}: log10 ‖X_j − X*‖/‖X*‖"),
                layout.series_view("log10_gap", runs, title=f"{title}: log10 |f(K_j, L_j) − f*|"),
            )
        )
    eig = layout.eigenvalue_view(
        layout.runs.select("random.model-based", "random.model-free.*.tight"),
        title="random Nash game: closed-loop eigenvalues of every iterate",
    )
    return layout.row(layout.column(*rows), eig, shares=[3, 2])


def _pos(y) -> np.ndarray:
    """``y`` with its values at or below :data:`FLOOR`, and ``None``, not drawn."""
    return plotting.above(y, FLOOR)


def _runs_panel(ax, results: dict, name: str, letter: str) -> None:
    """(a), (b) The distance to the equilibrium per leader iteration, model-based and model-free."""
    runs = results["games"][name]["runs"]
    mb = runs["model-based"]
    mb_color = plotting.STYLE["natural-gradient"]["color"]
    ax.plot(_pos(mb["X_error"]), color=mb_color, marker="o", ms=3, label="model-based: ‖X_j − X*‖/‖X*‖")
    ax.plot(
        _pos(mb["policy_error"]),
        color=mb_color,
        ls="--",
        lw=1,
        label="model-based: ‖(K_j, L_j) − (K*, L*)‖/‖(K*, L*)‖",
    )
    for est in ESTIMATORS:
        r = runs[f"{est}.tight"]
        mk = MARKERS[est]
        ax.plot(
            _pos(r["X_error"]), color=COLORS[est], marker=mk, ms=6, lw=1.2, label=f"model-free ({est}): X"
        )
        ax.plot(
            _pos(r["policy_error"]),
            color=COLORS[est],
            marker=mk,
            ms=5,
            ls="--",
            lw=1,
            label=f"model-free ({est}): policies",
        )
    ax.axhline(results["target"], color=plotting.INK, ls=":", lw=0.8)
    ax.set_yscale("log")
    ax.set_xlabel("leader iteration j")
    ax.set_ylabel("relative distance to the equilibrium (log scale)")
    ax.set_title(f"({letter}) {GAME_TITLES[name]}")
    ax.legend(fontsize=6, loc="lower left")
    plotting.note(
        ax,
        f"model-free runs to tol {results['tight_tol']:g}\n(estimated distance to the equilibrium)",
        loc="upper right",
    )


def _decades(lo: float, hi: float) -> list[float]:
    """Ticks at 1, 2 and 5 times the powers of ten from ``lo / 2`` to ``2 hi``."""
    return [
        m * 10.0**k
        for k in range(int(np.floor(np.log10(lo))), int(np.ceil(np.log10(hi))) + 1)
        for m in (1, 2, 5)
        if lo / 2 <= m * 10.0**k <= hi * 2
    ]


def _samples_panel(ax, results: dict) -> None:
    """(c) The policies' distance to the equilibrium against the simulated transitions."""
    games = results["games"]
    for name, g in games.items():
        for est in ESTIMATORS:
            r = g["runs"][f"{est}.tight"]
            ax.plot(
                r["samples"],
                _pos(r["policy_error"]),
                color=COLORS[est],
                ls="-" if name == "zhang_case1" else "-.",
                marker="x",
                ms=4,
                label=f"{'case 1' if name == 'zhang_case1' else 'random'}, {est}",
            )
    ax.axhline(results["target"], color=plotting.INK, ls=":", lw=0.8, label="1e-2")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylim(1e-12, 3)
    samples = [g["runs"][f"{e}.tight"]["samples"] for g in games.values() for e in ESTIMATORS]
    ticks = _decades(min(min(s) for s in samples), max(max(s) for s in samples))
    ax.set_xticks(ticks, [f"{t:.0e}".replace("e+0", "e") for t in ticks])
    ax.xaxis.set_minor_formatter(plotting.plt.NullFormatter())
    ax.set_xlabel("simulated transitions (trajectory steps, cumulative; log scale)")
    ax.set_ylabel("‖(K_j, L_j) − (K*, L*)‖/‖(K*, L*)‖ (log scale)")
    ax.set_title("(c) distance to the equilibrium vs samples")
    ax.legend(fontsize=6.5, loc="center left")
    lines = [
        f"{'case 1' if name == 'zhang_case1' else 'random'}, {est}: "
        f"{r['samples_total'] / 1e6:.2f}M transitions, policies {r['final_policy_error']:.0e}"
        for name, g in games.items()
        for est in ESTIMATORS
        for r in [g["runs"][f"{est}.default"]]
    ]
    plotting.note(
        ax, "defaults (tol 1e-3), total budget used:\n" + "\n".join(lines), loc="lower right", fontsize=6.5
    )


def _horizon_panel(ax, hb: dict) -> None:
    """(d) The finite-horizon bias against the energy left at the horizon."""
    for est in ESTIMATORS:
        ax.plot(
            hb["horizons"],
            _pos(hb[est]["error"]),
            color=COLORS[est],
            marker="x",
            label=f"{est}: error of N_hat_L",
        )
    ax.plot(
        hb["horizons"],
        _pos(hb["q-function"]["tail"]),
        color=plotting.GREY["marker"],
        ls="--",
        lw=1,
        label="measured tail E|x_T|²/E|x_0|²",
    )
    ax.plot(
        hb["horizons"],
        _pos(hb["rho_2T"]),
        color=plotting.INK,
        ls=":",
        lw=1,
        label=f"ρ^(2T), ρ = {hb['rho']:.3f}",
    )
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("rollout horizon T (log scale)")
    ax.set_ylabel("relative error of the natural gradient (log scale)")
    ax.set_title("(d) finite-horizon bias (case 1, L = L*/2)")
    ax.legend(fontsize=6.5, loc="lower left")
    plotting.note(
        ax,
        "bias ≈ the energy left at the horizon;\nthe adaptive horizon certifies tail ≤ 1e-8",
        loc="upper right",
    )


def _radius_panel(ax, rb: dict) -> None:
    """(e) The smoothing bias against the radius, beside the slope ``r^2``."""
    ax.plot(
        rb["radii"],
        _pos(rb["error"]),
        color=COLORS["zeroth-order"],
        marker="x",
        label=f"zeroth-order, T = {RADIUS_HORIZON}",
    )
    r = np.asarray(rb["radii"])
    k = len(r) // 3
    ax.plot(
        r,
        rb["error"][k] * (r / r[k]) ** 2,
        color=plotting.INK,
        ls=":",
        lw=1,
        label="slope r² (smoothing bias)",
    )
    ax.axvline(rb["default"], color=plotting.GREY["guide"], ls="--", lw=0.8, label="default radius")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("relative smoothing radius r (log scale)")
    ax.set_ylabel("relative error of the natural gradient (log scale)")
    ax.set_title("(e) smoothing bias (case 1, L = L*/2)")
    ax.legend(fontsize=6.5, loc="lower right")
    plotting.note(
        ax, "two-point estimates: bias ~ r²,\nrounding grows like 1/r below ~1e-5", loc="upper left"
    )


def _variance_panel(ax, var: dict) -> None:
    """(f) Each variant's median and largest error against the transitions per estimate."""
    for name in VARIANTS:
        v = var[name]
        ax.plot(
            v["transitions"],
            _pos(v["median_error"]),
            color=COLORS[name],
            marker="x",
            label=VARIANT_LABELS[name],
        )
        ax.plot(v["transitions"], _pos(v["max_error"]), color=COLORS[name], ls=":", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("transitions per estimate (log scale)")
    ax.set_ylabel("relative error of the natural gradient (log scale)")
    ax.set_title(f"(f) variance (median solid, max dotted, {var['repetitions']} seeds)")
    ax.legend(fontsize=6.5, loc="center left")
    plotting.note(
        ax, f"states N and directions grow together;\nhorizon {VARIANCE_HORIZON}", loc="upper right"
    )


def plot(results: dict, path) -> None:
    """Draw ``C11-model-free.png`` at ``path`` from ``C11.json`` as read back (``results``)."""
    fig, axes = plotting.figure(2, 3, width=15, height=8.6, title=HEADLINE)
    for ax, name, letter in zip(axes[0, :2], results["games"], "ab"):
        _runs_panel(ax, results, name, letter)
    _samples_panel(axes[0, 2], results)
    _horizon_panel(axes[1, 0], results["horizon_bias"])
    _radius_panel(axes[1, 1], results["radius_bias"])
    _variance_panel(axes[1, 2], results["variance"])
    plotting.save(fig, path)
