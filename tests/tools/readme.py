"""Rewrite the README's figure gallery and notebook index from the registry and notebooks/.

    python tests/tools/readme.py          # rewrite README.md between the gallery/index markers
    python tests/tools/readme.py --check  # exit 1 if README.md is out of date (used by a test)
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))


def gallery() -> str:
    from chapter18 import figures

    lines = []
    for label in figures.labels():
        caption = figures.spec(label).caption
        lines.append(f"**`{label}`**: {caption} ([SVG](figures/{label}.svg))\n\n![{label}](figures/{label}.png)\n")
    return "\n".join(lines)


def notebook_index() -> str:
    rows = ["| notebook | what it covers |", "|---|---|"]
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        nb = json.loads(path.read_text())
        first = next((c for c in nb["cells"] if c["cell_type"] == "markdown"), None)
        title = "".join(first["source"]).splitlines()[0].lstrip("# ").strip() if first else path.stem
        rows.append(f"| [`{path.name}`](notebooks/{path.name}) | {title} |")
    return "\n".join(rows)


def render(text: str) -> str:
    for name, body in (("gallery", gallery()), ("notebooks", notebook_index())):
        pattern = re.compile(rf"(<!-- {name}:start -->\n).*?(\n<!-- {name}:end -->)", re.S)
        if not pattern.search(text):
            raise SystemExit(f"README.md has no <!-- {name}:start --> ... <!-- {name}:end --> markers")
        text = pattern.sub(lambda m: m.group(1) + body + m.group(2), text)
    return text


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--check", action="store_true")
    args = parser.parse_args(argv)
    readme = ROOT / "README.md"
    old = readme.read_text()
    new = render(old)
    if args.check:
        if new != old:
            print("README.md gallery or notebook index is out of date: run `python tests/tools/readme.py`")
            return 1
        return 0
    readme.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
