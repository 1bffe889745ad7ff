"""What ``lqgame solve`` and ``lqgame check`` print: the JSON objects and the summaries."""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from ..assumption import AssumptionReport
from ..game import GAME_CONVENTION, LQGame
from ..results import Iterate, Result

__all__ = [
    "number", "matrix", "eigenvalues", "iterate_json", "game_json", "report_json", "result_json",
    "format_matrix", "summary_solve", "summary_check",
]  # fmt: skip


def number(x: Any) -> Any:
    """A JSON-safe number: Python float/int; non-finite floats become None (JSON has no inf/NaN)."""
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def matrix(M: np.ndarray) -> list:
    # tolist() gives Python floats, which json writes in their shortest round-trip form
    return np.asarray(M, dtype=float).tolist()


def eigenvalues(v: np.ndarray) -> list:
    return [[float(z.real), float(z.imag)] for z in np.asarray(v, dtype=complex)]


def iterate_json(it: Iterate) -> dict:
    return {
        "index": it.index,
        "value": number(it.value),
        "spectral_radius": number(it.spectral_radius),
        "X": matrix(it.X),
        "K": matrix(it.K),
        "L": matrix(it.L),
        "O_min": number(it.O_min),
        "O_max": number(it.O_max),
        "natural_gradient_norm": number(it.natural_gradient_norm),
        "residual": number(it.residual),
        "step": number(it.step),
        "follower_iterations": it.follower_iterations,
    }


def _cross_terms(game: LQGame) -> str:
    """Which cross terms the game has: ``"S1"``, ``"S2"``, ``"S1, S2"`` or ``""``."""
    return ", ".join(name for name in ("S1", "S2") if getattr(game, name).any())


def _closed_loop_name(game: LQGame) -> str:
    """The matrix whose spectral radius decides stability (and that every reported radius is of)."""
    return "A - B1 K - B2 L" if game.discount == 1.0 else "sqrt(discount) (A - B1 K - B2 L)"


def game_json(game: LQGame) -> dict:
    """The game's sizes, discount and cross terms, and what stability and Assumption 1 are judged on."""
    return {
        "n": game.n,
        "m1": game.m1,
        "m2": game.m2,
        "discount": game.discount,
        "cross_terms": bool(_cross_terms(game)),
        # with a discount or cross terms every verdict is the folded game's (LQGame.folded)
        "folded": not game.is_standard,
        "closed_loop": _closed_loop_name(game),
    }


def report_json(rep: AssumptionReport) -> dict:
    out = {
        "holds": rep.holds,
        "stabilizable": rep.stabilizable,
        "has_stabilizing_solution": rep.has_stabilizing_solution,
        "a1": rep.a1,
        "a2": rep.a2,
        "a1_margin": number(rep.a1_margin),
        "a2_margin": number(rep.a2_margin),
        "a1_verdict": rep.a1_verdict,
        "a2_verdict": rep.a2_verdict,
        "a1_rounding": number(rep.a1_rounding),
        "a2_rounding": number(rep.a2_rounding),
        "E1_min": number(rep.E1_min),
        "E2_min": number(rep.E2_min),
        "O_min": number(rep.O_min),
        "OK_min": number(rep.OK_min),
        "point": rep.point,
        "leaders": list(rep.leaders),
        "reason": rep.reason,
        "convention": GAME_CONVENTION,
        "gare": None,
    }
    if rep.gare is not None:
        s = rep.gare
        out["gare"] = {
            "X": matrix(s.X),
            "K": matrix(s.K),
            "L": matrix(s.L),
            "value": s.value,
            "spectral_radius": s.spectral_radius,
            "residual": s.residual,
            "closed_loop_eigenvalues": eigenvalues(s.closed_loop_eigenvalues),
        }
    return out


def result_json(result: Result, args: argparse.Namespace) -> dict:
    out = {
        "K": matrix(result.K),
        "L": matrix(result.L),
        "X": matrix(result.X),
        "value": result.value,
        "iterations": result.iterations,
        "converged": result.converged,
        "reason": result.reason,
        "leader": result.leader,
        "update": result.update,
        "follower": result.follower,
        "step_rule": result.step_rule,
        "init": result.init,
        "convention": result.convention,
        "spectral_radius": result.spectral_radius,
        "closed_loop_eigenvalues": eigenvalues(result.closed_loop_eigenvalues),
        "distance_to_gare": result.distance_to_gare,
        "report": None if result.report is None else report_json(result.report),
        "history": [iterate_json(it) for it in result.history],
    }
    return out


def format_matrix(M: np.ndarray, indent: str) -> str:
    text = np.array2string(np.asarray(M), precision=6, suppress_small=False, max_line_width=100)
    return text.replace("\n", "\n" + indent)


def summary_solve(result: Result, args: argparse.Namespace, game: LQGame | None = None) -> str:
    lines = [
        f"{'converged' if result.converged else 'NOT converged'} after {result.iterations} iterations",
        f"  reason: {result.reason}",
        f"  run: {result.leader}-leader, {result.update} update ({result.step_rule}), {result.follower} "
        f"follower, init {result.init}",
        f"  convention: {result.convention}",
        *(
            []
            if game is None or game.is_standard
            else [f"  game: {_game_terms(game)[2:]}; {_judged_on(game)}"]
        ),
        f"  value f(K, L) = Tr(X Sigma) = {result.value:.10g}, spectral radius {result.spectral_radius:.6g}",
    ]
    dist = result.distance_to_gare
    if dist is not None:
        lines.append(
            f"  distance to the GARE solution: ||X - X*||/||X*|| = {dist['X']:.3g}, "
            f"||K - K*||/||K*|| = {dist['K']:.3g}, ||L - L*||/||L*|| = {dist['L']:.3g}"
        )
    else:
        lines.append("  distance to the GARE solution: not computed (--no-check)")
    for name, M in (("K", result.K), ("L", result.L), ("X", result.X)):
        lines.append(f"  {name} = {format_matrix(M, ' ' * 6)}")
    return "\n".join(lines)


def _game_terms(game: LQGame) -> str:
    """``", discount 0.95, cross terms S1"``: what sets the game apart from the paper's form."""
    terms = f", discount {game.discount:.10g}" if game.discount != 1.0 else ""
    return terms + (f", cross terms {_cross_terms(game)}" if _cross_terms(game) else "")


def _judged_on(game: LQGame) -> str:
    """The summary's sentence on the problem every verdict is about (a game not of the paper's form)."""
    what = "the discounted problem, the folded game" if game.discount != 1.0 else "the folded game"
    return (
        f"judged on {what}: stabilizing means rho({_closed_loop_name(game)}) < 1 and (a1), (a2) "
        "are the folded game's; K, L act on the file's own inputs"
    )


def summary_check(rep: AssumptionReport, game: LQGame) -> str:
    head = {"holds": "Assumption 1 holds", "fails": "Assumption 1 FAILS"}.get(
        rep.verdict, "Assumption 1 is NOT RESOLVED at this scale"
    )
    lines = [
        f"{head}: {rep.reason}",
        f"  game: n={game.n}, m1={game.m1}, m2={game.m2}{_game_terms(game)}",
        *([] if game.is_standard else [f"  {_judged_on(game)}"]),
        f"  (A, [B1 B2]) stabilizable: {'yes' if rep.stabilizable else 'no'}; "
        f"stabilizing GARE solution: {'yes' if rep.has_stabilizing_solution else 'no'}",
    ]

    def g(x):
        return "n/a" if x is None else f"{x:.6g}"

    if rep.has_stabilizing_solution:
        lines += [
            f"  (a1) R1 + B1'X*B1 > 0 and O* > 0: {rep.a1_verdict} "
            f"(lambda_min: {g(rep.E1_min)} and {g(rep.O_min)}; relative margin {g(rep.a1_margin)}, "
            f"its rounding {g(rep.a1_rounding)})",
            f"  (a2) R2 - B2'X*B2 > 0 and O^K* > 0: {rep.a2_verdict} "
            f"(lambda_min: {g(rep.E2_min)} and {g(rep.OK_min)}; relative margin {g(rep.a2_margin)}, "
            f"its rounding {g(rep.a2_rounding)})",
            f"  GARE point: {rep.point}; leaders the theory admits: {', '.join(rep.leaders) or 'none'}",
        ]
        s = rep.gare
        lines.append(
            f"GARE solution: value Tr(X* Sigma) = {s.value:.10g}, spectral radius "
            f"{s.spectral_radius:.6g}, relative residual {s.residual:.3g}"
        )
        lines.append(f"  convention: {s.convention}")
        for name, M in (("K*", s.K), ("L*", s.L), ("X*", s.X)):
            lines.append(f"  {name} = {format_matrix(M, ' ' * 7)}")
    return "\n".join(lines)
