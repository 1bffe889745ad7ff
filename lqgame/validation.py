"""Validation of the options every entry point takes: one rule per kind of option.

:func:`lqgame.solve`, :func:`lqgame.modelfree.solve`, :func:`lqgame.random_game`,
:func:`lqgame.best_response` and the hypothesis strategies all check their options
here, so a value is accepted or refused the same way everywhere, with the same
message: the argument's name, what was expected and what was found. Each rule
returns the value normalized (a Python ``float`` or ``int``) or raises
:class:`~lqgame.errors.InvalidOptionError`.

Numbers may be Python or NumPy scalars (``numpy.float64(1e-8)`` is a valid ``tol``);
booleans are refused where a number is expected (``True`` is not a tolerance).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from .errors import InvalidOptionError

__all__ = [
    "choice",
    "positive_number",
    "nonnegative_number",
    "positive_integer",
    "nonnegative_integer",
    "open_interval",
    "boolean",
    "optional_boolean",
    "seed",
    "callback",
    "instance",
    "one_of_or_number",
    "non_real_entry",
    "describe",
    "real_matrix",
]


def _is_real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _is_integer(value: Any) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))


def non_real_entry(value: Any, index: tuple[int, ...] = ()) -> tuple[tuple[int, ...], Any] | None:
    """The first entry of a nested sequence or array that is not a real number, with its index.

    ``numpy.asarray([[0.5, True]])`` reads ``True`` as ``1.0`` and ``numpy.asarray([[1, "2"]])`` makes
    strings of both, so a matrix is checked entry by entry before it is converted: booleans, strings,
    ``None`` and complex numbers are not real numbers here. ``None`` when every entry is real.

    Examples
    --------
    >>> non_real_entry([[0.5, True], [0, 0.5]])
    ((0, 1), True)
    >>> non_real_entry(np.eye(2)) is None
    True
    """
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "iuf":
            return None
        if value.dtype.kind != "O":
            return (index + (0,) * value.ndim, value.flat[0]) if value.size else None
        for i in np.ndindex(value.shape):
            found = non_real_entry(value[i], index + i)
            if found is not None:
                return found
        return None
    if isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            if type(v) is float or type(v) is int:  # the common case, without a call
                continue
            found = non_real_entry(v, index + (i,))
            if found is not None:
                return found
        return None
    return None if _is_real(value) else (index, value)


def describe(value: Any) -> str:
    """``value`` as a message names what was found: ``True (a boolean)``, ``'x' (a string)``, ..."""
    kinds = ((bool, np.bool_), "a boolean"), (str, "a string"), (type(None), "null"), (complex, "complex")
    for types, word in kinds:
        if isinstance(value, types):
            return f"{value!r} ({word})"
    return f"{value!r} ({type(value).__name__})"


def real_matrix(name: str, value: Any, shape: tuple[int, int], what: str) -> np.ndarray:
    """``value`` as a finite float array of ``shape``, or :class:`InvalidOptionError` naming ``name``.

    ``what`` says what the argument is (``"player 1's policy K"``), for the message: the argument,
    what was expected (``what`` of ``shape``, finite real entries) and what was found.

    Examples
    --------
    >>> real_matrix("K", [[0.5, 0.1]], (1, 2), "player 1's policy").shape
    (1, 2)
    """
    hidden = non_real_entry(value)
    if hidden is not None:
        raise InvalidOptionError(
            f"{name}: expected {what}, real numbers of shape {shape}; found {describe(hidden[1])}"
            + (f" at index {hidden[0]}" if hidden[0] else "")
        )
    try:
        M = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidOptionError(
            f"{name}: expected {what}, an array of shape {shape}; found {type(value).__name__}"
        ) from None
    if M.shape != shape:
        raise InvalidOptionError(f"{name}: expected {what} of shape {shape}; found shape {M.shape}")
    if not np.all(np.isfinite(M)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(M))[0])
        raise InvalidOptionError(f"{name}: expected finite entries in {what}; found {M[bad]} at index {bad}")
    return M


def _expected(name: str, what: str, value: Any) -> InvalidOptionError:
    return InvalidOptionError(f"{name}: expected {what}; found {value!r}")


def choice(name: str, value: Any, choices: Iterable[str]) -> str:
    """``value`` if it is one of ``choices``.

    Examples
    --------
    >>> choice("leader", "K", ("L", "K"))
    'K'
    """
    choices = tuple(choices)
    if isinstance(value, str) and value in choices:
        return value
    listed = " or ".join(repr(c) for c in choices) if len(choices) <= 2 else "one of " + ", ".join(choices)
    raise _expected(name, listed, value)


def positive_number(name: str, value: Any) -> float:
    """``value`` as a float if it is a finite real number ``> 0``.

    Examples
    --------
    >>> positive_number("tol", np.float64(1e-8))
    1e-08
    """
    if not (_is_real(value) and math.isfinite(value) and value > 0):
        raise _expected(name, "a positive finite number", value)
    return float(value)


def nonnegative_number(name: str, value: Any) -> float:
    """``value`` as a float if it is a finite real number ``>= 0``."""
    if not (_is_real(value) and math.isfinite(value) and value >= 0):
        raise _expected(name, "a non-negative finite number", value)
    return float(value)


def open_interval(
    name: str, value: Any, low: float, high: float, *, closed_high: bool = False, why: str = ""
) -> float:
    """``value`` as a float if ``low < value < high`` (``<= high`` with ``closed_high``)."""
    inside = (
        _is_real(value)
        and math.isfinite(value)
        and low < value
        and (value <= high if closed_high else value < high)
    )
    if not inside:
        bracket = "]" if closed_high else ")"
        raise _expected(name, f"a number in ({low:g}, {high:g}{bracket}{why}", value)
    return float(value)


def positive_integer(name: str, value: Any) -> int:
    """``value`` as an int if it is an integer ``>= 1`` (a NumPy integer too)."""
    if not (_is_integer(value) and value >= 1):
        raise _expected(name, "a positive integer", value)
    return int(value)


def nonnegative_integer(name: str, value: Any) -> int:
    """``value`` as an int if it is an integer ``>= 0``."""
    if not (_is_integer(value) and value >= 0):
        raise _expected(name, "a non-negative integer", value)
    return int(value)


def boolean(name: str, value: Any) -> bool:
    """``value`` if it is ``True`` or ``False``."""
    if value is True or value is False:
        return value
    raise _expected(name, "True or False", value)


def optional_boolean(name: str, value: Any) -> bool | None:
    """``value`` if it is ``None``, ``True`` or ``False``."""
    if value is None or value is True or value is False:
        return value
    raise _expected(name, "None, True or False", value)


def seed(name: str, value: Any, *, generator: bool = False) -> int | np.random.Generator:
    """A non-negative integer seed (or, with ``generator``, a ``numpy.random.Generator``)."""
    if generator and isinstance(value, np.random.Generator):
        return value
    if not (_is_integer(value) and value >= 0):
        what = "a non-negative integer or a numpy Generator" if generator else "a non-negative integer"
        raise _expected(name, what, value)
    return int(value)


def callback(name: str, value: Any) -> Callable | None:
    """``value`` if it is ``None`` or callable."""
    if value is not None and not callable(value):
        raise InvalidOptionError(f"{name}: expected a callable; found {type(value).__name__}")
    return value


def instance(name: str, value: Any, cls: type, what: str):
    """``value`` if it is an instance of ``cls`` (``what`` names the type in the message)."""
    if not isinstance(value, cls):
        raise InvalidOptionError(f"{name}: expected {what}; found {type(value).__name__}")
    return value


def one_of_or_number(name: str, value: Any, words: Iterable[str]) -> str | float:
    """One of the strings ``words``, or a positive finite number."""
    words = tuple(words)
    if isinstance(value, str):
        if value in words:
            return value
    elif _is_real(value) and math.isfinite(value) and value > 0:
        return float(value)
    listed = ", ".join(repr(w) for w in words)
    raise _expected(name, f"a positive finite number or {listed}", value)
