"""The README opens with the two commands and its gallery and notebook index are current."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_readme_opens_with_the_two_commands():
    text = (ROOT / "README.md").read_text()
    first_block = text.split("```")[1]
    assert "make figures" in first_block and "make test" in first_block


def test_gallery_and_index_are_current():
    out = subprocess.run(
        [sys.executable, str(ROOT / "tests" / "tools" / "readme.py"), "--check"],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stdout + out.stderr


def test_the_package_example_prints_what_the_readme_says(capsys):
    text = (ROOT / "README.md").read_text()
    code = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    exec(compile(code, "README.md", "exec"), {})
    printed = capsys.readouterr().out.strip()
    promised = re.search(r"# (\|D\| = .*)$", code, re.M).group(1)
    assert printed == promised.replace(", 1.00", ", success rate 1.00"), (printed, promised)


def test_ci_runs_the_readme_test_command():
    assert "make test" in (ROOT / ".ci" / "run").read_text()
