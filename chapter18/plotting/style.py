"""The book's colors and the figure style, applied explicitly (never at import time).

The color cycle is the one the authors' public notebook support code uses; fields use an
inverted viridis map. Every color comes with its own marker and line style so the figures read
in grayscale and for color-blind readers.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

import matplotlib as mpl
import matplotlib.style

__all__ = ["ACTION_COLORS", "ACTION_LABELS", "ACTION_MARKERS", "COLORS", "FIELD_CMAP", "LINESTYLES",
           "MARKERS", "STYLE_FILE", "book_style", "cycle"]

#: The book's named colors.
COLORS = {
    "purple": "#8770FE",
    "blue": "#1BA1EA",
    "green": "#3EAA0D",
    "red": "#F5615C",
    "magenta": "#FF48CF",
    "orange": "#C38D09",
    "seagreen": "#14B57F",
}
#: Markers and line styles paired with the colors, in cycle order.
MARKERS = ("o", "s", "^", "D", "v", "P", "X")
LINESTYLES = ("-", "--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1)), (0, (1, 1)))
#: Inverted viridis, the book's map for fields (values, probabilities, visitation).
FIELD_CMAP = "viridis_r"

#: Mountain car actions 0, 1, 2 = accelerate left, coast, accelerate right.
ACTION_COLORS = (COLORS["red"], COLORS["orange"], COLORS["blue"])
ACTION_MARKERS = ("<", "o", ">")
ACTION_LABELS = ("accelerate left (a = -1)", "coast (a = 0)", "accelerate right (a = +1)")

STYLE_FILE = Path(__file__).with_name("book.mplstyle")


def cycle(i: int) -> dict:
    """Color, marker and line style of the i-th series (wrapping around the book's cycle).
    Book: the color cycle of the authors' notebook support code."""
    names = list(COLORS)
    k = i % len(names)
    return {"color": COLORS[names[k]], "marker": MARKERS[k], "linestyle": LINESTYLES[k]}


@contextlib.contextmanager
def book_style() -> Iterator[None]:
    """Context manager that applies ``book.mplstyle`` and restores the previous settings.
    Book: the color cycle of the authors' notebook support code (no figure of its own)."""
    with mpl.rc_context():
        mpl.style.use(STYLE_FILE)
        yield
