"""One colour per algorithm, shared by the figures and the recordings.

``replication/plotting.py`` draws every algorithm in :data:`COLORS` (matplotlib,
white background) and :mod:`lqgame.recording` colours the same algorithm's
series and eigenvalues with the same colour in the Rerun viewer (dark
background), so a reader who has seen a figure recognises the runs in its
recording. Colours that only one of the two needs (the recordings' reference
points, grid lines) are here too, under names that say where they are used, and
so are the named hues (:data:`HUES`, matplotlib's tab10) the algorithms' colours
are drawn from, which the figures also use for what is not an algorithm (an
eigen-mode, a game, an outcome).

This module imports nothing beyond the standard library (no numpy, matplotlib
or rerun), so either side may import it.

Examples
--------
>>> from lqgame import palette
>>> palette.COLORS["quasi-newton"]
'#d62728'
>>> palette.rgb("quasi-newton")
(214, 39, 40)
>>> palette.algorithm("K", "natural-gradient")
'K-natural-gradient'
"""

from __future__ import annotations

__all__ = [
    "COLORS",
    "GUIDE",
    "HUES",
    "INK",
    "NAMES",
    "REFERENCE",
    "algorithm",
    "rgb",
    "shade",
    "shades",
]

#: matplotlib's tab10 hues by name (hex): the algorithms' colours below are drawn from them, and
#: a figure takes a hue from here for what is not an algorithm (an eigen-mode, a game, an outcome)
HUES = {
    "blue": "#1f77b4",
    "orange": "#ff7f0e",
    "green": "#2ca02c",
    "red": "#d62728",
    "purple": "#9467bd",
    "brown": "#8c564b",
    "pink": "#e377c2",
    "cyan": "#17becf",
}

#: black: predictions, references and thresholds, drawn over the algorithms' colours
INK = "#000000"

#: hex colour of each algorithm (matplotlib's tab10 order where it fits), by the names
#: ``lqgame.solve(update=...)`` and the claim modules use; ``K-...`` when player K leads
COLORS = {
    "natural-gradient": HUES["blue"],
    "quasi-newton": HUES["red"],
    "gradient": HUES["green"],
    "gradient-appendix-b": "#8fbc3f",
    "projected-gradient": HUES["purple"],
    "K-natural-gradient": HUES["orange"],
    "K-quasi-newton": HUES["brown"],
    "model-free": HUES["pink"],
    "model-free-q-function": HUES["cyan"],
    "predicted": INK,
}

#: short names of the algorithms, for legends where the panel already says the quantity
NAMES = {
    "natural-gradient": "natural gradient",
    "quasi-newton": "quasi-Newton",
    "gradient": "plain gradient",
    "gradient-appendix-b": "gradient, Appendix B step",
    "projected-gradient": "projected gradient (Zhang et al.)",
    "K-natural-gradient": "K leads, natural gradient",
    "K-quasi-newton": "K leads, quasi-Newton",
    "model-free": "model-free, zeroth-order",
    "model-free-q-function": "model-free, Q-function",
    "predicted": "predicted",
}

#: the GARE's closed-loop eigenvalues in a recording: white, the colour that stands out most on
#: the viewer's near-black background (the figures draw them as black crosses on white)
REFERENCE = "#ffffff"
#: the unit circle and the axes of a recording's eigenvalue view
GUIDE = "#a0a0a0"


def algorithm(leader: str, update: str) -> str:
    """The palette key of ``update`` when ``leader`` leads: ``update`` for L, ``"K-" + update`` for K."""
    if leader not in ("L", "K"):
        raise ValueError(f"leader: expected 'L' or 'K'; found {leader!r}")
    return update if leader == "L" else f"K-{update}"


def rgb(color: str) -> tuple[int, int, int]:
    """``(red, green, blue)`` in 0..255 of a palette key (e.g. ``"quasi-newton"``) or a ``#rrggbb`` string."""
    hexa = COLORS.get(color, color)
    if not (isinstance(hexa, str) and len(hexa) == 7 and hexa[0] == "#"):
        raise ValueError(f"color: expected a palette key or '#rrggbb'; found {color!r}")
    try:
        return tuple(int(hexa[i : i + 2], 16) for i in (1, 3, 5))
    except ValueError:
        raise ValueError(f"color: expected a palette key or '#rrggbb'; found {color!r}") from None


def shade(color: str, t: float) -> tuple[int, int, int]:
    """The colour ``color`` mixed with white by the fraction ``t`` in [0, 1] (0: itself, 1: white).

    Runs of one algorithm that differ in a parameter (a step size) keep the
    algorithm's hue and differ in lightness.
    """
    if not 0.0 <= t <= 1.0:
        raise ValueError(f"t: expected a fraction in [0, 1]; found {t!r}")
    return tuple(round(c + (255 - c) * t) for c in rgb(color))


def shades(color: str, count: int, *, lightest: float = 0.6) -> list[tuple[int, int, int]]:
    """``count`` shades of ``color``, from the lightest (mixed ``lightest`` with white) to itself."""
    if count < 1:
        raise ValueError(f"count: expected at least 1; found {count!r}")
    if count == 1:
        return [rgb(color)]
    return [shade(color, lightest * (count - 1 - k) / (count - 1)) for k in range(count)]
