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


BOOK_ITEM = re.compile(r"\b(Algorithm|Example|Figure|Exercise|Eq\.)\s+\(?(18\.\d+)\)?")
KINDS = ("Algorithm", "Example", "Figure", "Exercise", "Eq.")


def notebook_index() -> str:
    """One row per notebook: its title and the book items its explanations cite, in order."""
    rows = ["| notebook | section | book items it cites |", "|---|---|---|"]
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        nb = json.loads(path.read_text())
        md = ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown"]
        title = md[0].splitlines()[0].lstrip("# ").strip() if md else path.stem
        cited: dict[str, set[str]] = {k: set() for k in KINDS}
        for kind, number in BOOK_ITEM.findall("\n".join(md)):
            cited[kind].add(number)
        items = "; ".join(
            f"{kind if kind != 'Eq.' else 'Eqs.'} {', '.join(sorted(n, key=lambda x: int(x.split('.')[1])))}"
            for kind, n in cited.items() if n
        )
        rows.append(f"| [`{path.name}`](notebooks/{path.name}) | {title} | {items} |")
    return "\n".join(rows)


def render(text: str) -> str:
    for name, body in (("gallery", gallery()), ("notebooks", notebook_index())):
        pattern = re.compile(rf"(<!-- {name}:start -->\n).*?(<!-- {name}:end -->)", re.S)
        if not pattern.search(text):
            raise SystemExit(f"README.md has no <!-- {name}:start --> ... <!-- {name}:end --> markers")
        text = pattern.sub(lambda m: m.group(1) + body + "\n" + m.group(2), text)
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
