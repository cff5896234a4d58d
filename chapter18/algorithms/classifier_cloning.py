"""Behavioral cloning by any scikit-learn classifier (Section 18.1): a classifier is a policy.

``ClassifierCloning`` is both halves DAgger and SMILe ask for, ``bc`` (``optimize(D, theta)``)
and ``policy`` (``probabilities(theta, states)``); theta is a fitted estimator. scikit-learn is
imported only when it is used (``pip install scikit-learn``).
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from chapter18._validation import check_actions, check_array, check_positive_int
from chapter18.data.demonstrations import demonstration_arrays
from chapter18.sampling import sample_categorical

__all__ = ["ClassifierCloning"]


@dataclass(frozen=True, eq=False)
class ClassifierCloning:
    """Fit ``estimator`` (an unfitted classifier) to the pairs (f(s), a) of D; theta is the fit.
    ``features``: f(s), (n, state_dim) -> (n, k), or None for the states themselves.
    ``optimize`` never refits theta in place: it fits a copy, warm-started from theta where the
    estimator has ``warm_start`` and is not an ensemble (ensembles would add trees, not refit).
    A D showing one action only gives the constant policy (a ``DummyClassifier``).
    Book: Section 18.1 (behavioral cloning as classification; any classifier with class
    probabilities is a policy pi_theta(a | s))."""

    estimator: object  # an unfitted classifier with fit(X, y) and predict_proba(X)
    features: Callable | None = None  # f(s); None: the states as they are
    n_actions: int = 3  # number of actions; a column per action in probabilities

    def __post_init__(self) -> None:
        if not all(callable(getattr(self.estimator, f, None)) for f in ("fit", "predict_proba")):
            raise TypeError("estimator must be a classifier with fit and predict_proba (e.g. "
                            "sklearn.linear_model.LogisticRegression()), got "
                            f"{type(self.estimator).__name__}")
        if self.features is not None and not callable(self.features):
            raise TypeError("features must be callable f(states) or None, got "
                            f"{type(self.features).__name__}")
        check_positive_int("n_actions", self.n_actions)

    def inputs(self, states) -> np.ndarray:
        """The classifier's inputs f(s) (or s), (n, k). Book: the features f(s) of Section 18.1."""
        s = check_array("states", states, ndim=2)
        return s if self.features is None else np.asarray(self.features(s), dtype=float)

    def check_theta(self, theta, name: str = "theta"):
        """theta must be a classifier (fitted or not); returned as is. Book: theta, Section 18.1."""
        if not callable(getattr(theta, "predict_proba", None)):
            raise TypeError(f"{name} must be a classifier from initial_theta() or optimize(), "
                            f"got {type(theta).__name__}")
        return theta

    def initial_theta(self):
        """The unfitted estimator (a clone): it acts uniformly at random. Book: the first theta."""
        from sklearn.base import clone

        return clone(self.estimator)

    def optimize(self, D, theta):
        """Return a classifier fitted to D (a new object; D and theta are left unchanged).
        Book: Algorithm 18.1's ``optimize(M, D, θ)``, with the classifier's own fit for the loop."""
        from sklearn.base import clone
        from sklearn.dummy import DummyClassifier

        states, actions = demonstration_arrays(D, "D")
        actions = check_actions("D: actions", actions, self.n_actions, states.shape[0])
        params = getattr(self.check_theta(theta), "get_params", dict)()
        if np.unique(actions).size == 1:  # one action seen: constant (most classifiers refuse)
            fit = DummyClassifier(strategy="prior")
        elif hasattr(theta, "classes_") and "warm_start" in params and "n_estimators" not in params:
            fit = copy.deepcopy(theta).set_params(warm_start=True)
        else:
            fit = clone(self.estimator)
        return fit.fit(self.inputs(states), actions)

    def probabilities(self, theta, states) -> np.ndarray:
        """pi_theta(. | s), (n, n_actions): the classifier's probabilities, 0 for actions the data
        never showed; uniform while theta is unfitted. Book: pi_theta(a | s) of Section 18.1."""
        X, theta = self.inputs(states), self.check_theta(theta)
        if not hasattr(theta, "classes_"):
            return np.full((X.shape[0], self.n_actions), 1.0 / self.n_actions)
        P = np.zeros((X.shape[0], self.n_actions))
        P[:, np.asarray(theta.classes_, dtype=np.int64)] = theta.predict_proba(X)
        return P

    def sampler(self, theta) -> Callable[[np.ndarray, np.random.Generator], np.ndarray]:
        """The fitted policy as an ``act(states, rng)`` callable. Book: a ~ pi_theta(. | s)."""
        theta = self.check_theta(theta)
        return lambda states, rng: sample_categorical(self.probabilities(theta, states), rng)
