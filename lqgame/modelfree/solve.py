"""The leader-follower loop driven only by rollouts: :func:`solve` and :class:`RolloutOracle`.

The loop is the one of :func:`lqgame.solve` with every model quantity replaced
by an estimate of :class:`~lqgame.modelfree.oracles.Oracle` (L leads on a
working game; a K-leader runs on the mirrored simulator, ERRATA 13):

- **follower** (player K against a fixed ``L``): from a stabilizing warm start,
  ``M <- M - eta_i N_hat_K`` with ``eta_i = 1/(2 lmax(E_hat))`` (Theorem 6.1,
  ``follower="natural-gradient"``) or ``M <- M - E_hat^{-1} U_hat`` (Hewer,
  ``follower="quasi-newton"``), until its estimated distance to the best response, relative
  to the pair, is at most ``follower_tol``:
  ``||E_hat^{-1} U_hat|| <= follower_tol ||(M - E_hat^{-1} U_hat, L)||`` (Hewer's next iterate is
  the best response up to second order);
- **leader** at the follower's answer: ``L <- L + 2 eta V_hat`` with
  ``eta = 1/(2 lmax(O_hat))`` (Algorithm 1, ``update="natural-gradient"``) or
  ``L <- L + O_hat^{-1} V_hat`` (Algorithm 2, ``update="quasi-newton"``), until the estimated
  distance of the pair to the equilibrium, relative to the equilibrium, is at most ``tol``, and
  so is the leader's own: ``||(dK, dL)|| <= tol ||(K + dK, L + dL)||`` and ``||dL|| <= tol
  ||L + dL||`` (an ``L`` below 1e-3 of the pair is measured against that) with
  ``G_hat [dK; dL] = -[U_hat; V_hat]``, the Newton step of the saddle point (``G`` the estimated
  action Hessian). Near ``L*`` the
  natural gradient is ``-2 O*(L - L*)`` to first order (ERRATA 16), so the relative natural
  gradient alone would stop up to ``cond(O*)`` times farther than ``tol``; the curvature
  takes that out, and an ill-conditioned ``O*`` costs iterations (and samples) instead of
  accuracy. The iterates' ``residual`` is this distance.

Discount and cross terms. A game with a discount ``b`` and cross terms ``S1``, ``S2``
(objective ``sum_t b^t (x'Qx + u1'R1u1 - u2'R2u2 + 2x'S1u1 + 2x'S2u2)``) is learned as it is
given: nature simulates its undiscounted dynamics ``x+ = A x - B1 u1 - B2 u2`` and reports
the stage cost with the cross terms; the learner weights what it observes by ``b^t``
(:class:`~lqgame.modelfree.oracles.Oracle`, whose ``discount`` is the game's), so its
certificates and its horizon bias fall like ``(b rho^2)^T`` and "stabilizing" means
``rho(sqrt(b) (A - B1 K - B2 L)) < 1``. The policies are the user's throughout
(``init="zero"`` is zero in the user's inputs), and the estimated natural gradients and
curvatures are those of the user's parametrization (the folded game's, the change of
variables being a shift of the policies). Only the verification with the model, below,
uses the folded game (:meth:`lqgame.LQGame.folded`).

Safety. Every policy the algorithm moves to is first certified from rollouts
(:meth:`Oracle.certify`, inside every estimate); a step whose policy is not
certified, or after which the follower has no certified answer or ``O_hat`` is
not positive definite, is halved (at most :data:`MAX_HALVINGS` times; with exact
quantities the paper's steps never need it, so a halving signals estimation
error and is counted). Perturbed policies that destabilize the simulator are
discarded inside the oracle.

A stabilizing follower policy, when the follower's warm start is not one (or is not
certified within :data:`FIRST_START_MAX_HORIZON` steps), is found
model-free by *discount annealing* (Perdomo et al., 2021) on an auxiliary problem,
as the model-based followers start from an LQR gain with identity weights: the
learner replaces the observed cost by its own ``x'x + u1'u1`` (computed from the
states and actions it sees), so every discounted problem is bounded below even when
the game's cost is indefinite. With costs weighted by ``(b gamma)^t`` (``gamma`` the
annealing's discount on top of the game's ``b``) any policy is stabilizing for small
enough ``gamma``; the discounted problem is solved approximately, ``gamma`` is raised to
``sqrt(gamma / decay)`` (``decay``, about ``b rho^2``, measured from the rollouts of the
current policy) or to 1 once ``decay < 1``, and so on. Its policies stabilize the
discounted systems only; they are not leader-follower iterates.

Verification with the model. The algorithm uses rollouts only. After each
committed step, and for reporting only, the model is used to compute the
*true* value matrix, value and closed-loop eigenvalues of the pair (the
``X``, ``value``, ``spectral_radius`` and ``closed_loop_eigenvalues`` of every
iterate, those of the discounted closed loop ``sqrt(b) (A - B1 K - B2 L)``), and to
verify that every follower and leader iterate is stabilizing; nothing computed with the
model is fed back. A pair the rollouts certified but the model shows is not
stabilizing raises :class:`NotStabilizingError`. ``check=True`` additionally refuses,
before the run and with the model, a leader whose side of Assumption 1 fails.

The loop is :class:`lqgame.loop.LeaderLoop`, the model-based runs' own; :class:`RolloutOracle` answers
its questions from rollouts:

1. :meth:`~RolloutOracle.start` -- the follower's first certified answer at ``L_0``
   (:meth:`~RolloutOracle.certified_response`, by :meth:`~RolloutOracle.anneal` if needed) and
   the start condition ``O_hat_0 > 0``;
2. :meth:`~RolloutOracle.distance` -- the stopping quantity, from the estimates;
3. :meth:`~RolloutOracle.iterate` -- the :class:`ModelFreeIterate` (the model's ``X``, for reporting);
4. :meth:`~RolloutOracle.follower_stop` -- a follower that did not converge stops the run;
5. :meth:`~RolloutOracle.move` -- the leader's step (:data:`LEADER_STEPS`), halved until
   the follower's answer (:meth:`~RolloutOracle.respond`) and ``O_hat`` admit it;
6. :meth:`~RolloutOracle.result` -- the :class:`ModelFreeResult`.

The estimation options are one :class:`~lqgame.modelfree.oracles.EstimationConfig`, given as
:func:`solve`'s ``estimation``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .. import validation
from ..assumption import AssumptionReport, assumption_report
from ..errors import PLAYER_WORDS, AssumptionError, InvalidOptionError, NotStabilizingError
from ..followers import best_response_distance
from ..frame import Frame
from ..game import LQGame
from ..leaders import equilibrium_distance, saddle_newton_step
from ..linalg import eigenvalues, readonly, solve_value_lyapunov, symmetric_eig_extremes
from ..loop import MODEL_FREE, LeaderLoop, LoopOptions, StopRun, loop_options, make_result
from ..monitor import ProgressCallback, counting
from ..policy import as_policy, closed_loop, stage_cost_matrix
from ..results import Iterate, Result, start_kind
from .oracles import (
    DEFAULT_MAX_SAMPLES,
    Estimate,
    EstimationConfig,
    Oracle,
    PolicyNotCertified,
    SampleBudgetExhausted,
)
from .simulator import Simulator

__all__ = [
    "DEFAULT_MAX_SAMPLES",
    "FOLLOWERS",
    "FOLLOWER_STEPS",
    "LEADER_STEPS",
    "UPDATES",
    "FollowerAnswer",
    "ModelFreeIterate",
    "ModelFreeResult",
    "ModelFreeStep",
    "RolloutOracle",
    "solve",
]

#: the leader updates the model-free loop runs: those of the registry that need only ``L``, ``V`` and ``O``
UPDATES = MODEL_FREE.updates
#: the model-free followers (an exact Riccati solve needs the model)
FOLLOWERS = MODEL_FREE.followers
#: step halvings (leader or follower) before a run gives up
MAX_HALVINGS = 12
#: discount-annealing stages before the search for a stabilizing follower gives up
MAX_ANNEALING_STAGES = 60
#: halvings of the discount, from 1, in the search for a first one that certifies the warm start
MAX_DISCOUNT_HALVINGS = 60
#: relative tolerance of the follower's approximate solves at a discount below 1
ANNEALING_TOL = 1e-2
#: a warm start of the follower's response at a new leader policy (``follower_init`` at ``L_0``, then the
#: previous answer) is used as it is only if certified within this horizon (else annealing)
FIRST_START_MAX_HORIZON = 1024


# ----------------------------------------------------------------- records
@dataclass(frozen=True)
class ModelFreeIterate(Iterate):
    """A leader iterate of the model-free loop: an :class:`lqgame.results.Iterate` plus sample counts.

    ``K, L`` are the iterate's policies. ``X, value, closed_loop`` (and its
    spectrum) are computed with the model, for reporting only.
    ``O_min, O_max, natural_gradient_norm, residual`` are the *estimates* the
    algorithm used (``O_hat``, ``||N_hat||``, and the stopping quantity: the estimated
    distance of the pair to the equilibrium relative to it, module docstring).

    Attributes
    ----------
    samples : int
        Simulated transitions spent up to and including this iterate's estimates.
    value_estimate : float
        The leader's estimate ``f_hat`` of the value at this pair (finite horizon).
    horizon : int
        Horizon of this iterate's estimate.
    discarded : int
        Perturbed policies discarded as destabilizing so far.
    halvings : int
        Step halvings the move to this iterate needed (0 when the paper's step was accepted).
    """

    samples: int = 0
    value_estimate: float = 0.0
    horizon: int = 0
    discarded: int = 0
    halvings: int = 0


@dataclass(frozen=True)
class ModelFreeResult(Result):
    """What :func:`solve` returns: an :class:`lqgame.results.Result` with the sample accounting.

    Attributes
    ----------
    samples : int
        Simulated transitions spent in total (the unit of ``max_samples``).
    trajectories : int
        Rollouts simulated in total.
    discarded : int
        Perturbed policies detected as destabilizing and discarded.
    discounts : tuple of float
        The discounts ``gamma`` of the annealing stages, in order (each on top of the game's own
        discount: the stage weights by ``(b gamma)^t``): those that found the first
        stabilizing follower policy, and those of any later leader iterate whose warm
        start was not certified (empty when no annealing was needed).
    estimator : str
    seed : int
    horizon : int
        Final horizon.
    """

    samples: int = 0
    trajectories: int = 0
    discarded: int = 0
    discounts: tuple = ()
    estimator: str = "zeroth-order"
    seed: int = 0
    horizon: int = 0


@dataclass(frozen=True)
class FollowerAnswer:
    """The follower's iterations at one leader policy, from a warm start.

    Attributes
    ----------
    gain : ndarray
        The follower's last policy ``M``.
    estimate : Estimate
        The follower's estimate at ``(M, L)`` (its ``E``, ``U``; ``decay`` in annealing).
    iterations : int
    converged : bool
        Whether ``follower_tol`` was met within ``follower_max_iter`` iterations.
    """

    gain: np.ndarray
    estimate: Estimate
    iterations: int
    converged: bool


@dataclass(frozen=True)
class _Point:
    """A leader policy, the follower's answer there and the leader's estimate at the pair."""

    L: np.ndarray
    answer: FollowerAnswer
    estimate: Estimate

    @property
    def K(self) -> np.ndarray:
        return self.answer.gain


class _Failed(Exception):
    """A follower or leader step that the safety rules reject (internal)."""


# ----------------------------------------------------------------- the step formulas
@dataclass(frozen=True)
class ModelFreeStep:
    """One model-free step formula: a direction and a default step from an :class:`Estimate`.

    Attributes
    ----------
    direction : callable
        ``direction(estimate) -> ndarray``.
    default_step : callable
        ``default_step(estimate) -> eta``.
    step_rule : str
        The default step in words, as a result's ``step_rule`` reports it (leader steps).
    """

    direction: Callable[[Estimate], np.ndarray]
    default_step: Callable[[Estimate], float]
    step_rule: str = ""


def _largest_eigenvalue(M: np.ndarray) -> float:
    return symmetric_eig_extremes(M)[1]


#: the leader's steps ``L <- L + 2 eta d`` (``V_hat = N_hat/2``); quasi-Newton uses ``numpy.linalg.solve``
LEADER_STEPS: dict[str, ModelFreeStep] = {
    "natural-gradient": ModelFreeStep(
        direction=lambda est: 0.5 * est.natural_gradient,
        default_step=lambda est: 1.0 / (2.0 * _largest_eigenvalue(est.O)),
        step_rule="default eta_j = 1/(2 lambda_max(O_hat_j)), halved if not certified",
    ),
    "quasi-newton": ModelFreeStep(
        direction=lambda est: np.linalg.solve(est.O, 0.5 * est.natural_gradient),
        default_step=lambda est: 0.5,
        step_rule="default eta = 1/2, halved if not certified",
    ),
}

#: the follower's steps ``M <- M - eta d``: Theorem 6.1's natural gradient, or Hewer's ``E_hat^{-1} U_hat``
FOLLOWER_STEPS: dict[str, ModelFreeStep] = {
    "natural-gradient": ModelFreeStep(
        direction=lambda est: est.natural_gradient,
        default_step=lambda est: 1.0 / (2.0 * _largest_eigenvalue(est.E)),
    ),
    "quasi-newton": ModelFreeStep(
        direction=lambda est: np.linalg.solve(est.E, 0.5 * est.natural_gradient),
        default_step=lambda est: 1.0,
    ),
}


def _follower_distance(est: Estimate, M: np.ndarray, L: np.ndarray) -> float:
    """The follower's estimated distance to its best response (:func:`lqgame.followers.best_response_distance`
    from the estimates ``E_hat`` and ``U_hat = N_hat / 2``)."""
    return best_response_distance(est.E, 0.5 * est.natural_gradient, M, L)


def _equilibrium_distance(leader: Estimate, follower: Estimate, K: np.ndarray, L: np.ndarray) -> float:
    """The estimated distance of the pair ``(K, L)`` to the equilibrium (:func:`lqgame.leaders.
    equilibrium_distance`), from the estimated action Hessian ``G``, ``O`` and ``V`` of ``leader`` and the
    ``U`` of ``follower`` (its estimate at the pair): the policies are the user's, so the pair is measured
    as it is."""
    m1 = leader.m1
    G = leader.G
    U, V = 0.5 * follower.natural_gradient, 0.5 * leader.natural_gradient
    step = saddle_newton_step(G[:m1, :m1], G[:m1, m1:], G[m1:, :m1], leader.O, U, V)
    if step is None:
        return np.inf
    dK, dL = step
    return equilibrium_distance(dK, dL, K + dK, L + dL)


# ----------------------------------------------------------------- the oracle
def _start_policy(value, shape: tuple[int, int], name: str, who: str) -> np.ndarray:
    """``"zero"`` or an array of ``shape``: a starting policy."""
    if isinstance(value, str):
        if value == "zero":
            return np.zeros(shape)
        raise InvalidOptionError(f"{name}: expected 'zero' or an array of shape {shape}; found {value!r}")
    return as_policy(value, shape, name, who)


# ----------------------------------------------------------------- the loop
class RolloutOracle:
    """The rollouts' answers for one model-free run on ``game`` (see the module docstring), an oracle of
    the leader-follower loop (:class:`lqgame.loop.LeaderLoop`).

    Parameters
    ----------
    game : LQGame
        The game, in the user's coordinates; used for verification and reporting only.
    oracle : Oracle
        The rollouts' estimator on ``game`` (the loop works on its mirrored view when K leads); its
        ``discount`` must be the game's (:class:`InvalidOptionError` otherwise).
    options : LoopOptions
    report : AssumptionReport, optional
        Attached to the result.
    seed : int
        The seed the result reports.
    """

    def __init__(
        self,
        game: LQGame,
        oracle: Oracle,
        options: LoopOptions,
        report: AssumptionReport | None = None,
        seed: int = 0,
    ):
        if oracle.discount != game.discount:
            raise InvalidOptionError(
                f"oracle: expected the game's discount {game.discount!r} as the objective's; found "
                f"{oracle.discount!r}"
            )
        self.options, self.report, self.seed = options, report, seed
        self.mirror = options.leader == "K"
        self.work = oracle.mirrored() if self.mirror else oracle
        # the user's game (policies in its coordinates); the model's quantities come from its folded form
        self.work_game = game.mirrored() if self.mirror else game
        # what the follower's curvature E and its problem's solution are called, in the user's game
        words = PLAYER_WORDS[Frame(game, options.leader).user_player(1)]
        self.curvature, self.optimum = words.curvature, words.optimum
        n, m1, m2 = self.work.simulator.n, self.work.simulator.m1, self.work.simulator.m2
        # the learner's own cost x'x + u1'u1 while it searches a stabilizing policy: an LQR problem on the
        # follower's system, bounded below at every discount (the game's cost, maybe indefinite, need not be)
        self.surrogate_cost = (np.eye(n), np.eye(m1), np.zeros((m2, m2)))
        self.discounts: list[float] = []
        self.iterates = 0

    # ---------------------------------------------------------------- the model (reporting only)
    def verify(self, K: np.ndarray, L: np.ndarray, what: str) -> np.ndarray:
        """The eigenvalues of ``sqrt(b) (A - B1 K - B2 L)``; :class:`NotStabilizingError` unless all below 1.

        The discounted closed loop of the user's pair (``b`` the game's discount; the folded
        game's ``A~ - B1~ K~ - B2~ L~``, :func:`lqgame.policy.closed_loop`).
        """
        eig = eigenvalues(closed_loop(self.work_game, K, L))
        rho = float(np.max(np.abs(eig)))
        if not rho < 1.0:
            loop = "A - B1 K - B2 L" if self.work_game.discount == 1.0 else "sqrt(b) (A - B1 K - B2 L)"
            raise NotStabilizingError(
                f"{what}: the rollouts certified a policy pair that the model shows is not stabilizing "
                f"(spectral radius of {loop} {rho:.6g}); a smaller tail_tol or a larger max_horizon "
                "certifies more strictly"
            )
        return eig

    # ---------------------------------------------------------------- the follower
    def respond(
        self,
        L: np.ndarray,
        M: np.ndarray,
        tol: float,
        *,
        discount: float = 1.0,
        stage_cost: tuple | None = None,
        start_max_horizon: int | None = None,
    ) -> FollowerAnswer:
        """The follower's iterations at ``L`` from the warm start ``M`` until its residual is at most ``tol``.

        Raises :class:`PolicyNotCertified` if the warm start is not certified (within
        ``start_max_horizon`` steps, when given; the later iterates may use ``max_horizon``),
        and ``_Failed`` if ``E_hat`` is not positive definite or no step is certified.
        """
        with self.work.capped_horizon(start_max_horizon):
            est = self.work.estimate(M, L, "K", discount=discount, stage_cost=stage_cost)
        i = 0
        while True:
            E_min = symmetric_eig_extremes(est.E)[0]
            if not E_min > 0:
                raise _Failed(
                    f"the estimated follower curvature {self.curvature} is not positive definite (smallest "
                    f"eigenvalue {E_min:.3g}): the follower's problem has no {self.optimum} here"
                )
            if discount == 1.0 and stage_cost is None:
                self.verify(M, L, f"follower iterate {i}")
            if _follower_distance(est, M, L) <= tol:
                return FollowerAnswer(gain=M, estimate=est, iterations=i, converged=True)
            if i >= self.options.follower_max_iter:
                return FollowerAnswer(gain=M, estimate=est, iterations=i, converged=False)
            M, est = self.follower_step(L, M, est, i, discount, stage_cost)
            i += 1

    def follower_step(
        self, L, M, est: Estimate, i: int, discount: float, stage_cost
    ) -> tuple[np.ndarray, Estimate]:
        """The follower's step from iterate ``i`` (:data:`FOLLOWER_STEPS`), halved until certified.

        ``_Failed`` when no halving is certified. The iterate ``M`` was certified, so it is at the
        edge of what the rollouts certify; from rollouts alone that edge is the boundary of the
        stabilizing set (the follower's problem has no stabilizing solution) or the horizon
        (its best response decays too slowly to certify within ``max_horizon``), and the
        message says both, with the last refusal.
        """
        rule = FOLLOWER_STEPS[self.options.follower]
        direction, eta = rule.direction(est), rule.default_step(est)
        for _ in range(MAX_HALVINGS + 1):
            M_new = M - eta * direction
            try:
                return M_new, self.work.estimate(M_new, L, "K", discount=discount, stage_cost=stage_cost)
            except PolicyNotCertified as exc:
                why, last, eta = str(exc), eta, eta * 0.5
        raise _Failed(
            f"no step of the follower from its iterate {i}, down to eta={last:.3g} on its "
            f"{self.options.follower} step, is certified as stabilizing (the last: {why}); its iterates "
            f"are at the edge of what these rollouts certify, and the follower's problem at this leader "
            f"policy may have no stabilizing solution, or a best response whose closed loop decays too "
            f"slowly to be certified within max_horizon={self.work.max_horizon} steps (a larger "
            f"max_horizon certifies slower decays)"
        )

    def certified_response(self, L: np.ndarray, M: np.ndarray) -> FollowerAnswer:
        """The follower's certified answer at leader policy ``L`` from warm start ``M`` (or :meth:`anneal`'s).

        The warm start is used directly only if rollouts certify it within
        :data:`FIRST_START_MAX_HORIZON` steps: a start that is stable but barely would
        otherwise spend the budget on its first best response; annealing finds a
        well-damped start instead.
        """
        try:
            return self.respond(L, M, self.options.follower_tol, start_max_horizon=FIRST_START_MAX_HORIZON)
        except PolicyNotCertified:
            pass
        return self.anneal(L, M)

    def first_discount(self, L: np.ndarray, M: np.ndarray) -> float:
        """The largest ``gamma = 2^-i`` whose discounted rollouts certify ``(M, L)`` at the horizon now."""
        gamma = 1.0
        for _ in range(MAX_DISCOUNT_HALVINGS):
            gamma *= 0.5
            try:
                self.work.certify(M, L, discount=gamma, grow=False)
                return gamma
            except PolicyNotCertified:
                continue
        raise _Failed("no discount certifies the follower's warm start")

    def raised_discount(self, gamma: float, decay: float) -> float:
        """The next discount, ``sqrt(gamma / decay)`` (1 once ``decay < 1``); ``_Failed`` if it stalls."""
        work = self.work
        new = 1.0 if decay < 1.0 else min(1.0, float(np.sqrt(gamma / decay)))
        # the discounted energy factor new * decay must still decay to tail_tol within max_horizon
        certifiable = work.tail_tol ** (1.0 / work.max_horizon)
        if new <= gamma * (1 + 1e-12) or (new < 1.0 and new * decay > certifiable):
            raise _Failed(
                f"discount annealing stalled at discount {gamma:.6g}: the best policy found there still lets "
                f"the state energy grow by {decay:.6g} per step, and a larger discount would need horizons "
                f"beyond max_horizon={work.max_horizon}; the follower's problem appears to have no "
                f"stabilizing solution at this leader policy"
            )
        return new

    def anneal(self, L: np.ndarray, M: np.ndarray) -> FollowerAnswer:
        """Discount annealing on the learner's own cost (module docstring), then the answer at discount 1."""
        saved = self.work.horizon
        gamma = self.first_discount(L, M)
        for _ in range(MAX_ANNEALING_STAGES):
            self.discounts.append(gamma)
            stage = self.respond(L, M, ANNEALING_TOL, discount=gamma, stage_cost=self.surrogate_cost)
            M = stage.gain
            gamma = self.raised_discount(gamma, stage.estimate.decay)
            if gamma == 1.0:
                # the annealing's horizon served discounted problems: start over from the saved one
                self.work.reset_horizon(saved)
                try:
                    return self.respond(L, M, self.options.follower_tol)
                except PolicyNotCertified:
                    # the energy decay misjudged the margin: keep annealing just below 1
                    gamma = float(np.sqrt(self.discounts[-1]))
        raise _Failed(f"discount annealing did not reach discount 1 in {MAX_ANNEALING_STAGES} stages")

    # ---------------------------------------------------------------- the leader
    def evaluate(self, L: np.ndarray, K_warm: np.ndarray) -> _Point:
        """The follower's answer at ``L`` and the leader's estimate; ``_Failed`` unless ``O_hat > 0``."""
        answer = self.certified_response(L, K_warm)
        est = self.work.estimate(answer.gain, L, "L")
        O_min = symmetric_eig_extremes(est.O)[0]
        if answer.converged and not O_min > 0:
            raise _Failed(f"the estimated O is not positive definite (smallest eigenvalue {O_min:.3g})")
        return _Point(L=L, answer=answer, estimate=est)

    def start(self, L0: np.ndarray, M0: np.ndarray) -> _Point:
        """The point at ``L_0``; :class:`AssumptionError` unless the rollouts show it admissible."""
        try:
            answer = self.certified_response(L0, M0)
            est = self.work.estimate(answer.gain, L0, "L")
        except (_Failed, PolicyNotCertified) as exc:
            raise AssumptionError(f"the rollouts do not certify the start as admissible: {exc}") from None
        O_min = symmetric_eig_extremes(est.O)[0]
        if not O_min > 0:
            raise AssumptionError(
                f"the start is not admissible: the estimated O_0 is not positive definite (smallest "
                f"eigenvalue {O_min:.3g})"
            )
        return _Point(L=L0, answer=answer, estimate=est)

    # ---------------------------------------------------------------- the loop's questions
    def settle(self, point: _Point, j: int, residual: float) -> _Point:
        return point

    def distance(self, point: _Point) -> float:
        """The stopping quantity from the estimates (:func:`_equilibrium_distance`)."""
        return _equilibrium_distance(point.estimate, point.answer.estimate, point.K, point.L)

    def follower_stop(self, point: _Point, j: int) -> str | None:
        if point.answer.converged:
            return None
        # the follower converges linearly (the natural-gradient one at a rate 1 - O(1/cond(E))): a cap
        # reached means an ill-conditioned follower's problem, or a tolerance below the estimators' floor
        opts = self.options
        reached = _follower_distance(point.answer.estimate, point.K, point.L)
        return (
            f"the follower did not reach follower_tol={opts.follower_tol:.3g} within "
            f"follower_max_iter={opts.follower_max_iter} iterations at leader iteration {j} (its "
            f"estimated distance to its best response is {reached:.3g}; the natural-gradient follower "
            f"needs more iterations where its curvature {self.curvature} is ill-conditioned, and a "
            f"tolerance below the estimators' floor cannot be met)"
        )

    def rule_stop(self, point: _Point, j: int) -> None:
        return None

    def floor(self, point: _Point) -> None:
        """No floor test: it would read the model's values, and nothing from the model is fed back."""
        return None

    def default_step(self, point: _Point) -> float:
        return LEADER_STEPS[self.options.update].default_step(point.estimate)

    def spent(self) -> str:
        return f" and {self.work.transitions} simulated transitions"

    def move(self, point: _Point, j: int, eta: float, residual: float) -> tuple[_Point, float, int]:
        """The leader's step from iterate ``j`` (:data:`LEADER_STEPS`), halved while refused.

        :class:`~lqgame.loop.StopRun` when no halving is admissible or the sample budget runs out.
        """
        direction = LEADER_STEPS[self.options.update].direction(point.estimate)
        try:
            for halvings in range(MAX_HALVINGS + 1):
                try:
                    return self.evaluate(point.L + 2.0 * eta * direction, point.K), eta, halvings
                except (_Failed, PolicyNotCertified) as exc:
                    why = str(exc)
                last, eta = eta, eta * 0.5
        except SampleBudgetExhausted as exc:
            raise StopRun(f"{exc} (after {j} leader iterations)") from None
        raise StopRun(
            f"leader iteration {j + 1}: no step down to eta={last:.3g} was admissible from the rollouts "
            f"({why})"
        )

    # ---------------------------------------------------------------- records
    def iterate(
        self, point: _Point, j: int, eta: float | None, residual: float, halvings: int
    ) -> ModelFreeIterate:
        """The iterate (the model's ``X``, value and spectrum; the estimates the loop used)."""
        K, L, est, g = point.K, point.L, point.estimate, self.work_game
        eig = self.verify(K, L, f"leader iterate {j}")
        # the model (reporting only): the folded game's closed loop and value equation, the user's pair
        A_cl = closed_loop(g, K, L)
        X = solve_value_lyapunov(A_cl, stage_cost_matrix(g, K, L))
        value = float(np.sum(X * g.Sigma))
        O_min, O_max = symmetric_eig_extremes(est.O)
        Kg, Lg, Xg, vg, fh = (L, K, -X, -value, -est.cost) if self.mirror else (K, L, X, value, est.cost)
        return ModelFreeIterate(
            index=j,
            K=readonly(Kg),
            L=readonly(Lg),
            X=readonly(Xg),
            value=vg,
            closed_loop=readonly(A_cl),
            O_min=O_min,
            O_max=O_max,
            natural_gradient_norm=float(np.linalg.norm(est.natural_gradient)),
            residual=float(residual),
            step=None if eta is None else float(eta),
            follower_iterations=int(point.answer.iterations),
            samples=self.work.transitions,
            value_estimate=float(fh),
            horizon=est.horizon,
            discarded=self.work.discarded,
            halvings=int(halvings),
            known_eigenvalues=eig,
        )

    def result(self, history: tuple, converged: bool, reason: str) -> ModelFreeResult:
        """The run's :class:`ModelFreeResult`, from the last recorded iterate, with the sample accounting."""
        opts, work = self.options, self.work
        return make_result(
            ModelFreeResult,
            history,
            converged,
            reason,
            opts,
            self.report,
            step_rule=LEADER_STEPS[opts.update].step_rule if opts.step is None else opts.step_rule,
            samples=work.transitions,
            trajectories=work.trajectories,
            discarded=work.discarded,
            discounts=tuple(self.discounts),
            estimator=work.estimator,
            seed=self.seed,
            horizon=work.horizon,
        )


def solve(
    game: LQGame,
    *,
    seed: int = 0,
    leader: str = "L",
    update: str = "natural-gradient",
    follower: str = "natural-gradient",
    step: float | None = None,
    tol: float = 1e-3,
    max_iter: int = MODEL_FREE.defaults["max_iter"],
    init: str | Sequence | np.ndarray = "zero",
    check: bool = True,
    callback: Callable[[ModelFreeIterate], None] | None = None,
    progress: ProgressCallback | None = None,
    follower_tol: float | None = None,
    follower_max_iter: int = MODEL_FREE.defaults["follower_max_iter"],
    follower_init: str | Sequence | np.ndarray = "zero",
    estimation: EstimationConfig | None = None,
) -> ModelFreeResult:
    """Run the leader-follower policy iteration from simulated rollouts only.

    Parameters
    ----------
    game : LQGame
        The game to simulate, with its discount and cross terms if it has them (module
        docstring). The algorithm sees it only through a
        :class:`~lqgame.modelfree.simulator.Simulator` and its discount; the model is used
        for reporting and verification only (module docstring).
    seed : int
        Seeds nature's initial states and the learner's perturbation directions
        (two streams spawned from ``numpy.random.SeedSequence(seed)``); the same
        seed gives the same result bit for bit.
    leader : {"L", "K"}
        Who leads (``"K"`` runs on the mirrored simulator).
    update : {"natural-gradient", "quasi-newton"}
        Algorithm 1 (step ``1/(2 lmax(O_hat))``) or Algorithm 2 (step ``1/2``), or their K mirrors:
        the updates of :data:`lqgame.leaders.LEADER_UPDATES` marked ``model_free``.
    follower : {"natural-gradient", "quasi-newton"}
        Theorem 6.1's natural-gradient follower or Hewer's iteration, from estimates.
    step : float, optional
        A fixed leader step ``eta`` instead of the default.
    tol : float
        Relative tolerance on the estimated distance of the policy pair to the equilibrium,
        ``||(K, L) - (K*, L*)||_F / ||(K*, L*)||_F`` from the estimated curvature (module
        docstring): the run converges when this estimate is at most ``tol``, whatever
        ``cond(O*)``; an ill-conditioned game needs more iterations and samples, and where
        ``max_iter`` or ``max_samples`` runs out first the run returns ``converged=False`` and
        says so. Below the estimators' floor a run cannot converge (documentation page
        *Model-free estimators*).
    max_iter : int
        Maximum number of leader updates (500, fewer than :func:`lqgame.solve`'s 10000: each costs
        rollouts, and the estimates' floor is met in tens of iterations).
    init : "zero" or array_like
        The leader's initial policy.
    check : bool
        If True (default, as in :func:`lqgame.solve`), refuse with the model (before the run) a leader
        whose side of Assumption 1 fails, and attach the report; with False the run uses no model at all
        until it reports.
    callback : callable, optional
        Called with every :class:`ModelFreeIterate`.
    progress : callable, optional
        Called with a :class:`lqgame.monitor.Progress` when the run starts and after every leader
        iterate (the estimated distance to the equilibrium as its status); off (``None``) by default.
    follower_tol : float, optional
        Tolerance of the follower on its estimated distance to its best response, relative to
        the pair (default ``tol / 10``).
    follower_max_iter : int
        Iteration cap of the follower per leader iterate.
    follower_init : "zero" or array_like
        The follower's first warm start; if the rollouts do not certify it as
        stabilizing within :data:`FIRST_START_MAX_HORIZON` steps (unstable, or
        stable but so barely that its best response would need very long
        rollouts), a well-damped stabilizing one is found by discount annealing.
    estimation : EstimationConfig, optional
        The estimation options (default ``EstimationConfig()``, whose attributes document each option
        and its default: the estimator, the horizon, the smoothing radius, the states and directions per
        estimate, the exploration, the certificate ``tail_tol``, the sample budget ``max_samples``, and the
        zeroth-order estimator's variance reductions).

    Returns
    -------
    ModelFreeResult
        A :class:`lqgame.results.Result` whose history holds :class:`ModelFreeIterate`.

    Raises
    ------
    InvalidOptionError
        An unknown or out-of-range option, or one the model-free loop does not take.
    AssumptionError
        The start is not admissible as far as the rollouts show: no certified
        stabilizing follower answer at the initial leader policy (even after
        annealing; also where its best response decays too slowly to be certified
        within ``max_horizon``, which the message then says), the follower's curvature
        ``E_hat`` or the leader's ``O_hat`` not positive definite there; with
        ``check=True``, Assumption 1 fails for this leader.
    NotStabilizingError
        The model shows that a certified iterate is not stabilizing (carries the history).
    SampleBudgetExhausted
        The budget ran out before the first leader iterate.

    Examples
    --------
    >>> import numpy as np
    >>> from lqgame import LQGame, solve_gare
    >>> from lqgame import modelfree
    >>> g = LQGame(A=[[0.9]], B1=[[1.0]], B2=[[0.5]], Q=[[1.0]], R1=[[1.0]], R2=[[4.0]])
    >>> r = modelfree.solve(g, seed=1)
    >>> star = solve_gare(g)
    >>> r.converged, bool(np.linalg.norm(r.X - star.X) / np.linalg.norm(star.X) < 1e-2)
    (True, True)
    >>> q = modelfree.solve(g, seed=1, estimation=modelfree.EstimationConfig(estimator="q-function"))
    >>> q.converged, q.estimator
    (True, 'q-function')
    """
    validation.instance("game", game, LQGame, "an LQGame")
    seed = validation.seed("seed", seed)
    options = loop_options(
        MODEL_FREE,
        leader=leader,
        update=update,
        follower=follower,
        step=step,
        tol=tol,
        max_iter=max_iter,
        follower_tol=follower_tol,
        follower_max_iter=follower_max_iter,
    )
    if options.follower_tol is None:  # the follower's estimates need a margin, not tol / 100
        options = dataclasses.replace(options, follower_tol=options.tol / 10.0)
    config = EstimationConfig() if estimation is None else estimation
    validation.instance("estimation", config, EstimationConfig, "an EstimationConfig")
    callback = validation.callback("callback", callback)
    progress = validation.callback("progress", progress)
    mirror = options.leader == "K"
    m_leader, m_follower = (game.m1, game.m2) if mirror else (game.m2, game.m1)
    L0 = _start_policy(init, (m_leader, game.n), "init", f"{options.leader}-leader")
    M0 = _start_policy(
        follower_init, (m_follower, game.n), "follower_init", f"{'L' if mirror else 'K'}-follower"
    )
    report = None
    if check:
        report = assumption_report(game)
        report.require(options.leader)
    nature_seq, learner_seq = np.random.SeedSequence(seed).spawn(2)
    # nature simulates the game as given; the learner weights what it observes by the game's discount
    estimator = config.oracle(
        Simulator(game, seed=nature_seq), np.random.default_rng(learner_seq), discount=game.discount
    )
    oracle = RolloutOracle(game, estimator, options, report=report, seed=seed)
    observe = counting(
        progress, f"model-free {options.leader}-leader iterations", options.max_iter, callback,
        lambda it: f"estimated distance {it.residual:.3g}",
    )  # fmt: skip
    return dataclasses.replace(LeaderLoop(oracle, options, observe).run(L0, M0), init=start_kind(init))
