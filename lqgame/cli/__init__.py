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

import json
import os
import sys
import warnings
from collections.abc import Sequence

from ..errors import LQGameError
from .commands import observers, read_game, run_check, run_solve
from .exits import (
    EXIT_ASSUMPTION,
    EXIT_BROKEN_PIPE,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_INVALID_INPUT,
    EXIT_NOT_CONVERGED,
    EXIT_OK,
    Failure,
    exit_code,
    one_line,
    write,
)
from .hinf import run_hinf
from .parser import PROG, UsageError, build_parser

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

    def report_failure(f: Failure) -> int:
        try:
            if as_json:
                write(
                    stdout,
                    json.dumps({"error": {"kind": f.kind, "message": f.message}, **f.extra}, allow_nan=False),
                )
            write(stderr, f"{prog}: error: {f.message}")
        except (BrokenPipeError, OSError):
            pass
        return f.code

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                args = build_parser().parse_args(argv)
            except UsageError as exc:
                message = str(exc).split(": ", 1)[-1]
                if "required: COMMAND" in message:
                    message = (
                        "expected a command: solve or check for a game, hinf for a plant (see lqgame --help)"
                    )
                return report_failure(Failure(EXIT_INVALID_INPUT, "invalid-input", message))
            try:
                if args.command == "hinf":
                    code, payload, summary = run_hinf(args, stdin)
                else:
                    game = read_game(args.game, stdin)
                    run = run_solve if args.command == "solve" else run_check
                    code, payload, summary = run(args, game)
            except LQGameError as exc:
                return report_failure(Failure(exit_code(exc), exc.kind, str(exc)))
            except Failure as f:
                return report_failure(f)
        notes = sorted({one_line(f"{w.category.__name__}: {w.message}") for w in caught})
        if as_json:
            if notes:
                payload["warnings"] = notes
            write(stdout, json.dumps(payload, allow_nan=False))
        else:
            if notes:
                summary += f"\n  numerical warnings during the run ({len(notes)} kinds): {notes[0]}"
            write(stdout, summary)
        if code == EXIT_ASSUMPTION or code == EXIT_NOT_CONVERGED:
            # one line naming the problem, beside the printed result
            what = payload.get("error", {}).get("message") if code == EXIT_ASSUMPTION else payload["reason"]
            write(stderr, f"{prog}: {'error' if code == EXIT_ASSUMPTION else 'not converged'}: {what}")
        return code
    except KeyboardInterrupt:
        return report_failure(Failure(EXIT_INTERRUPTED, "interrupted", "interrupted"))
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
            Failure(
                EXIT_INTERNAL,
                "internal",
                f"internal error ({type(exc).__name__}: {exc}); please report it with the game file",
            )
        )
