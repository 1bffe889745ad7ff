"""The plant of discrete-time H-infinity synthesis, the games of a level, and the sign conventions.

The plant is

    ``x(k+1) = A x + Bw w + Bu u``,  ``z = C1 x + D11 w + D12 u``,  ``y = C2 x + D21 w + D22 u``,

``w`` the disturbance, ``u`` the control, ``z`` the regulated output and ``y`` the measurement
(``C2, D21, D22`` are optional: a plant without them serves state feedback only). Under the state
feedback ``u = -K x`` the closed loop from ``w`` to ``z`` is

    ``T_zw(z) = D11 + (C1 - D12 K) (z I - (A - Bu K))^{-1} Bw``.

Its H-infinity norm is below ``gamma`` exactly when the zero-sum game with the stage cost
``||z||^2 - gamma^2 ||w||^2``, ``u`` minimizing and ``w`` maximizing, has a value (the strict
bounded real lemma). In lqgame's conventions (``x+ = A x - B1 u1 - B2 u2``, stage cost
``x'Qx + u1'R1u1 - u2'R2u2 + 2x'S1u1 + 2x'S2u2``, ``u1 = K_game x``, ``u2 = L_game x``) and with
``D11 = 0`` that game is

    ``B1 = -Bu``, ``B2 = -Bw``, ``Q = C1'C1``, ``R1 = D12'D12``, ``S1 = C1'D12``, ``R2 = gamma^2 I``,

with ``u1 = u`` and ``u2 = w``: the H-infinity gain is ``K = -K_game`` and the worst-case
disturbance ``w = L x`` has ``L = L_game``. Everything in :mod:`lqgame.hinf` reports ``K`` with
``u = -K x`` and ``L`` with ``w = L x``; the designs also give ``K_game = -K``.

Notes
-----
*A direct feedthrough ``D11``.* The stage cost then has a ``u``-``w`` cross term
``2 u'D12'D11 w``, which lqgame's game does not have. An invertible change of one player's
variable removes it without changing the Riccati equation (the stage problem is the same
quadratic form in other coordinates, so the GARE's solution ``X`` and its stabilizing closed
loop are the same):

- for *state feedback* (the disturbance moves knowing ``u``), ``w = w' + G u`` with
  ``G = (gamma^2 I - D11'D11)^{-1} D11'D12``: the game :meth:`Plant.game` has
  ``B1 = -(Bu + Bw G)``, ``B2 = -Bw``, ``R1 = D12'D12 + D12'D11 G``, ``R2 = gamma^2 I - D11'D11``,
  ``S1 = C1'(D12 + D11 G)``, ``S2 = C1'D11`` (``R2`` is positive definite only for
  ``gamma > ||D11||``, which every state feedback needs: ``T_zw(inf) = D11``); then
  ``L = L_game + G K_game``;
- for *full information* (the control moves knowing ``w``), ``u = u' - P w`` with
  ``P = (D12'D12)^{-1} D12'D11``: the game :meth:`Plant.full_information_game` has ``B1 = -Bu``,
  ``B2 = -(Bw - Bu P)``, ``R1 = D12'D12``, ``R2 = gamma^2 I - D11'Pi D11``, ``S1 = C1'D12``,
  ``S2 = C1'Pi D11``, ``Pi = I - D12 (D12'D12)^{-1} D12'`` (positive definite for
  ``gamma > ||Pi D11||``, which full information needs: ``Pi D11 w`` reaches ``z`` whatever ``u``).

Both reduce to the game above when ``D11 = 0``.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import validation
from ..errors import InvalidGameError, InvalidOptionError, count_of
from ..game import LQGame, as_matrix
from ..linalg import readonly, symmetrize
from ..riccati import solve_follower_riccati
from .norm import HinfNorm, hinf_norm

__all__ = [
    "Plant",
    "Realization",
    "as_plant",
    "as_gain",
    "check_level",
    "closed_loop",
    "closed_loop_norm",
    "lqr_gain",
    "plant_matrices",
    "realization",
    "default_information",
    "HINF_CONVENTION",
]

#: the sign convention of every state-feedback gain :mod:`lqgame.hinf` reports (its games' gains are
#: ``K_game = -K`` in :data:`lqgame.game.GAME_CONVENTION`; the conventions page has the table)
HINF_CONVENTION = "u = -K x, w = L x, x+ = A x + Bw w + Bu u"

#: relative accuracy of the closed-loop norms computed here (the certificates of a design)
NORM_RTOL = 1e-10
#: the attributes a plant-like object must have; the others are read when present
REQUIRED = ("A", "Bw", "Bu", "C1", "D12")
OPTIONAL = ("D11", "C2", "D21", "D22", "dt", "name", "source")
_MATRICES = ("A", "Bw", "Bu", "C1", "D12", "D11", "C2", "D21", "D22")


def _is_real(x: Any) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_))


def _sampling_period(dt) -> float | None:
    """``None`` (discrete time, period unspecified), ``0.0`` (continuous time) or a period ``> 0``."""
    if dt is None:
        return None
    if not (_is_real(dt) and math.isfinite(dt) and dt >= 0):
        raise InvalidOptionError(
            f"dt: expected a sampling period dt > 0 (seconds), None (discrete time, period unspecified) "
            f"or 0 (continuous time); found {dt!r}"
        )
    return float(dt)


def _check_columns(name: str, M: np.ndarray, n: int) -> None:
    if M.shape[1] != n or M.shape[0] == 0:
        raise InvalidGameError(
            f"{name}: expected shape (p, {n}) with p >= 1 (A is {n}x{n}); found shape {M.shape}"
        )


def _feedthrough(name: str, M, rows: tuple[str, int], cols: tuple[str, int]) -> np.ndarray:
    """``M`` of shape ``(rows, cols)``, zero when None."""
    shape = (rows[1], cols[1])
    M = np.zeros(shape) if M is None else as_matrix(name, M)
    if M.shape != shape:
        raise InvalidGameError(
            f"{name}: expected shape {shape} ({rows[0]} has {count_of(rows[1], 'row')}, {cols[0]} "
            f"{count_of(cols[1], 'column')}); "
            f"found shape {M.shape}"
        )
    return M


def plant_matrices(A, Bw, Bu, C1, D12, D11=None, C2=None, D21=None, D22=None) -> tuple:
    """The plant's matrices as finite real float arrays of consistent shapes.

    ``D11`` and ``D22`` default to zero; ``C2`` and ``D21`` come together or not at all (then
    ``C2 = D21 = D22 = None``: no measurement).

    Raises
    ------
    InvalidGameError
        Naming the matrix that is not finite and real or whose shape does not match, with the
        shape expected and the shape found.
    """
    A = as_matrix("A", A)
    if A.shape[0] != A.shape[1] or A.shape[0] == 0:
        raise InvalidGameError(f"A: expected a non-empty square matrix; found shape {A.shape}")
    n = A.shape[0]
    Bw, Bu, C1 = as_matrix("Bw", Bw), as_matrix("Bu", Bu), as_matrix("C1", C1)
    for name, B in (("Bw", Bw), ("Bu", Bu)):
        if B.shape[0] != n or B.shape[1] == 0:
            raise InvalidGameError(
                f"{name}: expected shape ({n}, m) with m >= 1 (A is {n}x{n}); found shape {B.shape}"
            )
    _check_columns("C1", C1, n)
    w, u, z = ("Bw", Bw.shape[1]), ("Bu", Bu.shape[1]), ("C1", C1.shape[0])
    D12, D11 = _feedthrough("D12", D12, z, u), _feedthrough("D11", D11, z, w)
    if C2 is None and D21 is None:
        if D22 is not None:
            raise InvalidGameError("D22: given without the measurement matrices C2 and D21")
        return A, Bw, Bu, C1, D12, D11, None, None, None
    if C2 is None or D21 is None:
        missing, given = ("C2", "D21") if C2 is None else ("D21", "C2")
        raise InvalidGameError(f"{missing}: expected with {given} (the measurement y = C2 x + D21 w + D22 u)")
    C2 = as_matrix("C2", C2)
    _check_columns("C2", C2, n)
    y = ("C2", C2.shape[0])
    return A, Bw, Bu, C1, D12, D11, C2, _feedthrough("D21", D21, y, w), _feedthrough("D22", D22, y, u)


@dataclass(frozen=True, eq=False)
class Realization:
    """A discrete-time state-space realization ``x+ = A x + B v``, ``y = C x + D v``.

    Attributes
    ----------
    A, B, C, D : ndarray
        Read-only; ``A`` is ``0 x 0`` for a static gain ``y = D v``.
    dt : float or None
        The sampling period of the plant it belongs to (None: unspecified).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float | None = None

    def __post_init__(self) -> None:
        for key in ("A", "B", "C", "D"):
            object.__setattr__(self, key, readonly(np.asarray(getattr(self, key), dtype=float)))


@dataclass(frozen=True, eq=False)
class Plant:
    """A plant ``x+ = A x + Bw w + Bu u``, ``z = C1 x + D11 w + D12 u``, ``y = C2 x + D21 w + D22 u``.

    The one plant type of lqgame: :func:`lqgame.systems.load` returns it, and every function of
    :mod:`lqgame.hinf` takes it (or anything :func:`as_plant` reads).

    Parameters
    ----------
    A : (n, n) array_like
    Bw : (n, m_w) array_like
        Disturbance input.
    Bu : (n, m_u) array_like
        Control input.
    C1 : (p, n) array_like
    D12 : (p, m_u) array_like
    D11 : (p, m_w) array_like, optional
        Zero when omitted.
    C2 : (p_y, n) array_like, optional
    D21 : (p_y, m_w) array_like, optional
        The measurement; given together (or neither: a plant for state feedback only).
    D22 : (p_y, m_u) array_like, optional
        Zero when omitted.
    dt : float or None, optional
        Sampling period in seconds; ``None`` for a discrete-time system of unspecified period;
        ``0.0`` marks continuous-time data (:func:`lqgame.systems.load_continuous`), which the
        synthesis refuses.
    name : str, optional
        Shown in messages.
    source : str, optional
        Where the data come from.

    Raises
    ------
    InvalidGameError
        A matrix that is not finite and real, or of a shape that does not match (named).
    InvalidOptionError
        A ``dt`` that is not a number ``>= 0`` or None.
    """

    A: np.ndarray
    Bw: np.ndarray
    Bu: np.ndarray
    C1: np.ndarray
    D12: np.ndarray
    D11: np.ndarray = field(default=None)  # type: ignore[assignment]
    C2: np.ndarray | None = None
    D21: np.ndarray | None = None
    D22: np.ndarray | None = None
    dt: float | None = None
    name: str | None = None
    source: str | None = None
    #: the python-control system (or any object of its protocol) the plant was read from, if any
    template: Any = field(default=None, repr=False)

    def __post_init__(self) -> None:
        arrays = plant_matrices(*(getattr(self, k) for k in _MATRICES))
        for key, M in zip(_MATRICES, arrays):
            object.__setattr__(self, key, None if M is None else readonly(M))
        object.__setattr__(self, "dt", _sampling_period(self.dt))
        if self.name is not None and not isinstance(self.name, str):
            raise InvalidOptionError(
                f"name: expected a string; found {type(self.name).__name__} {self.name!r}"
            )

    @property
    def n(self) -> int:
        """State dimension."""
        return self.A.shape[0]

    @property
    def m_w(self) -> int:
        """Disturbance dimension (columns of ``Bw``)."""
        return self.Bw.shape[1]

    @property
    def m_u(self) -> int:
        """Control dimension (columns of ``Bu``)."""
        return self.Bu.shape[1]

    @property
    def p(self) -> int:
        """Dimension of the regulated output ``z`` (rows of ``C1``)."""
        return self.C1.shape[0]

    @property
    def p_y(self) -> int:
        """Dimension of the measurement ``y`` (rows of ``C2``; 0 without one)."""
        return 0 if self.C2 is None else self.C2.shape[0]

    @property
    def measured(self) -> bool:
        """Whether the plant has a measurement ``y`` (``C2`` and ``D21``): output feedback applies."""
        return self.C2 is not None

    @property
    def continuous(self) -> bool:
        """Whether these are continuous-time data (``dt = 0``)."""
        return self.dt == 0.0

    def __repr__(self) -> str:
        label = f"{self.name!r}, " if self.name else ""
        y = f", p_y={self.p_y}" if self.measured else ""
        return f"Plant({label}n={self.n}, m_w={self.m_w}, m_u={self.m_u}, p={self.p}{y}, dt={self.dt})"

    def game(self, gamma: float) -> LQGame:
        """The state-feedback game of the level ``gamma`` (module notes; ``u1 = u``, ``u2 = w - G u``).

        With ``D11 = 0``: ``LQGame(A, -Bu, -Bw, C1'C1, D12'D12, gamma^2 I, S1=C1'D12)``, stage cost
        ``||C1 x + D12 u||^2 - gamma^2 ||w||^2``.

        Raises
        ------
        InvalidOptionError
            ``gamma`` is not a positive finite number.
        InvalidGameError
            ``D12'D12`` is singular, or ``gamma^2 I - D11'D11`` is not positive definite.
        """
        gamma = check_level(gamma)
        Q = symmetrize(self.C1.T @ self.C1)
        R2 = gamma**2 * np.eye(self.m_w) - self.D11.T @ self.D11
        if not self.D11.any():
            return LQGame(self.A, -self.Bu, -self.Bw, Q, self.D12.T @ self.D12, R2, S1=self.C1.T @ self.D12)
        G = np.linalg.solve(symmetrize(R2), self.D11.T @ self.D12)
        D = self.D12 + self.D11 @ G
        R1 = self.D12.T @ self.D12 + self.D12.T @ self.D11 @ G
        return LQGame(
            self.A, -(self.Bu + self.Bw @ G), -self.Bw, Q, symmetrize(R1), symmetrize(R2),
            S1=self.C1.T @ D, S2=self.C1.T @ self.D11,
        )  # fmt: skip

    def disturbance_shift(self, gamma: float) -> np.ndarray:
        """``G = (gamma^2 I - D11'D11)^{-1} D11'D12`` of :meth:`game`: ``w = u2 + G u`` (0 if ``D11 = 0``)."""
        R2 = check_level(gamma) ** 2 * np.eye(self.m_w) - self.D11.T @ self.D11
        return np.linalg.solve(symmetrize(R2), self.D11.T @ self.D12)

    def full_information_game(self, gamma: float) -> LQGame:
        """The full-information game of the level ``gamma`` (module notes; ``u1 = u + P w``, ``u2 = w``).

        Its GARE is the state-feedback game's (the same ``X``); its condition (a1) is the
        full-information one. With ``D11 = 0`` it is :meth:`game`.

        Raises
        ------
        InvalidOptionError
            ``gamma`` is not a positive finite number.
        InvalidGameError
            ``D12'D12`` is singular, or ``gamma^2 I - D11' Pi D11`` is not positive definite.
        """
        gamma = check_level(gamma)
        if not self.D11.any():
            return self.game(gamma)
        R1 = self.D12.T @ self.D12
        P = np.linalg.solve(R1, self.D12.T @ self.D11)
        D = self.D11 - self.D12 @ P  # Pi D11
        R2 = gamma**2 * np.eye(self.m_w) - D.T @ D
        Q = symmetrize(self.C1.T @ self.C1)
        return LQGame(
            self.A, -self.Bu, -(self.Bw - self.Bu @ P), Q, symmetrize(R1), symmetrize(R2),
            S1=self.C1.T @ self.D12, S2=self.C1.T @ D,
        )  # fmt: skip

    def dual(self) -> Plant:
        """The transposed plant ``(A', C1', C2', Bw', D21', D11', Bu', D12', D22')``, whose full-information
        problem is this plant's filtering problem (``Bw <-> C1'``, ``Bu <-> C2'``, ``D12 <-> D21'``).

        Raises
        ------
        InvalidOptionError
            The plant has no measurement.
        """
        if not self.measured:
            raise InvalidOptionError(
                f"plant: {self!r} has no measurement (C2, D21); its filter is not defined"
            )
        return Plant(
            self.A.T, self.C1.T, self.C2.T, self.Bw.T, self.D21.T, self.D11.T, self.Bu.T, self.D12.T,
            self.D22.T, dt=self.dt, name=None if self.name is None else f"dual of {self.name}",
        )  # fmt: skip

    def without_measurement(self) -> Plant:
        """The same plant without ``C2, D21, D22`` (state feedback)."""
        return Plant(self.A, self.Bw, self.Bu, self.C1, self.D12, self.D11, dt=self.dt, name=self.name,
                     source=self.source, template=self.template)  # fmt: skip


def check_level(gamma) -> float:
    """``gamma`` as a float if it is a positive finite number, else :class:`InvalidOptionError`."""
    if not (_is_real(gamma) and math.isfinite(gamma) and gamma > 0):
        raise InvalidOptionError(
            f"gamma: expected a level gamma > 0 (a positive finite number); found {gamma!r}"
        )
    return float(gamma)


def _discrete(plant: Plant) -> Plant:
    if plant.continuous:
        label = f"{plant.name}: " if plant.name else ""
        raise InvalidOptionError(
            f"plant: {label}expected a discrete-time system; found dt = 0, a continuous-time system: "
            "sample it first (e.g. lqgame.systems.load(name, dt=0.1), or control.sample_system(P, Ts) for a "
            "StateSpace)"
        )
    return plant


def _split(total: int, part, what: str, kind: str) -> int:
    if isinstance(part, bool) or not isinstance(part, numbers.Integral) or not 0 < part < total:
        raise InvalidOptionError(
            f"{what}: expected the number of {kind}, an integer in [1, {total - 1}] (the system has "
            f"{total}); found {part!r}"
        )
    return int(part)


def _from_statespace(sys: Any, nmeas, ncon) -> Plant:
    """A plant from a python-control ``StateSpace`` partitioned as ``hinfsyn`` expects.

    Inputs ``[w; u]`` (the last ``ncon`` are ``u``), outputs ``[z; y]`` (the last ``nmeas`` are ``y``).
    """
    dt = sys.dt
    if dt is None or (_is_real(dt) and dt == 0) or dt is False:
        found = "None (no timebase)" if dt is None else "0, a continuous-time system"
        raise InvalidOptionError(
            f"plant: expected a discrete-time StateSpace (dt > 0 or True); found dt = {found}: discretize it "
            "first, e.g. control.sample_system(P, Ts) (zero-order hold)"
        )
    A, B, C, D = (as_matrix(k, getattr(sys, k)) for k in ("A", "B", "C", "D"))
    m, p = B.shape[1], C.shape[0]
    if nmeas is None or ncon is None:
        raise InvalidOptionError(
            "nmeas, ncon: a StateSpace plant needs both (its last ncon inputs are u, its last nmeas outputs "
            "are y), as control.hinfsyn(P, nmeas, ncon)"
        )
    mu, py = _split(m, ncon, "ncon", "control inputs"), _split(p, nmeas, "nmeas", "measurements")
    mw, pz = m - mu, p - py
    return Plant(
        A, B[:, :mw], B[:, mw:], C[:pz], D[:pz, mw:], D[:pz, :mw], C[pz:], D[pz:, :mw], D[pz:, mw:],
        dt=None if dt is True else float(dt), name=getattr(sys, "name", None) or None, template=sys,
    )  # fmt: skip


def _is_statespace(system: Any) -> bool:
    return all(hasattr(system, k) for k in ("A", "B", "C", "D", "dt")) and not hasattr(system, "Bw")


def as_plant(system, *, nmeas: int | None = None, ncon: int | None = None) -> Plant:
    """A discrete-time :class:`Plant` from a plant, a plant-like object or a python-control ``StateSpace``.

    - A :class:`Plant` is returned as it is.
    - An object with attributes ``A, Bw, Bu, C1, D12`` (and, when present, ``D11, C2, D21, D22, dt,
      name, source``).
    - An object with attributes ``A, B, C, D, dt`` (a ``control.StateSpace``; python-control is not
      imported): partitioned as ``control.hinfsyn(P, nmeas, ncon)`` expects, inputs ``[w; u]`` with
      ``ncon`` controls last and outputs ``[z; y]`` with ``nmeas`` measurements last. Designs of such
      a plant return their controller and closed loop as systems of its type with its ``dt``.

    Raises
    ------
    InvalidOptionError
        ``system`` is none of these, ``nmeas``/``ncon`` are missing or out of range for a StateSpace or
        given for anything else, or the system is continuous time (``dt = 0``; the message says how to
        sample it).
    InvalidGameError
        As :class:`Plant`.
    """
    if _is_statespace(system):
        return _discrete(_from_statespace(system, nmeas, ncon))
    if nmeas is not None or ncon is not None:
        raise InvalidOptionError(
            f"nmeas, ncon: options of a StateSpace plant; found them with a {type(system).__name__}"
        )
    if isinstance(system, Plant):
        return _discrete(system)
    missing = [k for k in REQUIRED if not hasattr(system, k)]
    if missing:
        raise InvalidOptionError(
            f"plant: expected a lqgame.hinf.Plant (such as lqgame.systems.load(name)), an object with "
            f"attributes A, Bw, Bu, C1, D12, or a discrete-time control.StateSpace with nmeas and ncon; "
            f"found {type(system).__name__} without {', '.join(missing)}"
        )
    get = {k: getattr(system, k, None) for k in OPTIONAL}
    return _discrete(Plant(*(getattr(system, k) for k in REQUIRED), **get))


def default_information(plant: Plant, information, choices) -> str:
    """``information`` checked against ``choices``; None is ``"output"`` for a plant read from a StateSpace
    (python-control's ``hinfsyn`` problem) and ``"state"`` otherwise."""
    if information is None:
        return "output" if plant.template is not None else "state"
    if information not in choices:
        raise InvalidOptionError(f"information: expected one of {', '.join(choices)}; found {information!r}")
    return information


def realization(plant: Plant, A, B, C, D):
    """``(A, B, C, D)`` with the plant's ``dt``: a :class:`Realization`, or a system of the plant's
    ``template`` type (``type(template)(A, B, C, D, template.dt)``, a ``control.StateSpace``) when it
    was read from one."""
    if plant.template is not None:
        return type(plant.template)(
            np.asarray(A), np.asarray(B), np.asarray(C), np.asarray(D), plant.template.dt
        )
    return Realization(A, B, C, D, plant.dt)


def lqr_gain(plant: Plant) -> np.ndarray:
    """The LQR gain ``K`` (``u = -K x``) minimizing ``sum_k ||z_k||^2`` with ``w = 0``.

    The minimizer's best response to ``L_game = 0`` in :meth:`Plant.game` at a level where ``R2``
    is positive definite: through :func:`lqgame.solve_follower_riccati`, the stabilizing solution of
    ``X = A'XA + C1'C1 - (A'XBu + C1'D12)(D12'D12 + Bu'XBu)^{-1}(Bu'XA + D12'C1)`` (``w = 0``: neither
    ``D11`` nor the level enters it; the plant's ``D11`` is dropped for it). It is the central
    H-infinity controller of ``gamma = inf``, and the start of the level sweeps.
    """
    plain = Plant(plant.A, plant.Bw, plant.Bu, plant.C1, plant.D12)
    sol = solve_follower_riccati(plain.game(1.0), np.zeros((plant.m_w, plant.n)))
    return -sol.K


def closed_loop(plant: Plant, K: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A - Bu K, Bw, C1 - D12 K, D11)``: the state-space data of ``T_zw`` under ``u = -K x``."""
    return plant.A - plant.Bu @ K, plant.Bw, plant.C1 - plant.D12 @ K, plant.D11


def closed_loop_norm(plant: Plant, K: np.ndarray, *, rtol: float = NORM_RTOL) -> HinfNorm:
    """``||T_zw||_inf`` under ``u = -K x`` by :func:`lqgame.hinf.norm.hinf_norm` (no Riccati equation).

    Raises
    ------
    NotStabilizingError
        ``A - Bu K`` is not Schur (the norm is infinite).
    """
    return hinf_norm(*closed_loop(plant, K), rtol=rtol)


def as_gain(plant: Plant, K, name: str = "init") -> np.ndarray:
    """``K`` as a finite ``(m_u, n)`` gain, or :class:`InvalidOptionError` naming ``name``."""
    return validation.real_matrix(name, K, (plant.m_u, plant.n), "a gain K (u = -K x)")
