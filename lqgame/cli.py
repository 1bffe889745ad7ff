"""The ``lqgame`` command: solve a game file, or check it against Assumption 1.

Usage::

    lqgame solve GAME.json [--leader L|K] [--update U] [--follower F] [--step ETA] [--zeta Z]
                           [--tol TOL] [--max-iter N] [--init zero|auto] [--no-check] [--json]
                           [--record FILE.rrd]
    lqgame check GAME.json [--json]
    lqgame hinf SYSTEM.json [--gamma G | --rtol R] [--method M] [--tol TOL] [--max-iter N]
                            [--state-feedback] [--json]

``GAME.json`` is a game file (:func:`lqgame.load_game`); ``-`` reads it from
standard input. ``SYSTEM.json`` is a plant file for ``hinf`` (a JSON object with keys ``A, Bw,
Bu, C1, D12`` and optional ``D11``, ``C2``, ``D21``, ``D22``, ``dt``, ``name``; with ``C2`` and
``D21`` the design is an output feedback; documented on the H-infinity page). Exit codes:

===  ===========================================================================
0    success: ``solve`` converged; ``check``: Assumption 1 holds
1    ``solve`` stopped without converging (the result is still printed, with the reason)
2    invalid input: missing or unreadable file, malformed JSON, bad matrices, bad
     options or an invalid combination
3    the game or the start violates the paper's assumptions (for ``check``:
     Assumption 1 fails), or an iterate left the stabilizing set
4    internal error (a bug in lqgame: please report it with the game file)
130  interrupted (Ctrl-C)
141  the output pipe closed early (``| head``): the command stops quietly
===  ===========================================================================

On every failure, one line on standard error names the problem (never a
traceback); with ``--json``, standard output carries one JSON object with an
``"error": {"kind", "message"}`` member. With ``--json`` every number is
written with Python's shortest round-trip representation, so the arrays read
back bit for bit.

The module imports only the library core (numpy, scipy); options that need an
extra (such as a Rerun recording) import it when they are used, through
:func:`observers`.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from . import __version__
from .assumption import AssumptionReport, assumption_report
from .errors import InvalidGameError, InvalidOptionError, LQGameError
from .followers import FOLLOWERS
from .game import MAX_GAME_FILE_BYTES, LQGame, load_game, parse_game
from .leaders import LEADERS, UPDATES
from .linalg import relative_error
from .results import Iterate, Result
from .riccati import solve_gare
from .solve import solve

__all__ = [
    "main",
    "build_parser",
    "observers",
    "EXIT_OK",
    "EXIT_NOT_CONVERGED",
    "EXIT_INVALID_INPUT",
    "EXIT_ASSUMPTION",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_BROKEN_PIPE",
]

EXIT_OK = 0
EXIT_NOT_CONVERGED = 1
EXIT_INVALID_INPUT = 2
EXIT_ASSUMPTION = 3
EXIT_INTERNAL = 4
EXIT_INTERRUPTED = 130
#: conventional status of a process whose output pipe closed (128 + SIGPIPE)
EXIT_BROKEN_PIPE = 141

PROG = "lqgame"


# ------------------------------------------------------------------ parsing
class _UsageError(Exception):
    """An argparse error, turned into exit 2 with one line instead of usage + message."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse calls this for every usage error
        raise _UsageError(f"{self.prog}: {message}")


def _number(
    convert: Callable[[str], float], accept: Callable[[float], bool], kind: str, accepted: str
) -> Callable[[str], float]:
    """An argparse ``type``: ``convert(text)``, which must parse as ``kind`` and satisfy ``accept``."""

    def parse(text: str):
        try:
            val = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {kind}; found {text!r}") from None
        if not accept(val):
            raise argparse.ArgumentTypeError(f"expected {accepted}; found {text!r}")
        return val

    return parse


_positive_float = _number(
    float, lambda v: math.isfinite(v) and v > 0, "a positive number", "a positive finite number"
)
_nonnegative_float = _number(
    float, lambda v: math.isfinite(v) and v >= 0, "a non-negative number", "a non-negative finite number"
)
_positive_int = _number(int, lambda v: v >= 1, "a positive integer", "a positive integer")


def _rrd_path(text: str) -> str:
    if not text.endswith(".rrd") or text == ".rrd":
        raise argparse.ArgumentTypeError(f"expected a file name ending in .rrd; found {text!r}")
    return text


def _add_game_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "game",
        metavar="GAME.json",
        help="game file: a JSON object with keys A, B1, B2, Q, R1, R2 and optional Sigma, S1, S2, "
        "discount ('-' reads standard input)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")


def _add_solve_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--leader",
        choices=LEADERS,
        default="L",
        help="who leads: L (the maximizer; needs (a1)) or K (the minimizer; needs (a2)); default L",
    )
    p.add_argument(
        "--update", choices=UPDATES, default="quasi-newton", help="the leader's update; default quasi-newton"
    )
    p.add_argument(
        "--follower",
        choices=FOLLOWERS,
        default="exact",
        help="how the follower best-responds; default exact (Riccati solve)",
    )
    p.add_argument(
        "--step",
        type=_positive_float,
        metavar="ETA",
        help="fixed step eta (default: 1/(2 lambda_max(O_j)) for natural-gradient, 1/2 for "
        "quasi-newton, backtracking for the baselines)",
    )
    p.add_argument(
        "--zeta",
        type=_nonnegative_float,
        metavar="Z",
        help="zeta of Zhang et al.'s set {L : Q - L'R2L >= zeta I} (projected-gradient only)",
    )
    p.add_argument(
        "--tol",
        type=_positive_float,
        default=1e-10,
        help="relative tolerance on the leader's natural gradient; default 1e-10",
    )
    p.add_argument("--max-iter", type=_positive_int, metavar="N", help="most leader updates; default 10000")
    p.add_argument(
        "--init",
        choices=("zero", "auto"),
        default="zero",
        help="initial leader policy: zero, or auto (an admissible start from the other leader's run "
        "or by homotopy, see docs/starts.md); default zero",
    )
    p.add_argument(
        "--no-check",
        dest="check",
        action="store_false",
        help="skip the Assumption 1 report (no GARE solve; X_0 vs X* is then not checked)",
    )
    p.add_argument(
        "--record",
        type=_rrd_path,
        metavar="FILE.rrd",
        help="log every leader iterate to a Rerun recording, written offline (needs the extra "
        "lqgame[replicate]); open it with: rerun FILE.rrd",
    )


def build_parser() -> argparse.ArgumentParser:
    """The command's argument parser (its ``error`` raises instead of exiting)."""
    parser = _Parser(
        prog=PROG, description="Policy gradient for zero-sum LQ dynamic games (Bu, Ratliff, Mesbahi 2019)."
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    p_solve = sub.add_parser(
        "solve",
        help="run a leader-follower policy iteration to the saddle point",
        description="Run a leader-follower policy iteration on a game file.",
    )
    _add_game_argument(p_solve)
    _add_solve_options(p_solve)
    p_check = sub.add_parser(
        "check",
        help="Assumption 1 report and the GARE solution",
        description="Check Assumption 1 (ERRATA 5) and print the GARE solution.",
    )
    _add_game_argument(p_check)
    _add_hinf_parser(sub)
    return parser


def _add_hinf_parser(sub) -> None:
    """``lqgame hinf SYSTEM.json [--gamma G | --rtol R] [--method M] [--tol] [--max-iter] [--state-feedback]
    [--json]``."""
    p = sub.add_parser(
        "hinf",
        help="discrete-time H-infinity synthesis: gamma* and a controller (state or output feedback)",
        description="Bracket the optimal H-infinity level gamma* of a plant file and design a controller "
        "at a level above it (default 1.1 gamma_hi): a state feedback u = -K x, or, when the file has C2 "
        "and D21, an output feedback x_K+ = A_K x_K + B_K y, u = C_K x_K + D_K y.",
    )
    p.add_argument(
        "system",
        metavar="SYSTEM.json",
        help="plant file: a JSON object with keys A, Bw, Bu, C1, D12 and optional D11 (zero), C2 and D21 "
        "(the measurement y = C2 x + D21 w + D22 u), D22 (zero), dt, name ('-' reads standard input)",
    )
    level = p.add_mutually_exclusive_group()
    level.add_argument(
        "--gamma", type=_positive_float, metavar="G", help="the level to design for (> gamma*)"
    )
    level.add_argument(
        "--rtol",
        type=_number(float, lambda v: 0 < v < 1, "a number", "a number in (0, 1)"),
        metavar="R",
        help="relative width of the gamma* bracket; default 1e-6 (the design is then at 1.1 gamma_hi)",
    )
    p.add_argument(
        "--method",
        choices=("exact", "quasi-newton", "natural-gradient"),
        default="exact",
        help="exact (the certified GARE) or a K-leader by gamma-continuation; default exact",
    )
    p.add_argument("--tol", type=_positive_float, default=1e-10, help="the leader's tolerance per level")
    p.add_argument(
        "--max-iter", type=_positive_int, default=10_000, metavar="N", help="leader updates per level"
    )
    p.add_argument(
        "--state-feedback",
        action="store_true",
        help="design a state feedback even when the file has C2 and D21 (they are then ignored)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")


# ---------------------------------------------------------------- observers
def observers(args: argparse.Namespace, game: LQGame | None = None) -> list[Callable[[Iterate], None]]:
    """The callbacks a ``solve`` run feeds with every iterate, built from the options.

    Each is called with every :class:`lqgame.Iterate`; one with a ``close()``
    method is closed when the run ends, whatever the outcome. An option that
    observes a run (e.g. a recording) adds its observer here and imports its
    extra inside this function. ``--record FILE.rrd`` adds a
    :class:`lqgame.recording.RunRecording` (with the GARE solution of ``game``,
    when it has one, for the gap and error series).
    """
    out: list[Callable[[Iterate], None]] = []
    if getattr(args, "record", None):
        try:
            from .recording import RunRecording
        except ImportError as exc:
            raise InvalidOptionError(f"--record: {exc}") from None
        gare = None
        if game is not None:
            try:
                gare = solve_gare(game)
            except LQGameError:
                gare = None  # no stabilizing GARE solution: record without the gap series
        try:
            out.append(
                RunRecording(
                    args.record,
                    run=f"{args.leader}.{args.update}",
                    gare=gare,
                    title=f"lqgame solve {args.game}",
                )
            )
        except OSError as exc:
            raise InvalidOptionError(
                f"--record: cannot write {args.record!r} ({exc.strerror or exc})"
            ) from None
    return out


def _fan_out(callbacks: Sequence[Callable[[Iterate], None]]) -> Callable[[Iterate], None] | None:
    if not callbacks:
        return None

    def callback(it: Iterate) -> None:
        for cb in callbacks:
            cb(it)

    return callback


# ------------------------------------------------------------------- output
def _num(x: Any) -> Any:
    """A JSON-safe number: Python float/int; non-finite floats become None (JSON has no inf/NaN)."""
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _matrix(M: np.ndarray) -> list:
    # tolist() gives Python floats, which json writes in their shortest round-trip form
    return np.asarray(M, dtype=float).tolist()


def _eigs(v: np.ndarray) -> list:
    return [[float(z.real), float(z.imag)] for z in np.asarray(v, dtype=complex)]


def _iterate_json(it: Iterate) -> dict:
    return {
        "index": it.index,
        "value": _num(it.value),
        "spectral_radius": _num(it.spectral_radius),
        "X": _matrix(it.X),
        "K": _matrix(it.K),
        "L": _matrix(it.L),
        "O_min": _num(it.O_min),
        "O_max": _num(it.O_max),
        "natural_gradient_norm": _num(it.natural_gradient_norm),
        "residual": _num(it.residual),
        "step": _num(it.step),
        "follower_iterations": it.follower_iterations,
    }


def _cross_terms(game: LQGame) -> str:
    """Which cross terms the game has: ``"S1"``, ``"S2"``, ``"S1, S2"`` or ``""``."""
    return ", ".join(name for name in ("S1", "S2") if getattr(game, name).any())


def _closed_loop_name(game: LQGame) -> str:
    """The matrix whose spectral radius decides stability (and that every reported radius is of)."""
    return "A - B1 K - B2 L" if game.discount == 1.0 else "sqrt(discount) (A - B1 K - B2 L)"


def _game_json(game: LQGame) -> dict:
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


def _report_json(rep: AssumptionReport) -> dict:
    out = {
        "holds": rep.holds,
        "stabilizable": rep.stabilizable,
        "has_stabilizing_solution": rep.has_stabilizing_solution,
        "a1": rep.a1,
        "a2": rep.a2,
        "a1_margin": _num(rep.a1_margin),
        "a2_margin": _num(rep.a2_margin),
        "a1_verdict": rep.a1_verdict,
        "a2_verdict": rep.a2_verdict,
        "a1_rounding": _num(rep.a1_rounding),
        "a2_rounding": _num(rep.a2_rounding),
        "E1_min": _num(rep.E1_min),
        "E2_min": _num(rep.E2_min),
        "O_min": _num(rep.O_min),
        "OK_min": _num(rep.OK_min),
        "point": rep.point,
        "leaders": list(rep.leaders),
        "reason": rep.reason,
        "gare": None,
    }
    if rep.gare is not None:
        s = rep.gare
        out["gare"] = {
            "X": _matrix(s.X),
            "K": _matrix(s.K),
            "L": _matrix(s.L),
            "value": s.value,
            "spectral_radius": s.spectral_radius,
            "residual": s.residual,
            "closed_loop_eigenvalues": _eigs(s.closed_loop_eigenvalues),
        }
    return out


def _distances(result: Result) -> dict | None:
    rep = result.report
    if rep is None or rep.gare is None:
        return None
    s = rep.gare
    return {
        "X": relative_error(result.X, s.X),
        "K": relative_error(result.K, s.K),
        "L": relative_error(result.L, s.L),
    }


def _result_json(result: Result, args: argparse.Namespace) -> dict:
    last = result.history[-1]
    out = {
        "K": _matrix(result.K),
        "L": _matrix(result.L),
        "X": _matrix(result.X),
        "value": result.value,
        "iterations": result.iterations,
        "converged": result.converged,
        "reason": result.reason,
        "leader": result.leader,
        "update": result.update,
        "follower": result.follower,
        "step_rule": result.step_rule,
        "init": args.init,
        "spectral_radius": last.spectral_radius,
        "closed_loop_eigenvalues": _eigs(last.closed_loop_eigenvalues),
        "distance_to_gare": _distances(result),
        "report": None if result.report is None else _report_json(result.report),
        "history": [_iterate_json(it) for it in result.history],
    }
    return out


def _fmt_matrix(M: np.ndarray, indent: str) -> str:
    text = np.array2string(np.asarray(M), precision=6, suppress_small=False, max_line_width=100)
    return text.replace("\n", "\n" + indent)


def _summary_solve(result: Result, args: argparse.Namespace, game: LQGame | None = None) -> str:
    last = result.history[-1]
    lines = [
        f"{'converged' if result.converged else 'NOT converged'} after {result.iterations} iterations",
        f"  reason: {result.reason}",
        f"  run: {result.leader}-leader, {result.update} update ({result.step_rule}), {result.follower} "
        f"follower, init {args.init}",
        *(
            []
            if game is None or game.is_standard
            else [f"  game: {_game_terms(game)[2:]}; {_judged_on(game)}"]
        ),
        f"  value f(K, L) = Tr(X Sigma) = {result.value:.10g}, spectral radius {last.spectral_radius:.6g}",
    ]
    dist = _distances(result)
    if dist is not None:
        lines.append(
            f"  distance to the GARE solution: ||X - X*||/||X*|| = {dist['X']:.3g}, "
            f"||K - K*||/||K*|| = {dist['K']:.3g}, ||L - L*||/||L*|| = {dist['L']:.3g}"
        )
    else:
        lines.append("  distance to the GARE solution: not computed (--no-check)")
    for name, M in (("K", result.K), ("L", result.L), ("X", result.X)):
        lines.append(f"  {name} = {_fmt_matrix(M, ' ' * 6)}")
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


def _summary_check(rep: AssumptionReport, game: LQGame) -> str:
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
        for name, M in (("K*", s.K), ("L*", s.L), ("X*", s.X)):
            lines.append(f"  {name} = {_fmt_matrix(M, ' ' * 7)}")
    return "\n".join(lines)


def _write(stream, text: str) -> None:
    stream.write(text)
    if not text.endswith("\n"):
        stream.write("\n")
    stream.flush()


def _one_line(message: str) -> str:
    return " ".join(str(message).split())


class _Failure(Exception):
    """A failure to report: exit code, error kind, message, and extra JSON members."""

    def __init__(self, code: int, kind: str, message: str, extra: dict | None = None):
        super().__init__(message)
        self.code, self.kind, self.message, self.extra = code, kind, _one_line(message), extra or {}


def _exit_code(exc: LQGameError) -> int:
    return EXIT_INVALID_INPUT if exc.kind == "invalid-input" else EXIT_ASSUMPTION


# ----------------------------------------------------------------- commands
def _read_game(path: str, stdin) -> LQGame:
    """The game of ``path``, or of standard input for ``-``: bytes when the stream has them, so that
    invalid UTF-8 is reported as such (a text stream in a non-UTF-8 locale would replace it)."""
    if path != "-":
        return load_game(path)
    if stdin is None:  # the process was started with its standard input closed
        raise InvalidGameError("<stdin>: standard input is closed; give a game file or pipe one in")
    stream = getattr(stdin, "buffer", stdin)
    try:
        data = stream.read(MAX_GAME_FILE_BYTES + 1)
    except UnicodeDecodeError as exc:
        raise InvalidGameError(f"<stdin>: input not text ({exc.reason}); a game file is UTF-8 JSON") from None
    except OSError as exc:
        raise InvalidGameError(f"<stdin>: cannot read standard input ({exc.strerror or exc})") from None
    return parse_game(data, source="<stdin>", noun="input")


def _run_solve(args: argparse.Namespace, game: LQGame) -> tuple[int, dict, str]:
    callbacks = observers(args, game)
    try:
        result = solve(
            game,
            leader=args.leader,
            update=args.update,
            follower=args.follower,
            step=args.step,
            tol=args.tol,
            max_iter=args.max_iter,
            init=args.init,
            check=args.check,
            zeta=args.zeta,
            callback=_fan_out(callbacks),
        )
    except LQGameError as exc:
        history = getattr(exc, "history", ())
        extra = {"history": [_iterate_json(it) for it in history]} if history else {}
        raise _Failure(_exit_code(exc), exc.kind, str(exc), extra) from None
    finally:
        for cb in callbacks:
            close = getattr(cb, "close", None)
            if close is not None:
                close()
    code = EXIT_OK if result.converged else EXIT_NOT_CONVERGED
    payload = {**_result_json(result, args), "game": _game_json(game)}
    return code, payload, _summary_solve(result, args, game)


def _run_check(args: argparse.Namespace, game: LQGame) -> tuple[int, dict, str]:
    rep = assumption_report(game)
    payload = {**_report_json(rep), "game": _game_json(game)}
    code = EXIT_OK if rep.holds else EXIT_ASSUMPTION
    if not rep.holds:
        unresolved = rep.verdict != "fails"
        what = "is not resolved at this scale" if unresolved else "fails"
        payload = {
            "error": {
                "kind": "unresolved" if unresolved else "assumption",
                "message": _one_line(f"Assumption 1 {what}: {rep.reason}"),
            },
            **payload,
        }
    return code, payload, _summary_check(rep, game)


# --------------------------------------------------------------- lqgame hinf
#: the keys of a plant file: required, then optional
_SYSTEM_KEYS = ("A", "Bw", "Bu", "C1", "D12")
_SYSTEM_OPTIONAL = ("D11", "C2", "D21", "D22", "dt", "name")
#: the level designed for when --gamma is not given, in units of gamma_hi
HINF_DEFAULT_LEVEL = 1.1


def _read_system(path: str, stdin):
    """The plant of a plant file (``-``: standard input), validated; errors name the file and the key."""
    from .errors import InvalidGameError
    from .hinf import Plant, as_plant

    where = "<stdin>" if path == "-" else path
    try:
        if path == "-":
            text = stdin.read()
        else:
            with open(path, encoding="utf-8") as fh:
                text = fh.read()
        data = json.loads(text)
    except OSError as exc:
        raise InvalidGameError(f"{where}: cannot read plant file ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise InvalidGameError(f"{where}: not a text file (expected UTF-8 JSON)") from None
    except json.JSONDecodeError as exc:
        raise InvalidGameError(
            f"{where}: malformed JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}"
        ) from None
    if not isinstance(data, dict):
        raise InvalidGameError(f"{where}: expected a JSON object with keys {', '.join(_SYSTEM_KEYS)}")
    missing = [k for k in _SYSTEM_KEYS if k not in data]
    unknown = sorted(set(data) - set(_SYSTEM_KEYS) - set(_SYSTEM_OPTIONAL))
    if missing or unknown:
        what = (
            f"missing required key(s) {', '.join(missing)}"
            if missing
            else f"unknown key(s) {', '.join(unknown)}"
        )
        raise InvalidGameError(f"{where}: {what}; expected {', '.join(_SYSTEM_KEYS + _SYSTEM_OPTIONAL)}")
    try:
        return as_plant(Plant(**{k: data.get(k) for k in _SYSTEM_KEYS + _SYSTEM_OPTIONAL}))
    except LQGameError as exc:
        raise type(exc)(f"{where}: {exc}") from None


def _bracket_json(opt) -> dict:
    return {
        "information": opt.information,
        "gamma_lo": opt.gamma_lo,
        "gamma_hi": opt.gamma_hi,
        "lo_failed": None if opt.lo_test is None else opt.lo_test.failed,
        "lo_reason": opt.lo_reason,
        "bracket_tests": opt.tests,
        "rtol": opt.rtol,
    }


def _norm_json(design) -> dict:
    return {
        "hinf_norm": design.hinf_norm,
        "hinf_norm_upper": _num(design.norm.upper),
        "peak_frequency": design.norm.peak_frequency,
        "spectral_radius": design.spectral_radius,
        "converged": design.converged,
        "reason": design.reason,
    }


def _output_design_json(design, opt) -> dict:
    """``lqgame hinf`` on a plant with a measurement: the bracket, the controller and its certificate."""
    controller = {
        "A": _matrix(design.A_K),
        "B": _matrix(design.B_K),
        "C": _matrix(design.C_K),
        "D": _matrix(design.D_K),
    }
    conditioning = {k: _num(v) for k, v in design.conditioning.items() if k != "filter"}
    return {
        **_bracket_json(opt), "gamma": design.gamma, "method": design.method, "convention": design.convention,
        "controller": controller, "X": _matrix(design.test.X), "Y": _matrix(design.test.Y),
        "coupling": design.test.coupling, "conditioning": conditioning, **_norm_json(design),
    }  # fmt: skip


def _design_json(design, opt) -> dict:
    if opt.information == "output":
        return _output_design_json(design, opt)
    out = {
        **_bracket_json(opt),
        "gamma": design.gamma,
        "method": design.method,
        "convention": design.convention,
        "K": _matrix(design.K),
        "L": _matrix(design.L),
        "X": _matrix(design.X),
        **_norm_json(design),
    }
    if design.sweep is not None:
        out["K_error"], out["X_error"] = _num(design.K_error), _num(design.X_error)
        out["levels"] = [
            {"gamma": d.gamma, "iterations": d.iterations, "hinf_norm": d.hinf_norm, "converged": d.converged}
            for d in design.sweep.levels
        ]
    return out


def _summary_output(design, opt) -> str:
    worst = max((v for k, v in design.conditioning.items() if k != "filter"), default=1.0)
    lines = [
        f"output feedback: gamma* in [{opt.gamma_lo:.10g}, {opt.gamma_hi:.10g}] ({opt.tests} level tests, "
        f"rtol {opt.rtol:g})",
        f"  at gamma_lo: {opt.lo_reason}",
        f"design at gamma = {design.gamma:.10g} (central controller): {design.reason}",
        f"  ||T_zw||_inf = {design.hinf_norm:.10g} at theta = {design.norm.peak_frequency:.6g} rad/sample, "
        f"rho(closed loop) = {design.spectral_radius:.6g}",
        f"  rho(X Y) / gamma^2 = {design.test.coupling:.6g}; "
        f"largest condition number in the formulas {worst:.3g}",
        f"  controller: {design.convention}",
    ]
    for name, M in (("A_K", design.A_K), ("B_K", design.B_K), ("C_K", design.C_K), ("D_K", design.D_K)):
        lines.append(f"  {name} = {_fmt_matrix(M, ' ' * 8)}")
    return "\n".join(lines)


def _summary_hinf(design, opt) -> str:
    if opt.information == "output":
        return _summary_output(design, opt)
    lines = [
        f"gamma* in [{opt.gamma_lo:.10g}, {opt.gamma_hi:.10g}] ({opt.tests} level tests, rtol {opt.rtol:g})",
        f"  at gamma_lo: {opt.lo_reason}",
        f"design at gamma = {design.gamma:.10g} ({design.method}): {design.reason}",
        f"  ||T_zw||_inf = {design.hinf_norm:.10g} at theta = {design.norm.peak_frequency:.6g} rad/sample, "
        f"rho(A - Bu K) = {design.spectral_radius:.6g}",
        f"  convention: {design.convention}",
    ]
    if design.sweep is not None:
        its = [d.iterations for d in design.sweep.levels]
        lines.append(
            f"  {len(its)} levels, leader iterations per level {its}; "
            f"||K - K*||/||K*|| = {design.K_error:.3g}, ||X - X*||/||X*|| = {design.X_error:.3g}"
        )
    for name, M in (("K", design.K), ("L", design.L), ("X", design.X)):
        lines.append(f"  {name} = {_fmt_matrix(M, ' ' * 6)}")
    return "\n".join(lines)


def _run_hinf(args: argparse.Namespace, stdin) -> tuple[int, dict, str]:
    """``lqgame hinf``: the bracket of gamma*, then the design at ``--gamma`` (default 1.1 gamma_hi); output
    feedback when the plant file has a measurement (``C2``, ``D21``) and ``--state-feedback`` is not given."""
    from .hinf import optimal_level, synthesize

    plant = _read_system(args.system, stdin)
    information = "output" if plant.measured and not args.state_feedback else "state"
    if information == "output" and args.method != "exact":
        raise InvalidOptionError(
            f"--method {args.method}: the leaders design state feedback; the plant file has C2 and D21, so "
            "the design is the central output-feedback controller (--method exact), or add --state-feedback"
        )
    if information == "state" and plant.measured:
        plant = plant.without_measurement()
    opt = optimal_level(plant, information=information, rtol=1e-6 if args.rtol is None else args.rtol)
    gamma = HINF_DEFAULT_LEVEL * opt.gamma_hi if args.gamma is None else args.gamma
    extra = {} if args.method == "exact" else {"tol": args.tol, "max_iter": args.max_iter}
    design = synthesize(plant, gamma, information=information, method=args.method, bracket=opt, **extra)
    code = EXIT_OK if design.converged and opt.converged else EXIT_NOT_CONVERGED
    return code, _design_json(design, opt), _summary_hinf(design, opt)


def main(argv: Sequence[str] | None = None, *, stdin=None, stdout=None, stderr=None) -> int:
    """Run the command with ``argv`` (default ``sys.argv[1:]``); return the exit code.

    Never raises (except ``SystemExit`` from ``--help`` / ``--version``, which
    print and exit 0): every failure becomes one line on ``stderr`` and, with
    ``--json``, an ``{"error": {"kind", "message"}}`` object on ``stdout``.
    Numerical warnings raised during the run are collected and reported in
    the output (``"warnings"`` in JSON) instead of being printed.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    stdin = sys.stdin if stdin is None else stdin
    stdout = sys.stdout if stdout is None else stdout
    stderr = sys.stderr if stderr is None else stderr
    # known before parsing, so that a usage error can still be reported as JSON
    as_json = "--json" in argv[: argv.index("--") if "--" in argv else len(argv)]
    command = next((a for a in argv if a in ("solve", "check", "hinf")), None)
    prog = f"{PROG} {command}" if command else PROG

    def report_failure(f: _Failure) -> int:
        try:
            if as_json:
                _write(
                    stdout,
                    json.dumps({"error": {"kind": f.kind, "message": f.message}, **f.extra}, allow_nan=False),
                )
            _write(stderr, f"{prog}: error: {f.message}")
        except (BrokenPipeError, OSError):
            pass
        return f.code

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                args = build_parser().parse_args(argv)
            except _UsageError as exc:
                message = str(exc).split(": ", 1)[-1]
                if "required: COMMAND" in message:
                    message = (
                        "expected a command: solve or check for a game, hinf for a plant (see lqgame --help)"
                    )
                return report_failure(_Failure(EXIT_INVALID_INPUT, "invalid-input", message))
            try:
                if args.command == "hinf":
                    code, payload, summary = _run_hinf(args, stdin)
                else:
                    game = _read_game(args.game, stdin)
                    run = _run_solve if args.command == "solve" else _run_check
                    code, payload, summary = run(args, game)
            except LQGameError as exc:
                return report_failure(_Failure(_exit_code(exc), exc.kind, str(exc)))
            except _Failure as f:
                return report_failure(f)
        notes = sorted({_one_line(f"{w.category.__name__}: {w.message}") for w in caught})
        if as_json:
            if notes:
                payload["warnings"] = notes
            _write(stdout, json.dumps(payload, allow_nan=False))
        else:
            if notes:
                summary += f"\n  numerical warnings during the run ({len(notes)} kinds): {notes[0]}"
            _write(stdout, summary)
        if code == EXIT_ASSUMPTION or code == EXIT_NOT_CONVERGED:
            # one line naming the problem, beside the printed result
            what = payload.get("error", {}).get("message") if code == EXIT_ASSUMPTION else payload["reason"]
            _write(stderr, f"{prog}: {'error' if code == EXIT_ASSUMPTION else 'not converged'}: {what}")
        return code
    except KeyboardInterrupt:
        return report_failure(_Failure(EXIT_INTERRUPTED, "interrupted", "interrupted"))
    except BrokenPipeError:
        # the reader went away (e.g. `| head`): nothing more can be written to stdout
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, stdout.fileno())
        except (OSError, AttributeError, ValueError):
            pass
        return EXIT_BROKEN_PIPE
    except Exception as exc:  # a bug: still one line, never a traceback
        return report_failure(
            _Failure(
                EXIT_INTERNAL,
                "internal",
                f"internal error ({type(exc).__name__}: {exc}); please report it with the game file",
            )
        )
