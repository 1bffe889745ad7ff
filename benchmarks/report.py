"""Turn the JSON of one ``make bench`` run into the performance page's tables, plot and targets.

Usage (``make bench`` runs it)::

    python benchmarks/report.py benchmarks/latest.json [--out DIR] [--table FILE]

Writes ``benchmarks/perf-scaling.png`` (time against n for the benchmark games and the random
games; ``--out`` names another folder) and ``docs/includes/perf-table.md`` (``--table`` names another
file): the machine and the load, each target with its measured ratio and whether it is met, the tables
(grouped by size) and the measurements of ``init="auto"`` and of the BLAS threads. Every number comes
from the JSON file of one run; ratios are of medians measured interleaved in that run.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from tests.benchmarks.methods import CONFIGURATIONS, DIRECT  # noqa: E402 - the repository's own module

#: the include file of docs/performance.md
TABLE = HERE.parent / "docs" / "includes" / "perf-table.md"
TABLE_HEADER = (
    "<!-- Written by `make bench` (benchmarks/report.py) from benchmarks/latest.json; "
    "do not edit by hand. -->\n\n"
)
KERNELS = {
    "lyapunov-doubling": "lqgame Lyapunov solve (squared Smith)",
    "lyapunov-scipy": "scipy `solve_discrete_lyapunov`",
    "eigvals": "`numpy.linalg.eigvals`",
    "gemm": "one product `A @ M`",
}
#: the size groups of the benchmark games
GROUPS = ((1, 20, "n ≤ 20"), (21, 49, "20 < n < 50"), (50, 130, "50 ≤ n ≤ 130"), (131, 10**6, "n > 130"))
#: the targets of the speed issue
PI_TARGET, DEFAULT_TARGET, SMALL_MS, AUTO_TARGET, ACCURACY = 0.5, 1.0, 2e-3, 3.0, 1e-8
ITERATIVE = ("default", "qn-exact", "qn-qn", "qn-qn-adaptive", "ng-exact", "auto-K")
SHORT = {
    "scipy-dare": "scipy",
    "slycot-dare": "SLICOT",
    "lqgame-gare": "`solve_gare`",
    "default": "default",
    "qn-exact": "QN/exact",
    "qn-qn": "PI (QN/QN)",
    "qn-qn-adaptive": "PI adaptive",
    "ng-exact": "NG/exact",
    "auto-K": "K, `auto`",
}


def load(path: Path) -> dict:
    data = json.loads(path.read_text())
    games, kernels, splits, extras, hinf = [], {}, {}, {}, {}
    for b in data["benchmarks"]:
        info = b["extra_info"]
        if info.get("suite") == "hinf":  # tests/benchmarks/test_hinf.py: its own table
            hinf[(info["method"], info["system"])] = dict(info, min_s=b["stats"]["min"])
        elif info.get("family") in ("hinf", "random"):
            games.append(info)
        elif "total_s" in info:
            splits[info["method"]] = dict(info, rounds=b["stats"]["rounds"])
        elif info.get("method") in KERNELS:
            kernels[(info["method"], info["n"])] = dict(info, min_s=b["stats"]["min"])
        elif "study" in info:
            extras[info["study"]] = info
    return dict(
        games=games,
        kernels=kernels,
        splits=splits,
        extras=extras,
        hinf=hinf,
        machine=data.get("machine_info", {}),
        datetime=data.get("datetime"),
        commit=data.get("commit_info", {}),
    )


def cpu_name(machine: dict) -> str:
    brand = (machine.get("cpu") or {}).get("brand_raw")
    if brand:
        return brand
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def fmt_time(s: float) -> str:
    if s < 1e-3:
        return f"{s * 1e6:.3g} µs"
    return f"{s * 1e3:.3g} ms" if s < 1 else f"{s:.3g} s"


def ratio(game: dict, name: str, key: str = "median_s") -> float | None:
    """The configuration's median time over scipy's, measured interleaved in the game's benchmark."""
    c, s = game["configurations"].get(name, {}), game["configurations"].get("scipy-dare", {})
    if key not in c or key not in s:
        return None
    return c[key] / s[key]


def label(game: dict) -> str:
    if game["family"] == "hinf":
        return f"`{game['system']}` {game['factor']:g}γ*"
    return f"n = {game['n']}"


def cell(game: dict, name: str) -> str:
    rec = game["configurations"].get(name)
    if rec is None:
        return "—"
    if "error" in rec:
        return "failed"
    if name == "scipy-dare":
        return fmt_time(rec["median_s"])
    r = ratio(game, name)
    its = ""
    if name in ITERATIVE:
        its = (
            f" ({rec['iterations']}"
            + (f"/{rec['follower_iterations']}" if rec["follower_iterations"] else "")
            + ")"
        )
    flag = "" if rec.get("rel_error", 0.0) <= ACCURACY else " ⚠"
    return f"{r:.2f}{its}{flag}"


def table(games: list[dict], names: list[str]) -> list[str]:
    lines = [
        "| game | n | " + " | ".join(SHORT[n] for n in names) + " | max ‖X − X*‖/‖X*‖ |",
        "|---|--:|" + "--:|" * len(names) + "--:|",
    ]
    for g in games:
        errs = [r["rel_error"] for r in g["configurations"].values() if "rel_error" in r]
        lines.append(
            f"| {label(g)} | {g['n']} | " + " | ".join(cell(g, n) for n in names) + f" | {max(errs):.0e} |"
        )
    return lines


def grouped_tables(games: list[dict], names: list[str]) -> list[str]:
    out = []
    for lo, hi, title in GROUPS:
        members = [g for g in games if lo <= g["n"] <= hi]
        if members:
            out += ["", f"**{title}** ({len(members)} games)", "", *table(members, names)]
    return out


def header(rep: dict) -> list[str]:
    machine, games = rep["machine"], rep["games"]
    loads = [g[k] for g in games for k in ("loadavg_before", "loadavg_after") if k in g]
    threads = {g.get("OPENBLAS_NUM_THREADS") for g in games}
    cores = os.cpu_count()
    commit = rep["commit"].get("id", "")[:10]
    return [
        f"Machine: {cpu_name(machine)}, {cores} cores, {machine.get('system', platform.system())} "
        f"{machine.get('release', '')}, Python {machine.get('python_version', platform.python_version())}; "
        f"`OPENBLAS_NUM_THREADS={','.join(sorted(str(t) for t in threads))}`; run of "
        f"{rep['datetime'] or 'unknown date'}" + (f", commit {commit}" if commit else "") + ".",
        (
            f"1-minute load average during the run: {min(loads):.2f} to {max(loads):.2f} on {cores} cores"
            + (
                " (other jobs were running: absolute times are inflated; the ratios are of configurations "
                "timed in turn, round by round, and stay comparable)"
                if loads and max(loads) > 1.5
                else ""
            )
            + "."
        )
        if loads
        else "",
        "Each cell: the configuration's median time over scipy's median time on the same game (the "
        "configurations of a game run in turn, round by round), then (leader iterations/follower "
        "policy iterations); scipy's own cell is its median time. ⚠ marks a result farther than 1e-8 "
        "from `X*`, lqgame's refined and residual-checked GARE solution. The last column is the "
        "largest relative error of any configuration on that game.",
    ]


def _met(ok: bool) -> str:
    return "**met**" if ok else "**not met**"


def hinf_targets(games: list[dict]) -> list[str]:
    hinf = [g for g in games if g["family"] == "hinf"]
    big = [g for g in hinf if g["n"] >= 50]
    out = []
    for name, target, what in (
        ("qn-qn", PI_TARGET, "policy iteration (QN leader, QN follower, `check=False`)"),
        ("default", DEFAULT_TARGET, "the default `solve(game)`"),
    ):
        rs = [(g, ratio(g, name)) for g in big if ratio(g, name) is not None]
        if not rs:
            continue
        vals = np.array([r for _, r in rs])
        worst = max(rs, key=lambda x: x[1])
        n_ok = int(np.sum(vals <= target))
        out.append(
            f"- Benchmark games with n ≥ 50, {what} ≤ {target:g}× scipy: median ratio over the {len(rs)} "
            f"games **{np.median(vals):.2f}**, {n_ok} of {len(rs)} games within the target (worst "
            f"{label(worst[0])}, {worst[1]:.2f}): {_met(n_ok == len(rs))} for every game, "
            f"{_met(np.median(vals) <= target)} for the median."
        )
    errs = [
        (g, n, r["rel_error"])
        for g in big
        for n, r in g["configurations"].items()
        if n not in DIRECT and "rel_error" in r
    ]
    if errs:
        g, n, e = max(errs, key=lambda x: x[2])
        out.append(
            f"- Accuracy on those games, every lqgame configuration within 1e-8 of `X*`: largest relative "
            f"error {e:.1e} ({SHORT[n]} on {label(g)}): {_met(e <= ACCURACY)}."
        )
    small = [g for g in hinf if g["n"] <= 20]
    adds = [
        (g, g["configurations"]["default"]["min_s"] - g["configurations"]["scipy-dare"]["min_s"])
        for g in small
        if "min_s" in g["configurations"].get("default", {})
    ]
    if adds:
        vals, worst, n_ok = _spread(adds, SMALL_MS)
        out.append(
            f"- Benchmark games with n ≤ 20, the default `solve` adds at most 2 ms to scipy's time (minima "
            f"of {small[0]['rounds']} runs): it adds {fmt_time(float(np.median(vals)))} in the median, at "
            f"most {fmt_time(worst[1])} ({label(worst[0])}); {n_ok} of {len(adds)} games within: "
            f"{_met(n_ok == len(adds))}."
        )
    autos = [
        (g, g["configurations"]["auto-K"]["median_s"] / g["configurations"]["default"]["median_s"])
        for g in hinf
        if "median_s" in g["configurations"].get("auto-K", {})
        and "median_s" in g["configurations"].get("default", {})
        and g["configurations"]["auto-K"].get("path") != "zero"
    ]
    if autos:
        vals, worst, n_ok = _spread(autos, AUTO_TARGET)
        out.append(
            f'- `init="auto"` for the K-leader on the benchmark games whose zero start fails, at most 3× the '
            f"default solve (L leads from zero): median ratio **{np.median(vals):.2f}** over {len(autos)} "
            f"games, {n_ok} within (worst {label(worst[0])}, {worst[1]:.2f}): {_met(n_ok == len(autos))}."
        )
    return out


def _spread(pairs: list[tuple[dict, float]], limit: float) -> tuple[np.ndarray, tuple, int]:
    """The values of ``(game, value)`` pairs, the pair with the largest, and how many are within ``limit``."""
    vals = np.array([v for _, v in pairs])
    return vals, max(pairs, key=lambda x: x[1]), int(np.sum(vals <= limit))


def random_targets(games: list[dict]) -> list[str]:
    out = []
    for g in games:
        if g["family"] != "random" or g["n"] != 200:
            continue
        for name in ("qn-qn", "qn-qn-adaptive"):
            r = ratio(g, name)
            if r is not None:
                out.append(
                    f"- Random game n = 200 (issue 6), {SHORT[name]} ≤ 1× scipy: **{r:.2f}**: {_met(r <= 1)}."
                )
    return out


def auto_table(games: list[dict]) -> list[str]:
    rows = [g for g in games if g["family"] == "hinf"]
    if not rows:
        return []
    out = [
        "",
        '`init="auto"` for the K-leader on the benchmark games: the path its start took (`zero` when the '
        "zero start is admissible), the stages, the start's distance ‖K₀ − K*‖/‖K*‖ to the equilibrium, "
        'and the whole `solve(game, leader="K", init="auto")` over the default solve (L leads); not timed '
        "above n = 400:",
        "",
        "| game | n | path | stages | distance | auto-K / default |",
        "|---|--:|---|--:|--:|--:|",
    ]
    for g in rows:
        c = g["configurations"]
        a = c.get("auto-K")
        if a is None:
            out.append(f"| {label(g)} | {g['n']} | not run | — | — | — |")
            continue
        if "error" in a:
            out.append(f"| {label(g)} | {g['n']} | failed: {a['error'][:80]} | — | — | — |")
            continue
        r = f"{a['median_s'] / c['default']['median_s']:.2f}" if "median_s" in c.get("default", {}) else "—"
        path = a.get("path", "?")
        dist = f"{a['distance']:.1e}" if "distance" in a and path != "zero" else "—"
        out.append(f"| {label(g)} | {g['n']} | {path} | {a.get('stages', '—')} | {dist} | {r} |")
    return out


def kernel_table(kernels: dict) -> list[str]:
    kmethods = [m for m in KERNELS if any(k[0] == m for k in kernels)]
    if not kmethods:
        return []
    out = [
        "",
        "The kernels on the GARE closed loop `A − B1K* − B2L*` of the random games (minimum time per call):",
        "",
        "| n | " + " | ".join(KERNELS[m] for m in kmethods) + " |",
        "|---|" + "---|" * len(kmethods),
    ]
    for n in sorted({n for (_, n) in kernels}):
        out.append(
            f"| {n} | "
            + " | ".join(fmt_time(kernels[(m, n)]["min_s"]) if (m, n) in kernels else "—" for m in kmethods)
            + " |"
        )
    return out


def split_lines(splits: dict) -> list[str]:
    out = []
    for m, sp in splits.items():
        its = max(sp["iterations"], 1)
        inside = sp["lyapunov_s"] + sp["riccati_s"]
        out.append(
            f"- Overhead at n = 200 on the random game, {m} (issue 6; instrumented, fastest of "
            f"{sp['rounds'] - 1} rounds): per leader iteration {fmt_time(sp['total_s'] / its)}, of which "
            f"Lyapunov/Riccati solves {fmt_time(inside / its)}; outside/inside = "
            f"**{sp['outside_over_inside']:.2f}** (target ≤ 0.5: {_met(sp['outside_over_inside'] <= 0.5)})."
        )
    return out


THREAD_TARGET = 1.2


def auto_lines(study: dict) -> list[str]:
    """The targets of ``init="auto"`` on the suite's draws and the strategies' set."""
    out = []
    for key, what in (
        ("survey", "the suite's draws (`rescue_survey`, seeds 0 and 1)"),
        ("strategies", "the strategies' seeded set"),
    ):
        pairs = study.get(key)
        if not pairs:
            continue
        res = [p for p in pairs if p["rescued"]]
        nash = [p for p in pairs if p["point"] == "nash"]
        ratios = np.array([p["t_auto_solve"] / p["t_reference"] for p in res]) if res else np.array([np.nan])
        paths = {}
        for p in res:
            paths[p["path"]] = paths.get(p["path"], 0) + 1
        n_ok = int(np.sum(ratios <= AUTO_TARGET))
        rescued_nash = sum(p["point"] == "nash" for p in res)
        same = sum(p.get("same_point", False) for p in res)
        dist = [p["distance"] for p in res] or [np.nan]
        out.append(
            f'- `init="auto"` on {what}: the zero start fails for {len(pairs)} (game, leader) pairs; '
            f"**{len(res)} rescued** ({rescued_nash} of the {len(nash)} on Nash games; {same} runs from the "
            "start end at the GARE solution; paths "
            + ", ".join(f"{k} {v}" for k, v in sorted(paths.items()))
            + f"; the start's distance to the equilibrium: median {np.median(dist):.2g}, "
            f'smallest {min(dist):.2g}). Cost, `solve(init="auto")` over the '
            f"reference solve: median **{np.nanmedian(ratios):.2f}**, 90th percentile "
            f"{np.nanpercentile(ratios, 90):.1f}; {n_ok} of {len(res)} within 3×: {_met(n_ok == len(res))}."
        )
    return out


def threads_lines(study: dict) -> tuple[list[str], list[str]]:
    """The BLAS threads' target line and table, from the study's medians."""
    res = study.get("results", {})
    if not res:
        return [], []
    worst = max(res.items(), key=lambda kv: kv[1]["default"] / min(kv[1].values()))
    w = worst[1]["default"] / min(worst[1].values())
    n_ok = sum(v["default"] / min(v.values()) <= THREAD_TARGET for v in res.values())
    target = [
        f"- BLAS threads: the default environment (no thread variable set; lqgame's policy: "
        f"{study.get('policy', '?')}) at most 1.2× the best of 1 and 2 threads: within in {n_ok} of "
        f"{len(res)} cases, worst {w:.2f} ({worst[0]}): {_met(n_ok == len(res))}."
    ]
    table = [
        "",
        f"BLAS threads (`random_game(0, n, 3, 2)`; each setting in a fresh process, the settings in turn, "
        f"{study.get('passes', '?')} passes; `threads=k`: `OPENBLAS_NUM_THREADS=k` with lqgame's policy off; "
        "`default`: no thread variable, lqgame's policy on; `competing`: beside one more process that keeps "
        f"a core busy; {study.get('cores')} cores, load {study.get('loadavg', 0):.2f} at the start). "
        "Median times, each over the best setting's in brackets:",
        "",
        "| scenario | n | call | 1 thread | 2 threads | default |",
        "|---|--:|---|--:|--:|--:|",
    ]
    for key, v in res.items():
        scenario, n, call = key.split("/")
        best = min(v.values())
        cells = " | ".join(
            f"{fmt_time(v[s])} ({v[s] / best:.2f})" for s in ("threads=1", "threads=2", "default")
        )
        table.append(f"| {scenario} | {n} | `{call}` | {cells} |")
    return target, table


def document(rep: dict) -> str:
    games = rep["games"]
    names = [n for n in CONFIGURATIONS if any(n in g["configurations"] for g in games)]
    hinf = sorted(
        (g for g in games if g["family"] == "hinf"), key=lambda g: (g["n"], g["system"], g["factor"])
    )
    rand = sorted((g for g in games if g["family"] == "random"), key=lambda g: g["n"])
    lines = [*header(rep), "", "### Targets, from this run", ""]
    thread_target, thread_table = threads_lines(rep["extras"].get("threads", {}))
    lines += hinf_targets(games) + auto_lines(rep["extras"].get("auto", {})) + thread_target
    lines += random_targets(games) + split_lines(rep["splits"])
    if hinf:
        lines += ["", "### The benchmark games (COMPleib's H-infinity games at 1.1 and 2 γ*)"]
        lines += grouped_tables(hinf, names)
        lines += auto_table(hinf)
    if rand:
        lines += ["", "### The random games `random_game(0, n, 3, 2)`", ""]
        lines += table(rand, [n for n in names if n != "auto-K"])
    lines += kernel_table(rep["kernels"]) + thread_table + hinf_table(rep["hinf"])
    return "\n".join(lines) + "\n"


HINF_SOLVERS = {"lqgame": "lqgame `solve_gare`", "scipy": "scipy DARE", "slicot": "SLICOT DARE"}


def hinf_table(hinf: dict) -> list[str]:
    """The H-infinity rows (issue 12): the gamma* search and the synthesis at 1.1 gamma_hi by GARE solver."""
    names = sorted({name for (_, name) in hinf})
    if not names:
        return []
    lines = [
        "",
        "H∞ state feedback (`lqgame.hinf`, COMPleib systems at 0.1 s): the γ* search (`optimal_level`, "
        "rtol 1e-6; level tests in brackets) and the exact synthesis at 1.1 γ_hi (with the closed-loop "
        "norm), the level test's GARE solved by each solver (— : that solver could not solve the level "
        "tests' GAREs; the benchmark is then xfail with the solver's message):",
        "",
        "| system | n | "
        + " | ".join(f"search, {v}" for v in HINF_SOLVERS.values())
        + " | "
        + " | ".join(f"synthesis, {v}" for v in HINF_SOLVERS.values())
        + " |",
        "|---|--:|" + "--:|" * (2 * len(HINF_SOLVERS)),
    ]
    for name in names:
        cells, n = [], "—"
        for kind in ("search", "synthesis"):
            for solver in HINF_SOLVERS:
                r = hinf.get((f"hinf-{kind}-{solver}", name))
                if r is None:
                    cells.append("—")
                    continue
                n = r["n"]
                cells.append(fmt_time(r["min_s"]) + (f" ({r['tests']})" if kind == "search" else ""))
        lines.append(f"| `{name}` | {n} | " + " | ".join(cells) + " |")
    return lines


def plot(rep: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = ("scipy-dare", "slycot-dare", "default", "qn-qn", "qn-qn-adaptive")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    for ax, family, title in (
        (axes[0], "hinf", "benchmark games (H-infinity, 1.1 and 2 γ*)"),
        (axes[1], "random", "random games random_game(0, n, 3, 2)"),
    ):
        games = sorted((g for g in rep["games"] if g["family"] == family), key=lambda g: g["n"])
        for name in shown:
            pts = [
                (g["n"], g["configurations"][name]["median_s"])
                for g in games
                if "median_s" in g["configurations"].get(name, {})
            ]
            if not pts:
                continue
            style = "s--" if name in DIRECT else "o-"
            if family == "hinf":
                style = "s" if name in DIRECT else "o"
            ax.loglog(
                [p[0] for p in pts],
                [p[1] for p in pts],
                style,
                ms=4,
                alpha=0.8,
                label=SHORT[name].replace("`", ""),
            )
        ax.set_xlabel("state dimension n")
        ax.set_title(title, fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("median wall time [s], one BLAS thread")
    axes[1].legend(fontsize=8, loc="upper left")
    fig.suptitle(f"lqgame against scipy and SLICOT ({cpu_name(rep['machine'])})", fontsize=9)
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp")  # written whole, then renamed: a Ctrl-C keeps the old PNG
    fig.savefig(tmp, dpi=120, format="png")
    os.replace(tmp, path)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("json", type=Path, help="pytest-benchmark JSON of one run")
    ap.add_argument("--out", type=Path, default=HERE, help="directory for perf-scaling.png")
    ap.add_argument(
        "--table", type=Path, default=TABLE, help="the include file (default: docs/includes/perf-table.md)"
    )
    args = ap.parse_args(argv)
    if not args.json.is_file():
        print(f"report: {args.json}: no such file (run make bench)", file=sys.stderr)
        return 2
    rep = load(args.json)
    if not rep["games"]:
        print(f"report: {args.json} holds no game benchmarks", file=sys.stderr)
        return 2
    text = document(rep)
    args.out.mkdir(parents=True, exist_ok=True)
    args.table.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.table.with_name(f".{args.table.name}.tmp")  # the same: never half a table
    tmp.write_text(TABLE_HEADER + text, encoding="utf-8")
    os.replace(tmp, args.table)
    plot(rep, args.out / "perf-scaling.png")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
