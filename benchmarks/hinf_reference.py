"""The game's GARE by scipy's and SLICOT's stacked-R DARE: references for the H-infinity table and benchmark.

The GARE of an :class:`lqgame.LQGame` is the DARE of ``x+ = A x + B v`` with ``B = [-B1, -B2]``,
``v = (u1, u2)``, ``R = blkdiag(R1, -R2)`` (indefinite) and the cross term ``S = [S1, S2]``:

    ``A'XA - X - (A'XB + S)(R + B'XB)^{-1}(B'XA + S') + Q = 0``,  ``v = -F x``,
    ``F = (R + B'XB)^{-1}(B'XA + S')``,

so that lqgame's policies are ``K = -F[:m1]``, ``L = -F[m1:]``. :func:`scipy_gare` solves it with
``scipy.linalg.solve_discrete_are(A, B, Q, R, s=S)``, :func:`slicot_gare` with
``control.dare(A, B, Q, R, S=S, method="slycot")`` (SLICOT's SG02AD). Each returns what the level
test reads from :func:`lqgame.solve_gare` (``X``, ``K``, ``L``, ``residual``) and raises
:class:`lqgame.AssumptionError` when the solver fails or its solution is not a stabilizing one with a
relative residual below ``1e-8`` (lqgame's acceptance rule): with an indefinite ``R`` both can return
a wrong matrix without an error. :func:`searching_with` swaps one of them into the level test, so
that :func:`lqgame.hinf.optimal_level` and :func:`lqgame.hinf.synthesize` run the same search on it.
"""

from __future__ import annotations

import contextlib
import warnings
from types import SimpleNamespace

import numpy as np
import scipy.linalg as sla

import lqgame
import lqgame.hinf.level

#: lqgame's acceptance rule for a Riccati solution (lqgame.riccati.RESIDUAL_RTOL)
RESIDUAL_RTOL = 1e-8


def stacked(game: lqgame.LQGame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(B, R, S)`` of the stacked DARE of ``game`` (module docstring)."""
    B = -np.hstack([game.B1, game.B2])
    R = sla.block_diag(game.R1, -game.R2)
    return B, R, np.hstack([game.S1, game.S2])


def _accepted(game: lqgame.LQGame, X: np.ndarray, who: str) -> SimpleNamespace:
    B, R, S = stacked(game)
    if not np.all(np.isfinite(X)):
        raise lqgame.AssumptionError(f"{who}: non-finite solution")
    X = 0.5 * (X + X.T)
    F = np.linalg.solve(R + B.T @ X @ B, B.T @ X @ game.A + S.T)
    rho = float(np.max(np.abs(np.linalg.eigvals(game.A - B @ F))))
    residual = lqgame.gare_residual(game, X)
    if not (rho < 1.0 and residual <= RESIDUAL_RTOL):
        raise lqgame.AssumptionError(
            f"{who}: not a stabilizing solution (spectral radius {rho:.6g}, relative residual {residual:.3g})"
        )
    m1 = game.m1
    # a direct solve reports no error estimate of its own (lqgame's refinement does: GARESolution.floor)
    return SimpleNamespace(X=X, K=-F[:m1], L=-F[m1:], residual=residual, spectral_radius=rho, floor=None)


def scipy_gare(game: lqgame.LQGame) -> SimpleNamespace:
    """The stabilizing GARE solution by ``scipy.linalg.solve_discrete_are`` (checked)."""
    B, R, S = stacked(game)
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            X = sla.solve_discrete_are(game.A, B, game.Q, R, s=S)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise lqgame.AssumptionError(f"scipy solve_discrete_are failed: {exc}") from None
    return _accepted(game, X, "scipy solve_discrete_are")


def slicot_gare(game: lqgame.LQGame) -> SimpleNamespace:
    """The stabilizing GARE solution by SLICOT's SG02AD, ``control.dare(..., method='slycot')`` (checked)."""
    import control

    B, R, S = stacked(game)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            X, _, _ = control.dare(game.A, B, game.Q, R, S=S, method="slycot")
    except Exception as exc:  # slycot raises its own error types (SlycotArithmeticError, ...)
        raise lqgame.AssumptionError(f"SLICOT SG02AD failed: {type(exc).__name__}: {exc}") from None
    return _accepted(game, np.asarray(X), "SLICOT SG02AD")


SOLVERS = {"scipy": scipy_gare, "slicot": slicot_gare}


@contextlib.contextmanager
def searching_with(solver: str):
    """Within the block, the level test (so ``optimal_level``, ``synthesize``) uses ``solver``'s GARE."""
    real = lqgame.hinf.level.solve_gare
    lqgame.hinf.level.solve_gare = SOLVERS[solver] if solver != "lqgame" else real
    try:
        yield
    finally:
        lqgame.hinf.level.solve_gare = real
