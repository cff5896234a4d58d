"""Notebook maintenance for the companion (what `make notebooks` runs).

    python tests/tools/notebooks.py execute notebooks/*.ipynb   # re-run in place, fresh kernels
    python tests/tools/notebooks.py figures notebooks/*.ipynb   # run, write figures/ only
    python tests/tools/notebooks.py check notebooks/*.ipynb     # hygiene only, changes nothing
    python tests/tools/notebooks.py from-py SRC.py DEST.ipynb   # percent-format script -> notebook
    python tests/tools/notebooks.py variant SRC.ipynb DEST.ipynb -p m 1   # papermill variant

`execute` runs each notebook top to bottom in a fresh kernel (working directory: the notebook's
folder), then normalizes it so that two runs give the same file: kernelspec python3, language_info
without versions, no widget state, no execution timings, cell ids by position, widget-view outputs
reduced to their text. It fails (exit 1) if a cell raised, wrote to stderr, or printed an absolute
path, so such a notebook is mended rather than committed.

`figures` runs each notebook the same way with CHAPTER18_FIGURES=write (each `save_figure` cell
writes figures/<label>.svg and .png) and leaves the notebook file as it is; run over every
notebook, it also deletes figure files whose label no notebook saves any more. `execute` writes the
figures too. `saved_figures()` reads the labels and captions of the `save_figure` calls from the
notebooks' code (without running them), for the README gallery and the tests.

`variant` is papermill with one fix: papermill runs a notebook through nbclient, whose emulation
of ipywidgets' Output widget now and then waits forever after an explorer's `interact` cell (the
same stall `execute` avoids, see there); `variant` gives papermill's client the same no-op widget
handler, a 10-minute cell timeout, and writes no figures. Values are read as Python literals
(`-p m 1` is the int 1, `-p run "'fast'"` a string).

`from-py` reads the percent format (`# %%` starts a code cell, `# %% [markdown]` a markdown cell
whose lines drop a leading `# `, and `# %% tags=["nbval-ignore-output"]` sets tags).
"""

from __future__ import annotations

import argparse
import ast
import json
import multiprocessing
import os
import re
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import nbformat

KERNELSPEC = {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"}
LANGUAGE_INFO = {
    "codemirror_mode": {"name": "ipython", "version": 3},
    "file_extension": ".py",
    "mimetype": "text/x-python",
    "name": "python",
    "nbconvert_exporter": "python",
    "pygments_lexer": "ipython3",
}
WIDGET_MIME = "application/vnd.jupyter.widget-view+json"
ABSOLUTE_PATH = re.compile(r"(/root/|/home/|/tmp/|/work/|/Users/|site-packages)")
# The cell metadata that classroom tools read.
KEEP_CELL_METADATA = ("tags", "otter", "slideshow", "editable", "deletable")
# A cell whose output differs from run to run by nature (wall-clock timings) carries this tag
# and `nbval-ignore-output`; its output is dropped on save so `make notebooks` is repeatable.
VARIES_TAG = "output-varies"
ROOT = Path(__file__).resolve().parents[2]


# No frontend emulation of ipywidgets' Output widget: nbclient would answer the kernel's widget
# messages on the shell channel while it awaits a reply on the same socket, which now and then
# left it waiting forever after an `interact` cell. Widget state is not saved anyway (see
# `normalize`), so nothing is lost.
NO_WIDGET_FRONTEND = {"jupyter.widget": lambda msg: None}


def normalize(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """Strip everything that changes from run to run or machine to machine."""
    nb.metadata = nbformat.from_dict({"kernelspec": KERNELSPEC, "language_info": LANGUAGE_INFO})
    nb.nbformat, nb.nbformat_minor = 4, 5
    for i, cell in enumerate(nb.cells):
        cell.id = f"cell-{i:03d}"
        cell.metadata = nbformat.from_dict(
            {k: v for k, v in cell.metadata.items() if k in KEEP_CELL_METADATA}
        )
        if cell.cell_type != "code":
            cell.pop("outputs", None)
            cell.pop("execution_count", None)
            continue
        if VARIES_TAG in cell.metadata.get("tags", []):
            cell.outputs = []  # wall-clock timings and the like: shown when run, never committed
        merged = []  # a busy kernel may split one cell's printing into several stream outputs
        for out in cell.get("outputs", []):
            if (
                merged
                and out.output_type == "stream"
                and merged[-1].output_type == "stream"
                and merged[-1].name == out.name
            ):
                merged[-1].text += out.text
            else:
                merged.append(out)
        cell.outputs = merged
        for out in cell.get("outputs", []):
            data = out.get("data")
            if data and WIDGET_MIME in data:
                del data[WIDGET_MIME]
            if "metadata" in out:
                out.metadata = nbformat.from_dict(
                    {
                        k: v
                        for k, v in out.metadata.items()
                        if not k.startswith("application/vnd.jupyter")
                    }
                )
    return nb


def problems(nb: nbformat.NotebookNode) -> list[str]:
    """What a committed notebook must not contain."""
    found = []
    expected = 1
    for i, cell in enumerate(nb.cells):
        if cell.cell_type != "code" or not cell.source.strip():
            continue
        if cell.get("execution_count") != expected:
            found.append(
                f"cell {i}: execution count {cell.get('execution_count')}, expected {expected}"
            )
        expected += 1
        for out in cell.get("outputs", []):
            if out.output_type == "error":
                found.append(f"cell {i}: error {out.get('ename')}: {out.get('evalue')}")
            if out.output_type == "stream" and out.get("name") == "stderr":
                found.append(f"cell {i}: stderr output: {out.get('text', '')[:200]!r}")
            text = json.dumps({k: v for k, v in out.items() if k != "data"}) + json.dumps(
                {k: v for k, v in out.get("data", {}).items() if not k.startswith("image/")}
            )
            if ABSOLUTE_PATH.search(text):
                found.append(f"cell {i}: output shows an absolute path")
    return found


def saved_figures(paths) -> dict[str, tuple[str, str]]:
    """label -> (notebook file name, caption) for every literal ``save_figure(fig, label, caption)``
    call in the notebooks' code cells; ValueError if two cells save the same label."""
    found: dict[str, tuple[str, str]] = {}
    for path in sorted(Path(p) for p in paths):
        nb = nbformat.read(path, as_version=4)
        for cell in nb.cells:
            if cell.cell_type != "code":
                continue
            code = "\n".join(  # IPython magics become `pass` (same indentation), so the cell parses
                ln[: len(ln) - len(ln.lstrip())] + "pass"
                if ln.lstrip().startswith(("%", "!"))
                else ln
                for ln in cell.source.splitlines()
            )
            for node in ast.walk(ast.parse(code)):
                if (
                    isinstance(node, ast.Call)
                    and getattr(node.func, "id", getattr(node.func, "attr", "")) == "save_figure"
                ):
                    label, caption = (ast.literal_eval(a) for a in node.args[1:3])
                    if label in found:
                        raise ValueError(
                            f"{label} is saved twice: in {found[label][0]} and {path.name}"
                        )
                    found[label] = (path.name, " ".join(caption.split()))
    return found


def execute(path: Path, timeout: int = 600, save: bool = True) -> tuple[str, float, list[str]]:
    """Run a notebook in a fresh kernel (in place if ``save``); return (name, seconds, problems)."""
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:  # start from a clean slate: no stale outputs survive a failed cell
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
    start = time.perf_counter()
    client = NotebookClient(
        nb,
        timeout=timeout,
        startup_timeout=120,
        kernel_name="python3",
        allow_errors=True,
        resources={"metadata": {"path": str(path.parent)}},
    )
    client.comm_open_handlers = dict(NO_WIDGET_FRONTEND)
    client.execute()
    seconds = time.perf_counter() - start
    nb = normalize(nb)
    nbformat.validate(nb)
    if save:
        nbformat.write(nb, path)
    return path.name, seconds, problems(nb)


def _figures_only(path: Path) -> tuple[str, float, list[str]]:
    return execute(path, save=False)


def from_py(src: Path, dest: Path) -> None:
    """Convert a percent-format script into a notebook (outputs empty)."""
    header = re.compile(r"^# %%(?P<md> \[markdown\])?(?:\s+tags=(?P<tags>\[.*\]))?\s*$")
    cells: list[nbformat.NotebookNode] = []
    kind, tags, lines = None, [], []

    def flush() -> None:
        if kind is None:
            return
        body = "\n".join(lines).strip("\n")
        if kind == "markdown":
            body = "\n".join(re.sub(r"^# ?", "", ln) for ln in body.splitlines())
            cell = nbformat.v4.new_markdown_cell(body)
        else:
            cell = nbformat.v4.new_code_cell(body)
        if tags:
            cell.metadata["tags"] = tags
        cells.append(cell)

    for line in src.read_text().splitlines():
        m = header.match(line)
        if m:
            flush()
            kind = "markdown" if m.group("md") else "code"
            tags = json.loads(m.group("tags")) if m.group("tags") else []
            lines = []
        elif kind is not None:
            lines.append(line)
    flush()
    nb = nbformat.v4.new_notebook(cells=cells)
    nbformat.write(normalize(nb), dest)


def variant(src: Path, dest: Path, parameters: dict, timeout: int = 600) -> None:
    """Execute ``src`` with papermill, its ``parameters`` cell overridden, into ``dest``."""
    import papermill
    import papermill.engines as engines

    class Client(engines.PapermillNotebookClient):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.comm_open_handlers = dict(NO_WIDGET_FRONTEND)

    saved, engines.PapermillNotebookClient = engines.PapermillNotebookClient, Client
    env = os.environ.pop("CHAPTER18_FIGURES", None)  # a variant writes and checks no figure
    try:
        papermill.execute_notebook(
            str(src), str(dest), parameters=parameters, cwd=str(src.resolve().parent),
            kernel_name="python3", execution_timeout=timeout, progress_bar=False,
        )
    finally:
        engines.PapermillNotebookClient = saved
        if env is not None:
            os.environ["CHAPTER18_FIGURES"] = env


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True)
    ex = sub.add_parser("execute", help="re-run notebooks in place, normalized")
    ex.add_argument("paths", nargs="+", type=Path)
    ex.add_argument("-j", "--jobs", type=int, default=min(2, os.cpu_count() or 1))
    fg = sub.add_parser(
        "figures", help="run notebooks, write their figures, keep the notebook files"
    )
    fg.add_argument("paths", nargs="*", type=Path, help="default: every notebook")
    fg.add_argument("-j", "--jobs", type=int, default=min(2, os.cpu_count() or 1))
    ck = sub.add_parser("check", help="report hygiene problems, change nothing")
    ck.add_argument("paths", nargs="+", type=Path)
    fp = sub.add_parser("from-py", help="percent-format script to notebook")
    fp.add_argument("src", type=Path)
    fp.add_argument("dest", type=Path)
    va = sub.add_parser("variant", help="papermill: run SRC with settings changed into DEST")
    va.add_argument("src", type=Path)
    va.add_argument("dest", type=Path)
    va.add_argument("-p", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"))
    args = parser.parse_args(argv)

    if args.command == "variant":
        variant(args.src, args.dest, {k: ast.literal_eval(v) for k, v in args.p})
        return 0

    if args.command == "from-py":
        from_py(args.src, args.dest)
        return 0
    failed = False
    if args.command == "check":
        for path in args.paths:
            for p in problems(nbformat.read(path, as_version=4)):
                print(f"{path.name}: {p}")
                failed = True
        return int(failed)
    paths = [p.resolve() for p in args.paths] or sorted(ROOT.joinpath("notebooks").rglob("*.ipynb"))
    paths = [p for p in paths if ".ipynb_checkpoints" not in p.parts]
    os.environ["CHAPTER18_FIGURES"] = "write"  # the kernels inherit it: save_figure writes
    run = execute if args.command == "execute" else _figures_only
    if args.jobs <= 1 or len(paths) == 1:
        results = map(run, paths)
        pool = None
    else:
        # "spawn", not fork: a forked worker inherits the parent's ZeroMQ and asyncio state,
        # which made kernels hang or die now and then.
        pool = ProcessPoolExecutor(
            max_workers=args.jobs, mp_context=multiprocessing.get_context("spawn")
        )
        results = pool.map(run, paths)
    try:
        for name, seconds, found in results:
            print(f"{name:55s} {seconds:6.1f} s", flush=True)
            for p in found:
                print(f"    {p}")
                failed = True
    finally:
        if pool is not None:
            pool.shutdown()
    every = sorted(ROOT.joinpath("notebooks").glob("*.ipynb"))
    if args.command == "figures" and not failed and {p.resolve() for p in every} <= set(paths):
        keep = set(saved_figures(every))
        for stale in sorted(ROOT.joinpath("figures").glob("*.*")):
            if stale.suffix in (".svg", ".png") and stale.stem not in keep:
                print(f"removing {stale.name}: no notebook saves {stale.stem!r} any more")
                stale.unlink()
    return int(failed)


if __name__ == "__main__":
    sys.exit(main())
