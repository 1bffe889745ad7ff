"""BLAS threads, measured for ``make bench``: :mod:`tests.benchmarks.threads_study` in a process of its own.

The study needs the BLAS libraries' default thread count, which the benchmark process pins to one
(``OPENBLAS_NUM_THREADS=1``), so it runs as a child process without those variables; its JSON goes to
this benchmark's extra info, and ``benchmarks/report.py`` draws the table and the target from it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_blas_threads(benchmark):
    pytest.importorskip("threadpoolctl")
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
    }
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    out = {}

    def run():
        proc = subprocess.run(
            [sys.executable, "-W", "ignore", "-m", "tests.benchmarks.threads_study"],
            capture_output=True,
            text=True,
            cwd=ROOT,
            env=env,
            timeout=900,
            check=True,
        )
        out.update(json.loads(proc.stdout))

    benchmark.group = "blas threads"
    benchmark.pedantic(run, rounds=1, iterations=1)
    benchmark.extra_info.update(study="threads", **out)
