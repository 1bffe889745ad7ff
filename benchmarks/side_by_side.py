"""Two checkouts of lqgame timed side by side on ``make bench``'s configurations and games.

Usage::

    python benchmarks/side_by_side.py BEFORE AFTER [--configurations default,qn-exact,...] [--max-n 60]
        [--min-n 1] [--rounds 12] [--target 0.03] [--cpu 1] [--out side-by-side.json]

``BEFORE`` and ``AFTER`` are checkouts (``git worktree add`` makes one); each is run by its own ``.venv``'s
Python where it has one, else by this one, and imports its own ``lqgame`` and its own
``tests/benchmarks/methods.py``, so each configuration is what that checkout's ``make bench`` times.

Why not two ``make bench`` runs: on a shared two-core machine the same code, benchmarked twice, moved the
median ratios by 2 to 5 percent, because the machine's speed drifts over seconds and the two cores are
not equally fast. Here both checkouts run in two long-lived worker processes pinned to one processor
(``--cpu``), and every (configuration, game) is measured in alternating order, A B then B A, round after
round, so that neighbouring measurements see the same machine. A measurement repeats a run until it
takes about ``--target`` seconds of CPU time (the repetition count is set once, from BEFORE's first run,
and used by both). The ratio of a (configuration, game) is AFTER's summed CPU time over BEFORE's; the
summary gives, per configuration, the median and geometric mean of those ratios over the games that
both checkouts solve, all of them and those where both took the same number of leader iterations. The
same on ``scipy-dare``, which is the same code in both, is the control: its distance from 1 is what the
method cannot resolve.

The games are ``make bench``'s (:mod:`tests.benchmarks.hgames`, COMPleib's H-infinity games at 1.1 and
2 ``gamma*``) with ``--min-n`` to ``--max-n`` states, built once by AFTER's code in this process and
handed to both workers as matrices, so both solve the same numbers.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import pickle
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: ``make bench``'s configurations, in its order (tests/benchmarks/methods.py's CONFIGURATIONS)
CONFIGURATIONS = (
    "scipy-dare",
    "lqgame-gare",
    "default",
    "qn-exact",
    "qn-qn",
    "qn-qn-adaptive",
    "ng-exact",
    "auto-K",
)


def worker(tree: str, games_file: str, cpu: int) -> None:
    """Serve ``CONFIGURATION GAME REPS`` lines on standard input with one JSON line each.

    The answer is the CPU time (user and system) of ``REPS`` runs after one untimed run, and the run's
    leader iterations; or the error the untimed run raised.
    """
    os.sched_setaffinity(0, {cpu})
    sys.path.insert(0, tree)
    import resource

    import lqgame
    from tests.benchmarks.methods import RUNNERS

    with open(games_file, "rb") as fh:
        games = {name: lqgame.LQGame(**fields) for name, fields in pickle.load(fh)}
    print(json.dumps({"ready": str(Path(lqgame.__file__).resolve().parent)}), flush=True)
    for line in sys.stdin:
        configuration, name, reps = line.split()
        run = RUNNERS[configuration]
        try:
            iterations = run(games[name])[1]
        except Exception as exc:  # a configuration that fails on a game is left out of its ratios
            print(json.dumps({"error": f"{type(exc).__name__}: {exc}"[:200]}), flush=True)
            continue
        r0 = resource.getrusage(resource.RUSAGE_SELF)
        for _ in range(int(reps)):
            run(games[name])
        r1 = resource.getrusage(resource.RUSAGE_SELF)
        cpu_s = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        print(json.dumps({"cpu": cpu_s, "iterations": iterations}), flush=True)


class Worker:
    """One checkout's worker process (:func:`worker`), pinned to ``cpu``."""

    def __init__(self, tree: Path, games_file: str, cpu: int):
        venv = tree / ".venv" / "bin" / "python"
        python = str(venv) if venv.exists() else sys.executable
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", PYTHONHASHSEED="0")
        command = [python, str(Path(__file__).resolve()), "worker", str(tree), games_file, str(cpu)]
        self.process = subprocess.Popen(
            command, cwd=tree, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
        )
        self.package = self._answer()["ready"]
        if Path(self.package) != (tree / "lqgame").resolve():
            raise SystemExit(f"the worker for {tree} imported lqgame from {self.package}")

    def _answer(self) -> dict:
        line = self.process.stdout.readline()
        if not line:
            raise SystemExit("a worker stopped (its error is above)")
        return json.loads(line)

    def measure(self, configuration: str, game: str, reps: int) -> dict:
        """:func:`worker`'s answer for ``reps`` runs of ``configuration`` on ``game``."""
        self.process.stdin.write(f"{configuration} {game} {reps}\n")
        self.process.stdin.flush()
        return self._answer()

    def close(self) -> None:
        self.process.stdin.close()
        self.process.wait()


def benchmark_games(max_n: int, min_n: int = 1) -> list[tuple[str, dict]]:
    """``make bench``'s games with ``min_n`` to ``max_n`` states, as ``(name-factor, fields)``."""
    sys.path.insert(0, str(ROOT))
    from lqgame import systems
    from tests.benchmarks.hgames import FACTORS, benchmark_systems, gamma_star, hinf_game

    out = []
    for name in benchmark_systems():
        if not min_n <= systems.load(name).A.shape[0] <= max_n:
            continue  # its level is not checked either
        for factor in FACTORS:
            game = hinf_game(name, factor * gamma_star(name))
            if game.n <= max_n:
                fields = {f.name: getattr(game, f.name) for f in dataclasses.fields(game)}
                out.append((f"{name}-{factor:g}", fields))
    return out


def compare(before: Worker, after: Worker, configuration: str, game: str, rounds: int, target: float):
    """The two checkouts' measurements of one (configuration, game), or None where either fails."""
    first = before.measure(configuration, game, 1)
    if "error" in first or "error" in after.measure(configuration, game, 1):
        return None
    reps = max(1, round(target / max(first["cpu"], 1e-5)))
    out = {"reps": reps, "before": [], "after": []}
    for r in range(rounds):
        pair = (("before", before), ("after", after))
        for side, w in pair if r % 2 == 0 else pair[::-1]:
            out[side].append(w.measure(configuration, game, reps))
    return out


def ratio(rec: dict) -> float:
    """AFTER's summed CPU time over BEFORE's."""
    return sum(m["cpu"] for m in rec["after"]) / sum(m["cpu"] for m in rec["before"])


def summary(results: dict) -> dict:
    """Per configuration: games, median and geometric mean of the ratios, all and at equal iterations."""
    out = {}
    for configuration, games in results.items():
        recs = [rec for rec in games.values() if rec is not None]
        same = [rec for rec in recs if rec["before"][0]["iterations"] == rec["after"][0]["iterations"]]
        out[configuration] = {}
        for label, chosen in (("all", recs), ("same_iterations", same)):
            rs = [ratio(rec) for rec in chosen]
            out[configuration][label] = {
                "games": len(rs),
                "median": statistics.median(rs) if rs else None,
                "geometric_mean": math.exp(statistics.fmean(map(math.log, rs))) if rs else None,
            }
    return out


def checkout(tree: Path) -> dict:
    """The checkout's path, commit and whether its tracked files differ from it (git's answers)."""

    def git(*args: str) -> str:
        out = subprocess.run(["git", "-C", str(tree), *args], capture_output=True, text=True)
        return out.stdout.strip() if out.returncode == 0 else "unknown"

    status = git("status", "--porcelain", "--untracked-files=no")
    return {"path": str(tree), "commit": git("rev-parse", "HEAD"), "modified": status not in ("", "unknown")}


def main(argv: list[str] | None = None) -> None:
    """The command line of the module docstring."""
    if argv is None:
        argv = sys.argv[1:]
    if argv[:1] == ["worker"]:
        worker(argv[1], argv[2], int(argv[3]))
        return
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("before", type=Path)
    p.add_argument("after", type=Path)
    p.add_argument("--configurations", default=",".join(CONFIGURATIONS))
    p.add_argument("--min-n", type=int, default=1)
    p.add_argument("--max-n", type=int, default=60)
    p.add_argument("--rounds", type=int, default=12)
    p.add_argument("--target", type=float, default=0.03, help="seconds of CPU time per measurement")
    p.add_argument("--cpu", type=int, default=max(os.sched_getaffinity(0)))
    p.add_argument("--out", type=Path)
    a = p.parse_args(argv)
    configurations = a.configurations.split(",")
    unknown = sorted(set(configurations) - set(CONFIGURATIONS))
    if unknown:
        expected = ", ".join(CONFIGURATIONS)
        p.error(f"--configurations: unknown {', '.join(unknown)}; expected some of {expected}")
    for tree in (a.before, a.after):
        if not (tree / "lqgame" / "__init__.py").exists():
            p.error(f"{tree} is not a checkout of lqgame (no lqgame/__init__.py)")
    start = time.time()
    games = benchmark_games(a.max_n, a.min_n)
    if not games:
        p.error(f"no benchmark game has {a.min_n} to {a.max_n} states")
    with tempfile.NamedTemporaryFile(suffix=".pkl", delete=False) as fh:
        pickle.dump(games, fh)
    try:
        before, after = (Worker(t.resolve(), fh.name, a.cpu) for t in (a.before, a.after))
        results = {c: {} for c in configurations}
        for c in configurations:
            for name, _ in games:
                results[c][name] = compare(before, after, c, name, a.rounds, a.target)
            print(f"{c}: {summary({c: results[c]})[c]['all']}", file=sys.stderr, flush=True)
        before.close()
        after.close()
    finally:
        os.unlink(fh.name)
    report = {
        "before": checkout(a.before),
        "after": checkout(a.after),
        "cpu": a.cpu,
        "rounds": a.rounds,
        "target_s": a.target,
        "min_n": a.min_n,
        "max_n": a.max_n,
        "minutes": (time.time() - start) / 60,
        "summary": summary(results),
        "results": results,
    }
    if a.out:
        a.out.write_text(json.dumps(report, indent=1) + "\n")
    print(json.dumps({"minutes": report["minutes"], "summary": report["summary"]}, indent=1))


if __name__ == "__main__":
    main()
