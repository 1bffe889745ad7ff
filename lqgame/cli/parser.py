"""The argument parser of the ``lqgame`` command: its commands, options and their types."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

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
