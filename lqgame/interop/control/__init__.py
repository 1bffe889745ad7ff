"""The python-control bridge: python-control's discrete-time Riccati functions, and its systems as games.

- :mod:`~lqgame.interop.control.riccati`: :func:`dare`, a drop-in for ``control.dare`` (its
  signature, return values and exception types) whose every answer is certified, and
  :func:`solve_dare`, the same answer with its certificate;
- :mod:`~lqgame.interop.control.feedback`: :func:`dlqr` and :func:`dlqe`, drop-ins for
  ``control.dlqr`` and ``control.dlqe`` on that solver;
- :mod:`~lqgame.interop.control.games`: the zero-sum game of a ``StateSpace`` whose inputs two
  players share (:func:`game_from_statespace`) or of ``control.dare``'s arguments with the inputs
  split (:func:`game_from_dare`), and the game's Riccati equation certified in ``control.dare``'s
  conventions (:func:`certified_dare`, :func:`dare_game`);
- :mod:`~lqgame.interop.control.errors`: the error types, lqgame's and (when python-control is
  loaded) python-control's at once;
- :func:`hinfsyn` (from :mod:`lqgame.interop.hinfsyn`): ``control.hinfsyn``'s call and return values
  for discrete-time plants, certified discrete-time H-infinity output feedback.

Importing this package does not import python-control; :func:`game_from_statespace` imports it to
read a ``StateSpace``, and the drop-ins recognize python-control's objects and exception types
through the ``control`` module already loaded. The sign conventions are on the documentation's
conventions page.
"""

from ..hinfsyn import hinfsyn
from .errors import ArgumentError, BackendError, DimensionError, NoStabilizingSolutionError, UnsupportedError
from .feedback import dlqe, dlqr
from .games import (
    CertifiedDARE,
    certified_dare,
    dare_game,
    dare_residual,
    game_from_dare,
    game_from_statespace,
)
from .riccati import DARESolution, dare, solve_dare

__all__ = [
    "hinfsyn",
    "dare",
    "dlqr",
    "dlqe",
    "solve_dare",
    "DARESolution",
    "CertifiedDARE",
    "certified_dare",
    "dare_game",
    "dare_residual",
    "game_from_dare",
    "game_from_statespace",
    "ArgumentError",
    "DimensionError",
    "BackendError",
    "UnsupportedError",
    "NoStabilizingSolutionError",
]
