"""Exercise 18.5: the elevator's three policies, which match the same features.

Policies A, B and C (our numbers; the book gives none) spend different shares of time on floors
1..10 yet match the same features: E[floor] = 4.6 (a stand-in for travel time) and P(floor = 1) =
0.2 (lobby waiting). Which one the principle of maximum entropy prefers, and the maximum-entropy
distribution itself, are the exercise's answers: notebook 18.8 works them out in its cells.
"""

from __future__ import annotations

import numpy as np

from chapter18._validation import check_array

__all__ = ["ELEVATOR_FLOORS", "ELEVATOR_TARGETS", "elevator_features", "elevator_policies"]

ELEVATOR_FLOORS = np.arange(1, 11)  # floors 1..10
ELEVATOR_TARGETS = np.array([4.6, 0.2])  # the expert's E[floor] and P(floor = 1)

# Percent of time on floors 1..10: each row sums to 100, puts 20 on the lobby, sum_f f p_f = 460.
_POLICIES_PERCENT = {
    "A": (20, 0, 0, 10, 40, 15, 10, 5, 0, 0),
    "B": (20, 11, 12, 10, 9, 9, 8, 8, 7, 6),
    "C": (20, 25, 15, 5, 0, 0, 0, 5, 15, 15),
}


def elevator_features(floors=None) -> np.ndarray:
    """phi(f) = [f, 1[f = 1]] for each floor, (n, 2) (default: floors 1..10).

    Book: Exercise 18.5 names waiting and travel times; these two are our stand-ins.
    """
    floors = ELEVATOR_FLOORS if floors is None else check_array("floors", floors, ndim=1,
                                                                nonempty=True)
    f = np.asarray(floors, dtype=float)
    return np.stack([f, (f == 1).astype(float)], axis=1)


def elevator_policies() -> dict[str, np.ndarray]:
    """The shares of time on floors 1..10 of policies A, B and C, read-only (10,) arrays.

    Book: Exercise 18.5's three bar charts (the numbers are ours).
    """
    out = {name: np.array(p, dtype=float) / 100.0 for name, p in _POLICIES_PERCENT.items()}
    for p in out.values():
        p.setflags(write=False)
    return out
