"""The ``lqgame`` command: solve or check a game, design an H-infinity controller, list or export data.

Usage::

    lqgame solve GAME.json [--leader L|K] [--update U] [--follower F] [--step ETA] [--zeta Z]
                           [--tol TOL] [--max-iter N] [--init zero|auto] [--no-check] [--json]
                           [--record FILE.rrd]
    lqgame check GAME.json [--json]
    lqgame systems [--json]
    lqgame export NAME [FILE] [--force]
    lqgame hinf SYSTEM.json [--gamma G | --rtol R] [--method M] [--tol TOL] [--max-iter N]
                            [--state-feedback] [--json]

``GAME.json`` is a game file (:func:`lqgame.load_game`) or a bundled game's name; ``-`` reads it
from standard input. Every command but ``systems`` and ``export`` takes ``--quiet`` (no progress;
progress is drawn on standard error only when it is a terminal, :mod:`lqgame.cli.progress`).
``SYSTEM.json`` is a plant file for ``hinf`` (a JSON object with keys ``A, Bw,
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
from .bundled import export_text, run_systems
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
from .parser import PROG, UsageError, build_parser, check_combinations
from .paths import check_output_path, write_text_file
from .progress import terminal_progress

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


COMMANDS = ("solve", "check", "hinf", "systems", "export")


def _prepare(args) -> None:
    """Every check that needs no input read and no computation: combinations of options, output paths."""
    check_combinations(args)
    if getattr(args, "record", None):
        check_output_path("--record", args.record)
    if args.command == "export" and args.file is not None:
        check_output_path("export FILE", args.file, replace=args.force)


def _run_export(args) -> tuple[int, dict, str]:
    """``lqgame export NAME [FILE]``: the JSON file of a bundled name, to FILE or standard output."""
    text = export_text(args.name)
    if args.file is None:
        return EXIT_OK, {}, text
    write_text_file("export FILE", args.file, text)
    return EXIT_OK, {}, f"wrote {args.name} to {args.file}"


def _dispatch(args, stdin, progress) -> tuple[int, dict, str]:
    """Run the command ``args.command``: ``(exit code, JSON object, summary)``."""
    if args.command == "hinf":
        return run_hinf(args, stdin, progress)
    if args.command == "systems":
        return run_systems(args)
    if args.command == "export":
        return _run_export(args)
    game = read_game(args.game, stdin)
    if args.command == "solve":
        return run_solve(args, game, progress)
    return run_check(args, game)


def _print(args, outcome, notes, stdout, stderr, prog: str) -> int:
    """Print the outcome (JSON or summary, with the run's warnings) and its one line on stderr."""
    code, payload, summary = outcome
    if getattr(args, "json", False):
        if notes:
            payload["warnings"] = notes
        write(stdout, json.dumps(payload, allow_nan=False))
    else:
        if notes:
            summary += f"\n  numerical warnings during the run ({len(notes)} kinds): {notes[0]}"
        write(stdout, summary)
    if "error" in payload:  # one line naming the problem, beside the printed result
        write(stderr, f"{prog}: error: {payload['error']['message']}")
    elif code == EXIT_NOT_CONVERGED:
        write(stderr, f"{prog}: not converged: {payload['reason']}")
    return code


def _run(args, streams, prog: str) -> int:
    """Prepare, run and print the parsed command under a terminal's progress line (erased before printing)."""
    stdin, stdout, stderr = streams
    _prepare(args)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        progress = terminal_progress(stderr, prog, getattr(args, "quiet", False))
        try:
            outcome = _dispatch(args, stdin, progress)
        finally:
            if progress is not None:
                progress.close()
    notes = sorted({one_line(f"{w.category.__name__}: {w.message}") for w in caught})
    return _print(args, outcome, notes, stdout, stderr, prog)


def _usage_message(exc: UsageError) -> str:
    message = str(exc).split(": ", 1)[-1]
    if "required: COMMAND" in message:
        return (
            "expected a command: solve or check for a game, hinf for a plant, systems to list the bundled "
            "ones, export to write one out (see lqgame --help)"
        )
    return message


def main(argv: Sequence[str] | None = None, *, stdin=None, stdout=None, stderr=None) -> int:
    """Run the command with ``argv`` (default ``sys.argv[1:]``); return the exit code.

    Never raises (except ``SystemExit`` from ``--help`` / ``--version``, which
    print and exit 0): every failure becomes one line on ``stderr`` and, with
    ``--json``, an ``{"error": {"kind", "message"}}`` object on ``stdout``.
    Numerical warnings raised during the run are collected and reported in
    the output (``"warnings"`` in JSON) instead of being printed.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after the program's name.
    stdin, stdout, stderr : file-like, optional
        The streams (default the process's); progress is drawn on ``stderr`` when it is a terminal.

    Returns
    -------
    int
        The exit code (the module's table).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    stdin = sys.stdin if stdin is None else stdin
    stdout = sys.stdout if stdout is None else stdout
    stderr = sys.stderr if stderr is None else stderr
    # known before parsing, so that a usage error can still be reported as JSON
    as_json = "--json" in argv[: argv.index("--") if "--" in argv else len(argv)]
    command = next((a for a in argv if a in COMMANDS), None)
    prog = f"{PROG} {command}" if command else PROG

    def report_failure(f: Failure) -> int:
        try:
            if as_json:
                obj = {"error": {"kind": f.kind, "message": f.message}, **f.extra}
                write(stdout, json.dumps(obj, allow_nan=False))
            write(stderr, f"{prog}: error: {f.message}")
        except (BrokenPipeError, OSError):
            pass
        return f.code

    try:
        try:
            args = build_parser().parse_args(argv)
        except UsageError as exc:
            return report_failure(Failure(EXIT_INVALID_INPUT, "invalid-input", _usage_message(exc)))
        try:
            return _run(args, (stdin, stdout, stderr), prog)
        except UsageError as exc:
            return report_failure(Failure(EXIT_INVALID_INPUT, "invalid-input", _usage_message(exc)))
        except LQGameError as exc:
            exc = exc.for_command_line()
            return report_failure(Failure(exit_code(exc), exc.kind, str(exc)))
        except Failure as f:
            return report_failure(f)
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
                f"internal error ({type(exc).__name__}: {exc}); please report it with the input file",
            )
        )
