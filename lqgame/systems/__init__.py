"""Benchmark plants for H-infinity synthesis: the 37 systems of controlgym 1.0.0.

Each system is a continuous-time plant from COMPleib (F. Leibfritz) as controlgym ships it,

    dx/dt = A x + Bw w + Bu u,    z = C1 x + D11 w + D12 u,    y = C2 x + D21 w,

with ``w`` the disturbance, ``u`` the control and ``y`` the measurement (controlgym calls the
inputs ``B1`` and ``B2`` and the measurement matrix ``C``; COMPleib has no ``D22``: it is zero).
:func:`load` returns it sampled by a zero-order hold at ``dt`` seconds (default 0.1 s, as
controlgym does), :func:`load_continuous` as stored, both as a :class:`lqgame.hinf.Plant` (the one
plant type of lqgame). The data are package files converted once from controlgym's wheel
(``tools/convert_systems.py``); provenance and licences are in this folder's ``PROVENANCE.md``,
the per-system table in ``docs/systems.md``.

>>> from lqgame import systems
>>> len(systems.names())
37
>>> sys = systems.load("ac1")
>>> sys.n, sys.m_w, sys.m_u, sys.p, sys.p_y, sys.dt
(5, 3, 3, 2, 3, 0.1)
"""

from __future__ import annotations

import functools
import json
import math
import numbers
from importlib import resources

import numpy as np
import scipy.linalg as sla

from ..errors import InvalidOptionError
from ..hinf.plant import Plant
from ..linalg import readonly

__all__ = ["DEFAULT_DT", "load", "load_continuous", "names", "zero_order_hold"]

#: controlgym's sampling period (its ``sample_time`` default), seconds
DEFAULT_DT = 0.1

_MATRICES = ("A", "Bw", "Bu", "C1", "D11", "D12", "C2", "D21")


def _data():
    return resources.files(__name__) / "data"


@functools.cache
def _manifest() -> dict:
    return json.loads((_data() / "manifest.json").read_text(encoding="utf-8"))


def names() -> tuple[str, ...]:
    """The systems' names, in controlgym's order (``toy``, then ``ac1`` ... ``umv``)."""
    return tuple(_manifest()["order"])


def _check_name(name: object) -> str:
    if not isinstance(name, str) or name not in _manifest()["systems"]:
        raise InvalidOptionError(f"lqgame.systems: no system {name!r}; expected one of {', '.join(names())}")
    return name


def _check_dt(dt: object) -> float:
    if isinstance(dt, bool) or not isinstance(dt, numbers.Real) or not (math.isfinite(dt) and dt > 0):
        raise InvalidOptionError(
            f"lqgame.systems.load: dt: expected a finite sampling period > 0 (seconds); found {dt!r}"
        )
    return float(dt)


@functools.cache
def _continuous_arrays(name: str) -> dict[str, np.ndarray]:
    with resources.as_file(_data() / f"{name}.npz") as path, np.load(path, allow_pickle=False) as npz:
        return {k: readonly(np.asarray(npz[k], dtype=np.float64)) for k in _MATRICES}


def _source(name: str) -> str:
    entry, src = _manifest()["systems"][name], _manifest()["source"]
    return (
        f"COMPleib {entry['compleib']} as {src['package']} {src['version']} ships it ({entry['source_file']})"
    )


def load_continuous(name: str) -> Plant:
    """The continuous-time system ``name`` as stored (``dt = 0.0``; the synthesis refuses it).

    Raises
    ------
    InvalidOptionError
        If ``name`` is not one of :func:`names`.
    """
    name = _check_name(name)
    return Plant(**_continuous_arrays(name), dt=0.0, name=name, source=_source(name) + ", continuous time")


def zero_order_hold(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Sample ``dx/dt = A x + B v`` with ``v`` held constant over each period ``dt``.

    Returns ``(Ad, Bd)`` with ``Ad = e^(A dt)`` and ``Bd = (int_0^dt e^(A s) ds) B``, read off
    the exponential of the block matrix (Van Loan)

        expm(dt [[A, B], [0, 0]]) = [[Ad, Bd], [0, I]],

    which is also how ``scipy.signal.cont2discrete(..., method="zoh")`` computes them, and so
    controlgym. In exact arithmetic each column block of ``B`` is sampled independently of the
    others; in floating point the bits depend on the whole block, so :func:`load` samples
    ``[Bw, Bu]`` together, in controlgym's order, and reproduces its numbers exactly.

    Examples
    --------
    >>> import numpy as np
    >>> Ad, Bd = zero_order_hold(np.array([[-1.0]]), np.array([[1.0]]), 0.5)
    >>> bool(np.isclose(Ad[0, 0], np.exp(-0.5)) and np.isclose(Bd[0, 0], 1 - np.exp(-0.5)))
    True
    """
    n, m = B.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n] = A
    block[:n, n:] = B
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow shows as inf entries; callers check
        E = sla.expm(dt * block)
    return E[:n, :n], E[:n, n:]


@functools.lru_cache(maxsize=64)
def _sampled(name: str, dt: float) -> Plant:
    c = _continuous_arrays(name)
    m_w = c["Bw"].shape[1]
    Ad, Bd = zero_order_hold(c["A"], np.hstack([c["Bw"], c["Bu"]]), dt)
    if not (np.all(np.isfinite(Ad)) and np.all(np.isfinite(Bd))):
        raise InvalidOptionError(
            f"lqgame.systems.load: dt: the zero-order hold of {name} at dt = {dt!r} s overflows; "
            "use a smaller dt"
        )
    return Plant(
        A=Ad, Bw=Bd[:, :m_w], Bu=Bd[:, m_w:], C1=c["C1"], D12=c["D12"], D11=c["D11"], C2=c["C2"],
        D21=c["D21"], dt=dt, name=name, source=_source(name) + f", zero-order hold at dt = {dt:g} s",
    )  # fmt: skip


def load(name: str, dt: float = DEFAULT_DT) -> Plant:
    """The system ``name`` sampled by a zero-order hold at ``dt`` seconds.

    ``[Ad, Bwd, Bud]`` come from one :func:`zero_order_hold` of ``(A, [Bw, Bu])`` (the
    disturbance is held over the period like the control, as in controlgym); ``C1``, ``D11``,
    ``D12``, ``C2`` and ``D21`` are unchanged by the hold (``D22 = 0``).

    Parameters
    ----------
    name : str
        One of :func:`names`.
    dt : float, optional
        Sampling period in seconds, finite and positive; default 0.1 s (controlgym's).

    Raises
    ------
    InvalidOptionError
        If ``name`` is unknown (the message lists the names), or ``dt`` is not a finite
        positive number, or the hold overflows at that ``dt``.
    """
    return _sampled(_check_name(name), _check_dt(dt))
