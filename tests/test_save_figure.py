"""save_figure: writes, checks or does nothing as CHAPTER18_FIGURES says; every figure file in
figures/ is saved by exactly one notebook cell."""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pytest

from chapter18.plotting.save import LABEL_PATTERN, FigureMismatch, figure_bytes, save_figure

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "tools"))
from notebooks import saved_figures  # noqa: E402

# The chapter's own figures and examples that the mission names: each must be saved by a notebook.
REQUIRED = {
    "example-18.1",
    "example-18.3",
    "example-18.4",
    "figure-18.1",
    "figure-18.2",
    "figure-18.3",
    "exercise-18.5",
}


def _figure(y):
    fig, ax = plt.subplots()
    ax.plot([0, 1, 2], y)
    return fig


def test_modes(tmp_path, monkeypatch):
    monkeypatch.setenv("CHAPTER18_FIGURES_DIR", str(tmp_path))
    fig = _figure([0, 1, 0])
    monkeypatch.delenv("CHAPTER18_FIGURES", raising=False)
    assert save_figure(fig, "example-18.1", "a caption") is fig  # a student's run: nothing written
    assert not list(tmp_path.iterdir())
    monkeypatch.setenv("CHAPTER18_FIGURES", "write")
    save_figure(fig, "example-18.1", "a caption")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["example-18.1.png", "example-18.1.svg"]
    monkeypatch.setenv("CHAPTER18_FIGURES", "check")
    save_figure(_figure([0, 1, 0]), "example-18.1", "a caption")  # a fresh, equal figure passes
    with pytest.raises(FigureMismatch, match=r"example-18\.1.*make figures"):
        save_figure(_figure([1, 0, 1]), "example-18.1", "a caption")
    with pytest.raises(FigureMismatch, match="not committed"):
        save_figure(fig, "figure-18.2", "a caption")
    monkeypatch.setenv("CHAPTER18_FIGURES", "overwrite")
    with pytest.raises(ValueError, match="CHAPTER18_FIGURES"):
        save_figure(fig, "example-18.1", "a caption")
    plt.close("all")


def test_bytes_are_deterministic_and_undated():
    a, b = figure_bytes(_figure([3, 1, 2])), figure_bytes(_figure([3, 1, 2]))
    assert a == b
    assert a["png"].startswith(b"\x89PNG\r\n\x1a\n")
    assert b"<dc:date>" not in a["svg"] and b"Matplotlib v" not in a["svg"]
    plt.close("all")


def test_every_committed_figure_is_saved_by_one_notebook():
    saved = saved_figures((ROOT / "notebooks").glob("*.ipynb"))
    files = {p.stem for p in (ROOT / "figures").glob("*.svg")} | {
        p.stem for p in (ROOT / "figures").glob("*.png")
    }
    for label, (_, caption) in saved.items():
        assert LABEL_PATTERN.match(label), label
        assert caption, label
    assert REQUIRED <= set(saved), sorted(REQUIRED - set(saved))
    assert files == set(saved), {
        "not saved by a notebook": sorted(files - set(saved)),
        "saved but not committed": sorted(set(saved) - files),
    }
    for label in saved:
        for fmt in ("svg", "png"):
            assert (ROOT / "figures" / f"{label}.{fmt}").is_file(), (
                f"{label}.{fmt}: run `make figures`"
            )
