"""Benchmarks of lqgame's solvers against scipy's and SLICOT's direct Riccati solvers.

Run by ``make bench`` (``pytest tests/benchmarks --benchmark-enable ...``), never by
``make test``: without ``--benchmark-enable`` nothing here is collected, so the test suite
neither runs nor lists them. The games' configurations are timed interleaved, round by round,
with one BLAS thread (the Makefile and ``tests/conftest.py`` pin it; the thread study runs in a
child process of its own); wall and process times, iteration counts and the distance of every
answer to ``X*`` are saved, and ``benchmarks/report.py`` reads the targets off the saved JSON:
nothing here asserts a timing.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import lqgame
from lqgame.generate import random_game

HERE = Path(__file__).parent

#: state dimensions of the scaling study; the inputs are m1 = 3, m2 = 2 throughout
SIZES = (10, 50, 100, 200, 400)
M1, M2 = 3, 2
#: one fixed seed for every size (a Nash game, closed-loop spectral radius drawn in [0.3, 0.9])
SEED = 0


def pytest_ignore_collect(collection_path, config):
    """Collect the benchmark modules only when benchmarks are enabled (``--benchmark-enable``)."""
    if (
        collection_path.parent == HERE
        and collection_path.name.startswith("test_")
        and not config.getoption("benchmark_enable", default=False)
    ):
        return True
    return None


class Case:
    """A benchmark game and its reference solution ``X*`` (lqgame's refined GARE solution)."""

    def __init__(self, n: int):
        self.n = n
        self.game = random_game(SEED, n, M1, M2, assumption="nash")
        self.gare = lqgame.solve_gare(self.game)
        self.X_star = self.gare.X

    def accuracy(self, X: np.ndarray) -> dict:
        """``||X - X*||_F / ||X*||_F`` and the relative GARE residual of ``X``."""
        return {
            "rel_error": float(np.linalg.norm(X - self.X_star) / np.linalg.norm(self.X_star)),
            "gare_residual": float(lqgame.gare_residual(self.game, X)),
        }


_CASES: dict[int, Case] = {}


def case_for(n: int) -> Case:
    """The (cached) benchmark case of size ``n``."""
    if n not in _CASES:
        _CASES[n] = Case(n)
    return _CASES[n]


@pytest.fixture(scope="session", autouse=True)
def _one_blas_thread():
    """Refuse to time with more than one BLAS thread (multithreaded OpenBLAS busy-waits on small matrices)."""
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
        if os.environ.get(var) != "1":
            pytest.exit(f"benchmarks need {var}=1 (make bench sets it)", returncode=2)
