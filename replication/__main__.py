"""The replication driver: ``python -m replication [options]`` (``make replicate``).

For every selected claim module (``replication/claims/cNN_*.py``) it opens the
figure's Rerun recording, calls ``compute(ctx)``, writes ``results/<ID>.json``,
reads it back and draws the figure from those numbers only (``plot``), then
writes ``results/SUMMARY.md`` from every results file present (the
documentation's replication page includes it; no generator writes into the
README). ``--check`` recomputes into a scratch folder and compares with the
committed results within each module's tolerances (``make check-results``).

Options
-------
--only ID ...     figures or claims to run (``C3``, ``C1-C2`` or ``C2``); default all
--quick           small ensembles and budgets, into a scratch folder (never the committed outputs)
--out DIR         output root (default: the repository; with --quick: <tmp>/lqgame-replication-quick)
--workers N       local worker processes for ensembles (default: CPU count; 1 = in-process)
--dask ADDRESS    run ensembles on a Dask scheduler instead (extra lqgame[dask]; docs: cluster.md)
--dask-timeout S  seconds to wait for the scheduler and for a worker (default 60)
--check           recompute and compare with the committed results/
--list            list the claim modules and exit
--traceback       show the traceback when a claim fails

On x86-64 the driver runs with its floating-point kernels pinned (``replication/kernels.py``):
the same numbers on every x86-64 machine; ``LQGAME_NATIVE_KERNELS=1`` keeps the machine's own.
"""

from __future__ import annotations

if __name__ == "__main__":  # before NumPy loads OpenBLAS: the kernels are chosen when a process starts
    from replication.kernels import reexec_pinned

    reexec_pinned()

import argparse
import concurrent.futures as cf
import os
import signal
import sys
import tempfile
import time
import traceback
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType

from lqgame.sweep import DEFAULT_TIMEOUT, ClusterError, ClusterWarning

# the package's __init__ has pinned the BLAS threads and switched Rerun's analytics off
from . import atomic, kernels
from . import paths as paths_mod
from .claims import draw, load_all, select
from .context import Context
from .executor import Ensemble
from .results import compare, read, summary_markdown, to_json


def _echo(msg: str) -> None:
    """A progress line on standard error."""
    print(msg, file=sys.stderr, flush=True)


def _parser() -> argparse.ArgumentParser:
    """The command line of ``python -m replication`` (the options of the module docstring)."""
    p = argparse.ArgumentParser(
        prog="python -m replication",
        description=__doc__.split("\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--only", nargs="+", metavar="ID", help="figures or claims to run (e.g. C3, C1-C2, C2)")
    p.add_argument("--quick", action="store_true", help="small ensembles, into a scratch folder")
    p.add_argument("--out", metavar="DIR", help="output root (default: the repository root)")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (1 = in-process)")
    p.add_argument("--dask", metavar="ADDRESS", help="Dask scheduler address for ensembles")
    p.add_argument(
        "--dask-timeout",
        type=float,
        default=DEFAULT_TIMEOUT,
        metavar="S",
        help=f"seconds to wait for the scheduler and for a worker (default {DEFAULT_TIMEOUT:g})",
    )
    p.add_argument("--check", action="store_true", help="recompute and compare with the committed results/")
    p.add_argument("--list", action="store_true", help="list the claim modules and exit")
    p.add_argument("--traceback", action="store_true", help="show tracebacks of failing claims")
    return p


#: for tests: ``LQGAME_REPLICATION_PAUSE=<ID>:<point>`` makes the driver print ``[<ID>] paused at <point>``
#: on standard error and sleep there (up to 10 minutes), so that a test can interrupt it at a known
#: point: ``recording`` (``compute`` has returned, the recording is still being written),
#: ``staged`` (the figure's three files are complete temporaries, none renamed yet) or
#: ``committed`` (the three files and ``SUMMARY.md`` are in place)
PAUSE_ENV = "LQGAME_REPLICATION_PAUSE"


def _pause(figure_id: str, point: str) -> None:
    """Sleep at ``point`` of ``figure_id`` when the environment asks for it (the interruption tests)."""
    if os.environ.get(PAUSE_ENV) == f"{figure_id}:{point}":
        _echo(f"[{figure_id}] paused at {point} ({PAUSE_ENV})")
        time.sleep(600)


@dataclass
class _Figure:
    """One figure on its way: its staged files and the future of its drawing."""

    mod: ModuleType
    staging: atomic.Staging = field(default_factory=atomic.Staging)
    t0: float = field(default_factory=time.perf_counter)
    results: Path | None = None  # the staged results file
    drawing: cf.Future | None = None


def run_claims(modules, paths, *, quick: bool, ensemble: Ensemble, show_traceback: bool = False) -> list[str]:
    """Compute, write and plot each module's figure into ``paths``; return the failures.

    A figure's recording, results file and PNG are written to temporaries and renamed into
    place together with a new ``SUMMARY.md`` once the PNG is drawn (:func:`_commit`); a figure
    that fails, or a run that is interrupted, leaves the previous files. The run holds the
    output folder's lock (:func:`replication.atomic.exclusive`) and first deletes the
    temporaries of earlier runs that were killed.
    """
    paths.make()
    failures: list[str] = []
    pending: list[_Figure] = []  # computing, or computed with the figure being drawn
    cache: dict = {}  # runs shared between figures (Context.solve)
    with atomic.exclusive(paths.results):
        removed = atomic.remove_stale(paths.figures, paths.results, paths.recordings)
        if removed:
            _echo(f"replication: deleted {len(removed)} temporary file(s) left by an interrupted run")
        write_summary(paths)  # agrees with the results present, even after a run killed mid-rename
        try:
            for i, mod in enumerate(modules, 1):
                _echo(f"[{mod.ID}] ({i}/{len(modules)}) {mod.TITLE}")
                fig = _Figure(mod)
                pending.append(fig)
                try:
                    _compute(fig, paths, quick=quick, ensemble=ensemble, cache=cache)
                except Exception as exc:  # reported; the other figures still run, the exit code says it
                    failures.append(_failed(fig, pending, None, exc, show_traceback))
                failures += _commit_drawn(pending, paths, wait=False, show_traceback=show_traceback)
            failures += _commit_drawn(pending, paths, wait=True, show_traceback=show_traceback)
        except BaseException:  # Ctrl-C, SIGTERM: the unfinished figures leave nothing behind
            _discard(pending)
            raise
    return failures


def _compute(fig: _Figure, paths, *, quick: bool, ensemble: Ensemble, cache: dict) -> None:
    """Run ``compute`` into a staged recording, stage the results file, and start drawing the figure."""
    from lqgame.recording import Recorder

    mod = fig.mod
    with Recorder(  # discards the recording if compute raises
        fig.staging.stage(paths.recording(mod.ID)),
        application_id="lqgame-replication",
        recording_id=f"lqgame-{mod.ID}",
        title=f"{mod.ID}: {mod.TITLE}",
    ) as recorder:
        ctx = Context(
            mod.ID, quick=quick, paths=paths, recorder=recorder, ensemble=ensemble, echo=_echo, cache=cache
        )
        computed = mod.compute(ctx)
        _pause(mod.ID, "recording")
    if not isinstance(computed, dict):
        raise TypeError(f"compute() must return a dict; returned {type(computed).__name__}")
    results = {"id": mod.ID, "claims": list(mod.CLAIMS), "title": mod.TITLE, "quick": quick, **computed}
    text = to_json(results)  # refuses NaN/inf and non-JSON types before anything is written
    fig.results = fig.staging.stage(paths.result(mod.ID))
    fig.results.write_text(text, encoding="utf-8")
    # the figure is drawn from the file just written, never from live objects, on a worker
    # process while the next figure computes
    fig.drawing = ensemble.submit_local(
        draw, mod.__name__, str(fig.results), str(fig.staging.stage(paths.figure(mod.FIGURE)))
    )
    _echo(
        f"[{mod.ID}] computed in {time.perf_counter() - fig.t0:.1f} s -> {_rel(paths.result(mod.ID))}, "
        f"{_rel(paths.recording(mod.ID))}"
    )


def _commit_drawn(pending: list[_Figure], paths, *, wait: bool, show_traceback: bool) -> list[str]:
    """Put the figures whose drawing has finished (``wait``: all of them) in place; return the failures.

    A figure leaves ``pending`` only once its files are renamed or deleted, so that an
    interruption in between still finds its temporaries (:func:`_discard`).
    """
    failures = []
    for fig in [f for f in pending if f.drawing is not None and (wait or f.drawing.done())]:
        try:
            seconds = fig.drawing.result()
        except Exception as exc:  # the worker's error
            failures.append(_failed(fig, pending, "plot", exc, show_traceback))
            continue
        try:
            _commit(fig, paths)
        except Exception as exc:  # e.g. a full disk: nothing of this figure was renamed
            failures.append(_failed(fig, pending, "write", exc, show_traceback))
            continue
        pending.remove(fig)
        _echo(f"[{fig.mod.ID}] figure drawn in {seconds:.1f} s -> {_rel(paths.figure(fig.mod.FIGURE))}")
    return failures


_FAILED = {None: "FAILED", "plot": "FAILED to draw the figure", "write": "FAILED to write its files"}


def _failed(fig: _Figure, pending: list[_Figure], stage: str | None, exc, show_traceback: bool) -> str:
    """Delete a failed figure's temporaries (its previous files stay) and say so; return the failure."""
    fig.staging.discard()
    pending.remove(fig)
    _echo(f"[{fig.mod.ID}] {_FAILED[stage]}: {type(exc).__name__}: {exc}")
    if show_traceback:
        traceback.print_exception(exc)
    return f"{fig.mod.ID}: {stage + ': ' if stage else ''}{type(exc).__name__}: {exc}"


def _commit(fig: _Figure, paths) -> None:
    """Stage ``SUMMARY.md`` with the figure's new results, then rename the figure's four files into place.

    The renames follow one another with Ctrl-C and SIGTERM held back (:meth:`atomic.Staging.commit`).
    """
    _pause(fig.mod.ID, "staged")
    summary = fig.staging.stage(paths.summary)
    text = summary_markdown({**_present_results(paths), fig.mod.ID: read(fig.results)})
    summary.write_text(text, encoding="utf-8")
    fig.staging.commit()
    _pause(fig.mod.ID, "committed")


def _discard(pending: list[_Figure]) -> None:
    """Delete the temporaries of unfinished figures, after their drawing has stopped (at most 60 s)."""
    try:
        drawings = [f.drawing for f in pending if f.drawing is not None and not f.drawing.cancel()]
        cf.wait(drawings, timeout=60)  # a worker still drawing would write its PNG after the deletion
    finally:
        for fig in pending:
            fig.staging.discard()


def _rel(p: Path) -> str:
    """``p`` relative to the working folder where it lies below it, for progress lines."""
    try:
        return str(p.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(p)


class _Unreadable(ValueError):
    """A results file that is not JSON."""


def _present_results(paths) -> dict[str, dict]:
    """Every ``results/<ID>.json`` under ``paths``, by figure id.

    Raises
    ------
    _Unreadable
        A ``ValueError`` naming a file that is not JSON (e.g. cut short by an earlier version of
        the driver, which wrote in place).
    """
    out = {}
    for p in sorted(paths.results.glob("*.json")):
        try:
            out[p.stem] = read(p)
        except (ValueError, UnicodeDecodeError) as exc:
            raise _Unreadable(
                f"{_rel(p)}: expected a results file; found unreadable JSON ({exc}); "
                "restore it (git checkout) or delete it"
            ) from None
    return out


def write_summary(paths) -> Path:
    """``results/SUMMARY.md`` from every ``results/*.json`` under ``paths`` (rewritten only if it differs)."""
    text = summary_markdown(_present_results(paths))
    if not paths.summary.is_file() or paths.summary.read_text(encoding="utf-8") != text:
        atomic.write_text(paths.summary, text)
    return paths.summary


def check(modules, *, ensemble: Ensemble, show_traceback: bool = False) -> int:
    """Recompute into a scratch folder and compare with the committed results; 0 when they agree."""
    committed = paths_mod.committed()
    _echo(f"check-results: {kernels.describe()}")
    problems = []
    with tempfile.TemporaryDirectory(prefix="lqgame-check-") as tmp:
        fresh = paths_mod.Paths(Path(tmp))
        problems += run_claims(modules, fresh, quick=False, ensemble=ensemble, show_traceback=show_traceback)
        for mod in modules:
            path = committed.result(mod.ID)
            if not path.exists():
                problems.append(f"{mod.ID}: {_rel(path)} is not committed (run make replicate)")
                continue
            old = read(path)
            if old.get("quick"):
                problems.append(f"{mod.ID}: the committed results come from a --quick run")
            if not committed.figure(mod.FIGURE).exists():
                problems.append(f"{mod.ID}: {_rel(committed.figure(mod.FIGURE))} is missing")
            if fresh.result(mod.ID).exists():
                diffs = compare(old, read(fresh.result(mod.ID)), mod.TOLERANCES)
                problems += [f"{mod.ID}: {d}" for d in diffs]
                _echo(
                    f"[{mod.ID}] {'agrees with' if not diffs else 'DIFFERS from'} {_rel(path)}"
                    + ("" if not diffs else f" ({len(diffs)} differences)")
                )
    expected = summary_markdown(_present_results(committed))
    if not committed.summary.exists() or committed.summary.read_text(encoding="utf-8") != expected:
        problems.append(
            f"{_rel(committed.summary)} does not match the committed results (run make replicate)"
        )
    if problems:
        _echo("check-results: FAILED")
        for p in problems:
            _echo(f"  {p}")
        return 1
    _echo(f"check-results: {len(modules)} figure(s) agree with the committed results within their tolerances")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run the driver on ``argv``; return the exit code (0, 1 if a figure failed, 2 for bad options)."""
    args = _parser().parse_args(argv)
    try:
        modules = load_all()
        if args.list:
            for m in modules:
                print(f"{m.ID:8s} {m.FIGURE:45s} {m.TITLE}")
            return 0
        selected = select(modules, args.only)
        if args.check and (args.quick or args.out):
            raise ValueError("--check: recomputes at full size into a scratch folder; drop --quick and --out")
        paths = None if args.check else paths_mod.resolve(args.out, args.quick)
        ensemble = Ensemble(workers=args.workers, dask=args.dask, timeout=args.dask_timeout)
        if args.dask:
            _echo(f"replication: connecting to the Dask scheduler at {args.dask} ...")
            with warnings.catch_warnings(record=True) as caught:  # said once, in one line each
                warnings.simplefilter("always", ClusterWarning)
                ensemble.start()  # no worker, or not the client's software: say so now, not per figure
            for w in caught:
                _echo(f"replication: warning: {w.message}")
    except (ValueError, TypeError, ImportError, ClusterError) as exc:
        _echo(f"python -m replication: error: {exc}")
        return 2
    t0 = time.perf_counter()
    sigterm = signal.signal(signal.SIGTERM, _terminated)  # docker stop, kill: clean up as for Ctrl-C
    try:
        with ensemble:
            if args.check:
                return check(selected, ensemble=ensemble, show_traceback=args.traceback)
            _echo(
                f"replication: {len(selected)} figure(s) into {paths.root}"
                f"{' (quick)' if args.quick else ''}; ensembles on {ensemble.backend}; {kernels.describe()}"
            )
            failures = run_claims(
                selected, paths, quick=args.quick, ensemble=ensemble, show_traceback=args.traceback
            )
    except (atomic.FolderBusy, _Unreadable) as exc:
        _echo(f"python -m replication: error: {exc}")
        return 2
    except KeyboardInterrupt:
        _echo("replication: interrupted; figures not finished were discarded, the previous files are intact")
        return 130
    except _Terminated:
        _echo("replication: terminated; figures not finished were discarded, the previous files are intact")
        return 143
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL if sigterm is None else sigterm)
    summary = write_summary(paths)
    _echo(
        f"replication: {len(selected) - len(failures)}/{len(selected)} figure(s) in "
        f"{time.perf_counter() - t0:.1f} s; summary {_rel(summary)}"
    )
    if failures:
        _echo("replication: FAILED")
        for f in failures:
            _echo(f"  {f}")
        return 1
    return 0


class _Terminated(BaseException):
    """SIGTERM, raised where the driver is (a ``BaseException``: no ``except Exception`` swallows it)."""


def _terminated(signum, frame):
    """The SIGTERM handler: raise :class:`_Terminated` where the driver is."""
    raise _Terminated


if __name__ == "__main__":
    sys.exit(main())
