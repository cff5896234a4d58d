"""An instructor's variant of every section notebook, made with papermill (`make assignments-test`;
.ci/run runs it): one setting of the notebook's `parameters` cell changed, as
`python tests/tools/notebooks.py variant SRC DEST -p NAME VALUE` does it (papermill, with the
widget-message fix of tests/tools/notebooks.py), the notebook executed into a scratch file, and
what it prints must change. No figure is written or checked.
"""

from __future__ import annotations

import sys
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "tests" / "tools"))
from test_notebook_parameters import parameters_cell  # noqa: E402

import notebooks as tools  # noqa: E402

pytestmark = pytest.mark.classroom

# The setting each variant changes, and to what (an exercise an instructor might set).
VARIANTS = {
    "18.1": ("m", 1),  # Example 18.1 from one expert rollout
    "18.2": ("m", 1),  # DAgger with one rollout per iteration
    "18.3": ("beta", 0.6),  # SMILe trusting the learner less at each step
    "18.4": ("m", 100),  # max-margin with rougher feature expectations
    "18.5": ("m", 50),  # max-ent IRL from fewer demonstrations
    "18.6": ("epsilon", 0.1),  # GAIL with a looser trust region
    "18.7": ("eval_m", 50),  # the comparison scored on fewer rollouts
    "18.8": ("k_max", 30),  # Exercise 18.6's GAIL with fewer iterations
}


def printed(nb) -> list[str]:
    return [
        out.get("text", "")
        for cell in nb.cells
        if cell.cell_type == "code"
        for out in cell.get("outputs", [])
        if out.get("output_type") == "stream"
    ]


@pytest.mark.parametrize("section", sorted(VARIANTS))
def test_a_papermill_variant_changes_what_the_notebook_prints(section, tmp_path):
    (path,) = (ROOT / "notebooks").glob(f"{section}-*.ipynb")
    committed = nbformat.read(path, as_version=4)
    _, values = parameters_cell(committed)
    name, value = VARIANTS[section]
    assert name in values and values[name] != value, f"{name} is a setting of {path.name}"
    out = tmp_path / path.name
    tools.variant(path, out, {name: value})
    variant = nbformat.read(out, as_version=4)
    injected = [c for c in variant.cells if "injected-parameters" in c.metadata.get("tags", [])]
    assert len(injected) == 1 and f"{name} = " in injected[0].source
    assert printed(variant) != printed(committed), f"{name} = {value!r} changed nothing printed"
