"""The argument parser of the ``lqgame`` command: its commands, options and their types."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

import numpy as np

from .. import __version__
from ..followers import FOLLOWERS
from ..leaders import LEADERS, UPDATES

__all__ = ["PROG", "UsageError", "build_parser"]

PROG = "lqgame"


class UsageError(Exception):
    """An argparse error, turned into exit 2 with one line instead of usage + message."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse calls this for every usage error
        raise UsageError(f"{self.prog}: {message}")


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
_relative_tol = _number(
    float,
    lambda v: 0 < v < 1,
    "a positive number",
    "a relative tolerance in (0, 1) (1 or more stops at the start)",
)
#: the levels whose square, and products of two such squares (the norms the eigenvalue solvers form),
#: double precision holds: (smallest normal)^(1/4) <= gamma <= (largest finite)^(1/4)
GAMMA_RANGE = (float(np.finfo(float).tiny) ** 0.25, float(np.finfo(float).max) ** 0.25)
_level = _number(
    float,
    lambda v: GAMMA_RANGE[0] <= v <= GAMMA_RANGE[1],
    "a positive number",
    f"a level from {GAMMA_RANGE[0]:.3g} to {GAMMA_RANGE[1]:.3g} (beyond, gamma^2 times the data's size "
    "leaves double precision)",
)


def _rrd_path(text: str) -> str:
    if not text.endswith(".rrd") or text == ".rrd":
        raise argparse.ArgumentTypeError(f"expected a file name ending in .rrd; found {text!r}")
    return text


def _add_output_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")
    p.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="no progress on standard error (it shows only on a terminal)",
    )


def _add_game_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "game",
        metavar="GAME.json",
        help="game file: a JSON object with keys A, B1, B2, Q, R1, R2 and optional Sigma, S1, S2, "
        "discount ('-' reads standard input), or a bundled game's name (lqgame systems lists them)",
    )
    _add_output_options(p)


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
        type=_relative_tol,
        default=1e-10,
        help="relative tolerance on the estimated distance to the equilibrium, in (0, 1); default 1e-10",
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
    _add_data_parsers(sub)
    return parser


def _add_data_parsers(sub) -> None:
    """``lqgame systems [--json]`` and ``lqgame export NAME [FILE] [--force]``."""
    p = sub.add_parser(
        "systems",
        help="list the bundled systems and example games",
        description="List the bundled systems (n, input and output sizes, the standing assumptions, "
        "gamma* where they hold) and the example games, from the committed table.",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p = sub.add_parser(
        "export",
        help="write a bundled system or game out as the JSON file the commands read",
        description="Write the bundled system or example game NAME as a plant file (hinf) or a game file "
        "(solve, check), to FILE or to standard output.",
    )
    p.add_argument("name", metavar="NAME", help="a bundled system or game (lqgame systems lists them)")
    p.add_argument("file", metavar="FILE", nargs="?", help="where to write it; default standard output")
    p.add_argument("--force", action="store_true", help="replace FILE if it exists")


def _add_hinf_parser(sub) -> None:
    """``lqgame hinf SYSTEM.json [--gamma G | --rtol R] [--method M] [--tol] [--max-iter]
    [--state-feedback | --output-feedback] [--json]``."""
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
        "(the measurement y = C2 x + D21 w + D22 u), D22 (zero), dt, name, source ('-' reads standard "
        "input), or a bundled system's name, sampled at 0.1 s (lqgame systems lists them)",
    )
    level = p.add_mutually_exclusive_group()
    level.add_argument("--gamma", type=_level, metavar="G", help="the level to design for (> gamma*)")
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
    p.add_argument(
        "--tol", type=_relative_tol, help="the leader's tolerance per level (leaders only); default 1e-10"
    )
    p.add_argument(
        "--max-iter",
        type=_positive_int,
        metavar="N",
        help="leader updates per level (leaders only); default 10000",
    )
    pattern = p.add_mutually_exclusive_group()
    pattern.add_argument(
        "--state-feedback",
        action="store_true",
        help="design a state feedback even when the file has C2 and D21 (they are then ignored)",
    )
    pattern.add_argument(
        "--output-feedback",
        action="store_true",
        help="insist on output feedback: a plant without C2 and D21, or one whose output-feedback standing "
        "assumptions fail, is refused (exit 3) instead of getting a state feedback",
    )
    _add_output_options(p)


def _given(args: argparse.Namespace, name: str) -> bool:
    return getattr(args, name, None) is not None


def check_combinations(args: argparse.Namespace) -> None:
    """Refuse, by flag, an option that has no effect with the others given (before any work).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Raises
    ------
    UsageError
        ``--zeta`` without ``--update projected-gradient``; ``hinf --tol`` or ``--max-iter`` with
        ``--method exact``.
    """
    if args.command == "solve" and _given(args, "zeta") and args.update != "projected-gradient":
        raise UsageError(
            f"{PROG} solve: --zeta: applies to --update projected-gradient only (the set Omega it "
            f"bounds); found --update {args.update}"
        )
    if args.command == "hinf" and args.method == "exact":
        given = [flag for flag, name in (("--tol", "tol"), ("--max-iter", "max_iter")) if _given(args, name)]
        if given:
            raise UsageError(
                f"{PROG} hinf: {' and '.join(given)}: {'apply' if len(given) > 1 else 'applies'} to the "
                "leaders (--method quasi-newton or natural-gradient); --method exact solves the certified "
                "GARE and takes none"
            )
