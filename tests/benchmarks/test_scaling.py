"""Every configuration on the random games ``random_game(0, n, 3, 2)``, and the kernels they are made of.

One benchmark per size ``n``; inside it the configurations of
:data:`~tests.benchmarks.methods.CONFIGURATIONS` (all but ``init="auto"``: these games' zero start is
admissible) are timed interleaved (:func:`~tests.benchmarks.methods.time_interleaved`), with their
iteration counts and their accuracy against ``X*``, lqgame's refined GARE solution. L leads from
``L_0 = 0``. ``benchmarks/report.py`` turns the saved JSON into the tables and the plot. The kernels
(a Lyapunov solve, scipy's, the eigenvalues, one product) are timed on the GARE closed loop.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
import scipy.linalg as sla

import lqgame
import lqgame.linalg

from .conftest import M1, M2, SEED, SIZES, case_for
from .methods import CONFIGURATIONS, environment, time_interleaved

#: rounds per size (the largest runs are seconds each)
ROUNDS = {10: 20, 50: 7, 100: 5, 200: 3, 400: 2}


def _run(benchmark, method: str, n: int, fn, rounds: int):
    benchmark.group = f"n={n:03d}"
    benchmark.extra_info.update(method=method, n=n, seed=SEED, loadavg_before=os.getloadavg()[0])
    out = benchmark.pedantic(fn, rounds=rounds, iterations=1, warmup_rounds=1 if n <= 100 else 0)
    benchmark.extra_info["loadavg_after"] = os.getloadavg()[0]
    return out


def _configurations() -> list[str]:
    names = [c for c in CONFIGURATIONS if c != "auto-K"]
    try:
        import control  # noqa: F401
        import slycot  # noqa: F401
    except ImportError:
        names.remove("slycot-dare")
    return names


@pytest.mark.parametrize("n", SIZES)
def test_random_game(benchmark, n):
    case = case_for(n)
    results = {}
    load0 = os.getloadavg()[0]

    def run():
        results.update(time_interleaved(case.game, case.X_star, _configurations(), ROUNDS[n]))

    benchmark.group = "random games"
    benchmark.pedantic(run, rounds=1, iterations=1)
    benchmark.extra_info.update(
        family="random",
        system=f"random_game({SEED}, {n}, {M1}, {M2})",
        n=n,
        m1=M1,
        m2=M2,
        spectral_radius=case.gare.spectral_radius,
        reference_residual=case.gare.residual,
        rounds=ROUNDS[n],
        configurations=results,
        loadavg_before=load0,
        loadavg_after=os.getloadavg()[0],
        **environment(),
    )


KERNELS = ("lyapunov-doubling", "lyapunov-scipy", "eigvals", "gemm")


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("kernel", KERNELS)
def test_kernel(benchmark, kernel, n):
    """One kernel on the GARE closed loop ``A* = A - B1K* - B2L*``: lqgame's Lyapunov solve (squared
    Smith), scipy's ``solve_discrete_lyapunov`` (its default method at this size), the eigenvalues,
    and one matrix product -- what the solvers above are made of, and their own growth with n."""
    case = case_for(n)
    A_cl = case.game.A - case.game.B1 @ case.gare.K - case.game.B2 @ case.gare.L
    M = case.game.Q
    fn = {
        "lyapunov-doubling": lambda: lqgame.linalg.solve_value_lyapunov(A_cl, M),
        "lyapunov-scipy": lambda: sla.solve_discrete_lyapunov(A_cl.T, M),
        "eigvals": lambda: np.linalg.eigvals(A_cl),
        "gemm": lambda: A_cl @ M,
    }[kernel]
    rounds = 50 if n <= 100 else (20 if n <= 200 else 8)
    _run(benchmark, kernel, n, fn, rounds)
    if kernel.startswith("lyapunov"):
        X = fn()
        benchmark.extra_info["rel_residual"] = float(
            np.linalg.norm(A_cl.T @ X @ A_cl + M - X) / (np.linalg.norm(X) + np.linalg.norm(M))
        )
    benchmark.extra_info["spectral_radius"] = case.gare.spectral_radius
