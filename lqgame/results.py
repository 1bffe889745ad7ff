"""What a run returns: :class:`Iterate` (one leader iterate) and :class:`Result` (the run).

Both the model-based loop (:func:`lqgame.solve`) and the model-free one
(:func:`lqgame.modelfree.solve`) return these (the model-free ones subclass them with their
sample accounting). Every number is in the original game's coordinates and signs, whoever
led.
"""

from __future__ import annotations

from dataclasses import InitVar, dataclass
from functools import cached_property

import numpy as np

from .assumption import AssumptionReport
from .game import GAME_CONVENTION
from .linalg import eigenvalues, readonly, relative_error

__all__ = ["Iterate", "Result", "start_kind"]


def start_kind(init) -> str:
    """How a run's leader start was given: ``"zero"``, ``"auto"`` or ``"array"`` (``init`` as given)."""
    return init if isinstance(init, str) else "array"


@dataclass(frozen=True)
class Iterate:
    """One leader iterate, in the original game's coordinates.

    Attributes
    ----------
    index : int
        ``j``; 0 is the start.
    K, L : ndarray
        Both players' policies (one of them the follower's best response), in the user's
        coordinates (with cross terms: ``u1 = K x``, ``u2 = L x`` of the game as given).
    X : (n, n) ndarray
        Value matrix ``X(K, L)``.
    value : float
        ``f(K, L) = Tr(X Sigma)``.
    closed_loop : (n, n) ndarray
        ``A - B1 K - B2 L`` (with a discount ``b``: ``sqrt(b) (A - B1 K - B2 L)``, the folded
        game's). Every iterate a run returns is stabilizing: the solve of its value equation
        certifies that this matrix is Schur.
    known_eigenvalues : (n,) complex ndarray, optional
        Init-only: the eigenvalues of ``closed_loop`` when the caller has them already
        (they then seed ``closed_loop_eigenvalues``).
    closed_loop_eigenvalues : (n,) complex ndarray
        Eigenvalues of ``closed_loop``.
    spectral_radius : float
        Their largest modulus (below 1). This and ``closed_loop_eigenvalues`` are
        computed on first access and cached: an eigenvalue decomposition costs
        several Lyapunov solves at large ``n``, and the run itself needs none.
    O_min, O_max : float
        Extreme eigenvalues of the leader's curvature ``O_j`` (``O^K_j`` when K leads).
    natural_gradient_norm : float
        ``||N||_F`` of the leader (``2||V||_F`` when L leads, ``2||U||_F`` when K leads).
    residual : float
        The stopping quantity, compared with ``tol``: the estimated distance of ``(K, L)`` to the
        equilibrium relative to it, from the saddle point's Newton step
        (:func:`lqgame.leaders.equilibrium_distance`), for every update rule and follower.
    step : float or None
        The step ``eta`` that produced this iterate (``None`` at the start).
    follower_iterations : int
        Policy iterations the follower used at this iterate (0 for the exact follower).
    """

    index: int
    K: np.ndarray
    L: np.ndarray
    X: np.ndarray
    value: float
    closed_loop: np.ndarray
    O_min: float
    O_max: float
    natural_gradient_norm: float
    residual: float
    step: float | None
    follower_iterations: int
    #: eigenvalues of ``closed_loop`` already computed by whoever built the iterate (not stored as a field)
    known_eigenvalues: InitVar[np.ndarray | None] = None

    def __post_init__(self, known_eigenvalues: np.ndarray | None) -> None:
        if known_eigenvalues is not None:
            # seed the cache of the property below, as cached_property itself would
            self.__dict__["closed_loop_eigenvalues"] = readonly(known_eigenvalues)

    @cached_property
    def closed_loop_eigenvalues(self) -> np.ndarray:
        return readonly(eigenvalues(self.closed_loop))

    @cached_property
    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.closed_loop_eigenvalues)))


@dataclass(frozen=True)
class Result:
    """What a run of :func:`lqgame.solve` returns.

    ``converged`` is True only if the stopping rule was met, and every iterate
    in ``history`` was stabilizing (a run that leaves the stabilizing set
    raises instead). ``reason`` says why the run stopped.

    Attributes
    ----------
    K, L, X : ndarray
        The last iterate's policies and value matrix.
    value : float
        ``f(K, L)``.
    converged : bool
    iterations : int
        Leader updates performed (``len(history) - 1``).
    reason : str
    history : tuple of Iterate
    leader, update, follower : str
        The options of the run.
    step_rule : str
        Which step rule was used (the paper's default, a fixed step, or backtracking).
    report : AssumptionReport or None
        Assumption 1 report (``None`` when run with ``check=False``).
    init : {"zero", "auto", "array"}
        How the leader's start was given: zero, found by ``init="auto"``, or an array
        (``history[0]`` holds the start itself).
    spectral_radius : float
        ``rho`` of the last iterate's closed loop (``history[-1].spectral_radius``).
    closed_loop_eigenvalues : (n,) complex ndarray
        Its eigenvalues.
    distance_to_gare : dict or None
        ``{"X", "K", "L"}``: the relative distances ``||X - X*||_F / ||X*||_F`` (and of ``K``, ``L``)
        to the GARE's solution of ``report``; ``None`` when the run had no report or the GARE no
        stabilizing solution.
    convention : str
        The sign convention of ``K`` and ``L`` (:data:`lqgame.game.GAME_CONVENTION`).
    K_hinf : ndarray
        ``K`` in the H-infinity convention ``u = -K_hinf x`` of :mod:`lqgame.hinf` (``Bu = -B1``,
        ``Bw = -B2``): ``-K``. ``L`` is the same in both (``w = u2 = L x``).
    """

    K: np.ndarray
    L: np.ndarray
    X: np.ndarray
    value: float
    converged: bool
    iterations: int
    reason: str
    history: tuple[Iterate, ...]
    leader: str
    update: str
    follower: str
    step_rule: str
    report: AssumptionReport | None = None
    init: str = "zero"

    convention = GAME_CONVENTION

    @property
    def spectral_radius(self) -> float:
        return self.history[-1].spectral_radius

    @property
    def closed_loop_eigenvalues(self) -> np.ndarray:
        return self.history[-1].closed_loop_eigenvalues

    @property
    def distance_to_gare(self) -> dict[str, float] | None:
        if self.report is None or self.report.gare is None:
            return None
        star = self.report.gare
        return {name: relative_error(getattr(self, name), getattr(star, name)) for name in ("X", "K", "L")}

    @property
    def K_hinf(self) -> np.ndarray:
        return readonly(-self.K)

    def __repr__(self) -> str:
        state = "converged" if self.converged else "NOT converged"
        return (
            f"{type(self).__name__}({state} after {self.iterations} iterations, {self.leader}-leader "
            f"{self.update}, value={self.value:.10g}, rho={self.spectral_radius:.6g}; {self.convention})"
        )
