"""Rewrite the README's figure gallery and notebook index from notebooks/ (without running them).

Usage:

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


# The section each of the book's own labels belongs to (examples and figures are numbered through
# the chapter, not by section); exercises are Section 18.8.
BOOK_SECTION = {
    "example-18.1": 1,
    "example-18.2": 1,
    "figure-18.1": 1,
    "example-18.3": 2,
    "example-18.4": 3,
    "figure-18.2": 4,
    "figure-18.3": 6,
}


def book_order(label: str) -> tuple:
    """By section, the book's own figures before a section's extras, then by name."""
    if label in BOOK_SECTION:
        return (BOOK_SECTION[label], 0, label)
    if label.startswith("exercise-"):
        return (8, 0, tuple(int(n) for n in re.findall(r"\d+", label)))
    m = re.match(r"section-18\.(\d+)-", label)
    return (int(m.group(1)) if m else 99, 1, label)


def gallery() -> str:
    sys.path.insert(0, str(ROOT / "tests" / "tools"))
    from notebooks import saved_figures

    saved = saved_figures((ROOT / "notebooks").glob("*.ipynb"))
    lines = []
    for label in sorted(saved, key=book_order):
        notebook, caption = saved[label]
        lines.append(
            f"**`{label}`**: {caption} ([SVG](figures/{label}.svg); saved by "
            f"[`{notebook}`](notebooks/{notebook}))\n\n![{label}](figures/{label}.png)\n"
        )
    return "\n".join(lines)


BOOK_ITEM = re.compile(r"\b(Algorithm|Example|Figure|Exercise|Eq\.)\s+\(?(18\.\d+)\)?")
KINDS = ("Algorithm", "Example", "Figure", "Exercise", "Eq.")


def _item_number(item: str) -> int:
    return int(item.split(".")[1])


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
            f"{kind if kind != 'Eq.' else 'Eqs.'} {', '.join(sorted(n, key=_item_number))}"
            for kind, n in cited.items()
            if n
        )
        rows.append(f"| [`{path.name}`](notebooks/{path.name}) | {title} | {items} |")
    return "\n".join(rows)


def render(text: str) -> str:
    for name, body in (("gallery", gallery()), ("notebooks", notebook_index())):
        pattern = re.compile(rf"(<!-- {name}:start -->\n).*?(<!-- {name}:end -->)", re.S)
        if not pattern.search(text):
            raise SystemExit(
                f"README.md has no <!-- {name}:start --> ... <!-- {name}:end --> markers"
            )
        text = pattern.sub(lambda m, body=body: m.group(1) + body + "\n" + m.group(2), text)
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
            print(
                "README.md gallery or notebook index is out of date: "
                "run `python tests/tools/readme.py`"
            )
            return 1
        return 0
    readme.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
