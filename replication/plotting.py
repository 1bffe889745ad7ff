"""Shared matplotlib style for the figures (headless, Agg), and one helper per kind of panel.

A figure module calls :func:`figure` for a styled ``(fig, axes)`` pair and
:func:`save` to write it; colours and line styles of the algorithms come from
:data:`STYLE` so that every figure draws the same algorithm the same way, in the colours of
:mod:`lqgame.palette` that the Rerun recordings use too. Everything else a figure colours
comes from :data:`lqgame.palette.HUES`, :data:`INK`, :data:`GREY` or :data:`SEQUENTIAL`: no
claim module names a colour of its own.

The panels the claims draw again and again have one helper each: a series of one algorithm
with markers only where it has few points (:func:`series`), values at a rounding floor masked
from a log axis (:func:`above`), the iteration axis that is linear to 10 and logarithmic beyond
(:func:`iteration_axis`), a log error axis down to a floor (:func:`error_axis`), the grey band
of values within rounding of zero (:func:`rounding_band`), a predicted linear rate
(:func:`slope`), a legend entry without data (:func:`proxy`) and a boxed note (:func:`note`).
PNG metadata carry no date, so figures repeat byte for byte on one machine.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from lqgame import palette

from .atomic import replacing

__all__ = [
    "STYLE",
    "INK",
    "GREY",
    "SEQUENTIAL",
    "figure",
    "save",
    "band",
    "note",
    "unit_circle",
    "above",
    "series",
    "iteration_axis",
    "error_axis",
    "rounding_band",
    "slope",
    "proxy",
    "short",
    "plt",
]

RC = {
    "figure.dpi": 110,
    "savefig.dpi": 110,
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.5,
    "axes.spines.top": False,
    "axes.spines.right": False,
}

_C = palette.COLORS

#: black: predictions, references, thresholds and failure marks (:data:`lqgame.palette.INK`)
INK = palette.INK
#: the figures' neutral tones (matplotlib grey levels: "0" is black, "1" white), by what they draw
GREY = {
    "annotation": "0.3",  # text on the axes, legend entries of colour-mapped points, a neutral baseline
    "marker": "0.4",  # lines that mark a particular step or a zero, a measured reference
    "guide": "0.5",  # identity lines, the unit circle, a default setting
    "failed": "0.55",  # bars of a category that fails
    "excluded": "0.6",  # bars of a category outside the claim
    "box": "0.7",  # the edge of a note's box
    "undecided": "0.8",  # bars of a category rounding cannot decide
    "rounding": "0.85",  # the band of values within rounding of zero
}
#: the colour map of quantities ordered by a number (an iteration, a step size)
SEQUENTIAL = "viridis"
#: the paper under a note's text
PAPER = "white"
#: series with fewer points than this carry markers (:func:`series`); longer ones would be a smear
FEW_POINTS = 15
#: where the iteration axis turns from linear to logarithmic (:func:`iteration_axis`)
LINEAR_TO = 10

#: one colour / marker / line style per algorithm, used by every figure; the colours come from
#: lqgame.palette, which the Rerun recordings use too (tests/replication/test_palette.py compares them)
STYLE = {
    "natural-gradient": dict(
        color=_C["natural-gradient"], marker="o", ls="-", label="natural gradient (Alg. 1)"
    ),
    "quasi-newton": dict(color=_C["quasi-newton"], marker="s", ls="-", label="quasi-Newton (Alg. 2)"),
    "gradient": dict(color=_C["gradient"], marker="^", ls="-", label="plain gradient (baseline)"),
    "gradient-appendix-b": dict(
        color=_C["gradient-appendix-b"], marker="v", ls="--", label="gradient, Appendix B step (ERRATA 12)"
    ),
    "projected-gradient": dict(
        color=_C["projected-gradient"], marker="v", ls="--", label="projected nested gradient (Zhang et al.)"
    ),
    "K-natural-gradient": dict(
        color=_C["K-natural-gradient"], marker="D", ls="-", label="natural gradient, K leads (Alg. 3)"
    ),
    "K-quasi-newton": dict(color=_C["K-quasi-newton"], marker="P", ls="-", label="quasi-Newton, K leads"),
    "model-free": dict(color=_C["model-free"], marker="x", ls="-", label="model-free"),
    "model-free-q-function": dict(
        color=_C["model-free-q-function"], marker="+", ls="-", label="model-free (q-function)"
    ),
    "predicted": dict(color=_C["predicted"], marker="", ls=":", label="predicted"),
}


def figure(
    nrows: int = 1,
    ncols: int = 1,
    *,
    width: float = 10.0,
    height: float = 4.0,
    title: str | None = None,
    **kwargs,
):
    """A styled figure and its axes (``squeeze=False``: always a 2-D array).

    Parameters
    ----------
    nrows, ncols : int
        The grid of panels.
    width, height : float
        The figure's size in inches.
    title : str, optional
        The figure's title (``suptitle``).
    **kwargs
        Passed on to :func:`matplotlib.pyplot.subplots`.

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : numpy.ndarray of matplotlib.axes.Axes, shape (nrows, ncols)
    """
    with plt.rc_context(RC):
        fig, axes = plt.subplots(
            nrows, ncols, figsize=(width, height), squeeze=False, constrained_layout=True, **kwargs
        )
    for ax in axes.flat:
        for k, v in RC.items():
            if k.startswith("axes.grid") and v:
                ax.grid(True, alpha=RC["grid.alpha"])
        ax.spines["top"].set_visible(False)
        ax.spines["right"].set_visible(False)
        ax.tick_params(labelsize=RC["font.size"])
    if title:
        fig.suptitle(title, fontsize=11)
    return fig, axes


def save(fig, path: str | Path) -> Path:
    """Write ``fig`` as PNG (no timestamp in the metadata) and close it.

    The PNG is written to a temporary beside ``path`` and renamed over it
    (:func:`replication.atomic.replacing`): an interrupted save leaves the previous file.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or pathlib.Path
        Where the PNG goes (its folder is created).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with replacing(path) as tmp, plt.rc_context(RC):
            fig.savefig(tmp, format="png", metadata={"Software": None})
    finally:
        plt.close(fig)
    return path


def band(ax, x, lo, mid, hi, *, color, label: str, alpha: float = 0.2):
    """Median line with a shaded ``[lo, hi]`` band (e.g. the 10th-90th percentiles).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    x, lo, mid, hi : array_like
        The abscissae, the band's lower edge, the median and the upper edge.
    color : str
        The band's and the line's colour.
    label : str
        The line's legend entry.
    alpha : float
        The band's opacity.

    Returns
    -------
    list of matplotlib.lines.Line2D
        The median line.
    """
    x = np.asarray(x)
    ax.fill_between(x, lo, hi, color=color, alpha=alpha, lw=0)
    return ax.plot(x, mid, color=color, label=label)


def note(ax, text: str, *, loc: str = "upper right", fontsize: float = 7.5):
    """A boxed text note inside the axes (what the reader should see, or a derivation).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    text : str
    loc : {"upper right", "upper left", "lower left", "lower right", "center right"}
        The corner (or side) the note sits in.
    fontsize : float

    Returns
    -------
    matplotlib.text.Text
    """
    xy = {
        "upper right": (0.98, 0.98, "right", "top"),
        "upper left": (0.02, 0.98, "left", "top"),
        "lower left": (0.02, 0.02, "left", "bottom"),
        "lower right": (0.98, 0.02, "right", "bottom"),
        "center right": (0.98, 0.5, "right", "center"),
    }[loc]
    return ax.text(
        xy[0],
        xy[1],
        text,
        transform=ax.transAxes,
        ha=xy[2],
        va=xy[3],
        fontsize=fontsize,
        bbox=dict(boxstyle="round,pad=0.3", fc=PAPER, ec=GREY["box"], alpha=0.9),
    )


def unit_circle(ax):
    """Draw the unit circle and equal axes (for closed-loop eigenvalues).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    """
    t = np.linspace(0.0, 2.0 * np.pi, 400)
    ax.plot(np.cos(t), np.sin(t), color=GREY["guide"], lw=1.0, label="unit circle")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("real part")
    ax.set_ylabel("imaginary part")


def above(y, floor: float) -> np.ndarray:
    """The values of ``y`` above ``floor``; the others, and ``None``, as NaN (not drawn).

    A relative error at or below its rounding floor says nothing more than "rounding": on a
    log axis it would plunge to wherever rounding happened to put it, so it is left out.

    Parameters
    ----------
    y : sequence of float or None
    floor : float

    Returns
    -------
    numpy.ndarray
        ``y`` as floats, NaN where ``y <= floor`` or ``y`` is ``None``.
    """
    y = np.asarray([np.nan if v is None else v for v in y], dtype=float)
    return np.where(y > floor, y, np.nan)


def series(ax, x, y, style: dict, *, few: int = FEW_POINTS, **kwargs):
    """One algorithm's series in its colour and line style, with its marker only if it has few points.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    x, y : array_like
    style : dict
        ``color``, ``ls`` and ``marker`` (an entry of :data:`STYLE`, or one made like it).
    few : int
        The series carries markers when it has fewer points than this.
    **kwargs
        Passed on to ``ax.plot`` (``ls`` replaces the style's).

    Returns
    -------
    list of matplotlib.lines.Line2D
    """
    ls = kwargs.pop("ls", style["ls"])
    marker = style["marker"] if len(y) < few else None
    return ax.plot(x, y, color=style["color"], ls=ls, marker=marker, **kwargs)


def iteration_axis(ax, name: str = "leader iteration j") -> None:
    """An iteration axis, linear to :data:`LINEAR_TO` (the first steps) and logarithmic beyond.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    name : str
        What is counted; the label says how the axis is scaled.
    """
    ax.set_xscale("symlog", linthresh=LINEAR_TO)
    ax.set_xlabel(f"{name} (linear to {LINEAR_TO}, then log scale)")


def error_axis(ax, floor: float, label: str, top: float = 10.0) -> None:
    """A logarithmic axis of relative errors from ``floor`` (below: masked by :func:`above`) to ``top``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    floor, top : float
        The axis' limits.
    label : str
        The axis' label.
    """
    ax.set_yscale("log")
    ax.set_ylim(floor, top)
    ax.set_ylabel(label)


def rounding_band(ax, rounding: float, *, label: bool = True, scale: bool = True) -> None:
    """The grey band ``|y| <= rounding``, on a y axis linear inside it and logarithmic outside.

    A p.s.d.-order quantity or a value increment within rounding of zero has no sign: the band
    shows where the claims' sign statements stop meaning anything.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    rounding : float
        The rounding level (:data:`replication.analysis.ROUNDING`).
    label : bool
        Give the band a legend entry.
    scale : bool
        Set the symlog scale now. The data limits of a horizontal line or span are taken on the
        scale it is added on, and they decide an autoscaled axis' range: a panel that adds one
        after the band sets the scale itself, after it.
    """
    kwargs = {"label": f"rounding level (|y| ≤ {rounding:g})"} if label else {}
    ax.axhspan(-rounding, rounding, color=GREY["rounding"], alpha=0.6, lw=0, **kwargs)
    if scale:
        ax.set_yscale("symlog", linthresh=rounding)


def slope(ax, start: int, y0: float, factor: float, end: int, **kwargs):
    """The predicted linear rate ``y0 factor^(j - start)`` for ``j = start, ..., end - 1``, in ink.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    start, end : int
        The first iteration and one past the last.
    y0 : float
        The measured value at ``start``, where the prediction is anchored.
    factor : float
        The predicted contraction factor per iteration.
    **kwargs
        Passed on to ``ax.plot`` (line style, width, label).

    Returns
    -------
    list of matplotlib.lines.Line2D
    """
    j = np.arange(start, end)
    return ax.plot(j, y0 * factor ** (j - start), color=INK, **kwargs)


def proxy(ax, label: str, **kwargs):
    """A legend entry drawn like ``kwargs`` but with no data (for lines drawn many times unlabelled).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    label : str
    **kwargs
        Passed on to ``ax.plot``: how the entry looks.

    Returns
    -------
    list of matplotlib.lines.Line2D
    """
    return ax.plot([], [], label=label, **kwargs)


def short(label: str) -> str:
    """A style's label without its parenthesis: ``"natural gradient (Alg. 1)"`` -> ``"natural gradient"``.

    Parameters
    ----------
    label : str

    Returns
    -------
    str
    """
    return label.split(" (")[0]
