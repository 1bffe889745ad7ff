"""How the ``lqgame`` command ends: exit codes, the one-line failure, and the writing of a line."""

from __future__ import annotations

from ..errors import LQGameError

__all__ = [
    "EXIT_OK", "EXIT_NOT_CONVERGED", "EXIT_INVALID_INPUT", "EXIT_ASSUMPTION", "EXIT_INTERNAL",
    "EXIT_INTERRUPTED", "EXIT_BROKEN_PIPE", "Failure", "exit_code", "one_line", "write",
]  # fmt: skip

EXIT_OK = 0
EXIT_NOT_CONVERGED = 1
EXIT_INVALID_INPUT = 2
EXIT_ASSUMPTION = 3
EXIT_INTERNAL = 4
EXIT_INTERRUPTED = 130
#: conventional status of a process whose output pipe closed (128 + SIGPIPE)
EXIT_BROKEN_PIPE = 141


def write(stream, text: str) -> None:
    stream.write(text)
    if not text.endswith("\n"):
        stream.write("\n")
    stream.flush()


def one_line(message: str) -> str:
    return " ".join(str(message).split())


class Failure(Exception):
    """A failure to report: exit code, error kind, message, and extra JSON members."""

    def __init__(self, code: int, kind: str, message: str, extra: dict | None = None):
        super().__init__(message)
        self.code, self.kind, self.message, self.extra = code, kind, one_line(message), extra or {}


def exit_code(exc: LQGameError) -> int:
    return EXIT_INVALID_INPUT if exc.kind == "invalid-input" else EXIT_ASSUMPTION
