"""``init="auto"`` measured on the suite's draws and on a seeded set of games drawn by the strategies.

- The suite's draws: the games of ``tests/unit/test_starts.py``'s ``rescue_survey`` (seeds 0 and 1,
  300 and 400 draws, the same random numbers consumed in the same order, so the same games), where the
  zero start fails for a leader the theory admits: how many ``auto_start`` rescues, on which path,
  and what it costs.
- The strategies' set: games drawn by :func:`lqgame.strategies.game_specs` (hypothesis, derandomized, so
  the same games every run) whose zero start fails for an admitted leader, the first :data:`STRATEGY_PAIRS`.

The cost of a rescue is the whole ``solve(game, leader, init="auto")`` over the reference: the default
solve with the other leader when that one is admitted and its zero start is admissible, otherwise the
solve from the start that ``auto`` found (its own run). Process times; ``benchmarks/report.py`` draws
the summary. Nothing here asserts a timing.
"""

from __future__ import annotations

import time

import numpy as np
from hypothesis import HealthCheck, Phase, given, settings

import lqgame
from lqgame import assumption_report, solve
from lqgame.errors import AssumptionError
from lqgame.starts import admissibility, auto_start
from lqgame.strategies import game_specs

from ..unit.test_starts import survey_game, zeros

#: the suite's draws (README's and docs/findings.md's counts come from these)
SURVEY = ((0, 300), (1, 400))
#: how many (game, leader) pairs of the strategies' draws are measured
STRATEGY_PAIRS = 40


def _cpu(fn):
    t0 = time.process_time()
    out = fn()
    return out, time.process_time() - t0


def _measure(game, leader, report) -> dict:
    """One pair whose zero start fails: rescued?, path, stages, distance, cost against the reference."""
    trace = []
    try:
        P, t_auto = _cpu(lambda: auto_start(game, leader, report, trace=trace))
    except AssumptionError:
        return {"leader": leader, "point": report.point, "rescued": False}
    run, t_run = _cpu(lambda: solve(game, leader=leader, init=P))
    star = report.gare.L if leader == "L" else report.gare.K
    rec = {
        "leader": leader,
        "point": report.point,
        "rescued": True,
        "converged": bool(run.converged),
        "same_point": bool(
            run.converged and np.linalg.norm(run.X - report.gare.X) <= 1e-8 * np.linalg.norm(report.gare.X)
        ),
        "path": "+".join(sorted({p for p, _, _ in trace})),
        "stages": len(trace),
        "distance": float(np.linalg.norm(P - star) / max(np.linalg.norm(star), 1e-300)),
        # the report is computed once in solve(init="auto"); the run here computes it again
        "t_auto_solve": t_auto + t_run,
        "t_reference": t_run,
        "reference": "own run",
    }
    other = "K" if leader == "L" else "L"
    if other in report.leaders and admissibility(game, other, zeros(game, other), report).admissible:
        _, rec["t_reference"] = _cpu(lambda: solve(game, leader=other))
        rec["reference"] = "other leader"
    return rec


def survey_pairs(seed: int, draws: int) -> list[dict]:
    """``rescue_survey``'s games and random numbers, measuring each pair instead of comparing runs."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(draws):
        game = survey_game(rng)
        rep = assumption_report(game)
        for leader in rep.leaders:
            if admissibility(game, leader, zeros(game, leader), rep).admissible:
                continue
            rec = _measure(game, leader, rep)
            out.append(rec)
            if rec["rescued"]:  # the survey draws its perturbed equilibrium here: the same numbers
                star = rep.gare.L if leader == "L" else rep.gare.K
                for d in (1e-1, 3e-2, 1e-2, 1e-3, 1e-4):
                    near = star + d * np.linalg.norm(star) * rng.normal(size=star.shape)
                    if admissibility(game, leader, near, rep).admissible:
                        break
    return out


def strategy_pairs(count: int = STRATEGY_PAIRS) -> list[dict]:
    """The first ``count`` pairs with a failing zero start among the strategies' derandomized draws."""
    specs = []

    @settings(
        max_examples=25 * count,
        derandomize=True,
        database=None,
        phases=[Phase.generate],
        deadline=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(game_specs("a1", max_n=8))
    def draw(spec):
        specs.append(spec)

    draw()
    out = []
    for spec in specs:
        game = lqgame.random_game(**spec)
        rep = assumption_report(game)
        for leader in rep.leaders:
            if len(out) < count and not admissibility(game, leader, zeros(game, leader), rep).admissible:
                out.append(dict(_measure(game, leader, rep), n=game.n, seed=spec["seed"]))
    return out


def test_auto_start(benchmark):
    result = {}

    def run():
        result["survey"] = [dict(r, seed=s) for s, d in SURVEY for r in survey_pairs(s, d)]
        result["strategies"] = strategy_pairs()

    benchmark.group = "init auto"
    benchmark.pedantic(run, rounds=1, iterations=1)
    benchmark.extra_info.update(study="auto", **result)
