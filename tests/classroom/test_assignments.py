"""The autograded assignments (`make assignments-test`; .ci/run runs it): every instructor source
scores full marks, every untouched student edition scores 0, a typical mistake in each question
fails that question with a message that names it, and no solution line or hidden test is left in
a student edition."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "tools"))
import assignments  # noqa: E402

pytestmark = pytest.mark.classroom
SOURCES = assignments.sources()


@pytest.fixture(scope="module", autouse=True)
def built():
    assert assignments.build() == 0, "otter assign failed (see the output above)"


def _cells(path: Path) -> list[dict]:
    return json.loads(path.read_text())["cells"]


def test_there_are_instructor_sources():
    names = {p.name for p in SOURCES}
    assert {"algorithms.ipynb", "exercises.ipynb"} <= names, names


@pytest.mark.parametrize("src", SOURCES, ids=lambda p: p.name)
def test_instructor_source_scores_full_marks(src):
    score, possible, rows = assignments.grade(src)
    assert possible > 0 and score == possible, [(r["name"], r["score"]) for r in rows]


@pytest.mark.parametrize("src", SOURCES, ids=lambda p: p.name)
def test_untouched_student_edition_scores_zero(src):
    student = assignments.OUT / "student" / src.name
    score, possible, _ = assignments.grade(student)
    assert possible > 0 and score == 0


@pytest.mark.parametrize("src", SOURCES, ids=lambda p: p.name)
def test_no_solution_or_hidden_test_is_left_in_the_student_edition(src):
    solution_lines, hidden = set(), []
    inside = False
    for cell in _cells(src):
        text = "".join(cell["source"])
        if cell["cell_type"] == "raw":
            inside = {"# BEGIN SOLUTION": True, "# END SOLUTION": False}.get(text.strip(), inside)
            continue
        if cell["cell_type"] == "code" and inside:
            solution_lines |= {
                ln.split("# SOLUTION")[0].strip() for ln in text.splitlines() if "# SOLUTION" in ln
            }
        if "hidden: true" in text:
            hidden.append(text)
    assert solution_lines and hidden
    student = "\n".join(
        "".join(c["source"]) for c in _cells(assignments.OUT / "student" / src.name)
    )
    left = [ln for ln in solution_lines if ln and ln in student]
    assert not left, f"solution lines left in the student edition: {left}"
    assert "# SOLUTION" not in student and "hidden: true" not in student


# One typical mistake per question: (a piece of one of the question's `# SOLUTION` lines, what
# replaces it, a pattern that the question's first failure message must match). A sign is flipped
# wherever the answer has one.
MISTAKES = {
    "algorithms.ipynb": {
        "q1_bc_step": ("theta + alpha * g", "theta - alpha * g", r"ascends \(theta \+ alpha"),
        "q2_dagger_aggregate": (
            "labels = expert(visited_states)",
            "labels = runs.taken_actions()",  # the learner's own actions
            r"EXPERT's action, not the one the learned policy took",
        ),
        "q3_smile_mixture": ("w / w.sum()", "w", r"weights must sum to 1"),
        "q4_max_margin": (", cp.norm(phi, 2) <= 1]", "]", r"without \|\|phi\|\|_2 <= 1"),
        "q5_max_entropy_gradient": (
            "feature_counts.sum(axis=0) - len(feature_counts) * expected",
            "len(feature_counts) * expected - feature_counts.sum(axis=0)",
            r"the sign is flipped",
        ),
        "q6_gail": ("phi + alpha * grad", "phi - alpha * grad", r"ASCENDS Eq\. 18\.19"),
    },
    "exercises.ipynb": {
        "q1_table_or_softmax": (
            "(n_actions - 1) * n_states",
            "n_actions * n_states",
            r"\(3 - 1\) \* 100 = 200 independent parameters, got 300",
        ),
        "q2_cost_sensitive": (
            "np.abs(a[:, None] - a[None, :])",
            "-np.abs(a[:, None] - a[None, :])",  # the book's printed sign
            r"a cost to minimize must be \+\|a_true - a_pred\|",
        ),
        "q3_equal_feature_expectations": (
            "np.arange(features.shape[1])",
            "np.arange(1, features.shape[1] + 1)",
            r"the first step is not discounted",
        ),
        "q4_non_binary_features": (
            "np.maximum(mu_E - mu_1, 0.0)",
            "mu_E - mu_1",
            r"keeps phi >= 0: drop the negative entries of Delta",
        ),
        "q5_maximum_entropy": (
            "-(nz * np.log(nz)).sum()",
            "(nz * np.log(nz)).sum()",
            r"never negative, got -2\.3026: check the sign",
        ),
        "q6_surrogate_reward": ("-np.log(C)", "np.log(C)", r"check the sign \(the reward is MINUS"),
        "q7_trajectory_windows": ("range(T - k + 1)", "range(T - k)", r"T - k \+ 1 windows"),
    },
}
# Questions with several functions to write: a slip in one fails the test cases of that function
# only (otter scores each test case), so the question keeps the points of the others.
SEVERAL_FUNCTIONS = {"q1_table_or_softmax", "q2_cost_sensitive", "q4_non_binary_features"}


def _with_mistakes(src: Path, mistakes: dict) -> dict:
    """The notebook ``src`` with each question's mistake applied to its own solution lines."""
    nb = json.loads(src.read_text())
    hits = dict.fromkeys(mistakes, 0)
    question = None
    for cell in nb["cells"]:
        text = "".join(cell["source"])
        if cell["cell_type"] == "raw" and text.startswith("# BEGIN QUESTION"):
            question = re.search(r"^name:\s*(\S+)", text, re.M).group(1)
        elif cell["cell_type"] == "raw" and text.strip() == "# END QUESTION":
            question = None
        if cell["cell_type"] != "code" or question not in mistakes:
            continue
        old, new, _ = mistakes[question]
        lines = text.split("\n")
        for i, line in enumerate(lines):
            if "# SOLUTION" in line and old in line:
                lines[i] = line.replace(old, new)
                hits[question] += 1
        cell["source"] = "\n".join(lines)
    assert all(n == 1 for n in hits.values()), f"each mistake must change one solution line: {hits}"
    return nb


@pytest.mark.parametrize("name", sorted(MISTAKES))
def test_a_typical_mistake_fails_its_question_with_its_message(name, tmp_path):
    """All of a notebook's mistakes in one copy, graded once: each question fails with a message
    that names its mistake (questions are graded independently of each other)."""
    src = next(p for p in SOURCES if p.name == name)
    wrong = tmp_path / name
    wrong.write_text(json.dumps(_with_mistakes(src, MISTAKES[name])))
    _, _, rows = assignments.grade(wrong)
    by_name = {r["name"]: r for r in rows}
    assert set(by_name) == set(MISTAKES[name]), "every question needs a mistake in MISTAKES"
    problems = []
    for question, (_, _, pattern) in MISTAKES[name].items():
        row = by_name[question]
        message = assignments.first_failure(row.get("output", ""))
        if question in SEVERAL_FUNCTIONS:
            scored = 0 < row["score"] < row["max_score"]
        else:
            scored = row["score"] == 0
        if not scored or not re.search(pattern, message):
            problems.append(f"{question}: {row['score']:g} / {row['max_score']:g}, {message!r}")
    assert not problems, problems
