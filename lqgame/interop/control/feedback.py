"""Drop-ins for ``control.dlqr`` and ``control.dlqe``: python-control's call forms, lqgame's certified DARE.

``dlqr`` is the regulator ``u = -K x`` minimizing ``sum_k x'Qx + u'Ru + 2x'Nu`` under
``x+ = A x + B u``: ``S, E, K = dare(A, B, Q, R, N)``. ``dlqe`` is the stationary Kalman predictor
gain ``L`` of ``x+ = A x + G w``, ``y = C x + v`` with noise covariances ``QN`` and ``RN``: the dual
equation ``P, E, L' = dare(A', C', G QN G', RN)``. Both take a discrete-time ``control.StateSpace`` in
place of the system matrices, as python-control's do, and return python-control's three values in
its order (``K, S, E`` and ``L, P, E``); the equation is solved and certified by
:func:`~lqgame.interop.control.riccati.riccati_solution`.

python-control itself is never imported: a ``StateSpace`` is recognized through the
``control`` module already loaded (an object of its classes cannot exist otherwise).
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

from ...errors import count_of
from .errors import ArgumentError, UnsupportedError, control_error
from .riccati import as_control_matrix, checked_shape, riccati_solution

__all__ = ["dlqr", "dlqe"]


def _system(args: tuple, function: str, matrices: tuple[str, ...], continuous: str) -> tuple[list, list]:
    """The system's matrices and the remaining arguments of ``function(*args)``.

    The first argument is a discrete-time ``control.StateSpace`` (its ``A``, ``B`` and, when
    ``matrices`` has three names, ``C``) or the first of the matrices themselves. ``continuous`` is
    the message for a continuous-time system.
    """
    control = sys.modules.get("control")
    first = args[0] if args else None
    if control is not None and isinstance(first, control.LTI):
        dt = first.dt
        if dt is not None and dt is not True and dt == 0:
            raise control_error(
                ArgumentError,
                f"{continuous}: expected a discrete-time system (dt > 0, True or None); found dt = {dt!r}; "
                f"discretize it first, e.g. with control.sample_system(sys, Ts)",
            )
        if not isinstance(first, control.StateSpace):
            raise control_error(
                ArgumentError,
                f"LTI system must be in state space form: expected a control.StateSpace as the first "
                f"argument of {function}; found {type(first).__name__} (convert it with control.ss)",
            )
        names = ("A", "B", "C")[: len(matrices)]
        return [np.array(getattr(first, name), ndmin=2, dtype=float) for name in names], list(args[1:])
    return list(args[: len(matrices)]), list(args[len(matrices) :])


def _weights(function: str, forms: str, rest: list, required: int, optional: int) -> list:
    """The weights after the system: ``required`` of them, then up to ``optional`` more (None if absent)."""
    if len(rest) < required:
        raise control_error(
            ArgumentError,
            f"not enough input arguments: expected {forms}; found {required - len(rest)} argument(s) missing",
        )
    if len(rest) > required + optional:
        raise control_error(
            ArgumentError,
            f"{function}: expected {forms}; found {len(rest) - required - optional} extra arguments",
        )
    return rest + [None] * (required + optional - len(rest))


def _unknown_keywords(function: str, unknown: dict, known: str) -> None:
    if unknown:
        raise control_error(
            ArgumentError, f"unrecognized keywords: {', '.join(sorted(unknown))} ({function} takes {known})"
        )


def _integral_augmented(A: np.ndarray, B: np.ndarray, C_int: Any) -> tuple[np.ndarray, np.ndarray]:
    """``[[A, 0], [C, I]]`` and ``[B; 0]``: the state augmented by integrators ``z+ = z + C x``."""
    n = A.shape[0]
    if not isinstance(C_int, np.ndarray):
        raise control_error(
            ArgumentError,
            f"integral_action: expected an ndarray C of shape (k, {n}) (Integral action must pass an array); "
            f"found {type(C_int).__name__}",
        )
    C_int = as_control_matrix("integral_action", C_int)
    if C_int.shape[1] != n:
        raise control_error(
            ArgumentError,
            f"integral_action: expected shape (k, {n}), one column per state (Integral gain size must match "
            f"system state size); found shape {C_int.shape}",
        )
    k = C_int.shape[0]
    A_aug = np.block([[A, np.zeros((n, k))], [C_int, np.eye(k)]])
    return A_aug, np.vstack([B, np.zeros((k, B.shape[1]))])


def dlqr(*args, method=None, integral_action=None, **unknown):
    """``K, S, E = control.dlqr(...)``: the discrete-time LQR gain, by lqgame's certified DARE.

    Called as ``dlqr(A, B, Q, R[, N])`` or ``dlqr(dsys, Q, R[, N])`` with ``dsys`` a discrete-time
    ``control.StateSpace`` (``dt`` not 0), as python-control 0.10.2's ``dlqr``: ``u = -K x``
    minimizes ``sum_k x'Qx + u'Ru + 2 x'Nu`` under ``x+ = A x + B u``, with
    ``S = A'SA - (A'SB + N)(B'SB + R)^{-1}(B'SA + N') + Q``, ``K = (B'SB + R)^{-1}(B'SA + N')`` and
    ``E`` the eigenvalues of ``A - BK``. ``R`` positive definite is the game whose maximizer cannot
    act; any nonsingular ``R`` is solved (:func:`~lqgame.interop.control.solve_dare`).

    Parameters
    ----------
    *args
        ``A, B, Q, R[, N]`` or ``dsys, Q, R[, N]``.
    method : {None, "scipy", "slycot"}
        As for :func:`~lqgame.interop.control.solve_dare`.
    integral_action : (k, n) ndarray, optional
        Integrators ``z+ = z + C x`` augment the state, as in python-control; ``Q`` is then
        ``(n + k) x (n + k)`` and ``K`` has ``n + k`` columns.

    Returns
    -------
    K : (m, n) ndarray
    S : (n, n) ndarray
    E : (n,) complex ndarray

    Raises
    ------
    ArgumentError, DimensionError, BackendError, NoStabilizingSolutionError
        python-control's ``ControlArgument`` (call form, a continuous-time system, a transfer
        function, unknown keywords, a bad ``integral_action``, a matrix not symmetric),
        ``ControlDimension`` (shapes), ``ControlSlycot``; no certified stabilizing solution.

    Examples
    --------
    >>> K, S, E = dlqr([[1.1]], [[1.0]], [[1.0]], [[1.0]])
    >>> bool(abs(E[0]) < 1), bool(abs(1.1 - K[0, 0] - E[0]) < 1e-14)
    (True, True)
    """
    _unknown_keywords("dlqr", unknown, "method and integral_action")
    forms = "dlqr(A, B, Q, R[, N]) or dlqr(dsys, Q, R[, N])"
    if len(args) < 3:
        raise control_error(ArgumentError, f"not enough input arguments: expected {forms}; found {len(args)}")
    (A, B), rest = _system(args, "dlqr", ("A", "B"), "dsys must be discrete time (dt != 0)")
    Q, R, N = _weights("dlqr", forms, rest, 2, 1)
    A, B = as_control_matrix("A", A), as_control_matrix("B", B)
    if integral_action is not None:
        A, B = _integral_augmented(A, B, integral_action)
    sol = riccati_solution(A, B, Q, R, N, None, method=method, names=("A", "B", "Q", "R", "N", "E"))
    return sol.G, sol.X, sol.closed_loop_eigenvalues


def dlqe(*args, method=None, **unknown):
    """``L, P, E = control.dlqe(...)``: the stationary Kalman predictor gain, by lqgame's certified DARE.

    Called as ``dlqe(A, G, C, QN, RN)`` or ``dlqe(sys, QN, RN)`` with ``sys`` a discrete-time
    ``control.StateSpace`` (its ``B`` is ``G``), as python-control 0.10.2's ``dlqe``: for
    ``x+ = A x + G w``, ``y = C x + v`` with ``E{ww'} = QN`` and ``E{vv'} = RN``,
    ``P = APA' - APC'(CPC' + RN)^{-1}CPA' + G QN G'`` (the dual of ``dlqr``'s equation:
    ``dare(A', C', G QN G', RN)``), ``L = APC'(CPC' + RN)^{-1}`` and ``E`` the eigenvalues of
    ``A - LC``. The cross-covariance ``NN`` is not implemented, as in python-control 0.10.2.

    Parameters
    ----------
    *args
        ``A, G, C, QN, RN`` or ``sys, QN, RN``.
    method : {None, "scipy", "slycot"}
        As for :func:`~lqgame.interop.control.solve_dare`.

    Returns
    -------
    L : (n, p) ndarray
    P : (n, n) ndarray
    E : (n,) complex ndarray

    Raises
    ------
    UnsupportedError
        ``NN`` given (python-control's ``ControlNotImplemented``).
    ArgumentError, DimensionError, BackendError, NoStabilizingSolutionError
        As for :func:`dlqr`.

    Examples
    --------
    >>> L, P, E = dlqe([[0.9]], [[1.0]], [[1.0]], [[1.0]], [[1.0]])
    >>> bool(abs(0.9 - L[0, 0] - E[0]) < 1e-14), bool(P[0, 0] > 1)
    (True, True)
    """
    _unknown_keywords("dlqe", unknown, "method")
    forms = "dlqe(A, G, C, QN, RN) or dlqe(sys, QN, RN)"
    if len(args) < 3:
        raise control_error(ArgumentError, f"not enough input arguments: expected {forms}; found {len(args)}")
    (A, G, C), rest = _system(args, "dlqe", ("A", "G", "C"), "dlqe() called with a continuous-time system")
    QN, RN, NN = _weights("dlqe", forms, rest, 2, 1)
    if NN is not None:
        raise control_error(
            UnsupportedError,
            "NN: cross-covariance not yet implemented (python-control 0.10.2's dlqe does not take it "
            "either); found NN given",
        )
    A, G, C, QN, RN = (
        as_control_matrix(name, M) for name, M in zip(("A", "G", "C", "QN", "RN"), (A, G, C, QN, RN))
    )
    n, g, p = A.shape[0], G.shape[1], C.shape[0]
    A = checked_shape(A, "A", (n, n), "the state matrix", square=True)
    G = checked_shape(G, "G", (n, g), f"A is {n}x{n}")
    C = checked_shape(C, "C", (p, n), f"A is {n}x{n}")
    QN = checked_shape(QN, "QN", (g, g), f"G has {count_of(g, 'column')}", symmetric=True)
    RN = checked_shape(RN, "RN", (p, p), f"C has {p} rows", symmetric=True)
    names = ("A'", "C'", "G QN G'", "RN", "NN", "E")
    sol = riccati_solution(A.T, C.T, G @ QN @ G.T, RN, None, None, method=method, names=names)
    return sol.G.T, sol.X, sol.closed_loop_eigenvalues
