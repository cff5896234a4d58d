"""The package as a whole: light import, every export resolves, docstrings cite the book."""

from __future__ import annotations

import inspect
import subprocess
import sys

import chapter18


def test_import_is_light_and_has_no_side_effects():
    code = (
        "import sys, chapter18; "
        "heavy = [m for m in ('cvxpy', 'gymnasium', 'ipywidgets', 'sklearn') if m in sys.modules]; "
        "print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_every_export_resolves_and_cites_the_book():
    missing_ref = []
    for name in chapter18.__all__:
        obj = getattr(chapter18, name)
        if inspect.isclass(obj) or inspect.isfunction(obj):
            doc = inspect.getdoc(obj) or ""
            if "Book:" not in doc:
                missing_ref.append(name)
    assert not missing_ref, (
        f"public names whose docstring gives no 'Book:' reference: {missing_ref}"
    )


def test_dir_lists_the_exports():
    assert set(chapter18.__all__) <= set(dir(chapter18))
