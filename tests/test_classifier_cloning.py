"""ClassifierCloning: behavioral cloning by scikit-learn classifiers, alone and in DAgger/SMILe."""

from __future__ import annotations

import numpy as np
import pytest

sklearn = pytest.importorskip("sklearn")
from sklearn.linear_model import LogisticRegression  # noqa: E402
from sklearn.neighbors import KNeighborsClassifier  # noqa: E402
from sklearn.tree import DecisionTreeClassifier  # noqa: E402

from chapter18 import (  # noqa: E402
    DataSetAggregation,
    Demonstrations,
    MountainCar,
    SMILe,
    mountain_car_expert,
    mountain_car_features,
    rollout,
)
from chapter18.algorithms.classifier_cloning import ClassifierCloning  # noqa: E402


@pytest.fixture
def car():
    return MountainCar()


def expert_data(car, rng, m=5):
    return rollout(
        car, lambda s, r: mountain_car_expert(s), car.valley_start, m, 300, rng
    ).demonstrations(3)


def test_probabilities_have_a_column_per_action(rng):
    cloning = ClassifierCloning(LogisticRegression(), n_actions=4)
    states = rng.normal(size=(40, 2))
    actions = np.where(states[:, 0] > 0, 3, 0)  # actions 1 and 2 never shown
    theta = cloning.optimize(Demonstrations(states, actions, 4), cloning.initial_theta())
    P = cloning.probabilities(theta, states)
    assert P.shape == (40, 4) and np.all(P[:, [1, 2]] == 0.0) and np.allclose(P.sum(axis=1), 1.0)
    assert (P.argmax(axis=1) == actions).mean() > 0.9
    drawn = cloning.sampler(theta)(states, rng)
    assert drawn.shape == (40,) and set(np.unique(drawn)) <= {0, 3}
    # the unfitted estimator acts uniformly; one action seen gives the constant policy
    np.testing.assert_array_equal(
        cloning.probabilities(cloning.initial_theta(), states[:3]), np.full((3, 4), 0.25)
    )
    one = cloning.optimize(Demonstrations(states, np.full(40, 2), 4), cloning.initial_theta())
    np.testing.assert_array_equal(
        cloning.probabilities(one, states[:2]), [[0, 0, 1, 0], [0, 0, 1, 0]]
    )


def test_optimize_fits_a_new_object_and_warm_starts(car, rng):
    cloning = ClassifierCloning(LogisticRegression(max_iter=500), mountain_car_features)
    D = expert_data(car, rng, 3)
    theta0 = cloning.initial_theta()
    assert theta0 is not cloning.estimator and not hasattr(theta0, "classes_")
    theta1 = cloning.optimize(D, theta0)
    assert not hasattr(theta0, "classes_") and not hasattr(cloning.estimator, "classes_")
    coef = theta1.coef_.copy()
    theta2 = cloning.optimize(D.append(car.valley_start(rng, 2), [1, 1]), theta1)
    assert theta2 is not theta1 and theta2.warm_start and not theta1.warm_start
    np.testing.assert_array_equal(theta1.coef_, coef)  # the previous fit is left alone
    # ensembles are refitted from scratch (warm_start would only add trees)
    from sklearn.ensemble import RandomForestClassifier

    forest = ClassifierCloning(
        RandomForestClassifier(n_estimators=5, random_state=0), mountain_car_features
    )
    t1 = forest.optimize(D, forest.initial_theta())
    assert not forest.optimize(D, t1).warm_start


def test_bad_arguments(car, rng):
    with pytest.raises(
        TypeError, match="estimator must be a classifier with fit and predict_proba"
    ):
        ClassifierCloning(object())
    with pytest.raises(TypeError, match="features"):
        ClassifierCloning(LogisticRegression(), features=3)
    with pytest.raises(ValueError, match="n_actions"):
        ClassifierCloning(LogisticRegression(), n_actions=0)
    cloning = ClassifierCloning(LogisticRegression(), n_actions=2)
    with pytest.raises(ValueError, match="actions"):
        cloning.optimize(Demonstrations(np.zeros((2, 2)), [0, 2], 3), cloning.initial_theta())
    with pytest.raises(TypeError, match="theta must be a classifier"):
        cloning.probabilities(np.zeros(3), np.zeros((1, 2)))
    with pytest.raises(ValueError, match="states"):
        cloning.probabilities(cloning.initial_theta(), np.zeros(2))


def test_importing_chapter18_does_not_import_sklearn():
    import subprocess
    import sys

    code = "import sys, chapter18.algorithms.classifier_cloning; print('sklearn' in sys.modules)"
    assert (
        subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True
        ).stdout.strip()
        == "False"
    )


def dagger_with(car, cloning, k_max=4):
    return DataSetAggregation(
        car,
        cloning,
        k_max=k_max,
        m=5,
        d=300,
        b=car.valley_start,
        expert=mountain_car_expert,
        policy=cloning,
    )


def test_dagger_with_logistic_regression_reaches_the_goal(car, rng):
    cloning = ClassifierCloning(
        LogisticRegression(max_iter=1000), mountain_car_features, n_actions=3
    )
    starts = car.valley_start(rng, 5)  # the expert coasts at rest: D shows one action only
    D = Demonstrations(starts, mountain_car_expert(starts), 3)
    theta = dagger_with(car, cloning).optimize(D, cloning.initial_theta(), rng)
    assert isinstance(theta, LogisticRegression)
    assert (
        rollout(car, cloning.sampler(theta), car.valley_start, 200, 300, rng).success_rate >= 0.95
    )


@pytest.mark.parametrize(
    "estimator", [DecisionTreeClassifier(max_depth=4), KNeighborsClassifier(5)]
)
def test_dagger_and_smile_run_with_a_tree_and_nearest_neighbours(car, rng, estimator):
    cloning = ClassifierCloning(estimator, mountain_car_features)
    D = expert_data(car, rng, 2)
    theta = dagger_with(car, cloning, k_max=2).optimize(D, cloning.initial_theta(), rng)
    assert type(theta) is type(estimator) and theta is not estimator
    smile = SMILe(
        car,
        cloning,
        k_max=2,
        m=2,
        d=300,
        b=car.valley_start,
        beta=0.5,
        expert=mountain_car_expert,
        policy=cloning,
    )
    Ps, thetas = smile.optimize(cloning.initial_theta(), rng)
    assert len(thetas) == 2 and all(type(t) is type(estimator) for t in thetas)
