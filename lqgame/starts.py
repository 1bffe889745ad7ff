"""Admissible starts: the start conditions of the theorems, and ``init="auto"``.

The convergence theorems hold from an *admissible* start (ERRATA, last section). For the
L-leader, a policy ``L0`` is admissible when

1. the follower's Riccati equation at ``L0`` (ERRATA 6) has a stabilizing maximal solution
   ``X_0`` with ``R1 + B1'X_0B1`` positive definite (so player 1 has a best response ``K(L0)``);
2. ``O_0 = R2 - B2'X_0B2 + B2'X_0B1 (R1 + B1'X_0B1)^{-1} B1'X_0B2`` is positive definite;
3. ``X_0 <= X*`` in the p.s.d. order.

For the K-leader the mirror image: the maximizer's Riccati equation at ``K0`` has a
stabilizing maximal solution with ``R2 - B2'X_0B2`` positive definite, ``O^K_0`` is positive
definite, and ``X_0 >= X*``. :func:`admissibility` checks these with the tolerances the loop
uses (:mod:`lqgame.assumption`).

:func:`auto_start` finds an admissible start first among the best responses that the other
leader's run from zero computes (the ``"other-leader"`` path, where Assumption 1 admits the other
leader and zero is an admissible start for it), then by homotopy through families of games
``G(t)``, ``0 < t <= 1``, with ``G(1)`` the game and discounted dynamics
``sqrt(t) A, sqrt(t) B1, sqrt(t) B2``: the ``"discount"`` path (:func:`discounted_game`) and,
as the fallback, the ``"fixed-value"`` path (:func:`fixed_value_game`), whose state cost is
re-tuned so that ``X*`` solves every stage's GARE. The stages are followed by quasi-Newton steps
of the leader from the previous stage's policy. Why this works,
what it cannot rescue and how often it rescues a start are on the documentation's page on
starts (``docs/starts.md``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from . import validation as check
from .assumption import AssumptionReport, assumption_report, side_gap, side_tolerance
from .errors import PLAYER_WORDS, AssumptionError, InvalidOptionError, NotStabilizingError, Option
from .followers import respond
from .frame import Frame
from .game import LQGame
from .leaders import LEADER_UPDATES, LEADERS, LeaderState
from .linalg import symmetric_eig_extremes, symmetrize
from .loop import LoopOptions
from .oracles import run
from .policy import O_matrix, as_policy
from .riccati import best_response_gain, solve_follower_riccati

__all__ = [
    "StartReport",
    "admissibility",
    "auto_start",
    "discounted_game",
    "fixed_value_game",
    "CONDITIONS",
    "PATHS",
]

#: the start conditions in the order they are checked; ``StartReport.failed`` is one of these
CONDITIONS = ("follower", "O", "side")


@dataclass(frozen=True)
class StartReport:
    """Whether a leader's initial policy satisfies the start conditions.

    Attributes
    ----------
    leader : {"L", "K"}
    admissible : bool
        All checked conditions hold.
    failed : {"follower", "O", "side"} or None
        The first condition that fails (``None`` when admissible):
        ``"follower"``: the follower has no stabilizing maximal Riccati solution
        with ``R1 + B1'X_0B1 > 0`` (L leads; ``R2 - B2'X_0B2 > 0`` when K leads);
        ``"O"``: ``O_0`` (``O^K_0``) is not positive definite;
        ``"side"``: ``X_0 <= X*`` (``X_0 >= X*`` when K leads) fails.
    reason : str
        One line naming the failed condition and by how much, or saying that all hold.
    X : (n, n) ndarray or None
        ``X_0``, the value matrix of the start and the follower's best response
        (``None`` when the follower has none).
    follower_gain : ndarray or None
        The follower's best response to the start (``K(L0)`` or ``L(K0)``).
    E_min : float or None
        Smallest eigenvalue of the follower's block ``R1 + B1'X_0B1`` (``R2 - B2'X_0B2``).
    O_min, O_max : float or None
        Extreme eigenvalues of ``O_0`` (``O^K_0``).
    side_gap : float or None
        Largest eigenvalue of ``X_0 - X*`` (L leads) or ``X* - X_0`` (K leads):
        at most ``side_tol`` when the condition holds. ``None`` when no
        Assumption 1 report was given (the condition is then not checked).
    side_tol : float or None
        :func:`lqgame.assumption.side_tolerance`, the tolerance :func:`lqgame.solve` uses.
    """

    leader: str
    admissible: bool
    failed: str | None
    reason: str
    X: np.ndarray | None
    follower_gain: np.ndarray | None
    E_min: float | None
    O_min: float | None
    O_max: float | None
    side_gap: float | None
    side_tol: float | None

    @property
    def side_checked(self) -> bool:
        """Whether ``X_0 <= X*`` (``>=`` for K) was checked (it needs an Assumption 1 report)."""
        return self.side_gap is not None


def _as_policy(game: LQGame, leader: str, policy) -> np.ndarray:
    shape = (game.m2, game.n) if leader == "L" else (game.m1, game.n)
    return as_policy(policy, shape, "policy", f"{leader}-leader")


def admissibility(
    game: LQGame,
    leader: str,
    policy,
    report: AssumptionReport | None = None,
    *,
    follower_start: np.ndarray | None = None,
) -> StartReport:
    """Check the start conditions of ERRATA's last section for a leader's initial policy.

    For ``leader="L"`` and ``L0 = policy``: the follower's Riccati equation
    ``X = A_L' X A_L + Q - L0'R2L0 - A_L' X B1 (R1 + B1'XB1)^{-1} B1' X A_L``,
    ``A_L = A - B2 L0``, has a stabilizing maximal solution ``X_0`` with
    ``R1 + B1'X_0B1 > 0``; ``O_0 > 0``; and, when ``report`` is given, ``X_0 <= X*``
    to :func:`lqgame.assumption.side_tolerance`. For ``leader="K"`` the mirror image
    (``R2 - B2'X_0B2 > 0``, ``O^K_0 > 0``, ``X_0 >= X*``). These are the checks
    :func:`lqgame.solve` makes with the exact follower.

    Parameters
    ----------
    game : LQGame
    leader : {"L", "K"}
    policy : array_like
        ``L0`` of shape ``(m2, n)`` (L leads) or ``K0`` of shape ``(m1, n)`` (K leads).
    report : AssumptionReport, optional
        The game's :func:`lqgame.assumption_report`; without it (or when it has
        no GARE solution) ``X_0 <= X*`` is not checked.
    follower_start : array_like, optional
        A guess of the follower's best response (``K`` when L leads, ``L`` when K leads), where
        its Riccati solve starts Hewer's iteration (:func:`lqgame.solve_follower_riccati`): it
        saves time, it does not change the answer.

    Returns
    -------
    StartReport

    Raises
    ------
    InvalidOptionError
        If ``leader`` is unknown or ``policy`` has the wrong shape or non-finite entries.

    Examples
    --------
    >>> from lqgame import examples, assumption_report
    >>> g = examples.load("zhang_case1")
    >>> rep = assumption_report(g)
    >>> admissibility(g, "L", [[0.0, 0.0, 0.0]], rep).admissible
    True
    >>> r = admissibility(g, "K", [[0.0, 0.0, 0.0]], rep)
    >>> r.admissible, r.failed
    (False, 'O')
    """
    check.instance("game", game, LQGame, "an LQGame")
    leader = check.choice("leader", leader, LEADERS)
    P = _as_policy(game, leader, policy)
    return _admissibility(game, leader, P, report, follower_start)


def _admissibility(game, leader, P, report, follower_start, direct: bool = True) -> StartReport:
    """:func:`admissibility` of a checked policy; ``direct=False`` solves the follower's Riccati equation
    only by Hewer's iteration from ``follower_start`` (:func:`lqgame.solve_follower_riccati`)."""
    frame = Frame(game, leader)  # a discount or cross terms: checked on the folded game, in its coordinates
    mirror, work = frame.mirror, frame.work
    P = frame.leader_in(P)
    follower = PLAYER_WORDS[frame.user_player(1)].player
    warm = None if follower_start is None else frame.follower_in(follower_start)
    try:
        sol = solve_follower_riccati(work, P, warm_start=warm, spectrum=False, direct=direct)
    except NotStabilizingError as exc:
        why = frame.reword(exc)
        return StartReport(
            leader=leader,
            admissible=False,
            failed="follower",
            reason=f"the follower {follower} has no stabilizing best response at this start ({why})",
            X=None,
            follower_gain=None,
            E_min=None,
            O_min=None,
            O_max=None,
            side_gap=None,
            side_tol=None,
        )
    X0 = -sol.X if mirror else sol.X
    X0.setflags(write=False)
    try:
        O_min, O_max = symmetric_eig_extremes(O_matrix(work, sol.X, leader="L"))
    except NotStabilizingError:  # pragma: no cover - E_min > 0 was checked by the follower solve
        O_min = O_max = float("nan")
    gap = tol = None
    if report is not None and report.gare is not None:
        X_star = -report.gare.X if mirror else report.gare.X  # in the leader's frame
        floors = (sol.floor, report.gare.floor)
        gap, tol = side_gap(sol.X, X_star), side_tolerance(X_star, report.gare.Y, game.Sigma, floors)
    failed, reason = _first_failure(mirror, float(sol.E_min), float(O_min), gap, tol)
    return StartReport(
        leader=leader,
        admissible=failed is None,
        failed=failed,
        reason=reason,
        X=X0,
        follower_gain=frame.out(frame.follower, sol.K),
        E_min=float(sol.E_min),
        O_min=float(O_min),
        O_max=float(O_max),
        side_gap=gap,
        side_tol=tol,
    )


def _first_failure(
    mirror: bool, E_min: float, O_min: float, gap: float | None, tol: float | None
) -> tuple[str | None, str]:
    """The first start condition that fails after the follower's (``"O"``, ``"side"``), and the reason."""
    block = "R2 - B2'X_0B2" if mirror else "R1 + B1'X_0B1"
    O_name = "O^K_0" if mirror else "O_0"
    if not O_min > 0:
        return "O", (
            f"{O_name} is not positive definite (smallest eigenvalue {O_min:.6g}; the follower's "
            f"block {block} has smallest eigenvalue {E_min:.6g})"
        )
    if gap is not None and gap > tol:
        side = "X_0 >= X*" if mirror else "X_0 <= X*"
        return "side", f"{side} fails (largest eigenvalue of the violation {gap:.6g} > tolerance {tol:.3g})"
    checked = "" if gap is not None else " (X_0 vs X* not checked: no Assumption 1 report)"
    return None, (
        f"admissible: the follower's block {block} has smallest eigenvalue {E_min:.3g}, "
        f"{O_name} has {O_min:.3g}{checked}"
    )


def discounted_game(game: LQGame, t: float) -> LQGame:
    """The game discounted by ``t`` per step: ``(sqrt(t) A, sqrt(t) B1, sqrt(t) B2, Q, R1, R2, Sigma)``.

    Its cost ``f_t(K, L) = sum_k t^k E[x_k'(Q + K'R1K - L'R2L)x_k]`` is the original
    dynamics' cost with discount factor ``t``: the stages of the ``"discount"`` path.
    """
    if not 0.0 < t <= 1.0:
        raise InvalidOptionError(f"t: expected a discount factor in (0, 1]; found {t!r}")
    if t == 1.0:
        return game
    game = game.folded()
    s = np.sqrt(t)
    return LQGame(s * game.A, s * game.B1, s * game.B2, game.Q, game.R1, game.R2, game.Sigma)


def fixed_value_game(game: LQGame, t: float, X_star: np.ndarray) -> LQGame:
    """The discounted game whose state cost is re-tuned so that ``X*`` solves its GARE.

    ``(sqrt(t) A, sqrt(t) B1, sqrt(t) B2, Q_t, R1, R2, Sigma)`` with
    ``Q_t = X* - t A'X*A + t^2 A'X*B (R + t B'X*B)^{-1} B'X*A``, ``B = [B1 B2]``,
    ``R = blkdiag(R1, -R2)``: then ``X*`` solves the stage's GARE
    ``X = t A'XA + Q_t - t^2 A'XB (R + t B'XB)^{-1} B'XA`` with gains
    ``[K; L] = t (R + t B'X*B)^{-1} B'X*A``, which run from 0 (``t = 0``, ``Q_0 = X*``) to
    ``(K*, L*)`` (``t = 1``, where ``Q_1 = Q`` by the game's GARE). The stages of the
    ``"fixed-value"`` path.
    """
    if not 0.0 < t <= 1.0:
        raise InvalidOptionError(f"t: expected a discount factor in (0, 1]; found {t!r}")
    if t == 1.0:
        return game
    game = game.folded()
    B = np.hstack([game.B1, game.B2])
    M = sla.block_diag(game.R1, -game.R2) + t * (B.T @ X_star @ B)
    F = B.T @ X_star @ game.A
    Q_t = symmetrize(X_star - t * (game.A.T @ X_star @ game.A) + t * t * (F.T @ np.linalg.solve(M, F)))
    s = np.sqrt(t)
    return LQGame(s * game.A, s * game.B1, s * game.B2, Q_t, game.R1, game.R2, game.Sigma)


#: the paths :func:`auto_start` tries, in order: the other leader's run, then the two homotopies
PATHS = ("other-leader", "discount", "fixed-value")


#: after a failed check at ``t = 1`` the next stage covers this fraction of the remaining distance
APPROACH = 0.5

#: the last stage, solved on to its equilibrium when its policy is not admissible for the game, stops here:
#: the loop's quasi-Newton leader converges quadratically, so a stage that has not converged in this many
#: iterations will not
STAGE_MAX_ITER = 50


def _stage_policy(stage: LQGame, leader: str, policy: np.ndarray, follower, tol: float, steps: int):
    """At most ``steps`` iterations of the loop (quasi-Newton leader, exact follower) on a stage, to ``tol``.

    ``follower`` (the follower's last best response, or None) warm-starts the follower's first solve.
    Returns ``(policy, follower)`` of the last iterate, which the loop has checked (the follower's best
    response exists and ``O`` is positive definite there), or ``(None, None)`` when ``policy`` is not an
    admissible start for the stage (the loop's start checks), an iterate left the admissible set, or the
    run stopped otherwise.
    """
    options = LoopOptions(leader=leader, update="quasi-newton", follower="exact", tol=tol, max_iter=steps)
    try:
        res = run(stage, policy, options, follower_start=follower)
    except (AssumptionError, NotStabilizingError):
        return None, None
    if not (res.converged or res.iterations == steps):
        return None, None
    lead, follow = (res.L, res.K) if leader == "L" else (res.K, res.L)
    return np.array(lead), np.array(follow)


class _Path:
    """Where a homotopy path stands: the stage ``t``, the policy there and the follower's answer to it.

    The stages and the game are of the paper's form (folded), so their coordinates are the user's.
    """

    def __init__(self, game: LQGame, leader: str, report: AssumptionReport, tol: float):
        self.game, self.leader, self.report, self.tol = game, leader, report, tol
        shape = (game.m2, game.n) if leader == "L" else (game.m1, game.n)
        self.policy, self.follower = np.zeros(shape), None  # the equilibrium of every path's stage t = 0
        self.t, self.stage, self.settled = 0.0, None, True

    def advance(self, stage: LQGame, t: float) -> str:
        """One quasi-Newton step of the leader on ``stage`` (at ``t``) from the policy; why not, or ``""``.

        The follower's best response at the policy is warm-started from its last answer; it must exist
        and ``O`` be positive definite there (the loop's start conditions). The new policy
        ``L + O^{-1} V`` is checked by the next stage, or by the game itself.
        """
        frame = Frame(stage, self.leader)  # the stage is folded already: the frame only mirrors it
        work = frame.work
        try:
            warm = self.follower
            if (
                warm is not None
            ):  # the probe: where Hewer's iteration from the last answer fails, so does the step
                warm = solve_follower_riccati(
                    work, self.policy, warm_start=warm, spectrum=False, direct=False
                ).K
            response = respond(work, self.policy, warm_start=warm, spectrum=False)
        except NotStabilizingError as exc:
            return f"the follower has no stabilizing best response there ({frame.reword(exc)})"
        state = LeaderState(work, self.policy, response)
        if not state.O_min > 0:
            return f"O is not positive definite there (smallest eigenvalue {state.O_min:.6g})"
        new = LEADER_UPDATES["quasi-newton"].propose(state, 0.5)
        try:  # the follower's quasi-Newton step at the new policy: its next warm start
            self.follower = best_response_gain(work, new, state.X)
        except (np.linalg.LinAlgError, ValueError):
            self.follower = state.K
        self.policy, self.stage, self.t, self.settled = new, stage, t, False
        return ""

    def admissible(self, direct: bool = False) -> StartReport:
        """Whether the policy is an admissible start for the game; ``direct=False``: the probe, whose
        follower is solved only by Hewer's iteration from its last answer (it may miss a solution)."""
        direct = direct or self.follower is None
        return _admissibility(self.game, self.leader, self.policy, self.report, self.follower, direct)

    def settle(self) -> bool:
        """Solve the current stage on to its equilibrium (once); whether the policy changed."""
        if self.settled or self.stage is None:
            return False
        self.settled = True
        solved, answer = _stage_policy(
            self.stage, self.leader, self.policy, self.follower, self.tol, STAGE_MAX_ITER
        )
        if solved is None:
            return False
        self.policy, self.follower = solved, answer
        return True


def _reach_the_game(path: _Path) -> StartReport:
    """The check at ``t = 1``; when it fails, the last stage is solved on to its equilibrium and rechecked."""
    start = path.admissible()
    if not start.admissible and path.settle():
        start = path.admissible()
    return start


def _anneal(
    game: LQGame,
    leader: str,
    report: AssumptionReport,
    stage_game,
    *,
    min_step: float,
    max_trials: int,
    tol: float,
    trace: list | None,
    path: str,
) -> tuple[np.ndarray | None, str]:
    """Follow ``stage_game(t)``, ``0 < t < 1``, to the game; return (admissible start or None, why not).

    Each stage takes one quasi-Newton step of the leader from the current policy (:meth:`_Path.advance`:
    the loop's start conditions decide whether the step is taken), so no stage needs an Assumption 1
    report of its own, nor a solve to convergence. Each new policy is checked once against the game
    itself (``t = 1``) with :func:`admissibility`'s conditions and the game's report; when that fails,
    the last stage is solved on to convergence (its stabilizing GARE point, the only stationary point
    with a stabilizing closed loop) and checked again, and the next stage is halfway to the game. The
    follower's best responses along the way are warm-started from its last answer and, where Hewer's
    iteration from there fails, counted as failures without a direct solve (a probe: failures are
    frequent and a direct solve that finds none costs several); a path that stops gets a direct check.
    """
    state = _Path(game, leader, report, tol)
    dt, checked, why = 0.5, True, ""  # the zero policy's check at t = 1 failed already (the caller's)
    for _ in range(max_trials):
        if state.t + dt >= 1.0:
            if not checked:
                checked = True
                start = _reach_the_game(state)
                if start.admissible:
                    return state.policy, ""
                why = f"at t=1 the last stage's policy is not admissible ({start.reason})"
            dt = APPROACH * (1.0 - state.t)
        else:
            failure = state.advance(stage_game(state.t + dt), state.t + dt)
            if not failure:
                if trace is not None:
                    trace.append((path, state.t, 1))
                dt, checked = 2.0 * dt, False
                continue
            why = f"the stage t={state.t + dt:.6g} failed from the previous stage's policy ({failure})"
            dt *= 0.5
        if dt < min_step:
            break
    else:
        return None, f"gave up after {max_trials} trials, at t={state.t:.6g}: {why}"
    if state.admissible(direct=True).admissible:
        return state.policy, ""  # what the probes missed
    return None, f"stopped at t={state.t:.6g} (step below {min_step:.3g}): {why}"


class _Found(Exception):
    """Raised by the other leader's callback at its first iterate that gives an admissible start."""


def _other_leader(game: LQGame, leader: str, report: AssumptionReport, tol: float, trace) -> tuple:
    """The ``"other-leader"`` path: the follower's best responses along the other leader's run.

    When Assumption 1 admits the other leader and the zero policy is an admissible start for it (the
    loop's start conditions decide), its run
    (quasi-Newton leader, exact follower, from zero) converges to the GARE point, and the best response
    it computes at each iterate (``L(K_j)`` when ``leader`` is ``"L"``) is a policy of ``leader`` that
    nobody derived from the equilibrium. The first such policy that passes :func:`admissibility` is the
    start. Returns ``(policy or None, why not)``, in the user's coordinates.
    """
    other = "K" if leader == "L" else "L"
    if other not in report.leaders:
        return None, f"needs the other leader ({other}), which Assumption 1 does not admit"
    zero = np.zeros((game.m2, game.n) if other == "L" else (game.m1, game.n))

    def check(it) -> None:
        candidate, answer = (it.L, it.K) if leader == "L" else (it.K, it.L)
        if trace is not None:
            trace.append(("other-leader", float(it.index), 1))
        # a probe (Hewer's iteration from the run's own policy of the other player, no direct solve): a
        # candidate it misses is followed by a nearer one, while a direct solve that finds no solution costs
        # several Schur factorizations
        if _admissibility(game, leader, candidate, report, answer, direct=False).admissible:
            raise _Found(np.array(candidate))

    options = LoopOptions(
        leader=other, update="quasi-newton", follower="exact", tol=tol, max_iter=STAGE_MAX_ITER
    )
    try:
        run(game, zero, options, report=report, callback=check)
    except _Found as found:
        return found.args[0], ""
    except (AssumptionError, NotStabilizingError) as exc:  # its start conditions included
        return None, f"needs the other leader ({other})'s run from zero, which failed ({exc})"
    return None, f"found no admissible best response in the other leader ({other})'s run"


def auto_start(
    game: LQGame,
    leader: str,
    report: AssumptionReport | None = None,
    *,
    paths: Sequence[str] = PATHS,
    min_step: float = 1e-6,
    max_trials: int = 200,
    tol: float = 1e-10,
    trace: list | None = None,
) -> np.ndarray:
    """An admissible start for ``leader`` (``init="auto"``).

    Returns the zero policy when it is admissible. Otherwise tries the paths in order:
    ``"other-leader"``, the best responses ``leader``'s player computes along the other leader's
    run from zero (quasi-Newton leader, exact follower; the first that passes :func:`admissibility`);
    then the ``"discount"`` path (the discounted games :func:`discounted_game`) and the
    ``"fixed-value"`` path (:func:`fixed_value_game`), each followed from ``t = 0`` (where the
    zero policy is the equilibrium) to ``t = 1`` by quasi-Newton steps of the leader. The result
    is checked with :func:`admissibility` against the game's report (``docs/starts.md`` explains
    the method and why it works).

    Parameters
    ----------
    game : LQGame
    leader : {"L", "K"}
    report : AssumptionReport, optional
        The game's Assumption 1 report; computed when not given (the path needs
        the GARE of every stage anyway).
    paths : sequence of {"other-leader", "discount", "fixed-value"}
        The paths to try, in order.
    min_step : float
        Smallest stage increment ``dt`` before a path is given up.
    max_trials : int
        Most stages tried (accepted or not) per path.
    tol : float
        Tolerance of each stage's solve and of the other leader's run.
    trace : list, optional
        If given, each accepted stage is appended as ``(path, t, iterations)``; on the
        ``"other-leader"`` path each iterate of the other leader's run that was checked, as
        ``("other-leader", j, 1)`` with ``j`` its index.

    Returns
    -------
    policy : ndarray
        ``L0`` of shape ``(m2, n)`` (L leads) or ``K0`` of shape ``(m1, n)`` (K leads).

    Raises
    ------
    AssumptionError
        If the game fails the leader's side of Assumption 1, or no path reaches
        it; the message says where each path stopped and why.
    InvalidOptionError
        For an unknown leader or path.

    Examples
    --------
    >>> import numpy as np
    >>> from lqgame import examples, solve
    >>> g = examples.load("zhang_case1")   # K0 = 0 is not admissible here
    >>> K0 = auto_start(g, "K")
    >>> r = solve(g, leader="K", init=K0)
    >>> r.converged, bool(np.any(K0))
    (True, True)
    """
    check.instance("game", game, LQGame, "an LQGame")
    leader = check.choice("leader", leader, LEADERS)
    min_step = check.positive_number("min_step", min_step)
    max_trials = check.positive_integer("max_trials", max_trials)
    tol = check.positive_number("tol", tol)
    unknown = [p for p in paths if p not in PATHS]
    if unknown or not paths:
        raise InvalidOptionError(
            f"paths: expected a non-empty sequence of {', '.join(PATHS)}; found {list(paths)!r}"
        )
    if report is None:
        report = assumption_report(game)
    try:
        report.require(leader)
    except AssumptionError as exc:
        raise AssumptionError(
            "{init} needs the leader's side of Assumption 1: {why}", init=Option("init", "auto"), why=str(exc)
        ) from None
    shape = (game.m2, game.n) if leader == "L" else (game.m1, game.n)
    zero = np.zeros(shape)
    if admissibility(game, leader, zero, report).admissible:
        return zero
    X_star = report.gare.X
    std = game.folded()  # the homotopies run on the folded game
    families = {
        "discount": lambda t: discounted_game(std, t),
        "fixed-value": lambda t: fixed_value_game(std, t, X_star),
    }

    def follow(path: str) -> tuple[np.ndarray | None, str]:
        """The path's start in the user's coordinates, or None and why not."""
        if path == "other-leader":
            return _other_leader(game, leader, report, tol, trace)
        options = dict(min_step=min_step, max_trials=max_trials, tol=tol, trace=trace, path=path)
        policy, why = _anneal(std, leader, report, families[path], **options)
        return (None if policy is None else game.user_policy(leader, policy)), why

    failures = []
    for path in paths:
        policy, why = follow(path)
        if policy is not None:
            return policy
        failures.append(f"the {path!r} path {why}")
    raise AssumptionError(
        "{init} found no admissible start: {why}", init=Option("init", "auto"), why="; ".join(failures)
    )
