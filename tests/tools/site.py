"""Build the static HTML edition: `make site` -> build/site/index.html (offline, no execution).

    python tests/tools/site.py            # build build/site from the committed notebooks

Steps: copy the notebooks and figures into build/site-src (the explorer and widget cells get a
note instead of their widget's text form, since a static page cannot run them: the figure drawn
just above each explorer is its default view); write an index page from the README (the notebook
index and the figure gallery); install MathJax 3 from npm into the site's _static folder (once);
run Sphinx with myst-nb (`.site/conf.py`, execution off) into build/site.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SRC, OUT, NPM = ROOT / "build" / "site-src", ROOT / "build" / "site", ROOT / "build" / "npm"
MATHJAX = "mathjax@3.2.2"
WIDGET_TEXT = re.compile(r"^(interactive|VBox|HBox|Button|Output|Box|\w*Widget)\(")
NOTE = (
    "*Interactive explorer.* Run this notebook in Jupyter (`make lab`) to move its controls; "
    "the figure just above shows its default setting."
)


def _widget_output(out: dict) -> bool:
    text = out.get("data", {}).get("text/plain", "")
    text = "".join(text) if isinstance(text, list) else text
    return out.get("output_type") in ("execute_result", "display_data") and bool(
        WIDGET_TEXT.match(text)
    )


def static_notebook(nb: dict) -> dict:
    """The notebook with each widget's text form replaced by a note (nothing else changes)."""
    for cell in nb["cells"]:
        if cell["cell_type"] != "code":
            continue
        outs = cell.get("outputs", [])
        if any(_widget_output(o) for o in outs):
            kept = [o for o in outs if not _widget_output(o)]
            cell["outputs"] = kept + [
                {
                    "output_type": "display_data",
                    "metadata": {},
                    "data": {"text/markdown": NOTE, "text/plain": NOTE},
                }
            ]
    return nb


def index_page() -> str:
    readme = (ROOT / "README.md").read_text()
    title = readme.splitlines()[0]
    intro = readme.split("\n\n")[1]
    table = re.search(r"<!-- notebooks:start -->\n(.*?)<!-- notebooks:end -->", readme, re.S).group(
        1
    )
    gallery = re.search(r"<!-- gallery:start -->\n(.*?)<!-- gallery:end -->", readme, re.S).group(1)
    names = sorted(p.stem for p in (ROOT / "notebooks").glob("*.ipynb"))
    toctree = (
        "```{toctree}\n:maxdepth: 1\n:caption: Notebooks\n\n"
        + "\n".join(f"notebooks/{n}" for n in names)
        + "\n```\n"
    )
    return (
        f"{title}\n\n{intro}\n\nThis is the static edition: every notebook with its committed "
        "outputs, readable offline. To run the code and move the explorers' controls, clone the "
        "repository and type `make lab` (or see the README).\n\n"
        f"{toctree}\n## The notebooks\n\n{table}\n## Figures\n\n{gallery}"
    )


def mathjax(static: Path) -> None:
    target = static / "mathjax"
    if (target / "tex-mml-chtml.js").is_file():
        return
    cached = NPM / "node_modules" / "mathjax" / "es5"
    if not (cached / "tex-mml-chtml.js").is_file():
        npm = shutil.which("npm")
        if npm is None:
            raise SystemExit("make site needs npm (Node.js) to install MathJax for offline pages")
        subprocess.run(
            [npm, "install", "--no-save", "--no-audit", "--no-fund", "--prefix", str(NPM), MATHJAX],
            check=True,
            stdout=subprocess.DEVNULL,
        )
    shutil.copytree(cached, target)


def build() -> int:
    shutil.rmtree(SRC, ignore_errors=True)
    (SRC / "notebooks").mkdir(parents=True)
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        nb = static_notebook(json.loads(path.read_text()))
        (SRC / "notebooks" / path.name).write_text(json.dumps(nb, indent=1))
    shutil.copytree(ROOT / "figures", SRC / "figures")
    (SRC / "index.md").write_text(index_page())
    mathjax(SRC / "_static")
    cmd = [
        sys.executable,
        "-m",
        "sphinx",
        "-q",
        "-b",
        "html",
        "-c",
        str(ROOT / ".site"),
        str(SRC),
        str(OUT),
    ]
    return subprocess.run(cmd).returncode


if __name__ == "__main__":
    sys.exit(build())
