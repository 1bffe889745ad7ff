"""Recognizing a rounding floor: when an iteration's stopping quantity can go no lower.

A relative residual cannot fall below what rounding lets its computation resolve. When a
user asks for a tolerance below that floor, an iteration would otherwise run to its
``max_iter`` making no progress. :class:`FloorDetector` watches the iterates and says when
the floor has been reached, from three observations over the last :data:`WINDOW` iterations:

1. the residual has stopped falling: the median of the window's last half is not below half
   the median of its first half (no progress in the quantity; medians, because a residual at
   its floor jitters over a factor of 2 or 3);
2. the value ``f`` has changed by no more than what rounding resolves in it (16 times
   :func:`lqgame.linalg.trace_rounding`) at every step of the window;
3. the policy has not drifted: ``||P_j - P_{j-W}||_F <= (1/2) sum_i ||P_i - P_{i-1}||_F`` over the
   window (the steps point every which way, as rounding noise does, instead of adding up).

Each guards against a different false alarm. A converging iteration, however slow, fails the
third: its steps point the same way, so ``W`` of them add up to several times the largest
(measured on the bundled games, from about 7.9 times upwards), and the policy is watched
rather than ``X`` because ``X`` is second order in the policy's error and settles long
before the residual does. A zig-zagging one (a gradient method in a narrow valley, a
quasi-Newton step beyond the Newton step) passes the third but fails the second: its value
still moves by much more than rounding. At a floor all three hold. The detector never
decides convergence: a run it stops reports ``converged=False`` and the floor it reached.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

import numpy as np

from .linalg import frobenius

__all__ = ["FloorDetector", "WINDOW"]

#: iterations over which the residual must have stopped decreasing and the policy stopped drifting
WINDOW = 10
#: a decrease counts as progress when the window's later residuals fall below this fraction of its earlier
PROGRESS = 0.5
#: at a floor the policy's drift over the window is at most this fraction of the sum of its steps
DRIFT = 0.5
#: ... and every change of the value is at most this many times its rounding allowance
VALUE_ROUNDING = 16.0


class FloorDetector:
    """Watches ``(residual, policy)`` pairs; :meth:`update` says when the residual is at its floor.

    Examples
    --------
    >>> import numpy as np
    >>> d = FloorDetector()
    >>> rng = np.random.default_rng(0)
    >>> jitter = [(1e-8 * (1 + 0.1 * rng.random()), 1e-12 * rng.standard_normal((1, 2))) for _ in range(20)]
    >>> hits = [d.update(r, P, value=1.0, rounding=1e-14) for r, P in jitter]
    >>> hits.index(True)
    10
    """

    def __init__(self, window: int = WINDOW):
        self.window = window
        self.best = np.inf
        self.count = 0
        self.residuals: deque = deque(maxlen=window + 1)
        self.policies: deque = deque(maxlen=window + 1)
        self.steps: deque = deque(maxlen=window)
        self.value_moves: deque = deque(maxlen=window)  # |f_i - f_{i-1}| / (its rounding allowance)
        self.value: float | None = None
        self.residual_rounding: float | None = None  # the bound a stop at it needed

    def update(
        self,
        residual: float,
        policy: np.ndarray,
        value: float,
        rounding: float,
        residual_rounding: Callable[[], float] | None = None,
    ) -> bool:
        """Record one iterate; True when the residual has reached its rounding floor.

        ``rounding`` is what rounding can change in ``value`` (e.g. ``trace_rounding(X, Sigma)``).
        ``residual_rounding``, when given, bounds what rounding can change in the residual itself (e.g.
        :func:`lqgame.leaders.distance_rounding`): where the value moves by more than ``rounding`` allows
        but every residual of the window is within that bound, the second observation holds too (the
        residual is all rounding, whatever the value does). It is asked for only then.
        """
        self.count += 1
        if self.policies:
            self.steps.append(frobenius(policy - self.policies[-1]))
            self.value_moves.append(abs(value - self.value) / max(rounding, np.finfo(float).tiny))
        self.policies.append(np.array(policy, dtype=float))
        self.value = value
        self.residuals.append(residual)
        self.best = min(self.best, residual)
        if len(self.policies) <= self.window:
            return False
        r = sorted_halves(self.residuals)
        if r[1] < PROGRESS * r[0]:
            return False
        drift = frobenius(self.policies[-1] - self.policies[0])
        if drift > DRIFT * sum(self.steps):
            return False
        if max(self.value_moves) <= VALUE_ROUNDING:
            return True
        return residual_rounding is not None and self._within(residual_rounding())

    def _within(self, rounding: float) -> bool:
        """Every residual of the window at most ``rounding`` (recorded for :meth:`reason`)."""
        if not max(self.residuals) <= rounding:
            return False
        self.residual_rounding = rounding
        return True

    def reason(self, what: str, tol: float) -> str:
        """The words of a stop at the floor: ``what`` names the quantity."""
        terms = (
            ""
            if self.residual_rounding is None
            else f": every one of them within its rounding {self.residual_rounding:.2g}, from the terms "
            f"its products sum"
        )
        return (
            f"{what} stopped decreasing at {self.best:.3g} > tol {tol:.3g}: no progress in the last "
            f"{self.window} iterations while the policy only jittered (the rounding floor of this "
            f"problem{terms}; a tolerance above it can be met)"
        )


def sorted_halves(values) -> tuple[float, float]:
    """The medians of the first and the last half of ``values`` (the middle one left out when odd)."""
    v = list(values)
    h = len(v) // 2
    return float(np.median(v[:h])), float(np.median(v[-h:]))
