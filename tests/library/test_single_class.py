"""A D whose controls are one class (a driving demonstration that steers one way only):
the policy predicts that class until D holds two, every selector still fits and scores,
and the run finishes with a log line saying so (issue 38)."""

from __future__ import annotations

import logging
import pickle

import numpy as np
import pytest
from sklearn.base import clone, is_classifier
from sklearn.svm import LinearSVC

from shiv.policies import SingleClassPolicy, fit_policy
from shiv.policies.gram_svm import GramLinearSVC
from shiv.rounds import LearningRounds
from shiv.selectors import (
    MMD,
    SHIV,
    AskAlways,
    Confidence,
    EnsembleVariance,
    NearestNeighbourDistance,
    NoveltyOCSVM,
    QueryByCommittee,
    RandomQuery,
    SafetyClassifier,
)

RNG = np.random.default_rng(0)
X0 = RNG.normal(size=(12, 3))
ONE_CLASS = np.full(12, 1)


def test_linear_svc_on_one_class_predicts_it_and_says_so(caplog):
    with caplog.at_level(logging.INFO, logger="shiv.policies"):
        policy = fit_policy(LinearSVC(C=0.01), X0, ONE_CLASS, name="D0")
    assert isinstance(policy, SingleClassPolicy) and is_classifier(policy)
    np.testing.assert_array_equal(policy.predict(X0[:4]), [1, 1, 1, 1])
    assert "D0 has one action only (1, all 12 states)" in caplog.text
    assert isinstance(pickle.loads(pickle.dumps(policy)), SingleClassPolicy)
    assert isinstance(clone(policy).fit(X0, ONE_CLASS), SingleClassPolicy)


def test_two_classes_fit_the_estimator_itself_and_one_class_is_not_a_regressor_matter():
    U = ONE_CLASS.copy()
    U[0] = 0
    assert isinstance(fit_policy(LinearSVC(C=0.01), X0, U), LinearSVC)
    # An estimator that fits one class itself is left to do so (its results stay as they were).
    assert isinstance(fit_policy(GramLinearSVC(), X0, ONE_CLASS), GramLinearSVC)
    from sklearn.kernel_ridge import KernelRidge

    assert isinstance(fit_policy(KernelRidge(), X0, np.ones(12)), KernelRidge)


def test_rounds_switch_to_the_estimator_once_d_holds_two_classes(caplog):
    rounds = LearningRounds(LinearSVC(C=0.01), AskAlways(), X0, ONE_CLASS)
    with caplog.at_level(logging.INFO, logger="shiv.policies"):
        assert isinstance(rounds.fit_policy(), SingleClassPolicy)
    assert "D0 has one action only" in caplog.text
    rounds.aggregate(RNG.normal(size=(3, 3)), np.array([0, 2, 0]))
    assert isinstance(rounds.fit_policy(), LinearSVC)


@pytest.mark.parametrize(
    "selector",
    [
        AskAlways(),
        SHIV(sigma=2.0, sigma_r=1.0),
        NoveltyOCSVM(sigma=2.0),
        MMD(sigma=2.0),
        Confidence(),
        QueryByCommittee(random_state=0),
        RandomQuery(rate=0.5, random_state=0),
        EnsembleVariance(random_state=0),
        SafetyClassifier(random_state=0),
        NearestNeighbourDistance(),
    ],
    ids=lambda s: type(s).__name__,
)
def test_every_selector_fits_and_scores_with_a_one_class_policy(selector):
    rounds = LearningRounds(LinearSVC(C=0.01), selector, X0, ONE_CLASS)
    rounds.fit_policy()
    states = RNG.normal(size=(8, 3))
    picked = rounds.select(states)
    assert picked.ndim == 1 and set(picked) <= set(range(8))
    if hasattr(selector, "score"):
        assert np.isfinite(selector.score(states)).all()


def test_a_driving_track_whose_d0_steers_one_way_finishes(compose_cfg, tmp_path, caplog):
    """Issue 38's track: development track 5000's first 10 demonstration frames are all one
    steering action; the run used to end in LinearSVC's ValueError."""
    from shiv.app.run import run

    cfg = compose_cfg(
        [
            "domain=driving",
            "method=dagger",
            "demo_horizon=10",
            "seed=5000",
            "scale=quick",
            "progress=false",
            "pictures=false",
        ]
    )
    with caplog.at_level(logging.INFO):
        results = run(cfg, output_dir=tmp_path / "run")
    assert len(results) == cfg.iterations + 1
    assert "D0 has one action only" in caplog.text
