"""Every configuration on the benchmark games: COMPleib's H-infinity games at 1.1 and 2 gamma*.

One benchmark per game (:mod:`tests.benchmarks.hgames`); inside it the configurations of
:data:`~tests.benchmarks.methods.CONFIGURATIONS` are timed interleaved
(:func:`~tests.benchmarks.methods.time_interleaved`), with their iteration counts and their accuracy
against ``X*``, lqgame's refined and residual-checked GARE solution. For ``init="auto"`` (the
K-leader, whose zero start fails where ``A`` is unstable) the path the start took, its stages and its
relative distance to ``K*`` are recorded too. ``benchmarks/report.py`` turns the saved JSON into the
performance page's tables, plot and targets; nothing here asserts a timing.
"""

from __future__ import annotations

import os

import pytest

import lqgame

from .hgames import FACTORS, benchmark_systems, gamma_star, hinf_game
from .methods import CONFIGURATIONS, environment, time_interleaved

GAMES = [(name, factor) for name in benchmark_systems() for factor in FACTORS]


def rounds_for(n: int) -> int:
    """Rounds by size: twenty up to n = 20 (the small systems' target takes the minimum of twenty)."""
    return 20 if n <= 20 else 7 if n <= 60 else 5 if n <= 130 else 2 if n <= 300 else 1


#: ``init="auto"`` is not timed above this size: on ``cm5`` (n = 480) its path takes 24 stages, two
#: minutes of the ten the whole ``make bench`` may take
AUTO_MAX_N = 400


def _available(n: int) -> list[str]:
    names = list(CONFIGURATIONS)
    if n > AUTO_MAX_N:
        names.remove("auto-K")
    try:
        import control  # noqa: F401
        import slycot  # noqa: F401
    except ImportError:
        names.remove("slycot-dare")
    return names


@pytest.mark.parametrize("name, factor", GAMES, ids=[f"{n}-{f:g}" for n, f in GAMES])
def test_hinf_game(benchmark, name, factor):
    g_star = gamma_star(name)
    game = hinf_game(name, factor * g_star)
    report = lqgame.assumption_report(game)
    assert report.gare is not None and report.gare.residual < 1e-10  # the reference X* itself
    results = {}
    load0 = os.getloadavg()[0]

    def run():
        results.update(time_interleaved(game, report.gare.X, _available(game.n), rounds_for(game.n)))

    benchmark.group = "hinf games"
    benchmark.pedantic(run, rounds=1, iterations=1)
    benchmark.extra_info.update(
        family="hinf",
        system=name,
        factor=factor,
        gamma=factor * g_star,
        gamma_star=g_star,
        n=game.n,
        m1=game.m1,
        m2=game.m2,
        point=report.point,
        spectral_radius=report.gare.spectral_radius,
        reference_residual=report.gare.residual,
        rounds=rounds_for(game.n),
        configurations=results,
        loadavg_before=load0,
        loadavg_after=os.getloadavg()[0],
        **environment(),
    )
