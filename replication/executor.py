"""The replication's ensembles: :class:`lqgame.sweep.Sweep`, plus a local process that draws figures.

:class:`Ensemble` is a :class:`~lqgame.sweep.Sweep` (results in the items' order, in-process with
``workers=1``, local ``forkserver`` processes, or a Dask cluster with ``dask="ADDRESS"``) whose
cluster must also share this ``replication`` package's sources with the client (it is installed with
lqgame, so workers started from the project's environment import it). Every item carries its own seed
(:meth:`replication.context.Context.seed`), so an ensemble gives the same numbers on every backend and
any number of workers. The pool is created on first use and reused by every figure of a run.
"""

from __future__ import annotations

import concurrent.futures as cf
from collections.abc import Callable

from lqgame.sweep import DEFAULT_TIMEOUT, Sweep

__all__ = ["Ensemble"]


class Ensemble(Sweep):
    """The replication's :class:`~lqgame.sweep.Sweep`, with :meth:`submit_local` for drawing figures.

    ``workers``, ``dask``, ``progress`` and ``timeout`` are those of :class:`~lqgame.sweep.Sweep`; the
    cluster must share this package's sources too (``packages=("replication",)``), and its workers the
    driver's pinned kernels (``strict=True``; ``eval "$(python -m replication.kernels)"`` gives a
    shell them, :mod:`replication.kernels`).
    """

    def __init__(
        self,
        workers: int | None = None,
        dask: str | None = None,
        progress: bool = True,
        timeout: float = DEFAULT_TIMEOUT,
    ):
        """A sweep on ``workers`` local processes or on the Dask scheduler ``dask`` (see ``Sweep``)."""
        super().__init__(
            workers, dask, progress=progress, timeout=timeout, packages=("replication",), strict=True
        )
        self._local: cf.Executor | None = None

    def submit_local(self, fn: Callable, *args) -> cf.Future:
        """Run ``fn(*args)`` on a local worker process (not Dask), or now when there is none.

        The driver draws a figure this way while it computes the next one.
        """
        if self.workers > 1 and not self.dask:
            if self._local is None:
                self._local = self._process_pool(1, ["numpy", "scipy.linalg", "lqgame", "matplotlib"])
            return self._local.submit(fn, *args)
        fut: cf.Future = cf.Future()
        try:
            fut.set_result(fn(*args))
        except Exception as exc:  # reported by the caller through the future, like a worker's failure
            fut.set_exception(exc)
        return fut

    def shutdown(self) -> None:
        """Stop the drawing process, then the ensemble's pool or the cluster's client."""
        if self._local is not None:
            self._local.shutdown(wait=True)
            self._local = None
        super().shutdown()
