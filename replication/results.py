"""Results files: canonical JSON, tolerances, comparison, and ``SUMMARY.md``.

A claim's ``compute`` returns a dict of numbers (and strings/bools, lists,
nested dicts). :func:`to_json` converts NumPy scalars and arrays, refuses
NaN and infinities (a result must say ``None`` and why, never a silent NaN), and
writes with a fixed layout, so the same numbers give the same bytes.

``check-results`` compares freshly computed results with the committed ones
key by key (:func:`compare`), each under the :class:`Tol` its claim needs: a value
within ``atol + rtol |committed|`` (an absolute rounding floor plus a relative error),
a quantity at the rounding floor within its ``bound`` (its value is not compared), an
integer within ``int_slack``, prose by its words, a classification exactly unless one
side is ``undecided``, lists element by element. The tolerance of a key is the first
entry of :data:`BUILTIN_TOLERANCES` (the library's stopping reasons and the summary
notes, prose compared by their words) and then of the claim module's ``TOLERANCES``
whose glob pattern matches the key's dotted path (list indices left out, e.g.
``runs.ng.value``), else :data:`DEFAULT_TOL`: a headline number, to ``1e-9``.
"""

from __future__ import annotations

import fnmatch
import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .atomic import write_text

__all__ = [
    "Tol",
    "DEFAULT_TOL",
    "BUILTIN_TOLERANCES",
    "to_jsonable",
    "to_json",
    "write",
    "read",
    "compare",
    "tolerance",
    "words",
    "SUMMARY_COLUMNS",
    "summary_markdown",
]


@dataclass(frozen=True)
class Tol:
    """How closely a recomputed value must match the committed one (what its claim needs).

    Attributes
    ----------
    rtol, atol : float
        Floats pass when ``|fresh - committed| <= atol + rtol |committed|``: ``atol`` is the
        quantity's absolute rounding floor, ``rtol`` its relative error above the floor.
    atol_key : str or None
        The sibling key holding each element's absolute rounding bound, where the claim records
        it beside the value from its error model (a bound that varies along a sweep); it is
        added to ``atol`` (the larger of its committed and recomputed values).
    bound : float or None
        A quantity at the rounding floor (a residual, a rounding-level eigenvalue, the error
        of an exact estimator): its value is decided by rounding, so it is not compared;
        both the fresh and the committed value (each element of a list) must satisfy
        ``|x| <= bound``, the bound the claim states.
    int_slack, int_rtol : int, float
        Integers (e.g. iteration counts) pass when they differ by at most
        ``int_slack + int_rtol |committed|`` (``int_rtol``: counts of simulated transitions, where one
        decision taken at an estimate's rounding floor adds or removes a batch).
    length_slack : int
        Lists (e.g. per-iteration series) may differ in length by this much;
        their common prefix is compared.
    words : bool
        Prose that renders numbers (a stopping reason, a note): its words are compared
        exactly, its numbers not (:func:`words`); a number that matters is a key of its own.
    undecided : str or None
        A classification whose decision the error model may leave open on one machine:
        this value (e.g. ``"unresolved"``) matches any other; two decided values must be equal.
    skip : bool
        Not compared at all (say why in the module).
    """

    rtol: float = 1e-9
    atol: float = 0.0
    atol_key: str | None = None
    bound: float | None = None
    int_slack: int = 0
    int_rtol: float = 0.0
    length_slack: int = 0
    words: bool = False
    undecided: str | None = None
    skip: bool = False


#: used for every key no pattern matches: a headline number (an equilibrium cost, a rate)
#: or a setting, computed to a forward error far below ``1e-9`` relative; integers and
#: strings exactly
DEFAULT_TOL = Tol()
#: applied before a module's own patterns: the library's stopping reasons ("converged: relative
#: residual 3.5e-14 <= tol 1e-12 after 5 iterations") and the SUMMARY notes are prose rendering
#: numbers, a residual at the rounding floor among them; their words say what happened (and, for
#: a reason, that the criterion was met), their numbers are compared under their own keys
BUILTIN_TOLERANCES = {"summary.note": Tol(words=True), "*.reason": Tol(words=True)}

_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def words(text: str) -> str:
    """``text`` with every number replaced by ``#``: what :attr:`Tol.words` compares."""
    return _NUMBER.sub("#", text)


def to_jsonable(obj: Any, where: str = "results") -> Any:
    """Plain JSON types from NumPy-laden results; raises ``ValueError`` on NaN/inf or unknown types."""
    if isinstance(obj, Mapping):
        out = {}
        for k, v in obj.items():
            if not isinstance(k, str):
                raise ValueError(f"{where}: keys must be strings; found {k!r}")
            out[k] = to_jsonable(v, f"{where}.{k}")
        return out
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v, f"{where}[{i}]") for i, v in enumerate(obj)]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist(), where)
    if obj is None or isinstance(obj, (bool, np.bool_)):
        return None if obj is None else bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        if not math.isfinite(x):
            raise ValueError(
                f"{where}: non-finite number {x!r}; a result must be finite or None (with a reason)"
            )
        return x
    if isinstance(obj, str):
        return obj
    raise ValueError(f"{where}: expected numbers, strings, bools, lists or dicts; found {type(obj).__name__}")


def to_json(results: Mapping) -> str:
    """The canonical text of a results dict (keys in the order given; floats as shortest repr)."""
    return json.dumps(to_jsonable(results), indent=1, allow_nan=False, ensure_ascii=False) + "\n"


def write(path: str | Path, results: Mapping) -> Path:
    """Write ``results`` to ``path`` as :func:`to_json` text, atomically (:mod:`replication.atomic`)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_text(path, to_json(results))


def read(path: str | Path) -> dict:
    """A results file as written (the dict a figure is drawn from)."""
    return json.loads(Path(path).read_text(encoding="utf-8"))


def tolerance(key: str, tolerances: Mapping[str, Tol]) -> Tol:
    """The :class:`Tol` of a dotted key path (list indices left out) under a module's ``tolerances``."""
    for pattern, tol in (*BUILTIN_TOLERANCES.items(), *tolerances.items()):
        if fnmatch.fnmatchcase(key, pattern):
            return tol
    return DEFAULT_TOL


def compare(
    committed: Any,
    fresh: Any,
    tolerances: Mapping[str, Tol] | None = None,
    key: str = "",
    where: str = "",
    floor: Any = 0.0,
) -> list[str]:
    """Differences between committed and fresh results beyond their tolerances (empty: they agree).

    ``tolerances`` maps glob patterns over dotted key paths to :class:`Tol` (a claim module's
    ``TOLERANCES``); ``key`` and ``where`` are the path so far, without and with list indices;
    ``floor`` the absolute bound (or list of them) from the sibling named by ``Tol.atol_key``.
    """
    tolerances = tolerances or {}
    tol = tolerance(key, tolerances)
    if tol.skip:
        return []
    if isinstance(committed, dict) and isinstance(fresh, dict):
        return _compare_dicts(committed, fresh, tolerances, key, where)
    label = where or "(top level)"
    if tol.bound is not None:
        return _outside_bound(committed, fresh, tol, label)
    if isinstance(committed, list) and isinstance(fresh, list):
        if abs(len(committed) - len(fresh)) > tol.length_slack:
            return [
                f"{label}: length {len(fresh)} recomputed vs {len(committed)} committed "
                f"(allowed difference {tol.length_slack})"
            ]
        out = []
        floors = floor if isinstance(floor, list) else [floor] * len(committed)
        for i, (c, f, e) in enumerate(zip(committed, fresh, floors)):
            out.extend(compare(c, f, tolerances, key, f"{where}[{i}]", e))
            if len(out) >= 5:
                out.append(f"{label}: ... (further differences not shown)")
                break
        return out
    return _compare_leaves(committed, fresh, tol, label, floor)


def _compare_dicts(committed: dict, fresh: dict, tolerances, key: str, where: str) -> list[str]:
    """:func:`compare` key by key; a key on one side only is a difference unless it is skipped."""
    out = []
    for k in committed.keys() | fresh.keys():
        sub, subw = (f"{key}.{k}" if key else k), (f"{where}.{k}" if where else k)
        if k in committed and k in fresh:
            bound = tolerance(sub, tolerances).atol_key
            floor = _larger(committed.get(bound, 0.0), fresh.get(bound, 0.0)) if bound else 0.0
            out.extend(compare(committed[k], fresh[k], tolerances, sub, subw, floor))
        elif not tolerance(sub, tolerances).skip:
            side = "missing from" if k not in fresh else "new in"
            out.append(f"{subw}: {side} the recomputed results{' (not committed)' if k in fresh else ''}")
    return sorted(out)


def _larger(a: Any, b: Any) -> Any:
    """The elementwise larger of two recorded bounds (numbers or lists of them; None counts as 0)."""
    if isinstance(a, list) and isinstance(b, list):
        return [_larger(x, y) for x, y in zip(a, b)]
    return max(a or 0.0, b or 0.0)


def _outside_bound(committed: Any, fresh: Any, tol: Tol, label: str) -> list[str]:
    """A rounding-floor quantity: every number on either side within ``tol.bound`` in magnitude."""
    if isinstance(committed, list) and isinstance(fresh, list):
        if abs(len(committed) - len(fresh)) > tol.length_slack:
            return [f"{label}: length {len(fresh)} recomputed vs {len(committed)} committed"]
    elif (committed is None) != (fresh is None):
        return [f"{label}: {fresh!r} recomputed vs {committed!r} committed"]
    out = []
    for side, value in (("recomputed", fresh), ("committed", committed)):
        values = value if isinstance(value, list) else [value]
        bad = [(i, v) for i, v in enumerate(values) if v is not None and not abs(v) <= tol.bound]
        if bad:
            at = f"[{bad[0][0]}]" if isinstance(value, list) else ""
            out.append(f"{label}{at}: {bad[0][1]!r} {side} exceeds the bound {tol.bound:g} ({len(bad)} such)")
    return out


def _compare_leaves(committed: Any, fresh: Any, tol: Tol, label: str, floor: float = 0.0) -> list[str]:
    """Two numbers, strings, bools or None under ``tol`` (``floor``: the absolute bound from ``atol_key``)."""
    if isinstance(committed, str) and isinstance(fresh, str):
        if tol.undecided is not None and tol.undecided in (committed, fresh):
            return []
        if tol.words:
            same = words(committed) == words(fresh)
            return [] if same else [f"{label}: {fresh!r} recomputed vs {committed!r} committed (in words)"]
    if any(isinstance(v, (bool, str)) or v is None for v in (committed, fresh)):
        return [] if committed == fresh else [f"{label}: {fresh!r} recomputed vs {committed!r} committed"]
    if isinstance(committed, int) and isinstance(fresh, int):
        slack = tol.int_slack + int(tol.int_rtol * abs(committed))
        if abs(committed - fresh) <= slack:
            return []
        return [f"{label}: {fresh} recomputed vs {committed} committed (allowed difference {slack})"]
    if isinstance(committed, (int, float)) and isinstance(fresh, (int, float)):
        atol = tol.atol + floor
        if abs(fresh - committed) <= atol + tol.rtol * abs(committed):
            return []
        return [
            f"{label}: {fresh!r} recomputed vs {committed!r} committed (rtol {tol.rtol:g}, atol {atol:g})"
        ]
    return [f"{label}: type {type(fresh).__name__} recomputed vs {type(committed).__name__} committed"]


#: the SUMMARY.md table: (results key of a summary row, column title)
SUMMARY_COLUMNS = (
    ("figure", "figure"),
    ("game", "game"),
    ("algorithm", "algorithm"),
    ("iterations", "iterations to ‖X_j − X*‖/‖X*‖ ≤ 1e-10"),
    ("cost", "equilibrium cost Tr(X*Σ)"),
    ("predicted_rate", "predicted rate"),
    ("observed_rate", "observed rate"),
    ("note", "note"),
)


def _cell(v) -> str:
    """A value as a cell of SUMMARY.md's table (``None`` as a dash, floats to six digits)."""
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v).replace("|", "\\|")


def summary_markdown(all_results: Mapping[str, Mapping]) -> str:
    """``SUMMARY.md``: one table row per ``summary`` row of every results file, by figure id."""
    lines = [
        "# Headline numbers",
        "",
        "Generated by `python -m replication` from `results/*.json` (do not edit by hand). "
        "Iterations count leader updates until the relative error of the value matrix, "
        '‖X_j − X*‖_F/‖X*‖_F, is at most 1e-10 (X* from the GARE); "—" means not applicable '
        "or never reached (the note says which). Rates are per leader iteration.",
        "",
        "| " + " | ".join(title for _, title in SUMMARY_COLUMNS) + " |",
        "|" + "|".join("---" for _ in SUMMARY_COLUMNS) + "|",
    ]
    for fid in sorted(all_results, key=_figure_order):
        for row in all_results[fid].get("summary", []):
            row = {"figure": fid, **row}
            lines.append("| " + " | ".join(_cell(row.get(k)) for k, _ in SUMMARY_COLUMNS) + " |")
    return "\n".join(lines) + "\n"


def _figure_order(fid: str):
    """The sort key of a figure id: by its first claim's number (``C2`` before ``C10``)."""
    head = fid.split("-")[0]
    try:
        return (int(head.lstrip("C")), fid)
    except ValueError:
        return (10**6, fid)
