"""The zero-sum LQ game as an immutable, validated value object.

Conventions (those of the paper, see the corrections page, "Conventions"):

- dynamics ``x(k+1) = A x(k) - B1 u1(k) - B2 u2(k)``;
- policies ``u1 = K x`` (player 1, the minimizer) and ``u2 = L x`` (player 2,
  the maximizer); closed loop ``A_KL = A - B1 K - B2 L``;
- stage cost ``x'Qx + u1'R1u1 - u2'R2u2 + 2x'S1u1 + 2x'S2u2`` with ``R1, R2``
  positive definite, ``Q`` symmetric (possibly indefinite) and the cross terms
  ``S1``, ``S2`` zero unless given;
- objective ``f(K, L) = sum_t discount^t E[stage cost] = Tr(X Sigma)`` with ``Sigma``
  positive definite (default the identity) and ``discount`` in ``(0, 1]`` (default 1).

A game with a discount or cross terms is the paper's game after an exact change of
variables, :meth:`LQGame.folded`: ``A~ = sqrt(b) (A + B1 R1^{-1} S1' - B2 R2^{-1} S2')``,
``B1~ = sqrt(b) B1``, ``B2~ = sqrt(b) B2``, ``Q~ = Q - S1 R1^{-1} S1' + S2 R2^{-1} S2'``, with
``K = K~ - R1^{-1} S1'`` and ``L = L~ + R2^{-1} S2'``; ``X`` and the value of every pair of
policies are the same. Every algorithm runs on the folded game and reports in the user's
coordinates (:meth:`LQGame.user_policy`, :meth:`LQGame.folded_policy`).
"""

from __future__ import annotations

import json
import math
import os
import reprlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from . import validation
from .errors import InvalidGameError, InvalidOptionError, count_of
from .linalg import EPS, readonly, symmetric_eig_extremes
from .validation import describe, non_real_entry

__all__ = [
    "LQGame",
    "as_matrix",
    "load_game",
    "parse_game",
    "save_game",
    "unfolded",
    "MAX_GAME_FILE_BYTES",
    "GAME_CONVENTION",
    "game_policy",
    "game_square",
]

#: the sign convention of every gain of a game: the paper's, a minus in front of each player's input
#: (the documentation's conventions page has the table of lqgame's, python-control's and QuantEcon's)
GAME_CONVENTION = "u1 = K x, u2 = L x, x+ = A x - B1 u1 - B2 u2"

#: relative tolerance for the symmetry test: ``||M - M'||_F <= SYMMETRY_RTOL ||M||_F``
SYMMETRY_RTOL = 1e-10

_MATRIX_NAMES = ("A", "B1", "B2", "Q", "R1", "R2", "Sigma")
#: the optional keys of a game file, beside the matrices: cross terms and the discount factor
_EXTRA_NAMES = ("S1", "S2", "discount")


def as_matrix(name: str, value: Any) -> np.ndarray:
    """Convert ``value`` to a finite real 2-D float array, or raise.

    Raises
    ------
    InvalidGameError
        Naming ``name`` and what was wrong: ragged or non-numeric entries,
        complex or boolean entries, a dimension other than 2, NaN or inf.
    """
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError) as exc:
        raise InvalidGameError(
            f"{name}: expected a rectangular 2-D array of real numbers "
            f"(rows of equal length); could not read it ({exc})"
        ) from None
    if arr.dtype.kind not in "iuf":
        kinds = {
            "b": "booleans",
            "c": "complex numbers",
            "U": "strings",
            "S": "bytes",
            "O": "mixed or missing entries",
        }
        found = kinds.get(arr.dtype.kind, f"dtype {arr.dtype}")
        raise InvalidGameError(f"{name}: expected a 2-D array of real numbers; found {found}")
    hidden = None if isinstance(value, np.ndarray) else non_real_entry(value)
    if hidden is not None:  # numpy reads True in [[0.5, True]] as 1.0
        raise InvalidGameError(
            f"{name}: expected a 2-D array of real numbers; found {describe(hidden[1])} at index {hidden[0]}"
        )
    if arr.ndim != 2:
        raise InvalidGameError(
            f"{name}: expected a 2-D array (a matrix; write a 1x1 matrix as [[x]]); "
            f"found an array of shape {arr.shape}"
        )
    arr = np.array(arr, dtype=float)
    if not np.all(np.isfinite(arr)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise InvalidGameError(f"{name}: expected finite entries; found {arr[bad]} at index {bad}")
    return arr


def _check_shape(name: str, arr: np.ndarray, expected: tuple[int, int], why: str) -> None:
    if arr.shape != expected:
        raise InvalidGameError(f"{name}: expected shape {expected} ({why}); found shape {arr.shape}")


def _check_symmetric(name: str, arr: np.ndarray) -> np.ndarray:
    scale = np.linalg.norm(arr)
    asym = np.linalg.norm(arr - arr.T)
    if asym > SYMMETRY_RTOL * scale:
        raise InvalidGameError(
            f"{name}: expected a symmetric matrix; found ||{name} - {name}'||_F = {asym:.3g} "
            f"against ||{name}||_F = {scale:.3g}"
        )
    return 0.5 * (arr + arr.T)


def _check_positive_definite(name: str, arr: np.ndarray) -> None:
    w = np.linalg.eigvalsh(arr)
    floor = 100 * arr.shape[0] * EPS * max(abs(w[-1]), abs(w[0]))
    if w[0] <= floor:
        what = "singular" if abs(w[0]) <= floor else "indefinite" if w[-1] > 0 else "negative definite"
        raise InvalidGameError(
            f"{name}: expected a positive definite matrix; found it {what} "
            f"(smallest eigenvalue {w[0]:.6g}, largest {w[-1]:.6g})"
        )


def _cross_term(name: str, value: Any, n: int, m: int) -> np.ndarray:
    """A cross term of shape ``(n, m)``: zero when ``value`` is None."""
    if value is None:
        return np.zeros((n, m))
    arr = as_matrix(name, value)
    player = "B1" if name == "S1" else "B2"
    _check_shape(name, arr, (n, m), f"A is {n}x{n} and {player} has {count_of(m, 'column')}")
    return arr


def _discount(value: Any) -> float:
    """The discount factor, a real number in ``(0, 1]``."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
    if not (ok and np.isfinite(value) and 0.0 < value <= 1.0):
        found = _short(value) if ok or value is None else f"{type(value).__name__} {_REPR.repr(value)}"
        raise InvalidGameError(f"discount: expected a number in (0, 1]; found {_short(found)}")
    return float(value)


@dataclass(frozen=True, eq=False)
class LQGame:
    """A two-player zero-sum linear-quadratic dynamic game.

    Parameters
    ----------
    A : (n, n) array_like
        State matrix.
    B1 : (n, m1) array_like
        Input matrix of player 1 (the minimizer, policy ``K``).
    B2 : (n, m2) array_like
        Input matrix of player 2 (the maximizer, policy ``L``).
    Q : (n, n) array_like
        Symmetric state cost; may be indefinite.
    R1 : (m1, m1) array_like
        Symmetric positive definite control cost of player 1.
    R2 : (m2, m2) array_like
        Symmetric positive definite control cost of player 2 (it enters the
        stage cost with a minus sign).
    Sigma : (n, n) array_like, optional
        Symmetric positive definite covariance of the initial state; the
        identity by default.
    S1 : (n, m1) array_like, optional
        Cross term of player 1 in the stage cost (``2 x'S1 u1``); zero by default.
    S2 : (n, m2) array_like, optional
        Cross term of player 2 in the stage cost (``2 x'S2 u2``); zero by default.
    discount : float, optional
        Discount factor ``b`` in ``(0, 1]`` of the objective ``sum_t b^t (stage cost)``;
        1 by default. A pair of policies is stabilizing when
        ``rho(sqrt(b) (A - B1 K - B2 L)) < 1``.

    Raises
    ------
    InvalidGameError
        If an entry is not finite or not real, a shape does not match, ``Q``,
        ``R1``, ``R2`` or ``Sigma`` is not symmetric (relative to its scale,
        tolerance ``1e-10``), ``R1``, ``R2`` or ``Sigma`` is not positive
        definite, or ``discount`` is not in ``(0, 1]``. The message names the
        argument, what was expected and what was found.

    Notes
    -----
    Validation happens once, here; the stored arrays are float copies, made
    exactly symmetric where they must be, and read-only. Whether the game has
    a saddle point or is stabilizable is not validation: see
    :func:`lqgame.assumption_report`.

    Examples
    --------
    >>> g = LQGame(A=[[0.9]], B1=[[1.0]], B2=[[0.5]], Q=[[1.0]], R1=[[1.0]], R2=[[4.0]])
    >>> g.n, g.m1, g.m2
    (1, 1, 1)
    """

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    Q: np.ndarray
    R1: np.ndarray
    R2: np.ndarray
    Sigma: np.ndarray = field(default=None)  # type: ignore[assignment]
    S1: np.ndarray = field(default=None, kw_only=True)  # type: ignore[assignment]
    S2: np.ndarray = field(default=None, kw_only=True)  # type: ignore[assignment]
    discount: float = field(default=1.0, kw_only=True)

    def __post_init__(self) -> None:
        A = as_matrix("A", self.A)
        if A.shape[0] != A.shape[1] or A.shape[0] == 0:
            raise InvalidGameError(f"A: expected a non-empty square matrix; found shape {A.shape}")
        n = A.shape[0]
        B1 = as_matrix("B1", self.B1)
        B2 = as_matrix("B2", self.B2)
        for name, B in (("B1", B1), ("B2", B2)):
            if B.shape[0] != n or B.shape[1] == 0:
                raise InvalidGameError(
                    f"{name}: expected shape ({n}, m) with m >= 1 (A is {n}x{n}); found shape {B.shape}"
                )
        m1, m2 = B1.shape[1], B2.shape[1]
        Q = as_matrix("Q", self.Q)
        _check_shape("Q", Q, (n, n), f"A is {n}x{n}")
        R1 = as_matrix("R1", self.R1)
        _check_shape("R1", R1, (m1, m1), f"B1 has {count_of(m1, 'column')}")
        R2 = as_matrix("R2", self.R2)
        _check_shape("R2", R2, (m2, m2), f"B2 has {count_of(m2, 'column')}")
        Sigma = np.eye(n) if self.Sigma is None else as_matrix("Sigma", self.Sigma)
        _check_shape("Sigma", Sigma, (n, n), f"A is {n}x{n}")
        Q = _check_symmetric("Q", Q)
        R1 = _check_symmetric("R1", R1)
        R2 = _check_symmetric("R2", R2)
        Sigma = _check_symmetric("Sigma", Sigma)
        for name, M in (("R1", R1), ("R2", R2), ("Sigma", Sigma)):
            _check_positive_definite(name, M)
        for name, M in zip(_MATRIX_NAMES, (A, B1, B2, Q, R1, R2, Sigma)):
            object.__setattr__(self, name, readonly(M))
        object.__setattr__(self, "S1", readonly(_cross_term("S1", self.S1, n, m1)))
        object.__setattr__(self, "S2", readonly(_cross_term("S2", self.S2, n, m2)))
        object.__setattr__(self, "discount", _discount(self.discount))

    # ------------------------------------------------------------------ sizes
    @property
    def n(self) -> int:
        """State dimension."""
        return self.A.shape[0]

    @property
    def m1(self) -> int:
        """Input dimension of player 1 (``K`` is ``m1 x n``)."""
        return self.B1.shape[1]

    @property
    def m2(self) -> int:
        """Input dimension of player 2 (``L`` is ``m2 x n``)."""
        return self.B2.shape[1]

    # ----------------------------------------------------------- role swap
    def mirrored(self) -> LQGame:
        """The same game seen with the players' roles swapped (ERRATA 13).

        Returns the game ``(A, B2, B1, -Q, R2, R1, Sigma)`` (cross terms ``S1 -> -S2``,
        ``S2 -> -S1``, the same discount): its minimizer is the original maximizer and its
        value matrix is ``W = -X``. A K-leader on this game is an L-leader on the mirrored
        one, which is how :func:`lqgame.solve` runs Algorithm 3 without a second loop.
        """
        return _unchecked(
            A=self.A,
            B1=self.B2,
            B2=self.B1,
            Q=readonly(-self.Q),
            R1=self.R2,
            R2=self.R1,
            Sigma=self.Sigma,
            S1=readonly(-self.S2),
            S2=readonly(-self.S1),
            discount=self.discount,
        )

    # ----------------------------------------------------------- the folded game
    @property
    def is_standard(self) -> bool:
        """True for the paper's form: no cross terms and no discount (then ``folded()`` is the game)."""
        return self._folding[0] is self

    def folded(self) -> LQGame:
        """The paper's game equivalent to this one, by an exact change of variables.

        ``(A~, B1~, B2~, Q~, R1, R2, Sigma)`` with ``A~ = sqrt(b) (A + B1 R1^{-1} S1' - B2 R2^{-1} S2')``,
        ``Bi~ = sqrt(b) Bi`` and ``Q~ = Q - S1 R1^{-1} S1' + S2 R2^{-1} S2'`` (``b`` the discount):
        for every pair of policies the value matrix and the value are those of
        ``(K~, L~) = (K + R1^{-1} S1', L - R2^{-1} S2')`` on the folded game. The game itself
        when it is already of that form.

        Examples
        --------
        >>> import numpy as np
        >>> g = LQGame(A=[[0.9]], B1=[[1.0]], B2=[[0.5]], Q=[[1.0]], R1=[[1.0]], R2=[[4.0]],
        ...            S1=[[0.2]], discount=0.9)
        >>> f = g.folded()
        >>> bool(np.isclose(f.A[0, 0], np.sqrt(0.9) * (0.9 + 0.2))), f.is_standard
        (True, True)
        """
        return self._folding[0]

    @cached_property
    def _folding(self) -> tuple[LQGame, np.ndarray, np.ndarray]:
        """``(folded game, R1^{-1} S1', R2^{-1} S2')``, computed once."""
        if self.discount == 1.0 and not self.S1.any() and not self.S2.any():
            return self, None, None
        F1 = np.linalg.solve(self.R1, self.S1.T)
        F2 = np.linalg.solve(self.R2, self.S2.T)
        root = np.sqrt(self.discount)
        Q = 0.5 * (self.Q - self.S1 @ F1 + self.S2 @ F2)
        folded = _unchecked(
            A=readonly(root * (self.A + self.B1 @ F1 - self.B2 @ F2)),
            B1=readonly(root * self.B1),
            B2=readonly(root * self.B2),
            Q=readonly(Q + Q.T),
            R1=self.R1,
            R2=self.R2,
            Sigma=self.Sigma,
            S1=readonly(np.zeros_like(self.S1)),
            S2=readonly(np.zeros_like(self.S2)),
            discount=1.0,
        )
        return folded, F1, F2

    @cached_property
    def _R1_norm(self) -> float:
        """``||R1||_2``, the largest eigenvalue of the positive definite ``R1`` (computed once: the follower's
        curvature test reads it at every solve)."""
        return symmetric_eig_extremes(self.R1)[1]

    def folded_policy(self, player: str, P: np.ndarray) -> np.ndarray:
        """A policy of ``player`` (``"K"`` or ``"L"``) in the folded game's coordinates.

        ``K~ = K + R1^{-1} S1'``, ``L~ = L - R2^{-1} S2'``; ``P`` itself for a standard game.
        """
        _, F1, F2 = self._folding
        if F1 is None:
            return P
        return P + F1 if player == "K" else P - F2

    def user_policy(self, player: str, P: np.ndarray) -> np.ndarray:
        """A folded game's policy of ``player`` in this game's coordinates (undoes :meth:`folded_policy`)."""
        _, F1, F2 = self._folding
        if F1 is None:
            return P
        return P - F1 if player == "K" else P + F2

    # ------------------------------------------------------------ value API
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, LQGame):
            return NotImplemented
        same = all(np.array_equal(getattr(self, k), getattr(other, k)) for k in _MATRIX_NAMES + ("S1", "S2"))
        return same and self.discount == other.discount

    __hash__ = object.__hash__

    def __repr__(self) -> str:
        extra = "" if self.discount == 1.0 else f", discount={self.discount:g}"
        if self.S1.any() or self.S2.any():
            extra += ", cross terms"
        return f"LQGame(n={self.n}, m1={self.m1}, m2={self.m2}{extra})"

    def to_dict(self) -> dict[str, Any]:
        """The game as a JSON-ready dict of nested lists (keys ``A`` … ``Sigma``).

        ``S1``, ``S2`` and ``discount`` appear only when they differ from their defaults, so a
        game of the paper's form writes exactly its seven matrices.
        """
        out: dict[str, Any] = {k: getattr(self, k).tolist() for k in _MATRIX_NAMES}
        for name in ("S1", "S2"):
            if getattr(self, name).any():
                out[name] = getattr(self, name).tolist()
        if self.discount != 1.0:
            out["discount"] = self.discount
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> LQGame:
        """Build a game from a mapping with keys ``A, B1, B2, Q, R1, R2`` and optional ``Sigma``, ``S1``,
        ``S2`` and ``discount``.

        Raises
        ------
        InvalidGameError
            If ``data`` is not a mapping, a required key is missing, an unknown
            key is present, or a matrix fails validation.
        """
        if not isinstance(data, Mapping):
            raise InvalidGameError(
                f"game: expected a JSON object with keys A, B1, B2, Q, R1, R2 (and optional Sigma, S1, S2, "
                f"discount); found {type(data).__name__}"
            )
        missing = [k for k in _MATRIX_NAMES[:-1] if k not in data]
        if missing:
            raise InvalidGameError(f"game: missing required key(s) {', '.join(missing)}")
        known = _MATRIX_NAMES + _EXTRA_NAMES
        unknown = sorted(_short(str(k), 40) for k in set(data) - set(known))
        if unknown:
            raise InvalidGameError(f"game: unknown key(s) {', '.join(unknown)}; expected {', '.join(known)}")
        return cls(**{k: data[k] for k in known if k in data})


#: what a message calls each player's policy
_POLICY_WORDS = {"K": "player 1's policy K", "L": "player 2's policy L"}


def game_policy(game: LQGame, player: str, value: Any, name: str) -> np.ndarray:
    """``value`` as a policy of ``player`` (``"K"``: ``(m1, n)``, ``"L"``: ``(m2, n)``) of ``game``.

    How the kernels check their arguments: :class:`InvalidOptionError` naming ``name`` when ``game`` is
    no :class:`LQGame`, or ``value`` not a finite real matrix of the player's shape.
    """
    validation.instance("game", game, LQGame, "an LQGame")
    m = game.m1 if player == "K" else game.m2
    return validation.real_matrix(name, value, (m, game.n), _POLICY_WORDS[player])


def game_square(game: LQGame, value: Any, name: str, what: str) -> np.ndarray:
    """``value`` as an ``(n, n)`` matrix of ``game`` (a value or state matrix; ``what`` names it)."""
    validation.instance("game", game, LQGame, "an LQGame")
    return validation.real_matrix(name, value, (game.n, game.n), what)


def unfolded(game: LQGame, *, S1: Any = None, S2: Any = None, discount: float = 1.0) -> LQGame:
    """The game with a discount and cross terms whose folded form is ``game`` (up to rounding).

    The inverse of :meth:`LQGame.folded`: ``B1 = B1~ / sqrt(b)``, ``B2 = B2~ / sqrt(b)``,
    ``A = A~ / sqrt(b) - B1 R1^{-1} S1' + B2 R2^{-1} S2'`` and ``Q = Q~ + S1 R1^{-1} S1' - S2 R2^{-1} S2'``.
    A game built this way from a game of known Assumption 1 kind keeps that kind exactly
    (the property suite draws its discounted games and games with cross terms so).

    Examples
    --------
    >>> import numpy as np
    >>> g = LQGame(A=[[0.9]], B1=[[1.0]], B2=[[0.5]], Q=[[1.0]], R1=[[1.0]], R2=[[4.0]])
    >>> u = unfolded(g, S1=[[0.3]], discount=0.8)
    >>> bool(np.allclose(u.folded().A, g.A)), bool(np.allclose(u.folded().Q, g.Q))
    (True, True)
    """
    if not game.is_standard:
        raise InvalidGameError("game: expected a game of the paper's form (no discount, no cross terms)")
    beta = _discount(discount)
    S1 = _cross_term("S1", S1, game.n, game.m1)
    S2 = _cross_term("S2", S2, game.n, game.m2)
    root = np.sqrt(beta)
    B1, B2 = game.B1 / root, game.B2 / root
    F1, F2 = np.linalg.solve(game.R1, S1.T), np.linalg.solve(game.R2, S2.T)
    A = game.A / root - B1 @ F1 + B2 @ F2
    Q = game.Q + S1 @ F1 - S2 @ F2
    return LQGame(A, B1, B2, 0.5 * (Q + Q.T), game.R1, game.R2, game.Sigma, S1=S1, S2=S2, discount=beta)


#: the largest game file read, in bytes: 256 MiB holds four dense n x n matrices of a game with
#: n = 1,800 at full precision (about 20 characters a number), far beyond what lqgame solves in
#: minutes; the cap keeps a wrong path (``/dev/zero``, a disk image) from filling the memory
MAX_GAME_FILE_BYTES = 256 * 2**20


def load_game(path: str | os.PathLike) -> LQGame:
    """Read a game file (a JSON object, see :meth:`LQGame.from_dict` and :func:`parse_game`).

    Raises
    ------
    InvalidGameError
        If the file cannot be read (missing, a directory, no permission), is larger than
        :data:`MAX_GAME_FILE_BYTES`, is not UTF-8 JSON, or holds an invalid game; the
        message starts with the path and names the problem (see :func:`parse_game`).
    InvalidOptionError
        If ``path`` is not a ``str`` or ``os.PathLike``.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise InvalidOptionError(
            f"path: expected a file path (str or os.PathLike); found {type(path).__name__}"
        )
    source = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_GAME_FILE_BYTES + 1)
    except IsADirectoryError:
        raise InvalidGameError(f"{source}: cannot read game file (it is a directory)") from None
    except OSError as exc:
        raise InvalidGameError(f"{source}: cannot read game file ({exc.strerror or exc})") from None
    return parse_game(data, source=source)


def parse_game(data: bytes | str, *, source: str = "<string>", noun: str = "file") -> LQGame:
    """Build a game from the text of a game file: UTF-8 JSON, one object (:meth:`LQGame.from_dict`).

    Stricter than :func:`json.loads`, so that a malformed file is an input error with one clear
    message and never a crash or a silent guess: a repeated key in an object is refused (JSON
    parsers disagree on which value wins), as are invalid UTF-8 (a UTF-8 byte-order mark is
    skipped), an empty text, a number beyond the range of a double (``1e400``, or an integer
    literal of 400 digits, which ``json`` would read as infinity or as an integer NumPy cannot
    hold), nesting deeper than the parser's recursion limit, and a text longer than
    :data:`MAX_GAME_FILE_BYTES`. Every number is read as a float. ``NaN`` and ``Infinity``
    (which Python's ``json`` accepts) reach the validation of :class:`LQGame`, which names the
    matrix and the index.

    Parameters
    ----------
    data : bytes or str
        The file's content (bytes are decoded as UTF-8).
    source : str
        What the messages name first: the path, or ``"<stdin>"``.
    noun : str
        What ``data`` is called in the messages (``"file"``; ``"input"`` for standard input).

    Raises
    ------
    InvalidGameError
        ``"<source>: <problem>"``, one line.

    Examples
    --------
    >>> parse_game('{"A": [[0.9]], "B1": [[1]], "B2": [[0.5]], "Q": [[1]], "R1": [[1]], "R2": [[4]]}')
    LQGame(n=1, m1=1, m2=1)
    >>> parse_game('{"A": [[0.9]], "A": [[0.8]]}', source="g.json")
    Traceback (most recent call last):
    ...
    lqgame.errors.InvalidGameError: g.json: repeated key "A" in a JSON object (each key may appear once)
    """
    if len(data) > MAX_GAME_FILE_BYTES:
        raise InvalidGameError(
            f"{source}: {noun} larger than {MAX_GAME_FILE_BYTES // 2**20} MiB; not a game file lqgame reads"
        )
    if isinstance(data, (bytes, bytearray)):
        try:
            data = bytes(data).decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            byte = exc.object[exc.start]
            what = "not a text file" if noun == "file" else f"{noun} not text"
            raise InvalidGameError(
                f"{source}: {what} (byte 0x{byte:02x} at offset {exc.start} is not valid UTF-8); "
                "a game file is UTF-8 JSON"
            ) from None
    elif data.startswith("\ufeff"):
        data = data[1:]
    if not data.strip():
        raise InvalidGameError(
            f"{source}: empty {noun}; expected a JSON object with keys {', '.join(_MATRIX_NAMES[:-1])}"
        )
    overflows: list[str] = []

    def number(text: str) -> float:  # every JSON number, as a float; an overflow is marked
        value = float(text)
        if math.isinf(value):
            overflows.append(text)
            value = _Overflow(value)
        return value

    try:
        obj = json.loads(data, object_pairs_hook=_unique_keys, parse_float=number, parse_int=number)
    except InvalidGameError as exc:
        raise InvalidGameError(f"{source}: {exc}") from None
    except json.JSONDecodeError as exc:
        raise InvalidGameError(
            f"{source}: malformed JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}"
        ) from None
    except RecursionError:
        raise InvalidGameError(
            f"{source}: JSON nested too deeply for the parser (a game file nests three levels: "
            "an object of matrices, each a list of rows)"
        ) from None
    if overflows:
        text = (
            overflows[0]
            if len(overflows[0]) <= 24
            else f"{overflows[0][:12]}... ({len(overflows[0])} digits)"
        )
        raise InvalidGameError(
            f"{source}: {_first_overflow(obj)}: the number {text} is beyond the range of a double "
            f"(magnitude above {np.finfo(float).max:.4g}); expected finite entries"
        )
    try:
        return LQGame.from_dict(obj)
    except InvalidGameError as exc:
        raise InvalidGameError(f"{source}: {exc}") from None


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """``object_pairs_hook`` of :func:`parse_game`: a dict, or an error naming a repeated key."""
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise InvalidGameError(
                f"repeated key {json.dumps(_short(key, 40))} in a JSON object (each key may appear once)"
            )
        out[key] = value
    return out


class _Overflow(float):
    """A JSON number beyond the range of a double (read as infinity), marked for :func:`_first_overflow`."""


def _first_overflow(obj: Any) -> str:
    """Where the first :class:`_Overflow` in ``obj`` sits, in document order: ``"A at index (0, 1)"``.

    A walk of the parsed object without recursion (its depth is bounded by the parser's only).
    """
    stack: list[tuple[Any, str, tuple[int, ...]]] = []
    if isinstance(obj, dict):
        stack = [(v, str(k), ()) for k, v in reversed(obj.items())]
    elif isinstance(obj, list):
        stack = [(obj, "game", ())]
    while stack:
        value, key, index = stack.pop()
        if isinstance(value, _Overflow):
            return f"{_short(key, 40)} at index {index}" if index else _short(key, 40)
        if isinstance(value, list):
            stack.extend((v, key, index + (i,)) for i, v in reversed(list(enumerate(value))))
        elif isinstance(value, dict):
            stack.extend((v, f"{key}.{k}", index) for k, v in reversed(value.items()))
    return "a number"  # pragma: no cover - every marked number is in the parsed object


_REPR = reprlib.Repr()  # short reprs for messages (Python 3.11's Repr takes no arguments)
_REPR.maxlevel, _REPR.maxlist, _REPR.maxstring, _REPR.maxother = 2, 4, 40, 40


def _short(value: Any, limit: int = 60) -> str:
    """``value`` for a one-line message: its ``str`` for a string, else its ``repr``, cut at ``limit``."""
    text = value if isinstance(value, str) else _REPR.repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def save_game(game: LQGame, path: str | os.PathLike) -> None:
    """Write ``game`` as a JSON game file that :func:`load_game` reads back exactly."""
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(game.to_dict(), fh, indent=1)
        fh.write("\n")


def _unchecked(**fields) -> LQGame:
    """An :class:`LQGame` from arrays that are already validated, read-only and of matching shapes."""
    game = object.__new__(LQGame)
    for name, value in fields.items():
        object.__setattr__(game, name, value)
    return game
