"""Progress of long computations: a plain callback, given one :class:`Progress` event per step.

The long entry points (:func:`lqgame.solve`, :func:`lqgame.modelfree.solve`,
:func:`lqgame.hinf.optimal_level`, :func:`lqgame.hinf.synthesize`) take ``progress=``, ``None``
by default. A callable given there is called with a :class:`Progress` when a stage starts and after
each of its steps (a level test, a leader iterate), in the thread of the computation; what it does
with the event (a terminal bar, a log line, nothing) is the caller's business, so the core knows no
terminal library. An exception it raises stops the computation and propagates.

>>> seen = []
>>> notify(seen.append, "gamma* search", count=3, total=200, status="bracket [0.5, 0.7]")
>>> seen[0].stage, seen[0].count, seen[0].total
('gamma* search', 3, 200)
>>> notify(None, "ignored")  # progress off: nothing happens
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

__all__ = ["Progress", "ProgressCallback", "notify", "counting"]


@dataclass(frozen=True)
class Progress:
    """One event of a long computation.

    Parameters
    ----------
    stage : str
        What runs: ``"standing assumptions"``, ``"gamma* search"``, ``"leader iterations"``, ...
    count : int
        Steps of the stage done so far (level tests, iterations); 0 when the stage starts.
    total : int or None
        The stage's budget (its ``max_iter``) when it has one; the stage may end before it.
    status : str
        One short line on where the stage stands (the level bracket, the distance to the
        equilibrium), or empty.
    """

    stage: str
    count: int = 0
    total: int | None = None
    status: str = ""


#: the type of a ``progress=`` option
ProgressCallback = Callable[[Progress], None]


def notify(
    progress: ProgressCallback | None, stage: str, count: int = 0, total=None, status: str = ""
) -> None:
    """Give ``progress`` the event ``Progress(stage, count, total, status)``; nothing when it is ``None``.

    Parameters
    ----------
    progress : callable or None
        The caller's ``progress=`` option.
    stage, count, total, status
        The fields of the :class:`Progress` event.
    """
    if progress is not None:
        progress(Progress(stage=stage, count=count, total=total, status=status))


def counting(
    progress: ProgressCallback | None,
    stage: str,
    total: int | None,
    callback: Callable[[Any], None] | None,
    status: Callable[[Any], str],
) -> Callable[[Any], None] | None:
    """An iterate callback that calls ``callback`` and reports each iterate to ``progress``.

    The event of an iterate ``it`` has ``count = it.index`` and ``status(it)``; the stage starts
    (``count = 0``) when this function is called.

    Parameters
    ----------
    progress : callable or None
        The caller's ``progress=`` option; ``None`` returns ``callback`` itself.
    stage : str
        The stage's name.
    total : int or None
        Its budget.
    callback : callable or None
        The caller's own iterate callback, called first.
    status : callable
        ``status(it)``: the event's one-line status for an iterate.

    Returns
    -------
    callable or None
        The callback to give the loop.
    """
    if progress is None:
        return callback
    notify(progress, stage, 0, total)

    def observe(it) -> None:
        if callback is not None:
            callback(it)
        progress(Progress(stage=stage, count=it.index, total=total, status=status(it)))

    return observe
