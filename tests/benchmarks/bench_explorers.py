"""Explorer latency: each notebook's last ``interact`` explorer, per control move, against the
time the same kernel takes to redraw a plain two-panel figure (issue 10, item 7).

For each notebook: run its cells up to and including the last cell that calls ``interact``, in a
fresh kernel (nbclient, in memory; the file is not touched). The explorer is the last
``ipywidgets.interactive`` that cell created, whatever way it was written (``interact(f, ...)``,
``@interact``, ``interactive`` + ``display``). Then, in the same kernel, every control is moved
through up to 10 evenly spaced values of its range or options (and back to its starting value),
one control at a time, the others at their starting values; each move is timed from setting the
widget's value to the end of the redraw, as a browser would get it: the function call, the
display of what it returned (``interact`` displays the returned figure, which renders it to PNG
in the kernel, cropped), and a PNG render of every other open pyplot figure (a kernel without a
frontend does not flush those by itself under matplotlib 3.11's "inline" backend name, so the
benchmark renders them explicitly). The reference is the same machinery on a plain function:
``fig, ax = plt.subplots(1, 2); ax[0].plot(x, y); ax[1].plot(x, z); return fig`` behind one
slider, built with the explorer's own options (``interact`` displays its result, plain
``interactive`` does not), moved once after each explorer move (so load changes hit both alike).
Each figure is rendered once per move on either side: an earlier version also rendered the
displayed figure a second time on the explorer's side only, which overstated every explorer's
time by one render (about 40 ms here).
Reported per notebook: the median move against the median reference move (target <= 1.5x), and
the worst move (target <= 3x).

    python tests/benchmarks/run.py --only explorers
    EXPLORERS=18.4,18.5 python tests/benchmarks/run.py --only explorers  # some notebooks
"""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import nbformat

from tests.benchmarks.harness import Result
from tests.tools.notebooks import NO_WIDGET_FRONTEND

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"
MARK = "EXPLORER-LATENCY "
SAMPLES = 10  # values per control

KERNEL_CODE = r"""
import io as _io, json as _json, time as _time
import numpy as _np, ipywidgets as _w, matplotlib.pyplot as _plt
from ipywidgets.widgets.widget import _instances as _instances

_ex = [x for x in list(_instances.values()) if isinstance(x, _w.interactive)][-1]
_errors = []
_f = _ex.f

def _recording(**kw):
    try:
        return _f(**kw)
    except Exception as exc:  # interactive would print the traceback and carry on
        _errors.append(f"{type(exc).__name__}: {exc}")
        raise

_ex.f = _recording

def _grid(n, k):
    return sorted({int(i) for i in _np.linspace(0, n - 1, min(n, k)).round()})

def _values(c, k):
    if isinstance(c, _w.FloatLogSlider):
        return [float(c.base ** e) for e in _np.linspace(c.min, c.max, k)]
    if hasattr(c, "options") and hasattr(c, "index"):
        return [("index", i) for i in _grid(len(c.options), k)]
    if isinstance(c.value, bool):
        return [not c.value]
    if hasattr(c, "min") and hasattr(c, "max"):
        step = getattr(c, "step", None) or 1
        n = int(round((c.max - c.min) / step)) + 1
        vals = [min(c.min + i * step, c.max) for i in _grid(n, k)]
        return [int(v) if isinstance(c.value, int) else float(v) for v in vals]
    return []

def _current(c):
    return ("index", c.index) if hasattr(c, "options") and hasattr(c, "index") else c.value

def _render(widget):
    # A kernel with no frontend never renders what the widget's Output captures (ipywidgets'
    # flush does not run under matplotlib 3.11's "inline" backend name), so render here, as a
    # browser would: the returned figure and any other open pyplot figure, to PNG, then close.
    figs = {id(f): f for f in (_plt.figure(n) for n in _plt.get_fignums())}
    result = getattr(widget, "result", None)
    if widget.auto_display and result is not None:
        figs.pop(id(result), None)  # display() rendered it already (image/png, in the kernel)
    elif hasattr(result, "savefig"):
        figs[id(result)] = result
    for fig in figs.values():
        fig.savefig(_io.BytesIO(), format="png")
    _plt.close("all")

def _set(c, v, widget=None):
    widget = _ex if widget is None else widget
    if _current(c) == v:
        return None
    start = _time.perf_counter()
    if isinstance(v, tuple):
        c.index = v[1]
    else:
        c.value = v
    if widget.manual:
        widget.update()
    _render(widget)
    return _time.perf_counter() - start

_x = _np.linspace(0.0, 1.0, 200)

def _plain(shift):  # returns its figure, as the explorers do, so the output renders it as PNG
    fig, ax = _plt.subplots(1, 2)
    ax[0].plot(_x, _np.sin(6 * _x + shift))
    ax[1].plot(_x, _np.cos(6 * _x + shift))
    return fig

_ref = _w.interactive(_plain, {"auto_display": _ex.auto_display, "manual": False},
                      shift=_w.FloatSlider(value=0.0, min=0.0, max=1.0, step=0.05))
_ref_slider = _ref.children[0]
_ref_times, _moves = [], []

def _ref_move():
    v = 0.05 if _ref_slider.value != 0.05 else 0.1
    _ref_times.append(_set(_ref_slider, v, _ref))

for _ in range(3):
    _ref_move()
_ref_times.clear()
for c in _ex.kwargs_widgets:
    start = _current(c)
    for v in _values(c, SAMPLES) + [start]:
        t = _set(c, v)
        if t is not None:
            label = c._options_labels[v[1]] if isinstance(v, tuple) else v
            _moves.append((c._kwarg, str(label)[:40], t))
            _ref_move()
_w_in, _h_in = _plt.rcParams["figure.figsize"]
_ref_figure = f"{_w_in:g} x {_h_in:g} in at {_plt.rcParams['figure.dpi']:g} dpi"
print(MARK + _json.dumps({"moves": _moves, "ref": _ref_times, "errors": _errors[:3],
                          "controls": [c._kwarg for c in _ex.kwargs_widgets],
                          "ref_figure": _ref_figure}))
"""


def _measure(path: Path) -> dict:
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    last = max(
        (i for i, c in enumerate(nb.cells) if c.cell_type == "code" and "interact" in c.source),
        default=None,
    )
    if last is None:
        return {"error": "no interact cell"}
    code = KERNEL_CODE.replace("SAMPLES", str(SAMPLES)).replace("MARK", repr(MARK))
    nb.cells = nb.cells[: last + 1] + [nbformat.v4.new_code_cell(code)]
    client = NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}
    )
    client.comm_open_handlers = dict(NO_WIDGET_FRONTEND)
    try:
        client.execute()
    except Exception as exc:  # a notebook being rewritten: report it, measure the others
        last_line = re.sub(r"\x1b\[[0-9;]*m", "", str(exc).strip().splitlines()[-1])
        return {"error": f"{type(exc).__name__}: {last_line[:120]}"}
    for out in nb.cells[-1].outputs:
        if out.get("output_type") == "stream" and MARK in out.get("text", ""):
            line = next(s for s in out["text"].splitlines() if s.startswith(MARK))
            return json.loads(line[len(MARK) :])
    return {"error": "the measuring cell printed nothing"}


def _median(xs: list[float]) -> float:
    xs = sorted(xs)
    n = len(xs)
    return 0.5 * (xs[(n - 1) // 2] + xs[n // 2])


def run() -> list[Result]:
    rows = []
    wanted = [w for w in os.environ.get("EXPLORERS", "").split(",") if w]
    for path in sorted(NOTEBOOKS.glob("*.ipynb")):
        section = path.name.split("-")[0]
        if wanted and section not in wanted:
            continue
        data = _measure(path)
        if "error" in data or not data.get("moves"):
            why = data.get("error", "no control could be moved")
            rows.append(
                Result(
                    f"explorer {section}: not measured ({why})",
                    math.nan,
                    target="median <= 1.5x, worst <= 3x",
                )
            )
            continue
        ref = _median(data["ref"])
        times = [t for _, _, t in data["moves"]]
        median, worst = _median(times), max(times)
        slowest = max(data["moves"], key=lambda m: m[2])
        errors = f"; ERRORS: {data['errors']}" if data["errors"] else ""
        rows.append(
            Result(
                f"explorer {section}: median redraw per control move ({len(times)} moves over "
                f"{', '.join(data['controls'])}; worst {worst / ref:.1f}x at "
                f"{slowest[0]}={slowest[1]}){errors}",
                median,
                baseline_name=f"plain two-panel figure behind interact ({data['ref_figure']})",
                baseline_value=ref,
                slowdown=True,
                target="median <= 1.5x, worst <= 3x",
                met=median <= 1.5 * ref and worst <= 3 * ref and not errors,
            )
        )
    return rows
