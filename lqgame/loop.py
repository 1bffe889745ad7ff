"""The leader-follower loop, one skeleton for every run: :class:`LeaderLoop` over an oracle.

At each leader iteration ``j`` the follower answers the leader's policy with its best response, the
leader's quantities at that pair are formed (``V``, ``O`` and the action Hessian), the iterate is
recorded, and the leader updates. Where those quantities come from is the *oracle*'s business: exact
ones from the model (:class:`lqgame.oracles.ExactOracle`), or estimates from rollouts
(:class:`lqgame.modelfree.solve.RolloutOracle`), each with its certificates. The loop itself is the
same for both:

1. :meth:`Oracle.start` -- the follower's answer at ``P_0`` and the start conditions;
2. :meth:`Oracle.settle` -- an inexact follower solved on to what the next decision needs;
3. the stopping quantity, :meth:`Oracle.distance`: the estimated distance of the pair to the
   equilibrium relative to it, from the saddle point's Newton step
   (:func:`lqgame.leaders.equilibrium_distance`), for every update rule and both modes;
4. :meth:`LeaderLoop.record` -- the :class:`~lqgame.results.Iterate`, given to the callback;
5. :meth:`LeaderLoop.stop` -- converged (the distance at most ``tol``), a follower that did not
   converge, the update's own stationary point, the rounding floor, or ``max_iter``;
6. :meth:`Oracle.move` -- the update from the rule (or the given ``eta``), with a line search or
   halvings where the mode's rules ask for them;
7. :meth:`Oracle.result` -- the :class:`~lqgame.results.Result`.

The oracle works in a :class:`~lqgame.frame.Frame` (the folded game, mirrored when K leads) and
returns iterates in the user's coordinates. The options are one :class:`LoopOptions`, validated by
:func:`loop_options` for a :class:`Mode` (the choices and defaults each kind of run allows).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from . import validation
from .errors import InvalidOptionError, NotStabilizingError
from .followers import FOLLOWERS, GRADIENT_STEP_RULES
from .leaders import DISTANCE_WORDS, LEADER_UPDATES, LEADERS, UPDATES
from .progress import FloorDetector
from .results import Iterate, Result

__all__ = [
    "Mode",
    "MODEL_BASED",
    "MODEL_FREE",
    "LoopOptions",
    "loop_options",
    "Oracle",
    "StopRun",
    "LeaderLoop",
    "make_result",
    "DEFAULT_MAX_ITER",
    "ADAPTIVE_MAX",
    "ADAPTIVE_RATIO",
]

DEFAULT_MAX_ITER = 10_000
#: ``follower_tol="adaptive"``: the follower's tolerance at the start and its ceiling ...
ADAPTIVE_MAX = 1e-3
#: ... and at leader iterate ``j + 1`` this fraction of the leader's distance at ``j``
ADAPTIVE_RATIO = 0.1


@dataclass(frozen=True)
class Mode:
    """What one kind of run allows and defaults to.

    Attributes
    ----------
    name : str
        ``"model-based"`` or ``"model-free"``.
    updates, followers : tuple of str
        The leader updates and the followers it offers.
    defaults : mapping
        ``update``, ``follower``, ``tol``, ``max_iter`` and ``follower_max_iter`` when not given.
    narrower : mapping
        Why ``update`` or ``follower`` offers fewer choices than the model-based loop (the message of a
        refused choice).
    model_options : bool
        Whether the model-only options (``zeta``, ``follower_step_rule``, ``follower_tol="adaptive"``) apply.
    """

    name: str
    updates: tuple[str, ...]
    followers: tuple[str, ...]
    defaults: Mapping[str, Any]
    narrower: Mapping[str, str] = field(default_factory=dict)
    model_options: bool = True


#: the model-based loop (:func:`lqgame.solve`): every update and follower, to rounding accuracy
MODEL_BASED = Mode(
    "model-based",
    UPDATES,
    FOLLOWERS,
    dict(
        update="quasi-newton",
        follower="exact",
        tol=1e-10,
        max_iter=DEFAULT_MAX_ITER,
        follower_max_iter=10_000,
    ),
)
#: the model-free loop (:func:`lqgame.modelfree.solve`): a tolerance the estimates can meet, and fewer
#: iterations (each costs rollouts)
MODEL_FREE = Mode(
    "model-free",
    tuple(name for name, rule in LEADER_UPDATES.items() if rule.model_free),
    ("natural-gradient", "quasi-newton"),
    dict(
        update="natural-gradient", follower="natural-gradient", tol=1e-3, max_iter=500, follower_max_iter=1000
    ),
    narrower=dict(
        update="the model-free loop has no line-search baselines",
        follower="an exact Riccati solve needs the model",
    ),
    model_options=False,
)


@dataclass(frozen=True)
class LoopOptions:
    """The options of one run of the loop (validated by :func:`loop_options`; see :func:`lqgame.solve`)."""

    leader: str = "L"
    update: str = "quasi-newton"
    follower: str = "exact"
    step: float | None = None
    tol: float = 1e-10
    max_iter: int = DEFAULT_MAX_ITER
    zeta: float | None = None
    follower_tol: float | str | None = None
    follower_max_iter: int = 10_000
    follower_step_rule: str = "backtracking"

    @property
    def adaptive(self) -> bool:
        """An inexact iterative follower (``follower_tol="adaptive"``)."""
        return self.follower_tol == "adaptive" and self.follower != "exact"

    @property
    def final_follower_tol(self) -> float:
        """The follower's tolerance at a reported iterate: ``follower_tol``, or ``max(tol/100, 1e-13)``."""
        if self.follower_tol is None or isinstance(self.follower_tol, str):
            return max(self.tol / 100.0, 1e-13)
        return float(self.follower_tol)

    @property
    def step_rule(self) -> str:
        """How the step is chosen, in words."""
        if self.step is not None:
            return f"fixed eta={float(self.step):.6g}"
        return LEADER_UPDATES[self.update].step_rule


def _choice(mode: Mode, name: str, value, choices: tuple[str, ...]) -> str:
    """:func:`lqgame.validation.choice`, its message completed with why ``mode`` offers no more."""
    try:
        return validation.choice(name, value, choices)
    except InvalidOptionError as exc:
        why = mode.narrower.get(name)
        raise InvalidOptionError(f"{exc} ({why})" if why else str(exc)) from None


def _follower_tol(follower_tol, update: str, mode: Mode):
    """``None``, a positive number, or ``"adaptive"`` for the model-based rules that allow it."""
    if follower_tol is None:
        return None
    if not mode.model_options:
        return validation.positive_number("follower_tol", follower_tol)
    value = validation.one_of_or_number("follower_tol", follower_tol, ("adaptive",))
    if value == "adaptive" and not LEADER_UPDATES[update].inexact_follower:
        allowed = " and ".join(n for n, r in LEADER_UPDATES.items() if r.inexact_follower)
        raise InvalidOptionError(
            f"follower_tol='adaptive' is for the {allowed} updates (their steps need no line search on the "
            f"follower's values); found update={update!r}"
        )
    return value


def _model_only(mode: Mode, zeta, follower_step_rule) -> None:
    """Refuse, by name, an option of the model-based loop given to another mode."""
    for name, value, default in (
        ("zeta", zeta, None),
        ("follower_step_rule", follower_step_rule, "backtracking"),
    ):
        if value != default and not mode.model_options:
            raise InvalidOptionError(f"{name}: the {mode.name} loop takes no {name}; found {name}={value!r}")


def loop_options(
    mode: Mode = MODEL_BASED,
    *,
    leader="L",
    update=None,
    follower=None,
    step=None,
    tol=None,
    max_iter=None,
    zeta=None,
    follower_tol=None,
    follower_max_iter=None,
    follower_step_rule="backtracking",
) -> LoopOptions:
    """Validated :class:`LoopOptions` for a run of ``mode`` (an option not given takes the mode's default).

    Raises
    ------
    InvalidOptionError
        For an unknown or out-of-range option, an option the mode does not take, or an invalid
        combination; the message names the argument, what was expected and what was found.
    """
    d = mode.defaults
    leader = validation.choice("leader", leader, LEADERS)
    update = _choice(mode, "update", d["update"] if update is None else update, mode.updates)
    follower = _choice(mode, "follower", d["follower"] if follower is None else follower, mode.followers)
    _model_only(mode, zeta, follower_step_rule)
    rule = LEADER_UPDATES[update]
    if leader == "K" and rule.k_leader:
        raise InvalidOptionError(rule.k_leader)
    if zeta is not None and not rule.takes_zeta:
        takers = ", ".join(n for n, r in LEADER_UPDATES.items() if r.takes_zeta)
        raise InvalidOptionError(f"zeta: only the {takers} update takes zeta")
    max_iter = d["max_iter"] if max_iter is None else max_iter
    follower_max_iter = d["follower_max_iter"] if follower_max_iter is None else follower_max_iter
    return LoopOptions(
        leader=leader,
        update=update,
        follower=follower,
        step=None if step is None else validation.positive_number("step", step),
        tol=validation.positive_number("tol", d["tol"] if tol is None else tol),
        max_iter=validation.positive_integer("max_iter", max_iter),
        zeta=None if zeta is None else validation.nonnegative_number("zeta", zeta),
        follower_tol=_follower_tol(follower_tol, update, mode),
        follower_max_iter=validation.positive_integer("follower_max_iter", follower_max_iter),
        follower_step_rule=validation.choice("follower_step_rule", follower_step_rule, GRADIENT_STEP_RULES),
    )


def make_result(
    cls: type[Result], history: tuple, converged: bool, reason: str, options: LoopOptions, report, **extra
) -> Result:
    """A run's result of type ``cls`` (:class:`~lqgame.results.Result` or a subclass with ``extra`` fields)
    from its history: the last iterate's policies, value matrix and value, and the run's options."""
    last = history[-1]
    fields = dict(
        K=last.K,
        L=last.L,
        X=last.X,
        value=last.value,
        converged=converged,
        iterations=len(history) - 1,
        reason=reason,
        history=history,
        leader=options.leader,
        update=options.update,
        follower=options.follower,
        step_rule=options.step_rule,
        report=report,
    )
    return cls(**{**fields, **extra})


# ----------------------------------------------------------------- the oracle's interface
class StopRun(Exception):
    """A run that ends at the current iterate with ``converged=False``; the message is the reason
    (no admissible step, a sample budget spent)."""


class Oracle(Protocol):
    """Where a run's quantities come from: the model (:class:`lqgame.oracles.ExactOracle`) or rollouts
    (:class:`lqgame.modelfree.solve.RolloutOracle`). A *point* is the oracle's own record of a leader
    policy, the follower's answer there and the leader's quantities at the pair."""

    def start(self, P0: np.ndarray, F0: np.ndarray | None) -> Any:
        """The point at the leader's ``P_0``; :class:`~lqgame.errors.AssumptionError` unless admissible."""

    def settle(self, point: Any, j: int, residual: float) -> Any:
        """The point with an inexact follower solved on to what the next decision needs (or itself)."""

    def distance(self, point: Any) -> float:
        """The estimated distance of the pair to the equilibrium, relative to it (the stopping quantity)."""

    def follower_stop(self, point: Any, j: int) -> str | None:
        """Why the run must stop because the follower did not converge at ``point``, or None."""

    def rule_stop(self, point: Any, j: int) -> str | None:
        """Why the run stops at the update's own stationary point (not the equilibrium), or None."""

    def floor(self, point: Any) -> tuple | None:
        """``(leader policy, value, the value's rounding[, its rounding from the terms its computation sums,
        a callable])`` for the floor test (:meth:`lqgame.progress.FloorDetector.update`), or None."""

    def default_step(self, point: Any) -> float:
        """The update's default step at ``point``."""

    def move(self, point: Any, j: int, eta: float, residual: float) -> tuple[Any, float, int]:
        """The next point: ``(point, the step that reached it, its halvings)``; :class:`StopRun` to stop, or
        :class:`~lqgame.errors.NotStabilizingError` where the update left the stabilizing set."""

    def iterate(self, point: Any, j: int, eta: float | None, residual: float, halvings: int) -> Iterate:
        """The iterate ``j`` in the user's coordinates."""

    def result(self, history: tuple, converged: bool, reason: str) -> Result:
        """The run's :class:`~lqgame.results.Result`."""

    def spent(self) -> str:
        """What the run has cost so far, in words for its reasons ("" when nothing beyond iterations)."""


# ----------------------------------------------------------------- the loop
class LeaderLoop:
    """One run of the leader-follower loop through ``oracle`` (see the module docstring).

    Parameters
    ----------
    oracle : Oracle
    options : LoopOptions
    callback : callable, optional
        Called with every :class:`~lqgame.results.Iterate` as it is recorded.
    """

    def __init__(
        self, oracle: Oracle, options: LoopOptions, callback: Callable[[Iterate], None] | None = None
    ):
        self.oracle, self.options, self.callback = oracle, options, callback
        self.history: list[Iterate] = []
        self.floor = FloorDetector()

    def record(self, point: Any, j: int, eta: float | None, residual: float, halvings: int) -> None:
        """Append the iterate ``j`` and hand it to the callback."""
        it = self.oracle.iterate(point, j, eta, residual, halvings)
        self.history.append(it)
        if self.callback is not None:
            self.callback(it)

    def stop(self, point: Any, j: int, residual: float) -> tuple[bool, str] | None:
        """``(converged, reason)`` if the run stops at iterate ``j``, else None."""
        opts, oracle = self.options, self.oracle
        failure = oracle.follower_stop(point, j)
        if failure is not None:
            return False, failure
        spent = oracle.spent()
        if residual <= opts.tol:
            return (
                True,
                f"converged: {DISTANCE_WORDS} {residual:.3g} <= tol {opts.tol:.3g} after {j} "
                f"iterations{spent}",
            )
        stationary = oracle.rule_stop(point, j)
        if stationary is not None:
            return False, stationary
        floor = oracle.floor(point)
        if floor is not None and self.floor.update(residual, *floor):
            return False, self.floor.reason(f"the {DISTANCE_WORDS}", opts.tol)
        if j >= opts.max_iter:
            return (
                False,
                f"max_iter={opts.max_iter} reached with {DISTANCE_WORDS} {residual:.3g} > tol {opts.tol:.3g}",
            )
        return None

    def run(self, P0: np.ndarray, F0: np.ndarray | None = None) -> Result:
        """Run from the leader's policy ``P_0`` (and the follower's warm start ``F_0``, if any) to a stop."""
        oracle = self.oracle
        point = oracle.start(P0, F0)
        eta, halvings, j = None, 0, 0
        try:
            while True:
                residual = oracle.distance(point)
                settled = oracle.settle(point, j, residual)
                if settled is not point:
                    point, residual = settled, oracle.distance(settled)
                self.record(point, j, eta, residual, halvings)
                stop = self.stop(point, j, residual)
                if stop is not None:
                    return oracle.result(tuple(self.history), *stop)
                eta = (
                    float(self.options.step) if self.options.step is not None else oracle.default_step(point)
                )
                point, eta, halvings = oracle.move(point, j, eta, residual)
                j += 1
        except StopRun as exc:
            return oracle.result(tuple(self.history), False, str(exc))
        except NotStabilizingError as exc:
            if not exc.history:  # the iterates before the failure, for the caller to inspect
                exc.history = tuple(self.history)
            raise
