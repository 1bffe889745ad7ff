"""Write the benchmark-systems table of ``docs/systems.md`` from the computed classification.

Everything between the markers ``<!-- systems-table:start -->`` and ``<!-- systems-table:end -->``
is generated: two tables (dimensions and the margin of each standing assumption, by
:func:`lqgame.hinf.standing.standing_assumptions` with ``information="output"`` on the systems
sampled at 0.1 s: the control side, which is state feedback's, and the filter side, which output
feedback adds), the reason for each failure, and the closest calls. The rest of the page is prose.
A margin at or below its test's tolerance is where the test fails; its computed value there is
rounding (0 on one machine, 1e-16 on another), so the table prints ``≤ tol`` for it, and the
reasons the tolerance instead of the value: the page holds only what the error model decides. Run from the
repository root (about a second)::

    python tools/systems_table.py           # rewrite the table
    python tools/systems_table.py --check   # exit 1 if the page's table is not the computed one

``tests/unit/test_systems.py`` runs the check too.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from importlib import resources
from pathlib import Path

START, END = "<!-- systems-table:start -->", "<!-- systems-table:end -->"
PAGE = Path(__file__).resolve().parents[1] / "docs" / "systems.md"
#: passing margins below these are listed as close calls
CLOSE_PBH, CLOSE_ZERO_DISTANCE = 1e-3, 0.05


def compute_reports() -> dict:
    """The output-feedback report of every system (its control side is the state-feedback report)."""
    from lqgame import systems
    from lqgame.hinf.standing import standing_assumptions

    return {name: standing_assumptions(systems.load(name), information="output") for name in systems.names()}


def _d11_norm(name: str) -> float:
    import numpy as np

    from lqgame import systems

    return float(np.linalg.norm(systems.load(name).D11, 2))


def _control_failures(r) -> list:
    from lqgame.hinf.standing import D21_RANK, DETECTABLE, NO_CIRCLE_ZERO_FILTER

    return [f for f in r.failures if f[0] not in (D21_RANK, DETECTABLE, NO_CIRCLE_ZERO_FILTER)]


def _num(x: float) -> str:
    if math.isnan(x):
        return "n/a"
    if math.isinf(x):
        return "—"
    return "0" if x == 0.0 else f"{x:.3g}"


def _margin(x: float, tol: float) -> str:
    """A margin a test compares with ``tol``: ``≤ tol`` where it fails (its value is rounding there)."""
    return "≤ tol" if x <= tol else _num(x)


#: the measured values a failing test quotes (at or below its tolerance: rounding), in the library's words
_AT_THE_FLOOR = (
    (re.compile(r" = \S+ <= "), " ≤ "),
    (re.compile(r"PBH measure \S+ <= "), "PBH measure ≤ "),
    (re.compile(r" \(\|\|z\| - 1\| = [^)]*\)"), " (on the unit circle)"),
)


def _stable_reason(reason: str) -> str:
    """A failure's reason with the rounding-level value it measured replaced by the bound it is below."""
    for pattern, replacement in _AT_THE_FLOOR:
        reason = pattern.sub(replacement, reason)
    return reason


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def _margins(r) -> list[str]:
    return [
        _margin(r.d12_rank_margin, r.d12_tol),
        _margin(r.stabilizability_margin, r.pbh_tol),
        _margin(r.unit_circle_zero_margin, r.pbh_tol),
        _margin(r.nearest_zero_distance, r.pbh_tol),
    ]


def _row(name: str, entry: dict, r) -> str:
    """The control side (state feedback): dimensions, rho(A), ||D11||, the three margins."""
    fails = ", ".join(f[0] for f in _control_failures(r)) or "all hold"
    d11 = _d11_norm(name)
    cells = [f"`{name}`", entry["compleib"], *(str(entry[k]) for k in ("n", "m_w", "m_u", "p"))]
    cells += [f"{r.spectral_radius:.6f}", "0" if d11 == 0.0 else _num(d11), *_margins(r), fails]
    return "| " + " | ".join(_cell(c) for c in cells) + " |"


def _filter_row(name: str, entry: dict, r) -> str:
    """The filter side (output feedback adds it): the same margins on the transposed plant."""
    own = r.failures[len(_control_failures(r)) :]
    cells = [f"`{name}`", str(entry["p_y"]), *_margins(r.filter), ", ".join(f[0] for f in own) or "all hold"]
    cells.append("yes" if r.holds else "no")
    return "| " + " | ".join(_cell(c) for c in cells) + " |"


def _close_calls(reports: dict) -> list[str]:
    lines = []
    for name, r in reports.items():
        if r.stabilizable and r.stabilizability_margin < CLOSE_PBH:
            lines.append(
                f"- `{name}`: stabilizable with PBH margin {_num(r.stabilizability_margin)} "
                f"(tolerance {_num(r.pbh_tol)}) at the mode {_cell(_fmt(r.weakest_mode))}"
            )
        if r.no_unit_circle_zero and math.isfinite(r.unit_circle_zero_margin):
            lines.append(
                f"- `{name}`: eigenvalue {_cell(_fmt(r.unit_circle_candidate))} of A_hat on the circle, "
                f"not a zero (PBH margin {_num(r.unit_circle_zero_margin)})"
            )
        if r.nearest_zero is not None and 0.0 < r.nearest_zero_distance < CLOSE_ZERO_DISTANCE:
            lines.append(
                f"- `{name}`: invariant zero {_cell(_fmt(r.nearest_zero))} at distance "
                f"{_num(r.nearest_zero_distance)} from the circle"
            )
    return lines


def _fmt(z) -> str:
    """An eigenvalue or zero to 6 digits; an imaginary part within sqrt(eps) |z| is rounding (a real
    eigenvalue pair near the axis is computed only to sqrt(eps)), so it is dropped."""
    if z is None:
        return "none"
    if abs(z.imag) <= 1.5e-8 * max(1.0, abs(z)):
        return f"{z.real:.6g}"
    return f"{z.real:.6g}{z.imag:+.6g}j"


def render(reports: dict) -> str:
    """The generated block (without the markers) for the reports of all systems."""
    manifest = json.loads((resources.files("lqgame.systems") / "data" / "manifest.json").read_text())
    head = [
        (
            "| system | COMPleib | n | m_w | m_u | p | ρ(A) | ‖D11‖₂ | σ_min/σ_max(D12) | PBH margin (A, Bu) "
            "| PBH margin, zeros on circle | nearest zero: \\|\\|z\\| − 1\\| "
            "| state-feedback assumptions that fail |"
        ),
        "|---|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|---|",
    ]
    filter_head = [
        (
            "| system | p_y | σ_min/σ_max(D21) | PBH margin (C2, A) | PBH margin, zeros of (A, Bw, C2, D21) "
            "on circle | nearest zero: \\|\\|z\\| − 1\\| | filter assumptions that fail | output feedback |"
        ),
        "|---|--:|--:|--:|--:|--:|---|---|",
    ]
    entries = manifest["systems"]
    rows = [_row(name, entries[name], r) for name, r in reports.items()]
    filter_rows = [_filter_row(name, entries[name], r) for name, r in reports.items()]
    reasons = [
        f"- `{name}` ({key}): {_cell(_stable_reason(why))}"
        for name, r in reports.items()
        for key, why in r.failures
    ]
    state = sum(not _control_failures(r) for r in reports.values())
    output = sum(r.holds for r in reports.values())
    summary = (
        f"{state} of {len(reports)} systems meet the three state-feedback standing assumptions; {output} "
        "meet the three of the filter as well (output feedback)."
    )
    parts = [
        summary,
        "",
        *head,
        *rows,
        "",
        "The filter side (output feedback):",
        "",
        *filter_head,
        *filter_rows,
    ]
    parts += ["", "Why each failure fails:", "", *reasons, ""]
    parts += ["Closest calls among the decisions that pass (control side):", "", *_close_calls(reports)]
    return "\n".join(parts)


def current_table(text: str) -> str:
    """The generated block of a page (between the markers, stripped)."""
    if START not in text or END not in text:
        raise SystemExit(f"the page lacks the markers {START} ... {END}")
    return text.split(START, 1)[1].split(END, 1)[0].strip("\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true", help="compare with docs/systems.md; write nothing")
    args = parser.parse_args(argv)
    text = PAGE.read_text(encoding="utf-8")
    block = render(compute_reports())
    if args.check:
        same = current_table(text) == block
        print(
            "docs/systems.md table is " + ("current" if same else "stale: run python tools/systems_table.py")
        )
        return 0 if same else 1
    before, rest = text.split(START, 1)
    after = rest.split(END, 1)[1]
    PAGE.write_text(f"{before}{START}\n{block}\n{END}{after}", encoding="utf-8")
    print(f"wrote the table of {PAGE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
