"""``lqgame solve`` and ``lqgame check``: the game read, the run with its observers, the result."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence

from ..assumption import assumption_report
from ..errors import InvalidGameError, InvalidOptionError, LQGameError
from ..game import MAX_GAME_FILE_BYTES, LQGame, load_game, parse_game
from ..results import Iterate
from ..riccati import solve_gare
from ..solve import solve
from .bundled import bundled_game
from .exits import (
    EXIT_ASSUMPTION,
    EXIT_INVALID_INPUT,
    EXIT_NOT_CONVERGED,
    EXIT_OK,
    Failure,
    exit_code,
    one_line,
)
from .output import game_json, iterate_json, report_json, result_json, summary_check, summary_solve

__all__ = ["observers", "read_game", "run_solve", "run_check"]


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
            from ..recording import RunRecording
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


def read_game(path: str, stdin) -> LQGame:
    """The game of ``path``, a bundled game's name, or standard input for ``-``.

    Standard input is read as bytes when the stream has them, so that invalid UTF-8 is reported as
    such (a text stream in a non-UTF-8 locale would replace it).

    Parameters
    ----------
    path : str
        The ``GAME.json`` argument.
    stdin : file-like or None
        The command's standard input.
    """
    bundled = bundled_game(path)
    if bundled is not None:
        return bundled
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


def run_solve(args: argparse.Namespace, game: LQGame, progress=None) -> tuple[int, dict, str]:
    """``lqgame solve``: the run, its observers closed whatever the outcome, the result.

    A side file that fails when its observer is closed (the recording) does not lose the result: it is
    printed, with the failure as the JSON's ``error`` and exit 2 (:func:`close_observers`).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.
    game : LQGame
        The game read.
    progress : callable, optional
        The terminal's progress callback.
    """
    callbacks = observers(args, game)
    failed = None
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
            progress=progress,
        )
    except LQGameError as exc:
        exc = exc.for_command_line()
        history = getattr(exc, "history", ())
        extra = {"history": [iterate_json(it) for it in history]} if history else {}
        raise Failure(exit_code(exc), exc.kind, str(exc), extra) from None
    finally:
        failed = close_observers(callbacks)
    code = EXIT_OK if result.converged else EXIT_NOT_CONVERGED
    payload = {**result_json(result, args), "game": game_json(game)}
    summary = summary_solve(result, args, game)
    if failed is not None:
        message = one_line(f"{failed}; the result of the run is printed")
        return (
            EXIT_INVALID_INPUT,
            {"error": {"kind": "invalid-input", "message": message}, **payload},
            summary,
        )
    return code, payload, summary


def close_observers(callbacks) -> str | None:
    """Close every observer that has ``close()``; the first failure's message, or ``None``.

    Parameters
    ----------
    callbacks : list of callable
        The run's observers.
    """
    failed = None
    for cb in callbacks:
        close = getattr(cb, "close", None)
        if close is None:
            continue
        try:
            close()
        except OSError as exc:
            failed = failed or f"--record: cannot write the recording ({exc.strerror or exc})"
        except LQGameError as exc:
            failed = failed or str(exc)
    return failed


def run_check(args: argparse.Namespace, game: LQGame) -> tuple[int, dict, str]:
    rep = assumption_report(game)
    payload = {**report_json(rep), "game": game_json(game)}
    code = EXIT_OK if rep.holds else EXIT_ASSUMPTION
    if not rep.holds:
        unresolved = rep.verdict != "fails"
        what = "is not resolved at this scale" if unresolved else "fails"
        payload = {
            "error": {
                "kind": "unresolved" if unresolved else "assumption",
                "message": one_line(f"Assumption 1 {what}: {rep.reason}"),
            },
            **payload,
        }
    return code, payload, summary_check(rep, game)
