"""Risk scores: every selector's score is > 0 exactly where its own rule flags, on real fits
(toy, regression, needle and driving data), and it ranks states sensibly."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from sklearn.kernel_ridge import KernelRidge
from sklearn.linear_model import Ridge
from sklearn.svm import LinearSVC
from test_selectors import fig2_toy

from shiv.kernels import KernelEngine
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
from shiv.selectors.base import SMALLEST_POSITIVE, signed_score
from shiv.supervisor import collect_demonstrations

#: Every selector, for classifier policies (Confidence only there).
CLASSIFIER_SELECTORS: dict[str, Callable] = {
    "AskAlways": lambda s: AskAlways(),
    "SHIV": lambda s: SHIV(sigma=s, sigma_r=s / 2),
    "NoveltyOCSVM": lambda s: NoveltyOCSVM(sigma=s),
    "MMD": lambda s: MMD(sigma=s),
    "Confidence": lambda s: Confidence(),
    "QueryByCommittee": lambda s: QueryByCommittee(random_state=0),
    "RandomQuery": lambda s: RandomQuery(rate=0.3, random_state=0),
    "EnsembleVariance": lambda s: EnsembleVariance(target_rate=0.05, random_state=0),
    "SafetyClassifier": lambda s: SafetyClassifier(random_state=0),
    "NearestNeighbourDistance": lambda s: NearestNeighbourDistance(),
}
REGRESSOR_SELECTORS = {k: v for k, v in CLASSIFIER_SELECTORS.items() if k != "Confidence"}


def assert_exact_identity(selector, states: np.ndarray) -> np.ndarray:
    score = selector.score(states)
    assert score.dtype == np.float64 and score.shape == (len(states),)
    assert np.all(np.isfinite(score))
    risky = selector.is_risky(states)
    np.testing.assert_array_equal(risky, score > 0)
    reasons = np.stack([np.asarray(m, dtype=bool) for m in selector.explain(states).values()])
    np.testing.assert_array_equal(reasons.any(axis=0), risky)
    return score


def regression_data(seed: int = 4, n: int = 150):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, size=(n, 3))
    U = np.c_[np.sin(X[:, 0]), np.cos(X[:, 1])] + 0.2 * rng.normal(size=(n, 2))
    queries = np.vstack([X[:40], rng.uniform(-4, 4, size=(60, 3))])
    return X, U, KernelRidge(kernel="rbf", alpha=1.0).fit(X, U), queries


@pytest.fixture(scope="module")
def needle_data():
    """Needle D0 (three demonstrations) and a demonstration from another seed as queries."""
    from shiv.domains.needle import NeedleEnv

    env = NeedleEnv(horizon=60, demo_horizon=60)
    X, U = collect_demonstrations(env, 3, 60, 5001)
    Q, _ = collect_demonstrations(env, 1, 60, 5002)
    return X, U, KernelRidge(kernel="rbf").fit(X, U), np.vstack([Q, X[:20]])


@pytest.fixture(scope="module")
def driving_data():
    """Driving D0 (the supervisor's 150 frames, HOG) and a wandering roll-out as queries."""
    from shiv.domains.driving import DrivingEnv

    env = DrivingEnv(trial_seed=5003)
    X, U = collect_demonstrations(env, 1, 150, 5003)
    rng = np.random.default_rng(5003)
    obs, _ = env.reset(seed=5004)
    queries = []
    for _ in range(80):
        queries.append(obs)
        obs, *_ = env.step(int(rng.integers(3)))
    policy = LinearSVC(C=0.01, random_state=0).fit(X, U)
    return X, U, policy, np.vstack([np.asarray(queries, dtype=np.float64), X[:20]])


@pytest.mark.parametrize("name", sorted(CLASSIFIER_SELECTORS))
def test_score_is_positive_exactly_where_flagged_on_the_toy(name):
    X, U, policy, novel, beside = fig2_toy(0)
    states = np.vstack([novel, beside, X, np.random.default_rng(1).uniform(-4, 4, (200, 2))])
    selector = CLASSIFIER_SELECTORS[name](1.0).fit(X, U, policy)
    score = assert_exact_identity(selector, states)
    assert (score > 0).any()


@pytest.mark.parametrize("name", sorted(REGRESSOR_SELECTORS))
def test_score_is_positive_exactly_where_flagged_for_a_regressor(name):
    X, U, policy, queries = regression_data()
    selector = REGRESSOR_SELECTORS[name](1.5).fit(X, U, policy)
    assert_exact_identity(selector, np.vstack([queries, X]))


@pytest.mark.parametrize("name", sorted(REGRESSOR_SELECTORS))
def test_score_identity_on_needle_states(name, needle_data):
    X, U, policy, queries = needle_data
    engine = KernelEngine(min_scale=0.005)
    selector = REGRESSOR_SELECTORS[name](2.0)
    if "engine" in selector.get_params():
        selector.set_params(engine=engine)
    assert_exact_identity(selector.fit(X, U, policy), queries)


@pytest.mark.parametrize("name", sorted(CLASSIFIER_SELECTORS))
def test_score_identity_on_driving_states(name, driving_data):
    X, U, policy, queries = driving_data
    selector = CLASSIFIER_SELECTORS[name](200.0).fit(X, U, policy)
    assert_exact_identity(selector, queries)


@pytest.mark.parametrize("approx", ["none", "nystroem"])
def test_shiv_score_matches_eq5_band_by_band(approx):
    """Eq. 5 from the three-valued level sets, including training states on the band."""
    X, U, policy, novel, beside = fig2_toy(3)
    engine = KernelEngine(approx=approx, n_components=60, exact_max_rows=100)
    shiv = SHIV(1.0, 0.5, engine=engine).fit(X, U, policy)
    states = np.vstack([novel, beside, X])
    g_s, g_r = shiv.level_sets(states)
    assert (g_s == 0).any(), "some training states should lie on g_s's band"
    score = shiv.score(states)
    np.testing.assert_array_equal(score > 0, ~((g_s == 1) & (g_r == -1)))
    inside_s, outside_r, a, b = shiv.margins(states)
    np.testing.assert_array_equal(inside_s, g_s == 1)
    np.testing.assert_array_equal(outside_r, g_r == -1)
    assert np.all(score[g_s == 0] > 0)


def test_shiv_score_with_empty_carve_out_is_the_novelty_score():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(200, 2))
    X[:, 0] += np.where(np.arange(200) % 2 == 0, 4.0, -4.0)
    U = (X[:, 0] > 0).astype(int)
    policy = LinearSVC().fit(X, U)
    shiv = SHIV(1.0, 0.5).fit(X, U, policy)
    assert shiv.g_r_ is None
    Q = rng.normal(scale=4.0, size=(300, 2))
    np.testing.assert_allclose(shiv.score(Q), NoveltyOCSVM(1.0).fit(X, U, policy).score(Q))
    wrong = SHIV(1.0, 0.5).fit(X, U, LinearSVC().fit(X, 1 - U))
    assert wrong.g_s_ is None and np.all(wrong.score(Q) >= 1.0)


def test_signed_score_keeps_the_rule_at_its_edge():
    risky = np.array([True, True, False, False, True])
    value = np.array([0.3, 0.0, 0.0, 1e-18, -1e-18])
    score = signed_score(risky, value)
    np.testing.assert_array_equal(score > 0, risky)
    assert score[1] == SMALLEST_POSITIVE and score[3] == 0.0 and score[0] == 0.3


@pytest.mark.parametrize(
    "make",
    [
        lambda: NoveltyOCSVM(1.0),
        lambda: SHIV(1.0, 0.5),
        lambda: MMD(1.0),
        lambda: NearestNeighbourDistance(),
        lambda: EnsembleVariance(random_state=0),
    ],
    ids=["novelty", "shiv", "mmd", "knn", "ensemble"],
)
def test_far_states_score_higher_than_states_inside_d(make):
    """For the ensemble with a linear policy: bootstrapped slopes diverge away from D (an
    RBF kernel ridge's members all predict 0 far from D, so they agree there)."""
    X, U, _, _ = regression_data()
    policy = Ridge(alpha=1.0).fit(X, U)
    rng = np.random.default_rng(2)
    inside = rng.uniform(-1, 1, size=(30, 3))
    direction = rng.normal(size=(30, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    near, far = 2.5 * direction, 6.0 * direction
    selector = make().fit(X, U, policy)
    s_inside, s_near, s_far = (selector.score(Q) for Q in (inside, near, far))
    assert np.median(s_far) > np.median(s_near) > np.median(s_inside)
    assert np.mean(s_far > s_inside.max()) >= 0.9


def test_confidence_and_committee_score_the_boundary_highest():
    X, U, policy, _, _ = fig2_toy(0)
    rng = np.random.default_rng(3)
    boundary = np.c_[rng.uniform(-0.05, 0.05, 40), rng.uniform(-3, 3, 40)]
    away = np.c_[rng.choice([-1, 1], 40) * rng.uniform(2.5, 3, 40), rng.uniform(-3, 3, 40)]
    confidence = Confidence().fit(X, U, policy)
    assert confidence.score(boundary).min() > confidence.score(away).max()
    for selector in (QueryByCommittee(random_state=0), EnsembleVariance(random_state=0)):
        selector.fit(X, U, policy)
        assert np.median(selector.score(boundary)) > np.median(selector.score(away))


def test_committee_score_orders_by_vote_split_then_decision_spread():
    X, U, policy, _, _ = fig2_toy(1)
    committee = QueryByCommittee(n_members=5, random_state=0).fit(X, U, policy)
    Q = np.random.default_rng(0).uniform(-1, 1, size=(400, 2))
    votes = np.stack([m.predict(Q) for m in committee.members_])
    minority = 5 - np.maximum((votes == 1).sum(0), (votes == 0).sum(0))
    score = committee.score(Q)
    assert (minority > 0).any() and (minority == 0).any()
    for low, high in ((0, 1), (1, 2)):
        if (minority == low).any() and (minority == high).any():
            assert score[minority == high].min() > score[minority == low].max()
    agree = minority == 0
    assert np.all((score[agree] < 0) & (score[agree] >= -1.0))
    assert np.unique(score[agree]).size > 0.9 * agree.sum(), "ties broken by the spread"


def test_random_score_ranks_its_own_draw_first():
    X, U, policy, _, _ = fig2_toy(0)
    selector = RandomQuery(rate=0.25, random_state=4).fit(X, U, policy)
    Q = np.random.default_rng(0).normal(size=(101, 2))
    score = selector.score(Q)
    risky = selector.is_risky(Q)
    assert risky.sum() == 25
    assert np.all((score[risky] > 0) & (score[risky] <= 1))
    assert np.all((score[~risky] <= 0) & (score[~risky] > -1))
    np.testing.assert_array_equal(np.sort(np.argsort(-score)[:25]), np.flatnonzero(risky))
    np.testing.assert_array_equal(selector.score(Q), score)
