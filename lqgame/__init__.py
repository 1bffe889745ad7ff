"""lqgame: policy gradient for sequential zero-sum linear-quadratic dynamic games.

A library for the algorithms of Bu, Ratliff and Mesbahi, *Global Convergence of Policy
Gradient for Sequential Zero-Sum Linear Quadratic Dynamic Games* (2019), with the
corrections of the documentation's page on the paper's corrections (cited as
"ERRATA n"). The core imports NumPy and SciPy only.

Quick start
-----------
>>> import numpy as np
>>> from lqgame import LQGame, solve, solve_gare
>>> game = LQGame(A=[[0.9]], B1=[[1.0]], B2=[[0.5]], Q=[[1.0]], R1=[[1.0]], R2=[[4.0]])
>>> result = solve(game, leader="L", update="natural-gradient")
>>> result.converged, bool(np.allclose(result.X, solve_gare(game).X))
(True, True)
"""

import sys as _sys
from importlib.util import find_spec as _find_spec

from . import threads as _threads
from .assumption import START_RTOL, AssumptionReport, assumption_report
from .errors import (
    AssumptionError,
    InvalidGameError,
    InvalidOptionError,
    LQGameError,
    NotStabilizingError,
    UnresolvedError,
)
from .followers import BestResponse, FollowerIterate, best_response
from .game import LQGame, load_game, save_game
from .generate import GenerationError, random_game
from .leaders import LEADER_UPDATES, LEADERS, UPDATES
from .policy import (
    O_matrix,
    U_matrix,
    V_matrix,
    closed_loop,
    cost,
    gradients,
    hessian_value_function,
    natural_gradients,
    state_matrix,
    value_matrix,
)
from .results import Iterate, Result
from .riccati import (
    GARESolution,
    follower_riccati_map,
    gare_residual,
    solve_follower_riccati,
    solve_gare,
)
from .solve import solve
from .starts import StartReport, admissibility, auto_start
from .threads import set_blas_threads

__version__ = "0.1.0"


def _threadpoolctl_limiter():
    """threadpoolctl's limit on every loaded BLAS library (numpy's, scipy's, any other's)."""
    controller, modules = None, -1

    def limit(k: int):
        nonlocal controller, modules
        # Finding the loaded libraries costs milliseconds, a cached controller microseconds; it is made
        # again when modules were imported since, as one may bring its own BLAS (slycot, for one, does).
        if controller is None or len(_sys.modules) != modules:
            from threadpoolctl import ThreadpoolController  # an optional dependency, imported on first use

            controller, modules = ThreadpoolController(), len(_sys.modules)
        return controller.limit(limits=k, user_api="blas")

    return limit


if _find_spec("threadpoolctl") is not None:
    _threads.install(_threadpoolctl_limiter())

__all__ = [
    # the game
    "LQGame",
    "load_game",
    "save_game",
    "random_game",
    "GenerationError",
    # solving it
    "solve",
    "Result",
    "Iterate",
    "LEADERS",
    "UPDATES",
    "LEADER_UPDATES",
    "admissibility",
    "auto_start",
    "StartReport",
    # the GARE and Assumption 1
    "solve_gare",
    "GARESolution",
    "gare_residual",
    "assumption_report",
    "AssumptionReport",
    "START_RTOL",
    # the follower
    "follower_riccati_map",
    "solve_follower_riccati",
    "best_response",
    "BestResponse",
    "FollowerIterate",
    # value, gradients, curvature
    "closed_loop",
    "value_matrix",
    "state_matrix",
    "cost",
    "U_matrix",
    "V_matrix",
    "gradients",
    "natural_gradients",
    "O_matrix",
    "hessian_value_function",
    # BLAS threads
    "set_blas_threads",
    # errors
    "LQGameError",
    "InvalidGameError",
    "InvalidOptionError",
    "AssumptionError",
    "UnresolvedError",
    "NotStabilizingError",
]
