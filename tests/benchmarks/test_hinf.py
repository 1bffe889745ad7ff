"""The H-infinity gamma* search and synthesis (lqgame.hinf) on lqgame's GARE and on scipy's and SLICOT's DARE.

The same computation three times: :func:`lqgame.hinf.optimal_level` (rtol 1e-6) and
:func:`lqgame.hinf.synthesize` at ``1.1 gamma_hi`` (exact), with the level test's GARE solved by
:func:`lqgame.solve_gare` (doubling and Newton refinement), by
``scipy.linalg.solve_discrete_are(A, B, Q, R, s=S)`` or by SLICOT's SG02AD through
``control.dare(..., method="slycot")`` on the stacked GARE (``benchmarks/hinf_reference.py``: each
solution is accepted only if stabilizing with relative residual <= 1e-8, lqgame's rule). Systems:
``cdp`` and ``cm3`` (COMPleib, n = 120, sampled at 0.1 s). What is asserted makes the timings
comparable: every search converged, and the brackets and designs agree across the solvers. A solver
that cannot solve the GAREs of a system (SLICOT on ``cm3``: SG02AD reports that rounding moved
eigenvalues across the unit circle after reordering, at every level) is recorded with its error
and marked xfail, never timed as a success.
"""

from __future__ import annotations

import importlib.util
import os

import numpy as np
import pytest

from lqgame import LQGameError, systems
from lqgame.hinf import optimal_level, synthesize

from .conftest import HERE

_spec = importlib.util.spec_from_file_location(
    "hinf_reference", HERE.parents[1] / "benchmarks" / "hinf_reference.py"
)
hinf_reference = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(hinf_reference)

SYSTEMS = ("cdp", "cm3")
SOLVERS = ("lqgame", "scipy", "slicot")
ROUNDS = 2
LEVEL = 1.1

_REFERENCE: dict[str, object] = {}


def _reference(name: str):
    """lqgame's bracket of ``name`` (computed once)."""
    if name not in _REFERENCE:
        _REFERENCE[name] = optimal_level(systems.load(name))
    return _REFERENCE[name]


def _run(benchmark, kind: str, name: str, solver: str, fn):
    pytest.importorskip("control")
    pytest.importorskip("slycot")
    s = systems.load(name)
    benchmark.group = f"hinf {name}"
    benchmark.extra_info.update(
        suite="hinf", method=f"hinf-{kind}-{solver}", n=s.n, system=name, solver=solver,
        loadavg_before=os.getloadavg()[0],
    )  # fmt: skip
    try:
        with hinf_reference.searching_with(solver):
            out = benchmark.pedantic(fn, rounds=ROUNDS, iterations=1, warmup_rounds=0)
    except LQGameError as exc:
        benchmark.extra_info["error"] = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
        pytest.xfail(f"{solver} cannot do the {kind} on {name}: {benchmark.extra_info['error'][:300]}")
    benchmark.extra_info["loadavg_after"] = os.getloadavg()[0]
    return out


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("name", SYSTEMS)
def test_hinf_optimal_level(benchmark, name, solver):
    ref = _reference(name)
    opt = _run(benchmark, "search", name, solver, lambda: optimal_level(systems.load(name)))
    benchmark.extra_info.update(gamma_lo=opt.gamma_lo, gamma_hi=opt.gamma_hi, tests=opt.bracket_tests)
    assert opt.converged, opt.reason
    assert opt.gamma_lo <= ref.gamma_hi and ref.gamma_lo <= opt.gamma_hi  # the brackets overlap


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("name", SYSTEMS)
def test_hinf_synthesis(benchmark, name, solver):
    ref = _reference(name)
    gamma = LEVEL * ref.gamma_hi
    d = _run(benchmark, "synthesis", name, solver, lambda: synthesize(systems.load(name), gamma, bracket=ref))
    exact = synthesize(systems.load(name), gamma, bracket=ref)
    K_diff = float(np.linalg.norm(d.K - exact.K) / np.linalg.norm(exact.K))
    benchmark.extra_info.update(
        gamma=gamma, hinf_norm=d.hinf_norm, K_diff=K_diff, residual=d.test.gare_residual
    )
    assert d.converged and d.norm.upper < gamma
    assert K_diff <= 1e-6
