"""Files the command writes: their paths checked before any work, and written whole or not at all.

An output path (``--record FILE.rrd``, ``export NAME FILE``) is refused with exit 2 before the
command reads its input or computes anything when it is an existing directory, when its folder
does not exist (the command creates no folders) or cannot be written, and (``export``, without
``--force``) when the file exists. A file is written to a temporary beside it and renamed into
place, so a failure leaves nothing half written.
"""

from __future__ import annotations

import os
import tempfile

from ..errors import InvalidOptionError

__all__ = ["check_output_path", "write_text_file"]


def check_output_path(flag: str, path: str, *, replace: bool = True) -> None:
    """Refuse ``path`` as a file to write, naming ``flag``, unless it can be created or replaced.

    Parameters
    ----------
    flag : str
        How the message names the option (``"--record"``, ``"export FILE"``).
    path : str
        The path the user gave.
    replace : bool
        Whether an existing file may be replaced.

    Raises
    ------
    InvalidOptionError
        ``path`` is a directory, its folder is missing or not writable, or (``replace=False``) it exists.
    """
    if os.path.isdir(path):
        raise InvalidOptionError(f"{flag}: {path!r} is a directory; expected the path of a file to write")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise InvalidOptionError(
            f"{flag}: the folder {os.path.dirname(path) or folder!r} of {path!r} does not exist "
            "(lqgame creates no folders)"
        )
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InvalidOptionError(f"{flag}: cannot write in the folder of {path!r} (permission denied)")
    if os.path.exists(path) and not replace:
        raise InvalidOptionError(f"{flag}: {path!r} exists; give --force to replace it")


def write_text_file(flag: str, path: str, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary in its folder, renamed into place when complete.

    Parameters
    ----------
    flag : str
        How an error names the option.
    path : str
        The file.
    text : str
        Its content (UTF-8).

    Raises
    ------
    InvalidOptionError
        The file could not be written (the temporary is removed).
    """
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".lqgame-", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except OSError as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise InvalidOptionError(f"{flag}: cannot write {path!r} ({exc.strerror or exc})") from None
