"""The package's folders are its layers: a module imports only from its own layer or lower ones,
and never another module's private names."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "chapter18"
# Bottom to top. The top-level __init__ re-exports everything and is not ranked.
LAYERS = {
    "_validation": 0,
    "sampling": 0,
    "data": 1,
    "problems": 2,
    "policies": 3,
    "algorithms": 4,
    "plotting": 5,
    "widgets": 6,
}


def _layer(module: str) -> int | None:
    parts = module.split(".")
    return LAYERS.get(parts[1]) if len(parts) > 1 and parts[0] == "chapter18" else None


def _imports():
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        module = ".".join(rel.parts)
        for node in ast.walk(ast.parse(path.read_text())):
            if (
                isinstance(node, ast.ImportFrom)
                and node.module
                and node.module.startswith("chapter18")
            ):
                yield module, node.module, [a.name for a in node.names]
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name.startswith("chapter18"):
                        yield module, alias.name, []


def test_layers_import_only_downwards():
    wrong = []
    for module, target, _ in _imports():
        here, there = _layer(module), _layer(target)
        if here is not None and there is not None and there > here:
            wrong.append(f"{module} imports {target}")
    assert not wrong, wrong


def test_no_private_names_cross_modules():
    wrong = [
        f"{m} imports {n} from {t}"
        for m, t, names in _imports()
        for n in names
        if n.startswith("_")
    ]
    assert not wrong, wrong


def test_there_are_at_least_four_subpackages():
    subpackages = [p.parent.name for p in PACKAGE.glob("*/__init__.py")]
    assert {"problems", "policies", "data", "algorithms", "plotting", "widgets"} <= set(subpackages)


def test_the_top_level_exports_explicitly():
    source = (PACKAGE / "__init__.py").read_text()
    assert "def __getattr__" not in source
