"""What a claim module's ``compute(ctx)`` gets: :class:`Context`."""

from __future__ import annotations

import hashlib
import inspect
import sys
import time
from collections.abc import Callable, Iterable, Sequence

import numpy as np

from lqgame import palette

from .executor import Ensemble
from .paths import Paths

__all__ = ["Context"]


class Context:
    """Services for one figure's computation.

    Parameters
    ----------
    figure_id : str
        The figure id.
    quick : bool
        Smaller ensembles and budgets.
    paths : Paths
        Where the figure's files go.
    recorder : lqgame.recording.Recorder
        The figure's recording.
    ensemble : replication.executor.Ensemble
        Where :meth:`map` runs the ensembles.
    echo : callable, optional
        Writes a progress line (default: standard error).
    cache : dict, optional
        Runs and ensemble members shared by the figures of one driver run.

    Attributes
    ----------
    id : str
        The figure id (``results/<id>.json``, ``recordings/<id>.rrd``).
    quick : bool
        Smaller ensembles and budgets (for the pipeline test); results go to a scratch folder.
    paths : Paths
    recorder : lqgame.recording.Recorder
        The figure's Rerun recording (``recordings/<id>.rrd``).
    """

    def __init__(
        self,
        figure_id: str,
        *,
        quick: bool,
        paths: Paths,
        recorder,
        ensemble: Ensemble,
        echo: Callable[[str], None] | None = None,
        cache: dict | None = None,
    ):
        self.id = figure_id
        self.quick = quick
        self.paths = paths
        self.recorder = recorder
        self._ensemble = ensemble
        self._echo = echo or (lambda s: print(s, file=sys.stderr, flush=True))
        self._cache = {} if cache is None else cache

    # ------------------------------------------------------------ seeds
    def seed(self, name: str, *, shared: bool = False) -> int:
        """A 63-bit seed derived from the figure id and ``name`` (stable across runs and machines).

        ``shared=True`` leaves the figure id out, so figures that draw the same
        ensemble (e.g. C1-C2 and C9) get the same seeds, and :meth:`map` computes it once.
        """
        scope = "shared" if shared else self.id
        digest = hashlib.sha256(f"lqgame-replication:{scope}:{name}".encode()).digest()
        return int.from_bytes(digest[:8], "big") >> 1

    def rng(self, name: str) -> np.random.Generator:
        """``numpy.random.default_rng(self.seed(name))``."""
        return np.random.default_rng(self.seed(name))

    def size(self, full, quick):
        """``quick`` under ``--quick``, else ``full`` (ensemble sizes, budgets)."""
        return quick if self.quick else full

    # ------------------------------------------------------------ ensembles
    def map(self, fn: Callable, items: Sequence | Iterable, desc: str = "ensemble") -> list:
        """Ordered ``[fn(item) for item in items]`` on the run's executor, with a progress bar.

        ``fn`` must be a module-level function and items picklable (they travel
        to worker processes or a Dask cluster); give every item its own seed.
        With hashable items, a ``(fn, item)`` pair computed by an earlier figure
        of the same driver run is reused, not recomputed.
        Workers cannot log to the recording: return what you need (e.g. the
        ``Result.history``) and log it with :meth:`record_history`.
        """
        items = list(items)
        t0 = time.perf_counter()
        keys = []
        for item in items:
            try:
                key = ("map", fn.__module__, fn.__qualname__, item)
                hash(key)
            except TypeError:
                key = None
            keys.append(key)
        todo = [i for i, k in enumerate(keys) if k is None or k not in self._cache]
        fresh = self._ensemble.map(fn, [items[i] for i in todo], desc=f"[{self.id}] {desc}") if todo else []
        for i, r in zip(todo, fresh):
            if keys[i] is not None:
                self._cache[keys[i]] = r
        done = dict(zip(todo, fresh))
        out = [done[i] if i in done else self._cache[keys[i]] for i in range(len(items))]
        reused = len(items) - len(todo)
        self.log(
            f"{desc}: {len(todo)} runs on {self._ensemble.backend} in {time.perf_counter() - t0:.1f} s"
            + (f" ({reused} shared with an earlier figure)" if reused else "")
        )
        return out

    # ------------------------------------------------------------ recording
    def observer(self, run: str, gare=None, *, policies: bool = True, **style):
        """Callback for ``lqgame.solve(..., callback=...)`` logging the run ``run`` to the recording.

        ``style``: ``algorithm``, ``label``, ``color``, ``width`` of
        :meth:`lqgame.recording.Recorder.observer` (how the run is drawn).
        """
        return self.recorder.observer(run, gare, policies=policies, **style)

    def follower_observer(self, run: str, target=None, **style):
        """Callback for ``lqgame.best_response(..., callback=...)`` logging follower iterates (C4)."""
        return self.recorder.follower_observer(run, target, **style)

    def record_history(self, run: str, history, gare=None, *, policies: bool = True, **style) -> None:
        """Log an already computed ``Result.history`` (e.g. returned by an ensemble worker)."""
        self.recorder.record_history(run, history, gare, policies=policies, **style)

    def set_blueprint(self, blueprint) -> None:
        """Set what the figure's recording shows on first open.

        ``blueprint(layout)`` is a function of the recording's :class:`lqgame.recording.Layout`,
        called when the recording closes (see :meth:`lqgame.recording.Recorder.set_blueprint`).
        """
        self.recorder.set_blueprint(blueprint)

    def solve(
        self,
        game,
        run: str,
        *,
        gare=None,
        policies: bool | str = True,
        label=None,
        color=None,
        width=None,
        **options,
    ):
        """``lqgame.solve(game, **options)`` with every iterate logged as the run ``run``.

        ``game`` is an :class:`lqgame.LQGame` or the name of a bundled example.
        For a bundled example with hashable options, the result is shared by
        every figure of this driver run that asks for the same run (each figure
        still logs it to its own recording): the ``ill_conditioned`` natural-
        gradient run, for instance, is computed once for C1, C3 and C9.
        The run is drawn in the colour of its algorithm (``leader`` and ``update``
        of ``options``, :func:`lqgame.palette.algorithm`); ``label``, ``color`` and
        ``width`` as for :meth:`observer`.
        Exceptions propagate (nothing is cached then).
        """
        from lqgame import examples, solve

        defaults = inspect.signature(solve).parameters
        leader = options.get("leader", defaults["leader"].default)
        update = options.get("update", defaults["update"].default)
        style = {
            "algorithm": palette.algorithm(leader, update),
            "label": label,
            "color": color,
            "width": width,
        }
        key = None
        if isinstance(game, str):
            try:
                key = (game, tuple(sorted(options.items())))
                hash(key)
            except TypeError:
                key = None
            game = examples.load(game)
        if key is not None and key in self._cache:
            result = self._cache[key]
            self.record_history(run, result.history, gare, policies=policies, **style)
            return result
        obs = self.observer(run, gare, policies=policies, **style)
        try:
            result = solve(game, callback=obs, **options)
        finally:
            obs.close()
        if key is not None:
            self._cache[key] = result
        return result

    # ------------------------------------------------------------ progress
    def log(self, message: str) -> None:
        """A progress line ``[<id>] message`` on standard error."""
        self._echo(f"[{self.id}] {message}")
