"""Outputs that an interruption cannot corrupt: temporaries beside the target, renamed into place.

Every file the replication writes is first written whole to a temporary in the target's own
folder, named ``.<name>.<pid>.<8 hex digits>.tmp`` (hidden, and never matching the
``*.json``, ``*.png`` or ``*.rrd`` globs that read the outputs), then moved over the target
with ``os.replace``, which POSIX makes atomic: any reader, and any later run, finds either the
previous file or the complete new one, never a part. ``os.replace`` cannot cross file systems,
hence the same folder.

**Durability.** A rename is atomic for processes (Ctrl-C, ``kill -9``, a killed container: the
kernel and its page cache survive), but after a power cut or a kernel crash a file system may
show the rename without the data it names (a zero-length file on XFS, on ext4 mounted without
``auto_da_alloc``). The replication's outputs take minutes to recompute and are committed, so
:meth:`Staging.commit` and :func:`write_text` ``fsync`` each file before its rename and each
folder after it (a few milliseconds per file, against seconds of computing per figure).

**The files of one figure.** A claim's results file, figure and recording are staged as
temporaries and renamed one after the other by :meth:`Staging.commit`, with ``SIGINT`` and
``SIGTERM`` held back until the last rename is done; only a ``SIGKILL`` or a crash can fall in
that window of a few system calls and leave a figure's files from two runs.

**Stale temporaries.** A run killed with ``SIGKILL`` cannot remove its temporaries. The next
run holds :func:`exclusive` on the output folder, so no other run is writing there, and
:func:`remove_stale` deletes every temporary of that form it finds.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import signal
import threading
import uuid
from pathlib import Path

__all__ = [
    "TEMPORARY",
    "FolderBusy",
    "Staging",
    "exclusive",
    "remove_stale",
    "replacing",
    "temporary",
    "write_text",
]

#: the name of a temporary (of this module or of lqgame.recording.Recorder, which uses the same form)
TEMPORARY = re.compile(r"^\..+\.\d+\.[0-9a-f]{8}\.tmp$")


class FolderBusy(RuntimeError):
    """Another run holds the output folder (:func:`exclusive`)."""


def temporary(path: str | Path) -> Path:
    """A fresh temporary name beside ``path``: ``<folder>/.<name>.<pid>.<8 hex digits>.tmp``."""
    path = Path(path)
    return path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")


def _fsync_file(path: Path) -> None:
    """Flush the file ``path`` to the disk (before a rename makes it the target)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(folder: Path) -> None:
    """Make the renames in ``folder`` durable (a no-op where folders cannot be opened, e.g. Windows)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:  # some file systems refuse fsync on a folder; the rename is still atomic
        pass
    finally:
        os.close(fd)


def _unlink(path: Path) -> None:
    """Delete ``path`` if it is there."""
    with contextlib.suppress(FileNotFoundError):
        path.unlink()


@contextlib.contextmanager
def replacing(path: str | Path):
    """Yield a temporary beside ``path``; when the block succeeds, ``fsync`` it and rename it to ``path``.

    If the block raises (an interrupt included) the temporary is deleted and ``path`` is left
    as it was.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> target = Path(tempfile.mkdtemp()) / "x.txt"
    >>> with replacing(target) as tmp:
    ...     _ = tmp.write_text("complete")
    >>> target.read_text(), [p.name for p in target.parent.iterdir()]
    ('complete', ['x.txt'])
    """
    path = Path(path)
    tmp = temporary(path)
    try:
        yield tmp
        _fsync_file(tmp)
        os.replace(tmp, path)
    except BaseException:
        _unlink(tmp)
        raise
    _fsync_dir(path.parent)


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` through :func:`replacing`; on any error the old file stays."""
    with replacing(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


@contextlib.contextmanager
def _signals_held():
    """Hold back ``SIGINT`` and ``SIGTERM`` (delivered when the block ends) in the main thread.

    The Python handler of a signal runs in the main thread whichever thread the kernel picks,
    so swapping the handlers, rather than masking the signal in one thread, is what keeps a
    Ctrl-C out of the block. Elsewhere (a worker thread) the block runs unprotected.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    held = (signal.SIGINT, signal.SIGTERM)
    previous = {s: signal.signal(s, lambda signum, frame: caught.append(signum)) for s in held}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, signal.SIG_DFL if handler is None else handler)
        for s in dict.fromkeys(caught):
            signal.raise_signal(s)


class Staging:
    """The files of one figure, written to temporaries and renamed into place together.

    :meth:`stage` names a temporary for each target; the caller writes it (or has a worker
    process write it). :meth:`commit` renames them all, in the order they were staged;
    :meth:`discard` deletes them (a failed or interrupted figure leaves the previous files).
    """

    def __init__(self) -> None:
        self._pairs: list[tuple[Path, Path]] = []  # (temporary, target)

    def stage(self, target: str | Path) -> Path:
        """A temporary for ``target`` (renamed to it by :meth:`commit`)."""
        tmp = temporary(target)
        self._pairs.append((tmp, Path(target)))
        return tmp

    @property
    def targets(self) -> tuple[Path, ...]:
        """The files this staging writes, in the order they were staged."""
        return tuple(target for _, target in self._pairs)

    def commit(self) -> None:
        """``fsync`` every temporary, rename each over its target, then ``fsync`` their folders.

        Raises ``FileNotFoundError`` (renaming nothing) if a staged file was never written.
        """
        for tmp, _ in self._pairs:
            _fsync_file(tmp)
        with _signals_held():
            for tmp, target in self._pairs:
                os.replace(tmp, target)
        pairs, self._pairs = self._pairs, []
        for folder in dict.fromkeys(target.parent for _, target in pairs):
            _fsync_dir(folder)

    def discard(self) -> None:
        """Delete the temporaries written so far (idempotent)."""
        for tmp, _ in self._pairs:
            _unlink(tmp)
        self._pairs = []


def remove_stale(*folders: str | Path) -> list[Path]:
    """Delete every temporary (:data:`TEMPORARY`) in ``folders``; return what was deleted.

    Call it only while holding :func:`exclusive` on the output folder: then no other run is
    writing and every temporary there is left over from a run that was killed.
    """
    removed = []
    for folder in map(Path, folders):
        if not folder.is_dir():
            continue
        for p in sorted(folder.iterdir()):
            if TEMPORARY.match(p.name) and p.is_file():
                _unlink(p)
                removed.append(p)
    return removed


@contextlib.contextmanager
def exclusive(folder: str | Path):
    """Hold an exclusive lock on ``folder`` for the block; raise :class:`FolderBusy` if a run holds it.

    An advisory ``flock`` on the folder itself (no lock file to leave behind): the kernel
    releases it when the process ends, however it ends. The descriptor is not inherited by
    the worker processes (they start from a forkserver), so a killed driver's lock dies
    with it. Where ``flock`` is not available the block runs without the lock.
    """
    folder = Path(folder)
    try:
        import fcntl
    except ImportError:  # not POSIX
        yield
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise FolderBusy(
                    f"another run is writing into {folder} (it holds the folder's lock); "
                    "wait for it to finish or stop it"
                ) from None
            # a file system without flock (errno ENOLCK, EINVAL, ...): go on unlocked
        yield
    finally:
        os.close(fd)
