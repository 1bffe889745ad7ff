"""The model's oracle for the leader-follower loop: exact quantities, :class:`ExactOracle`.

The loop (:mod:`lqgame.loop`) asks its oracle for the follower's answer at a leader policy, the
leader's quantities at the pair and the next policy. :class:`ExactOracle` answers from the model, in a
:class:`~lqgame.frame.Frame` (the folded game, mirrored when K leads, where player 2 leads):

- the follower's best response ``K(L)``, by its Riccati equation or by policy iteration
  (:func:`lqgame.followers.respond`), warm-started from its quasi-Newton gain at the new policy
  computed with the previous value matrix; with ``follower_tol="adaptive"`` solved only as far as the
  next decision needs (:meth:`ExactOracle.settle`);
- the leader's state (:class:`~lqgame.leaders.LeaderState`: ``V``, ``O``, the action Hessian's blocks)
  and the saddle point's Newton step, whose size relative to the pair is the stopping quantity;
- the start conditions: the follower's stabilizing answer, ``O_0 > 0`` and, with an Assumption 1
  report, ``X_0 <= X*`` (``>=`` when K leads);
- the update of :data:`~lqgame.leaders.LEADER_UPDATES`, with a backtracking line search for the
  baselines that have no admissible range.

:func:`run` builds the oracle and runs the loop; :func:`lqgame.solve` and :mod:`lqgame.starts` call it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from .assumption import AssumptionReport, side_gap, side_tolerance
from .errors import AssumptionError, NotStabilizingError, Option
from .followers import respond
from .frame import Frame
from .game import LQGame
from .leaders import DISTANCE_WORDS, LEADER_UPDATES, LeaderState, distance_rounding, equilibrium_distance
from .linalg import frobenius, readonly, trace_rounding
from .loop import ADAPTIVE_MAX, ADAPTIVE_RATIO, LeaderLoop, LoopOptions, StopRun, make_result
from .results import Iterate, Result
from .riccati import response_gain

__all__ = ["ExactOracle", "run", "ARMIJO", "MAX_HALVINGS"]

#: Armijo constant and halvings of the baselines' line search
ARMIJO = 1e-4
MAX_HALVINGS = 60


class ExactOracle:
    """The model's answers for one run on ``game`` with ``options`` (see the module docstring).

    Parameters
    ----------
    game : LQGame
        The user's game.
    options : LoopOptions
    report : AssumptionReport, optional
        When given, the start must also satisfy ``X_0 <= X*`` (``>=`` when K leads) and the result
        carries the report.
    """

    def __init__(self, game: LQGame, options: LoopOptions, report: AssumptionReport | None = None):
        self.options, self.report = options, report
        self.frame = Frame(game, options.leader)
        self.work = self.frame.work
        self.rule = LEADER_UPDATES[options.update]
        self.ftol = options.final_follower_tol
        self.zeta = options.zeta

    # ---------------------------------------------------------------- the follower
    def evaluate(
        self, L: np.ndarray, previous: LeaderState | None, follower_tol: float, warm: np.ndarray | None = None
    ) -> LeaderState:
        """The state at leader policy ``L``; the follower warm-started from ``previous`` (else ``warm``)."""
        opts = self.options
        fallback = None
        if previous is not None:
            warm = previous.K
            try:  # the follower's Hewer step at the new L from the previous value matrix: one step ahead
                warm, fallback = response_gain(self.work, L, previous.X), previous.K
            except (np.linalg.LinAlgError, ValueError):
                pass
        response = respond(
            self.work,
            L,
            method=opts.follower,
            warm_start=warm,
            tol=follower_tol,
            max_iter=opts.follower_max_iter,
            step_rule=opts.follower_step_rule,
            fallback_start=fallback,
            spectrum=False,
        )
        return LeaderState(self.work, L, response, self.zeta, follower_tol)

    def tighten(self, state: LeaderState, to: float) -> LeaderState:
        """``state`` with the follower's solve continued to tolerance ``to`` (adaptive runs)."""
        if state.follower_tol <= to:
            return state
        opts, loose = self.options, state.response
        tight = respond(
            self.work,
            state.L,
            method=opts.follower,
            warm_start=loose.gain,
            tol=to,
            max_iter=opts.follower_max_iter,
            step_rule=opts.follower_step_rule,
            warm_X=loose.X,
            spectrum=False,
        )
        merged = dataclasses.replace(
            tight,
            iterations=loose.iterations + tight.iterations,
            start=loose.start,
            reason=f"{tight.reason}, continued from {loose.iterations} iterations to tolerance "
            f"{state.follower_tol:.3g}",
        )
        return LeaderState(self.work, state.L, merged, self.zeta, to)

    # ---------------------------------------------------------------- the start
    def start_violation(self, state: LeaderState) -> str | None:
        """Which start condition ``state`` fails (``O_0 > 0``, then the side of ``X*``), or None."""
        if not state.O_min > 0:
            return f"O_0 is not positive definite (smallest eigenvalue {state.O_min:.6g})"
        if self.report is not None:
            X_star = -self.report.gare.X if self.frame.mirror else self.report.gare.X
            gap = side_gap(state.X, X_star)
            floors = (state.response.floor, self.report.gare.floor)
            if gap > side_tolerance(X_star, self.report.gare.Y, self.work.Sigma, floors):
                side = "X_0 >= X*" if self.frame.mirror else "X_0 <= X*"
                return (
                    f"{side} fails (largest eigenvalue of the violation {gap:.6g}); the theorems need the "
                    f"leader to start on the {'upper' if self.frame.mirror else 'lower'} side"
                )
        return None

    def start(self, P0: np.ndarray, F0: np.ndarray | None = None) -> LeaderState:
        """The state at the leader's ``P_0`` (user coordinates); :class:`AssumptionError` unless admissible.

        ``F0``, the follower's policy (user coordinates), warm-starts the follower's first solve.
        """
        opts, frame = self.options, self.frame
        L0 = frame.leader_in(P0)
        warm = None if F0 is None else frame.follower_in(F0)
        if self.rule.prepare is not None:
            self.zeta = self.rule.prepare(self.work, L0, self.zeta)
        who = frame.follower_words
        try:
            state = self.evaluate(L0, None, ADAPTIVE_MAX if opts.adaptive else self.ftol, warm)
            if opts.adaptive and self.start_violation(state) is not None:
                state = self.tighten(state, self.ftol)  # judge the start by the accurate best response
        except NotStabilizingError as exc:
            raise AssumptionError(
                "the start is not admissible: at the initial {leader}, the follower {who} has no stabilizing "
                "best response ({why}); try {init} or a start near the equilibrium",
                leader=opts.leader, who=who, why=frame.reword(exc), init=Option("init", "auto"),
            ) from None  # fmt: skip
        violation = self.start_violation(state)
        if violation is not None:
            raise AssumptionError(f"the start is not admissible: {violation}")
        return state

    # ---------------------------------------------------------------- the quantities
    def settle(self, state: LeaderState, j: int, residual: float) -> LeaderState:
        """An adaptive run's follower solved on to what the next decision needs.

        A last iterate must be a best response to the final tolerance; a quadratically convergent
        update needs the follower's error below the square of the leader's distance (an error ``e`` in
        the follower's gain perturbs ``V_j`` by ``O(e)``).
        """
        opts = self.options
        if not (opts.adaptive and state.response.converged):
            return state
        if residual > opts.tol and not self.rule.quadratic:
            return state
        need = self.ftol if residual <= opts.tol else min(ADAPTIVE_MAX, max(self.ftol, residual * residual))
        try:
            return self.tighten(state, need)
        except NotStabilizingError as exc:
            raise NotStabilizingError(
                f"at leader iteration {j}, continuing the follower's solve to tolerance {need:.3g} failed: "
                f"{self.frame.reword(exc)}"
            ) from None

    def distance(self, state: LeaderState) -> float:
        """The estimated distance to the equilibrium from the saddle's Newton step (the user's pair)."""
        step = state.saddle_step()
        if step is None:
            return np.inf
        dK, dL = step
        K_star, L_star = (
            self.frame.out(self.frame.follower, state.K + dK),
            self.frame.leader_out(state.L + dL),
        )
        return equilibrium_distance(dK, dL, K_star, L_star)

    def follower_stop(self, state: LeaderState, j: int) -> str | None:
        if state.response.converged:
            return None
        return f"the follower did not converge at leader iteration {j}: {state.response.reason}"

    def rule_stop(self, state: LeaderState, j: int) -> str | None:
        if self.rule.stationary is None:
            return None
        return self.rule.stationary(state, self.options.step, self.options.tol)

    def floor(self, state: LeaderState) -> tuple[np.ndarray, float, float, Callable[[], float]]:
        return state.L, state.value, trace_rounding(state.X, self.work.Sigma), lambda: self._rounding(state)

    def _rounding(self, state: LeaderState) -> float:
        """:func:`lqgame.leaders.distance_rounding` at ``state``, against the user's pair."""
        step = state.saddle_step()
        if step is None:
            return np.inf
        K_star = self.frame.out(self.frame.follower, state.K + step[0])
        return distance_rounding(state, K_star, self.frame.leader_out(state.L + step[1]))

    def default_step(self, state: LeaderState) -> float:
        return self.rule.default_step(state)

    def spent(self) -> str:
        return ""

    # ---------------------------------------------------------------- the update
    def line_search(self, state: LeaderState, eta: float) -> tuple[LeaderState, float] | None:
        """Halve ``eta`` until the follower answers, ``O`` stays positive definite and the value rises.

        The rise asked for is Armijo's, ``ARMIJO * eta * progress``, less what rounding can change in
        ``f`` (an unconverged follower's answer is accepted as it is: the run then stops and says so).
        None when no step was found in :data:`MAX_HALVINGS` halvings.
        """
        slack = trace_rounding(state.X, self.work.Sigma)
        for _ in range(MAX_HALVINGS):
            L_new = self.rule.propose(state, eta)
            progress = self.rule.progress(state, L_new, eta)
            try:
                new = self.evaluate(L_new, state, self.ftol)
            except NotStabilizingError:
                eta *= 0.5
                continue
            if new.O_min > 0 and (
                not new.response.converged or new.value >= state.value + ARMIJO * eta * progress - slack
            ):
                return new, eta
            eta *= 0.5
        return None

    def fixed_step(self, state: LeaderState, j: int, eta: float, residual: float) -> LeaderState:
        """The update with step ``eta``; :class:`NotStabilizingError` if the new policy is not admissible."""
        opts = self.options
        L_new = self.rule.propose(state, eta)
        if not np.all(np.isfinite(L_new)):
            raise self.left(j, eta, "the update produced non-finite entries")
        next_tol = (
            min(ADAPTIVE_MAX, max(self.ftol, ADAPTIVE_RATIO * residual)) if opts.adaptive else self.ftol
        )
        try:
            new = self.evaluate(L_new, state, next_tol)
            if opts.adaptive and not new.O_min > 0:
                new = self.tighten(new, self.ftol)  # judge O_{j+1} by the accurate best response
        except NotStabilizingError as exc:
            raise self.left(j, eta, str(self.frame.reword(exc))) from None
        if not new.O_min > 0:
            why = f"O_{j + 1} is not positive definite (smallest eigenvalue {new.O_min:.6g})"
            raise self.left(j, eta, why)
        return new

    def left(self, j: int, eta: float, why: str) -> NotStabilizingError:
        """The error of an update that left the stabilizing set (the loop attaches the iterates before it)."""
        return NotStabilizingError(
            f"leader iteration {j + 1} ({self.options.update}, eta={eta:.6g}) left the stabilizing set: {why}"
        )

    def move(self, state: LeaderState, j: int, eta: float, residual: float):
        """The update from iterate ``j``, ``(state, eta, 0)``: a fixed step, or the baselines' line search."""
        if self.rule.line_search and self.options.step is None:
            found = self.line_search(state, eta)
            if found is None:
                raise StopRun(
                    f"the line search found no admissible ascent step at iteration {j} ({DISTANCE_WORDS} "
                    f"{residual:.3g} > tol {self.options.tol:.3g})"
                )
            return found[0], found[1], 0
        return self.fixed_step(state, j, eta, residual), eta, 0

    # ---------------------------------------------------------------- the record
    def iterate(
        self, state: LeaderState, j: int, eta: float | None, residual: float, halvings: int
    ) -> Iterate:
        """The iterate ``j`` in the user's coordinates."""
        frame = self.frame
        K, L = frame.pair_out(state.K, state.L)
        return Iterate(
            index=j,
            K=readonly(K),
            L=readonly(L),
            X=readonly(frame.value_out(state.X)),
            value=float(frame.value_sign * state.value),
            closed_loop=readonly(state.follower_closed_loop),
            O_min=state.O_min,
            O_max=state.O_max,
            natural_gradient_norm=2.0 * frobenius(state.V),
            residual=float(residual),
            step=None if eta is None else float(eta),
            follower_iterations=state.response.iterations,
            known_eigenvalues=state.eigenvalues,
        )

    def result(self, history: tuple, converged: bool, reason: str) -> Result:
        """The run's :class:`~lqgame.results.Result`, from the last recorded iterate."""
        return make_result(Result, history, converged, reason, self.options, self.report)


def run(
    game: LQGame,
    P0: np.ndarray,
    options: LoopOptions,
    *,
    report: AssumptionReport | None = None,
    callback: Callable[[Iterate], None] | None = None,
    follower_start: np.ndarray | None = None,
) -> Result:
    """Run the leader-follower loop on the model from the leader's ``P_0`` (user coordinates).

    ``follower_start`` (the follower's policy, user coordinates) warm-starts the follower's first solve;
    it changes the cost, not the answer.
    """
    oracle = ExactOracle(game, options, report)
    return LeaderLoop(oracle, options, callback).run(np.asarray(P0, dtype=float), follower_start)
