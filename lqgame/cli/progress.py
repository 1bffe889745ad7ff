"""Progress on a terminal: the library's :class:`~lqgame.monitor.Progress` events drawn by tqdm on stderr.

The command draws one line on standard error, rewritten in place: the command, the stage, the count
of its steps (level tests, iterations) against their budget, the stage's status (the bracket of
gamma*, the residual) and the time since the command started. A clock thread redraws the line
twice a second, so the elapsed time moves during a long step (one level test of a large plant).
The line is erased when the run ends, before the result is printed. Nothing is drawn when standard
error is not a terminal (a pipe, a file, a test's buffer) or with ``--quiet``: the output of a
script or a CI log stays byte for byte what it was.
"""

from __future__ import annotations

import os
import threading
import time

from ..monitor import Progress

__all__ = ["TerminalProgress", "terminal_progress", "is_terminal"]

#: seconds between redraws of the clock
REDRAW = 0.5


def is_terminal(stream) -> bool:
    """Whether ``stream`` is a terminal (``isatty``); a stream without ``isatty``, or a closed one, is not.

    Parameters
    ----------
    stream : file-like
        The command's standard error.
    """
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


def _columns(stream) -> int:
    """The terminal's width in columns, 0 when it reports none."""
    try:
        return os.get_terminal_size(stream.fileno()).columns
    except (AttributeError, ValueError, OSError):
        return 0


class TerminalProgress:
    """A ``progress=`` callback that draws each event on one tqdm line of ``stream``.

    Parameters
    ----------
    stream : file-like
        A terminal (the command's standard error).
    prog : str
        The line's prefix (``"lqgame hinf"``).
    """

    def __init__(self, stream, prog: str):
        from tqdm import tqdm

        self.prog = prog
        self.started = time.monotonic()
        # the line follows the terminal's size; tqdm draws nothing on a terminal that reports none (a
        # fresh pseudo-terminal: 0 x 0), which gets the conventional 80 x 24 instead
        known = _columns(stream) > 0
        self.bar = tqdm(
            file=stream, bar_format="{desc}", leave=False, mininterval=0,
            dynamic_ncols=known, ncols=None if known else 80, nrows=None if known else 24,
        )  # fmt: skip
        self.event = Progress(stage="starting")
        self.lock = threading.Lock()
        self.done = threading.Event()
        self.clock = threading.Thread(target=self._redraw_until_done, daemon=True)
        self.draw()
        self.clock.start()

    def line(self) -> str:
        """The text of the line: command, stage, count/budget, status, elapsed time."""
        e = self.event
        count = (
            ""
            if not e.count and e.total is None
            else f" {e.count}" + ("" if e.total is None else f"/{e.total}")
        )
        status = f": {e.status}" if e.status else ""
        elapsed = time.monotonic() - self.started
        return f"{self.prog}: {e.stage}{count}{status} [{elapsed:.0f} s]"

    def draw(self) -> None:
        """Rewrite the line."""
        with self.lock:
            if not self.done.is_set():
                self.bar.set_description_str(self.line(), refresh=False)
                self.bar.refresh()

    def __call__(self, event: Progress) -> None:
        """Show ``event``.

        Parameters
        ----------
        event : Progress
            The library's event.
        """
        self.event = event
        self.draw()

    def _redraw_until_done(self) -> None:
        while not self.done.wait(REDRAW):
            self.draw()

    def close(self) -> None:
        """Stop the clock and erase the line."""
        with self.lock:
            if self.done.is_set():
                return
            self.done.set()
            self.bar.close()
        self.clock.join(timeout=2 * REDRAW)


def terminal_progress(stream, prog: str, quiet: bool) -> TerminalProgress | None:
    """The command's progress callback: a :class:`TerminalProgress` on a terminal, else ``None`` (off).

    Parameters
    ----------
    stream : file-like
        The command's standard error.
    prog : str
        The line's prefix.
    quiet : bool
        ``--quiet``: no progress at all.
    """
    if quiet or not is_terminal(stream):
        return None
    return TerminalProgress(stream, prog)
