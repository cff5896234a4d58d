"""Assignments, autograded with otter-grader (`make assignments`, `make grade NB=...`).

    python tests/tools/assignments.py build               # student editions + autograders
    python tests/tools/assignments.py grade PATH.ipynb     # grade one notebook, locally

Instructor sources are the notebooks under notebooks/ whose first cell is otter's raw
``# ASSIGNMENT CONFIG`` cell: questions between ``# BEGIN QUESTION`` / ``# END QUESTION`` raw cells,
solutions marked ``# SOLUTION`` (or between ``# BEGIN SOLUTION`` / ``# END SOLUTION``), public tests
and hidden ones (``hidden: true``) between ``# BEGIN TESTS`` / ``# END TESTS``. `build` runs
``otter assign`` on each (which also checks that the solutions score full marks) and writes

    build/assignments/student/<source name>.ipynb      the student edition (solutions removed)
    build/assignments/autograder/<stem>.zip            the autograder (all tests, hidden included)
    build/assignments/autograder/<source name>.ipynb   the solved notebook otter generated

`grade` runs ``otter run`` (local, no Docker) on an instructor source or a student edition with the
autograder of the same file name, prints one line per question with what failed, and ends with
``score: X / Y``.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "build" / "assignments"
OTTER = [sys.executable, "-m", "otter"]


def sources() -> list[Path]:
    """The instructor sources: notebooks whose first cell is an otter ASSIGNMENT CONFIG."""
    found = []
    for path in sorted((ROOT / "notebooks").rglob("*.ipynb")):
        if ".ipynb_checkpoints" in path.parts:
            continue
        cells = json.loads(path.read_text())["cells"]
        if (
            cells
            and cells[0]["cell_type"] == "raw"
            and "".join(cells[0]["source"]).startswith("# ASSIGNMENT CONFIG")
        ):
            found.append(path)
    return found


def build() -> int:
    (OUT / "student").mkdir(parents=True, exist_ok=True)
    (OUT / "autograder").mkdir(parents=True, exist_ok=True)
    for src in sources():
        with tempfile.TemporaryDirectory() as tmp:
            result = subprocess.run(
                [*OTTER, "assign", str(src), tmp], capture_output=True, text=True, cwd=src.parent
            )
            if result.returncode != 0:
                print(result.stdout[-3000:] + result.stderr[-3000:])
                print(f"assignments: otter assign failed on {src.relative_to(ROOT)}")
                return 1
            shutil.copy(Path(tmp) / "student" / src.name, OUT / "student" / src.name)
            shutil.copy(Path(tmp) / "autograder" / src.name, OUT / "autograder" / src.name)
            (zipped,) = (Path(tmp) / "autograder").glob("*.zip")
            shutil.copy(zipped, OUT / "autograder" / f"{src.stem}.zip")
        built = f"build/assignments/student/{src.name} (+ autograder/{src.stem}.zip)"
        print(f"{src.relative_to(ROOT)} -> {built}")
    return 0


def grade(path: Path) -> tuple[float, float, list[dict]]:
    """Grade ``path`` with the autograder of its file name; (score, possible, per-question rows)."""
    zipped = OUT / "autograder" / f"{path.stem}.zip"
    if not zipped.is_file():
        raise SystemExit(f"grade: no autograder for {path.name}: run `make assignments` first")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp) / path.name
        shutil.copy(path, work)  # otter runs the notebook where it lies: grade a copy
        result = subprocess.run(
            [*OTTER, "run", "-a", str(zipped), "-o", tmp, str(work)],
            capture_output=True,
            text=True,
            cwd=tmp,
        )
        results = Path(tmp) / "results.json"
        if not results.is_file():
            print(result.stdout[-3000:] + result.stderr[-3000:])
            raise SystemExit(f"grade: otter run produced no results for {path.name}")
        tests = json.loads(results.read_text())["tests"]
    rows = [t for t in tests if t.get("max_score") is not None]
    return sum(t["score"] for t in rows), sum(t["max_score"] for t in rows), rows


def first_failure(output: str) -> str:
    """The message of the first failing assertion in otter's output (what the student reads)."""
    for line in output.splitlines():
        line = line.strip()
        if line.startswith("AssertionError"):
            return line.removeprefix("AssertionError:").strip() or "an assertion failed"
        if line.startswith(("NameError", "TypeError", "ValueError", "AttributeError")):
            return line
    return "failed" if "failed" in output else ""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("build")
    g = sub.add_parser("grade")
    g.add_argument("notebook", type=Path)
    args = parser.parse_args(argv)
    if args.command == "build":
        return build()
    score, possible, rows = grade(args.notebook.resolve())
    for row in rows:
        mark = "ok" if row["score"] == row["max_score"] else "FAILED"
        why = "" if mark == "ok" else f": {first_failure(row.get('output', ''))}"
        print(f"{row['name']:28s} {row['score']:g} / {row['max_score']:g} {mark}{why}")
    print(f"score: {score:g} / {possible:g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
