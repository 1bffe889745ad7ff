"""Discrete-time H-infinity synthesis on the zero-sum game: state feedback, full information, output feedback.

The plant ``x(k+1) = A x + Bw w + Bu u``, ``z = C1 x + D11 w + D12 u``, ``y = C2 x + D21 w + D22 u``
(:class:`Plant`). Under ``u = -K x`` it is lqgame's game with the disturbance ``w`` as the
maximizer and ``R2 = gamma^2 I`` (with ``D11 = 0``; :mod:`lqgame.hinf.plant` for ``D11 != 0``). The
modules:

- :mod:`lqgame.hinf.plant`: the plant (:class:`Plant`, the one plant type of lqgame), the games of a
  level and the sign conventions (``u = -K x``, ``w = L x``);
- :mod:`lqgame.hinf.standing`: the standing assumptions the synthesis rests on, checked;
- :mod:`lqgame.hinf.norm`: the H-infinity norm of a stable discrete-time system by the
  level-set method on its symplectic pencil, independent of any Riccati equation, so that
  it can check the controllers designed from the game's Riccati equations;
- :mod:`lqgame.hinf.level`: the state-feedback and full-information tests of a level (:func:`level_test`);
- :mod:`lqgame.hinf.output`: the output-feedback test (``X``, the filter's ``Y`` and their coupling)
  and the central controller, certified (:func:`output_level_test`);
- :mod:`lqgame.hinf.optimal`: the optimal level ``gamma*`` as a bracket (:func:`optimal_level`);
- :mod:`lqgame.hinf.synthesis`: a controller at a level, exactly or (state feedback) by the paper's
  K-leader, and gamma-continuation (:func:`synthesize`, :func:`continuation`).

Examples
--------
>>> from lqgame import systems
>>> from lqgame.hinf import optimal_level, synthesize
>>> opt = optimal_level(systems.load("toy"))
>>> opt.gamma_hi - opt.gamma_lo <= 1e-6 * opt.gamma_hi
True
>>> design = synthesize(systems.load("toy"), 1.1 * opt.gamma_hi)
>>> design.converged, bool(design.hinf_norm < 1.1 * opt.gamma_hi)
(True, True)
"""

from .level import LevelTest, level_test
from .norm import HinfNorm, frequency_response_sigma_max, hinf_norm
from .optimal import OptimalLevel, optimal_level
from .output import OutputDesign, OutputLevelTest, output_level_test
from .plant import Plant, Realization, as_plant
from .standing import StandingReport, require_standing_assumptions, standing_assumptions
from .synthesis import Continuation, HinfDesign, continuation, synthesize

__all__ = [
    "Plant",
    "Realization",
    "as_plant",
    "LevelTest",
    "level_test",
    "OutputLevelTest",
    "output_level_test",
    "OptimalLevel",
    "optimal_level",
    "HinfDesign",
    "OutputDesign",
    "Continuation",
    "synthesize",
    "continuation",
    "HinfNorm",
    "hinf_norm",
    "frequency_response_sigma_max",
    "StandingReport",
    "standing_assumptions",
    "require_standing_assumptions",
]
