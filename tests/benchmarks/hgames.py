"""The benchmark games of the speed issue: COMPleib's H-infinity games at 1.1 and 2 times their optimal level.

Each system of :mod:`lqgame.systems` that meets the H-infinity standing assumptions
(:func:`lqgame.hinf.standing.standing_assumptions`) and has ``D11 = 0`` (26 of 37, see
``docs/systems.md``; with ``D11 != 0`` the game is another, :mod:`lqgame.hinf.plant`) gives the game
of its state-feedback problem at level ``gamma``: the control minimizes with ``R1 = D12'D12`` and the
cross term ``S1 = C1'D12``, the disturbance maximizes with ``R2 = gamma^2 I``,

    LQGame(A=A, B1=-Bu, B2=-Bw, Q=C1'C1, R1=D12'D12, R2=gamma^2 I, S1=C1'D12),

at ``gamma = 1.1 gamma*`` and ``2 gamma*``. ``gamma*`` is the infimum of the levels at which the
game's GARE has a stabilizing solution ``X`` satisfying Assumption 1 (a2), ``X`` is positive
semidefinite (``lambda_min(X) >= -1e-10 ||X||``) and the control's gain ``-K*`` stabilizes
``A - Bu K``: :func:`level_passes`, bisected by :func:`reference_gamma_star` to a relative width of
``1e-6``.

The levels are computed once by ``python -m tests.benchmarks.hgames`` into
``benchmarks/gamma_star.json`` (several minutes: the bisection solves a GARE per step, up to
``n = 480``); every benchmark run re-checks each cached level by the test itself, passing at
``gamma*`` and failing at ``(1 - 2e-6) gamma*`` (:func:`gamma_star`), and recomputes it when that
fails. :data:`GAMMA_STAR` is the function that computes a level: when ``lqgame.hinf`` has its
own, that one line changes.
"""

from __future__ import annotations

import json
import sys
import time
from functools import cache
from pathlib import Path

import numpy as np

import lqgame
from lqgame import LQGame, systems
from lqgame.hinf.standing import standing_assumptions
from lqgame.linalg import spectral_radius

ROOT = Path(__file__).resolve().parents[2]
#: the cached optimal levels (written by ``python -m tests.benchmarks.hgames``)
LEVELS_FILE = ROOT / "benchmarks" / "gamma_star.json"
#: the levels of the benchmark games, as multiples of gamma*
FACTORS = (1.1, 2.0)
#: relative width of the bisection's final bracket
RTOL = 1e-6
#: positive semidefiniteness of the GARE solution, relative to its norm
PSD_RTOL = 1e-10


@cache
def benchmark_systems() -> tuple[str, ...]:
    """The systems with ``D11 = 0`` that meet the standing assumptions, in the order of ``names()``."""
    out = []
    for name in systems.names():
        s = systems.load(name)
        if not s.D11.any() and standing_assumptions(s).holds:
            out.append(name)
    return tuple(out)


def hinf_game(name: str, gamma: float) -> LQGame:
    """The game of system ``name``'s H-infinity problem at level ``gamma`` (module docstring)."""
    s = systems.load(name)
    D = s.D12
    return LQGame(
        A=s.A,
        B1=-s.Bu,
        B2=-s.Bw,
        Q=s.C1.T @ s.C1,
        R1=D.T @ D,
        R2=gamma**2 * np.eye(s.m_w),
        S1=s.C1.T @ D,
    )


def level_passes(name: str, gamma: float) -> bool:
    """The level test: (a2) at the GARE solution, ``X`` positive semidefinite, ``A - Bu K_lq`` Schur."""
    s = systems.load(name)
    rep = lqgame.assumption_report(hinf_game(name, gamma))
    if not (rep.has_stabilizing_solution and rep.a2):
        return False
    X = rep.gare.X
    if np.linalg.eigvalsh(X)[0] < -PSD_RTOL * np.linalg.norm(X, 2):
        return False
    K_lq = -rep.gare.K  # u = K_lq x with the game's B1 = -Bu
    return spectral_radius(s.A - s.Bu @ K_lq) < 1.0


def reference_gamma_star(name: str, rtol: float = RTOL) -> float:
    """``gamma*`` by bisection on :func:`level_passes`: the top of a bracket of relative width ``rtol``."""
    with np.errstate(all="ignore"):
        hi = 1.0
        while not level_passes(name, hi):
            hi *= 2.0
        lo = hi / 2.0
        while level_passes(name, lo) and lo > 1e-12:
            hi, lo = lo, lo / 2.0
        while hi - lo > rtol * hi:
            mid = 0.5 * (lo + hi)
            if level_passes(name, mid):
                hi = mid
            else:
                lo = mid
    return hi


#: the function that computes a system's optimal level (switch here to lqgame.hinf's own when it has one)
GAMMA_STAR = reference_gamma_star


def _cached() -> dict:
    if LEVELS_FILE.is_file():
        return json.loads(LEVELS_FILE.read_text())["gamma_star"]
    return {}


@cache
def gamma_star(name: str) -> float:
    """The cached ``gamma*`` of ``name``, checked by the level test at both ends; recomputed if it fails."""
    cached = _cached().get(name)
    with np.errstate(all="ignore"):
        if (
            cached is not None
            and level_passes(name, cached)
            and not level_passes(name, cached * (1 - 2 * RTOL))
        ):
            return float(cached)
    return float(GAMMA_STAR(name))


def write_levels(names=None) -> dict:
    """Compute every benchmark system's ``gamma*`` with :data:`GAMMA_STAR` and write :data:`LEVELS_FILE`."""
    old = json.loads(LEVELS_FILE.read_text()) if LEVELS_FILE.is_file() else {}
    levels, seconds = dict(old.get("gamma_star", {})), dict(old.get("seconds", {}))
    for name in names or benchmark_systems():
        t0 = time.perf_counter()
        levels[name] = GAMMA_STAR(name)
        seconds[name] = round(time.perf_counter() - t0, 2)
        print(f"{name}: gamma* = {levels[name]:.9g} ({seconds[name]} s)", flush=True)
    data = {
        "about": "optimal levels of the benchmark games (tests/benchmarks/hgames.py, bisection to rtol 1e-6)",
        "gamma_star": levels,
        "seconds": seconds,
    }
    LEVELS_FILE.write_text(json.dumps(data, indent=1) + "\n")
    return levels


if __name__ == "__main__":
    write_levels(sys.argv[1:] or None)
