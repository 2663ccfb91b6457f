"""The peers' gates: ensemble variance, SafeDAgger's safety classifier, k-NN distance."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.kernel_ridge import KernelRidge
from sklearn.linear_model import Ridge
from sklearn.neighbors import KNeighborsClassifier, NearestNeighbors
from sklearn.svm import LinearSVC
from test_selectors import fig2_toy, separable

from shiv.kernels import KernelEngine
from shiv.params import InvalidParameterError
from shiv.selectors import EnsembleVariance, NearestNeighbourDistance, SafetyClassifier


def regression(seed: int = 0, n: int = 200):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, size=(n, 3))
    U = np.c_[X[:, 0] - X[:, 1], 0.5 * X[:, 2]] + 0.1 * rng.normal(size=(n, 2))
    return X, U


# --- EnsembleVariance -------------------------------------------------------------------


def test_ensemble_regression_variance_and_target_rate_threshold():
    X, U = regression()
    policy = Ridge().fit(X, U)
    ensemble = EnsembleVariance(n_members=4, target_rate=0.1, random_state=3).fit(X, U, policy)
    assert len(ensemble.members_) == 4
    Q = np.random.default_rng(1).uniform(-3, 3, size=(50, 3))
    outputs = np.stack([m.predict(Q) for m in ensemble.members_])
    np.testing.assert_allclose(ensemble.variance(Q), outputs.var(axis=0).mean(axis=1))
    assert ensemble.threshold_ == pytest.approx(np.quantile(ensemble.train_values_, 0.9))
    assert np.mean(ensemble.is_risky(X)) == pytest.approx(0.1, abs=0.01)
    assert ensemble.diagnostics()["ensemble_train_rate"] == pytest.approx(0.1, abs=0.01)
    again = EnsembleVariance(n_members=4, target_rate=0.1, random_state=3).fit(X, U, policy)
    np.testing.assert_array_equal(again.score(Q), ensemble.score(Q))
    other = EnsembleVariance(n_members=4, target_rate=0.1, random_state=4).fit(X, U, policy)
    assert not np.array_equal(other.score(Q), ensemble.score(Q))


def test_ensemble_weighted_members_equal_members_fitted_on_the_resample_itself():
    X, U = regression()
    ensemble = EnsembleVariance(n_members=3, random_state=0).fit(X, U, Ridge().fit(X, U))
    for rows, member in zip(ensemble.resamples_, ensemble.members_, strict=True):
        assert np.unique(rows).size < 0.7 * len(X)
        np.testing.assert_allclose(member.coef_, Ridge().fit(X[rows], U[rows]).coef_, atol=1e-10)


def test_ensemble_classifier_members_know_every_class_of_d():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(60, 2))
    U = np.zeros(60, dtype=int)
    U[X[:, 0] > 0.5] = 1
    U[:2] = 2  # a rare class: a plain bootstrap would often leave it out
    policy = LinearSVC().fit(X, U)
    ensemble = EnsembleVariance(n_members=8, random_state=0).fit(X, U, policy)
    for member in ensemble.members_:
        np.testing.assert_array_equal(member.classes_, [0, 1, 2])
    score = ensemble.score(X)
    np.testing.assert_array_equal(score > 0, ensemble.is_risky(X))


def test_ensemble_default_is_thriftydaggers_and_parameters_are_checked():
    assert EnsembleVariance().target_rate == 0.01 and EnsembleVariance().n_members == 5
    X, U, policy = separable()
    for params, name in (
        ({"n_members": 1}, "n_members"),
        ({"target_rate": 0.0}, "target_rate"),
        ({"target_rate": 1.5}, "target_rate"),
    ):
        with pytest.raises(InvalidParameterError, match=name):
            EnsembleVariance(**params).fit(X, U, policy)


# --- SafetyClassifier ------------------------------------------------------------------


def test_safety_labels_come_from_out_of_fold_predictions():
    """A 1-NN policy reproduces D exactly, so its own predictions would mark no deviation;
    out of fold it errs where D's labels are noisy."""
    X, U, _, _, _ = fig2_toy(0)
    policy = KNeighborsClassifier(n_neighbors=1).fit(X, U)
    assert np.all(policy.predict(X) == U)
    safety = SafetyClassifier(random_state=0).fit(X, U, policy)
    assert 0.02 < safety.deviation_rate_ < 0.3
    assert safety.diagnostics()["deviation_rate"] == safety.deviation_rate_


def test_safety_scores_where_the_policy_deviates_highest():
    rng = np.random.default_rng(1)
    X = rng.uniform(-3, 3, size=(400, 2))
    U = (X[:, 0] > 0).astype(int)
    noisy = X[:, 1] > 1.5
    U[noisy] = rng.integers(0, 2, noisy.sum())
    policy = LinearSVC().fit(X, U)
    safety = SafetyClassifier(random_state=0).fit(X, U, policy)
    high = np.c_[rng.uniform(-3, 3, 50), rng.uniform(2, 3, 50)]
    low = np.c_[rng.uniform(-3, 3, 50), rng.uniform(-3, -2, 50)]
    assert safety.score(high).min() > safety.score(low).max()
    assert safety.is_risky(high).mean() > 0.9 and not safety.is_risky(low).any()
    p = safety.probability(high)
    np.testing.assert_allclose(safety.score(high), p - 0.5)


def test_safety_continuous_tau_and_degenerate_d():
    X, U = regression()
    policy = KernelRidge(kernel="rbf", alpha=0.1).fit(X, U)
    median = SafetyClassifier(random_state=0).fit(X, U, policy)
    assert median.deviation_rate_ == pytest.approx(0.5, abs=0.01)
    assert median.classifier_ is not None
    Q = np.random.default_rng(2).uniform(-2, 2, size=(30, 3))
    never = SafetyClassifier(deviation_threshold=1e6, random_state=0).fit(X, U, policy)
    assert never.deviation_rate_ == 0 and never.classifier_ is None
    assert not never.is_risky(Q).any() and np.all(never.score(Q) == -0.5)
    always = SafetyClassifier(deviation_threshold=0.0, random_state=0).fit(X, U, policy)
    assert always.deviation_rate_ == 1 and always.is_risky(Q).all()
    assert np.all(always.score(Q) == 0.5)


def test_safety_with_a_perfect_policy_asks_nothing_and_checks_parameters():
    X, U, policy = separable()
    safety = SafetyClassifier(random_state=0).fit(X, U, policy)
    assert safety.deviation_rate_ == 0 and not safety.is_risky(X).any()
    with pytest.raises(InvalidParameterError, match="deviation_threshold"):
        SafetyClassifier(deviation_threshold=0.5).fit(X, U, policy)
    for params, name in (
        ({"cv": 1}, "cv"),
        ({"C": 0.0}, "C"),
        ({"class_weight": "even"}, "class_weight"),
        ({"deviation_threshold": -1.0}, "deviation_threshold"),
    ):
        with pytest.raises(InvalidParameterError, match=name):
            SafetyClassifier(**params).check_params()


def test_safety_handles_folds_with_a_single_class_and_tiny_d():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(12, 2))
    U = np.zeros(12, dtype=int)
    U[0] = 1
    policy = LinearSVC().fit(X, U)
    safety = SafetyClassifier(cv=4, random_state=0).fit(X, U, policy)
    assert safety.score(X).shape == (12,)
    one = SafetyClassifier().fit(X[:1], U[:1], _constant(X[:1], U[:1]))
    assert not one.is_risky(X).any()


def _constant(X, U):
    from sklearn.dummy import DummyClassifier

    return DummyClassifier().fit(X, U)


# --- NearestNeighbourDistance ----------------------------------------------------------


def test_knn_distances_and_leave_one_out_threshold_match_brute_force():
    X, U = regression(n=150)
    policy = Ridge().fit(X, U)
    knn = NearestNeighbourDistance(n_neighbors=3, percentile=80).fit(X, U, policy)
    Z = knn.engine_.transform(X)
    brute = NearestNeighbors(n_neighbors=4).fit(Z)
    loo = brute.kneighbors(Z)[0][:, 3]
    np.testing.assert_allclose(knn.train_distances_, loo, atol=1e-9)
    assert knn.threshold_ == pytest.approx(np.percentile(loo, 80))
    Q = np.random.default_rng(3).uniform(-4, 4, size=(40, 3))
    expected = brute.kneighbors(knn.engine_.transform(Q), n_neighbors=3)[0][:, 2]
    np.testing.assert_allclose(knn.distance(Q), expected, atol=1e-9)
    np.testing.assert_allclose(knn.score(Q), expected - knn.threshold_, atol=1e-9)
    assert np.mean(loo > knn.threshold_) == pytest.approx(0.2, abs=0.01)
    # a state of D scored as a query counts itself among its neighbours
    assert np.all(knn.distance(X) <= knn.train_distances_ + 1e-12)


def test_knn_on_the_nystroem_path_equals_the_exact_path():
    X, U = regression(n=150)
    policy = Ridge().fit(X, U)
    Q = np.random.default_rng(4).uniform(-3, 3, size=(60, 3))
    exact = NearestNeighbourDistance().fit(X, U, policy)
    approx = NearestNeighbourDistance(engine=KernelEngine(approx="nystroem", n_components=40))
    approx.fit(X, U, policy)
    assert approx.engine_.approximate_
    assert approx.threshold_ == pytest.approx(exact.threshold_, rel=1e-9)
    np.testing.assert_allclose(approx.distance(Q), exact.distance(Q), rtol=1e-9)


def test_knn_shares_the_engine_and_handles_small_d():
    X, U, policy = separable()
    engine = KernelEngine()
    from shiv.selectors import SHIV

    SHIV(1.0, 1.0, engine=engine).fit(X, U, policy)
    computed = engine.stats_["train_rows_computed"]
    NearestNeighbourDistance(engine=engine).fit(X, U, policy)
    assert engine.stats_["train_rows_computed"] == computed
    tiny = NearestNeighbourDistance(n_neighbors=5).fit(X[:3], U[:3], policy)
    assert tiny.k_ == 3 and tiny.score(X).shape == (len(X),)
    single = NearestNeighbourDistance().fit(X[:1], U[:1], policy)
    assert single.threshold_ == 0.0
    np.testing.assert_array_equal(single.is_risky(X[:2]), [False, True])
    for params, name in (({"n_neighbors": 0}, "n_neighbors"), ({"percentile": 0}, "percentile")):
        with pytest.raises(InvalidParameterError, match=name):
            NearestNeighbourDistance(**params).check_params()


# --- configs ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("method", "bad", "key"),
    [
        ("ensemble", "method.target_rate=0", "method.target_rate"),
        ("ensemble", "method.n_members=1", "method.n_members"),
        ("safedagger", "method.cv=1", "method.cv"),
        ("safedagger", "method.deviation_threshold=-1", "method.deviation_threshold"),
        ("knn", "method.n_neighbors=0", "method.n_neighbors"),
        ("knn", "method.percentile=101", "method.percentile"),
    ],
)
def test_peer_method_configs_compose_and_check_their_parameters(compose_cfg, method, bad, key):
    from hydra.utils import get_class

    from shiv.app.builders import selector_kwargs
    from shiv.app.config import ConfigError
    from shiv.app.validation import validate

    cfg = compose_cfg([f"method={method}", "scale=quick"])
    validate(cfg)
    selector = get_class(cfg.method._target_)(**selector_kwargs(cfg.method))
    assert selector.get_params(deep=False).keys() >= selector_kwargs(cfg.method).keys()
    with pytest.raises(ConfigError, match=key):
        validate(compose_cfg([f"method={method}", "scale=quick", bad]))
