"""GramLinearSVC (linear SVM in the dual on a shared Gram cache) and its GramCache."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hydra.utils import instantiate
from sklearn.base import clone
from sklearn.svm import SVC, LinearSVC

from shiv.domains.driving import DrivingEnv
from shiv.policies.gram_svm import GramCache, GramLinearSVC


def blobs(n: int, d: int, k: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """k overlapping Gaussian classes in d dimensions."""
    rng = np.random.default_rng(seed)
    centres = rng.normal(scale=2.0, size=(k, d))
    y = rng.integers(k, size=n)
    return centres[y] + rng.normal(size=(n, d)), y


@pytest.mark.parametrize(("dtype", "rtol"), [("float64", 1e-12), ("float32", 1e-5)])
def test_cache_grown_incrementally_equals_gram_from_scratch(dtype, rtol):
    X, _ = blobs(60, 7, 3)
    cache = GramCache(dtype=dtype)
    cache.gram(X[:25])
    cache.gram(X[10:40])
    G = cache.gram(X)
    assert len(cache) == 60
    np.testing.assert_allclose(G, X @ X.T, rtol=rtol, atol=rtol * np.abs(X @ X.T).max())
    assert G.flags.c_contiguous and G.dtype == np.float64


def test_cache_subset_and_permuted_lookups_add_nothing():
    X, _ = blobs(40, 5, 2, seed=1)
    cache = GramCache(dtype="float64")
    cache.gram(X)
    rows = np.random.default_rng(2).permutation(40)[:30]
    np.testing.assert_allclose(cache.gram(X[rows]), (X @ X.T)[np.ix_(rows, rows)], rtol=1e-12)
    np.testing.assert_array_equal(cache.indices(X[rows]), rows)
    assert len(cache) == 40


def test_cache_holds_duplicate_rows_once_and_accepts_float32():
    X, _ = blobs(20, 4, 2, seed=3)
    X32 = X.astype(np.float32)
    twice = np.vstack([X32, X32[:5]])
    cache = GramCache(dtype="float32")
    idx = cache.indices(twice)
    assert len(cache) == 20
    np.testing.assert_array_equal(idx[20:], idx[:5])
    exact = X32.astype(np.float64) @ X32.astype(np.float64).T
    np.testing.assert_allclose(cache.gram(X32), exact, rtol=1e-5)


def test_cache_rejects_bad_input():
    with pytest.raises(ValueError, match="dtype"):
        GramCache(dtype="float16")
    cache = GramCache()
    cache.gram(np.ones((3, 4)))
    with pytest.raises(ValueError, match="features"):
        cache.gram(np.ones((3, 5)))
    with pytest.raises(ValueError, match="2-D"):
        cache.gram(np.ones(4))


def test_clone_and_deepcopy_share_the_cache():
    cache = GramCache()
    policy = GramLinearSVC(C=0.1, gram_cache=cache)
    assert clone(policy).gram_cache is cache
    assert copy.deepcopy(policy).gram_cache is cache
    X, y = blobs(30, 4, 3, seed=4)
    fitted = clone(policy).fit(X, y)
    assert len(cache) == 30
    clone(fitted).fit(X[::2], y[::2])
    assert len(cache) == 30


@pytest.mark.parametrize("k", [2, 3])
def test_matches_direct_one_vs_rest_svc_reference(k):
    X, y = blobs(120, 6, k, seed=5)
    C = 0.05
    policy = GramLinearSVC(C=C).fit(X, y)
    assert policy.coef_.shape == (1 if k == 2 else k, 6)
    np.testing.assert_array_equal(policy.classes_, np.arange(k))
    Xq, _ = blobs(80, 6, k, seed=6)
    scores = policy.decision_function(Xq)
    np.testing.assert_allclose(scores, (Xq @ policy.coef_.T + policy.intercept_).squeeze())
    if k == 2:
        reference = SVC(kernel="linear", C=C).fit(X, y).decision_function(Xq)
        expected = np.where(reference > 0, 1, 0)
    else:
        reference = np.column_stack(
            [SVC(kernel="linear", C=C).fit(X, y == c).decision_function(Xq) for c in range(k)]
        )
        expected = reference.argmax(axis=1)
    np.testing.assert_allclose(scores, reference, atol=1e-3 * np.abs(reference).max())
    np.testing.assert_array_equal(policy.predict(Xq), expected)


def test_shared_cache_gives_the_same_policy_as_a_private_one():
    X, y = blobs(80, 5, 3, seed=7)
    cache = GramCache(dtype="float64")
    GramLinearSVC(gram_cache=cache).fit(X[40:], y[40:])
    shared = GramLinearSVC(gram_cache=cache).fit(X, y)
    private = GramLinearSVC(gram_cache=GramCache(dtype="float64")).fit(X, y)
    np.testing.assert_allclose(shared.coef_, private.coef_, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(shared.intercept_, private.intercept_, rtol=1e-6, atol=1e-9)


def test_string_labels_and_single_class():
    X, y = blobs(40, 3, 2, seed=8)
    labels = np.array(["left", "right"])[y]
    policy = GramLinearSVC().fit(X, labels)
    assert set(policy.predict(X)) <= {"left", "right"}
    single = GramLinearSVC().fit(X, np.full(40, 2))
    np.testing.assert_array_equal(single.predict(X[:5]), [2] * 5)
    np.testing.assert_array_equal(single.decision_function(X[:5]), np.zeros(5))


def test_rejects_bad_parameters():
    X, y = blobs(10, 3, 2)
    with pytest.raises(ValueError, match="C == 0, must be > 0"):
        GramLinearSVC(C=0).fit(X, y)
    with pytest.raises(TypeError, match="C must be an instance of"):
        GramLinearSVC(C="0.01").fit(X, y)
    with pytest.raises(ValueError, match="continuous"):
        GramLinearSVC().fit(X, X[:, 0])
    with pytest.raises(TypeError, match="gram_cache"):
        GramLinearSVC(gram_cache={}).fit(X, y)
    fitted = GramLinearSVC().fit(X, y)
    with pytest.raises(ValueError, match="features"):
        fitted.predict(np.ones((2, 4)))


def supervisor_states(env: DrivingEnv, seed: int, frames: int) -> tuple[np.ndarray, np.ndarray]:
    """States visited by the driving supervisor and its labels (float64 like the learner)."""
    obs, _ = env.reset(seed=seed)
    xs, us = [], []
    for _ in range(frames):
        u = env.expert_action()
        xs.append(obs)
        us.append(u)
        obs, *_ = env.step(u)
    return np.asarray(xs, dtype=np.float64), np.asarray(us)


def test_as_accurate_as_linear_svc_on_noisy_driving_data():
    """Held-out accuracy on another episode's supervisor states (measured: 0.680 vs 0.657).

    With the heading noise this was measured with. On the noiseless default car the Gram
    SVM is clearly less accurate (0.79 vs 0.87 held out on this track), which is one reason
    it is not the driving default.
    """
    env = DrivingEnv(trial_seed=0, heading_noise_deg=3.0)
    X, U = supervisor_states(env, seed=0, frames=600)
    X_test, U_test = supervisor_states(env, seed=1, frames=600)
    gram = GramLinearSVC(C=0.01).fit(X, U)
    linear = LinearSVC(C=0.01).fit(X, U)
    gram_pred, linear_pred = gram.predict(X_test), linear.predict(X_test)
    gram_acc, linear_acc = np.mean(gram_pred == U_test), np.mean(linear_pred == U_test)
    assert gram_acc >= linear_acc - 0.02, (gram_acc, linear_acc)
    assert np.mean(gram_pred == linear_pred) > 0.75


def test_config_option_builds_the_estimator(compose_cfg):
    cfg = compose_cfg(["domain=driving", "policy=gram_linear_svm"])
    assert cfg.policy.name == "gram_linear_svm" and cfg.policy.kind == "classifier"
    estimator = instantiate(cfg.policy.estimator, _convert_="all")
    assert isinstance(estimator, GramLinearSVC) and estimator.C == 0.01
    cache = GramCache()
    assert "gram_cache" in estimator.get_params()
    assert clone(estimator.set_params(gram_cache=cache)).gram_cache is cache


def test_the_gram_cache_refuses_a_data_set_past_its_row_limit(monkeypatch):
    from shiv.policies import gram_svm

    monkeypatch.setattr(gram_svm, "MAX_ROWS", 50)
    X, y = blobs(60, 4, 2)
    cache = GramCache()
    GramLinearSVC(gram_cache=cache).fit(X[:50], y[:50])
    with pytest.raises(ValueError, match="policy=linear_svm"):
        GramLinearSVC(gram_cache=cache).fit(X, y)
    assert len(cache) == 50  # nothing added by the refused fit
