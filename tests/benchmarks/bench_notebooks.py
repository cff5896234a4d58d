"""Wall time of every notebook, executed top to bottom in a fresh kernel (in memory).

Targets from the issues: 18.1 within 10 s; 18.2 to 18.5 within 15 s; 18.6 to 18.8 within 20 s.
The kernel start (about 1 s) is included, as it is under nbval.
"""

from __future__ import annotations

import time
from pathlib import Path

import nbformat

from tests.benchmarks.harness import Result
from tests.tools.notebooks import NO_WIDGET_FRONTEND

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"
TARGETS = {
    "18.1": 10.0,
    "18.2": 15.0,
    "18.3": 15.0,
    "18.4": 15.0,
    "18.5": 15.0,
    "18.6": 20.0,
    "18.7": 20.0,
    "18.8": 20.0,
}


def _execute(path: Path) -> float:
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    start = time.perf_counter()  # executed in memory: the committed file is not touched
    client = NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}
    )
    client.comm_open_handlers = dict(NO_WIDGET_FRONTEND)
    client.execute()
    return time.perf_counter() - start


def run() -> list[Result]:
    rows = []
    for path in sorted(NOTEBOOKS.glob("*.ipynb")):
        section = path.name.split("-")[0]
        target = TARGETS.get(section)
        seconds = _execute(path)
        rows.append(
            Result(
                f"notebook {path.name}",
                seconds,
                target=f"<= {target:g} s" if target else "",
                met=None if target is None else seconds <= target,
            )
        )
    return rows
