"""``hinfsyn`` for discrete-time plants: python-control's call, certified H-infinity output feedback.

``control.hinfsyn(P, nmeas, ncon)`` runs SLICOT's continuous-time SB10AD whatever ``P.dt``: on a
discrete-time plant it returns a controller with ``dt = 0`` whose closed loop with the discrete
plant need not be stable. :func:`hinfsyn` takes the same arguments and returns the same four
values for a discrete-time ``StateSpace`` (inputs ``[w; u]`` with the ``ncon`` controls last,
outputs ``[z; y]`` with the ``nmeas`` measurements last), computed by :mod:`lqgame.hinf`:

1. the bracket ``[gamma_lo, gamma_hi]`` of the optimal output-feedback level
   (:func:`lqgame.hinf.optimal_level` with ``information="output"``: ``X``, the filter's ``Y`` and
   their coupling, each certified);
2. the central controller (:func:`lqgame.hinf.output.design_output`) at the lowest level of
   :data:`LEVELS` (``gamma_hi`` times ``1 + 1e-4``, ``1 + 1e-3``, ``1 + 1e-2``, ``1.1``) whose closed
   loop lqgame's independent H-infinity norm certifies below it, or at a given ``gamma``;
3. its closed loop, Schur and certified.

The controller and the closed loop are systems of ``P``'s own type with ``P.dt`` (the controller
``x_K+ = A_K x_K + B_K y``, ``u = C_K x_K + D_K y``, positive feedback: python-control's
``feedback(P22, K, sign=1)`` convention). python-control is never imported here: the systems
are built with ``type(P)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import NotStabilizingError
from ..hinf.optimal import OptimalLevel, optimal_level
from ..hinf.output import OutputDesign, design_output, output_level_test
from ..hinf.plant import as_plant, check_level
from ..hinf.synthesis import synthesize

__all__ = ["hinfsyn", "hinfsyn_design", "LEVELS"]

#: the levels tried, in units of gamma_hi, lowest first, when no gamma is given
LEVELS = (1.0 + 1e-4, 1.0 + 1e-3, 1.0 + 1e-2, 1.1)


def _chosen_level(plant, opt: OptimalLevel) -> tuple[OutputDesign, list[tuple[float, str]]]:
    """The design at the lowest level of :data:`LEVELS` that is certified, and why the lower ones were not."""
    refused: list[tuple[float, str]] = []
    for factor in LEVELS:
        gamma = factor * opt.gamma_hi
        test = output_level_test(plant, gamma)
        if not test.passes:
            refused.append((gamma, test.reason))
            continue
        try:
            return design_output(plant, test), refused
        except NotStabilizingError as exc:
            refused.append((gamma, str(exc)))
    raise NotStabilizingError(
        "no level up to 1.1 gamma_hi gave a certified controller: "
        + "; ".join(f"gamma = {g:.10g}: {why}" for g, why in refused)
    )


def hinfsyn_design(P: Any, nmeas: int, ncon: int, *, gamma: float | None = None, rtol: float = 1e-6):
    """The design behind :func:`hinfsyn`: ``(OutputDesign, OptimalLevel, refused levels)``.

    ``refused`` lists ``(level, reason)`` for the levels of :data:`LEVELS` below the one chosen that
    gave no certified controller (empty with a given ``gamma``).
    """
    plant = as_plant(P, nmeas=nmeas, ncon=ncon)
    opt = optimal_level(plant, information="output", rtol=rtol)
    if gamma is None:
        design, refused = _chosen_level(plant, opt)
        return design, opt, refused
    return synthesize(plant, check_level(gamma), information="output", bracket=opt), opt, []


def hinfsyn(P: Any, nmeas: int, ncon: int, *, gamma: float | None = None, rtol: float = 1e-6):
    """H-infinity output-feedback synthesis for a discrete-time plant, in ``control.hinfsyn``'s convention.

    Parameters
    ----------
    P : control.StateSpace
        Discrete-time (``dt > 0`` or ``True``), inputs ``[w; u]``, outputs ``[z; y]``; a continuous-time
        plant is refused (sample it first, e.g. ``control.sample_system(P, Ts)``).
    nmeas : int
        Number of measurements ``y`` (the last outputs).
    ncon : int
        Number of controls ``u`` (the last inputs).
    gamma : float, optional
        The level to design for (above ``gamma*``); by default the lowest certified level of
        :data:`LEVELS` (module docstring).
    rtol : float
        The relative width of the bracket of ``gamma*``.

    Returns
    -------
    K : StateSpace
        The central controller, ``x_K+ = A_K x_K + B_K y``, ``u = C_K x_K + D_K y``, with ``P.dt``.
    CL : StateSpace
        The closed loop from ``w`` to ``z`` (state ``(x, x_K)``), Schur.
    gam : float
        A certified upper bound of ``||CL||_inf`` (lqgame's level-set norm, no Riccati equation),
        below the level designed for.
    rcond : ndarray
        Reciprocal condition numbers of the matrices the formulas invert:
        ``[D12'D12 + Bu'XBu`` (the control transformation), the filter's ``S_yy`` (the measurement
        transformation), ``-nabla`` (the full-information curvature at ``X``),
        ``I - Y X / gamma^2`` (the coupling)``]``.

    Raises
    ------
    InvalidOptionError
        ``P`` is not a discrete-time system, or ``nmeas``/``ncon`` are out of range.
    AssumptionError
        An output-feedback standing assumption fails (named), or ``gamma`` is not above ``gamma*``.
    NotStabilizingError
        No certified controller at the level (the message gives the closed loop's numbers and the
        formulas' conditioning).

    Examples
    --------
    A first-order plant sampled at 0.1 s, with ``w = [w1, w2]`` (process and sensor noise):

    >>> import numpy as np
    >>> from lqgame.hinf import Realization
    >>> P = Realization(A=[[1.2]], B=[[1.0, 0.0, 1.0]], C=[[1.0], [0.0], [1.0]],
    ...                 D=[[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]], dt=0.1)
    >>> K, CL, gam, rcond = hinfsyn(P, 1, 1)
    >>> K.dt, bool(np.max(np.abs(np.linalg.eigvals(CL.A))) < 1), rcond.shape
    (0.1, True, (4,))
    """
    design, _, _ = hinfsyn_design(P, nmeas, ncon, gamma=gamma, rtol=rtol)
    c = design.conditioning
    rcond = np.array([1.0 / c[k] for k in ("R_uu", "S_yy", "-nabla", "I - Y X / gamma^2")])
    return design.controller, design.closed_loop, float(design.norm.upper), rcond
