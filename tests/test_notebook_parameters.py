"""Each section notebook has one settings cell tagged ``parameters`` (papermill's convention), so an
instructor can make a variant: ``papermill -p m 1 notebooks/18.2-....ipynb variant.ipynb``.

The cell holds plain ``name = literal`` lines only (papermill injects a cell of such lines after
it), and every name it sets is read by a later cell, so changing one changes the run. That the
change reaches the printed results is checked by tests/classroom/test_papermill.py, which runs
papermill (slow, so with the classroom tests).
"""

from __future__ import annotations

import ast
from pathlib import Path

import nbformat
import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("18.*.ipynb"))


def parameters_cell(nb) -> tuple[int, dict]:
    """(index, {name: value}) of the notebook's one cell tagged ``parameters``."""
    tagged = [i for i, c in enumerate(nb.cells) if "parameters" in c.metadata.get("tags", [])]
    assert len(tagged) == 1, f"one cell tagged 'parameters', found {len(tagged)}"
    i = tagged[0]
    cell = nb.cells[i]
    assert cell.cell_type == "code", "the parameters cell is a code cell"
    values = {}
    for node in ast.parse(cell.source).body:
        assert isinstance(node, ast.Assign) and len(node.targets) == 1, (
            f"line {node.lineno}: only `name = literal` lines (papermill overrides such lines)"
        )
        target = node.targets[0]
        assert isinstance(target, ast.Name), f"line {node.lineno}: assign one plain name"
        values[target.id] = ast.literal_eval(node.value)  # raises if not a literal
    assert values, "the parameters cell sets at least one setting"
    return i, values


def names_read(source: str) -> set[str]:
    try:
        tree = ast.parse(source)
    except SyntaxError:  # a cell with IPython magics: fall back to the words in it
        return set(source.replace("(", " ").replace(")", " ").replace(",", " ").split())
    return {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load)}


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name.split("-")[0])
def test_one_parameters_cell_of_literals_each_used_later(path):
    nb = nbformat.read(path, as_version=4)
    i, values = parameters_cell(nb)
    later = set().union(*(names_read(c.source) for c in nb.cells[i + 1:] if c.cell_type == "code"))
    unused = sorted(set(values) - later)
    assert not unused, f"set in the parameters cell but read by no later cell: {unused}"
    code = [j for j, c in enumerate(nb.cells) if c.cell_type == "code"]
    assert "%pip install" in nb.cells[code[0]].source and code[0] < i, "install cell first"


def test_the_tag_is_not_stripped_by_the_notebook_tools(tmp_path):
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent / "tools"))
    import notebooks as tools

    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("m = 5", metadata={"tags": ["parameters"]})]
    tools.normalize(nb)
    assert nb.cells[0].metadata["tags"] == ["parameters"]
