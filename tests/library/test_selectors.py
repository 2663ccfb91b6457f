"""Query selectors: the paper's Fig. 2 toy, degenerate data sets, parameters, sharing."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError
from sklearn.kernel_ridge import KernelRidge
from sklearn.svm import SVC, LinearSVC, OneClassSVM

from shiv.kernels import KernelEngine
from shiv.selectors import (
    MMD,
    SHIV,
    AskAlways,
    Confidence,
    NoveltyOCSVM,
    QueryByCommittee,
)
from shiv.selectors.committee import _ConstantClassifier

CLUSTER_CENTRE = np.array([1.5, 1.0])


def fig2_toy(seed: int):
    """Two classes split by x0 = 0 with label noise in a band around the line, plus a ring of
    10 states at CLUSTER_CENTRE (inside the dense class-1 data) labelled class 0.

    Returns D = (X, U), a LinearSVC policy fitted on it, novel states far from D on both
    sides of the line, and states beside (inside) the mislabelled ring. Checked for seeds
    0-39: the pattern asserted below holds for all of them.
    """
    rng = np.random.default_rng(seed)
    X = rng.uniform(-3, 3, size=(400, 2))
    U = (X[:, 0] > 0).astype(int)
    band = np.abs(X[:, 0]) < 0.3
    U[band] = rng.integers(0, 2, band.sum())
    angles = np.linspace(0, 2 * np.pi, 10, endpoint=False) + 0.1
    ring = CLUSTER_CENTRE + 0.2 * np.c_[np.cos(angles), np.sin(angles)]
    X = np.vstack([X, ring])
    U = np.r_[U, np.zeros(10, dtype=int)]
    policy = LinearSVC(C=1.0).fit(X, U)
    novel = np.array([[9.0, -1.0], [9.0, 0.0], [9.5, 1.5], [-9.0, 0.5], [-10.0, -2.0]])
    angles = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    beside = np.vstack(
        [CLUSTER_CENTRE, CLUSTER_CENTRE + 0.08 * np.c_[np.cos(angles), np.sin(angles)]]
    )
    return X, U, policy, novel, beside


def separable(seed: int = 0, n: int = 200):
    """Two well separated classes: a linear policy classifies all of D correctly."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 2))
    X[:, 0] += np.where(np.arange(n) % 2 == 0, 4.0, -4.0)
    U = (X[:, 0] > 0).astype(int)
    return X, U, LinearSVC().fit(X, U)


@pytest.mark.parametrize("seed", [0, 7, 23])
def test_fig2_novel_states_flagged_by_novelty_methods_only(seed):
    X, U, policy, novel, _ = fig2_toy(seed)
    assert SHIV(1.0, 0.5).fit(X, U, policy).is_risky(novel).all()
    assert NoveltyOCSVM(1.0).fit(X, U, policy).is_risky(novel).all()
    assert not Confidence().fit(X, U, policy).is_risky(novel).any()
    committee = QueryByCommittee(random_state=seed).fit(X, U, policy)
    assert not committee.is_risky(novel).any()


@pytest.mark.parametrize("seed", [0, 7, 23])
def test_fig2_misclassified_pocket_flagged_by_shiv_only(seed):
    X, U, policy, _, beside = fig2_toy(seed)
    shiv = SHIV(1.0, 0.5).fit(X, U, policy)
    assert np.all(shiv.labels_[-10:] == -1)
    assert shiv.is_risky(beside).all()
    g_s, g_r = shiv.level_sets(beside)
    assert np.all(g_s == 1) and np.all(g_r >= 0)
    assert not NoveltyOCSVM(1.0).fit(X, U, policy).is_risky(beside).any()
    confidence = Confidence().fit(X, U, policy)
    assert confidence.distance(beside).min() > 1.3 * confidence.threshold_
    assert not confidence.is_risky(beside).any()
    assert not QueryByCommittee(random_state=seed).fit(X, U, policy).is_risky(beside).any()


def test_ask_always_flags_everything():
    X, U, policy = separable()
    risky = AskAlways().fit(X, U, policy).is_risky(X[:17])
    assert risky.dtype == bool and risky.shape == (17,) and risky.all()


def test_shiv_without_mistakes_equals_novelty_detection():
    X, U, policy = separable()
    shiv = SHIV(1.0, 0.5).fit(X, U, policy)
    assert shiv.g_r_ is None and np.all(shiv.labels_ == 1)
    Q = np.random.default_rng(1).normal(scale=4.0, size=(300, 2))
    novelty = NoveltyOCSVM(1.0).fit(X, U, policy)
    np.testing.assert_array_equal(shiv.is_risky(Q), novelty.is_risky(Q))
    assert 0.1 < shiv.is_risky(Q).mean() < 0.9


def test_shiv_single_misclassified_state_carves_only_itself():
    X, U, _ = separable()
    inner = int(np.argmin(np.abs(X[:, 0] - 4.0) + np.abs(X[:, 1])))
    U = U.copy()
    U[inner] = 0
    policy = LinearSVC().fit(X, U)
    shiv = SHIV(1.0, 0.5).fit(X, U, policy)
    assert np.flatnonzero(shiv.labels_ == -1).tolist() == [inner]
    x_r = X[inner]
    near = x_r + 0.2 * np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    assert shiv.is_risky(x_r[None]).all()
    novelty_on_safe = NoveltyOCSVM(1.0).fit(np.delete(X, inner, 0), np.delete(U, inner), policy)
    np.testing.assert_array_equal(shiv.is_risky(near), novelty_on_safe.is_risky(near))
    assert not shiv.is_risky(near).any()


def test_shiv_every_state_misclassified_means_everything_risky():
    X, U, _ = separable()
    wrong_policy = LinearSVC().fit(X, 1 - U)
    shiv = SHIV(1.0, 0.5).fit(X, U, wrong_policy)
    assert shiv.g_s_ is None
    assert shiv.is_risky(X).all()


def test_duplicate_state_with_conflicting_controls_is_risky():
    X, U, _ = separable()
    inner = int(np.argmin(np.abs(X[:, 0] - 4.0) + np.abs(X[:, 1])))
    X2 = np.vstack([X, X[inner], X[inner]])
    U2 = np.r_[U, 1 - U[inner], U[inner]]
    policy = LinearSVC().fit(X2, U2)
    assert SHIV(1.0, 0.5).fit(X2, U2, policy).is_risky(X[inner][None]).all()
    assert not NoveltyOCSVM(1.0).fit(X2, U2, policy).is_risky(X[inner][None]).any()


def test_single_control_class_in_d():
    X = np.random.default_rng(2).normal(size=(60, 3))
    U = np.zeros(60, dtype=int)
    policy = _fitted_constant_classifier(X, U)
    shiv = SHIV(1.0, 0.5).fit(X, U, policy)
    assert shiv.g_r_ is None
    novelty = NoveltyOCSVM(1.0).fit(X, U, policy)
    np.testing.assert_array_equal(shiv.is_risky(X), novelty.is_risky(X))
    confidence = Confidence().fit(X, U, policy)
    assert confidence.single_class_ and not confidence.is_risky(X).any()
    committee = QueryByCommittee(random_state=0).fit(X, U, policy)
    assert all(isinstance(m, _ConstantClassifier) for m in committee.members_)
    assert not committee.is_risky(X).any()


def _fitted_constant_classifier(X, U):
    from sklearn.dummy import DummyClassifier

    return DummyClassifier(strategy="most_frequent").fit(X, U)


def test_shiv_continuous_policy_uses_median_l2_error():
    rng = np.random.default_rng(4)
    X = rng.uniform(-2, 2, size=(150, 3))
    U = np.sin(X[:, 0]) + 0.1 * rng.normal(size=150)
    policy = KernelRidge(kernel="rbf", alpha=1.0).fit(X, U)
    shiv = SHIV(2.0, 1.0).fit(X, U, policy)
    errors = np.abs(policy.predict(X) - U)
    assert shiv.eps_ == pytest.approx(np.median(errors))
    assert np.sum(shiv.labels_ == -1) == np.sum(errors > np.median(errors))
    U2 = np.c_[U, np.cos(X[:, 1])]
    policy2 = KernelRidge(kernel="rbf", alpha=1.0).fit(X, U2)
    lenient = SHIV(2.0, 1.0, eps=1e6).fit(X, U2, policy2)
    assert lenient.g_r_ is None
    assert lenient.is_risky(np.full((1, 3), 50.0)).all()


@pytest.mark.parametrize(
    "params, match",
    [
        ({"sigma": 0}, "sigma"),
        ({"sigma": -1.0}, "sigma"),
        ({"sigma_r": float("nan")}, "sigma_r"),
        ({"nu": 0.0}, "nu"),
        ({"nu": 1.5}, "nu"),
        ({"nu_r": 0}, "nu_r"),
        ({"eps": -0.1}, "eps"),
        ({"eps": "big"}, "eps"),
    ],
)
def test_shiv_parameter_validation(params, match):
    X, U, policy = separable()
    kwargs = {"sigma": 1.0, "sigma_r": 1.0, **params}
    with pytest.raises(ValueError, match=match):
        SHIV(**kwargs).fit(X, U, policy)


def test_input_validation_and_not_fitted():
    X, U, policy = separable()
    with pytest.raises(NotFittedError):
        SHIV(1.0, 1.0).is_risky(X)
    with pytest.raises(NotFittedError, match="policy"):
        SHIV(1.0, 1.0).fit(X, U, LinearSVC())
    with pytest.raises(ValueError, match="one control per state"):
        SHIV(1.0, 1.0).fit(X, U[:-1], policy)
    with pytest.raises(ValueError, match="features"):
        NoveltyOCSVM(1.0).fit(X, U, policy).is_risky(X[:, :1])
    with pytest.raises(ValueError, match="sigma"):
        MMD(0.0).fit(X, U, policy)
    with pytest.raises(ValueError, match="quantile"):
        MMD(1.0, quantile=0).fit(X, U, policy)
    with pytest.raises(ValueError, match="n_members"):
        QueryByCommittee(n_members=1).fit(X, U, policy)
    with pytest.raises(ValueError, match="subsample"):
        QueryByCommittee(subsample=0.0).fit(X, U, policy)
    with pytest.raises(TypeError, match="engine"):
        SHIV(1.0, 1.0, engine="shared").fit(X, U, policy)


def test_novelty_equals_sklearn_rbf_on_standardised_data():
    X, U, policy = separable(3)
    novelty = NoveltyOCSVM(0.8).fit(X, U, policy)
    Z = novelty.engine_.transform(X)
    Q = np.random.default_rng(5).normal(scale=3.0, size=(400, 2))
    rbf = OneClassSVM(gamma=1 / (2 * 0.8**2), nu=0.1).fit(Z)
    inside = rbf.decision_function(novelty.engine_.transform(Q)) > novelty.level_set_.tol
    assert np.mean(novelty.is_risky(Q) == ~inside) >= 0.999


def test_mmd_score_formula_and_threshold():
    X, U, policy = separable(1, n=120)
    sigma = 0.7
    mmd = MMD(sigma, quantile=0.1).fit(X, U, policy)
    Z = mmd.engine_.transform(X)
    Q = np.vstack([X[:5], [[30.0, 30.0]]])
    Zq = mmd.engine_.transform(Q)
    k = lambda A, B: np.exp(-((A[:, None] - B[None]) ** 2).sum(2) / (2 * sigma**2))  # noqa: E731
    expected = 1.0 - 2.0 * k(Zq, Z).mean(1) + k(Z, Z).mean()
    np.testing.assert_allclose(mmd.mmd2(Q), expected, atol=1e-12)
    np.testing.assert_allclose(mmd.score(Q), expected - mmd.alpha_, atol=1e-12)
    assert np.mean(mmd.train_scores_ > mmd.alpha_) == pytest.approx(0.1, abs=0.01)
    assert mmd.is_risky(Q)[-1]


def test_confidence_binary_linear_distance_and_thresholds():
    X, U, _ = fig2_toy(0)[:2] + (None,)
    policy = LinearSVC().fit(X, U)
    confidence = Confidence().fit(X, U, policy)
    w = policy.coef_.ravel()
    expected = np.abs(X @ w + policy.intercept_[0]) / np.linalg.norm(w)
    np.testing.assert_allclose(confidence.distance(X), expected)
    wrong = policy.predict(X) != U
    assert confidence.n_misclassified_ == wrong.sum()
    assert confidence.threshold_ == pytest.approx(expected[wrong].mean())


def test_confidence_no_and_one_misclassified_state():
    X, U, policy = separable()
    none = Confidence().fit(X, U, policy)
    assert none.n_misclassified_ == 0 and none.threshold_ == 0.0
    assert not none.is_risky(np.zeros((3, 2))).any()
    inner = int(np.argmin(np.abs(X[:, 0] - 4.0) + np.abs(X[:, 1])))
    U1 = U.copy()
    U1[inner] = 0
    policy1 = LinearSVC().fit(X, U1)
    one = Confidence().fit(X, U1, policy1)
    assert one.n_misclassified_ == 1
    assert one.threshold_ == pytest.approx(one.distance(X[inner][None])[0])
    assert one.is_risky(np.zeros((1, 2))).all()


def test_confidence_multiclass_gap_and_nonlinear_policy():
    rng = np.random.default_rng(6)
    X = rng.normal(size=(150, 2))
    U = np.digitize(X[:, 0], [-0.5, 0.5])
    policy = SVC(kernel="rbf").fit(X, U)
    confidence = Confidence().fit(X, U, policy)
    scores = policy.decision_function(X)
    top = np.sort(scores, axis=1)
    np.testing.assert_allclose(confidence.distance(X), top[:, -1] - top[:, -2])
    binary = SVC(kernel="rbf").fit(X, (X[:, 0] > 0).astype(int))
    distance = Confidence().fit(X, (X[:, 0] > 0).astype(int), binary).distance(X)
    np.testing.assert_allclose(distance, np.abs(binary.decision_function(X)))


def test_confidence_rejects_regression_policy():
    X = np.random.default_rng(0).normal(size=(30, 2))
    policy = KernelRidge().fit(X, X[:, 0])
    with pytest.raises(TypeError, match="KernelRidge"):
        Confidence().fit(X, X[:, 0], policy)


def test_committee_is_seeded_and_handles_single_class_subsets():
    X, U, policy = fig2_toy(1)[:3]
    a = QueryByCommittee(random_state=3).fit(X, U, policy)
    b = QueryByCommittee(random_state=3).fit(X, U, policy)
    for rows_a, rows_b in zip(a.subsets_, b.subsets_, strict=True):
        np.testing.assert_array_equal(rows_a, rows_b)
        assert rows_a.size == int(np.ceil(0.8 * len(X)))
    Q = np.random.default_rng(0).uniform(-3, 3, size=(200, 2))
    np.testing.assert_array_equal(a.is_risky(Q), b.is_risky(Q))
    assert a.is_risky(Q).any()
    Xs = np.random.default_rng(1).normal(size=(12, 2))
    Us = np.zeros(12, dtype=int)
    Us[0] = 1
    small_policy = LinearSVC().fit(Xs, Us)
    committee = QueryByCommittee(n_members=6, subsample=0.5, random_state=0)
    committee.fit(Xs, Us, small_policy)
    kinds = {type(m) for m in committee.members_}
    assert _ConstantClassifier in kinds and LinearSVC in kinds
    assert committee.is_risky(Xs).shape == (12,)


def test_committee_regression_spread_against_median_error():
    rng = np.random.default_rng(8)
    X = rng.uniform(-2, 2, size=(120, 2))
    U = np.c_[np.sin(X[:, 0]), X[:, 1] ** 2] + 0.05 * rng.normal(size=(120, 2))
    policy = KernelRidge(kernel="rbf", alpha=0.1).fit(X, U)
    committee = QueryByCommittee(random_state=0).fit(X, U, policy)
    assert committee.eps_ == pytest.approx(np.median(np.linalg.norm(policy.predict(X) - U, axis=1)))
    Q = np.vstack([X[:20], rng.uniform(3, 5, size=(20, 2))])
    spread = committee.spread(Q)
    predictions = [m.predict(Q) for m in committee.members_]
    pairwise = max(
        np.linalg.norm(predictions[i] - predictions[j], axis=1).max()
        for i in range(3)
        for j in range(i)
    )
    assert spread.max() == pytest.approx(pairwise)
    np.testing.assert_array_equal(committee.is_risky(Q), spread > committee.eps_)


def test_one_engine_shared_by_every_kernel_selector():
    """Fig. 6: five selectors fitted on the same D0 score the same roll-out."""
    X, U, policy, novel, beside = fig2_toy(2)
    rollout = np.vstack([novel, beside, X[:50] + 0.05])
    engine = KernelEngine()
    shared = [
        SHIV(1.0, 0.5, engine=engine),
        NoveltyOCSVM(1.0, engine=engine),
        MMD(1.0, engine=engine),
    ]
    private = [SHIV(1.0, 0.5), NoveltyOCSVM(1.0), MMD(1.0)]
    for a, b in zip(shared, private, strict=True):
        np.testing.assert_array_equal(
            a.fit(X, U, policy).is_risky(rollout), b.fit(X, U, policy).is_risky(rollout)
        )
        assert b.engine_ is not engine and a.engine_ is engine
    assert engine.stats_["train_rows_computed"] == len(X)
    assert engine.stats_["query_rows_computed"] == len(rollout)
    assert engine.stats_["query_rows_reused"] == 2 * len(rollout)


def test_selector_refuses_stale_shared_engine():
    X, U, policy = separable()
    engine = KernelEngine()
    shiv = SHIV(1.0, 0.5, engine=engine).fit(X, U, policy)
    X2, U2, policy2 = separable(9)
    with pytest.warns(UserWarning):
        NoveltyOCSVM(1.0, engine=engine).fit(X2, U2, policy2)
    with pytest.raises(RuntimeError, match="refit"):
        shiv.is_risky(X[:3])


def grow_like_the_learner(shiv: SHIV, X, U, rollout):
    """Fit ``shiv`` on D, add the roll-out states it flags (labelled by the true rule) and
    refit on the grown D, as one learner iteration does; returns (X1, U1, policy1, risky)."""
    risky = shiv.is_risky(rollout)
    X1 = np.vstack([X, rollout[risky]])
    U1 = np.r_[U, (rollout[risky][:, 0] > 0).astype(int)]
    policy1 = LinearSVC().fit(X1, U1)
    shiv.fit(X1, U1, policy1)
    return X1, U1, policy1, risky


def test_learner_style_growth_is_incremental_with_a_frozen_scale():
    X, U, policy, novel, beside = fig2_toy(3)
    engine = KernelEngine(standardise="frozen")
    shiv = SHIV(1.0, 0.5, engine=engine).fit(X, U, policy)
    rollout = np.vstack([novel, beside])
    X1, U1, policy1, risky = grow_like_the_learner(shiv, X, U, rollout)
    assert engine.stats_["train_rows_reused"] == risky.sum()
    assert engine.stats_["train_rows_computed"] == len(X)
    fresh = SHIV(1.0, 0.5, engine=KernelEngine(standardise="frozen")).fit(X, U, policy)
    fresh.fit(X1, U1, policy1)
    np.testing.assert_array_equal(shiv.is_risky(rollout), fresh.is_risky(rollout))


def test_refitted_scale_gives_the_decisions_of_a_selector_fitted_on_the_grown_d_alone():
    X, U, policy, novel, beside = fig2_toy(3)
    shiv = SHIV(1.0, 0.5).fit(X, U, policy)
    rollout = np.vstack([novel, beside])
    X1, U1, policy1, _ = grow_like_the_learner(shiv, X, U, rollout)
    alone = SHIV(1.0, 0.5).fit(X1, U1, policy1)
    np.testing.assert_array_equal(shiv.is_risky(rollout), alone.is_risky(rollout))
