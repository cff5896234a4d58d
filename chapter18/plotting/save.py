"""``save_figure``: the one call a notebook cell makes after drawing a figure of the chapter.

What it does is set by the environment variable ``CHAPTER18_FIGURES`` (pyprobml's pattern: the
notebook is the same in every case, the build decides):

- unset (a student running the notebook): nothing; the figure is returned and shown inline;
- ``write`` (``make figures``): write ``<label>.svg`` and ``<label>.png`` into the figures folder;
- ``check`` (``make test``, ``python -m pytest``): render both and compare them with the committed
  files, raising ``FigureMismatch`` (naming the label and the command that regenerates it) when
  they differ or are missing.

The folder is ``CHAPTER18_FIGURES_DIR`` when set, else ``figures/`` at the repository root
(anchored at this file, never the working directory). Files are byte-identical from run to run:
the book style is applied while saving (fixed ``svg.hashsalt`` and dpi), and no date, software or
version stamp is written.
"""

from __future__ import annotations

import io
import os
import re
from pathlib import Path

from matplotlib.figure import Figure

from chapter18.plotting.style import book_style

__all__ = ["FigureMismatch", "LABEL_PATTERN", "figure_bytes", "figures_dir", "save_figure"]

#: A book label (example-18.1, figure-18.2, exercise-18.5) or a section label for a figure the
#: book does not have (section-18.5-learned-reward).
LABEL_PATTERN = re.compile(r"^((example|figure|exercise)-18\.\d+|section-18\.\d+-[a-z0-9-]+)$")
MODES = ("write", "check")
_METADATA = {"svg": {"Date": None, "Creator": None}, "png": {"Software": None}}


class FigureMismatch(AssertionError):
    """A saved figure differs from the committed file (raised under ``CHAPTER18_FIGURES=check``)."""


def figures_dir() -> Path:
    """Where figures are written and checked: ``CHAPTER18_FIGURES_DIR`` or the repo's figures/."""
    explicit = os.environ.get("CHAPTER18_FIGURES_DIR")
    if explicit:
        return Path(explicit)
    root = Path(__file__).resolve().parents[2]
    if not (root / "pyproject.toml").is_file():
        raise FileNotFoundError(
            "chapter18 is not running from its repository checkout: set CHAPTER18_FIGURES_DIR"
        )
    return root / "figures"


def figure_bytes(fig: Figure) -> dict[str, bytes]:
    """The SVG and PNG bytes of ``fig``, exactly as ``save_figure`` writes them."""
    out = {}
    with book_style():
        for fmt, metadata in _METADATA.items():
            buf = io.BytesIO()
            fig.savefig(buf, format=fmt, metadata=metadata)
            out[fmt] = buf.getvalue()
    return out


def save_figure(fig: Figure, label: str, caption: str) -> Figure:
    """Save (or check) ``fig`` under its book label; return ``fig`` so the cell shows it.
    ``caption`` is one line saying what the figure shows; the README's gallery prints it.
    Book: the chapter's figures and examples, under their own numbers."""
    if not isinstance(fig, Figure):
        raise TypeError(f"fig must be a matplotlib Figure, got {type(fig).__name__}")
    if not isinstance(label, str) or not LABEL_PATTERN.match(label):
        raise ValueError("label must be a book label like 'example-18.1' or "
                         f"'section-18.5-learned-reward', got {label!r}")
    if not isinstance(caption, str) or not caption.strip():
        raise ValueError("caption must be a non-empty string")
    mode = os.environ.get("CHAPTER18_FIGURES", "")
    if not mode:
        return fig
    if mode not in MODES:
        raise ValueError(f"CHAPTER18_FIGURES must be one of {MODES} or unset, got {mode!r}")
    folder = figures_dir()
    data = figure_bytes(fig)
    if mode == "write":
        folder.mkdir(parents=True, exist_ok=True)
        for fmt, blob in data.items():
            path = folder / f"{label}.{fmt}"
            if not path.exists() or path.read_bytes() != blob:
                path.write_bytes(blob)
        return fig
    for fmt, blob in data.items():
        path = folder / f"{label}.{fmt}"
        if not path.exists() or path.read_bytes() != blob:
            state = "is not committed" if not path.exists() else "differs from the committed file"
            raise FigureMismatch(
                f"figure {label!r}: {path.name} {state}; regenerate it with `make figures` "
                f"(or `make figures NB=<this notebook>`)"
            )
    return fig
