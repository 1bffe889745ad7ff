"""Large systems: lqgame's GARE solver, the default ``solve`` and the ``gamma*`` search against scipy.

Usage (``make bench-large`` runs both steps; many minutes: scipy alone takes several at ``n = 2000``)::

    python benchmarks/large.py run [--out benchmarks/large.json] [--sizes 250 500 1000 2000] \
        [--gamma-sizes 250 500 1000] [--thread-sizes 500 1000 2000] [--competing-sizes 500 1000]
    python benchmarks/large.py run --append --sizes --gamma-sizes 2000 --thread-sizes --competing-sizes
    python benchmarks/large.py report benchmarks/large.json [--table docs/includes/perf-large.md]

``run`` times, at each size of :data:`SIZES`,

- ``scipy.linalg.solve_discrete_are`` on the folded game's DARE data ``(A, [B1 B2], Q, blkdiag(R1, -R2))``,
  :func:`lqgame.solve_gare` and the default :func:`lqgame.solve` on ``random_game(0, n, 3, 2)``;
- the ``gamma*`` search :func:`lqgame.hinf.optimal_level` on :func:`heat_plant` ``(0, n)`` (at the sizes
  of :data:`GAMMA_SIZES`), and scipy on that plant's game at the level found;
- the BLAS thread rule of :mod:`lqgame.threads` above ``n = 400``: ``solve_gare`` and ``solve`` with
  one and with two OpenBLAS threads (lqgame's own limit switched off), on the machine as it is and
  beside a process that keeps one core busy (:data:`THREAD_SIZES`, :data:`COMPETING_SIZES`).

Every measurement runs in a fresh process (``child``), so that its memory peak (the resident set's
high-water mark above what the process held before the call, Linux ``VmHWM`` reset through
``/proc/self/clear_refs``) and its thread setting are its own; the games are drawn once, in this
process, and handed to the children as pickles. Progress lines go to standard error, and the JSON is
rewritten after each measurement (``"complete": false`` until the last). ``run --append`` adds the
measurements of a second run (a size the first run's budget left out) to a complete run of the same
machine and versions, each marked with its run. ``report`` writes the performance page's include (the
tables, the fitted exponents, the ratios) from that file alone.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))

#: state dimensions; the inputs are m1 = 3, m2 = 2 (the random games) and m_u = 3, m_w = 2 (the plant)
SIZES = (250, 500, 1000, 2000)
#: the sizes of the gamma* search (at n = 500 it is already about 20 GARE solves and three QZs)
GAMMA_SIZES = (250, 500, 1000)
#: the sizes of the thread study, above the rule's n = 400, and those also run beside a busy process
THREAD_SIZES = (500, 1000, 2000)
COMPETING_SIZES = (500, 1000)
#: timed calls per measurement (the median is reported), by size
ROUNDS = {250: 3, 500: 3, 1000: 2, 2000: 1}
SCIPY_ROUNDS = {250: 2, 500: 1, 1000: 1, 2000: 1}
#: the thread settings: environment of the child (lqgame's own limit off, so the setting is the BLAS one)
SETTINGS = {
    "threads=1": {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "LQGAME_BLAS_THREADS": "off"},
    "threads=2": {"OPENBLAS_NUM_THREADS": "2", "OMP_NUM_THREADS": "2", "LQGAME_BLAS_THREADS": "off"},
}
#: the include of docs/performance.md
TABLE = ROOT / "docs" / "includes" / "perf-large.md"
TABLE_HEADER = (
    "<!-- Written by `make bench-large` (benchmarks/large.py report) from benchmarks/large.json; "
    "do not edit by hand. -->\n\n"
)
#: the fit of ``t = c n^p`` uses the sizes from this one up (below it the O(n^2) work still shows)
FIT_FROM = 500


def heat_plant(seed: int, n: int, m_u: int = 3, m_w: int = 2):
    """A heated rod under distributed control, sampled: a seeded large H-infinity plant.

    The reaction-diffusion equation ``dx/dt = nu x'' + c x + b(s) u + d(s) w`` on ``s`` in ``(0, 1)``,
    ``x = 0`` at both ends, ``nu = 0.01``, ``c = 0.5`` (two unstable modes), on ``n`` interior points
    (central differences, ``h = 1/(n + 1)``) and sampled with a zero-order hold of period ``dt = 0.1``
    exactly, through the sine eigenbasis ``V`` of the difference Laplacian:
    ``A = V diag(exp(dt lam)) V'``, ``[Bu Bw] = V diag((exp(dt lam) - 1)/lam) V' [b d]``. The ``m_u``
    actuators ``b`` are Gaussian bumps of width 0.05 at centres drawn uniformly in ``[0.1, 0.9]``, the
    ``m_w`` disturbance profiles ``d`` random combinations of the first six sine modes (coefficients
    ``N(0, 1)/k``), all from ``numpy.random.default_rng(seed)``. ``z = [sqrt(h) x; u]``: ``C1 = [sqrt(h)
    I; 0]``, ``D12 = [0; I]`` (``||z||^2`` approximates the rod's ``L2`` norm plus the control's).

    Returns
    -------
    lqgame.hinf.plant.Plant
    """
    from lqgame.hinf.plant import Plant

    nu, c, dt, width = 0.01, 0.5, 0.1, 0.05
    rng = np.random.default_rng(seed)
    h = 1.0 / (n + 1)
    s = np.arange(1, n + 1) * h
    k = np.arange(1, n + 1)
    V = np.sqrt(2.0 * h) * np.sin(np.pi * np.outer(s, k))
    lam = -4.0 * nu / h**2 * np.sin(np.pi * k * h / 2.0) ** 2 + c
    decay = np.exp(dt * lam)
    actuators = np.exp(-0.5 * ((s[:, None] - rng.uniform(0.1, 0.9, m_u)) / width) ** 2)
    profiles = np.sin(np.pi * np.outer(s, np.arange(1, 7))) @ (
        rng.standard_normal((6, m_w)) / np.arange(1, 7)[:, None]
    )
    hold = (V * ((decay - 1.0) / lam)) @ V.T
    C1 = np.vstack([np.sqrt(h) * np.eye(n), np.zeros((m_u, n))])
    D12 = np.vstack([np.zeros((n, m_u)), np.eye(m_u)])
    A = (V * decay) @ V.T
    return Plant(A, hold @ profiles, hold @ actuators, C1, D12, dt=dt, name=f"heat_plant({seed}, {n})")


# ----------------------------------------------------------------------------------------- the child


def _rss_kib(field: str) -> int | None:
    """``VmRSS`` or ``VmHWM`` of this process in KiB (Linux), or None."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1])
    except OSError:
        pass
    return None


def _reset_peak() -> bool:
    """Reset this process's ``VmHWM`` to its current resident set (Linux ``clear_refs``, value 5)."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
    except OSError:
        return False
    return True


def _call(method: str, problem, gamma: float | None):
    """Run ``method`` once on ``problem``; ``(X or None, extra info)``."""
    import scipy.linalg as sla

    import lqgame
    from lqgame.hinf import optimal_level
    from tests.benchmarks.methods import stacked

    if method == "scipy":
        return sla.solve_discrete_are(*stacked(problem)), {}
    if method == "gare":
        return lqgame.solve_gare(problem).X, {}
    if method == "solve":
        r = lqgame.solve(problem)
        if not r.converged:
            raise AssertionError(f"solve did not converge: {r.reason}")
        return r.X, {"iterations": r.iterations}
    if method == "gamma":
        b = optimal_level(problem)
        if not b.converged:
            raise AssertionError(f"optimal_level did not converge: {b.reason}")
        return None, {"gamma_lo": b.gamma_lo, "gamma_hi": b.gamma_hi, "tests": b.bracket_tests}
    if method == "gamma-scipy":  # scipy on the plant's game at the level the search found
        return sla.solve_discrete_are(*stacked(problem.game(gamma))), {}
    raise ValueError(f"method: expected scipy, gare, solve, gamma or gamma-scipy; found {method!r}")


def child(method: str, problem_file: str, rounds: int, x_file: str | None, gamma: float | None) -> dict:
    """In this process: ``rounds`` timed calls of ``method``, the first one's memory peak and residual."""
    import lqgame

    with open(problem_file, "rb") as f:
        problem = pickle.load(f)
    np.ones((64, 64)) @ np.ones((64, 64))  # BLAS's buffers exist before the baseline is read
    before = _rss_kib("VmRSS")
    resettable = _reset_peak()
    walls, cpus, extra, X = [], [], {}, None
    for r in range(rounds):
        w0, c0 = time.perf_counter(), time.process_time()
        X, info = _call(method, problem, gamma)
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
        if r == 0:
            peak = _rss_kib("VmHWM") if resettable else None
            extra = info
    out = {"wall": walls, "cpu": cpus, **extra, "threads": lqgame.threads.describe()}
    if peak is not None and before is not None:
        out["peak_mib"] = (peak - before) / 1024.0
    if X is not None:
        game = problem if method != "gamma-scipy" else problem.game(gamma)
        out["residual"] = float(lqgame.gare_residual(game, X))
        if x_file:
            np.save(x_file, X)
    return out


# ----------------------------------------------------------------------------------------- the run


def _spawn(method, problem_file, rounds, setting, *, x_file=None, gamma=None) -> dict:
    """One measurement in a fresh process with the thread setting ``setting``."""
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    env.update(SETTINGS[setting])
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    args = [sys.executable, "-W", "ignore", str(Path(__file__)), "child", method, problem_file, str(rounds)]
    args += ["--x-file", x_file] if x_file else []
    args += ["--gamma", repr(gamma)] if gamma is not None else []
    load0 = os.getloadavg()[0]
    proc = subprocess.run(args, capture_output=True, text=True, cwd=ROOT, env=env, timeout=4 * 3600)
    if proc.returncode != 0:
        return {"error": proc.stderr.strip().splitlines()[-1][:300] if proc.stderr.strip() else "failed"}
    out = json.loads(proc.stdout)
    out.update(median_s=float(np.median(out["wall"])), loadavg=[load0, os.getloadavg()[0]])
    return out


def _busy() -> subprocess.Popen:
    """A process that keeps one core busy (pure Python: it takes no BLAS threads)."""
    return subprocess.Popen([sys.executable, "-c", "while True:\n    pass"])


class _Run:
    """The measurements so far, written to ``out`` after each one, with progress lines."""

    def __init__(self, out: Path, sizes, tmp: Path, append: bool = False):
        self.out, self.tmp, self.t0 = out, tmp, time.perf_counter()
        started = time.strftime("%Y-%m-%d %H:%M:%S")
        self.run_index = None
        if append:
            self.data = _appendable(out)
            self.data.setdefault("appended", []).append({"started": started, "commit": _commit()})
            self.data["sizes"] = sorted(set(self.data["sizes"]) | set(sizes))
            self.run_index = len(self.data["appended"]) + 1  # the first run is run 1
            return
        self.data = {
            "complete": False,
            "sizes": sorted(set(sizes)),
            "machine": _machine(),
            "started": started,
            "measurements": [],
        }

    def measure(self, key: dict, method, problem_file, rounds, setting="threads=1", **kw) -> dict:
        label = " ".join(f"{k}={v}" for k, v in key.items()) + f" {method}"
        print(f"[bench-large] {self._clock()} {label} {setting} ...", file=sys.stderr, flush=True)
        rec = dict(key, method=method, setting=setting, **_spawn(method, problem_file, rounds, setting, **kw))
        if self.run_index is not None:
            rec["run"] = self.run_index
        self.data["measurements"].append(rec)
        self.save()
        said = rec.get("error") or (
            f"{rec['median_s']:.3g} s, peak {rec.get('peak_mib', float('nan')):.0f} MiB"
            f", load {rec['loadavg'][1]:.2f}"
        )
        print(f"[bench-large] {self._clock()}   -> {said}", file=sys.stderr, flush=True)
        return rec

    def _clock(self) -> str:
        s = int(time.perf_counter() - self.t0)
        return f"{s // 60:3d}:{s % 60:02d}"

    def save(self) -> None:
        tmp = self.out.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(self.data, indent=1) + "\n")
        tmp.replace(self.out)


def _appendable(out: Path) -> dict:
    """The complete run in ``out``, if it was measured on this machine with these versions.

    An appended run adds measurements (for example a size the first run's budget left out) to a run
    whose other numbers stay as they were; its rows are only comparable with them on the same machine.
    """
    if not out.exists():
        raise SystemExit(f"--append: expected an existing run in {out}; found no file")
    data = json.loads(out.read_text())
    if not data.get("complete"):
        raise SystemExit(f"--append: expected a complete run in {out}; found an unfinished one")
    here = {k: v for k, v in _machine().items() if k != "commit"}
    there = {k: data["machine"].get(k) for k in here}
    if here != there:
        differ = ", ".join(f"{k} {there[k]!r} there, {here[k]!r} here" for k in here if here[k] != there[k])
        raise SystemExit(f"--append: {out} was measured elsewhere ({differ}); run it whole instead")
    return data


def _machine() -> dict:
    from benchmarks.report import cpu_name

    return {
        "cpu": cpu_name({}),
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": __import__("scipy").__version__,
        "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE"),
        "commit": _commit(),
    }


def _commit() -> str:
    try:
        return subprocess.run(
            ["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=ROOT, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def _pickle(obj, path: Path) -> str:
    with open(path, "wb") as f:
        pickle.dump(obj, f)
    return str(path)


def _random_games(run: _Run, sizes, thread_sizes, competing_sizes) -> None:
    """scipy, ``solve_gare`` and ``solve`` at every size (one thread), and the thread study."""
    from lqgame.generate import random_game

    for n in sizes:
        t0 = time.perf_counter()
        game = _pickle(random_game(0, n, 3, 2, assumption="nash"), run.tmp / f"game-{n}.pkl")
        print(f"[bench-large] n={n}: game drawn in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
        key = {"family": "random", "n": n}
        for method in ("scipy", "gare", "solve"):
            rounds = (SCIPY_ROUNDS if method == "scipy" else ROUNDS).get(n, 1)
            run.measure(key, method, game, rounds, x_file=str(run.tmp / f"X-{method}-{n}.npy"))
        _agreement(run, n)
        if n in thread_sizes:
            for method in ("gare", "solve"):
                run.measure(key, method, game, ROUNDS.get(n, 1), "threads=2")
        if n in competing_sizes:
            busy = _busy()
            try:
                for setting in SETTINGS:
                    for method in ("gare", "solve"):
                        run.measure(dict(key, scenario="competing"), method, game, ROUNDS.get(n, 1), setting)
            finally:
                busy.kill()
                busy.wait()


def _agreement(run: _Run, n: int) -> None:
    """The relative distance of ``solve``'s and scipy's ``X`` to ``solve_gare``'s, saved with the run."""
    files = {m: run.tmp / f"X-{m}-{n}.npy" for m in ("scipy", "gare", "solve")}
    if not all(p.exists() for p in files.values()):
        return
    X = {m: np.load(p) for m, p in files.items()}
    ref = np.linalg.norm(X["gare"])
    run.data.setdefault("agreement", {})[str(n)] = {
        m: float(np.linalg.norm(X[m] - X["gare"]) / ref) for m in ("scipy", "solve")
    }
    for p in files.values():
        p.unlink()
    run.save()


def _gamma_search(run: _Run, sizes) -> None:
    """``optimal_level`` on :func:`heat_plant` ``(0, n)``, and scipy on its game at the level found."""
    for n in sizes:
        plant = _pickle(heat_plant(0, n), run.tmp / f"plant-{n}.pkl")
        key = {"family": "heat", "n": n}
        rec = run.measure(key, "gamma", plant, 1)
        if "gamma_hi" in rec:
            run.measure(key, "gamma-scipy", plant, 1, gamma=rec["gamma_hi"])


def run(out: Path, sizes, gamma_sizes, thread_sizes, competing_sizes, append: bool = False) -> None:
    """Every measurement of the module docstring, into ``out`` (``append``: added to the run there)."""
    with tempfile.TemporaryDirectory(prefix="lqgame-bench-large-") as tmp:
        r = _Run(out, set(sizes) | set(gamma_sizes), Path(tmp), append)
        _random_games(r, sizes, thread_sizes, competing_sizes)
        _gamma_search(r, gamma_sizes)
        minutes = (time.perf_counter() - r.t0) / 60.0
        ended = {"finished": time.strftime("%Y-%m-%d %H:%M:%S"), "minutes": minutes}
        if append:
            r.data["appended"][-1].update(ended)
        else:
            r.data.update(ended, complete=True)
        r.save()
    print(f"[bench-large] done in {ended['minutes']:.1f} min -> {out}", file=sys.stderr)


# ----------------------------------------------------------------------------------------- the report


def _find(data: dict, **key) -> dict | None:
    """The measurement matching ``key`` (``scenario`` absent means the machine as it is), if it finished."""
    m = _record(data, **key)
    return m if m is not None and "median_s" in m else None


def _record(data: dict, **key) -> dict | None:
    """The measurement matching ``key``, finished or failed."""
    key.setdefault("setting", "threads=1")
    for m in data["measurements"]:
        if m.get("scenario") == key.get("scenario") and all(m.get(k) == v for k, v in key.items()):
            return m
    return None


def failures(data: dict) -> list[str]:
    """One line per measurement that did not finish, with its error."""
    out = []
    for m in data["measurements"]:
        if "error" in m:
            scenario = f", {m['scenario']}" if m.get("scenario") else ""
            where = f"{m['family']} n = {m['n']} {m['method']} ({m['setting']}{scenario})"
            out.append(f"- {where}: did not finish: {m['error']}")
    return out


def _cpu(rec: dict) -> float:
    """The median process (CPU) time of a measurement's calls."""
    return float(np.median(rec["cpu"]))


def _fmt(s: float) -> str:
    return f"{s * 1e3:.3g} ms" if s < 1 else f"{s:.3g} s" if s < 1000 else f"{s:.0f} s"


def _t(rec: dict | None, wall: bool = False) -> str:
    """A one-thread measurement's CPU time and (``wall``) its wall time, or a thread study's wall time."""
    if rec is None:
        return "—"
    if rec["setting"] != "threads=1" or rec.get("scenario"):
        return _fmt(rec["median_s"])
    return _fmt(_cpu(rec)) + (f" ({_fmt(rec['median_s'])})" if wall else "")


def _mib(rec: dict | None) -> str:
    return "—" if rec is None or "peak_mib" not in rec else f"{rec['peak_mib']:.0f}"


def fitted_exponent(data: dict, family: str, method: str) -> tuple[float, list[int]] | None:
    """The least-squares ``p`` of ``log t = log c + p log n`` (one-thread CPU times) and the sizes fitted.

    The sizes from :data:`FIT_FROM` up when there are two of them (below it the ``O(n^2)`` work still
    shows), else every size measured; None with fewer than two.
    """
    pts = sorted(
        (m["n"], _cpu(m))
        for m in data["measurements"]
        if m.get("family") == family
        and m["method"] == method
        and m["setting"] == "threads=1"
        and "scenario" not in m
        and "median_s" in m
    )
    large = [p for p in pts if p[0] >= FIT_FROM]
    pts = large if len(large) >= 2 else pts
    if len(pts) < 2:
        return None
    n, t = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(n, t, 1)[0]), [p[0] for p in pts]


def random_table(data: dict) -> list[str]:
    """Times, ratios to scipy, memory peaks and accuracy on the random games."""
    lines = [
        "| n | scipy | `solve_gare` | ratio | default `solve` (iterations) | ratio "
        "| peak MiB scipy / `solve_gare` / `solve` | residual scipy / `solve_gare` / `solve` "
        "| ‖X − X_gare‖/‖X_gare‖ scipy / `solve` |",
        "|--:|--:|--:|--:|--:|--:|--:|--:|--:|",
    ]
    for n in data["sizes"]:
        s, g, d = (_find(data, family="random", n=n, method=m) for m in ("scipy", "gare", "solve"))
        if s is None:
            continue
        base = _cpu(s)
        ratio = lambda r, base=base: "—" if r is None else f"{_cpu(r) / base:.3f}"  # noqa: E731
        res = " / ".join("—" if r is None else f"{r['residual']:.0e}" for r in (s, g, d))
        agree = data.get("agreement", {}).get(str(n), {})
        dist = " / ".join(f"{agree[m]:.0e}" if m in agree else "—" for m in ("scipy", "solve"))
        its = f" ({d['iterations']})" if d is not None else ""
        lines.append(
            f"| {_n(s, n)} | {_t(s, True)} | {_t(g, True)} | {ratio(g)} | {_t(d, True)}{its} | {ratio(d)} "
            f"| {_mib(s)} / {_mib(g)} / {_mib(d)} | {res} | {dist} |"
        )
    return lines


def gamma_table(data: dict) -> list[str]:
    """The ``gamma*`` search on the heat plant against one scipy solve of its game."""
    lines = [
        "| n | `optimal_level` | level tests | γ* bracket | scipy at γ_hi | search / scipy | peak MiB |",
        "|--:|--:|--:|--:|--:|--:|--:|",
    ]
    for n in data["sizes"]:
        g, s = (_find(data, family="heat", n=n, method=m) for m in ("gamma", "gamma-scipy"))
        if g is None:
            continue
        ratio = "—" if s is None else f"{_cpu(g) / _cpu(s):.1f}"
        lines.append(
            f"| {_n(g, n)} | {_t(g, True)} | {g['tests']} | [{g['gamma_lo']:.10g}, {g['gamma_hi']:.10g}] "
            f"| {_t(s, True)} | {ratio} | {_mib(g)} |"
        )
    return lines


def thread_table(data: dict) -> tuple[list[str], list[float], list[float]]:
    """One and two BLAS threads above ``n = 400``; the lines and the two-over-one ratios by scenario."""
    lines = [
        "| n | machine | `solve_gare` 1 thread | 2 threads | 2 / 1 | `solve` 1 thread | 2 threads | 2 / 1 |",
        "|--:|---|--:|--:|--:|--:|--:|--:|",
    ]
    alone, competing = [], []
    for n in data["sizes"]:
        for scenario in (None, "competing"):
            cells, ok = [], False
            for method in ("gare", "solve"):
                one = _find(data, family="random", n=n, method=method, scenario=scenario)
                two = _find(data, family="random", n=n, method=method, scenario=scenario, setting="threads=2")
                if one is None or two is None:
                    cells += ["—", "—", "—"]
                    continue
                r = two["median_s"] / one["median_s"]
                (competing if scenario else alone).append(r)
                cells += [_fmt(one["median_s"]), _fmt(two["median_s"]), f"{r:.2f}"]
                ok = True
            if ok:
                where = "beside a busy process" if scenario else "as it is"
                lines.append(f"| {n} | {where} | " + " | ".join(cells) + " |")
    return lines, alone, competing


def header(data: dict) -> list[str]:
    """The machine, the thread setting, the load and the run's length."""
    m = data["machine"]
    loads = _loads(data)
    state = "" if data.get("complete") else " **The run did not finish: the tables are partial.**"
    return [
        f"Machine: {m['cpu']}, {m['cores']} cores, Python {m['python']}, numpy {m['numpy']}, scipy "
        f"{m['scipy']}, `OPENBLAS_CORETYPE={m['OPENBLAS_CORETYPE']}`; run of {data['started']}"
        + (f", {data['minutes']:.0f} minutes" if "minutes" in data else "")
        + (f", commit {m['commit'][:10]}" if m.get("commit") else "")
        + f".{state}",
        *appended_lines(data),
        "",
        "Thread setting: every measurement outside the thread table runs with one BLAS thread "
        "(`OPENBLAS_NUM_THREADS=1`, `OMP_NUM_THREADS=1`) and lqgame's own limit off "
        "(`LQGAME_BLAS_THREADS=off`), each in a fresh process; the thread table's two-thread column sets "
        "`OPENBLAS_NUM_THREADS=2`."
        + (
            f" The 1-minute load average read before and after each measurement ranged from {min(loads):.2f} "
            f"to {max(loads):.2f} on {m['cores']} cores (other jobs share this machine: absolute times "
            "are inflated by it, the ratios less so)."
            if loads
            else ""
        ),
        "",
        "Each time is the median of the timed calls of one measurement ("
        + ", ".join(f"n = {n}: {ROUNDS.get(n, 1)}, scipy {SCIPY_ROUNDS.get(n, 1)}" for n in data["sizes"])
        + "; the γ* search once). With one thread the tables give the process (CPU) time, the work "
        "done, which the other jobs of a shared machine inflate far less than the wall time (in "
        "brackets); the ratios and the fitted exponents are of CPU times. The thread table gives wall "
        "times, since a second thread can only show its worth there. The memory peak is the resident set's "
        "high-water mark during the first call above what the process held before it (the game's own "
        "matrices excluded). The residual is the relative GARE residual (`lqgame.gare_residual`).",
    ]


def _loads(data: dict, run: int | None = None) -> list[float]:
    """The load averages read around the measurements of ``run`` (None: the first run's)."""
    return [x for r in data["measurements"] if r.get("run") == run and "loadavg" in r for x in r["loadavg"]]


def appended_lines(data: dict) -> list[str]:
    """One sentence per run appended to the first (``run --append``): when, which commit, its load."""
    out = []
    for k, a in enumerate(data.get("appended", []), start=2):
        loads = _loads(data, k)
        load = f", 1-minute load {min(loads):.2f} to {max(loads):.2f}" if loads else ""
        length = f", {a['minutes']:.0f} minutes" if "minutes" in a else ", **did not finish**"
        out += [
            "",
            f"Run {k}, appended on the same machine and versions: run of {a['started']}{length}, commit "
            f"{a['commit'][:10]}{load}. Its rows are marked (run {k}); every other row is the first run's.",
        ]
    return out


def _n(rec: dict, n: int) -> str:
    """The size cell of a table row, with the run it comes from when that is not the first."""
    return f"{n} (run {rec['run']})" if rec.get("run") else str(n)


def scaling_lines(data: dict) -> list[str]:
    """The fitted exponents and the largest size measured, in words."""
    names = (
        ("random", "scipy", "scipy `solve_discrete_are`"),
        ("random", "gare", "`solve_gare`"),
        ("random", "solve", "the default `solve`"),
        ("heat", "gamma", "the γ* search"),
    )
    out = []
    for family, method, label in names:
        fit = fitted_exponent(data, family, method)
        if fit is not None:
            cells = [_n(_find(data, family=family, n=n, method=method), n) for n in fit[1]]
            out.append(
                f"- {label}: CPU time ∝ n^{fit[0]:.2f} (least-squares fit over n = "
                f"{', '.join(cells)}; largest n measured {fit[1][-1]})"
            )
    return out


def thread_lines(alone: list[float], competing: list[float]) -> list[str]:
    """What the thread table says, and the rule of :mod:`lqgame.threads` in force."""
    from lqgame.threads import AUTO_MAX_N, AUTO_MIN_N, AUTO_THREADS

    if not alone:
        return []

    def spread(r: list[float]) -> str:
        slower = sum(x > 1.0 for x in r)
        return f"{min(r):.2f} to {max(r):.2f} times one thread's wall time ({slower} of {len(r)} slower)"

    text = f"Two threads took {spread(alone)} on the machine as it is"
    if competing:
        text += f", and {spread(competing)} beside a process that keeps a core busy"
    rule = (
        f"The rule of `lqgame/threads.py` as this page was generated: {AUTO_THREADS} BLAS thread from "
        f"n = {AUTO_MIN_N} to n = {AUTO_MAX_N}, the libraries' own setting outside that range."
    )
    return [text + ".", "", rule]


def render(data: dict) -> str:
    """The include file's text."""
    threads, alone, competing = thread_table(data)
    parts = [
        *header(data),
        "",
        "**Random games** `random_game(0, n, 3, 2)`, one thread (CPU time, wall time in brackets; "
        "ratio: lqgame's CPU time over scipy's on the same game)",
        "",
        *random_table(data),
        "",
        "**Scaling** (one thread)",
        "",
        *scaling_lines(data),
        "",
        "**The γ* search** `lqgame.hinf.optimal_level(heat_plant(0, n))` (default `rtol = 1e-6`; "
        "`benchmarks/large.py`), against one scipy solve of the plant's game at the level found",
        "",
        *gamma_table(data),
        "",
        *(["Measurements that did not finish:", "", *failures(data), ""] if failures(data) else []),
        "**BLAS threads above n = 400** (`solve_gare` and `solve`, one and two OpenBLAS threads, lqgame's "
        "limit off; wall times)",
        "",
        *threads,
        "",
        *thread_lines(alone, competing),
    ]
    return TABLE_HEADER + "\n".join(parts).rstrip() + "\n"


def report(path: Path, table: Path) -> None:
    """Write :func:`render` of the run in ``path`` to ``table`` (through a temporary)."""
    data = json.loads(path.read_text())
    tmp = table.with_suffix(".md.tmp")
    tmp.write_text(render(data), encoding="utf-8")
    tmp.replace(table)
    print(f"wrote {table}", file=sys.stderr)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python benchmarks/large.py", description=__doc__.split("\n")[0])
    p.add_argument("command", choices=("run", "report", "child"))
    p.add_argument("args", nargs="*")
    p.add_argument("--out", type=Path, default=HERE / "large.json")
    p.add_argument("--sizes", type=int, nargs="*", default=list(SIZES))
    p.add_argument("--gamma-sizes", type=int, nargs="*", default=list(GAMMA_SIZES))
    p.add_argument("--thread-sizes", type=int, nargs="*", default=list(THREAD_SIZES))
    p.add_argument("--competing-sizes", type=int, nargs="*", default=list(COMPETING_SIZES))
    p.add_argument("--table", type=Path, default=TABLE)
    p.add_argument("--append", action="store_true", help="add the measurements to the complete run in --out")
    p.add_argument("--x-file")
    p.add_argument("--gamma", type=float)
    a = p.parse_args(argv)
    if a.command == "child":
        method, problem_file, rounds = a.args
        print(json.dumps(child(method, problem_file, int(rounds), a.x_file, a.gamma)))
    elif a.command == "run":
        run(a.out, a.sizes, a.gamma_sizes, a.thread_sizes, a.competing_sizes, a.append)
    else:
        report(Path(a.args[0]) if a.args else a.out, a.table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
