"""Games from python-control's ``StateSpace`` systems and ``dare`` arguments, and the game's DARE certified.

python-control writes a discrete-time plant as ``x(k+1) = A x + B v``, ``y = C x + D v``; a zero-sum
game splits the inputs ``v`` between the minimizer ``u`` and the maximizer ``w``, and
``control.dare(A, B, Q, R, S)`` with ``B = [Bu Bw]`` and the indefinite ``R = blkdiag(Ru, -Rw)``
is how python-control users solve its Riccati equation today, without learning whether the answer
is a saddle point. In lqgame's conventions only the input matrices change sign:

- dynamics ``x+ = A x + Bu u + Bw w`` is lqgame's ``x+ = A x - B1 u1 - B2 u2`` with ``B1 = -Bu``,
  ``B2 = -Bw``, ``u1 = u``, ``u2 = w``;
- the stage cost ``x'Qx + u'Ru u - w'Rw w + 2x'Su u + 2x'Sw w`` is lqgame's with ``R1 = Ru``,
  ``R2 = Rw``, ``S1 = Su``, ``S2 = Sw`` (in the H-infinity convention ``||z||^2 - gamma^2 ||w||^2``,
  ``z = C x + D_u u``: ``Q = C'C``, ``S1 = C'D_u``, ``R1 = D_u'D_u``, ``R2 = gamma^2 I``);
- ``control.dare``'s gain ``G`` with ``[u; w] = -G x`` is ``G = [-K; -L]`` (``u1 = K x``, ``u2 = L x``);
- the value matrix ``X`` is the same.

The documentation's conventions page has the whole table and the tests that check each entry.
python-control is imported only inside :func:`game_from_statespace`; the other functions need NumPy.
"""

from __future__ import annotations

import numbers
from typing import Any, NamedTuple

import numpy as np
import scipy.linalg as sla

from ... import validation as check
from ...assumption import AssumptionReport, assumption_report
from ...errors import AssumptionError, InvalidGameError, InvalidOptionError, count_of
from ...game import SYMMETRY_RTOL, LQGame, as_matrix
from ...linalg import EPS

__all__ = [
    "CertifiedDARE",
    "certified_dare",
    "dare_game",
    "dare_residual",
    "game_from_dare",
    "game_from_statespace",
]

#: a block counts as zero (``D`` for ``w``, the ``u``-``w`` block of ``R``) when its norm is at most
#: this many eps times the dimension times the scale it is compared with
ZERO_EPS = 100.0


class CertifiedDARE(NamedTuple):
    """The game's Riccati equation solved and certified, in ``control.dare``'s order.

    The first three fields are those of ``X, L, G = control.dare(A, B, Q, R, S)`` (the
    eigenvalues renamed so that nobody takes them for lqgame's gain ``L``); the certificate
    follows.

    Attributes
    ----------
    X : (n, n) ndarray
        The stabilizing solution (lqgame's ``X*``, the value matrix of the saddle point).
    closed_loop_eigenvalues : (n,) complex ndarray
        Eigenvalues of ``sqrt(b) (A - B G)`` (``b`` the discount; ``A - B G`` without one).
    G : (m_u + m_w, n) ndarray
        The stacked gain, ``[u; w] = -G x``: ``G = [-K*; -L*]`` in lqgame's terms.
    spectral_radius : float
        Of the (discounted) closed loop, below 1: the solution is stabilizing.
    residual : float
        Relative residual of the equation in ``control.dare``'s form (:func:`dare_residual`).
    a1, a2 : bool
        Whether Assumption 1's conditions (a1) (the L-leader's side) and (a2) (the K-leader's
        side) hold at ``X``.
    point : {"nash", "lower-value", "upper-value", "none"}
        The kind of point: a Nash equilibrium (both), the lower value ``max_w min_u`` (only
        (a1)), the upper value ``min_u max_w`` (only (a2)), or no saddle point (neither).
    report : AssumptionReport
        The whole Assumption 1 report (margins, the curvature matrices' eigenvalues, gains).
    """

    X: np.ndarray
    closed_loop_eigenvalues: np.ndarray
    G: np.ndarray
    spectral_radius: float
    residual: float
    a1: bool
    a2: bool
    point: str
    report: AssumptionReport


# ------------------------------------------------------------------------------- the residual
def dare_residual(X: Any, A: Any, B: Any, Q: Any, R: Any, S: Any = None) -> float:
    """Relative residual of ``control.dare``'s equation at ``X``.

    ``Res = A'XA - X - (A'XB + S)(B'XB + R)^{-1}(B'XA + S') + Q``, returned as
    ``||Res||_F / (||Q||_F + ||A'XA||_F + ||X||_F)``. Any ``R`` with ``B'XB + R`` nonsingular,
    so it measures the stacked-``R`` solution of a game as well as its certified one; a discounted
    game's equation is this one with ``sqrt(b) A`` and ``sqrt(b) B``.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.array([[(1.0 + np.sqrt(5.0)) / 2]])  # the DARE of A = B = Q = R = 1 is X^2 = X + 1
    >>> dare_residual(X, [[1.0]], [[1.0]], [[1.0]], [[1.0]]) < 1e-15
    True
    """
    X, A, B, Q, R = (np.asarray(M, dtype=float) for M in (X, A, B, Q, R))
    S = np.zeros(B.shape) if S is None else np.asarray(S, dtype=float)
    AXA = A.T @ X @ A
    N = B.T @ X @ A + S.T
    res = AXA - X - N.T @ np.linalg.solve(B.T @ X @ B + R, N) + Q
    scale = np.linalg.norm(Q) + np.linalg.norm(AXA) + np.linalg.norm(X)
    return float(np.linalg.norm(res) / max(scale, np.finfo(float).tiny))


def _user_form(game: LQGame) -> tuple[np.ndarray, ...]:
    """The game as ``control.dare`` sees it.

    ``(sqrt(b) A, sqrt(b) [Bu Bw], Q, blkdiag(R1, -R2), [S1 S2])``.
    """
    root = np.sqrt(game.discount)
    B = -root * np.hstack([game.B1, game.B2])
    R = sla.block_diag(game.R1, -game.R2)
    return root * game.A, B, game.Q, R, np.hstack([game.S1, game.S2])


# ------------------------------------------------------------------------- certified solution
def certified_dare(game: LQGame, *, require_assumption: bool = True) -> CertifiedDARE:
    """The game's GARE solved by lqgame and certified, reported in ``control.dare``'s conventions.

    Solves ``X = A'XA + Q - (A'XB + S)(B'XB + R)^{-1}(B'XA + S')`` with ``B = [Bu Bw] = -[B1 B2]``,
    ``R = blkdiag(R1, -R2)``, ``S = [S1 S2]`` (``sqrt(b) A``, ``sqrt(b) B`` with a discount ``b``)
    for its stabilizing solution (:func:`lqgame.solve_gare`) and checks Assumption 1 at it
    (:func:`lqgame.assumption_report`).

    Parameters
    ----------
    game : LQGame
        E.g. from :func:`game_from_statespace` or :func:`game_from_dare`.
    require_assumption : bool
        Refuse (the default) a solution at which neither (a1) nor (a2) holds: it solves the
        equation but is no saddle point of the game. ``False`` returns it with ``point="none"``.

    Returns
    -------
    CertifiedDARE

    Raises
    ------
    AssumptionError
        If the equation has no stabilizing solution, or (with ``require_assumption``) neither
        (a1) nor (a2) holds at it; the message says which and by how much.

    Examples
    --------
    >>> from lqgame import LQGame
    >>> g = LQGame(A=[[0.9]], B1=[[1.0]], B2=[[0.5]], Q=[[1.0]], R1=[[1.0]], R2=[[4.0]])
    >>> sol = certified_dare(g)
    >>> sol.point, sol.spectral_radius < 1, sol.residual < 1e-14
    ('nash', True, True)
    """
    require_assumption = check.boolean("require_assumption", require_assumption)
    rep = assumption_report(game)
    if not rep.has_stabilizing_solution:
        raise AssumptionError(f"certified_dare: {rep.reason}")
    if require_assumption and not (rep.a1 or rep.a2):
        raise AssumptionError(
            f"the stabilizing solution of the game's Riccati equation is no saddle point: {rep.reason} "
            f"(require_assumption=False returns it anyway)"
        )
    star = rep.gare
    return CertifiedDARE(
        X=star.X,
        closed_loop_eigenvalues=star.closed_loop_eigenvalues,
        G=-np.vstack([star.K, star.L]),
        spectral_radius=star.spectral_radius,
        residual=dare_residual(star.X, *_user_form(game)),
        a1=rep.a1,
        a2=rep.a2,
        point=rep.point,
        report=rep,
    )


def dare_game(
    A: Any,
    B: Any,
    Q: Any,
    R: Any,
    S: Any = None,
    *,
    m_u: int,
    discount: float = 1.0,
    require_assumption: bool = True,
) -> CertifiedDARE:
    """``control.dare(A, B, Q, R, S)`` for a zero-sum game, solved by lqgame and certified.

    The arguments are those a python-control user hands ``control.dare`` for the game's
    stacked-``R`` equation, plus the split of the inputs: the first ``m_u`` columns of ``B`` are
    the minimizer's ``u``, the rest the maximizer's ``w``. ``certified_dare(game_from_dare(...))``.

    Parameters
    ----------
    A, B, Q, R, S
        As for ``control.dare``: ``x+ = A x + B [u; w]``, stage cost
        ``x'Qx + [u; w]'R[u; w] + 2x'S[u; w]``; ``R = blkdiag(Ru, -Rw)`` with ``Ru`` and ``Rw``
        positive definite (see :func:`game_from_dare`).
    m_u : int
        The number of the minimizer's inputs (``1 <= m_u < B.shape[1]``).
    discount : float
        The discount ``b`` in ``(0, 1]`` of the objective ``sum_t b^t (stage cost)``.
    require_assumption : bool
        As in :func:`certified_dare`.

    Returns
    -------
    CertifiedDARE
        ``X, closed_loop_eigenvalues, G`` first, as ``control.dare`` returns ``X, L, G``.

    Examples
    --------
    >>> import numpy as np
    >>> A, B = [[0.9]], [[-1.0, -0.5]]  # x+ = 0.9 x - u - 0.5 w
    >>> sol = dare_game(A, B, [[1.0]], np.diag([1.0, -4.0]), m_u=1)
    >>> X, E, G = sol[:3]
    >>> bool(abs(E[0] - (0.9 - B[0][0] * G[0, 0] - B[0][1] * G[1, 0])) < 1e-12), sol.point
    (True, 'nash')
    """
    return certified_dare(
        game_from_dare(A, B, Q, R, S, m_u=m_u, discount=discount), require_assumption=require_assumption
    )


# --------------------------------------------------------------------- games from dare arguments
def _definite_block(R: np.ndarray, rows: slice, label: str, sign: float, lqgame_name: str) -> np.ndarray:
    """``sign * R[rows, rows]`` if positive definite (with :class:`lqgame.LQGame`'s floor), else raise."""
    block = sign * R[rows, rows]
    w = np.linalg.eigvalsh(0.5 * (block + block.T))
    floor = 100 * block.shape[0] * EPS * max(abs(w[0]), abs(w[-1]))
    if w[0] <= floor:
        want = "positive definite" if sign > 0 else "negative definite"
        found = (
            f"smallest eigenvalue {sign * w[0]:.6g}" if sign > 0 else f"largest eigenvalue {sign * w[0]:.6g}"
        )
        raise InvalidGameError(
            f"R: expected the {label} block {want} ({lqgame_name} in lqgame's terms); found its {found}"
        )
    return block


def game_from_dare(
    A: Any, B: Any, Q: Any, R: Any, S: Any = None, *, m_u: int, discount: float = 1.0
) -> LQGame:
    """The zero-sum game of ``control.dare``'s arguments, the inputs split after column ``m_u``.

    ``x+ = A x + Bu u + Bw w`` with ``B = [Bu Bw]``, stage cost ``x'Qx + u'Ru u - w'Rw w +
    2x'Su u + 2x'Sw w`` with ``R = blkdiag(Ru, -Rw)``, ``S = [Su Sw]``: lqgame's game
    ``(A, -Bu, -Bw, Q, Ru, Rw)`` with ``S1 = Su``, ``S2 = Sw``.

    Raises
    ------
    InvalidGameError
        A matrix of the wrong shape or with non-finite entries, ``Q`` or ``R`` not symmetric,
        ``R`` with a nonzero ``u``-``w`` block (lqgame's cost has no ``u'w`` term), ``Ru`` not
        positive definite or ``-Rw`` not negative definite; the message names the argument.
    InvalidOptionError
        ``m_u`` not an integer from 1 to ``B.shape[1] - 1``.
    """
    A, B, Q, R = (as_matrix(name, M) for name, M in (("A", A), ("B", B), ("Q", Q), ("R", R)))
    n = A.shape[0]
    if B.shape[0] != n or B.shape[1] < 2:
        raise InvalidGameError(
            f"B: expected shape ({n}, m) with m >= 2 (A is {A.shape[0]}x{A.shape[1]}; the inputs of both "
            f"players); found shape {B.shape}"
        )
    m = B.shape[1]
    m_u = check.positive_integer("m_u", m_u)
    if m_u >= m:
        raise InvalidOptionError(
            f"m_u: expected an integer from 1 to {m - 1} (B has {count_of(m, 'column')}: the first m_u are "
            f"the minimizer's u, the rest the maximizer's w); found {m_u}"
        )
    if R.shape != (m, m):
        raise InvalidGameError(
            f"R: expected shape ({m}, {m}) (B has {count_of(m, 'column')}); found shape {R.shape}"
        )
    S = np.zeros((n, m)) if S is None else as_matrix("S", S)
    if S.shape != (n, m):
        raise InvalidGameError(f"S: expected shape ({n}, {m}) (the shape of B); found shape {S.shape}")
    asym = np.linalg.norm(R - R.T)
    if asym > SYMMETRY_RTOL * np.linalg.norm(R):
        raise InvalidGameError(f"R: expected a symmetric matrix; found ||R - R'||_F = {asym:.3g}")
    coupling = np.linalg.norm(R[:m_u, m_u:], 2)
    if coupling > ZERO_EPS * m * EPS * np.linalg.norm(R, 2):
        raise InvalidGameError(
            f"R: expected the block R[:{m_u}, {m_u}:] between u and w to be zero (lqgame's stage cost has "
            f"no u'w term); found its norm {coupling:.3g}"
        )
    u, w = slice(0, m_u), slice(m_u, m)
    R1 = _definite_block(R, u, f"minimizer's R[:{m_u}, :{m_u}]", 1.0, "R1")
    R2 = _definite_block(R, w, f"maximizer's R[{m_u}:, {m_u}:]", -1.0, f"R2 = -R[{m_u}:, {m_u}:]")
    return LQGame(A, -B[:, u], -B[:, w], Q, R1, R2, S1=S[:, u], S2=S[:, w], discount=discount)


# ---------------------------------------------------------------------- games from StateSpace
def _selection(name: str, value: Any) -> list:
    """The entries of an input/output selection: one index or name, or an iterable of them."""
    if isinstance(value, (str, numbers.Integral)) and not isinstance(value, (bool, np.bool_)):
        return [value]
    if isinstance(value, (list, tuple, range, np.ndarray)):  # ordered: the order given is the game's
        items = list(np.asarray(value).ravel().tolist()) if isinstance(value, np.ndarray) else list(value)
        bad = [
            v for v in items if not isinstance(v, (str, numbers.Integral)) or isinstance(v, (bool, np.bool_))
        ]
        if not bad:
            return items
    raise InvalidOptionError(
        f"{name}: expected an index, a name, or a list of indices and names; found {value!r}"
    )


def _resolve(name: str, value: Any, labels: list[str], kind: str) -> list[int]:
    """Indices of the signals named by ``value`` (indices from 0 or ``labels``), each once."""
    picked: list[int] = []
    for item in _selection(name, value):
        if isinstance(item, str):
            if item not in labels:
                raise InvalidOptionError(
                    f"{name}: expected {kind} names among {', '.join(labels)}; found unknown name {item!r}"
                )
            index = labels.index(item)
        else:
            index = int(item)
            if not 0 <= index < len(labels):
                raise InvalidOptionError(
                    f"{name}: expected {kind} indices from 0 to {len(labels) - 1} (the system has "
                    f"{len(labels)} {kind}s); found {index}"
                )
        if index in picked:
            raise InvalidOptionError(f"{name}: {kind} {labels[index]!r} (index {index}) is listed twice")
        picked.append(index)
    if not picked:
        raise InvalidOptionError(f"{name}: expected at least one {kind}; found none")
    return picked


def _split_inputs(u: Any, w: Any, labels: list[str]) -> tuple[list[int], list[int]]:
    """The minimizer's and the maximizer's input indices: every input exactly once."""
    iu, iw = _resolve("u", u, labels, "input"), _resolve("w", w, labels, "input")

    def named(indices):
        return ", ".join(f"{labels[i]!r} (index {i})" for i in indices)

    both = [i for i in iu if i in iw]
    if both:
        raise InvalidOptionError(f"u, w: expected each input in one of them; found {named(both)} in both")
    neither = [i for i in range(len(labels)) if i not in iu and i not in iw]
    if neither:
        raise InvalidOptionError(
            f"u, w: expected every input of the system in u or in w; found {named(neither)} in neither"
        )
    return iu, iw


def _statespace(sys: Any) -> tuple[np.ndarray, ...]:
    """``(A, B, C, D)`` of a discrete-time ``control.StateSpace``, or a typed error."""
    import control  # python-control: only here, where a StateSpace is read

    if not isinstance(sys, control.StateSpace):
        hint = " (convert it with control.ss)" if isinstance(sys, control.LTI) else ""
        raise InvalidOptionError(
            f"sys: expected a discrete-time control.StateSpace; found {type(sys).__name__}{hint}"
        )
    dt = sys.dt
    if dt is None or dt is False or (dt is not True and not dt > 0):
        what = "an unspecified timebase" if dt is None else "a continuous-time system"
        raise InvalidOptionError(
            f"sys: expected a discrete-time system (dt a positive number or True); found dt = {dt!r} "
            f"({what}); discretize it first, e.g. with control.sample_system(sys, Ts)"
        )
    return tuple(np.array(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))


def _hinf_weights(
    C: np.ndarray, D: np.ndarray, iu: list[int], iw: list[int], iz: list[int], labels: list[str], gamma: float
) -> dict[str, np.ndarray]:
    """``Q = C'C``, ``S1 = C'D_u``, ``R1 = D_u'D_u``, ``R2 = gamma^2 I`` for ``z = C x + D_u u``."""
    Cz, Du, Dw = C[iz], D[np.ix_(iz, iu)], D[np.ix_(iz, iw)]
    p = len(iz)
    scale = max(np.linalg.norm(np.hstack([Cz, Du]), 2), np.finfo(float).tiny)
    d11 = np.linalg.norm(Dw, 2)
    if d11 > ZERO_EPS * (p + len(iw)) * EPS * scale:
        raise InvalidOptionError(
            f"sys: expected the columns of D for w to be zero on the outputs "
            f"{', '.join(labels[i] for i in iz)} (D11 = 0: z = C x + D_u u must not depend on w); "
            f"found ||D11||_2 = {d11:.3g}"
        )
    sv = np.linalg.svd(Du, compute_uv=False)
    if len(sv) < len(iu) or sv[-1] ** 2 <= ZERO_EPS * len(iu) * EPS * sv[0] ** 2:
        raise InvalidOptionError(
            f"sys: expected the columns of D for u to have full column rank {len(iu)} on the chosen outputs "
            f"(so that R1 = D_u'D_u is positive definite); found D_u of shape {Du.shape} with singular "
            f"values {np.array2string(sv, precision=3)}"
        )
    return dict(
        Q=Cz.T @ Cz,
        S1=Cz.T @ Du,
        R1=Du.T @ Du,
        R2=gamma**2 * np.eye(len(iw)),
        S2=np.zeros((C.shape[1], len(iw))),
    )


def game_from_statespace(
    sys: Any,
    *,
    u: Any,
    w: Any,
    gamma: float | None = None,
    outputs: Any = None,
    Q: Any = None,
    R1: Any = None,
    R2: Any = None,
    S1: Any = None,
    S2: Any = None,
    Sigma: Any = None,
    discount: float = 1.0,
) -> LQGame:
    """The zero-sum game of a discrete-time ``control.StateSpace`` whose inputs two players share.

    With ``x+ = A x + Bu u + Bw w`` (``Bu``, ``Bw`` the columns of ``sys.B`` for ``u`` and ``w``),
    the game is lqgame's ``(A, -Bu, -Bw, Q, R1, R2)``: stage cost
    ``x'Qx + u'R1u - w'R2w + 2x'S1u + 2x'S2w`` under ``x+ = A x - B1 u - B2 w``, the minimizer's
    policy ``u = K x`` and the maximizer's ``w = L x``. The weights are either given (``Q``,
    ``R1``, ``R2`` and optionally ``S1``, ``S2``) or, when ``gamma`` is given, those of the
    H-infinity problem ``sum ||z||^2 - gamma^2 ||w||^2`` with ``z = C x + D_u u`` the chosen
    outputs: ``Q = C'C``, ``S1 = C'D_u``, ``R1 = D_u'D_u``, ``R2 = gamma^2 I``.

    Parameters
    ----------
    sys : control.StateSpace
        Discrete time: ``sys.dt`` a positive number or ``True`` (``dt = 0``, continuous time, and
        ``dt = None``, an unspecified timebase, are refused: discretize with
        ``control.sample_system``).
    u, w : int, str or list of them
        The minimizer's and the maximizer's inputs, by index (from 0) or by name
        (``sys.input_labels``), in the order they take in the game; every input exactly once.
    gamma : float, optional
        The H-infinity level: the weights come from ``C`` and ``D`` as above. Then ``Q``, ``R1``,
        ``R2``, ``S1``, ``S2`` must not be given.
    outputs : int, str or list of them, optional
        With ``gamma``: the outputs that form ``z`` (all by default). The columns of ``D`` for
        ``w`` must vanish on them (``D11 = 0``) and those for ``u`` have full column rank.
    Q, R1, R2, S1, S2 : array_like, optional
        Without ``gamma``: the weights in lqgame's names (``Q``, ``R1``, ``R2`` required).
    Sigma : array_like, optional
        The initial state's covariance (the identity by default).
    discount : float
        The discount ``b`` in ``(0, 1]`` of the objective ``sum_t b^t (stage cost)``.

    Returns
    -------
    LQGame

    Raises
    ------
    InvalidOptionError
        ``sys`` not a discrete-time ``StateSpace``; an input or output selection with an unknown
        name, an index out of range, a repetition, or (``u`` and ``w``) an overlap or an input in
        neither; weights both given and implied by ``gamma``, or missing; ``gamma`` not positive;
        ``D11 != 0`` or ``D_u`` rank deficient.
    InvalidGameError
        A weight of the wrong shape or not definite as :class:`lqgame.LQGame` requires.

    Examples
    --------
    >>> import control
    >>> plant = control.ss([[0.9]], [[1.0, 0.5]], [[1.0], [0.0]], [[0.0, 0.0], [1.0, 0.0]], dt=True,
    ...                    inputs=["u", "d"], outputs=["x", "effort"])
    >>> game = game_from_statespace(plant, u="u", w="d", gamma=2.0)
    >>> game.B1.tolist(), game.B2.tolist(), game.R2.tolist()
    ([[-1.0]], [[-0.5]], [[4.0]])
    """
    A, B, C, D = _statespace(sys)
    inputs, output_labels = list(sys.input_labels), list(sys.output_labels)
    iu, iw = _split_inputs(u, w, inputs)
    given = {k: v for k, v in dict(Q=Q, R1=R1, R2=R2, S1=S1, S2=S2).items() if v is not None}
    if gamma is not None:
        gamma = check.positive_number("gamma", gamma)
        if given:
            raise InvalidOptionError(
                f"{', '.join(given)}: expected no explicit weights with gamma (the H-infinity convention "
                f"sets Q = C'C, S1 = C'D_u, R1 = D_u'D_u, R2 = gamma^2 I); found them given"
            )
        iz = (
            list(range(len(output_labels)))
            if outputs is None
            else _resolve("outputs", outputs, output_labels, "output")
        )
        weights = _hinf_weights(C, D, iu, iw, iz, output_labels, gamma)
    else:
        if outputs is not None:
            raise InvalidOptionError(
                "outputs: expected it only with gamma (the outputs form z in the H-infinity convention); "
                "found outputs without gamma"
            )
        missing = [k for k in ("Q", "R1", "R2") if k not in given]
        if missing:
            raise InvalidOptionError(
                f"{', '.join(missing)}: expected the weights Q, R1, R2 (or gamma for the H-infinity "
                f"convention); found {', '.join(missing)} missing"
            )
        weights = given
    return LQGame(A, -B[:, iu], -B[:, iw], Sigma=Sigma, discount=discount, **weights)
