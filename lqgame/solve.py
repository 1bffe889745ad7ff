"""The public entry point of the model-based algorithms: :func:`solve`.

:func:`solve` checks the options (:mod:`lqgame.validation`), computes the Assumption 1
report (:func:`lqgame.assumption_report`) and refuses a leader the theory does not admit,
resolves the start (``init="auto"``: :func:`lqgame.starts.auto_start`), and runs the
leader-follower loop (:class:`lqgame.loop.LeaderLoop`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

from . import validation
from .assumption import START_RTOL, assumption_report
from .errors import InvalidOptionError
from .game import LQGame
from .leaders import LEADERS
from .loop import DEFAULT_MAX_ITER, MODEL_BASED, LoopOptions, loop_options
from .monitor import ProgressCallback, counting, notify
from .oracles import run
from .policy import as_policy
from .results import Iterate, Result, start_kind
from .starts import auto_start
from .threads import blas_threads

__all__ = ["solve", "Result", "Iterate", "LEADERS", "DEFAULT_MAX_ITER", "START_RTOL"]


def _initial_policy(game: LQGame, init, leader: str) -> np.ndarray:
    """The leader's start in the working game's frame: zero or the given array (``"auto"`` resolved)."""
    shape = (game.m2, game.n) if leader == "L" else (game.m1, game.n)
    if isinstance(init, str):
        if init == "zero":
            return np.zeros(shape)
        raise InvalidOptionError(f"init: expected 'zero', 'auto' or an array; found {init!r}")
    return as_policy(init, shape, "init", f"{leader}-leader")


def solve(
    game: LQGame,
    *,
    leader: str = "L",
    update: str = "quasi-newton",
    follower: str = "exact",
    step: float | None = None,
    tol: float = 1e-10,
    max_iter: int = DEFAULT_MAX_ITER,
    init: str | Sequence | np.ndarray = "zero",
    check: bool = True,
    zeta: float | None = None,
    callback: Callable[[Iterate], None] | None = None,
    progress: ProgressCallback | None = None,
    follower_tol: float | str | None = None,
    follower_max_iter: int = 10_000,
    follower_step_rule: str = "backtracking",
) -> Result:
    """Run a leader-follower policy iteration to the game's saddle point.

    Parameters
    ----------
    game : LQGame
    leader : {"L", "K"}
        Who leads. ``"L"`` (the maximizer) needs Assumption 1 (a1); ``"K"``
        needs (a2).
    update : {"quasi-newton", "natural-gradient", "gradient", "projected-gradient"}
        The leader's update (table in :mod:`lqgame.leaders`): Algorithm 2 or its
        K-leader mirror, Algorithm 1 / 3, the plain gradient baseline, or Zhang
        et al.'s projected nested gradient (L leads only).
    follower : {"exact", "gradient", "natural-gradient", "quasi-newton"}
        How the follower computes its best response (:mod:`lqgame.followers`). Every
        follower is warm-started from its quasi-Newton gain at the new leader policy computed
        with the previous value matrix, ``(R1 + B1'X_jB1)^{-1} B1'X_j (A - B2 L_{j+1})`` (one
        policy iteration ahead of the previous best response and free), or from the previous
        best response when that is not stabilizing; the exact follower starts Hewer's iteration
        there and solves its Riccati equation directly only when neither is stabilizing or the
        iteration does not settle (:func:`lqgame.solve_follower_riccati`).
    step : float, optional
        The paper's ``eta``, fixed for every iteration. Default: ``1/(2 lambda_max(O_j))``
        for natural gradient, ``1/2`` for quasi-Newton, and a backtracking line
        search for the baselines. A step outside the admissible range
        (``eta <= 1/lambda_max(O_j)``, resp. ``0 < eta < 1``) is run as given; if an
        iterate then leaves the stabilizing set, :class:`NotStabilizingError` is raised.
    tol : float
        Relative tolerance on the estimated distance of the policy pair to the equilibrium,
        ``||(K, L) - (K*, L*)||_F / ||(K*, L*)||_F``, and on the leader's own,
        ``||P - P*||_F / ||P*||_F``: the size of the saddle point's Newton step from the pair
        (:func:`lqgame.leaders.equilibrium_distance`; an ``m x m`` solve per iteration). Near the
        equilibrium the leader's natural gradient is ``-O*(P - P*)`` to first order (ERRATA 16), so a
        bound on it alone would stop up to ``cond(O*)`` times farther; this one means the same
        whatever ``cond(O*)``, and the same as in :func:`lqgame.modelfree.solve`. Where rounding
        keeps the distance above ``tol``, the run stops at that floor with ``converged=False`` and
        says so.
    max_iter : int
        Maximum number of leader updates.
    init : "zero", "auto" or array_like
        The leader's initial policy. ``"auto"`` searches an admissible start by
        way of the other leader's run or by homotopy (:func:`lqgame.starts.auto_start`).
    check : bool
        If True (default), first compute the Assumption 1 report (one GARE
        solve) and refuse a leader whose side of the assumption fails, or a
        start that fails the conditions of ERRATA's last section (including
        ``X_0 <= X*`` for L leading, ``X_0 >= X*`` for K leading, to a tolerance of
        ``1e-8 ||X*||``, more where rounding resolves less: :func:`lqgame.assumption.side_tolerance`).
        If False, only what needs no GARE is checked: the
        follower's stabilizing solution and ``O_0 > 0`` at the start, and
        stability and ``O_j > 0`` at every iterate.
    zeta : float, optional
        ``zeta`` of Zhang et al.'s set ``Omega = {L : Q - L'R2L >= zeta I}``
        (projected-gradient only); default ``1e-3 lambda_min(Q)``.
    callback : callable, optional
        Called with every :class:`Iterate` as it is computed (how loggers observe a run). It runs
        under the run's BLAS thread limit (:mod:`lqgame.threads`).
    progress : callable, optional
        Called with a :class:`lqgame.monitor.Progress` at each stage (the Assumption 1 report, the
        search of ``init="auto"``, the leader's iterations) and after every leader iterate, with the
        iterate's relative residual as its status; off (``None``) by default.
    follower_tol : float, "adaptive" or None
        Relative tolerance of an iterative follower (default ``t = max(tol/100, 1e-13)``).
        ``"adaptive"`` (natural-gradient and quasi-Newton updates with an iterative
        follower; inexact inner solves): the follower's problem at the start is solved
        to ``1e-3`` only, and at iterate ``j + 1`` to ``min(1e-3, max(t, 0.1 r_j))``, ``r_j``
        the leader's relative residual at ``j``; for the quasi-Newton update the follower
        at ``j`` is first continued to ``min(1e-3, max(t, r_j^2))``, which keeps the step's
        quadratic convergence (an error ``e`` in the follower's gain perturbs ``V_j`` by
        ``O(e)``). The followers are warm-started as without the option (see
        ``follower``). Before the run stops, and before a start check would
        fail, the follower is solved on to ``t``: a converged result is a best response
        to tolerance ``t`` meeting ``tol``, as without the option, and ``history[-1]``
        reports it; the earlier iterates in ``history`` are approximate best responses.
        The performance page of the documentation says what it saves.
    follower_max_iter : int
        Iteration cap of an iterative follower.
    follower_step_rule : {"backtracking", "theory"}
        Step rule of the gradient follower.

    Returns
    -------
    Result

    Notes
    -----
    The run limits numpy's and scipy's BLAS to one thread and restores their thread counts when it
    returns (:mod:`lqgame.threads`; ``lqgame.set_blas_threads(None)`` or
    ``LQGAME_BLAS_THREADS=off`` opts out).

    Raises
    ------
    InvalidOptionError
        An unknown or out-of-range option, or an invalid combination.
    AssumptionError
        With ``check=True``: Assumption 1 fails for this leader (the message
        suggests the other leader when its side holds). Always: the start is
        not admissible (no stabilizing follower solution, ``O_0`` not positive
        definite, ``X_0`` on the wrong side of ``X*``, outside ``Omega``).
    NotStabilizingError
        An iterate left the stabilizing set (its ``history`` holds the iterates
        before). Numerical failures inside an iterate are reported this way too.

    Examples
    --------
    >>> from lqgame import LQGame, solve, solve_gare
    >>> import numpy as np
    >>> g = LQGame(A=[[0.9]], B1=[[1.0]], B2=[[0.5]], Q=[[1.0]], R1=[[1.0]], R2=[[4.0]])
    >>> r = solve(g)
    >>> r.converged, bool(np.allclose(r.X, solve_gare(g).X, rtol=1e-10))
    (True, True)
    """
    validation.instance("game", game, LQGame, "an LQGame")
    options = loop_options(
        MODEL_BASED,
        leader=leader,
        update=update,
        follower=follower,
        step=step,
        tol=tol,
        max_iter=max_iter,
        zeta=zeta,
        follower_tol=follower_tol,
        follower_max_iter=follower_max_iter,
        follower_step_rule=follower_step_rule,
    )
    callback = validation.callback("callback", callback)
    progress = validation.callback("progress", progress)
    with blas_threads(game.n):
        return _solve(game, options, init, check, callback, progress)


def _solve(game: LQGame, options: LoopOptions, init, check: bool, callback, progress) -> Result:
    """:func:`solve` after its options are checked: the report, the start and the loop."""
    report = None
    if check:
        notify(progress, "Assumption 1 report")
        report = assumption_report(game)
        report.require(options.leader)
    kind = start_kind(init)
    if kind == "auto":
        notify(progress, "init auto: an admissible start")
        init = auto_start(game, options.leader, report=report)
    L0 = _initial_policy(game, init, options.leader)
    observe = counting(progress, f"{options.leader}-leader iterations", options.max_iter, callback, _status)
    return dataclasses.replace(run(game, L0, options, report=report, callback=observe), init=kind)


def _status(it: Iterate) -> str:
    """The progress status of a leader iterate: its stopping quantity."""
    return f"residual {it.residual:.3g}"
