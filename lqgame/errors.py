"""The exceptions lqgame raises.

Every failure is one of a few named types, so callers can tell bad input from a
game outside the paper's assumptions from an algorithm that left the set where
its theory holds:

- :class:`InvalidGameError` (a ``ValueError``): a matrix is malformed (shape,
  symmetry, definiteness, non-finite entries) or an option is invalid.
- :class:`InvalidOptionError` (a ``ValueError``): an option is unknown, out of
  range, or an invalid combination.
- :class:`AssumptionError`: the game or the start violates Assumption 1 or the
  admissibility conditions of a theorem.
- :class:`UnresolvedError` (an :class:`AssumptionError`): a condition of Assumption 1 (or the GARE's
  solution it rests on) cannot be decided in double precision at the game's scale: its margin is
  within the rounding of its own computation, which the message gives.
- :class:`NotStabilizingError`: an iterate left the stabilizing (admissible)
  set, e.g. after a step beyond the admissible range, or a numerical solve
  failed at an iterate.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "LQGameError",
    "InvalidGameError",
    "InvalidOptionError",
    "AssumptionError",
    "UnresolvedError",
    "NotStabilizingError",
    "PlayerWords",
    "PLAYER_WORDS",
    "Option",
    "count_of",
]


@dataclass(frozen=True)
class PlayerWords:
    """How a message names one player's problem (the fields a message template may use).

    Attributes
    ----------
    player : str
        ``"player 1 (K)"`` or ``"player 2 (L)"``.
    policy, other : str
        The player's policy and the other player's (``"K"``, ``"L"``).
    curvature : str
        The player's curvature at a value matrix ``X``: ``R1 + B1'XB1`` or ``R2 - B2'XB2``.
    R, B, sign : str
        Its pieces (``"R1"``, ``"B1"``, ``"+"`` or ``"R2"``, ``"B2"``, ``"-"``), for the curvature at
        another value matrix: ``{R} {sign} {B}'X_i{B}``.
    objective : str
        The player's objective at the other's fixed policy: ``f(., L)`` or ``f(K, .)``.
    optimum, bound : str
        ``"minimizer"`` and ``"below"`` for player 1, ``"maximizer"`` and ``"above"`` for player 2.
    """

    player: str
    policy: str
    other: str
    curvature: str
    R: str
    B: str
    sign: str
    objective: str
    optimum: str
    bound: str


#: the two players' words; a K-leader's follower (player 2) runs as player 1 of the mirrored game, and its
#: messages are worded for player 2 where the run returns to the user (:class:`lqgame.frame.Frame`)
PLAYER_WORDS = {
    1: PlayerWords("player 1 (K)", "K", "L", "R1 + B1'XB1", "R1", "B1", "+", "f(., L)", "minimizer", "below"),
    2: PlayerWords("player 2 (L)", "L", "K", "R2 - B2'XB2", "R2", "B2", "-", "f(K, .)", "maximizer", "above"),
}


@dataclass(frozen=True)
class Option:
    """An option and its value in a message: ``init='auto'`` in Python, ``--init auto`` on the command line.

    A message template names it as a field (``"try {init}"`` with ``init=Option("init", "auto")``); the
    error renders it as a keyword, and :meth:`LQGameError.for_command_line` as a flag.

    Attributes
    ----------
    name : str
        The keyword (``max_iter``); its flag is ``--max-iter``.
    value : object
        Its value.
    """

    name: str
    value: object

    def words(self, style: str) -> str:
        """``name=value`` (``style="python"``) or ``--name value`` (``style="command line"``)."""
        if style == "command line":
            return f"--{self.name.replace('_', '-')} {self.value}"
        return f"{self.name}={self.value!r}"


def count_of(n: int, noun: str) -> str:
    """``"1 column"``, ``"2 columns"``: a count with its noun in the right number."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


class LQGameError(Exception):
    """Base class of every error lqgame raises on purpose.

    A message is either plain text, or a *template* worded for a player: ``player`` (1 or 2) and
    ``fields`` fill its ``{...}`` names, the player's from :data:`PLAYER_WORDS` (``{curvature}``,
    ``{objective}``, ...) and any others from ``fields`` (the matrix, the quantity and its value).
    Raised inside a working frame (a K-leader's follower is player 1 of the mirrored game), it is
    worded again for the user's player at the edge (:meth:`for_player`), from its fields, never by
    rewriting the text.
    """

    #: short machine-readable name used by the command line's JSON output
    kind = "error"
    #: how an :class:`Option` field is worded: ``"python"`` or ``"command line"``
    style = "python"

    def __init__(self, message: str, *, player: int | None = None, **fields):
        self.template, self.player, self.fields = message, player, fields
        super().__init__(self._render())

    def _render(self) -> str:
        fields = {k: v.words(self.style) if isinstance(v, Option) else v for k, v in self.fields.items()}
        if self.player is None:
            return self.template.format(**fields) if fields else self.template
        words = PLAYER_WORDS[self.player]
        return self.template.format(**{**words.__dict__, **fields})

    def for_command_line(self) -> LQGameError:
        """The same error with its options worded as the command line's flags (itself when it names none)."""
        if not any(isinstance(v, Option) for v in self.fields.values()):
            return self
        other = type(self).__new__(type(self))
        other.__dict__.update(self.__dict__)
        other.style = "command line"
        Exception.__init__(other, other._render())
        return other

    def for_player(self, player: int) -> LQGameError:
        """The same error worded for ``player`` (itself when it has no player's words)."""
        if self.player is None or self.player == player:
            return self
        other = type(self).__new__(type(self))
        other.__dict__.update(self.__dict__)
        other.player = player
        Exception.__init__(other, other._render())
        return other

    def __reduce__(self):  # pickled (process pools) as its type, text and history
        return (_rebuild, (type(self), self.args[0], getattr(self, "history", ())))


def _rebuild(cls, message: str, history: tuple):
    """An error from its pickled text (its template's fields are not pickled)."""
    exc = cls.__new__(cls)
    LQGameError.__init__(exc, message.replace("{", "{{").replace("}", "}}"))
    if history:
        exc.history = history
    return exc


class InvalidGameError(LQGameError, ValueError):
    """A game matrix is malformed.

    The message names the argument, what was expected and what was found.
    """

    kind = "invalid-input"


class InvalidOptionError(LQGameError, ValueError):
    """An option of a call is invalid: unknown name, out of range, wrong shape,
    or an invalid combination (e.g. a K-leader with the projected update)."""

    kind = "invalid-input"


class AssumptionError(LQGameError):
    """The game or the start violates the assumptions a run needs.

    The message names the failed condition (and, where only the other side of
    Assumption 1 holds, suggests the other leader).
    """

    kind = "assumption"


class UnresolvedError(AssumptionError):
    """A verdict that double precision cannot reach at the game's scale.

    The margin of a condition (an eigenvalue, a singular value) is within the rounding of the
    computation that produced it, so neither "holds" nor "fails" is true of the computed numbers; the
    message gives the margin and the rounding. Rescaling the game (its state or its inputs) can
    resolve it.
    """

    kind = "unresolved"


class NotStabilizingError(LQGameError):
    """An iterate left the stabilizing/admissible set.

    Attributes
    ----------
    history : tuple
        The iterates computed before the failure (possibly empty), so that a
        caller can inspect how the run got there.
    """

    kind = "not-stabilizing"

    def __init__(self, message: str, history: tuple = (), *, player: int | None = None, **fields):
        self.history = tuple(history)
        super().__init__(message, player=player, **fields)
