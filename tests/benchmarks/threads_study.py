"""BLAS threads: lqgame's solvers with 1 and 2 threads and by default, alone and beside a busy process.

Each setting runs in a fresh process, as a user's program would (threads left spinning by one setting
would otherwise slow the next): ``threads=1`` and ``threads=2`` set ``OPENBLAS_NUM_THREADS`` and switch
lqgame's own policy off (``LQGAME_BLAS_THREADS=off``); ``default`` sets neither, so the BLAS libraries
start with their own thread count and lqgame's policy (:mod:`lqgame.threads`) applies. A child times
``solve(game, check=False)`` and ``solve_gare(game)`` on ``random_game(0, n, 3, 2)`` for each size
(rounds of :data:`BATCH` calls at the small sizes) and prints the medians per call as JSON::

    python -m tests.benchmarks.threads_study --child [sizes...]

:func:`study` runs the children for both scenarios (``alone``: the machine as it is; ``competing``:
beside one more process that keeps a core busy), the settings in turn (in a rotated order each pass),
:data:`PASSES` times, and keeps each setting's median over the passes.
``tests/benchmarks/test_threads.py`` runs it for ``make bench``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
SIZES = (10, 50, 200, 400)
ROUNDS = {10: 15, 50: 9, 200: 5, 400: 3}
#: calls per timed round: a call at n = 10 takes about 0.3 ms, where one round of a single call varied by
#: half between runs of the same setting
BATCH = {10: 20, 50: 4}
SETTINGS = {
    "threads=1": {"OPENBLAS_NUM_THREADS": "1", "LQGAME_BLAS_THREADS": "off"},
    "threads=2": {"OPENBLAS_NUM_THREADS": "2", "LQGAME_BLAS_THREADS": "off"},
    "default": {},
}
#: passes over the settings, each in a rotated order; with two, one slow pass of a child (seen at n = 10 for
#: settings that run the same code) decided a median
PASSES = 5


def child(sizes=SIZES) -> dict:
    """In this process: the median time of each call at each size."""
    import lqgame
    import lqgame.threads
    from lqgame.generate import random_game

    out = {}
    for n in sizes:
        game = random_game(0, n, 3, 2, assumption="nash")
        for what, fn in (
            ("solve", lambda g=game: lqgame.solve(g, check=False)),
            ("solve_gare", lambda g=game: lqgame.solve_gare(g)),
        ):
            fn()  # warm-up
            ts, batch = [], BATCH.get(n, 1)
            for _ in range(ROUNDS.get(n, 3)):
                t0 = time.perf_counter()
                for _ in range(batch):
                    fn()
                ts.append((time.perf_counter() - t0) / batch)
            out[f"{n}/{what}"] = float(np.median(ts))
    return {"times": out, "policy": lqgame.threads.describe()}


def _run_child(setting: str, sizes) -> dict:
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "LQGAME_BLAS_THREADS")
    }
    env.update(SETTINGS[setting])
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    args = [
        sys.executable,
        "-W",
        "ignore",
        "-m",
        "tests.benchmarks.threads_study",
        "--child",
        *map(str, sizes),
    ]
    proc = subprocess.run(args, capture_output=True, text=True, cwd=ROOT, env=env, timeout=600, check=True)
    return json.loads(proc.stdout)


def _busy() -> subprocess.Popen:
    """A process that keeps one core busy (pure Python: it takes no BLAS threads itself).

    It spins only while this process lives: a study killed by a timeout or a signal runs no ``finally``,
    and an orphan would keep the core busy after it.
    """
    code = f"import os\nparent = {os.getpid()}\nwhile os.getppid() == parent:\n    pass"
    return subprocess.Popen([sys.executable, "-c", code])


def study(sizes=SIZES) -> dict:
    """Both scenarios, every setting in its own process, :data:`PASSES` passes; medians over the passes."""
    results, policy = {}, ""
    load = os.getloadavg()[0]
    for scenario in ("alone", "competing"):
        busy = _busy() if scenario == "competing" else None
        try:
            runs = {name: [] for name in SETTINGS}
            names = list(SETTINGS)
            for p in range(PASSES):
                for name in names[p % len(names) :] + names[: p % len(names)]:
                    out = _run_child(name, sizes)
                    runs[name].append(out["times"])
                    policy = out["policy"] if name == "default" else policy
        finally:
            if busy is not None:
                busy.kill()
                busy.wait()
        for key in runs["default"][0]:
            n, what = key.split("/")
            results[f"{scenario}/{n}/{what}"] = {
                name: float(np.median([r[key] for r in runs[name]])) for name in SETTINGS
            }
    return {"policy": policy, "cores": os.cpu_count(), "loadavg": load, "passes": PASSES, "results": results}


if __name__ == "__main__":
    if sys.argv[1:2] == ["--child"]:
        sizes = tuple(int(a) for a in sys.argv[2:]) or SIZES
        print(json.dumps(child(sizes)))
    else:
        print(json.dumps(study(tuple(int(a) for a in sys.argv[1:]) or SIZES)))
