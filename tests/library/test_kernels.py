"""The kernel engine: cached distances, incremental growth, and one-class SVM agreement."""

from __future__ import annotations

import numpy as np
import pytest
from kernel_data import brute_sqdist, hog_like
from sklearn.svm import OneClassSVM

from shiv.kernels import (
    KernelEngine,
    KernelEngineReset,
    fit_level_set,
    fit_standardisation,
    solver_tol,
)


def test_frozen_standardisation_fixed_at_first_fit_and_constant_dims_scale_one(small):
    engine = KernelEngine(standardise="frozen").fit(small[:60])
    mean, scale = fit_standardisation(small[:60])
    assert scale[4] == 1.0
    engine.fit(small)
    np.testing.assert_array_equal(engine.mean_, mean)
    np.testing.assert_array_equal(engine.scale_, scale)
    np.testing.assert_allclose(engine.transform(small), (small - mean) / scale)


def test_distances_match_brute_force(small):
    engine = KernelEngine().fit(small)
    Z = engine.transform(small)
    np.testing.assert_allclose(engine.sqdist_, brute_sqdist(Z, Z), atol=1e-9)
    assert np.all(np.diag(engine.sqdist_) == 0)
    np.testing.assert_array_equal(engine.sqdist_, engine.sqdist_.T)
    Q = small[:7] + 0.5
    np.testing.assert_allclose(
        engine.query_sqdist(Q), brute_sqdist(engine.transform(Q), Z), atol=1e-9
    )


def test_frozen_incremental_growth_equals_from_scratch(small):
    grown = KernelEngine(standardise="frozen").fit(small[:40])
    grown.fit(small[:75]).fit(small[:75]).fit(small)
    one_step = KernelEngine(standardise="frozen").fit(small[:40]).fit(small)
    Z = grown.transform(small)
    np.testing.assert_allclose(grown.sqdist_, brute_sqdist(Z, Z), atol=1e-9)
    np.testing.assert_allclose(grown.sqdist_, one_step.sqdist_, atol=1e-9)
    assert grown.stats_["train_rows_computed"] == 120
    assert grown.generation_ == 1


def test_frozen_appended_scored_rows_reuse_query_distances(small):
    engine = KernelEngine(standardise="frozen").fit(small[:80])
    rollout = small[80:] + 0.01
    engine.query_sqdist(rollout.astype(np.float32))
    risky = rollout.astype(np.float32)[::3].astype(np.float64)
    unscored = small[:1] - 0.5
    grown = np.vstack([small[:80], risky, unscored])
    engine.fit(grown)
    assert engine.stats_["train_rows_reused"] == len(risky)
    assert engine.stats_["train_rows_computed"] == 80 + 1
    Z = engine.transform(grown)
    np.testing.assert_allclose(engine.sqdist_, brute_sqdist(Z, Z), atol=1e-9)


def test_frozen_query_cache_hits_and_extends_after_growth(small):
    engine = KernelEngine(standardise="frozen").fit(small[:50])
    Q = small[100:] * 1.1
    first = engine.query_sqdist(Q).copy()
    again = engine.query_sqdist(Q)
    np.testing.assert_array_equal(first, again)
    assert engine.stats_["query_rows_computed"] == len(Q)
    assert engine.stats_["query_rows_reused"] == len(Q)
    engine.fit(small[:90])
    extended = engine.query_sqdist(Q)
    assert extended.shape == (len(Q), 90)
    expected = brute_sqdist(engine.transform(Q), engine.transform(small[:90]))
    np.testing.assert_allclose(extended, expected, atol=1e-9)
    assert not extended.flags.writeable


def test_query_cache_is_bounded(small):
    engine = KernelEngine(query_cache_rows=10).fit(small[:50])
    for start in range(50, 110, 6):
        engine.query_sqdist(small[start : start + 6])
    assert sum(len(b.row_keys) for b in engine._kstore._cache.values()) <= 10
    assert engine.nbytes == (
        engine.transform(small[:50]).nbytes + 50 * 8 + 50 * 50 * 8 + 6 * 50 * 8 + 6 * 8 + 6 * 8
    )


def test_frozen_prefix_fit_computes_nothing(small):
    engine = KernelEngine(standardise="frozen").fit(small)
    engine.fit(small[:30])
    assert engine.n_rows == 120
    assert engine.stats_["train_rows_computed"] == 120


def test_different_data_resets_with_warning(small):
    engine = KernelEngine().fit(small[:50])
    changed = small[:60].copy()
    changed[3, 0] += 1.0
    with pytest.warns(KernelEngineReset):
        engine.fit(changed)
    assert engine.generation_ == 2
    assert engine.n_rows == 60


def test_float32_dtype_and_validation(small):
    engine = KernelEngine(dtype="float32").fit(small)
    assert engine.sqdist_.dtype == np.float32
    Z = KernelEngine().fit(small).transform(small)
    np.testing.assert_allclose(engine.sqdist_, brute_sqdist(Z, Z), rtol=1e-4, atol=1e-3)
    with pytest.raises(ValueError, match="dtype"):
        KernelEngine(dtype="int32").fit(small)
    with pytest.raises(ValueError, match="query_cache_rows"):
        KernelEngine(query_cache_rows=-1).fit(small)
    with pytest.raises(ValueError, match="2-D"):
        KernelEngine().fit(small[0])
    with pytest.raises(ValueError, match="NaN"):
        KernelEngine().fit(np.array([[np.nan, 1.0]]))
    with pytest.raises(ValueError, match="features"):
        KernelEngine().fit(small).query_sqdist(small[:, :3])
    with pytest.raises(RuntimeError, match="fit"):
        KernelEngine().query_sqdist(small)


@pytest.mark.parametrize("dtype, min_agreement", [("float64", 0.999), ("float32", 0.99)])
def test_precomputed_ocsvm_matches_rbf_on_hog_sized_data(dtype, min_agreement):
    """n=300, d=5000: decisions agree with OneClassSVM(kernel='rbf') on standardised rows.

    Measured: float64 and float32 both agree on 100 % of states over seeds 0-2 (max
    |decision difference| 2e-14 in float64, 5e-6 in float32); float32's bound is looser.
    """
    X = hog_like(1, 500, 5000)
    train, queries = X[:300], np.vstack([X[300:], 1.3 * X[300:400]])
    engine = KernelEngine(dtype=dtype).fit(train)
    reference_Z = KernelEngine().fit(train)
    sigma = float(np.sqrt(np.median(reference_Z.sqdist_) / 2))
    level_set = fit_level_set(engine, np.arange(300), sigma, nu=0.1)
    rbf = OneClassSVM(kernel="rbf", gamma=1 / (2 * sigma**2), nu=0.1)
    rbf.fit(reference_Z.transform(train))
    for rows, sqdist in ((train, engine.sqdist_), (queries, engine.query_sqdist(queries))):
        ours = level_set.decision(sqdist) > 0
        theirs = rbf.decision_function(reference_Z.transform(rows)) > 0
        assert np.mean(ours == theirs) >= min_agreement
        assert 0.05 < theirs.mean() < 0.95


def test_subset_level_set_with_small_nu_matches_rbf_with_same_tol():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(80, 4))
    engine = KernelEngine().fit(X)
    rows = np.arange(0, 80, 4)
    level_set = fit_level_set(engine, rows, sigma=1.5, nu=1e-3)
    assert level_set.tol == pytest.approx(1e-3 * 1e-3 * 20)
    Z = engine.transform(X)
    rbf = OneClassSVM(gamma=1 / (2 * 1.5**2), nu=1e-3, tol=level_set.tol).fit(Z[rows])
    Q = rng.normal(size=(200, 4))
    np.testing.assert_allclose(
        level_set.decision(engine.query_sqdist(Q)),
        rbf.decision_function(engine.transform(Q)),
        atol=1e-10,
    )
    assert np.all(level_set.membership(engine.sqdist_[rows]) >= 0)


def test_single_point_level_set_is_a_tiny_ball_around_the_point():
    """sklearn: decision nu * (k(x, x_1) - 1), 0 at the point, < 0 elsewhere.

    Within the solver band |decision| <= tol = 1e-3 * nu counts as on the level set, i.e.
    ||z - z_1|| <= sigma * sqrt(-2 ln(1 - 1e-3)) ~ 0.0447 sigma in standardised units.
    """
    X = np.array([[0.0, 0.0], [1.0, 2.0], [2.0, -1.0]])
    engine = KernelEngine().fit(X)
    sigma = 1.0
    level_set = fit_level_set(engine, np.array([1]), sigma=sigma, nu=1e-3)
    rbf = OneClassSVM(gamma=0.5, nu=1e-3).fit(engine.transform(X[1:2]))
    step = engine.scale_ * np.array([1.0, 0.0]) * sigma
    Q = np.vstack([X[1], X[1] + 0.04 * step, X[1] + 0.05 * step, X[0]])
    dec = level_set.decision(engine.query_sqdist(Q))
    np.testing.assert_allclose(dec, rbf.decision_function(engine.transform(Q)), atol=1e-15)
    assert dec[0] == 0.0 and np.all(dec[1:] < 0)
    np.testing.assert_array_equal(level_set.membership(engine.query_sqdist(Q)), [0, 0, -1, -1])
    assert np.all(rbf.predict(engine.transform(Q)) == -1)


def test_solver_tol_is_sklearn_default_when_nu_n_at_least_one():
    assert solver_tol(0.1, 300) == 1e-3
    assert solver_tol(1e-3, 1000) == 1e-3
    assert solver_tol(1e-3, 1) == pytest.approx(1e-6)


@pytest.mark.parametrize("mode", ["frozen", "refit"])
def test_scored_rows_appended_after_other_growth_are_recomputed_correctly(small, mode):
    engine = KernelEngine(standardise=mode).fit(small[:50])
    Q = small[100:110] * 0.9
    engine.query_sqdist(Q)
    engine.fit(small[:90])
    grown = np.vstack([small[:90], Q[:4]])
    engine.fit(grown)
    assert engine.stats_["train_rows_reused"] == 0
    Z = engine.transform(grown)
    np.testing.assert_allclose(engine.sqdist_, brute_sqdist(Z, Z), atol=1e-9)
    assert engine.capacity >= engine.n_rows


def test_min_scale_floors_the_standardisation():
    from shiv.kernels import fit_standardisation

    X = np.array([[0.0, 0.0, 5.0], [0.01, 2.0, 5.0], [0.02, 4.0, 5.0]])
    _, scale = fit_standardisation(X)
    assert scale[0] < 0.1 and scale[2] == 1.0
    _, floored = fit_standardisation(X, min_scale=0.5)
    np.testing.assert_allclose(floored, [0.5, scale[1], 1.0])


@pytest.mark.parametrize("mode", ["frozen", "refit"])
@pytest.mark.parametrize("min_scale", [0.0, 0.5])
def test_feature_weights_give_the_distances_of_the_repeated_features(min_scale, mode):
    """Columns stored once times sqrt(count) (compact HOG) standardise like the full vector."""
    rng = np.random.default_rng(3)
    distinct = hog_like(2, 150, 40)
    counts = rng.integers(1, 6, size=40)
    full = np.repeat(distinct, counts, axis=1)
    compact = distinct * np.sqrt(counts)
    train, queries = slice(0, 100), slice(100, 150)
    kw = dict(min_scale=min_scale, standardise=mode)
    reference = KernelEngine(**kw).fit(full[:60]).fit(full[train])
    weighted = KernelEngine(**kw, feature_weights=counts).fit(compact[:60]).fit(compact[train])
    unweighted = KernelEngine(**kw).fit(compact[:60]).fit(compact[train])
    np.testing.assert_allclose(weighted.sqdist_, reference.sqdist_, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(
        weighted.query_sqdist(compact[queries]),
        reference.query_sqdist(full[queries]),
        rtol=1e-10,
        atol=1e-9,
    )
    assert not np.allclose(unweighted.sqdist_, reference.sqdist_)
    with pytest.raises(ValueError, match="feature_weights"):
        KernelEngine(feature_weights=counts[:5]).fit(compact[train])
