"""The output-feedback table of the docs: the discrete-time optimal levels of the bundled systems, and SB10DD.

For every bundled system that meets the output-feedback standing assumptions
(``lqgame.hinf.standing_assumptions(plant, information="output")``; 11 of 37), sampled at 0.1 s, in
one process with one BLAS thread:

1. the certified brackets of the optimal levels of state feedback, full information and output
   feedback (``optimal_level``, rtol 1e-6), with the condition that fails at each ``gamma_lo`` and
   the number of level tests;
2. the central output-feedback controller at ``1.1 gamma_hi``: its closed loop's spectral radius and
   ``||T_zw||_inf`` by lqgame's level-set norm and by SLICOT's AB13DD (``control.linfnorm``), and the
   largest condition number of the matrices its formulas invert;
3. the level ``hinfsyn`` chooses (the lowest of ``gamma_hi (1 + 1e-4, 1e-3, 1e-2, 0.1)`` whose
   controller is certified) and its certified norm;
4. SLICOT's SB10DD (slycot) at ``1.0001``, ``1.01``, ``1.1`` and ``2 gamma_hi``: whether it returns a
   controller, whether its closed loop is certified here (Schur, below the level by AB13DD and by
   lqgame's norm), and where it is, the relative distance of its controller ``[A_K B_K; C_K D_K]`` and of its
   closed-loop norm to lqgame's.

Writes ``benchmarks/hinf-output-table.json`` (every number) and ``docs/includes/hinf-output-table.md``
(included by ``docs/hinf.md``; ``tests/unit/test_hinf_output_table.py`` checks that the page is the
rendering of the file and that the file's numbers keep the orderings the theory gives). The page's
header gives the committed run's time; ``cbm`` (``n = 348``) takes most of it::

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/hinf_output_table.py [--only he4 ac5]
    .venv/bin/python benchmarks/hinf_output_table.py --markdown-only   # re-render from the file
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

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TABLE = ROOT / "docs" / "includes" / "hinf-output-table.md"
DATA = ROOT / "benchmarks" / "hinf-output-table.json"
LEVEL = 1.1
SB10DD_LEVELS = (1.0001, 1.01, 1.1, 2.0)
INFORMATION = ("state", "full", "output")


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _rel(a, b) -> float:
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300))


def _bracket(plant, information: str) -> dict:
    from lqgame.hinf import optimal_level

    opt, t = _timed(lambda: optimal_level(plant, information=information))
    inside = [u for u in opt.unresolved if opt.gamma_lo < u.gamma < opt.gamma_hi]
    return {
        "gamma_lo": opt.gamma_lo, "gamma_hi": opt.gamma_hi, "lo_failed": opt.lo_test.failed,
        "lo_reason": opt.lo_reason, "tests": opt.bracket_tests, "converged": opt.converged, "time": t,
        "reason": opt.reason, "unresolved_inside": len(inside),
    }  # fmt: skip


def _lo_md(b: dict) -> str:
    """What fails at ``gamma_lo``; for a bracket that ends at an unresolved band, also where."""
    if b["converged"]:
        return b["lo_failed"]
    return f"{b['lo_failed']} at {_g(b['gamma_lo'])}, unresolved between"


def _level_md(b: dict) -> str:
    return f"{_g(b['gamma_hi'])} ({_lo_md(b)})"


def _ab13dd(A, B, C, D) -> float:
    import control

    return float(control.linfnorm(control.ss(A, B, C, D, 1.0))[0])


def _design(plant, gamma: float) -> dict:
    from lqgame.hinf import synthesize
    from lqgame.hinf.output import output_closed_loop

    d, t = _timed(lambda: synthesize(plant, gamma, information="output"))
    loop = output_closed_loop(plant, d.A_K, d.B_K, d.C_K, d.D_K)
    worst = max(v for k, v in d.conditioning.items() if k != "filter")
    return {
        "gamma": gamma, "time": t, "norm": d.hinf_norm, "norm_upper": d.norm.upper, "ab13dd": _ab13dd(*loop),
        "rho": d.spectral_radius, "coupling": d.test.coupling, "condition": worst,
        "controller": np.block([[d.A_K, d.B_K], [d.C_K, d.D_K]]),
    }  # fmt: skip


def _hinfsyn(plant) -> tuple[dict, object]:
    """The level hinfsyn chooses and its certified norm; and its design (reused for SB10DD at that level)."""
    from lqgame.interop.hinfsyn import hinfsyn_design

    P = _statespace(plant)
    d, opt, refused = hinfsyn_design(P, plant.p_y, plant.m_u)
    row = {
        "gamma": d.gamma,
        "factor": d.gamma / opt.gamma_hi,
        "norm_upper": d.norm.upper,
        "refused": len(refused),
    }
    return row, d


def _statespace(plant):
    from lqgame.hinf import Realization

    B, C = np.hstack([plant.Bw, plant.Bu]), np.vstack([plant.C1, plant.C2])
    return Realization(plant.A, B, C, np.block([[plant.D11, plant.D12], [plant.D21, plant.D22]]), plant.dt)


def _sb10dd(plant, gamma: float, ours: dict) -> dict:
    """SB10DD at ``gamma``: returned or not, certified here or not, and its distance to lqgame's design."""
    import slycot

    from lqgame.hinf import hinf_norm
    from lqgame.hinf.output import output_closed_loop

    P = _statespace(plant)
    try:
        out = slycot.sb10dd(
            plant.n, P.B.shape[1], P.C.shape[0], plant.m_u, plant.p_y, gamma, P.A, P.B, P.C, P.D
        )
    except slycot.exceptions.SlycotError as exc:
        return {"returned": False, "error": " ".join(str(exc).split())}
    K = out[1:5]
    loop = output_closed_loop(plant, *K)
    rho = float(np.max(np.abs(np.linalg.eigvals(loop[0]))))
    row = {"returned": True, "rho": rho, "certified": False}
    if rho < 1:
        norm, slicot = hinf_norm(*loop), _ab13dd(*loop)
        row.update(
            norm_upper=norm.upper, ab13dd=slicot, certified=bool(norm.upper < gamma and slicot < gamma)
        )
        if "controller" in ours:
            controller = np.block([[K[0], K[1]], [K[2], K[3]]])
            row.update(controller_rel=_rel(controller, ours["controller"]))
            row.update(norm_rel=abs(norm.norm - ours["norm"]) / ours["norm"])
    row["lqgame_refused"] = ours.get("refused")
    return row


def row(name: str) -> dict:
    from lqgame import LQGameError, systems

    plant = systems.load(name)
    out = {"name": name, "n": plant.n, "m_w": plant.m_w, "m_u": plant.m_u, "p": plant.p, "p_y": plant.p_y}
    for information in INFORMATION:
        out[information] = _bracket(plant, information)
    hi = out["output"]["gamma_hi"]
    design = _design(plant, LEVEL * hi)
    out["hinfsyn"], chosen = _hinfsyn(plant)
    out["sb10dd"] = {}
    for factor in SB10DD_LEVELS:
        try:
            if factor == LEVEL:
                ours = design
            elif chosen.gamma == factor * hi:  # hinfsyn's design is the one at this level
                K = np.block([[chosen.A_K, chosen.B_K], [chosen.C_K, chosen.D_K]])
                ours = {"norm": chosen.hinf_norm, "controller": K}
            else:
                ours = _design(plant, factor * hi)
        except LQGameError as exc:  # lqgame refuses the level: SB10DD's closed loop is still checked
            ours = {"refused": " ".join(str(exc).split())}
        out["sb10dd"][str(factor)] = _sb10dd(plant, factor * hi, ours)
    design.pop("controller")
    out["design"] = design
    return out


# ------------------------------------------------------------------------------------------ markdown
def _g(x: float, digits: int = 7) -> str:
    return f"{x:.{digits}g}"


def _t(x: float) -> str:
    return f"{x * 1e3:.3g} ms" if x < 1 else f"{x:.3g} s"


def _sb_cell(r: dict) -> str:
    """One SB10DD run: certified here (✓), returned but not certified (its norm or ρ), or refused."""
    if not r["returned"]:
        return "refused"
    if not r["certified"]:
        return f"**no** (norm {_g(r['ab13dd'], 4)})" if "ab13dd" in r else f"**no** (ρ {r['rho']:.4g})"
    return "✓"


def _agreement(r: dict) -> str:
    runs = [s for s in r["sb10dd"].values() if s.get("certified") and "controller_rel" in s]
    if not runs:
        return "—"
    return f"{max(s['controller_rel'] for s in runs):.0e}; {max(s['norm_rel'] for s in runs):.0e}"


def _row_md(r: dict) -> str:
    o, d = r["output"], r["design"]
    below = " (< state feedback)" if o["gamma_hi"] < r["state"]["gamma_lo"] else ""
    sb = " / ".join(_sb_cell(r["sb10dd"][str(f)]) for f in SB10DD_LEVELS)
    cells = [
        f"`{r['name']}`", str(r["n"]), f"{r['m_w']}/{r['m_u']}/{r['p']}/{r['p_y']}",
        _level_md(r["state"]), _level_md(r["full"]),
        f"**{_g(o['gamma_hi'])}**{below} ({_lo_md(o)}, {o['tests']} tests, {_t(o['time'])})",
        f"{_g(d['norm'])}; {_g(d['ab13dd'])}", f"{d['rho']:.6f}", f"{d['condition']:.2g}",
        f"{r['hinfsyn']['factor'] - 1:.0e}", sb, _agreement(r),
    ]  # fmt: skip
    return "| " + " | ".join(cells) + " |"


def _summary(rows: list[dict]) -> list[str]:
    below = [r["name"] for r in rows if r["output"]["gamma_hi"] < r["state"]["gamma_lo"]]
    equal = [r["name"] for r in rows if r["output"]["lo_failed"].startswith("x-")]
    certified = [(r["name"], f) for r in rows for f, s in r["sb10dd"].items() if s.get("certified")]
    missed = [
        (r["name"], f) for r in rows for f, s in r["sb10dd"].items() if s["returned"] and not s["certified"]
    ]
    refused = [(r["name"], f) for r in rows for f, s in r["sb10dd"].items() if not s["returned"]]
    both = [s for r in rows for s in r["sb10dd"].values() if s.get("certified") and "controller_rel" in s]
    diffs, norms = [s["controller_rel"] for s in both], [s["norm_rel"] for s in both]
    return [
        "- Output feedback below state feedback (discrete time: `D_K y` sees `D21 w` at once): "
        f"{len(below)} of {len(rows)} systems ({', '.join(f'`{n}`' for n in below)}).",
        "- Output feedback at the full-information level (the test fails at γ_lo by `X`'s condition, "
        "not the coupling):"
        f" {', '.join(f'`{n}`' for n in equal) or 'none'}.",
        f"- SB10DD at 1.0001, 1.01, 1.1 and 2 γ_hi ({len(SB10DD_LEVELS) * len(rows)} runs): "
        f"{len(certified)} closed loops certified here, {len(missed)} returned but not certified "
        f"({', '.join(f'`{n}` at {f}' for n, f in missed) or 'none'}), "
        f"{len(refused)} refused by SB10DD ({', '.join(f'`{n}` at {f}' for n, f in refused) or 'none'}).",
        f"- Where SB10DD's closed loop is certified, its controller is within {max(diffs):.1e} of lqgame's "
        f"(relative, median {np.median(diffs):.1e}) and its closed-loop norm within {max(norms):.1e} "
        f"(median {np.median(norms):.1e}).",
    ]


def markdown(rows: list[dict], meta: dict) -> str:
    head = [
        "<!-- Written by benchmarks/hinf_output_table.py from benchmarks/hinf-output-table.json; "
        "do not edit. -->",
        "",
        f"Generated {meta['date']} at commit {meta['commit']} on {meta['machine']}, Python {meta['python']} "
        f"(one BLAS thread). Whole run {meta['seconds']:.0f} s.",
        "",
        "| system | n | m_w/m_u/p/p_y | state feedback γ_hi (γ_lo fails by) | full information | "
        "**output feedback** γ_hi (γ_lo fails by, tests, time) | ‖T_zw‖∞ at 1.1 γ_hi (lqgame; AB13DD) | "
        "ρ(closed loop) | largest cond. | `hinfsyn` level − 1 (× γ_hi) | "
        "SB10DD at 1.0001 / 1.01 / 1.1 / 2 γ_hi certified here | "
        "SB10DD − lqgame where certified (controller; norm) |",
        "|---|--:|---|--:|--:|--:|--:|--:|--:|--:|---|--:|",
    ]
    return "\n".join([*head, *(_row_md(r) for r in rows), "", *_summary(rows), ""])


# ---------------------------------------------------------------------------------------------- main
def _meta(seconds: float) -> dict:
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=ROOT
        ).stdout.strip()
    except OSError:
        commit = "unknown"
    cpu = platform.processor() or platform.machine()
    try:
        cpu = next(
            line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")
        )
    except (OSError, StopIteration):
        pass
    return {
        "date": time.strftime("%Y-%m-%d"), "commit": commit or "unknown", "python": platform.python_version(),
        "machine": f"{cpu}, {os.cpu_count()} cores", "seconds": seconds,
    }  # fmt: skip


def _names() -> list[str]:
    from lqgame import systems
    from lqgame.hinf import standing_assumptions

    return [n for n in systems.names() if standing_assumptions(systems.load(n), information="output").holds]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--only", nargs="+", metavar="NAME", help="these systems only (prints the table)")
    parser.add_argument("--markdown-only", action="store_true", help="re-render the table from the data file")
    args = parser.parse_args(argv)
    if args.markdown_only:
        data = json.loads(DATA.read_text())
        TABLE.write_text(markdown(data["rows"], data["meta"]))
        return 0
    if os.environ.get("OPENBLAS_NUM_THREADS") != "1":
        parser.error("run with OPENBLAS_NUM_THREADS=1 (the times are single-threaded)")
    names = [n for n in _names() if not args.only or n in args.only]
    t0, rows = time.perf_counter(), []
    for name in names:
        r, t = _timed(lambda name=name: row(name))
        rows.append(r)
        print(
            f"{name:5s} n={r['n']:3d} output gamma_hi={r['output']['gamma_hi']:.8g} row {t:.1f} s",
            file=sys.stderr,
        )
    meta = _meta(time.perf_counter() - t0)
    if args.only:
        print(markdown(rows, meta))
        return 0
    DATA.write_text(json.dumps({"meta": meta, "rows": rows}, indent=1) + "\n")
    TABLE.write_text(markdown(rows, meta))
    return 0


if __name__ == "__main__":
    sys.exit(main())
