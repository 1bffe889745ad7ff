"""BLAS threads: lqgame's solvers with 1 and 2 threads, alone and beside a competing process.

Run as its own process, with the BLAS libraries' default thread count (no ``OPENBLAS_NUM_THREADS``)::

    python -m tests.benchmarks.threads_study [sizes...]

and prints one JSON object. For each size ``n`` of ``random_game(0, n, 3, 2)``, each scenario (``alone``:
the machine as it is; ``competing``: beside one more process that keeps a core busy) and each setting
(``threads=1``, ``threads=2``: threadpoolctl's limit on every BLAS library loaded, numpy's and scipy's;
``default``: whatever lqgame's own policy does, :mod:`lqgame.threads`), it times ``solve(game,
check=False)`` and ``solve_gare(game)``, the settings interleaved round by round, and records medians.
``tests/benchmarks/test_threads.py`` runs it for ``make bench``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np

SIZES = (10, 50, 200, 400)
ROUNDS = {10: 15, 50: 9, 200: 5, 400: 3}


def _busy() -> subprocess.Popen:
    """A process that keeps one core busy (pure Python: it takes no BLAS threads itself)."""
    return subprocess.Popen([sys.executable, "-c", "while True:\n    pass"])


def _time(fn, rounds: int, settings: dict) -> dict:
    """Median time of ``fn`` under each setting; the settings' order rotates from round to round (a
    setting that follows two threads would otherwise pay for their spinning)."""
    out = {name: [] for name in settings}
    names = list(settings)
    for r in range(rounds):
        for name in names[r % len(names) :] + names[: r % len(names)]:
            enter = settings[name]
            with enter():
                t0 = time.perf_counter()
                fn()
                out[name].append(time.perf_counter() - t0)
    return {name: float(np.median(ts)) for name, ts in out.items()}


def study(sizes=SIZES) -> dict:
    from threadpoolctl import ThreadpoolController

    import lqgame
    import lqgame.threads
    from lqgame.generate import random_game

    controller = ThreadpoolController()
    info = [{k: lib[k] for k in ("internal_api", "num_threads", "filepath")} for lib in controller.info()]

    settings = {
        "threads=1": lambda: _fixed(controller, 1),
        "threads=2": lambda: _fixed(controller, 2),
        "default": lambda: _nothing(),
    }
    results = {}
    for scenario in ("alone", "competing"):
        busy = _busy() if scenario == "competing" else None
        try:
            time.sleep(0.2 if busy else 0.0)
            for n in sizes:
                game = random_game(0, n, 3, 2, assumption="nash")
                for what, fn in (
                    ("solve", lambda g=game: lqgame.solve(g, check=False)),
                    ("solve_gare", lambda g=game: lqgame.solve_gare(g)),
                ):
                    fn()  # warm-up
                    results[f"{scenario}/{n}/{what}"] = _time(fn, ROUNDS.get(n, 3), settings)
        finally:
            if busy is not None:
                busy.kill()
                busy.wait()
    return {
        "blas": info,
        "policy": lqgame.threads.describe(),
        "cores": os.cpu_count(),
        "loadavg": os.getloadavg()[0],
        "results": results,
    }


class _fixed:
    """``k`` BLAS threads, lqgame's own policy off (restored on exit)."""

    def __init__(self, controller, k: int):
        self.limit = controller.limit(limits=k, user_api="blas")

    def __enter__(self):
        import lqgame.threads

        lqgame.threads.set_blas_threads(None)
        return self

    def __exit__(self, *exc):
        import lqgame.threads

        lqgame.threads.set_blas_threads("auto")
        self.limit.restore_original_limits()
        return False


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


if __name__ == "__main__":
    sizes = tuple(int(a) for a in sys.argv[1:]) or SIZES
    print(json.dumps(study(sizes)))
