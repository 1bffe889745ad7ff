"""The H-infinity table of the docs: gamma*, the design at 1.1 gamma*, times, agreement with scipy/SLICOT.

For every benchmark system that meets the standing assumptions (``lqgame.systems``, computed by
``lqgame.hinf.standing_assumptions``), in one process with one BLAS thread:

1. ``optimal_level`` (rtol 1e-6): the bracket, the number of level tests, the time; and, for
   ``n <= SEARCH_MAX_N``, the same search with the level test's GARE solved by scipy's and by
   SLICOT's stacked-R DARE (``benchmarks/hinf_reference.py``): times and brackets;
2. at ``gamma = 1.1 gamma_hi``: the exact design (time, ``||T_zw||_inf`` by lqgame's level-set
   method and by SLICOT's AB13DD through ``control.linfnorm``), the quasi-Newton and (for
   ``n <= NG_MAX_N``) the natural-gradient K-leader by gamma-continuation (time, levels,
   iterations, distance to the exact design);
3. at the same level, scipy's ``solve_discrete_are(A, B, Q, R, s=S)`` and SLICOT's
   ``control.dare(..., method="slycot")`` on the stacked GARE: each one's relative GARE residual and
   its distance to lqgame's ``X``; where they disagree the residuals decide.

The leaders run with ``tol = 1e-10`` and a budget per level; where one stops at a floor of its
stopping quantity above that tolerance, the sweep is rerun with ``tol = FALLBACK_TOL`` and the table
says so (with the floor reached). Writes ``benchmarks/hinf-table.json`` (every number) and
``docs/includes/hinf-table.md`` (included by ``docs/hinf.md``). Outside ``make test`` and CI: the
whole run takes tens of minutes (``cm5``, ``n = 480``, most of it).

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/hinf_table.py [--only cdp cm3] [--max-n 120]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import control
import numpy as np

import lqgame
from lqgame import systems
from lqgame.hinf import as_plant, optimal_level, standing_assumptions, synthesize
from lqgame.hinf.optimal import DEFAULT_RTOL as RTOL
from lqgame.hinf.plant import closed_loop

sys.path.insert(0, str(Path(__file__).resolve().parent))
from hinf_reference import SOLVERS, searching_with

ROOT = Path(__file__).resolve().parents[1]
TABLE = ROOT / "docs" / "includes" / "hinf-table.md"
DATA = ROOT / "benchmarks" / "hinf-table.json"
LEVEL = 1.1
#: the leaders' budget per level, the tolerance first tried and the one a floor falls back to
BUDGET = {"quasi-newton": 100, "natural-gradient": 5_000}
TOL, FALLBACK_TOL = 1e-10, 1e-7
NG_MAX_N = 60
SEARCH_MAX_N = 120


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _rel(a, b) -> float:
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300))


def _search_with(s, solver: str, reference) -> dict:
    try:
        with searching_with(solver):
            opt, t = _timed(lambda: optimal_level(s))
    except lqgame.LQGameError as exc:
        return {"ok": False, "error": f"{type(exc).__name__}: {exc}"}
    agree = opt.gamma_lo <= reference.gamma_hi and reference.gamma_lo <= opt.gamma_hi
    tests = opt.bracket_tests
    return {"ok": True, "time": t, "bracket": list(opt.bracket), "tests": tests, "overlaps_lqgame": agree}


def _leader(s, gamma, opt, method: str) -> dict:
    """The leader's sweep at ``gamma``; on a non-converged level, once more with the fallback tolerance."""
    out = {}
    for tol in (TOL, FALLBACK_TOL):
        d, t = _timed(
            lambda tol=tol: synthesize(s, gamma, method=method, bracket=opt, tol=tol, max_iter=BUDGET[method])
        )
        levels = d.sweep.levels
        run = {
            "tol": tol,
            "converged": d.converged,
            "reason": d.reason,
            "time": t,
            "levels": len(levels),
            "iterations": [x.iterations for x in levels],
            "last_residual": [x.result.history[-1].residual for x in levels],
            "K_error": d.K_error,
            "X_error": d.X_error,
            "norm": d.hinf_norm if d.gamma == gamma else None,
        }
        out[f"tol={tol:g}"] = run
        if d.converged:
            break
    return out


def _dare(game, X_ref, solver: str) -> dict:
    try:
        sol, t = _timed(lambda: SOLVERS[solver](game))
    except lqgame.LQGameError as exc:
        return {"ok": False, "error": str(exc)}
    return {"ok": True, "time": t, "residual": sol.residual, "rel_diff": _rel(sol.X, X_ref)}


def _sigma_max_lu(A, B, C, D, theta: float) -> float:
    """``sigma_max(C (e^{i theta} I - A)^{-1} B + D)`` by a dense LU solve (independent of both norms)."""
    G = C @ np.linalg.solve(np.exp(1j * theta) * np.eye(A.shape[0]) - A, B) + D
    return float(np.linalg.svd(G, compute_uv=False)[0])


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def row(name: str) -> dict:
    s = systems.load(name)
    plant = as_plant(s)
    opt, t_search = _timed(lambda: optimal_level(s))
    out = {"name": name, "n": plant.n, "m_w": plant.m_w, "m_u": plant.m_u, "gamma_lo": opt.gamma_lo}
    out.update(gamma_hi=opt.gamma_hi, tests=opt.bracket_tests, search_time=t_search)
    out.update(lo_failed=opt.lo_test.failed)
    out.update(
        lqr_norm=opt.lqr_norm, lower_bound=opt.lower_bound, levels_tested=[list(x) for x in opt.levels_tested]
    )
    if plant.n <= SEARCH_MAX_N:
        out["search_scipy"] = _search_with(s, "scipy", opt)
        out["search_slicot"] = _search_with(s, "slicot", opt)
    gamma = LEVEL * opt.gamma_hi
    d, t_exact = _timed(lambda: synthesize(s, gamma, bracket=opt))
    A, B, C, D = closed_loop(plant, d.K)
    slicot_norm, slicot_freq = control.linfnorm(control.ss(A, B, C, D, 1.0))
    out["exact"] = {
        "time": t_exact,
        "converged": d.converged,
        "norm": d.hinf_norm,
        "norm_upper": d.norm.upper,
    }
    out["exact"].update(
        ab13dd=float(slicot_norm), ab13dd_frequency=float(slicot_freq), peak=d.norm.peak_frequency
    )
    out["exact"].update(rho=d.spectral_radius, gare_residual=d.test.gare_residual)
    out["exact"]["lu_at_peak"] = _sigma_max_lu(A, B, C, D, d.norm.peak_frequency)
    out["exact"]["lu_at_ab13dd"] = _sigma_max_lu(A, B, C, D, float(slicot_freq))
    out["quasi-newton"] = _leader(s, gamma, opt, "quasi-newton")
    if plant.n <= NG_MAX_N:
        out["natural-gradient"] = _leader(s, gamma, opt, "natural-gradient")
    game = plant.game(gamma)
    out["scipy"], out["slicot"] = _dare(game, d.X, "scipy"), _dare(game, d.X, "slicot")
    return out


# ------------------------------------------------------------------------------------- the markdown
def _t(x: float) -> str:
    return f"{x * 1e3:.3g} ms" if x < 1 else f"{x:.3g} s"


def _leader_cell(runs: dict | None) -> str:
    if runs is None:
        return f"not run (n > {NG_MAX_N}: budget)"
    r = list(runs.values())[-1]
    its = r["iterations"]
    span = f"{min(its)}–{max(its)}" if its and min(its) != max(its) else (str(its[0]) if its else "—")
    head = f"{_t(r['time'])}, {r['levels']} level{'s' if r['levels'] != 1 else ''} × {span} it."
    if not r["converged"]:
        return (
            f"**not converged** at level {r['levels'] - 1} (tol {r['tol']:g}): {its[-1]} it., estimated "
            f"relative distance to the equilibrium {r['last_residual'][-1]:.1e}"
        )
    err = f"<br>‖K − K*‖/‖K*‖ = {r['K_error']:.0e}"
    if len(runs) > 1:
        first = next(iter(runs.values()))
        floor = min(first["last_residual"][-1:] or [float("nan")])
        err += (
            f"<br>tol {r['tol']:g} (at tol {TOL:g} the level stalled at {floor:.1e} after "
            f"{first['iterations'][-1]} it.)"
        )
    return head + err


def _search_cell(r: dict) -> str:
    cells = []
    for key in ("search_scipy", "search_slicot"):
        x = r.get(key)
        if x is None:
            cells.append("—")
        elif not x["ok"]:
            cells.append("failed")
        else:
            cells.append(_t(x["time"]) + ("" if x["overlaps_lqgame"] else " (**other bracket**)"))
    return " / ".join(cells)


def _agreement(r: dict) -> str:
    ours = r["exact"]["gare_residual"]
    cells = [f"{ours:.0e}"]
    verdict = []
    for key, label in (("scipy", "scipy"), ("slicot", "SLICOT")):
        x = r[key]
        if not x["ok"]:
            cells.append(f"failed ({_one_line(x['error'])[:70]}…)")
            verdict.append(f"{label} failed")
            continue
        cells.append(f"{x['residual']:.0e}; {x['rel_diff']:.0e}")
        if x["rel_diff"] > 1e-8:
            verdict.append(
                f"{label} differs: residuals decide for {'lqgame' if ours <= x['residual'] else label}"
            )
    agree = [
        lab
        for key, lab in (("scipy", "scipy"), ("slicot", "SLICOT"))
        if r[key]["ok"] and r[key]["rel_diff"] <= 1e-8
    ]
    verb = "agree" if len(agree) > 1 else "agrees"
    head = f"{' and '.join(agree)} {verb} (≤ 1e-8)" if agree else "neither agrees"
    return " | ".join(cells) + " | " + "; ".join([head, *verdict])


def markdown(rows: list[dict], meta: dict) -> str:
    lines = [
        "<!-- Written by benchmarks/hinf_table.py from benchmarks/hinf-table.json; do not edit by hand. -->",
        "",
        f"Generated {meta['date']} at commit {meta['commit']} on {meta['machine']} (one BLAS thread; "
        f"1-minute load average {meta['load'][0]:.1f} to {meta['load'][1]:.1f}: other jobs shared the "
        f"machine, so the times are upper bounds; ratios within a row are comparable). "
        f"Whole run {meta['total']:.0f} s.",
        "",
        "**γ\\* and the design at γ = 1.1 γ_hi.** γ_hi is the upper end of the bracket (`rtol` 1e-6); "
        '"fails by" is the condition the test fails at γ_lo; the norm is the closed loop\'s ‖T_zw‖∞ at '
        "1.1 γ_hi by lqgame's level-set method and by SLICOT's AB13DD (`control.linfnorm`; where they differ "
        "by more than 1e-7, the notes below the table give σ_max at both peak frequencies by a dense LU "
        "solve); "
        f"the search on scipy's and SLICOT's DARE ran for n ≤ {SEARCH_MAX_N} (— above; \"failed\": the "
        "solver could not solve a level test's GARE); the leaders are "
        f"the K-leader by γ-continuation (tolerance {TOL:g}, budget {BUDGET['quasi-newton']} (quasi-Newton) "
        f"/ {BUDGET['natural-gradient']} (natural gradient) iterations per level).",
        "",
        "| system | n | γ* ≤ γ_hi | γ_lo fails by | tests | search | search on scipy / SLICOT DARE | "
        "‖T_zw‖∞ at 1.1 γ_hi (lqgame; AB13DD) | exact | quasi-Newton | natural gradient |",
        "|---|--:|--:|---|--:|--:|--:|--:|--:|---|---|",
    ]
    for r in rows:
        if "error" in r:
            lines.append(
                f"| `{r['name']}` | {r['n']} | **failed**: {_one_line(r['error'])[:200]} |" + " |" * 8
            )
            continue
        e = r["exact"]
        lines.append(
            f"| `{r['name']}` | {r['n']} | {r['gamma_hi']:.7g} | {r['lo_failed']} | {r['tests']} | "
            f"{_t(r['search_time'])} | {_search_cell(r)} | {e['norm']:.7g}; {e['ab13dd']:.7g} | "
            f"{_t(e['time'])} | {_leader_cell(r['quasi-newton'])} | "
            f"{_leader_cell(r.get('natural-gradient'))} |"
        )
    lines += _norm_notes(rows)
    lines += [
        "",
        "**Agreement at γ = 1.1 γ_hi** with scipy's `solve_discrete_are(A, B, Q, R, s=S)` and SLICOT's "
        "`control.dare(..., method='slycot')` on the stacked GARE of `plant.game(γ)` (with `D11 = 0`: "
        "`B = [Bu, Bw]`, `R = blkdiag(D12'D12, −γ²I)`, `S = [C1'D12, 0]`; with `D11 ≠ 0` the game's "
        "`B1`, `R1`, `R2`, `S1`, `S2` of `lqgame.hinf.plant`): each solution's relative GARE residual and "
        "its distance "
        "‖X − X_lqgame‖/‖X_lqgame‖; a solution counts only if it is stabilizing with residual ≤ 1e-8.",
        "",
        "| system | lqgame residual | scipy: residual; distance | SLICOT: residual; distance | verdict |",
        "|---|--:|--:|--:|---|",
    ]
    lines += [f"| `{r['name']}` | {_agreement(r)} |" for r in rows if "error" not in r]
    lines += ["", "What the run shows:", "", *_summary([r for r in rows if "error" not in r])]
    return "\n".join(lines) + "\n"


def _names(names) -> str:
    return ", ".join(f"`{n}`" for n in names) or "none"


def _span(values) -> str:
    return f"{min(values)} to {max(values)}"


def _summary(rows: list[dict]) -> list[str]:
    """The table's findings, each number computed from the rows."""
    by = lambda key: [r["name"] for r in rows if r["lo_failed"] == key]  # noqa: E731
    near = [r["name"] for r in rows if r["lqr_norm"] <= 1.01 * r["gamma_hi"]]
    e = {r["name"]: r["exact"] for r in rows}
    certified = [
        r for r in rows if r["exact"]["converged"] and r["exact"]["norm_upper"] < LEVEL * r["gamma_hi"]
    ]
    gap = {n: abs(x["ab13dd"] - x["norm"]) / x["norm"] for n, x in e.items()}
    worst = max(gap, key=gap.get)
    narrow = sum(r["gamma_hi"] - r["gamma_lo"] <= RTOL * r["gamma_hi"] * (1 + 1e-12) for r in rows)
    out = [
        f"- Brackets: {narrow} of {len(rows)} narrowed to rtol {RTOL:g}, with "
        f"{_span([r['tests'] for r in rows])} level tests; γ_lo fails by "
        f"(a2) on {len(by('a2'))} systems and by the loss of the stabilizing GARE solution on "
        f"{_names(by('gare'))}; the LQR controller is within 1 % of γ* on {_names(near)}.",
        f"- Exact designs at 1.1 γ_hi certified by lqgame's norm: {len(certified)} of {len(rows)}; lqgame's "
        f"and AB13DD's norms agree to {gap[worst]:.1e} relative at worst (`{worst}`).",
    ]
    for method in ("quasi-newton", "natural-gradient"):
        out.append(_leader_summary(rows, method))
    both = [r for r in rows if r["scipy"].get("ok")]
    residuals = [r["scipy"]["residual"] for r in both]
    out.append(
        f"- scipy's DARE at 1.1 γ_hi: a stabilizing solution on {len(both)} of {len(rows)} systems, within "
        f"{max(r['scipy']['rel_diff'] for r in both):.0e} of lqgame's `X` (residuals "
        f"{min(residuals):.0e} to {max(residuals):.0e}); "
        f"SLICOT's fails on {_names([r['name'] for r in rows if not r['slicot'].get('ok')])}."
    )
    return out


LEADER_NAMES = {"quasi-newton": "quasi-Newton", "natural-gradient": "natural-gradient"}


def _leader_summary(rows: list[dict], method: str) -> str:
    """One line per leader: where it reached the exact design, how closely, in how many levels and steps."""
    runs = {r["name"]: list(r[method].values())[-1] for r in rows if r.get(method)}
    done = {n: x for n, x in runs.items() if x["converged"]}
    missed = [f"`{n}` ({x['last_residual'][-1]:.1e})" for n, x in runs.items() if not x["converged"]]
    its = [i for x in done.values() for i in x["iterations"]]
    line = (
        f"- The {LEADER_NAMES[method]} K-leader reaches the exact design on {len(done)} of {len(runs)} "
        "systems run, within "
        f"{max(x['K_error'] for x in done.values()):.1e} relative in `K`, in "
        f"{_span([x['levels'] for x in done.values()])} levels of {_span(its)} iterations"
    )
    tail = f"; not converged (estimated distance at the end): {', '.join(missed)}." if missed else "."
    return line + tail


def _norm_notes(rows: list[dict]) -> list[str]:
    """Where AB13DD and lqgame's norm differ: sigma_max at both peaks by an LU solve (which is right)."""
    notes = []
    for r in rows:
        e = r.get("exact")
        if e is None or abs(e["ab13dd"] - e["norm"]) <= 1e-7 * e["norm"]:
            continue
        notes.append(
            f"- `{r['name']}`: AB13DD returns {e['ab13dd']:.10g} at θ = {e['ab13dd_frequency']:.6g} "
            f"rad/sample "
            f"(σ_max there by LU: {e['lu_at_ab13dd']:.10g}); lqgame's peak θ = {e['peak']:.6g} has σ_max "
            f"{e['norm']:.10g} (by LU: {e['lu_at_peak']:.10g}), so the norm is at least that: "
            + (
                "AB13DD missed the higher peak."
                if e["lu_at_peak"] > e["ab13dd"]
                else "lqgame's value is the lower one."
            )
        )
    return ["", "Where the two norms differ:", "", *notes] if notes else []


def _commit() -> str:
    """The commit the run starts from (with ``+dirty`` when the tracked files differ from it)."""
    try:
        run = lambda *a: subprocess.run(["git", *a], cwd=ROOT, capture_output=True, text=True, check=True)  # noqa: E731
        commit = run("rev-parse", "--short", "HEAD").stdout.strip()
        dirty = run("status", "--porcelain", "--untracked-files=no").stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return commit + ("+dirty" if dirty else "")


def _meta(total: float, loads: list[float], commit: str) -> dict:
    cpu = next(
        (
            ln.split(":", 1)[1].strip()
            for ln in Path("/proc/cpuinfo").read_text().splitlines()
            if "model name" in ln
        ),
        platform.processor() or "unknown CPU",
    )
    return {
        "date": time.strftime("%Y-%m-%d"),
        "commit": commit,
        "machine": f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}",
        "load": (min(loads), max(loads)),
        "total": total,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", help="these systems only (the table is then not written)")
    parser.add_argument("--max-n", type=int, default=None, help="skip systems with more states")
    parser.add_argument("--table", type=Path, default=TABLE)
    parser.add_argument("--data", type=Path, default=DATA)
    parser.add_argument(
        "--markdown-only", action="store_true", help="rewrite the table from --data; compute nothing"
    )
    args = parser.parse_args(argv)
    if args.markdown_only:
        data = json.loads(args.data.read_text())
        args.table.write_text(markdown(data["rows"], data["meta"]))
        return 0
    if os.environ.get("OPENBLAS_NUM_THREADS") != "1":
        parser.error("run with OPENBLAS_NUM_THREADS=1 (the times are single-threaded)")
    names = [n for n in systems.names() if _meets(n)]
    if args.only:
        names = [n for n in names if n in args.only]
    if args.max_n is not None:
        names = [n for n in names if systems.load(n).n <= args.max_n]
    t0, rows, loads, commit = time.perf_counter(), [], [os.getloadavg()[0]], _commit()
    for name in names:
        r, t = _timed(lambda name=name: row(name))
        loads.append(os.getloadavg()[0])
        rows.append(r)
        print(
            f"{name:5s} n={r['n']:3d} gamma_hi={r['gamma_hi']:.8g} row {t:.1f} s", file=sys.stderr, flush=True
        )
    meta = _meta(time.perf_counter() - t0, loads, commit)
    args.data.write_text(json.dumps({"meta": meta, "rows": rows}, indent=1) + "\n")
    if not args.only and args.max_n is None:
        args.table.write_text(markdown(rows, meta))
    else:
        print(markdown(rows, meta))
    return 0


def _meets(name: str) -> bool:
    return standing_assumptions(systems.load(name)).holds


if __name__ == "__main__":
    sys.exit(main())
